//! The grains: dynamic balls, or frozen (body removed, collider kept as a
//! static one) while far from the robot and from moving grains. A frozen
//! grain is thawed (a new dynamic body at its pose) when a kinematic part
//! comes within a margin or a moving grain comes within reach; a dynamic
//! grain that stayed slow long enough, away from the robot, is frozen again.
//! This is per-grain sleeping: rapier sleeps whole islands, and a touching
//! pile is one island.

use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use rapier3d::prelude::*;

use super::config::{FoodConfig, FreezeConfig, GrainShape, PhysicsConfig};

/// Collider user-data tags: the high 64 bits say what a collider is, the
/// low 64 bits its index.
pub(crate) const TAG_PARTICLE: u128 = 1 << 64;
pub(crate) const TAG_STATIC: u128 = 2 << 64;
pub(crate) const TAG_KINEMATIC: u128 = 3 << 64;

/// Splits a user-data tag into (kind, index).
pub(crate) fn untag(u: u128) -> (u128, usize) {
    (u & !((1u128 << 64) - 1), (u & ((1u128 << 64) - 1)) as usize)
}

type Grid = HashMap<
    (i32, i32, i32),
    Vec<usize>,
    BuildHasherDefault<std::collections::hash_map::DefaultHasher>,
>;

/// How a grain of a food is built: a body and one ball collider (a
/// sphere), or 2-3 ball colliders in a row along the body's X axis (a
/// clump). Clumps get a random orientation, spheres draw nothing.
#[derive(Clone)]
pub(crate) struct GrainMaker {
    /// The ball collider (material set, no position).
    pub ball: ColliderBuilder,
    /// The grain's shape.
    pub shape: GrainShape,
    /// Ball radius (m).
    pub radius: f64,
    /// Balls' centres along the body's X axis (m).
    offsets: Vec<f32>,
}

impl GrainMaker {
    /// The maker for `food`, its balls with `friction` (the scene's: the
    /// food's own friction).
    pub fn new(food: &FoodConfig) -> Self {
        let r = food.radius;
        GrainMaker {
            ball: ColliderBuilder::ball(r as f32)
                .density(food.density as f32)
                .friction(food.friction as f32)
                .restitution(food.restitution as f32),
            shape: food.shape,
            radius: r,
            offsets: food
                .shape
                .offsets(r)
                .into_iter()
                .map(|o| o as f32)
                .collect(),
        }
    }

    /// Radius of the sphere around a grain's centre that holds it (m).
    pub fn reach(&self) -> f64 {
        self.shape.bounding_radius(self.radius)
    }

    /// A uniformly random orientation for a clump (Shoemake's method), drawn
    /// from `rng`; `None` (and no draw) for a sphere.
    pub fn orientation(&self, rng: &mut impl rand::Rng) -> Option<Rotation> {
        if self.shape == GrainShape::Sphere {
            return None;
        }
        let (u1, u2, u3): (f32, f32, f32) = (
            rng.random_range(0.0..1.0),
            rng.random_range(0.0..std::f32::consts::TAU),
            rng.random_range(0.0..std::f32::consts::TAU),
        );
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        Some(
            Rotation::from_xyzw(a * u2.sin(), a * u2.cos(), b * u3.sin(), b * u3.cos()).normalize(),
        )
    }
}

/// The grains of a world, with the freeze state of each.
#[derive(Clone)]
pub(crate) struct Grains {
    pub colliders: Vec<ColliderHandle>,
    /// `None`: frozen (or lost).
    pub bodies: Vec<Option<RigidBodyHandle>>,
    pub lost: Vec<bool>,
    /// Time each dynamic grain has been slower than the freeze speed (s).
    slow_time: Vec<f32>,
    /// Frozen grains by grid cell.
    grid: Grid,
    cell: f32,
    radius: f32,
    body_template: RigidBodyBuilder,
    /// Clumps: the centre is the body's (their first collider is off it for
    /// a clump of two); never frozen (the scene refuses it).
    clumps: bool,
}

impl Grains {
    /// The body every (re)created grain gets.
    pub fn body_builder(food: &FoodConfig) -> RigidBodyBuilder {
        RigidBodyBuilder::dynamic()
            .linear_damping(food.linear_damping as f32)
            .angular_damping(food.angular_damping as f32)
    }

    /// Activation (sleep) parameters for grains.
    pub fn activation(phys: &PhysicsConfig) -> RigidBodyActivation {
        let mut a = RigidBodyActivation::active();
        a.normalized_linear_threshold = (phys.sleep_speed / phys.length_unit) as f32;
        a.time_until_sleep = phys.sleep_time as f32;
        a
    }

    pub fn new(radius: f64, food: &FoodConfig) -> Self {
        let r = radius as f32;
        Grains {
            colliders: Vec::new(),
            bodies: Vec::new(),
            lost: Vec::new(),
            slow_time: Vec::new(),
            grid: Grid::default(),
            cell: 2.0 * r * 1.25,
            radius: r,
            body_template: Self::body_builder(food),
            clumps: food.shape != GrainShape::Sphere,
        }
    }

    /// Inserts a grain as a dynamic body at `p`, with its balls from `maker`
    /// (`rot`: a clump's orientation, from [`GrainMaker::orientation`]).
    pub fn insert(
        &mut self,
        w: &mut PhysicsWorld,
        p: Vector,
        rot: Option<Rotation>,
        maker: &GrainMaker,
        act: &RigidBodyActivation,
    ) {
        let i = self.colliders.len();
        let tag = TAG_PARTICLE | i as u128;
        let mut b = match rot {
            None => self.body_template.clone().translation(p).build(),
            Some(q) => self
                .body_template
                .clone()
                .pose(Pose::from_parts(p, q))
                .build(),
        };
        *b.activation_mut() = *act;
        let bh = w.bodies.insert(b);
        let ch = if maker.offsets.len() == 1 {
            w.colliders
                .insert_with_parent(maker.ball.clone().user_data(tag), bh, &mut w.bodies)
        } else {
            let mut first = None;
            for &o in &maker.offsets {
                let c = maker
                    .ball
                    .clone()
                    .translation(Vector::new(o, 0.0, 0.0))
                    .user_data(tag);
                let h = w.colliders.insert_with_parent(c, bh, &mut w.bodies);
                first.get_or_insert(h);
            }
            first.expect("a clump has balls")
        };
        self.colliders.push(ch);
        self.bodies.push(Some(bh));
        self.lost.push(false);
        self.slow_time.push(0.0);
    }

    pub fn len(&self) -> usize {
        self.colliders.len()
    }

    /// Grain centre (m).
    pub fn position(&self, w: &PhysicsWorld, i: usize) -> Vector {
        match (self.clumps, self.bodies[i]) {
            (true, Some(h)) => w.bodies[h].translation(),
            _ => w.colliders[self.colliders[i]].translation(),
        }
    }

    /// Grain speed (m/s); 0 for a frozen one.
    pub fn speed(&self, w: &PhysicsWorld, i: usize) -> f32 {
        match self.bodies[i] {
            Some(h) => w.bodies[h].linvel().length(),
            None => 0.0,
        }
    }

    fn key(&self, p: Vector) -> (i32, i32, i32) {
        (
            (p.x / self.cell).floor() as i32,
            (p.y / self.cell).floor() as i32,
            (p.z / self.cell).floor() as i32,
        )
    }

    /// Freezes grain `i` (a no-op if frozen or lost).
    pub fn freeze(&mut self, w: &mut PhysicsWorld, i: usize) {
        if self.lost[i] {
            return;
        }
        if let Some(h) = self.bodies[i].take() {
            w.remove_body_with_colliders(h, false);
            let k = self.key(self.position(w, i));
            self.grid.entry(k).or_default().push(i);
            self.slow_time[i] = 0.0;
        }
    }

    /// Thaws grain `i` (a no-op if dynamic or lost).
    pub fn thaw(&mut self, w: &mut PhysicsWorld, i: usize, act: &RigidBodyActivation) {
        if self.lost[i] || self.bodies[i].is_some() {
            return;
        }
        let c = self.colliders[i];
        let pose = *w.colliders[c].position();
        let k = self.key(pose.translation);
        if let Some(v) = self.grid.get_mut(&k) {
            if let Some(pos) = v.iter().position(|&j| j == i) {
                v.remove(pos);
            }
        }
        let mut b = self.body_template.clone().pose(pose).build();
        *b.activation_mut() = *act;
        let h = w.bodies.insert(b);
        w.colliders.set_parent(c, Some(h), &mut w.bodies);
        self.bodies[i] = Some(h);
        self.slow_time[i] = 0.0;
    }

    /// Removes a lost grain from the world.
    pub fn remove_lost(&mut self, w: &mut PhysicsWorld, i: usize) {
        if self.lost[i] {
            return;
        }
        if self.bodies[i].is_none() {
            let k = self.key(self.position(w, i));
            if let Some(v) = self.grid.get_mut(&k) {
                v.retain(|&j| j != i);
            }
        }
        self.lost[i] = true;
        if let Some(h) = self.bodies[i].take() {
            w.remove_body_with_colliders(h, true);
        } else {
            w.remove_collider(self.colliders[i]);
        }
    }

    /// Number of dynamic (not frozen, not lost) grains.
    pub fn dynamic_count(&self) -> usize {
        self.bodies.iter().filter(|b| b.is_some()).count()
    }

    /// Number of dynamic grains awake.
    pub fn awake_count(&self, w: &PhysicsWorld) -> usize {
        self.bodies
            .iter()
            .flatten()
            .filter(|h| !w.bodies[**h].is_sleeping())
            .count()
    }

    /// Thaws every frozen grain.
    pub fn thaw_all(&mut self, w: &mut PhysicsWorld, act: &RigidBodyActivation) {
        for i in 0..self.len() {
            self.thaw(w, i, act);
        }
    }

    /// Freezes every dynamic grain.
    pub fn freeze_all(&mut self, w: &mut PhysicsWorld) {
        for i in 0..self.len() {
            self.freeze(w, i);
        }
    }

    /// One step of the freeze manager, after a physics step of `dt` s.
    /// `hot` are world AABBs (already inflated by the margin) of the
    /// kinematic parts: frozen grains inside are thawed, dynamic grains
    /// inside are never frozen.
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    pub fn update(
        &mut self,
        w: &mut PhysicsWorld,
        cfg: &FreezeConfig,
        hot: &[Aabb],
        dt: f32,
        act: &RigidBodyActivation,
        scratch: &mut Vec<usize>,
        keep: &[bool],
    ) {
        scratch.clear();
        let near = |p: Vector, grow: f32| {
            hot.iter().any(|b| {
                p.x >= b.mins.x - grow
                    && p.x <= b.maxs.x + grow
                    && p.y >= b.mins.y - grow
                    && p.y <= b.maxs.y + grow
                    && p.z >= b.mins.z - grow
                    && p.z <= b.maxs.z + grow
            })
        };
        // 1. frozen grains near the robot (only boxes that reach the frozen grains)
        if !self.grid.is_empty() {
            let mut lo = Vector::splat(f32::INFINITY);
            let mut hi = Vector::splat(f32::NEG_INFINITY);
            for v in self.grid.values() {
                for &i in v {
                    let p = w.colliders[self.colliders[i]].translation();
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
            let inside = |p: Vector, b: &Aabb| {
                p.x >= b.mins.x
                    && p.x <= b.maxs.x
                    && p.y >= b.mins.y
                    && p.y <= b.maxs.y
                    && p.z >= b.mins.z
                    && p.z <= b.maxs.z
            };
            for b in hot {
                if b.mins.x > hi.x
                    || b.mins.y > hi.y
                    || b.mins.z > hi.z
                    || b.maxs.x < lo.x
                    || b.maxs.y < lo.y
                    || b.maxs.z < lo.z
                {
                    continue;
                }
                let k0 = self.key(b.mins.max(lo));
                let k1 = self.key(b.maxs.min(hi));
                let ncells =
                    (k1.0 - k0.0 + 1) as i64 * (k1.1 - k0.1 + 1) as i64 * (k1.2 - k0.2 + 1) as i64;
                if ncells as usize > self.grid.len() {
                    for v in self.grid.values() {
                        for &i in v {
                            if inside(w.colliders[self.colliders[i]].translation(), b) {
                                scratch.push(i);
                            }
                        }
                    }
                } else {
                    for x in k0.0..=k1.0 {
                        for y in k0.1..=k1.1 {
                            for z in k0.2..=k1.2 {
                                if let Some(v) = self.grid.get(&(x, y, z)) {
                                    for &i in v {
                                        if inside(w.colliders[self.colliders[i]].translation(), b) {
                                            scratch.push(i);
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        // 2. frozen grains touching a moving grain; 3. slow grains to freeze
        let reach = 2.0 * self.radius + 0.25 * self.radius;
        let mut to_freeze = Vec::new();
        for i in 0..self.len() {
            let Some(h) = self.bodies[i] else { continue };
            let b = &w.bodies[h];
            let v = b.linvel().length();
            let p = b.translation();
            if v > cfg.wake_speed as f32 && !self.grid.is_empty() {
                let k = self.key(p);
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            if let Some(c) = self.grid.get(&(k.0 + dx, k.1 + dy, k.2 + dz)) {
                                for &j in c {
                                    let q = w.colliders[self.colliders[j]].translation();
                                    if (q - p).length() <= reach {
                                        scratch.push(j);
                                    }
                                }
                            }
                        }
                    }
                }
            }
            if v < cfg.freeze_speed as f32 || b.is_sleeping() {
                self.slow_time[i] += dt;
                if self.slow_time[i] >= cfg.freeze_time as f32
                    && !keep[i]
                    && !near(p, 0.5 * cfg.robot_margin as f32)
                {
                    to_freeze.push(i);
                }
            } else {
                self.slow_time[i] = 0.0;
            }
        }
        scratch.sort_unstable();
        scratch.dedup();
        for &i in scratch.iter() {
            self.thaw(w, i, act);
        }
        for i in to_freeze {
            self.freeze(w, i);
        }
    }
}
