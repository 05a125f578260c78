//! `psps sweep` and `psps merge` on the 2D task (and one rice-serving row):
//! deterministic rows whatever `--jobs`, resumable after a kill at any moment (no finished run lost or
//! duplicated, a half-written last line repaired), shards that are disjoint
//! and cover the grid, sharded-then-merged equal to whole, bad input refused
//! without touching what is written.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::{assert_bad_input, psps, tmp, write};

/// `psps merge FROM --out OUT` in `cwd`.
fn merge_one(cwd: &Path, from: &Path, out: &Path) -> crate::util::Output {
    psps(
        cwd,
        &[
            "merge",
            from.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    )
}

/// The rows of a runs.jsonl, by id (and a check that no id repeats).
fn rows(dir: &Path) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let id = v["id"].as_str().unwrap().to_string();
        assert!(
            out.insert(id.clone(), line.to_string()).is_none(),
            "run {id} appears twice"
        );
    }
    out
}

const GRID: &[&str] = &[
    "--scene",
    "feeding-2d",
    "--delta0",
    "4,8",
    "--growth",
    "2,3",
    "--seeds",
    "0..6",
];

fn sweep(cwd: &Path, out: &Path, extra: &[&str]) -> crate::util::Output {
    let mut args = vec!["sweep", "--out", out.to_str().unwrap()];
    args.extend_from_slice(GRID);
    args.extend_from_slice(extra);
    psps(cwd, &args)
}

#[test]
fn rows_are_identical_whatever_the_jobs_and_resume_skips_done_runs() {
    let d = tmp();
    let one = d.path().join("one");
    let two = d.path().join("two");
    let o = sweep(d.path(), &one, &["--jobs", "1"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("runs/min"),
        "throughput is printed: {}",
        o.stderr
    );
    let o = sweep(d.path(), &two, &["--jobs", "2"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (a, b) = (rows(&one), rows(&two));
    assert_eq!(a.len(), 2 * 2 * 6);
    assert_eq!(a, b, "byte-identical rows after sorting by id");
    // Every row is a finished search with the paper's bookkeeping.
    for line in a.values() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let r = &v["result"];
        assert!(r["error"].is_null(), "{line}");
        assert_eq!(r["deltas"].as_array().unwrap().len(), 6);
        let fails = r["successes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|s| !s.as_bool().unwrap())
            .count();
        assert_eq!(r["failures"].as_u64().unwrap() as usize, fails);
        assert!(r["cost_ratio"].as_f64().unwrap() >= 1.0);
    }
    // Again: nothing to do, nothing duplicated.
    let o = sweep(d.path(), &one, &["--jobs", "2"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("24 already in"), "{}", o.stderr);
    assert_eq!(rows(&one), a);
}

#[test]
fn a_killed_sweep_loses_and_duplicates_nothing() {
    let d = tmp();
    let reference = d.path().join("ref");
    let grid = [
        "--scene",
        "feeding-2d",
        "--delta0",
        "4,8",
        "--growth",
        "2,3",
        "--seeds",
        "0..40",
    ];
    let run = |out: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_psps"));
        c.arg("sweep")
            .arg("--out")
            .arg(out)
            .args(grid)
            .args(["--jobs", "1"]);
        c.current_dir(d.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        c
    };
    assert!(run(&reference).status().unwrap().success());
    let want = rows(&reference);
    assert_eq!(want.len(), 160);

    let out = d.path().join("killed");
    let mut child = run(&out).spawn().unwrap();
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(out.join("runs.jsonl")).map_or(0, |t| t.lines().count());
        if n >= 5 || start.elapsed() > Duration::from_secs(30) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // The dead sweep's lock file stays, its lock does not: the resume below must run.
    assert!(out.join("sweep.lock").is_file());
    let before = rows(&out);
    assert!(
        !before.is_empty() && before.len() < want.len(),
        "killed mid-sweep: {} rows",
        before.len()
    );
    // A kill during a write leaves a prefix of a line: simulate the worst case.
    let partial = &want.values().next().unwrap()[..40];
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(out.join("runs.jsonl"))
        .unwrap();
    std::io::Write::write_all(&mut f, partial.as_bytes()).unwrap();
    drop(f);

    let mut c = run(&out);
    c.stderr(Stdio::piped());
    let o = c.output().unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("partial last line"), "{err}");
    let after = rows(&out);
    assert_eq!(
        after, want,
        "every run exactly once, the same rows as an uninterrupted sweep"
    );
    for (id, line) in &before {
        assert_eq!(&after[id], line, "finished rows are kept as they were");
    }
}

#[test]
fn shards_are_disjoint_cover_the_grid_and_merge_like_the_whole() {
    let d = tmp();
    let whole = d.path().join("whole");
    assert_eq!(sweep(d.path(), &whole, &[]).code, 0);
    let mut union = BTreeMap::new();
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let s = d.path().join(format!("shard-{k}"));
        let o = sweep(d.path(), &s, &["--shard", &format!("{k}/3")]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        for (id, line) in rows(&s) {
            assert!(union.insert(id, line).is_none(), "shards overlap");
        }
        dirs.push(s);
    }
    assert_eq!(union, rows(&whole), "the shards' union is the whole grid");

    let m1 = d.path().join("m-whole");
    let o = merge_one(d.path(), &whole, &m1);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let m2 = d.path().join("m-shards");
    let mut args = vec!["merge"];
    args.extend(dirs.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--out", m2.to_str().unwrap()]);
    let o = psps(d.path(), &args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let a = std::fs::read_to_string(m1.join("summary.csv")).unwrap();
    assert_eq!(a, std::fs::read_to_string(m2.join("summary.csv")).unwrap());
    assert_eq!(
        a.lines().count(),
        1 + 4,
        "one row per schedule (2 delta0 x 2 growth)"
    );
    for f in [
        "cost_ratio.png",
        "cost_ratio.svg",
        "failures.png",
        "failures.svg",
    ] {
        assert!(std::fs::metadata(m1.join(f)).unwrap().len() > 500, "{f}");
    }
}

#[test]
fn bad_sweeps_exit_2_and_keep_what_is_written() {
    let d = tmp();
    let out = d.path().join("s");
    assert_eq!(sweep(d.path(), &out, &[]).code, 0);
    let before = std::fs::read(out.join("runs.jsonl")).unwrap();
    // A different grid into the same folder.
    let o = psps(
        d.path(),
        &[
            "sweep",
            "--scene",
            "feeding-2d",
            "--seeds",
            "0..3",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["different grid"]);
    assert_eq!(
        std::fs::read(out.join("runs.jsonl")).unwrap(),
        before,
        "nothing overwritten"
    );
    for (spec, needle) in [("3/2", "--shard"), ("0/4", "--shard"), ("x", "--shard")] {
        let o = sweep(d.path(), &d.path().join("t"), &["--shard", spec]);
        assert_bad_input(&o, &[needle]);
    }
    let g = write(d.path(), "g.toml", "delta0 = [\n");
    let o = psps(
        d.path(),
        &[
            "sweep",
            "--grid",
            g.to_str().unwrap(),
            "--out",
            d.path().join("u").to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["g.toml"]);
    let g = write(d.path(), "e.toml", "seeds = []\n");
    let o = psps(
        d.path(),
        &[
            "sweep",
            "--grid",
            g.to_str().unwrap(),
            "--out",
            d.path().join("v").to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["empty"]);
    let o = psps(
        d.path(),
        &[
            "sweep",
            "--growth",
            "1",
            "--out",
            d.path().join("w").to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["--growth"]);
}

/// Issue 12: two sweeps into one folder both exited 0 and wrote hundreds of
/// duplicated rows. The folder is held by an OS lock: of two sweeps started
/// at the same moment one runs, the other exits 2 at once naming the folder,
/// and every run id appears once.
#[test]
fn two_sweeps_into_one_folder_one_is_refused_at_once() {
    let d = tmp();
    let out = d.path().join("shared");
    // Long enough (seconds at one job) that the loser's start falls inside the winner's run.
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_psps"))
            .arg("sweep")
            .arg("--out")
            .arg(&out)
            .args([
                "--scene",
                "feeding-2d",
                "--delta0",
                "4,8",
                "--seeds",
                "0..300",
            ])
            .args(["--jobs", "1"])
            .current_dir(d.path())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut children = [spawn(), spawn()];
    let started = Instant::now();
    // When each one ended (polled, so a quick refusal is timed as such).
    let mut ended = [None, None];
    while ended.iter().any(Option::is_none) {
        for (c, e) in children.iter_mut().zip(ended.iter_mut()) {
            if e.is_none() && c.try_wait().unwrap().is_some() {
                *e = Some(started.elapsed());
            }
        }
        assert!(started.elapsed() < Duration::from_secs(60), "hung");
        std::thread::sleep(Duration::from_millis(5));
    }
    let results: Vec<(i32, String, Duration)> = children
        .into_iter()
        .zip(ended)
        .map(|(c, e)| {
            let o = c.wait_with_output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr).into_owned();
            (o.status.code().unwrap_or(-1), err, e.unwrap())
        })
        .collect();
    let refused: Vec<_> = results.iter().filter(|r| r.0 == 2).collect();
    let ran: Vec<_> = results.iter().filter(|r| r.0 == 0).collect();
    assert_eq!(
        (refused.len(), ran.len()),
        (1, 1),
        "one refused, one ran: {results:?}"
    );
    let (_, err, refused_at) = refused[0];
    assert!(
        *refused_at < ran[0].2,
        "refused at once ({refused_at:?}), while the other ran ({:?})",
        ran[0].2
    );
    assert!(
        err.contains(out.to_str().unwrap()) && err.contains("another sweep"),
        "the refusal names the folder: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        !err.contains("runs/min"),
        "the refused sweep ran nothing: {err}"
    );
    let rows = rows(&out); // asserts that no id repeats
    assert_eq!(rows.len(), 2 * 300, "every run exactly once");
    assert!(out.join("sweep.lock").is_file());
}

/// Issue 12: sweeps hard-coded the scale oracle's 0.5 threshold and left it
/// out of the run's id. It is a grid axis: part of the id when given, absent
/// (and the ids those of older sweeps) when not; refused where no scale
/// oracle judges; and the text axes are typed, so a typo is an error naming
/// the key instead of a silent fallback to the default.
#[test]
fn threshold_is_a_grid_axis_and_typos_are_refused() {
    let d = tmp();
    let list = |extra: &[&str]| {
        let mut args = vec!["sweep", "--scene", "rice-serving", "--list"];
        args.extend_from_slice(extra);
        let o = psps(d.path(), &args);
        assert_eq!(o.code, 0, "{}", o.stderr);
        o.stdout
    };
    let default = list(&[]);
    assert_eq!(default.lines().count(), 1);
    assert!(!default.contains("threshold"), "{default}");
    let two = list(&["--threshold", "0.3,0.9"]);
    let lines: Vec<&str> = two.lines().collect();
    assert_eq!(lines.len(), 2);
    assert!(
        lines[0].ends_with("food=default;threshold=0.3;seed=0"),
        "{two}"
    );
    assert!(
        lines[1].ends_with("food=default;threshold=0.9;seed=0"),
        "{two}"
    );
    let ids: Vec<&str> = lines.iter().map(|l| l.split(' ').next().unwrap()).collect();
    assert_ne!(ids[0], ids[1]);
    assert!(!default.starts_with(ids[0]) && !default.starts_with(ids[1]));
    let out = d.path().join("t");
    let o = sweep(d.path(), &out, &["--threshold", "0.3"]);
    assert_bad_input(&o, &["--threshold", "rice-serving"]);
    for (flag, bad) in [
        ("--threshold", "1.5"),
        ("--smoother", "splines"),
        ("--schedule", "Paper"),
        ("--feedback", "temporl"),
    ] {
        let o = sweep(d.path(), &out, &[flag, bad]);
        assert_bad_input(&o, &[flag, bad]);
    }
}

/// Issue 14: `teacher` is a grid axis (the oracle's runs keep the ids and
/// rows of a grid without it); with `truth_deltas`/`truth_seeds` the sweep
/// scans each setup once into `<out>/truth/` (a resumed sweep does not
/// scan again) and `psps merge` scores every (schedule, teacher) against
/// its delta*: the errors in summary.csv are the learned deltas of the
/// rows minus the truth's delta*, recomputed here.
#[test]
fn teachers_are_an_axis_and_merge_scores_runs_against_the_truth() {
    let d = tmp();
    let (plain, taught) = (d.path().join("plain"), d.path().join("taught"));
    let base = ["--scene", "feeding-2d", "--seeds", "0..4"];
    let o = psps(
        d.path(),
        &[&["sweep", "--out", plain.to_str().unwrap()][..], &base].concat(),
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let args = [
        &["sweep", "--out", taught.to_str().unwrap()][..],
        &base,
        &[
            "--teacher",
            "oracle,flip:p=0.3",
            "--truth-deltas",
            "4..40:4",
            "--truth-seeds",
            "4",
        ],
    ]
    .concat();
    let o = psps(d.path(), &args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("the ground truth of"), "{}", o.stderr);
    let (p, t) = (rows(&plain), rows(&taught));
    assert_eq!(t.len(), 8);
    for (id, line) in &p {
        assert_eq!(t.get(id), Some(line), "the oracle's run {id} is unchanged");
    }
    let flipped: Vec<serde_json::Value> = t
        .iter()
        .filter(|(id, _)| !p.contains_key(*id))
        .map(|(_, l)| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(flipped.len(), 4);
    for v in &flipped {
        assert_eq!(v["params"]["teacher"], "flip:p=0.3");
        assert!(v["result"]["true_success"].is_boolean(), "{v}");
    }
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(taught.join("truth.json")).unwrap()).unwrap();
    let entry = truth.as_object().unwrap().values().next().unwrap();
    let star = entry["delta_star"]
        .as_f64()
        .expect("delta* inside 4..40 px");
    // Resumed: no new scan, no new run.
    let o = psps(d.path(), &args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!o.stderr.contains("the ground truth of"), "{}", o.stderr);
    assert!(o.stderr.contains("8 already in"), "{}", o.stderr);
    let merged = d.path().join("merged");
    let o = psps(
        d.path(),
        &[
            "merge",
            taught.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    for f in ["true_success.png", "error_vs_failures.svg"] {
        assert!(merged.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(merged.join("summary.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let mut seen = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let teacher = f[col("teacher")];
        let learned: Vec<f64> = t
            .values()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|v| v["params"]["teacher"].as_str().unwrap_or("oracle") == teacher)
            .map(|v| v["result"]["best_delta"].as_f64().unwrap_or(0.0))
            .collect();
        let want = learned.iter().map(|x| x - star).sum::<f64>() / learned.len() as f64;
        let got: f64 = f[col("delta_error_mean")].parse().unwrap();
        assert!((got - want).abs() < 1e-9, "{teacher}: {got} vs {want}");
        let unsafe_rate: f64 = f[col("unsafe_rate")].parse().unwrap();
        let above = learned.iter().filter(|x| **x > star).count() as f64 / 4.0;
        assert_eq!(unsafe_rate, above, "{teacher}");
        assert_eq!(f[col("scored")], "4");
        seen += 1;
    }
    assert_eq!(seen, 2, "one row per teacher");
}

#[test]
fn bad_teachers_and_truth_settings_are_exit_2() {
    let d = tmp();
    let out = d.path().join("s");
    for (extra, needle) in [
        (&["--teacher", "human"][..], "--teacher"),
        (&["--teacher", "flip:p=2"][..], "--teacher"),
        (&["--teacher", "noisy:sigma=0.1"][..], "rice-serving"),
        (&["--truth-deltas", "4..40:4"][..], "truth_seeds"),
        (
            &["--truth-deltas", "40..4:4", "--truth-seeds", "2"][..],
            "--truth-deltas",
        ),
    ] {
        let o = sweep(d.path(), &out, extra);
        assert_bad_input(&o, &[needle]);
    }
}

/// The shipped rice-serving grid parses: 3 schedules x 4 teachers x 16
/// piles, the oracle's runs without a teacher in their ids.
#[test]
fn the_rice_schedules_grid_lists_192_runs() {
    let d = tmp();
    let grid = crate::util::repo().join("scenes/sweeps/rice-schedules.toml");
    let out = d.path().join("s");
    let o = psps(
        &crate::util::repo(),
        &[
            "sweep",
            "--grid",
            grid.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--list",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let lines: Vec<&str> = o.stdout.lines().collect();
    assert_eq!(lines.len(), 3 * 4 * 16);
    let oracle = lines.iter().filter(|l| !l.contains("teacher=")).count();
    assert_eq!(oracle, 3 * 16);
    assert!(lines
        .iter()
        .any(|l| l.contains("teacher=fitted:scenes/sweeps/example-person.jsonl")));
}

/// A rice-serving sweep row records the demo's grams on its pile
/// (`demo_mass_g`): on seed 0 those of `psps eval` of the demo on the same
/// scene, bit for bit; `psps merge` reports their mean (`demo_mass_g_mean`).
#[test]
fn a_rice_sweep_records_the_demos_grams() {
    let d = tmp();
    let scene = crate::util::reduced_scene(d.path(), 600);
    let scene = scene.to_str().unwrap();
    let out = d.path().join("sw");
    let o = psps(
        d.path(),
        &[
            "sweep",
            "--scene",
            scene,
            "--iterations",
            "1",
            "--seeds",
            "0..1",
            "--jobs",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    let row: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let demo_g = row["result"]["demo_mass_g"].as_f64().expect("demo_mass_g");
    let o = psps(d.path(), &["eval", "--scene", scene, "--json"]);
    assert!(o.code == 0 || o.code == 1, "{}", o.stderr);
    let eval: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    assert_eq!(eval["target_mass_g"].as_f64().unwrap(), demo_g);
    let merged = d.path().join("merged");
    let o = merge_one(d.path(), &out, &merged);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let csv = std::fs::read_to_string(merged.join("summary.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "demo_mass_g_mean")
        .unwrap();
    let first = lines.next().unwrap();
    assert_eq!(
        first.split(',').nth(k).unwrap().parse::<f64>().unwrap(),
        demo_g
    );
}
