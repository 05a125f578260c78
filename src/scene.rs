//! `--scene NAME|PATH`: finding the scene file and dispatching on its `kind`.
//!
//! A value that is an existing path is used as is. Otherwise a bare name
//! `NAME` (no `/`, no `.toml`) resolves to `scenes/NAME.toml`, looked up in
//! the current directory, then in the repository this binary was built from
//! (`CARGO_MANIFEST_DIR`), so `psps run --scene feeding-2d` works from
//! anywhere.

use std::path::{Path, PathBuf};

use anyhow::Result;
use psps_sim::feeding2d::{self, Scene2d};
use psps_sim::rice::SceneConfig;

use crate::exit::bad_input;

/// The scene kinds this binary knows, in help order.
pub const KINDS: &[&str] = &[feeding2d::KIND, RICE_SERVING];

/// The `kind` of the Pepper rice-serving scene.
pub const RICE_SERVING: &str = "rice-serving";

/// A loaded scene: the file parsed by its kind's one reader and validated.
#[derive(Debug, Clone)]
pub enum Scene {
    /// The paper's 2D feeding world.
    Feeding2d(Box<Scene2d>),
    /// The Pepper rice-serving scene.
    RiceServing {
        /// The scene file (relative paths in it resolve against its folder).
        path: PathBuf,
        /// Its configuration, validated.
        config: Box<SceneConfig>,
    },
}

impl Scene {
    /// The default initial delta (px for feeding-2d, rad for rice-serving).
    pub fn delta0(&self) -> f64 {
        match self {
            Scene::Feeding2d(s) => s.delta0,
            Scene::RiceServing { config, .. } => config.delta0(),
        }
    }
}

/// A scene file and the name it goes by in outputs (the file stem).
#[derive(Debug, Clone)]
pub struct Located {
    /// The file.
    pub path: PathBuf,
    /// Its stem (`feeding-2d`), used for the default output folder.
    pub name: String,
}

/// Finds the scene file for a `--scene` value.
pub fn locate(arg: &str) -> Result<Located> {
    let direct = Path::new(arg);
    let name_of = |p: &Path| {
        p.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| arg.to_string())
    };
    if direct.is_file() {
        return Ok(Located {
            path: direct.to_path_buf(),
            name: name_of(direct),
        });
    }
    let bare = !arg.is_empty() && !arg.contains(['/', '\\']) && !arg.ends_with(".toml");
    if !bare {
        return Err(bad_input(format!("--scene {arg}: no such file")));
    }
    let file = format!("{arg}.toml");
    let candidates = [
        PathBuf::from("scenes").join(&file),
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(&file),
    ];
    for c in &candidates {
        if c.is_file() {
            return Ok(Located {
                path: c.clone(),
                name: arg.to_string(),
            });
        }
    }
    let looked: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
    Err(bad_input(format!(
        "--scene {arg}: no scene of that name (looked for {}); give a scene name ({}) or a path to a scene file",
        looked.join(" and "),
        available().join(", ")
    )))
}

/// Scene names found in the repository's `scenes/` (for messages).
fn available() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().map(|s| s.to_string_lossy().into_owned()))?
        })
        .collect();
    names.sort();
    names
}

/// Only the `kind` of a scene file (every other key is left to the kind's reader).
#[derive(serde::Deserialize)]
struct Head {
    kind: Option<toml::Value>,
}

/// Reads a scene file once and parses it with its kind's reader
/// (`Scene2d::from_toml_str`, `SceneConfig::from_toml_str`: serde, unknown
/// fields refused, then validated).
pub fn load(loc: &Located) -> Result<Scene> {
    let path = &loc.path;
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| bad_input(format!("{shown}: {e}")))?;
    let head: Head = toml::from_str(&text).map_err(|e: toml::de::Error| {
        bad_input(format!("{shown}: {}", e.to_string().trim_end()))
    })?;
    let kind = match head.kind {
        Some(toml::Value::String(k)) => k,
        Some(other) => {
            return Err(bad_input(format!(
                "{shown}: `kind` must be a string, one of {}; found {other}",
                quoted(KINDS)
            )))
        }
        None => {
            return Err(bad_input(format!(
                "{shown}: missing the top-level `kind` (one of {})",
                quoted(KINDS)
            )))
        }
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    match kind.as_str() {
        feeding2d::KIND => Ok(Scene::Feeding2d(Box::new(Scene2d::from_toml_str(
            &text, &shown, dir,
        )?))),
        RICE_SERVING => Ok(Scene::RiceServing {
            path: path.clone(),
            config: Box::new(SceneConfig::from_toml_str(&text, path)?),
        }),
        other => Err(bad_input(format!(
            "{shown}: unknown `kind = \"{other}\"`; this build knows {}",
            quoted(KINDS)
        ))),
    }
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}
