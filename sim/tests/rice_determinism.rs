//! Same settled pile, same path, same seed: bit-identical final positions,
//! masses and departures, run after run and on another thread (rapier's
//! enhanced determinism, serial pipeline). A different perturbation seed
//! gives a different result.

use std::path::{Path, PathBuf};

use psps_sim::rice::{
    rollout_spoon_path, RiceScene, RolloutOptions, RolloutRecord, SceneConfig, SpoonPath,
};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

fn bits(r: &RolloutRecord) -> Vec<u32> {
    r.final_positions
        .iter()
        .flat_map(|p| p.iter().map(|x| x.to_bits()))
        .collect()
}

fn same(a: &RolloutRecord, b: &RolloutRecord) {
    assert_eq!(bits(a), bits(b), "final positions differ");
    assert_eq!(a.final_state.counts, b.final_state.counts);
    assert_eq!(a.final_state.masses, b.final_state.masses);
    assert_eq!(
        a.final_state.scale_target_g.to_bits(),
        b.final_state.scale_target_g.to_bits()
    );
    assert_eq!(a.samples.masses, b.samples.masses);
    assert_eq!(a.departures.len(), b.departures.len());
    for (x, y) in a.departures.iter().zip(&b.departures) {
        assert_eq!((x.t.to_bits(), x.particle), (y.t.to_bits(), y.particle));
    }
}

#[test]
fn same_seed_same_bits_across_runs_and_threads() {
    let path = scene_path();
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    cfg.settle.cap_time = 1.5;
    // the bundled rice (clumps, a rain pile), fewer of them: 700 keep the test under a minute
    cfg.particles.fill_mass_g = None;
    cfg.particles.count = 700;
    let scene = RiceScene::spoon_only(cfg, &path).unwrap();
    let s1 = scene.settle(11);
    let s2 = scene.settle(11);
    assert_eq!(
        s1.grain_positions()
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        s2.grain_positions()
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        "settling is not deterministic"
    );
    let spath = SpoonPath::scoop_and_dump(&s1);
    let opts = RolloutOptions {
        perturb_seed: Some(5),
        ..Default::default()
    };
    let a = rollout_spoon_path(&s1, &spath, &opts).unwrap();
    let b = rollout_spoon_path(&s2, &spath, &opts).unwrap();
    same(&a, &b);
    let c = std::thread::scope(|sc| {
        sc.spawn(|| rollout_spoon_path(&s1, &spath, &opts).unwrap())
            .join()
            .unwrap()
    });
    same(&a, &c);
    let d = rollout_spoon_path(
        &s1,
        &spath,
        &RolloutOptions {
            perturb_seed: Some(6),
            ..Default::default()
        },
    )
    .unwrap();
    assert_ne!(bits(&a), bits(&d), "the perturbation seed changed nothing");
    eprintln!(
        "seed 5: target {:.2} g, seed 6: target {:.2} g",
        a.final_state.masses.target_g, d.final_state.masses.target_g
    );
}
