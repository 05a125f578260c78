//! The rollout's observer hook.

use std::path::{Path, PathBuf};

use psps_sim::rice::{
    rollout_spoon_path, rollout_spoon_path_observed, RegionMasses, RiceScene, RolloutFrame,
    RolloutObserver, RolloutOptions, RolloutStart, SceneConfig, SpoonPath,
};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

#[derive(Default)]
struct Counting {
    starts: usize,
    parts: usize,
    frames: Vec<f64>,
    grains_seen: Vec<usize>,
    target_g: Vec<f64>,
    finished: Option<f64>,
}

impl RolloutObserver for Counting {
    fn start(&mut self, s: &RolloutStart<'_>) {
        self.starts += 1;
        self.parts = s.parts.len();
        assert_eq!(s.parts[s.spoon_index].name, "spoon");
    }
    fn frame(&mut self, f: &RolloutFrame<'_>) {
        self.frames.push(f.t);
        let (pos, reg) = f.live_grains();
        assert_eq!(pos.len(), reg.len());
        assert_eq!(f.poses.len(), self.parts);
        self.grains_seen.push(pos.len());
        self.target_g.push(f.masses.target_g);
    }
    fn finish(&mut self, sim_time_s: f64, _masses: &RegionMasses) {
        self.finished = Some(sim_time_s);
    }
}

#[test]
fn observer_sees_every_sample_and_changes_no_bit() {
    let path = scene_path();
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    cfg.particles.count = 400;
    cfg.settle.cap_time = 1.0;
    let scene = RiceScene::spoon_only(cfg, &path).unwrap();
    let settled = scene.settle(3);
    let spath = SpoonPath::scoop_and_dump(&settled);
    let opts = RolloutOptions::default();
    let plain = rollout_spoon_path(&settled, &spath, &opts).unwrap();
    let mut obs = Counting::default();
    let seen = rollout_spoon_path_observed(&settled, &spath, &opts, &mut obs).unwrap();
    let bits = |r: &psps_sim::rice::RolloutRecord| -> Vec<u32> {
        r.final_positions
            .iter()
            .flat_map(|p| p.iter().map(|x| x.to_bits()))
            .collect()
    };
    assert_eq!(bits(&plain), bits(&seen), "an observer changed the rollout");
    assert_eq!(plain.samples.masses, seen.samples.masses);
    assert_eq!(obs.starts, 1);
    assert_eq!(obs.parts, 1, "the spoon alone");
    assert_eq!(obs.frames, seen.samples.t, "one frame per record sample");
    let targets: Vec<f64> = seen.samples.masses.iter().map(|m| m.target_g).collect();
    assert_eq!(obs.target_g, targets);
    assert_eq!(obs.finished, Some(seen.sim_time_s));
    // lost grains are left out of a frame
    assert!(obs
        .grains_seen
        .iter()
        .all(|&n| n <= 400 && n + seen.lost_particles >= 400));
}
