//! The geometric judgement of a 2D path: the path is the polyline through its
//! waypoints, traversed at the waypoints' times (linear in time along each
//! segment). It succeeds iff it enters the rice, afterwards enters the target,
//! and never touches the table or a bowl wall nor leaves the map.

use parry2d::math::Vector;
use parry2d::query::PointQuery;
use parry2d::shape::Polyline;

use super::geometry::{self, lerp, P2};
use super::{ChannelsError, World2d};

/// Something the path must not touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Obstacle {
    /// Segment `segment` of bowl `bowl`'s outline.
    Wall {
        /// Index into [`World2d::bowls`].
        bowl: usize,
        /// Index of the outline segment (from vertex `segment` to `segment + 1`).
        segment: usize,
    },
    /// The table top band.
    Table,
    /// The map's border (the path left the image).
    MapBorder,
}

/// The first contact of the path with one obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// When (s, on the path's clock).
    pub time: f64,
    /// Where (px).
    pub point: P2,
    /// What was hit.
    pub obstacle: Obstacle,
    /// Human-readable, e.g. "crossed the right bowl's left wall".
    pub what: String,
}

/// A moment of the path: when (s) and where (px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathEvent {
    /// Time (s).
    pub time: f64,
    /// Position (px).
    pub point: P2,
}

/// Everything the checker found about a path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathReport {
    /// Entered the rice, then the target, with no violation.
    pub success: bool,
    /// The first entry into the rice.
    pub rice_entry: Option<PathEvent>,
    /// The first entry into the target at or after the rice entry.
    pub target_entry: Option<PathEvent>,
    /// The first contact with each obstacle that was touched, earliest first.
    pub violations: Vec<Violation>,
    /// Smallest distance (px) from a waypoint to a bowl wall or the table
    /// (0 if touched; computed with parry2d in f32).
    pub min_clearance: f64,
    /// One line: why it failed, or what it did.
    pub reason: String,
    /// Times (s) to point temporal feedback at: the violations' times, or,
    /// when a region was missed, the time of the closest approach to it.
    pub failure_times: Vec<f64>,
}

impl World2d {
    /// Judges a trajectory with channels `x`, `y` (px).
    pub fn check_trajectory(&self, traj: &psps::Trajectory) -> Result<PathReport, ChannelsError> {
        let pts = Self::xy(traj)?;
        Ok(self.check(traj.times(), &pts))
    }

    /// Describes an obstacle for reasons ("the right bowl's left wall").
    pub fn obstacle_name(&self, o: Obstacle) -> String {
        match o {
            Obstacle::Wall { bowl, segment } => {
                let b = &self.bowls[bowl];
                format!("the {}'s {}", b.name, b.part_name(segment))
            }
            Obstacle::Table => "the table".into(),
            Obstacle::MapBorder => "the map's border".into(),
        }
    }

    /// Judges the path through `points` (px) at `times` (s). `times` and
    /// `points` have the same length (at least 1).
    pub fn check(&self, times: &[f64], points: &[P2]) -> PathReport {
        let n = points.len().min(times.len());
        let at = |k: usize, u: f64| PathEvent {
            time: if k + 1 < n {
                times[k] + u * (times[k + 1] - times[k])
            } else {
                times[k]
            },
            point: if k + 1 < n {
                lerp(points[k], points[k + 1], u)
            } else {
                points[k]
            },
        };
        // Segment k runs from point k to point k+1; a one-point path is a
        // zero-length segment.
        let seg = |k: usize| (points[k], points[(k + 1).min(n - 1)]);
        let nseg = n.saturating_sub(1).max(1);

        let mut violations: Vec<Violation> = Vec::new();
        let mut seen: Vec<Obstacle> = Vec::new();
        let table = self.table.polygon();
        for k in 0..nseg {
            let (a, b) = seg(k);
            let mut hits: Vec<(f64, Obstacle)> = Vec::new();
            if let Some(u) = geometry::first_outside_rect(a, b, self.width, self.height) {
                hits.push((u, Obstacle::MapBorder));
            }
            if let Some(u) = geometry::first_inside(a, b, 0.0, &table) {
                hits.push((u, Obstacle::Table));
            }
            for (bi, bowl) in self.bowls.iter().enumerate() {
                for s in 0..bowl.outline.len() - 1 {
                    if let Some(u) =
                        geometry::segment_hit(a, b, bowl.outline[s], bowl.outline[s + 1])
                    {
                        hits.push((
                            u,
                            Obstacle::Wall {
                                bowl: bi,
                                segment: s,
                            },
                        ));
                    }
                }
            }
            hits.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            for (u, o) in hits {
                if seen.contains(&o) {
                    continue;
                }
                seen.push(o);
                let e = at(k, u);
                let what = match o {
                    Obstacle::MapBorder => "left the map".to_string(),
                    Obstacle::Table => "hit the table".to_string(),
                    Obstacle::Wall { .. } => format!("crossed {}", self.obstacle_name(o)),
                };
                violations.push(Violation {
                    time: e.time,
                    point: e.point,
                    obstacle: o,
                    what,
                });
            }
        }
        violations.sort_by(|x, y| x.time.total_cmp(&y.time));

        let first_in = |poly: &[P2], from: (usize, f64)| -> Option<(usize, f64)> {
            (from.0..nseg).find_map(|k| {
                let (a, b) = seg(k);
                let lo = if k == from.0 { from.1 } else { 0.0 };
                geometry::first_inside(a, b, lo, poly).map(|u| (k, u))
            })
        };
        let rice_at = first_in(&self.rice.polygon, (0, 0.0));
        let target_at = rice_at.and_then(|r| first_in(&self.target.polygon, r));
        let rice_entry = rice_at.map(|(k, u)| at(k, u));
        let target_entry = target_at.map(|(k, u)| at(k, u));

        let min_clearance = if violations.is_empty() {
            self.min_clearance(&points[..n])
        } else {
            0.0
        };
        let success = violations.is_empty() && rice_entry.is_some() && target_entry.is_some();

        let closest = |poly: &[P2], from: usize| -> (f64, f64) {
            (from..n)
                .map(|i| (distance_to_polygon(points[i], poly), times[i]))
                .fold((f64::INFINITY, times[n - 1]), |best, c| {
                    if c.0 < best.0 {
                        c
                    } else {
                        best
                    }
                })
        };
        let (reason, failure_times) = if let Some(v) = violations.first() {
            (
                format!(
                    "{} at t = {:.2} s ({:.1}, {:.1}) px",
                    v.what, v.time, v.point[0], v.point[1]
                ),
                violations.iter().map(|v| v.time).collect(),
            )
        } else if let Some(r) = rice_entry {
            if let Some(te) = target_entry {
                (
                    format!(
                        "entered the {} at t = {:.2} s and the {} at t = {:.2} s; min clearance {:.1} px",
                        self.rice.name, r.time, self.target.name, te.time, min_clearance
                    ),
                    Vec::new(),
                )
            } else {
                let from = times.partition_point(|&t| t < r.time).min(n - 1);
                let (d, t) = closest(&self.target.polygon, from);
                (
                    format!(
                        "entered the {} at t = {:.2} s but not the {} afterwards (closest {:.1} px at t = {:.2} s)",
                        self.rice.name, r.time, self.target.name, d, t
                    ),
                    vec![t],
                )
            }
        } else {
            let (d, t) = closest(&self.rice.polygon, 0);
            (
                format!(
                    "never entered the {} (closest {:.1} px at t = {:.2} s)",
                    self.rice.name, d, t
                ),
                vec![t],
            )
        };
        PathReport {
            success,
            rice_entry,
            target_entry,
            violations,
            min_clearance,
            reason,
            failure_times,
        }
    }

    /// Smallest distance (px) from any of `points` to a bowl wall or the table.
    fn min_clearance(&self, points: &[P2]) -> f64 {
        let v = |p: P2| Vector::new(p[0] as f32, p[1] as f32);
        let mut lines: Vec<Polyline> = self
            .bowls
            .iter()
            .map(|b| Polyline::new(b.outline.iter().map(|&p| v(p)).collect(), None))
            .collect();
        let t = self.table.polygon();
        lines.push(Polyline::new(
            t.iter()
                .chain(std::iter::once(&t[0]))
                .map(|&p| v(p))
                .collect(),
            None,
        ));
        let table = self.table.polygon();
        points
            .iter()
            .map(|&p| {
                if geometry::in_polygon(p, &table) {
                    return 0.0;
                }
                lines
                    .iter()
                    .map(|l| f64::from(l.distance_to_local_point(v(p), false)))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// Distance (px) from `p` to a polygon (0 inside).
fn distance_to_polygon(p: P2, poly: &[P2]) -> f64 {
    if geometry::in_polygon(p, poly) {
        return 0.0;
    }
    let n = poly.len();
    (0..n)
        .map(|i| geometry::point_segment_distance(p, poly[i], poly[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}
