//! Recorded verdicts and their replay. Invariants: a recorded run replays to
//! the same verdicts, bit for bit; a candidate the file does not hold is a
//! loud `TeacherError::Failed` naming it; a bad line is an error naming the
//! line.

use std::time::{Duration, UNIX_EPOCH};

use psps::{Query, Teacher, TeacherError, Trajectory, Verdict};
use psps_oracles::human::HumanTeacher;
use psps_oracles::replay::ReplayTeacher;
use psps_oracles::verdicts::{
    read_verdicts, read_verdicts_from, RecordingTeacher, VerdictError, VerdictRecord, VerdictWriter,
};

fn demo() -> Trajectory {
    let times: Vec<f64> = (0..12).map(|i| i as f64 * 0.25).collect();
    let x: Vec<f64> = times.iter().map(|t| t * t).collect();
    let y: Vec<f64> = times.iter().map(|t| (3.0 * t).cos()).collect();
    Trajectory::from_columns(times, vec!["x".into(), "y".into()], vec![x, y], "demo").unwrap()
}

fn bumped(d: &Trajectory, k: f64) -> Trajectory {
    let x = d
        .channel(0)
        .iter()
        .enumerate()
        .map(|(i, v)| v + k * (i as f64 * 0.7).sin())
        .collect();
    d.with_channels(vec![x, d.channel(1).to_vec()]).unwrap()
}

/// A stand-in oracle: succeeds below delta 0.17, fails with a time and a mass above.
struct Threshold;
impl Teacher for Threshold {
    fn judge(&mut self, q: &Query<'_>) -> Result<Verdict, TeacherError> {
        let mass = 30.0 - 100.0 * q.delta;
        Ok(if q.delta < 0.17 {
            Verdict::success().with_measurement("target_mass_g", mass)
        } else {
            Verdict::failure("spilled")
                .with_failure_times(vec![q.delta * 10.0])
                .with_measurement("target_mass_g", mass)
                .with_measurement("unsettled", f64::NAN)
        })
    }
    fn judge_seeded(&mut self, q: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        let mut v = self.judge(q)?;
        v.success = seed.is_multiple_of(2);
        Ok(v)
    }
    fn name(&self) -> String {
        "threshold".into()
    }
}

/// The paper's six deltas (0.1 + 0.2 is not 0.3 in binary: keeps bits honest).
const DELTAS: [f64; 6] = [0.1, 0.2, 0.15, 0.175, 0.1625, 0.1 + 0.05625];

fn fixed_clock() -> psps_oracles::verdicts::Clock {
    let mut ms = 1_234_567_890_000u64;
    Box::new(move || {
        ms += 1000;
        UNIX_EPOCH + Duration::from_millis(ms)
    })
}

fn record_run(d: &Trajectory) -> (Vec<Verdict>, Vec<u8>) {
    let mut rec = RecordingTeacher::new(
        Threshold,
        VerdictWriter::new(Vec::new(), "<memory>"),
        "feeding-2d",
    )
    .with_clock(fixed_clock());
    let mut verdicts = Vec::new();
    for (i, &delta) in DELTAS.iter().enumerate() {
        let c = bumped(d, delta);
        verdicts.push(
            rec.judge(&Query {
                iteration: i,
                delta,
                candidate: &c,
                demo: d,
            })
            .unwrap(),
        );
    }
    assert_eq!(rec.name(), "threshold");
    assert_eq!(rec.writer().written(), 6);
    let (_, w) = rec.into_parts();
    (verdicts, w.into_inner())
}

#[test]
fn recorded_lines_hold_every_field() {
    let d = demo();
    let (_, bytes) = record_run(&d);
    let text = String::from_utf8(bytes).unwrap();
    assert_eq!(text.lines().count(), 6);
    assert!(text.ends_with('\n'));
    let recs = read_verdicts_from(text.as_bytes(), "<memory>").unwrap();
    let r = &recs[1];
    assert_eq!(r.scene, "feeding-2d");
    assert_eq!(r.candidate_id, bumped(&d, 0.2).content_hash());
    assert_eq!(r.iteration, 1);
    assert_eq!(r.delta, 0.2);
    assert!(!r.success);
    assert_eq!(r.failure_times, vec![2.0]);
    assert_eq!(r.teacher, "threshold");
    assert_eq!(r.reason, "spilled");
    assert_eq!(r.measurements["target_mass_g"], 30.0 - 100.0 * 0.2);
    assert!(
        r.measurements["unsettled"].is_nan(),
        "NaN is written as null and read back as NaN"
    );
    assert_eq!(r.seed, None);
    // the fixed clock ticks 1 s per verdict from 2009-02-13T23:31:30Z
    assert_eq!(recs[0].timestamp, "2009-02-13T23:31:31.000Z");
    assert_eq!(r.timestamp, "2009-02-13T23:31:32.000Z");
    assert_eq!(r.candidate.as_ref().unwrap(), &bumped(&d, 0.2));
    // the raw line is plain JSON with the documented keys
    let v: serde_json::Value = serde_json::from_str(text.lines().nth(1).unwrap()).unwrap();
    for key in [
        "scene",
        "candidate_id",
        "iteration",
        "delta",
        "success",
        "failure_times",
        "teacher",
        "measurements",
        "reason",
        "timestamp",
        "seed",
        "candidate",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert!(v["measurements"]["unsettled"].is_null());
}

#[test]
fn replay_reproduces_a_recorded_sequence_exactly() {
    let d = demo();
    let (original, bytes) = record_run(&d);
    let dir = std::env::temp_dir().join(format!("psps-replay-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("verdicts.jsonl");
    std::fs::write(&path, &bytes).unwrap();
    let mut replay = ReplayTeacher::from_path(&path).unwrap();
    assert_eq!(replay.name(), "replay");
    assert_eq!(replay.recorded_teachers(), ["threshold"]);
    let mut again = Vec::new();
    for (i, &delta) in DELTAS.iter().enumerate() {
        let c = bumped(&d, delta);
        again.push(
            replay
                .judge(&Query {
                    iteration: i,
                    delta,
                    candidate: &c,
                    demo: &d,
                })
                .unwrap(),
        );
    }
    // Verdict: PartialEq, but NaN != NaN; compare through bits.
    assert_eq!(again.len(), original.len());
    for (a, b) in again.iter().zip(&original) {
        assert_eq!(a.success, b.success);
        assert_eq!(a.reason, b.reason);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.failure_times), bits(&b.failure_times));
        let mbits = |v: &Verdict| {
            v.measurements
                .iter()
                .map(|(k, x)| (k.clone(), x.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(mbits(a), mbits(b));
    }
    // A replay recorded again writes the same records (but teacher = replay).
    let recs = read_verdicts(&path).unwrap();
    let mut rec2 = RecordingTeacher::new(
        ReplayTeacher::from_records(recs.clone(), "again"),
        VerdictWriter::new(Vec::new(), "<memory>"),
        "feeding-2d",
    )
    .with_clock(fixed_clock());
    for (i, &delta) in DELTAS.iter().enumerate() {
        let c = bumped(&d, delta);
        rec2.judge(&Query {
            iteration: i,
            delta,
            candidate: &c,
            demo: &d,
        })
        .unwrap();
    }
    let bytes2 = rec2.into_parts().1.into_inner();
    let recs2 = read_verdicts_from(bytes2.as_slice(), "again").unwrap();
    for (a, b) in recs.iter().zip(&recs2) {
        assert_eq!(b.teacher, "replay");
        let strip = |r: &VerdictRecord| {
            let mut r = r.clone();
            r.teacher.clear();
            r.measurements.remove("unsettled");
            r
        };
        assert_eq!(strip(a), strip(b));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unknown_candidate_fails_loudly() {
    let d = demo();
    let (_, bytes) = record_run(&d);
    let mut replay = ReplayTeacher::from_records(
        read_verdicts_from(bytes.as_slice(), "v.jsonl").unwrap(),
        "v.jsonl",
    );
    let stranger = bumped(&d, 0.3);
    let err = replay
        .judge(&Query {
            iteration: 7,
            delta: 0.3,
            candidate: &stranger,
            demo: &d,
        })
        .unwrap_err();
    let TeacherError::Failed(msg) = err else {
        panic!("expected Failed, got {err:?}");
    };
    assert!(msg.contains(&stranger.content_hash()), "{msg}");
    assert!(msg.contains("iteration 7"), "{msg}");
    assert!(msg.contains("delta 0.3"), "{msg}");
    assert!(msg.contains("v.jsonl"), "{msg}");
}

#[test]
fn repeated_and_seeded_judgements_replay_in_order() {
    let d = demo();
    let c = bumped(&d, 0.1);
    let q = Query {
        iteration: 0,
        delta: 0.1,
        candidate: &c,
        demo: &d,
    };
    // the same candidate judged by two people, one after the other: yes, then no
    let mut human = RecordingTeacher::new(
        HumanTeacher::new(std::io::Cursor::new(b"y\nn 1.5\n".to_vec()), Vec::new()),
        VerdictWriter::new(Vec::new(), "<memory>"),
        "feeding-2d",
    );
    human.judge(&q).unwrap();
    human.judge(&q).unwrap();
    let bytes = human.into_parts().1.into_inner();
    let mut replay =
        ReplayTeacher::from_records(read_verdicts_from(bytes.as_slice(), "m").unwrap(), "m");
    assert!(replay.judge(&q).unwrap().success);
    assert_eq!(replay.judge(&q).unwrap().failure_times, vec![1.5]);
    // used up: the last answer repeats
    assert!(!replay.judge(&q).unwrap().success);

    // seeded trials: seed 4 -> success, seed 7 -> failure (Threshold's rule)
    let mut rec = RecordingTeacher::new(Threshold, VerdictWriter::new(Vec::new(), "<memory>"), "s");
    rec.judge_seeded(&q, 7).unwrap();
    rec.judge_seeded(&q, 4).unwrap();
    let bytes = rec.into_parts().1.into_inner();
    let recs = read_verdicts_from(bytes.as_slice(), "s").unwrap();
    assert_eq!(recs[0].seed, Some(7));
    let mut replay = ReplayTeacher::from_records(recs, "s");
    assert!(replay.judge_seeded(&q, 4).unwrap().success);
    assert!(!replay.judge_seeded(&q, 7).unwrap().success);
    let err = replay.judge_seeded(&q, 5).unwrap_err();
    assert!(
        matches!(&err, TeacherError::Failed(m) if m.contains("seed(s) [7, 4], not seed 5")),
        "{err:?}"
    );
}

#[test]
fn a_bad_line_is_an_error_naming_the_line() {
    let d = demo();
    let (_, bytes) = record_run(&d);
    let text = String::from_utf8(bytes).unwrap();
    let first = text.lines().next().unwrap();
    // comments and blank lines are fine; line 4 is broken
    let bad = format!("# verdicts\n{first}\n\n{{\"scene\": \"x\", \"oops\n");
    let err = read_verdicts_from(bad.as_bytes(), "out/verdicts.jsonl").unwrap_err();
    assert!(
        matches!(err, VerdictError::Parse { line: 4, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string().starts_with("out/verdicts.jsonl: line 4: "),
        "{err}"
    );
    // a missing field
    let err = read_verdicts_from(&b"{\"scene\": \"x\"}\n"[..], "f").unwrap_err();
    assert!(
        err.to_string().contains("line 1") && err.to_string().contains("candidate_id"),
        "{err}"
    );
    // a stored candidate that does not hash to its id
    let other = bumped(&d, 0.5).content_hash();
    let first_id = read_verdicts_from(first.as_bytes(), "f").unwrap()[0]
        .candidate_id
        .clone();
    let tampered = first.replace(&first_id, &other);
    let err = read_verdicts_from(tampered.as_bytes(), "f").unwrap_err();
    assert!(
        matches!(err, VerdictError::IdMismatch { line: 1, .. }),
        "{err:?}"
    );
    // a stored candidate that is not a valid trajectory (times not increasing)
    let broken = first.replacen("\"times\":[0.0,0.25", "\"times\":[0.25,0.0", 1);
    assert_ne!(broken, first, "fixture: the times are where we expect");
    let err = read_verdicts_from(broken.as_bytes(), "f").unwrap_err();
    assert!(
        matches!(err, VerdictError::Parse { line: 1, .. }),
        "{err:?}"
    );
    // a missing file names the file
    let err = read_verdicts(std::path::Path::new("/nonexistent/verdicts.jsonl")).unwrap_err();
    assert!(
        err.to_string().starts_with("/nonexistent/verdicts.jsonl: "),
        "{err}"
    );
}

#[test]
fn records_without_candidates_and_appending_to_a_file() {
    let d = demo();
    let dir = std::env::temp_dir().join(format!("psps-append-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("verdicts.jsonl");
    let _ = std::fs::remove_file(&path);
    for delta in [0.1, 0.2] {
        let mut rec =
            RecordingTeacher::new(Threshold, VerdictWriter::append_to(&path).unwrap(), "x")
                .with_candidates(false);
        let c = bumped(&d, delta);
        rec.judge(&Query {
            iteration: 0,
            delta,
            candidate: &c,
            demo: &d,
        })
        .unwrap();
    }
    let recs = read_verdicts(&path).unwrap();
    assert_eq!(recs.len(), 2);
    assert!(recs.iter().all(|r| r.candidate.is_none()));
    assert!(!std::fs::read_to_string(&path)
        .unwrap()
        .contains("\"candidate\""));
    // the replay does not need the candidates, only their ids
    let mut replay = ReplayTeacher::from_records(recs, "x");
    let c = bumped(&d, 0.2);
    assert!(
        !replay
            .judge(&Query {
                iteration: 1,
                delta: 0.2,
                candidate: &c,
                demo: &d,
            })
            .unwrap()
            .success
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regression: `serde_json`'s default float parser (without its
/// `float_roundtrip` feature) reads `1.4095714864048923` as
/// `1.4095714864048925` (about 1 value in 9 of uniform [0, 3) is 1 ulp off),
/// which made stored candidates hash to another id. Records must read back
/// bit for bit.
#[test]
fn regression_serde_json_default_float_parse_is_not_exact() {
    let v = 1.409_571_486_404_892_3_f64;
    let d = demo();
    let mut x = d.channel(0).to_vec();
    x[3] = v;
    let c = d.with_channels(vec![x, d.channel(1).to_vec()]).unwrap();
    let q = Query {
        iteration: 0,
        delta: v,
        candidate: &c,
        demo: &d,
    };
    let verdict = Verdict::failure("x")
        .with_failure_times(vec![v])
        .with_measurement("m", v);
    let mut r = VerdictRecord::new("s", "t", &q, &verdict, UNIX_EPOCH);
    r.candidate = Some(c.clone());
    let line = r.to_json_line();
    assert!(line.contains("1.4095714864048923"), "{line}");
    let back = read_verdicts_from(line.as_bytes(), "l").unwrap().remove(0);
    assert_eq!(back.delta.to_bits(), v.to_bits());
    assert_eq!(back.failure_times[0].to_bits(), v.to_bits());
    assert_eq!(back.measurements["m"].to_bits(), v.to_bits());
    assert_eq!(
        back.candidate.as_ref().unwrap().channel(0)[3].to_bits(),
        v.to_bits()
    );
    assert_eq!(back, r);
    assert_eq!(back.timestamp, "1970-01-01T00:00:00.000Z");
}
