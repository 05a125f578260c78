//! One rollout: restore the settled pile, drive the robot (or the spoon
//! alone) kinematically along the trajectory at the physics rate, let the
//! grains settle, and record everything.

use std::collections::BTreeMap;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::na::{Isometry3, Point3};
use rapier3d::prelude::*;

use super::geometry::{Piece, StaticPart};
use super::particles::{untag, Grains, TAG_KINEMATIC, TAG_PARTICLE};
use super::record::*;
use super::regions::Region;
use super::spoon::SpoonPath;
use super::world::{piece_collider, SettledScene};
use crate::convert;

/// Why a rollout could not run (bad input; a blow-up is not an error but
/// an invalid record).
#[derive(Debug, thiserror::Error)]
pub enum RolloutError {
    /// The scene has no robot model (built with `RiceScene::spoon_only`).
    #[error("the scene has no robot model: a joint trajectory needs one")]
    NoRobot,
    /// The trajectory names a joint the robot lacks. (The message leaves the
    /// trajectory's file to the caller, which knows it.)
    #[error("channel `{joint}` is not a moving joint of the robot (known: {known})")]
    UnknownJoint {
        /// The channel name.
        joint: String,
        /// The robot's movable joints.
        known: String,
    },
    /// Too few waypoints to interpolate. (The caller names the file.)
    #[error("{found} waypoints, at least {min} are needed")]
    TooShort {
        /// Waypoints found.
        found: usize,
        /// Least number.
        min: usize,
    },
    /// Forward kinematics failed.
    #[error("forward kinematics: {0}")]
    Kinematics(String),
}

/// Options of one rollout. `Default`: attempt `"0"`, the settled state as
/// is (no perturbation), the scene's record rate, the scene's freeze
/// setting, final settling on, no rerun logging.
#[derive(Clone)]
pub struct RolloutOptions<'a> {
    /// Label of the attempt (rerun entity paths `attempt/<label>/...`).
    pub attempt: String,
    /// Perturbation seed: `Some(s)` jitters the settled grains (drawn from
    /// `s`) and re-settles them briefly; `None` starts from the snapshot.
    pub perturb_seed: Option<u64>,
    /// Record sampling rate (Hz); `None`: the scene's.
    pub record_rate_hz: Option<f64>,
    /// Override the scene's freeze setting (for bias checks).
    pub freeze: Option<bool>,
    /// Whether to settle after the trajectory (the final masses need it).
    pub settle: bool,
    /// A recording to log this rollout into.
    #[cfg(feature = "rerun")]
    pub rerun: Option<&'a rerun::RecordingStream>,
    #[doc(hidden)]
    pub _lifetime: std::marker::PhantomData<&'a ()>,
}

impl Default for RolloutOptions<'_> {
    fn default() -> Self {
        RolloutOptions {
            attempt: "0".into(),
            perturb_seed: None,
            record_rate_hz: None,
            freeze: None,
            settle: true,
            #[cfg(feature = "rerun")]
            rerun: None,
            _lifetime: std::marker::PhantomData,
        }
    }
}

/// A kinematic part (a robot link, or the spoon) and its pieces in its own frame.
pub(crate) struct KinPart {
    pub name: String,
    pub pieces: Vec<Piece>,
    /// Index of the parent part in the kinematic tree (self-contacts between
    /// a part and its parent are not reported).
    pub parent: Option<usize>,
}

/// What drives the kinematic parts.
pub(crate) trait Driver {
    /// The parts; the spoon is part `spoon_index()`.
    fn parts(&self) -> Vec<KinPart>;
    /// Index of the spoon (its frame is the spoon mount).
    fn spoon_index(&self) -> usize;
    /// Start time (s).
    fn t0(&self) -> f64;
    /// End time (s).
    fn t_end(&self) -> f64;
    /// Poses of every part at time `t` (world); records limit flags.
    fn poses(&mut self, t: f64, out: &mut Vec<Isometry3<f64>>) -> Result<(), RolloutError>;
    /// Joint-limit excursions seen so far, closed at `t_end`.
    fn limit_flags(&mut self) -> Vec<JointLimitFlag> {
        Vec::new()
    }
}

struct PathDriver<'p> {
    path: &'p SpoonPath,
    spoon: Vec<Piece>,
}

impl Driver for PathDriver<'_> {
    fn parts(&self) -> Vec<KinPart> {
        vec![KinPart {
            name: "spoon".into(),
            pieces: self.spoon.clone(),
            parent: None,
        }]
    }
    fn spoon_index(&self) -> usize {
        0
    }
    fn t0(&self) -> f64 {
        self.path.t0()
    }
    fn t_end(&self) -> f64 {
        self.path.t0() + self.path.duration()
    }
    fn poses(&mut self, t: f64, out: &mut Vec<Isometry3<f64>>) -> Result<(), RolloutError> {
        out.clear();
        out.push(self.path.mount_pose(t));
        Ok(())
    }
}

/// Runs the spoon alone along a pose path (no robot).
pub fn rollout_spoon_path(
    settled: &SettledScene,
    path: &SpoonPath,
    opts: &RolloutOptions,
) -> Result<RolloutRecord, RolloutError> {
    let mut d = PathDriver {
        path,
        spoon: settled.scene().geometry().spoon.pieces.clone(),
    };
    run(settled, &mut d, opts)
}

/// Runs a joint trajectory (the left-arm channels; other joints at the
/// stand posture) with the robot and its spoon.
pub fn rollout(
    settled: &SettledScene,
    traj: &psps::Trajectory,
    opts: &RolloutOptions,
) -> Result<RolloutRecord, RolloutError> {
    let robot = settled
        .scene()
        .inner
        .robot
        .as_ref()
        .ok_or(RolloutError::NoRobot)?;
    let mut d = robot.driver(traj, &settled.scene().geometry().spoon)?;
    run(settled, &mut d, opts)
}

#[derive(Default)]
struct ContactAcc {
    steps: usize,
    episodes: usize,
    first: f64,
    last: f64,
    max_pen: f64,
    /// The step of the last hit.
    last_step: Option<usize>,
}

struct Contacts {
    acc: BTreeMap<(usize, String), ContactAcc>,
    self_acc: BTreeMap<(usize, usize), ContactAcc>,
    excluded_self: std::collections::BTreeSet<(usize, usize)>,
    floor_at_start: std::collections::BTreeSet<usize>,
}

impl ContactAcc {
    fn hit(&mut self, t: f64, pen: f64, step: usize) {
        if self.steps == 0 {
            self.first = t;
        }
        if step == 0 || self.last_step != Some(step - 1) {
            self.episodes += 1;
        }
        self.steps += 1;
        self.last = t;
        self.max_pen = self.max_pen.max(pen);
        self.last_step = Some(step);
    }
}

fn aabb_overlap(a: &Aabb, b: &Aabb) -> bool {
    a.mins.x <= b.maxs.x
        && a.maxs.x >= b.mins.x
        && a.mins.y <= b.maxs.y
        && a.maxs.y >= b.mins.y
        && a.mins.z <= b.maxs.z
        && a.maxs.z >= b.mins.z
}

fn grow(a: &Aabb, m: f32) -> Aabb {
    Aabb::new(a.mins - Vector::splat(m), a.maxs + Vector::splat(m))
}

#[allow(clippy::needless_range_loop)] // grains are indexed across several parallel arrays
fn run(
    settled: &SettledScene,
    driver: &mut dyn Driver,
    opts: &RolloutOptions,
) -> Result<RolloutRecord, RolloutError> {
    let wall0 = Instant::now();
    let scene = settled.scene();
    let cfg = scene.config();
    let geom = scene.geometry();
    let cls = &scene.inner.classifier;
    let food = cfg.food();
    let radius = food.radius;
    let grain_g = scene.grain_mass_g();
    let freeze_on = opts.freeze.unwrap_or(cfg.freeze.enabled);
    let act = Grains::activation(&cfg.physics);

    // restore
    let (mut w, mut grains) = settled.restore();
    let dt = w.integration_parameters.dt as f64;
    let n = grains.len();
    if let Some(seed) = opts.perturb_seed {
        grains.thaw_all(&mut w, &act);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = cfg.settle.perturb_jitter * radius;
        for i in 0..n {
            if let Some(h) = grains.bodies[i] {
                let b = &mut w.bodies[h];
                let p = b.translation();
                let d = Vector::new(
                    rng.random_range(-j..=j) as f32,
                    rng.random_range(-j..=j) as f32,
                    (rng.random_range(0.0..=j)) as f32,
                );
                b.set_translation(p + d, true);
            }
        }
        let steps = (cfg.settle.perturb_time / dt).ceil() as usize;
        for _ in 0..steps {
            w.step();
        }
    }
    if freeze_on {
        grains.freeze_all(&mut w);
    } else {
        grains.thaw_all(&mut w, &act);
    }
    let restore_s = wall0.elapsed().as_secs_f64();

    // kinematic parts
    let parts = driver.parts();
    let spoon_idx = driver.spoon_index();
    let t0 = driver.t0();
    let t_end = driver.t_end();
    let mut poses = Vec::with_capacity(parts.len());
    driver.poses(t0, &mut poses)?;
    let mut kin_bodies = Vec::with_capacity(parts.len());
    let mut kin_colliders: Vec<(ColliderHandle, usize)> = Vec::new();
    for (k, part) in parts.iter().enumerate() {
        let h = w
            .bodies
            .insert(RigidBodyBuilder::kinematic_position_based().pose(convert::pose(&poses[k])));
        for p in &part.pieces {
            let c = piece_collider(p, &Isometry3::identity())
                .friction(food.friction as f32)
                .restitution(0.0)
                .density(1000.0)
                .user_data(TAG_KINEMATIC | k as u128);
            let ch = w.colliders.insert_with_parent(c, h, &mut w.bodies);
            kin_colliders.push((ch, k));
        }
        kin_bodies.push(h);
    }
    // static pieces and their boxes
    let statics: Vec<(ColliderHandle, StaticPart, Aabb)> = settled
        .statics
        .iter()
        .map(|(c, p)| (*c, *p, w.colliders[*c].compute_aabb()))
        .collect();
    let target_colliders: Vec<ColliderHandle> = statics
        .iter()
        .filter(|s| s.1 == StaticPart::Target)
        .map(|s| s.0)
        .collect();

    let record_rate = opts.record_rate_hz.unwrap_or(cfg.physics.record_rate_hz);
    let mut samples = Samples::default();
    let mut regions = vec![Region::Source; n];
    let mut lost: Vec<LostParticle> = Vec::new();
    let mut departures: Vec<Departure> = Vec::new();
    let mut invalid: Option<String> = None;
    let mut contacts = Contacts {
        acc: BTreeMap::new(),
        self_acc: BTreeMap::new(),
        excluded_self: Default::default(),
        floor_at_start: Default::default(),
    };
    let mut scratch = Vec::new();
    let mut hot: Vec<Aabb> = Vec::new();
    let mut kin_aabbs: Vec<Aabb> = Vec::new();
    let mut keep: Vec<bool> = Vec::new();
    let mut timings = Timings::default();
    let g = cfg.physics.gravity;

    #[cfg(feature = "rerun")]
    let mut logger = opts
        .rerun
        .map(|rec| crate::rerun_log::RolloutLogger::new(rec, &opts.attempt, geom, &parts, cfg));

    // initial classification
    let spoon_inv0 = poses[spoon_idx].inverse();
    for i in 0..n {
        let p = convert::to_na_point(grains.position(&w, i));
        regions[i] = cls.region(&p, &spoon_inv0, 0.0);
    }

    let n_traj = ((t_end - t0) / dt).ceil().max(0.0) as usize;
    let settle_cap = if opts.settle {
        (cfg.settle.cap_time / dt).ceil() as usize
    } else {
        0
    };
    let settle_min = (cfg.settle.min_time / dt).ceil() as usize;
    let mut next_sample = 0.0f64;
    let mut settled_flag = !opts.settle;
    let mut settle_steps = 0usize;
    let mut step = 0usize;
    let margin = cfg.freeze.robot_margin as f32;
    let mut max_speed_end = 0.0f64;
    let trajectory_start = Instant::now();
    let mut settle_start = None;
    loop {
        let in_traj = step < n_traj;
        if !in_traj {
            if settle_start.is_none() {
                settle_start = Some(Instant::now());
            }
            if settle_steps >= settle_cap {
                break;
            }
        }
        let t_rel = (step + 1) as f64 * dt;
        let t = (t0 + t_rel).min(t_end);
        // poses at the end of this step
        let tb = Instant::now();
        driver.poses(t, &mut poses)?;
        for (k, h) in kin_bodies.iter().enumerate() {
            w.bodies[*h].set_next_kinematic_position(convert::pose(&poses[k]));
        }
        if freeze_on {
            // parts' boxes at both ends of the step, grown by the margin
            hot.clear();
            for (c, _) in &kin_colliders {
                let col = &w.colliders[*c];
                hot.push(grow(&col.compute_aabb(), margin));
            }
        }
        let tp = Instant::now();
        w.step();
        timings.physics_s += tp.elapsed().as_secs_f64();
        if !w.quarantine().is_empty() && invalid.is_none() {
            invalid = Some(format!(
                "rapier quarantined {} bodies (non-finite state) at t = {:.3} s",
                w.quarantine().bodies().len(),
                t_rel
            ));
        }
        // classification, losses, departures
        let spoon_pose = poses[spoon_idx];
        let spoon_inv = spoon_pose.inverse();
        let mut max_speed = 0.0f32;
        for i in 0..n {
            if grains.lost[i] {
                continue;
            }
            let pv = grains.position(&w, i);
            let p = convert::to_na_point(pv);
            if let Some(kind) = cls.loss(&p) {
                grains.remove_lost(&mut w, i);
                regions[i] = Region::Lost;
                lost.push(LostParticle {
                    particle: i,
                    t: t_rel,
                    kind,
                    pos: [p.x, p.y, p.z],
                });
                if matches!(
                    kind,
                    super::regions::LossKind::FlewOff | super::regions::LossKind::NonFinite
                ) && invalid.is_none()
                {
                    invalid = Some(format!(
                        "grain {i} flew off ({kind:?}) at t = {t_rel:.3} s, position {:?}",
                        [p.x, p.y, p.z]
                    ));
                }
                continue;
            }
            max_speed = max_speed.max(grains.speed(&w, i));
            let was_spoon = regions[i] == Region::Spoon;
            let r = cls.region(&p, &spoon_inv, if was_spoon { radius } else { 0.0 });
            if was_spoon && r != Region::Spoon {
                let over = if cls.over_target(&p) {
                    Over::Target
                } else if cls.over_source(&p) {
                    Over::Source
                } else {
                    Over::Elsewhere
                };
                departures.push(Departure {
                    t: t_rel,
                    particle: i,
                    over,
                    pos: [p.x, p.y, p.z],
                    final_region: Region::Lost,
                });
            }
            regions[i] = r;
        }
        // contacts of kinematic parts with statics and each other
        let mut touching_now: BTreeMap<(usize, StaticPart), f64> = BTreeMap::new();
        let mut self_now: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        kin_aabbs.clear();
        kin_aabbs.extend(
            kin_colliders
                .iter()
                .map(|(c, _)| w.colliders[*c].compute_aabb()),
        );
        for (a, &(ca, ka)) in kin_colliders.iter().enumerate() {
            let col_a = &w.colliders[ca];
            let bb = kin_aabbs[a];
            for (cs, part, sbb) in &statics {
                if !aabb_overlap(&bb, sbb) {
                    continue;
                }
                let col_s = &w.colliders[*cs];
                if let Ok(Some(c)) = rapier3d::parry::query::contact(
                    col_a.position(),
                    col_a.shape(),
                    col_s.position(),
                    col_s.shape(),
                    0.0,
                ) {
                    if c.dist < 0.0 {
                        let e = touching_now.entry((ka, *part)).or_insert(0.0);
                        *e = e.max(-c.dist as f64);
                    }
                }
            }
            for (b_off, &(cb, kb)) in kin_colliders[a + 1..].iter().enumerate() {
                if kb == ka || parts[ka].parent == Some(kb) || parts[kb].parent == Some(ka) {
                    continue;
                }
                let key = (ka.min(kb), ka.max(kb));
                if contacts.excluded_self.contains(&key) {
                    continue;
                }
                if !aabb_overlap(&bb, &kin_aabbs[a + 1 + b_off]) {
                    continue;
                }
                let col_b = &w.colliders[cb];
                if let Ok(Some(c)) = rapier3d::parry::query::contact(
                    col_a.position(),
                    col_a.shape(),
                    col_b.position(),
                    col_b.shape(),
                    0.0,
                ) {
                    if c.dist < 0.0 {
                        let e = self_now.entry(key).or_insert(0.0);
                        *e = e.max(-c.dist as f64);
                    }
                }
            }
        }
        for ((k, part), pen) in touching_now {
            if part == StaticPart::Floor && (step == 0 || contacts.floor_at_start.contains(&k)) {
                contacts.floor_at_start.insert(k); // the base standing on the floor
                continue;
            }
            contacts
                .acc
                .entry((k, part.name().to_string()))
                .or_default()
                .hit(t_rel, pen, step);
        }
        for (key, pen) in self_now {
            if step == 0 {
                contacts.excluded_self.insert(key); // touching by construction
                continue;
            }
            contacts
                .self_acc
                .entry(key)
                .or_default()
                .hit(t_rel, pen, step);
        }
        // freezing
        if freeze_on {
            hot.extend(kin_aabbs.iter().map(|b| grow(b, margin)));
            // grains on the scale and in the spoon stay dynamic (the scale reads contact forces)
            keep.clear();
            keep.extend(
                regions
                    .iter()
                    .map(|r| matches!(r, Region::Target | Region::Spoon)),
            );
            grains.update(
                &mut w,
                &cfg.freeze,
                &hot,
                dt as f32,
                &act,
                &mut scratch,
                &keep,
            );
        }
        // sampling
        let sample_now = t_rel + 1e-9 >= next_sample;
        if sample_now {
            next_sample += 1.0 / record_rate;
            let mut counts = [0usize; 7];
            for r in &regions {
                counts[r.index()] += 1;
            }
            let masses = RegionMasses::from_counts(&counts, grain_g);
            let scale = scale_reading(&w, &target_colliders, dt, g);
            samples.t.push(t_rel);
            samples.spoon_pos.push(convert::translation(&spoon_pose));
            samples.spoon_quat.push(convert::quat_xyzw(&spoon_pose));
            samples.bowl_pos.push({
                let b = spoon_pose * Point3::from(geom.spoon.bowl_center);
                [b.x, b.y, b.z]
            });
            samples.masses.push(masses);
            samples.scale_target_g.push(scale);
            samples.dynamic_grains.push(grains.dynamic_count());
            samples.awake_grains.push(grains.awake_count(&w));
            samples.wall_s.push(wall0.elapsed().as_secs_f64());
            #[cfg(feature = "rerun")]
            if let Some(l) = logger.as_mut() {
                let pos: Vec<[f32; 3]> = (0..n)
                    .filter(|i| !grains.lost[*i])
                    .map(|i| {
                        let p = grains.position(&w, i);
                        [p.x, p.y, p.z]
                    })
                    .collect();
                let reg: Vec<Region> = (0..n)
                    .filter(|i| !grains.lost[*i])
                    .map(|i| regions[i])
                    .collect();
                l.frame(
                    t_rel,
                    &poses,
                    &pos,
                    &reg,
                    radius as f32,
                    &masses,
                    scale,
                    &bowl_of(&spoon_pose, geom),
                );
            }
        }
        timings.bookkeeping_s += tb.elapsed().as_secs_f64();
        step += 1;
        if !in_traj {
            settle_steps += 1;
            if settle_steps >= settle_min && (max_speed as f64) < cfg.settle.max_speed {
                settled_flag = true;
                max_speed_end = max_speed as f64;
                break;
            }
            max_speed_end = max_speed as f64;
        }
        if invalid.is_some()
            && invalid
                .as_deref()
                .is_some_and(|s| s.contains("quarantined"))
        {
            break;
        }
    }
    let now = Instant::now();
    timings.trajectory_s = settle_start
        .unwrap_or(now)
        .duration_since(trajectory_start)
        .as_secs_f64();
    timings.settle_s = settle_start
        .map(|s| now.duration_since(s).as_secs_f64())
        .unwrap_or(0.0);
    timings.trajectory_steps = n_traj.min(step);
    timings.settle_steps = settle_steps;
    timings.bookkeeping_s -= timings.physics_s;

    // final state
    let mut counts = [0usize; 7];
    for r in &regions {
        counts[r.index()] += 1;
    }
    let masses = RegionMasses::from_counts(&counts, grain_g);
    let scale = scale_reading(&w, &target_colliders, dt, g);
    for d in departures.iter_mut() {
        d.final_region = regions[d.particle];
    }
    let final_positions: Vec<[f32; 3]> = (0..n)
        .map(|i| {
            if grains.lost[i] {
                [f32::NAN; 3]
            } else {
                let p = grains.position(&w, i);
                [p.x, p.y, p.z]
            }
        })
        .collect();
    let name = |k: usize| parts[k].name.clone();
    let to_report = |robot_part: String, other: String, a: &ContactAcc| ContactReport {
        robot_part,
        other,
        steps: a.steps,
        episodes: a.episodes,
        first_time_s: a.first,
        last_time_s: a.last,
        max_penetration_m: a.max_pen,
    };
    let contact_reports = contacts
        .acc
        .iter()
        .map(|((k, o), a)| to_report(name(*k), o.clone(), a))
        .collect();
    let self_reports = contacts
        .self_acc
        .iter()
        .map(|((a, b), acc)| to_report(name(*a), name(*b), acc))
        .collect();
    let sim_time_s = step as f64 * dt;
    #[cfg(feature = "rerun")]
    if let Some(l) = logger.as_mut() {
        l.finish(sim_time_s, &masses);
    }
    let record = RolloutRecord {
        attempt: opts.attempt.clone(),
        pile_seed: settled.report.seed,
        perturb_seed: opts.perturb_seed,
        particles: n,
        grain_mass_g: grain_g,
        total_mass_g: n as f64 * grain_g,
        rate_hz: cfg.physics.rate_hz,
        trajectory_time_s: t_end - t0,
        sim_time_s,
        wall_time_s: wall0.elapsed().as_secs_f64(),
        timings: Timings {
            restore_s,
            ..timings
        },
        samples,
        final_state: FinalState {
            masses,
            counts,
            scale_target_g: scale,
            settled: settled_flag,
            settle_time_s: settle_steps as f64 * dt,
            max_speed: max_speed_end,
        },
        departures,
        contacts: contact_reports,
        self_contacts: self_reports,
        joint_limit_flags: driver.limit_flags(),
        lost_particles: lost.len(),
        lost,
        valid: invalid.is_none(),
        invalid_reason: invalid,
        final_positions,
    };
    Ok(record)
}

fn bowl_of(spoon_pose: &Isometry3<f64>, geom: &super::geometry::SceneGeometry) -> [f32; 3] {
    let b = spoon_pose * Point3::from(geom.spoon.bowl_center);
    [b.x as f32, b.y as f32, b.z as f32]
}

/// The scale under the target bowl (g): the downward force the grains put
/// on the bowl's colliders in the last step, divided by g.
fn scale_reading(w: &PhysicsWorld, target: &[ColliderHandle], dt: f64, g: f64) -> f64 {
    let mut fz = 0.0f64;
    for &c in target {
        for pair in w.narrow_phase.contact_pairs_with(c) {
            let (other, bowl_is_1) = if pair.collider1 == c {
                (pair.collider2, true)
            } else {
                (pair.collider1, false)
            };
            let Some(oc) = w.colliders.get(other) else {
                continue;
            };
            if untag(oc.user_data).0 != TAG_PARTICLE {
                continue;
            }
            let imp = pair.total_impulse();
            // total_impulse pushes collider2 along the normal: the bowl gets the opposite if it is collider1
            let on_bowl = if bowl_is_1 { -imp.z } else { imp.z };
            fz += on_bowl as f64;
        }
    }
    -fz / dt / g * 1000.0
}
