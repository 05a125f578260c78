//! The paper's 2D feeding world (Section V.A, Fig. 2): a spoon point moves
//! over an image-like map (px, x right, y down) with a table top and two
//! bowls; the task is to enter the rice in the right bowl, then the target
//! region in the left bowl, without crossing the table or a bowl wall and
//! without leaving the map.
//!
//! - [`Scene2d`]: a `kind = "feeding-2d"` scene file, parsed and validated.
//! - [`World2d::check`]: the geometric judgement of a path (the oracle in
//!   `psps-oracles` wraps it as a `Teacher`).
//! - [`generate_demo`]: a seeded, mouse-like demonstration.

mod check;
mod demo;
pub mod geometry;
mod scene;

use serde::Deserialize;

pub use check::{Obstacle, PathEvent, PathReport, Violation};
pub use demo::DemoGenerator;
pub use geometry::P2;
pub use scene::{generate_demo, Scene2d};

/// The `kind` value of a 2D feeding scene file.
pub const KIND: &str = "feeding-2d";

/// Channel names a 2D trajectory must have, in px.
pub const CHANNELS: [&str; 2] = ["x", "y"];

/// What is wrong with a scene file. Every variant names the file; field
/// errors also name the field (`bowls[1].outline`).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{path}: {error}")]
    Io {
        /// The scene file.
        path: String,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The TOML does not parse or does not match the schema (the message has
    /// the line and column).
    #[error("{path}: {message}")]
    Toml {
        /// The scene file.
        path: String,
        /// toml's message, with line and column.
        message: String,
    },
    /// The file is a scene of another kind.
    #[error("{path}: `kind = \"{found}\"`, expected `kind = \"{KIND}\"`")]
    Kind {
        /// The scene file.
        path: String,
        /// The kind found.
        found: String,
    },
    /// A field has a value the world cannot use.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        /// The scene file.
        path: String,
        /// The field, as a TOML path (`table.top`, `bowls[0].outline`).
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// A trajectory whose channels are not the 2D world's `x`, `y`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the feeding-2d scene needs exactly the channels `x`, `y` (px); found {}", fmt_names(.found))]
pub struct ChannelsError {
    /// The channel names found.
    pub found: Vec<String>,
}

fn fmt_names(names: &[String]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    quoted.join(", ")
}

/// The table top: the band `left <= x <= right`, `top <= y <= top + thickness` (px).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Left end (px).
    pub left: f64,
    /// Right end (px).
    pub right: f64,
    /// The top surface (px, y down).
    pub top: f64,
    /// Band thickness (px).
    pub thickness: f64,
}

impl Table {
    /// The band as a closed polygon (px).
    pub fn polygon(&self) -> [P2; 4] {
        let bottom = self.top + self.thickness;
        [
            [self.left, self.top],
            [self.right, self.top],
            [self.right, bottom],
            [self.left, bottom],
        ]
    }
}

/// A bowl: its wall as an open polyline from the left rim, down, along the
/// bottom and up to the right rim (px).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bowl {
    /// Name used in verdict reasons ("left bowl", "right bowl").
    pub name: String,
    /// Wall vertices, left rim first (px).
    pub outline: Vec<P2>,
}

impl Bowl {
    /// What segment `k` of the outline is called in reasons: `left wall`,
    /// `right wall` (steeper than 45 degrees, by side of the bowl's centre) or
    /// `bottom`.
    pub fn part_name(&self, k: usize) -> &'static str {
        let (a, b) = (self.outline[k], self.outline[k + 1]);
        let (dx, dy) = ((b[0] - a[0]).abs(), (b[1] - a[1]).abs());
        if dx >= dy {
            return "bottom";
        }
        let xs = self.outline.iter().map(|p| p[0]);
        let centre =
            (xs.clone().fold(f64::INFINITY, f64::min) + xs.fold(f64::NEG_INFINITY, f64::max)) / 2.0;
        if (a[0] + b[0]) / 2.0 < centre {
            "left wall"
        } else {
            "right wall"
        }
    }
}

/// A named closed polygon (px): the rice or the target.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Name used in reasons ("rice", "target").
    pub name: String,
    /// Vertices (px), in order; the last connects back to the first.
    pub polygon: Vec<P2>,
}

/// The map and what is on it (px, x right, y down, origin top left).
#[derive(Debug, Clone, PartialEq)]
pub struct World2d {
    /// Map width (px).
    pub width: f64,
    /// Map height (px).
    pub height: f64,
    /// Where the spoon starts (px).
    pub start: P2,
    /// The table top.
    pub table: Table,
    /// The bowls (walls).
    pub bowls: Vec<Bowl>,
    /// The region to visit first (inside the right bowl).
    pub rice: Region,
    /// The region to visit afterwards (inside the left bowl).
    pub target: Region,
}

impl World2d {
    /// Checks that the geometry is usable; the error is (field, message).
    fn validate(&self) -> Result<(), (String, String)> {
        let err = |f: &str, m: String| Err((f.to_string(), m));
        let finite = |ps: &[P2]| ps.iter().all(|p| p[0].is_finite() && p[1].is_finite());
        if !(self.width.is_finite() && self.width > 0.0) {
            return err(
                "map.width",
                format!("must be a positive number of px, found {}", self.width),
            );
        }
        if !(self.height.is_finite() && self.height > 0.0) {
            return err(
                "map.height",
                format!("must be a positive number of px, found {}", self.height),
            );
        }
        if !finite(&[self.start]) || !self.on_map(self.start) {
            return err(
                "start",
                format!(
                    "{:?} is not on the {} x {} px map",
                    self.start, self.width, self.height
                ),
            );
        }
        let t = &self.table;
        if !(finite(&self.table.polygon()) && t.right > t.left && t.thickness > 0.0) {
            return err(
                "table",
                "needs finite left < right and thickness > 0 (px)".into(),
            );
        }
        if self.bowls.is_empty() {
            return err("bowls", "at least one bowl is needed".into());
        }
        for (i, b) in self.bowls.iter().enumerate() {
            let f = format!("bowls[{i}].outline");
            if b.outline.len() < 2 || !finite(&b.outline) {
                return err(&f, "needs at least 2 finite points [x, y] (px)".into());
            }
            if b.outline.iter().any(|&p| !self.on_map(p)) {
                return err(&f, "every point must be on the map".into());
            }
            if b.name.trim().is_empty() {
                return err(&format!("bowls[{i}].name"), "must not be empty".into());
            }
        }
        for (f, r) in [
            ("rice.polygon", &self.rice),
            ("target.polygon", &self.target),
        ] {
            if r.polygon.len() < 3 || !finite(&r.polygon) {
                return err(f, "needs at least 3 finite points [x, y] (px)".into());
            }
            if geometry::signed_area(&r.polygon).abs() <= 0.0
                || geometry::self_intersects(&r.polygon)
            {
                return err(f, "must be a simple polygon with a non-zero area".into());
            }
            if r.polygon.iter().any(|&p| !self.on_map(p)) {
                return err(f, "every point must be on the map".into());
            }
        }
        if geometry::in_polygon(self.start, &self.rice.polygon)
            || geometry::in_polygon(self.start, &self.target.polygon)
        {
            return err("start", "must be outside the rice and the target".into());
        }
        Ok(())
    }

    /// Whether `p` is on the map (borders included).
    pub fn on_map(&self, p: P2) -> bool {
        (0.0..=self.width).contains(&p[0]) && (0.0..=self.height).contains(&p[1])
    }

    /// The `x`, `y` columns of a trajectory as points (px).
    pub fn xy(traj: &psps::Trajectory) -> Result<Vec<P2>, ChannelsError> {
        let found = || ChannelsError {
            found: traj.names().to_vec(),
        };
        if traj.dim() != 2 {
            return Err(found());
        }
        let x = traj.channel_by_name("x").ok_or_else(found)?;
        let y = traj.channel_by_name("y").ok_or_else(found)?;
        Ok(x.iter().zip(y).map(|(&x, &y)| [x, y]).collect())
    }
}

#[cfg(test)]
mod tests;
