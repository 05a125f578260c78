//! Rollout speed of the rice-serving scene on one thread: realtime factor
//! (sim s per wall s), ms per step and µs per grain-step, per phase; the
//! cost of settling vs restoring the settled pile; and (with `--bias`) the
//! delivered mass with and without the speed-ups, on the same seeds.
//!
//! `cargo bench -p psps-sim --bench rollout [-- --bias [--seeds N]] [-- --scene PATH]`
//! `cargo bench -p psps-sim --bench rollout -- --demo-only --freeze off --repeat 7`: the
//! demo rollout's realtime factor, median and spread over identical rollouts
//! (the same bits each time; only the machine varies). Every rollout is
//! followed by a plain rapier world stepping the same grains along the same
//! motion for the same steps; "normalized" is the rollout's wall time over
//! that one's (1.0: the robot, the bookkeeping and the contact laws cost
//! nothing beyond rapier itself).

use std::path::{Path, PathBuf};
use std::time::Instant;

use psps_sim::rice::{
    plain_rapier_wall_s, rollout, rollout_spoon_path, Motion, RiceScene, RolloutOptions,
    RolloutRecord, SceneConfig, SettledScene, SpoonPath,
};

fn phases(rec: &RolloutRecord, cuts: &[(f64, &str)], n: usize, rate: f64) {
    let s = &rec.samples;
    let mut prev_t = 0.0;
    let mut prev_w = 0.0;
    let mut k = 0;
    let mut line = String::new();
    for (i, (end, name)) in cuts.iter().enumerate() {
        while k < s.t.len() && s.t[k] <= *end + 1e-9 {
            k += 1;
        }
        if k == 0 {
            continue;
        }
        let (t, w) = (s.t[k - 1], s.wall_s[k - 1]);
        let steps = ((t - prev_t) * rate).round().max(1.0);
        let ms = (w - prev_w) / steps * 1e3;
        let dynamic = s.dynamic_grains[k - 1];
        line += &format!(
            "  {name:<7} {:5.2}-{:5.2} s: {:6.3} ms/step {:6.3} us/grain-step ({} dynamic at end)\n",
            prev_t,
            t,
            ms,
            ms * 1e3 / n as f64,
            dynamic
        );
        prev_t = t;
        prev_w = w;
        let _ = i;
    }
    print!("{line}");
}

/// CPU time (s) this thread has used, from /proc/thread-self/stat (Linux;
/// clock ticks of 10 ms); `None` elsewhere. Unlike wall time it does not
/// grow when other processes share the cores.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // fields after the `(comm)`: state is field 3; utime, stime are 14, 15
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Runs `f`, returning its value and the thread CPU seconds it used.
fn cpu_timed<T>(f: impl FnOnce() -> T) -> (T, Option<f64>) {
    let c0 = thread_cpu_s();
    let v = f();
    let used = match (c0, thread_cpu_s()) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    (v, used)
}

fn report_cpu(rec: &RolloutRecord, cpu_s: Option<f64>) {
    if let Some(c) = cpu_s.filter(|c| *c > 0.0) {
        println!(
            "  CPU: {:.2} s of this thread => realtime x{:.2} per CPU second (wall x{:.2}; the two differ when other processes share the cores)",
            c,
            rec.sim_time_s / c,
            rec.sim_time_s / rec.wall_time_s
        );
    }
}

/// The rollout's wall time over that of a plain rapier world stepping the
/// same grains, driven along the same motion, for the same steps, measured
/// right after it (machine noise mostly cancels in the ratio).
fn report_normalized(settled: &SettledScene, motion: Motion<'_>, rec: &RolloutRecord) -> f64 {
    let steps = rec.timings.trajectory_steps + rec.timings.settle_steps;
    let plain = plain_rapier_wall_s(settled, motion, steps).unwrap();
    println!(
        "  normalized: x{:.3} (rollout wall {:.3} s / plain rapier {:.3} s for the same {} steps; plain realtime x{:.2})",
        rec.wall_time_s / plain,
        rec.wall_time_s,
        plain,
        steps,
        rec.sim_time_s / plain
    );
    rec.wall_time_s / plain
}

/// A fingerprint of the record's bits: every sample's region masses and
/// scale reading, and the final grain positions (equal fingerprints: the
/// same rollout, bit for bit).
fn fingerprint(rec: &RolloutRecord) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for (m, s) in rec.samples.masses.iter().zip(&rec.samples.scale_target_g) {
        for v in [
            m.spoon_g, m.target_g, m.source_g, m.table_g, m.floor_g, m.air_g, m.lost_g, *s,
        ] {
            v.to_bits().hash(&mut h);
        }
    }
    for p in &rec.final_positions {
        for v in p {
            v.to_bits().hash(&mut h);
        }
    }
    h.finish()
}

fn report(label: &str, rec: &RolloutRecord, cuts: &[(f64, &str)], rate: f64) {
    let s = rec.summary();
    println!(
        "{label}: fingerprint {:016x} over {} samples (masses, scale, final positions)",
        fingerprint(rec),
        rec.samples.t.len()
    );
    println!(
        "{label}: sim {:.2} s ({:.2} trajectory + {:.2} settle), wall {:.3} s => realtime x{:.2}; physics {:.3} s, bookkeeping {:.3} s, restore {:.4} s",
        rec.sim_time_s,
        rec.trajectory_time_s,
        rec.final_state.settle_time_s,
        rec.wall_time_s,
        rec.sim_time_s / rec.wall_time_s,
        rec.timings.physics_s,
        rec.timings.bookkeeping_s,
        rec.timings.restore_s
    );
    println!(
        "  masses: target {:.2} g (scale {:.2} g), spoon {:.2} g, source {:.2} g, spilled {:.2} g, lost {} grains; settled {}, valid {}",
        s.target_mass_g, s.scale_target_g, s.spoon_mass_g, s.source_mass_g, s.spilled_mass_g, s.lost_particles, s.settled, s.valid
    );
    phases(rec, cuts, rec.particles, rate);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bias = args.iter().any(|a| a == "--bias");
    let seeds: u64 = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(4);
    let scene_path: PathBuf = args
        .iter()
        .position(|a| a == "--scene")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
        });
    let mut cfg = SceneConfig::from_file(&scene_path).expect("scene");
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    if let Some(v) = arg("--rate") {
        cfg.physics.rate_hz = v.parse().unwrap();
    }
    if let Some(v) = arg("--iters") {
        cfg.physics.solver_iterations = v.parse().unwrap();
    }
    if let Some(v) = arg("--stab") {
        cfg.physics.stabilization_iterations = v.parse().unwrap();
    }
    if let Some(v) = arg("--pred") {
        cfg.physics.prediction_distance = v.parse().unwrap();
    }
    if let Some(v) = arg("--count") {
        cfg.particles.count = v.parse().unwrap();
    }
    if let Some(v) = arg("--freeze") {
        cfg.freeze.enabled = v == "on";
    }
    let path_only = args.iter().any(|a| a == "--path-only");
    let demo_only = args.iter().any(|a| a == "--demo-only");
    if let Some(v) = arg("--sleep") {
        cfg.physics.sleep_speed = v.parse().unwrap();
    }
    if let Some(v) = arg("--wake") {
        cfg.freeze.wake_speed = v.parse().unwrap();
    }
    if let Some(v) = arg("--margin") {
        cfg.freeze.robot_margin = v.parse().unwrap();
    }
    let freezes: Vec<bool> = match arg("--freeze") {
        Some(v) => vec![v == "on"],
        None if cfg.food().shape.can_freeze() => vec![false, true],
        None => vec![false],
    };
    let full = RiceScene::from_config(cfg.clone(), &scene_path);
    let scene = match &full {
        Ok(s) => s.clone(),
        Err(e) => {
            println!("(no robot: {e}; spoon-only rollouts)");
            RiceScene::spoon_only(cfg.clone(), &scene_path).unwrap()
        }
    };
    let rate = cfg.physics.rate_hz;
    if let Ok(l) = std::fs::read_to_string("/proc/loadavg") {
        println!(
            "load average {} (a quiet 2-core machine reads below 1)",
            l.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
        );
    }
    println!(
        "scene {}: {} grains of {} mm ({}), {} Hz, {} solver iterations, length_unit {}, freeze {}",
        scene_path.display(),
        cfg.particles.count,
        cfg.food().radius * 1e3,
        cfg.food,
        rate,
        cfg.physics.solver_iterations,
        cfg.physics.length_unit,
        cfg.freeze.enabled
    );
    let t = Instant::now();
    let settled = scene.settle(0);
    let settle_wall = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let copy = settled.clone();
    let clone_wall = t.elapsed().as_secs_f64();
    drop(copy);
    println!(
        "settle: {:.2} s sim in {:.3} s wall (settled {}); cloning the settled pile: {:.5} s",
        settled.report.sim_time_s, settle_wall, settled.report.settled, clone_wall
    );
    let path = SpoonPath::scoop_and_dump(&settled);
    let cuts = [
        (1.2, "plunge"),
        (3.4, "scoop"),
        (4.6, "lift"),
        (6.6, "carry"),
        (9.0, "dump"),
        (1e9, "settle"),
    ];
    for &freeze in freezes.iter().filter(|_| !demo_only) {
        let opts = RolloutOptions {
            freeze: Some(freeze),
            ..Default::default()
        };
        let (rec, cpu) = cpu_timed(|| rollout_spoon_path(&settled, &path, &opts).unwrap());
        report(&format!("spoon path, freeze {freeze}"), &rec, &cuts, rate);
        report_cpu(&rec, cpu);
        let _ = report_normalized(&settled, Motion::SpoonPath(&path), &rec);
    }
    if let (false, Ok(_), Some(demo)) = (path_only, &full, scene.demo()) {
        let d = demo.duration();
        let cuts: Vec<(f64, &str)> = (1..=10)
            .map(|k| (d * k as f64 / 10.0, "demo"))
            .chain([(1e9, "settle")])
            .collect();
        let repeat: usize = arg("--repeat").and_then(|v| v.parse().ok()).unwrap_or(1);
        for &freeze in &freezes {
            let opts = RolloutOptions {
                freeze: Some(freeze),
                ..Default::default()
            };
            let (rec, cpu) = cpu_timed(|| rollout(&settled, demo, &opts).unwrap());
            report(&format!("demo, freeze {freeze}"), &rec, &cuts, rate);
            report_cpu(&rec, cpu);
            let mut norm = vec![report_normalized(&settled, Motion::Joints(demo), &rec)];
            if repeat > 1 {
                // The same rollout again (same bits): only the time varies, with the machine.
                let mut rt = vec![rec.sim_time_s / rec.wall_time_s];
                for _ in 1..repeat {
                    let r = rollout(&settled, demo, &opts).unwrap();
                    assert_eq!(
                        r.summary().target_mass_g,
                        rec.summary().target_mass_g,
                        "a repeated rollout must give the same bits"
                    );
                    rt.push(r.sim_time_s / r.wall_time_s);
                    norm.push(report_normalized(&settled, Motion::Joints(demo), &r));
                }
                rt.sort_by(f64::total_cmp);
                norm.sort_by(f64::total_cmp);
                println!(
                    "  realtime over {repeat} identical rollouts: median x{:.2}, min x{:.2}, max x{:.2}; normalized median x{:.3}, min x{:.3}, max x{:.3}",
                    rt[rt.len() / 2],
                    rt[0],
                    rt[rt.len() - 1],
                    norm[norm.len() / 2],
                    norm[0],
                    norm[norm.len() - 1]
                );
            }
            if args.iter().any(|a| a == "--dump") {
                dump(&rec, settled.report.surface_z);
            }
        }
    }
    if bias {
        bias_check(&scene_path, &cfg, seeds);
    }
}

/// Prints the bowl centre and the spoon's mass every 0.25 s.
fn dump(rec: &RolloutRecord, surface: f64) {
    let s = &rec.samples;
    println!("  pile surface z = {surface:.4} m");
    for k in (0..s.t.len()).step_by(8) {
        let b = s.bowl_pos[k];
        let m = &s.masses[k];
        println!(
            "  t {:5.2}  bowl ({:.3}, {:.3}, {:.3})  spoon {:5.2} g  target {:5.2} g  spilled {:5.2} g",
            s.t[k], b[0], b[1], b[2], m.spoon_g, m.target_g, m.spilled_g()
        );
    }
}

/// Delivered mass on the same seeds: the default scene, with freezing, and
/// a reference with a higher rate and more iterations.
fn bias_check(scene_path: &Path, cfg: &SceneConfig, seeds: u64) {
    let variants: Vec<(&str, SceneConfig, bool)> = {
        let base = cfg.clone();
        let mut reference = cfg.clone();
        reference.physics.rate_hz = 240.0;
        reference.physics.solver_iterations = 4;
        let mut slow = cfg.clone();
        slow.physics.rate_hz = 60.0;
        let mut v = vec![
            ("default", base.clone(), false),
            ("freeze", base, true),
            ("60Hz", slow, false),
            ("240Hz/4it", reference, false),
        ];
        if !cfg.food().shape.can_freeze() {
            v.retain(|x| !x.2);
        }
        v
    };
    println!("bias check over {seeds} pile seeds (spoon path; demo too when the robot loads):");
    for (name, c, freeze) in variants {
        let scene = RiceScene::from_config(c.clone(), scene_path)
            .unwrap_or_else(|_| RiceScene::spoon_only(c.clone(), scene_path).unwrap());
        let mut masses = Vec::new();
        let mut demo_masses = Vec::new();
        let mut rt = Vec::new();
        for seed in 0..seeds {
            let settled = scene.settle(seed);
            let path = SpoonPath::scoop_and_dump(&settled);
            let opts = RolloutOptions {
                freeze: Some(freeze),
                ..Default::default()
            };
            let rec = rollout_spoon_path(&settled, &path, &opts).unwrap();
            masses.push(rec.final_state.masses.target_g);
            rt.push(rec.sim_time_s / rec.wall_time_s);
            if let Some(demo) = scene.demo() {
                if let Ok(rec) = rollout(&settled, demo, &opts) {
                    demo_masses.push(rec.final_state.masses.target_g);
                }
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        println!(
            "  {name:<10} spoon path target g: {:?} mean {:.2}; demo target g: {:?} mean {:.2}; realtime x{:.2}",
            masses.iter().map(|m| (m * 100.0).round() / 100.0).collect::<Vec<_>>(),
            mean(&masses),
            demo_masses.iter().map(|m| (m * 100.0).round() / 100.0).collect::<Vec<_>>(),
            mean(&demo_masses),
            mean(&rt)
        );
    }
}
