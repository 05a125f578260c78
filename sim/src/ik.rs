//! Damped-least-squares inverse kinematics for Pepper's left arm holding the
//! spoon: place a tool point (in a tool link's frame, e.g. the spoon bowl's
//! centre in `spoon_mount`) at a world position, and optionally tilt the tool
//! frame by a pitch and roll relative to level (yaw about the vertical stays
//! free: five joints, five constraints).
//!
//! The position task has priority; the tilt is solved in its null space
//! (task-priority inverse kinematics with damped pseudo-inverses). With
//! fewer joints than constraints (e.g. `LElbowYaw` held still, as a
//! kinesthetic teacher does) the position is reached and the tilt is met in
//! the least-squares sense; [`IkSolution::tilt_error`] says how well.
//!
//! Deterministic: no random restarts; the same target, seed configuration and
//! options give the same bits. Joint limits are respected by projection (each
//! step is clamped into `[lower + margin, upper - margin]`).
//!
//! Lengths in m, angles in rad.

use nalgebra::{Matrix3, Point3, Vector3};

use crate::robot::{JointPositions, RobotError, RobotModel};

/// A tilt of the tool frame relative to level (its +Z straight up), with
/// yaw about the vertical left free. The tool frame's axes: +X along the
/// spoon handle toward the bowl, +Z the bowl's opening.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tilt {
    /// Rotation about the tool's Y axis (rad); positive tips the +X end (the
    /// spoon's tip) down.
    pub pitch: f64,
    /// Rotation about the tool's X axis (the handle) after the pitch (rad);
    /// positive turns the bowl's opening toward the tool's -Y side.
    pub roll: f64,
}

impl Tilt {
    /// Level: bowl opening straight up.
    pub const LEVEL: Tilt = Tilt {
        pitch: 0.0,
        roll: 0.0,
    };

    /// The world's up direction expressed in the tool frame for this tilt:
    /// `(-sin pitch, cos pitch sin roll, cos pitch cos roll)`.
    pub fn up_in_tool(&self) -> Vector3<f64> {
        let (sp, cp) = self.pitch.sin_cos();
        let (sr, cr) = self.roll.sin_cos();
        Vector3::new(-sp, cp * sr, cp * cr)
    }

    /// The tilt of a tool frame whose rotation (tool -> world) is `r`.
    pub fn of_rotation(r: &nalgebra::UnitQuaternion<f64>) -> Tilt {
        let u = r.inverse() * Vector3::z();
        Tilt {
            pitch: (-u.x).clamp(-1.0, 1.0).asin(),
            roll: u.y.atan2(u.z),
        }
    }
}

/// Where the tool should go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkTarget {
    /// World position of the tool point (m).
    pub position: Point3<f64>,
    /// Desired tilt; `None` solves for position only.
    pub tilt: Option<Tilt>,
}

/// Solver settings. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Damping λ of the least-squares step (m) [0.01].
    pub damping: f64,
    /// Scale of the tilt residual, in m per unit of direction error [1.0]:
    /// the tilt is solved in the null space of the position task, so this
    /// only sets how strongly the damping holds the tilt step back (and
    /// how tilt and position errors are traded in the best-so-far record).
    pub tilt_weight: f64,
    /// Most iterations [300].
    pub max_iterations: usize,
    /// Position tolerance (m) [1e-6].
    pub position_tolerance: f64,
    /// Tilt tolerance (rad) [1e-5].
    pub tilt_tolerance: f64,
    /// Largest joint step per iteration (rad) [0.2].
    pub max_step: f64,
    /// Distance kept from every joint limit (rad) [0.0].
    pub limit_margin: f64,
    /// A step smaller than this (rad, largest joint change) with the position
    /// reached ends the solve at a least-squares tilt [1e-10].
    pub stationary_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            damping: 0.01,
            tilt_weight: 1.0,
            max_iterations: 300,
            position_tolerance: 1e-6,
            tilt_tolerance: 1e-5,
            max_step: 0.2,
            limit_margin: 0.0,
            stationary_step: 1e-10,
        }
    }
}

/// What went wrong in the inverse kinematics.
#[derive(Debug, thiserror::Error)]
pub enum IkError {
    /// A joint or link name is not in the model, or a position is bad.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The chain has a joint that does not move or is a mimic joint.
    #[error("joint `{joint}` cannot be solved for (fixed or mimic joint)")]
    NotSolvable {
        /// The joint.
        joint: String,
    },
    /// The seed has the wrong number of values or a non-finite one.
    #[error("seed: expected {expected} finite joint values, got {found:?}")]
    BadSeed {
        /// Number of solved joints.
        expected: usize,
        /// The seed given.
        found: Vec<f64>,
    },
    /// The target was not reached within the tolerances (out of reach, or
    /// blocked by a joint limit). Carries the best configuration found.
    #[error("target {target:?} not reached: position error {position_error:.4} m, tilt error {tilt_error:.4} rad after {iterations} iterations (best q {best:?})")]
    NotReached {
        /// The target.
        target: IkTarget,
        /// Best joint values found (rad), in the order of the solved joints.
        best: Vec<f64>,
        /// Remaining position error (m).
        position_error: f64,
        /// Remaining tilt error (rad; 0 without a tilt target).
        tilt_error: f64,
        /// Iterations used.
        iterations: usize,
    },
}

/// A converged solution.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint values (rad), in the order of the solved joints.
    pub q: Vec<f64>,
    /// Remaining position error (m).
    pub position_error: f64,
    /// Remaining tilt error (rad; 0 without a tilt target).
    pub tilt_error: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// An IK problem for one chain: which joints move, which point is placed,
/// and where every other joint stays.
#[derive(Debug, Clone)]
pub struct ArmIk<'m> {
    model: &'m RobotModel,
    tool_link: String,
    tool_point: Point3<f64>,
    joint_names: Vec<String>,
    joint_idx: Vec<usize>,
    base: Vec<f64>,
}

impl<'m> ArmIk<'m> {
    /// `joints` are solved for; every other joint stays at its value in
    /// `base` (absent ones at 0, e.g. pass [`crate::robot::stand_posture`]).
    /// `tool_point` is in `tool_link`'s frame (m).
    pub fn new(
        model: &'m RobotModel,
        base: &JointPositions,
        tool_link: &str,
        tool_point: Point3<f64>,
        joints: &[&str],
    ) -> Result<Self, IkError> {
        if model.link_index(tool_link).is_none() {
            return Err(RobotError::UnknownLink {
                robot: model.name().to_string(),
                link: tool_link.to_string(),
            }
            .into());
        }
        let mut joint_idx = Vec::with_capacity(joints.len());
        for &name in joints {
            let i = model
                .joint_index(name)
                .ok_or_else(|| RobotError::UnknownJoint {
                    robot: model.name().to_string(),
                    joint: name.to_string(),
                })?;
            let j = &model.joints()[i];
            if !j.is_moving() || j.mimic.is_some() {
                return Err(IkError::NotSolvable {
                    joint: name.to_string(),
                });
            }
            joint_idx.push(i);
        }
        Ok(Self {
            model,
            tool_link: tool_link.to_string(),
            tool_point,
            joint_names: joints.iter().map(|s| s.to_string()).collect(),
            joint_idx,
            base: model.positions_from_map(base)?,
        })
    }

    /// The solved joints' names.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// The full joint vector (model order) with `q` for the solved joints.
    pub fn full(&self, q: &[f64]) -> Vec<f64> {
        let mut v = self.base.clone();
        for (k, &i) in self.joint_idx.iter().enumerate() {
            v[i] = q[k];
        }
        v
    }

    /// World pose of the tool link and the tool point's world position at `q`.
    pub fn tool(&self, q: &[f64]) -> Result<(nalgebra::Isometry3<f64>, Point3<f64>), IkError> {
        let v = self.full(q);
        let poses = self.model.fk_slice(&v)?;
        let pose = *poses
            .get(&self.tool_link)
            .expect("tool link checked in new");
        Ok((pose, pose * self.tool_point))
    }

    /// Solves from `seed` (rad, one value per solved joint, e.g. the previous
    /// keyframe's solution: IK from a nearby seed gives a nearby answer).
    pub fn solve(
        &self,
        target: &IkTarget,
        seed: &[f64],
        opts: &IkOptions,
    ) -> Result<IkSolution, IkError> {
        let n = self.joint_idx.len();
        if seed.len() != n || seed.iter().any(|v| !v.is_finite()) {
            return Err(IkError::BadSeed {
                expected: n,
                found: seed.to_vec(),
            });
        }
        let joints = self.model.joints();
        let bounds: Vec<(f64, f64)> = self
            .joint_idx
            .iter()
            .map(|&i| {
                let j = &joints[i];
                let lo = j.lower + opts.limit_margin;
                let hi = j.upper - opts.limit_margin;
                if lo <= hi {
                    (lo, hi)
                } else {
                    let mid = 0.5 * (j.lower + j.upper);
                    (mid, mid)
                }
            })
            .collect();
        let clamp = |q: &mut [f64]| {
            for (v, &(lo, hi)) in q.iter_mut().zip(&bounds) {
                *v = v.clamp(lo, hi);
            }
        };
        let names: Vec<&str> = self.joint_names.iter().map(|s| s.as_str()).collect();
        let mut q = seed.to_vec();
        clamp(&mut q);
        let up_target = target.tilt.map(|t| t.up_in_tool());
        let mut best = (f64::INFINITY, q.clone(), 0.0, 0.0);
        let mut last_step = f64::INFINITY;
        for it in 0..=opts.max_iterations {
            let v = self.full(&q);
            let (pose, p) = self.tool(&q)?;
            let ep = target.position - p;
            let (eu, tilt_err) = match up_target {
                Some(ut) => {
                    let up = pose.rotation.inverse() * Vector3::z();
                    (ut - up, up.angle(&ut))
                }
                None => (Vector3::zeros(), 0.0),
            };
            let score = ep.norm() + opts.tilt_weight * tilt_err;
            if score < best.0 {
                best = (score, q.clone(), ep.norm(), tilt_err);
            }
            let done = |q: Vec<f64>| {
                Ok(IkSolution {
                    q,
                    position_error: ep.norm(),
                    tilt_error: tilt_err,
                    iterations: it,
                })
            };
            if ep.norm() <= opts.position_tolerance && tilt_err <= opts.tilt_tolerance {
                return done(q);
            }
            // A stationary point with the position reached: the tilt is met
            // as well as the joints allow (fewer than five joints, or a limit).
            if ep.norm() <= opts.position_tolerance && last_step < opts.stationary_step {
                return done(q);
            }
            if it == opts.max_iterations {
                break;
            }
            let jac = self
                .model
                .jacobian(&v, &self.tool_link, &self.tool_point, &names)?;
            // Task priority (Nakamura): the position first, the tilt in what
            // is left of the joint space. Plain loops and 3x3 fixed-size
            // algebra only: nalgebra's dynamic products go through
            // matrixmultiply, whose CPU-dependent kernels would make the
            // bits depend on the machine and the build profile.
            let mut jp = vec![[0.0; 3]; n];
            for (c, col) in jp.iter_mut().enumerate() {
                for r in 0..3 {
                    col[r] = jac[(r, c)];
                }
            }
            let Some(pinv_p) = damped_pinv(&jp, opts.damping) else {
                break;
            };
            let mut dq: Vec<f64> = (0..n)
                .map(|c| (0..3).map(|r| pinv_p[c][r] * ep[r]).sum())
                .collect();
            if up_target.is_some() {
                // d(R^T z)/dq_j = R^T (z x w_j), w_j the joint's world angular velocity.
                let rinv = pose.rotation.inverse();
                let mut jt = vec![[0.0; 3]; n];
                for (c, col) in jt.iter_mut().enumerate() {
                    let w = Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]);
                    let v = rinv * Vector3::z().cross(&w) * opts.tilt_weight;
                    *col = [v.x, v.y, v.z];
                }
                let et = eu * opts.tilt_weight;
                // Exact projector onto the position task's null space (the
                // damped one would leak the tilt step into the position):
                // N = I - Jp^T (Jp Jp^T)^-1 Jp, or damped near singularities.
                let exact = damped_pinv(&jp, 0.0).unwrap_or_else(|| pinv_p.clone());
                let mut null = vec![vec![0.0; n]; n];
                for a in 0..n {
                    for b in 0..n {
                        let pj: f64 = (0..3).map(|r| exact[a][r] * jp[b][r]).sum();
                        null[a][b] = if a == b { 1.0 } else { 0.0 } - pj;
                    }
                }
                // Jt N, and the tilt error left after the position step.
                let mut jtn = vec![[0.0; 3]; n];
                for (b, col) in jtn.iter_mut().enumerate() {
                    for r in 0..3 {
                        col[r] = (0..n).map(|a| jt[a][r] * null[a][b]).sum();
                    }
                }
                let mut rest = [0.0; 3];
                for (r, x) in rest.iter_mut().enumerate() {
                    *x = et[r] - (0..n).map(|c| jt[c][r] * dq[c]).sum::<f64>();
                }
                if let Some(pinv_t) = damped_pinv(&jtn, opts.damping) {
                    let step: Vec<f64> = (0..n)
                        .map(|c| (0..3).map(|r| pinv_t[c][r] * rest[r]).sum())
                        .collect();
                    for a in 0..n {
                        dq[a] += (0..n).map(|b| null[a][b] * step[b]).sum::<f64>();
                    }
                }
            }
            let m = dq.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if m > opts.max_step {
                for x in &mut dq {
                    *x *= opts.max_step / m;
                }
            }
            let before = q.clone();
            for k in 0..n {
                q[k] += dq[k];
            }
            clamp(&mut q);
            last_step = q
                .iter()
                .zip(&before)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        }
        Err(IkError::NotReached {
            target: *target,
            best: best.1,
            position_error: best.2,
            tilt_error: best.3,
            iterations: opts.max_iterations,
        })
    }
}

/// `A^T (A A^T + λ² I)^-1` for a 3 x n matrix given by its columns; rows of
/// the result are indexed by joint. `None` if `A A^T + λ² I` is singular.
fn damped_pinv(cols: &[[f64; 3]], damping: f64) -> Option<Vec<[f64; 3]>> {
    let mut aat = Matrix3::<f64>::zeros();
    for col in cols {
        for r in 0..3 {
            for c in 0..3 {
                aat[(r, c)] += col[r] * col[c];
            }
        }
    }
    for d in 0..3 {
        aat[(d, d)] += damping * damping;
    }
    let inv = aat.cholesky()?.inverse();
    Some(
        cols.iter()
            .map(|col| {
                let mut row = [0.0; 3];
                for (c, x) in row.iter_mut().enumerate() {
                    *x = (0..3).map(|r| col[r] * inv[(r, c)]).sum();
                }
                row
            })
            .collect(),
    )
}
