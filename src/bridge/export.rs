//! `psps export`: a trajectory -> what NAOqi plays.
//!
//! `ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)`
//! takes, per joint, the angles (rad) and the times (s) at which to reach
//! them; the times must be strictly positive and increasing (time 0 is "now",
//! where the joint already is). A trajectory's first waypoint is at its
//! first time, usually 0, so every time is shifted to
//! `t - t_0 + first_key_time`: all intervals are kept and the first key is at
//! a small positive time. The generated script first drives the joints to
//! the start pose slowly (`angleInterpolationWithSpeed`), so that first key
//! asks for no motion.

use std::io::Write;

use psps::Trajectory;

use super::import::{check_limits, limits_of, summarize_violations, JointLimits};
use super::{bad, cannot_write, BadInput, ExportArgs, ExportFormat};

pub use super::DEFAULT_FIRST_KEY_TIME;

/// The three lists `angleInterpolation` takes (plus `isAbsolute = true`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NaoqiLists {
    /// Joint names, one per channel.
    pub names: Vec<String>,
    /// Per joint, the waypoint angles (rad; `LHand`: opening 0..1).
    #[serde(rename = "angleLists")]
    pub angle_lists: Vec<Vec<f64>>,
    /// Per joint, the waypoint times (s), strictly positive and increasing.
    #[serde(rename = "timeLists")]
    pub time_lists: Vec<Vec<f64>>,
    /// Always true: the angles are absolute, not relative to the current pose.
    #[serde(rename = "isAbsolute")]
    pub is_absolute: bool,
}

/// The NAOqi lists of `traj`, its times shifted so the first key is at
/// `first_key_time` (s, > 0).
pub fn naoqi_lists(traj: &Trajectory, first_key_time: f64) -> Result<NaoqiLists, BadInput> {
    if !(first_key_time.is_finite() && first_key_time > 0.0) {
        return Err(BadInput(format!(
            "--first-key-time {first_key_time}: NAOqi needs strictly positive times; expected a number > 0 (s)"
        )));
    }
    let t0 = traj.times()[0];
    let times: Vec<f64> = traj
        .times()
        .iter()
        .map(|t| t - t0 + first_key_time)
        .collect();
    // Shifting can, in rounding, merge two times closer than an ulp apart.
    if let Some(i) = (1..times.len()).find(|&i| times[i] <= times[i - 1]) {
        return Err(BadInput(format!(
            "waypoints {} and {} are too close in time ({} s, {} s) to stay increasing after the shift",
            i - 1,
            i,
            traj.times()[i - 1],
            traj.times()[i]
        )));
    }
    Ok(NaoqiLists {
        names: traj.names().to_vec(),
        angle_lists: traj.channels().to_vec(),
        time_lists: vec![times; traj.dim()],
        is_absolute: true,
    })
}

/// A number as a literal that both JSON and Python read back as the same
/// float: Rust's shortest round-trip form, with `.0` added to integers so
/// Python does not make them `int`.
fn float_literal(v: f64) -> String {
    let s = format!("{v}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        s + ".0"
    }
}

fn list_literal(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|&x| float_literal(x)).collect();
    format!("[{}]", items.join(", "))
}

fn lists_literal(v: &[Vec<f64>]) -> String {
    let items: Vec<String> = v.iter().map(|x| list_literal(x)).collect();
    format!("[{}]", items.join(", "))
}

/// The NAOqi stiffness chain a joint belongs to, if manual stiffness control
/// is allowed for it on Pepper (arms, hands, head; not the lower body).
fn chain_of(joint: &str) -> Option<&'static str> {
    let arm = |side: char| {
        joint.starts_with(side)
            && [
                "ShoulderPitch",
                "ShoulderRoll",
                "ElbowYaw",
                "ElbowRoll",
                "WristYaw",
                "Hand",
            ]
            .iter()
            .any(|j| joint[1..] == **j)
    };
    if arm('L') {
        Some("LArm")
    } else if arm('R') {
        Some("RArm")
    } else if joint.starts_with("Head") {
        Some("Head")
    } else {
        None
    }
}

/// Text safe inside a `#` comment line (one line, printable ASCII).
fn comment_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii() && !c.is_ascii_control() {
                c
            } else {
                '?'
            }
        })
        .collect()
}

/// The Python 2/3 script that plays `traj` on the robot. `source` names the
/// trajectory file in the header comment.
pub fn python_script(
    traj: &Trajectory,
    source: &str,
    first_key_time: f64,
) -> Result<String, BadInput> {
    let lists = naoqi_lists(traj, first_key_time)?;
    let mut chains: Vec<&str> = Vec::new();
    for c in traj.names().iter().filter_map(|n| chain_of(n)) {
        if !chains.contains(&c) {
            chains.push(c);
        }
    }
    let other: Vec<&str> = traj
        .names()
        .iter()
        .filter(|n| chain_of(n).is_none())
        .map(String::as_str)
        .collect();
    let names_json = serde_json::to_string(&lists.names).expect("strings serialize");
    let chains_json = serde_json::to_string(&chains).expect("strings serialize");
    let other_note = if other.is_empty() {
        String::new()
    } else {
        format!(
            "\n# Joints outside the arm/head chains ({}) get no manual stiffness\n\
             # (Pepper forbids it for the lower body): pass --wake-up or wake the robot first.",
            comment_safe(&other.join(", "))
        )
    };
    let header = format!(
        "#!/usr/bin/env python\n\
         # -*- coding: utf-8 -*-\n\
         #\n\
         # Plays a trajectory on Pepper through NAOqi ALMotion.angleInterpolation.\n\
         # Generated by `psps export --format naoqi-python` (psps-bench {version}) from\n\
         #   {source}\n\
         #   content hash {hash}: {n} waypoints x {m} joints ({joints}), {dur:.3} s.\n\
         #\n\
         # What it does, in order:\n\
         #   1. connects to ALMotion at --ip/--port (default 127.0.0.1:9559), with the\n\
         #      `qi` SDK if it is installed, else the legacy `naoqi` SDK (ALProxy);\n\
         #   2. with --wake-up, calls motion.wakeUp() if the robot is not awake;\n\
         #   3. sets the stiffness of {chains_text} to 1.0 (setStiffnesses);\n\
         #   4. moves the joints to the first waypoint at --start-speed (a fraction of\n\
         #      the maximum speed, default 0.1) with angleInterpolationWithSpeed;\n\
         #   5. calls motion.angleInterpolation(NAMES, ANGLE_LISTS, TIME_LISTS, True),\n\
         #      which blocks until the trajectory has been played.\n\
         # The stiffness is left on at the end (the arm would fall otherwise).\n\
         # --dry-run prints what would be sent and does not connect.\n\
         #\n\
         # Units: angles in rad (LHand/RHand: opening, 0 = closed .. 1 = open), times in s.\n\
         # NAOqi needs strictly positive, increasing times, so each time is the\n\
         # trajectory's time minus its first time plus FIRST_KEY_TIME: the first key\n\
         # (the start pose, already reached in step 4) is at FIRST_KEY_TIME, and every\n\
         # interval between waypoints is the trajectory's.{other_note}\n",
        version = env!("CARGO_PKG_VERSION"),
        source = comment_safe(source),
        hash = traj.content_hash(),
        n = traj.len(),
        m = traj.dim(),
        joints = comment_safe(&traj.names().join(", ")),
        dur = traj.duration(),
        chains_text = if chains.is_empty() {
            "no chain".to_string()
        } else {
            comment_safe(&chains.join(", "))
        },
    );
    let body = format!(
        r#"
from __future__ import print_function

import argparse
import sys

# The arguments of angleInterpolation, one literal per line (JSON-compatible).
NAMES = {names_json}
ANGLE_LISTS = {angles}
TIME_LISTS = {times}
IS_ABSOLUTE = True
FIRST_KEY_TIME = {fkt}
CHAINS = {chains_json}


def connect(ip, port):
    """ALMotion on the robot at ip:port, via qi if available, else naoqi."""
    try:
        import qi
    except ImportError:
        qi = None
    if qi is not None:
        session = qi.Session()
        session.connect("tcp://%s:%d" % (ip, port))
        return session.service("ALMotion")
    from naoqi import ALProxy
    return ALProxy("ALMotion", ip, port)


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Play a psps-bench trajectory on Pepper with ALMotion.angleInterpolation.")
    parser.add_argument("--ip", default="127.0.0.1", help="robot address (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=9559, help="NAOqi port (default 9559)")
    parser.add_argument("--start-speed", type=float, default=0.1,
                        help="fraction of the maximum speed for the move to the start pose (default 0.1)")
    parser.add_argument("--wake-up", action="store_true",
                        help="call motion.wakeUp() first if the robot is not awake")
    parser.add_argument("--dry-run", action="store_true",
                        help="print what would be sent, do not connect")
    args = parser.parse_args(argv)
    if not 0.0 < args.start_speed <= 1.0:
        parser.error("--start-speed must be in (0, 1]")
    if not (len(NAMES) == len(ANGLE_LISTS) == len(TIME_LISTS)):
        sys.exit("inconsistent lists: %d names, %d angle lists, %d time lists"
                 % (len(NAMES), len(ANGLE_LISTS), len(TIME_LISTS)))
    start = [angles[0] for angles in ANGLE_LISTS]
    duration = max(times[-1] for times in TIME_LISTS)
    if args.dry_run:
        print("dry run: would connect to ALMotion at %s:%d" % (args.ip, args.port))
        if args.wake_up:
            print("motion.wakeUp() if not motion.robotIsWakeUp()")
        for chain in CHAINS:
            print("motion.setStiffnesses(%r, 1.0)" % chain)
        print("motion.angleInterpolationWithSpeed(%r, %r, %r)" % (NAMES, start, args.start_speed))
        print("motion.angleInterpolation(NAMES, ANGLE_LISTS, TIME_LISTS, True): "
              "%d joints, %d keys each, %.3f s" % (len(NAMES), len(TIME_LISTS[0]), duration))
        for name, angles, times in zip(NAMES, ANGLE_LISTS, TIME_LISTS):
            print("  %-16s %4d keys  t %.3f .. %.3f s  angle %.4f .. %.4f" % (
                name, len(angles), times[0], times[-1], min(angles), max(angles)))
        return 0
    motion = connect(args.ip, args.port)
    if args.wake_up and not motion.robotIsWakeUp():
        motion.wakeUp()
    for chain in CHAINS:
        motion.setStiffnesses(chain, 1.0)
    motion.angleInterpolationWithSpeed(NAMES, start, args.start_speed)
    motion.angleInterpolation(NAMES, ANGLE_LISTS, TIME_LISTS, IS_ABSOLUTE)
    print("done: %d joints, %.3f s" % (len(NAMES), duration))
    return 0


if __name__ == "__main__":
    sys.exit(main())
"#,
        angles = lists_literal(&lists.angle_lists),
        times = lists_literal(&lists.time_lists),
        fkt = float_literal(first_key_time),
    );
    Ok(header + &body)
}

/// What makes a joint trajectory wrong for the robot, one message each
/// (empty: none): a value beyond 2 pi (degrees, or not an angle at all; the
/// hands' opening is 0..1 and checked by its limits), values outside a
/// joint's URDF limits. Also returns the joints the URDF has no limits for.
pub fn robot_problems(
    traj: &Trajectory,
    source: &str,
    limits: &JointLimits,
) -> (Vec<String>, Vec<String>) {
    let mut problems = Vec::new();
    for (j, name) in traj.names().iter().enumerate() {
        let c = traj.channel(j);
        if let Some(i) = (0..c.len()).find(|&i| c[i].abs() > 2.0 * std::f64::consts::PI) {
            problems.push(format!(
                "{source}: `{name}` = {} at t = {} s is beyond 2 pi: not an angle in rad \
                 (degrees? `psps import --units deg` converts a recording)",
                c[i],
                traj.times()[i]
            ));
        }
    }
    let (violations, unchecked) = check_limits(traj, limits);
    if !violations.is_empty() {
        problems.push(format!(
            "{source}: {} value(s) outside the joint limits: {}",
            violations.len(),
            summarize_violations(&violations, limits).join("; ")
        ));
    }
    (problems, unchecked)
}

/// Refuses ([`robot_problems`]) a trajectory the robot must not be sent;
/// returns the joints the URDF has no limits for (not checked).
pub fn check_for_robot(
    traj: &Trajectory,
    source: &str,
    limits: &JointLimits,
) -> Result<Vec<String>, BadInput> {
    let (problems, unchecked) = robot_problems(traj, source, limits);
    if problems.is_empty() {
        Ok(unchecked)
    } else {
        Err(BadInput(format!(
            "refused, nothing written: {}",
            problems.join("\n  ")
        )))
    }
}

/// `psps export`: reads `--traj`, writes the chosen format to `--out` or stdout.
pub fn export(args: &ExportArgs) -> anyhow::Result<()> {
    let source = args.traj.display().to_string();
    if let Some(p) = &args.out {
        crate::exit::check_output_file("--out", p)?;
    }
    let traj = Trajectory::read(&args.traj).map_err(|e| bad(e.to_string()))?;
    if let Some(limits) = limits_of(args.urdf.as_deref(), "export")? {
        let unchecked = check_for_robot(&traj, &source, &limits)?;
        if !unchecked.is_empty() {
            eprintln!(
                "psps export: warning: {} has no limits for {}: not checked",
                limits.source,
                unchecked.join(", ")
            );
        }
    }
    let mut text = Vec::new();
    match args.format {
        ExportFormat::NaoqiPython => {
            for n in traj.names().iter().filter(|n| chain_of(n).is_none()) {
                eprintln!(
                    "psps export: warning: `{n}` is not an arm, hand or head joint: the script sets no stiffness for it"
                );
            }
            text.extend(python_script(&traj, &source, args.first_key_time)?.into_bytes());
        }
        ExportFormat::NaoqiJson => {
            let lists = naoqi_lists(&traj, args.first_key_time)?;
            text.extend(serde_json::to_string_pretty(&lists)?.into_bytes());
            text.push(b'\n');
        }
        ExportFormat::Csv => traj.write_csv_to(&mut text)?,
    }
    match &args.out {
        Some(p) => std::fs::write(p, &text).map_err(|e| cannot_write("--out", p, e))?,
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(&text)
                .and_then(|()| out.flush())
                .map_err(|e| crate::exit::internal("writing to stdout", e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj() -> Trajectory {
        Trajectory::from_columns(
            vec![0.5, 1.0, 1.75, 3.0],
            vec!["LShoulderPitch".into(), "LHand".into()],
            vec![vec![1.0, 0.5, -0.25, 0.1], vec![0.2, 0.4, 0.6, 0.8]],
            "<test>",
        )
        .unwrap()
    }

    #[test]
    fn literals_read_back_as_the_same_float() {
        assert_eq!(float_literal(1.0), "1.0");
        assert_eq!(float_literal(-0.0), "-0.0");
        assert_eq!(float_literal(0.1), "0.1");
        assert_eq!(float_literal(-2.08567), "-2.08567");
        for v in [1.0 / 3.0, 1e-7, 123456.789, -1.5e-12] {
            let back: f64 = serde_json::from_str(&float_literal(v)).unwrap();
            assert_eq!(back.to_bits(), v.to_bits());
        }
    }

    #[test]
    fn times_are_shifted_to_a_positive_first_key() {
        let l = naoqi_lists(&traj(), 0.02).unwrap();
        let want = [0.02, 0.52, 1.27, 2.52];
        for times in &l.time_lists {
            assert!(
                times.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12),
                "{times:?}"
            );
        }
        assert_eq!(l.angle_lists[0], vec![1.0, 0.5, -0.25, 0.1]);
        assert!(l.is_absolute);
        let json = serde_json::to_value(&l).unwrap();
        assert_eq!(json["names"][1], "LHand");
        assert_eq!(json["isAbsolute"], true);
        assert!(json["timeLists"].is_array() && json["angleLists"].is_array());
        assert!(naoqi_lists(&traj(), 0.0).is_err());
        assert!(naoqi_lists(&traj(), f64::NAN).is_err());
    }

    #[test]
    fn chains_for_stiffness() {
        assert_eq!(chain_of("LShoulderPitch"), Some("LArm"));
        assert_eq!(chain_of("LHand"), Some("LArm"));
        assert_eq!(chain_of("RWristYaw"), Some("RArm"));
        assert_eq!(chain_of("HeadPitch"), Some("Head"));
        assert_eq!(chain_of("KneePitch"), None);
        assert_eq!(chain_of("L"), None);
    }

    #[test]
    fn script_carries_the_lists_on_their_own_lines() {
        let s = python_script(&traj(), "learned é.csv", 0.02).unwrap();
        let line = |p: &str| {
            s.lines()
                .find_map(|l| l.strip_prefix(p))
                .unwrap_or_else(|| panic!("no line {p}"))
                .to_string()
        };
        let names: Vec<String> = serde_json::from_str(&line("NAMES = ")).unwrap();
        let angles: Vec<Vec<f64>> = serde_json::from_str(&line("ANGLE_LISTS = ")).unwrap();
        let times: Vec<Vec<f64>> = serde_json::from_str(&line("TIME_LISTS = ")).unwrap();
        let chains: Vec<String> = serde_json::from_str(&line("CHAINS = ")).unwrap();
        assert_eq!(names, ["LShoulderPitch", "LHand"]);
        assert_eq!(angles[1], [0.2, 0.4, 0.6, 0.8]);
        assert!((times[0][3] - 2.52).abs() < 1e-12);
        assert_eq!(chains, ["LArm"]);
        assert!(s.contains("angleInterpolation(NAMES, ANGLE_LISTS, TIME_LISTS, IS_ABSOLUTE)"));
        assert!(s.contains("#   learned ?.csv\n"));
        assert!(s.is_ascii());
    }
}
