//! A rollout logged to an .rrd file decodes back with the static scene, the
//! spoon's pose, the grains and the mass timelines, one row per recorded
//! frame, under `attempt/<label>/...` (two attempts share the file).
#![cfg(feature = "rerun")]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use psps_sim::rice::{RiceScene, RolloutOptions, SceneConfig, SpoonPath};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{Capsules3D, Points3D, Scalars};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

fn chunks(path: &Path) -> Vec<Chunk> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut out = Vec::new();
    for msg in DecoderApp::decode_eager(file).unwrap() {
        if let LogMsg::ArrowMsg(_, arrow_msg) = msg.unwrap() {
            out.push(Chunk::from_arrow_msg(&arrow_msg).unwrap());
        }
    }
    out
}

/// A frame of capsules: its sim time, their starts and rotations (x, y, z, w).
type CapsuleFrame = (i64, Vec<[f32; 3]>, Vec<[f32; 4]>);

#[test]
fn rollout_rrd_decodes_with_entities_and_rows() {
    let path = scene_path();
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    cfg.particles.count = 400;
    cfg.settle.cap_time = 1.0;
    let scene = RiceScene::spoon_only(cfg, &path).unwrap();
    let settled = scene.settle(1);
    let spath = SpoonPath::scoop_and_dump(&settled);
    let file = std::env::temp_dir().join(format!("rice_rerun_{}.rrd", std::process::id()));
    let rec = rerun::RecordingStreamBuilder::new("psps_sim_test")
        .enabled(true)
        .recording_id("t")
        .save(&file)
        .unwrap();
    let mut records = Vec::new();
    for label in ["a1", "a2"] {
        let opts = RolloutOptions {
            attempt: label.into(),
            ..Default::default()
        };
        let mut observer = psps_sim::rerun_log::RerunObserver::new(Some(&rec));
        records.push(
            psps_sim::rice::rollout_spoon_path_observed(&settled, &spath, &opts, &mut observer)
                .unwrap(),
        );
        assert_eq!(observer.errors(), 0);
    }
    drop(rec);
    let chunks = chunks(&file);
    let mut rows: BTreeMap<String, usize> = BTreeMap::new();
    let mut point_rows = 0;
    let mut first_frame: Option<CapsuleFrame> = None;
    let mut target_vals = Vec::new();
    let clear = rerun::Clear::descriptor_is_recursive().component;
    let mut entities = std::collections::BTreeSet::new();
    for c in &chunks {
        entities.insert(c.entity_path().to_string());
        // the frames' rows: not the static styles, not the clears at the end
        let frame = !c.is_static() && !c.components_identifiers().any(|k| k == clear);
        if frame {
            *rows.entry(c.entity_path().to_string()).or_default() += c.num_rows();
        }
        if c.entity_path() == &"attempt/a1/particles".into() {
            // the bundled rice: clumps, drawn as capsules (their start, their axis +Z turned
            // onto the clump's), no points
            assert_eq!(
                c.iter_slices::<[f32; 3]>(Points3D::descriptor_positions().component)
                    .count(),
                0
            );
            let quats: Vec<usize> = c
                .iter_slices::<[f32; 4]>(Capsules3D::descriptor_quaternions().component)
                .map(|s| s.len())
                .collect();
            let times: Vec<i64> = c
                .iter_component_indices(
                    "sim_time".into(),
                    Capsules3D::descriptor_translations().component,
                )
                .map(|(t, _)| t.as_i64())
                .collect();
            let rots: Vec<Vec<[f32; 4]>> = c
                .iter_slices::<[f32; 4]>(Capsules3D::descriptor_quaternions().component)
                .map(|s| s.to_vec())
                .collect();
            for (k, s) in c
                .iter_slices::<[f32; 3]>(Capsules3D::descriptor_translations().component)
                .enumerate()
            {
                assert!(!s.is_empty() && s.len() <= 400);
                assert_eq!(quats.get(k), Some(&s.len()), "a rotation per capsule");
                point_rows += 1;
                if first_frame
                    .as_ref()
                    .is_none_or(|f: &(i64, _, _)| times[k] < f.0)
                {
                    first_frame = Some((times[k], s.to_vec(), rots[k].clone()));
                }
            }
            for s in c.iter_slices::<f32>(Capsules3D::descriptor_lengths().component) {
                // three balls of r in a row: 4 r between the outer centres
                assert!(s.iter().all(|l| (l - 4.0 * 0.00312).abs() < 1e-7), "{s:?}");
            }
        }
        if frame && c.entity_path() == &"attempt/a1/mass_g/target".into() {
            assert!(c.timelines().contains_key(&"sim_time".into()));
            for v in c.iter_slices::<f64>(Scalars::descriptor_scalars().component) {
                target_vals.push(v[0]);
            }
        }
    }
    eprintln!("{rows:?}");
    for e in [
        "/world/table",
        "/world/source",
        "/world/target",
        "/world/source/cylinders",
    ] {
        assert!(entities.contains(e), "missing {e}");
    }
    let n = records[0].samples.t.len();
    assert!(n > 100);
    for a in ["a1", "a2"] {
        for e in [
            "particles",
            "mass_g/target",
            "mass_g/spoon",
            "mass_g/scale_target",
        ] {
            let k = format!("/attempt/{a}/{e}");
            assert_eq!(rows.get(&k).copied(), Some(n), "{k}");
        }
        // the spoon's Transform3D per frame plus its shape at the start
        let k = format!("/attempt/{a}/robot/spoon");
        assert_eq!(rows.get(&k).copied(), Some(n + 1), "{k}");
        assert!(entities.contains(&format!("/attempt/{a}/spoon_path")));
    }
    assert_eq!(point_rows, n);
    // The first frame's capsules are the settled clumps (asleep before the spoon reaches them):
    // each capsule's middle, its start plus half its length along its rotated +Z, is the clump's
    // centre.
    let (_, starts, rots) = first_frame.expect("capsules");
    let centres = settled.grain_positions();
    assert_eq!(starts.len(), centres.len());
    let l = 4.0 * 0.00312f32;
    for ((s, q), c) in starts.iter().zip(&rots).zip(&centres) {
        let q = rapier3d::na::UnitQuaternion::from_quaternion(rapier3d::na::Quaternion::new(
            q[3], q[0], q[1], q[2],
        ));
        let z = q * rapier3d::na::Vector3::z();
        for k in 0..3 {
            let mid = s[k] + 0.5 * l * z[k];
            assert!((mid as f64 - c[k]).abs() < 1e-5, "{mid} vs {}", c[k]);
        }
    }
    let logged: Vec<f64> = records[0]
        .samples
        .masses
        .iter()
        .map(|m| m.target_g)
        .collect();
    assert_eq!(target_vals, logged);
    std::fs::remove_file(&file).ok();
}
