//! `psps smooth`: the inner step alone.

use crate::util::{bundled_demo, psps, read_csv, tmp, Output};

/// `psps smooth --demo DEMO --delta DELTA --out OUT` in `cwd`.
fn smooth(cwd: &std::path::Path, demo: &str, delta: &str, out: &str) -> Output {
    psps(
        cwd,
        &["smooth", "--demo", demo, "--delta", delta, "--out", out],
    )
}

/// The candidate spends exactly its budget `delta² n` of the weighted distance
/// (endpoints weighted 1000), checked here from the two CSV files.
#[test]
fn smoothed_demo_meets_the_budget_with_equality() {
    let dir = tmp();
    let out = dir.path().join("s.csv");
    let demo = bundled_demo();
    let o = smooth(
        dir.path(),
        demo.to_str().unwrap(),
        "5",
        out.to_str().unwrap(),
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (names, d) = read_csv(&demo);
    let (names2, s) = read_csv(&out);
    assert_eq!(names, names2);
    assert_eq!(d[0], s[0], "same times");
    let n = d[0].len();
    let mut dist = 0.0;
    for c in 1..3 {
        for i in 0..n {
            let w = if i == 0 || i == n - 1 { 1000.0 } else { 1.0 };
            dist += w * (d[c][i] - s[c][i]).powi(2);
        }
    }
    let budget = 25.0 * n as f64;
    assert!(
        (dist - budget).abs() / budget < 1e-6,
        "D = {dist}, budget {budget}"
    );
    assert!(crate::util::fd_roughness(&s) < crate::util::fd_roughness(&d) / 10.0);
}

#[test]
fn delta_zero_returns_the_demo() {
    let dir = tmp();
    let out = dir.path().join("s.csv");
    let demo = bundled_demo();
    let o = psps(
        dir.path(),
        &[
            "smooth",
            "--demo",
            demo.to_str().unwrap(),
            "--delta",
            "0",
            "--smoother",
            "discrete",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (_, d) = read_csv(&demo);
    let (_, s) = read_csv(&out);
    for c in 1..3 {
        for (a, b) in d[c].iter().zip(&s[c]) {
            assert!((a - b).abs() < 1e-9);
        }
    }
}

/// Issue 12: values that overflow double precision gave "NaN roughness"
/// and exit 0. They are bad input naming the file, and nothing is written.
#[test]
fn values_that_overflow_are_refused_naming_the_file() {
    let dir = tmp();
    let out = dir.path().join("s.csv");
    let mut text = "t,x,y\n".to_string();
    for i in 0..8 {
        let v = if i % 2 == 0 { 1e200 } else { -1e200 };
        text += &format!("{i},{v},1\n");
    }
    let demo = crate::util::write(dir.path(), "huge.csv", &text);
    let o = smooth(
        dir.path(),
        demo.to_str().unwrap(),
        "1",
        out.to_str().unwrap(),
    );
    crate::util::assert_bad_input(&o, &["huge.csv", "too large", "1e200"]);
    assert!(!o.stdout.contains("NaN") && !o.stderr.contains("NaN"));
    assert!(!out.exists(), "nothing written");
}

/// Issue 12: a CSV saved with a UTF-8 byte order mark (Excel, Notepad) had
/// its `t` column rejected; the mark is skipped, and the result is the one
/// of the same file without it.
#[test]
fn a_byte_order_mark_in_the_csv_header_is_accepted() {
    let dir = tmp();
    let plain = std::fs::read_to_string(bundled_demo()).unwrap();
    let bom = crate::util::write(dir.path(), "bom.csv", &format!("\u{feff}{plain}"));
    let run = |demo: &std::path::Path, out: &str| {
        let out = dir.path().join(out);
        let o = smooth(
            dir.path(),
            demo.to_str().unwrap(),
            "5",
            out.to_str().unwrap(),
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        std::fs::read(out).unwrap()
    };
    assert_eq!(run(&bom, "a.csv"), run(&bundled_demo(), "b.csv"));
}

/// A long, slow trajectory (1e5 waypoints, a few cycles over its whole
/// duration) smoothed almost to a line: the banded system is then near
/// singular and the smoother cannot meet `D = budget` to 1e-9.
fn stiff_demo(dir: &std::path::Path) -> std::path::PathBuf {
    let n = 100_000;
    let frac = |x: f64| x - x.floor();
    let mut t = vec![0.0];
    for i in 1..n {
        t.push(t[i - 1] + 0.1 * (0.5 + frac(i as f64 * 0.618_033_988_75)));
    }
    let dur = t[n - 1];
    let mut text = String::from("t,q\n");
    for (i, ti) in t.iter().enumerate() {
        let jitter = 0.02 * (2.0 * frac(i as f64 * 0.754_877_666) - 1.0);
        let y = (std::f64::consts::TAU * 1.3 * ti / dur).sin()
            + 0.3 * (std::f64::consts::TAU * 4.1 * ti / dur).cos()
            + jitter;
        text += &format!("{ti},{y}\n");
    }
    crate::util::write(dir, "stiff.csv", &text)
}

/// `D` of two CSVs with the default weights (endpoints 1000, 1 inside).
fn weighted_distance(a: &std::path::Path, b: &std::path::Path) -> f64 {
    let (_, a) = read_csv(a);
    let (_, b) = read_csv(b);
    let n = a[0].len();
    (1..a.len())
        .map(|j| {
            (0..n)
                .map(|i| {
                    let w = if i == 0 || i == n - 1 { 1000.0 } else { 1.0 };
                    w * (a[j][i] - b[j][i]).powi(2)
                })
                .sum::<f64>()
        })
        .sum()
}

/// Issue 12: the smoother reports when it misses its budget by more than
/// the 1e-9 it promises (here, checked apart from the two files), and says
/// nothing when it meets it.
#[test]
fn a_missed_budget_is_reported_on_stderr() {
    let dir = tmp();
    let demo = stiff_demo(dir.path());
    let run = |delta: &str| {
        let out = dir.path().join(format!("s-{delta}.csv"));
        let o = smooth(
            dir.path(),
            demo.to_str().unwrap(),
            delta,
            out.to_str().unwrap(),
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        let budget = delta.parse::<f64>().unwrap().powi(2) * 100_000.0;
        let rel = (weighted_distance(&demo, &out) - budget).abs() / budget;
        (o.stderr, rel)
    };
    let (err, rel) = run("0.3");
    assert!(rel > 1e-6, "the case misses: {rel:e}");
    assert!(
        err.contains("warning") && err.contains("misses the budget 9e3"),
        "{err}"
    );
    let (err, rel) = run("0.1");
    assert!(rel < 1e-9, "this one is met: {rel:e}");
    assert!(!err.contains("misses"), "{err}");
}
