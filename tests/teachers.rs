//! `psps run --teacher oracle|human|replay:FILE`: every verdict recorded to
//! verdicts.jsonl; a replay reproduces the oracle's run exactly; a human
//! driven through piped stdin (typos asked again, failure times, early end
//! of input stopping cleanly with what was recorded).

use std::path::Path;

use crate::util::{human_run, psps, tmp};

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
