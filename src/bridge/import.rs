//! `psps import`: joint recordings -> a demonstration trajectory.
//!
//! The pipeline, in order: read the CSV table; detect the format; pick the
//! selected joints' columns (NAOqi: by column name; ROS: by the name columns
//! of each message, which may come in any order); drop rows whose time
//! repeats the previous one (warning) and refuse times that go backwards;
//! convert degrees to radians; trim still segments at both ends; make time
//! relative to the first kept sample; resample; check the joint limits of the
//! URDF (reported, not changed).

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use psps::{Trajectory, MIN_WAYPOINTS};
use serde::Serialize;

use super::{cannot_write, BadInput, ImportArgs, ImportFormat, Interp, Units, LEFT_ARM};

/// Prefix and suffix of the ALMemory key of a joint's measured position.
const DEVICE_PREFIX: &str = "Device/SubDeviceList/";
const SENSOR_SUFFIX: &str = "/Position/Sensor/Value";

/// Limit comparisons tolerate this much (rad): a value at the limit printed
/// with fewer digits, or converted from degrees, is not a violation.
const LIMIT_TOLERANCE: f64 = 1e-9;

/// The most waypoints `--resample` makes (the search and the rollouts work
/// on every one of them; the paper used 91).
pub const MAX_RESAMPLE: usize = 1_000_000;

/// A CSV file as text fields, with the 1-based line number of each record.
#[derive(Debug, Clone)]
struct Table {
    source: String,
    header_line: usize,
    header: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

impl Table {
    fn parse(text: &str, source: &str) -> Result<Self, BadInput> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.strip_prefix('\u{feff}').unwrap_or(text).as_bytes());
        let mut records = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                BadInput(format!("{source}: line {line}: not readable as CSV: {e}"))
            })?;
            let line = record.position().map_or(0, |p| p.line() as usize);
            let fields: Vec<String> = record.iter().map(str::to_string).collect();
            if fields.iter().all(String::is_empty) {
                continue;
            }
            records.push((line, fields));
        }
        let mut records = records.into_iter();
        let Some((header_line, header)) = records.next() else {
            return Err(BadInput(format!(
                "{source}: empty file: expected a header line and data rows"
            )));
        };
        let rows: Vec<_> = records.collect();
        for (line, fields) in &rows {
            if fields.len() != header.len() {
                return Err(BadInput(format!(
                    "{source}: line {line}: {} fields, but the header (line {header_line}) has {}",
                    fields.len(),
                    header.len()
                )));
            }
        }
        if rows.is_empty() {
            return Err(BadInput(format!(
                "{source}: no data rows after the header (line {header_line})"
            )));
        }
        Ok(Self {
            source: source.to_string(),
            header_line,
            header,
            rows,
        })
    }

    fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The finite number in row `(line, fields)`, column `col` (0-based).
    fn number(&self, line: usize, fields: &[String], col: usize) -> Result<f64, BadInput> {
        let text = &fields[col];
        text.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.not_a_number(line, col, text))
    }

    fn not_a_number(&self, line: usize, col: usize, text: &str) -> BadInput {
        BadInput(format!(
            "{}: line {line}, column {} (`{}`): expected a finite number, found `{text}`",
            self.source,
            col + 1,
            self.header[col]
        ))
    }

    fn missing_column(&self, what: &str) -> BadInput {
        const SHOWN: usize = 12;
        let mut has = self.header[..self.header.len().min(SHOWN)].join(", ");
        if self.header.len() > SHOWN {
            has += &format!(", ... ({} columns)", self.header.len());
        }
        BadInput(format!(
            "{}: line {}: missing column {what}; the header has: {has}",
            self.source, self.header_line,
        ))
    }
}

/// Selected joints' samples, as read (before units, trimming, resampling).
#[derive(Debug, Clone)]
struct Recording {
    /// Sample times (s), relative to the first data row, in file order.
    times: Vec<f64>,
    /// The 1-based line of each sample.
    lines: Vec<usize>,
    /// Joint names, in the selected order.
    names: Vec<String>,
    /// One column per joint (the file's unit).
    channels: Vec<Vec<f64>>,
}

/// The format a header looks like, if any.
fn detect_format(header: &[String]) -> Option<ImportFormat> {
    if header
        .iter()
        .any(|h| h == "%time" || h.starts_with("field.name") || h.starts_with("field.position"))
    {
        return Some(ImportFormat::Ros);
    }
    if header.iter().any(|h| sensor_joint(h).is_some()) {
        return Some(ImportFormat::Naoqi);
    }
    if header.first().is_some_and(|h| h == "t") {
        return Some(ImportFormat::Csv);
    }
    if header.iter().any(|h| is_time_column(h)) {
        return Some(ImportFormat::Naoqi);
    }
    None
}

fn format_name(f: ImportFormat) -> &'static str {
    match f {
        ImportFormat::Auto => "auto",
        ImportFormat::Naoqi => "naoqi",
        ImportFormat::Ros => "ros",
        ImportFormat::Csv => "csv",
    }
}

/// `<Joint>` of `Device/SubDeviceList/<Joint>/Position/Sensor/Value`.
fn sensor_joint(h: &str) -> Option<&str> {
    h.strip_prefix(DEVICE_PREFIX)?
        .strip_suffix(SENSOR_SUFFIX)
        .filter(|j| !j.is_empty() && !j.contains('/'))
}

fn is_time_column(h: &str) -> bool {
    ["t", "time", "timestamp"]
        .iter()
        .any(|n| h.eq_ignore_ascii_case(n))
}

/// NAOqi readings or the plain CSV: one column per joint.
fn read_wide(
    table: &Table,
    joints: Option<&[String]>,
    format: ImportFormat,
    warnings: &mut Vec<String>,
) -> Result<Recording, BadInput> {
    let tcol = if format == ImportFormat::Csv {
        (table.header[0] == "t").then_some(0)
    } else {
        table.header.iter().position(|h| is_time_column(h))
    }
    .ok_or_else(|| {
        table.missing_column(if format == ImportFormat::Csv {
            "`t` (time, s) as the first column"
        } else {
            "`t`, `time` or `timestamp` (time, s)"
        })
    })?;
    // Joint name -> column; the measured-position key wins over a plain name.
    let mut by_name: Vec<(String, usize)> = Vec::new();
    let mut sensor: BTreeMap<String, usize> = BTreeMap::new();
    let mut plain: BTreeMap<String, usize> = BTreeMap::new();
    for (c, h) in table.header.iter().enumerate() {
        if c == tcol || h.is_empty() {
            continue;
        }
        if let Some(j) = sensor_joint(h) {
            sensor.entry(j.to_string()).or_insert(c);
            if !by_name.iter().any(|(n, _)| n == j) {
                by_name.push((j.to_string(), c));
            }
        } else if !h.starts_with(DEVICE_PREFIX) {
            plain.entry(h.clone()).or_insert(c);
            if !by_name.iter().any(|(n, _)| n == h) {
                by_name.push((h.clone(), c));
            }
        }
    }
    let names: Vec<String> = match joints {
        Some(j) => j.to_vec(),
        None if format == ImportFormat::Csv => by_name.iter().map(|(n, _)| n.clone()).collect(),
        None => LEFT_ARM.iter().map(|s| s.to_string()).collect(),
    };
    if names.is_empty() {
        return Err(table.missing_column("for any joint (only a time column)"));
    }
    let mut cols = Vec::with_capacity(names.len());
    for j in &names {
        let c = match (sensor.get(j), plain.get(j)) {
            (Some(&s), Some(&p)) => {
                warnings.push(format!(
                    "{}: joint `{j}` has both `{}` (column {}) and `{j}` (column {}): using the sensor column",
                    table.source,
                    table.header[s],
                    s + 1,
                    p + 1
                ));
                s
            }
            (Some(&s), None) => s,
            (None, Some(&p)) => p,
            (None, None) => {
                return Err(table.missing_column(&format!(
                    "for joint `{j}` (`{DEVICE_PREFIX}{j}{SENSOR_SUFFIX}` or `{j}`; --joints chooses the joints)"
                )))
            }
        };
        cols.push(c);
    }
    let mut rec = Recording {
        times: Vec::with_capacity(table.rows.len()),
        lines: Vec::with_capacity(table.rows.len()),
        names,
        channels: vec![Vec::with_capacity(table.rows.len()); cols.len()],
    };
    let mut t0 = None;
    for (line, fields) in &table.rows {
        let t = parse_seconds(&fields[tcol])
            .ok_or_else(|| table.not_a_number(*line, tcol, &fields[tcol]))?;
        let t0 = *t0.get_or_insert(t);
        rec.times.push(seconds_between(t0, t));
        rec.lines.push(*line);
        for (k, &c) in cols.iter().enumerate() {
            rec.channels[k].push(table.number(*line, fields, c)?);
        }
    }
    Ok(rec)
}

/// A time in s: its value, and its whole seconds and fraction apart, so
/// that epoch stamps (`1700000000.02`) keep their sub-microsecond digits when
/// differenced (see [`seconds_between`]).
#[derive(Debug, Clone, Copy)]
struct Seconds {
    value: f64,
    whole: i64,
    frac: f64,
}

/// Whole seconds beyond which a time is an epoch stamp, differenced by parts.
const EPOCH_LIKE_S: i64 = 1_000_000;

fn parse_seconds(text: &str) -> Option<Seconds> {
    let value: f64 = text.parse().ok().filter(|v: &f64| v.is_finite())?;
    let digits = text.trim_start_matches(['-', '+']);
    let plain = digits.chars().all(|c| c.is_ascii_digit() || c == '.');
    if plain {
        let (w, f) = digits.split_once('.').unwrap_or((digits, ""));
        if w.len() <= 15 {
            let whole: i64 = if w.is_empty() { 0 } else { w.parse().ok()? };
            let frac: f64 = if f.is_empty() {
                0.0
            } else {
                format!("0.{f}").parse().ok()?
            };
            let sign = if text.starts_with('-') { -1 } else { 1 };
            return Some(Seconds {
                value,
                whole: sign * whole,
                frac: sign as f64 * frac,
            });
        }
    }
    Some(Seconds {
        value,
        whole: value.trunc().clamp(-9e15, 9e15) as i64,
        frac: value.fract(),
    })
}

/// `t - t0` (s): plain subtraction for ordinary times (exact when `t0` is 0),
/// by parts for epoch-like ones.
fn seconds_between(t0: Seconds, t: Seconds) -> f64 {
    if t0.whole.abs() < EPOCH_LIKE_S && t.whole.abs() < EPOCH_LIKE_S {
        t.value - t0.value
    } else {
        (t.whole - t0.whole) as f64 + (t.frac - t0.frac)
    }
}

/// A ROS time in ns: an integer (as `rostopic echo -p` writes), or a decimal.
fn parse_ns(text: &str) -> Option<i128> {
    if let Ok(v) = text.parse::<i128>() {
        return Some(v);
    }
    let v: f64 = text.parse().ok()?;
    (v.is_finite() && v.abs() < 1e30).then(|| v.round() as i128)
}

/// `rostopic echo -p /joint_states`: per message, the name columns say which
/// joint each position column holds.
fn read_ros(
    table: &Table,
    joints: Option<&[String]>,
    warnings: &mut Vec<String>,
) -> Result<Recording, BadInput> {
    let mut name_cols = Vec::new();
    while let Some(c) = table.column(&format!("field.name{}", name_cols.len())) {
        name_cols.push(c);
    }
    if name_cols.is_empty() {
        return Err(table.missing_column("`field.name0` (joint names)"));
    }
    let mut pos_cols = Vec::with_capacity(name_cols.len());
    for k in 0..name_cols.len() {
        let name = format!("field.position{k}");
        pos_cols.push(
            table
                .column(&name)
                .ok_or_else(|| table.missing_column(&format!("`{name}`")))?,
        );
    }
    let stamp_col = table.column("field.header.stamp");
    let time_col = table.column("%time");
    if stamp_col.is_none() && time_col.is_none() {
        return Err(table.missing_column("`%time` or `field.header.stamp` (time, ns)"));
    }
    let ns_of =
        |line: usize, fields: &[String], col: Option<usize>| -> Result<Option<i128>, BadInput> {
            col.map(|c| parse_ns(&fields[c]).ok_or_else(|| table.not_a_number(line, c, &fields[c])))
                .transpose()
        };
    let mut stamps = Vec::with_capacity(table.rows.len());
    let mut received = Vec::with_capacity(table.rows.len());
    for (line, fields) in &table.rows {
        stamps.push(ns_of(*line, fields, stamp_col)?);
        received.push(ns_of(*line, fields, time_col)?);
    }
    // The header stamp is when the robot measured; `%time` is when rostopic
    // received. Use the stamp unless some message left it unset (0).
    let use_stamp = stamp_col.is_some() && stamps.iter().all(|s| s.is_some_and(|v| v != 0));
    let ns: Vec<i128> = if use_stamp {
        stamps.into_iter().flatten().collect()
    } else if time_col.is_some() {
        if stamp_col.is_some() {
            warnings.push(format!(
                "{}: some `field.header.stamp` values are 0: using `%time` (receive time) instead",
                table.source
            ));
        }
        received.into_iter().flatten().collect()
    } else {
        let (line, _) = &table.rows[stamps.iter().position(|s| *s == Some(0)).unwrap_or(0)];
        return Err(BadInput(format!(
            "{}: line {line}: `field.header.stamp` is 0 and there is no `%time` column",
            table.source
        )));
    };
    let names: Vec<String> = match joints {
        Some(j) => j.to_vec(),
        None => LEFT_ARM.iter().map(|s| s.to_string()).collect(),
    };
    let mut rec = Recording {
        times: Vec::with_capacity(table.rows.len()),
        lines: Vec::with_capacity(table.rows.len()),
        channels: vec![Vec::with_capacity(table.rows.len()); names.len()],
        names,
    };
    for ((line, fields), &t) in table.rows.iter().zip(&ns) {
        rec.times.push((t - ns[0]) as f64 * 1e-9);
        rec.lines.push(*line);
        for (j, joint) in rec.names.iter().enumerate() {
            let Some(k) = name_cols.iter().position(|&c| fields[c] == *joint) else {
                let here: Vec<&str> = name_cols.iter().map(|&c| fields[c].as_str()).collect();
                return Err(BadInput(format!(
                    "{}: line {line}: joint `{joint}` is not among this message's names \
                     (field.name0..field.name{}: {}); --joints chooses the joints",
                    table.source,
                    name_cols.len() - 1,
                    here.join(", ")
                )));
            };
            rec.channels[j].push(table.number(*line, fields, pos_cols[k])?);
        }
    }
    Ok(rec)
}

/// Drops samples whose time equals the previous one (keeping the first);
/// a time before the previous one is an error naming its line.
fn drop_duplicate_times(rec: Recording, source: &str) -> Result<(Recording, Vec<usize>), BadInput> {
    let mut keep = Vec::with_capacity(rec.times.len());
    let mut dropped = Vec::new();
    for i in 0..rec.times.len() {
        if let Some(&last) = keep.last() {
            let (t, prev) = (rec.times[i], rec.times[last]);
            if t == prev {
                dropped.push(rec.lines[i]);
                continue;
            }
            if t < prev {
                return Err(BadInput(format!(
                    "{source}: line {}: time goes backwards: {t} s after {prev} s (line {}), relative to the first row",
                    rec.lines[i], rec.lines[last]
                )));
            }
        }
        keep.push(i);
    }
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let out = Recording {
        times: pick(&rec.times),
        lines: keep.iter().map(|&i| rec.lines[i]).collect(),
        channels: rec.channels.iter().map(|c| pick(c)).collect(),
        names: rec.names,
    };
    Ok((out, dropped))
}

/// `LHand`/`RHand` hold the hand opening (0..1), not an angle.
fn is_hand(name: &str) -> bool {
    name == "LHand" || name == "RHand"
}

/// Resolves the units and converts degrees to radians in place; returns
/// whether anything was converted.
fn convert_units(
    rec: &mut Recording,
    units: Units,
    source: &str,
    warnings: &mut Vec<String>,
) -> bool {
    // The largest |value| and where it is.
    let mut peak: Option<(f64, usize, usize)> = None;
    for (j, c) in rec.channels.iter().enumerate() {
        for (i, v) in c.iter().enumerate() {
            if peak.is_none_or(|(p, _, _)| v.abs() > p) {
                peak = Some((v.abs(), j, i));
            }
        }
    }
    let beyond = peak.filter(|(p, _, _)| *p > 2.0 * PI);
    let degrees = match (units, beyond) {
        (Units::Deg, _) => true,
        (Units::Rad, None) | (Units::Auto, None) => false,
        (Units::Rad, Some((p, j, i))) => {
            warnings.push(format!(
                "{source}: line {}: `{}` = {} is beyond 2 pi: the recording looks like degrees (kept as rad because of --units rad)",
                rec.lines[i], rec.names[j], rec.channels[j][i].signum() * p
            ));
            false
        }
        (Units::Auto, Some((p, j, i))) => {
            warnings.push(format!(
                "{source}: line {}: `{}` = {} is beyond 2 pi: reading the recording as degrees and converting to radians (--units rad keeps the values)",
                rec.lines[i], rec.names[j], rec.channels[j][i].signum() * p
            ));
            true
        }
    };
    if !degrees {
        return false;
    }
    for (name, c) in rec.names.iter().zip(rec.channels.iter_mut()) {
        if is_hand(name) && c.iter().all(|v| v.abs() <= 1.0) {
            warnings.push(format!(
                "{source}: `{name}` is the hand opening (0..1), not an angle: left unconverted"
            ));
            continue;
        }
        for v in c.iter_mut() {
            *v = v.to_radians();
        }
    }
    true
}

/// The first and last sample to keep when trimming still ends: the last
/// sample of the leading still segment and the first of the trailing one.
fn still_bounds(channels: &[Vec<f64>], thresh: f64) -> (usize, usize) {
    let n = channels[0].len();
    let still_like = |i: usize, r: usize| channels.iter().all(|c| (c[i] - c[r]).abs() < thresh);
    let mut first = 0;
    while first + 1 < n && still_like(first + 1, 0) {
        first += 1;
    }
    let mut last = n - 1;
    while last > 0 && still_like(last - 1, n - 1) {
        last -= 1;
    }
    (first, last)
}

/// Linear interpolation of `(t, y)` at `x` (`t` strictly increasing, clamped).
fn lerp_at(t: &[f64], y: &[f64], x: f64) -> f64 {
    let n = t.len();
    if x <= t[0] {
        return y[0];
    }
    if x >= t[n - 1] {
        return y[n - 1];
    }
    let k = t.partition_point(|&ti| ti <= x) - 1;
    let s = (x - t[k]) / (t[k + 1] - t[k]);
    y[k] + s * (y[k + 1] - y[k])
}

/// `n` times uniformly spaced over `[0, duration]` (s), the last exactly `duration`.
fn uniform_times(duration: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if k + 1 == n {
                duration
            } else {
                duration * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

fn resample(
    times: &[f64],
    channels: &[Vec<f64>],
    n: usize,
    interp: Interp,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let duration = times[times.len() - 1] - times[0];
    let new_t: Vec<f64> = uniform_times(duration, n)
        .iter()
        .map(|x| x + times[0])
        .collect();
    let new_c = channels
        .iter()
        .map(|y| match interp {
            Interp::Linear => new_t.iter().map(|&x| lerp_at(times, y, x)).collect(),
            Interp::Cubic => {
                let spline = psps::CubicSpline::natural(times, y);
                new_t.iter().map(|&x| spline.eval(x)).collect()
            }
        })
        .collect();
    (new_t, new_c)
}

/// Joint limits (rad) by joint name, from a URDF.
#[derive(Debug, Clone, Default)]
pub struct JointLimits {
    /// The URDF file they came from.
    pub source: String,
    /// `(lower, upper)` (rad; the hand: opening 0..1) per joint name.
    pub limits: BTreeMap<String, (f64, f64)>,
}

/// One waypoint outside its joint's URDF limits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitViolation {
    /// Joint name.
    pub joint: String,
    /// Waypoint index in the written trajectory.
    pub waypoint: usize,
    /// Waypoint time (s) in the written trajectory.
    pub time: f64,
    /// The value (rad).
    pub value: f64,
    /// The limit it crosses (rad).
    pub limit: f64,
    /// `"lower"` or `"upper"`.
    pub bound: &'static str,
}

/// What the import did, for stderr and the `--report` sidecar.
#[derive(Debug, Clone, Serialize)]
pub struct ImportReport {
    /// The recording read.
    pub input: String,
    /// The format used (`naoqi`, `ros`, `csv`).
    pub format: &'static str,
    /// The joints written, in order.
    pub joints: Vec<String>,
    /// Data rows read.
    pub samples_read: usize,
    /// Lines dropped because their time repeated the previous one.
    pub duplicate_lines_dropped: Vec<usize>,
    /// Whether the values were converted from degrees.
    pub converted_from_degrees: bool,
    /// Still time trimmed at the start (s) and samples dropped there.
    pub trimmed_start_s: f64,
    /// Samples dropped at the start.
    pub trimmed_start_samples: usize,
    /// Still time trimmed at the end (s).
    pub trimmed_end_s: f64,
    /// Samples dropped at the end.
    pub trimmed_end_samples: usize,
    /// `--resample N`, if given.
    pub resampled_to: Option<usize>,
    /// Waypoints written.
    pub waypoints: usize,
    /// Duration written (s).
    pub duration_s: f64,
    /// The URDF whose limits were checked, if any.
    pub urdf: Option<String>,
    /// Selected joints the URDF has no limits for.
    pub unchecked_joints: Vec<String>,
    /// Every waypoint outside its limits.
    pub limit_violations: Vec<LimitViolation>,
    /// Everything said on stderr, in order.
    pub messages: Vec<String>,
}

/// The knobs of [`import_text`] (the resolved form of [`ImportArgs`]).
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// The format, or `Auto`.
    pub format: ImportFormat,
    /// The joints to keep, or `None` for the default.
    pub joints: Option<Vec<String>>,
    /// Resample to this many waypoints.
    pub resample: Option<usize>,
    /// Interpolation for resampling.
    pub interp: Interp,
    /// Units of the recording.
    pub units: Units,
    /// Still-trimming threshold (rad).
    pub trim_still: Option<f64>,
}

impl From<&ImportArgs> for ImportOptions {
    fn from(a: &ImportArgs) -> Self {
        Self {
            format: a.format,
            joints: a.joints.clone(),
            resample: a.resample,
            interp: a.interp,
            units: a.units,
            trim_still: a.trim_still,
        }
    }
}

/// Imports the recording `text` (named `source` in messages): the whole
/// pipeline except file I/O. Limits are checked if `limits` is given.
pub fn import_text(
    text: &str,
    source: &str,
    opts: &ImportOptions,
    limits: Option<&JointLimits>,
) -> Result<(Trajectory, ImportReport), BadInput> {
    let mut messages = Vec::new();
    if let Some(n) = opts.resample {
        if n < MIN_WAYPOINTS {
            return Err(BadInput(format!(
                "--resample {n}: at least {MIN_WAYPOINTS} waypoints are needed"
            )));
        }
        if n > MAX_RESAMPLE {
            return Err(BadInput(format!(
                "--resample {n}: at most {MAX_RESAMPLE} waypoints (an hour at over 250 Hz)"
            )));
        }
    }
    if let Some(th) = opts.trim_still {
        if !(th.is_finite() && th >= 0.0) {
            return Err(BadInput(format!(
                "--trim-still {th}: expected a non-negative threshold in rad"
            )));
        }
    }
    if let Some(j) = &opts.joints {
        if j.iter().any(|n| n.trim().is_empty()) {
            return Err(BadInput(format!(
                "--joints: an empty joint name in `{}`",
                j.join(",")
            )));
        }
        if let Some((k, n)) = j.iter().enumerate().find(|(k, n)| j[..*k].contains(n)) {
            return Err(BadInput(format!(
                "--joints: `{n}` is listed twice (position {})",
                k + 1
            )));
        }
    }
    let table = Table::parse(text, source)?;
    let format = match opts.format {
        ImportFormat::Auto => {
            let f = detect_format(&table.header).ok_or_else(|| {
                BadInput(format!(
                    "{source}: line {}: unknown format: the header has no `%time`/`field.name0` (ros), \
                     no `{DEVICE_PREFIX}<Joint>{SENSOR_SUFFIX}` column (naoqi), no `t`, `time` or \
                     `timestamp` column (csv/naoqi); pass --format",
                    table.header_line
                ))
            })?;
            messages.push(format!("{source}: detected format `{}`", format_name(f)));
            f
        }
        f => f,
    };
    let joints = opts.joints.as_deref();
    let rec = match format {
        ImportFormat::Ros => read_ros(&table, joints, &mut messages)?,
        _ => read_wide(&table, joints, format, &mut messages)?,
    };
    let samples_read = rec.times.len();
    let (mut rec, dropped) = drop_duplicate_times(rec, source)?;
    if !dropped.is_empty() {
        messages.push(format!(
            "{source}: dropped {} sample(s) whose time repeats the previous one (kept the first), at line(s) {}{}",
            dropped.len(),
            dropped.iter().take(10).map(|l| l.to_string()).collect::<Vec<_>>().join(", "),
            if dropped.len() > 10 { ", ..." } else { "" }
        ));
    }
    let converted = convert_units(&mut rec, opts.units, source, &mut messages);
    let n = rec.times.len();
    let (first, last) = match opts.trim_still {
        Some(th) => {
            let (f, l) = still_bounds(&rec.channels, th);
            if l <= f || l - f + 1 < MIN_WAYPOINTS {
                return Err(BadInput(format!(
                    "{source}: --trim-still {th}: the joints move less than {th} rad between lines {} and {}: \
                     {} sample(s) would remain, at least {MIN_WAYPOINTS} are needed",
                    rec.lines[f.min(l)],
                    rec.lines[f.max(l)],
                    l.saturating_sub(f) + 1
                )));
            }
            (f, l)
        }
        None => (0, n - 1),
    };
    let trimmed_start_s = rec.times[first] - rec.times[0];
    let trimmed_end_s = rec.times[n - 1] - rec.times[last];
    if opts.trim_still.is_some() {
        messages.push(format!(
            "{source}: trimmed still ends: {first} sample(s), {trimmed_start_s:.3} s at the start (from line {}); \
             {} sample(s), {trimmed_end_s:.3} s at the end (to line {})",
            rec.lines[first],
            n - 1 - last,
            rec.lines[last]
        ));
    }
    let t0 = rec.times[first];
    let times: Vec<f64> = rec.times[first..=last].iter().map(|t| t - t0).collect();
    let channels: Vec<Vec<f64>> = rec
        .channels
        .iter()
        .map(|c| c[first..=last].to_vec())
        .collect();
    if times.len() < MIN_WAYPOINTS {
        return Err(BadInput(format!(
            "{source}: {} sample(s) with distinct times, at least {MIN_WAYPOINTS} are needed",
            times.len()
        )));
    }
    let (times, channels) = match opts.resample {
        Some(k) => resample(&times, &channels, k, opts.interp),
        None => (times, channels),
    };
    let traj = Trajectory::from_columns(times, rec.names.clone(), channels, source)
        .map_err(|e| BadInput(e.to_string()))?;
    let (violations, unchecked) = match limits {
        Some(l) => check_limits(&traj, l),
        None => (Vec::new(), Vec::new()),
    };
    if let Some(l) = limits {
        if !unchecked.is_empty() {
            messages.push(format!(
                "{}: no limits for joint(s) {}: not checked",
                l.source,
                unchecked.join(", ")
            ));
        }
        messages.extend(
            summarize_violations(&violations, l)
                .into_iter()
                .map(|m| format!("warning: {m}")),
        );
    }
    let report = ImportReport {
        input: source.to_string(),
        format: format_name(format),
        joints: rec.names,
        samples_read,
        duplicate_lines_dropped: dropped,
        converted_from_degrees: converted,
        trimmed_start_s,
        trimmed_start_samples: first,
        trimmed_end_s,
        trimmed_end_samples: n - 1 - last,
        resampled_to: opts.resample,
        waypoints: traj.len(),
        duration_s: traj.duration(),
        urdf: limits.map(|l| l.source.clone()),
        unchecked_joints: unchecked,
        limit_violations: violations,
        messages,
    };
    Ok((traj, report))
}

/// Every waypoint outside its joint's limits, and the joints without limits.
pub fn check_limits(traj: &Trajectory, limits: &JointLimits) -> (Vec<LimitViolation>, Vec<String>) {
    let mut out = Vec::new();
    let mut unchecked = Vec::new();
    for (j, name) in traj.names().iter().enumerate() {
        let Some(&(lo, hi)) = limits.limits.get(name) else {
            unchecked.push(name.clone());
            continue;
        };
        for (i, &v) in traj.channel(j).iter().enumerate() {
            let (limit, bound) = if v < lo - LIMIT_TOLERANCE {
                (lo, "lower")
            } else if v > hi + LIMIT_TOLERANCE {
                (hi, "upper")
            } else {
                continue;
            };
            out.push(LimitViolation {
                joint: name.clone(),
                waypoint: i,
                time: traj.times()[i],
                value: v,
                limit,
                bound,
            });
        }
    }
    (out, unchecked)
}

/// One line per joint with violations: how many, the worst, when.
pub(super) fn summarize_violations(v: &[LimitViolation], limits: &JointLimits) -> Vec<String> {
    let mut by_joint: Vec<(&str, Vec<&LimitViolation>)> = Vec::new();
    for x in v {
        match by_joint.iter_mut().find(|(j, _)| *j == x.joint) {
            Some((_, list)) => list.push(x),
            None => by_joint.push((&x.joint, vec![x])),
        }
    }
    by_joint
        .into_iter()
        .map(|(joint, list)| {
            let worst = list
                .iter()
                .max_by(|a, b| {
                    (a.value - a.limit)
                        .abs()
                        .total_cmp(&(b.value - b.limit).abs())
                })
                .expect("non-empty");
            let (lo, hi) = limits.limits[joint];
            format!(
                "`{joint}` is outside the URDF limits [{lo}, {hi}] rad ({}) at {} waypoint(s), \
                 first at t = {:.3} s; worst {:.6} at t = {:.3} s ({} limit {})",
                limits.source,
                list.len(),
                list[0].time,
                worst.value,
                worst.time,
                worst.bound,
                worst.limit
            )
        })
        .collect()
}

/// The bundled Pepper URDF: `assets/pepper/pepper.urdf` in the current
/// directory, else in the repository this binary was built from.
fn default_urdf() -> Option<PathBuf> {
    let rel = Path::new("assets/pepper/pepper.urdf");
    if rel.is_file() {
        return Some(rel.to_path_buf());
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    built.is_file().then_some(built)
}

/// The limits of `--urdf`, else of the bundled Pepper URDF; `None` (said
/// on stderr, prefixed `psps CMD:`) when there is neither.
pub(super) fn limits_of(urdf: Option<&Path>, cmd: &str) -> Result<Option<JointLimits>, BadInput> {
    let path = match urdf {
        Some(p) => Some(p.to_path_buf()),
        None => {
            let d = default_urdf();
            if d.is_none() {
                eprintln!(
                    "psps {cmd}: no --urdf and no assets/pepper/pepper.urdf: joint limits not checked"
                );
            }
            d
        }
    };
    path.as_deref().map(load_limits).transpose()
}

/// The position limits of a URDF file's revolute and prismatic joints (rad or m).
pub fn load_limits(path: &Path) -> Result<JointLimits, BadInput> {
    let model =
        psps_sim::robot::RobotModel::from_urdf_file(path).map_err(|e| BadInput(e.to_string()))?;
    Ok(model_limits(&model, &path.display().to_string()))
}

/// The position limits of a robot model's revolute and prismatic joints;
/// `source` names the URDF in messages.
pub fn model_limits(model: &psps_sim::robot::RobotModel, source: &str) -> JointLimits {
    use psps_sim::robot::JointKind;
    let limits = model
        .joints()
        .iter()
        .filter(|j| matches!(j.kind, JointKind::Revolute | JointKind::Prismatic))
        .map(|j| (j.name.clone(), (j.lower, j.upper)))
        .collect();
    JointLimits {
        source: source.to_string(),
        limits,
    }
}

/// `psps import`: reads `--input`, writes `--out` (and `--report`), says what
/// it did on stderr. Bad input is a [`BadInput`] (exit 2).
pub fn import(args: &ImportArgs) -> anyhow::Result<()> {
    let source = args.input.display().to_string();
    crate::exit::check_output_file("--out", &args.out)?;
    if let Some(r) = &args.report {
        crate::exit::check_output_file("--report", r)?;
    }
    let text = std::fs::read_to_string(&args.input)
        .map_err(|e| BadInput(format!("{source}: cannot read: {e}")))?;
    let limits = limits_of(args.urdf.as_deref(), "import")?;
    let (traj, report) = import_text(&text, &source, &ImportOptions::from(args), limits.as_ref())?;
    for m in &report.messages {
        eprintln!("psps import: {m}");
    }
    let out = args.out.display().to_string();
    if args.out.extension().is_some_and(|e| e == "json") {
        std::fs::write(&args.out, traj.to_json_string())
            .map_err(|e| cannot_write("--out", &args.out, e))?;
    } else {
        traj.write_csv(&args.out)
            .map_err(|e| cannot_write("--out", &args.out, e))?;
    }
    if let Some(r) = &args.report {
        let json = serde_json::to_string_pretty(&report)
            .map_err(|e| crate::exit::internal("serializing the import report", e))?;
        std::fs::write(r, json + "\n").map_err(|e| cannot_write("--report", r, e))?;
    }
    eprintln!(
        "psps import: wrote {out}: {} waypoints x {} joints over {:.3} s (from {} samples, format {}){}",
        traj.len(),
        traj.dim(),
        traj.duration(),
        report.samples_read,
        report.format,
        if report.limit_violations.is_empty() {
            String::new()
        } else {
            format!("; {} value(s) outside the URDF limits", report.limit_violations.len())
        }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEVICE: &str = include_str!("../../tests/fixtures/bridge/naoqi_device.csv");
    const DEGREES: &str = include_str!("../../tests/fixtures/bridge/naoqi_degrees.csv");
    const ROS: &str = include_str!("../../tests/fixtures/bridge/ros_joint_states.csv");
    const NAOQI_BAD: &str = include_str!("../../tests/fixtures/bridge/naoqi_malformed.csv");
    const ROS_BAD: &str = include_str!("../../tests/fixtures/bridge/ros_malformed.csv");

    fn opts() -> ImportOptions {
        ImportOptions {
            format: ImportFormat::Auto,
            joints: None,
            resample: None,
            interp: Interp::Linear,
            units: Units::Auto,
            trim_still: None,
        }
    }

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn cubic_resampling_is_the_natural_spline_through_the_samples() {
        // Through (0,0), (1,1), (2,0): M_1 = 6 (0 - 2 + 0) / 4 = -3, so
        // S(0.5) = -3 * 0.125 / 6 + (1 + 3/6) * 0.5 = 0.6875.
        let t = [0.0, 1.0, 2.0];
        let y = [0.0, 1.0, 0.0];
        let (_, c) = resample(&t, &[y.to_vec()], 5, Interp::Cubic);
        assert!(
            close(&c[0], &[0.0, 0.6875, 1.0, 0.6875, 0.0], 1e-15),
            "{c:?}"
        );
        // A straight line on uneven knots is reproduced exactly.
        let t = [0.0, 0.3, 1.0, 1.1, 2.5];
        let y: Vec<f64> = t.iter().map(|x| 2.0 * x - 1.0).collect();
        let (rt, c) = resample(&t, std::slice::from_ref(&y), 11, Interp::Cubic);
        for (x, v) in rt.iter().zip(&c[0]) {
            assert!((v - (2.0 * x - 1.0)).abs() < 1e-12, "{x}: {v}");
        }
    }

    #[test]
    fn epoch_seconds_keep_their_fraction() {
        let a = parse_seconds("1700000000.00").unwrap();
        let b = parse_seconds("1700000000.02").unwrap();
        assert!((seconds_between(a, b) - 0.02).abs() < 1e-15);
        // Plain f64 subtraction is off by ~2e-8 here.
        assert!((b.value - a.value - 0.02).abs() > 1e-9);
        let zero = parse_seconds("0").unwrap();
        assert_eq!(seconds_between(zero, parse_seconds("-1.5").unwrap()), -1.5);
        assert_eq!(seconds_between(zero, parse_seconds("2e-3").unwrap()), 0.002);
        // Ordinary times are exact: 12.345 - 0 is the parsed 12.345.
        assert_eq!(
            seconds_between(zero, parse_seconds("12.345").unwrap()),
            12.345
        );
        let e = parse_seconds("1.7e9").unwrap();
        assert_eq!(
            seconds_between(e, parse_seconds("1700000001.5").unwrap()),
            1.5
        );
        assert!(parse_seconds("abc").is_none());
        assert!(parse_seconds("1.2.3").is_none());
        assert!(parse_seconds("inf").is_none());
    }

    #[test]
    fn naoqi_device_keys_trim_and_duplicates() {
        let o = ImportOptions {
            trim_still: Some(0.01),
            ..opts()
        };
        let (traj, rep) = import_text(DEVICE, "dev.csv", &o, None).unwrap();
        assert_eq!(rep.format, "naoqi");
        assert_eq!(traj.names(), LEFT_ARM.map(String::from));
        // Line 6 repeats line 5's time: dropped, keeping the first.
        assert_eq!(rep.duplicate_lines_dropped, vec![6]);
        assert_eq!(rep.samples_read, 12);
        // Still at the start through line 4 (t = 0.04), at the end from line 10 (t = 0.14).
        assert_eq!((rep.trimmed_start_samples, rep.trimmed_end_samples), (2, 3));
        assert!((rep.trimmed_start_s - 0.04).abs() < 1e-12);
        assert!((rep.trimmed_end_s - 0.06).abs() < 1e-12);
        assert!(close(
            traj.times(),
            &[0.0, 0.02, 0.04, 0.06, 0.08, 0.10],
            1e-12
        ));
        // The sensor column, not the actuator one next to it.
        assert_eq!(traj.channel(0), &[1.5, 1.4, 1.3, 1.2, 1.1, 1.0]);
        assert_eq!(traj.channel(3), &[-0.5, -0.55, -0.6, -0.65, -0.7, -0.75]);
        assert!(!rep.converted_from_degrees);
    }

    #[test]
    fn resampling_linear_and_cubic() {
        let o = ImportOptions {
            trim_still: Some(0.01),
            resample: Some(11),
            ..opts()
        };
        let (traj, _) = import_text(DEVICE, "dev.csv", &o, None).unwrap();
        assert_eq!(traj.len(), 11);
        let want_t: Vec<f64> = (0..11).map(|k| 0.01 * k as f64).collect();
        assert!(close(traj.times(), &want_t, 1e-12));
        // LShoulderPitch falls linearly, 1.5 - 5 t.
        let want: Vec<f64> = want_t.iter().map(|t| 1.5 - 5.0 * t).collect();
        assert!(
            close(traj.channel(0), &want, 1e-12),
            "{:?}",
            traj.channel(0)
        );
        // A linear signal is also what the natural cubic spline gives.
        let o = ImportOptions {
            interp: Interp::Cubic,
            ..o
        };
        let (cubic, _) = import_text(DEVICE, "dev.csv", &o, None).unwrap();
        assert!(close(cubic.channel(0), &want, 1e-12));
        let too_few = ImportOptions {
            resample: Some(3),
            ..opts()
        };
        let e = import_text(DEVICE, "dev.csv", &too_few, None).unwrap_err();
        assert!(e.0.contains("--resample 3"), "{e}");
        // Issue 12: an absurd size is refused naming the limit, before any allocation.
        let huge = ImportOptions {
            resample: Some(100_000_000),
            ..opts()
        };
        let e = import_text(DEVICE, "dev.csv", &huge, None).unwrap_err();
        assert!(
            e.0.contains("--resample 100000000") && e.0.contains("1000000"),
            "{e}"
        );
    }

    #[test]
    fn degrees_are_detected_and_the_hand_is_left_alone() {
        let (traj, rep) = import_text(DEGREES, "deg.csv", &opts(), None).unwrap();
        assert!(rep.converted_from_degrees);
        assert!(
            rep.messages
                .iter()
                .any(|m| m.contains("degrees") && m.contains("line 3")),
            "{:?}",
            rep.messages
        );
        assert_eq!(traj.channel(0)[0], std::f64::consts::FRAC_PI_2);
        assert!((traj.channel(3)[5] - 5.0 * PI / 180.0).abs() < 1e-15);
        assert_eq!(traj.channel(5), &[0.5, 0.5, 0.6, 0.7, 0.8, 0.8]);
        // Header on line 2 (after a comment): times from the `time` column.
        assert!(close(traj.times(), &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5], 1e-15));
        // --units rad keeps the numbers but flags them.
        let o = ImportOptions {
            units: Units::Rad,
            ..opts()
        };
        let (raw, rep) = import_text(DEGREES, "deg.csv", &o, None).unwrap();
        assert_eq!(raw.channel(0)[0], 90.0);
        assert!(rep
            .messages
            .iter()
            .any(|m| m.contains("looks like degrees")));
    }

    #[test]
    fn ros_names_are_mapped_per_message() {
        let (traj, rep) = import_text(ROS, "js.csv", &opts(), None).unwrap();
        assert_eq!(rep.format, "ros");
        assert_eq!(traj.names(), LEFT_ARM.map(String::from));
        let want_t: Vec<f64> = (0..6).map(|k| 0.02 * k as f64).collect();
        assert!(close(traj.times(), &want_t, 1e-12));
        // Line 4's names are shuffled; its values are the third column of the table.
        assert_eq!(traj.channel(0), &[1.0, 0.9, 0.8, 0.7, 0.6, 0.5]);
        assert_eq!(traj.channel(1), &[0.1, 0.15, 0.2, 0.25, 0.3, 0.35]);
        assert_eq!(traj.channel(3), &[-0.4, -0.45, -0.5, -0.55, -0.6, -0.65]);
        assert_eq!(traj.channel(5), &[0.3, 0.3, 0.4, 0.5, 0.6, 0.7]);
        let o = ImportOptions {
            joints: Some(vec!["HeadYaw".into(), "LElbowYaw".into()]),
            ..opts()
        };
        let (two, _) = import_text(ROS, "js.csv", &o, None).unwrap();
        assert_eq!(two.channel(1), &[-1.2; 6]);
        let o = ImportOptions {
            joints: Some(vec!["RHand".into()]),
            ..opts()
        };
        let e = import_text(ROS, "js.csv", &o, None).unwrap_err();
        assert!(e.0.contains("line 2") && e.0.contains("`RHand`"), "{e}");
    }

    #[test]
    fn ros_uses_receive_time_when_stamps_are_unset() {
        let text: String = ROS
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 {
                    return format!("{l}\n");
                }
                let mut f: Vec<&str> = l.split(',').collect();
                f[2] = "0";
                format!("{}\n", f.join(","))
            })
            .collect();
        let (traj, rep) = import_text(&text, "js.csv", &opts(), None).unwrap();
        assert!(rep.messages.iter().any(|m| m.contains("%time")));
        let want_t: Vec<f64> = (0..6).map(|k| 0.02 * k as f64).collect();
        assert!(close(traj.times(), &want_t, 1e-12));
    }

    #[test]
    fn malformed_files_name_file_line_and_column() {
        let e = import_text(NAOQI_BAD, "bad.csv", &opts(), None).unwrap_err();
        assert!(e.0.starts_with("bad.csv: line 4, column 4 (`Device/SubDeviceList/LElbowYaw/Position/Sensor/Value`)"), "{e}");
        assert!(e.0.contains("`x.y`"));
        let e = import_text(ROS_BAD, "rbad.csv", &opts(), None).unwrap_err();
        assert!(
            e.0.starts_with("rbad.csv: line 4, column 15 (`field.position3`)"),
            "{e}"
        );
        // A missing column names the joint and the header line.
        let o = ImportOptions {
            joints: Some(vec!["LShoulderPitch".into(), "RElbowRoll".into()]),
            ..opts()
        };
        let e = import_text(DEVICE, "dev.csv", &o, None).unwrap_err();
        assert!(
            e.0.starts_with("dev.csv: line 1: missing column for joint `RElbowRoll`"),
            "{e}"
        );
        let e = import_text("a,b\n1,2\n", "x.csv", &opts(), None).unwrap_err();
        assert!(e.0.contains("unknown format"), "{e}");
        let e = import_text("t,LHand\n0,1\n1\n", "r.csv", &opts(), None).unwrap_err();
        assert!(e.0.starts_with("r.csv: line 3: 1 fields"), "{e}");
    }

    #[test]
    fn a_byte_order_mark_does_not_hide_the_time_column() {
        let text = "\u{feff}time,LHand\n0,0.1\n1,0.2\n2,0.3\n3,0.4\n";
        let o = ImportOptions {
            joints: Some(vec!["LHand".into()]),
            ..opts()
        };
        let (traj, rep) = import_text(text, "bom.csv", &o, None).unwrap();
        assert_eq!(rep.format, "naoqi");
        assert_eq!(traj.channel(0), &[0.1, 0.2, 0.3, 0.4]);
    }

    #[test]
    fn decreasing_time_is_an_error_naming_the_line() {
        let text = "t,a\n0,0\n1,1\n2,2\n1.5,3\n3,4\n";
        let e = import_text(text, "dec.csv", &opts(), None).unwrap_err();
        assert!(
            e.0.starts_with("dec.csv: line 5: time goes backwards"),
            "{e}"
        );
        assert!(e.0.contains("(line 4)"));
    }

    #[test]
    fn trimming_a_still_recording_is_an_error() {
        let text = "t,a\n0,0\n1,0.001\n2,0\n3,0.002\n4,0\n";
        let o = ImportOptions {
            trim_still: Some(0.01),
            ..opts()
        };
        let e = import_text(text, "still.csv", &o, None).unwrap_err();
        assert!(e.0.contains("--trim-still"), "{e}");
    }

    #[test]
    fn limits_are_reported_with_joint_time_value_and_limit() {
        let limits = JointLimits {
            source: "test.urdf".into(),
            limits: [
                ("LElbowRoll".to_string(), (-1.56207, -0.00872665)),
                ("LShoulderPitch".to_string(), (-2.08567, 2.08567)),
            ]
            .into_iter()
            .collect(),
        };
        let (_, rep) = import_text(DEGREES, "deg.csv", &opts(), Some(&limits)).unwrap();
        assert_eq!(rep.limit_violations.len(), 1, "{:?}", rep.limit_violations);
        let v = &rep.limit_violations[0];
        assert_eq!(
            (v.joint.as_str(), v.waypoint, v.bound),
            ("LElbowRoll", 5, "upper")
        );
        assert!((v.time - 0.5).abs() < 1e-15);
        assert!((v.value - 0.087_266_462_599_716_48).abs() < 1e-15);
        assert_eq!(v.limit, -0.00872665);
        assert_eq!(
            rep.unchecked_joints,
            ["LShoulderRoll", "LElbowYaw", "LWristYaw", "LHand"].map(String::from)
        );
        assert!(rep
            .messages
            .iter()
            .any(|m| m.contains("`LElbowRoll` is outside the URDF limits")));
    }
}
