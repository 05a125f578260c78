//! [`Prechecker`]: the pre-check set up once for a robot, a scene and a
//! demonstration, then run on many trajectories; [`precheck`] for one.

use std::time::Instant;

use psps::Trajectory;
use psps_sim::rice::geometry::SceneGeometry;
use psps_sim::robot::RobotModel;

use super::bodies::EnvGroup;
use super::error::PrecheckError;
use super::joints::{self, Channel};
use super::limits::{PrecheckLimits, CLEARANCE_HORIZON};
use super::report::{Check, CheckResult, ExcludedPair, PoseClearances, PrecheckReport};
use super::sampling::Collider;

/// The set-up pre-check: robot bodies, scene pieces, excluded pairs and the
/// demo's spoon path. Build once, check many trajectories.
pub struct Prechecker {
    collider: Collider,
    limits: PrecheckLimits,
    demo: Trajectory,
    demo_channels: Vec<Channel>,
}

impl Prechecker {
    /// Sets up the pre-check for a robot holding the scene's spoon, the
    /// scene's static geometry and the demonstration (the reference for the
    /// tip deviation; its first waypoint decides which pairs of robot bodies
    /// already touch).
    pub fn new(
        model: &RobotModel,
        geometry: &SceneGeometry,
        demo: &Trajectory,
        limits: &PrecheckLimits,
    ) -> Result<Self, PrecheckError> {
        limits.validate()?;
        let mut collider = Collider::new(model, geometry)?;
        let demo_channels = joints::channels(&collider.model, &collider.bodies, demo, "demo")?;
        collider.exclude_pairs(demo, &demo_channels)?;
        Ok(Prechecker {
            collider,
            limits: limits.clone(),
            demo: demo.clone(),
            demo_channels,
        })
    }

    /// The limits in use.
    pub fn limits(&self) -> &PrecheckLimits {
        &self.limits
    }

    /// The demonstration.
    pub fn demo(&self) -> &Trajectory {
        &self.demo
    }

    /// The pairs of robot bodies the self-collision check skips.
    pub fn excluded_pairs(&self) -> Vec<ExcludedPair> {
        self.collider.excluded_pairs()
    }

    /// Channels of a trajectory, with their levers.
    fn channels(&self, traj: &Trajectory, label: &str) -> Result<Vec<Channel>, PrecheckError> {
        joints::channels(&self.collider.model, &self.collider.bodies, traj, label)
    }

    /// Pre-checks a trajectory (every check, full report).
    pub fn check(&self, candidate: &Trajectory) -> Result<PrecheckReport, PrecheckError> {
        self.run(candidate, false)
    }

    /// Only whether the trajectory is safe (stops at the first failure).
    pub fn is_safe(&self, candidate: &Trajectory) -> Result<(bool, Vec<Check>), PrecheckError> {
        let r = self.run(candidate, true)?;
        Ok((r.safe, r.failed()))
    }

    /// Signed clearances (m) of one pose (channel values in the order of
    /// `names`; other joints at the stand posture), without any motion: the
    /// least self-collision distance, the least distance to the table/floor
    /// and to the bowls, each capped at [`CLEARANCE_HORIZON`], over the same
    /// pairs as [`Self::check`]. For tests and for checking single waypoints.
    pub fn pose_clearances(
        &self,
        names: &[String],
        values: &[f64],
    ) -> Result<PoseClearances, PrecheckError> {
        let traj = Trajectory::from_columns(
            vec![0.0, 1.0, 2.0, 3.0],
            names.to_vec(),
            values.iter().map(|&v| vec![v; 4]).collect(),
            "pose",
        )
        .map_err(|e| PrecheckError::Candidate {
            delta: f64::NAN,
            message: e.to_string(),
        })?;
        let chans = self.channels(&traj, "pose")?;
        let col = &self.collider;
        let mut q = col.base.clone();
        for (c, &v) in chans.iter().zip(values) {
            q[c.joint] = v;
        }
        let moving = col.moving_bodies(&chans);
        let poses = col.model.fk_slice(&q)?;
        let world = col.world_pieces(poses.as_slice());
        let pairs = col.self_pairs(&moving);
        let mut out = PoseClearances {
            self_collision: CLEARANCE_HORIZON,
            table: CLEARANCE_HORIZON,
            bowls: CLEARANCE_HORIZON,
        };
        for &(a, b) in &pairs {
            out.self_collision =
                out.self_collision
                    .min(col.body_distance(&world, a, b, CLEARANCE_HORIZON));
        }
        for (bi, _) in moving.iter().enumerate().filter(|(_, &m)| m) {
            for e in &col.env {
                let d = col.env_distance(&world, bi, e, CLEARANCE_HORIZON);
                match e.group {
                    EnvGroup::Table | EnvGroup::Floor => out.table = out.table.min(d),
                    _ => out.bowls = out.bowls.min(d),
                }
            }
        }
        Ok(out)
    }

    fn run(&self, traj: &Trajectory, stop_early: bool) -> Result<PrecheckReport, PrecheckError> {
        let start = Instant::now();
        let chans = self.channels(traj, "candidate")?;
        let mut checks: Vec<CheckResult> = joints::joint_checks(&chans, &self.limits)
            .into_iter()
            .collect();
        let joints_ok = checks.iter().all(|c| c.passed);
        let times = traj.times();
        let t0 = times[0];
        let t1 = times[times.len() - 1];
        let sampled = self.collider.sampled_checks(
            times,
            &chans,
            &self.demo_channels,
            &self.limits,
            stop_early,
            joints_ok,
        )?;
        checks.extend(sampled.checks);
        let safe = !sampled.capped && !sampled.failed_early && checks.iter().all(|c| c.passed);
        Ok(PrecheckReport {
            safe,
            candidate_id: traj.content_hash(),
            checks,
            channels: traj.names().to_vec(),
            waypoints: traj.len(),
            span_s: [t0, t1],
            samples: sampled.samples,
            max_point_step_m: sampled.step,
            thinnest_shape_m: self.collider.thinnest,
            sampling_capped: sampled.capped,
            excluded_pairs: self.excluded_pairs(),
            limits: self.limits.clone(),
            elapsed_s: start.elapsed().as_secs_f64(),
        })
    }
}

/// Pre-checks `candidate` for `robot` holding the scene's spoon among the
/// scene's static `geometry`, with `demo` as the reference (tip deviation,
/// pairs touching at its start). For one check; build a [`Prechecker`] to
/// check many trajectories.
pub fn precheck(
    robot: &RobotModel,
    geometry: &SceneGeometry,
    candidate: &Trajectory,
    demo: &Trajectory,
    limits: &PrecheckLimits,
) -> Result<PrecheckReport, PrecheckError> {
    Prechecker::new(robot, geometry, demo, limits)?.check(candidate)
}
