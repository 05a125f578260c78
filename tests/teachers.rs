//! `psps run --teacher oracle|human|replay:FILE`: every verdict recorded to
//! verdicts.jsonl; a replay reproduces the oracle's run exactly; a human
//! driven through piped stdin (typos asked again, failure times, early end
//! of input stopping cleanly with what was recorded).

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use crate::util::{psps, tmp};

fn summary(dir: &Path) -> serde_json::Value {
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let m = s.as_object_mut().unwrap();
    m.remove("wall_time_s");
    m.remove("teacher");
    s
}

fn with_stdin(cwd: &Path, args: &[&str], input: &str) -> (i32, String, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_psps"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    c.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let o = c.wait_with_output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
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
    assert_ne!(o.code, 0);
    assert!(
        o.stderr.contains("replay") || o.stderr.contains("candidate"),
        "{}",
        o.stderr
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
    let args = [
        "run",
        "--scene",
        "feeding-2d",
        "--teacher",
        "human",
        "--iterations",
        "4",
        "--out",
        out.to_str().unwrap(),
    ];
    // y; a typo then y; a failure with a time; then end of input before the 4th answer.
    let (code, stdout, stderr) = with_stdin(d.path(), &args, "y\nmaybe\ny\nn 2.5\n");
    assert_eq!(code, 0, "stdout: {stdout}\nstderr: {stderr}");
    let s = summary(&out);
    assert_eq!(s["successes"], serde_json::json!([true, true, false]));
    assert!(s["stopped"].is_string(), "end of input stops cleanly: {s}");
    assert_eq!(
        s["iterations"][2]["failure_times"],
        serde_json::json!([2.5])
    );
    let v = std::fs::read_to_string(out.join("verdicts.jsonl")).unwrap();
    assert_eq!(v.lines().count(), 3, "what was answered is recorded");
    assert!(
        stderr.contains("delta"),
        "the prompt shows the delta: {stderr}"
    );
}
