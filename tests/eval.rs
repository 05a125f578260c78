//! `psps eval`: one rollout's summary as JSON, with the masses adding up to
//! the total and an .rrd written when asked.

use crate::util::{psps, reduced_scene, tmp};

#[test]
fn eval_prints_a_conserving_summary_and_writes_rrd() {
    let d = tmp();
    let scene = reduced_scene(d.path(), 1000);
    let rrd = d.path().join("eval.rrd");
    let o = psps(
        d.path(),
        &[
            "eval",
            "--scene",
            scene.to_str().unwrap(),
            "--json",
            "--rerun",
            rrd.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let s: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    for k in [
        "target_mass_g",
        "spoon_mass_g",
        "source_mass_g",
        "spilled_mass_g",
        "total_mass_g",
        "lost_particles",
        "sim_time_s",
        "wall_time_s",
        "valid",
    ] {
        assert!(s.get(k).is_some(), "missing {k}: {s}");
    }
    let f = |k: &str| s[k].as_f64().unwrap();
    let sum = f("target_mass_g")
        + f("spoon_mass_g")
        + f("source_mass_g")
        + f("spilled_mass_g")
        + f("lost_mass_g");
    assert!(
        (sum - f("total_mass_g")).abs() < 1e-6 * f("total_mass_g"),
        "{sum} vs {}",
        f("total_mass_g")
    );
    assert!(f("target_mass_g") > 0.0, "the demo delivers rice");
    assert_eq!(s["valid"], true);
    assert!(
        std::fs::metadata(&rrd).unwrap().len() > 10_000,
        "eval.rrd written"
    );
    let o = psps(
        d.path(),
        &[
            "eval",
            "--scene",
            scene.to_str().unwrap(),
            "--traj",
            "/no/such.csv",
        ],
    );
    crate::util::assert_bad_input(&o, &["/no/such.csv"]);
}

/// `--physics-rate` / `--solver-iterations` do exactly what editing the
/// scene's `[physics]` does (same bits), and bad values are bad input.
#[test]
fn physics_overrides_equal_editing_the_scene() {
    let d = tmp();
    let scene = reduced_scene(d.path(), 600);
    let text = std::fs::read_to_string(&scene).unwrap();
    let edited = text
        .replace("rate_hz = 120.0", "rate_hz = 60.0")
        .replace("solver_iterations = 2", "solver_iterations = 3");
    assert!(edited.contains("rate_hz = 60.0") && edited.contains("solver_iterations = 3"));
    let edited = crate::util::write(d.path(), "rice-60.toml", &edited);
    let eval = |args: &[&str]| {
        let o = psps(d.path(), args);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let mut v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        v.as_object_mut()
            .unwrap()
            .retain(|k, _| !k.contains("wall") && !k.contains("realtime"));
        v
    };
    let s = scene.to_str().unwrap();
    let flagged = eval(&[
        "eval",
        "--scene",
        s,
        "--json",
        "--physics-rate",
        "60",
        "--solver-iterations",
        "3",
    ]);
    let by_file = eval(&["eval", "--scene", edited.to_str().unwrap(), "--json"]);
    assert_eq!(flagged, by_file);
    let default = eval(&["eval", "--scene", s, "--json"]);
    assert_ne!(flagged, default, "the rate is applied");
    for bad in [["--physics-rate", "0"], ["--solver-iterations", "0"]] {
        let o = psps(d.path(), &["eval", "--scene", s, bad[0], bad[1]]);
        crate::util::assert_bad_input(&o, &["physics"]);
    }
    // Issue 12: an absurd rate was an endless rollout; it is refused naming the limit.
    let t = std::time::Instant::now();
    let o = psps(d.path(), &["eval", "--scene", s, "--physics-rate", "1e9"]);
    crate::util::assert_bad_input(&o, &["--physics-rate", "physics.rate_hz", "10000 Hz"]);
    assert!(t.elapsed().as_secs() < 10, "refused before any physics");
}

/// Issue 12: `eval` of a trajectory in degrees, or past the joint limits,
/// says so on stderr and in its JSON (`input_warnings`); it still rolls it
/// out (eval is where one looks at what such a trajectory does). A
/// trajectory within the limits has no warnings.
#[test]
fn eval_says_when_a_trajectory_is_in_degrees_or_past_the_joint_limits() {
    let d = tmp();
    let scene = reduced_scene(d.path(), 200);
    // A short hold of the demo's first pose (LElbowRoll is -1.4 rad, limits [-1.5621, -0.0087]).
    let pose = [0.8, 0.7, -0.1, -1.4, 0.3, 0.3];
    let traj = |name: &str, f: &dyn Fn(usize, f64) -> f64| {
        let mut text =
            "t,LShoulderPitch,LShoulderRoll,LElbowYaw,LElbowRoll,LWristYaw,LHand\n".to_string();
        for i in 0..5 {
            let row: Vec<String> = pose
                .iter()
                .enumerate()
                .map(|(j, v)| f(j, *v).to_string())
                .collect();
            text += &format!("{},{}\n", 0.1 * i as f64, row.join(","));
        }
        crate::util::write(d.path(), name, &text)
    };
    let eval = |p: &std::path::Path| {
        let o = psps(
            d.path(),
            &[
                "eval",
                "--scene",
                scene.to_str().unwrap(),
                "--traj",
                p.to_str().unwrap(),
                "--json",
            ],
        );
        assert!(o.code == 0 || o.code == 1, "{}", o.stderr);
        let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        let w: Vec<String> = serde_json::from_value(v["input_warnings"].clone()).unwrap();
        (o.stderr, w)
    };
    let (err, w) = eval(&traj("ok.csv", &|_, v| v));
    assert!(w.is_empty() && !err.contains("warning"), "{w:?} {err}");
    let deg = traj("deg.csv", &|j, v| if j == 5 { v } else { v.to_degrees() });
    let (err, w) = eval(&deg);
    assert!(
        err.contains("deg.csv") && err.contains("beyond 2 pi"),
        "{err}"
    );
    assert!(
        w.iter()
            .any(|m| m.contains("LShoulderPitch") && m.contains("beyond 2 pi")),
        "{w:?}"
    );
    let past = traj("past.csv", &|j, v| if j == 3 { 0.5 } else { v });
    let (err, w) = eval(&past);
    assert!(
        err.contains("LElbowRoll") && err.contains("outside"),
        "{err}"
    );
    assert!(
        w.iter()
            .any(|m| m.contains("LElbowRoll") && m.contains("upper")),
        "{w:?}"
    );
}
