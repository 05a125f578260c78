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
    let bad = good.replace("count = 1500", "count = -3");
    assert_ne!(bad, good, "the particle count line moved");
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
