//! The pre-check's results: one [`CheckResult`] per [`Check`], the full
//! [`PrecheckReport`], [`FindMaxReport`] and [`PoseClearances`].

use serde::Serialize;

use super::limits::{PrecheckLimits, CLEARANCE_HORIZON};

/// One check of the pre-check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// Joint positions within the URDF limits (with the margin).
    JointPosition,
    /// Joint speeds within the URDF velocity limits.
    JointVelocity,
    /// Joint accelerations within the configured limit.
    JointAcceleration,
    /// No contact between robot bodies (moving against any other).
    SelfCollision,
    /// Arm and spoon against the table and the floor.
    Table,
    /// Arm and spoon against the bowls' walls and floors.
    Bowls,
    /// Spoon bowl centre's distance from the demo's at the same time.
    TipDeviation,
    /// Spoon bowl centre's speed.
    TipSpeed,
}

impl Check {
    /// Every check, in report order.
    pub const ALL: [Check; 8] = [
        Check::JointPosition,
        Check::JointVelocity,
        Check::JointAcceleration,
        Check::SelfCollision,
        Check::Table,
        Check::Bowls,
        Check::TipDeviation,
        Check::TipSpeed,
    ];

    /// The check's name in reports (snake case).
    pub fn name(self) -> &'static str {
        match self {
            Check::JointPosition => "joint_position",
            Check::JointVelocity => "joint_velocity",
            Check::JointAcceleration => "joint_acceleration",
            Check::SelfCollision => "self_collision",
            Check::Table => "table",
            Check::Bowls => "bowls",
            Check::TipDeviation => "tip_deviation",
            Check::TipSpeed => "tip_speed",
        }
    }
}

/// A failing item of a check: one joint or one pair of bodies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// The joint, or the pair `a vs b`.
    pub what: String,
    /// Its worst value (the check's unit).
    pub worst: f64,
    /// When (s, trajectory clock).
    pub at_s: f64,
}

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    /// Which check.
    pub check: Check,
    /// Whether the trajectory passes it.
    pub passed: bool,
    /// The worst value over the trajectory (in `unit`): the value closest to
    /// (or farthest past) the limit.
    pub worst: f64,
    /// When the worst value occurs (s, trajectory clock).
    pub at_s: f64,
    /// The limit it is compared with (in `unit`).
    pub limit: f64,
    /// `"<="` (the value must not exceed the limit) or `">="`.
    pub comparison: &'static str,
    /// Unit of `worst` and `limit` (`rad`, `rad/s`, `rad/s^2`, `m`, `cm`, `m/s`).
    pub unit: &'static str,
    /// What the worst value belongs to (joint, or pair of bodies) and how to read it.
    pub what: String,
    /// Every joint or pair that fails, worst first.
    pub violations: Vec<Violation>,
}

impl CheckResult {
    /// One line: `PASS|FAIL name worst ... at t ... limit ...`.
    pub fn line(&self) -> String {
        format!(
            "{} {:<18} worst {:>10.4} {:<7} at t = {:>7.3} s   limit {} {:.4} {}   ({})",
            if self.passed { "PASS" } else { "FAIL" },
            self.check.name(),
            self.worst,
            self.unit,
            self.at_s,
            self.comparison,
            self.limit,
            self.unit,
            self.what
        )
    }
}

/// A pair of bodies the self-collision check skips, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExcludedPair {
    /// First body (link name or `spoon`).
    pub a: String,
    /// Second body.
    pub b: String,
    /// `adjacent` or `touching at the demo's start`.
    pub reason: String,
}

/// The full outcome of a pre-check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrecheckReport {
    /// True when every check passes and the sampling was not capped.
    pub safe: bool,
    /// The checked trajectory's id ([`psps::Trajectory::content_hash`]): a run
    /// records it, so that anyone can see the pre-checked candidate is the
    /// one executed.
    pub candidate_id: String,
    /// One result per check, in [`Check::ALL`] order.
    pub checks: Vec<CheckResult>,
    /// The trajectory's channels.
    pub channels: Vec<String>,
    /// Number of waypoints.
    pub waypoints: usize,
    /// First and last waypoint time (s).
    pub span_s: [f64; 2],
    /// Number of poses sampled for the collision and tip checks.
    pub samples: usize,
    /// Bound on the motion of any point between two samples (m).
    pub max_point_step_m: f64,
    /// The thinnest shape (m) that bound is derived from.
    pub thinnest_shape_m: f64,
    /// True if an interval needed more than the sample cap: the
    /// between-samples guarantee does not hold (the report is then unsafe).
    pub sampling_capped: bool,
    /// Self-collision pairs skipped.
    pub excluded_pairs: Vec<ExcludedPair>,
    /// The limits used.
    pub limits: PrecheckLimits,
    /// Wall time of the check (s).
    pub elapsed_s: f64,
}

impl PrecheckReport {
    /// The checks that fail.
    pub fn failed(&self) -> Vec<Check> {
        self.checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| c.check)
            .collect()
    }

    /// The result of one check.
    pub fn result(&self, check: Check) -> Option<&CheckResult> {
        self.checks.iter().find(|c| c.check == check)
    }

    /// One line per check, then a verdict line.
    pub fn lines(&self) -> Vec<String> {
        let mut v: Vec<String> = self.checks.iter().map(CheckResult::line).collect();
        for c in self.checks.iter().filter(|c| !c.passed) {
            for x in c.violations.iter().take(5) {
                v.push(format!(
                    "     {}: {} = {:.4} {} at t = {:.3} s",
                    c.check.name(),
                    x.what,
                    x.worst,
                    c.unit,
                    x.at_s
                ));
            }
        }
        if self.sampling_capped {
            v.push("sampling capped: motion between samples not bounded; treated as unsafe".into());
        }
        v.push(format!(
            "{}: {} samples over {:.3}..{:.3} s (max point step {:.2} mm), {:.3} s",
            if self.safe { "SAFE" } else { "UNSAFE" },
            self.samples,
            self.span_s[0],
            self.span_s[1],
            self.max_point_step_m * 1000.0,
            self.elapsed_s
        ));
        v
    }

    /// The report as pretty JSON.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).expect("report serializes")
    }
}

/// One evaluation of [`super::Prechecker::find_max_delta`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeltaProbe {
    /// The delta tried (rad).
    pub delta: f64,
    /// Whether its candidate passed every check.
    pub safe: bool,
    /// The checks it failed (the first found; the search stops early).
    pub failed: Vec<Check>,
}

/// The outcome of [`super::Prechecker::find_max_delta`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FindMaxReport {
    /// Largest delta found whose candidate passes every check (rad); `None`
    /// if the demo itself (delta 0) fails.
    pub max_safe_delta: Option<f64>,
    /// Smallest delta found that fails (rad); `None` if even the straight-line
    /// limit passes.
    pub min_unsafe_delta: Option<f64>,
    /// Resolution of the bisection (rad): `min_unsafe - max_safe <= resolution`.
    pub resolution: f64,
    /// The delta beyond which the candidate is the least-squares straight line (rad).
    pub line_delta: f64,
    /// Every delta tried, in order.
    pub probes: Vec<DeltaProbe>,
    /// Wall time (s).
    pub elapsed_s: f64,
}

/// Clearances of one pose (m, signed: negative is a penetration), capped at
/// [`CLEARANCE_HORIZON`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseClearances {
    /// Least distance between a moving robot body and any other (not excluded).
    pub self_collision: f64,
    /// Least distance of a moving body to the table or floor.
    pub table: f64,
    /// Least distance of a moving body to a bowl's walls or floor.
    pub bowls: f64,
}

pub(super) fn empty_result(
    check: Check,
    unit: &'static str,
    cmp: &'static str,
    limit: f64,
    t0: f64,
) -> CheckResult {
    CheckResult {
        check,
        passed: true,
        worst: if cmp == ">=" { CLEARANCE_HORIZON } else { 0.0 },
        at_s: t0,
        limit,
        comparison: cmp,
        unit,
        what: "nothing to check".into(),
        violations: Vec::new(),
    }
}
