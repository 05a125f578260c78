//! Bring your own URDF (issue 8): resolve the mesh references of a user's URDF
//! (`package://NAME/...`, `file://...`, absolute or relative paths) to files,
//! check that each mesh loads with the mesh loader rapier3d-urdf uses
//! (`rapier3d_meshloader`: STL, Collada, OBJ) and, for collision meshes, that
//! its convex hull (times the URDF scale) has a volume, as the rice scene
//! simulates it ([`crate::rice::geometry::ConvexHull`]); and either fail with
//! an error naming the link and the file, or, with
//! [`ResolveOptions::primitive_fallback`], replace the mesh by a box of the
//! link's size and say so. [`ensure_spoon_mount`] then adds the bundled
//! spoon mount to a URDF without one.
//!
//! The result is plain data: a `urdf_rs::Robot` whose mesh file names are
//! absolute paths, ready for `crate::robot::urdf::from_robot` or
//! `rapier3d_urdf::UrdfRobot::from_robot` (with any `mesh_dir`: joining an
//! absolute path replaces it).
//!
//! Why check here: rapier3d-urdf silently drops a mesh it cannot load (the
//! link gets no collider), which in the rice scene would look like a spoon
//! passing through the rice; checking up front lets `--primitive-fallback`
//! replace it.

use std::path::{Path, PathBuf};

use rapier3d_urdf::urdf_rs::{
    self, Collision, Geometry, Joint, JointType, Link, LinkName, Pose, Robot, Vec3, Visual,
};

use crate::robot::{SPOON_BOWL, SPOON_MOUNT};
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

/// Edge (m) of the fallback box when a link has no usable inertia.
pub const DEFAULT_FALLBACK_EDGE: f64 = 0.05;
/// Smallest and largest fallback box edge (m): clamps the box computed from
/// the inertia (dummy links carry ~1e-9 kg m^2 inertias).
pub const FALLBACK_EDGE_RANGE: (f64, f64) = (0.005, 2.0);

/// The link the bundled `assets/pepper/pepper.urdf` holds the spoon mount on
/// (Pepper's left wrist and palm).
pub const MOUNT_PARENT: &str = "l_wrist";
/// Name of the bundled fixed joint `l_wrist` -> [`SPOON_MOUNT`].
pub const MOUNT_JOINT: &str = "SpoonMount";
/// Name of the bundled fixed joint [`SPOON_MOUNT`] -> [`SPOON_BOWL`].
pub const BOWL_JOINT: &str = "SpoonBowl";
/// Origin of [`MOUNT_JOINT`] in `l_wrist` as in the bundled URDF: xyz (m),
/// rpy (rad). The literals of the URDF file (-0.523599 is its 6-digit -pi/6).
#[allow(clippy::approx_constant)]
pub const MOUNT_ORIGIN: ([f64; 3], [f64; 3]) = ([0.08, 0.0, -0.02], [0.0, -0.349066, -0.523599]);
/// Origin of [`BOWL_JOINT`] in `spoon_mount` as in the bundled URDF: xyz (m),
/// rpy (rad) (the bowl centre; the rice-serving scene's `spoon.bowl_center`).
pub const BOWL_ORIGIN: ([f64; 3], [f64; 3]) = ([0.15, 0.0, -0.03], [0.0, 0.0, 0.0]);

/// How to resolve a URDF's meshes.
#[derive(Debug, Clone, Default)]
pub struct ResolveOptions {
    /// Where `package://NAME/rest` is looked up, in order: for each directory
    /// `D`, `D/NAME/rest`, and `D/rest` if `D`'s own folder name is `NAME`.
    /// Default: empty (see [`ResolveOptions::with_ros_package_path`]).
    pub package_path: Vec<PathBuf>,
    /// Replace a missing or unloadable mesh by a box of the link's size (from
    /// its inertia: the solid box of the same mass and principal moments;
    /// [`DEFAULT_FALLBACK_EDGE`] cube without one) and warn, instead of
    /// failing. Default: false.
    pub primitive_fallback: bool,
}

impl ResolveOptions {
    /// `package_path` followed by the entries of `ROS_PACKAGE_PATH`
    /// (`:`-separated; empty entries ignored).
    pub fn with_ros_package_path(package_path: Vec<PathBuf>, primitive_fallback: bool) -> Self {
        let mut package_path = package_path;
        if let Some(env) = std::env::var_os("ROS_PACKAGE_PATH") {
            package_path.extend(std::env::split_paths(&env).filter(|p| !p.as_os_str().is_empty()));
        }
        Self {
            package_path,
            primitive_fallback,
        }
    }
}

/// Why a URDF could not be resolved. Each variant names the URDF file, and
/// the link and mesh reference where there is one.
#[derive(Debug, thiserror::Error)]
pub enum ResolveError {
    /// The URDF file could not be read.
    #[error("{urdf}: cannot read: {error}")]
    Io {
        /// URDF file.
        urdf: String,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The URDF does not parse.
    #[error("{urdf}: not a valid URDF: {message}")]
    Parse {
        /// URDF file.
        urdf: String,
        /// urdf-rs's message.
        message: String,
    },
    /// `package://NAME/...` and no package directory holds NAME.
    #[error(
        "{urdf}: link `{link}`: mesh `{uri}`: package `{package}` not found in {searched} \
         (pass --package-path DIR or set ROS_PACKAGE_PATH; --primitive-fallback replaces the mesh by a box)"
    )]
    UnknownPackage {
        /// URDF file.
        urdf: String,
        /// Link whose geometry refers to the mesh.
        link: String,
        /// The reference as written.
        uri: String,
        /// The package name.
        package: String,
        /// The directories searched, for the message.
        searched: String,
    },
    /// The mesh file does not exist.
    #[error("{urdf}: link `{link}`: mesh `{uri}`: no such file {path} (--primitive-fallback replaces it by a box)")]
    MissingMesh {
        /// URDF file.
        urdf: String,
        /// Link.
        link: String,
        /// The reference as written.
        uri: String,
        /// Where it was looked for.
        path: PathBuf,
    },
    /// The mesh file exists but the mesh loader made no shape of it, or (a
    /// collision mesh) its convex hull has no volume.
    #[error(
        "{urdf}: link `{link}`: mesh `{uri}`: {path} could not be loaded as a mesh \
         (STL, Collada .dae and OBJ are supported): {reason} (--primitive-fallback replaces it by a box)"
    )]
    BadMesh {
        /// URDF file.
        urdf: String,
        /// Link.
        link: String,
        /// The reference as written.
        uri: String,
        /// The file.
        path: PathBuf,
        /// What the loader or the hull said.
        reason: String,
    },
    /// No `spoon_mount` link to hold the spoon, and no `l_wrist` link to add
    /// the bundled one to.
    #[error(
        "{urdf}: robot `{robot}` has no link `{SPOON_MOUNT}` (the frame the spoon is held in) and no \
         link `{MOUNT_PARENT}` to add psps-bench's spoon mount to: add a `{SPOON_MOUNT}` link fixed \
         to the hand, with a `{SPOON_BOWL}` child at the spoon bowl's centre (see assets/pepper/README.md)"
    )]
    NoSpoonMount {
        /// URDF file.
        urdf: String,
        /// The robot's name.
        robot: String,
    },
    /// A URI scheme other than `package://` or `file://`.
    #[error("{urdf}: link `{link}`: mesh `{uri}`: unsupported URI scheme (use package://, file:// or a path)")]
    Scheme {
        /// URDF file.
        urdf: String,
        /// Link.
        link: String,
        /// The reference as written.
        uri: String,
    },
}

/// Whether a mesh was a collision or a visual geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeometryRole {
    /// A `<collision>` geometry.
    Collision,
    /// A `<visual>` geometry.
    Visual,
}

/// What became of one mesh reference.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshOutcome {
    /// Loaded from this file.
    Loaded(PathBuf),
    /// Replaced by a box with these full edge lengths (m), because of this reason.
    Fallback {
        /// Box edges (m), before the URDF's mesh scale (which does not apply to it).
        size: [f64; 3],
        /// Why (the error message the mesh would have given).
        reason: String,
    },
}

/// One mesh reference of the URDF and its outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedMesh {
    /// Link name.
    pub link: String,
    /// Collision or visual.
    pub role: GeometryRole,
    /// The reference as written in the URDF.
    pub uri: String,
    /// What became of it.
    pub outcome: MeshOutcome,
}

/// A resolved URDF.
#[derive(Debug, Clone)]
pub struct ResolvedUrdf {
    /// The robot, with absolute mesh paths and fallback boxes in place.
    pub robot: Robot,
    /// The folder of the URDF file (what relative references were resolved against).
    pub base_dir: PathBuf,
    /// Every mesh reference, in link order.
    pub meshes: Vec<ResolvedMesh>,
    /// One line per fallback, for stderr.
    pub warnings: Vec<String>,
}

/// Reads and resolves a URDF file (see the module doc).
pub fn resolve_urdf_file(path: &Path, opts: &ResolveOptions) -> Result<ResolvedUrdf, ResolveError> {
    let urdf = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|error| ResolveError::Io {
        urdf: urdf.clone(),
        error,
    })?;
    let robot = urdf_rs::read_from_string(&text).map_err(|e| ResolveError::Parse {
        urdf: urdf.clone(),
        message: e.to_string(),
    })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let base = if base.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        base
    };
    resolve_robot(robot, &base, &urdf, opts)
}

/// Resolves the meshes of an already parsed robot; relative references are
/// taken from `base_dir`; `urdf` names the file in messages.
pub fn resolve_robot(
    mut robot: Robot,
    base_dir: &Path,
    urdf: &str,
    opts: &ResolveOptions,
) -> Result<ResolvedUrdf, ResolveError> {
    let mut meshes = Vec::new();
    let mut warnings = Vec::new();
    for link in &mut robot.links {
        let fallback_box = fallback_box(link);
        let name = link.name.clone();
        let mut geoms: Vec<(GeometryRole, &mut Geometry, &mut Pose)> = Vec::new();
        for Collision {
            geometry, origin, ..
        } in &mut link.collision
        {
            geoms.push((GeometryRole::Collision, geometry, origin));
        }
        for Visual {
            geometry, origin, ..
        } in &mut link.visual
        {
            geoms.push((GeometryRole::Visual, geometry, origin));
        }
        for (role, geometry, origin) in geoms {
            let Geometry::Mesh { filename, scale } = geometry else {
                continue;
            };
            let uri = filename.clone();
            // the hull (volume) matters only where the mesh is simulated
            let hull_scale = match role {
                GeometryRole::Collision => Some(scale.map(|s| s.0).unwrap_or([1.0; 3])),
                GeometryRole::Visual => None,
            };
            match locate_and_check(&uri, base_dir, urdf, &name, opts, hull_scale) {
                Ok(path) => {
                    if let Some(w) = collada_unit_warning(&path) {
                        warnings.push(format!("warning: {urdf}: link `{name}`: {w}"));
                    }
                    *filename = path.display().to_string();
                    meshes.push(ResolvedMesh {
                        link: name.clone(),
                        role,
                        uri,
                        outcome: MeshOutcome::Loaded(path),
                    });
                }
                Err(e) if opts.primitive_fallback && !matches!(e, ResolveError::Scheme { .. }) => {
                    let (size, center) = &fallback_box;
                    let size = *size;
                    warnings.push(format!(
                        "warning: {e}; using a box {:.3} x {:.3} x {:.3} m instead",
                        size[0], size[1], size[2]
                    ));
                    *geometry = Geometry::Box { size: Vec3(size) };
                    if let Some(c) = center {
                        *origin = c.clone();
                    }
                    meshes.push(ResolvedMesh {
                        link: name.clone(),
                        role,
                        uri,
                        outcome: MeshOutcome::Fallback {
                            size,
                            reason: e.to_string(),
                        },
                    });
                }
                Err(e) => return Err(e),
            }
        }
    }
    Ok(ResolvedUrdf {
        robot,
        base_dir: base_dir.to_path_buf(),
        meshes,
        warnings,
    })
}

/// Gives `robot` the spoon frames the rice-serving scene needs, as the
/// bundled `assets/pepper/pepper.urdf` has them: without a `spoon_mount`
/// link, adds the fixed joint [`MOUNT_JOINT`] (`l_wrist` -> `spoon_mount`,
/// [`MOUNT_ORIGIN`]) and, without a `spoon_bowl` link, [`BOWL_JOINT`]
/// (`spoon_mount` -> `spoon_bowl`, [`BOWL_ORIGIN`]), with massless links.
/// Returns a note saying what was added (for stderr), `None` if the robot
/// had both frames. `urdf` names the file in the note and the error
/// ([`ResolveError::NoSpoonMount`]: no `spoon_mount` and no `l_wrist`).
/// A joint name already taken gets a `_psps` suffix.
pub fn ensure_spoon_mount(robot: &mut Robot, urdf: &str) -> Result<Option<String>, ResolveError> {
    let has_link = |r: &Robot, n: &str| r.links.iter().any(|l| l.name == n);
    let has_mount = has_link(robot, SPOON_MOUNT);
    let has_bowl = has_link(robot, SPOON_BOWL);
    if has_mount && has_bowl {
        return Ok(None);
    }
    if !has_mount && !has_link(robot, MOUNT_PARENT) {
        return Err(ResolveError::NoSpoonMount {
            urdf: urdf.into(),
            robot: robot.name.clone(),
        });
    }
    let free_name = |r: &Robot, base: &str| {
        let mut name = base.to_string();
        while r.joints.iter().any(|j| j.name == name) {
            name.push_str("_psps");
        }
        name
    };
    let fixed = |name: String, parent: &str, child: &str, origin: ([f64; 3], [f64; 3])| Joint {
        name,
        joint_type: JointType::Fixed,
        origin: Pose {
            xyz: Vec3(origin.0),
            rpy: Vec3(origin.1),
        },
        parent: LinkName {
            link: parent.into(),
        },
        child: LinkName { link: child.into() },
        axis: Default::default(),
        limit: Default::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    };
    let frame = |name: &str| Link {
        name: name.into(),
        inertial: Default::default(),
        visual: Vec::new(),
        collision: Vec::new(),
    };
    let fmt = |o: ([f64; 3], [f64; 3])| {
        format!(
            "xyz=\"{} {} {}\" rpy=\"{} {} {}\"",
            o.0[0], o.0[1], o.0[2], o.1[0], o.1[1], o.1[2]
        )
    };
    let mut added = Vec::new();
    for (missing, joint, parent, child, origin) in [
        (
            !has_mount,
            MOUNT_JOINT,
            MOUNT_PARENT,
            SPOON_MOUNT,
            MOUNT_ORIGIN,
        ),
        (!has_bowl, BOWL_JOINT, SPOON_MOUNT, SPOON_BOWL, BOWL_ORIGIN),
    ] {
        if !missing {
            continue;
        }
        let name = free_name(robot, joint);
        added.push(format!(
            "joint `{name}` {parent} -> {child} {}",
            fmt(origin)
        ));
        robot.joints.push(fixed(name, parent, child, origin));
        robot.links.push(frame(child));
    }
    let missing = match (has_mount, has_bowl) {
        (false, false) => format!("links `{SPOON_MOUNT}` and `{SPOON_BOWL}`"),
        (false, true) => format!("link `{SPOON_MOUNT}`"),
        _ => format!("link `{SPOON_BOWL}`"),
    };
    Ok(Some(format!(
        "note: {urdf} has no {missing}; added the spoon mount of the bundled \
         assets/pepper/pepper.urdf: {}",
        added.join(", ")
    )))
}

/// The file a mesh reference points to, checked to exist and to load; with
/// `hull_scale`, also that its convex hull at that scale has a volume.
fn locate_and_check(
    uri: &str,
    base_dir: &Path,
    urdf: &str,
    link: &str,
    opts: &ResolveOptions,
    hull_scale: Option<[f64; 3]>,
) -> Result<PathBuf, ResolveError> {
    let path = locate(uri, base_dir, urdf, link, opts)?;
    if !path.is_file() {
        return Err(ResolveError::MissingMesh {
            urdf: urdf.into(),
            link: link.into(),
            uri: uri.into(),
            path,
        });
    }
    let bad = |path: PathBuf, reason: String| ResolveError::BadMesh {
        urdf: urdf.into(),
        link: link.into(),
        uri: uri.into(),
        path,
        reason,
    };
    if !mesh_loads(&path) {
        return Err(bad(path, "the loader made no shape of it".into()));
    }
    if let Some(scale) = hull_scale {
        if let Err(reason) = crate::rice::geometry::ConvexHull::from_mesh_file(&path, scale) {
            return Err(bad(path, reason));
        }
    }
    Ok(path)
}

fn locate(
    uri: &str,
    base_dir: &Path,
    urdf: &str,
    link: &str,
    opts: &ResolveOptions,
) -> Result<PathBuf, ResolveError> {
    if let Some(rest) = uri.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        for dir in &opts.package_path {
            let nested = dir.join(package).join(inner);
            if dir.join(package).is_dir() {
                return Ok(nested);
            }
            if dir.file_name().is_some_and(|n| n == package) && dir.is_dir() {
                return Ok(dir.join(inner));
            }
        }
        let searched = if opts.package_path.is_empty() {
            "no package directories".to_string()
        } else {
            opts.package_path
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        return Err(ResolveError::UnknownPackage {
            urdf: urdf.into(),
            link: link.into(),
            uri: uri.into(),
            package: package.into(),
            searched,
        });
    }
    if let Some(rest) = uri.strip_prefix("file://") {
        return Ok(PathBuf::from(rest));
    }
    if uri.contains("://") {
        return Err(ResolveError::Scheme {
            urdf: urdf.into(),
            link: link.into(),
            uri: uri.into(),
        });
    }
    Ok(base_dir.join(uri))
}

/// Whether rapier3d-urdf's mesh loader makes at least one collider of the
/// file: the same code path the scene will take, on a one-link robot.
fn mesh_loads(path: &Path) -> bool {
    let probe = Robot {
        name: "mesh_probe".into(),
        links: vec![Link {
            name: "probe".into(),
            inertial: Default::default(),
            visual: Vec::new(),
            collision: vec![Collision {
                name: None,
                origin: Pose::default(),
                geometry: Geometry::Mesh {
                    filename: path.display().to_string(),
                    scale: None,
                },
            }],
        }],
        joints: Vec::new(),
        materials: Vec::new(),
    };
    let options = UrdfLoaderOptions {
        create_colliders_from_collision_shapes: true,
        create_colliders_from_visual_shapes: false,
        ..Default::default()
    };
    let loaded = UrdfRobot::from_robot(&probe, options, Path::new("/"));
    loaded.links.iter().any(|l| !l.colliders.is_empty())
}

/// The fallback box of a link: full edges (m) of the solid box with the
/// link's mass and principal moments (`a^2 = 6 (Iyy + Izz - Ixx) / m`, ...),
/// clamped to [`FALLBACK_EDGE_RANGE`], centred at the inertial origin; a
/// [`DEFAULT_FALLBACK_EDGE`] cube at the geometry's origin without a mass.
fn fallback_box(link: &Link) -> ([f64; 3], Option<Pose>) {
    let m = link.inertial.mass.value;
    let i = &link.inertial.inertia;
    if !(m.is_finite() && m > 0.0) {
        return ([DEFAULT_FALLBACK_EDGE; 3], None);
    }
    let sq = [
        6.0 * (i.iyy + i.izz - i.ixx) / m,
        6.0 * (i.ixx + i.izz - i.iyy) / m,
        6.0 * (i.ixx + i.iyy - i.izz) / m,
    ];
    let (lo, hi) = FALLBACK_EDGE_RANGE;
    let edge = |s: f64| {
        if s.is_finite() && s > 0.0 {
            s.sqrt().clamp(lo, hi)
        } else {
            lo
        }
    };
    (
        [edge(sq[0]), edge(sq[1]), edge(sq[2])],
        Some(link.inertial.origin.clone()),
    )
}

/// A warning for a Collada file that the mesh loader (mesh-loader 0.1.13)
/// would misplace: it scales the vertices by `<unit meter>` but takes node
/// translations (`<translate>`, the last column of `<matrix>`) as metres.
/// `None` when the file is not `.dae`, its unit is 1 m, or no node translates.
pub fn collada_unit_warning(path: &Path) -> Option<String> {
    let is_dae = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("dae"));
    if !is_dae {
        return None;
    }
    let text = std::fs::read_to_string(path).ok()?;
    let unit: f64 = text
        .split("<unit")
        .nth(1)
        .and_then(|t| t.split("meter=\"").nth(1))
        .and_then(|t| t.split('"').next())
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(1.0);
    if (unit - 1.0).abs() < 1e-12 {
        return None;
    }
    let numbers = |body: &str| -> Vec<f64> {
        body.split_whitespace()
            .filter_map(|v| v.parse().ok())
            .collect()
    };
    let bodies = |tag: &str| -> Vec<Vec<f64>> {
        text.split(&format!("<{tag}"))
            .skip(1)
            .filter_map(|t| t.split_once('>').map(|(_, rest)| rest))
            .filter_map(|t| t.split(&format!("</{tag}>")).next())
            .map(numbers)
            .collect()
    };
    let moved = bodies("translate")
        .iter()
        .any(|v| v.iter().any(|x| x.abs() > 1e-12))
        || bodies("matrix")
            .iter()
            .any(|m| m.len() == 16 && [3, 7, 11].iter().any(|&i| m[i].abs() > 1e-12));
    moved.then(|| {
        format!(
            "mesh {}: Collada with <unit meter=\"{unit}\"> and translated nodes: the mesh loader \
             scales the vertices but not the node translations, so the shape may sit in the wrong place; \
             convert it to STL (or bake the node transforms) and check it with `psps eval --rerun F.rrd`",
            path.display()
        )
    })
}

/// A binary STL of the axis-aligned box with corners `lo`, `hi` (m; 12
/// triangles, outward normals): a stand-in mesh for a link, and what the
/// tests feed the mesh loader.
pub fn box_stl(lo: [f32; 3], hi: [f32; 3]) -> Vec<u8> {
    let c = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    // faces as quads of corner indices, counter-clockwise seen from outside
    let quads = [
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
    ];
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&12u32.to_le_bytes());
    for q in quads {
        for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            b.extend_from_slice(&[0u8; 12]);
            for v in tri {
                for x in c(v) {
                    b.extend_from_slice(&x.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory under the system temp dir (no tempfile dependency here).
    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("psps-urdf-resolve-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// A binary STL of the unit right tetrahedron (4 triangles).
    fn tetrahedron_stl() -> Vec<u8> {
        let p = [
            [0.0f32, 0.0, 0.0],
            [0.1, 0.0, 0.0],
            [0.0, 0.1, 0.0],
            [0.0, 0.0, 0.1],
        ];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&(faces.len() as u32).to_le_bytes());
        for f in faces {
            b.extend_from_slice(&[0u8; 12]); // normal: recomputed by loaders
            for v in f {
                for c in p[v] {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
        b
    }

    const ASCII_STL: &str = "solid cube_corner\n\
        facet normal 0 0 -1\n outer loop\n  vertex 0 0 0\n  vertex 0 0.1 0\n  vertex 0.1 0 0\n endloop\nendfacet\n\
        facet normal 0 -1 0\n outer loop\n  vertex 0 0 0\n  vertex 0.1 0 0\n  vertex 0 0 0.1\n endloop\nendfacet\n\
        facet normal -1 0 0\n outer loop\n  vertex 0 0 0\n  vertex 0 0 0.1\n  vertex 0 0.1 0\n endloop\nendfacet\n\
        facet normal 1 1 1\n outer loop\n  vertex 0.1 0 0\n  vertex 0 0.1 0\n  vertex 0 0 0.1\n endloop\nendfacet\n\
        endsolid cube_corner\n";

    /// Two links: `hand` with a `package://` STL, `spoon` with `mesh` (a relative path).
    fn urdf(spoon_mesh: &str) -> String {
        format!(
            r#"<?xml version="1.0"?>
<robot name="byo">
  <link name="hand">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0025"/>
    </inertial>
    <collision><geometry><mesh filename="package://my_robot/meshes/hand.stl" scale="1 1 1"/></geometry></collision>
  </link>
  <link name="spoon">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
    <collision><geometry><mesh filename="{spoon_mesh}"/></geometry></collision>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="hand"/><child link="spoon"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"#
        )
    }

    /// `root/urdf/robot.urdf`, `root/pkgs/my_robot/meshes/hand.stl` (binary),
    /// `root/urdf/spoon.stl` (ASCII).
    fn layout(name: &str, spoon_mesh: &str) -> (PathBuf, PathBuf) {
        let root = scratch(name);
        std::fs::create_dir_all(root.join("urdf")).unwrap();
        std::fs::create_dir_all(root.join("pkgs/my_robot/meshes")).unwrap();
        std::fs::write(
            root.join("pkgs/my_robot/meshes/hand.stl"),
            tetrahedron_stl(),
        )
        .unwrap();
        std::fs::write(root.join("urdf/spoon.stl"), ASCII_STL).unwrap();
        let u = root.join("urdf/robot.urdf");
        std::fs::write(&u, urdf(spoon_mesh)).unwrap();
        (root, u)
    }

    #[test]
    fn package_uris_and_relative_paths_resolve_and_load() {
        let (root, u) = layout("ok", "spoon.stl");
        let opts = ResolveOptions {
            package_path: vec![root.join("elsewhere"), root.join("pkgs")],
            primitive_fallback: false,
        };
        let r = resolve_urdf_file(&u, &opts).unwrap();
        assert!(r.warnings.is_empty());
        assert_eq!(r.meshes.len(), 2);
        assert_eq!(
            r.meshes[0].outcome,
            MeshOutcome::Loaded(root.join("pkgs/my_robot/meshes/hand.stl"))
        );
        assert_eq!(
            r.meshes[1].outcome,
            MeshOutcome::Loaded(root.join("urdf/spoon.stl"))
        );
        // The robot now loads in rapier3d-urdf with a collider on both links.
        let robot = UrdfRobot::from_robot(&r.robot, UrdfLoaderOptions::default(), &r.base_dir);
        assert_eq!(robot.links.len(), 2);
        assert!(robot.links.iter().all(|l| !l.colliders.is_empty()));
        // A package directory that is the package itself works too.
        let opts = ResolveOptions {
            package_path: vec![root.join("pkgs/my_robot")],
            primitive_fallback: false,
        };
        assert!(resolve_urdf_file(&u, &opts).is_ok());
    }

    #[test]
    fn missing_mesh_is_an_error_naming_link_and_file() {
        let (root, u) = layout("missing", "meshes/spoon_missing.stl");
        let opts = ResolveOptions {
            package_path: vec![root.join("pkgs")],
            primitive_fallback: false,
        };
        let e = resolve_urdf_file(&u, &opts).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ResolveError::MissingMesh { .. }), "{msg}");
        assert!(
            msg.contains("link `spoon`") && msg.contains("spoon_missing.stl"),
            "{msg}"
        );
        assert!(msg.contains("robot.urdf"), "{msg}");
        // An unknown package, too.
        let e = resolve_urdf_file(&u, &ResolveOptions::default()).unwrap_err();
        assert!(
            matches!(e, ResolveError::UnknownPackage { ref package, .. } if package == "my_robot"),
            "{e}"
        );
        assert!(e.to_string().contains("--package-path"));
    }

    #[test]
    fn unloadable_mesh_is_an_error() {
        let (root, u) = layout("garbage", "garbage.stl");
        std::fs::write(root.join("urdf/garbage.stl"), b"not a mesh at all").unwrap();
        let opts = ResolveOptions {
            package_path: vec![root.join("pkgs")],
            primitive_fallback: false,
        };
        let e = resolve_urdf_file(&u, &opts).unwrap_err();
        assert!(matches!(e, ResolveError::BadMesh { .. }), "{e}");
    }

    #[test]
    fn primitive_fallback_uses_the_box_of_the_links_inertia() {
        let (root, u) = layout("fallback", "meshes/spoon_missing.stl");
        let opts = ResolveOptions {
            package_path: vec![root.join("pkgs")],
            primitive_fallback: true,
        };
        let r = resolve_urdf_file(&u, &opts).unwrap();
        assert_eq!(r.warnings.len(), 1);
        assert!(r.warnings[0].contains("link `spoon`"), "{}", r.warnings[0]);
        // m = 1.2, (Ixx, Iyy, Izz) = (5, 4, 3)e-4: a^2 = 6 (4 + 3 - 5)e-4 / 1.2 = 1e-3,
        // b^2 = 6 (5 + 3 - 4)e-4 / 1.2 = 2e-3, c^2 = 6 (5 + 4 - 3)e-4 / 1.2 = 3e-3.
        let MeshOutcome::Fallback { size, .. } = &r.meshes[1].outcome else {
            panic!("{:?}", r.meshes[1]);
        };
        let want = [1e-3f64.sqrt(), 2e-3f64.sqrt(), 3e-3f64.sqrt()];
        assert!(
            size.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12),
            "{size:?}"
        );
        let spoon = &r.robot.links[1];
        assert!(matches!(spoon.collision[0].geometry, Geometry::Box { .. }));
        assert_eq!(spoon.collision[0].origin.xyz.0, [0.0, 0.0, 0.02]);
        let robot = UrdfRobot::from_robot(&r.robot, UrdfLoaderOptions::default(), &r.base_dir);
        assert!(robot.links.iter().all(|l| !l.colliders.is_empty()));
        // Without a mass: the default cube.
        let mut link = r.robot.links[1].clone();
        link.inertial.mass.value = 0.0;
        assert_eq!(fallback_box(&link).0, [DEFAULT_FALLBACK_EDGE; 3]);
    }
}
