//! The bounds a trajectory is held to, and their defaults.

use serde::Serialize;

use super::error::PrecheckError;

/// Clearances (signed distances, m) are computed up to this distance; a pair
/// farther apart is reported at this value.
pub const CLEARANCE_HORIZON: f64 = 0.03;

/// Default [`PrecheckLimits::acceleration_limit`] (rad/s²). Pepper publishes
/// no acceleration limits (fact sheet §7: MoveIt's `has_acceleration_limits:
/// false`); this is well above what a kinesthetic demonstration and its
/// smoothed candidates need, and catches jumps.
pub const DEFAULT_ACCELERATION_LIMIT: f64 = 20.0;
/// Default [`PrecheckLimits::max_penetration`] (m): 2 mm.
pub const DEFAULT_MAX_PENETRATION: f64 = 0.002;
/// Default [`PrecheckLimits::max_tip_deviation_cm`] (cm).
pub const DEFAULT_MAX_TIP_DEVIATION_CM: f64 = 10.0;
/// Default [`PrecheckLimits::max_tip_speed`] (m/s).
pub const DEFAULT_MAX_TIP_SPEED: f64 = 1.0;
/// Default [`PrecheckLimits::sample_rate_hz`] (Hz).
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 100.0;
/// Default [`PrecheckLimits::step_fraction`].
pub const DEFAULT_STEP_FRACTION: f64 = 0.5;
/// Default resolution of [`super::Prechecker::find_max_delta`] (rad).
pub const DEFAULT_FIND_MAX_RESOLUTION: f64 = 0.005;

/// The bounds the pre-check holds a trajectory to. `Default` gives the
/// documented defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrecheckLimits {
    /// Distance kept from each joint's URDF position limits (rad; for `LHand`
    /// the same number in its opening fraction). Default 0.
    pub position_margin: f64,
    /// Largest |d²q/dt²| of any channel (rad/s²). Default
    /// [`DEFAULT_ACCELERATION_LIMIT`].
    pub acceleration_limit: f64,
    /// Deepest allowed penetration of the arm or spoon into the table, the
    /// floor or a bowl's walls and floor (m). Default
    /// [`DEFAULT_MAX_PENETRATION`].
    pub max_penetration: f64,
    /// Deepest allowed penetration between two robot bodies (m). Default 0.
    pub max_self_penetration: f64,
    /// Largest distance of the spoon bowl's centre from the demo's at the same
    /// time (cm). Default [`DEFAULT_MAX_TIP_DEVIATION_CM`].
    pub max_tip_deviation_cm: f64,
    /// Largest speed of the spoon bowl's centre (m/s). Default
    /// [`DEFAULT_MAX_TIP_SPEED`].
    pub max_tip_speed: f64,
    /// Least sampling rate of the sampled checks (Hz). Default
    /// [`DEFAULT_SAMPLE_RATE_HZ`].
    pub sample_rate_hz: f64,
    /// Largest motion of any point between samples, as a fraction of the
    /// thinnest shape (dimensionless, in (0, 1]). Default
    /// [`DEFAULT_STEP_FRACTION`].
    pub step_fraction: f64,
}

impl Default for PrecheckLimits {
    fn default() -> Self {
        Self {
            position_margin: 0.0,
            acceleration_limit: DEFAULT_ACCELERATION_LIMIT,
            max_penetration: DEFAULT_MAX_PENETRATION,
            max_self_penetration: 0.0,
            max_tip_deviation_cm: DEFAULT_MAX_TIP_DEVIATION_CM,
            max_tip_speed: DEFAULT_MAX_TIP_SPEED,
            sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ,
            step_fraction: DEFAULT_STEP_FRACTION,
        }
    }
}

impl PrecheckLimits {
    /// Checks every field's range; the error names the field.
    pub fn validate(&self) -> Result<(), PrecheckError> {
        let bad =
            |field: &'static str, message: String| Err(PrecheckError::BadLimit { field, message });
        let nonneg = [
            ("position_margin", self.position_margin),
            ("max_penetration", self.max_penetration),
            ("max_self_penetration", self.max_self_penetration),
        ];
        for (f, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("must be a finite number >= 0, got {v}"));
            }
        }
        let pos = [
            ("acceleration_limit", self.acceleration_limit),
            ("max_tip_deviation_cm", self.max_tip_deviation_cm),
            ("max_tip_speed", self.max_tip_speed),
            ("sample_rate_hz", self.sample_rate_hz),
        ];
        for (f, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return bad(f, format!("must be a finite number > 0, got {v}"));
            }
        }
        if !(self.step_fraction > 0.0 && self.step_fraction <= 1.0) {
            return bad(
                "step_fraction",
                format!("must be in (0, 1], got {}", self.step_fraction),
            );
        }
        Ok(())
    }
}
