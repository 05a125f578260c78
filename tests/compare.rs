//! `psps compare`: a human's verdicts against another file (known kappa) and
//! against the scale oracle re-judging the rice-serving candidates the
//! person watched; bad input exits 2.

use crate::util::{
    assert_bad_input, human_run, json_file, json_lines, psps, reduced_scene, tmp, write,
};

#[test]
fn two_verdict_files_give_the_known_confusion_and_kappa() {
    let d = tmp();
    let out = d.path().join("h");
    human_run(
        d.path(),
        "feeding-2d",
        &out,
        &["--rerun", "off"],
        "y
y
n
y
n
n
",
    );
    let a = json_lines(&out.join("verdicts.jsonl"));
    let human: Vec<bool> = a.iter().map(|v| v["success"].as_bool().unwrap()).collect();
    assert_eq!(human, [true, true, false, true, false, false]);
    // B: the same candidates, verdicts 0 and 2 flipped, another teacher.
    let b: Vec<String> = a
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut v = v.clone();
            if i == 0 || i == 2 {
                v["success"] = serde_json::json!(!human[i]);
            }
            v["teacher"] = serde_json::json!("other");
            v.as_object_mut().unwrap().remove("candidate");
            v.to_string()
        })
        .collect();
    let bp = write(d.path(), "b.jsonl", &(b.join("\n") + "\n"));
    let o = psps(
        d.path(),
        &[
            "compare",
            "--verdicts",
            out.join("verdicts.jsonl").to_str().unwrap(),
            "--against",
            bp.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let r: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    // rows = the human: TT 2 (1, 3), TF 1 (0), FT 1 (2), FF 2 (4, 5)
    assert_eq!(r["pairs"], 6);
    let c = &r["confusion"];
    let cells: Vec<i64> = ["tp", "fn", "fp", "tn"]
        .iter()
        .filter_map(|k| c.get(*k).and_then(|x| x.as_i64()))
        .collect();
    assert_eq!(cells.len(), 4, "confusion cells in {c}");
    assert_eq!(cells, [2, 1, 1, 2], "{c}");
    // p_o = 4/6, p_e = 1/2: kappa = 1/3
    assert!((r["agreement"].as_f64().unwrap() - 4.0 / 6.0).abs() < 1e-12);
    assert!(
        (r["kappa"].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-12,
        "{r}"
    );
    assert_eq!(r["disagreements"].as_array().unwrap().len(), 2);
    assert!(out.join("compare/compare.json").is_file());
}

#[test]
fn compare_bad_input_exits_2_naming_the_file_and_line() {
    let d = tmp();
    let o = psps(d.path(), &["compare", "--verdicts", "nope.jsonl"]);
    assert_bad_input(&o, &["nope.jsonl"]);
    let p = write(d.path(), "bad.jsonl", "{\"scene\": \"feeding-2d\"\n");
    let o = psps(d.path(), &["compare", "--verdicts", p.to_str().unwrap()]);
    assert_bad_input(&o, &["bad.jsonl", "line 1"]);
    let p = write(d.path(), "empty.jsonl", "\n");
    let o = psps(d.path(), &["compare", "--verdicts", p.to_str().unwrap()]);
    assert_bad_input(&o, &["empty.jsonl", "no verdicts"]);
}

/// A person judges two rice-serving candidates, watching each rollout in
/// run.rrd and never told the oracle's mass or verdict; `psps compare` then
/// re-judges the same candidates with the scale oracle, which measures the
/// same grams the person watched (same pile, same seed).
#[cfg(feature = "rerun")]
#[test]
fn a_human_on_rice_serving_is_compared_with_the_scale_oracle() {
    let d = tmp();
    let scene = reduced_scene(d.path(), 1000);
    let out = d.path().join("h");
    let (stdout, stderr) = human_run(
        d.path(),
        scene.to_str().unwrap(),
        &out,
        &["--iterations", "2", "--skip-precheck"],
        "y
n 5.5
",
    );
    assert_eq!(stderr.matches("simulated in").count(), 2, "{stderr}");
    assert!(
        !stdout.contains("iter 1/2") && !stdout.contains("FAILURE"),
        "the oracle's verdicts are not shown to the person: {stdout}"
    );
    let e = crate::util::rrd_entities(&out.join("run.rrd"));
    for want in ["/attempt/demo/", "/attempt/0/", "/attempt/1/"] {
        assert!(
            e.iter().any(|p| p.starts_with(want)),
            "{want} missing: {e:?}"
        );
    }
    let s = json_file(&out.join("summary.json"));
    let watched: Vec<f64> = s["masses_g"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_f64().expect("the watched rollout's mass"))
        .collect();
    assert_eq!(watched.len(), 2);

    let verdicts = out.join("verdicts.jsonl");
    // The records name their scene file by path and content hash: once the
    // file changed, the setup is refused before any physics, naming the field.
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, format!("{text}\n# changed\n")).unwrap();
    let o = psps(
        d.path(),
        &["compare", "--verdicts", verdicts.to_str().unwrap()],
    );
    assert_bad_input(&o, &["provenance.scene_hash"]);
    assert!(!o.stderr.contains("re-judged"), "{}", o.stderr);
    std::fs::write(&scene, text).unwrap();
    // Restored, compare re-creates the recorded setup by itself (no --scene).
    let o = psps(
        d.path(),
        &[
            "compare",
            "--verdicts",
            verdicts.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let r: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    assert_eq!(r["mode"], "rejudge");
    assert_eq!(r["pairs"], 2);
    assert_eq!(r["reference_teacher"], "human");
    assert_eq!(
        r["demo_mass_g"].as_f64().unwrap(),
        s["demo_mass_g"].as_f64().unwrap(),
        "the same demo weighs the same"
    );
    let rj = json_lines(&out.join("compare/rejudged.jsonl"));
    assert_eq!(rj.len(), 2);
    for (v, m) in rj.iter().zip(&watched) {
        assert_eq!(
            v["measurements"]["target_mass_g"].as_f64().unwrap(),
            *m,
            "re-judging measures what the person watched, bit for bit"
        );
    }
    // The confusion matrix agrees with the two sides' answers.
    let human = [true, false];
    let oracle: Vec<bool> = rj.iter().map(|v| v["success"].as_bool().unwrap()).collect();
    let agree = human.iter().zip(&oracle).filter(|(a, b)| a == b).count();
    assert!((r["agreement"].as_f64().unwrap() - agree as f64 / 2.0).abs() < 1e-12);
    assert!(out.join("compare/compare_mass.png").is_file());
}

/// Verdicts recorded on feeding-2d, given to the rice-serving scene (as
/// `compare --scene rice-serving` and as a `--teacher replay:` source), are
/// refused with exit 2 before any physics: no pile is settled, no rollout run.
#[test]
fn verdicts_of_another_scene_are_refused_before_any_physics() {
    let d = tmp();
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--out",
            "two",
            "--iterations",
            "2",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let verdicts = d.path().join("two/verdicts.jsonl");
    let v = verdicts.to_str().unwrap();
    let t = std::time::Instant::now();
    let o = psps(
        d.path(),
        &["compare", "--verdicts", v, "--scene", "rice-serving"],
    );
    assert_bad_input(&o, &["two/verdicts.jsonl", "another scene", "rice-serving"]);
    assert!(!o.stderr.contains("settled"), "{}", o.stderr);
    let replay = format!("replay:{v}");
    let o = psps(
        d.path(),
        &[
            "run",
            "--teacher",
            &replay,
            "--out",
            "rice",
            "--skip-precheck",
        ],
    );
    assert_bad_input(&o, &["--teacher replay:", "provenance.kind"]);
    assert!(!o.stdout.contains("settled the pile"), "{}", o.stdout);
    assert!(!d.path().join("rice").exists(), "nothing written");
    // Both refusals come before the pile would be settled (seconds of physics).
    assert!(t.elapsed().as_secs_f64() < 20.0, "{:?}", t.elapsed());
}
