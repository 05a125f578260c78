//! TEMPORARY scratch (demo fix helper; to be deleted).
use psps_oracles::precheck::{PrecheckLimits, PrecheckScene, Prechecker};
use psps_sim::demo_rice::{generate_demo, keyframes, measure, DemoParams, DEFAULT_SEED};
use std::path::Path;

fn main() {
    let sp = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml");
    let s = PrecheckScene::load(&sp).unwrap();
    let p = DemoParams::default();
    for k in keyframes(&s.robot, &p).unwrap() {
        println!(
            "kf {:9} ({:.3},{:.3},{:.3}) q {:?} err {:.1}",
            k.name,
            k.position.x,
            k.position.y,
            k.position.z,
            k.q.map(|v| (v * 1000.0).round() / 1000.0),
            k.tilt_error.to_degrees()
        );
    }
    let d = generate_demo(&s.robot, &p, DEFAULT_SEED).unwrap();
    let pc = Prechecker::new(&s.robot, &s.geometry, &d, &PrecheckLimits::default()).unwrap();
    let m = measure(&s.robot, &p, &d, 10).unwrap();
    println!("{m:?}");
    if std::env::args().any(|a| a == "-v") {
        for i in 0..d.len() {
            let v: Vec<f64> = (0..d.dim()).map(|j| d.channel(j)[i]).collect();
            let c = pc.pose_clearances(d.names(), &v).unwrap();
            println!(
                "t {:6.2} q {:?} self {:.4} table {:.4} bowls {:.4}",
                d.times()[i],
                v.iter()
                    .map(|x| (x * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>(),
                c.self_collision,
                c.table,
                c.bowls
            );
        }
    }
    // kinesthetic stats
    let n = d.len();
    let mut busy = [0usize; 7];
    for i in 1..n {
        let k = (0..6)
            .filter(|&j| (d.channel(j)[i] - d.channel(j)[i - 1]).abs() > 0.01)
            .count();
        busy[k] += 1;
    }
    println!(
        "busy {busy:?} at_most_two {} need {}",
        busy[..3].iter().sum::<usize>(),
        0.6 * (n - 1) as f64
    );
    for j in [0usize, 1, 3, 4] {
        let c = d.channel(j);
        let (mut best, mut run) = (0, 0);
        for i in 1..n {
            let om = (0..6).any(|k| k != j && (d.channel(k)[i] - d.channel(k)[i - 1]).abs() > 0.01);
            if (c[i] - c[i - 1]).abs() < 0.002 && om {
                run += 1;
                best = best.max(run);
            } else {
                run = 0;
            }
        }
        println!("flat {j}: {best}");
    }
    let r = pc.check(&d).unwrap();
    println!("--- demo");
    for l in r.lines() {
        println!("{l}");
    }
    let c = pc.candidate(0.1).unwrap();
    let r = pc.check(&c).unwrap();
    println!("--- delta 0.1");
    for l in r.lines() {
        println!("{l}");
    }
    let f = pc.find_max_delta(0.01).unwrap();
    println!("find_max {:?} {:?}", f.max_safe_delta, f.min_unsafe_delta);
}
