//! The run's rerun recording (`run.rrd`): every rollout on its own entity
//! path (`attempt/<label>/...`, logged by the simulation on the `sim_time`
//! timeline, and end to end on `search_time`) and the search itself on the
//! `iteration` timeline (`search/...`, also at the `search_time` its attempt
//! ended, with the threshold as `search/threshold_g`). The simulation sends
//! the default blueprint with the first rollout
//! (`psps_sim::rerun_log::send_blueprint`).
//!
//! Never spawns a viewer. It connects to one only when asked (`--rerun
//! connect`, [`connect`]), after checking that something listens there;
//! otherwise the file is for `rerun FILE` later. The footer is written when
//! the last handle drops ([`close`]).

use std::path::Path;
use std::time::Duration;

use anyhow::Result;
use psps::IterationRecord;
use psps_oracles::measurements::Measurement;
use psps_sim::rerun_log::SEARCH_TIME;
use rerun::{
    Color, LineStrips2D, RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, TextLog,
    TextLogLevel, TimeColumn,
};

use crate::exit::{bad_input, internal};

/// How long [`close_viewer`] waits for a live viewer to take the last data.
const VIEWER_FLUSH_TIMEOUT: Duration = Duration::from_secs(10);

/// Gives a live viewer up to 10 s to take the last data, then closes the
/// stream; a warning if it did not (the run's results are on disk either way).
pub fn close_viewer(rec: RecordingStream, url: &str) {
    if let Err(e) = rec.flush_with_timeout(VIEWER_FLUSH_TIMEOUT) {
        eprintln!("warning: the rerun viewer at {url} did not take all the data: {e}");
    }
    drop(rec);
}

/// `host:port` of a viewer URL `rerun+http://HOST:PORT/proxy` (also
/// `rerun://`, `rerun+https://`, `http://`), for the reachability check.
pub fn viewer_address(url: &str) -> Result<String> {
    let rest = [
        "rerun+http://",
        "rerun+https://",
        "rerun://",
        "http://",
        "https://",
    ]
    .iter()
    .find_map(|p| url.strip_prefix(p))
    .ok_or_else(|| {
        bad_input(format!(
            "--rerun connect={url}: expected a URL like rerun+http://127.0.0.1:9876/proxy"
        ))
    })?;
    let (hostport, path) = rest.split_once('/').unwrap_or((rest, ""));
    if path.trim_end_matches('/') != "proxy" {
        return Err(bad_input(format!(
            "--rerun connect={url}: the viewer's URL ends in /proxy (rerun+http://HOST:PORT/proxy)"
        )));
    }
    if hostport.is_empty() {
        return Err(bad_input(format!("--rerun connect={url}: no host")));
    }
    Ok(if hostport.contains(':') {
        hostport.to_string()
    } else {
        format!("{hostport}:9876")
    })
}

/// Streams to a running viewer at `url`, after checking within 2 s that
/// something accepts connections there (rerun itself would wait, buffer
/// and retry quietly, so a run with no viewer would look like it worked).
pub fn connect(url: &str, app: &'static str) -> Result<RecordingStream> {
    use std::net::{TcpStream, ToSocketAddrs};
    let addr = viewer_address(url)?;
    let no_viewer = |why: String| {
        bad_input(format!(
            "--rerun connect: no rerun viewer at {url} ({why}); start one with `rerun` \
             (pip install rerun-sdk==0.36.*), or write a file instead (--rerun file)"
        ))
    };
    let addrs: Vec<_> = addr
        .to_socket_addrs()
        .map_err(|e| no_viewer(format!("cannot resolve {addr}: {e}")))?
        .collect();
    let reachable = addrs
        .iter()
        .any(|a| TcpStream::connect_timeout(a, Duration::from_secs(2)).is_ok());
    if !reachable {
        return Err(no_viewer(format!("nothing accepts connections on {addr}")));
    }
    let rec = RecordingStreamBuilder::new(app)
        .enabled(true)
        .connect_grpc_opts(url.to_string())
        .map_err(|e| bad_input(format!("--rerun connect={url}: {e}")))?;
    rec.set_log_time_enabled(false);
    Ok(rec)
}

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
    if let Some(&th) = r.verdict.measurements.get(Measurement::ThresholdG.key()) {
        let _ = log_threshold(rec, th);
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

/// Logs the oracle's threshold (g) as a flat line `search/threshold_g` on
/// the `search_time` timeline, from 0 to now (the end of the attempt just
/// judged), for the masses plot of the default blueprint.
fn log_threshold(rec: &RecordingStream, grams: f64) -> rerun::RecordingStreamResult<()> {
    if !grams.is_finite() {
        return Ok(());
    }
    let now = rec.now().get(&SEARCH_TIME.into()).map_or(0, |t| t.get());
    rec.log_static(
        "search/threshold_g",
        &SeriesLines::new()
            .with_names(["threshold"])
            .with_colors([Color::from_rgb(200, 0, 160)])
            .with_widths([2.0]),
    )?;
    rec.send_columns(
        "search/threshold_g",
        [TimeColumn::new_duration_nanos(SEARCH_TIME, [0, now])],
        Scalars::new([grams, grams]).columns_of_unit_batches()?,
    )
}

/// Flushes and closes the recording (writes the footer).
pub fn close(rec: RecordingStream, path: &Path) -> Result<()> {
    rec.flush_blocking()
        .map_err(|e| internal(format!("writing {}", path.display()), e))?;
    drop(rec);
    Ok(())
}

/// Logs the 2D world once (static): bowls, table, rice and target regions,
/// in image coordinates (px, y down).
pub fn log_world_2d(rec: &RecordingStream, w: &psps_sim::feeding2d::World2d) {
    let closed = |p: &[[f64; 2]]| {
        let mut v: Vec<[f32; 2]> = p.iter().map(|q| [q[0] as f32, q[1] as f32]).collect();
        if let Some(&f) = v.first() {
            v.push(f);
        }
        v
    };
    let open = |p: &[[f64; 2]]| -> Vec<[f32; 2]> {
        p.iter().map(|q| [q[0] as f32, q[1] as f32]).collect()
    };
    let grey = Color::from_rgb(120, 120, 120);
    let _ = rec.log_static(
        "world/bowls",
        &LineStrips2D::new(w.bowls.iter().map(|b| open(&b.outline))).with_colors([grey]),
    );
    let _ = rec.log_static(
        "world/table",
        &LineStrips2D::new([closed(&w.table.polygon())]).with_colors([grey]),
    );
    let _ = rec.log_static(
        "world/rice",
        &LineStrips2D::new([closed(&w.rice.polygon)]).with_colors([Color::from_rgb(230, 200, 80)]),
    );
    let _ = rec.log_static(
        "world/target",
        &LineStrips2D::new([closed(&w.target.polygon)]).with_colors([Color::from_rgb(60, 160, 60)]),
    );
}

/// Logs a 2D path (the `x`, `y` channels) at `path` on the `iteration`
/// timeline (static when `iteration` is `None`).
pub fn log_path_2d(
    rec: &RecordingStream,
    path: &str,
    traj: &psps::Trajectory,
    iteration: Option<usize>,
    rgb: [u8; 3],
) -> Result<()> {
    let xy =
        psps_sim::feeding2d::World2d::xy(traj).map_err(|e| internal("logging a 2D path", e))?;
    let strip: Vec<[f32; 2]> = xy.iter().map(|p| [p[0] as f32, p[1] as f32]).collect();
    let lines = LineStrips2D::new([strip]).with_colors([Color::from_rgb(rgb[0], rgb[1], rgb[2])]);
    match iteration {
        None => rec.log_static(path, &lines),
        Some(i) => {
            rec.set_time_sequence("iteration", i as i64);
            rec.log(path, &lines)
        }
    }
    .map_err(|e| internal(format!("logging {path} to rerun"), e))
}
