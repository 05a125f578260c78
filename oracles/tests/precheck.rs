//! `psps precheck`'s checks, each caught by name on a trajectory built to
//! break exactly it: a waypoint 0.05 rad past a joint limit
//! (`joint_position`), the demo played 10x faster (`joint_velocity`), the
//! forearm driven into the table (`table`), the hand through the torso
//! (`self_collision`), and a jump between two clear waypoints whose spline
//! passes through the table (`table`, caught between samples although every
//! waypoint is clear). The shipped demo and the default candidate must pass.

use std::path::{Path, PathBuf};
use std::time::Instant;

use psps::{CandidateFactory, Trajectory};
use psps_oracles::precheck::{Check, PrecheckLimits, PrecheckReport, PrecheckScene, Prechecker};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

fn setup() -> (PrecheckScene, Prechecker) {
    let s = PrecheckScene::load(&scene_path()).unwrap();
    let pc = Prechecker::new(&s.robot, &s.geometry, &s.demo, &PrecheckLimits::default()).unwrap();
    (s, pc)
}

fn names(n: &[&str]) -> Vec<String> {
    n.iter().map(|s| s.to_string()).collect()
}

/// A trajectory holding one pose for 3 s (4 waypoints).
fn hold(n: &[&str], v: &[f64]) -> Trajectory {
    Trajectory::from_columns(
        vec![0.0, 1.0, 2.0, 3.0],
        names(n),
        v.iter().map(|&x| vec![x; 4]).collect(),
        "pose",
    )
    .unwrap()
}

fn show(label: &str, r: &PrecheckReport) {
    eprintln!("--- {label}");
    for l in r.lines() {
        eprintln!("{l}");
    }
}

#[test]
fn demo_passes_every_check() {
    let (s, pc) = setup();
    let t = Instant::now();
    let r = pc.check(&s.demo).unwrap();
    show("demo", &r);
    eprintln!("demo pre-check took {:.3} s", t.elapsed().as_secs_f64());
    assert!(r.safe, "the demo fails {:?}", r.failed());
}

#[test]
fn default_candidate_passes_and_timing() {
    let (s, pc) = setup();
    let t = Instant::now();
    let cand = CandidateFactory::default().candidate(&s.demo, 0.1).unwrap();
    let r = pc.check(&cand).unwrap();
    let dt = t.elapsed().as_secs_f64();
    show("delta 0.1", &r);
    eprintln!(
        "full pre-check of the default candidate (delta0 = 0.1 rad, incl. smoothing): {dt:.3} s"
    );
    // only the checks the demo itself passes are asserted here (see demo_passes_every_check)
    for c in [
        Check::JointPosition,
        Check::JointVelocity,
        Check::JointAcceleration,
        Check::Table,
        Check::TipDeviation,
        Check::TipSpeed,
    ] {
        assert!(r.result(c).unwrap().passed, "{c:?}");
    }
}

#[test]
fn waypoint_past_a_joint_limit_fails_joint_position() {
    let (s, pc) = setup();
    let d = &s.demo;
    // the interior waypoint nearest a limit, pushed 0.05 rad past it
    let mut best = (f64::INFINITY, 0, 0, 0.0);
    for (k, name) in d.names().iter().enumerate() {
        let (lo, hi) = s.robot.limits(name).unwrap();
        for i in 1..d.len() - 1 {
            let v = d.channel(k)[i];
            if hi - v < best.0 {
                best = (hi - v, k, i, hi + 0.05);
            }
            if v - lo < best.0 {
                best = (v - lo, k, i, lo - 0.05);
            }
        }
    }
    let (_, k, i, target) = best;
    let mut ch = d.channels().to_vec();
    ch[k][i] = target;
    let bad = d.with_channels(ch).unwrap();
    let r = pc.check(&bad).unwrap();
    show("limit", &r);
    let p = r.result(Check::JointPosition).unwrap();
    assert!(!p.passed);
    assert_eq!(p.violations[0].what, d.names()[k]);
    // the spline passes through the waypoint: at least 0.05 past the limit
    assert!((p.worst - p.limit).abs() >= 0.05 - 1e-9, "{p:?}");
    assert!(!r.safe);
}

#[test]
fn demo_ten_times_faster_fails_joint_velocity() {
    let (s, pc) = setup();
    let d = &s.demo;
    let fast = Trajectory::from_columns(
        d.times().iter().map(|t| t / 10.0).collect(),
        d.names().to_vec(),
        d.channels().to_vec(),
        "fast",
    )
    .unwrap();
    let r = pc.check(&fast).unwrap();
    show("10x", &r);
    let v = r.result(Check::JointVelocity).unwrap();
    assert!(!v.passed);
    assert!(v.worst > v.limit);
    // the demo's own peak speed times 10 (the spline scales exactly)
    let slow = pc.check(d).unwrap();
    let v0 = slow.result(Check::JointVelocity).unwrap();
    assert!(v0.passed);
    assert!(
        (v.worst - 10.0 * v0.worst).abs() < 1e-6 * v.worst,
        "{} vs {}",
        v.worst,
        v0.worst
    );
}

const LEAN_ARM: [&str; 6] = [
    "HipPitch",
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
    "LWristYaw",
];

#[test]
fn forearm_into_the_table_fails_table() {
    let (_s, pc) = setup();
    // leaning forward (HipPitch -0.6 rad) with the arm down and forward
    let r = pc
        .check(&hold(&LEAN_ARM, &[-0.6, 0.8, 0.6, 0.0, -0.5, 0.0]))
        .unwrap();
    show("forearm", &r);
    let t = r.result(Check::Table).unwrap();
    assert!(!t.passed);
    // l_wrist carries the distal forearm shell and the palm
    assert!(
        t.violations
            .iter()
            .any(|v| v.what == "l_wrist vs table" && v.worst < -0.02),
        "{t:?}"
    );
    assert!(r.result(Check::Bowls).unwrap().passed);
}

#[test]
fn hand_through_the_torso_fails_self_collision() {
    let (_s, pc) = setup();
    let arm = [
        "LShoulderPitch",
        "LShoulderRoll",
        "LElbowYaw",
        "LElbowRoll",
        "LWristYaw",
    ];
    let r = pc
        .check(&hold(&arm, &[0.5, 0.01, -1.0, -1.56, 0.0]))
        .unwrap();
    show("torso", &r);
    let c = r.result(Check::SelfCollision).unwrap();
    assert!(!c.passed);
    assert_eq!(c.violations[0].what, "torso vs l_wrist");
    assert!(c.violations[0].worst < -0.02);
    assert!(r.result(Check::Table).unwrap().passed);
    assert!(r.result(Check::JointPosition).unwrap().passed);
}

#[test]
fn jump_through_the_table_between_clear_waypoints_fails_table() {
    let (_s, pc) = setup();
    let arm = [
        "LShoulderPitch",
        "LShoulderRoll",
        "LElbowYaw",
        "LElbowRoll",
        "LWristYaw",
    ];
    // spoon above the table's front edge, then (1 s later) below it: the
    // spoon's bowl sweeps through the slab
    let pitch = [0.5, 0.5, 1.11, 1.11];
    let rest = [0.1, -1.2, -0.01, 0.0];
    let mut ch = vec![pitch.to_vec()];
    ch.extend(rest.iter().map(|&v| vec![v; 4]));
    let traj = Trajectory::from_columns(vec![0.0, 1.0, 2.0, 3.0], names(&arm), ch, "jump").unwrap();
    // a waypoint-only check would pass: every waypoint is clear
    for p in pitch {
        let c = pc
            .pose_clearances(&names(&arm), &[p, rest[0], rest[1], rest[2], rest[3]])
            .unwrap();
        assert!(
            c.table > 0.0 && c.bowls > 0.0 && c.self_collision > 0.0,
            "{p}: {c:?}"
        );
    }
    let r = pc.check(&traj).unwrap();
    show("jump", &r);
    let t = r.result(Check::Table).unwrap();
    assert!(!t.passed);
    assert!(t.worst < -0.02, "{t:?}");
    assert!(t.at_s > 1.0 && t.at_s < 2.0);
    assert!(t.violations.iter().any(|v| v.what == "spoon vs table"));
    // the joints are fine: only the sweep is unsafe
    assert!(r.result(Check::JointVelocity).unwrap().passed);
    assert!(r.result(Check::JointPosition).unwrap().passed);
}

#[test]
fn find_max_brackets_a_safe_delta() {
    let (s, pc) = setup();
    let factory = CandidateFactory::default();
    let f = pc.find_max_delta(&factory, 0.01).unwrap();
    eprintln!("{f:?}");
    let safe = |d: f64| {
        pc.is_safe(&factory.candidate(&s.demo, d).unwrap())
            .unwrap()
            .0
    };
    let lo = f
        .max_safe_delta
        .expect("the shipped demo is safe, so some delta is");
    assert!(safe(lo), "the reported largest safe delta {lo} is unsafe");
    // The least-squares straight line leaves the demo's spoon path by far
    // more than the tip-deviation limit, so an unsafe delta must be found.
    let line = factory.candidate(&s.demo, f.line_delta).unwrap();
    let line_report = pc.check(&line).unwrap();
    assert!(
        !line_report.result(Check::TipDeviation).unwrap().passed,
        "the straight line keeps the spoon within the tip-deviation limit: {}",
        line_report.lines().join("\n")
    );
    let hi = f
        .min_unsafe_delta
        .expect("the straight line is unsafe, so the search must report an unsafe delta");
    assert!(lo < hi && hi - lo <= 0.01 + 1e-12, "bracket [{lo}, {hi}]");
    assert!(!safe(hi), "the reported first unsafe delta {hi} is safe");
    assert!(f.line_delta > 0.0 && f.line_delta >= hi);
}

/// Regression (issue 12): the pre-check once made its own candidates with the
/// default weights and the spline smoother, whatever the run used. Its
/// straight-line limit and probes must come from the factory it is given.
#[test]
fn find_max_uses_the_given_candidate_factory() {
    let (s, pc) = setup();
    let own = CandidateFactory::new(
        psps::SmootherKind::Discrete,
        psps::DistanceConfig {
            endpoint_weight: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    // a coarse resolution: only the limit and the first probes matter here
    let f = pc.find_max_delta(&own, 1.0).unwrap();
    let line = own.line_delta(&s.demo).unwrap();
    assert_eq!(f.line_delta.to_bits(), line.to_bits());
    let default_line = CandidateFactory::default().line_delta(&s.demo).unwrap();
    assert_ne!(
        line, default_line,
        "endpoint weight 1 and 1000 give different straight lines"
    );
}
