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
    let scene = reduced_scene(d.path(), 1000);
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
