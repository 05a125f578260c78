//! Robot-driven rollouts: the shipped demonstration played by Pepper's left
//! arm (kinematic links from forward kinematics, the spoon on
//! `spoon_mount`) delivers a realistic mass and conserves it; joint values
//! outside the URDF limits are flagged with the value, never clamped; a
//! trajectory naming an unknown joint is refused with its name.

use std::path::{Path, PathBuf};

use psps_sim::rice::{rollout, RiceScene, RolloutError, RolloutOptions, SceneConfig};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

#[test]
fn demo_rollout_delivers_tens_of_grams() {
    let scene = RiceScene::from_file(&scene_path()).unwrap();
    let demo = scene.demo().unwrap().clone();
    let settled = scene.settle(0);
    let rec = rollout(&settled, &demo, &RolloutOptions::default()).unwrap();
    let s = rec.summary();
    eprintln!("demo: {s:?}");
    eprintln!("contacts: {:?}", rec.contacts);
    eprintln!("self contacts: {:?}", rec.self_contacts);
    assert!(rec.valid, "{:?}", rec.invalid_reason);
    assert!(
        rec.joint_limit_flags.is_empty(),
        "{:?}",
        rec.joint_limit_flags
    );
    for m in &rec.samples.masses {
        assert!((m.sum_g() - rec.total_mass_g).abs() < 1e-6 * rec.total_mass_g);
    }
    assert!(
        s.target_mass_g >= 10.0,
        "the demo delivered only {} g",
        s.target_mass_g
    );
    assert!((s.scale_target_g - s.target_mass_g).abs() <= 0.05 * s.target_mass_g);
    assert!((rec.trajectory_time_s - demo.duration()).abs() < 1e-9);
}

#[test]
fn limits_are_flagged_not_clamped_and_unknown_joints_refused() {
    let path = scene_path();
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    cfg.particles.count = 200;
    cfg.settle.cap_time = 0.5;
    cfg.settle.min_time = 0.0;
    let scene = RiceScene::from_config(cfg, &path).unwrap();
    let demo = scene.demo().unwrap().clone();
    let settled = scene.settle(0);
    // push LElbowRoll (upper limit about -0.009 rad) to +0.5 rad over a few waypoints
    let j = demo.names().iter().position(|n| n == "LElbowRoll").unwrap();
    let mut ch = demo.channels().to_vec();
    let mid = demo.len() / 2;
    for v in &mut ch[j][mid - 2..=mid + 2] {
        *v = 0.5;
    }
    let bad = demo.with_channels(ch).unwrap();
    let rec = rollout(
        &settled,
        &bad,
        &RolloutOptions {
            settle: false,
            ..Default::default()
        },
    )
    .unwrap();
    let f: Vec<_> = rec
        .joint_limit_flags
        .iter()
        .filter(|f| f.joint == "LElbowRoll")
        .collect();
    assert!(!f.is_empty(), "{:?}", rec.joint_limit_flags);
    assert_eq!(f[0].side, "upper");
    // not clamped: the worst value is the interpolated one, near 0.5
    assert!(f.iter().any(|f| f.value > 0.45), "{f:?}");
    let t_mid = demo.times()[mid] - demo.times()[0];
    assert!(f.iter().any(|f| f.t_start < t_mid && f.t_end > t_mid));

    let mut names = demo.names().to_vec();
    names[0] = "LShoulderPich".into();
    let typo = psps::Trajectory::from_columns(
        demo.times().to_vec(),
        names,
        demo.channels().to_vec(),
        "typo",
    )
    .unwrap();
    match rollout(&settled, &typo, &RolloutOptions::default()) {
        Err(RolloutError::UnknownJoint { joint, .. }) => assert_eq!(joint, "LShoulderPich"),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted an unknown joint"),
    }
}
