//! A `kind = "feeding-2d"` scene file, read by one serde reader and
//! validated: the world, the bundled demo, delta0 and the demo generator.

use std::path::{Path, PathBuf};

use psps::Trajectory;
use serde::Deserialize;

use super::demo::{DemoGenerator, RawGenerator};
use super::geometry::P2;
use super::{Bowl, Region, SceneError, Table, World2d, KIND};

/// A parsed, validated `kind = "feeding-2d"` scene file.
#[derive(Debug, Clone)]
pub struct Scene2d {
    /// The scene file it came from (`<memory>` if parsed from a string).
    pub source: String,
    /// What the scene is (free text).
    pub description: String,
    /// The geometry.
    pub world: World2d,
    /// The bundled demonstration, resolved against the scene file's folder.
    pub demo: Option<PathBuf>,
    /// The scene's default initial delta for `psps run` (px, RMS per waypoint).
    pub delta0: f64,
    /// How [`generate_demo`] draws demonstrations for this world.
    pub generator: DemoGenerator,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    kind: String,
    #[serde(default)]
    description: String,
    demo: Option<PathBuf>,
    delta0: f64,
    start: P2,
    map: RawMap,
    table: Table,
    bowls: Vec<Bowl>,
    rice: RawRegion,
    target: RawRegion,
    demo_generator: RawGenerator,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMap {
    width: f64,
    height: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRegion {
    name: Option<String>,
    polygon: Vec<P2>,
}

impl Scene2d {
    /// Reads and validates a scene file; a relative `demo` path is resolved
    /// against the file's folder.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| SceneError::Io {
            path: name.clone(),
            error,
        })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Self::from_toml_str(&text, &name, dir)
    }

    /// Parses and validates scene TOML; `source` labels errors and `dir` is
    /// the folder relative `demo` paths are resolved against.
    pub fn from_toml_str(text: &str, source: &str, dir: &Path) -> Result<Self, SceneError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| SceneError::Toml {
            path: source.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        if raw.kind != KIND {
            return Err(SceneError::Kind {
                path: source.to_string(),
                found: raw.kind,
            });
        }
        let bad = |field: &str, message: String| SceneError::Invalid {
            path: source.to_string(),
            field: field.to_string(),
            message,
        };
        let world = World2d {
            width: raw.map.width,
            height: raw.map.height,
            start: raw.start,
            table: raw.table,
            bowls: raw.bowls,
            rice: Region {
                name: raw.rice.name.unwrap_or_else(|| "rice".into()),
                polygon: raw.rice.polygon,
            },
            target: Region {
                name: raw.target.name.unwrap_or_else(|| "target".into()),
                polygon: raw.target.polygon,
            },
        };
        world.validate().map_err(|(f, m)| bad(&f, m))?;
        if !(raw.delta0.is_finite() && raw.delta0 > 0.0) {
            return Err(bad(
                "delta0",
                format!("must be a positive number of px, found {}", raw.delta0),
            ));
        }
        let generator =
            DemoGenerator::from_raw(raw.demo_generator, &world).map_err(|(f, m)| bad(&f, m))?;
        Ok(Self {
            source: source.to_string(),
            description: raw.description,
            world,
            demo: raw.demo.map(|p| dir.join(p)),
            delta0: raw.delta0,
            generator,
        })
    }
}

/// A mouse-like demonstration for `scene`, drawn from `seed`
/// ([`DemoGenerator::generate`] on the scene's world). Same seed, same bits.
/// The bundled demonstration is `generate_demo(scene, scene.generator.seed())`.
pub fn generate_demo(scene: &Scene2d, seed: u64) -> Trajectory {
    scene.generator.generate(&scene.world, seed)
}
