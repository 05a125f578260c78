//! Agreement statistics against hand-computed values: Cohen's kappa on
//! textbook tables, its degenerate cases, pairing of verdict files, and the
//! best-matching threshold fraction with its tie rules.

use psps_oracles::agreement::{
    best_threshold, confusion_at, confusion_of, pair_records, AgreementError, Confusion,
    MassSample, ThresholdGrid,
};
use psps_oracles::verdicts::VerdictRecord;

/// A table with A as rows: (yes/yes, yes/no, no/yes, no/no).
fn table(yy: usize, yn: usize, ny: usize, nn: usize) -> Confusion {
    Confusion {
        tp: yy,
        fn_: yn,
        fp: ny,
        tn: nn,
    }
}

#[test]
fn kappa_of_the_classic_two_by_two() {
    // 20 yes/yes, 5 yes/no, 10 no/yes, 15 no/no: p_o = 35/50 = 0.7,
    // A yes 25/50, B yes 30/50, p_e = 0.5*0.6 + 0.5*0.4 = 0.5, kappa = 0.2/0.5 = 0.4.
    let c = table(20, 5, 10, 15);
    assert_eq!(c.total(), 50);
    assert!((c.agreement().unwrap() - 0.7).abs() < 1e-15);
    assert!((c.expected_agreement().unwrap() - 0.5).abs() < 1e-15);
    assert!((c.kappa().unwrap() - 0.4).abs() < 1e-15);
}

#[test]
fn kappa_of_two_more_hand_computed_tables() {
    // 45, 15, 25, 15: p_o = 0.6, p_e = 0.6*0.7 + 0.4*0.3 = 0.54, kappa = 0.06/0.46
    assert!((table(45, 15, 25, 15).kappa().unwrap() - 0.06 / 0.46).abs() < 1e-12);
    // 25, 35, 5, 35: p_o = 0.6, p_e = 0.6*0.3 + 0.4*0.7 = 0.46, kappa = 0.14/0.54
    assert!((table(25, 35, 5, 35).kappa().unwrap() - 0.14 / 0.54).abs() < 1e-12);
    // perfect agreement with both answers present: 1; perfect disagreement, balanced: -1
    assert_eq!(table(3, 0, 0, 4).kappa(), Some(1.0));
    assert_eq!(table(0, 5, 5, 0).kappa(), Some(-1.0));
}

#[test]
fn kappa_degenerate_cases() {
    // empty: nothing defined
    let e = Confusion::default();
    assert_eq!(
        (e.agreement(), e.expected_agreement(), e.kappa()),
        (None, None, None)
    );
    // both always "success" (or always "failure"): p_o = p_e = 1, kappa undefined
    for c in [table(7, 0, 0, 0), table(0, 0, 0, 7)] {
        assert_eq!(c.agreement(), Some(1.0));
        assert_eq!(c.expected_agreement(), Some(1.0));
        assert_eq!(c.kappa(), None, "{c:?}");
    }
    // one always success, the other always failure: p_o = p_e = 0, kappa 0
    assert_eq!(table(0, 6, 0, 0).kappa(), Some(0.0));
    assert_eq!(table(0, 0, 6, 0).kappa(), Some(0.0));
    // B constant, A mixed: p_e = p_o, kappa 0
    assert_eq!(table(3, 0, 2, 0).kappa(), Some(0.0));
}

#[test]
fn confusion_counts_with_a_as_reference() {
    let c = Confusion::from_pairs([
        (true, true),
        (true, false),
        (true, false),
        (false, true),
        (false, false),
        (false, false),
        (false, false),
    ]);
    assert_eq!(c, table(1, 2, 1, 3));
    assert_eq!(
        serde_json::to_value(c).unwrap(),
        serde_json::json!({"tp":1,"fp":1,"fn":2,"tn":3})
    );
}

fn rec(id: &str, success: bool, seed: Option<u64>) -> VerdictRecord {
    VerdictRecord {
        scene: "feeding-2d".into(),
        candidate_id: id.into(),
        iteration: 0,
        delta: 0.1,
        success,
        failure_times: vec![],
        teacher: "t".into(),
        measurements: Default::default(),
        reason: String::new(),
        timestamp: String::new(),
        seed,
        provenance: None,
        candidate: None,
    }
}

#[test]
fn pairing_by_candidate_id_and_seed() {
    let a = vec![
        rec("a", true, None),
        rec("b", false, None),
        rec("c", true, None),
        rec("a", false, None),
        rec("s", true, Some(1)),
    ];
    let b = vec![
        rec("b", false, None),
        rec("a", true, None),
        rec("d", true, None),
        rec("s", false, Some(2)),
        rec("s", true, Some(1)),
    ];
    let p = pair_records(&a, &b);
    // a#1 <-> b[1]; b <-> b[0]; the second "a" has no second partner; s/1 <-> b[4]
    assert_eq!(p.pairs, vec![(0, 1), (1, 0), (4, 4)]);
    assert_eq!(p.only_a, vec![2, 3]);
    assert_eq!(p.only_b, vec![2, 3]);
    assert_eq!(confusion_of(&a, &b, &p), table(2, 0, 0, 1));
}

fn samples(yes: &[f64], no: &[f64]) -> Vec<MassSample> {
    yes.iter()
        .map(|&m| MassSample {
            reference_success: true,
            mass_g: m,
        })
        .chain(no.iter().map(|&m| MassSample {
            reference_success: false,
            mass_g: m,
        }))
        .collect()
}

#[test]
fn grid_values() {
    let v = ThresholdGrid::default().values().unwrap();
    assert_eq!(v.len(), 91);
    assert_eq!(v[0], 0.05);
    assert_eq!(v[12], 0.17);
    assert_eq!(v[45], 0.5);
    assert_eq!(v[90], 0.95);
    let bad = ThresholdGrid {
        start: 0.5,
        stop: 0.1,
        step: 0.01,
    };
    assert!(matches!(bad.values(), Err(AgreementError::BadGrid { .. })));
}

#[test]
fn a_separating_gap_gives_its_middle() {
    // demo 30 g; the human said yes at 16, 18, 20 g and no at 5, 10, 12 g.
    // "mass >= f * 30" matches all six iff 12 < 30 f <= 16, i.e. f in (0.4, 0.5333]:
    // grid 0.41 ..= 0.53, midpoint 0.47.
    let s = samples(&[20.0, 18.0, 16.0], &[10.0, 12.0, 5.0]);
    let fit = best_threshold(&s, 30.0, &ThresholdGrid::default()).unwrap();
    assert_eq!(fit.interval, (0.41, 0.53));
    assert!((fit.fraction - 0.47).abs() < 1e-12);
    assert_eq!((fit.agreements, fit.total, fit.skipped), (6, 6, 0));
    assert_eq!(fit.agreement, 1.0);
    assert_eq!(fit.kappa, Some(1.0));
    assert_eq!(fit.best_intervals, vec![(0.41, 0.53)]);
    assert_eq!(fit.curve.len(), 91);
    // at f = 0.05 everything is predicted success: the 3 yes agree
    assert_eq!(fit.curve[0].agreements, 3);
}

#[test]
fn ties_between_runs_go_to_the_one_nearest_one_half() {
    // demo 100 g; yes at 40.5 and 80.5, no at 20.5 and 60.5.
    // agreements: 3 for f in (0.205, 0.405] and in (0.605, 0.805], 2 elsewhere.
    // runs [0.21, 0.40] (midpoint 0.305, 0.195 from 0.5) and [0.61, 0.80] (0.705, 0.205 away).
    let s = samples(&[40.5, 80.5], &[20.5, 60.5]);
    let fit = best_threshold(&s, 100.0, &ThresholdGrid::default()).unwrap();
    assert_eq!(fit.best_intervals, vec![(0.21, 0.40), (0.61, 0.80)]);
    assert_eq!(fit.interval, (0.21, 0.40));
    assert!((fit.fraction - 0.305).abs() < 1e-12);
    assert_eq!(fit.agreements, 3);
    // equally near: runs [0.21, 0.39] and [0.61, 0.79], both 0.2 from 0.5 -> the lower
    let s = samples(&[39.5, 79.5], &[20.5, 60.5]);
    let fit = best_threshold(&s, 100.0, &ThresholdGrid::default()).unwrap();
    assert_eq!(fit.best_intervals, vec![(0.21, 0.39), (0.61, 0.79)]);
    assert_eq!(fit.interval, (0.21, 0.39));
    assert!((fit.fraction - 0.3).abs() < 1e-12);
}

#[test]
fn a_midpoint_in_a_dip_falls_back_to_a_grid_value() {
    // demo 100 g. no@39.5 and yes@41.5 agree (2) only for f in (0.395, 0.415]:
    // grid 0.40 and 0.41. yes@40.3 and no@40.7 give 1 for f <= 0.403, 0 in
    // (0.403, 0.407], 1 above. So 3 agreements at 0.40 and 0.41, 2 at the
    // midpoint 0.405: the reported fraction is 0.40 (nearest grid value, lower on a tie).
    let s = samples(&[41.5, 40.3], &[39.5, 40.7]);
    let fit = best_threshold(&s, 100.0, &ThresholdGrid::default()).unwrap();
    assert_eq!(fit.best_intervals, vec![(0.40, 0.41)]);
    assert_eq!(fit.fraction, 0.40);
    assert_eq!(fit.agreements, 3);
    assert_eq!(
        confusion_at(&s, 100.0, 0.405).tp + confusion_at(&s, 100.0, 0.405).tn,
        2
    );
}

#[test]
fn threshold_is_inclusive_and_bad_inputs_are_errors() {
    // 15 g is exactly half of 30 g: success at f = 0.5
    let s = samples(&[15.0], &[]);
    assert_eq!(confusion_at(&s, 30.0, 0.5), table(1, 0, 0, 0));
    assert_eq!(
        best_threshold(&s, 0.0, &ThresholdGrid::default()),
        Err(AgreementError::BadDemoMass(0.0))
    );
    let nan = samples(&[f64::NAN], &[f64::INFINITY]);
    assert_eq!(
        best_threshold(&nan, 30.0, &ThresholdGrid::default()),
        Err(AgreementError::NoSamples { skipped: 2 })
    );
    // NaN masses are skipped, not counted
    let mixed = samples(&[20.0, f64::NAN], &[5.0]);
    let fit = best_threshold(&mixed, 30.0, &ThresholdGrid::default()).unwrap();
    assert_eq!((fit.total, fit.skipped, fit.agreements), (2, 1, 2));
}
