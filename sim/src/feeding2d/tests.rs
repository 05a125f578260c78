//! The bundled scene and demonstration.

use std::path::{Path, PathBuf};

use super::*;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn bundled() -> Scene2d {
    Scene2d::read(&repo().join("scenes/feeding-2d.toml")).unwrap()
}

fn csv_bytes(t: &psps::Trajectory) -> Vec<u8> {
    let mut v = Vec::new();
    t.write_csv_to(&mut v).unwrap();
    v
}

/// The committed demo is exactly what the generator draws from the scene's seed:
/// regenerate it with `psps demo-2d --out assets/demos/feeding-2d.csv` after
/// changing the scene or the generator.
#[test]
fn committed_demo_is_the_generators_output() {
    let s = bundled();
    let committed = std::fs::read(repo().join("assets/demos/feeding-2d.csv")).unwrap();
    let drawn = generate_demo(&s, s.generator.seed());
    assert!(
        csv_bytes(&drawn) == committed,
        "assets/demos/feeding-2d.csv differs from generate_demo(seed {})",
        s.generator.seed()
    );
    assert_eq!(
        s.demo.as_deref(),
        Some(
            repo()
                .join("scenes/../assets/demos/feeding-2d.csv")
                .as_path()
        )
    );
}

#[test]
fn bundled_demo_is_the_papers_size_and_succeeds() {
    let s = bundled();
    let d = psps::Trajectory::read(s.demo.as_ref().unwrap()).unwrap();
    assert_eq!(d.len(), 544);
    assert_eq!(d.names(), ["x", "y"]);
    let pts = World2d::xy(&d).unwrap();
    assert_eq!(pts[0], s.world.start);
    let r = s.world.check_trajectory(&d).unwrap();
    assert!(r.success, "{}", r.reason);
    assert!(r.rice_entry.unwrap().time < r.target_entry.unwrap().time);
    assert!(r.min_clearance > 5.0, "{}", r.min_clearance);
}

/// What makes it look hand-drawn: whole pixels, uneven speed, pauses and wobble.
#[test]
fn demo_looks_drawn_with_a_mouse() {
    let s = bundled();
    let d = generate_demo(&s, 7);
    let pts = World2d::xy(&d).unwrap();
    assert!(pts
        .iter()
        .all(|p| p[0].fract() == 0.0 && p[1].fract() == 0.0));
    let dt = s.generator.sample_period_s();
    let speeds: Vec<f64> = pts
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) / dt)
        .collect();
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let sd = (speeds.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / speeds.len() as f64).sqrt();
    assert!(
        sd / mean > 0.5,
        "speed should vary a lot: cv = {}",
        sd / mean
    );
    let still = speeds.iter().filter(|&&v| v == 0.0).count();
    assert!(
        still > 10,
        "a mouse repeats positions when the hand is slow ({still})"
    );
    // Wobble: the second differences are far from those of a smooth curve.
    let rough: f64 = pts
        .windows(3)
        .map(|w| {
            (w[2][0] - 2.0 * w[1][0] + w[0][0]).powi(2)
                + (w[2][1] - 2.0 * w[1][1] + w[0][1]).powi(2)
        })
        .sum::<f64>()
        / (pts.len() - 2) as f64;
    assert!(rough > 0.5, "mean squared second difference {rough} px²");
}

#[test]
fn same_seed_same_bits_other_seed_other_demo() {
    let s = bundled();
    let a = generate_demo(&s, 123);
    let b = generate_demo(&s, 123);
    assert_eq!(a.content_hash(), b.content_hash());
    let c = generate_demo(&s, 124);
    assert_ne!(a.content_hash(), c.content_hash());
}

/// Sweeps draw a fresh demo per seed: every one must be a valid demonstration.
#[test]
fn every_seed_gives_a_successful_demo() {
    let s = bundled();
    for seed in 0..40 {
        let d = generate_demo(&s, seed);
        assert_eq!(d.len(), 544);
        let r = s.world.check_trajectory(&d).unwrap();
        assert!(r.success, "seed {seed}: {}", r.reason);
    }
}

#[test]
fn bowl_parts_are_named_by_side() {
    let s = bundled();
    let right = &s.world.bowls[1];
    assert_eq!(right.name, "right bowl");
    assert_eq!(right.part_name(0), "left wall");
    assert_eq!(right.part_name(2), "bottom");
    assert_eq!(right.part_name(right.outline.len() - 2), "right wall");
}

fn parse(text: &str) -> Result<Scene2d, SceneError> {
    Scene2d::from_toml_str(text, "test.toml", Path::new("scenes"))
}

fn bundled_text() -> String {
    std::fs::read_to_string(repo().join("scenes/feeding-2d.toml")).unwrap()
}

#[test]
fn scene_errors_name_the_file_and_field() {
    let good = bundled_text();
    let e = parse(&good.replace("kind = \"feeding-2d\"", "kind = \"rice-serving\"")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("test.toml: `kind = \"rice-serving\"`"),
        "{e}"
    );

    let e = parse(&good.replace("thickness = 22.0", "thickness = -1.0")).unwrap_err();
    assert!(e.to_string().contains("field `table`"), "{e}");

    let e = parse(&good.replace("delta0 = 5.0", "delta0 = 0.0")).unwrap_err();
    assert!(e.to_string().contains("field `delta0`"), "{e}");

    let e = parse(&good.replace("points = 544", "points = 3")).unwrap_err();
    assert!(
        e.to_string().contains("field `demo_generator.points`"),
        "{e}"
    );

    let e = parse(&good.replace("width = 800.0", "width = \"wide\"")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("test.toml: ") && msg.contains("line"),
        "{msg}"
    );

    let e = parse(&good.replace("[target]", "[target]\ncolour = \"green\"")).unwrap_err();
    assert!(e.to_string().contains("colour"), "{e}");

    // A bow-tie target.
    let e = parse(&good.replace(
        "polygon = [[180.0, 345.0], [280.0, 345.0], [280.0, 388.0], [180.0, 388.0]]",
        "polygon = [[180.0, 345.0], [280.0, 388.0], [280.0, 345.0], [180.0, 388.0]]",
    ))
    .unwrap_err();
    assert!(e.to_string().contains("field `target.polygon`"), "{e}");

    let e = parse(&good.replace("start = [70.0, 90.0]", "start = [900.0, 90.0]")).unwrap_err();
    assert!(e.to_string().contains("field `start`"), "{e}");
}

#[test]
fn channels_must_be_x_and_y() {
    let t = psps::Trajectory::from_columns(
        vec![0.0, 1.0, 2.0, 3.0],
        vec!["x".into(), "z".into()],
        vec![vec![0.0; 4], vec![0.0; 4]],
        "<test>",
    )
    .unwrap();
    let e = World2d::xy(&t).unwrap_err();
    assert_eq!(e.found, ["x", "z"]);
    // Order does not matter.
    let t = psps::Trajectory::from_columns(
        vec![0.0, 1.0, 2.0, 3.0],
        vec!["y".into(), "x".into()],
        vec![vec![1.0; 4], vec![2.0; 4]],
        "<test>",
    )
    .unwrap();
    assert_eq!(World2d::xy(&t).unwrap()[0], [2.0, 1.0]);
}
