//! The Pepper model (assets/pepper/pepper.urdf) against the fact sheet's
//! independent numbers (computed by FK on the ros-naoqi URDF, S1 in
//! assets/pepper/README.md), plus the loader's error reports.

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use psps_sim::robot::{
    stand_posture, JointKind, JointPositions, RobotError, RobotModel, ShapeKind, LEFT_ARM,
    LEFT_ARM_IK, SPOON_BOWL, SPOON_MOUNT,
};

fn urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/pepper/pepper.urdf")
}

fn pepper() -> RobotModel {
    RobotModel::from_urdf_file(urdf_path()).expect("assets/pepper/pepper.urdf loads")
}

fn q(pairs: &[(&str, f64)]) -> JointPositions {
    pairs.iter().map(|&(n, v)| (n.to_string(), v)).collect()
}

/// Distance (m) between `link`'s frame origin at `q` and `expected`; prints it.
fn err(model: &RobotModel, q: &JointPositions, link: &str, expected: [f64; 3]) -> f64 {
    let p = model.fk(q).unwrap().position(link).unwrap();
    let e = (p - Vector3::from(expected)).norm();
    println!(
        "{link}: got ({:.5}, {:.5}, {:.5}), fact sheet {expected:?}, error {:.3} mm",
        p.x,
        p.y,
        p.z,
        e * 1e3
    );
    e
}

const MM: f64 = 1e-3;

#[test]
fn zero_pose_left_wrist_matches_fact_sheet() {
    let m = pepper();
    assert!(err(&m, &q(&[]), "l_wrist", [0.27233, 0.16474, 0.93042]) < MM);
}

#[test]
fn stand_posture_left_wrist_matches_fact_sheet() {
    let m = pepper();
    assert!(err(&m, &stand_posture(), "l_wrist", [0.0298, 0.1742, 0.6079]) < MM);
    // qibullet's l_gripper tool frame at Stand (fact sheet §5).
    assert!(err(&m, &stand_posture(), "l_gripper", [0.0636, 0.1521, 0.5479]) < MM);
}

#[test]
fn zero_pose_frames_match_fact_sheet() {
    let m = pepper();
    let z = q(&[]);
    for (link, p) in [
        ("LShoulder", [-0.05702, 0.14974, 0.90682]),
        ("LBicep", [-0.05702, 0.14974, 0.90682]),
        ("LElbow", [0.12418, 0.16474, 0.90695]),
        ("LForeArm", [0.12418, 0.16474, 0.90695]),
        ("l_hand", [0.29703, 0.16474, 0.93433]),
        ("l_gripper", [0.34429, 0.16474, 0.92356]),
        ("Head", [-0.03802, 0.0, 0.9899]),
        ("Neck", [-0.03802, 0.0, 0.9899]),
        ("RShoulder", [-0.05702, -0.14974, 0.90682]),
        ("r_wrist", [0.27233, -0.16474, 0.93042]),
        ("WheelFL_link", [0.09, 0.155, 0.07]),
        ("WheelFR_link", [0.09, -0.155, 0.07]),
        ("WheelB_link", [-0.17, 0.0, 0.07]),
        ("Tibia", [0.0, 0.0, 0.334]),
        ("Hip", [0.0, 0.0, 0.602]),
    ] {
        assert!(err(&m, &z, link, p) < MM, "{link}");
    }
}

#[test]
fn knee_pitch_leans_the_head_back() {
    let m = pepper();
    assert!(
        err(
            &m,
            &q(&[("KneePitch", 0.3)]),
            "Head",
            [-0.23015, 0.0, 0.94937]
        ) < MM
    );
}

#[test]
fn positive_shoulder_pitch_swings_the_arm_down() {
    // Fact sheet §1: positive ShoulderPitch maps +X to -Z.
    let m = pepper();
    let w = m
        .fk(&q(&[("LShoulderPitch", 0.5)]))
        .unwrap()
        .position("l_wrist")
        .unwrap();
    assert!(w.z < 0.80, "{w}");
}

#[test]
fn limits_velocities_efforts_match_fact_sheet() {
    let m = pepper();
    for (name, lo, hi, vel, eff) in [
        ("KneePitch", -0.514872, 0.514872, 2.93276, 27.702),
        ("HipPitch", -1.03847, 1.03847, 2.93276, 19.787),
        ("HipRoll", -0.514872, 0.514872, 2.27032, 10.1884),
        ("HeadYaw", -2.08567, 2.08567, 7.33998, 5.428),
        ("HeadPitch", -0.706858, 0.637045, 9.22756, 2.666),
        ("LShoulderPitch", -2.08567, 2.08567, 7.33998, 5.428),
        ("LShoulderRoll", 0.00872665, 1.56207, 9.22756, 2.666),
        ("LElbowYaw", -2.08567, 2.08567, 7.33998, 5.428),
        ("LElbowRoll", -1.56207, -0.00872665, 9.22756, 2.666),
        ("LWristYaw", -1.82387, 1.82387, 17.3835, 0.2014),
        ("LHand", 0.02, 0.98, 12.56, 0.144),
        ("RShoulderRoll", -1.56207, -0.00872665, 9.22756, 2.666),
        ("RElbowRoll", 0.00872665, 1.56207, 9.22756, 2.666),
    ] {
        let j = m.joint(name).unwrap_or_else(|| panic!("{name}"));
        assert_eq!(j.kind, JointKind::Revolute, "{name}");
        assert_eq!(m.limits(name), Some((lo, hi)), "{name}");
        assert_eq!((j.velocity, j.effort), (vel, eff), "{name}");
    }
    let w = m.joint("WheelB").unwrap();
    assert_eq!(w.kind, JointKind::Continuous);
    // The fact sheet's rounded value as written in the URDF, not 2π.
    #[allow(clippy::approx_constant)]
    let wheel_velocity = 6.28319;
    assert_eq!(w.velocity, wheel_velocity);
    for name in LEFT_ARM {
        assert!(m.joint(name).is_some(), "{name}");
    }
}

#[test]
fn stand_posture_is_within_limits_and_names_real_joints() {
    let m = pepper();
    let v = m.limit_violations(&stand_posture()).unwrap();
    assert!(v.is_empty(), "{v:?}");
    let out = m
        .limit_violations(&q(&[("LElbowRoll", 0.1), ("LHand", 0.5)]))
        .unwrap();
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].joint, "LElbowRoll");
}

#[test]
fn total_mass_matches_fact_sheet() {
    // S1 total 28.681 kg (incl. 2e-6 kg dummies); we add qibullet's 2 g l_hand/r_hand.
    let m = pepper();
    let total: f64 = m
        .links()
        .iter()
        .filter_map(|l| l.inertial.as_ref())
        .map(|i| i.mass)
        .sum();
    println!("total mass {total:.4} kg");
    assert!((total - 28.681).abs() < 0.01, "{total}");
    let arm: f64 = ["LShoulder", "LBicep", "LElbow", "LForeArm", "l_wrist"]
        .iter()
        .map(|n| m.link(n).unwrap().inertial.as_ref().unwrap().mass)
        .sum();
    assert!((arm - 1.534).abs() < 5e-4, "{arm}");
}

/// Axis-aligned box (min, max) of a link's collision shapes in the link
/// frame, from corner / rim samples.
fn collision_aabb(m: &RobotModel, link: &str, skip: &[&str]) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for s in &m.link(link).unwrap().collisions {
        if skip.contains(&s.name.as_deref().unwrap_or("")) {
            continue;
        }
        let mut pts = Vec::new();
        match &s.kind {
            ShapeKind::Box { half_extents: h } => {
                for i in 0..8 {
                    let sx = if i & 1 == 0 { -1.0 } else { 1.0 };
                    let sy = if i & 2 == 0 { -1.0 } else { 1.0 };
                    let sz = if i & 4 == 0 { -1.0 } else { 1.0 };
                    pts.push(Point3::new(sx * h.x, sy * h.y, sz * h.z));
                }
            }
            ShapeKind::Cylinder {
                radius,
                half_length,
            } => {
                for k in 0..360 {
                    let a = (k as f64).to_radians();
                    for z in [-*half_length, *half_length] {
                        pts.push(Point3::new(radius * a.cos(), radius * a.sin(), z));
                    }
                }
            }
            ShapeKind::Sphere { radius } => {
                for d in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    pts.push(Point3::from(d * *radius));
                    pts.push(Point3::from(-d * *radius));
                }
            }
            other => panic!("{link}: unexpected shape {other:?}"),
        }
        for p in pts {
            let w = s.origin * p;
            lo = lo.inf(&w.coords);
            hi = hi.sup(&w.coords);
        }
    }
    (lo, hi)
}

#[test]
fn collision_shapes_fill_the_fact_sheet_bounding_boxes() {
    // Fact sheet §8 (mesh AABBs in each link's S1 frame); `dz` = how far our
    // re-rooted link frame lies below S1's.
    let m = pepper();
    for (link, dz, lo, hi, tol) in [
        (
            "torso",
            0.139,
            [-0.138, -0.144, -0.136],
            [0.147, 0.144, 0.169],
            0.01,
        ),
        (
            "Head",
            0.0,
            [-0.101, -0.109, 0.0075],
            [0.108, 0.109, 0.217],
            0.01,
        ),
        (
            "Neck",
            0.0,
            [-0.034, -0.033, -0.027],
            [0.032, 0.033, 0.035],
            0.005,
        ),
        (
            "Hip",
            0.079,
            [-0.081, -0.049, -0.167],
            [0.083, 0.049, 0.045],
            0.005,
        ),
        (
            "Pelvis",
            0.268,
            [-0.079, -0.120, -0.258],
            [0.092, 0.120, 0.069],
            0.005,
        ),
        (
            "Tibia",
            0.0,
            [-0.250, -0.231, -0.307],
            [0.180, 0.231, 0.051],
            0.015,
        ),
        (
            "LShoulder",
            0.0,
            [-0.042, -0.043, -0.030],
            [0.042, 0.043, 0.030],
            0.013,
        ),
        (
            "LBicep",
            0.0,
            [-0.030, -0.028, -0.042],
            [0.175, 0.056, 0.043],
            0.005,
        ),
        (
            "LElbow",
            0.0,
            [-0.032, -0.032, -0.033],
            [0.033, 0.032, 0.032],
            0.005,
        ),
        (
            "LForeArm",
            0.0,
            [0.004, -0.036, -0.034],
            [0.085, 0.037, 0.032],
            0.005,
        ),
        (
            "l_wrist",
            0.0,
            [-0.064, -0.046, -0.034],
            [0.094, 0.042, 0.036],
            0.005,
        ),
        (
            "WheelFL_link",
            0.0,
            [-0.070, -0.071, -0.071],
            [0.070, 0.071, 0.071],
            0.005,
        ),
    ] {
        let (a, b) = collision_aabb(&m, link, &["fist"]);
        let shift = Vector3::new(0.0, 0.0, dz);
        let (a, b) = (a - shift, b - shift);
        for k in 0..3 {
            assert!(
                (a[k] - lo[k]).abs() <= tol && (b[k] - hi[k]).abs() <= tol,
                "{link} axis {k}: shapes span {:.4}..{:.4}, mesh {}..{}",
                a[k],
                b[k],
                lo[k],
                hi[k]
            );
        }
    }
}

#[test]
fn every_massive_link_has_a_collision_shape() {
    let m = pepper();
    for l in m.links() {
        if l.inertial.as_ref().is_some_and(|i| i.mass > 0.01) {
            assert!(!l.collisions.is_empty(), "{}", l.name);
            assert_eq!(l.collisions.len(), l.visuals.len(), "{}", l.name);
        }
    }
}

#[test]
fn spoon_frames_hang_from_the_left_wrist() {
    let m = pepper();
    let j = m.parent_joint(SPOON_MOUNT).unwrap();
    assert_eq!((j.parent.as_str(), j.kind), ("l_wrist", JointKind::Fixed));
    let b = m.parent_joint(SPOON_BOWL).unwrap();
    assert_eq!(b.parent, SPOON_MOUNT);
    // notes/geometry.md and scenes/rice-serving.toml: bowl centre at (0.15, 0, -0.03) in spoon_mount.
    let t = b.origin.translation.vector;
    assert!((t - Vector3::new(0.15, 0.0, -0.03)).norm() < 1e-12, "{t}");
    assert!(b.origin.rotation.angle() < 1e-12);
}

#[test]
fn jacobian_matches_finite_differences() {
    let m = pepper();
    let mut map = stand_posture();
    map.insert("LShoulderPitch".into(), 0.7);
    map.insert("LElbowRoll".into(), -0.9);
    let v = m.positions_from_map(&map).unwrap();
    let point = Point3::new(0.15, 0.0, -0.03);
    let jac = m.jacobian(&v, SPOON_MOUNT, &point, &LEFT_ARM_IK).unwrap();
    let h = 1e-6;
    for (c, name) in LEFT_ARM_IK.iter().enumerate() {
        let k = m.joint_index(name).unwrap();
        let (mut a, mut b) = (v.clone(), v.clone());
        a[k] += h;
        b[k] -= h;
        let pa = m.fk_slice(&a).unwrap().get(SPOON_MOUNT).unwrap() * point;
        let pb = m.fk_slice(&b).unwrap().get(SPOON_MOUNT).unwrap() * point;
        let fd = (pa - pb) / (2.0 * h);
        for r in 0..3 {
            assert!((jac[(r, c)] - fd[r]).abs() < 1e-7, "{name} row {r}");
        }
        // Angular part: the joint's world axis (unit norm).
        let w = Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]);
        assert!((w.norm() - 1.0).abs() < 1e-12);
    }
    // A joint off the chain has a zero column.
    let jh = m.jacobian(&v, SPOON_MOUNT, &point, &["HeadYaw"]).unwrap();
    assert_eq!(jh.norm(), 0.0);
}

#[test]
fn rapier_urdf_loads_the_model() {
    let (robot, raw) = rapier3d_urdf::UrdfRobot::from_file(
        urdf_path(),
        rapier3d_urdf::UrdfLoaderOptions::default(),
        None,
    )
    .map_err(|e| e.to_string())
    .expect("rapier3d-urdf loads pepper.urdf");
    assert_eq!(raw.joints.len(), pepper().joints().len());
    // Empty frames (base_link, spoon_mount, ...) are squeezed; all links with
    // shapes remain.
    let with_shapes = pepper()
        .links()
        .iter()
        .filter(|l| !l.collisions.is_empty())
        .count();
    let colliders: usize = robot.links.iter().map(|l| l.colliders.len()).sum();
    let shapes: usize = pepper().links().iter().map(|l| l.collisions.len()).sum();
    assert!(robot.links.len() >= with_shapes);
    assert_eq!(colliders, shapes);
}

// ---- bad input: the error names the file and the joint or link ----

const GOOD: &str = r#"<robot name="mini">
  <link name="a"/>
  <link name="b"/>
  <joint name="j1" type="revolute">
    <parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"#;

#[test]
fn inline_fixture_loads() {
    let m = RobotModel::from_urdf_str(GOOD, "mini.urdf").unwrap();
    assert_eq!(m.root().name, "a");
    assert_eq!(m.joints().len(), 1);
}

#[test]
fn missing_file_is_named() {
    let e = RobotModel::from_urdf_file("/nonexistent/dir/robot.urdf").unwrap_err();
    assert!(matches!(e, RobotError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("/nonexistent/dir/robot.urdf"), "{e}");
}

#[test]
fn malformed_xml_names_the_file() {
    let dir = std::env::temp_dir().join(format!("psps-kin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.urdf");
    std::fs::write(&path, "<robot name=\"x\"><link name=\"a\"></robot").unwrap();
    let e = RobotModel::from_urdf_file(&path).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    assert!(matches!(e, RobotError::Xml { .. }), "{e:?}");
    assert!(e.to_string().contains("broken.urdf"), "{e}");
}

#[test]
fn unknown_parent_link_names_joint_and_link() {
    let text = GOOD.replace(r#"<parent link="a"/>"#, r#"<parent link="ghost"/>"#);
    let e = RobotModel::from_urdf_str(&text, "mini.urdf").unwrap_err();
    assert!(matches!(e, RobotError::UnknownParentLink { .. }), "{e:?}");
    let s = e.to_string();
    assert!(
        s.contains("mini.urdf") && s.contains("`j1`") && s.contains("`ghost`"),
        "{s}"
    );
}

#[test]
fn unknown_child_link_is_named() {
    let text = GOOD.replace(r#"<child link="b"/>"#, r#"<child link="nobody"/>"#);
    let e = RobotModel::from_urdf_str(&text, "mini.urdf").unwrap_err();
    assert!(e.to_string().contains("`nobody`"), "{e}");
}

#[test]
fn cycle_is_reported_with_a_joint_on_it() {
    let text = r#"<robot name="loop">
      <link name="r"/><link name="a"/><link name="b"/>
      <joint name="ra" type="fixed"><parent link="r"/><child link="a"/></joint>
      <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
      <link name="c"/><link name="d"/>
      <joint name="cd" type="fixed"><parent link="c"/><child link="d"/></joint>
      <joint name="dc" type="fixed"><parent link="d"/><child link="c"/></joint>
    </robot>"#;
    let e = RobotModel::from_urdf_str(text, "loop.urdf").unwrap_err();
    assert!(matches!(e, RobotError::Cycle { .. }), "{e:?}");
    let s = e.to_string();
    assert!(
        s.contains("loop.urdf") && (s.contains("`cd`") || s.contains("`dc`")),
        "{s}"
    );
}

#[test]
fn duplicate_names_are_reported() {
    let text = GOOD.replace(r#"<link name="b"/>"#, r#"<link name="b"/><link name="b"/>"#);
    let e = RobotModel::from_urdf_str(&text, "dup.urdf").unwrap_err();
    assert!(matches!(e, RobotError::DuplicateLink { .. }), "{e:?}");
    assert!(e.to_string().contains("`b`"));
    let text = GOOD.replace(
        "</robot>",
        r#"<link name="c"/><joint name="j1" type="fixed"><parent link="a"/><child link="c"/></joint></robot>"#,
    );
    let e = RobotModel::from_urdf_str(&text, "dup.urdf").unwrap_err();
    assert!(matches!(e, RobotError::DuplicateJoint { .. }), "{e:?}");
    assert!(e.to_string().contains("`j1`"));
}

#[test]
fn two_parents_and_two_roots_are_reported() {
    let text = GOOD.replace(
        "</robot>",
        r#"<link name="c"/><joint name="j2" type="fixed"><parent link="c"/><child link="b"/></joint></robot>"#,
    );
    let e = RobotModel::from_urdf_str(&text, "t.urdf").unwrap_err();
    assert!(matches!(e, RobotError::TwoParents { .. }), "{e:?}");
    assert!(e.to_string().contains("`j1`") && e.to_string().contains("`j2`"));
    let text = GOOD.replace("</robot>", r#"<link name="lonely"/></robot>"#);
    let e = RobotModel::from_urdf_str(&text, "t.urdf").unwrap_err();
    assert!(matches!(e, RobotError::Roots { .. }), "{e:?}");
    assert!(e.to_string().contains("lonely"));
}

#[test]
fn bad_limits_and_axis_are_reported() {
    let text = GOOD.replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#);
    let e = RobotModel::from_urdf_str(&text, "lim.urdf").unwrap_err();
    assert!(matches!(e, RobotError::BadLimits { .. }), "{e:?}");
    assert!(e.to_string().contains("`j1`"));
    let text = GOOD.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#);
    let e = RobotModel::from_urdf_str(&text, "axis.urdf").unwrap_err();
    assert!(matches!(e, RobotError::BadAxis { .. }), "{e:?}");
    let text = GOOD.replace(r#"type="revolute""#, r#"type="floating""#);
    let e = RobotModel::from_urdf_str(&text, "f.urdf").unwrap_err();
    assert!(
        matches!(e, RobotError::UnsupportedJointType { .. }),
        "{e:?}"
    );
}

#[test]
fn unknown_or_non_finite_joint_positions_are_errors() {
    let m = pepper();
    let e = m.fk(&q(&[("LShoulderPitchh", 0.1)])).unwrap_err();
    assert!(e.to_string().contains("LShoulderPitchh"), "{e}");
    let e = m.fk(&q(&[("LShoulderPitch", f64::NAN)])).unwrap_err();
    assert!(matches!(e, RobotError::NonFinitePosition { .. }), "{e:?}");
    let e = m.fk_slice(&[0.0; 3]).unwrap_err();
    assert!(matches!(e, RobotError::LengthMismatch { .. }), "{e:?}");
}

#[test]
fn mimic_joints_follow_their_driver() {
    let text = r#"<robot name="hand">
      <link name="palm"/><link name="f1"/><link name="f2"/>
      <joint name="Hand" type="revolute"><parent link="palm"/><child link="f1"/>
        <axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
      <joint name="Finger" type="revolute"><parent link="f1"/><child link="f2"/>
        <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/>
        <mimic joint="Hand" multiplier="0.872665" offset="0"/></joint>
    </robot>"#;
    let m = RobotModel::from_urdf_str(text, "hand.urdf").unwrap();
    let poses = m.fk(&q(&[("Hand", 0.5)])).unwrap();
    let r = poses.get("f2").unwrap().rotation.angle();
    assert!((r - 0.5 * (1.0 + 0.872665)).abs() < 1e-12, "{r}");
    // The driver's Jacobian column includes the mimic joint's motion.
    let v = m.positions_from_map(&q(&[("Hand", 0.5)])).unwrap();
    let jac = m
        .jacobian(&v, "f2", &Point3::new(0.05, 0.0, 0.0), &["Hand"])
        .unwrap();
    assert!((jac[(5, 0)] - 1.872665).abs() < 1e-12);
    let e = RobotModel::from_urdf_str(
        &text.replace(r#"joint="Hand""#, r#"joint="Nope""#),
        "hand.urdf",
    )
    .unwrap_err();
    assert!(matches!(e, RobotError::BadMimic { .. }), "{e:?}");
}

// ---- inverse kinematics (sim/src/ik.rs) ----

use psps_sim::ik::{ArmIk, IkError, IkOptions, IkTarget, Tilt};

/// A reachable target made by FK from known joint values: the solver, from
/// another seed, must hit it in position and tilt, within the limits.
#[test]
fn ik_reaches_an_fk_target_with_its_tilt() {
    let m = pepper();
    let bowl = Point3::new(0.15, 0.0, -0.03);
    let ik = ArmIk::new(&m, &stand_posture(), SPOON_MOUNT, bowl, &LEFT_ARM_IK).unwrap();
    let truth = [0.7, 0.5, -0.4, -0.8, 0.3];
    let (pose, p) = ik.tool(&truth).unwrap();
    let tilt = Tilt::of_rotation(&pose.rotation);
    let target = IkTarget {
        position: p,
        tilt: Some(tilt),
    };
    let s = ik
        .solve(&target, &[0.9, 0.3, -0.2, -0.6, 0.0], &IkOptions::default())
        .unwrap();
    println!("ik: {s:?}");
    let (pose2, p2) = ik.tool(&s.q).unwrap();
    assert!((p2 - p).norm() < 1e-6);
    let t2 = Tilt::of_rotation(&pose2.rotation);
    assert!((t2.pitch - tilt.pitch).abs() < 1e-4 && (t2.roll - tilt.roll).abs() < 1e-4);
    for (name, v) in LEFT_ARM_IK.iter().zip(&s.q) {
        let (lo, hi) = m.limits(name).unwrap();
        assert!(*v >= lo && *v <= hi, "{name} {v}");
    }
    // Same inputs, same bits.
    let again = ik
        .solve(&target, &[0.9, 0.3, -0.2, -0.6, 0.0], &IkOptions::default())
        .unwrap();
    assert_eq!(again, s);
}

#[test]
fn ik_reports_an_unreachable_target() {
    let m = pepper();
    let ik = ArmIk::new(
        &m,
        &stand_posture(),
        SPOON_MOUNT,
        Point3::origin(),
        &LEFT_ARM_IK,
    )
    .unwrap();
    let far = IkTarget {
        position: Point3::new(1.5, 0.2, 0.9),
        tilt: None,
    };
    let e = ik
        .solve(&far, &[0.0, 0.2, 0.0, -0.5, 0.0], &IkOptions::default())
        .unwrap_err();
    match e {
        IkError::NotReached {
            position_error,
            best,
            ..
        } => {
            assert!(position_error > 0.5, "{position_error}");
            for (name, v) in LEFT_ARM_IK.iter().zip(&best) {
                let (lo, hi) = m.limits(name).unwrap();
                assert!(*v >= lo && *v <= hi, "{name} {v}");
            }
        }
        other => panic!("{other:?}"),
    }
    let e = ArmIk::new(&m, &stand_posture(), "nope", Point3::origin(), &LEFT_ARM_IK).unwrap_err();
    assert!(e.to_string().contains("nope"));
}
