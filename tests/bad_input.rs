//! Every input the CLI takes, when wrong: exit code 2 and a message naming
//! the flag, file, line or field. Never a panic.

use crate::util::{assert_bad_input, bundled_demo, psps, repo, tmp, write};

fn run(args: &[&str]) -> crate::util::Output {
    let cwd = tmp();
    let out = cwd.path().join("out");
    let mut all = vec!["run", "--out", out.to_str().unwrap()];
    if !args.contains(&"--scene") {
        all.extend_from_slice(&["--scene", "feeding-2d"]);
    }
    all.extend_from_slice(args);
    psps(cwd.path(), &all)
}

#[test]
fn bad_search_flags_name_the_flag() {
    for (args, needles) in [
        (&["--delta0", "-1"][..], &["--delta0", "-1"][..]),
        (&["--delta0", "0"], &["--delta0"]),
        (&["--delta0", "NaN"], &["--delta0", "NaN"]),
        (&["--delta0", "inf"], &["--delta0"]),
        (&["--iterations", "0"], &["--iterations"]),
        (&["--growth", "1"], &["--growth"]),
        (&["--growth", "0.5"], &["--growth"]),
        (&["--split", "0"], &["--split"]),
        (&["--split", "1.5"], &["--split"]),
        (&["--endpoint-weight", "0"], &["--endpoint-weight"]),
        (&["--endpoint-weight", "-5"], &["--endpoint-weight"]),
        (
            &["--feedback", "temporal", "--feedback-gain", "0.5"],
            &["--feedback-gain"],
        ),
        (&["--feedback-window", "-1"], &["--feedback-window"]),
    ] {
        let o = run(args);
        assert_bad_input(&o, needles);
    }
}

#[test]
fn usage_errors_are_bad_input() {
    for args in [
        &["--delta0", "five"][..],
        &["--smoother", "bezier"],
        &["--feedback", "sometimes"],
        &["--no-such-flag"],
        &["--iterations", "-3"],
        &["--demo", "a.csv", "--demo-seed", "3"],
    ] {
        let o = run(args);
        assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
        assert!(!o.stderr.contains("panicked"));
    }
}

#[test]
fn unknown_scene_names_the_flag() {
    let o = run(&["--scene", "no-such-scene"]);
    assert_bad_input(&o, &["--scene no-such-scene", "feeding-2d"]);
    let o = run(&["--scene", "nowhere/x.toml"]);
    assert_bad_input(&o, &["--scene nowhere/x.toml", "no such file"]);
}

#[test]
fn bad_scene_files_name_the_file_and_line_or_field() {
    let dir = tmp();
    let good = std::fs::read_to_string(repo().join("scenes/feeding-2d.toml")).unwrap();
    // The demo path in the scene is relative to the scene's folder.
    let good = good.replace(
        "../assets/demos/feeding-2d.csv",
        bundled_demo().to_str().unwrap(),
    );
    let cases = [
        (
            "syntax.toml",
            "kind = \"feeding-2d\"\nstart = [1, 2\n".to_string(),
            vec!["syntax.toml", "line 2"],
        ),
        (
            "nokind.toml",
            "delta0 = 5.0\n".to_string(),
            vec!["nokind.toml", "`kind`"],
        ),
        (
            "kind.toml",
            "kind = \"feeding-3d\"\n".to_string(),
            vec!["kind.toml", "feeding-3d", "feeding-2d"],
        ),
        (
            "table.toml",
            good.replace("thickness = 22.0", "thickness = 0.0"),
            vec!["table.toml", "`table`"],
        ),
        (
            "type.toml",
            good.replace("width = 800.0", "width = \"wide\""),
            vec!["type.toml", "line"],
        ),
        (
            "field.toml",
            good.replace("[map]", "[map]\ncolor = 3"),
            vec!["field.toml", "color"],
        ),
        (
            "delta0.toml",
            good.replace("delta0 = 5.0", "delta0 = -5.0"),
            vec!["delta0.toml", "`delta0`"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write(dir.path(), name, &text);
        let o = run(&["--scene", p.to_str().unwrap()]);
        assert_bad_input(&o, &needles);
    }
    // And the good one runs (a sanity check of the replacement above).
    let p = write(dir.path(), "good.toml", &good);
    let o = run(&["--scene", p.to_str().unwrap(), "--iterations", "1"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
}

#[test]
fn bad_demo_files_name_the_file_and_line() {
    let dir = tmp();
    let cases: [(&str, &str, &[&str]); 8] = [
        (
            "nan.csv",
            "t,x,y\n0,1,2\n0.1,NaN,2\n0.2,1,2\n0.3,1,2\n",
            &["nan.csv", "line 3", "`x`"],
        ),
        (
            "ragged.csv",
            "t,x,y\n0,1,2\n0.1,1\n0.2,1,2\n0.3,1,2\n",
            &["ragged.csv", "line 3"],
        ),
        (
            "time.csv",
            "t,x,y\n0,1,2\n0.1,1,2\n0.1,1,2\n0.3,1,2\n",
            &["time.csv", "line 4"],
        ),
        ("empty.csv", "", &["empty.csv", "empty"]),
        (
            "short.csv",
            "t,x,y\n0,1,2\n0.1,1,2\n",
            &["short.csv", "at least 4"],
        ),
        (
            "channels.csv",
            "t,a,b\n0,1,2\n0.1,1,2\n0.2,1,2\n0.3,1,2\n",
            &["channels.csv", "`x`, `y`", "`a`, `b`"],
        ),
        (
            "three.csv",
            "t,x,y,z\n0,1,2,3\n0.1,1,2,3\n0.2,1,2,3\n0.3,1,2,3\n",
            &["three.csv", "`x`, `y`"],
        ),
        (
            "header.csv",
            "time,x,y\n0,1,2\n0.1,1,2\n0.2,1,2\n0.3,1,2\n",
            &["header.csv", "line 1"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write(dir.path(), name, text);
        let o = run(&["--demo", p.to_str().unwrap()]);
        assert_bad_input(&o, needles);
    }
    let o = run(&["--demo", "/no/such/demo.csv"]);
    assert_bad_input(&o, &["/no/such/demo.csv"]);
}

#[test]
fn an_out_folder_that_cannot_be_made_names_the_flag() {
    let dir = tmp();
    let file = write(dir.path(), "file", "not a folder");
    let sub = file.join("sub");
    let o = psps(
        dir.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--out",
            sub.to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["--out"]);
}

#[test]
fn smooth_flags_and_files() {
    let dir = tmp();
    let out = dir.path().join("s.csv");
    let demo = bundled_demo();
    let base = [
        "smooth",
        "--demo",
        demo.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for (extra, needle) in [
        (&["--delta", "-1"][..], "--delta"),
        (&["--delta", "NaN"], "--delta"),
        (
            &["--delta", "2", "--endpoint-weight", "0"],
            "--endpoint-weight",
        ),
    ] {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        assert_bad_input(&psps(dir.path(), &args), &[needle]);
    }
    let p = write(dir.path(), "bad.csv", "t,q\n0,1\n1,x\n2,1\n3,1\n");
    let o = psps(
        dir.path(),
        &[
            "smooth",
            "--demo",
            p.to_str().unwrap(),
            "--delta",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["bad.csv", "line 3"]);
    // --delta is required.
    let o = psps(dir.path(), &base);
    assert_eq!(o.code, 2);
}

#[test]
fn judge_and_demo_inputs() {
    let dir = tmp();
    let p = write(
        dir.path(),
        "q.csv",
        "t,q1,q2\n0,1,2\n0.1,1,2\n0.2,1,2\n0.3,1,2\n",
    );
    let o = psps(dir.path(), &["judge", "--trajectory", p.to_str().unwrap()]);
    assert_bad_input(&o, &["q.csv", "`x`, `y`"]);
    let rice = repo().join("scenes/rice-serving.toml");
    let out = dir.path().join("d.csv");
    let o = psps(
        dir.path(),
        &[
            "demo-2d",
            "--scene",
            rice.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["feeding-2d"]);
}

/// Flags are validated before the rice-serving scene is built or settled.
#[test]
fn rice_serving_flags_are_checked_first() {
    let o = run(&["--scene", "rice-serving", "--growth", "1"]);
    assert_bad_input(&o, &["--growth"]);
    let o = run(&["--scene", "rice-serving", "--threshold", "1.5"]);
    assert_bad_input(&o, &["--threshold"]);
    let o = run(&["--scene", "rice-serving", "--trials", "0"]);
    assert_bad_input(&o, &["--trials"]);
}

/// A broken rice-serving scene file is bad input for every command that
/// reads it, naming the file and the field.
#[test]
fn a_broken_rice_scene_is_bad_input_everywhere() {
    let dir = tmp();
    let good = std::fs::read_to_string(repo().join("scenes/rice-serving.toml")).unwrap();
    let good = good.replace(
        "\"../assets/",
        &format!("\"{}/", repo().join("assets").display()),
    );
    let bad = good.replace("fill_mass_g = 658.4", "count = -3");
    assert_ne!(bad, good, "the particle mass line moved");
    let p = write(dir.path(), "broken.toml", &bad);
    let s = p.to_str().unwrap();
    for args in [
        vec!["eval", "--scene", s],
        vec!["run", "--scene", s, "--iterations", "1"],
        vec!["precheck", "--scene", s, "--delta", "0.1"],
    ] {
        let o = psps(dir.path(), &args);
        assert_bad_input(&o, &["broken.toml", "count"]);
    }
    let missing_demo = good.replace("rice-serving.csv", "no-such-demo.csv");
    let p = write(dir.path(), "nodemo.toml", &missing_demo);
    let o = psps(dir.path(), &["eval", "--scene", p.to_str().unwrap()]);
    assert_bad_input(&o, &["nodemo.toml", "no-such-demo.csv"]);
}

/// A trajectory the robot cannot play is bad input naming the file and the
/// channel, for a rollout and for the pre-check alike.
#[test]
fn a_trajectory_with_an_unknown_joint_names_the_file_and_channel() {
    let dir = tmp();
    let p = write(
        dir.path(),
        "foo.csv",
        "t,LShoulderPitch,Foo\n0,1,2\n1,1,2\n2,1,2\n3,1,2\n4,1,2\n",
    );
    for cmd in ["eval", "precheck"] {
        let o = psps(dir.path(), &[cmd, "--traj", p.to_str().unwrap()]);
        assert_bad_input(&o, &["Foo", "joint"]);
    }
    let o = psps(dir.path(), &["eval", "--traj", p.to_str().unwrap()]);
    assert_bad_input(&o, &["foo.csv"]);
}

/// Issue 12: an output path that cannot be used is bad input (exit 2, naming
/// the flag), found before any work: `--out` a folder (`smooth`, `demo-2d`)
/// or an existing file (`sweep`), and an `--out` whose folder is missing or
/// is a file (`smooth`, `demo-2d`, `sweep`).
#[test]
fn output_paths_that_cannot_be_written_are_bad_input() {
    let dir = tmp();
    let folder = dir.path().join("a-folder");
    std::fs::create_dir(&folder).unwrap();
    let file = write(dir.path(), "a-file", "keep me");
    let under_file = file.join("x.csv");
    let missing = dir.path().join("no-such-folder/x.csv");
    let demo = bundled_demo();
    for out in [&folder, &under_file, &missing] {
        let o = psps(
            dir.path(),
            &[
                "smooth",
                "--demo",
                demo.to_str().unwrap(),
                "--delta",
                "2",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_bad_input(&o, &["--out", out.to_str().unwrap()]);
        let o = psps(dir.path(), &["demo-2d", "--out", out.to_str().unwrap()]);
        assert_bad_input(&o, &["--out", out.to_str().unwrap()]);
    }
    for out in [&file, &under_file] {
        let o = psps(
            dir.path(),
            &["sweep", "--seeds", "0..2", "--out", out.to_str().unwrap()],
        );
        assert_bad_input(&o, &["--out", out.to_str().unwrap()]);
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    assert_eq!(std::fs::read_dir(&folder).unwrap().count(), 0);
}

/// Issue 12: `--rerun /nonexistent/dir/x.rrd` was an internal error (exit 3)
/// after the work; it is bad input, found before any physics.
#[test]
fn a_rerun_file_in_a_missing_folder_is_bad_input() {
    let dir = tmp();
    let rrd = "/nonexistent/dir/x.rrd";
    let started = std::time::Instant::now();
    let o = psps(dir.path(), &["eval", "--rerun", rrd]);
    assert_bad_input(&o, &["--rerun", rrd]);
    let out = dir.path().join("out");
    let o = psps(
        dir.path(),
        &[
            "run",
            "--scene",
            "rice-serving",
            "--rerun",
            rrd,
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["--rerun", rrd]);
    assert!(
        started.elapsed() < std::time::Duration::from_secs(10),
        "refused before any physics: {:?}",
        started.elapsed()
    );
}

/// Issue 12: absurd sizes were endless allocations (`sweep --seeds
/// 0..1000000000` grew past 4.6 GB). They are bad input naming the limit,
/// at once.
#[test]
fn absurd_sizes_are_refused_naming_the_limit() {
    let dir = tmp();
    let t = std::time::Instant::now();
    let out = dir.path().join("s");
    let o = psps(
        dir.path(),
        &[
            "sweep",
            "--seeds",
            "0..1000000000",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["--seeds", "0..1000000000", "1000000 runs"]);
    assert!(!out.exists(), "nothing made");
    let rec = repo().join("tests/fixtures/bridge/ros_joint_states.csv");
    let o = psps(
        dir.path(),
        &[
            "import",
            "--input",
            rec.to_str().unwrap(),
            "--resample",
            "100000000",
            "--out",
            dir.path().join("d.csv").to_str().unwrap(),
        ],
    );
    assert_bad_input(&o, &["--resample 100000000", "1000000"]);
    assert!(t.elapsed().as_secs() < 10, "at once: {:?}", t.elapsed());
}

/// Issue 12: `--iterations` far past the point where the bracket has
/// collapsed to float precision kept asking the same delta. The search stops
/// there and says so (stdout and summary.json's `stopped`).
#[test]
fn iterations_past_the_float_precision_of_the_bracket_stop_and_say_so() {
    let dir = tmp();
    let out = dir.path().join("out");
    let o = psps(
        dir.path(),
        &[
            "run",
            "--scene",
            "feeding-2d",
            "--iterations",
            "400",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("double precision"), "{}", o.stdout);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let asked = s["deltas"].as_array().unwrap().len();
    assert!((20..120).contains(&asked), "{asked} queries");
    let stopped = s["stopped"].as_str().unwrap();
    assert!(
        stopped.contains(&format!("after {asked} of 400 queries")),
        "{stopped}"
    );
    let mut d: Vec<f64> = s["deltas"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    d.sort_by(f64::total_cmp);
    d.dedup();
    assert_eq!(d.len(), asked, "no delta asked twice");
}

/// Issue 12: `precheck --delta -1` was "unexpected argument '-1'" (clap took
/// it for a flag); it is the range error of --delta.
#[test]
fn a_negative_precheck_delta_is_a_range_error() {
    let dir = tmp();
    for v in ["-1", "-0.5"] {
        let o = psps(dir.path(), &["precheck", "--delta", v]);
        assert_bad_input(&o, &[&format!("--delta {v}"), ">= 0"]);
        assert!(!o.stderr.contains("unexpected argument"), "{}", o.stderr);
    }
}

/// A pre-check limit out of range is blamed on its flag, not on `--scene`,
/// before the scene is loaded.
#[test]
fn precheck_limit_flags_are_named() {
    let dir = tmp();
    for (flag, value) in [
        ("--max-penetration", "-1"),
        ("--sample-rate", "0"),
        ("--max-tip-speed", "nan"),
        ("--accel-limit", "-5"),
        ("--max-tip-deviation", "0"),
        ("--position-margin", "inf"),
    ] {
        let o = psps(dir.path(), &["precheck", "--delta", "0.1", flag, value]);
        assert_bad_input(&o, &[flag]);
        assert!(!o.stderr.contains("--scene"), "{flag}: {}", o.stderr);
        assert!(o.stdout.is_empty(), "{flag}: before any work: {}", o.stdout);
    }
}
