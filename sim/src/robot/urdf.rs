//! URDF -> [`RobotModel`]: the only place that knows `urdf_rs` types.
//!
//! Reads with urdf-rs 0.9 (the version rapier3d-urdf 0.36 uses). Checks what
//! the plain model needs (a tree, unique names, finite numbers, moving joints
//! with axes and limits) and names the file and the joint or link at fault.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{Inertial, Joint, JointKind, Link, Mimic, RobotError, RobotModel, Shape, ShapeKind};

impl RobotModel {
    /// Loads a URDF file (see [`super::urdf`]).
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Self, RobotError> {
        from_file(path.as_ref())
    }

    /// Parses URDF text; `source_name` labels errors. Relative mesh paths are
    /// kept as written.
    pub fn from_urdf_str(text: &str, source_name: &str) -> Result<Self, RobotError> {
        from_str(text, source_name, None)
    }
}

/// Loads `path`. Relative mesh file names are resolved against its folder.
pub fn from_file(path: &Path) -> Result<RobotModel, RobotError> {
    let text = std::fs::read_to_string(path).map_err(|error| RobotError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    from_str(&text, &path.display().to_string(), path.parent())
}

/// Parses URDF text. `source_name` labels errors; `mesh_dir`, if given, is
/// the folder relative mesh paths are resolved against.
pub fn from_str(
    text: &str,
    source_name: &str,
    mesh_dir: Option<&Path>,
) -> Result<RobotModel, RobotError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| RobotError::Xml {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })?;
    from_robot(&robot, source_name, mesh_dir)
}

/// Converts an already parsed `urdf_rs::Robot`.
pub fn from_robot(
    robot: &urdf_rs::Robot,
    source_name: &str,
    mesh_dir: Option<&Path>,
) -> Result<RobotModel, RobotError> {
    let src = || source_name.to_string();
    let finite = |what: String, vals: &[f64]| -> Result<(), RobotError> {
        if vals.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(RobotError::NonFiniteValue {
                source_name: src(),
                what,
            })
        }
    };
    let colour = |m: &Option<urdf_rs::Material>| -> Option<[f64; 4]> {
        let m = m.as_ref()?;
        if let Some(c) = &m.color {
            return Some(c.rgba.0);
        }
        robot
            .materials
            .iter()
            .find(|g| g.name == m.name)
            .and_then(|g| g.color.as_ref())
            .map(|c| c.rgba.0)
    };
    let mut links = Vec::with_capacity(robot.links.len());
    for l in &robot.links {
        let what = |w: &str| format!("link `{}` {w}", l.name);
        let i = &l.inertial;
        let inertia = Matrix3::new(
            i.inertia.ixx,
            i.inertia.ixy,
            i.inertia.ixz,
            i.inertia.ixy,
            i.inertia.iyy,
            i.inertia.iyz,
            i.inertia.ixz,
            i.inertia.iyz,
            i.inertia.izz,
        );
        finite(what("inertial"), &[i.mass.value])?;
        finite(what("inertia"), inertia.as_slice())?;
        let inertial = if i.mass.value == 0.0 && inertia.iter().all(|&v| v == 0.0) {
            None
        } else {
            Some(Inertial {
                mass: i.mass.value,
                origin: pose(&i.origin, &what("inertial origin"), source_name)?,
                inertia,
            })
        };
        let mut collisions = Vec::new();
        for (k, c) in l.collision.iter().enumerate() {
            let w = what(&format!("collision #{k}"));
            collisions.push(Shape {
                name: c.name.clone(),
                kind: geometry(&c.geometry, &w, source_name, mesh_dir)?,
                origin: pose(&c.origin, &w, source_name)?,
                rgba: None,
            });
        }
        let mut visuals = Vec::new();
        for (k, v) in l.visual.iter().enumerate() {
            let w = what(&format!("visual #{k}"));
            visuals.push(Shape {
                name: v.name.clone(),
                kind: geometry(&v.geometry, &w, source_name, mesh_dir)?,
                origin: pose(&v.origin, &w, source_name)?,
                rgba: colour(&v.material),
            });
        }
        links.push(Link {
            name: l.name.clone(),
            inertial,
            collisions,
            visuals,
        });
    }
    let mut joints = Vec::with_capacity(robot.joints.len());
    for j in &robot.joints {
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => {
                return Err(RobotError::UnsupportedJointType {
                    source_name: src(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        };
        let origin = pose(
            &j.origin,
            &format!("joint `{}` origin", j.name),
            source_name,
        )?;
        let a = Vector3::from(j.axis.xyz.0);
        let axis = if kind == JointKind::Fixed {
            Unit::new_normalize(if a.norm() > 0.0 && a.iter().all(|v| v.is_finite()) {
                a
            } else {
                Vector3::x()
            })
        } else {
            if !(a.iter().all(|v| v.is_finite()) && a.norm() > 1e-12) {
                return Err(RobotError::BadAxis {
                    source_name: src(),
                    joint: j.name.clone(),
                    axis: j.axis.xyz.0,
                });
            }
            Unit::new_normalize(a)
        };
        let lim = &j.limit;
        finite(
            format!("joint `{}` limit", j.name),
            &[lim.lower, lim.upper, lim.velocity, lim.effort],
        )?;
        let (lower, upper) = match kind {
            JointKind::Revolute | JointKind::Prismatic => {
                if lim.lower > lim.upper || lim.velocity <= 0.0 {
                    return Err(RobotError::BadLimits {
                        source_name: src(),
                        joint: j.name.clone(),
                        lower: lim.lower,
                        upper: lim.upper,
                        velocity: lim.velocity,
                    });
                }
                (lim.lower, lim.upper)
            }
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            JointKind::Fixed => (0.0, 0.0),
        };
        let mimic = match &j.mimic {
            None => None,
            Some(m) => {
                let multiplier = m.multiplier.unwrap_or(1.0);
                let offset = m.offset.unwrap_or(0.0);
                finite(format!("joint `{}` mimic", j.name), &[multiplier, offset])?;
                Some(Mimic {
                    joint: m.joint.clone(),
                    multiplier,
                    offset,
                })
            }
        };
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent: j.parent.link.clone(),
            child: j.child.link.clone(),
            origin,
            axis,
            lower,
            upper,
            velocity: lim.velocity,
            effort: lim.effort,
            mimic,
        });
    }
    RobotModel::new(robot.name.clone(), source_name, links, joints)
}

/// URDF `<origin xyz rpy>` (rpy: fixed-axis roll about X, then pitch about Y,
/// then yaw about Z, i.e. `R = Rz(yaw) Ry(pitch) Rx(roll)`).
fn pose(p: &urdf_rs::Pose, what: &str, source_name: &str) -> Result<Isometry3<f64>, RobotError> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    if ![x, y, z, r, pi, ya].iter().all(|v| v.is_finite()) {
        return Err(RobotError::NonFiniteValue {
            source_name: source_name.to_string(),
            what: what.to_string(),
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    ))
}

fn geometry(
    g: &urdf_rs::Geometry,
    what: &str,
    source_name: &str,
    mesh_dir: Option<&Path>,
) -> Result<ShapeKind, RobotError> {
    let bad = |vals: &[f64]| {
        if vals.iter().all(|v| v.is_finite() && *v >= 0.0) {
            Ok(())
        } else {
            Err(RobotError::NonFiniteValue {
                source_name: source_name.to_string(),
                what: format!("{what} geometry (sizes must be finite and >= 0)"),
            })
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Box { size } => {
            bad(&size.0)?;
            ShapeKind::Box {
                half_extents: Vector3::from(size.0) / 2.0,
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            bad(&[*radius, *length])?;
            ShapeKind::Cylinder {
                radius: *radius,
                half_length: length / 2.0,
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            bad(&[*radius, *length])?;
            ShapeKind::Capsule {
                radius: *radius,
                half_length: length / 2.0,
            }
        }
        urdf_rs::Geometry::Sphere { radius } => {
            bad(&[*radius])?;
            ShapeKind::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
            bad(&scale)?;
            let p = PathBuf::from(filename);
            let path = match mesh_dir {
                Some(d) if p.is_relative() && !filename.contains("://") => d.join(p),
                _ => p,
            };
            ShapeKind::Mesh {
                path,
                scale: Vector3::from(scale),
            }
        }
    })
}
