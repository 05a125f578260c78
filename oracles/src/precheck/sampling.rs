//! The sampled checks: poses along the trajectory dense enough that no
//! point moves more than a step between two of them, and at each the
//! collisions of the moving bodies, the spoon bowl's speed and its distance
//! from the demo's.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Point3, Vector3};
use psps::Trajectory;
use psps_sim::rice::geometry::SceneGeometry;
use psps_sim::robot::{stand_posture, JointKind, RobotModel, SPOON_BOWL};

use super::bodies::{self, Body, EnvGroup, EnvPiece};
use super::error::PrecheckError;
use super::joints::Channel;
use super::limits::{PrecheckLimits, CLEARANCE_HORIZON};
use super::report::{empty_result, Check, CheckResult, ExcludedPair, Violation};
use super::spline;

/// Most samples in one interval between waypoints; beyond it the
/// between-samples guarantee does not hold and the report says so
/// ([`super::PrecheckReport::sampling_capped`], which makes it unsafe).
const MAX_SAMPLES_PER_INTERVAL: usize = 20_000;

/// A joint on the path to the spoon bowl, and the channel that drives it.
struct TipJoint {
    joint: usize,
    channel: usize,
    gain: f64,
}

/// Best value of one item (pair or joint) seen so far.
#[derive(Clone, Copy)]
struct Acc {
    value: f64,
    t: f64,
}

/// The robot's collision bodies (with the spoon), the scene's static pieces
/// and the pairs of robot bodies the self-collision check skips: what the
/// sampled checks pose and measure.
pub(super) struct Collider {
    pub(super) model: RobotModel,
    /// Joint positions of the stand posture (every joint not driven).
    pub(super) base: Vec<f64>,
    pub(super) bodies: Vec<Body>,
    pub(super) env: Vec<EnvPiece>,
    /// Self pairs (i < j) skipped, with the reason.
    excluded: BTreeMap<(usize, usize), &'static str>,
    bowl_link: usize,
    /// The thinnest shape (m).
    pub(super) thinnest: f64,
}

/// The outcome of the sampled checks.
pub(super) struct Sampled {
    /// Self collision, table, bowls, tip deviation, tip speed (in
    /// [`Check::ALL`] order).
    pub(super) checks: Vec<CheckResult>,
    /// Number of poses sampled.
    pub(super) samples: usize,
    /// Bound on the motion of any point between two samples (m).
    pub(super) step: f64,
    /// Whether an interval needed more than the sample cap.
    pub(super) capped: bool,
    /// Whether the sampling stopped at the first failure.
    pub(super) failed_early: bool,
}

impl Collider {
    /// The bodies of a robot holding the scene's spoon, and the scene's
    /// static pieces; no pair excluded yet ([`Self::exclude_pairs`]).
    pub(super) fn new(model: &RobotModel, geometry: &SceneGeometry) -> Result<Self, PrecheckError> {
        let no_frame = |frame: &str| PrecheckError::NoSpoonFrame {
            robot: model.name().to_string(),
            file: model.source_name().to_string(),
            frame: frame.to_string(),
        };
        let bowl_link = model
            .link_index(SPOON_BOWL)
            .ok_or_else(|| no_frame(SPOON_BOWL))?;
        let bodies = bodies::robot_bodies(model, geometry)
            .map_err(|message| PrecheckError::Mesh { message })?
            .ok_or_else(|| no_frame(psps_sim::robot::SPOON_MOUNT))?;
        let env = bodies::env_pieces(geometry);
        let thinnest = bodies
            .iter()
            .flat_map(|b| b.pieces.iter().map(|p| p.thickness))
            .chain(env.iter().map(|p| p.thickness))
            .fold(f64::INFINITY, f64::min);
        let base = model.positions_from_map(&stand_posture())?;
        Ok(Collider {
            model: model.clone(),
            base,
            bodies,
            env,
            excluded: BTreeMap::new(),
            bowl_link,
            thinnest,
        })
    }

    /// Excludes the adjacent pairs and the pairs touching at the first
    /// waypoint of the demo (whose channels are `demo_channels`).
    pub(super) fn exclude_pairs(
        &mut self,
        demo: &Trajectory,
        demo_channels: &[Channel],
    ) -> Result<(), PrecheckError> {
        // adjacency
        let n = self.bodies.len();
        for a in 0..n {
            for b in a + 1..n {
                if self.adjacent(a, b) {
                    self.excluded.insert((a, b), "adjacent");
                }
            }
        }
        // touching at the demo's first waypoint
        let mut q = self.base.clone();
        for c in demo_channels {
            q[c.joint] = demo.channel_by_name(&c.name).map(|v| v[0]).unwrap_or(0.0);
        }
        let poses = self.model.fk_slice(&q)?;
        let world = self.world_pieces(poses.as_slice());
        for a in 0..n {
            for b in a + 1..n {
                if self.excluded.contains_key(&(a, b)) {
                    continue;
                }
                if self.body_distance(&world, a, b, 0.01) <= 0.0 {
                    self.excluded.insert((a, b), "touching at the demo's start");
                }
            }
        }
        Ok(())
    }

    /// The pairs of robot bodies the self-collision check skips.
    pub(super) fn excluded_pairs(&self) -> Vec<ExcludedPair> {
        self.excluded
            .iter()
            .map(|(&(a, b), r)| ExcludedPair {
                a: self.bodies[a].name.clone(),
                b: self.bodies[b].name.clone(),
                reason: r.to_string(),
            })
            .collect()
    }

    fn adjacent(&self, a: usize, b: usize) -> bool {
        let direct = |x: usize, y: usize| self.bodies[x].parent == Some(y);
        if direct(a, b) || direct(b, a) {
            return true;
        }
        // x -> m -> y with m of zero length toward x (two joints at one point)
        let through = |x: usize, y: usize| match self.bodies[x].parent {
            Some(m) if self.bodies[m].parent == Some(y) => {
                bodies::chain_length(&self.model, self.bodies[m].link, self.bodies[x].link)
                    .is_some_and(|l| l < 1e-9)
            }
            _ => false,
        };
        through(a, b) || through(b, a)
    }

    /// World pose (f32) and centre of every piece of every body.
    pub(super) fn world_pieces(
        &self,
        poses: &[Isometry3<f64>],
    ) -> Vec<Vec<(parry3d::math::Pose, Point3<f64>)>> {
        self.bodies
            .iter()
            .map(|b| {
                let lp = &poses[b.link];
                b.pieces
                    .iter()
                    .map(|p| {
                        let iso = lp * p.local;
                        (
                            psps_sim::convert::pose(&iso),
                            Point3::from(iso.translation.vector),
                        )
                    })
                    .collect()
            })
            .collect()
    }

    /// Least signed distance between two bodies (m), capped at
    /// `horizon` (returned when farther).
    pub(super) fn body_distance(
        &self,
        world: &[Vec<(parry3d::math::Pose, Point3<f64>)>],
        a: usize,
        b: usize,
        horizon: f64,
    ) -> f64 {
        let mut best = horizon;
        for (pa, wa) in self.bodies[a].pieces.iter().zip(&world[a]) {
            for (pb, wb) in self.bodies[b].pieces.iter().zip(&world[b]) {
                let gap = (wa.1 - wb.1).norm() - pa.radius - pb.radius;
                if gap >= best {
                    continue;
                }
                if let Ok(Some(c)) = parry3d::query::contact(
                    &wa.0,
                    &*pa.shape,
                    &wb.0,
                    &*pb.shape,
                    best.max(0.0) as f32,
                ) {
                    best = best.min(c.dist as f64);
                }
            }
        }
        best
    }

    pub(super) fn env_distance(
        &self,
        world: &[Vec<(parry3d::math::Pose, Point3<f64>)>],
        bi: usize,
        e: &EnvPiece,
        horizon: f64,
    ) -> f64 {
        let mut best = horizon;
        for (p, w) in self.bodies[bi].pieces.iter().zip(&world[bi]) {
            let gap = (w.1 - e.center).norm() - p.radius - e.radius;
            if gap >= best {
                continue;
            }
            if let Ok(Some(c)) =
                parry3d::query::contact(&w.0, &*p.shape, &e.pose, &*e.shape, best.max(0.0) as f32)
            {
                best = best.min(c.dist as f64);
            }
        }
        best
    }

    pub(super) fn moving_bodies(&self, chans: &[Channel]) -> Vec<bool> {
        let m = &self.model;
        let mut driven_children: Vec<usize> = Vec::new();
        for c in chans {
            let j = &m.joints()[c.joint];
            driven_children.push(m.link_index(&j.child).expect("child exists"));
            for mj in m.joints() {
                if mj.mimic.as_ref().is_some_and(|mm| mm.joint == c.name) {
                    driven_children.push(m.link_index(&mj.child).expect("child exists"));
                }
            }
        }
        self.bodies
            .iter()
            .map(|b| {
                driven_children
                    .iter()
                    .any(|&ch| bodies::is_ancestor_or_self(m, ch, b.link))
            })
            .collect()
    }

    pub(super) fn self_pairs(&self, moving: &[bool]) -> Vec<(usize, usize)> {
        let n = self.bodies.len();
        let mut v = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                if (moving[a] || moving[b]) && !self.excluded.contains_key(&(a, b)) {
                    v.push((a, b));
                }
            }
        }
        v
    }

    fn tip_joints(&self, chans: &[Channel]) -> Vec<TipJoint> {
        let m = &self.model;
        let mut v = Vec::new();
        for (ci, c) in chans.iter().enumerate() {
            let mut push = |ji: usize, gain: f64| {
                let child = m.link_index(&m.joints()[ji].child).expect("child exists");
                if bodies::is_ancestor_or_self(m, child, self.bowl_link) {
                    v.push(TipJoint {
                        joint: ji,
                        channel: ci,
                        gain,
                    });
                }
            };
            push(c.joint, 1.0);
            for (mi, mj) in m.joints().iter().enumerate() {
                if let Some(mm) = &mj.mimic {
                    if mm.joint == c.name {
                        push(mi, mm.multiplier);
                    }
                }
            }
        }
        v
    }

    /// The sampled checks of the trajectory whose waypoint times are `times`
    /// and whose channels are `chans`, against the demo's (`demo_channels`);
    /// with `stop_early`, the sampling stops at the first failure (at once
    /// when `joints_ok` is false).
    pub(super) fn sampled_checks(
        &self,
        times: &[f64],
        chans: &[Channel],
        demo_channels: &[Channel],
        limits: &PrecheckLimits,
        stop_early: bool,
        joints_ok: bool,
    ) -> Result<Sampled, PrecheckError> {
        let mut checks = Vec::new();
        let t0 = times[0];
        let step = limits.step_fraction * self.thinnest;
        let moving = self.moving_bodies(chans);
        let pairs = self.self_pairs(&moving);
        let moving_idx: Vec<usize> = (0..self.bodies.len()).filter(|&b| moving[b]).collect();
        let tip = self.tip_joints(chans);

        let mut self_acc: BTreeMap<(usize, usize), Acc> = BTreeMap::new();
        let mut env_acc: BTreeMap<(usize, EnvGroup), Acc> = BTreeMap::new();
        let mut dev = Acc { value: 0.0, t: t0 };
        let mut speed = Acc { value: 0.0, t: t0 };
        let mut samples = 0usize;
        let mut capped = false;
        let min_self = -limits.max_self_penetration;
        let min_env = -limits.max_penetration;
        let max_dev = limits.max_tip_deviation_cm / 100.0;
        let mut failed_early = stop_early && !joints_ok;

        let mut q = self.base.clone();
        let mut qd = self.base.clone();
        let mut qdot = vec![0.0; chans.len()];
        let mut scratch = Vec::new();
        let mut world = Vec::new();
        let dt_rate = 1.0 / limits.sample_rate_hz;
        'outer: for i in 0..times.len() - 1 {
            if failed_early {
                break;
            }
            let h = times[i + 1] - times[i];
            let bound: f64 = chans
                .iter()
                .map(|c| spline::max_abs_deriv(&c.spline, i, &mut scratch) * c.lever)
                .sum();
            let mut k = (h / dt_rate).ceil().max(1.0);
            if bound > 0.0 {
                k = k.max((h * bound / step).ceil());
            }
            let mut k = k as usize;
            if k > MAX_SAMPLES_PER_INTERVAL {
                k = MAX_SAMPLES_PER_INTERVAL;
                capped = true;
            }
            let last = i == times.len() - 2;
            let count = if last { k + 1 } else { k };
            for s in 0..count {
                let t = times[i] + h * s as f64 / k as f64;
                samples += 1;
                for (ci, c) in chans.iter().enumerate() {
                    q[c.joint] = c.spline.eval(t);
                    qdot[ci] = c.spline.deriv(t);
                }
                let poses = self.model.fk_slice(&q)?;
                let p = poses.as_slice();
                // tip speed
                let tipp = p[self.bowl_link].translation.vector;
                let mut v = Vector3::zeros();
                for tj in &tip {
                    let jt = &self.model.joints()[tj.joint];
                    let child = self.model.link_index(&jt.child).expect("child exists");
                    let fr = &p[child];
                    let axis = fr.rotation * jt.axis.into_inner();
                    let rate = tj.gain * qdot[tj.channel];
                    v += match jt.kind {
                        JointKind::Prismatic => axis * rate,
                        _ => axis.cross(&(tipp - fr.translation.vector)) * rate,
                    };
                }
                let sp = v.norm();
                if sp > speed.value {
                    speed = Acc { value: sp, t };
                }
                // tip deviation
                for c in demo_channels {
                    qd[c.joint] = c.spline.eval(t);
                }
                let dposes = self.model.fk_slice(&qd)?;
                let dtip = dposes.by_index(self.bowl_link).translation.vector;
                let d = (tipp - dtip).norm();
                if d > dev.value {
                    dev = Acc { value: d, t };
                }
                // collisions
                world = self.world_pieces_into(p, &moving, world, samples == 1);
                for &(a, b) in &pairs {
                    let dist = self.body_distance(&world, a, b, CLEARANCE_HORIZON);
                    let e = self_acc.entry((a, b)).or_insert(Acc {
                        value: CLEARANCE_HORIZON,
                        t,
                    });
                    if dist < e.value {
                        *e = Acc { value: dist, t };
                    }
                }
                for &bi in &moving_idx {
                    for ep in &self.env {
                        let dist = self.env_distance(&world, bi, ep, CLEARANCE_HORIZON);
                        let e = env_acc.entry((bi, ep.group)).or_insert(Acc {
                            value: CLEARANCE_HORIZON,
                            t,
                        });
                        if dist < e.value {
                            *e = Acc { value: dist, t };
                        }
                    }
                }
                if stop_early {
                    let bad = sp > limits.max_tip_speed
                        || d > max_dev
                        || self_acc.values().any(|a| a.value < min_self)
                        || env_acc.values().any(|a| a.value < min_env);
                    if bad {
                        failed_early = true;
                        break 'outer;
                    }
                }
            }
        }

        // self collision
        let name = |b: usize| self.bodies[b].name.as_str();
        let horizon_note = |v: f64| {
            if v >= CLEARANCE_HORIZON {
                format!(" (>= {CLEARANCE_HORIZON} m: nothing nearer)")
            } else {
                String::new()
            }
        };
        {
            let mut viol: Vec<Violation> = self_acc
                .iter()
                .filter(|(_, a)| a.value < min_self)
                .map(|(&(a, b), acc)| Violation {
                    what: format!("{} vs {}", name(a), name(b)),
                    worst: acc.value,
                    at_s: acc.t,
                })
                .collect();
            viol.sort_by(|a, b| a.worst.total_cmp(&b.worst));
            let w = self_acc
                .iter()
                .min_by(|a, b| a.1.value.total_cmp(&b.1.value));
            checks.push(match w {
                Some((&(a, b), acc)) => CheckResult {
                    check: Check::SelfCollision,
                    passed: viol.is_empty(),
                    worst: acc.value,
                    at_s: acc.t,
                    limit: min_self,
                    comparison: ">=",
                    unit: "m",
                    what: format!(
                        "clearance {} vs {}{}",
                        name(a),
                        name(b),
                        horizon_note(acc.value)
                    ),
                    violations: viol,
                },
                None => empty_result(Check::SelfCollision, "m", ">=", min_self, t0),
            });
        }
        for (check, groups) in [
            (Check::Table, [EnvGroup::Table, EnvGroup::Floor]),
            (Check::Bowls, [EnvGroup::Source, EnvGroup::Target]),
        ] {
            let items: Vec<(&(usize, EnvGroup), &Acc)> = env_acc
                .iter()
                .filter(|(k, _)| groups.contains(&k.1))
                .collect();
            let mut viol: Vec<Violation> = items
                .iter()
                .filter(|(_, a)| a.value < min_env)
                .map(|(k, acc)| Violation {
                    what: format!("{} vs {}", name(k.0), k.1.name()),
                    worst: acc.value,
                    at_s: acc.t,
                })
                .collect();
            viol.sort_by(|a, b| a.worst.total_cmp(&b.worst));
            let w = items.iter().min_by(|a, b| a.1.value.total_cmp(&b.1.value));
            checks.push(match w {
                Some((k, acc)) => CheckResult {
                    check,
                    passed: viol.is_empty(),
                    worst: acc.value,
                    at_s: acc.t,
                    limit: min_env,
                    comparison: ">=",
                    unit: "m",
                    what: format!(
                        "clearance {} vs {}{}",
                        name(k.0),
                        k.1.name(),
                        horizon_note(acc.value)
                    ),
                    violations: viol,
                },
                None => empty_result(check, "m", ">=", min_env, t0),
            });
        }
        let dev_cm = dev.value * 100.0;
        checks.push(CheckResult {
            check: Check::TipDeviation,
            passed: dev_cm <= limits.max_tip_deviation_cm,
            worst: dev_cm,
            at_s: dev.t,
            limit: limits.max_tip_deviation_cm,
            comparison: "<=",
            unit: "cm",
            what: "spoon bowl centre vs the demo's at the same time".into(),
            violations: Vec::new(),
        });
        checks.push(CheckResult {
            check: Check::TipSpeed,
            passed: speed.value <= limits.max_tip_speed,
            worst: speed.value,
            at_s: speed.t,
            limit: limits.max_tip_speed,
            comparison: "<=",
            unit: "m/s",
            what: "spoon bowl centre".into(),
            violations: Vec::new(),
        });
        Ok(Sampled {
            checks,
            samples,
            step,
            capped,
            failed_early,
        })
    }

    /// Recomputes the world pieces of the moving bodies (all on the first call).
    pub(super) fn world_pieces_into(
        &self,
        poses: &[Isometry3<f64>],
        moving: &[bool],
        mut world: Vec<Vec<(parry3d::math::Pose, Point3<f64>)>>,
        first: bool,
    ) -> Vec<Vec<(parry3d::math::Pose, Point3<f64>)>> {
        if first || world.len() != self.bodies.len() {
            return self.world_pieces(poses);
        }
        for (bi, b) in self.bodies.iter().enumerate() {
            if !moving[bi] {
                continue;
            }
            let lp = &poses[b.link];
            for (p, w) in b.pieces.iter().zip(world[bi].iter_mut()) {
                let iso = lp * p.local;
                *w = (
                    psps_sim::convert::pose(&iso),
                    Point3::from(iso.translation.vector),
                );
            }
        }
        world
    }
}
