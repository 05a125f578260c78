//! Bring your own URDF (issue 8) in the rice scene: a link whose collision
//! is an STL mesh becomes a convex-hull piece with the mesh's extents times
//! the URDF scale, and the rollout really simulates it (it reports the
//! contact with the table it is placed into); a URDF without the spoon mount
//! gets the bundled one, at the same place as the bundled URDF's.

use std::path::{Path, PathBuf};

use psps_sim::rice::geometry::{ConvexHull, Piece};
use psps_sim::rice::{rollout, RiceScene, RolloutOptions, SceneConfig};
use psps_sim::robot::{self, stand_posture, RobotModel, SPOON_BOWL, SPOON_MOUNT};
use psps_sim::urdf_resolve::{self, box_stl, resolve_urdf_file, ResolveOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("psps-urdf-mesh-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bundled_urdf() -> String {
    std::fs::read_to_string(repo().join("assets/pepper/pepper.urdf")).unwrap()
}

/// The bundled URDF with an extra link `probe` fixed to `base_link` at
/// `at` (m), whose collision is `mesh` at `scale`.
fn with_probe(text: &str, mesh: &str, scale: &str, at: [f64; 3]) -> String {
    let probe = format!(
        r#"  <joint name="ProbeJoint" type="fixed">
    <parent link="base_link"/>
    <child link="probe"/>
    <origin xyz="{} {} {}" rpy="0 0 0"/>
  </joint>
  <link name="probe">
    <collision><geometry><mesh filename="{mesh}" scale="{scale}"/></geometry></collision>
  </link>
</robot>"#,
        at[0], at[1], at[2]
    );
    text.replace("</robot>", &probe)
}

/// The bundled URDF text without the `SpoonMount`/`SpoonBowl` joints and
/// their links.
fn without_mount(text: &str) -> String {
    let a = text.find(r#"<joint name="SpoonMount""#).unwrap();
    let end_tag = r#"<link name="spoon_bowl"/>"#;
    let b = text.find(end_tag).unwrap() + end_tag.len();
    format!("{}{}", &text[..a], &text[b..])
}

/// resolve -> add the mount -> plain model, as `--urdf` does.
fn load(urdf: &Path) -> (RobotModel, Option<String>) {
    let mut r = resolve_urdf_file(urdf, &ResolveOptions::default()).unwrap();
    let name = urdf.display().to_string();
    let note = urdf_resolve::ensure_spoon_mount(&mut r.robot, &name).unwrap();
    let m = robot::urdf::from_robot(&r.robot, &name, Some(&r.base_dir)).unwrap();
    (m, note)
}

#[test]
fn stl_mesh_becomes_a_hull_with_the_scaled_extents() {
    let d = scratch("hull");
    std::fs::write(
        d.join("block.stl"),
        box_stl([-0.02, -0.03, -0.01], [0.02, 0.03, 0.01]),
    )
    .unwrap();
    let u = d.join("robot.urdf");
    std::fs::write(
        &u,
        with_probe(&bundled_urdf(), "block.stl", "2 1 0.5", [0.0; 3]),
    )
    .unwrap();
    let (model, note) = load(&u);
    assert!(note.is_none(), "the copy has the mount: {note:?}");
    let link = &model.links()[model.link_index("probe").unwrap()];
    let s = &link.collisions[0];
    let piece = Piece::from_robot_shape(&s.kind, &s.origin).unwrap();
    let Piece::Hull { hull, .. } = &piece else {
        panic!("not a hull: {piece:?}");
    };
    // box 0.04 x 0.06 x 0.02 m times scale (2, 1, 0.5): 0.08 x 0.06 x 0.01 m
    let (lo, hi) = hull.aabb();
    let want_lo = [-0.04, -0.03, -0.005];
    let want_hi = [0.04, 0.03, 0.005];
    for k in 0..3 {
        assert!((lo[k] - want_lo[k]).abs() < 1e-7, "{lo:?}");
        assert!((hi[k] - want_hi[k]).abs() < 1e-7, "{hi:?}");
    }
    assert!((hull.volume() - 0.08 * 0.06 * 0.01).abs() < 1e-9);
    assert!((hull.thickness() - 0.01).abs() < 1e-7);
    assert!(
        (hull.radius() - (0.04f64.powi(2) + 0.03f64.powi(2) + 0.005f64.powi(2)).sqrt()).abs()
            < 1e-7
    );
    assert_eq!(hull.points().len(), 8);
}

#[test]
fn mesh_errors_name_the_file() {
    let d = scratch("errors");
    // a flat square: no volume
    let flat = "solid flat\n\
        facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 1 1 0\n endloop\nendfacet\n\
        facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 1 0\n  vertex 0 1 0\n endloop\nendfacet\n\
        endsolid flat\n";
    std::fs::write(d.join("flat.stl"), flat).unwrap();
    let e = ConvexHull::from_mesh_file(&d.join("flat.stl"), [1.0; 3]).unwrap_err();
    assert!(e.contains("flat.stl") && e.contains("volume"), "{e}");
    // an unresolved package:// reference (the plain model keeps it as written)
    let kind = robot::ShapeKind::Mesh {
        path: PathBuf::from("package://pepper_meshes/meshes/1.0/LWristYaw.dae"),
        scale: nalgebra::Vector3::new(1.0, 1.0, 1.0),
    };
    let e = Piece::from_robot_shape(&kind, &nalgebra::Isometry3::identity()).unwrap_err();
    assert!(e.contains("LWristYaw.dae"), "{e}");
    // the scene refuses such a model, naming the link and the file
    let d2 = scratch("errors-scene");
    let u = d2.join("robot.urdf");
    std::fs::write(
        &u,
        with_probe(&bundled_urdf(), "/nonexistent/probe.stl", "1 1 1", [0.0; 3]),
    )
    .unwrap();
    let model = RobotModel::from_urdf_file(&u).unwrap();
    let path = repo().join("scenes/rice-serving.toml");
    let cfg = SceneConfig::from_file(&path).unwrap();
    let e = RiceScene::from_config_with_robot(cfg, &path, Some(model))
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("link `probe`") && e.contains("/nonexistent/probe.stl"),
        "{e}"
    );
}

#[test]
fn a_urdf_without_the_mount_gets_the_bundled_one() {
    let bundled = RobotModel::from_urdf_file(repo().join("assets/pepper/pepper.urdf")).unwrap();
    // the constants are the bundled URDF's joints
    let j = bundled.parent_joint(SPOON_MOUNT).unwrap();
    assert_eq!(j.parent, urdf_resolve::MOUNT_PARENT);
    assert_eq!(j.name, urdf_resolve::MOUNT_JOINT);
    let d = scratch("mount");
    let u = d.join("nomount.urdf");
    std::fs::write(&u, without_mount(&bundled_urdf())).unwrap();
    assert!(RobotModel::from_urdf_file(&u)
        .unwrap()
        .link_index(SPOON_MOUNT)
        .is_none());
    let (model, note) = load(&u);
    let note = note.expect("a note");
    assert!(
        note.contains("nomount.urdf") && note.contains("spoon_mount") && note.contains("l_wrist"),
        "{note}"
    );
    // the frames sit where the bundled URDF puts them, at the stand posture
    let q = stand_posture();
    let a = bundled.fk(&q).unwrap();
    let b = model.fk(&q).unwrap();
    for link in [SPOON_MOUNT, SPOON_BOWL] {
        let (pa, pb) = (a.get(link).unwrap(), b.get(link).unwrap());
        assert!(
            (pa.translation.vector - pb.translation.vector).norm() < 1e-12,
            "{link}"
        );
        assert!(pa.rotation.angle_to(&pb.rotation) < 1e-12, "{link}");
    }
    // neither frame nor wrist: an error naming the URDF and the links
    let bare = scratch("bare").join("bare.urdf");
    std::fs::write(&bare, r#"<robot name="arm"><link name="base"/></robot>"#).unwrap();
    let mut r = resolve_urdf_file(&bare, &ResolveOptions::default()).unwrap();
    let e = urdf_resolve::ensure_spoon_mount(&mut r.robot, &bare.display().to_string())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bare.urdf") && e.contains("spoon_mount") && e.contains("l_wrist"),
        "{e}"
    );
}

#[test]
fn the_rollout_simulates_the_mesh_link() {
    let d = scratch("rollout");
    // a 4 x 4 x 4 cm block, squashed to 2 cm high by the scale, centred 1 cm
    // below the table top (z 0.58 m) at a corner away from the bowls: it
    // penetrates the table by 1 cm for the whole rollout
    std::fs::write(
        d.join("block.stl"),
        box_stl([-0.02, -0.02, -0.02], [0.02, 0.02, 0.02]),
    )
    .unwrap();
    let u = d.join("robot.urdf");
    std::fs::write(
        &u,
        with_probe(
            &without_mount(&bundled_urdf()),
            "block.stl",
            "1 1 0.5",
            [0.62, -0.32, 0.58],
        ),
    )
    .unwrap();
    let (model, _) = load(&u);
    let path = repo().join("scenes/rice-serving.toml");
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    cfg.particles.count = 200;
    let scene = RiceScene::from_config_with_robot(cfg, &path, Some(model)).unwrap();
    let used = scene.robot_model().unwrap();
    assert!(used.link_index("probe").is_some());
    assert!(used.source_name().ends_with("robot.urdf"));
    // the first second of the demo
    let demo = scene.demo().unwrap();
    let n = demo
        .times()
        .iter()
        .take_while(|&&t| t <= demo.times()[0] + 1.0)
        .count();
    let short = psps::Trajectory::from_columns(
        demo.times()[..n].to_vec(),
        demo.names().to_vec(),
        demo.channels().iter().map(|c| c[..n].to_vec()).collect(),
        "demo head",
    )
    .unwrap();
    let settled = scene.settle(0);
    let rec = rollout(
        &settled,
        &short,
        &RolloutOptions {
            settle: false,
            ..Default::default()
        },
    )
    .unwrap();
    eprintln!(
        "{} waypoints, {:.2} s simulated in {:.2} s; settle {:?}; contacts {:?}",
        n, rec.sim_time_s, rec.wall_time_s, settled.report, rec.contacts
    );
    let c = rec
        .contacts
        .iter()
        .find(|c| c.robot_part == "probe" && c.other == "table")
        .unwrap_or_else(|| panic!("no probe/table contact: {:?}", rec.contacts));
    assert!(
        (c.max_penetration_m - 0.01).abs() < 1e-4,
        "penetration {} m",
        c.max_penetration_m
    );
    assert_eq!(c.episodes, 1);

    // the hull is drawn: a Mesh3D of its 8 corners under the part's entity
    #[cfg(feature = "rerun")]
    {
        use rerun::external::re_log_encoding::DecoderApp;
        use rerun::log::{Chunk, LogMsg};
        let file = d.join("probe.rrd");
        let rr = rerun::RecordingStreamBuilder::new("psps_sim_test")
            .enabled(true)
            .recording_id("t")
            .save(&file)
            .unwrap();
        let opts = RolloutOptions {
            settle: false,
            ..Default::default()
        };
        let mut observer = psps_sim::rerun_log::RerunObserver::new(Some(&rr));
        psps_sim::rice::rollout_observed(&settled, &short, &opts, &mut observer).unwrap();
        assert_eq!(observer.errors(), 0);
        drop(observer);
        drop(rr);
        let reader = std::io::BufReader::new(std::fs::File::open(&file).unwrap());
        let mut corners = Vec::new();
        for msg in DecoderApp::decode_eager(reader).unwrap() {
            if let LogMsg::ArrowMsg(_, m) = msg.unwrap() {
                let c = Chunk::from_arrow_msg(&m).unwrap();
                if c.entity_path().to_string() == "/attempt/0/robot/probe/hulls" {
                    for s in c.iter_slices::<[f32; 3]>(
                        rerun::Mesh3D::descriptor_vertex_positions().component,
                    ) {
                        corners.extend(s.iter().copied());
                    }
                }
            }
        }
        assert_eq!(corners.len(), 8, "{corners:?}");
        // posed in the part's frame: the scaled block, 4 x 4 x 2 cm
        for v in &corners {
            assert!(
                (v[0].abs() - 0.02).abs() < 1e-6 && (v[2].abs() - 0.01).abs() < 1e-6,
                "{v:?}"
            );
        }
    }
}

/// The cube [0, 1]^3 (in the file's units) as OBJ text.
fn unit_cube_obj() -> String {
    let mut t = String::new();
    for i in 0..8 {
        t += &format!("v {} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1);
    }
    for f in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        t += &format!(
            "f {} {} {}\nf {} {} {}\n",
            f[0], f[1], f[2], f[0], f[2], f[3]
        );
    }
    t
}

/// The same cube as COLLADA with `<unit meter>` and a node transform:
/// mesh-loader applies both, so the hull comes out in metres where the
/// node puts it (the official Pepper meshes are Collada).
fn unit_cube_dae(unit_m: f64, translate: [f64; 3]) -> String {
    let mut pos = String::new();
    for i in 0..8 {
        pos += &format!("{} {} {} ", i & 1, (i >> 1) & 1, (i >> 2) & 1);
    }
    let mut idx = String::new();
    for f in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        idx += &format!("{} {} {} {} {} {} ", f[0], f[1], f[2], f[0], f[2], f[3]);
    }
    let [x, y, z] = translate;
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter="{unit_m}"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="cube-mesh" name="cube">
      <mesh>
        <source id="cube-pos">
          <float_array id="cube-pos-array" count="24">{pos}</float_array>
          <technique_common>
            <accessor source="#cube-pos-array" count="8" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
        <triangles count="12">
          <input semantic="VERTEX" source="#cube-vtx" offset="0"/>
          <p>{idx}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="cube" name="cube">
        <matrix>1 0 0 {x} 0 1 0 {y} 0 0 1 {z} 0 0 0 1</matrix>
        <instance_geometry url="#cube-mesh"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##
    )
}

#[test]
fn obj_and_collada_meshes_become_hulls_in_metres() {
    let d = scratch("formats");
    let obj = d.join("cube.obj");
    std::fs::write(&obj, unit_cube_obj()).unwrap();
    let h = ConvexHull::from_mesh_file(&obj, [0.02, 0.03, 0.04]).unwrap();
    let (lo, hi) = h.aabb();
    for k in 0..3 {
        assert!(lo[k].abs() < 1e-7, "{lo:?}");
        assert!((hi[k] - [0.02, 0.03, 0.04][k]).abs() < 1e-7, "{hi:?}");
    }
    assert!((h.volume() - 0.02 * 0.03 * 0.04).abs() < 1e-10);
    // Millimetres, and a node placing the cube at (10, 20, 30) mm. mesh-loader
    // 0.1.13 scales the vertices by the unit but takes the node's
    // translation as metres: the cube is 1 mm wide, at (10, 20, 30) m. This
    // test pins that behaviour (it fails when the loader is fixed), and the
    // resolver warns about such files.
    let dae = d.join("cube.dae");
    std::fs::write(&dae, unit_cube_dae(0.001, [10.0, 20.0, 30.0])).unwrap();
    let h = ConvexHull::from_mesh_file(&dae, [1.0; 3]).unwrap();
    let (lo, hi) = h.aabb();
    for k in 0..3 {
        let at = [10.0, 20.0, 30.0][k];
        assert!((lo[k] - at).abs() < 1e-5, "{lo:?} {hi:?}");
        assert!((hi[k] - lo[k] - 0.001).abs() < 1e-5, "{lo:?} {hi:?}");
    }
    let w = urdf_resolve::collada_unit_warning(&dae).expect("a warning");
    assert!(w.contains("cube.dae") && w.contains("STL"), "{w}");
    let u = d.join("robot.urdf");
    std::fs::write(
        &u,
        with_probe(&bundled_urdf(), "cube.dae", "1 1 1", [0.0; 3]),
    )
    .unwrap();
    let r = resolve_urdf_file(&u, &ResolveOptions::default()).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|x| x.contains("`probe`") && x.contains("cube.dae")),
        "{:?}",
        r.warnings
    );
    // in metres, or without a translation, the file is taken as written
    let plain = d.join("plain.dae");
    std::fs::write(&plain, unit_cube_dae(1.0, [0.1, 0.0, 0.0])).unwrap();
    assert!(urdf_resolve::collada_unit_warning(&plain).is_none());
    let h = ConvexHull::from_mesh_file(&plain, [1.0; 3]).unwrap();
    assert!((h.aabb().0[0] - 0.1).abs() < 1e-6 && (h.aabb().1[0] - 1.1).abs() < 1e-6);
    let mm_here = d.join("mm.dae");
    std::fs::write(&mm_here, unit_cube_dae(0.001, [0.0; 3])).unwrap();
    assert!(urdf_resolve::collada_unit_warning(&mm_here).is_none());
    let h = ConvexHull::from_mesh_file(&mm_here, [1.0; 3]).unwrap();
    assert!(
        (h.aabb().1[2] - 0.001).abs() < 1e-7,
        "mm vertices become metres"
    );
}
