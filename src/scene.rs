//! `--scene NAME|PATH`: finding the scene file and dispatching on its `kind`.
//!
//! A value that is an existing path is used as is. Otherwise a bare name
//! `NAME` (no `/`, no `.toml`) resolves to `scenes/NAME.toml`, looked up in
//! the current directory, then in the repository this binary was built from
//! (`CARGO_MANIFEST_DIR`), so `psps run --scene feeding-2d` works from
//! anywhere.

use std::path::{Path, PathBuf};

use anyhow::Result;
use psps_sim::feeding2d::{self, Scene2d};

use crate::exit::bad_input;

/// The scene kinds this binary knows, in help order.
pub const KINDS: &[&str] = &[feeding2d::KIND, RICE_SERVING];

/// The `kind` of the Pepper rice-serving scene.
pub const RICE_SERVING: &str = "rice-serving";

/// The default initial delta of the rice-serving task (rad), the paper's.
pub const RICE_SERVING_DELTA0: f64 = 0.1;

/// A loaded scene.
#[derive(Debug, Clone)]
pub enum Scene {
    /// The paper's 2D feeding world.
    Feeding2d(Box<Scene2d>),
    /// The Pepper rice-serving scene (physics in `psps_sim`, being built):
    /// for now only its file and defaults are known here.
    RiceServing {
        /// The scene file.
        path: PathBuf,
        /// Its `delta0` if the file sets one, else [`RICE_SERVING_DELTA0`] (rad).
        delta0: f64,
    },
}

impl Scene {
    /// The default initial delta (px for feeding-2d, rad for rice-serving).
    pub fn delta0(&self) -> f64 {
        match self {
            Scene::Feeding2d(s) => s.delta0,
            Scene::RiceServing { delta0, .. } => *delta0,
        }
    }
}

/// A scene file and the name it goes by in outputs (the file stem).
#[derive(Debug, Clone)]
pub struct Located {
    /// The file.
    pub path: PathBuf,
    /// Its stem (`feeding-2d`), used for the default output folder.
    pub name: String,
}

/// Finds the scene file for a `--scene` value.
pub fn locate(arg: &str) -> Result<Located> {
    let direct = Path::new(arg);
    let name_of = |p: &Path| {
        p.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| arg.to_string())
    };
    if direct.is_file() {
        return Ok(Located {
            path: direct.to_path_buf(),
            name: name_of(direct),
        });
    }
    let bare = !arg.is_empty() && !arg.contains(['/', '\\']) && !arg.ends_with(".toml");
    if !bare {
        return Err(bad_input(format!("--scene {arg}: no such file")));
    }
    let file = format!("{arg}.toml");
    let candidates = [
        PathBuf::from("scenes").join(&file),
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(&file),
    ];
    for c in &candidates {
        if c.is_file() {
            return Ok(Located {
                path: c.clone(),
                name: arg.to_string(),
            });
        }
    }
    let looked: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
    Err(bad_input(format!(
        "--scene {arg}: no scene of that name (looked for {}); give a scene name ({}) or a path to a scene file",
        looked.join(" and "),
        available().join(", ")
    )))
}

/// Scene names found in the repository's `scenes/` (for messages).
fn available() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().map(|s| s.to_string_lossy().into_owned()))?
        })
        .collect();
    names.sort();
    names
}

/// Reads a scene file and parses it according to its `kind`.
pub fn load(loc: &Located) -> Result<Scene> {
    let path = &loc.path;
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| bad_input(format!("{shown}: {e}")))?;
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        bad_input(format!("{shown}: {}", e.to_string().trim_end()))
    })?;
    let kind = match table.get("kind") {
        Some(toml::Value::String(k)) => k.clone(),
        Some(other) => {
            return Err(bad_input(format!(
                "{shown}: `kind` must be a string, one of {}; found {other}",
                quoted(KINDS)
            )))
        }
        None => {
            return Err(bad_input(format!(
                "{shown}: missing the top-level `kind` (one of {})",
                quoted(KINDS)
            )))
        }
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    match kind.as_str() {
        feeding2d::KIND => Ok(Scene::Feeding2d(Box::new(Scene2d::from_toml_str(
            &text, &shown, dir,
        )?))),
        RICE_SERVING => {
            let delta0 = match table.get("delta0") {
                None => RICE_SERVING_DELTA0,
                Some(v) => match v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) {
                    Some(d) if d.is_finite() && d > 0.0 => d,
                    _ => {
                        return Err(bad_input(format!(
                            "{shown}: field `delta0`: must be a positive number of rad, found {v}"
                        )))
                    }
                },
            };
            Ok(Scene::RiceServing {
                path: path.clone(),
                delta0,
            })
        }
        other => Err(bad_input(format!(
            "{shown}: unknown `kind = \"{other}\"`; this build knows {}",
            quoted(KINDS)
        ))),
    }
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}
