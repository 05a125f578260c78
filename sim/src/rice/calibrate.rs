//! Calibration tests of a food preset, run at a scene's own physics
//! settings (rate, iterations, length unit, sleeping): the angle of repose
//! of a funnel pour on a plate (flank fit) and the loose bulk density (a cup
//! filled by rain, struck level). `psps calibrate` prints and writes them.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::na::{Isometry3, Point3};
use rapier3d::prelude::*;
use serde::Serialize;

use super::config::{FoodConfig, Pour, SceneError};
use super::geometry::Piece;
use super::particles::{GrainMaker, Grains, TAG_PARTICLE, TAG_STATIC};
use super::rolling::{self, RollingLaw};
use super::world::{piece_collider, RiceScene};
use crate::convert;

/// A measured target with its source.
#[derive(Debug, Clone, Serialize)]
pub struct Target {
    /// Lower end of the band.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Where the band comes from.
    pub source: &'static str,
}

impl Target {
    /// Whether `v` lies in the band.
    pub fn contains(&self, v: f64) -> bool {
        v >= self.lo && v <= self.hi
    }
}

/// The cited angle-of-repose band (deg) of a preset, by name; `None` when
/// no measurement is known to us.
pub fn repose_target(food_name: &str) -> Option<Target> {
    match food_name {
        "rice" => Some(Target {
            lo: 30.0,
            hi: 40.0,
            source: "US long-grain rough rice, 12-21% moisture: emptying 32.7-39.7 deg, piling 29.6-36.9 deg (Applied Engineering in Agriculture, doi 10.13031/aea.13156)",
        }),
        _ => None,
    }
}

/// The fill-fraction band of a random loose packing of spheres.
pub fn loose_fill_target() -> Target {
    Target {
        lo: 0.555,
        hi: 0.60,
        source: "random loose packing of uniform spheres: 0.555 at the loosest (Onoda and Liniger, Phys. Rev. Lett. 64, 2727, 1990) to about 0.60 for poured beds; random close packing is 0.64",
    }
}

/// A grain at the end of a test: centre (m) and radius (m).
pub type GrainRow = [f64; 4];

/// The angle of repose of a funnel pour on a plate.
#[derive(Debug, Clone, Serialize)]
pub struct Repose {
    /// Flank angle (deg) from a straight-line fit of the heap's surface
    /// profile between 20% and 80% of its height; `None`: no heap (fewer
    /// than three profile bins in that range).
    pub angle_deg: Option<f64>,
    /// atan(height / plate radius) (deg): the cone through the peak and the
    /// plate's rim.
    pub cone_angle_deg: f64,
    /// Heap height above the glued base layer (m).
    pub height_m: f64,
    /// Top of the highest grain above the plate (m): the profile's peak
    /// (`height_m` plus the base layer's 2 r).
    pub peak_z_m: f64,
    /// Plate radius (m).
    pub plate_radius_m: f64,
    /// Grains poured.
    pub poured: usize,
    /// Grains left on the plate (the rest fell off its rim).
    pub on_plate: usize,
    /// The surface profile: (distance from the axis, surface height) (m)
    /// per bin of one grain radius.
    pub profile: Vec<(f64, f64)>,
    /// The fitted flank: height = a + b x distance over [from, to] (m).
    pub fit: Option<Fit>,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Whether every grain fell asleep before the cap.
    pub settled: bool,
    /// The grains on the plate at the end (x, y, z, radius; m).
    #[serde(skip)]
    pub grains: Vec<GrainRow>,
}

/// A straight-line fit of the flank.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Fit {
    /// Intercept (m).
    pub a: f64,
    /// Slope (m/m).
    pub b: f64,
    /// First distance fitted (m).
    pub from: f64,
    /// Last distance fitted (m).
    pub to: f64,
    /// Bins fitted.
    pub bins: usize,
}

/// Funnel-pour parameters.
#[derive(Debug, Clone, Copy)]
pub struct ReposeOptions {
    /// Grains to pour.
    pub grains: usize,
    /// Seed of the drop positions.
    pub seed: u64,
    /// Most settling time after the last grain (s).
    pub settle_cap_s: f64,
}

impl Default for ReposeOptions {
    fn default() -> Self {
        ReposeOptions {
            grains: 3000,
            seed: 0,
            settle_cap_s: 4.0,
        }
    }
}

/// Pours `opts.grains` grains of `food` onto a plate covered by one layer of
/// glued grains (a rough base) through a funnel (an outlet of
/// 2.5 grain radii, kept 4 radii above the heap's top, up to two grains a
/// step) onto a level plate
/// of the scene's friction, settles them, and fits the heap's flank. The
/// plate's radius is 0.8 x the base of a 35 deg cone holding the grains at
/// 0.6 fill, so a heap steep enough sheds grains over the rim (they are
/// removed). Same seed, same bits.
pub fn angle_of_repose(scene: &RiceScene, food: &FoodConfig, opts: &ReposeOptions) -> Repose {
    let start = Instant::now();
    let cfg = scene.config();
    let mut w = scene.new_world();
    let r = food.radius;
    let grain_v = super::config::grain_volume_m3(food);
    let cone_r = (3.0 * opts.grains as f64 * grain_v
        / (0.6 * std::f64::consts::PI * 35f64.to_radians().tan()))
    .cbrt();
    let plate_r = 0.8 * cone_r;
    let plate = Piece::Cylinder {
        pose: Isometry3::translation(0.0, 0.0, -0.005),
        radius: plate_r,
        half_height: 0.005,
    };
    w.insert_collider(
        piece_collider(&plate, &Isometry3::identity())
            .friction(food.friction as f32)
            .restitution(0.0)
            .user_data(TAG_STATIC),
        None,
    );
    // a rough base: one layer of grains glued to the plate (a hexagonal
    // lattice), as in fixed-base repose tests; they count as grains for the
    // rolling law (rolling radius r/2)
    let pitch = 2.0 * r;
    let rows = (plate_r / (pitch * 0.866)).ceil() as i64;
    for iy in -rows..=rows {
        let y = iy as f64 * pitch * 0.866;
        let off = if iy.rem_euclid(2) == 1 {
            pitch / 2.0
        } else {
            0.0
        };
        let cols = (plate_r / pitch).ceil() as i64 + 1;
        for ix in -cols..=cols {
            let x = ix as f64 * pitch + off;
            if (x * x + y * y).sqrt() > plate_r - r {
                continue;
            }
            w.insert_collider(
                grain_collider(food)
                    .translation(Vector::new(x as f32, y as f32, r as f32))
                    .user_data(TAG_PARTICLE | u64::MAX as u128),
                None,
            );
        }
    }
    let act = Grains::activation(&cfg.physics);
    let mut grains = Grains::new(r, food);
    let maker = GrainMaker::new(food);
    let law = RollingLaw::of(food);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let dt = w.integration_parameters.dt as f64;
    let outlet = 2.5 * maker.reach();
    let cap = (opts.settle_cap_s / dt).ceil() as usize;
    let mut poured = 0usize;
    let mut steps = 0usize;
    let mut since_last = 0usize;
    let mut settled = false;
    let mut funnel = |rng: &mut ChaCha8Rng| {
        let (a, s) = (
            rng.random_range(0.0..std::f64::consts::TAU),
            rng.random_range(0.0..=1.0f64).sqrt() * outlet,
        );
        (s * a.cos(), s * a.sin())
    };
    while since_last < cap {
        if poured < opts.grains {
            let pour = SlowPour {
                maker: &maker,
                act: &act,
                floor_z: 2.0 * r,
            };
            poured += pour.drop(
                &mut w,
                &mut grains,
                &mut rng,
                &mut funnel,
                opts.grains - poured,
            );
        } else {
            since_last += 1;
        }
        rolling::step(&mut w, law.as_ref());
        steps += 1;
        // grains off the plate's rim leave the world
        for i in 0..grains.len() {
            if !grains.lost[i] && (grains.position(&w, i).z as f64) < -0.05 {
                grains.remove_lost(&mut w, i);
            }
        }
        if poured == opts.grains && steps.is_multiple_of(10) && grains.awake_count(&w) == 0 {
            settled = true;
            break;
        }
    }
    let rows = live_rows(&grains, &w, &maker, |p| p[2] > r);
    let (profile, fit) = flank(&rows, r, plate_r);
    let peak_z_m = profile.iter().map(|b| b.1).fold(0.0, f64::max);
    let height_m = peak_z_m - 2.0 * r;
    Repose {
        angle_deg: fit.map(|f| (-f.b).atan().to_degrees()),
        cone_angle_deg: (height_m / plate_r).atan().to_degrees(),
        height_m,
        peak_z_m,
        plate_radius_m: plate_r,
        poured,
        on_plate: rows.len() / maker.shape.balls(),
        profile,
        fit,
        sim_time_s: steps as f64 * dt,
        wall_time_s: start.elapsed().as_secs_f64(),
        settled,
        grains: rows,
    }
}

/// A slow pour from above: each step up to two new grains at horizontal
/// positions drawn by a sampler (six tries), four radii above the top of
/// the grains at rest (slower than 5 cm/s; `floor_z` when none rests),
/// never within reach of a falling grain.
struct SlowPour<'a> {
    maker: &'a GrainMaker,
    act: &'a RigidBodyActivation,
    floor_z: f64,
}

impl SlowPour<'_> {
    /// Drops up to `left` grains (two at most); returns how many.
    fn drop(
        &self,
        w: &mut PhysicsWorld,
        grains: &mut Grains,
        rng: &mut ChaCha8Rng,
        spot: &mut dyn FnMut(&mut ChaCha8Rng) -> (f64, f64),
        left: usize,
    ) -> usize {
        let r = self.maker.reach();
        let reach2 = (2.05 * r).powi(2) as f32;
        // the top of the resting grains, and the falling ones
        let mut top = self.floor_z;
        let mut falling = Vec::new();
        for i in 0..grains.len() {
            if grains.lost[i] {
                continue;
            }
            let p = grains.position(w, i);
            if grains.speed(w, i) < 0.05 {
                top = top.max(p.z as f64 + r);
            } else {
                falling.push(p);
            }
        }
        let mut dropped = 0;
        for _ in 0..6 {
            if dropped == 2 || dropped == left {
                break;
            }
            let (x, y) = spot(rng);
            let p = Vector::new(x as f32, y as f32, (top + 4.0 * r) as f32);
            if falling.iter().any(|q| (*q - p).length_squared() < reach2) {
                continue;
            }
            let rot = self.maker.orientation(rng);
            grains.insert(w, p, rot, self.maker, self.act);
            falling.push(p);
            dropped += 1;
        }
        dropped
    }
}

fn grain_collider(food: &FoodConfig) -> ColliderBuilder {
    ColliderBuilder::ball(food.radius as f32)
        .density(food.density as f32)
        .friction(food.friction as f32)
        .restitution(food.restitution as f32)
}

/// The balls of the live grains whose centre `keep`s: one row per ball
/// (a clump gives 2-3 rows).
fn live_rows(
    grains: &Grains,
    w: &PhysicsWorld,
    maker: &GrainMaker,
    keep: impl Fn(&[f64; 3]) -> bool,
) -> Vec<GrainRow> {
    let r = maker.radius;
    (0..grains.len())
        .filter(|i| !grains.lost[*i])
        .filter(|i| keep(&convert::to_arr(grains.position(w, *i))))
        .flat_map(|i| ball_rows(grains, w, i, r))
        .collect()
}

/// The balls of grain `i`: (x, y, z, radius) each (m).
fn ball_rows(grains: &Grains, w: &PhysicsWorld, i: usize, r: f64) -> Vec<GrainRow> {
    let body = grains.bodies[i].map(|h| &w.bodies[h]);
    match body {
        Some(b) if b.colliders().len() > 1 => b
            .colliders()
            .iter()
            .map(|c| {
                let p = convert::to_arr(w.colliders[*c].translation());
                [p[0], p[1], p[2], r]
            })
            .collect(),
        _ => {
            let p = convert::to_arr(grains.position(w, i));
            vec![[p[0], p[1], p[2], r]]
        }
    }
}

/// The heap's surface profile (the highest grain top per radial bin of one
/// radius) and a least-squares line through the bins outside the peak (the
/// highest bin) between 20% and 80% of the heap's height above the base
/// layer (tops at 2 r). Bins inside the peak are left out: a dip at the
/// funnel's axis lies in the same height range and would drag the slope
/// down (a 3000-clump pour read 22.6 deg with them, 34.1 without).
fn flank(rows: &[GrainRow], r: f64, plate_r: f64) -> (Vec<(f64, f64)>, Option<Fit>) {
    let nb = (plate_r / r).ceil() as usize + 1;
    let mut top = vec![f64::NEG_INFINITY; nb];
    for g in rows {
        let rho = (g[0] * g[0] + g[1] * g[1]).sqrt();
        let k = ((rho / r) as usize).min(nb - 1);
        top[k] = top[k].max(g[2] + r);
    }
    let profile: Vec<(f64, f64)> = top
        .iter()
        .enumerate()
        .filter(|(_, h)| h.is_finite())
        .map(|(k, h)| ((k as f64 + 0.5) * r, *h))
        .collect();
    let base = 2.0 * r;
    let h_max = profile.iter().map(|b| b.1).fold(base, f64::max) - base;
    let peak = (0..profile.len())
        .max_by(|&i, &j| profile[i].1.total_cmp(&profile[j].1).then(j.cmp(&i)))
        .unwrap_or(0);
    let pts: Vec<(f64, f64)> = profile[peak..]
        .iter()
        .copied()
        .filter(|(_, h)| *h - base >= 0.2 * h_max && *h - base <= 0.8 * h_max)
        .collect();
    if pts.len() < 3 || h_max < 4.0 * r {
        return (profile, None);
    }
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return (profile, None);
    }
    let b = sxy / sxx;
    let fit = Fit {
        a: my - b * mx,
        b,
        from: pts[0].0,
        to: pts[pts.len() - 1].0,
        bins: pts.len(),
    };
    (profile, Some(fit))
}

/// The loose bulk density of a cup filled by rain and struck level.
#[derive(Debug, Clone, Serialize)]
pub struct Bulk {
    /// Grains whose centre lies inside the cup, below its rim.
    pub in_cup: usize,
    /// Grain volume in the cup over the cup's inner volume.
    pub fill_fraction: f64,
    /// fill_fraction x the grain density (kg/m^3).
    pub bulk_density: f64,
    /// Grains poured: 0.98 of the cup's volume in grains, so that any
    /// packing looser than 0.98 overflows.
    pub poured: usize,
    /// Grains struck off: centre above the rim, in the collar (poured - in_cup).
    pub struck_off: usize,
    /// Whether the cup overflowed (grains above the rim before the strike):
    /// only then is the fill fraction the loose bulk's, and not a lower
    /// bound.
    pub overflowed: bool,
    /// Fill fraction of the pile's core (the settle report's: away from
    /// the walls, 2 r above the floor to 3 r below the heap's surface).
    pub core_fill_fraction: Option<f64>,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Whether the pour came to rest before its cap.
    pub settled: bool,
    /// The grains kept (struck level), one row per ball.
    #[serde(skip)]
    pub grains: Vec<GrainRow>,
}

/// Rains grains of the scene's food into its source container (the cup)
/// until it overflows (0.98 of its volume in grains), with a collar on it
/// (its walls raised by half its depth) that holds the overfill, settles
/// them, strikes it level at the rim (grains with their centre above it
/// leave) and measures the fill fraction of what stays.
pub fn loose_bulk_density(scene: &RiceScene, seed: u64) -> Result<Bulk, SceneError> {
    let start = Instant::now();
    let mut cfg = scene.config().clone();
    let src = &scene.geometry().source;
    let grain_v = super::config::grain_volume_m3(cfg.food());
    let cup_v = src.inner_area() * (src.rim_z - src.floor_top_z);
    cfg.particles.count = (0.98 * cup_v / grain_v).floor() as usize;
    cfg.particles.fill_mass_g = None;
    // a collar: the walls raised by half the cup's depth hold the overfill
    // (the pile fits them at the densest packing), the strike is at the rim
    cfg.source.depth *= 1.5;
    cfg.particles.packing = 0.74;
    cfg.particles.pour = Pour::Rain;
    let filled = RiceScene::spoon_only(cfg, scene.file())?;
    let settled = filled.settle(seed);
    // the grains whose centre stays in the cup, one row per ball
    let (w, grains) = settled.restore();
    let food = scene.config().food();
    let kept = live_rows(&grains, &w, &GrainMaker::new(food), |p| {
        src.contains(&Point3::new(p[0], p[1], p[2]), 0.0)
    });
    let in_cup = kept.len() / food.shape.balls();
    let fill = in_cup as f64 * grain_v / cup_v;
    let density = food.density;
    let poured = settled.report.particles;
    Ok(Bulk {
        struck_off: poured - in_cup,
        overflowed: in_cup < poured,
        core_fill_fraction: settled.report.fill_fraction,
        in_cup,
        fill_fraction: fill,
        bulk_density: fill * density,
        poured,
        wall_time_s: start.elapsed().as_secs_f64(),
        settled: settled.report.settled,
        grains: kept,
    })
}

/// The spoon test: a level spoon heaped by a slow pour and held still, then
/// tilted tip down until the heap slides off.
#[derive(Debug, Clone, Serialize)]
pub struct SpoonTest {
    /// Grains poured over the bowl (about twice what it holds struck level).
    pub poured: usize,
    /// Grains on the bowl after the hold (centre over its inner footprint,
    /// grown by a radius, and above its floor; the rest fell off).
    pub held: usize,
    /// Their mass (g).
    pub held_g: f64,
    /// Of that, the grains with their centre below the rim (g): the struck-level part.
    pub level_g: f64,
    /// How long the heaped spoon was held still after the last grain (s).
    pub hold_s: f64,
    /// Whether every grain was asleep at the end of the hold.
    pub settled: bool,
    /// Tilt rate, tip down about the spoon's cross axis through the bowl's centre (deg/s).
    pub tilt_rate_deg_s: f64,
    /// The tilt (deg) at which the heap slides: a tenth of the held mass
    /// has left the bowl; `None` if it never did up to 90 deg.
    pub slide_angle_deg: Option<f64>,
    /// The tilt (deg) at which half the held mass has left the bowl.
    pub half_gone_angle_deg: Option<f64>,
    /// (tilt in deg, mass on the bowl in g) at every whole degree.
    pub tilt_curve: Vec<(f64, f64)>,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// The grains on the bowl at the end of the hold (x, y, z, radius; m,
    /// world frame, the bowl's centre at the origin's height `bowl_z`).
    #[serde(skip)]
    pub grains: Vec<GrainRow>,
}

/// Spoon-test parameters.
#[derive(Debug, Clone, Copy)]
pub struct SpoonOptions {
    /// Seed of the drop positions.
    pub seed: u64,
    /// Least hold after the last grain (s); the hold goes on (up to 4 s)
    /// until every grain sleeps.
    pub hold_s: f64,
    /// Tilt rate (deg/s).
    pub tilt_rate_deg_s: f64,
}

impl Default for SpoonOptions {
    fn default() -> Self {
        SpoonOptions {
            seed: 0,
            hold_s: 1.0,
            tilt_rate_deg_s: 10.0,
        }
    }
}

/// Heaps the scene's spoon (its bowl level, alone in the world) by a slow
/// pour over the bowl's inner footprint, holds it still, counts the mass
/// kept, then tilts it tip down (toward the low tip wall, the way a spoon
/// is tipped to pour) and records the mass on the bowl against the tilt.
/// Grains that fall off leave the world. Same seed, same bits.
pub fn spoon_test(scene: &RiceScene, food: &FoodConfig, opts: &SpoonOptions) -> SpoonTest {
    let start = Instant::now();
    let cfg = scene.config();
    let spoon = &scene.geometry().spoon;
    let mut w = scene.new_world();
    let r = food.radius;
    let bc = nalgebra_vec(spoon.bowl_center);
    let bowl = rapier3d::na::Vector3::new(0.0, 0.0, 0.1);
    // the mount pose with the bowl's centre at `bowl`, tilted tip down by `deg`
    let mount = |deg: f64| {
        let rot = rapier3d::na::UnitQuaternion::from_axis_angle(
            &rapier3d::na::Vector3::y_axis(),
            deg.to_radians(),
        );
        Isometry3::from_parts((bowl - rot * bc).into(), rot)
    };
    let body = w
        .bodies
        .insert(RigidBodyBuilder::kinematic_position_based().pose(convert::pose(&mount(0.0))));
    for p in &spoon.pieces {
        let c = piece_collider(p, &Isometry3::identity())
            .friction(food.friction as f32)
            .restitution(0.0)
            .user_data(TAG_STATIC);
        w.colliders.insert_with_parent(c, body, &mut w.bodies);
    }
    let [lo, hi] = [spoon.inner_min, spoon.inner_max];
    let rim_local = spoon.bowl_center[2] + cfg.spoon.bowl_depth / 2.0;
    let grain_v = super::config::grain_volume_m3(food);
    let inner_v = (hi[0] - lo[0]) * (hi[1] - lo[1]) * cfg.spoon.bowl_depth;
    let to_pour = ((2.0 * inner_v / grain_v).ceil() as usize).max(10);
    let act = Grains::activation(&cfg.physics);
    let mut grains = Grains::new(r, food);
    let maker = GrainMaker::new(food);
    let law = RollingLaw::of(food);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let dt = w.integration_parameters.dt as f64;
    let big = maker.reach();
    let (half_l, half_w) = (
        ((hi[0] - lo[0]) / 2.0 - big).max(0.0),
        ((hi[1] - lo[1]) / 2.0 - big).max(0.0),
    );
    let mut over_bowl = |rng: &mut ChaCha8Rng| {
        (
            rng.random_range(-half_l..=half_l),
            rng.random_range(-half_w..=half_w),
        )
    };
    let pour = SlowPour {
        maker: &maker,
        act: &act,
        floor_z: bowl.z - cfg.spoon.bowl_depth / 2.0,
    };
    // the grains on the bowl, in the spoon's frame at tilt `deg`
    let on_bowl = |w: &PhysicsWorld, grains: &Grains, deg: f64| -> Vec<usize> {
        let inv = mount(deg).inverse();
        (0..grains.len())
            .filter(|&i| {
                if grains.lost[i] {
                    return false;
                }
                let q = inv * Point3::from(nalgebra_vec(convert::to_arr(grains.position(w, i))));
                q.x >= lo[0] - r
                    && q.x <= hi[0] + r
                    && q.y >= lo[1] - r
                    && q.y <= hi[1] + r
                    && q.z >= lo[2]
            })
            .collect()
    };
    let drop_lost = |w: &mut PhysicsWorld, grains: &mut Grains| {
        for i in 0..grains.len() {
            if !grains.lost[i] && (grains.position(w, i).z as f64) < bowl.z - 0.05 {
                grains.remove_lost(w, i);
            }
        }
    };
    let mut poured = 0usize;
    let mut steps = 0usize;
    while poured < to_pour {
        poured += pour.drop(
            &mut w,
            &mut grains,
            &mut rng,
            &mut over_bowl,
            to_pour - poured,
        );
        rolling::step(&mut w, law.as_ref());
        drop_lost(&mut w, &mut grains);
        steps += 1;
    }
    // hold still
    let (least, most) = (
        (opts.hold_s / dt).ceil() as usize,
        (4.0f64.max(opts.hold_s) / dt).ceil() as usize,
    );
    let mut held_steps = 0usize;
    let mut settled = false;
    while held_steps < most {
        rolling::step(&mut w, law.as_ref());
        drop_lost(&mut w, &mut grains);
        steps += 1;
        held_steps += 1;
        if held_steps >= least && grains.awake_count(&w) == 0 {
            settled = true;
            break;
        }
    }
    let held_ix = on_bowl(&w, &grains, 0.0);
    let g_each = super::config::grain_mass_g(food);
    let rows: Vec<GrainRow> = held_ix
        .iter()
        .flat_map(|&i| ball_rows(&grains, &w, i, r))
        .collect();
    let level = held_ix
        .iter()
        .filter(|&&i| {
            let q = mount(0.0).inverse()
                * Point3::from(nalgebra_vec(convert::to_arr(grains.position(&w, i))));
            q.z <= rim_local
        })
        .count();
    let held = held_ix.len();
    // tilt, tip down
    let per_step = opts.tilt_rate_deg_s * dt;
    let mut deg = 0.0f64;
    let mut curve = vec![(0.0, held as f64 * g_each)];
    let (mut slide, mut half) = (None, None);
    while deg < 90.0 && half.is_none() {
        deg = (deg + per_step).min(90.0);
        w.bodies[body].set_next_kinematic_position(convert::pose(&mount(deg)));
        rolling::step(&mut w, law.as_ref());
        drop_lost(&mut w, &mut grains);
        steps += 1;
        let n = on_bowl(&w, &grains, deg).len();
        if slide.is_none() && (n as f64) <= 0.9 * held as f64 {
            slide = Some(deg);
        }
        if (n as f64) <= 0.5 * held as f64 {
            half = Some(deg);
        }
        if deg.floor() > curve.last().map_or(0.0, |c| c.0) || half.is_some() {
            curve.push((deg, n as f64 * g_each));
        }
    }
    SpoonTest {
        poured,
        held,
        held_g: held as f64 * g_each,
        level_g: level as f64 * g_each,
        hold_s: held_steps as f64 * dt,
        settled,
        tilt_rate_deg_s: opts.tilt_rate_deg_s,
        slide_angle_deg: slide,
        half_gone_angle_deg: half,
        tilt_curve: curve,
        sim_time_s: steps as f64 * dt,
        wall_time_s: start.elapsed().as_secs_f64(),
        grains: rows,
    }
}

fn nalgebra_vec(a: [f64; 3]) -> rapier3d::na::Vector3<f64> {
    rapier3d::na::Vector3::new(a[0], a[1], a[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A heap of one grain per radial bin: a 35 deg cone with a dip at the
    /// funnel's axis (the first bins at 40-55% of the height, inside the
    /// fitted height range), as a full clump pour leaves it.
    fn cone_with_a_dip(r: f64) -> Vec<GrainRow> {
        let slope = 35f64.to_radians().tan();
        let (base, h) = (2.0 * r, 40.0 * r);
        (0..70)
            .filter_map(|k| {
                let rho = (k as f64 + 0.5) * r;
                let mut top = base + h - slope * rho;
                if k < 4 {
                    top = base + (0.4 + 0.05 * k as f64) * h;
                }
                (top > base).then_some([rho, 0.0, top - r, r])
            })
            .collect()
    }

    #[test]
    fn the_flank_fit_leaves_out_a_dip_inside_the_peak() {
        let r = 0.003;
        let rows = cone_with_a_dip(r);
        let (profile, fit) = flank(&rows, r, 80.0 * r);
        let fit = fit.expect("a fit");
        let deg = (-fit.b).atan().to_degrees();
        assert!((deg - 35.0).abs() < 0.01, "fitted {deg} deg, want 35");
        // the peak is the 5th bin: every fitted bin lies beyond it
        let peak_x = (4.0 + 0.5) * r;
        assert!(fit.from > peak_x, "fit from {} m", fit.from);
        // the dip is in the profile and in the fitted height range: the old
        // fit (every bin in range) would have taken it in
        let h_max = profile.iter().map(|b| b.1).fold(0.0, f64::max) - 2.0 * r;
        let in_range = |h: f64| (0.2 * h_max..=0.8 * h_max).contains(&(h - 2.0 * r));
        assert!(profile[..4].iter().all(|b| in_range(b.1)));
    }
}
