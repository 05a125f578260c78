//! A seeded demonstration that looks drawn with a mouse: a chain of
//! overlapping minimum-jerk submovements through the scene's via points
//! (the usual model of human reaching), each aimed a little past its via
//! point and followed by a short correction (small overshoots), played at an
//! unevenly drifting speed, with a low-frequency hand wobble, sampled at a
//! fixed mouse polling period and rounded to whole pixels.

use psps::Trajectory;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use super::geometry::P2;
use super::World2d;

/// How many draws [`DemoGenerator::generate`] makes before it gives up looking for a
/// successful one (and returns the last draw).
pub const MAX_DRAWS: u64 = 64;

/// The `[demo_generator]` table of a scene file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGenerator {
    seed: u64,
    points: usize,
    sample_period_s: f64,
    via: Vec<P2>,
    via_jitter_px: f64,
    tremor_px: f64,
}

/// A validated demonstration generator (see [`DemoGenerator::generate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DemoGenerator {
    seed: u64,
    points: usize,
    sample_period_s: f64,
    via: Vec<P2>,
    via_jitter_px: f64,
    tremor_px: f64,
}

impl DemoGenerator {
    pub(super) fn from_raw(raw: RawGenerator, world: &World2d) -> Result<Self, (String, String)> {
        let f = |name: &str| format!("demo_generator.{name}");
        if raw.points < psps::MIN_WAYPOINTS {
            return Err((
                f("points"),
                format!(
                    "must be at least {}, found {}",
                    psps::MIN_WAYPOINTS,
                    raw.points
                ),
            ));
        }
        if !(raw.sample_period_s.is_finite() && raw.sample_period_s >= 0.001) {
            return Err((
                f("sample_period_s"),
                format!(
                    "must be at least 0.001 s (times are written in whole ms), found {}",
                    raw.sample_period_s
                ),
            ));
        }
        if raw.via.is_empty() {
            return Err((
                f("via"),
                "needs at least one point (the last is where the demo ends)".into(),
            ));
        }
        if let Some(p) = raw
            .via
            .iter()
            .find(|p| !(p[0].is_finite() && p[1].is_finite() && world.on_map(**p)))
        {
            return Err((f("via"), format!("{p:?} is not on the map")));
        }
        for (name, v) in [
            ("via_jitter_px", raw.via_jitter_px),
            ("tremor_px", raw.tremor_px),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((f(name), format!("must be a number of px >= 0, found {v}")));
            }
        }
        Ok(Self {
            seed: raw.seed,
            points: raw.points,
            sample_period_s: raw.sample_period_s,
            via: raw.via,
            via_jitter_px: raw.via_jitter_px,
            tremor_px: raw.tremor_px,
        })
    }

    /// The seed of the bundled demonstration (`assets/demos/feeding-2d.csv`).
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Number of waypoints a demonstration has.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Mouse polling period (s): the time between waypoints.
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }
}

/// A standard normal draw (Box-Muller; rand's own distributions are in
/// rand_distr, which we do not depend on).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random();
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The minimum-jerk profile: 0 at s <= 0, 1 at s >= 1, zero velocity and
/// acceleration at both ends.
fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

/// One submovement: displacement `d` (px) over `[start, start + duration]` (model s).
struct Sub {
    start: f64,
    duration: f64,
    d: P2,
}

impl DemoGenerator {
    /// A mouse-like demonstration in `world`, drawn from `seed`: the
    /// generator's `demo_generator.points` waypoints at `sample_period_s`
    /// spacing starting at t = 0 s, channels `x`, `y` in whole px. Same seed,
    /// same bits.
    ///
    /// Draws are repeated (ChaCha8 stream 0, 1, ... of `seed`) until one
    /// succeeds by [`World2d::check`], at most [`MAX_DRAWS`] times; with the
    /// bundled scene the first draw nearly always succeeds.
    pub fn generate(&self, world: &World2d, seed: u64) -> Trajectory {
        let mut last = None;
        for stream in 0..MAX_DRAWS {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream);
            let traj = draw(self, world, &mut rng);
            let report = world
                .check_trajectory(&traj)
                .expect("the generator writes channels x, y");
            if report.success {
                return traj;
            }
            last = Some(traj);
        }
        last.expect("MAX_DRAWS > 0")
    }
}

fn draw(g: &DemoGenerator, world: &World2d, rng: &mut ChaCha8Rng) -> Trajectory {
    // Where the hand means to go: the start, then the via points, displaced
    // per draw (the end point less, so that it stays in the target).
    let mut via = vec![world.start];
    let k_last = g.via.len() - 1;
    for (k, p) in g.via.iter().enumerate() {
        let r = g.via_jitter_px * if k == k_last { 0.3 } else { 1.0 } * rng.random::<f64>().sqrt();
        let a = std::f64::consts::TAU * rng.random::<f64>();
        via.push([p[0] + r * a.cos(), p[1] + r * a.sin()]);
    }

    // Submovements: a primary aimed past each via point, then a correction.
    let mut subs = Vec::new();
    let mut t = 0.0;
    for w in via.windows(2) {
        let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
        let len = d[0].hypot(d[1]);
        let (dir, perp) = if len > 0.0 {
            ([d[0] / len, d[1] / len], [-d[1] / len, d[0] / len])
        } else {
            ([0.0, 0.0], [0.0, 0.0])
        };
        let over = (rng.random_range(0.03..0.07) * len).clamp(1.0, 8.0);
        let side = 1.2 * normal(rng);
        let o = [
            dir[0] * over + perp[0] * side,
            dir[1] * over + perp[1] * side,
        ];
        let duration = (0.30 + 0.0016 * len) * rng.random_range(0.8..1.3);
        subs.push(Sub {
            start: t,
            duration,
            d: [d[0] + o[0], d[1] + o[1]],
        });
        subs.push(Sub {
            start: t + duration * rng.random_range(0.75..0.95),
            duration: rng.random_range(0.14..0.26),
            d: [-o[0], -o[1]],
        });
        // The next movement starts before this one has ended (blended
        // corners), sometimes after a short pause.
        t += duration * rng.random_range(0.6..0.9);
        if rng.random::<f64>() < 0.3 {
            t += rng.random_range(0.05..0.2);
        }
    }
    let end = subs
        .iter()
        .map(|s| s.start + s.duration)
        .fold(0.0, f64::max);
    let position = |tau: f64| {
        let mut p = via[0];
        for s in &subs {
            let f = min_jerk((tau - s.start) / s.duration);
            p[0] += s.d[0] * f;
            p[1] += s.d[1] * f;
        }
        p
    };

    // The clock: holds at both ends, and an unevenly drifting speed between.
    let n = g.points;
    let dt = g.sample_period_s;
    let total = (n - 1) as f64 * dt;
    let hold0 = rng.random_range(0.08f64..0.2).min(0.1 * total);
    let hold1 = rng.random_range(0.1f64..0.25).min(0.1 * total);
    let mut speed = Vec::with_capacity(n);
    let mut a = 0.0;
    for _ in 0..n {
        a = 0.97 * a + (1.0 - 0.97f64 * 0.97).sqrt() * normal(rng);
        speed.push((0.35 * a).exp());
    }
    let moving: Vec<bool> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            t > hold0 && t < total - hold1
        })
        .collect();
    let speed_sum: f64 = (0..n).filter(|&i| moving[i]).map(|i| speed[i]).sum();
    let mut clock = 0.0;
    let mut tau = Vec::with_capacity(n);
    for i in 0..n {
        if moving[i] {
            clock += speed[i] / speed_sum * end;
        }
        tau.push(if i + 1 == n { end } else { clock.min(end) });
    }

    // Hand wobble (AR(1), per axis), then whole pixels.
    let rho: f64 = 0.92;
    let kick = (1.0 - rho * rho).sqrt() * g.tremor_px;
    let (mut ex, mut ey) = (0.0, 0.0);
    let mut xs = Vec::with_capacity(n);
    let mut ys = Vec::with_capacity(n);
    for (i, &tau_i) in tau.iter().enumerate() {
        if i > 0 {
            ex = rho * ex + kick * normal(rng);
            ey = rho * ey + kick * normal(rng);
        }
        let p = position(tau_i);
        xs.push((p[0] + ex).round().clamp(0.0, world.width));
        ys.push((p[1] + ey).round().clamp(0.0, world.height));
    }
    // Times in whole ms, so the CSV is short and exact.
    let times: Vec<f64> = (0..n)
        .map(|i| (i as f64 * dt * 1000.0).round() / 1000.0)
        .collect();
    Trajectory::from_columns(
        times,
        vec!["x".into(), "y".into()],
        vec![xs, ys],
        "<generated>",
    )
    .expect("a validated generator yields increasing times and finite values")
}
