//! Where a command's recording goes, behind one trait: [`Recorder`] is what
//! `run` (both scenes) and `eval` log to, [`NoRecorder`] records nothing, and
//! the rerun recording (`run.rrd`, a live viewer; [`crate::rrd`]) is the
//! other implementation. [`open`] chooses between them, and it is the one
//! place that knows whether this build has rerun (the cargo feature `rerun`,
//! on by default): the commands hold a `Box<dyn Recorder>` and never ask.
//!
//! Like the simulation's `RolloutObserver`, a recorder only watches: the
//! search, the rollouts and every other record are the same bits with any
//! recorder.

use anyhow::Result;
use psps::{IterationRecord, Trajectory};
use psps_oracles::scale::ScaleOracle;
use psps_sim::feeding2d::World2d;
use psps_sim::rice::{NoObserver, RolloutObserver};

use std::path::PathBuf;

use crate::exit::bad_input;

/// Where `--rerun` sends the recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RerunTarget {
    /// No recording.
    Off,
    /// A `.rrd` file.
    File(PathBuf),
    /// Live to a running viewer at this gRPC URL (`rerun+http://HOST:PORT/proxy`).
    Connect(String),
}

/// The default viewer URL of `--rerun connect` (the rerun viewer's own default).
pub const DEFAULT_VIEWER_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

impl RerunTarget {
    /// Where a person can watch, for messages.
    pub fn describe(&self) -> String {
        match self {
            RerunTarget::Off => "nowhere (--rerun off)".into(),
            RerunTarget::File(p) => {
                format!("{} (open it with `rerun {}`)", p.display(), p.display())
            }
            RerunTarget::Connect(u) => format!("the rerun viewer at {u}"),
        }
    }
}

/// Whether this build can record (the cargo feature `rerun`).
pub const AVAILABLE: bool = cfg!(feature = "rerun");

/// A command's recording: the 2D world and paths, the search's iterations,
/// every rollout. Every method is a no-op by default ([`NoRecorder`]).
pub trait Recorder {
    /// Whether anything is recorded (false for [`NoRecorder`]).
    fn is_on(&self) -> bool {
        false
    }

    /// The 2D world, once (static): bowls, table, rice and target regions (px).
    fn world_2d(&self, _world: &World2d) {}

    /// A 2D path (the `x`, `y` channels, px) at entity `path`, on the
    /// `iteration` timeline (static when `iteration` is `None`).
    fn path_2d(
        &self,
        _path: &str,
        _traj: &Trajectory,
        _iteration: Option<usize>,
        _rgb: [u8; 3],
    ) -> Result<()> {
        Ok(())
    }

    /// One search iteration (delta, verdict, costs, the teacher's measurements).
    fn iteration(&self, _r: &IterationRecord) {}

    /// The scale oracle, set to record each rollout it runs.
    fn rollouts<'a>(&'a self, oracle: ScaleOracle<'a>) -> ScaleOracle<'a> {
        oracle
    }

    /// An observer that records one rollout (`psps eval`).
    fn rollout_observer(&self) -> Box<dyn RolloutObserver + '_> {
        Box::new(NoObserver)
    }

    /// Ends the recording: a file gets its footer, a live viewer the rest of
    /// the data (or a warning).
    fn close(self: Box<Self>) -> Result<()> {
        Ok(())
    }
}

/// The recorder that records nothing (`--rerun off`).
pub struct NoRecorder;

impl Recorder for NoRecorder {}

/// Opens the recording `target` asks for; `app` is the application id (e.g.
/// `psps_run`). `Off` is [`NoRecorder`]; a file or a viewer in a build
/// without rerun is bad input naming `--rerun`.
pub fn open(target: &RerunTarget, app: &'static str) -> Result<Box<dyn Recorder>> {
    if *target == RerunTarget::Off {
        return Ok(Box::new(NoRecorder));
    }
    #[cfg(feature = "rerun")]
    return Ok(Box::new(RerunRecorder::open(target, app)?));
    #[cfg(not(feature = "rerun"))]
    {
        let _ = app;
        Err(bad_input(
            "--rerun: this build has no rerun support (cargo feature `rerun`)",
        ))
    }
}

/// `--rerun off` when this build cannot record; otherwise `target` as is.
/// A target asked for explicitly (`explicit`: not the default `file`) is bad
/// input in such a build, naming `--rerun`.
pub fn available(target: RerunTarget, explicit: bool) -> Result<RerunTarget> {
    if AVAILABLE || target == RerunTarget::Off {
        return Ok(target);
    }
    if explicit {
        return Err(bad_input(
            "--rerun: this build has no rerun support (feature `rerun`); use --rerun off",
        ));
    }
    Ok(RerunTarget::Off)
}

/// The rerun recording: a `.rrd` file or a live viewer (never a spawned one).
#[cfg(feature = "rerun")]
struct RerunRecorder {
    rec: rerun::RecordingStream,
    target: RerunTarget,
}

#[cfg(feature = "rerun")]
impl RerunRecorder {
    /// Opens `target` (not `Off`): a file is truncated; a viewer must be
    /// listening ([`crate::rrd::connect`]).
    fn open(target: &RerunTarget, app: &'static str) -> Result<Self> {
        let rec = match target {
            RerunTarget::File(p) => crate::rrd::open(p, app)?,
            RerunTarget::Connect(url) => crate::rrd::connect(url, app)?,
            RerunTarget::Off => return Err(bad_input("--rerun off: nothing to open")),
        };
        Ok(RerunRecorder {
            rec,
            target: target.clone(),
        })
    }
}

#[cfg(feature = "rerun")]
impl Recorder for RerunRecorder {
    fn is_on(&self) -> bool {
        true
    }

    fn world_2d(&self, world: &World2d) {
        crate::rrd::log_world_2d(&self.rec, world);
    }

    fn path_2d(
        &self,
        path: &str,
        traj: &Trajectory,
        iteration: Option<usize>,
        rgb: [u8; 3],
    ) -> Result<()> {
        crate::rrd::log_path_2d(&self.rec, path, traj, iteration, rgb)
    }

    fn iteration(&self, r: &IterationRecord) {
        crate::rrd::log_iteration(&self.rec, r);
    }

    fn rollouts<'a>(&'a self, oracle: ScaleOracle<'a>) -> ScaleOracle<'a> {
        oracle.with_rerun(&self.rec)
    }

    fn rollout_observer(&self) -> Box<dyn RolloutObserver + '_> {
        Box::new(psps_sim::rerun_log::RerunObserver::new(Some(&self.rec)))
    }

    /// A file gets its footer; a live viewer gets up to 10 s to take the
    /// rest, then a warning (the run's results are on disk either way).
    fn close(self: Box<Self>) -> Result<()> {
        match &self.target {
            RerunTarget::File(p) => crate::rrd::close(self.rec, p),
            RerunTarget::Connect(url) => {
                crate::rrd::close_viewer(self.rec, url);
                Ok(())
            }
            RerunTarget::Off => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2D path of five waypoints (px).
    fn path() -> Trajectory {
        Trajectory::from_columns(
            vec![0.0, 1.0, 2.0, 3.0, 4.0],
            vec!["x".into(), "y".into()],
            vec![
                vec![10.0, 30.0, 50.0, 70.0, 90.0],
                vec![20.0, 40.0, 60.0, 80.0, 100.0],
            ],
            "<memory>",
        )
        .unwrap()
    }

    #[test]
    fn off_records_nothing_and_says_so() {
        let rec = open(&RerunTarget::Off, "psps_test").unwrap();
        assert!(!rec.is_on());
        rec.path_2d("demo", &path(), None, [0, 0, 0]).unwrap();
        rec.close().unwrap();
        assert_eq!(available(RerunTarget::Off, true).unwrap(), RerunTarget::Off);
    }

    /// The rerun recorder writes what the commands log, and the file decodes
    /// to the end (its footer written on close).
    #[cfg(feature = "rerun")]
    #[test]
    fn a_file_recorder_writes_a_decodable_rrd_with_the_logged_entities() {
        use rerun::external::re_log_encoding::DecoderApp;
        use rerun::log::{Chunk, LogMsg};
        let dir = std::env::temp_dir().join(format!("psps-recorder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("t.rrd");
        let target = available(RerunTarget::File(file.clone()), true).unwrap();
        let rec = open(&target, "psps_test").unwrap();
        assert!(rec.is_on());
        let demo = path();
        rec.path_2d("demo", &demo, None, [40, 40, 40]).unwrap();
        rec.path_2d("attempts/0", &demo, Some(0), [40, 150, 40])
            .unwrap();
        rec.close().unwrap();
        let file = std::io::BufReader::new(std::fs::File::open(&file).unwrap());
        let mut entities = std::collections::BTreeSet::new();
        for msg in DecoderApp::decode_eager(file).unwrap() {
            if let LogMsg::ArrowMsg(_, m) = msg.unwrap() {
                entities.insert(Chunk::from_arrow_msg(&m).unwrap().entity_path().to_string());
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(
            entities.contains("/demo") && entities.contains("/attempts/0"),
            "{entities:?}"
        );
    }
}
