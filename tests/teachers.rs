//! `psps run --teacher oracle|human|replay:FILE`: every verdict recorded to
//! verdicts.jsonl; a replay reproduces the oracle's run exactly; a human
//! driven through piped stdin (typos asked again, failure times, early end
//! of input stopping cleanly with what was recorded).

use std::path::Path;

use crate::util::{human_run, json_lines as verdict_lines, psps, tmp};

fn summary(dir: &Path) -> serde_json::Value {
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let m = s.as_object_mut().unwrap();
    m.remove("wall_time_s");
    m.remove("teacher");
    s
}

#[test]
fn oracle_verdicts_are_recorded_and_replay_reproduces_the_run() {
    let d = tmp();
    let a = d.path().join("a");
    let o = psps(
        d.path(),
        &["run", "--scene", "feeding-2d", "--out", a.to_str().unwrap()],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(a.join("verdicts.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6, "one verdict per query");
    let s = summary(&a);
    for (i, v) in lines.iter().enumerate() {
        assert_eq!(v["success"], s["successes"][i]);
        assert_eq!(v["delta"], s["deltas"][i]);
    }
    let b = d.path().join("b");
    let replay = format!("replay:{}", a.join("verdicts.jsonl").display());
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--teacher",
            &replay,
            "--out",
            b.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(summary(&b), s, "replay reproduces the run");
    // A replay asked about a candidate it does not hold fails loudly.
    let c = d.path().join("c");
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--teacher",
            &replay,
            "--delta0",
            "7",
            "--out",
            c.to_str().unwrap(),
        ],
    );
    // Issue 12: that is bad input (the file), exit 2, not an internal error.
    crate::util::assert_bad_input(
        &o,
        &[
            "replay",
            "no recorded verdict for candidate",
            "iteration 0, delta 7",
        ],
    );
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--teacher",
            "robot",
            "--out",
            c.to_str().unwrap(),
        ],
    );
    crate::util::assert_bad_input(&o, &["--teacher"]);
}

#[test]
fn a_human_answers_through_stdin() {
    let d = tmp();
    let out = d.path().join("h");
    // y; a typo then y; a failure with a time; then end of input before the 4th answer.
    let (_, stderr) = human_run(
        d.path(),
        "feeding-2d",
        &out,
        &["--iterations", "4"],
        "y
maybe
y
n 2.5
",
    );
    let s = summary(&out);
    assert_eq!(s["successes"], serde_json::json!([true, true, false]));
    assert!(s["stopped"].is_string(), "end of input stops cleanly: {s}");
    assert_eq!(
        s["iterations"][2]["failure_times"],
        serde_json::json!([2.5])
    );
    let v = std::fs::read_to_string(out.join("verdicts.jsonl")).unwrap();
    assert_eq!(v.lines().count(), 3, "what was answered is recorded");
    // Each candidate is shown with its delta (the paper's schedule from the
    // scene's delta0 5 px: 5, 10, 20 fails, then 15), its deviation per
    // channel and its roughness; the typo is named and the question asked again.
    for (i, delta) in [5, 10, 20, 15].iter().enumerate() {
        let head = format!("--- iteration {i}: delta = {delta} px ---");
        assert_eq!(stderr.matches(&head).count(), 1, "{head} in {stderr}");
    }
    for line in ["deviation from the demo: RMS per waypoint", "x the demo's"] {
        assert_eq!(stderr.matches(line).count(), 4, "{line} in {stderr}");
    }
    assert_eq!(stderr.matches("success? [y / n").count(), 5, "{stderr}");
    assert_eq!(
        stderr.matches("`maybe` is not an answer").count(),
        1,
        "{stderr}"
    );
    assert!(stderr.contains("-> failure at 2.5 s"), "{stderr}");
    assert!(stderr.contains("(end of input)"), "{stderr}");
}

/// Issue 12: a rejected answer was echoed back in full (a pasted file came
/// back whole). It is cut to a few dozen characters, saying how much was cut.
#[test]
fn a_rejected_long_answer_is_echoed_cut_short() {
    let d = tmp();
    let out = d.path().join("h");
    let junk = "z".repeat(100_000);
    let (_, stderr) = human_run(
        d.path(),
        "feeding-2d",
        &out,
        &["--iterations", "1"],
        &format!("{junk}\ny {junk}\nn {junk}\ny\n"),
    );
    assert_eq!(
        stderr.matches("more bytes)").count(),
        4,
        "{}",
        &stderr[..stderr.len().min(3000)]
    );
    assert!(stderr.len() < 10_000, "{} bytes of stderr", stderr.len());
    assert!(
        stderr.contains(&format!("`{}...", "z".repeat(60))),
        "the start is shown"
    );
    assert_eq!(summary(&out)["successes"], serde_json::json!([true]));
}

/// The 2D human run logs the world, the demo and each candidate to run.rrd
/// (the default `--rerun file` for a human), and the file decodes.
#[cfg(feature = "rerun")]
#[test]
fn a_human_on_feeding_2d_sees_each_candidate_in_the_recording() {
    let d = tmp();
    let out = d.path().join("h");
    let (_, stderr) = human_run(
        d.path(),
        "feeding-2d",
        &out,
        &["--iterations", "2"],
        "y
n
",
    );
    assert!(stderr.contains("drawn as `candidate`"), "{stderr}");
    let e = crate::util::rrd_entities(&out.join("run.rrd"));
    for want in [
        "/world/bowls",
        "/world/target",
        "/demo",
        "/candidate",
        "/attempts/0",
        "/attempts/1",
    ] {
        assert!(e.contains(want), "{want} missing from {e:?}");
    }
    // An oracle run on feeding-2d writes no recording unless asked.
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--iterations",
            "1",
            "--out",
            "o",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!d.path().join("o/run.rrd").exists());
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--iterations",
            "1",
            "--out",
            "o",
            "--overwrite",
            "--rerun",
            "mine.rrd",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(crate::util::rrd_entities(&d.path().join("mine.rrd")).contains("/attempts/0"));
}

/// `--rerun connect` with no viewer listening is bad input, at once; so are
/// malformed `--rerun` values.
#[test]
fn rerun_connect_without_a_viewer_and_bad_rerun_values_exit_2() {
    let d = tmp();
    // a port nobody listens on: bind, read the port, close
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("connect=rerun+http://127.0.0.1:{port}/proxy");
    let t = std::time::Instant::now();
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--teacher",
            "human",
            "--rerun",
            &url,
        ],
    );
    crate::util::assert_bad_input(&o, &["no rerun viewer", &port.to_string(), "rerun"]);
    assert!(t.elapsed().as_secs() < 10, "no hang");
    for (bad, needle) in [
        ("viewer", "--rerun"),
        ("connect=", "URL"),
        ("connect=http://127.0.0.1:9876/nope", "/proxy"),
    ] {
        let o = psps(d.path(), &["run", "--scene", "feeding-2d", "--rerun", bad]);
        crate::util::assert_bad_input(&o, &[needle]);
    }
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--rerun",
            "connect",
            "--no-rerun",
        ],
    );
    crate::util::assert_bad_input(&o, &["--no-rerun"]);
}

/// Issue 12: a replay file recorded on another setup (here another
/// demonstration, so none of its candidates is asked) is bad input, exit 2,
/// naming the file; it used to be an internal error.
#[test]
fn a_replay_file_from_another_setup_is_bad_input() {
    let d = tmp();
    let a = d.path().join("a");
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--demo-seed",
            "3",
            "--iterations",
            "2",
            "--out",
            a.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let file = a.join("verdicts.jsonl");
    let replay = format!("replay:{}", file.display());
    let b = d.path().join("b");
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--teacher",
            &replay,
            "--out",
            b.to_str().unwrap(),
        ],
    );
    crate::util::assert_bad_input(
        &o,
        &[
            file.to_str().unwrap(),
            "no recorded verdict",
            "2 verdict(s)",
        ],
    );
}

// ---- simulated teachers (issue 14): --teacher noisy|flip|strict|lenient|myopic|fitted ----

#[test]
fn bad_teacher_models_exit_2_naming_the_parameter() {
    let d = tmp();
    let run = |scene: &str, teacher: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            "--scene",
            scene,
            "--teacher",
            teacher,
            "--rerun",
            "off",
        ];
        args.extend_from_slice(extra);
        psps(d.path(), &args)
    };
    let cases: &[(&str, &str, &[&str], &[&str])] = &[
        (
            "feeding-2d",
            "noisy:sigma=-1",
            &[],
            &["--teacher noisy: sigma: expected a number >= 0, found -1"],
        ),
        (
            "feeding-2d",
            "flip:p=2",
            &[],
            &["--teacher flip: p: expected a number in [0, 1], found 2"],
        ),
        (
            "feeding-2d",
            "flip:q=0.1",
            &[],
            &["unknown parameter `q`", "the parameter is `p`"],
        ),
        (
            "feeding-2d",
            "noisy",
            &[],
            &["expected `noisy:sigma=VALUE`"],
        ),
        (
            "feeding-2d",
            "bogus",
            &[],
            &[
                "--teacher: expected `oracle`",
                "noisy:sigma=S",
                "fitted:FILE",
                "found `bogus`",
            ],
        ),
        (
            "feeding-2d",
            "myopic",
            &[],
            &["--teacher myopic", "only a rice-serving scene", "flip:p=P"],
        ),
        (
            "feeding-2d",
            "noisy:sigma=0.1",
            &[],
            &["only a rice-serving scene"],
        ),
        (
            "rice-serving",
            "strict:f=0.4",
            &[],
            &["strict:f=0.4", "not stricter than --threshold 0.5"],
        ),
        (
            "rice-serving",
            "lenient:f=0.6",
            &["--threshold", "0.5"],
            &["not more lenient than --threshold 0.5"],
        ),
        (
            "rice-serving",
            "fitted:nowhere.jsonl",
            &[],
            &["--teacher fitted", "nowhere.jsonl"],
        ),
    ];
    for (scene, teacher, extra, needles) in cases {
        let o = run(scene, teacher, extra);
        crate::util::assert_bad_input(&o, needles);
    }
}

#[test]
fn flip_on_feeding_2d_is_deterministic_per_seed_and_recorded_by_name() {
    let d = tmp();
    let run = |seed: &str, name: &str| {
        let out = d.path().join(name);
        let o = psps(
            d.path(),
            &[
                "run",
                "--scene",
                "feeding-2d",
                "--teacher",
                "flip:p=0.3",
                "--seed",
                seed,
                "--iterations",
                "12",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        let v = verdict_lines(&out.join("verdicts.jsonl"));
        for r in &v {
            assert_eq!(r["teacher"], "flip:p=0.3");
            let m = &r["measurements"];
            // flipped iff the answer differs from the oracle's
            let oracle = m["oracle_success"].as_f64().unwrap() == 1.0;
            let flipped = m["teacher_flipped"].as_f64().unwrap() == 1.0;
            assert_eq!(r["success"].as_bool().unwrap(), oracle != flipped);
        }
        v.iter()
            .map(|r| {
                (
                    r["delta"].as_f64().unwrap(),
                    r["success"].as_bool().unwrap(),
                )
            })
            .collect::<Vec<_>>()
    };
    let a = run("1", "a");
    assert_eq!(a, run("1", "b"), "same seed, same deltas and verdicts");
    assert_ne!(a, run("2", "c"), "another seed, other draws");
}

/// Checks each record of a mass model: its verdict is its rule on the
/// oracle's measurements, and the oracle's own answer is kept.
fn check_mass_rule(
    records: &[serde_json::Value],
    measured: &str,
    threshold_g: impl Fn(&serde_json::Value) -> f64,
) {
    assert!(!records.is_empty());
    for r in records {
        let m = &r["measurements"];
        let x = m[measured].as_f64().unwrap();
        let t = m["teacher_threshold_g"].as_f64().unwrap();
        assert!((t - threshold_g(m)).abs() < 1e-9, "{r}");
        let valid =
            m["valid"].as_f64() == Some(1.0) && m["joint_limit_flags"].as_f64() == Some(0.0);
        assert_eq!(r["success"].as_bool().unwrap(), valid && x >= t, "{r}");
        let oracle = m["target_mass_g"].as_f64().unwrap() >= m["threshold_g"].as_f64().unwrap();
        assert_eq!(
            m["oracle_success"].as_f64().unwrap() == 1.0,
            valid && oracle,
            "{r}"
        );
    }
}

/// `psps run --teacher TEACHER EXTRA...` on the reduced rice scene in
/// `dir`, into `dir/<name>`.
fn rice(dir: &Path, teacher: &str, extra: &[&str], name: &str) -> crate::util::Output {
    let scene = crate::util::reduced_scene(dir, 600);
    let out = dir.join(name);
    let mut args = vec![
        "run",
        "--scene",
        scene.to_str().unwrap(),
        "--teacher",
        teacher,
        "--skip-precheck",
        "--rerun",
        "off",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    psps(dir, &args)
}

/// [`rice`] into `dir/out`, which must succeed; its verdict lines.
fn rice_run(dir: &Path, teacher: &str, extra: &[&str]) -> Vec<serde_json::Value> {
    let o = rice(dir, teacher, extra, "out");
    assert_eq!(o.code, 0, "{}", o.stderr);
    verdict_lines(&dir.join("out/verdicts.jsonl"))
}

/// Also the re-judging path of `fitted:FILE`: the run's verdicts without
/// their masses (as a person's file is) are re-judged on the run's pile. One
/// verdict is refused as too few, and that failed run leaves nothing; three
/// (answered so that a curve can be fitted) give a run whose
/// `fitted_rejudged.jsonl` holds, bit for bit, the masses the first run
/// measured for the same candidates.
#[test]
fn lenient_on_rice_serving_judges_by_its_fraction() {
    let d = tmp();
    let v = rice_run(d.path(), "lenient:f=0.3", &["--iterations", "3"]);
    assert_eq!(v.len(), 3);
    assert_eq!(v[0]["teacher"], "lenient:f=0.3");
    check_mass_rule(&v, "target_mass_g", |m| {
        0.3 * m["demo_mass_g"].as_f64().unwrap()
    });

    let mass = |r: &serde_json::Value| r["measurements"]["target_mass_g"].as_f64().unwrap();
    // A person's file: no masses; answers success, failure, success by
    // increasing mass (neither separated nor reversed: a curve fits).
    let mut by_mass: Vec<usize> = (0..v.len()).collect();
    by_mass.sort_by(|&i, &j| mass(&v[i]).total_cmp(&mass(&v[j])));
    assert!(
        mass(&v[by_mass[0]]) < mass(&v[by_mass[1]]) && mass(&v[by_mass[1]]) < mass(&v[by_mass[2]]),
        "three different masses: {v:?}"
    );
    let person = |records: &[usize]| -> String {
        records
            .iter()
            .map(|&i| {
                let mut r = v[i].clone();
                r["measurements"] = serde_json::json!({});
                r["teacher"] = "person".into();
                r["success"] = (by_mass[1] != i).into();
                r.to_string() + "\n"
            })
            .collect()
    };
    let one = crate::util::write(d.path(), "person.jsonl", &person(&[0]));
    let o = rice(d.path(), &format!("fitted:{}", one.display()), &[], "fit");
    crate::util::assert_bad_input(
        &o,
        &["person.jsonl", "1 verdict(s) with a mass: at least 3"],
    );
    // The run failed: it leaves nothing (its fitted_rejudged.jsonl was staged
    // with the rest and removed with it).
    assert!(
        !d.path().join("fit").exists(),
        "a failed run leaves no --out"
    );

    let three = crate::util::write(d.path(), "person3.jsonl", &person(&[0, 1, 2]));
    let o = rice(
        d.path(),
        &format!("fitted:{}", three.display()),
        &["--iterations", "1"],
        "fit3",
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let rj = verdict_lines(&d.path().join("fit3/fitted_rejudged.jsonl"));
    assert_eq!(rj.len(), 3);
    for r in &v {
        let again = rj
            .iter()
            .find(|x| x["candidate_id"] == r["candidate_id"])
            .unwrap_or_else(|| panic!("{} re-judged", r["candidate_id"]));
        assert_eq!(
            mass(again).to_bits(),
            mass(r).to_bits(),
            "the same candidate on the same pile weighs the same: {again} vs {r}"
        );
    }
    let model: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(d.path().join("fit3/fitted_model.json")).unwrap(),
    )
    .unwrap();
    // Issue 14, `fitted:FILE` end to end: the curve is the maximum-likelihood
    // one of the person's answers at the re-judged masses: it solves the
    // logistic model's likelihood equations, computed here independently.
    let f = &model["fit"];
    assert_eq!(
        (f["n"].as_u64(), f["successes"].as_u64()),
        (Some(3), Some(2))
    );
    let (mid, slope) = (
        f["midpoint"].as_f64().unwrap(),
        f["slope"].as_f64().unwrap(),
    );
    let demo = v[0]["measurements"]["demo_mass_g"].as_f64().unwrap();
    let (mut d_mid, mut d_slope) = (0.0, 0.0);
    for (i, r) in v.iter().enumerate() {
        let x = mass(r) / demo;
        let p = 1.0 / (1.0 + (-slope * (x - mid)).exp());
        let y = f64::from(u8::from(by_mass[1] != i));
        d_mid += y - p;
        d_slope += (y - p) * (x - mid);
    }
    assert!(
        d_mid.abs() < 1e-6 && d_slope.abs() < 1e-6,
        "{d_mid} {d_slope} {model}"
    );
    let run = verdict_lines(&d.path().join("fit3/verdicts.jsonl"));
    assert!(
        run[0]["teacher"]
            .as_str()
            .unwrap()
            .starts_with(&format!("fitted:{}(midpoint=", three.display())),
        "{}",
        run[0]["teacher"]
    );
}

#[test]
fn myopic_on_rice_serving_judges_the_scoop_and_composes_with_trials() {
    // 2 trials per candidate: the recorded verdict is the trials' quorum,
    // each trial myopic on its own pile
    let d = tmp();
    let v = rice_run(
        d.path(),
        "myopic",
        &["--iterations", "1", "--trials", "2", "--seed", "3"],
    );
    assert_eq!(v[0]["teacher"], "myopicx2");
    let m = &v[0]["measurements"];
    let get = |k: &str, i: usize| m[format!("{k}_{i}")].as_f64().unwrap();
    let mut successes = 0;
    for i in 0..2 {
        let (scoop, target, threshold) = (
            get("scoop_mass_g", i),
            get("target_mass_g", i),
            get("threshold_g", i),
        );
        // the spoon carries away at least what reaches the bowl
        assert!(scoop >= target - 1e-9, "{m}");
        assert_eq!(get("teacher_threshold_g", i), threshold);
        let valid = get("valid", i) == 1.0 && get("joint_limit_flags", i) == 0.0;
        successes += usize::from(valid && scoop >= threshold);
    }
    assert_eq!(m["successes"].as_f64().unwrap(), successes as f64, "{m}");
    assert_eq!(v[0]["success"].as_bool().unwrap(), successes >= 1);
}

/// A verdict line with the oracle's masses (no candidate stored).
fn mass_record(i: usize, fraction: f64, success: bool) -> String {
    serde_json::json!({
        "scene": "rice-serving", "candidate_id": format!("{i:016x}"), "iteration": i,
        "delta": 0.01 * i as f64, "success": success, "teacher": "person",
        "measurements": {"target_mass_g": 20.0 * fraction, "demo_mass_g": 20.0},
    })
    .to_string()
}

/// A verdict file `dir/name` of [`mass_record`]s, one per `(fraction, success)`.
fn mass_file(dir: &Path, name: &str, answers: &[(f64, bool)]) -> std::path::PathBuf {
    let lines: Vec<String> = answers
        .iter()
        .enumerate()
        .map(|(i, &(f, s))| mass_record(i, f, s) + "\n")
        .collect();
    crate::util::write(dir, name, &lines.concat())
}

#[test]
fn a_fitted_teacher_is_fitted_from_a_verdict_file_and_named_with_its_curve() {
    let d = tmp();
    // a person who accepts 0.5 of the demo about half the time, inconsistently near it
    let answers = [
        (0.2, false),
        (0.3, false),
        (0.4, false),
        (0.45, true),
        (0.5, false),
        (0.55, true),
        (0.6, false),
        (0.65, true),
        (0.7, true),
        (0.8, true),
    ];
    let file = mass_file(d.path(), "person.jsonl", &answers);
    let teacher = format!("fitted:{}", file.display());
    let o = rice(d.path(), &teacher, &["--iterations", "1"], "fitted");
    let out = d.path().join("fitted");
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("fitted teacher from") && o.stdout.contains("midpoint"),
        "{}",
        o.stdout
    );
    let fit: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fitted_model.json")).unwrap())
            .unwrap();
    let mid = fit["fit"]["midpoint"].as_f64().unwrap();
    assert!((0.4..0.6).contains(&mid), "{fit}");
    let v = verdict_lines(&out.join("verdicts.jsonl"));
    let name = v[0]["teacher"].as_str().unwrap();
    assert!(
        name.starts_with(&format!("{teacher}(midpoint={mid:.4},slope=")),
        "{name}"
    );
    // its probability is the fitted curve at the delivered fraction
    let m = &v[0]["measurements"];
    let x = m["target_mass_g"].as_f64().unwrap() / m["demo_mass_g"].as_f64().unwrap();
    let slope = fit["fit"]["slope"].as_f64().unwrap();
    let p = 1.0 / (1.0 + (-slope * (x - mid)).exp());
    assert!((m["teacher_p_success"].as_f64().unwrap() - p).abs() < 1e-12);

    // a consistent person: separated verdicts, no maximum-likelihood curve
    let sep = [(0.3, false), (0.4, false), (0.6, true), (0.7, true)];
    let file = mass_file(d.path(), "consistent.jsonl", &sep);
    let o = rice(d.path(), &format!("fitted:{}", file.display()), &[], "sep");
    crate::util::assert_bad_input(&o, &["consistent.jsonl", "separated", "strict:f=", "0.500"]);
}

#[test]
fn compare_prints_and_plots_the_logistic_fit_of_the_reference() {
    let d = tmp();
    let answers = [
        (0.2, false),
        (0.3, false),
        (0.4, true),
        (0.45, false),
        (0.5, true),
        (0.55, false),
        (0.6, true),
        (0.7, true),
        (0.8, true),
    ];
    let person: Vec<String> = answers
        .iter()
        .enumerate()
        .map(|(i, &(_, s))| {
            serde_json::json!({
                "scene": "rice-serving", "candidate_id": format!("{i:016x}"), "iteration": i,
                "delta": 0.01 * i as f64, "success": s, "teacher": "person",
            })
            .to_string()
        })
        .collect();
    let oracle: Vec<String> = answers
        .iter()
        .enumerate()
        .map(|(i, &(f, _))| mass_record(i, f, f >= 0.5).replace("\"person\"", "\"scale\""))
        .collect();
    let a = crate::util::write(d.path(), "person.jsonl", &(person.join("\n") + "\n"));
    let b = crate::util::write(d.path(), "oracle.jsonl", &(oracle.join("\n") + "\n"));
    let out = d.path().join("cmp");
    let args = |json: bool| {
        let mut v = vec![
            "compare".to_string(),
            "--verdicts".into(),
            a.display().to_string(),
            "--against".into(),
            b.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ];
        if json {
            v.push("--json".into());
        }
        v
    };
    let o = psps(
        d.path(),
        &args(false).iter().map(String::as_str).collect::<Vec<_>>(),
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout
            .contains("logistic fit of the reference: P(success)"),
        "{}",
        o.stdout
    );
    let o = psps(
        d.path(),
        &args(true).iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let r: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    let want = {
        // the same fit computed by the library on the same (fraction, verdict) pairs
        let xy: Vec<(f64, bool)> = answers.iter().map(|&(f, s)| (20.0 * f / 20.0, s)).collect();
        psps_oracles::teachers::fit_logistic(&xy).unwrap()
    };
    assert_eq!(r["logistic"]["midpoint"].as_f64().unwrap(), want.midpoint);
    assert_eq!(
        r["logistic"]["slope_ci"][1].as_f64().unwrap(),
        want.slope_ci[1]
    );
    assert!(
        out.join("compare_logistic.png").is_file() && out.join("compare_logistic.svg").is_file()
    );
}
