//! The 2D geometric oracle: the teacher of the paper's 2D feeding task. It
//! judges a candidate (channels `x`, `y` in px) by the world's geometry
//! ([`World2d::check`]): success iff the path enters the rice, afterwards the
//! target, and never touches the table or a bowl wall nor leaves the map. On
//! failure it reports when (for temporal feedback) and why.

use psps::{Query, Teacher, TeacherError, Verdict};
use psps_sim::feeding2d::{ChannelsError, PathReport, World2d};

/// Measurement keys the oracle puts in [`Verdict::measurements`].
pub mod keys {
    /// Smallest distance from a waypoint to a wall or the table (px; 0 if touched).
    pub const MIN_CLEARANCE_PX: &str = "min_clearance_px";
    /// When the path first entered the rice (s; absent if never).
    pub const RICE_ENTRY_S: &str = "rice_entry_s";
    /// When the path entered the target after the rice (s; absent if never).
    pub const TARGET_ENTRY_S: &str = "target_entry_s";
    /// How many obstacles the path touched (count).
    pub const VIOLATIONS: &str = "violations";
}

/// Judges 2D paths against a [`World2d`]. Deterministic: the seed of
/// [`Teacher::judge_seeded`] is ignored.
#[derive(Debug, Clone)]
pub struct GeometricOracle {
    world: World2d,
}

impl GeometricOracle {
    /// An oracle for `world`.
    pub fn new(world: World2d) -> Self {
        Self { world }
    }

    /// The world it judges in.
    pub fn world(&self) -> &World2d {
        &self.world
    }

    /// The verdict on a trajectory, or why its channels are not `x`, `y`.
    pub fn verdict(&self, traj: &psps::Trajectory) -> Result<Verdict, ChannelsError> {
        Ok(to_verdict(&self.world.check_trajectory(traj)?))
    }
}

/// The verdict a [`PathReport`] amounts to.
pub fn to_verdict(r: &PathReport) -> Verdict {
    let mut v = if r.success {
        Verdict::success()
    } else {
        Verdict::failure(r.reason.clone()).with_failure_times(r.failure_times.clone())
    };
    v.reason = r.reason.clone();
    v = v
        .with_measurement(keys::MIN_CLEARANCE_PX, r.min_clearance)
        .with_measurement(keys::VIOLATIONS, r.violations.len() as f64);
    if let Some(e) = r.rice_entry {
        v = v.with_measurement(keys::RICE_ENTRY_S, e.time);
    }
    if let Some(e) = r.target_entry {
        v = v.with_measurement(keys::TARGET_ENTRY_S, e.time);
    }
    v
}

impl Teacher for GeometricOracle {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        self.verdict(query.candidate)
            .map_err(|e| TeacherError::Failed(e.to_string()))
    }

    fn name(&self) -> String {
        "oracle-2d".into()
    }
}

#[cfg(test)]
mod tests {
    //! Hand-built paths in a hand-built world; the expected times are worked
    //! out by hand from the geometry below.
    use super::*;
    use psps::Trajectory;
    use psps_sim::feeding2d::{Bowl, Region, Table};

    /// A world like the bundled one, with straight walls:
    /// left bowl walls x = 140..160 (left) and 300..320 (right), right bowl
    /// walls 470 -> 490 (left) and 630 -> 650 (right), rims at y = 270,
    /// bottoms at y = 390; table top y = 400.
    fn world() -> World2d {
        World2d {
            width: 800.0,
            height: 500.0,
            start: [70.0, 90.0],
            table: Table {
                left: 20.0,
                right: 780.0,
                top: 400.0,
                thickness: 20.0,
            },
            bowls: vec![
                Bowl {
                    name: "left bowl".into(),
                    outline: vec![
                        [140.0, 270.0],
                        [160.0, 390.0],
                        [300.0, 390.0],
                        [320.0, 270.0],
                    ],
                },
                Bowl {
                    name: "right bowl".into(),
                    outline: vec![
                        [470.0, 270.0],
                        [490.0, 390.0],
                        [630.0, 390.0],
                        [650.0, 270.0],
                    ],
                },
            ],
            rice: Region {
                name: "rice".into(),
                polygon: vec![
                    [500.0, 340.0],
                    [620.0, 340.0],
                    [620.0, 385.0],
                    [500.0, 385.0],
                ],
            },
            target: Region {
                name: "target".into(),
                polygon: vec![
                    [180.0, 340.0],
                    [280.0, 340.0],
                    [280.0, 385.0],
                    [180.0, 385.0],
                ],
            },
        }
    }

    /// A path through `pts` at one waypoint per `dt` s, starting at t = 0.
    fn path(pts: &[[f64; 2]], dt: f64) -> Trajectory {
        let times = (0..pts.len()).map(|i| i as f64 * dt).collect();
        Trajectory::from_columns(
            times,
            vec!["x".into(), "y".into()],
            vec![
                pts.iter().map(|p| p[0]).collect(),
                pts.iter().map(|p| p[1]).collect(),
            ],
            "<test>",
        )
        .unwrap()
    }

    fn judge(t: &Trajectory) -> Verdict {
        let mut o = GeometricOracle::new(world());
        let q = Query {
            iteration: 0,
            delta: 1.0,
            candidate: t,
            demo: t,
        };
        o.judge(&q).unwrap()
    }

    /// Over both bowls, down into the rice, up, left, down into the target.
    const GOOD: [[f64; 2]; 8] = [
        [70.0, 90.0],
        [560.0, 200.0],
        [560.0, 360.0],
        [560.0, 200.0],
        [230.0, 200.0],
        [230.0, 300.0],
        [230.0, 360.0],
        [230.0, 362.0],
    ];

    #[test]
    fn rice_then_target_succeeds() {
        let v = judge(&path(&GOOD, 1.0));
        assert!(v.success, "{}", v.reason);
        assert!(v.failure_times.is_empty());
        // Segment 1 -> 2 goes down x = 560 from y = 200 to 360 in 1 s: the
        // rice top y = 340 is reached 140/160 of the way, t = 1.875 s.
        assert!((v.measurements[keys::RICE_ENTRY_S] - 1.875).abs() < 1e-12);
        // Segment 5 -> 6 goes from y = 300 to 360 in 1 s: y = 340 at t = 5 + 40/60.
        assert!((v.measurements[keys::TARGET_ENTRY_S] - (5.0 + 40.0 / 60.0)).abs() < 1e-12);
        // Nearest wall point to the path: (560, 200) etc. are far; (230, 362)
        // is 28 px above the left bowl's bottom y = 390.
        assert!((v.measurements[keys::MIN_CLEARANCE_PX] - 28.0).abs() < 1e-3);
        assert_eq!(v.measurements[keys::VIOLATIONS], 0.0);
    }

    #[test]
    fn crossing_a_wall_fails_at_the_crossing_time() {
        // Straight right at y = 350 from x = 400 at 100 px/s: the right bowl's
        // left wall runs from (470, 270) to (490, 390), so at y = 350 it is at
        // x = 470 + 20 * 80/120 = 483.33 px, reached at t = 0.8333 s.
        let pts: Vec<[f64; 2]> = (0..=30)
            .map(|i| [400.0 + 10.0 * f64::from(i), 350.0])
            .collect();
        let v = judge(&path(&pts, 0.1));
        assert!(!v.success);
        let expected = (470.0 + 20.0 * 80.0 / 120.0 - 400.0) / 100.0;
        assert!(
            (v.failure_times[0] - expected).abs() < 1e-12,
            "{:?}",
            v.failure_times
        );
        assert!(
            v.reason
                .starts_with("crossed the right bowl's left wall at t = 0.83 s"),
            "{}",
            v.reason
        );
        // It then also crosses the right wall (x = 650 - 20 * 80/120 at y = 350).
        let right = (650.0 - 20.0 * 80.0 / 120.0 - 400.0) / 100.0;
        assert_eq!(v.failure_times.len(), 2);
        assert!((v.failure_times[1] - right).abs() < 1e-12);
        assert_eq!(v.measurements[keys::MIN_CLEARANCE_PX], 0.0);
    }

    #[test]
    fn target_before_rice_fails() {
        // Into the target first, then the rice, and stop there.
        let pts = [
            [70.0, 90.0],
            [230.0, 200.0],
            [230.0, 360.0],
            [230.0, 200.0],
            [560.0, 200.0],
            [560.0, 360.0],
        ];
        let v = judge(&path(&pts, 1.0));
        assert!(!v.success);
        assert!(
            v.reason.contains("but not the target afterwards"),
            "{}",
            v.reason
        );
        assert!(v.measurements.contains_key(keys::RICE_ENTRY_S));
        assert!(!v.measurements.contains_key(keys::TARGET_ENTRY_S));
        // The closest waypoint to the target after the rice entry (t = 4.875 s)
        // is the last one, at t = 5 s.
        assert_eq!(v.failure_times, vec![5.0]);
    }

    #[test]
    fn missing_the_rice_fails_at_the_closest_approach() {
        // Dips into the right bowl to y = 320 only (rice top y = 340).
        let mut pts = GOOD;
        pts[2] = [560.0, 320.0];
        let v = judge(&path(&pts, 1.0));
        assert!(!v.success);
        assert!(
            v.reason
                .starts_with("never entered the rice (closest 20.0 px at t = 2.00 s)"),
            "{}",
            v.reason
        );
        assert_eq!(v.failure_times, vec![2.0]);
    }

    #[test]
    fn table_and_map_border() {
        // Down through the gap between the bowls into the table top (y = 400)
        // at 100 px/s from y = 300: t = 1 s.
        let pts: Vec<[f64; 2]> = (0..=20)
            .map(|i| [400.0, 300.0 + 10.0 * f64::from(i)])
            .collect();
        let v = judge(&path(&pts, 0.1));
        assert!(!v.success);
        assert!(
            v.reason.starts_with("hit the table at t = 1.00 s"),
            "{}",
            v.reason
        );
        assert!((v.failure_times[0] - 1.0).abs() < 1e-12);
        // Up and off the top of the map: y = 0 from y = 30 at 100 px/s, t = 0.3 s.
        let pts: Vec<[f64; 2]> = (0..=6)
            .map(|i| [400.0, 30.0 - 10.0 * f64::from(i)])
            .collect();
        let v = judge(&path(&pts, 0.1));
        assert!(
            v.reason.starts_with("left the map at t = 0.30 s"),
            "{}",
            v.reason
        );
        assert!((v.failure_times[0] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn wrong_channels_are_an_error_not_a_verdict() {
        let t = Trajectory::from_columns(
            vec![0.0, 1.0, 2.0, 3.0],
            vec!["a".into(), "b".into()],
            vec![vec![0.0; 4], vec![0.0; 4]],
            "<test>",
        )
        .unwrap();
        let mut o = GeometricOracle::new(world());
        let q = Query {
            iteration: 0,
            delta: 1.0,
            candidate: &t,
            demo: &t,
        };
        let e = o.judge(&q).unwrap_err();
        assert!(
            e.to_string()
                .contains("needs exactly the channels `x`, `y`"),
            "{e}"
        );
        assert!(e.to_string().contains("`a`, `b`"), "{e}");
    }
}
