//! Schedules for noisy teachers on a synthetic teacher (no physics, no
//! smoother): a teacher with a known threshold `delta*` whose every answer
//! is flipped with probability `q`, independently (seeded). Majority
//! bisection recovers `delta*` (its final bracket contains it) far more often
//! than the paper's schedule, which any single wrong answer leads astray.

use psps::schedule::{MajorityBisection, PaperSchedule, Schedule};
use psps::trials::trial_seed;

/// Uniform in [0, 1) from a seed, a query index and a stream.
fn unit(seed: u64, i: usize, stream: u64) -> f64 {
    (trial_seed(seed, i as u64, stream) >> 11) as f64 / (1u64 << 53) as f64
}

/// Runs `queries` queries of `s` against the flip teacher; whether the final
/// bracket holds `dstar` (`lo <= dstar`, and `dstar < hi` when hi is known).
fn recovers(s: &mut dyn Schedule, dstar: f64, q: f64, seed: u64, queries: usize) -> bool {
    for i in 0..queries {
        let Some(d) = s.next_delta() else { break };
        let truth = d <= dstar;
        let flipped = unit(seed, i, 1) < q;
        s.observe(d, truth != flipped);
    }
    let (lo, hi) = s.bracket();
    lo <= dstar && hi.is_none_or(|h| dstar < h)
}

/// Recovery rates (paper, majority) over `seeds` thresholds drawn uniformly
/// in [0.03, 0.4] rad, delta0 = 0.1, `queries` queries each.
fn rates(q: f64, seeds: u64, queries: usize) -> (f64, f64) {
    let (mut paper, mut majority) = (0, 0);
    for seed in 0..seeds {
        let dstar = 0.03 + 0.37 * unit(seed, 0, 0);
        let mut p = PaperSchedule::paper(0.1).unwrap();
        let mut m = MajorityBisection::new(0.1, 2.0, 0.5, 3).unwrap();
        paper += usize::from(recovers(&mut p, dstar, q, seed, queries));
        majority += usize::from(recovers(&mut m, dstar, q, seed, queries));
    }
    let r = (paper as f64 / seeds as f64, majority as f64 / seeds as f64);
    eprintln!("flip q = {q}, {seeds} thresholds, {queries} queries: the bracket holds delta* in {:.1}% of paper runs, {:.1}% of majority runs", 100.0 * r.0, 100.0 * r.1);
    r
}

#[test]
fn majority_bisection_recovers_the_threshold_more_often_than_the_paper_under_flip_noise() {
    // 12 queries: the paper's six bisections twice over, or about five
    // majority decisions. A paper run recovers delta* only if all 12 answers
    // are right (0.9^12 = 0.28, 0.8^12 = 0.07); a majority of 3 is wrong at
    // 3q^2 - 2q^3 (2.8% and 10.4%) per decision.
    let (paper, majority) = rates(0.1, 2000, 12);
    assert!((0.22..0.36).contains(&paper), "paper {paper}");
    assert!(majority > 0.8, "majority {majority}");
    let (paper, majority) = rates(0.2, 2000, 12);
    assert!(paper < 0.15, "paper {paper}");
    assert!(
        majority > paper + 0.35,
        "majority {majority}, paper {paper}"
    );
    // A teacher who is never wrong: both always recover.
    assert_eq!(rates(0.0, 300, 12), (1.0, 1.0));
}

#[test]
fn majority_bisection_asks_each_delta_until_a_majority_and_moves_only_on_it() {
    // A perfect teacher with the paper's Pepper threshold (0.15): two
    // agreeing answers decide each delta, so 12 queries walk the paper's six.
    let mut m = MajorityBisection::new(0.1, 2.0, 0.5, 3).unwrap();
    let mut asked = Vec::new();
    for _ in 0..12 {
        let d = m.next_delta().unwrap();
        asked.push(d);
        m.observe(d, d <= 0.15 + 1e-9);
    }
    let want = [0.1, 0.2, 0.15, 0.175, 0.1625, 0.15625];
    for (k, w) in want.iter().enumerate() {
        assert!((asked[2 * k] - w).abs() < 1e-12 && asked[2 * k] == asked[2 * k + 1]);
    }
    let (lo, hi) = m.bracket();
    assert!((lo - 0.15).abs() < 1e-12 && (hi.unwrap() - 0.15625).abs() < 1e-12);
    assert_eq!(m.decided_success(), Some(Some(lo)));
    // Disagreement: a third vote, and the bracket waits for it.
    let mut m = MajorityBisection::new(0.1, 2.0, 0.5, 3).unwrap();
    m.observe(0.1, true);
    m.observe(0.1, false);
    assert_eq!((m.bracket(), m.next_delta()), ((0.0, None), Some(0.1)));
    m.observe(0.1, false);
    assert_eq!(
        (m.bracket(), m.next_delta()),
        ((0.0, Some(0.1)), Some(0.05))
    );
    assert_eq!(
        m.decided_success(),
        Some(None),
        "the minority success is not learned"
    );
    assert_eq!(m.name(), "majority(delta0=0.1,growth=2,split=0.5,votes=3)");
}

#[test]
fn one_vote_is_the_papers_schedule_and_even_votes_are_refused() {
    let mut p = PaperSchedule::paper(0.1).unwrap();
    let mut m = MajorityBisection::new(0.1, 2.0, 0.5, 1).unwrap();
    for i in 0..20 {
        let (a, b) = (p.next_delta(), m.next_delta());
        assert_eq!(a, b);
        let ok = unit(9, i, 2) < 0.5;
        p.observe(a.unwrap(), ok);
        m.observe(b.unwrap(), ok);
    }
    assert_eq!(p.bracket(), m.bracket());
    let e = MajorityBisection::new(0.1, 2.0, 0.5, 2).unwrap_err();
    assert_eq!(e.parameter, "votes");
    assert_eq!(
        MajorityBisection::new(0.1, 1.0, 0.5, 3)
            .unwrap_err()
            .parameter,
        "growth"
    );
}
