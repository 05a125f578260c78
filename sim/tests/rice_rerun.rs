//! A rollout logged to an .rrd file decodes back with the static scene, the
//! spoon's pose, the grains and the mass timelines, one row per recorded
//! frame, under `attempt/<label>/...` (two attempts share the file).
#![cfg(feature = "rerun")]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use psps_sim::rice::{RiceScene, RolloutOptions, SceneConfig, SpoonPath};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{Points3D, Scalars};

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
            for s in c.iter_slices::<[f32; 3]>(Points3D::descriptor_positions().component) {
                assert!(!s.is_empty() && s.len() <= 400);
                point_rows += 1;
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
    let logged: Vec<f64> = records[0]
        .samples
        .masses
        .iter()
        .map(|m| m.target_g)
        .collect();
    assert_eq!(target_vals, logged);
    std::fs::remove_file(&file).ok();
}
