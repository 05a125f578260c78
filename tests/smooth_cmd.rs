//! `psps smooth`: the inner step alone.

use crate::util::{bundled_demo, psps, read_csv, tmp};

/// The candidate spends exactly its budget `delta² n` of the weighted distance
/// (endpoints weighted 1000), checked here from the two CSV files.
#[test]
fn smoothed_demo_meets_the_budget_with_equality() {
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
            "5",
            "--out",
            out.to_str().unwrap(),
        ],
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
    let o = psps(
        dir.path(),
        &[
            "smooth",
            "--demo",
            demo.to_str().unwrap(),
            "--delta",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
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
        let o = psps(
            dir.path(),
            &[
                "smooth",
                "--demo",
                demo.to_str().unwrap(),
                "--delta",
                "5",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        std::fs::read(out).unwrap()
    };
    assert_eq!(run(&bom, "a.csv"), run(&bundled_demo(), "b.csv"));
}
