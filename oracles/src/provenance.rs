//! Provenance: what a verdict (or a whole run) was judged against, so that
//! `psps compare` and `psps run --teacher replay:FILE` can re-create the
//! same setup, and refuse when they cannot.
//!
//! Every verdict record and every `summary.json` carries one. Files are
//! named by absolute path and identified by content hash (FNV-1a, 16 hex
//! digits): the scene file's and the URDF file's bytes, the demonstration's
//! [`psps::Trajectory::content_hash`].

use psps_sim::rice::config::{FoodConfig, PhysicsConfig};
use serde::{Deserialize, Serialize};

/// The setup of a task: scene, demonstration, robot, physics, food, oracle
/// threshold and pile seed. Fields that a scene kind does not have (the 2D
/// scene has no robot, physics, food or pile) are `None`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Provenance {
    /// The scene kind (`feeding-2d`, `rice-serving`).
    pub kind: String,
    /// The scene file (absolute path).
    pub scene_file: String,
    /// FNV-1a hash of the scene file's bytes.
    pub scene_hash: String,
    /// The demonstration file (absolute path), `None` if it was drawn by the
    /// scene's generator (see `demo_seed`).
    pub demo_file: Option<String>,
    /// Whether the demonstration was given by the user (`--demo`) rather than
    /// the scene's own `demo`.
    #[serde(default)]
    pub demo_given: bool,
    /// The generator seed of a drawn demonstration (feeding-2d).
    pub demo_seed: Option<u64>,
    /// The demonstration's [`psps::Trajectory::content_hash`].
    pub demo_hash: String,
    /// The URDF the rollouts used (absolute path; rice-serving).
    pub urdf_file: Option<String>,
    /// FNV-1a hash of the URDF file's bytes (meshes are not hashed).
    pub urdf_hash: Option<String>,
    /// Whether the URDF was given by the user (`--urdf`) rather than the scene's own.
    #[serde(default)]
    pub urdf_given: bool,
    /// The physics settings after overrides (rice-serving).
    pub physics: Option<PhysicsConfig>,
    /// The food preset's name (rice-serving).
    pub food: Option<String>,
    /// The food preset's material (rice-serving).
    pub food_preset: Option<FoodConfig>,
    /// The oracle's success threshold, a fraction of the demo's mass (rice-serving).
    pub threshold: Option<f64>,
    /// The pile seed (0: the scene's settled pile; rice-serving).
    pub pile_seed: Option<u64>,
}

/// 64-bit FNV-1a of `bytes` as 16 hex digits: the content hash of a scene
/// or URDF file in a [`Provenance`].
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl PartialEq for Provenance {
    /// Equal when every field agrees (see [`first_difference`]).
    fn eq(&self, other: &Self) -> bool {
        first_difference(self, other).is_none()
    }
}

/// The fields in the order they are compared (and reported).
const FIELDS: [&str; 15] = [
    "kind",
    "scene_file",
    "scene_hash",
    "demo_given",
    "demo_file",
    "demo_seed",
    "demo_hash",
    "urdf_given",
    "urdf_file",
    "urdf_hash",
    "physics",
    "food",
    "food_preset",
    "threshold",
    "pile_seed",
];

/// The first field (dotted name, e.g. `physics.rate_hz`) in which two
/// provenances differ, with the recorded and the actual value as JSON text;
/// `None` if they agree. Paths (`*_file`) are not compared, only contents
/// (the hashes): the same setup may live in another folder.
pub fn first_difference(
    recorded: &Provenance,
    actual: &Provenance,
) -> Option<(String, String, String)> {
    let a = serde_json::to_value(recorded).ok()?;
    let b = serde_json::to_value(actual).ok()?;
    let null = serde_json::Value::Null;
    FIELDS
        .iter()
        .filter(|f| !f.ends_with("_file"))
        .find_map(|f| diff(f, a.get(f).unwrap_or(&null), b.get(f).unwrap_or(&null)))
}

fn diff(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
) -> Option<(String, String, String)> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x
            .iter()
            .find_map(|(k, va)| diff(&format!("{path}.{k}"), va, y.get(k).unwrap_or(&Value::Null))),
        _ if a == b => None,
        _ => Some((path.to_string(), a.to_string(), b.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> Provenance {
        Provenance {
            kind: "feeding-2d".into(),
            scene_file: "/s.toml".into(),
            scene_hash: "00".into(),
            demo_file: Some("/d.csv".into()),
            demo_given: false,
            demo_seed: None,
            demo_hash: "ab".into(),
            urdf_file: None,
            urdf_hash: None,
            urdf_given: false,
            physics: None,
            food: None,
            food_preset: None,
            threshold: None,
            pile_seed: None,
        }
    }

    #[test]
    fn fnv1a_reference_values() {
        // The FNV-1a test vectors (offset basis for "", then "a", "foobar").
        assert_eq!(fnv1a_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv1a_hex(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fnv1a_hex(b"foobar"), "85944171f73967e8");
    }

    #[test]
    fn the_first_differing_field_is_named() {
        assert_eq!(first_difference(&p(), &p()), None);
        let mut q = p();
        q.demo_file = Some("/elsewhere/d.csv".into());
        assert_eq!(first_difference(&p(), &q), None, "paths are not compared");
        q.demo_hash = "cd".into();
        q.threshold = Some(0.4);
        let (field, was, now) = first_difference(&p(), &q).unwrap();
        assert_eq!(field, "demo_hash", "the first field in declaration order");
        assert_eq!((was.as_str(), now.as_str()), ("\"ab\"", "\"cd\""));
        let mut r = p();
        let scene =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml");
        let cfg = psps_sim::rice::SceneConfig::from_file(&scene).unwrap();
        r.physics = Some(cfg.physics.clone());
        let mut s = r.clone();
        let mut physics = cfg.physics.clone();
        physics.rate_hz = 2.0 * cfg.physics.rate_hz;
        s.physics = Some(physics);
        let (field, was, now) = first_difference(&r, &s).unwrap();
        assert_eq!(field, "physics.rate_hz");
        assert_eq!(was.parse::<f64>().unwrap(), cfg.physics.rate_hz);
        assert_eq!(now.parse::<f64>().unwrap(), 2.0 * cfg.physics.rate_hz);
    }
}
