//! `psps run --scene feeding-2d`: the paper's 2D experiment end to end.

use serde_json::Value;

use crate::util::{fd_roughness, psps, read_csv, tmp};

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `psps run --scene feeding-2d --out OUT EXTRA...` in `cwd`.
fn run_2d(cwd: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> crate::util::Output {
    let mut args = vec![
        "run",
        "--scene",
        "feeding-2d",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    psps(cwd, &args)
}

#[test]
fn default_run_writes_consistent_outputs() {
    let cwd = tmp();
    let out = cwd.path().join("out");
    let o = psps(
        cwd.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}\n{}", o.stdout, o.stderr);
    assert_eq!(
        o.stdout
            .lines()
            .filter(|l| l.trim_start().starts_with("iter "))
            .count(),
        6,
        "{}",
        o.stdout
    );

    let s = summary(&out);
    for key in [
        "scene",
        "deltas",
        "successes",
        "bracket",
        "demo_cost",
        "learned_cost",
        "cost_ratio",
        "demo_spline_cost",
        "learned_spline_cost",
        "spline_cost_ratio",
        "iterations",
        "wall_time_s",
        "config",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks `{key}`");
    }
    assert_eq!(s["scene"], "feeding-2d");
    let deltas: Vec<f64> = s["deltas"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let successes: Vec<bool> = s["successes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_bool().unwrap())
        .collect();
    assert_eq!(deltas.len(), 6);
    assert_eq!(deltas[0], 5.0, "delta0 comes from the scene file");
    assert!(successes[0], "delta0 = 5 px must succeed");
    assert!(
        successes.iter().any(|s| !s),
        "the default run should show failures too: {successes:?}"
    );
    // The bundled demo's run, as documented: doubling to the first failure at 40 px
    // (a cut corner over the left bowl's right wall), then bisecting down to [20, 25].
    assert_eq!(deltas, [5.0, 10.0, 20.0, 40.0, 30.0, 25.0]);
    assert_eq!(successes, [true, true, true, false, false, false]);
    assert!(s["iterations"][3]["reason"]
        .as_str()
        .unwrap()
        .starts_with("crossed the left bowl's right wall"));

    // Algorithm 1 from the verdicts: double until the first failure, then bisect.
    let (mut lo, mut hi, mut d) = (0.0, None::<f64>, 5.0);
    for (i, &ok) in successes.iter().enumerate() {
        assert_eq!(deltas[i], d, "iteration {i}");
        if ok {
            lo = d
        } else {
            hi = Some(d)
        }
        d = match hi {
            Some(h) => (lo + h) / 2.0,
            None => d * 2.0,
        };
    }
    assert_eq!(s["bracket"][0].as_f64().unwrap(), lo);
    assert_eq!(s["bracket"][1].as_f64(), hi);

    // Costs: the demo's and the learned trajectory's FD roughness, recomputed here from the CSVs.
    let (names, demo) = read_csv(&crate::util::bundled_demo());
    assert_eq!(names, ["t", "x", "y"]);
    let (_, learned) = read_csv(&out.join("learned.csv"));
    assert_eq!(learned[0].len(), 544);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let demo_cost = s["demo_cost"].as_f64().unwrap();
    let learned_cost = s["learned_cost"].as_f64().unwrap();
    assert!(
        rel(demo_cost, fd_roughness(&demo)) < 1e-9,
        "{demo_cost} vs {}",
        fd_roughness(&demo)
    );
    assert!(rel(learned_cost, fd_roughness(&learned)) < 1e-9);
    let ratio = s["cost_ratio"].as_f64().unwrap();
    assert!(rel(ratio, demo_cost / learned_cost) < 1e-12);
    assert!(ratio > 1.0, "learned must be smoother: ratio {ratio}");
    assert!(s["spline_cost_ratio"].as_f64().unwrap() > 1.0);
    // The learned trajectory keeps the pinned end points.
    assert!(
        (learned[1][0] - demo[1][0]).abs() < 0.5 && (learned[2][543] - demo[2][543]).abs() < 0.5
    );

    // iterations.csv agrees with the summary.
    let text = std::fs::read_to_string(out.join("iterations.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    for col in [
        "iteration",
        "delta",
        "success",
        "cost",
        "fd_cost",
        "distance",
        "reason",
    ] {
        assert!(
            header.iter().any(|h| h == col),
            "iterations.csv lacks `{col}`: {header:?}"
        );
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 6);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[col("delta")].parse::<f64>().unwrap(), deltas[i]);
        assert_eq!(r[col("success")].parse::<bool>().unwrap(), successes[i]);
        let it = &s["iterations"][i];
        assert_eq!(
            r[col("fd_cost")].parse::<f64>().unwrap(),
            it["fd_cost"].as_f64().unwrap()
        );
        // The candidate spends its whole budget delta² n (the constraint is active).
        let dist = r[col("distance")].parse::<f64>().unwrap();
        assert!(
            rel(dist, deltas[i] * deltas[i] * 544.0) < 1e-6,
            "iteration {i}: D = {dist}"
        );
        assert!(!r[col("reason")].is_empty());
    }

    // Figures.
    let png = std::fs::read(out.join("fig3.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        png.len() > 20_000,
        "a map with lines and text: {} bytes",
        png.len()
    );
    let svg = std::fs::read_to_string(out.join("fig3.svg")).unwrap();
    assert!(svg.trim_start().starts_with("<svg") || svg.trim_start().starts_with("<?xml"));
    assert!(svg.trim_end().ends_with("</svg>"));
    assert!(
        svg.contains("demonstration") && svg.contains("failed attempt") && svg.contains("learned")
    );

    // The learned trajectory passes the oracle on its own.
    let j = psps(
        cwd.path(),
        &[
            "judge",
            "--scene",
            "feeding-2d",
            "--trajectory",
            out.join("learned.csv").to_str().unwrap(),
        ],
    );
    assert_eq!(j.code, 0, "{}{}", j.stdout, j.stderr);
}

#[test]
fn same_seed_same_summary() {
    let cwd = tmp();
    let mut summaries = Vec::new();
    for k in 0..2 {
        let dir = cwd.path().join(format!("run{k}"));
        let o = psps(
            cwd.path(),
            &[
                "run",
                "--scene",
                "feeding-2d",
                "--demo-seed",
                "17",
                "--out",
                dir.to_str().unwrap(),
            ],
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        let mut s = summary(&dir);
        assert!(s["wall_time_s"].as_f64().unwrap() > 0.0);
        s.as_object_mut().unwrap().remove("wall_time_s");
        summaries.push(s);
        assert_eq!(summaries[0]["demo"]["seed"], 17);
    }
    assert_eq!(summaries[0], summaries[1]);
    let other = cwd.path().join("other");
    let o = psps(
        cwd.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--demo-seed",
            "18",
            "--out",
            other.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_ne!(summary(&other)["demo_hash"], summaries[0]["demo_hash"]);
}

#[test]
fn temporal_feedback_and_discrete_smoother_run() {
    let cwd = tmp();
    let dir = cwd.path().join("fb");
    let o = psps(
        cwd.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--feedback",
            "temporal",
            "--smoother",
            "discrete",
            "--iterations",
            "4",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let s = summary(&dir);
    assert_eq!(s["config"]["feedback"]["kind"], "temporal");
    assert_eq!(s["config"]["smoother"], "discrete");
    assert_eq!(s["deltas"].as_array().unwrap().len(), 4);
}

/// `dir/verdicts.jsonl`, one JSON value per line.
fn verdicts(dir: &std::path::Path) -> Vec<Value> {
    std::fs::read_to_string(dir.join("verdicts.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Largest distance (px) of a recorded candidate from the demo over the
/// waypoints within `window` s of any of `times`.
fn deviation_near(candidate: &Value, demo: &psps::Trajectory, times: &[f64], window: f64) -> f64 {
    let t: Vec<f64> = candidate["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let ch: Vec<Vec<f64>> = candidate["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            c.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(t.len(), demo.len());
    (0..t.len())
        .filter(|&i| times.iter().any(|f| (t[i] - f).abs() <= window))
        .map(|i| {
            (0..ch.len())
                .map(|j| (ch[j][i] - demo.channels()[j][i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

/// Temporal feedback must act: after the first failure that reports times,
/// the next candidate (same delta) differs from the one without feedback and
/// stays closer to the demo within the window around those times.
#[test]
fn temporal_feedback_keeps_the_next_candidate_near_the_demo_where_it_failed() {
    let cwd = tmp();
    let run = |name: &str, feedback: &str| {
        let dir = cwd.path().join(name);
        let o = psps(
            cwd.path(),
            &[
                "run",
                "--scene",
                "feeding-2d",
                "--feedback",
                feedback,
                "--out",
                dir.to_str().unwrap(),
            ],
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        verdicts(&dir)
    };
    let (plain, fed) = (run("none", "none"), run("temporal", "temporal"));
    let i = plain
        .iter()
        .position(|v| v["success"] == false && !v["failure_times"].as_array().unwrap().is_empty())
        .expect("the default 2D run has a failure with failure times");
    assert!(i + 1 < plain.len(), "a query after the first failure");
    for k in 0..=i {
        assert_eq!(
            plain[k]["candidate_id"], fed[k]["candidate_id"],
            "iteration {k}: no weight raised yet"
        );
    }
    assert_eq!(plain[i + 1]["delta"], fed[i + 1]["delta"]);
    assert_ne!(plain[i + 1]["candidate_id"], fed[i + 1]["candidate_id"]);
    let demo = psps::Trajectory::read(&crate::util::bundled_demo()).unwrap();
    let times: Vec<f64> = plain[i]["failure_times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let window = psps::feedback::DEFAULT_WINDOW_S;
    let (d_plain, d_fed) = (
        deviation_near(&plain[i + 1]["candidate"], &demo, &times, window),
        deviation_near(&fed[i + 1]["candidate"], &demo, &times, window),
    );
    assert!(
        d_fed < d_plain,
        "near the failure times {times:?}: {d_fed} px with feedback, {d_plain} px without"
    );
}

/// Regression (issue 12): a failed run into a folder of earlier results
/// truncated their verdicts.jsonl (also when it was the run's own replay
/// source) and left the old summary.json beside it. Now a non-empty --out
/// needs --overwrite (exit 2 before any work), and a failed run, even with
/// --overwrite, leaves every earlier file as it was and nothing beside it.
#[test]
fn a_failed_run_keeps_the_earlier_results() {
    let cwd = tmp();
    let out = cwd.path().join("out");
    let run = |extra: &[&str]| run_2d(cwd.path(), &out, extra);
    let o = run(&[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let files = [
        "summary.json",
        "verdicts.jsonl",
        "iterations.csv",
        "learned.csv",
        "fig3.png",
    ];
    let before: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    let unchanged = |what: &str| {
        for (f, b) in files.iter().zip(&before) {
            assert_eq!(
                &std::fs::read(out.join(f)).unwrap(),
                b,
                "{what}: {f} changed"
            );
        }
        let beside: Vec<String> = std::fs::read_dir(cwd.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(beside, ["out"], "{what}: nothing left beside --out");
    };
    // Without --overwrite: refused before any work.
    crate::util::assert_bad_input(&run(&[]), &["--out", "--overwrite"]);
    unchanged("refused");
    // Its own verdicts as the replay source, asked past what they hold: the
    // run fails at iteration 7, after six verdicts were written.
    let replay = format!("replay:{}", out.join("verdicts.jsonl").display());
    let o = run(&["--overwrite", "--teacher", &replay, "--iterations", "8"]);
    assert_ne!(o.code, 0, "{}", o.stdout);
    assert!(o.stderr.contains("no recorded verdict"), "{}", o.stderr);
    unchanged("failed replay");
    // A killed run's staging folder (its process gone) beside --out: the
    // next run into it removes it and says so; with --overwrite a run that
    // succeeds replaces the results.
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = cwd.path().join(format!(".out.partial-{dead}"));
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join("summary.json"), "killed").unwrap();
    let o = run(&["--overwrite", "--delta0", "4"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!stale.exists(), "the stale staging folder is removed");
    assert!(
        o.stderr.contains(&format!(".out.partial-{dead}"))
            && o.stderr.contains("no longer running"),
        "{}",
        o.stderr
    );
    assert_ne!(std::fs::read(out.join("summary.json")).unwrap(), before[0]);
    let s = summary(&out);
    assert_eq!(s["deltas"][0], 4.0);
}

/// `psps run --schedule`: `majority` asks each delta until 2 of 3 answers
/// agree, so against the deterministic 2D oracle it asks each delta twice and
/// decides as the paper's schedule would: its 6 queries are the paper's first
/// 3 deltas, each twice, and it learns what the paper's 3-query run learns.
/// `pbisect` starts at delta0 (or half the straight line's delta). The
/// default run's summary has no `schedule` key in its config (as before the
/// flag); an unknown schedule is exit 2 naming the flag.
#[test]
fn run_schedule_majority_pbisect_and_the_default() {
    let cwd = tmp();
    let run = |name: &str, extra: &[&str]| {
        let out = cwd.path().join(name);
        let o = run_2d(cwd.path(), &out, extra);
        assert_eq!(o.code, 0, "{}\n{}", o.stdout, o.stderr);
        summary(&out)
    };
    let paper = run("paper", &["--iterations", "3"]);
    assert!(
        paper["config"].get("schedule").is_none(),
        "{}",
        paper["config"]
    );
    assert!(paper["schedule"].as_str().unwrap().starts_with("paper("));
    let majority = run("majority", &["--schedule", "majority"]);
    assert_eq!(majority["config"]["schedule"], "majority");
    assert_eq!(
        majority["schedule"],
        "majority(delta0=5,growth=2,split=0.5,votes=3)"
    );
    let twice: Vec<Value> = paper["deltas"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|d| [d.clone(), d.clone()])
        .collect();
    assert_eq!(majority["deltas"].as_array().unwrap(), &twice);
    for k in ["learned_hash", "best_delta", "bracket"] {
        assert_eq!(majority[k], paper[k], "{k}");
    }
    let pb = run("pbisect", &["--schedule", "pbisect", "--iterations", "2"]);
    assert!(pb["schedule"]
        .as_str()
        .unwrap()
        .starts_with("pb(delta_max="));
    assert_eq!(pb["deltas"][0], 5.0);
    let o = psps(
        cwd.path(),
        &["run", "--scene", "feeding-2d", "--schedule", "bisect"],
    );
    crate::util::assert_bad_input(&o, &["--schedule", "bisect", "majority"]);
}
