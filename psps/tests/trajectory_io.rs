//! Trajectory files: every malformed CSV is rejected with an error that says
//! where (line, and column where there is one), and a trajectory written as
//! CSV or JSON reads back bit for bit.

use psps::{Trajectory, TrajectoryError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn parse(text: &str) -> Result<Trajectory, TrajectoryError> {
    Trajectory::from_csv_reader(text.as_bytes(), "demo.csv")
}

fn err(text: &str) -> (TrajectoryError, String) {
    let e = parse(text).expect_err("should be rejected");
    let msg = e.to_string();
    assert!(msg.starts_with("demo.csv"), "names the file: {msg}");
    (e, msg)
}

const GOOD: &str = "t,a,b\n0,1,2\n0.1,1.5,2\n0.2,1.7,2.5\n0.3,1.8,3\n";

#[test]
fn good_file_parses() {
    let t = parse(GOOD).unwrap();
    assert_eq!(t.len(), 4);
    assert_eq!(t.names(), ["a", "b"]);
    assert_eq!(t.channel(1), [2.0, 2.0, 2.5, 3.0]);
    assert_eq!(t.times(), [0.0, 0.1, 0.2, 0.3]);
}

#[test]
fn nan_names_line_and_column() {
    let (e, msg) = err("t,a,b\n0,1,2\n0.1,1.5,NaN\n0.2,1.7,2.5\n0.3,1.8,3\n");
    match e {
        TrajectoryError::BadNumber {
            line, column, name, ..
        } => assert_eq!((line, column, name.as_str()), (3, 3, "b")),
        e => panic!("{e:?}"),
    }
    assert!(
        msg.contains("line 3, column 3") && msg.contains("`b`") && msg.contains("NaN"),
        "{msg}"
    );
}

#[test]
fn infinity_names_line_and_column() {
    for inf in ["inf", "-inf", "infinity", "1e400"] {
        let (e, msg) = err(&format!(
            "t,a,b\n0,1,2\n0.1,1.5,2\n0.2,{inf},2.5\n0.3,1.8,3\n"
        ));
        match e {
            TrajectoryError::BadNumber { line, column, .. } => assert_eq!((line, column), (4, 2)),
            e => panic!("{inf}: {e:?}"),
        }
        assert!(msg.contains("line 4, column 2"), "{msg}");
    }
}

#[test]
fn not_a_number_names_line_and_column() {
    let (e, _) = err("t,a,b\n0,1,2\n0.1,1.5,2\n0.2,1.7,2.5\nx,1.8,3\n");
    assert!(
        matches!(
            e,
            TrajectoryError::BadNumber {
                line: 5,
                column: 1,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn non_increasing_time_names_line() {
    for t2 in ["0.1", "0.05"] {
        let (e, msg) = err(&format!(
            "t,a,b\n0,1,2\n0.1,1.5,2\n{t2},1.7,2.5\n0.3,1.8,3\n"
        ));
        match e {
            TrajectoryError::NonIncreasingTime { line, t, prev, .. } => {
                assert_eq!(line, 4);
                assert_eq!(prev, 0.1);
                assert_eq!(t, t2.parse::<f64>().unwrap());
            }
            e => panic!("{e:?}"),
        }
        // The time column is column 1: the message says "time".
        assert!(msg.contains("line 4") && msg.contains("time"), "{msg}");
    }
}

#[test]
fn ragged_row_names_line_and_counts() {
    for row in ["0.2,1.7", "0.2,1.7,2.5,9", "0.2,1.7,2.5,"] {
        let (e, msg) = err(&format!("t,a,b\n0,1,2\n0.1,1.5,2\n{row}\n0.3,1.8,3\n"));
        match e {
            TrajectoryError::Ragged {
                line,
                expected,
                found,
                ..
            } => {
                assert_eq!((line, expected), (4, 3));
                assert_eq!(found, row.split(',').count());
            }
            e => panic!("{e:?}"),
        }
        assert!(msg.contains("line 4"), "{msg}");
    }
}

#[test]
fn empty_file() {
    for text in ["", "\n\n", "# only a comment\n", "t,a,b\n"] {
        let (e, _) = err(text);
        assert!(
            matches!(e, TrajectoryError::Empty { .. }),
            "{text:?}: {e:?}"
        );
    }
}

#[test]
fn duplicate_column_names_the_column() {
    let (e, msg) = err("t,a,b,a\n0,1,2,3\n0.1,1,2,3\n0.2,1,2,3\n0.3,1,2,3\n");
    assert!(matches!(e, TrajectoryError::Header { .. }), "{e:?}");
    assert!(
        msg.contains("line 1") && msg.contains("column 4") && msg.contains("`a`"),
        "{msg}"
    );
}

#[test]
fn header_must_start_with_t() {
    let (e, msg) = err("time,a\n0,1\n0.1,1\n0.2,1\n0.3,1\n");
    assert!(matches!(e, TrajectoryError::Header { .. }), "{e:?}");
    assert!(msg.contains("line 1") && msg.contains("`time`"), "{msg}");
    // A second `t` column is refused too (it would be ambiguous).
    let (_, msg) = err("t,a,t\n0,1,2\n0.1,1,2\n0.2,1,2\n0.3,1,2\n");
    assert!(msg.contains("column 3"), "{msg}");
    // And a header with no channels.
    let (e, _) = err("t\n0\n0.1\n0.2\n0.3\n");
    assert!(matches!(e, TrajectoryError::Header { .. }), "{e:?}");
}

#[test]
fn too_few_waypoints() {
    let (e, msg) = err("t,a\n0,1\n0.1,1\n0.2,1\n");
    assert!(
        matches!(e, TrajectoryError::TooShort { found: 3, .. }),
        "{e:?}"
    );
    assert!(
        msg.contains("3 waypoints") && msg.contains("at least 4"),
        "{msg}"
    );
}

#[test]
fn comments_and_blank_lines_keep_line_numbers() {
    let (e, _) = err("# recorded 2026-12-14\nt,a\n\n0,1\n0.1,oops\n0.2,1\n0.3,1\n");
    assert!(
        matches!(
            e,
            TrajectoryError::BadNumber {
                line: 5,
                column: 2,
                ..
            }
        ),
        "{e:?}"
    );
}

/// Random finite values spread over many binades (tiny, huge, negative,
/// negative zero) and strictly increasing, irregular times.
fn awkward(seed: u64) -> Trajectory {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 50;
    let mut t = Vec::with_capacity(n);
    let mut now = rng.random::<f64>() * 10.0 - 5.0;
    for _ in 0..n {
        t.push(now);
        now += rng.random::<f64>() * 0.3 + 1e-9;
    }
    let value = |rng: &mut ChaCha8Rng| loop {
        let x = match rng.random_range(0..4) {
            0 => f64::from_bits(rng.random::<u64>()),
            1 => rng.random::<f64>() * 2.0 - 1.0,
            2 => -0.0,
            _ => (rng.random::<f64>() - 0.5) * 10f64.powi(rng.random_range(-300..300)),
        };
        if x.is_finite() {
            return x;
        }
    };
    let channels = (0..3)
        .map(|_| (0..n).map(|_| value(&mut rng)).collect())
        .collect();
    let names = vec!["LShoulderPitch".into(), "x".into(), "y_px".into()];
    Trajectory::from_columns(t, names, channels, "<test>").unwrap()
}

fn same_bits(a: &Trajectory, b: &Trajectory) {
    assert_eq!(a.names(), b.names());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.times()), bits(b.times()));
    for j in 0..a.dim() {
        assert_eq!(bits(a.channel(j)), bits(b.channel(j)), "channel {j}");
    }
    assert_eq!(a.content_hash(), b.content_hash());
}

#[test]
fn csv_round_trip_is_bit_exact() {
    for seed in 0..20 {
        let a = awkward(seed);
        let mut buf = Vec::new();
        a.write_csv_to(&mut buf).unwrap();
        let b = Trajectory::from_csv_reader(buf.as_slice(), "<buf>").unwrap();
        same_bits(&a, &b);
    }
}

#[test]
fn json_round_trip_is_bit_exact() {
    for seed in 0..20 {
        let a = awkward(seed);
        let b = Trajectory::from_json_str(&a.to_json_string(), "<buf>").unwrap();
        same_bits(&a, &b);
    }
}

#[test]
fn files_round_trip_through_read() {
    let dir = std::env::temp_dir().join(format!("psps-trajectory-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = awkward(99);
    let csv = dir.join("demo.csv");
    a.write_csv(&csv).unwrap();
    same_bits(&a, &Trajectory::read(&csv).unwrap());
    let json = dir.join("demo.json");
    std::fs::write(&json, a.to_json_string()).unwrap();
    same_bits(&a, &Trajectory::read(&json).unwrap());
    let missing = dir.join("missing.csv");
    let e = Trajectory::read(&missing).unwrap_err();
    assert!(matches!(e, TrajectoryError::Io { .. }));
    assert!(e.to_string().contains("missing.csv"));
    std::fs::remove_dir_all(&dir).unwrap();
}
