//! The rollout's observer hook, and (later slices) the granular contact laws,
//! piles and calibration tests.

use std::path::{Path, PathBuf};

use psps_sim::rice::{
    rollout_spoon_path, rollout_spoon_path_observed, RegionMasses, RiceScene, RolloutFrame,
    RolloutObserver, RolloutOptions, RolloutStart, SceneConfig, SpoonPath,
};

fn scene_path() -> PathBuf {
    // spheres: the rolling-resistance law is for balls (a clump resists rolling by its shape)
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-spheres.toml")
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

/// The rice preset with the rolling-resistance law at `mu` instead of the
/// angular damping.
fn rolling_rice(mu: Option<f64>) -> RiceScene {
    let path = scene_path();
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    cfg.food = "rice".into();
    let f = cfg.food_presets.get_mut("rice").unwrap();
    if let Some(mu) = mu {
        f.rolling_friction = Some(mu);
        f.angular_damping = 0.0;
    }
    RiceScene::spoon_only(cfg, &path).unwrap()
}

#[test]
fn rolling_law_needs_zero_angular_damping_and_names_the_field() {
    let path = scene_path();
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "angular_damping = 4.0\n",
        "angular_damping = 4.0\nrolling_friction = 0.2\n",
    );
    let e = SceneConfig::from_toml_str(&text, Path::new("x/scene.toml")).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("food_presets.rice.angular_damping") && m.contains("rolling_friction"),
        "{m}"
    );
    let text = text.replace("angular_damping = 4.0\n", "angular_damping = 0.0\n");
    let cfg = SceneConfig::from_toml_str(&text, Path::new("x/scene.toml")).unwrap();
    assert_eq!(cfg.food_presets["rice"].rolling_friction, Some(0.2));
    let bad = text.replace("rolling_friction = 0.2", "rolling_friction = -1");
    let m = SceneConfig::from_toml_str(&bad, Path::new("x/scene.toml"))
        .unwrap_err()
        .to_string();
    assert!(m.contains("food_presets.rice.rolling_friction"), "{m}");
}

#[test]
fn rain_pile_pours_every_grain_same_bits_and_reports_its_fill() {
    let path = scene_path();
    let mut cfg = SceneConfig::from_file(&path).unwrap();
    let grid = RiceScene::spoon_only(cfg.clone(), &path).unwrap().settle(0);
    cfg.particles.pour = psps_sim::rice::config::Pour::Rain;
    let rain_scene = RiceScene::spoon_only(cfg, &path).unwrap();
    let rain = rain_scene.settle(0);
    let again = rain_scene.settle(0);
    let (g, r) = (
        grid.report.fill_fraction.unwrap(),
        rain.report.fill_fraction.unwrap(),
    );
    eprintln!(
        "fill fraction: grid {g:.3}, rain {r:.3}; rain {:?}",
        rain.report
    );
    assert_eq!(rain.report.particles, 1500, "every grain poured");
    assert!(rain.report.settled, "the rain pile comes to rest");
    // rapier's soft contacts let a deep pile overlap: both read above the
    // 0.64 of random close packing (measured 0.83 grid, 0.86 rain), see notes/physics.md
    assert!(
        g > 0.3 && g < 1.0 && r > 0.3 && r < 1.0,
        "fill fractions {g}, {r}"
    );
    let bits = |s: &psps_sim::rice::SettledScene| -> Vec<u64> {
        s.grain_positions()
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect()
    };
    assert_eq!(bits(&rain), bits(&again), "same seed, same bits");
}

/// The angle of repose of a small funnel pour (600 grains, seed 1; the full
/// pour is `psps calibrate`): the shipped rice preset (angular damping) and
/// the rice preset with the rolling-resistance law instead both land inside
/// the cited band.
#[test]
fn rice_angle_of_repose_stays_in_its_cited_band() {
    use psps_sim::rice::calibrate::{angle_of_repose, repose_target, ReposeOptions};
    let opts = ReposeOptions {
        grains: 600,
        seed: 1,
        ..ReposeOptions::default()
    };
    let band = repose_target("rice").unwrap();
    for (label, mu) in [("angular damping", None), ("rolling law", Some(RICE_MU))] {
        let scene = rolling_rice(mu);
        let food = scene.config().food().clone();
        let a = angle_of_repose(&scene, &food, &opts);
        eprintln!(
            "{label}: {:?} deg, cone {:.1}, {} on plate, {:.1} s wall",
            a.angle_deg, a.cone_angle_deg, a.on_plate, a.wall_time_s
        );
        let angle = a.angle_deg.expect("a heap forms");
        assert!(
            band.contains(angle),
            "{label}: {angle} deg outside {band:?}"
        );
        assert_eq!(a.poured, 600);
        assert!(
            a.on_plate > 100 && a.on_plate < 600,
            "{} on the plate",
            a.on_plate
        );
    }
}

/// The rolling coefficient the test holds the rice preset to.
const RICE_MU: f64 = 0.3;

/// The spoon test on the shipped rice preset: a level spoon heaped by a
/// pour keeps more than it holds struck level, keeps it while held still,
/// and the heap slides off at a tilt between 0 and 90 deg, before half has
/// gone; same seed, same bits.
#[test]
fn spoon_test_heaps_holds_and_slides() {
    use psps_sim::rice::calibrate::{spoon_test, SpoonOptions};
    let scene = rolling_rice(None);
    let food = scene.config().food().clone();
    let opts = SpoonOptions::default();
    let t = spoon_test(&scene, &food, &opts);
    eprintln!(
        "held {:.2} g ({:.2} level) of {} poured, slide {:?} deg, half {:?} deg, {:.2} s wall",
        t.held_g, t.level_g, t.poured, t.slide_angle_deg, t.half_gone_angle_deg, t.wall_time_s
    );
    assert!(t.settled, "the heaped spoon comes to rest while held");
    assert!(t.held < t.poured, "the excess fell off");
    assert!(
        t.level_g > 0.0 && t.held_g > 1.2 * t.level_g,
        "a heap: {t:?}"
    );
    let (slide, half) = (t.slide_angle_deg.unwrap(), t.half_gone_angle_deg.unwrap());
    assert!(
        slide > 1.0 && slide <= half && half < 90.0,
        "{slide} {half}"
    );
    // the mass on the bowl before the tilt is the mass held
    assert_eq!(t.tilt_curve[0], (0.0, t.held_g));
    let again = spoon_test(&scene, &food, &opts);
    assert_eq!(
        (again.held, again.slide_angle_deg, again.tilt_curve.clone()),
        (t.held, t.slide_angle_deg, t.tilt_curve.clone()),
        "same seed, same bits"
    );
    let bits = |g: &[[f64; 4]]| -> Vec<u64> { g.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&again.grains), bits(&t.grains));
}
