//! Collision bodies of the pre-check: the robot's links with collision
//! shapes, the spoon on `spoon_mount`, and the scene's static pieces, as
//! parry3d shapes (f32) with bounding spheres for culling.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d::shape::SharedShape;
use psps_sim::rice::geometry::{Piece, SceneGeometry};
use psps_sim::robot::{RobotModel, SPOON_MOUNT};

/// One convex shape with its pose in its body's frame and a bounding sphere.
#[derive(Clone)]
pub(crate) struct BodyPiece {
    /// Pose of the parry shape in the body (link) frame; cylinders already
    /// turned so that parry's Y axis is our Z.
    pub local: Isometry3<f64>,
    /// Radius of a sphere about `local`'s origin that holds the shape (m).
    pub radius: f64,
    /// Smallest full extent of the shape (m): its thickness.
    pub thickness: f64,
    /// The parry shape.
    pub shape: SharedShape,
}

/// A rigid set of pieces that moves with one robot link (the spoon moves
/// with `spoon_mount`).
#[derive(Clone)]
pub(crate) struct Body {
    /// Name in reports (the link name, or `spoon`).
    pub name: String,
    /// Index of the link whose frame the pieces are in.
    pub link: usize,
    /// The pieces.
    pub pieces: Vec<BodyPiece>,
    /// Index of the nearest ancestor body (the collision parent).
    pub parent: Option<usize>,
    /// Bound on the distance (m) from the link's frame origin to any point of
    /// the pieces.
    pub reach: f64,
}

/// Which static part of the scene a piece belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum EnvGroup {
    Table,
    Floor,
    Source,
    Target,
}

impl EnvGroup {
    pub fn name(self) -> &'static str {
        match self {
            EnvGroup::Table => "table",
            EnvGroup::Floor => "floor",
            EnvGroup::Source => "rice container",
            EnvGroup::Target => "target bowl",
        }
    }
}

/// A static piece of the scene, posed in the world.
#[derive(Clone)]
pub(crate) struct EnvPiece {
    pub group: EnvGroup,
    pub pose: parry3d::math::Pose,
    pub center: Point3<f64>,
    pub radius: f64,
    pub thickness: f64,
    pub shape: SharedShape,
}

fn y_to_z() -> Isometry3<f64> {
    Isometry3::from_parts(
        Default::default(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    )
}

/// A scene piece as (pose of the parry shape in the piece's frame, shape,
/// bounding radius, thickness).
fn from_piece(p: &Piece) -> (Isometry3<f64>, SharedShape, f64, f64) {
    match p {
        Piece::Box { pose, half } => (
            *pose,
            SharedShape::cuboid(half[0] as f32, half[1] as f32, half[2] as f32),
            (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt(),
            2.0 * half[0].min(half[1]).min(half[2]),
        ),
        Piece::Cylinder {
            pose,
            radius,
            half_height,
        } => (
            pose * y_to_z(),
            SharedShape::cylinder(*half_height as f32, *radius as f32),
            (radius * radius + half_height * half_height).sqrt(),
            2.0 * radius.min(*half_height),
        ),
        Piece::Sphere { pose, radius } => (
            *pose,
            SharedShape::ball(*radius as f32),
            *radius,
            2.0 * radius,
        ),
        Piece::Capsule {
            pose,
            radius,
            half_length,
        } => (
            *pose,
            SharedShape::capsule_z(*half_length as f32, *radius as f32),
            radius + half_length,
            2.0 * radius,
        ),
        Piece::Hull { pose, hull } => (*pose, hull.shape(), hull.radius(), hull.thickness()),
    }
}

fn body_piece(p: &Piece) -> BodyPiece {
    let (local, shape, radius, thickness) = from_piece(p);
    BodyPiece {
        local,
        radius,
        thickness,
        shape,
    }
}

/// The robot's bodies (links with collision shapes, then the spoon; mesh
/// shapes as their convex hulls). `Ok(None)` if the model has no
/// `spoon_mount`; the error (a mesh that does not load) names the URDF, the
/// link and the mesh file.
pub(crate) fn robot_bodies(
    model: &RobotModel,
    geom: &SceneGeometry,
) -> Result<Option<Vec<Body>>, String> {
    let Some(mount) = model.link_index(SPOON_MOUNT) else {
        return Ok(None);
    };
    let mut bodies = Vec::new();
    let mut own = vec![None; model.links().len()];
    for (i, l) in model.links().iter().enumerate() {
        let pieces: Vec<BodyPiece> = l
            .collisions
            .iter()
            .enumerate()
            .map(|(k, s)| {
                Piece::from_robot_shape(&s.kind, &s.origin)
                    .map(|p| body_piece(&p))
                    .map_err(|e| {
                        format!(
                            "{}: link `{}` collision #{k}: {e}",
                            model.source_name(),
                            l.name
                        )
                    })
            })
            .collect::<Result<_, String>>()?;
        if !pieces.is_empty() && i != mount {
            own[i] = Some(bodies.len());
            bodies.push(Body {
                name: l.name.clone(),
                link: i,
                pieces,
                parent: None,
                reach: 0.0,
            });
        }
    }
    let spoon = bodies.len();
    bodies.push(Body {
        name: "spoon".into(),
        link: mount,
        pieces: geom.spoon.pieces.iter().map(body_piece).collect(),
        parent: None,
        reach: 0.0,
    });
    // collision parent: the nearest ancestor link that owns a body
    for body in bodies.iter_mut() {
        let mut link = body.link;
        let mut parent = None;
        while let Some(j) = model.parent_joint(&model.links()[link].name) {
            link = model.link_index(&j.parent).expect("parent link exists");
            if let Some(o) = own[link] {
                parent = Some(o);
                break;
            }
        }
        body.parent = parent;
    }
    debug_assert_eq!(bodies[spoon].name, "spoon");
    for b in bodies.iter_mut() {
        b.reach = b
            .pieces
            .iter()
            .map(|p| p.local.translation.vector.norm() + p.radius)
            .fold(0.0, f64::max);
    }
    Ok(Some(bodies))
}

/// The static pieces of the scene in the world frame.
pub(crate) fn env_pieces(geom: &SceneGeometry) -> Vec<EnvPiece> {
    let mut out = Vec::new();
    let groups: [(EnvGroup, &[Piece]); 4] = [
        (EnvGroup::Table, &geom.table.pieces),
        (EnvGroup::Floor, &geom.floor),
        (EnvGroup::Source, &geom.source.pieces),
        (EnvGroup::Target, &geom.target.pieces),
    ];
    for (group, pieces) in groups {
        for p in pieces {
            let (local, shape, radius, thickness) = from_piece(p);
            out.push(EnvPiece {
                group,
                pose: psps_sim::convert::pose(&local),
                center: Point3::from(local.translation.vector),
                radius,
                thickness,
                shape,
            });
        }
    }
    out
}

/// Sum of the lengths of the joint offsets on the path from `ancestor_link`
/// down to `link` (m); `None` if `ancestor_link` is not an ancestor of
/// `link` (or is `link`).
pub(crate) fn chain_length(model: &RobotModel, ancestor_link: usize, link: usize) -> Option<f64> {
    let mut l = link;
    let mut sum = 0.0;
    while l != ancestor_link {
        let j = model.parent_joint(&model.links()[l].name)?;
        sum += j.origin.translation.vector.norm();
        l = model.link_index(&j.parent).expect("parent link exists");
    }
    if link == ancestor_link {
        None
    } else {
        Some(sum)
    }
}

/// Whether `ancestor` is `link` or one of its ancestors.
pub(crate) fn is_ancestor_or_self(model: &RobotModel, ancestor: usize, link: usize) -> bool {
    let mut l = link;
    loop {
        if l == ancestor {
            return true;
        }
        match model.parent_joint(&model.links()[l].name) {
            Some(j) => l = model.link_index(&j.parent).expect("parent link exists"),
            None => return false,
        }
    }
}
