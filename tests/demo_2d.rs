//! `psps demo-2d` and `psps judge` on the 2D task.

use crate::util::{bundled_demo, psps, tmp, write};

#[test]
fn demo_2d_regenerates_the_committed_demo_bit_for_bit() {
    let dir = tmp();
    let out = dir.path().join("d.csv");
    let o = psps(dir.path(), &["demo-2d", "--out", out.to_str().unwrap()]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("success"), "{}", o.stdout);
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(bundled_demo()).unwrap()
    );

    let other = dir.path().join("e.csv");
    let o = psps(
        dir.path(),
        &["demo-2d", "--seed", "5", "--out", other.to_str().unwrap()],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_ne!(std::fs::read(&other).unwrap(), std::fs::read(&out).unwrap());
    let j = psps(
        dir.path(),
        &["judge", "--trajectory", other.to_str().unwrap()],
    );
    assert_eq!(j.code, 0, "{}", j.stdout);
}

#[test]
fn judge_exits_1_on_a_failure_and_says_why() {
    let dir = tmp();
    // Straight right at y = 350 through the right bowl's left wall, which at
    // that height is at x = 468 + 22 * 80/100 = 485.6 px (bundled scene).
    let mut text = String::from("t,x,y\n");
    for i in 0..=30 {
        text += &format!("{},{},350\n", f64::from(i) * 0.1, 400 + 10 * i);
    }
    let p = write(dir.path(), "cross.csv", &text);
    let o = psps(dir.path(), &["judge", "--trajectory", p.to_str().unwrap()]);
    assert_eq!(o.code, 1, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .contains("FAILURE: crossed the right bowl's left wall at t = 0.86 s"),
        "{}",
        o.stdout
    );
}
