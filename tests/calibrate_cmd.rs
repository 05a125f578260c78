//! `psps calibrate` on a small, fast setting: exit 0, calibrate.json and
//! the grains.csv files written and parseable, every number finite and
//! consistent with the grains written; bad input is exit 2 naming the flag.

use std::path::Path;

use crate::util::{assert_bad_input, psps, reduced_scene, tmp};

/// The bundled scene with a small source container (the bulk test's cup)
/// and few grains in it, so that the whole calibration takes seconds.
fn small_cup_scene(dir: &Path) -> std::path::PathBuf {
    let p = reduced_scene(dir, 100);
    let text = std::fs::read_to_string(&p).unwrap();
    // the first inner_diameter is the source container's
    let small = text.replacen("inner_diameter = 0.15", "inner_diameter = 0.07", 1);
    assert_ne!(small, text, "the source container's diameter line moved");
    std::fs::write(&p, small).unwrap();
    p
}

/// Reads a grains.csv: its rows (x, y, z, radius).
fn read_grains(path: &Path) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,z,radius"), "{}", path.display());
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(v.len(), 4, "{l}");
            assert!(v.iter().all(|x| x.is_finite()), "{l}");
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

/// Every number in a JSON value is finite (serde_json writes NaN as null:
/// a null is reported too, with its path, but at the keys that are optional
/// by design: the preset's rolling friction, none in the shipped rice, and
/// the spoon test's target, none known).
fn assert_finite(v: &serde_json::Value, at: &str) {
    const OPTIONAL: [&str; 2] = [".rolling_friction", ".spoon_target"];
    match v {
        serde_json::Value::Number(n) => assert!(n.as_f64().unwrap().is_finite(), "{at}"),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| assert_finite(x, &format!("{at}[{i}]"))),
        serde_json::Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| assert_finite(x, &format!("{at}.{k}"))),
        serde_json::Value::Null => {
            assert!(OPTIONAL.iter().any(|k| at.ends_with(k)), "{at} is null")
        }
        _ => {}
    }
}

#[test]
fn calibrate_writes_its_report_and_grains() {
    let d = tmp();
    let scene = small_cup_scene(d.path());
    let out = d.path().join("cal");
    let t0 = std::time::Instant::now();
    let o = psps(
        d.path(),
        &[
            "calibrate",
            "--food",
            "rice",
            "--scene",
            scene.to_str().unwrap(),
            "--grains",
            "300",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    eprintln!("psps calibrate took {:.1} s", t0.elapsed().as_secs_f64());
    assert_eq!(o.code, 0, "stdout: {}\nstderr: {}", o.stdout, o.stderr);
    assert!(o.stdout.contains("angle of repose"), "{}", o.stdout);
    assert!(o.stdout.contains("loose fill fraction"), "{}", o.stdout);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibrate.json")).unwrap())
            .unwrap();
    assert_eq!(j["food"], "rice");
    assert_eq!(j["rate_hz"], 120.0);
    // a heap forms even from 300 grains: every field is a finite number
    assert_finite(&j, "calibrate.json");
    let rp = &j["repose"];
    assert_eq!(rp["poured"], 300);
    // one row per ball: the bundled rice is clumps of three
    let balls: u64 = match j["shape"].as_str() {
        Some("clump3") => 3,
        Some("clump2") => 2,
        Some("sphere") => 1,
        other => panic!("shape {other:?}"),
    };
    assert_eq!(balls, 3, "the bundled rice");
    let heap = read_grains(&out.join("repose/grains.csv"));
    assert_eq!(heap.len() as u64, balls * rp["on_plate"].as_u64().unwrap());
    assert!(heap.iter().all(|g| g[3] == j["radius_m"].as_f64().unwrap()));
    // the heap's peak is the highest grain top (the figure's target lines start there)
    let top = heap.iter().map(|g| g[2] + g[3]).fold(0.0, f64::max);
    let peak = rp["peak_z_m"].as_f64().unwrap();
    assert!((peak - top).abs() < 1e-6, "peak {peak}, top grain {top}");
    let r = j["radius_m"].as_f64().unwrap();
    assert!((rp["height_m"].as_f64().unwrap() - (peak - 2.0 * r)).abs() < 1e-9);
    let angle = rp["angle_deg"].as_f64().unwrap();
    assert!(angle > 0.0 && angle < 90.0, "{angle}");
    for f in ["repose/heap.png", "repose/heap.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    let bulk = &j["bulk"];
    let cup = read_grains(&out.join("bulk/grains.csv"));
    assert_eq!(cup.len() as u64, balls * bulk["in_cup"].as_u64().unwrap());
    let fill = bulk["fill_fraction"].as_f64().unwrap();
    assert!(fill > 0.3 && fill < 1.0, "fill {fill}");
    let dens = bulk["bulk_density"].as_f64().unwrap();
    assert!((dens - fill * 1150.0).abs() < 1e-6, "{dens}");
    // the cup overflowed and was struck level: the fill is the loose bulk's, not a bound
    assert_eq!(bulk["overflowed"], true, "{bulk}");
    assert_eq!(j["bulk_is_lower_bound"], false);
    let (in_cup, off) = (
        bulk["in_cup"].as_u64().unwrap(),
        bulk["struck_off"].as_u64().unwrap(),
    );
    assert!(off > 0 && in_cup + off == bulk["poured"].as_u64().unwrap());
    // the fill, recomputed from the grains kept and the cup: a 12-sided
    // prism of apothem 35 mm and depth 60 mm
    let cup_v = 12.0 * 0.035f64.powi(2) * (std::f64::consts::PI / 12.0).tan() * 0.06;
    let grain_v = balls as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    assert!(
        (fill - in_cup as f64 * grain_v / cup_v).abs() < 1e-9,
        "{fill}"
    );
    // struck level: no grain centre above the rim (table top 0.58 + floor 0.02 + depth 0.06);
    // a clump's outer balls lie within two radii of its centre
    assert!(cup.iter().all(|g| g[2] <= 0.66 + 2.0 * r + 1e-6));
    let sp = &j["spoon"];
    assert!(o.stdout.contains("spoon test"), "{}", o.stdout);
    let spoonful = read_grains(&out.join("spoon/grains.csv"));
    assert_eq!(spoonful.len() as u64, balls * sp["held"].as_u64().unwrap());
    let (held, level) = (
        sp["held_g"].as_f64().unwrap(),
        sp["level_g"].as_f64().unwrap(),
    );
    assert!(level > 0.0 && level < held, "level {level} g of {held} g");
    let g_each = held * balls as f64 / spoonful.len() as f64;
    let curve = sp["tilt_curve"].as_array().unwrap();
    assert_eq!(curve[0][1].as_f64().unwrap(), held);
    let (slide, half) = (
        sp["slide_angle_deg"].as_f64().unwrap(),
        sp["half_gone_angle_deg"].as_f64().unwrap(),
    );
    assert!(
        0.0 < slide && slide <= half && half <= 90.0,
        "{slide} {half}"
    );
    let last = curve.last().unwrap();
    assert_eq!(last[0].as_f64().unwrap(), half);
    assert!(last[1].as_f64().unwrap() <= 0.5 * held + 1e-9);
    assert!((g_each - 0.4389).abs() < 1e-3, "{g_each} g per grain");
}

#[test]
fn calibrate_bad_input_is_exit_2_naming_the_flag() {
    let d = tmp();
    let o = psps(d.path(), &["calibrate", "--food", "mashed-potato"]);
    assert_bad_input(&o, &["--food mashed-potato", "rice", "candy"]);
    let o = psps(d.path(), &["calibrate", "--food", "rice", "--grains", "10"]);
    assert_bad_input(&o, &["--grains 10", "at least 50"]);
    let o = psps(
        d.path(),
        &["calibrate", "--food", "rice", "--grains", "many"],
    );
    assert_bad_input(&o, &["--grains"]);
    let o = psps(
        d.path(),
        &["calibrate", "--food", "rice", "--scene", "no-such-scene"],
    );
    assert_bad_input(&o, &["no-such-scene"]);
    assert!(
        !d.path().join("out").exists(),
        "nothing written on bad input"
    );
}
