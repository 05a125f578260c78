//! The one place where our `f64` nalgebra types become rapier 0.36's `f32`
//! glam types and back. rapier's public math is glam (through parry's
//! `glamx`): `Pose` = rotation (a glam `Quat`) + translation (`Vec3`).

use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::na::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// A point or vector (m) to rapier's `Vector`.
pub fn vec3(v: [f64; 3]) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// An nalgebra vector (m) to rapier's `Vector`.
pub fn na_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// An nalgebra point (m) to rapier's `Vector`.
pub fn na_point(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

/// rapier's `Vector` to `[f64; 3]` (m).
pub fn to_arr(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

/// rapier's `Vector` to an nalgebra point (m).
pub fn to_na_point(v: Vector) -> Point3<f64> {
    Point3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// A rigid transform (m, unit quaternion) to rapier's `Pose`.
pub fn pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    let rot = Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
    Pose::from_parts(na_vec(&iso.translation.vector), rot)
}

/// rapier's `Pose` to an `f64` rigid transform.
pub fn to_iso(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    let t = p.translation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::new_normalize(Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

/// The quaternion of a transform as `[x, y, z, w]` (for records and rerun).
pub fn quat_xyzw(iso: &Isometry3<f64>) -> [f64; 4] {
    let q = iso.rotation.quaternion();
    [q.i, q.j, q.k, q.w]
}

/// The translation of a transform as `[x, y, z]` (m).
pub fn translation(iso: &Isometry3<f64>) -> [f64; 3] {
    let t = iso.translation.vector;
    [t.x, t.y, t.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_moves_points_alike() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.3, -0.5, 1.1));
        let p = pose(&iso);
        let x = Point3::new(0.05, 0.02, -0.07);
        let a = iso * x;
        let b = p.transform_point(na_point(&x));
        for k in 0..3 {
            assert!((a[k] - b[k] as f64).abs() < 1e-6, "{a:?} vs {b:?}");
        }
        let back = to_iso(&p);
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-6);
    }
}
