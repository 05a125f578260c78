//! Provenance (issue 12): every verdict record and `summary.json` name the
//! setup (scene, demo, URDF, physics, food, threshold, pile seed, with
//! content hashes); `psps compare` and `--teacher replay:` re-create it, and
//! refuse (exit 2, naming the field) a setup that cannot be re-created.

use std::path::Path;

use serde_json::Value;

use crate::util::{assert_bad_input, json_file, json_lines, psps, reduced_scene, tmp};

/// A 2D run on a demonstration that is not the scene's (drawn with seed 5
/// into `demo.csv`); returns the run folder.
fn run_on_own_demo(d: &Path) -> std::path::PathBuf {
    let demo = d.join("demo.csv");
    let o = psps(
        d,
        &["demo-2d", "--seed", "5", "--out", demo.to_str().unwrap()],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let a = d.join("a");
    let o = psps(
        d,
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--demo",
            "demo.csv",
            "--out",
            a.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    a
}

#[test]
fn replay_and_compare_re_create_the_recorded_demo() {
    let d = tmp();
    let a = run_on_own_demo(d.path());
    let s = json_file(&a.join("summary.json"));
    let p = &s["provenance"];
    assert_eq!(p["kind"], "feeding-2d");
    assert_eq!(p["demo_given"], true);
    assert_eq!(p["demo_hash"], s["demo_hash"], "the demo's content hash");
    assert!(
        p["demo_file"].as_str().unwrap().ends_with("demo.csv") && p["scene_hash"].is_string(),
        "{p}"
    );
    let records = json_lines(&a.join("verdicts.jsonl"));
    assert_eq!(records.len(), 6);
    for r in &records {
        assert_eq!(&r["provenance"], p, "every verdict names the run's setup");
    }

    // Replay without --demo: the recorded demo is re-created (the scene's own
    // would make other candidates, which the file does not hold).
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
    let sb = json_file(&b.join("summary.json"));
    for k in [
        "demo_hash",
        "deltas",
        "successes",
        "bracket",
        "learned_hash",
    ] {
        assert_eq!(sb[k], s[k], "{k}");
    }

    // compare re-judges against the recorded setup, and says so in its records.
    let o = psps(
        d.path(),
        &[
            "compare",
            "--verdicts",
            a.join("verdicts.jsonl").to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let r: Value = serde_json::from_str(&o.stdout).unwrap();
    assert_eq!(r["pairs"], 6);
    assert_eq!(r["agreement"], 1.0);
    for j in json_lines(&a.join("compare/rejudged.jsonl")) {
        assert_eq!(j["provenance"]["demo_hash"], s["demo_hash"]);
    }
}

#[test]
fn a_setup_that_cannot_be_re_created_is_refused_naming_the_field() {
    let d = tmp();
    let a = run_on_own_demo(d.path());
    let verdicts = a.join("verdicts.jsonl");
    let replay = format!("replay:{}", verdicts.display());
    let replay_run = |out: &str| {
        psps(
            d.path(),
            &[
                "run",
                "--scene",
                "feeding-2d",
                "--teacher",
                &replay,
                "--out",
                d.path().join(out).to_str().unwrap(),
            ],
        )
    };
    let compare = || {
        psps(
            d.path(),
            &["compare", "--verdicts", verdicts.to_str().unwrap()],
        )
    };
    // The demo's content changed: one value moved by 1 px.
    let demo = d.path().join("demo.csv");
    let text = std::fs::read_to_string(&demo).unwrap();
    let mut rows: Vec<String> = text.lines().map(String::from).collect();
    let cells: Vec<String> = rows[3].split(',').map(String::from).collect();
    let x: f64 = cells[1].parse().unwrap();
    rows[3] = format!("{},{},{}", cells[0], x + 1.0, cells[2]);
    std::fs::write(&demo, rows.join("\n") + "\n").unwrap();
    assert_bad_input(&replay_run("b"), &["provenance.demo_hash"]);
    assert_bad_input(&compare(), &["provenance.demo_hash"]);
    assert!(!d.path().join("b").exists(), "refused before any output");
    // The demo is gone.
    std::fs::remove_file(&demo).unwrap();
    assert_bad_input(&replay_run("c"), &["provenance.demo_file", "demo.csv"]);
    assert_bad_input(&compare(), &["provenance.demo_file"]);
}

/// The physics a rice-serving run used (`--physics-rate`) goes with its
/// verdicts: `compare` re-judges at that rate, so the masses it measures are
/// bit for bit the run's (at the scene's 120 Hz they would differ).
#[test]
fn compare_re_creates_the_physics_of_a_rice_run() {
    let d = tmp();
    let scene = reduced_scene(d.path(), 1000);
    let a = d.path().join("a");
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            scene.to_str().unwrap(),
            "--physics-rate",
            "100",
            "--iterations",
            "1",
            "--seed",
            "2",
            "--skip-precheck",
            "--no-rerun",
            "--out",
            a.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}\n{}", o.stdout, o.stderr);
    let s = json_file(&a.join("summary.json"));
    let p = &s["provenance"];
    assert_eq!(p["physics"]["rate_hz"], 100.0);
    assert_eq!(p["pile_seed"], 2);
    assert_eq!(p["threshold"], 0.5);
    assert_eq!(p["food"], s["provenance"]["food"]);
    assert!(
        p["urdf_hash"].is_string() && p["food_preset"]["radius"].is_number(),
        "{p}"
    );
    let o = psps(
        d.path(),
        &[
            "compare",
            "--verdicts",
            a.join("verdicts.jsonl").to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let recorded = json_lines(&a.join("verdicts.jsonl"));
    let rejudged = json_lines(&a.join("compare/rejudged.jsonl"));
    assert_eq!(rejudged.len(), 1);
    assert_eq!(
        rejudged[0]["measurements"]["target_mass_g"], recorded[0]["measurements"]["target_mass_g"],
        "the re-judged rollout is the recorded one"
    );
    assert_eq!(rejudged[0]["provenance"], *p);
}
