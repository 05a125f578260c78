//! Plain `f64` geometry of the scene (m): the static parts as boxes and
//! cylinders, the spoon as a compound of boxes in its mount frame, and the
//! inner volumes that define the regions. Used to build the rapier world,
//! to classify grains and to draw the scene.

use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

use rapier3d::na::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::parry::shape::SharedShape;
use serde::Serialize;

use super::config::{BowlConfig, SceneConfig, SpoonConfig};

/// One convex piece of a compound.
#[derive(Debug, Clone)]
pub enum Piece {
    /// A box: pose of its centre, and half extents along its own axes (m).
    Box {
        /// Pose of the centre.
        pose: Isometry3<f64>,
        /// Half extents (m).
        half: [f64; 3],
    },
    /// A cylinder whose axis is its own Z: pose of its centre, radius and
    /// half height (m).
    Cylinder {
        /// Pose of the centre (axis along the pose's Z).
        pose: Isometry3<f64>,
        /// Radius (m).
        radius: f64,
        /// Half height (m).
        half_height: f64,
    },
    /// A sphere.
    Sphere {
        /// Pose of the centre.
        pose: Isometry3<f64>,
        /// Radius (m).
        radius: f64,
    },
    /// A capsule whose core segment runs along its own Z.
    Capsule {
        /// Pose of the centre (segment along the pose's Z).
        pose: Isometry3<f64>,
        /// Radius (m).
        radius: f64,
        /// Half length of the core segment, caps excluded (m).
        half_length: f64,
    },
    /// A convex polyhedron: the convex hull of a robot link's mesh (see
    /// [`ConvexHull`] for why a hull and not the triangle mesh).
    Hull {
        /// Pose of the hull's frame (the frame its points are given in).
        pose: Isometry3<f64>,
        /// The hull.
        hull: ConvexHull,
    },
}

/// A convex polyhedron given by its vertices and outward triangles, in its
/// own frame (m); built from points or from a mesh file
/// ([`ConvexHull::from_mesh_file`]), always closed and with a volume (the
/// constructors refuse flat or degenerate input).
///
/// Robot meshes are simulated as their convex hull, not as triangle meshes:
/// a triangle mesh is a hollow surface, so a grain that gets inside it (one
/// fast step, or a grain spawned next to a link) is not pushed out and stays
/// trapped; a solid convex shape always pushes a grain out. The price is
/// that concave details (the gap between fingers) are filled in.
#[derive(Clone)]
pub struct ConvexHull {
    points: Arc<Vec<[f64; 3]>>,
    triangles: Arc<Vec<[u32; 3]>>,
    shape: SharedShape,
}

impl std::fmt::Debug for ConvexHull {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConvexHull")
            .field("points", &self.points.len())
            .field("triangles", &self.triangles.len())
            .finish()
    }
}

impl ConvexHull {
    /// The convex hull of `points` (m, any order, duplicates allowed);
    /// `what` names the input in the error (e.g. the mesh file). Errors on
    /// non-finite points, fewer than 4 points or points that span no volume.
    pub fn from_points(points: &[[f64; 3]], what: &str) -> Result<Self, String> {
        if let Some(p) = points.iter().find(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(format!("{what}: vertex {p:?} is not finite"));
        }
        if points.len() < 4 {
            return Err(format!(
                "{what}: {} vertices, a convex hull needs at least 4",
                points.len()
            ));
        }
        let pts: Vec<rapier3d::math::Vector> = points
            .iter()
            .map(|p| rapier3d::math::Vector::new(p[0] as f32, p[1] as f32, p[2] as f32))
            .collect();
        let (verts, tris) = rapier3d::parry::transformation::try_convex_hull(&pts)
            .map_err(|e| format!("{what}: no convex hull of its vertices ({e})"))?;
        let flat = || {
            format!("{what}: the vertices are flat or degenerate (the convex hull has no volume)")
        };
        if verts.len() < 4 || tris.len() < 4 {
            return Err(flat());
        }
        let shape = SharedShape::convex_mesh(verts.clone(), &tris).ok_or_else(flat)?;
        let hull = ConvexHull {
            points: Arc::new(
                verts
                    .iter()
                    .map(|v| [v.x as f64, v.y as f64, v.z as f64])
                    .collect(),
            ),
            triangles: Arc::new(tris),
            shape,
        };
        if hull.volume() <= 0.0 {
            return Err(flat());
        }
        Ok(hull)
    }

    /// The convex hull of every vertex of a mesh file (STL, Collada `.dae`,
    /// OBJ; read by `rapier3d_meshloader`'s loader; every sub-mesh of the
    /// file, as stored, goes into one hull), each vertex multiplied by
    /// `scale` per axis (the URDF `<mesh scale>`). The error names the file.
    pub fn from_mesh_file(path: &Path, scale: [f64; 3]) -> Result<Self, String> {
        let what = format!("mesh {}", path.display());
        let scene = rapier3d_meshloader::mesh_loader::Loader::default()
            .load(path)
            .map_err(|e| format!("{what}: cannot load: {e}"))?;
        let points: Vec<[f64; 3]> = scene
            .meshes
            .iter()
            .flat_map(|m| m.vertices.iter())
            .map(|v| {
                [
                    v[0] as f64 * scale[0],
                    v[1] as f64 * scale[1],
                    v[2] as f64 * scale[2],
                ]
            })
            .collect();
        if points.is_empty() {
            return Err(format!(
                "{what}: no vertices (unsupported or empty mesh file)"
            ));
        }
        Self::from_points(&points, &what)
    }

    /// The hull's vertices (m, hull frame).
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The hull's triangles (indices into [`Self::points`]), counter-clockwise
    /// seen from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The parry shape (f32 convex polyhedron, hull frame), for colliders and
    /// distance queries.
    pub fn shape(&self) -> SharedShape {
        self.shape.clone()
    }

    /// Smallest and largest corner of the axis-aligned box of the vertices
    /// (m, hull frame).
    pub fn aabb(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in self.points.iter() {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }

    /// Largest distance of a vertex from the frame origin (m): the radius of
    /// a sphere about the origin that holds the hull.
    pub fn radius(&self) -> f64 {
        self.points
            .iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
            .fold(0.0, f64::max)
    }

    /// The hull's thickness (m): its least width over the directions of its
    /// face normals and the three axes. For a box this is its smallest edge.
    pub fn thickness(&self) -> f64 {
        let width = |n: Vector3<f64>| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for p in self.points.iter() {
                let d = n.x * p[0] + n.y * p[1] + n.z * p[2];
                lo = lo.min(d);
                hi = hi.max(d);
            }
            hi - lo
        };
        let mut best = [Vector3::x(), Vector3::y(), Vector3::z()]
            .into_iter()
            .map(width)
            .fold(f64::INFINITY, f64::min);
        for t in self.triangles.iter() {
            let [a, b, c] = t.map(|i| Vector3::from(self.points[i as usize]));
            let n = (b - a).cross(&(c - a));
            let len = n.norm();
            if len > 1e-15 {
                best = best.min(width(n / len));
            }
        }
        best
    }

    /// Volume (m³), from the outward triangles.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| Vector3::from(self.points[i as usize]));
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }
}

impl Piece {
    /// The piece of a robot link's collision shape (plain data from the URDF),
    /// posed in the link frame. A mesh becomes the [`Piece::Hull`] of its
    /// vertices times the URDF scale ([`ConvexHull::from_mesh_file`]); the
    /// error (a mesh that does not load or spans no volume) names the file.
    pub fn from_robot_shape(
        kind: &crate::robot::ShapeKind,
        origin: &Isometry3<f64>,
    ) -> Result<Piece, String> {
        use crate::robot::ShapeKind;
        let pose = *origin;
        Ok(match kind {
            ShapeKind::Box { half_extents } => Piece::Box {
                pose,
                half: [half_extents.x, half_extents.y, half_extents.z],
            },
            ShapeKind::Cylinder {
                radius,
                half_length,
            } => Piece::Cylinder {
                pose,
                radius: *radius,
                half_height: *half_length,
            },
            ShapeKind::Capsule {
                radius,
                half_length,
            } => Piece::Capsule {
                pose,
                radius: *radius,
                half_length: *half_length,
            },
            ShapeKind::Sphere { radius } => Piece::Sphere {
                pose,
                radius: *radius,
            },
            ShapeKind::Mesh { path, scale } => Piece::Hull {
                pose,
                hull: ConvexHull::from_mesh_file(path, [scale.x, scale.y, scale.z])?,
            },
        })
    }

    fn aabox(center: [f64; 3], half: [f64; 3]) -> Self {
        Piece::Box {
            pose: Isometry3::translation(center[0], center[1], center[2]),
            half,
        }
    }
}

/// The static parts, for contact reports and drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StaticPart {
    /// The floor slab (z <= 0).
    Floor,
    /// The table.
    Table,
    /// The rice container.
    Source,
    /// The target bowl.
    Target,
}

impl StaticPart {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            StaticPart::Floor => "floor",
            StaticPart::Table => "table",
            StaticPart::Source => "source",
            StaticPart::Target => "target",
        }
    }
}

/// A bowl on the table: a regular polygonal prism of walls on a floor.
#[derive(Debug, Clone)]
pub struct Bowl {
    /// Centre (m) [x, y].
    pub center: [f64; 2],
    /// Centre-to-inner-wall distance (m).
    pub apothem: f64,
    /// Wall thickness (m).
    pub wall_thickness: f64,
    /// Number of walls.
    pub sides: usize,
    /// Height of the floor's top (m).
    pub floor_top_z: f64,
    /// Height of the rim (m).
    pub rim_z: f64,
    /// Height of the floor's bottom (= table top) (m).
    pub base_z: f64,
    /// Walls and floor.
    pub pieces: Vec<Piece>,
    /// Outward unit normals of the walls (x, y).
    normals: Vec<[f64; 2]>,
}

impl Bowl {
    fn build(cfg: &BowlConfig, table_top: f64) -> Self {
        let a = cfg.inner_diameter / 2.0;
        let n = cfg.sides;
        let wt = cfg.wall_thickness;
        let floor_top = table_top + cfg.floor_thickness;
        let rim = floor_top + cfg.depth;
        let mut pieces = Vec::with_capacity(n + 1);
        // floor: a cylinder reaching under the walls
        let r_floor = a + wt;
        pieces.push(Piece::Cylinder {
            pose: Isometry3::translation(
                cfg.center[0],
                cfg.center[1],
                table_top + cfg.floor_thickness / 2.0,
            ),
            radius: r_floor,
            half_height: cfg.floor_thickness / 2.0,
        });
        // walls: long enough at their outer face to close the corners
        let half_len = (a + wt) * (PI / n as f64).tan();
        let wall_h = rim - table_top;
        for k in 0..n {
            let th = 2.0 * PI * k as f64 / n as f64;
            let d = a + wt / 2.0;
            let c = Vector3::new(
                cfg.center[0] + d * th.cos(),
                cfg.center[1] + d * th.sin(),
                table_top + wall_h / 2.0,
            );
            pieces.push(Piece::Box {
                pose: Isometry3::from_parts(
                    Translation3::from(c),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), th),
                ),
                half: [wt / 2.0, half_len, wall_h / 2.0],
            });
        }
        Bowl {
            center: cfg.center,
            apothem: a,
            wall_thickness: wt,
            sides: n,
            floor_top_z: floor_top,
            rim_z: rim,
            base_z: table_top,
            pieces,
            normals: (0..n)
                .map(|k| {
                    let th = 2.0 * PI * k as f64 / n as f64;
                    [th.cos(), th.sin()]
                })
                .collect(),
        }
    }

    /// Largest distance of `p`'s horizontal position past the polygon with
    /// apothem `apothem` around the centre (m); <= 0 inside.
    fn polygon_excess(&self, p: &Point3<f64>, apothem: f64) -> f64 {
        let dx = p.x - self.center[0];
        let dy = p.y - self.center[1];
        let mut worst = f64::NEG_INFINITY;
        for n in &self.normals {
            worst = worst.max(dx * n[0] + dy * n[1]);
        }
        worst - apothem
    }

    /// Horizontal distance from `p` to the nearest inner wall (m);
    /// negative outside.
    pub fn clearance(&self, p: &Point3<f64>) -> f64 {
        -self.polygon_excess(p, self.apothem)
    }

    /// Whether a grain centre is inside the inner volume, up to `heap` m above the rim.
    pub fn contains(&self, p: &Point3<f64>, heap: f64) -> bool {
        p.z >= self.floor_top_z - 1e-3
            && p.z <= self.rim_z + heap
            && self.polygon_excess(p, self.apothem) <= 0.0
    }

    /// Whether a horizontal position is within the bowl's outer rim (over it).
    pub fn is_over(&self, p: &Point3<f64>) -> bool {
        self.polygon_excess(p, self.apothem + self.wall_thickness) <= 0.0
    }

    /// Whether a grain centre lies inside the floor slab, deeper than `depth`
    /// below its top: it was pushed through geometry.
    pub fn in_floor(&self, p: &Point3<f64>, depth: f64) -> bool {
        p.z < self.floor_top_z - depth
            && p.z > self.base_z - 0.05
            && self.polygon_excess(p, self.apothem) <= 0.0
    }

    /// Area of the inner floor (m²).
    pub fn inner_area(&self) -> f64 {
        super::config::polygon_area(self.apothem, self.sides)
    }
}

/// The table: a box whose top is at `top_z`.
#[derive(Debug, Clone)]
pub struct Table {
    /// Top height (m).
    pub top_z: f64,
    /// X extent (m).
    pub x: [f64; 2],
    /// Y extent (m).
    pub y: [f64; 2],
    /// Slab thickness (m).
    pub thickness: f64,
    /// The slab and its four legs.
    pub pieces: Vec<Piece>,
}

impl Table {
    /// Whether a point is over the table's top (horizontally).
    pub fn is_over(&self, p: &Point3<f64>) -> bool {
        p.x >= self.x[0] && p.x <= self.x[1] && p.y >= self.y[0] && p.y <= self.y[1]
    }
}

/// The spoon in its mount frame: compound pieces and the inner volume.
#[derive(Debug, Clone)]
pub struct SpoonGeom {
    /// Colliders, posed in the mount frame.
    pub pieces: Vec<Piece>,
    /// Inner volume of the bowl in the mount frame (m): min corner.
    pub inner_min: [f64; 3],
    /// Inner volume of the bowl in the mount frame (m): max corner (rim + heap).
    pub inner_max: [f64; 3],
    /// Centre of the bowl's inner volume (m), mount frame.
    pub bowl_center: [f64; 3],
    /// Index of the first piece that belongs to the bowl (the handle is piece 0).
    pub bowl_pieces: std::ops::Range<usize>,
}

impl SpoonGeom {
    /// Builds the spoon from its configuration.
    pub fn build(s: &SpoonConfig) -> Self {
        let [bx, by, bz] = s.bowl_center;
        let (l, w, d, th) = (s.bowl_length, s.bowl_width, s.bowl_depth, s.thickness);
        let floor_top = bz - d / 2.0;
        let rim = bz + d / 2.0;
        let mut pieces = Vec::new();
        // handle: from behind the grip (origin) to the top of the back wall
        let a = Vector3::new(-s.handle_back, 0.0, 0.0);
        let b = Vector3::new(bx - l / 2.0 - th, by, rim - s.handle_thickness / 2.0);
        let dir = b - a;
        let len = dir.norm();
        let pitch = (-dir.z).atan2((dir.x * dir.x + dir.y * dir.y).sqrt());
        let yaw = dir.y.atan2(dir.x);
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch);
        pieces.push(Piece::Box {
            pose: Isometry3::from_parts(Translation3::from((a + b) / 2.0), rot),
            half: [len / 2.0, s.handle_width / 2.0, s.handle_thickness / 2.0],
        });
        let first_bowl = pieces.len();
        // floor plate
        pieces.push(Piece::aabox(
            [bx, by, floor_top - th / 2.0],
            [l / 2.0 + th, w / 2.0 + th, th / 2.0],
        ));
        // side walls (±Y)
        for sgn in [-1.0, 1.0] {
            pieces.push(Piece::aabox(
                [bx, by + sgn * (w / 2.0 + th / 2.0), bz],
                [l / 2.0 + th, th / 2.0, d / 2.0],
            ));
        }
        // back wall (toward the grip)
        pieces.push(Piece::aabox(
            [bx - l / 2.0 - th / 2.0, by, bz],
            [th / 2.0, w / 2.0, d / 2.0],
        ));
        // tip wall (lower)
        pieces.push(Piece::aabox(
            [bx + l / 2.0 + th / 2.0, by, floor_top + s.tip_height / 2.0],
            [th / 2.0, w / 2.0, s.tip_height / 2.0],
        ));
        let last = pieces.len();
        SpoonGeom {
            pieces,
            inner_min: [bx - l / 2.0, by - w / 2.0, floor_top - 1e-3],
            inner_max: [bx + l / 2.0, by + w / 2.0, rim + s.heap_height],
            bowl_center: s.bowl_center,
            bowl_pieces: first_bowl..last,
        }
    }

    /// Whether a point given in the mount frame is in the bowl's volume,
    /// grown by `margin` (m) on every side.
    pub fn contains_local(&self, p: &Point3<f64>, margin: f64) -> bool {
        (0..3).all(|k| p[k] >= self.inner_min[k] - margin && p[k] <= self.inner_max[k] + margin)
    }
}

/// All static geometry of a scene plus the spoon.
#[derive(Debug, Clone)]
pub struct SceneGeometry {
    /// The floor slab (top at z = 0).
    pub floor: Vec<Piece>,
    /// The table.
    pub table: Table,
    /// The rice container.
    pub source: Bowl,
    /// The target bowl.
    pub target: Bowl,
    /// The spoon (mount frame).
    pub spoon: SpoonGeom,
}

impl SceneGeometry {
    /// Builds all geometry from a validated configuration.
    pub fn build(cfg: &SceneConfig) -> Self {
        let t = &cfg.table;
        let cx = (t.x[0] + t.x[1]) / 2.0;
        let cy = (t.y[0] + t.y[1]) / 2.0;
        let hx = (t.x[1] - t.x[0]) / 2.0;
        let hy = (t.y[1] - t.y[0]) / 2.0;
        let mut table_pieces = vec![Piece::aabox(
            [cx, cy, t.top_z - t.thickness / 2.0],
            [hx, hy, t.thickness / 2.0],
        )];
        let leg = 0.02;
        let leg_h = (t.top_z - t.thickness) / 2.0;
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                table_pieces.push(Piece::aabox(
                    [cx + sx * (hx - leg), cy + sy * (hy - leg), leg_h],
                    [leg, leg, leg_h],
                ));
            }
        }
        let f = cfg.bounds.floor_half_size;
        SceneGeometry {
            floor: vec![Piece::aabox([0.0, 0.0, -0.05], [f, f, 0.05])],
            table: Table {
                top_z: t.top_z,
                x: t.x,
                y: t.y,
                thickness: t.thickness,
                pieces: table_pieces,
            },
            source: Bowl::build(&cfg.source, t.top_z),
            target: Bowl::build(&cfg.target, t.top_z),
            spoon: SpoonGeom::build(&cfg.spoon),
        }
    }
}
