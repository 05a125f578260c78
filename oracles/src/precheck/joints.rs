//! The analytic joint checks (position, velocity, acceleration), exact on
//! each channel's natural cubic spline, and the channels of a trajectory
//! with their levers.

use psps::{CubicSpline, Trajectory};
use psps_sim::robot::{JointKind, RobotModel};

use super::bodies::{self, Body};
use super::error::PrecheckError;
use super::limits::PrecheckLimits;
use super::report::{empty_result, Check, CheckResult, Violation};
use super::spline;

/// A driven channel.
pub(super) struct Channel {
    pub(super) joint: usize,
    pub(super) spline: CubicSpline,
    pub(super) name: String,
    pub(super) lower: f64,
    pub(super) upper: f64,
    pub(super) velocity: f64,
    /// Bound on the speed (m/s) of any point per unit joint speed (rad/s): m.
    pub(super) lever: f64,
}

/// Channels of a trajectory, with their levers over the robot's `bodies`.
pub(super) fn channels(
    m: &RobotModel,
    bodies: &[Body],
    traj: &Trajectory,
    label: &str,
) -> Result<Vec<Channel>, PrecheckError> {
    let mut out = Vec::with_capacity(traj.dim());
    for (k, name) in traj.names().iter().enumerate() {
        let ji = m
            .joint_index(name)
            .filter(|&i| m.joints()[i].is_moving())
            .ok_or_else(|| PrecheckError::UnknownJoint {
                trajectory: label.to_string(),
                channel: name.clone(),
                robot: m.name().to_string(),
                known: m
                    .joints()
                    .iter()
                    .filter(|j| j.is_moving())
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        let j = &m.joints()[ji];
        if j.mimic.is_some() {
            return Err(PrecheckError::MimicChannel {
                trajectory: label.to_string(),
                channel: name.clone(),
            });
        }
        // the joint itself and the mimic joints it drives
        let mut lever = joint_lever(m, bodies, ji);
        for (mi, mj) in m.joints().iter().enumerate() {
            if let Some(mm) = &mj.mimic {
                if mm.joint == *name {
                    lever += mm.multiplier.abs() * joint_lever(m, bodies, mi);
                }
            }
        }
        out.push(Channel {
            joint: ji,
            spline: CubicSpline::natural(traj.times(), traj.channel(k)),
            name: name.clone(),
            lower: j.lower,
            upper: j.upper,
            velocity: j.velocity,
            lever,
        });
    }
    Ok(out)
}

/// Bound on |d p / d q_j| over every point of every body that joint `ji`
/// moves (m per rad; 1 for a prismatic joint with bodies below it).
fn joint_lever(m: &RobotModel, bodies: &[Body], ji: usize) -> f64 {
    let j = &m.joints()[ji];
    let child = m.link_index(&j.child).expect("child link exists");
    let mut r: f64 = 0.0;
    for b in bodies {
        let d = if b.link == child {
            Some(b.reach)
        } else {
            bodies::chain_length(m, child, b.link).map(|c| c + b.reach)
        };
        if let Some(d) = d {
            r = r.max(if j.kind == JointKind::Prismatic {
                1.0
            } else {
                d
            });
        }
    }
    r
}

/// The analytic joint checks: (position, velocity, acceleration).
pub(super) fn joint_checks(chans: &[Channel], limits: &PrecheckLimits) -> [CheckResult; 3] {
    let margin = limits.position_margin;
    let mut cand = Vec::new();
    // position: least room to the (shrunk) limits
    let mut pos_items: Vec<(String, f64, f64, f64, &'static str)> = Vec::new(); // (joint, value, t, bound, cmp)
    let mut vel_items: Vec<(String, f64, f64, f64)> = Vec::new(); // (joint, |v|, t, limit)
    let mut acc_items: Vec<(String, f64, f64)> = Vec::new();
    for c in chans {
        let n = c.spline.knots().len();
        let lo = c.lower + margin;
        let hi = c.upper - margin;
        let mut best_room = f64::INFINITY;
        let mut best = (0.0, 0.0, hi, "<=");
        let mut vbest = (0.0, c.spline.knots()[0]);
        for i in 0..n - 1 {
            cand.clear();
            spline::value_candidates(&c.spline, i, &mut cand);
            for &t in &cand {
                let v = c.spline.eval(t);
                if hi - v < best_room {
                    best_room = hi - v;
                    best = (v, t, hi, "<=");
                }
                if v - lo < best_room {
                    best_room = v - lo;
                    best = (v, t, lo, ">=");
                }
            }
            cand.clear();
            spline::deriv_candidates(&c.spline, i, &mut cand);
            for &t in &cand {
                let v = c.spline.deriv(t).abs();
                if v > vbest.0 {
                    vbest = (v, t);
                }
            }
        }
        if c.lower.is_finite() || c.upper.is_finite() {
            pos_items.push((c.name.clone(), best.0, best.1, best.2, best.3));
        }
        if c.velocity > 0.0 {
            vel_items.push((c.name.clone(), vbest.0, vbest.1, c.velocity));
        }
        let (k, mv) = c
            .spline
            .second_derivatives()
            .iter()
            .enumerate()
            .map(|(k, m)| (k, m.abs()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        acc_items.push((c.name.clone(), mv, c.spline.knots()[k]));
    }
    let t0 = chans.first().map(|c| c.spline.knots()[0]).unwrap_or(0.0);
    // position
    let room = |x: &(String, f64, f64, f64, &'static str)| {
        if x.4 == "<=" {
            x.3 - x.1
        } else {
            x.1 - x.3
        }
    };
    let mut pos_viol: Vec<Violation> = pos_items
        .iter()
        .filter(|x| room(x) < 0.0)
        .map(|x| Violation {
            what: x.0.clone(),
            worst: x.1,
            at_s: x.2,
        })
        .collect();
    pos_viol.sort_by(|a, b| {
        let ra = pos_items
            .iter()
            .find(|x| x.0 == a.what)
            .map(room)
            .unwrap_or(0.0);
        let rb = pos_items
            .iter()
            .find(|x| x.0 == b.what)
            .map(room)
            .unwrap_or(0.0);
        ra.total_cmp(&rb)
    });
    let pw = pos_items.iter().min_by(|a, b| room(a).total_cmp(&room(b)));
    let position = match pw {
        Some(x) => CheckResult {
            check: Check::JointPosition,
            passed: pos_viol.is_empty(),
            worst: x.1,
            at_s: x.2,
            limit: x.3,
            comparison: x.4,
            unit: "rad",
            what: format!(
                "{} {} limit, margin {} rad; room {:.4} rad",
                x.0,
                if x.4 == "<=" { "upper" } else { "lower" },
                margin,
                room(x)
            ),
            violations: pos_viol,
        },
        None => empty_result(Check::JointPosition, "rad", "<=", 0.0, t0),
    };
    // velocity: the joint with the highest fraction of its limit
    let ratio = |x: &(String, f64, f64, f64)| x.1 / x.3;
    let mut vel_viol: Vec<Violation> = vel_items
        .iter()
        .filter(|x| x.1 > x.3)
        .map(|x| Violation {
            what: format!("{} (limit {} rad/s)", x.0, x.3),
            worst: x.1,
            at_s: x.2,
        })
        .collect();
    vel_viol.sort_by(|a, b| b.worst.total_cmp(&a.worst));
    let velocity = match vel_items
        .iter()
        .max_by(|a, b| ratio(a).total_cmp(&ratio(b)))
    {
        Some(x) => CheckResult {
            check: Check::JointVelocity,
            passed: vel_viol.is_empty(),
            worst: x.1,
            at_s: x.2,
            limit: x.3,
            comparison: "<=",
            unit: "rad/s",
            what: format!("{} at {:.0}% of its URDF limit", x.0, 100.0 * ratio(x)),
            violations: vel_viol,
        },
        None => empty_result(Check::JointVelocity, "rad/s", "<=", 0.0, t0),
    };
    let amax = limits.acceleration_limit;
    let mut acc_viol: Vec<Violation> = acc_items
        .iter()
        .filter(|x| x.1 > amax)
        .map(|x| Violation {
            what: x.0.clone(),
            worst: x.1,
            at_s: x.2,
        })
        .collect();
    acc_viol.sort_by(|a, b| b.worst.total_cmp(&a.worst));
    let acceleration = match acc_items.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
        Some(x) => CheckResult {
            check: Check::JointAcceleration,
            passed: acc_viol.is_empty(),
            worst: x.1,
            at_s: x.2,
            limit: amax,
            comparison: "<=",
            unit: "rad/s^2",
            what: x.0.clone(),
            violations: acc_viol,
        },
        None => empty_result(Check::JointAcceleration, "rad/s^2", "<=", amax, t0),
    };
    [position, velocity, acceleration]
}
