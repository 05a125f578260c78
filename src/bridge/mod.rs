//! The real-robot bridge (issue 8): `psps import` turns joint recordings taken
//! on Pepper (NAOqi ALMemory readings, ROS `/joint_states` echoed with
//! `rostopic echo -p`, or a plain trajectory CSV) into a demonstration
//! trajectory CSV; `psps export` turns a (learned) trajectory into what NAOqi
//! plays: a Python script calling `ALMotion.angleInterpolation`, the same three
//! lists as JSON, or the plain CSV.
//!
//! Units: times in s, joint angles in rad (`LHand`/`RHand`: the hand opening,
//! 0 = closed .. 1 = open, not an angle).
//!
//! Errors that are the user's input (a missing column, a cell that is not a
//! number, a time that goes backwards, an unknown format, ...) are returned as
//! [`BadInput`] (`crate::exit`), which the CLI maps to exit code 2; every
//! message names the file, and the line and column where there is one. An
//! output path that cannot be written (a missing folder, a folder in the
//! way) is bad input too; a write that fails for other reasons (a full disk)
//! is an internal error (exit code 3).

pub mod export;
pub mod import;

use std::path::PathBuf;

use clap::{Args, ValueEnum};

pub use export::export;
pub use import::import;

pub use crate::exit::BadInput;

/// Shorthand: a [`BadInput`] wrapped in an `anyhow::Error` (exit code 2).
fn bad(message: impl Into<String>) -> anyhow::Error {
    crate::exit::bad_input(message)
}

/// Shorthand: an output (named by `flag`) that could not be written: exit 2
/// when the path is at fault, 3 otherwise ([`crate::exit::write_failed`]).
fn cannot_write(flag: &str, path: &std::path::Path, e: impl Into<anyhow::Error>) -> anyhow::Error {
    crate::exit::write_failed(flag, path, e)
}

/// The left arm's 6 channels, in chain order (`psps_sim::robot::LEFT_ARM`):
/// the default selection of `psps import`.
pub use psps_sim::robot::LEFT_ARM;

/// Default time (s) of the first key: one ALMotion cycle (ALMotion runs at 50 Hz).
/// (Here, with the flag it is the default of; `export` uses it.)
pub const DEFAULT_FIRST_KEY_TIME: f64 = 0.02;

/// Recording formats `psps import` reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ImportFormat {
    /// Detect from the header: `%time`/`field.name0` -> ros,
    /// `Device/SubDeviceList/...` -> naoqi, first column `t` -> csv,
    /// a `time`/`timestamp` column -> naoqi.
    Auto,
    /// NAOqi joint readings: a time column (`t`, `time` or `timestamp`, s) and
    /// columns `Device/SubDeviceList/<Joint>/Position/Sensor/Value` or plain
    /// joint names (rad).
    Naoqi,
    /// `rostopic echo -p /joint_states`: `%time` / `field.header.stamp` (ns),
    /// `field.name<k>`, `field.position<k>` (rad) per message.
    Ros,
    /// The plain trajectory CSV `t,<name1>,<name2>,...` (s, rad).
    Csv,
}

/// How `--resample` interpolates between recorded samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Interp {
    /// Piecewise linear: never leaves the range of the recorded values.
    Linear,
    /// Natural cubic spline through the samples: smoother, may overshoot
    /// slightly between samples.
    Cubic,
}

/// Angle units of the recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Units {
    /// Degrees if any |value| of the selected joints exceeds 2 pi (said on
    /// stderr), radians otherwise.
    Auto,
    /// Radians (values beyond 2 pi are still flagged on stderr).
    Rad,
    /// Degrees: converted to radians.
    Deg,
}

/// `psps import`: a recording -> a demonstration trajectory CSV.
#[derive(Debug, Clone, Args)]
pub struct ImportArgs {
    /// The recording (CSV).
    #[arg(long, value_name = "FILE")]
    pub input: PathBuf,
    /// The recording's format.
    #[arg(long, value_enum, default_value_t = ImportFormat::Auto)]
    pub format: ImportFormat,
    /// Joints to keep, comma-separated, in this order
    /// [default: the left arm's 6: LShoulderPitch,LShoulderRoll,LElbowYaw,LElbowRoll,LWristYaw,LHand;
    /// for --format csv: all of the file's channels].
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub joints: Option<Vec<String>>,
    /// Resample to N waypoints uniformly spaced in time (the paper used 91)
    /// [default: keep the recorded samples].
    #[arg(long, value_name = "N")]
    pub resample: Option<usize>,
    /// Interpolation used by --resample.
    #[arg(long, value_enum, default_value_t = Interp::Linear)]
    pub interp: Interp,
    /// Angle units of the recording.
    #[arg(long, value_enum, default_value_t = Units::Auto)]
    pub units: Units,
    /// Trim still segments at the start and the end: samples where every
    /// selected joint is within THRESH_RAD (rad) of the first (last) sample.
    /// The last still sample before the motion (the first after it) is kept,
    /// so the trajectory starts and ends at rest.
    #[arg(long, value_name = "THRESH_RAD")]
    pub trim_still: Option<f64>,
    /// URDF whose joint limits the result is checked against
    /// [default: assets/pepper/pepper.urdf]. Values outside are reported, not changed.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Also write the import report (units, trimming, dropped duplicates,
    /// limit violations) as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// The trajectory to write: CSV (`t,<joints>`; s, rad), or JSON if FILE ends in `.json`.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// What `psps export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// A Python 2/3 script that plays the trajectory through
    /// `ALMotion.angleInterpolation` (`--ip`, `--port`, `--dry-run`).
    NaoqiPython,
    /// `{"names", "angleLists", "timeLists", "isAbsolute"}`: the arguments of
    /// `ALMotion.angleInterpolation`.
    NaoqiJson,
    /// The plain trajectory CSV.
    Csv,
}

/// `psps export`: a trajectory -> a NAOqi script, NAOqi JSON, or CSV.
#[derive(Debug, Clone, Args)]
pub struct ExportArgs {
    /// The trajectory (CSV, or JSON if it ends in `.json`; s, rad).
    #[arg(long, value_name = "FILE")]
    pub traj: PathBuf,
    /// What to write.
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// Output file [default: stdout].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Time (s) of the first key in the NAOqi time lists. NAOqi needs strictly
    /// positive, increasing times: every waypoint time t becomes
    /// t - t_0 + FIRST_KEY_TIME, which keeps every interval. The script first
    /// moves to the start pose slowly, so this first key is reached already.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_FIRST_KEY_TIME)]
    pub first_key_time: f64,
    /// URDF whose joint limits the trajectory must respect
    /// [default: assets/pepper/pepper.urdf]. A value outside them, or beyond
    /// 2 pi (degrees, not rad), is refused with exit 2: nothing is written.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
}

/// `--urdf FILE [--package-path DIR]... [--primitive-fallback]`: bring your
/// own URDF (issue 8). Flatten into a command's args with
/// `#[command(flatten)]`; [`UrdfArgs::resolve`] gives the robot with its
/// meshes resolved, for `psps_sim::robot::urdf::from_robot`.
#[derive(Debug, Clone, Default, Args)]
pub struct UrdfArgs {
    /// Use this URDF instead of the scene's (the bundled Pepper, primitive
    /// shapes). Meshes (STL, Collada .dae, OBJ) may be given as
    /// `package://NAME/...`, `file://...`, or paths relative to the URDF's
    /// folder; collision meshes are simulated as their convex hulls. Without a
    /// `spoon_mount` link, the bundled spoon mount is added on `l_wrist`.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Where `package://NAME/...` is looked up (DIR/NAME/..., or DIR itself if
    /// it is called NAME); repeatable, searched before `ROS_PACKAGE_PATH`.
    #[arg(long = "package-path", value_name = "DIR", requires = "urdf")]
    pub package_path: Vec<PathBuf>,
    /// Replace a missing or unloadable mesh by a box of the link's size (from
    /// its inertia) with a warning, instead of failing.
    #[arg(long, requires = "urdf")]
    pub primitive_fallback: bool,
}

impl UrdfArgs {
    /// The resolved URDF if `--urdf` was given (warnings already printed on
    /// stderr); a missing mesh or package is a [`BadInput`] naming the link and file.
    pub fn resolve(&self) -> anyhow::Result<Option<psps_sim::urdf_resolve::ResolvedUrdf>> {
        use psps_sim::urdf_resolve::{resolve_urdf_file, ResolveOptions};
        let Some(path) = &self.urdf else {
            return Ok(None);
        };
        let opts = ResolveOptions::with_ros_package_path(
            self.package_path.clone(),
            self.primitive_fallback,
        );
        let resolved = resolve_urdf_file(path, &opts).map_err(|e| bad(e.to_string()))?;
        for w in &resolved.warnings {
            eprintln!("psps: {w}");
        }
        Ok(Some(resolved))
    }

    /// The robot model of `--urdf` (`None` without it: the scene's URDF is
    /// used): meshes resolved ([`Self::resolve`]), the bundled spoon mount
    /// added on `l_wrist` if the URDF has no `spoon_mount` (a note on
    /// stderr), converted to the plain model. Every error is a [`BadInput`]
    /// naming the URDF file and the link or joint.
    pub fn robot_model(&self) -> anyhow::Result<Option<psps_sim::robot::RobotModel>> {
        let Some(mut resolved) = self.resolve()? else {
            return Ok(None);
        };
        let name = self
            .urdf
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        if let Some(note) = psps_sim::urdf_resolve::ensure_spoon_mount(&mut resolved.robot, &name)
            .map_err(|e| bad(e.to_string()))?
        {
            eprintln!("psps: {note}");
        }
        let model =
            psps_sim::robot::urdf::from_robot(&resolved.robot, &name, Some(&resolved.base_dir))
                .map_err(|e| bad(e.to_string()))?;
        Ok(Some(model))
    }

    /// For a command's header: `URDF <file>` with `--urdf`, else `the scene's URDF`.
    pub fn describe(&self) -> String {
        match &self.urdf {
            Some(p) => format!("URDF {}", p.display()),
            None => "the scene's URDF".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urdf_args_map_a_missing_mesh_to_bad_input_and_fall_back_on_request() {
        let dir = std::env::temp_dir().join(format!("psps-bridge-urdf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let urdf = dir.join("one.urdf");
        std::fs::write(
            &urdf,
            r#"<robot name="one"><link name="cup">
                 <inertial><mass value="0.3"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
                 <collision><geometry><mesh filename="meshes/cup.stl"/></geometry></collision>
               </link></robot>"#,
        )
        .unwrap();
        assert!(UrdfArgs::default().resolve().unwrap().is_none());
        let mut args = UrdfArgs {
            urdf: Some(urdf),
            ..Default::default()
        };
        let e = args.resolve().unwrap_err();
        let b = e.downcast_ref::<BadInput>().expect("bad input");
        assert!(
            b.0.contains("link `cup`") && b.0.contains("cup.stl"),
            "{}",
            b.0
        );
        args.primitive_fallback = true;
        let r = args.resolve().unwrap().unwrap();
        assert_eq!(r.warnings.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
