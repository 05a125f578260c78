//! rerun logging of rice-serving rollouts (feature `rerun`): the static
//! scene once under `world/...`, then per recorded frame, under
//! `attempt/<label>/...`, the robot parts (a shape at the attempt's start
//! plus a `Transform3D` per frame), the grains (`Points3D` coloured by
//! region), the spoon's path, and the region masses and the scale reading
//! as `Scalars`. Several attempts can share one recording.
//!
//! Two timelines: `sim_time` (s) starts at 0 for every attempt, so the
//! attempts lie on top of each other there; [`SEARCH_TIME`] lays them end
//! to end in the order they were rolled out, each cleared
//! [`HOLD_S`] after it ends, so that one attempt is on show at a time.
//! The first attempt logged into a recording also sends the default
//! blueprint ([`send_blueprint`]): a 3D view framed on the table and the
//! bowls, the masses, the verdicts and the search on [`SEARCH_TIME`].
//!
//! Logging errors never fail a rollout: they are counted
//! ([`RolloutLogger::errors`]).

use rapier3d::na::Isometry3;
use rapier3d::na::{Point3, Vector3};
use rerun::{
    AsComponents, Boxes3D, Capsules3D, Clear, Color, Cylinders3D, Ellipsoids3D, EntityPath,
    FillMode, LineStrips3D, Mesh3D, Points3D, Quaternion, RecordingStream, RecordingStreamError,
    Scalars, SeriesLines, TextLog, Transform3D,
};

use crate::rice::config::SceneConfig;
use crate::rice::geometry::{Piece, SceneGeometry};
use crate::rice::record::RegionMasses;
use crate::rice::rollout::{KinPart, RolloutFrame, RolloutObserver, RolloutStart};

mod blueprint;
pub use blueprint::{send_blueprint, Framing, SEARCH_TIME};

/// How long an attempt's last frame stays on show on [`SEARCH_TIME`]
/// before it is cleared and the next attempt starts (s).
pub const HOLD_S: f64 = 1.0;

/// The mass series of an attempt (`attempt/<label>/mass_g/<name>`) and
/// their colours in the plot.
pub const MASS_SERIES: [(&str, [u8; 3]); 6] = [
    ("spoon", [240, 160, 0]),
    ("target", [40, 170, 60]),
    ("source", [40, 90, 220]),
    ("spilled", [220, 50, 40]),
    ("lost", [90, 90, 90]),
    ("scale_target", [20, 100, 40]),
];

fn quat(iso: &Isometry3<f64>) -> Quaternion {
    let q = iso.rotation.quaternion();
    Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

fn tr(iso: &Isometry3<f64>) -> [f32; 3] {
    let t = iso.translation.vector;
    [t.x as f32, t.y as f32, t.z as f32]
}

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

/// Logs pieces (posed in the entity's frame) as shapes at `path`
/// (boxes), `path/cylinders`, `path/spheres`, `path/capsules` and
/// `path/hulls` (the convex hulls of meshes, one `Mesh3D` of all of them, the
/// vertices posed in the entity's frame); static unless `temporal` (then
/// at the current time), filled when `solid`, else see-through.
fn log_pieces(
    rec: &RecordingStream,
    path: &str,
    pieces: &[Piece],
    color: [u8; 3],
    temporal: bool,
    solid: bool,
) -> Result<(), RecordingStreamError> {
    let fill = if solid {
        FillMode::Solid
    } else {
        FillMode::TransparentFillMajorWireframe
    };
    let put = |path: EntityPath, a: &dyn AsComponents| {
        if temporal {
            rec.log(path, a)
        } else {
            rec.log_static(path, a)
        }
    };
    let mut bc = Vec::new();
    let mut bh = Vec::new();
    let mut bq = Vec::new();
    let mut cc = Vec::new();
    let mut cl = Vec::new();
    let mut cr = Vec::new();
    let mut cq = Vec::new();
    let (mut sc, mut sr) = (Vec::new(), Vec::new());
    let (mut kc, mut kl, mut kr, mut kq) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut hv, mut ht): (Vec<[f32; 3]>, Vec<[u32; 3]>) = (Vec::new(), Vec::new());
    for p in pieces {
        match p {
            Piece::Box { pose, half } => {
                bc.push(tr(pose));
                bh.push([half[0] as f32, half[1] as f32, half[2] as f32]);
                bq.push(quat(pose));
            }
            Piece::Cylinder {
                pose,
                radius,
                half_height,
            } => {
                cc.push(tr(pose));
                cl.push(2.0 * *half_height as f32);
                cr.push(*radius as f32);
                cq.push(quat(pose));
            }
            Piece::Sphere { pose, radius } => {
                sc.push(tr(pose));
                let r = *radius as f32;
                sr.push([r, r, r]);
            }
            Piece::Capsule {
                pose,
                radius,
                half_length,
            } => {
                // rerun's capsule runs along +Z from its origin
                let start = pose * Point3::from(Vector3::new(0.0, 0.0, -half_length));
                kc.push([start.x as f32, start.y as f32, start.z as f32]);
                kl.push(2.0 * *half_length as f32);
                kr.push(*radius as f32);
                kq.push(quat(pose));
            }
            Piece::Hull { pose, hull } => {
                let base = hv.len() as u32;
                hv.extend(hull.points().iter().map(|v| {
                    let w = pose * Point3::new(v[0], v[1], v[2]);
                    [w.x as f32, w.y as f32, w.z as f32]
                }));
                ht.extend(hull.triangles().iter().map(|t| t.map(|i| i + base)));
            }
        }
    }
    if !hv.is_empty() {
        put(
            format!("{path}/hulls").into(),
            &Mesh3D::new(hv)
                .with_triangle_indices(ht)
                .with_albedo_factor([color[0], color[1], color[2], 255]),
        )?;
    }
    if !sc.is_empty() {
        put(
            format!("{path}/spheres").into(),
            &Ellipsoids3D::from_centers_and_half_sizes(sc, sr)
                .with_colors([rgb(color)])
                .with_fill_mode(fill),
        )?;
    }
    if !kc.is_empty() {
        put(
            format!("{path}/capsules").into(),
            &Capsules3D::from_lengths_and_radii(kl, kr)
                .with_translations(kc)
                .with_quaternions(kq)
                .with_colors([rgb(color)])
                .with_fill_mode(fill),
        )?;
    }
    if !bc.is_empty() {
        put(
            path.into(),
            &Boxes3D::from_centers_and_half_sizes(bc, bh)
                .with_quaternions(bq)
                .with_colors([rgb(color)])
                .with_fill_mode(fill),
        )?;
    }
    if !cc.is_empty() {
        put(
            format!("{path}/cylinders").into(),
            &Cylinders3D::from_lengths_and_radii(cl, cr)
                .with_centers(cc)
                .with_quaternions(cq)
                .with_colors([rgb(color)])
                .with_fill_mode(fill),
        )?;
    }
    Ok(())
}

/// Logs the static scene under `world/` (floor, table, source, target).
/// The floor is drawn as a thin patch under the table and the robot's base
/// (the scene's floor slab is many metres wide, and would set the viewer's
/// framing); the viewer's grid marks the rest of the floor plane (z = 0).
pub fn log_scene(
    rec: &RecordingStream,
    geom: &SceneGeometry,
    cfg: &SceneConfig,
) -> Result<(), RecordingStreamError> {
    let t = &geom.table;
    // the robot's base stands at the origin
    let (x0, x1) = (t.x[0].min(-FLOOR_BASE_HALF), t.x[1].max(FLOOR_BASE_HALF));
    let (y0, y1) = (t.y[0].min(-FLOOR_BASE_HALF), t.y[1].max(FLOOR_BASE_HALF));
    let m = FLOOR_MARGIN;
    let floor = [Piece::Box {
        pose: Isometry3::translation(
            (x0 + x1) / 2.0,
            (y0 + y1) / 2.0,
            -FLOOR_PATCH_HALF_THICKNESS,
        ),
        half: [
            (x1 - x0) / 2.0 + m,
            (y1 - y0) / 2.0 + m,
            FLOOR_PATCH_HALF_THICKNESS,
        ],
    }];
    log_pieces(rec, "world/floor", &floor, [150, 150, 150], false, true)?;
    log_pieces(rec, "world/table", &t.pieces, [160, 120, 80], false, true)?;
    log_pieces(
        rec,
        "world/source",
        &geom.source.pieces,
        cfg.source.color,
        false,
        true,
    )?;
    log_pieces(
        rec,
        "world/target",
        &geom.target.pieces,
        cfg.target.color,
        false,
        true,
    )?;
    Ok(())
}

/// Half-width of the robot's base on the floor patch (m).
const FLOOR_BASE_HALF: f64 = 0.3;
/// How far the floor patch reaches past the table and the base (m).
const FLOOR_MARGIN: f64 = 0.1;
/// Half-thickness of the floor patch (m).
const FLOOR_PATCH_HALF_THICKNESS: f64 = 0.005;

/// Logs one rollout into a recording.
pub struct RolloutLogger<'a> {
    rec: &'a RecordingStream,
    prefix: String,
    part_paths: Vec<String>,
    path_pts: Vec<[f32; 3]>,
    frames: usize,
    errors: usize,
    /// Where this attempt starts on [`SEARCH_TIME`] (s).
    search_t0: f64,
}

impl<'a> RolloutLogger<'a> {
    /// Starts logging attempt `attempt`: logs the static scene, each part's
    /// shape at the attempt's start and the style of the mass series. The
    /// attempt starts on [`SEARCH_TIME`] where the previous one logged on
    /// this thread ended (the timelines are per thread); the first one also
    /// sends the default blueprint. Resets this thread's time of `rec`.
    pub(crate) fn new(
        rec: &'a RecordingStream,
        attempt: &str,
        geom: &SceneGeometry,
        parts: &[KinPart],
        cfg: &SceneConfig,
    ) -> Self {
        let prefix = format!("attempt/{attempt}");
        let previous = rec.now().get(&SEARCH_TIME.into()).map(|t| t.get());
        let mut l = RolloutLogger {
            rec,
            prefix,
            part_paths: Vec::new(),
            path_pts: Vec::new(),
            frames: 0,
            errors: 0,
            search_t0: previous.map_or(0.0, |ns| ns as f64 * 1e-9),
        };
        if previous.is_none() {
            let r = send_blueprint(rec, &Framing::of(geom, cfg.total_mass_g()));
            l.check(r);
        }
        // the attempt's rows carry its own timelines only
        rec.reset_time();
        l.set_time(0.0);
        let r = log_scene(rec, geom, cfg);
        l.check(r);
        for p in parts {
            let path = format!("{}/robot/{}", l.prefix, p.name);
            let color = if p.name == "spoon" {
                cfg.spoon.color
            } else {
                [220, 220, 230]
            };
            // the arm see-through (it would hide the bowls), the spoon solid
            let r = log_pieces(rec, &path, &p.pieces, color, true, p.name == "spoon");
            l.check(r);
            l.part_paths.push(path);
        }
        for (name, c) in MASS_SERIES {
            let r = rec.log_static(
                format!("{}/mass_g/{name}", l.prefix),
                &SeriesLines::new()
                    .with_names([name])
                    .with_colors([rgb(c)])
                    .with_widths([2.0]),
            );
            l.check(r);
        }
        l
    }

    fn check(&mut self, r: Result<(), RecordingStreamError>) {
        if r.is_err() {
            self.errors += 1;
        }
    }

    /// Sets sim time `t` (s) and the matching [`SEARCH_TIME`].
    fn set_time(&self, t: f64) {
        self.rec.set_duration_secs("sim_time", t);
        self.rec.set_duration_secs(SEARCH_TIME, self.search_t0 + t);
    }

    /// Logging calls that failed.
    pub fn errors(&self) -> usize {
        self.errors
    }

    /// Logs one frame at sim time `t` (s): the parts' poses, the grains
    /// (`grains`: Points3D of spheres or Capsules3D of clumps, see
    /// [`grains_of`]) and the masses.
    pub(crate) fn frame(
        &mut self,
        t: f64,
        poses: &[Isometry3<f64>],
        grains: &dyn AsComponents,
        masses: &RegionMasses,
        scale_g: f64,
        bowl: &[f32; 3],
    ) {
        let rec = self.rec;
        self.set_time(t);
        for (k, pose) in poses.iter().enumerate() {
            let r = rec.log(
                self.part_paths[k].as_str(),
                &Transform3D::from_translation_rotation(tr(pose), quat(pose)),
            );
            self.check(r);
        }
        let r = rec.log(format!("{}/particles", self.prefix), grains);
        self.check(r);
        self.path_pts.push(*bowl);
        if self.frames.is_multiple_of(15) {
            let r = rec.log(
                format!("{}/spoon_path", self.prefix),
                &LineStrips3D::new([self.path_pts.clone()]).with_radii([0.002]),
            );
            self.check(r);
        }
        self.frames += 1;
        self.log_masses(masses, scale_g);
    }

    fn log_masses(&mut self, m: &RegionMasses, scale_g: f64) {
        let rec = self.rec;
        let values = [
            m.spoon_g,
            m.target_g,
            m.source_g,
            m.spilled_g(),
            m.lost_g,
            scale_g,
        ];
        for ((name, _), v) in MASS_SERIES.iter().zip(values) {
            let r = rec.log(
                format!("{}/mass_g/{name}", self.prefix),
                &Scalars::single(v),
            );
            self.check(r);
        }
    }

    /// Logs the final masses and the whole spoon path at sim time `t` (s),
    /// then, [`HOLD_S`] later on [`SEARCH_TIME`] only, clears the attempt's
    /// 3D entities (robot, grains, spoon path), where the next one starts.
    pub(crate) fn finish(&mut self, t: f64, masses: &RegionMasses) {
        let rec = self.rec;
        self.set_time(t);
        let r = rec.log(
            format!("{}/spoon_path", self.prefix),
            &LineStrips3D::new([self.path_pts.clone()]).with_radii([0.002]),
        );
        self.check(r);
        let r = rec.log(
            format!("{}/log", self.prefix),
            &TextLog::new(format!(
                "{}: final: target {:.2} g, spoon {:.2} g, source {:.2} g, spilled {:.2} g, lost {:.2} g",
                self.prefix.trim_start_matches("attempt/"),
                masses.target_g,
                masses.spoon_g,
                masses.source_g,
                masses.spilled_g(),
                masses.lost_g
            )),
        );
        self.check(r);
        rec.disable_timeline("sim_time");
        rec.set_duration_secs(SEARCH_TIME, self.search_t0 + t + HOLD_S);
        for (what, clear) in [
            ("robot", Clear::recursive()),
            ("particles", Clear::flat()),
            ("spoon_path", Clear::flat()),
        ] {
            let r = rec.log(format!("{}/{what}", self.prefix), &clear);
            self.check(r);
        }
    }
}

/// Logs rollouts into a recording (or nowhere, with `None`): the
/// [`RolloutObserver`] that starts a [`RolloutLogger`] for each rollout it
/// observes (attempt paths `attempt/<label>/...`).
pub struct RerunObserver<'a> {
    rec: Option<&'a RecordingStream>,
    logger: Option<RolloutLogger<'a>>,
    errors: usize,
}

impl<'a> RerunObserver<'a> {
    /// An observer logging into `rec` (`None`: a no-op).
    pub fn new(rec: Option<&'a RecordingStream>) -> Self {
        RerunObserver {
            rec,
            logger: None,
            errors: 0,
        }
    }

    /// Logging calls that failed, over the finished rollouts.
    pub fn errors(&self) -> usize {
        self.errors
    }
}

/// The grains of a frame, coloured by region: spheres as `Points3D` of
/// their radius; clumps (balls of radius r in a row along their body's X
/// axis) as `Capsules3D` of that radius between the outer balls' centres,
/// so that each grain is drawn in its shape and orientation.
pub fn grains_of(f: &RolloutFrame<'_>) -> Box<dyn AsComponents> {
    let (pos, reg) = f.live_grains();
    let colors: Vec<Color> = reg.iter().map(|r| rgb(r.color())).collect();
    if f.half_axis <= 0.0 {
        return Box::new(
            Points3D::new(pos)
                .with_radii([f.radius])
                .with_colors(colors),
        );
    }
    let h = f.half_axis;
    let rot = f.live_rotations();
    // rerun's capsule runs along +Z from its origin: turn +Z onto the
    // clump's X axis (a quarter turn about Y), start at its -X end
    let to_x = rapier3d::na::UnitQuaternion::from_axis_angle(
        &Vector3::y_axis(),
        std::f32::consts::FRAC_PI_2,
    );
    let mut starts = Vec::with_capacity(pos.len());
    let mut quats = Vec::with_capacity(pos.len());
    for (p, q) in pos.iter().zip(&rot) {
        let body = rapier3d::na::UnitQuaternion::from_quaternion(rapier3d::na::Quaternion::new(
            q[3], q[0], q[1], q[2],
        ));
        let axis = body * Vector3::x();
        starts.push([p[0] - h * axis.x, p[1] - h * axis.y, p[2] - h * axis.z]);
        let t = body * to_x;
        quats.push(Quaternion::from_xyzw([t.i, t.j, t.k, t.w]));
    }
    let n = starts.len();
    Box::new(
        Capsules3D::from_lengths_and_radii(vec![2.0 * h; n], vec![f.radius; n])
            .with_translations(starts)
            .with_quaternions(quats)
            .with_colors(colors),
    )
}

impl RolloutObserver for RerunObserver<'_> {
    fn start(&mut self, s: &RolloutStart<'_>) {
        if let Some(rec) = self.rec {
            let scene = s.scene;
            self.logger = Some(RolloutLogger::new(
                rec,
                s.attempt,
                scene.geometry(),
                s.parts,
                scene.config(),
            ));
        }
    }

    fn frame(&mut self, f: &RolloutFrame<'_>) {
        if let Some(l) = self.logger.as_mut() {
            let grains = grains_of(f);
            l.frame(f.t, f.poses, grains.as_ref(), f.masses, f.scale_g, &f.bowl);
        }
    }

    fn finish(&mut self, sim_time_s: f64, masses: &RegionMasses) {
        if let Some(mut l) = self.logger.take() {
            l.finish(sim_time_s, masses);
            self.errors += l.errors();
        }
    }
}
