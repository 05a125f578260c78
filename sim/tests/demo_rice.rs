//! The rice-serving demonstration: `assets/demos/rice-serving.csv` is what
//! `generate_demo` makes with the default seed, bit for bit; it stays within
//! the joint limits, carries the marks of kinesthetic teaching, and (by
//! forward kinematics on the URDF) dips the spoon into the rice, carries it
//! level, and dumps it over the target bowl without the arm touching the
//! table. Set `PSPS_REGENERATE_DEMO=1` to rewrite the CSV after an intended
//! change.

use std::path::PathBuf;

use psps::{Cost, FdRoughness, Trajectory};
use psps_sim::demo_rice::{generate_demo, keyframes, measure, DemoParams, DEFAULT_SEED};
use psps_sim::robot::{RobotModel, LEFT_ARM};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn pepper() -> RobotModel {
    RobotModel::from_urdf_file(root().join("assets/pepper/pepper.urdf")).unwrap()
}

fn csv_text(t: &Trajectory) -> String {
    let mut buf = Vec::new();
    t.write_csv_to(&mut buf).unwrap();
    String::from_utf8(buf).unwrap()
}

#[test]
fn committed_csv_is_the_default_seed_bit_for_bit() {
    let demo = generate_demo(&pepper(), &DemoParams::default(), DEFAULT_SEED).unwrap();
    let path = root().join("assets/demos/rice-serving.csv");
    if std::env::var_os("PSPS_REGENERATE_DEMO").is_some() {
        demo.write_csv(&path).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        csv_text(&demo),
        committed,
        "regenerate with PSPS_REGENERATE_DEMO=1"
    );
    let read = Trajectory::read_csv(&path).unwrap();
    assert_eq!(read, demo);
    // Same seed again, same bits; another seed, another demo.
    let again = generate_demo(&pepper(), &DemoParams::default(), DEFAULT_SEED).unwrap();
    assert_eq!(again, demo);
    let other = generate_demo(&pepper(), &DemoParams::default(), DEFAULT_SEED + 1).unwrap();
    assert_ne!(other, demo);
}

#[test]
fn shape_names_and_limits() {
    let m = pepper();
    let d = generate_demo(&m, &DemoParams::default(), DEFAULT_SEED).unwrap();
    assert_eq!(d.len(), 91);
    assert_eq!(
        d.names(),
        LEFT_ARM.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    );
    assert_eq!(d.times()[0], 0.0);
    assert!((d.duration() - 14.0).abs() < 1e-9);
    for (j, name) in LEFT_ARM.iter().enumerate() {
        let (lo, hi) = m.limits(name).unwrap();
        for &v in d.channel(j) {
            assert!(v >= lo && v <= hi, "{name} {v}");
        }
    }
}

#[test]
fn marks_of_kinesthetic_teaching() {
    let d = generate_demo(&pepper(), &DemoParams::default(), DEFAULT_SEED).unwrap();
    let n = d.len();
    // LElbowYaw barely moved.
    let ey = d.channel(2);
    let range = ey.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - ey.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(range < 0.02, "LElbowYaw range {range}");
    // One or two joints move at a time: count joints whose step exceeds
    // 0.01 rad in each interval.
    let mut busy = [0usize; 7];
    for i in 1..n {
        let k = (0..6)
            .filter(|&j| (d.channel(j)[i] - d.channel(j)[i - 1]).abs() > 0.01)
            .count();
        busy[k] += 1;
    }
    println!("intervals by number of moving joints: {busy:?}");
    // The free-space moves go joint by joint; while guiding the spoon
    // through the rice and over the bowl more joints follow the hand.
    let at_most_two: usize = busy[..3].iter().sum();
    assert!(at_most_two as f64 >= 0.6 * (n - 1) as f64, "{busy:?}");
    assert!(
        busy[0] >= 10 && busy[1] >= 8,
        "still and one-joint stretches: {busy:?}"
    );
    // Flat stretches: every main joint rests (steps < 2 mrad) for at least
    // 4 consecutive intervals (0.6 s) somewhere while another joint moves.
    for j in [0usize, 1, 3, 4] {
        let c = d.channel(j);
        let mut best = 0;
        let mut run = 0;
        for i in 1..n {
            let others_move =
                (0..6).any(|k| k != j && (d.channel(k)[i] - d.channel(k)[i - 1]).abs() > 0.01);
            if (c[i] - c[i - 1]).abs() < 0.002 && others_move {
                run += 1;
                best = best.max(run);
            } else {
                run = 0;
            }
        }
        println!("{}: longest flat stretch {best} intervals", LEFT_ARM[j]);
        assert!(best >= 4, "{}: longest flat stretch {best}", LEFT_ARM[j]);
    }
}

/// The FD roughness (rad²/s⁴) of a `t,<joints>` CSV text, from its numbers
/// alone: waypoints evenly spaced by `h` (s), so each channel's second
/// difference is `(y[i+1] - 2 y[i] + y[i-1]) / h²`; the squares summed over
/// channels and interior waypoints.
fn roughness_of_csv(text: &str, h: f64) -> f64 {
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let mut sum = 0.0;
    for j in 1..rows[0].len() {
        for i in 1..rows.len() - 1 {
            let d2 = (rows[i + 1][j] - 2.0 * rows[i][j] + rows[i - 1][j]) / (h * h);
            sum += d2 * d2;
        }
    }
    sum
}

fn with_tremor(p: &DemoParams, tremor: f64) -> Trajectory {
    let p = DemoParams {
        tremor,
        ..p.clone()
    };
    generate_demo(&pepper(), &p, DEFAULT_SEED).unwrap()
}

/// The demo made from the scene file's parameters has the roughness of the
/// committed demo, recomputed from the CSV's numbers by the uniform-step
/// formula (not psps's divided differences). And the roughness decomposes as
/// the generator defines the demo: the taught motion plus a tremor `env *
/// sum a_k sin(..)` whose amplitudes scale with `tremor` (same draws for any
/// value), so the tremor's part of every waypoint is linear in `tremor`, at
/// most `tremor` in size, and the roughness is the quadratic in it that the
/// second differences' linearity gives.
#[test]
fn roughness_is_the_committed_demos_and_the_tremor_adds_as_defined() {
    let p = DemoParams::from_scene_file(&root().join("scenes/rice-serving.toml")).unwrap();
    let d = generate_demo(&pepper(), &p, DEFAULT_SEED).unwrap();
    let r = FdRoughness.cost(&d);
    println!("FD roughness of the demo: {r:.6} (paper's demo 9.78)");
    let committed = std::fs::read_to_string(root().join("assets/demos/rice-serving.csv")).unwrap();
    let h = p.duration / (p.waypoints - 1) as f64;
    let independent = roughness_of_csv(&committed, h);
    assert!(
        ((r - independent) / independent).abs() < 1e-9,
        "roughness {r} of the generated demo, {independent} of the committed CSV"
    );

    let tau = p.tremor;
    assert!(tau > 0.0);
    let (d0, d2) = (with_tremor(&p, 0.0), with_tremor(&p, 2.0 * tau));
    let mut largest = 0.0f64;
    for j in 0..d.dim() {
        for i in 0..d.len() {
            let (q0, q1, q2) = (d0.channel(j)[i], d.channel(j)[i], d2.channel(j)[i]);
            // linear in the amplitude
            assert!(
                ((q2 - q0) - 2.0 * (q1 - q0)).abs() < 1e-12,
                "{} at waypoint {i}: tremor parts {} and {}",
                d.names()[j],
                q1 - q0,
                q2 - q0
            );
            // three sinusoids whose amplitudes add up to at most `tremor`,
            // under an envelope of at most 1
            assert!((q1 - q0).abs() <= tau + 1e-12, "{}", q1 - q0);
            largest = largest.max((q1 - q0).abs());
        }
    }
    // each amplitude is at least 0.3 tremor / 3, and the moving joints carry it
    assert!(largest > 0.1 * tau, "largest tremor part {largest} rad");
    // FD roughness is quadratic in the tremor: R(2t) - 2 R(t) + R(0) is twice
    // the roughness of the tremor part alone
    let tremor_only = Trajectory::from_columns(
        d.times().to_vec(),
        d.names().to_vec(),
        (0..d.dim())
            .map(|j| {
                (0..d.len())
                    .map(|i| d.channel(j)[i] - d0.channel(j)[i])
                    .collect()
            })
            .collect(),
        "tremor",
    )
    .unwrap();
    let (r0, r2, rt) = (
        FdRoughness.cost(&d0),
        FdRoughness.cost(&d2),
        FdRoughness.cost(&tremor_only),
    );
    println!("FD roughness without tremor {r0:.6}, tremor alone {rt:.6}, doubled tremor {r2:.6}");
    assert!(rt > 0.0 && r0 > 0.0);
    let second = r2 - 2.0 * r + r0;
    assert!(
        (second - 2.0 * rt).abs() < 1e-9 * r,
        "R(2t) - 2 R(t) + R(0) = {second}, 2 R(tremor) = {}",
        2.0 * rt
    );
}

#[test]
fn spoon_scoops_carries_level_and_dumps_without_touching_the_table() {
    let m = pepper();
    let p = DemoParams::default();
    for k in keyframes(&m, &p).unwrap() {
        println!(
            "keyframe {:9} bowl ({:.3}, {:.3}, {:.3}) q {:?} tilt error {:.1} deg",
            k.name,
            k.position.x,
            k.position.y,
            k.position.z,
            k.q.map(|v| (v * 1000.0).round() / 1000.0),
            k.tilt_error.to_degrees()
        );
    }
    let d = generate_demo(&m, &p, DEFAULT_SEED).unwrap();
    let r = measure(&m, &p, &d, 10).unwrap();
    println!("{r:#?}");
    assert!(
        r.max_dip_depth > 0.005,
        "bowl must go under the pile surface"
    );
    assert!(
        r.min_bowl_floor_clearance > 0.005,
        "bowl plate too close to the container floor"
    );
    assert!(
        r.min_handle_rim_clearance > 0.0,
        "handle hits the container rim"
    );
    assert!(
        r.min_arm_table_clearance > 0.03,
        "arm too close to the table"
    );
    assert!(
        r.min_arm_rim_clearance > 0.01,
        "arm too close to the container rim"
    );
    assert!(
        r.max_carry_tilt < 25f64.to_radians(),
        "spoon tilts while carrying"
    );
    assert!(
        r.max_dump_tilt > 95f64.to_radians(),
        "spoon not turned over at the dump"
    );
    assert!(r.elbow_yaw_range < 0.02);
    assert!(r.max_speed_fraction < 0.5);
}

#[test]
fn params_match_the_scene_file() {
    let path = root().join("scenes/rice-serving.toml");
    let from_scene = DemoParams::from_scene_file(&path).unwrap();
    let d = DemoParams::default();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    assert!(close(from_scene.table_top_z, d.table_top_z));
    assert!(close(from_scene.source_floor_z, d.source_floor_z));
    assert!(close(from_scene.source_rim_z, d.source_rim_z));
    assert!(close(from_scene.pile_surface_z, d.pile_surface_z));
    assert!(close(from_scene.target_rim_z, d.target_rim_z));
    assert!(close(from_scene.source_inner_radius, d.source_inner_radius));
    assert!(close(from_scene.target_inner_radius, d.target_inner_radius));
    assert_eq!(from_scene.source_center, d.source_center);
    assert_eq!(from_scene.target_center, d.target_center);
    assert_eq!(from_scene.bowl_point, d.bowl_point);
    for k in 0..3 {
        assert!(
            close(from_scene.handle_end[k], d.handle_end[k]),
            "handle_end {k}"
        );
        assert!(
            close(from_scene.handle_start[k], d.handle_start[k]),
            "handle_start {k}"
        );
    }
}

#[test]
fn bad_scene_and_params_are_reported() {
    let e = DemoParams::from_scene_str("[table]\ntop_z = 0.58\n", std::path::Path::new("x.toml"))
        .unwrap_err();
    assert!(
        e.to_string().contains("x.toml") && e.to_string().contains("missing field"),
        "{e}"
    );
    let p = DemoParams {
        waypoints: 2,
        ..DemoParams::default()
    };
    let e = generate_demo(&pepper(), &p, 1).unwrap_err();
    assert!(e.to_string().contains("waypoints"), "{e}");
    // A container out of reach names the keyframe.
    let p = DemoParams {
        source_center: [0.75, 0.22],
        ..DemoParams::default()
    };
    let e = generate_demo(&pepper(), &p, 1).unwrap_err();
    assert!(e.to_string().contains("keyframe"), "{e}");
}
