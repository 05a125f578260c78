//! A link whose collision is a mesh is a pre-check body (its convex hull):
//! a 2 cm cube (an STL written here) fixed to the left wrist, placed so that
//! at the demo's first pose it sits axis-aligned over a free corner of the
//! table with its bottom 5 mm below the table top, makes the pose's table
//! clearance -5 mm, and the full check reports `probe vs table`.

use std::path::PathBuf;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use psps_sim::robot::{stand_posture, RobotModel};

use super::{bodies, Check, PrecheckLimits, PrecheckScene, Prechecker};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn a_mesh_link_is_checked_against_the_table() {
    let scene = repo().join("scenes/rice-serving.toml");
    let s = PrecheckScene::load(&scene).unwrap();
    let names = s.demo.names().to_vec();
    let start: Vec<f64> = (0..names.len()).map(|j| s.demo.channel(j)[0]).collect();
    let mut q = stand_posture();
    for (n, v) in names.iter().zip(&start) {
        q.insert(n.clone(), *v);
    }
    let wrist = *s.robot.fk(&q).unwrap().get("l_wrist").unwrap();
    // world pose of the cube: axis-aligned, bottom at table top - 5 mm
    let h = 0.01;
    let top = s.geometry.table.top_z;
    let world = Isometry3::from_parts(
        Translation3::new(0.62, -0.32, top - 0.005 + h),
        UnitQuaternion::identity(),
    );
    let local = wrist.inverse() * world;
    let (r, p, y) = local.rotation.euler_angles();
    let t = local.translation.vector;
    let dir = std::env::temp_dir().join(format!("psps-precheck-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("cube.stl"),
        psps_sim::urdf_resolve::box_stl([-h as f32; 3], [h as f32; 3]),
    )
    .unwrap();
    let text = std::fs::read_to_string(repo().join("assets/pepper/pepper.urdf"))
        .unwrap()
        .replace(
            "</robot>",
            &format!(
                r#"<joint name="Probe" type="fixed"><parent link="l_wrist"/><child link="probe"/>
                   <origin xyz="{} {} {}" rpy="{r} {p} {y}"/></joint>
                   <link name="probe"><collision><geometry><mesh filename="cube.stl"/></geometry></collision></link>
                   </robot>"#,
                t.x, t.y, t.z
            ),
        );
    let urdf = dir.join("probe.urdf");
    std::fs::write(&urdf, text).unwrap();
    let model = RobotModel::from_urdf_file(&urdf).unwrap();

    // the body: the hull of the cube, 2 cm thick
    let b = bodies::robot_bodies(&model, &s.geometry).unwrap().unwrap();
    let probe = b.iter().find(|b| b.name == "probe").expect("a probe body");
    assert_eq!(probe.pieces.len(), 1);
    assert!((probe.pieces[0].thickness - 2.0 * h).abs() < 1e-7);
    assert!((probe.pieces[0].radius - h * 3f64.sqrt()).abs() < 1e-7);
    // the cube's bottom corner is where it was put
    let fk = model.fk(&q).unwrap();
    let corner = fk.get("probe").unwrap() * Point3::new(0.0, 0.0, -h);
    assert!((corner.z - (top - 0.005)).abs() < 1e-9, "{corner:?}");

    let limits = PrecheckLimits::default();
    let plain = Prechecker::new(&s.robot, &s.geometry, &s.demo, &limits).unwrap();
    let with = PrecheckScene::load_with_robot(&scene, Some(model)).unwrap();
    assert!(with.robot.link_index("probe").is_some());
    let pc = Prechecker::new(&with.robot, &with.geometry, &with.demo, &limits).unwrap();
    let before = plain.pose_clearances(&names, &start).unwrap();
    let after = pc.pose_clearances(&names, &start).unwrap();
    assert!(before.table > 0.0, "{before:?}");
    assert!((after.table + 0.005).abs() < 1e-4, "{after:?}");
    let r = pc.check(&s.demo).unwrap();
    let table = r.result(Check::Table).unwrap();
    assert!(!table.passed);
    assert!(
        table.violations.iter().any(|v| v.what == "probe vs table"),
        "{:?}",
        table.violations
    );
    let _ = std::fs::remove_dir_all(&dir);
}
