//! `psps run` on a reduced rice-serving scene (fewer grains, fewer
//! iterations): the search's history agrees with the scale oracle's
//! verdicts, and the same seed gives the same summary.json.

use crate::util::{psps, reduced_scene, tmp};

/// Drops every key that measures wall time (the only fields that differ between identical runs).
fn strip_wall(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !k.contains("wall") && !k.contains("realtime"));
            m.values_mut().for_each(strip_wall);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_wall),
        _ => {}
    }
}

#[test]
fn reduced_rice_run_agrees_with_the_oracle_and_repeats_bit_for_bit() {
    let d = tmp();
    let scene = reduced_scene(d.path(), 600);
    let mut summaries = Vec::new();
    for k in 0..2 {
        let out = d.path().join(format!("run{k}"));
        let mut args = vec![
            "run",
            "--scene",
            scene.to_str().unwrap(),
            "--iterations",
            "3",
            "--seed",
            "3",
            "--skip-precheck",
            "--out",
            out.to_str().unwrap(),
        ];
        if k == 1 {
            args.push("--no-rerun");
        }
        let o = psps(d.path(), &args);
        assert_eq!(o.code, 0, "stdout: {}\nstderr: {}", o.stdout, o.stderr);
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        // The search's history against the oracle's verdicts.
        let deltas: Vec<f64> = s["deltas"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let ok: Vec<bool> = s["successes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_bool().unwrap())
            .collect();
        let masses: Vec<f64> = s["masses_g"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let threshold = s["threshold_g"].as_f64().unwrap();
        let demo_g = s["demo_mass_g"].as_f64().unwrap();
        assert!(demo_g > 0.0, "the demo delivers rice");
        assert!((threshold - 0.5 * demo_g).abs() < 1e-12);
        assert_eq!(deltas.len(), 3);
        assert_eq!(deltas[0], 0.1, "delta0 is the scene's 0.1 rad");
        for i in 0..3 {
            assert_eq!(
                ok[i],
                masses[i] >= threshold,
                "iteration {i}: verdict vs mass {} / {threshold}",
                masses[i]
            );
        }
        // The schedule followed the verdicts: x2 after a success until the first failure, then bisect.
        let (mut lo, mut hi): (f64, Option<f64>) = (0.0, None);
        for i in 0..3 {
            if i > 0 {
                let want = match hi {
                    None => deltas[i - 1] * 2.0,
                    Some(h) => (lo + h) / 2.0,
                };
                assert!(
                    (deltas[i] - want).abs() < 1e-12,
                    "iteration {i}: {} vs {want}",
                    deltas[i]
                );
            }
            if ok[i] {
                lo = deltas[i];
            } else {
                hi = Some(deltas[i]);
            }
        }
        assert_eq!(s["bracket"][0].as_f64().unwrap(), lo);
        assert_eq!(s["bracket"][1].as_f64(), hi);
        assert_eq!(
            s["rollouts"].as_array().unwrap().len(),
            4,
            "the demo and three candidates"
        );
        if k == 0 {
            let rrd = out.join("run.rrd");
            assert!(
                std::fs::metadata(&rrd).unwrap().len() > 10_000,
                "run.rrd written"
            );
            for f in [
                "fig5.png",
                "fig5.svg",
                "fig6.png",
                "fig6.svg",
                "learned.csv",
                "iterations.csv",
            ] {
                assert!(out.join(f).exists(), "{f}");
            }
        } else {
            assert!(!out.join("run.rrd").exists(), "--no-rerun writes none");
        }
        let mut s = s;
        strip_wall(&mut s);
        summaries.push(s);
    }
    assert_eq!(
        summaries[0], summaries[1],
        "same seed, same summary.json (wall times aside)"
    );
}

/// The first line of `dir/verdicts.jsonl`, parsed.
fn first_verdict(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("verdicts.jsonl")).unwrap();
    serde_json::from_str(text.lines().next().expect("one verdict")).unwrap()
}

/// Regression (issue 12): `psps run --smoother discrete` or `--endpoint-weight 1`
/// pre-checked a candidate made with the default weights and the spline
/// smoother, not the one it then executed. The pre-check must see, bit for
/// bit, the candidate of the run's first iteration (also under temporal
/// feedback), and that candidate must be the run's factory's, recomputed here
/// from the demo.
#[test]
fn precheck_sees_bit_for_bit_the_candidate_the_run_executes() {
    use psps::{CandidateFactory, DistanceConfig, SmootherKind, Trajectory};
    let d = tmp();
    let scene = reduced_scene(d.path(), 1000);
    let demo =
        Trajectory::read(&crate::util::repo().join("assets/demos/rice-serving.csv")).unwrap();
    let delta0 = 0.05;
    let own = CandidateFactory {
        smoother: SmootherKind::Discrete,
        distance: DistanceConfig {
            endpoint_weight: 1.0,
            ..DistanceConfig::default()
        },
    };
    let default_id = CandidateFactory::default()
        .candidate(&demo, delta0)
        .unwrap()
        .content_hash();
    let own_id = own.candidate(&demo, delta0).unwrap().content_hash();
    assert_ne!(
        own_id, default_id,
        "the two factories must differ for this test to mean anything"
    );
    let cases: [(&str, &[&str], &str); 2] = [
        (
            "discrete-w1",
            &["--smoother", "discrete", "--endpoint-weight", "1"],
            &own_id,
        ),
        ("temporal", &["--feedback", "temporal"], &default_id),
    ];
    for (name, extra, want_id) in cases {
        let out = d.path().join(name);
        let mut args = vec![
            "run",
            "--scene",
            scene.to_str().unwrap(),
            "--iterations",
            "1",
            "--delta0",
            "0.05",
            "--no-rerun",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = psps(d.path(), &args);
        assert_eq!(
            o.code, 0,
            "{name}: stdout: {}\nstderr: {}",
            o.stdout, o.stderr
        );
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let checked = &s["precheck"];
        assert_eq!(checked["safe"], true, "{name}: {checked}");
        assert_eq!(checked["delta"].as_f64(), Some(delta0), "{name}");
        let executed = first_verdict(&out);
        assert_eq!(executed["delta"].as_f64(), Some(delta0), "{name}");
        assert_eq!(
            checked["candidate_id"], executed["candidate_id"],
            "{name}: the pre-checked candidate is not the executed one"
        );
        assert_eq!(executed["candidate_id"].as_str(), Some(want_id), "{name}");
    }
}

/// `psps judge` on a rice-serving scene: the task's scale oracle weighs the
/// demo and judges the trajectory (the demo itself succeeds: it delivers all
/// of its own mass); a trajectory of other channels is bad input.
#[test]
fn judge_on_rice_serving_weighs_the_trajectory_with_the_scale_oracle() {
    let d = crate::util::tmp();
    let scene = crate::util::reduced_scene(d.path(), 1000);
    let demo = crate::util::repo().join("assets/demos/rice-serving.csv");
    let o = crate::util::psps(
        d.path(),
        &[
            "judge",
            "--scene",
            scene.to_str().unwrap(),
            "--trajectory",
            demo.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.contains(": success:"), "{}", o.stdout);
    let mass = |key: &str| -> f64 {
        o.stdout
            .lines()
            .find_map(|l| l.trim().strip_prefix(&format!("{key} = ")))
            .unwrap_or_else(|| panic!("{key} missing: {}", o.stdout))
            .parse()
            .unwrap()
    };
    assert_eq!(mass("target_mass_g"), mass("demo_mass_g"));
    let two_d = crate::util::write(d.path(), "xy.csv", "t,x,y\n0,1,2\n1,2,3\n2,3,4\n3,4,5\n");
    let o = crate::util::psps(
        d.path(),
        &[
            "judge",
            "--scene",
            scene.to_str().unwrap(),
            "--trajectory",
            two_d.to_str().unwrap(),
        ],
    );
    crate::util::assert_bad_input(&o, &["xy.csv", "channels"]);
}
