//! Binding of the robot model (URDF, forward kinematics) to the rollout:
//! every link with collision shapes becomes a kinematic part, the spoon
//! rides on the left hand's `spoon_mount` frame, the trajectory's joints
//! are interpolated by natural cubic splines at the physics rate (all other
//! joints at the stand posture), and values outside the URDF limits are
//! flagged, never clamped.

use std::path::Path;

use rapier3d::na::Isometry3;

use super::drive::{Driver, KinPart, RolloutError};
use super::geometry::{Piece, SpoonGeom};
use super::record::JointLimitFlag;
use crate::robot::{stand_posture, RobotModel, SPOON_MOUNT};

/// The robot model as the rollout uses it.
pub(crate) struct RobotBinding {
    model: RobotModel,
    /// Full joint vector of the stand posture (order of `model.joints()`).
    stand: Vec<f64>,
    /// Index of the spoon mount link.
    mount: usize,
    /// Links with collision shapes: (link index, pieces in the link frame).
    link_parts: Vec<(usize, Vec<Piece>)>,
    /// For each link: the index in `link_parts` of its nearest ancestor (itself
    /// included) that has collision shapes.
    owner: Vec<Option<usize>>,
}

impl RobotBinding {
    /// Loads the URDF; the message names the file and what is wrong.
    pub fn load(path: &Path) -> Result<Self, String> {
        let model = RobotModel::from_urdf_file(path).map_err(|e| e.to_string())?;
        Self::new(model)
    }

    pub fn new(model: RobotModel) -> Result<Self, String> {
        let stand = model
            .positions_from_map(&stand_posture())
            .map_err(|e| e.to_string())?;
        let mount = model.link_index(SPOON_MOUNT).ok_or_else(|| {
            format!(
                "{}: no link `{SPOON_MOUNT}` to hold the spoon",
                model.source_name()
            )
        })?;
        let mut link_parts = Vec::new();
        let mut own_part = vec![None; model.links().len()];
        for (i, l) in model.links().iter().enumerate() {
            if i == mount {
                continue; // the spoon is ours
            }
            // meshes become convex hulls; one that does not load is an error
            let pieces: Vec<Piece> = l
                .collisions
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    Piece::from_robot_shape(&s.kind, &s.origin).map_err(|e| {
                        format!(
                            "{}: link `{}` collision #{k}: {e}",
                            model.source_name(),
                            l.name
                        )
                    })
                })
                .collect::<Result<_, String>>()?;
            if !pieces.is_empty() {
                own_part[i] = Some(link_parts.len());
                link_parts.push((i, pieces));
            }
        }
        // nearest ancestor with a part, walking up the joints
        let mut owner = vec![None; model.links().len()];
        for (i, l) in model.links().iter().enumerate() {
            let mut name = l.name.clone();
            let mut idx = i;
            loop {
                if let Some(p) = own_part[idx] {
                    owner[i] = Some(p);
                    break;
                }
                match model.parent_joint(&name) {
                    Some(j) => {
                        name = j.parent.clone();
                        idx = model.link_index(&name).expect("parent link exists");
                    }
                    None => break,
                }
            }
        }
        Ok(RobotBinding {
            model,
            stand,
            mount,
            link_parts,
            owner,
        })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Where the URDF puts the spoon bowl's centre in the mount frame (m),
    /// if it has a `spoon_bowl` frame on the mount.
    pub fn bowl_offset(&self) -> Option<[f64; 3]> {
        let j = self.model.parent_joint(crate::robot::SPOON_BOWL)?;
        if j.parent != SPOON_MOUNT {
            return None;
        }
        let t = j.origin.translation.vector;
        Some([t.x, t.y, t.z])
    }

    /// A driver playing `traj` with the spoon `spoon` on the mount.
    pub fn driver<'b>(
        &'b self,
        traj: &psps::Trajectory,
        spoon: &SpoonGeom,
    ) -> Result<RobotDriver<'b>, RolloutError> {
        if traj.len() < 2 {
            return Err(RolloutError::TooShort {
                found: traj.len(),
                min: 2,
            });
        }
        let mut channels = Vec::new();
        for (j, name) in traj.names().iter().enumerate() {
            let ji = self
                .model
                .joint_index(name)
                .filter(|&ji| self.model.joints()[ji].is_moving());
            let Some(ji) = ji else {
                let known: Vec<&str> = self
                    .model
                    .joints()
                    .iter()
                    .filter(|j| j.is_moving())
                    .map(|j| j.name.as_str())
                    .collect();
                return Err(RolloutError::UnknownJoint {
                    joint: name.clone(),
                    known: known.join(", "),
                });
            };
            let spline = psps::CubicSpline::natural(traj.times(), traj.channel(j));
            let jt = &self.model.joints()[ji];
            channels.push(Channel {
                joint: ji,
                spline,
                lower: jt.lower,
                upper: jt.upper,
                name: name.clone(),
                open: None,
            });
        }
        Ok(RobotDriver {
            b: self,
            channels,
            spoon: spoon.pieces.clone(),
            t0: traj.times()[0],
            t_end: traj.times()[traj.len() - 1],
            q: self.stand.clone(),
            flags: Vec::new(),
        })
    }
}

struct Channel {
    joint: usize,
    spline: psps::CubicSpline,
    lower: f64,
    upper: f64,
    name: String,
    /// An excursion in progress: the flag being built.
    open: Option<JointLimitFlag>,
}

pub(crate) struct RobotDriver<'b> {
    b: &'b RobotBinding,
    channels: Vec<Channel>,
    spoon: Vec<Piece>,
    t0: f64,
    t_end: f64,
    q: Vec<f64>,
    flags: Vec<JointLimitFlag>,
}

impl Driver for RobotDriver<'_> {
    fn parts(&self) -> Vec<KinPart> {
        let m = &self.b.model;
        let parent_part = |link: usize| -> Option<usize> {
            let name = &m.links()[link].name;
            let j = m.parent_joint(name)?;
            self.b.owner[m.link_index(&j.parent)?]
        };
        let mut parts: Vec<KinPart> = self
            .b
            .link_parts
            .iter()
            .map(|(li, pieces)| KinPart {
                name: m.links()[*li].name.clone(),
                pieces: pieces.clone(),
                parent: parent_part(*li),
            })
            .collect();
        parts.push(KinPart {
            name: "spoon".into(),
            pieces: self.spoon.clone(),
            parent: self.b.owner[self.b.mount].or(parent_part(self.b.mount)),
        });
        parts
    }

    fn spoon_index(&self) -> usize {
        self.b.link_parts.len()
    }

    fn t0(&self) -> f64 {
        self.t0
    }

    fn t_end(&self) -> f64 {
        self.t_end
    }

    fn poses(&mut self, t: f64, out: &mut Vec<Isometry3<f64>>) -> Result<(), RolloutError> {
        for c in self.channels.iter_mut() {
            let v = c.spline.eval(t);
            self.q[c.joint] = v;
            let (out_of, limit, side) = if v < c.lower {
                (true, c.lower, "lower")
            } else if v > c.upper {
                (true, c.upper, "upper")
            } else {
                (false, 0.0, "")
            };
            let rel = t - self.t0;
            if out_of {
                let f = c.open.get_or_insert_with(|| JointLimitFlag {
                    joint: c.name.clone(),
                    t_start: rel,
                    t_end: rel,
                    t_worst: rel,
                    value: v,
                    limit,
                    side,
                });
                f.t_end = rel;
                if (v - f.limit).abs() > (f.value - f.limit).abs() {
                    f.value = v;
                    f.t_worst = rel;
                }
            } else if let Some(f) = c.open.take() {
                self.flags.push(f);
            }
        }
        let poses = self
            .b
            .model
            .fk_slice(&self.q)
            .map_err(|e| RolloutError::Kinematics(e.to_string()))?;
        out.clear();
        for (li, _) in &self.b.link_parts {
            out.push(*poses.by_index(*li));
        }
        out.push(*poses.by_index(self.b.mount));
        Ok(())
    }

    fn limit_flags(&mut self) -> Vec<JointLimitFlag> {
        let mut v = std::mem::take(&mut self.flags);
        for c in self.channels.iter_mut() {
            if let Some(f) = c.open.take() {
                v.push(f);
            }
        }
        v.sort_by(|a, b| a.t_start.total_cmp(&b.t_start).then(a.joint.cmp(&b.joint)));
        v
    }
}
