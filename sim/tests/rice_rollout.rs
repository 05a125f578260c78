//! A spoon driven alone along the hand-made scoop-and-dump path through the
//! shipped scene: it must deliver grains into the target bowl, mass must be
//! conserved at every sample, the regions must agree with an independent
//! geometric count, and the scale under the target bowl must read the
//! grains' mass within 5% at rest.

use std::path::{Path, PathBuf};

use psps_sim::rice::{
    rollout_spoon_path, Region, RiceScene, RolloutOptions, SceneConfig, SpoonPath,
};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml")
}

#[test]
fn hand_made_scoop_delivers_conserves_mass_and_weighs_right() {
    let path = scene_path();
    let cfg = SceneConfig::from_file(&path).unwrap();
    let scene = RiceScene::spoon_only(cfg.clone(), &path).unwrap();
    let settled = scene.settle(7);
    eprintln!("pour: {:?}", settled.report);
    assert!(
        settled.report.settled,
        "the pour did not come to rest: {:?}",
        settled.report
    );
    let g = scene.geometry();
    // the pile sits in the container: surface below the rim, above the floor
    assert!(
        settled.report.surface_z < g.source.rim_z
            && settled.report.surface_z > g.source.floor_top_z + 0.02
    );

    let spath = SpoonPath::scoop_and_dump(&settled);
    let rec = rollout_spoon_path(&settled, &spath, &RolloutOptions::default()).unwrap();
    let s = rec.summary();
    eprintln!("summary: {s:?}");
    eprintln!("timings: {:?}", rec.timings);
    assert!(rec.valid, "{:?}", rec.invalid_reason);
    // The bowls come to rest; a clump spilled on the table or the floor may still roll about its
    // long axis at the settle cap (a clump resists tumbling by its shape, not that rolling: seed 7
    // leaves one at 0.14 m/s after 6 s), so the record may say unsettled. The scale below then
    // still reads the target's grains at rest: within 0.5% (a moving grain in the bowl reads off).
    let at_rest_tol = if rec.final_state.settled {
        0.05
    } else {
        eprintln!(
            "unsettled at the cap: fastest grain {:.3} m/s",
            rec.final_state.max_speed
        );
        0.005
    };

    // mass conservation at every sample and at the end
    let total = cfg.particles.count as f64 * scene.grain_mass_g();
    assert!((rec.total_mass_g - total).abs() < 1e-9);
    for m in &rec.samples.masses {
        assert!((m.sum_g() - total).abs() < 1e-6 * total, "{m:?}");
    }
    assert_eq!(
        rec.final_state.counts.iter().sum::<usize>(),
        cfg.particles.count
    );
    assert_eq!(
        rec.final_state.counts[Region::Lost.index()],
        rec.lost_particles
    );

    // delivered something, and most of what left the spoon over the target stayed there
    let grain = scene.grain_mass_g();
    assert!(
        s.target_mass_g >= 10.0 * grain,
        "only {} g delivered",
        s.target_mass_g
    );
    assert!(
        s.spoon_mass_g <= 0.5 * s.target_mass_g,
        "the dump left {} g in the spoon",
        s.spoon_mass_g
    );

    // independent count: grain centres inside the target's inscribed and circumscribed cylinders
    let t = &g.target;
    let circum = t.apothem / (std::f64::consts::PI / t.sides as f64).cos();
    let (mut inner, mut outer) = (0usize, 0usize);
    for p in &rec.final_positions {
        let (dx, dy) = (p[0] as f64 - t.center[0], p[1] as f64 - t.center[1]);
        let r = (dx * dx + dy * dy).sqrt();
        let z = p[2] as f64;
        if z >= t.floor_top_z - 1e-3 && z <= t.rim_z + 0.03 {
            if r <= t.apothem {
                inner += 1;
            }
            if r <= circum {
                outer += 1;
            }
        }
    }
    let n_target = rec.final_state.counts[Region::Target.index()];
    assert!(
        inner <= n_target && n_target <= outer,
        "{inner} <= {n_target} <= {outer}"
    );

    // the scale agrees with the particle mass at rest
    let scale = rec.final_state.scale_target_g;
    assert!(
        (scale - s.target_mass_g).abs() <= at_rest_tol * s.target_mass_g,
        "scale {scale} g vs grains {} g",
        s.target_mass_g
    );

    // departures over the target account for what arrived
    let over_target = rec.delivered_over_target_g();
    assert!(
        over_target >= 0.8 * s.target_mass_g,
        "{over_target} vs {}",
        s.target_mass_g
    );
    // samples at 30 Hz over the whole rollout
    let expect = (rec.sim_time_s * 30.0).floor() as usize;
    assert!(
        rec.samples.t.len() + 1 >= expect && rec.samples.t.len() <= expect + 1,
        "{} samples",
        rec.samples.t.len()
    );
    // contacts: episodes count touch-release cycles, not steps
    for c in &rec.contacts {
        assert!(c.episodes >= 1 && c.episodes <= c.steps, "{c:?}");
        assert!(
            c.first_time_s <= c.last_time_s && c.max_penetration_m > 0.0,
            "{c:?}"
        );
    }
    let json = serde_json::to_string(&rec).unwrap();
    assert!(json.contains("\"target_g\""));
}
