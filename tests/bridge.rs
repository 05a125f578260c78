//! `psps import` / `psps export` (issue 8), end to end through the binary.
//! Included by `tests/cli.rs` as `mod bridge;`. Fixtures are hand-written, in
//! `tests/fixtures/bridge/`; expected numbers below are read off them by hand.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use psps::Trajectory;

use crate::util::tmp;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/bridge")
        .join(name)
}

fn psps(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_psps"))
        .args(args)
        .output()
        .expect("the psps binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstderr:\n{}",
        o.status.code(),
        stderr(o)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

const LEFT_ARM: [&str; 6] = [
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
    "LWristYaw",
    "LHand",
];

/// A URDF with two of Pepper's left-arm limits (the fact sheet's numbers).
const LIMITS_URDF: &str = r#"<?xml version="1.0"?>
<robot name="limits_only">
  <link name="torso"/>
  <link name="LShoulder"/>
  <link name="LForeArm"/>
  <joint name="LShoulderPitch" type="revolute">
    <parent link="torso"/><child link="LShoulder"/>
    <origin xyz="-0.057 0.14974 0.08682" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="5.428" velocity="7.33998"/>
  </joint>
  <joint name="LElbowRoll" type="revolute">
    <parent link="LShoulder"/><child link="LForeArm"/>
    <origin xyz="0.1812 0.015 0.00013" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.56207" upper="-0.00872665" effort="2.666" velocity="9.22756"/>
  </joint>
</robot>
"#;

#[test]
fn import_naoqi_device_keys_trims_dedups_and_resamples() {
    let dir = tmp();
    let out = dir.path().join("demo.csv");
    let report = dir.path().join("report.json");
    let o = psps(&[
        "import",
        "--input",
        s(&fixture("naoqi_device.csv")),
        "--trim-still",
        "0.01",
        "--resample",
        "11",
        "--report",
        s(&report),
        "--out",
        s(&out),
    ]);
    ok(&o);
    let err = stderr(&o);
    assert!(
        err.contains("line(s) 6"),
        "duplicate at line 6 not reported:\n{err}"
    );
    let traj = Trajectory::read_csv(&out).unwrap();
    assert_eq!(traj.names(), LEFT_ARM.map(String::from));
    // After trimming: lines 4..=9 (t = 0.04 .. 0.14 s), LShoulderPitch 1.5 -> 1.0 linearly.
    let t: Vec<f64> = (0..11).map(|k| 0.01 * k as f64).collect();
    assert!(close(traj.times(), &t, 1e-12), "{:?}", traj.times());
    let lsp: Vec<f64> = t.iter().map(|t| 1.5 - 5.0 * t).collect();
    assert!(close(traj.channel(0), &lsp, 1e-12), "{:?}", traj.channel(0));
    let lsr: Vec<f64> = t.iter().map(|t| 0.2 + 2.5 * t).collect();
    assert!(close(traj.channel(1), &lsr, 1e-12), "{:?}", traj.channel(1));
    assert!(traj.channel(5).iter().all(|&v| v == 0.6));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["format"], "naoqi");
    assert_eq!(r["duplicate_lines_dropped"], serde_json::json!([6]));
    assert_eq!(r["trimmed_start_samples"], 2);
    assert_eq!(r["trimmed_end_samples"], 3);
    assert_eq!(r["waypoints"], 11);
}

#[test]
fn import_degrees_converts_and_reports_limits() {
    let dir = tmp();
    let urdf = dir.path().join("limits.urdf");
    std::fs::write(&urdf, LIMITS_URDF).unwrap();
    let out = dir.path().join("demo.csv");
    let report = dir.path().join("report.json");
    let o = psps(&[
        "import",
        "--input",
        s(&fixture("naoqi_degrees.csv")),
        "--urdf",
        s(&urdf),
        "--report",
        s(&report),
        "--out",
        s(&out),
    ]);
    ok(&o);
    let err = stderr(&o);
    assert!(err.contains("degrees"), "{err}");
    assert!(err.contains("LElbowRoll"), "{err}");
    let traj = Trajectory::read_csv(&out).unwrap();
    let deg = [90.0, 80.0, 70.0, 60.0, 50.0, 45.0];
    let want: Vec<f64> = deg
        .iter()
        .map(|d| d * std::f64::consts::PI / 180.0)
        .collect();
    assert!(close(traj.channel(0), &want, 1e-15));
    assert_eq!(traj.channel(5), &[0.5, 0.5, 0.6, 0.7, 0.8, 0.8]);
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["converted_from_degrees"], true);
    let v = r["limit_violations"].as_array().unwrap();
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0]["joint"], "LElbowRoll");
    assert_eq!(v[0]["time"], 0.5);
    assert_eq!(v[0]["limit"], -0.00872665);
    assert!((v[0]["value"].as_f64().unwrap() - 5f64.to_radians()).abs() < 1e-15);
}

#[test]
fn import_ros_maps_shuffled_names() {
    let dir = tmp();
    let out = dir.path().join("demo.csv");
    let o = psps(&[
        "import",
        "--input",
        s(&fixture("ros_joint_states.csv")),
        "--format",
        "ros",
        "--out",
        s(&out),
    ]);
    ok(&o);
    let traj = Trajectory::read_csv(&out).unwrap();
    assert_eq!(traj.names(), LEFT_ARM.map(String::from));
    let t: Vec<f64> = (0..6).map(|k| 0.02 * k as f64).collect();
    assert!(close(traj.times(), &t, 1e-12));
    // Line 4 lists the names as LHand, LElbowRoll, HeadYaw, LShoulderPitch, ...
    assert_eq!(traj.point(2), vec![0.8, 0.2, -1.2, -0.5, 0.1, 0.4]);
    assert_eq!(traj.channel(0), &[1.0, 0.9, 0.8, 0.7, 0.6, 0.5]);
}

fn assert_bad_input(o: &Output, wants: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "stderr:\n{}", stderr(o));
    let err = stderr(o);
    for w in wants {
        assert!(err.contains(w), "stderr lacks `{w}`:\n{err}");
    }
}

#[test]
fn malformed_recordings_exit_2_naming_file_line_column() {
    let dir = tmp();
    let out = dir.path().join("x.csv");
    let naoqi = fixture("naoqi_malformed.csv");
    let o = psps(&["import", "--input", s(&naoqi), "--out", s(&out)]);
    assert_bad_input(&o, &[s(&naoqi), "line 4, column 4", "LElbowYaw", "`x.y`"]);
    let ros = fixture("ros_malformed.csv");
    let o = psps(&["import", "--input", s(&ros), "--out", s(&out)]);
    assert_bad_input(
        &o,
        &[s(&ros), "line 4, column 15", "field.position3", "`abc`"],
    );
    assert!(!out.exists());
    // A missing column.
    let dev = fixture("naoqi_device.csv");
    let o = psps(&[
        "import",
        "--input",
        s(&dev),
        "--joints",
        "LShoulderPitch,RElbowRoll",
        "--out",
        s(&out),
    ]);
    assert_bad_input(&o, &[s(&dev), "line 1", "missing column", "RElbowRoll"]);
    // An unknown format, named or undetectable.
    let o = psps(&[
        "import",
        "--input",
        s(&dev),
        "--format",
        "matlab",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let odd = dir.path().join("odd.csv");
    std::fs::write(&odd, "a,b\n1,2\n").unwrap();
    let o = psps(&["import", "--input", s(&odd), "--out", s(&out)]);
    assert_bad_input(&o, &[s(&odd), "unknown format"]);
    // Time going backwards.
    let back = dir.path().join("back.csv");
    std::fs::write(
        &back,
        "time,LShoulderPitch\n0,0\n1,0.1\n2,0.2\n1.5,0.3\n3,0.4\n",
    )
    .unwrap();
    let o = psps(&[
        "import",
        "--input",
        s(&back),
        "--joints",
        "LShoulderPitch",
        "--out",
        s(&out),
    ]);
    assert_bad_input(&o, &[s(&back), "line 5", "backwards"]);
}

/// Issue 12: an `--out` (or `--report`) that cannot be written is bad input
/// (exit 2, naming the flag), checked before anything is read or written.
#[test]
fn unwritable_outputs_of_import_and_export_are_bad_input() {
    let dir = tmp();
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let under_file = blocker.join("demo.csv");
    let ros = fixture("ros_joint_states.csv");
    for (flag, out) in [
        ("--out", "/nonexistent-dir/demo.csv"),
        ("--out", s(&under_file)),
        ("--out", s(dir.path())),
    ] {
        let o = psps(&["import", "--input", s(&ros), flag, out]);
        assert_bad_input(&o, &[flag, out]);
    }
    let o = psps(&[
        "import",
        "--input",
        s(&ros),
        "--report",
        "/nonexistent-dir/r.json",
        "--out",
        s(&dir.path().join("ok.csv")),
    ]);
    assert_bad_input(&o, &["--report", "/nonexistent-dir/r.json"]);
    assert!(!dir.path().join("ok.csv").exists(), "nothing written");
    let (csv, _) = write_traj(dir.path());
    for format in ["naoqi-python", "naoqi-json", "csv"] {
        for out in ["/nonexistent-dir/play.py", s(&under_file)] {
            let o = psps(&[
                "export",
                "--traj",
                s(&csv),
                "--format",
                format,
                "--out",
                out,
            ]);
            assert_bad_input(&o, &["--out", out]);
        }
    }
}

/// Issue 12: `export` wrote 1e300 rad or degree values into a robot script.
/// It now checks units and joint limits against the URDF, as `import` does,
/// and refuses (exit 2, naming the joint, the value and the limit) without
/// writing anything.
#[test]
fn export_refuses_degrees_and_values_past_the_joint_limits() {
    let dir = tmp();
    let urdf = dir.path().join("limits.urdf");
    std::fs::write(&urdf, LIMITS_URDF).unwrap();
    let (_, good) = write_traj(dir.path());
    let with_pitch = |name: &str, v: f64| {
        let mut ch = good.channels().to_vec();
        ch[0][5] = v;
        let t = good.with_channels(ch).unwrap();
        let p = dir.path().join(name);
        t.write_csv(&p).unwrap();
        p
    };
    let cases = [
        (
            "degrees.csv",
            90.0,
            vec!["degrees.csv", "LShoulderPitch", "90", "2 pi"],
        ),
        (
            "huge.csv",
            1e300,
            vec!["huge.csv", "LShoulderPitch", "2 pi"],
        ),
        (
            "limit.csv",
            2.5,
            vec!["limit.csv", "LShoulderPitch", "2.5", "2.08567", "upper"],
        ),
    ];
    for (name, v, needles) in cases {
        let traj = with_pitch(name, v);
        for format in ["naoqi-python", "naoqi-json", "csv"] {
            let out = dir.path().join(format!("{name}.{format}.out"));
            for urdf_args in [vec![], vec!["--urdf", s(&urdf)]] {
                let mut args = vec!["export", "--traj", s(&traj), "--format", format];
                args.extend(urdf_args);
                args.extend(["--out", s(&out)]);
                let o = psps(&args);
                assert_bad_input(&o, &needles);
                assert!(!out.exists(), "{name} {format}: nothing written");
            }
        }
    }
    // Within the limits it is written (the bundled URDF and the two-joint one,
    // which leaves four joints unchecked and says so).
    let (csv, _) = write_traj(dir.path());
    let o = psps(&[
        "export",
        "--traj",
        s(&csv),
        "--format",
        "naoqi-json",
        "--urdf",
        s(&urdf),
    ]);
    ok(&o);
    assert!(
        stderr(&o).contains("not checked") && stderr(&o).contains("LHand"),
        "{}",
        stderr(&o)
    );
}

/// A learned-looking trajectory that does not start at t = 0.
fn write_traj(dir: &Path) -> (PathBuf, Trajectory) {
    let n = 12;
    let times: Vec<f64> = (0..n).map(|i| 0.25 + 0.1 * i as f64).collect();
    // Inside Pepper's limits (LElbowRoll is negative, LShoulderRoll positive).
    let channels: Vec<Vec<f64>> = (0..6)
        .map(|j| {
            let sign = if j == 3 { -1.0 } else { 1.0 };
            (0..n)
                .map(|i| sign * (0.05 * j as f64 + 0.01 * (i as f64).powi(2) / (j as f64 + 1.0)))
                .collect()
        })
        .collect();
    let names = LEFT_ARM.map(String::from).to_vec();
    let traj = Trajectory::from_columns(times, names, channels, "<test>").unwrap();
    let path = dir.join("learned.csv");
    traj.write_csv(&path).unwrap();
    (path, traj)
}

fn literal_line<T: serde::de::DeserializeOwned>(script: &str, prefix: &str) -> T {
    let l = script
        .lines()
        .find_map(|l| l.strip_prefix(prefix))
        .unwrap_or_else(|| panic!("no line starting with `{prefix}`"));
    serde_json::from_str(l).unwrap_or_else(|e| panic!("`{prefix}` is not a JSON literal: {e}"))
}

/// python3, which these tests need to run the generated script: without it
/// they fail (they used to pass silently, checking nothing).
fn python3() -> &'static str {
    let found = Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        found,
        "python3 not found: the export tests run the generated NAOqi script with it; install python3"
    );
    "python3"
}

#[test]
fn export_naoqi_python_compiles_and_carries_the_csv() {
    let dir = tmp();
    let (csv, traj) = write_traj(dir.path());
    let script = dir.path().join("play.py");
    let o = psps(&[
        "export",
        "--traj",
        s(&csv),
        "--format",
        "naoqi-python",
        "--out",
        s(&script),
    ]);
    ok(&o);
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("motion.angleInterpolation(NAMES, ANGLE_LISTS, TIME_LISTS, IS_ABSOLUTE)"));
    assert!(text.contains("ALProxy(\"ALMotion\", ip, port)"));
    assert!(text.contains("motion.setStiffnesses(chain, 1.0)"));
    let names: Vec<String> = literal_line(&text, "NAMES = ");
    let angles: Vec<Vec<f64>> = literal_line(&text, "ANGLE_LISTS = ");
    let times: Vec<Vec<f64>> = literal_line(&text, "TIME_LISTS = ");
    let chains: Vec<String> = literal_line(&text, "CHAINS = ");
    assert_eq!(chains, ["LArm"]);
    // Against the CSV as written (an independent read of the file).
    let back = Trajectory::read_csv(&csv).unwrap();
    assert_eq!(names, back.names());
    assert_eq!(angles, back.channels());
    for t in &times {
        let want: Vec<f64> = traj.times().iter().map(|x| x - 0.25 + 0.02).collect();
        assert!(close(t, &want, 1e-12), "{t:?}");
        assert!(t[0] > 0.0 && t.windows(2).all(|w| w[1] > w[0]));
    }
    {
        let py = python3();
        let c = Command::new(py)
            .args(["-m", "py_compile", s(&script)])
            .output()
            .unwrap();
        assert!(
            c.status.success(),
            "py_compile: {}",
            String::from_utf8_lossy(&c.stderr)
        );
        let d = Command::new(py)
            .args([s(&script), "--dry-run", "--ip", "10.0.0.7"])
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&d.stdout);
        assert!(
            d.status.success(),
            "dry run: {}",
            String::from_utf8_lossy(&d.stderr)
        );
        assert!(stdout.contains("10.0.0.7:9559"), "{stdout}");
        assert!(stdout.contains("setStiffnesses('LArm', 1.0)"), "{stdout}");
        assert!(
            stdout.contains("6 joints, 12 keys each, 1.120 s"),
            "{stdout}"
        );
    }
}

/// Stand-ins for the NAOqi SDKs: each records the ALMotion calls it gets, as
/// JSON lines, in the file named by `$FAKE_NAOQI_LOG`.
const FAKE_MOTION: &str = r#"
import json, os

class FakeMotion(object):
    def __init__(self, via, target):
        self.via, self.target = via, target
    def _log(self, name, *args):
        with open(os.environ["FAKE_NAOQI_LOG"], "a") as f:
            f.write(json.dumps({"via": self.via, "target": self.target, "call": name, "args": list(args)}) + "\n")
    def robotIsWakeUp(self):
        return True
    def setStiffnesses(self, *a): self._log("setStiffnesses", *a)
    def angleInterpolationWithSpeed(self, *a): self._log("angleInterpolationWithSpeed", *a)
    def angleInterpolation(self, *a): self._log("angleInterpolation", *a)
"#;

const FAKE_NAOQI: &str = r#"
from fake_motion import FakeMotion

def ALProxy(name, ip, port):
    assert name == "ALMotion"
    return FakeMotion("ALProxy", "%s:%d" % (ip, port))
"#;

const FAKE_QI: &str = r#"
from fake_motion import FakeMotion

class Session(object):
    def connect(self, url):
        self.url = url
    def service(self, name):
        assert name == "ALMotion"
        return FakeMotion("qi", self.url)
"#;

/// Runs `script` with fake SDK modules (`qi` too if `with_qi`) and returns the logged calls.
fn run_with_fake_sdk(py: &str, dir: &Path, script: &Path, with_qi: bool) -> Vec<serde_json::Value> {
    let sdk = dir.join(if with_qi { "sdk-qi" } else { "sdk-naoqi" });
    std::fs::create_dir_all(&sdk).unwrap();
    std::fs::write(sdk.join("fake_motion.py"), FAKE_MOTION).unwrap();
    std::fs::write(sdk.join("naoqi.py"), FAKE_NAOQI).unwrap();
    if with_qi {
        std::fs::write(sdk.join("qi.py"), FAKE_QI).unwrap();
    }
    let log = sdk.join("calls.jsonl");
    let o = Command::new(py)
        .args([s(script), "--ip", "10.0.0.7", "--port", "9600"])
        .env("PYTHONPATH", &sdk)
        .env("FAKE_NAOQI_LOG", &log)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{py} {}: {}",
        s(script),
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn naoqi_python_script_drives_almotion_with_the_csv_lists() {
    let py = python3();
    let dir = tmp();
    let (csv, traj) = write_traj(dir.path());
    let script = dir.path().join("play.py");
    ok(&psps(&[
        "export",
        "--traj",
        s(&csv),
        "--format",
        "naoqi-python",
        "--out",
        s(&script),
    ]));
    for (with_qi, via, target) in [
        (false, "ALProxy", "10.0.0.7:9600"),
        (true, "qi", "tcp://10.0.0.7:9600"),
    ] {
        let calls = run_with_fake_sdk(py, dir.path(), &script, with_qi);
        let names: Vec<&str> = calls.iter().map(|c| c["call"].as_str().unwrap()).collect();
        assert_eq!(
            names,
            [
                "setStiffnesses",
                "angleInterpolationWithSpeed",
                "angleInterpolation"
            ]
        );
        assert!(
            calls
                .iter()
                .all(|c| c["via"] == via && c["target"] == target),
            "{calls:?}"
        );
        assert_eq!(calls[0]["args"], serde_json::json!(["LArm", 1.0]));
        // The move to the start pose: the first waypoint, slowly.
        let start: Vec<f64> = traj.point(0);
        assert_eq!(calls[1]["args"], serde_json::json!([LEFT_ARM, start, 0.1]));
        let args = calls[2]["args"].as_array().unwrap();
        assert_eq!(args[0], serde_json::json!(LEFT_ARM));
        let angles: Vec<Vec<f64>> = serde_json::from_value(args[1].clone()).unwrap();
        assert_eq!(angles, traj.channels());
        let times: Vec<Vec<f64>> = serde_json::from_value(args[2].clone()).unwrap();
        let want: Vec<f64> = traj.times().iter().map(|t| t - 0.25 + 0.02).collect();
        assert!(times.iter().all(|t| close(t, &want, 1e-12)), "{times:?}");
        assert_eq!(args[3], true);
    }
}

/// Python 2.7, which older NAOqi SDKs need, if installed.
fn python2() -> Option<&'static str> {
    ["python2", "python2.7"].into_iter().find(|p| {
        Command::new(p)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// Not run by default (most machines have no Python 2): `cargo test --release --test cli
/// -- --ignored naoqi_python_script_also_runs_on_python2`, which fails without python2.
#[test]
#[ignore = "needs python2 (older NAOqi SDKs); run with --ignored"]
fn naoqi_python_script_also_runs_on_python2() {
    let py = python2().expect("python2 or python2.7 on PATH");
    let dir = tmp();
    let (csv, _) = write_traj(dir.path());
    let script = dir.path().join("play.py");
    ok(&psps(&[
        "export",
        "--traj",
        s(&csv),
        "--format",
        "naoqi-python",
        "--out",
        s(&script),
    ]));
    let c = Command::new(py)
        .args(["-m", "py_compile", s(&script)])
        .output()
        .unwrap();
    assert!(
        c.status.success(),
        "py_compile: {}",
        String::from_utf8_lossy(&c.stderr)
    );
    let calls = run_with_fake_sdk(py, dir.path(), &script, false);
    assert_eq!(calls.len(), 3, "{calls:?}");
}

#[test]
fn export_naoqi_json_to_stdout() {
    let dir = tmp();
    let (csv, traj) = write_traj(dir.path());
    let o = psps(&[
        "export",
        "--traj",
        s(&csv),
        "--format",
        "naoqi-json",
        "--first-key-time",
        "0.5",
    ]);
    ok(&o);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["isAbsolute"], true);
    assert_eq!(j["names"], serde_json::json!(LEFT_ARM));
    let angles: Vec<Vec<f64>> = serde_json::from_value(j["angleLists"].clone()).unwrap();
    assert_eq!(angles, traj.channels());
    let times: Vec<Vec<f64>> = serde_json::from_value(j["timeLists"].clone()).unwrap();
    assert_eq!(times.len(), 6);
    assert!((times[3][0] - 0.5).abs() < 1e-12 && (times[3][11] - 1.6).abs() < 1e-12);
    let o = psps(&[
        "export",
        "--traj",
        s(&csv),
        "--format",
        "naoqi-json",
        "--first-key-time",
        "0",
    ]);
    assert_bad_input(&o, &["--first-key-time"]);
}

#[test]
fn export_csv_then_import_round_trips_exactly() {
    let dir = tmp();
    let (_, traj) = write_traj(dir.path());
    // Times from 0, as import writes them.
    let t0: Vec<f64> = traj.times().iter().map(|t| t - 0.25).collect();
    let traj = Trajectory::from_columns(
        t0,
        traj.names().to_vec(),
        traj.channels().to_vec(),
        "<test>",
    )
    .unwrap();
    let src = dir.path().join("src.csv");
    traj.write_csv(&src).unwrap();
    let exported = dir.path().join("exported.csv");
    ok(&psps(&[
        "export",
        "--traj",
        s(&src),
        "--format",
        "csv",
        "--out",
        s(&exported),
    ]));
    let imported = dir.path().join("imported.csv");
    ok(&psps(&[
        "import",
        "--input",
        s(&exported),
        "--format",
        "csv",
        "--out",
        s(&imported),
    ]));
    let back = Trajectory::read_csv(&imported).unwrap();
    assert_eq!(back, traj);
    assert_eq!(back.content_hash(), traj.content_hash());
}

// ---- bring your own URDF (`--urdf`, `--package-path`, `--primitive-fallback`) ----

/// A copy of the bundled pepper.urdf in `dir` with the left forearm's
/// collision cylinder replaced by the STL mesh `mesh` (a path relative to
/// the URDF, written as the cylinder's bounding box unless `write_mesh` is
/// false) and the spoon mount (`SpoonMount`, `spoon_mount`, `SpoonBowl`,
/// `spoon_bowl`) removed.
fn user_urdf(dir: &Path, mesh: &str, write_mesh: bool) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/pepper/pepper.urdf"),
    )
    .unwrap();
    let cylinder = r#"    <collision name="forearm_proximal">
      <origin xyz="0.0445 0 -0.001" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.036" length="0.081"/></geometry>
    </collision>"#;
    // the left forearm's (the right one has the same cylinder)
    let at = text
        .find(r#"<link name="LForeArm">"#)
        .expect("pepper.urdf changed");
    let next_link = at + 1 + text[at + 1..].find("<link ").unwrap();
    assert!(
        text[at..next_link].contains(cylinder),
        "pepper.urdf changed"
    );
    let meshed = format!(
        r#"    <collision name="forearm_proximal">
      <origin xyz="0.0445 0 -0.001" rpy="0 0 0"/>
      <geometry><mesh filename="{mesh}" scale="1 1 1"/></geometry>
    </collision>"#
    );
    let text = format!(
        "{}{}",
        &text[..at],
        text[at..].replacen(cylinder, &meshed, 1)
    );
    let a = text.find(r#"<joint name="SpoonMount""#).unwrap();
    let end = r#"<link name="spoon_bowl"/>"#;
    let b = text.find(end).unwrap() + end.len();
    let text = format!("{}{}", &text[..a], &text[b..]);
    assert!(!text.contains("spoon_mount"));
    if write_mesh {
        std::fs::create_dir_all(dir.join("meshes")).unwrap();
        std::fs::write(
            dir.join(mesh),
            psps_sim::urdf_resolve::box_stl([-0.0405, -0.036, -0.036], [0.0405, 0.036, 0.036]),
        )
        .unwrap();
    }
    let p = dir.join("my_pepper.urdf");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn precheck_runs_on_a_user_urdf_with_a_mesh_and_no_spoon_mount() {
    let dir = tmp();
    let urdf = user_urdf(dir.path(), "meshes/forearm.stl", true);
    let o = psps(&[
        "precheck",
        "--scene",
        "rice-serving",
        "--delta",
        "0.1",
        "--urdf",
        s(&urdf),
    ]);
    let (out, err) = (String::from_utf8_lossy(&o.stdout), stderr(&o));
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "exit {:?}\nstdout:\n{out}\nstderr:\n{err}",
        o.status.code()
    );
    assert!(
        err.contains("note:") && err.contains("my_pepper.urdf") && err.contains("spoon_mount"),
        "{err}"
    );
    assert!(err.contains("l_wrist"), "{err}");
    assert!(
        out.contains("my_pepper.urdf"),
        "the header names the URDF:\n{out}"
    );
    assert!(out.contains("SAFE"), "{out}");
}

#[test]
fn a_missing_mesh_is_bad_input_unless_primitive_fallback() {
    let dir = tmp();
    let urdf = user_urdf(dir.path(), "meshes/forearm_missing.stl", false);
    let base = [
        "precheck",
        "--scene",
        "rice-serving",
        "--delta",
        "0.1",
        "--urdf",
        s(&urdf),
    ];
    let o = psps(&base);
    assert_bad_input(
        &o,
        &["link `LForeArm`", "forearm_missing.stl", "my_pepper.urdf"],
    );
    let mut with = base.to_vec();
    with.push("--primitive-fallback");
    let o = psps(&with);
    let err = stderr(&o);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "exit {:?}\nstderr:\n{err}",
        o.status.code()
    );
    assert!(
        err.contains("warning:") && err.contains("forearm_missing.stl") && err.contains("box"),
        "{err}"
    );
    // a package:// reference nobody can resolve names the package and the flag
    let pkg = user_urdf(
        dir.path(),
        "package://pepper_meshes/meshes/forearm.stl",
        false,
    );
    let o = psps(&["precheck", "--delta", "0.1", "--urdf", s(&pkg)]);
    assert_bad_input(&o, &["pepper_meshes", "--package-path", "link `LForeArm`"]);
    // ... and resolves with --package-path
    std::fs::create_dir_all(dir.path().join("pkgs/pepper_meshes/meshes")).unwrap();
    std::fs::write(
        dir.path().join("pkgs/pepper_meshes/meshes/forearm.stl"),
        psps_sim::urdf_resolve::box_stl([-0.0405, -0.036, -0.036], [0.0405, 0.036, 0.036]),
    )
    .unwrap();
    let pkgs = dir.path().join("pkgs");
    let o = psps(&[
        "precheck",
        "--delta",
        "0.1",
        "--urdf",
        s(&pkg),
        "--package-path",
        s(&pkgs),
    ]);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "exit {:?}\nstderr:\n{}",
        o.status.code(),
        stderr(&o)
    );
}

#[test]
fn urdf_on_the_2d_scene_is_bad_input() {
    let dir = tmp();
    let urdf = user_urdf(dir.path(), "meshes/forearm.stl", true);
    let o = psps(&["run", "--scene", "feeding-2d", "--urdf", s(&urdf)]);
    assert_bad_input(&o, &["--urdf", "no robot"]);
}

#[test]
fn eval_rolls_out_on_a_user_urdf() {
    let dir = tmp();
    let urdf = user_urdf(dir.path(), "meshes/forearm.stl", true);
    let o = psps(&[
        "eval",
        "--scene",
        "rice-serving",
        "--urdf",
        s(&urdf),
        "--json",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "stderr:\n{err}");
    assert!(err.contains("spoon_mount"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON summary");
    assert_eq!(v["valid"], serde_json::Value::Bool(true), "{v}");
    let total = v["total_mass_g"].as_f64().unwrap();
    let parts: f64 = [
        "target_mass_g",
        "spoon_mass_g",
        "source_mass_g",
        "spilled_mass_g",
    ]
    .iter()
    .map(|k| v[*k].as_f64().unwrap())
    .sum();
    assert!(total > 0.0 && parts <= total + 1e-6, "{v}");
    assert!(v["target_mass_g"].as_f64().unwrap() > 0.0, "{v}");
}
