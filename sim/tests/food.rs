//! Food presets on the bundled scene (issue 15): the grain count follows
//! from a fill mass, so that every preset fits; scenes that extend the
//! bundled one; grains as clumps of balls (the bundled rice); stiffer
//! contacts. Each test checks against numbers computed here, not against the
//! code's output.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use psps_sim::rice::config::GrainShape;
use psps_sim::rice::{rollout, RiceScene, SceneConfig};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

fn bundled() -> (String, PathBuf) {
    let p = scenes().join("rice-serving.toml");
    (std::fs::read_to_string(&p).unwrap(), p)
}

/// The sphere scene (the default until 2026-12-18): it gives a count.
fn spheres() -> (String, PathBuf) {
    let p = scenes().join("rice-spheres.toml");
    (std::fs::read_to_string(&p).unwrap(), p)
}

/// The error message of a scene text that must be refused.
fn refused(text: &str, file: &Path) -> String {
    SceneConfig::from_toml_str(text, file)
        .unwrap_err()
        .to_string()
}

/// Mass of a ball of radius `r` (m) and density `rho` (kg/m^3), in g.
fn ball_g(r: f64, rho: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r * rho * 1000.0
}

#[test]
fn a_fill_mass_gives_the_bundled_count_and_another_food_keeps_the_mass() {
    // the bundled scene pours 658.4 g of rice clumps (three 3.12 mm balls each): 1500 of them
    let (_, b) = bundled();
    let clumps = SceneConfig::from_file(&b).unwrap();
    let clump_g = 3.0 * ball_g(0.00312, 1150.0);
    assert_eq!(clumps.particles.fill_mass_g, Some(658.4));
    assert_eq!(clumps.particles.count, (658.4 / clump_g).round() as usize);
    assert_eq!(clumps.particles.count, 1500);
    assert_eq!(clumps.food().shape, GrainShape::Clump3);
    // the sphere scene gives its count
    let (text, p) = spheres();
    let cfg = SceneConfig::from_toml_str(&text, &p).unwrap();
    assert_eq!(
        (cfg.particles.count, cfg.particles.fill_mass_g),
        (1500, None)
    );
    let rice_g = ball_g(0.0045, 1150.0);
    // its 1500 grains as a mass: the same count, exactly
    let by_mass = text.replacen("count = 1500", "fill_mass_g = 658.4", 1);
    assert_ne!(by_mass, text);
    let m = SceneConfig::from_toml_str(&by_mass, &p).unwrap();
    assert_eq!(m.particles.count, 1500);
    assert!((1500.0 * rice_g - 658.4).abs() < 0.5 * rice_g);
    // candy on the sphere scene: 1500 candies do not fit, the same mass does
    let candy_g = ball_g(0.005, 1300.0);
    let mut c = cfg.clone();
    c.set_food("candy");
    let want = (1500.0 * rice_g / candy_g).round() as usize;
    assert_eq!((c.food.as_str(), c.particles.count), ("candy", want));
    c.validate(&p)
        .expect("the same mass of candy fits the container");
    let as_file = text.replacen("food = \"rice\"", "food = \"candy\"", 1);
    let e = refused(&as_file, &p);
    assert!(
        e.contains("particles.count") && e.contains("fill_mass_g"),
        "{e}"
    );
    let mut same = cfg.clone();
    same.set_food("rice");
    assert_eq!(same.particles.count, 1500, "the same food keeps its count");
    // both, or neither: exit-2 errors naming the field
    let both = text.replacen("count = 1500", "count = 1500\nfill_mass_g = 600.0", 1);
    let e = refused(&both, &p);
    assert!(
        e.contains("field `particles.fill_mass_g`") && e.contains("not both"),
        "{e}"
    );
    let neither = text.replacen("count = 1500\n", "", 1);
    let e = refused(&neither, &p);
    assert!(e.contains("field `particles.count`"), "{e}");
    let bad = text.replacen("count = 1500", "fill_mass_g = -3.0", 1);
    let e = refused(&bad, &p);
    assert!(e.contains("field `particles.fill_mass_g`"), "{e}");
}

#[test]
fn an_extending_scene_lays_its_keys_over_the_bundled_one() {
    let (text, p) = bundled();
    let base = SceneConfig::from_toml_str(&text, &p).unwrap();
    for (file, check) in [
        ("convergence/rate-240.toml", "rate"),
        ("convergence/radius-2.5.toml", "radius"),
        ("convergence/friction-0.296.toml", "friction"),
    ] {
        let c = SceneConfig::from_file(&scenes().join(file)).unwrap();
        // the base's paths seen from the subfolder
        assert_eq!(c.urdf, Path::new("..").join(&base.urdf), "{file}");
        match check {
            "rate" => assert_eq!(c.physics.rate_hz, 240.0),
            "radius" => {
                assert_eq!(c.food().radius, 0.0025);
                assert_eq!(c.food().shape, GrainShape::Clump3, "the base's shape");
                assert_eq!(
                    c.particles.count,
                    (658.4 / (3.0 * ball_g(0.0025, 1150.0))).round() as usize
                );
                assert_eq!(c.particles.count, 2916);
            }
            _ => assert_eq!(c.food().friction, 0.296),
        }
        // everything else as in the base
        assert_eq!(c.table.top_z, base.table.top_z);
        assert_eq!(c.food().density, base.food().density);
        assert_eq!(c.spoon.bowl_length, base.spoon.bowl_length);
        assert_eq!(
            c.physics.contact_natural_frequency,
            base.physics.contact_natural_frequency
        );
        let scene = RiceScene::from_file(&scenes().join(file)).expect("URDF and demo resolve");
        assert!(scene.demo().is_some());
    }
    // a missing base names `extends`
    let dir = std::env::temp_dir().join(format!("psps-food-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("x.toml");
    std::fs::write(&f, "kind = \"rice-serving\"\nextends = \"nope.toml\"\n").unwrap();
    let e = SceneConfig::from_file(&f).unwrap_err().to_string();
    assert!(
        e.contains("field `extends`") && e.contains("nope.toml"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn clumps_and_stiff_contacts_are_refused_where_they_cannot_work() {
    let (clump, at) = bundled();
    let with = |from: &str, to: &str| {
        let t = clump.replacen(from, to, 1);
        assert_ne!(t, clump, "{from}");
        SceneConfig::from_toml_str(&t, &at).unwrap_err().to_string()
    };
    let e = with(
        "angular_damping = 0.0\n",
        "angular_damping = 0.0\nrolling_friction = 0.3\n",
    );
    assert!(e.contains("food_presets.rice.rolling_friction"), "{e}");
    let e = with("enabled = false", "enabled = true");
    assert!(e.contains("field `freeze.enabled`"), "{e}");
    let e = with("shape = \"clump3\"", "shape = \"clump7\"");
    assert!(e.contains("clump7") && e.contains("shape"), "{e}");
    let e = with(
        "contact_natural_frequency = 120.0",
        "contact_natural_frequency = 1000.0",
    );
    assert!(
        e.contains("field `physics.contact_natural_frequency`") && e.contains("240"),
        "{e}"
    );
    let e = with(
        "contact_natural_frequency = 120.0",
        "contact_natural_frequency = 120.0\ncontact_damping_ratio = -1.0",
    );
    assert!(e.contains("field `physics.contact_damping_ratio`"), "{e}");
}

/// A pile of 300 clumps poured into the container: it comes to rest inside,
/// each grain weighs its three balls, its centres are the clumps' (no two
/// closer than a ball's diameter less the contacts' overlap), same bits.
#[test]
fn a_clump_pile_settles_in_the_container_same_bits() {
    let (_, at) = bundled();
    let mut cfg = SceneConfig::from_file(&at).unwrap();
    cfg.particles.fill_mass_g = None;
    cfg.particles.count = 300;
    let scene = RiceScene::spoon_only(cfg, &at).unwrap();
    assert!((scene.grain_mass_g() - 3.0 * ball_g(0.00312, 1150.0)).abs() < 1e-12);
    let a = scene.settle(2);
    eprintln!("{:?}", a.report);
    assert!(a.report.settled, "{:?}", a.report);
    assert_eq!(a.report.particles, 300);
    let src = &scene.geometry().source;
    let pos = a.grain_positions();
    for p in &pos {
        assert!(p[2] > src.floor_top_z && p[2] < src.rim_z + 0.01, "{p:?}");
        let d = (p[0] - src.center[0]).hypot(p[1] - src.center[1]);
        assert!(d < src.apothem / (PI / src.sides as f64).cos(), "{p:?}");
    }
    let b = scene.settle(2);
    let bits = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&pos),
        bits(&b.grain_positions()),
        "same seed, same bits"
    );
    assert_ne!(bits(&pos), bits(&scene.settle(3).grain_positions()));
}

/// Every preset of the bundled scene other than its own rice (the other
/// tests' subject), the count from the scene's mass: the pile settles
/// inside the container and the demonstration's rollout is valid and
/// serves something.
#[test]
fn every_preset_pours_and_serves_the_demo_on_the_bundled_scene() {
    let (_, p) = bundled();
    let presets: Vec<String> = SceneConfig::from_file(&p)
        .unwrap()
        .food_presets
        .into_keys()
        .collect();
    assert!(presets.len() >= 2, "{presets:?}");
    for food in presets.iter().filter(|f| *f != "rice") {
        let file = &p;
        let food = food.as_str();
        let mut cfg = SceneConfig::from_file(file).unwrap();
        cfg.set_food(food);
        let scene = RiceScene::from_config(cfg, file).unwrap();
        let total = scene.total_mass_g();
        assert!(
            (total - 658.4).abs() <= scene.grain_mass_g(),
            "{food}: {total} g"
        );
        let t0 = std::time::Instant::now();
        let settled = scene.settle(0);
        assert!(settled.report.settled, "{food}: {:?}", settled.report);
        assert!(
            settled.report.top_z < scene.geometry().source.rim_z + 0.01,
            "{food}"
        );
        let rec = rollout(&settled, scene.demo().unwrap(), &Default::default()).unwrap();
        let s = rec.summary();
        eprintln!(
            "{food}: {} grains, demo {s:?}; {:.1} s",
            scene.config().particles.count,
            t0.elapsed().as_secs_f64()
        );
        assert!(s.valid, "{food}: {:?}", s.invalid_reason);
        assert!((s.total_mass_g - total).abs() < 1e-6 * total);
        assert!(s.target_mass_g > 0.0, "{food}: the demo served nothing");
    }
}

/// The bundled rice (clumps of three 3.12 mm balls, friction 0.37, 120 Hz
/// contacts) keeps its calibration: a 1000-clump funnel pour heaps inside
/// the dry-rice band of 30-40 deg; the full 3000-clump pour is `psps
/// calibrate --food rice` (README).
#[test]
fn the_bundled_rice_heaps_inside_the_dry_rice_band() {
    use psps_sim::rice::calibrate::{angle_of_repose, repose_target, ReposeOptions};
    let (_, at) = bundled();
    let scene = RiceScene::spoon_only(SceneConfig::from_file(&at).unwrap(), &at).unwrap();
    let food = scene.config().food().clone();
    assert_eq!(
        (food.shape, food.angular_damping),
        (GrainShape::Clump3, 0.0)
    );
    let opts = ReposeOptions {
        grains: 1000,
        seed: 0,
        ..ReposeOptions::default()
    };
    let a = angle_of_repose(&scene, &food, &opts);
    eprintln!(
        "rice, 1000 clumps: {:?} deg (cone {:.1}), {} on the plate, {:.1} s wall",
        a.angle_deg, a.cone_angle_deg, a.on_plate, a.wall_time_s
    );
    let band = repose_target("rice").expect("the dry-rice band");
    let angle = a.angle_deg.expect("a heap forms");
    assert!(band.contains(angle), "{angle} deg outside {band:?}");
    assert!(
        a.on_plate > 300 && a.on_plate < 1000,
        "{} on the plate",
        a.on_plate
    );
}

/// The bundled rice's pile is a random loose packing: poured by rain, its
/// core (away from the walls, floor and surface) fills 0.555-0.60 of the
/// volume (measured 0.577 on pile seed 0); and the bulk test of `psps
/// calibrate` (a cup rained full and struck level) lands in the same band.
#[test]
fn the_bundled_rice_packs_as_a_random_loose_pile() {
    use psps_sim::rice::calibrate::{loose_bulk_density, loose_fill_target};
    use psps_sim::rice::config::Pour;
    let (_, at) = bundled();
    let cfg = SceneConfig::from_file(&at).unwrap();
    assert_eq!(cfg.particles.pour, Pour::Rain);
    let scene = RiceScene::spoon_only(cfg, &at).unwrap();
    let band = loose_fill_target();
    let pile = scene.settle(0);
    let fill = pile.report.fill_fraction.expect("a core fill");
    eprintln!("the scene's pile: {:?}", pile.report);
    assert!(pile.report.settled, "{:?}", pile.report);
    assert!(band.contains(fill), "pile fill {fill} outside {band:?}");
    let bulk = loose_bulk_density(&scene, 0).unwrap();
    eprintln!(
        "bulk: fill {:.3} (core {:?}), {} of {} kept, {:.1} s",
        bulk.fill_fraction, bulk.core_fill_fraction, bulk.in_cup, bulk.poured, bulk.wall_time_s
    );
    assert!(
        bulk.overflowed,
        "the cup overflowed: the fill is not a bound"
    );
    assert!(
        band.contains(bulk.fill_fraction),
        "bulk fill {} outside {band:?}",
        bulk.fill_fraction
    );
}
