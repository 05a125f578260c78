//! The human teacher driven through an in-memory "stdin": valid answers,
//! typos, failure times, times outside the trajectory, early end of input.
//! Invariant: no input line makes it panic; each candidate consumes answer
//! lines until one is valid; end of input is `TeacherError::Stopped`.

use std::io::Cursor;

use psps::{Query, Teacher, TeacherError, Trajectory};
use psps_oracles::human::{CandidateSummary, CsvPresenter, HumanTeacher};

/// A 2-channel demo on t = 0, 0.5, ..., 9 s (19 waypoints).
fn demo() -> Trajectory {
    let times: Vec<f64> = (0..19).map(|i| i as f64 * 0.5).collect();
    let x: Vec<f64> = times.iter().map(|t| 10.0 * t).collect();
    let y: Vec<f64> = times.iter().map(|t| (t * 1.3).sin() * 20.0).collect();
    Trajectory::from_columns(times, vec!["x".into(), "y".into()], vec![x, y], "demo").unwrap()
}

/// The demo shifted by `(dx, dy)` on every waypoint.
fn shifted(d: &Trajectory, dx: f64, dy: f64) -> Trajectory {
    let x = d.channel(0).iter().map(|v| v + dx).collect();
    let y = d.channel(1).iter().map(|v| v + dy).collect();
    d.with_channels(vec![x, y]).unwrap()
}

fn teacher(input: &str) -> HumanTeacher<'static, Cursor<Vec<u8>>, Vec<u8>> {
    HumanTeacher::new(Cursor::new(input.as_bytes().to_vec()), Vec::new())
}

fn output(t: &HumanTeacher<'static, Cursor<Vec<u8>>, Vec<u8>>) -> String {
    String::from_utf8(t.output().clone()).unwrap()
}

#[test]
fn valid_answers_in_any_case_and_spacing() {
    let d = demo();
    let c = shifted(&d, 1.0, 0.0);
    let mut t = teacher("y\n  YES \r\nN\n\tno\nNo\n");
    let q = Query {
        iteration: 0,
        delta: 0.1,
        candidate: &c,
        demo: &d,
    };
    let got: Vec<bool> = (0..5).map(|_| t.judge(&q).unwrap().success).collect();
    assert_eq!(got, [true, true, false, false, false]);
    assert_eq!(t.answered(), 5);
    assert_eq!(t.name(), "human");
    // five prompts, no complaint
    assert_eq!(output(&t).matches("success? [y / n").count(), 5);
    assert!(!output(&t).contains("not an answer"));
}

#[test]
fn typos_ask_again_then_the_valid_answer_counts() {
    let d = demo();
    let c = shifted(&d, 1.0, 0.0);
    let mut t = teacher("yse\nmaybe\n\nyes please\nn 2.5x\ny\n");
    let v = t
        .judge(&Query {
            iteration: 3,
            delta: 0.15625,
            candidate: &c,
            demo: &d,
        })
        .unwrap();
    assert!(v.success);
    assert!(v.failure_times.is_empty());
    let out = output(&t);
    // 1 initial prompt + 5 re-asks
    assert_eq!(out.matches("success? [y / n").count(), 6, "{out}");
    assert!(out.contains("`yse` is not an answer"), "{out}");
    assert!(out.contains("`maybe` is not an answer"), "{out}");
    assert!(out.contains("empty answer"), "{out}");
    assert!(out.contains("a success takes no times"), "{out}");
    assert!(out.contains("`2.5x` is not a time"), "{out}");
}

#[test]
fn failure_times_are_parsed_sorted_and_kept() {
    let d = demo();
    let c = shifted(&d, 0.0, 2.0);
    let mut t = teacher("n 4.0 2.5\nNO 0, 9\nn 1.25,3\n");
    let q = Query {
        iteration: 1,
        delta: 0.2,
        candidate: &c,
        demo: &d,
    };
    let v1 = t.judge(&q).unwrap();
    assert!(!v1.success);
    assert_eq!(v1.failure_times, vec![2.5, 4.0]);
    assert_eq!(v1.reason, "human: failure at 2.5, 4 s");
    // the end points of [t0, tn] = [0, 9] are inside
    assert_eq!(t.judge(&q).unwrap().failure_times, vec![0.0, 9.0]);
    assert_eq!(t.judge(&q).unwrap().failure_times, vec![1.25, 3.0]);
    let plain = teacher("n\n").judge(&q).unwrap();
    assert!(plain.failure_times.is_empty());
    assert_eq!(plain.reason, "human: failure");
}

#[test]
fn a_time_outside_the_trajectory_asks_again() {
    let d = demo();
    let c = shifted(&d, 0.0, 2.0);
    let mut t = teacher("n 9.5\nn -1\nn 2 12\nn 2\n");
    let v = t
        .judge(&Query {
            iteration: 2,
            delta: 0.15,
            candidate: &c,
            demo: &d,
        })
        .unwrap();
    assert_eq!(v.failure_times, vec![2.0]);
    let out = output(&t);
    assert_eq!(
        out.matches("outside the trajectory, which runs from 0 to 9.000 s")
            .count(),
        3,
        "{out}"
    );
    assert!(out.contains("time 9.5 s"), "{out}");
    assert!(out.contains("time 12 s"), "{out}");
}

#[test]
fn end_of_input_stops_cleanly() {
    let d = demo();
    let c = shifted(&d, 1.0, 0.0);
    let q = |it| Query {
        iteration: it,
        delta: 0.1,
        candidate: &c,
        demo: &d,
    };
    // nothing at all
    let err = teacher("").judge(&q(0)).unwrap_err();
    assert!(matches!(err, TeacherError::Stopped(_)), "{err:?}");
    // two answers for three candidates
    let mut t = teacher("y\nn 1\n");
    assert!(t.judge(&q(0)).unwrap().success);
    assert!(!t.judge(&q(1)).unwrap().success);
    match t.judge(&q(2)) {
        Err(TeacherError::Stopped(msg)) => {
            assert!(msg.contains("after 2 answer(s)"), "{msg}");
            assert!(msg.contains("iteration 2"), "{msg}");
        }
        other => panic!("expected Stopped, got {other:?}"),
    }
    // a typo and then the end: still Stopped, not an error
    let err = teacher("yess").judge(&q(0)).unwrap_err();
    assert!(matches!(err, TeacherError::Stopped(_)), "{err:?}");
    // a last line without a newline is still an answer
    assert!(teacher("y").judge(&q(0)).unwrap().success);
}

#[test]
fn quit_stops() {
    let d = demo();
    let q = Query {
        iteration: 4,
        delta: 0.1,
        candidate: &d,
        demo: &d,
    };
    let err = teacher("q\ny\n").judge(&q).unwrap_err();
    assert!(
        matches!(err, TeacherError::Stopped(ref m) if m.contains("quit")),
        "{err:?}"
    );
}

#[test]
fn invalid_utf8_is_a_typo_not_a_crash() {
    let d = demo();
    let q = Query {
        iteration: 0,
        delta: 0.1,
        candidate: &d,
        demo: &d,
    };
    let mut input = vec![0xff, 0xfe, b'\n'];
    input.extend_from_slice(b"y\n");
    let mut t = HumanTeacher::new(Cursor::new(input), Vec::new());
    assert!(t.judge(&q).unwrap().success);
}

#[test]
fn the_prompt_shows_delta_iteration_and_deviation() {
    let d = demo();
    // shift by (3, 4): RMS per waypoint sqrt(3^2 + 4^2) = 5, per channel 3 and 4
    let c = shifted(&d, 3.0, 4.0);
    let mut t = teacher("y\n").with_unit("px");
    t.judge(&Query {
        iteration: 5,
        delta: 0.15625,
        candidate: &c,
        demo: &d,
    })
    .unwrap();
    let out = output(&t);
    assert!(
        out.contains("--- iteration 5: delta = 0.15625 px ---"),
        "{out}"
    );
    assert!(out.contains(&c.content_hash()), "{out}");
    assert!(
        out.contains("19 waypoints, t = 0 .. 9.000 s (duration 9.000 s)"),
        "{out}"
    );
    assert!(out.contains("RMS per waypoint 5.000"), "{out}");
    assert!(out.contains("changed most on y, x"), "{out}");
}

#[test]
fn summary_numbers_match_a_hand_computation() {
    let d = demo();
    // x: +2 at one waypoint only (t = 3 s, index 6); y unchanged.
    let mut x = d.channel(0).to_vec();
    x[6] += 2.0;
    let c = d.with_channels(vec![x, d.channel(1).to_vec()]).unwrap();
    let s = CandidateSummary::of(&Query {
        iteration: 0,
        delta: 1.0,
        candidate: &c,
        demo: &d,
    });
    // RMS over 19 waypoints of a single 2: sqrt(4 / 19)
    let rms = (4.0f64 / 19.0).sqrt();
    assert!((s.rms_deviation.unwrap() - rms).abs() < 1e-15);
    assert!((s.channels[0].rms - rms).abs() < 1e-15);
    assert_eq!(s.channels[0].max_abs, 2.0);
    assert_eq!(s.channels[0].t_max, 3.0);
    assert_eq!(s.channels[1].rms, 0.0);
    let changed: Vec<&str> = s.most_changed().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(changed, ["x"]);
    // x of the demo is a straight line (second differences 0); a bump of 2 adds
    // 3 second differences -2.. : (2)^2 + (-4)^2 + (2)^2 = 24 to x, on top of y's.
    let yd2: f64 = d
        .channel(1)
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).powi(2))
        .sum();
    assert!((s.roughness_ratio.unwrap() - (yd2 + 24.0) / yd2).abs() < 1e-12);
    assert!(s.to_text().contains("1 channel(s) unchanged"));
}

#[test]
fn a_candidate_not_comparable_with_the_demo_is_still_asked() {
    let d = demo();
    let times: Vec<f64> = (0..5).map(|i| i as f64).collect();
    let c = Trajectory::from_columns(
        times,
        vec!["x".into(), "y".into()],
        vec![vec![0.0; 5], vec![1.0; 5]],
        "short",
    )
    .unwrap();
    let mut t = teacher("n 4\n");
    let v = t
        .judge(&Query {
            iteration: 0,
            delta: 0.1,
            candidate: &c,
            demo: &d,
        })
        .unwrap();
    assert_eq!(v.failure_times, vec![4.0]);
    assert!(output(&t).contains("5 waypoints and the demo 19"));
}

#[test]
fn presenters_add_lines_and_their_errors_do_not_stop_the_question() {
    let d = demo();
    let c = shifted(&d, 1.0, 1.0);
    let q = Query {
        iteration: 2,
        delta: 0.1,
        candidate: &c,
        demo: &d,
    };
    let mut calls = 0usize;
    let mut t = teacher("y\n").with_presenter(
        move |q: &Query<'_>,
              s: &CandidateSummary|
              -> Result<Vec<String>, Box<dyn std::error::Error + Send + Sync>> {
            calls += 1;
            Ok(vec![format!(
                "shown #{calls}: iteration {} id {}",
                q.iteration, s.candidate_id
            )])
        },
    );
    t.judge(&q).unwrap();
    assert!(output(&t).contains(&format!("shown #1: iteration 2 id {}", c.content_hash())));

    let mut t = teacher("n\n").with_presenter(
        |_: &Query<'_>,
         _: &CandidateSummary|
         -> Result<Vec<String>, Box<dyn std::error::Error + Send + Sync>> {
            Err("viewer not running".into())
        },
    );
    assert!(!t.judge(&q).unwrap().success);
    assert!(output(&t).contains("(could not show the candidate: viewer not running)"));

    // the CSV presenter writes a file that reads back as the candidate
    let dir = std::env::temp_dir().join(format!("psps-human-test-{}", std::process::id()));
    let mut t = teacher("y\n").with_presenter(CsvPresenter { dir: dir.clone() });
    t.judge(&q).unwrap();
    let path = dir.join(format!("candidate-2-{}.csv", c.content_hash()));
    assert!(output(&t).contains(&format!("candidate written to {}", path.display())));
    assert_eq!(Trajectory::read_csv(&path).unwrap(), c);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_whole_search_can_be_piped() {
    // The paper's sequence of verdicts on the 2D demo: ok, fail, ok, fail, fail, fail.
    let d = demo();
    let mut t = teacher("y\nn 3\ny\nn\nn 1.5 2\nn\n");
    let mut schedule = psps::PaperSchedule::paper(0.1).unwrap();
    let out = psps::search(
        &d,
        &psps::SearchConfig::default(),
        &mut schedule,
        &mut t,
        &mut |_| {},
    )
    .unwrap();
    let deltas: Vec<f64> = out.history.iter().map(|r| r.delta).collect();
    let paper = [0.1, 0.2, 0.15, 0.175, 0.1625, 0.15625];
    assert_eq!(deltas.len(), 6);
    for (got, want) in deltas.iter().zip(paper) {
        assert!((got - want).abs() < 1e-12, "{deltas:?}");
    }
    assert!((out.bracket.0 - 0.15).abs() < 1e-12);
    assert!((out.bracket.1.unwrap() - 0.15625).abs() < 1e-12);
    assert_eq!(out.history[4].verdict.failure_times, vec![1.5, 2.0]);
    assert!(out.stopped.is_none());
    // one more search on the same (now empty) input stops at once, keeping nothing
    let mut schedule = psps::PaperSchedule::paper(0.1).unwrap();
    let out = psps::search(
        &d,
        &psps::SearchConfig::default(),
        &mut schedule,
        &mut t,
        &mut |_| {},
    )
    .unwrap();
    assert!(out.history.is_empty());
    assert!(out.stopped.is_some());
}
