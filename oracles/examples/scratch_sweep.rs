//! TEMPORARY scratch sweep (to be deleted).
use psps_oracles::precheck::{Check, PrecheckLimits, PrecheckScene, Prechecker};
use psps_sim::demo_rice::{generate_demo, measure, DemoParams, DEFAULT_SEED};
use std::path::Path;

fn main() {
    let sp = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml");
    let s = PrecheckScene::load(&sp).unwrap();
    let d0 = generate_demo(&s.robot, &DemoParams::default(), DEFAULT_SEED).unwrap();
    let pc = Prechecker::new(&s.robot, &s.geometry, &d0, &PrecheckLimits::default()).unwrap();
    let names: Vec<String> = d0.names().to_vec();
    for sp_ in [0.8, 0.9, 1.0] {
        for sr in [0.5, 0.6, 0.7, 0.8] {
            for er in [-1.3, -1.1, -0.9] {
                let c = pc
                    .pose_clearances(&names, &[sp_, sr, -0.3, er, -0.439, 0.3])
                    .unwrap();
                println!(
                    "end [{sp_},{sr},{er}] self {:.4} table {:.4} bowls {:.4}",
                    c.self_collision, c.table, c.bowls
                );
            }
        }
    }
    for pitch in [15.0f64, 18.0, 21.0] {
        for drag1 in [0.03, 0.035, 0.04] {
            for dd in [0.008, 0.010] {
                let p = DemoParams {
                    scoop_pitch: pitch.to_radians(),
                    drag: [0.005, drag1],
                    dip_depth: dd,
                    end: [0.9, 0.7, -1.1, 0.3],
                    ..DemoParams::default()
                };
                let d = match generate_demo(&s.robot, &p, DEFAULT_SEED) {
                    Ok(d) => d,
                    Err(e) => {
                        println!("{pitch} {drag1} {dd}: {e}");
                        continue;
                    }
                };
                let m = measure(&s.robot, &p, &d, 10).unwrap();
                let pc2 =
                    Prechecker::new(&s.robot, &s.geometry, &d, &PrecheckLimits::default()).unwrap();
                let r = pc2.check(&d).unwrap();
                let b = r.result(Check::Bowls).unwrap();
                let sc = r.result(Check::SelfCollision).unwrap();
                let viol: Vec<String> = b
                    .violations
                    .iter()
                    .map(|v| format!("{} {:.4}@{:.2}", v.what, v.worst, v.at_s))
                    .collect();
                println!("p{pitch} d{drag1} dd{dd}: safe {} self {:.4}@{:.2} bowls {:?} dip {:.4} floor {:.4} handle {:.4}", r.safe, sc.worst, sc.at_s, viol, m.max_dip_depth, m.min_bowl_floor_clearance, m.min_handle_rim_clearance);
            }
        }
    }
}
