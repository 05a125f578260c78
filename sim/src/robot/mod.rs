//! The robot model as plain data: links with their collision and visual
//! shapes and inertia, joints with their origins, axes and limits, and forward
//! kinematics in `f64`.
//!
//! The URDF format stays at the edge ([`urdf`] converts `urdf_rs` types into
//! this model); nothing here knows about XML. Lengths in m, angles in rad,
//! masses in kg, inertia in kg·m², velocities in rad/s (m/s for prismatic
//! joints), efforts in N·m (N).
//!
//! Joint positions not given to [`RobotModel::fk`] are at **0** (the URDF zero
//! pose: Pepper standing with straight legs and both arms pointing forward).
//! For Pepper's standing posture start from [`stand_posture`] and override the
//! joints you drive.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Point3, Unit, UnitQuaternion, Vector3};

pub mod urdf;

/// The six left-arm channels of the rice-serving trajectory, in CSV column
/// order (the paper's joint space). `LHand` is the hand opening (0 closed ..
/// 1 open, not an angle); the spoon is fixed to `l_wrist`, so it does not move
/// the spoon.
pub const LEFT_ARM: [&str; 6] = [
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
    "LWristYaw",
    "LHand",
];

/// The five left-arm joints that place the spoon (the first five of
/// [`LEFT_ARM`]); the inverse kinematics solves for these.
pub const LEFT_ARM_IK: [&str; 5] = [
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
    "LWristYaw",
];

/// Name of the fixed frame on the left hand where the spoon handle is held
/// (see `assets/pepper/README.md` and `notes/geometry.md` for its pose).
pub const SPOON_MOUNT: &str = "spoon_mount";

/// Name of the fixed frame at the centre of the spoon's bowl (child of
/// [`SPOON_MOUNT`]): +Z is the bowl's opening, +X points from the handle
/// toward the bowl's tip.
pub const SPOON_BOWL: &str = "spoon_bowl";

/// Joint positions by joint name (rad; m for prismatic joints; `LHand`/`RHand`
/// are the normalised hand opening).
pub type JointPositions = BTreeMap<String, f64>;

/// qibullet's "Stand" posture (fact sheet §5, source S2 `robot_posture.py`),
/// in rad (`LHand`/`RHand`: opening fraction). Joints not listed (wheels) are 0.
pub fn stand_posture() -> JointPositions {
    [
        ("HeadPitch", -0.2117),
        ("HeadYaw", -0.00767),
        ("HipPitch", -0.02608),
        ("HipRoll", -0.00460),
        ("KneePitch", 0.0),
        ("LElbowRoll", -0.51849),
        ("LElbowYaw", -1.21798),
        ("LHand", 0.58963),
        ("LShoulderPitch", 1.58000),
        ("LShoulderRoll", 0.11658),
        ("LWristYaw", -0.03072),
        ("RElbowRoll", 0.51849),
        ("RElbowYaw", 1.22565),
        ("RHand", 0.58875),
        ("RShoulderPitch", 1.58000),
        ("RShoulderRoll", -0.11505),
        ("RWristYaw", 0.02757),
    ]
    .into_iter()
    .map(|(n, v)| (n.to_string(), v))
    .collect()
}

/// What went wrong loading a robot model or evaluating it. Every variant
/// names the file (`source_name`) and the joint or link at fault.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The URDF file could not be read.
    #[error("{path}: cannot read the URDF file: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The text is not well-formed URDF XML.
    #[error("{source_name}: malformed URDF: {message}")]
    Xml {
        /// File name (or `<memory>`).
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// Two links have the same name.
    #[error("{source_name}: link `{link}` is defined twice")]
    DuplicateLink {
        /// File name.
        source_name: String,
        /// The repeated name.
        link: String,
    },
    /// Two joints have the same name.
    #[error("{source_name}: joint `{joint}` is defined twice")]
    DuplicateJoint {
        /// File name.
        source_name: String,
        /// The repeated name.
        joint: String,
    },
    /// A joint names a parent link that does not exist.
    #[error("{source_name}: joint `{joint}`: unknown parent link `{link}`")]
    UnknownParentLink {
        /// File name.
        source_name: String,
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A joint names a child link that does not exist.
    #[error("{source_name}: joint `{joint}`: unknown child link `{link}`")]
    UnknownChildLink {
        /// File name.
        source_name: String,
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints (a URDF is a tree).
    #[error(
        "{source_name}: link `{link}` is the child of both joint `{first}` and joint `{second}`"
    )]
    TwoParents {
        /// File name.
        source_name: String,
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second joint naming it as child.
        second: String,
    },
    /// The joints form a cycle.
    #[error("{source_name}: joint `{joint}` closes a kinematic cycle through link `{link}`")]
    Cycle {
        /// File name.
        source_name: String,
        /// A joint on the cycle.
        joint: String,
        /// A link on the cycle.
        link: String,
    },
    /// Not exactly one link without a parent joint.
    #[error("{source_name}: expected exactly one root link (a link that is no joint's child), found {roots:?}")]
    Roots {
        /// File name.
        source_name: String,
        /// The links without a parent joint.
        roots: Vec<String>,
    },
    /// A joint type this model does not handle (floating, planar, spherical).
    #[error("{source_name}: joint `{joint}`: unsupported joint type `{kind}` (use revolute, continuous, prismatic or fixed)")]
    UnsupportedJointType {
        /// File name.
        source_name: String,
        /// The joint.
        joint: String,
        /// The type found.
        kind: String,
    },
    /// A moving joint's axis is zero or not finite.
    #[error("{source_name}: joint `{joint}`: axis {axis:?} is not a finite non-zero vector")]
    BadAxis {
        /// File name.
        source_name: String,
        /// The joint.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A revolute or prismatic joint's limits are missing or inverted.
    #[error("{source_name}: joint `{joint}`: bad limits lower {lower} upper {upper} velocity {velocity} (a revolute/prismatic joint needs <limit lower <= upper, velocity > 0>)")]
    BadLimits {
        /// File name.
        source_name: String,
        /// The joint.
        joint: String,
        /// Lower limit as read.
        lower: f64,
        /// Upper limit as read.
        upper: f64,
        /// Velocity limit as read.
        velocity: f64,
    },
    /// A value in the file is not finite.
    #[error("{source_name}: {what}: value is not finite")]
    NonFiniteValue {
        /// File name.
        source_name: String,
        /// Which element (e.g. `joint \`X\` origin`).
        what: String,
    },
    /// A mimic joint follows a joint that does not exist, is fixed, or is
    /// itself a mimic joint.
    #[error("{source_name}: joint `{joint}` mimics `{mimicked}`, which is not a moving, non-mimic joint of this robot")]
    BadMimic {
        /// File name.
        source_name: String,
        /// The mimic joint.
        joint: String,
        /// The joint it names.
        mimicked: String,
    },
    /// A joint name given to a query is not in the model.
    #[error("robot `{robot}`: no joint named `{joint}`")]
    UnknownJoint {
        /// The robot's name.
        robot: String,
        /// The name asked for.
        joint: String,
    },
    /// A link name given to a query is not in the model.
    #[error("robot `{robot}`: no link named `{link}`")]
    UnknownLink {
        /// The robot's name.
        robot: String,
        /// The name asked for.
        link: String,
    },
    /// A joint position given to a query is not finite.
    #[error("joint `{joint}`: position {value} is not finite")]
    NonFinitePosition {
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A joint-position vector of the wrong length.
    #[error("robot `{robot}`: {found} joint positions given, the model has {expected} joints")]
    LengthMismatch {
        /// The robot's name.
        robot: String,
        /// Number of joints of the model.
        expected: usize,
        /// Length given.
        found: usize,
    },
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within `[lower, upper]` (rad).
    Revolute,
    /// Rotation about the axis without position limits (wheels).
    Continuous,
    /// Translation along the axis, within `[lower, upper]` (m).
    Prismatic,
    /// No motion.
    Fixed,
}

/// A joint that copies another: `q = multiplier * q_driver + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// Name of the driving joint.
    pub joint: String,
    /// Gain (URDF default 1).
    pub multiplier: f64,
    /// Offset in rad or m (URDF default 0).
    pub offset: f64,
}

/// One joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (NAOqi names for Pepper, e.g. `LShoulderPitch`).
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame in the parent link frame at position 0 (m, rad);
    /// the child link frame is this frame moved by the joint.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame (the URDF `<axis>`; +X if absent).
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit (rad or m); `-inf` for continuous joints, 0 for fixed.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for continuous joints, 0 for fixed.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s); 0 when the file gives none (fixed joints).
    pub velocity: f64,
    /// Effort limit (N·m or N); 0 when the file gives none.
    pub effort: f64,
    /// Set when this joint copies another.
    pub mimic: Option<Mimic>,
}

impl Joint {
    /// True for joints that move (revolute, continuous, prismatic).
    pub fn is_moving(&self) -> bool {
        self.kind != JointKind::Fixed
    }

    /// The child frame relative to the parent frame at position `q` (rad or m).
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => self.origin,
            JointKind::Revolute | JointKind::Continuous => {
                self.origin * UnitQuaternion::from_axis_angle(&self.axis, q)
            }
            JointKind::Prismatic => {
                self.origin * nalgebra::Translation3::from(self.axis.into_inner() * q)
            }
        }
    }

    /// True when `q` is within `[lower, upper]` (always true for continuous joints).
    pub fn within_limits(&self, q: f64) -> bool {
        q >= self.lower && q <= self.upper
    }
}

/// Geometry of a collision or visual primitive, in its own frame
/// ([`Shape::origin`]).
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeKind {
    /// A box centred on the frame origin, half sizes along x, y, z (m).
    Box {
        /// Half extents (m).
        half_extents: Vector3<f64>,
    },
    /// A cylinder centred on the frame origin with its axis along the frame's
    /// **Z** (URDF convention; parry/rapier cylinders run along Y).
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half the length along Z (m).
        half_length: f64,
    },
    /// A capsule along the frame's Z (URDF extension): the segment's half
    /// length excludes the end caps.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half the length of the core segment along Z (m).
        half_length: f64,
    },
    /// A sphere centred on the frame origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file. Relative paths were resolved against the URDF file's
    /// folder when loaded from a file; `package://` URLs are kept as written.
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// Scale factors along x, y, z (1 when absent).
        scale: Vector3<f64>,
    },
}

/// A primitive attached to a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// The `name` attribute of the `<collision>`/`<visual>` element, if any.
    pub name: Option<String>,
    /// The geometry.
    pub kind: ShapeKind,
    /// Pose of the shape frame in the link frame (m, rad).
    pub origin: Isometry3<f64>,
    /// Colour (RGBA, 0..1) for visuals whose material has one; `None` for
    /// collision shapes.
    pub rgba: Option<[f64; 4]>,
}

/// Mass properties of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Inertial {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass and principal-frame orientation in the link frame (m, rad).
    pub origin: Isometry3<f64>,
    /// Inertia tensor about the centre of mass, in the `origin` frame (kg·m²).
    pub inertia: Matrix3<f64>,
}

/// One rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Link name.
    pub name: String,
    /// Mass properties; `None` for massless frames (e.g. `spoon_mount`).
    pub inertial: Option<Inertial>,
    /// Collision shapes.
    pub collisions: Vec<Shape>,
    /// Visual shapes.
    pub visuals: Vec<Shape>,
}

/// A robot: a tree of links joined by joints, ordered so that every joint
/// comes after the joint of its parent link (root first).
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    source_name: String,
    links: Vec<Link>,
    /// Joints in topological order (a parent's joint before its children's).
    joints: Vec<Joint>,
    root: usize,
    link_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
    /// For each link: index of the joint whose child it is (`None` for the root).
    parent_joint: Vec<Option<usize>>,
    /// For each joint: index of its parent and child link.
    joint_links: Vec<(usize, usize)>,
    /// For each mimic joint: (driver joint index, multiplier, offset).
    mimic: Vec<Option<(usize, f64, f64)>>,
}

/// World poses (in the root link's frame) of every link for one joint
/// configuration; read them by link name.
#[derive(Debug, Clone)]
pub struct LinkPoses<'m> {
    model: &'m RobotModel,
    poses: Vec<Isometry3<f64>>,
}

impl<'m> LinkPoses<'m> {
    /// Pose of `link` in the root frame (m, rad), or `None` for an unknown name.
    pub fn get(&self, link: &str) -> Option<&Isometry3<f64>> {
        self.model.link_index.get(link).map(|&i| &self.poses[i])
    }

    /// Position of `link`'s frame origin in the root frame (m).
    pub fn position(&self, link: &str) -> Option<Vector3<f64>> {
        self.get(link).map(|p| p.translation.vector)
    }

    /// Pose by link index (the order of [`RobotModel::links`]).
    pub fn by_index(&self, i: usize) -> &Isometry3<f64> {
        &self.poses[i]
    }

    /// All poses in the order of [`RobotModel::links`].
    pub fn as_slice(&self) -> &[Isometry3<f64>] {
        &self.poses
    }

    /// `(link name, pose)` pairs in the order of [`RobotModel::links`].
    pub fn iter(&self) -> impl Iterator<Item = (&'m str, &Isometry3<f64>)> + '_ {
        self.model
            .links
            .iter()
            .map(|l| l.name.as_str())
            .zip(self.poses.iter())
    }
}

/// A joint position outside its limits, found by [`RobotModel::limit_violations`].
#[derive(Debug, Clone, PartialEq)]
pub struct LimitViolation {
    /// The joint.
    pub joint: String,
    /// The position given (rad or m).
    pub value: f64,
    /// Its lower limit.
    pub lower: f64,
    /// Its upper limit.
    pub upper: f64,
}

impl RobotModel {
    /// Builds a model from links and joints, checking that they form one tree
    /// with unique names; `source_name` labels errors (a file name or
    /// `<memory>`). Joints are reordered root first; links keep their order.
    pub fn new(
        name: String,
        source_name: &str,
        links: Vec<Link>,
        joints: Vec<Joint>,
    ) -> Result<Self, RobotError> {
        let src = || source_name.to_string();
        let mut link_index = HashMap::new();
        for (i, l) in links.iter().enumerate() {
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(RobotError::DuplicateLink {
                    source_name: src(),
                    link: l.name.clone(),
                });
            }
        }
        let mut seen_joints = HashMap::new();
        for (i, j) in joints.iter().enumerate() {
            if seen_joints.insert(j.name.clone(), i).is_some() {
                return Err(RobotError::DuplicateJoint {
                    source_name: src(),
                    joint: j.name.clone(),
                });
            }
        }
        // Parent/child links; each link is the child of at most one joint.
        let mut parent_of: Vec<Option<usize>> = vec![None; links.len()];
        let mut ends = Vec::with_capacity(joints.len());
        for (ji, j) in joints.iter().enumerate() {
            let p = *link_index
                .get(&j.parent)
                .ok_or_else(|| RobotError::UnknownParentLink {
                    source_name: src(),
                    joint: j.name.clone(),
                    link: j.parent.clone(),
                })?;
            let c = *link_index
                .get(&j.child)
                .ok_or_else(|| RobotError::UnknownChildLink {
                    source_name: src(),
                    joint: j.name.clone(),
                    link: j.child.clone(),
                })?;
            if let Some(prev) = parent_of[c] {
                return Err(RobotError::TwoParents {
                    source_name: src(),
                    link: j.child.clone(),
                    first: joints[prev].name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_of[c] = Some(ji);
            ends.push((p, c));
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| parent_of[i].is_none())
            .collect();
        if roots.len() > 1 {
            return Err(RobotError::Roots {
                source_name: src(),
                roots: roots.iter().map(|&i| links[i].name.clone()).collect(),
            });
        }
        // Breadth-first from the root; links not reached lie on a cycle
        // (every link has at most one parent, so an unreached component has
        // no root and its parent pointers must loop).
        let mut order = Vec::with_capacity(joints.len());
        let mut reached = vec![false; links.len()];
        if let Some(&root) = roots.first() {
            let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
            for (ji, &(p, _)) in ends.iter().enumerate() {
                children[p].push(ji);
            }
            let mut queue = std::collections::VecDeque::from([root]);
            reached[root] = true;
            while let Some(l) = queue.pop_front() {
                for &ji in &children[l] {
                    let c = ends[ji].1;
                    if !reached[c] {
                        reached[c] = true;
                        order.push(ji);
                        queue.push_back(c);
                    }
                }
            }
        }
        if let Some(start) = (0..links.len()).find(|&i| !reached[i]) {
            // Walk parent pointers until a link repeats: that joint closes the cycle.
            let mut on_path = vec![false; links.len()];
            let mut l = start;
            loop {
                on_path[l] = true;
                let ji = parent_of[l].expect("unreached links have a parent joint");
                let p = ends[ji].0;
                if on_path[p] {
                    return Err(RobotError::Cycle {
                        source_name: src(),
                        joint: joints[ji].name.clone(),
                        link: links[p].name.clone(),
                    });
                }
                l = p;
            }
        }
        let root = match roots.first() {
            Some(&r) => r,
            None => {
                return Err(RobotError::Roots {
                    source_name: src(),
                    roots: Vec::new(),
                })
            }
        };
        let mut joints_opt: Vec<Option<Joint>> = joints.into_iter().map(Some).collect();
        let joints: Vec<Joint> = order
            .iter()
            .map(|&ji| joints_opt[ji].take().expect("each joint once"))
            .collect();
        let joint_index: HashMap<String, usize> = joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), i))
            .collect();
        let joint_links: Vec<(usize, usize)> = joints
            .iter()
            .map(|j| (link_index[&j.parent], link_index[&j.child]))
            .collect();
        let mut parent_joint = vec![None; links.len()];
        for (ji, &(_, c)) in joint_links.iter().enumerate() {
            parent_joint[c] = Some(ji);
        }
        let mut mimic = Vec::with_capacity(joints.len());
        for j in &joints {
            mimic.push(match &j.mimic {
                None => None,
                Some(m) => {
                    let bad = || RobotError::BadMimic {
                        source_name: src(),
                        joint: j.name.clone(),
                        mimicked: m.joint.clone(),
                    };
                    let d = *joint_index.get(&m.joint).ok_or_else(bad)?;
                    if !joints[d].is_moving() || joints[d].mimic.is_some() || m.joint == j.name {
                        return Err(bad());
                    }
                    Some((d, m.multiplier, m.offset))
                }
            });
        }
        Ok(Self {
            name,
            source_name: source_name.to_string(),
            links,
            joints,
            root,
            link_index,
            joint_index,
            parent_joint,
            joint_links,
            mimic,
        })
    }

    /// The robot's name (the URDF `<robot name>`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the model came from (file name or `<memory>`).
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// All links, in file order.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// All joints, root first (each joint after the joint of its parent link).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The root link (Pepper: `base_link`, on the floor under the base centre).
    pub fn root(&self) -> &Link {
        &self.links[self.root]
    }

    /// A link by name.
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.link_index.get(name).map(|&i| &self.links[i])
    }

    /// Index of a link in [`Self::links`].
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.link_index.get(name).copied()
    }

    /// A joint by name.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.joint_index.get(name).map(|&i| &self.joints[i])
    }

    /// Index of a joint in [`Self::joints`].
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_index.get(name).copied()
    }

    /// The joint whose child is `link` (`None` for the root or an unknown link).
    pub fn parent_joint(&self, link: &str) -> Option<&Joint> {
        let l = *self.link_index.get(link)?;
        self.parent_joint[l].map(|j| &self.joints[j])
    }

    /// Position limits `(lower, upper)` of a joint (rad or m; infinite for
    /// continuous joints), or `None` for an unknown name.
    pub fn limits(&self, joint: &str) -> Option<(f64, f64)> {
        self.joint(joint).map(|j| (j.lower, j.upper))
    }

    /// The joints in `q` whose positions lie outside their limits, in the
    /// order of `q`. Unknown names are an error; mimic joints are checked
    /// at the values their drivers give them.
    pub fn limit_violations(&self, q: &JointPositions) -> Result<Vec<LimitViolation>, RobotError> {
        let v = self.positions_from_map(q)?;
        let mut out = Vec::new();
        for (name, _) in q.iter() {
            let ji = self.joint_index[name];
            let j = &self.joints[ji];
            if j.is_moving() && !j.within_limits(v[ji]) {
                out.push(LimitViolation {
                    joint: name.clone(),
                    value: v[ji],
                    lower: j.lower,
                    upper: j.upper,
                });
            }
        }
        Ok(out)
    }

    /// A full joint vector (order of [`Self::joints`]) from a map: joints not
    /// in the map are at 0; mimic joints take their driver's value (a value
    /// given for a mimic joint is ignored). Unknown names and non-finite
    /// values are errors.
    pub fn positions_from_map(&self, q: &JointPositions) -> Result<Vec<f64>, RobotError> {
        let mut v = vec![0.0; self.joints.len()];
        for (name, &value) in q {
            let ji = *self
                .joint_index
                .get(name)
                .ok_or_else(|| RobotError::UnknownJoint {
                    robot: self.name.clone(),
                    joint: name.clone(),
                })?;
            if !value.is_finite() {
                return Err(RobotError::NonFinitePosition {
                    joint: name.clone(),
                    value,
                });
            }
            v[ji] = value;
        }
        self.apply_mimic(&mut v);
        Ok(v)
    }

    fn apply_mimic(&self, v: &mut [f64]) {
        for (ji, m) in self.mimic.iter().enumerate() {
            if let Some((d, k, o)) = *m {
                v[ji] = k * v[d] + o;
            }
        }
    }

    /// Forward kinematics: the pose of every link in the root frame for the
    /// joint positions `q` (joints not in `q` at **0**, the URDF zero pose;
    /// mimic joints follow their drivers). Errors on unknown joint names or
    /// non-finite values.
    pub fn fk(&self, q: &JointPositions) -> Result<LinkPoses<'_>, RobotError> {
        let v = self.positions_from_map(q)?;
        Ok(self.fk_vec(&v))
    }

    /// Forward kinematics from a full joint vector in the order of
    /// [`Self::joints`] (rad or m; values of fixed joints are ignored; mimic
    /// joints are recomputed from their drivers). Errors if the length is
    /// wrong.
    pub fn fk_slice(&self, q: &[f64]) -> Result<LinkPoses<'_>, RobotError> {
        if q.len() != self.joints.len() {
            return Err(RobotError::LengthMismatch {
                robot: self.name.clone(),
                expected: self.joints.len(),
                found: q.len(),
            });
        }
        let mut v = q.to_vec();
        self.apply_mimic(&mut v);
        Ok(self.fk_vec(&v))
    }

    /// FK on a vector whose mimic entries are already set.
    fn fk_vec(&self, v: &[f64]) -> LinkPoses<'_> {
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        for (ji, j) in self.joints.iter().enumerate() {
            let (p, c) = self.joint_links[ji];
            poses[c] = poses[p] * j.transform(v[ji]);
        }
        LinkPoses { model: self, poses }
    }

    /// The geometric Jacobian (6 x `joints.len()`: rows linear velocity (m/s)
    /// then angular velocity (rad/s), in the root frame) of the point
    /// `point` (in `link`'s frame, m) with respect to the listed joints, at
    /// the full joint vector `q` (order of [`Self::joints`], mimic entries
    /// already applied, e.g. by [`Self::positions_from_map`]). A joint not on
    /// the path from the root to `link` has a zero column; the motion a driver
    /// joint causes through its mimic joints is added to its column.
    pub fn jacobian(
        &self,
        q: &[f64],
        link: &str,
        point: &Point3<f64>,
        joints: &[&str],
    ) -> Result<Matrix6xX<f64>, RobotError> {
        let poses = self.fk_slice(q)?;
        let li = self
            .link_index(link)
            .ok_or_else(|| RobotError::UnknownLink {
                robot: self.name.clone(),
                link: link.to_string(),
            })?;
        let mut cols = Vec::with_capacity(joints.len());
        for &name in joints {
            cols.push(
                self.joint_index(name)
                    .ok_or_else(|| RobotError::UnknownJoint {
                        robot: self.name.clone(),
                        joint: name.to_string(),
                    })?,
            );
        }
        let p = poses.by_index(li) * point;
        let mut jac = Matrix6xX::zeros(joints.len());
        // Walk from the link up to the root; each moving joint contributes to
        // its own column or to its driver's.
        let mut l = li;
        while let Some(ji) = self.parent_joint[l] {
            let j = &self.joints[ji];
            let (driver, gain) = match self.mimic[ji] {
                Some((d, k, _)) => (d, k),
                None => (ji, 1.0),
            };
            if j.is_moving() {
                if let Some(col) = cols.iter().position(|&c| c == driver) {
                    let frame = poses.by_index(self.joint_links[ji].1);
                    let axis = frame.rotation * j.axis.into_inner();
                    let (lin, ang) = match j.kind {
                        JointKind::Prismatic => (axis, Vector3::zeros()),
                        _ => (
                            axis.cross(&(p - Point3::from(frame.translation.vector))),
                            axis,
                        ),
                    };
                    for r in 0..3 {
                        jac[(r, col)] += gain * lin[r];
                        jac[(r + 3, col)] += gain * ang[r];
                    }
                }
            }
            l = self.joint_links[ji].0;
        }
        Ok(jac)
    }
}
