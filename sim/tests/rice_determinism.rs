//! Same settled pile, same path, same seed: bit-identical final positions,
//! masses and departures, run after run and on another thread (rapier's
//! enhanced determinism, serial pipeline). A pile seed is the pile poured
//! from that seed (the default `settle.seeds = "pour"`); a different seed
//! gives a different result.

use std::path::{Path, PathBuf};

use psps_sim::rice::{
    rollout_spoon_path, PileSeeds, RiceScene, RolloutOptions, RolloutRecord, SceneConfig,
    SettledScene, SpoonPath,
};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

/// The bundled rice (clumps, a rain pile), `count` of them, a short settle cap.
fn small(count: usize) -> (SceneConfig, PathBuf) {
    let path = scene_path();
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    cfg.settle.cap_time = 1.5;
    cfg.particles.fill_mass_g = None;
    cfg.particles.count = count;
    (cfg, path)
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
    // 700 keep the test under a minute
    let (cfg, path) = small(700);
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
    // pile 5 is the pile poured from seed 5, not pile 11 disturbed
    let p5 = scene.settle(5);
    let e = rollout_spoon_path(&p5, &spath, &RolloutOptions::default()).unwrap();
    same(&a, &e);
    assert_eq!(
        (a.pile_seed, a.perturb_seed),
        (5, None),
        "the record names pile 5"
    );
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
    assert_ne!(bits(&a), bits(&d), "the pile seed changed nothing");
    eprintln!(
        "seed 5: target {:.2} g, seed 6: target {:.2} g",
        a.final_state.masses.target_g, d.final_state.masses.target_g
    );
}

/// `settle.seeds = "perturb"` (the sphere scene's): pile K is pile 0
/// jittered by draws from K and re-settled, the same bits every time, and
/// not pile K poured.
#[test]
fn a_perturbed_pile_is_its_seed_s_own_and_repeatable() {
    let (mut cfg, path) = small(500);
    let poured = RiceScene::spoon_only(cfg.clone(), &path).unwrap().settle(0);
    cfg.settle.seeds = PileSeeds::Perturb;
    let scene = RiceScene::spoon_only(cfg, &path).unwrap();
    let s = scene.settle(0);
    let spath = SpoonPath::scoop_and_dump(&s);
    let seeded = |s: &SettledScene, k| {
        let o = RolloutOptions {
            perturb_seed: Some(k),
            ..Default::default()
        };
        rollout_spoon_path(s, &spath, &o).unwrap()
    };
    let a = seeded(&s, 3);
    same(&a, &seeded(&s, 3));
    assert_eq!((a.pile_seed, a.perturb_seed), (0, Some(3)));
    assert_ne!(bits(&a), bits(&seeded(&poured, 3)), "perturb poured pile 3");
}
