//! The run's rerun recording (`run.rrd`): every rollout on its own entity
//! path (`attempt/<label>/...`, logged by the simulation on the `sim_time`
//! timeline) and the search itself on the `iteration` timeline (`search/...`).
//!
//! Never spawns or connects to a viewer: the file is for `rerun FILE` later.
//! The footer is written when the last handle drops ([`close`]).

use std::path::Path;

use anyhow::Result;
use psps::IterationRecord;
use rerun::{RecordingStream, RecordingStreamBuilder, Scalars, TextLog, TextLogLevel};

use crate::exit::internal;

/// Opens a recording that writes to `path` (truncating it). Ignores the
/// `RERUN=off` environment variable: asked for a file, we write one.
pub fn open(path: &Path, app: &'static str) -> Result<RecordingStream> {
    let rec = RecordingStreamBuilder::new(app)
        .enabled(true)
        .recording_id(format!("{app}-{}", path.display()))
        .save(path)
        .map_err(|e| internal(format!("opening {}", path.display()), e))?;
    rec.set_log_time_enabled(false);
    Ok(rec)
}

/// Logs one search iteration on the `iteration` timeline: delta, verdict,
/// costs and the teacher's measurements as scalars, the reason as text.
pub fn log_iteration(rec: &RecordingStream, r: &IterationRecord) {
    rec.set_time_sequence("iteration", r.iteration as i64);
    let log = |path: String, v: f64| {
        if v.is_finite() {
            let _ = rec.log(path, &Scalars::single(v));
        }
    };
    log("search/delta".into(), r.delta);
    log(
        "search/success".into(),
        f64::from(u8::from(r.verdict.success)),
    );
    log("search/roughness".into(), r.cost);
    log("search/fd_roughness".into(), r.fd_cost);
    log("search/distance".into(), r.distance);
    for (k, v) in &r.verdict.measurements {
        log(format!("search/measurements/{k}"), *v);
    }
    let level = if r.verdict.success {
        TextLogLevel::INFO
    } else {
        TextLogLevel::WARN
    };
    let _ = rec.log(
        "search/log",
        &TextLog::new(format!(
            "iteration {} delta {} {}: {}",
            r.iteration + 1,
            r.delta,
            if r.verdict.success {
                "success"
            } else {
                "failure"
            },
            r.verdict.reason
        ))
        .with_level(level),
    );
}

/// Flushes and closes the recording (writes the footer).
pub fn close(rec: RecordingStream, path: &Path) -> Result<()> {
    rec.flush_blocking()
        .map_err(|e| internal(format!("writing {}", path.display()), e))?;
    drop(rec);
    Ok(())
}
