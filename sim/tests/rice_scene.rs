//! The scene file: the shipped `scenes/rice-serving.toml` parses and
//! validates, and bad values are rejected with the file and the field named.

use std::path::{Path, PathBuf};

use psps_sim::rice::{SceneConfig, SceneError};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

fn text() -> String {
    std::fs::read_to_string(scene_path()).unwrap()
}

fn parse(t: &str) -> Result<SceneConfig, SceneError> {
    SceneConfig::from_toml_str(t, Path::new("x/scene.toml"))
}

#[test]
fn shipped_scene_parses_with_at_least_1500_grains() {
    let cfg = SceneConfig::from_file(&scene_path()).unwrap();
    assert_eq!(cfg.kind, "rice-serving");
    assert!(cfg.particles.count >= 1500);
    assert!(cfg.food_presets.contains_key("rice") && cfg.food_presets.contains_key("candy"));
}

/// The pile's mass, for whichever preset the shipped scene selects, against the fill mass, shape,
/// radius and density read from the raw TOML (not through `SceneConfig`): grains of 1, 2 or 3
/// balls of `4/3 pi r^3 rho`, as many as the nearest whole number to the fill mass.
#[test]
fn shipped_scene_mass_is_count_times_grain_mass() {
    let cfg = SceneConfig::from_file(&scene_path()).unwrap();
    let raw: toml::Table = text().parse().unwrap();
    let food = raw["food"].as_str().unwrap();
    let preset = &raw["food_presets"][food];
    let num = |v: &toml::Value| {
        v.as_float()
            .or_else(|| v.as_integer().map(|i| i as f64))
            .unwrap()
    };
    let (r, rho) = (num(&preset["radius"]), num(&preset["density"]));
    let balls = match preset.get("shape").and_then(|v| v.as_str()) {
        None | Some("sphere") => 1.0,
        Some("clump2") => 2.0,
        Some("clump3") => 3.0,
        Some(other) => panic!("shape {other}"),
    };
    let grain_g = balls * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * rho * 1000.0;
    let count = match raw["particles"].get("count") {
        Some(c) => c.as_integer().unwrap() as f64,
        None => (num(&raw["particles"]["fill_mass_g"]) / grain_g).round(),
    };
    assert_eq!(cfg.particles.count as f64, count);
    let expected = count * grain_g;
    assert!(
        (cfg.total_mass_g() - expected).abs() <= 1e-9 * expected,
        "{} g from SceneConfig, {expected} g from {count} grains of r = {r} m at {rho} kg/m^3",
        cfg.total_mass_g()
    );
}

#[test]
fn unknown_field_is_named() {
    let t = text().replace("[physics]\n", "[physics]\nrate = 3\n");
    let e = parse(&t).unwrap_err().to_string();
    assert!(e.contains("x/scene.toml") && e.contains("rate"), "{e}");
}

#[test]
fn too_many_grains_name_the_count_field() {
    let t = text().replace("fill_mass_g = 658.4", "count = 150000");
    assert_ne!(t, text());
    let e = parse(&t).unwrap_err();
    match &e {
        SceneError::Invalid { field, file, .. } => {
            assert_eq!(field, "particles.count");
            assert_eq!(file, Path::new("x/scene.toml"));
        }
        other => panic!("{other}"),
    }
}

#[test]
fn grains_wider_than_the_container_name_the_radius() {
    let t = text().replace("radius = 0.00312", "radius = 0.05");
    assert_ne!(t, text());
    let e = parse(&t).unwrap_err();
    match &e {
        SceneError::Invalid { field, .. } => assert_eq!(field, "food_presets.rice.radius"),
        other => panic!("{other}"),
    }
}

#[test]
fn unknown_food_is_rejected() {
    let t = text().replace("food = \"rice\"", "food = \"soup\"");
    let e = parse(&t).unwrap_err().to_string();
    assert!(e.contains("`food`") && e.contains("soup"), "{e}");
}

#[test]
fn missing_scene_file_names_it() {
    let e = SceneConfig::from_file(Path::new("/nonexistent/scene.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/scene.toml"), "{e}");
}

#[test]
fn bowl_off_the_table_is_rejected() {
    let t = text().replace("center = [0.34, 0.0]", "center = [0.34, -0.39]");
    let e = parse(&t).unwrap_err();
    match &e {
        SceneError::Invalid { field, .. } => assert_eq!(field, "target.center"),
        other => panic!("{other}"),
    }
}

/// Issue 12: a scene whose bowls overlap is refused, naming the target's centre (both still stand
/// on the table, so only the overlap check can catch it).
#[test]
fn overlapping_bowls_are_rejected() {
    let t = text().replace("center = [0.34, 0.0]", "center = [0.36, 0.12]");
    let e = parse(&t).unwrap_err();
    match &e {
        SceneError::Invalid { field, message, .. } => {
            assert_eq!(field, "target.center");
            assert!(
                message.contains("overlaps the source container"),
                "{message}"
            );
        }
        other => panic!("{other}"),
    }
}

/// Issue 12: a feeding-2d scene given where a rice-serving one is needed (precheck, eval) says so,
/// instead of failing on the first field the rice-serving schema does not know.
#[test]
fn a_2d_scene_says_it_needs_rice_serving() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/feeding-2d.toml");
    let e = SceneConfig::from_file(&path).unwrap_err();
    match &e {
        SceneError::Invalid { field, message, .. } => {
            assert_eq!(field, "kind");
            assert!(
                message.contains("`feeding-2d` scene") && message.contains("rice-serving"),
                "{message}"
            );
        }
        other => panic!("{other}"),
    }
}
