//! One rollout: restore the settled pile, drive the robot (or the spoon
//! alone) kinematically along the trajectory at the physics rate, let the
//! grains settle, and record everything.

use std::collections::BTreeMap;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::na::{Isometry3, Point3};
use rapier3d::prelude::*;

pub use super::drive::{KinPart, RolloutError};

use super::drive::Driver;
use super::geometry::{Piece, StaticPart};
use super::particles::{untag, Grains, TAG_KINEMATIC, TAG_PARTICLE};
use super::record::*;
use super::regions::Region;
use super::spoon::SpoonPath;
use super::world::{piece_collider, RiceScene, SettledScene};
use crate::convert;

/// Options of one rollout. `Default`: attempt `"0"`, the settled state as
/// is (no perturbation), the scene's record rate, the scene's freeze
/// setting, final settling on. What the rollout shows on the way (rerun
/// logging, ...) goes to a [`RolloutObserver`] ([`rollout_observed`]).
#[derive(Clone)]
pub struct RolloutOptions {
    /// Label of the attempt (rerun entity paths `attempt/<label>/...`).
    pub attempt: String,
    /// Pile seed: `Some(s)` starts from pile `s` instead (the scene's
    /// `settle.seeds`: a pile poured from `s`, or the settled grains
    /// jittered by draws from `s` and re-settled briefly); `None` starts
    /// from the snapshot.
    pub perturb_seed: Option<u64>,
    /// Record sampling rate (Hz); `None`: the scene's.
    pub record_rate_hz: Option<f64>,
    /// Override the scene's freeze setting (for bias checks; spheres only:
    /// ignored for clumps).
    pub freeze: Option<bool>,
    /// Whether to settle after the trajectory (the final masses need it).
    pub settle: bool,
}

impl Default for RolloutOptions {
    fn default() -> Self {
        RolloutOptions {
            attempt: "0".into(),
            perturb_seed: None,
            record_rate_hz: None,
            freeze: None,
            settle: true,
        }
    }
}

/// What a rollout shows while it runs: set-up once, a frame at every record
/// sample, the end once. Every method is a no-op by default; an observer
/// cannot change the rollout (the record is the same bits with any
/// observer). The rerun logger (`psps_sim::rerun_log::RerunObserver`) is one.
pub trait RolloutObserver {
    /// After set-up, before the first step.
    fn start(&mut self, _start: &RolloutStart<'_>) {}
    /// At each record sample (the record's `samples` rate).
    fn frame(&mut self, _frame: &RolloutFrame<'_>) {}
    /// After the last step, with the final masses.
    fn finish(&mut self, _sim_time_s: f64, _masses: &RegionMasses) {}
}

/// The observer that observes nothing.
pub struct NoObserver;

impl RolloutObserver for NoObserver {}

/// What an observer sees at the start of a rollout.
pub struct RolloutStart<'a> {
    /// The attempt's label ([`RolloutOptions::attempt`]).
    pub attempt: &'a str,
    /// The scene (configuration and geometry).
    pub scene: &'a RiceScene,
    /// The kinematic parts (robot links and spoon), each in its own frame;
    /// the poses of [`RolloutFrame::poses`] follow this order.
    pub parts: &'a [KinPart],
    /// Index of the spoon in `parts`.
    pub spoon_index: usize,
}

/// What an observer sees at one record sample.
pub struct RolloutFrame<'a> {
    /// Time since the start of the trajectory (s).
    pub t: f64,
    /// World pose of every kinematic part ([`RolloutStart::parts`] order).
    pub poses: &'a [Isometry3<f64>],
    /// The region masses now.
    pub masses: &'a RegionMasses,
    /// The scale under the target bowl (g).
    pub scale_g: f64,
    /// The spoon bowl's centre (world, m).
    pub bowl: [f32; 3],
    /// Grain radius (m); a clump's ball radius.
    pub radius: f32,
    /// Half the distance between a clump's outer ball centres (m): its balls
    /// lie on its body's X axis within this of its centre; 0 for a sphere.
    pub half_axis: f32,
    regions: &'a [Region],
    world: &'a PhysicsWorld,
    grains: &'a Grains,
}

impl RolloutFrame<'_> {
    /// Centres (m) and regions of the grains still in the world (lost ones
    /// left out), in grain order.
    pub fn live_grains(&self) -> (Vec<[f32; 3]>, Vec<Region>) {
        let pos = self
            .live()
            .map(|i| {
                let p = self.grains.position(self.world, i);
                [p.x, p.y, p.z]
            })
            .collect();
        let reg = self.live().map(|i| self.regions[i]).collect();
        (pos, reg)
    }

    /// Indices of the grains still in the world.
    fn live(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.grains.len()).filter(|i| !self.grains.lost[*i])
    }

    /// The rotations (x, y, z, w) of the grains still in the world, in the
    /// order of [`RolloutFrame::live_grains`]: a clump's axis is its
    /// rotation's X axis. The identity for a sphere.
    pub fn live_rotations(&self) -> Vec<[f32; 4]> {
        self.live()
            .map(|i| match (self.half_axis > 0.0, self.grains.bodies[i]) {
                (true, Some(h)) => {
                    let q = self.world.bodies[h].rotation();
                    [q.x, q.y, q.z, q.w]
                }
                _ => [0.0, 0.0, 0.0, 1.0],
            })
            .collect()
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
    rollout_spoon_path_observed(settled, path, opts, &mut NoObserver)
}

/// [`rollout_spoon_path`], shown to an observer.
pub fn rollout_spoon_path_observed(
    settled: &SettledScene,
    path: &SpoonPath,
    opts: &RolloutOptions,
    observer: &mut dyn RolloutObserver,
) -> Result<RolloutRecord, RolloutError> {
    let mut d = PathDriver {
        path,
        spoon: settled.scene().geometry().spoon.pieces.clone(),
    };
    run(settled, &mut d, opts, observer)
}

/// Runs a joint trajectory (the left-arm channels; other joints at the
/// stand posture) with the robot and its spoon.
pub fn rollout(
    settled: &SettledScene,
    traj: &psps::Trajectory,
    opts: &RolloutOptions,
) -> Result<RolloutRecord, RolloutError> {
    rollout_observed(settled, traj, opts, &mut NoObserver)
}

/// [`rollout`], shown to an observer (e.g. logged to rerun).
pub fn rollout_observed(
    settled: &SettledScene,
    traj: &psps::Trajectory,
    opts: &RolloutOptions,
    observer: &mut dyn RolloutObserver,
) -> Result<RolloutRecord, RolloutError> {
    let mut d = robot_of(settled)?.driver(traj, &settled.scene().geometry().spoon)?;
    run(settled, &mut d, opts, observer)
}

/// The scene's robot (a joint trajectory needs one).
fn robot_of(settled: &SettledScene) -> Result<&super::robot_driver::RobotBinding, RolloutError> {
    settled
        .scene()
        .inner
        .robot
        .as_ref()
        .ok_or(RolloutError::NoRobot)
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

/// Restores pile `seed` into a fresh world (`None`: the settled pile; see
/// [`RolloutOptions::perturb_seed`] and [`super::config::PileSeeds::resolve`]), then all
/// frozen or all thawed.
fn restore(settled: &SettledScene, seed: Option<u64>, freeze_on: bool) -> (PhysicsWorld, Grains) {
    let mode = settled.scene().config().settle.seeds;
    let (pile, perturb) = mode.resolve(settled.report.seed, seed);
    settled.with_seed(pile, |p| restore_pile(p, perturb, freeze_on))
}

/// [`restore`] of `settled` itself, jittered by draws from `perturb` and
/// briefly re-settled if given.
#[allow(clippy::needless_range_loop)] // grains are indexed across parallel arrays
fn restore_pile(
    settled: &SettledScene,
    perturb: Option<u64>,
    freeze_on: bool,
) -> (PhysicsWorld, Grains) {
    let cfg = settled.scene().config();
    let act = Grains::activation(&cfg.physics);
    let (mut w, mut grains) = settled.restore();
    if let Some(seed) = perturb {
        grains.thaw_all(&mut w, &act);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = cfg.settle.perturb_jitter * cfg.food().radius;
        for i in 0..grains.len() {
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
        let dt = w.integration_parameters.dt as f64;
        let steps = (cfg.settle.perturb_time / dt).ceil() as usize;
        let law = super::rolling::RollingLaw::of(cfg.food());
        for _ in 0..steps {
            super::rolling::step(&mut w, law.as_ref());
        }
    }
    if freeze_on {
        grains.freeze_all(&mut w);
    } else {
        grains.thaw_all(&mut w, &act);
    }
    (w, grains)
}

/// The state of one rollout between its steps.
struct Run<'s> {
    settled: &'s SettledScene,
    cfg: &'s super::config::SceneConfig,
    w: PhysicsWorld,
    grains: Grains,
    act: RigidBodyActivation,
    rolling: Option<super::rolling::RollingLaw>,
    freeze_on: bool,
    dt: f64,
    parts: Vec<KinPart>,
    spoon_idx: usize,
    poses: Vec<Isometry3<f64>>,
    kin_bodies: Vec<RigidBodyHandle>,
    kin_colliders: Vec<(ColliderHandle, usize)>,
    statics: Vec<(ColliderHandle, StaticPart, Aabb)>,
    target_colliders: Vec<ColliderHandle>,
    record_rate: f64,
    next_sample: f64,
    samples: Samples,
    regions: Vec<Region>,
    lost: Vec<LostParticle>,
    departures: Vec<Departure>,
    invalid: Option<String>,
    contacts: Contacts,
    scratch: Vec<usize>,
    hot: Vec<Aabb>,
    kin_aabbs: Vec<Aabb>,
    keep: Vec<bool>,
    timings: Timings,
}

#[allow(clippy::needless_range_loop)] // grains are indexed across several parallel arrays
impl<'s> Run<'s> {
    /// Set-up: the kinematic parts at their start poses, the static pieces
    /// and their boxes, the initial classification.
    fn set_up(
        settled: &'s SettledScene,
        w: PhysicsWorld,
        grains: Grains,
        driver: &mut dyn Driver,
        opts: &RolloutOptions,
        freeze_on: bool,
    ) -> Result<Self, RolloutError> {
        let scene = settled.scene();
        let cfg = scene.config();
        let food = cfg.food();
        let parts = driver.parts();
        let spoon_idx = driver.spoon_index();
        let mut poses = Vec::with_capacity(parts.len());
        driver.poses(driver.t0(), &mut poses)?;
        let mut r = Run {
            settled,
            cfg,
            dt: w.integration_parameters.dt as f64,
            act: Grains::activation(&cfg.physics),
            rolling: super::rolling::RollingLaw::of(food),
            freeze_on,
            regions: vec![Region::Source; grains.len()],
            w,
            grains,
            kin_bodies: Vec::with_capacity(parts.len()),
            kin_colliders: Vec::new(),
            statics: Vec::new(),
            target_colliders: Vec::new(),
            parts,
            spoon_idx,
            poses,
            record_rate: opts.record_rate_hz.unwrap_or(cfg.physics.record_rate_hz),
            next_sample: 0.0,
            samples: Samples::default(),
            lost: Vec::new(),
            departures: Vec::new(),
            invalid: None,
            contacts: Contacts {
                acc: BTreeMap::new(),
                self_acc: BTreeMap::new(),
                excluded_self: Default::default(),
                floor_at_start: Default::default(),
            },
            scratch: Vec::new(),
            hot: Vec::new(),
            kin_aabbs: Vec::new(),
            keep: Vec::new(),
            timings: Timings::default(),
        };
        let w = &mut r.w;
        (r.kin_bodies, r.kin_colliders) = insert_parts(w, &r.parts, &r.poses, food.friction);
        r.statics = settled
            .statics
            .iter()
            .map(|(c, p)| (*c, *p, w.colliders[*c].compute_aabb()))
            .collect();
        r.target_colliders = r
            .statics
            .iter()
            .filter(|s| s.1 == StaticPart::Target)
            .map(|s| s.0)
            .collect();
        // initial classification
        let cls = &scene.inner.classifier;
        let spoon_inv0 = r.poses[r.spoon_idx].inverse();
        for i in 0..r.grains.len() {
            let p = convert::to_na_point(r.grains.position(&r.w, i));
            r.regions[i] = cls.region(&p, &spoon_inv0, 0.0);
        }
        Ok(r)
    }

    /// Moves the kinematic parts to their poses at `t` (the end of the
    /// coming step) and, with freezing, collects their boxes.
    fn drive(&mut self, driver: &mut dyn Driver, t: f64) -> Result<(), RolloutError> {
        driver.poses(t, &mut self.poses)?;
        for (k, h) in self.kin_bodies.iter().enumerate() {
            self.w.bodies[*h].set_next_kinematic_position(convert::pose(&self.poses[k]));
        }
        if self.freeze_on {
            // parts' boxes at both ends of the step, grown by the margin
            let margin = self.cfg.freeze.robot_margin as f32;
            self.hot.clear();
            for (c, _) in &self.kin_colliders {
                let col = &self.w.colliders[*c];
                self.hot.push(grow(&col.compute_aabb(), margin));
            }
        }
        Ok(())
    }

    /// One physics step; a quarantine makes the rollout invalid.
    fn physics_step(&mut self, t_rel: f64) {
        let tp = Instant::now();
        super::rolling::step(&mut self.w, self.rolling.as_ref());
        self.timings.physics_s += tp.elapsed().as_secs_f64();
        if !self.w.quarantine().is_empty() && self.invalid.is_none() {
            self.invalid = Some(format!(
                "rapier quarantined {} bodies (non-finite state) at t = {:.3} s",
                self.w.quarantine().bodies().len(),
                t_rel
            ));
        }
    }

    /// Classification after a step: losses, regions, departures from the
    /// spoon. Returns the speed of the fastest grain (m/s).
    fn classify(&mut self, t_rel: f64) -> f32 {
        let settled = self.settled;
        let cls = &settled.scene().inner.classifier;
        let radius = self.cfg.food().radius;
        let spoon_inv = self.poses[self.spoon_idx].inverse();
        let mut max_speed = 0.0f32;
        for i in 0..self.grains.len() {
            if self.grains.lost[i] {
                continue;
            }
            let pv = self.grains.position(&self.w, i);
            let p = convert::to_na_point(pv);
            if let Some(kind) = cls.loss(&p) {
                self.grains.remove_lost(&mut self.w, i);
                self.regions[i] = Region::Lost;
                self.lost.push(LostParticle {
                    particle: i,
                    t: t_rel,
                    kind,
                    pos: [p.x, p.y, p.z],
                });
                if matches!(
                    kind,
                    super::regions::LossKind::FlewOff | super::regions::LossKind::NonFinite
                ) && self.invalid.is_none()
                {
                    self.invalid = Some(format!(
                        "grain {i} flew off ({kind:?}) at t = {t_rel:.3} s, position {:?}",
                        [p.x, p.y, p.z]
                    ));
                }
                continue;
            }
            max_speed = max_speed.max(self.grains.speed(&self.w, i));
            let was_spoon = self.regions[i] == Region::Spoon;
            let r = cls.region(&p, &spoon_inv, if was_spoon { radius } else { 0.0 });
            if was_spoon && r != Region::Spoon {
                let over = if cls.over_target(&p) {
                    Over::Target
                } else if cls.over_source(&p) {
                    Over::Source
                } else {
                    Over::Elsewhere
                };
                self.departures.push(Departure {
                    t: t_rel,
                    particle: i,
                    over,
                    pos: [p.x, p.y, p.z],
                    final_region: Region::Lost,
                });
            }
            self.regions[i] = r;
        }
        max_speed
    }

    /// Contacts of the kinematic parts with the static pieces and with each
    /// other (not the parent link), accumulated per pair.
    fn robot_contacts(&mut self, t_rel: f64, step: usize) {
        let w = &self.w;
        let parts = &self.parts;
        let contacts = &mut self.contacts;
        let mut touching_now: BTreeMap<(usize, StaticPart), f64> = BTreeMap::new();
        let mut self_now: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        self.kin_aabbs.clear();
        self.kin_aabbs.extend(
            self.kin_colliders
                .iter()
                .map(|(c, _)| w.colliders[*c].compute_aabb()),
        );
        let kin_aabbs = &self.kin_aabbs;
        let depth = |a: &Collider, b: &Collider| match rapier3d::parry::query::contact(
            a.position(),
            a.shape(),
            b.position(),
            b.shape(),
            0.0,
        ) {
            Ok(Some(c)) if c.dist < 0.0 => Some(-c.dist as f64),
            _ => None,
        };
        for (a, &(ca, ka)) in self.kin_colliders.iter().enumerate() {
            let col_a = &w.colliders[ca];
            let bb = kin_aabbs[a];
            for (cs, part, sbb) in &self.statics {
                if !aabb_overlap(&bb, sbb) {
                    continue;
                }
                if let Some(pen) = depth(col_a, &w.colliders[*cs]) {
                    let e = touching_now.entry((ka, *part)).or_insert(0.0);
                    *e = e.max(pen);
                }
            }
            for (b_off, &(cb, kb)) in self.kin_colliders[a + 1..].iter().enumerate() {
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
                if let Some(pen) = depth(col_a, &w.colliders[cb]) {
                    let e = self_now.entry(key).or_insert(0.0);
                    *e = e.max(pen);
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
    }

    /// The freeze manager's step (after [`Self::robot_contacts`], which
    /// updates the parts' boxes).
    fn freeze_update(&mut self) {
        let margin = self.cfg.freeze.robot_margin as f32;
        self.hot
            .extend(self.kin_aabbs.iter().map(|b| grow(b, margin)));
        // grains on the scale and in the spoon stay dynamic (the scale reads contact forces)
        self.keep.clear();
        self.keep.extend(
            self.regions
                .iter()
                .map(|r| matches!(r, Region::Target | Region::Spoon)),
        );
        self.grains.update(
            &mut self.w,
            &self.cfg.freeze,
            &self.hot,
            self.dt as f32,
            &self.act,
            &mut self.scratch,
            &self.keep,
        );
    }

    /// Region counts and masses now.
    fn masses(&self) -> ([usize; 7], RegionMasses) {
        let mut counts = [0usize; 7];
        for r in &self.regions {
            counts[r.index()] += 1;
        }
        let masses = RegionMasses::from_counts(&counts, self.settled.scene().grain_mass_g());
        (counts, masses)
    }

    /// The scale reading now (g).
    fn scale(&self) -> f64 {
        scale_reading(
            &self.w,
            &self.target_colliders,
            self.dt,
            self.cfg.physics.gravity,
        )
    }

    /// Takes a record sample if one is due at `t_rel`, and shows it.
    fn sample(&mut self, t_rel: f64, wall0: Instant, observer: &mut dyn RolloutObserver) {
        if t_rel + 1e-9 < self.next_sample {
            return;
        }
        self.next_sample += 1.0 / self.record_rate;
        let (_, masses) = self.masses();
        let scale = self.scale();
        let geom = self.settled.scene().geometry();
        let spoon_pose = self.poses[self.spoon_idx];
        let s = &mut self.samples;
        s.t.push(t_rel);
        s.spoon_pos.push(convert::translation(&spoon_pose));
        s.spoon_quat.push(convert::quat_xyzw(&spoon_pose));
        s.bowl_pos.push({
            let b = spoon_pose * Point3::from(geom.spoon.bowl_center);
            [b.x, b.y, b.z]
        });
        s.masses.push(masses);
        s.scale_target_g.push(scale);
        s.dynamic_grains.push(self.grains.dynamic_count());
        s.awake_grains.push(self.grains.awake_count(&self.w));
        s.wall_s.push(wall0.elapsed().as_secs_f64());
        observer.frame(&RolloutFrame {
            t: t_rel,
            poses: &self.poses,
            masses: &masses,
            scale_g: scale,
            bowl: bowl_of(&spoon_pose, geom),
            radius: self.cfg.food().radius as f32,
            half_axis: {
                let f = self.cfg.food();
                (f.shape.bounding_radius(f.radius) - f.radius) as f32
            },
            regions: &self.regions,
            world: &self.w,
            grains: &self.grains,
        });
    }

    /// The record of the finished rollout.
    fn into_record(
        mut self,
        opts: &RolloutOptions,
        driver: &mut dyn Driver,
        end: RunEnd,
        observer: &mut dyn RolloutObserver,
    ) -> RolloutRecord {
        let (counts, masses) = self.masses();
        let scale = self.scale();
        for d in self.departures.iter_mut() {
            d.final_region = self.regions[d.particle];
        }
        let grains = &self.grains;
        let final_positions: Vec<[f32; 3]> = (0..grains.len())
            .map(|i| {
                if grains.lost[i] {
                    [f32::NAN; 3]
                } else {
                    let p = grains.position(&self.w, i);
                    [p.x, p.y, p.z]
                }
            })
            .collect();
        let name = |k: usize| self.parts[k].name.clone();
        let to_report = |robot_part: String, other: String, a: &ContactAcc| ContactReport {
            robot_part,
            other,
            steps: a.steps,
            episodes: a.episodes,
            first_time_s: a.first,
            last_time_s: a.last,
            max_penetration_m: a.max_pen,
        };
        let contact_reports = self
            .contacts
            .acc
            .iter()
            .map(|((k, o), a)| to_report(name(*k), o.clone(), a))
            .collect();
        let self_reports = self
            .contacts
            .self_acc
            .iter()
            .map(|((a, b), acc)| to_report(name(*a), name(*b), acc))
            .collect();
        let sim_time_s = end.steps as f64 * self.dt;
        observer.finish(sim_time_s, &masses);
        let n = grains.len();
        let grain_g = self.settled.scene().grain_mass_g();
        // the pile the rollout started from, as `restore` chose it
        let mode = self.settled.scene().config().settle.seeds;
        let (pile_seed, perturb_seed) = mode.resolve(self.settled.report.seed, opts.perturb_seed);
        RolloutRecord {
            attempt: opts.attempt.clone(),
            pile_seed,
            perturb_seed,
            particles: n,
            grain_mass_g: grain_g,
            total_mass_g: n as f64 * grain_g,
            rate_hz: self.cfg.physics.rate_hz,
            trajectory_time_s: driver.t_end() - driver.t0(),
            sim_time_s,
            wall_time_s: end.wall0.elapsed().as_secs_f64(),
            timings: self.timings,
            samples: self.samples,
            final_state: FinalState {
                masses,
                counts,
                scale_target_g: scale,
                settled: end.settled,
                settle_time_s: end.settle_steps as f64 * self.dt,
                max_speed: end.max_speed,
            },
            departures: self.departures,
            contacts: contact_reports,
            self_contacts: self_reports,
            joint_limit_flags: driver.limit_flags(),
            lost_particles: self.lost.len(),
            lost: self.lost,
            valid: self.invalid.is_none(),
            invalid_reason: self.invalid,
            final_positions,
        }
    }
}

/// Inserts the kinematic parts at their poses: their bodies, and their
/// colliders with the part index of each.
fn insert_parts(
    w: &mut PhysicsWorld,
    parts: &[KinPart],
    poses: &[Isometry3<f64>],
    friction: f64,
) -> (Vec<RigidBodyHandle>, Vec<(ColliderHandle, usize)>) {
    let mut bodies = Vec::with_capacity(parts.len());
    let mut colliders = Vec::new();
    for (k, part) in parts.iter().enumerate() {
        let h = w
            .bodies
            .insert(RigidBodyBuilder::kinematic_position_based().pose(convert::pose(&poses[k])));
        for p in &part.pieces {
            let c = piece_collider(p, &Isometry3::identity())
                .friction(friction as f32)
                .restitution(0.0)
                .density(1000.0)
                .user_data(TAG_KINEMATIC | k as u128);
            let ch = w.colliders.insert_with_parent(c, h, &mut w.bodies);
            colliders.push((ch, k));
        }
        bodies.push(h);
    }
    (bodies, colliders)
}

/// What moves in a plain-rapier reference run.
pub enum Motion<'a> {
    /// The robot along a joint trajectory (as [`rollout`]).
    Joints(&'a psps::Trajectory),
    /// The spoon alone along a pose path (as [`rollout_spoon_path`]).
    SpoonPath(&'a SpoonPath),
}

/// Wall time (s) of a plain rapier world doing a rollout's physics alone:
/// the settled pile restored (all grains dynamic), the same kinematic parts
/// driven along the same motion, then `steps` bare `world.step()` calls:
/// no classification, no contact bookkeeping, no rolling law, no freezing,
/// no record. A rollout's wall time over this (same steps, same machine,
/// measured back to back) is its cost relative to rapier itself.
pub fn plain_rapier_wall_s(
    settled: &SettledScene,
    motion: Motion<'_>,
    steps: usize,
) -> Result<f64, RolloutError> {
    let wall0 = Instant::now();
    let mut path_driver;
    let mut robot_driver;
    let driver: &mut dyn Driver = match motion {
        Motion::SpoonPath(path) => {
            path_driver = PathDriver {
                path,
                spoon: settled.scene().geometry().spoon.pieces.clone(),
            };
            &mut path_driver
        }
        Motion::Joints(traj) => {
            robot_driver = robot_of(settled)?.driver(traj, &settled.scene().geometry().spoon)?;
            &mut robot_driver
        }
    };
    let (mut w, _) = restore(settled, None, false);
    let parts = driver.parts();
    let mut poses = Vec::with_capacity(parts.len());
    let (t0, t_end) = (driver.t0(), driver.t_end());
    driver.poses(t0, &mut poses)?;
    let friction = settled.scene().config().food().friction;
    let (bodies, _) = insert_parts(&mut w, &parts, &poses, friction);
    let dt = w.integration_parameters.dt as f64;
    for step in 0..steps {
        let t = (t0 + (step + 1) as f64 * dt).min(t_end);
        driver.poses(t, &mut poses)?;
        for (k, h) in bodies.iter().enumerate() {
            w.bodies[*h].set_next_kinematic_position(convert::pose(&poses[k]));
        }
        w.step();
    }
    Ok(wall0.elapsed().as_secs_f64())
}

/// How the step loop ended.
struct RunEnd {
    wall0: Instant,
    steps: usize,
    settle_steps: usize,
    settled: bool,
    max_speed: f64,
}

fn run(
    settled: &SettledScene,
    driver: &mut dyn Driver,
    opts: &RolloutOptions,
    observer: &mut dyn RolloutObserver,
) -> Result<RolloutRecord, RolloutError> {
    let wall0 = Instant::now();
    let cfg = settled.scene().config();
    // the scene refuses `freeze.enabled` for clumps; an override cannot force it
    let freeze_on = opts.freeze.unwrap_or(cfg.freeze.enabled) && cfg.food().shape.can_freeze();
    let (w, grains) = restore(settled, opts.perturb_seed, freeze_on);
    let restore_s = wall0.elapsed().as_secs_f64();
    let mut r = Run::set_up(settled, w, grains, driver, opts, freeze_on)?;
    r.timings.restore_s = restore_s;
    observer.start(&RolloutStart {
        attempt: &opts.attempt,
        scene: settled.scene(),
        parts: &r.parts,
        spoon_index: r.spoon_idx,
    });
    let end = step_loop(&mut r, driver, opts, wall0, observer)?;
    Ok(r.into_record(opts, driver, end, observer))
}

/// Steps along the trajectory, then settles (up to the cap, or until every
/// grain is slow), classifying after every step.
fn step_loop(
    r: &mut Run<'_>,
    driver: &mut dyn Driver,
    opts: &RolloutOptions,
    wall0: Instant,
    observer: &mut dyn RolloutObserver,
) -> Result<RunEnd, RolloutError> {
    let cfg = r.cfg;
    let dt = r.dt;
    let (t0, t_end) = (driver.t0(), driver.t_end());
    let n_traj = ((t_end - t0) / dt).ceil().max(0.0) as usize;
    let settle_cap = if opts.settle {
        (cfg.settle.cap_time / dt).ceil() as usize
    } else {
        0
    };
    let settle_min = (cfg.settle.min_time / dt).ceil() as usize;
    let mut settled_flag = !opts.settle;
    let mut settle_steps = 0usize;
    let mut step = 0usize;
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
        let tb = Instant::now();
        r.drive(driver, t)?;
        r.physics_step(t_rel);
        let max_speed = r.classify(t_rel);
        r.robot_contacts(t_rel, step);
        if r.freeze_on {
            r.freeze_update();
        }
        r.sample(t_rel, wall0, observer);
        r.timings.bookkeeping_s += tb.elapsed().as_secs_f64();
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
        if r.invalid
            .as_deref()
            .is_some_and(|s| s.contains("quarantined"))
        {
            break;
        }
    }
    let now = Instant::now();
    let t = &mut r.timings;
    t.trajectory_s = settle_start
        .unwrap_or(now)
        .duration_since(trajectory_start)
        .as_secs_f64();
    t.settle_s = settle_start
        .map(|s| now.duration_since(s).as_secs_f64())
        .unwrap_or(0.0);
    t.trajectory_steps = n_traj.min(step);
    t.settle_steps = settle_steps;
    t.bookkeeping_s -= t.physics_s;
    Ok(RunEnd {
        wall0,
        steps: step,
        settle_steps,
        settled: settled_flag,
        max_speed: max_speed_end,
    })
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
