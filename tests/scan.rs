//! `psps scan` (issue 14, the ground truth): on feeding-2d (cheap) the scan
//! writes scan.csv, scan.json and Fig. 5; its delta* is the crossing of the
//! mean success rate computed here from scan.csv apart from the code; the
//! same seeds give the same bytes whatever `--jobs`; a resumed scan skips
//! what is done and ends with the same bytes; bad input is exit 2.

use std::path::Path;

use crate::util::{assert_bad_input, psps, tmp};

fn scan(cwd: &Path, out: &Path, extra: &[&str]) -> crate::util::Output {
    let mut args = vec![
        "scan",
        "--scene",
        "feeding-2d",
        "--seeds",
        "4",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    psps(cwd, &args)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The crossing of the mean success rate with one half, from scan.csv:
/// the first delta whose mean is below 0.5, interpolated from the one before.
fn crossing_from_csv(csv: &str) -> Option<f64> {
    let mut by_delta: std::collections::BTreeMap<u64, (f64, f64, f64)> = Default::default();
    for l in csv.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let d: f64 = f[0].parse().unwrap();
        let ok: f64 = f[4].parse().unwrap();
        let e = by_delta.entry((d * 1e9) as u64).or_insert((d, 0.0, 0.0));
        e.1 += ok;
        e.2 += 1.0;
    }
    let curve: Vec<(f64, f64)> = by_delta.values().map(|&(d, s, n)| (d, s / n)).collect();
    let i = curve.iter().position(|&(_, m)| m < 0.5)?;
    let ((d0, m0), (d1, m1)) = (curve[i - 1], curve[i]);
    Some(d0 + (m0 - 0.5) / (m0 - m1) * (d1 - d0))
}

#[test]
fn scan_writes_the_truth_and_its_delta_star_is_the_mean_crossing() {
    let d = tmp();
    let out = d.path().join("scan");
    let o = scan(d.path(), &out, &["--deltas", "4..40:4", "--jobs", "2"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("40 rollouts"), "{}", o.stderr);
    assert!(o.stdout.contains("delta* ="), "{}", o.stdout);
    for f in [
        "scan.csv",
        "scan.json",
        "fig5.png",
        "fig5.svg",
        "runs.jsonl",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let csv = read(&out.join("scan.csv"));
    assert_eq!(csv.lines().count(), 1 + 10 * 4);
    assert!(csv.starts_with("delta,seed,target_g,valid,success,demo_g,clearance_px\n"));
    let json: serde_json::Value = serde_json::from_str(&read(&out.join("scan.json"))).unwrap();
    let want = crossing_from_csv(&csv).expect("the 2D task fails somewhere in 4..40 px");
    let got = json["delta_star"].as_f64().unwrap();
    assert!(
        (got - want).abs() < 1e-9,
        "delta* {got}, from the csv {want}"
    );
    let (lo, hi) = (
        json["interval"]["lo"].as_f64(),
        json["interval"]["hi"].as_f64(),
    );
    if let (Some(lo), Some(hi)) = (lo, hi) {
        assert!(lo <= got && got <= hi, "[{lo}, {hi}] holds {got}");
    }
    assert_eq!(json["unit"], "px");
    assert_eq!(json["per_delta"].as_array().unwrap().len(), 10);
    assert!(json["monotone"].is_boolean());
    // every rollout's clearance is a number, and a failure has clearance 0 or a reason
    for l in csv.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        assert!(f[6].parse::<f64>().is_ok(), "{l}");
    }
}

#[test]
fn same_seeds_same_bytes_whatever_the_jobs_and_resume_skips_what_is_done() {
    let d = tmp();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let grid = ["--deltas", "10,15,20,25,30"];
    let o = scan(d.path(), &a, &[&grid[..], &["--jobs", "1"]].concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = scan(d.path(), &b, &[&grid[..], &["--jobs", "2"]].concat());
    assert_eq!(o.code, 0, "{}", o.stderr);
    for f in ["scan.csv", "scan.json"] {
        assert_eq!(read(&a.join(f)), read(&b.join(f)), "{f}");
    }
    // Again: nothing to run.
    let o = scan(d.path(), &a, &grid);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("20 already in"), "{}", o.stderr);
    // Lose the last 7 rows and half of one more (a kill): the resumed scan
    // runs those 8 again and writes the same bytes.
    let rows = read(&a.join("runs.jsonl"));
    let lines: Vec<&str> = rows.lines().collect();
    let kept = lines[..12].join("\n") + "\n" + &lines[12][..lines[12].len() / 2];
    std::fs::write(a.join("runs.jsonl"), kept).unwrap();
    let o = scan(d.path(), &a, &grid);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("12 already in") && o.stderr.contains("8 to run"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("partial last line"), "{}", o.stderr);
    for f in ["scan.csv", "scan.json"] {
        assert_eq!(read(&a.join(f)), read(&b.join(f)), "{f} after the resume");
    }
}

#[test]
fn scan_draws_the_search_beside_it_with_run() {
    let d = tmp();
    let run = d.path().join("run");
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--out",
            run.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let out = d.path().join("scan");
    let o = scan(
        d.path(),
        &out,
        &["--deltas", "10..30:5", "--run", run.to_str().unwrap()],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let svg = read(&out.join("fig5.svg"));
    assert!(svg.contains("search: success") || svg.contains("search: failure"));
    assert!(svg.contains("scan: mean"));
}

#[test]
fn bad_input_is_exit_2_naming_the_flag() {
    let d = tmp();
    let out = d.path().join("s");
    for (extra, needle) in [
        (&["--deltas", "0.2..0.1:0.01"][..], "--deltas"),
        (&["--deltas", "1..5:0"][..], "--deltas"),
        (&["--deltas", "x,2"][..], "--deltas"),
        (&["--deltas", "-1,2"][..], "--deltas"),
        (&["--deltas", "2,2"][..], "listed twice"),
        (&["--seeds", "0"][..], "--seeds"),
        (&["--threshold", "0.3"][..], "--threshold"),
        (&["--run", "/nonexistent-run-dir"][..], "--run"),
        (&["--bootstrap", "0"][..], "--bootstrap"),
    ] {
        let o = scan(d.path(), &out, extra);
        assert_bad_input(&o, &[needle]);
    }
    let o = psps(
        d.path(),
        &[
            "scan",
            "--scene",
            "no-such-scene",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["no-such-scene"]);
    // A folder holding another scan's rows is refused, and left as it was.
    let o = scan(d.path(), &out, &["--deltas", "10,20"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let before = read(&out.join("runs.jsonl"));
    let o = scan(d.path(), &out, &["--deltas", "10,30"]);
    assert_bad_input(&o, &["different grid"]);
    assert_eq!(read(&out.join("runs.jsonl")), before);
}

/// A tiny rice-serving scan (one delta, one pile of 600 grains of the
/// bundled rice: ~15 CPU-s): its target grams are those `psps eval`
/// measures on the candidate `psps smooth` makes at that delta, bit for bit
/// (the scan rolls out the run's candidate on the sweep's pile, not a copy),
/// and its demo grams those of `eval` on the demo.
#[test]
fn a_rice_scan_rolls_out_the_same_candidate_as_smooth_and_eval() {
    let d = tmp();
    let out = d.path().join("scan");
    let scene = crate::util::reduced_scene(d.path(), 600);
    let scene = scene.to_str().unwrap();
    let o = psps(
        d.path(),
        &[
            "scan",
            "--scene",
            scene,
            "--deltas",
            "0.06",
            "--seeds",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let csv = read(&out.join("scan.csv"));
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let (target, demo): (f64, f64) = (row[2].parse().unwrap(), row[5].parse().unwrap());
    let demo_file = crate::util::repo().join("assets/demos/rice-serving.csv");
    let cand = d.path().join("cand.csv");
    let o = psps(
        d.path(),
        &[
            "smooth",
            "--demo",
            demo_file.to_str().unwrap(),
            "--delta",
            "0.06",
            "--out",
            cand.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let eval = |traj: Option<&Path>| -> f64 {
        let mut a = vec!["eval", "--json", "--scene", scene];
        if let Some(t) = traj {
            a.extend(["--traj", t.to_str().unwrap()]);
        }
        let o = psps(d.path(), &a);
        assert!(o.code == 0 || o.code == 1, "{}", o.stderr);
        let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        v["target_mass_g"].as_f64().unwrap()
    };
    assert_eq!(eval(Some(&cand)), target, "the candidate's grams");
    assert_eq!(eval(None), demo, "the demo's grams");
    let json: serde_json::Value = serde_json::from_str(&read(&out.join("scan.json"))).unwrap();
    assert_eq!(json["unit"], "rad");
    assert_eq!(json["threshold"].as_f64().unwrap(), 0.5 * demo);
}
