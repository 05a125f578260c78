//! Schedules: which delta the search asks about next, given the verdicts so far.
//!
//! A delta is the RMS deviation per waypoint the inner step may spend (rad or
//! px). Schedules assume that success is monotone in delta: a threshold
//! `delta*` below which candidates succeed (the paper's "perfect distance
//! function"). [`PaperSchedule`] is Algorithm 1; [`ProbabilisticBisection`]
//! and [`MajorityBisection`] are for teachers that answer wrongly now and then.

use crate::search::ConfigError;

/// Proposes deltas and learns from verdicts. Object safe: the search takes a
/// `&mut dyn Schedule`.
///
/// The search calls `next_delta`, judges the candidate, then `observe` with
/// the same delta, and reads `bracket` for its records.
pub trait Schedule {
    /// The next delta to try (rad or px, finite, >= 0), or `None` when the
    /// schedule's stopping rule says there is nothing worth asking.
    fn next_delta(&mut self) -> Option<f64>;
    /// Learns the teacher's verdict on the candidate made with `delta`.
    fn observe(&mut self, delta: f64, success: bool);
    /// The current bracket `[lo, hi]` of the threshold delta (hi `None` while
    /// unknown).
    fn bracket(&self) -> (f64, Option<f64>);
    /// A short description with the parameters, for records (e.g.
    /// `paper(delta0=0.1,growth=2,split=0.5)`).
    fn name(&self) -> String;
    /// Why `next_delta` returned `None`, when that is worth telling the user
    /// (the search records it in [`crate::SearchOutcome::stopped`]); `None`
    /// for a stopping rule the user asked for. Default: `None`.
    fn stop_reason(&self) -> Option<String> {
        None
    }
    /// For a schedule that does not take every verdict at its word (e.g.
    /// [`MajorityBisection`]): the delta it has decided succeeds, whose last
    /// successful candidate the search learns (`Some(None)`: none decided
    /// yet, the search keeps the demo). Default `None`: the search learns its
    /// last success (Algorithm 1).
    fn decided_success(&self) -> Option<Option<f64>> {
        None
    }
}

impl<S: Schedule + ?Sized> Schedule for Box<S> {
    fn next_delta(&mut self) -> Option<f64> {
        (**self).next_delta()
    }
    fn observe(&mut self, delta: f64, success: bool) {
        (**self).observe(delta, success)
    }
    fn bracket(&self) -> (f64, Option<f64>) {
        (**self).bracket()
    }
    fn name(&self) -> String {
        (**self).name()
    }
    fn stop_reason(&self) -> Option<String> {
        (**self).stop_reason()
    }
    fn decided_success(&self) -> Option<Option<f64>> {
        (**self).decided_success()
    }
}

/// Algorithm 1 of the paper: ask `delta0` first; after each success set
/// `lo = delta`, after each failure `hi = delta`; the next delta is
/// `delta * growth` while no failure is known, else `lo + split * (hi - lo)`.
///
/// With `delta0 = 0.1`, growth 2, split 0.5 and a teacher that succeeds iff
/// `delta <= 0.15`, six queries ask 0.1, 0.2, 0.15, 0.175, 0.1625, 0.15625 and
/// leave the bracket `[0.15, 0.15625]` (the paper's Pepper run).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperSchedule {
    delta0: f64,
    growth: f64,
    split: f64,
    stop_width: Option<f64>,
    next: f64,
    lo: f64,
    hi: Option<f64>,
}

/// The paper's growth factor while no failure is known.
pub const DEFAULT_GROWTH: f64 = 2.0;
/// The paper's split ratio: plain bisection.
pub const DEFAULT_SPLIT: f64 = 0.5;

impl PaperSchedule {
    /// A schedule starting at `delta0` (rad or px, positive, finite), growing
    /// by `growth` (> 1, finite; the paper's 2) until the first failure, then
    /// splitting the bracket at `split` (in (0, 1); 0.5 = bisection).
    /// Errors name the parameter (`delta0`, `growth`, `split`).
    pub fn new(delta0: f64, growth: f64, split: f64) -> Result<Self, ConfigError> {
        positive_delta("delta0", delta0)?;
        if !(growth.is_finite() && growth > 1.0) {
            return Err(ConfigError::new(
                "growth",
                format!("must be a finite number greater than 1, got {growth}"),
            ));
        }
        if !(split > 0.0 && split < 1.0) {
            return Err(ConfigError::new(
                "split",
                format!("must be strictly between 0 and 1, got {split}"),
            ));
        }
        Ok(Self {
            delta0,
            growth,
            split,
            stop_width: None,
            next: delta0,
            lo: 0.0,
            hi: None,
        })
    }

    /// The paper's schedule: growth 2, split 0.5.
    pub fn paper(delta0: f64) -> Result<Self, ConfigError> {
        Self::new(delta0, DEFAULT_GROWTH, DEFAULT_SPLIT)
    }

    /// A stopping rule: `next_delta` returns `None` once a failure is known
    /// and `hi - lo < width` (rad or px, positive, finite). Default: never
    /// stop (the search runs its `iterations`).
    pub fn with_stop_width(mut self, width: f64) -> Result<Self, ConfigError> {
        positive_delta("stop_width", width)?;
        self.stop_width = Some(width);
        Ok(self)
    }

    /// The first delta (rad or px).
    pub fn delta0(&self) -> f64 {
        self.delta0
    }

    /// The growth factor.
    pub fn growth(&self) -> f64 {
        self.growth
    }

    /// The split ratio.
    pub fn split(&self) -> f64 {
        self.split
    }
}

impl PaperSchedule {
    /// Whether the next delta would repeat one already asked: the bracket
    /// has no double strictly inside it at the split any more (about 52
    /// bisections after the first failure), or growth overflowed.
    fn exhausted(&self) -> bool {
        match self.hi {
            Some(hi) => !(self.next > self.lo && self.next < hi),
            None => !self.next.is_finite(),
        }
    }
}

impl Schedule for PaperSchedule {
    fn next_delta(&mut self) -> Option<f64> {
        if self.exhausted() {
            return None;
        }
        if let (Some(w), Some(hi)) = (self.stop_width, self.hi) {
            if hi - self.lo < w {
                return None;
            }
        }
        Some(self.next)
    }

    fn observe(&mut self, delta: f64, success: bool) {
        if success {
            self.lo = delta;
        } else {
            self.hi = Some(delta);
        }
        self.next = match self.hi {
            Some(hi) => self.lo + self.split * (hi - self.lo),
            None => delta * self.growth,
        };
    }

    fn bracket(&self) -> (f64, Option<f64>) {
        (self.lo, self.hi)
    }

    fn stop_reason(&self) -> Option<String> {
        if !self.exhausted() {
            return None;
        }
        Some(match self.hi {
            Some(hi) => format!(
                "the bracket [{}, {hi}] cannot be split any further in double precision; more iterations would repeat a delta",
                self.lo
            ),
            None => format!(
                "delta grew past the largest double (last success {}) with no failure",
                self.lo
            ),
        })
    }

    fn name(&self) -> String {
        format!(
            "paper(delta0={},growth={},split={})",
            self.delta0, self.growth, self.split
        )
    }
}

/// Probabilistic bisection (Waeber, Frazier & Henderson 2013, "Bisection
/// search with noisy responses", SIAM J. Control Optim. 51(3)) for a teacher
/// who gives the right verdict with probability `p` (> 0.5), independently
/// per query.
///
/// The threshold `delta*` has a uniform prior on `[0, delta_max]`. The model:
/// a candidate made with `delta` truly succeeds iff `delta <= delta*`, and the
/// teacher reports the truth with probability `p`. After a verdict at `x`, the
/// density on the side the verdict points to (`[x, delta_max]` for a success,
/// `[0, x)` for a failure) is multiplied by `p`, the other side by `1 - p`,
/// and renormalized. The query is the posterior median.
///
/// The posterior is kept exactly rather than on a grid: it is piecewise
/// constant with breakpoints at the past queries (at most one more segment
/// per query), so medians and quantiles are exact to rounding.
///
/// [`Schedule::bracket`] is the central credible interval holding `credible`
/// of the posterior mass (default 0.9); hi is always known, at most `delta_max`.
///
/// Safety: the first query is the prior median `delta_max / 2` unless
/// [`ProbabilisticBisection::with_first_query`] sets a smaller one.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbabilisticBisection {
    delta_max: f64,
    p: f64,
    credible: f64,
    stop_width: Option<f64>,
    first: Option<f64>,
    /// Segment boundaries, strictly increasing, `breaks[0] = 0`, last = `delta_max`.
    breaks: Vec<f64>,
    /// Probability mass of each segment (sums to 1; uniform density inside).
    mass: Vec<f64>,
}

/// Default probability that a noisy teacher's verdict is right.
pub const DEFAULT_PB_P: f64 = 0.8;
/// Default mass of the credible interval reported as the bracket.
pub const DEFAULT_PB_CREDIBLE: f64 = 0.9;

impl ProbabilisticBisection {
    /// A uniform prior on `[0, delta_max]` (rad or px, positive, finite) and
    /// a teacher right with probability `p` (strictly between 0.5 and 1; use
    /// [`PaperSchedule`] for a teacher who is never wrong). Errors name the
    /// parameter (`delta_max`, `p`).
    pub fn new(delta_max: f64, p: f64) -> Result<Self, ConfigError> {
        positive_delta("delta_max", delta_max)?;
        if !(p > 0.5 && p < 1.0) {
            return Err(ConfigError::new(
                "p",
                format!("the probability of a right verdict must be strictly between 0.5 and 1, got {p}"),
            ));
        }
        Ok(Self {
            delta_max,
            p,
            credible: DEFAULT_PB_CREDIBLE,
            stop_width: None,
            first: None,
            breaks: vec![0.0, delta_max],
            mass: vec![1.0],
        })
    }

    /// Asks `delta0` (in `(0, delta_max)`) first instead of the prior median.
    pub fn with_first_query(mut self, delta0: f64) -> Result<Self, ConfigError> {
        if !(delta0.is_finite() && delta0 > 0.0 && delta0 < self.delta_max) {
            return Err(ConfigError::new(
                "delta0",
                format!(
                    "must be a finite number in (0, delta_max = {}), got {delta0}",
                    self.delta_max
                ),
            ));
        }
        self.first = Some(delta0);
        Ok(self)
    }

    /// Sets the mass of the credible interval reported as the bracket (in (0, 1)).
    pub fn with_credible(mut self, credible: f64) -> Result<Self, ConfigError> {
        if !(credible > 0.0 && credible < 1.0) {
            return Err(ConfigError::new(
                "credible",
                format!("must be strictly between 0 and 1, got {credible}"),
            ));
        }
        self.credible = credible;
        Ok(self)
    }

    /// A stopping rule: `next_delta` returns `None` once the credible
    /// interval is narrower than `width` (rad or px, positive, finite).
    pub fn with_stop_width(mut self, width: f64) -> Result<Self, ConfigError> {
        positive_delta("stop_width", width)?;
        self.stop_width = Some(width);
        Ok(self)
    }

    /// The upper end of the prior's support (rad or px).
    pub fn delta_max(&self) -> f64 {
        self.delta_max
    }

    /// The modelled probability of a right verdict.
    pub fn p(&self) -> f64 {
        self.p
    }

    /// The posterior median of the threshold (rad or px).
    pub fn median(&self) -> f64 {
        self.quantile(0.5)
    }

    /// The posterior `q`-quantile of the threshold (`q` clamped to [0, 1]).
    pub fn quantile(&self, q: f64) -> f64 {
        let q = q.clamp(0.0, 1.0);
        let mut cum = 0.0;
        for (k, &m) in self.mass.iter().enumerate() {
            if m > 0.0 && cum + m >= q {
                let (a, b) = (self.breaks[k], self.breaks[k + 1]);
                let frac = ((q - cum) / m).clamp(0.0, 1.0);
                return a + frac * (b - a);
            }
            cum += m;
        }
        self.delta_max
    }

    /// The posterior as `(segment start, segment end, mass)` triples (rad or px).
    pub fn posterior(&self) -> Vec<(f64, f64, f64)> {
        self.mass
            .iter()
            .enumerate()
            .map(|(k, &m)| (self.breaks[k], self.breaks[k + 1], m))
            .collect()
    }

    /// Splits the segment containing `x` so that `x` is a breakpoint; returns its index.
    fn split_at(&mut self, x: f64) -> usize {
        if let Some(k) = self.breaks.iter().position(|&b| b == x) {
            return k;
        }
        // breaks[k] < x < breaks[k + 1]
        let k = self.breaks.iter().rposition(|&b| b < x).unwrap_or(0);
        let (a, b) = (self.breaks[k], self.breaks[k + 1]);
        let left = self.mass[k] * (x - a) / (b - a);
        let right = self.mass[k] - left;
        self.mass[k] = left;
        self.mass.insert(k + 1, right);
        self.breaks.insert(k + 1, x);
        k + 1
    }
}

impl Schedule for ProbabilisticBisection {
    fn next_delta(&mut self) -> Option<f64> {
        if let Some(w) = self.stop_width {
            let (lo, hi) = self.bracket();
            if hi.unwrap_or(self.delta_max) - lo < w {
                return None;
            }
        }
        Some(self.first.take().unwrap_or_else(|| self.median()))
    }

    fn observe(&mut self, delta: f64, success: bool) {
        if !delta.is_finite() {
            return;
        }
        let x = delta.clamp(0.0, self.delta_max);
        let k = self.split_at(x);
        // Segments k.. lie in [x, delta_max]: the side a success points to.
        let (above, below) = if success {
            (self.p, 1.0 - self.p)
        } else {
            (1.0 - self.p, self.p)
        };
        for (j, m) in self.mass.iter_mut().enumerate() {
            *m *= if j >= k { above } else { below };
        }
        let total: f64 = self.mass.iter().sum();
        if total > 0.0 && total.is_finite() {
            for m in &mut self.mass {
                *m /= total;
            }
        }
    }

    fn bracket(&self) -> (f64, Option<f64>) {
        let tail = 0.5 * (1.0 - self.credible);
        (self.quantile(tail), Some(self.quantile(1.0 - tail)))
    }

    fn name(&self) -> String {
        format!("pb(delta_max={},p={})", self.delta_max, self.p)
    }
}

/// Algorithm 1 with each delta asked again until one answer has a majority
/// of `votes` (odd): the repeated-query strategy of noisy binary search
/// (Feige, Raghavan, Peleg and Upfal 1994, "Computing with noisy
/// information", SIAM J. Comput. 23(5): repeat each comparison and take the
/// majority), for a teacher who answers wrongly now and then, independently
/// per query (a person, [`crate::Teacher`] models such as `flip:p=P`).
///
/// Every delta is asked at least `votes / 2 + 1` times (2 of 3 by default):
/// an answer is decided as soon as it has the majority, so a third query is
/// asked only when the first two disagree, i.e. near the threshold, where
/// disagreements happen. Only decided answers move the bracket, grow delta
/// or split the bracket (as [`PaperSchedule`]), and the search learns the
/// last decided success ([`Schedule::decided_success`]), never a minority
/// answer. With wrong answers at rate `q`, a decision is wrong at rate
/// `3q² - 2q³` for 3 votes (2.8% at q = 0.1), against `q` for Algorithm 1,
/// for at most 3 (on average about 2 + 2q) queries per decision.
#[derive(Debug, Clone, PartialEq)]
pub struct MajorityBisection {
    paper: PaperSchedule,
    votes: usize,
    successes: usize,
    failures: usize,
    decided: Option<f64>,
}

/// Default votes per delta of [`MajorityBisection`].
pub const DEFAULT_MAJORITY_VOTES: usize = 3;

impl MajorityBisection {
    /// Algorithm 1's `delta0`, `growth`, `split` ([`PaperSchedule::new`]),
    /// each delta decided by a majority of `votes` (odd, >= 1; 1 is
    /// Algorithm 1). Errors name the parameter.
    pub fn new(delta0: f64, growth: f64, split: f64, votes: usize) -> Result<Self, ConfigError> {
        if votes.is_multiple_of(2) {
            return Err(ConfigError::new(
                "votes",
                format!("must be odd (a majority must exist), got {votes}"),
            ));
        }
        Ok(Self {
            paper: PaperSchedule::new(delta0, growth, split)?,
            votes,
            successes: 0,
            failures: 0,
            decided: None,
        })
    }

    /// Votes per delta.
    pub fn votes(&self) -> usize {
        self.votes
    }

    /// The answers so far at the delta being asked: (successes, failures).
    pub fn tally(&self) -> (usize, usize) {
        (self.successes, self.failures)
    }
}

impl Schedule for MajorityBisection {
    fn next_delta(&mut self) -> Option<f64> {
        self.paper.next_delta()
    }

    fn observe(&mut self, delta: f64, success: bool) {
        if success {
            self.successes += 1;
        } else {
            self.failures += 1;
        }
        let need = self.votes / 2 + 1;
        if self.successes >= need || self.failures >= need {
            let ok = self.successes >= need;
            if ok {
                self.decided = Some(delta);
            }
            self.paper.observe(delta, ok);
            self.successes = 0;
            self.failures = 0;
        }
    }

    fn bracket(&self) -> (f64, Option<f64>) {
        self.paper.bracket()
    }

    fn stop_reason(&self) -> Option<String> {
        self.paper.stop_reason()
    }

    fn decided_success(&self) -> Option<Option<f64>> {
        Some(self.decided)
    }

    fn name(&self) -> String {
        format!(
            "majority(delta0={},growth={},split={},votes={})",
            self.paper.delta0, self.paper.growth, self.paper.split, self.votes
        )
    }
}

/// `Ok` if `value` is a positive finite distance (rad or px); otherwise an
/// error naming `parameter`.
fn positive_delta(parameter: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            parameter,
            format!("must be a positive finite number (rad or px), got {value}"),
        ))
    }
}
