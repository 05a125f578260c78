//! A spoon driven along a pose path, without the robot: for tests, the
//! benchmark and tuning the physics while the arm is not in the loop. The
//! path gives the spoon bowl's centre and orientation over time; the mount
//! pose follows from the spoon's geometry.

use rapier3d::na::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use super::geometry::SpoonGeom;
use super::world::SettledScene;

/// One keyframe: at time `t` (s) the bowl centre is at `bowl` (m, world)
/// and the spoon's orientation is yaw about Z, then pitch about the spoon's
/// Y (positive: tip down), then roll about the handle (rad).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SpoonKey {
    /// Time (s).
    pub t: f64,
    /// Bowl centre (m).
    pub bowl: [f64; 3],
    /// Yaw (rad).
    pub yaw: f64,
    /// Pitch (rad), positive tips the bowl's tip down.
    pub pitch: f64,
    /// Roll about the handle (rad).
    pub roll: f64,
}

impl SpoonKey {
    fn rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), self.pitch)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.roll)
    }
}

/// A spoon pose path: keyframes interpolated linearly in position and
/// spherically in orientation (about the bowl's centre).
#[derive(Debug, Clone, Serialize)]
pub struct SpoonPath {
    /// Keyframes, times strictly increasing.
    pub keys: Vec<SpoonKey>,
    bowl_local: [f64; 3],
}

impl SpoonPath {
    /// A path through these keyframes for a spoon of this geometry.
    /// Returns `None` if there are fewer than 2 keys or times do not increase.
    pub fn new(keys: Vec<SpoonKey>, spoon: &SpoonGeom) -> Option<Self> {
        if keys.len() < 2
            || keys
                .windows(2)
                .any(|w| w[1].t.partial_cmp(&w[0].t) != Some(std::cmp::Ordering::Greater))
        {
            return None;
        }
        Some(SpoonPath {
            keys,
            bowl_local: spoon.bowl_center,
        })
    }

    /// Duration (s) from the first key's time (0 for the hand-made path).
    pub fn duration(&self) -> f64 {
        self.keys[self.keys.len() - 1].t - self.keys[0].t
    }

    /// Start time (s).
    pub fn t0(&self) -> f64 {
        self.keys[0].t
    }

    /// The mount pose (world) at time `t` (held at the ends).
    pub fn mount_pose(&self, t: f64) -> Isometry3<f64> {
        let k = &self.keys;
        let (a, b, s) = if t <= k[0].t {
            (&k[0], &k[0], 0.0)
        } else if t >= k[k.len() - 1].t {
            (&k[k.len() - 1], &k[k.len() - 1], 0.0)
        } else {
            let i = k.partition_point(|x| x.t <= t) - 1;
            let s = (t - k[i].t) / (k[i + 1].t - k[i].t);
            // smoothstep: zero velocity at keys, so the spoon does not jerk
            (&k[i], &k[i + 1], s * s * (3.0 - 2.0 * s))
        };
        let pa = Vector3::from(a.bowl);
        let pb = Vector3::from(b.bowl);
        let c = pa + (pb - pa) * s;
        let ra = a.rotation();
        let rb = b.rotation();
        let r = ra.try_slerp(&rb, s, 1e-9).unwrap_or(rb);
        let bl = Vector3::from(self.bowl_local);
        Isometry3::from_parts(Translation3::from(c - r * bl), r)
    }

    /// A hand-made scoop-and-dump path adapted to a settled pile: dip the
    /// spoon tip-down behind the container's centre, level it about 8 mm
    /// under the pile's surface while dragging it forward, tilt the tip up,
    /// lift, carry over the target bowl and turn it over. About 9 s.
    pub fn scoop_and_dump(settled: &SettledScene) -> Self {
        let g = settled.scene().geometry();
        let spoon = &g.spoon;
        let cfg = settled.scene().config();
        let d = cfg.spoon.bowl_depth;
        let th = cfg.spoon.thickness;
        let r = cfg.food().radius;
        let src = &g.source;
        let tgt = &g.target;
        let surface = settled.report.surface_z;
        // rim 8 mm under the surface, floor plate at least a grain above the container floor
        let dig = (surface - 0.008 - d / 2.0).max(src.floor_top_z + d / 2.0 + th + 2.0 * r + 0.004);
        let [sx, sy] = src.center;
        let [tx, ty] = tgt.center;
        let high = src.rim_z.max(tgt.rim_z) + 0.06;
        let key = |t: f64, bowl: [f64; 3], pitch: f64, roll: f64| SpoonKey {
            t,
            bowl,
            yaw: 0.0,
            pitch,
            roll,
        };
        let keys = vec![
            key(0.0, [sx - 0.03, sy, surface + 0.05], 0.35, 0.0),
            key(1.2, [sx - 0.03, sy, dig + 0.006], 0.35, 0.0),
            key(2.4, [sx - 0.005, sy, dig], 0.0, 0.0),
            key(3.4, [sx + 0.02, sy, dig], -0.15, 0.0),
            key(4.6, [sx + 0.02, sy, high], -0.15, 0.0),
            key(6.6, [tx, ty, high], -0.1, 0.0),
            key(8.0, [tx, ty, tgt.rim_z + 0.04], 1.7, 0.0),
            key(9.0, [tx, ty, tgt.rim_z + 0.04], 1.7, 0.0),
        ];
        SpoonPath::new(keys, spoon).expect("increasing keys")
    }

    /// The bowl centre (world, m) at time `t`.
    pub fn bowl_center(&self, t: f64) -> Point3<f64> {
        self.mount_pose(t) * Point3::from(self.bowl_local)
    }
}
