//! Verdict records: one JSON line per verdict (`verdicts.jsonl`), their reader
//! and writer, an RFC 3339 time stamp formatter, and [`RecordingTeacher`], the
//! wrapper that records every verdict of the teacher it wraps.
//!
//! A line looks like (one line in the file, wrapped here):
//! ```text
//! {"scene":"feeding-2d","candidate_id":"a1b2c3d4e5f60718","iteration":2,"delta":0.15,
//!  "success":false,"failure_times":[2.5],"teacher":"human","measurements":{},
//!  "reason":"human: failure at 2.5 s","timestamp":"2026-12-14T06:30:00.123Z",
//!  "seed":null,"candidate":{"times":[...],"names":[...],"channels":[[...]]}}
//! ```
//! Numbers are written by `serde_json` in their shortest round-trip form and
//! read back with Rust's correctly rounded `f64` parser (`serde_json`'s default
//! parser can be 1 ulp off unless its `float_roundtrip` feature is on), so a
//! delta, a time, a measurement or a candidate read back is the same `f64`,
//! bit for bit, and the candidate hashes to its recorded id. Non-finite
//! measurements (JSON has no NaN) are written as `null` and read back as NaN.

use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use psps::{Query, Teacher, TeacherError, Trajectory, Verdict};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

pub use crate::provenance::Provenance;

/// One recorded verdict: who judged which candidate, when, and what they said.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerdictRecord {
    /// The scene name (`feeding-2d`, `rice-serving`, or a scene file path).
    pub scene: String,
    /// The candidate's id: [`Trajectory::content_hash`] (16 hex digits).
    pub candidate_id: String,
    /// 0-based learning step of the search that asked.
    pub iteration: usize,
    /// The distance parameter that produced the candidate (rad or px, RMS per waypoint).
    pub delta: f64,
    /// Whether the teacher said the candidate completed the task.
    pub success: bool,
    /// On failure, the times (s, candidate's clock) the teacher said it went wrong.
    #[serde(default)]
    pub failure_times: Vec<f64>,
    /// The teacher's name ([`Teacher::name`]: `human`, `oracle-2d`, `scale`, `replay`).
    pub teacher: String,
    /// The teacher's measurements (e.g. `target_mass_g` in g). NaN is stored as `null`.
    #[serde(
        default,
        serialize_with = "ser_measurements",
        deserialize_with = "de_measurements"
    )]
    pub measurements: BTreeMap<String, f64>,
    /// The teacher's short reason.
    #[serde(default)]
    pub reason: String,
    /// When the verdict was given: RFC 3339, UTC, milliseconds (`2026-12-14T06:30:00.123Z`).
    #[serde(default)]
    pub timestamp: String,
    /// The seed for a seeded judgement ([`Teacher::judge_seeded`]); `None` for [`Teacher::judge`].
    #[serde(default)]
    pub seed: Option<u64>,
    /// What the verdict was judged against (scene, demo, URDF, physics, food,
    /// threshold, pile seed), so that `psps compare` and `--teacher replay:`
    /// can re-create the setup; `None` in files written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// The candidate itself, so that `psps compare` can re-judge it; `None` when
    /// the recorder was told not to store candidates.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "ser_candidate",
        deserialize_with = "de_candidate"
    )]
    pub candidate: Option<Trajectory>,
}

impl VerdictRecord {
    /// Builds a record of `verdict` for `query`, time-stamped `at`.
    pub fn new(
        scene: &str,
        teacher: &str,
        query: &Query<'_>,
        verdict: &Verdict,
        at: SystemTime,
    ) -> Self {
        Self {
            scene: scene.to_string(),
            candidate_id: query.candidate.content_hash(),
            iteration: query.iteration,
            delta: query.delta,
            success: verdict.success,
            failure_times: verdict.failure_times.clone(),
            teacher: teacher.to_string(),
            measurements: verdict.measurements.clone(),
            reason: verdict.reason.clone(),
            timestamp: rfc3339_utc(at),
            seed: None,
            provenance: None,
            candidate: None,
        }
    }

    /// The verdict part of the record (what a replay answers).
    pub fn verdict(&self) -> Verdict {
        Verdict {
            success: self.success,
            failure_times: self.failure_times.clone(),
            measurements: self.measurements.clone(),
            reason: self.reason.clone(),
        }
    }

    /// The record as one JSON line (no trailing newline).
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).expect("a verdict record serializes (NaN is written as null)")
    }
}

fn ser_measurements<S: Serializer>(m: &BTreeMap<String, f64>, s: S) -> Result<S::Ok, S::Error> {
    let opt: BTreeMap<&String, Option<f64>> = m
        .iter()
        .map(|(k, v)| (k, v.is_finite().then_some(*v)))
        .collect();
    opt.serialize(s)
}

fn de_measurements<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<String, f64>, D::Error> {
    let opt = BTreeMap::<String, Option<f64>>::deserialize(d)?;
    Ok(opt
        .into_iter()
        .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
        .collect())
}

fn ser_candidate<S: Serializer>(c: &Option<Trajectory>, s: S) -> Result<S::Ok, S::Error> {
    c.serialize(s)
}

#[derive(Deserialize)]
struct CandidateJson {
    times: Vec<f64>,
    names: Vec<String>,
    channels: Vec<Vec<f64>>,
}

fn de_candidate<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Trajectory>, D::Error> {
    let Some(c) = Option::<CandidateJson>::deserialize(d)? else {
        return Ok(None);
    };
    Trajectory::from_columns(c.times, c.names, c.channels, "candidate")
        .map(Some)
        .map_err(serde::de::Error::custom)
}

/// What went wrong reading or writing a verdict file. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum VerdictError {
    /// The file could not be opened, read or written.
    #[error("{source_name}: {error}")]
    Io {
        /// File name (or `<memory>`).
        source_name: String,
        /// The underlying error.
        error: std::io::Error,
    },
    /// A line is not a verdict record.
    #[error("{source_name}: line {line}: not a verdict record: {message}")]
    Parse {
        /// File name.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// serde_json's message (with the column).
        message: String,
    },
    /// A record's candidate does not hash to its `candidate_id`.
    #[error("{source_name}: line {line}: candidate_id {recorded} does not match the stored candidate, which hashes to {actual}")]
    IdMismatch {
        /// File name.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// The id in the record.
        recorded: String,
        /// The stored candidate's [`Trajectory::content_hash`].
        actual: String,
    },
}

/// Reads verdict records from JSON lines. Blank lines and lines starting with
/// `#` are skipped. A stored candidate must hash to the record's id.
/// `source_name` labels errors.
pub fn read_verdicts_from<R: BufRead>(
    reader: R,
    source_name: &str,
) -> Result<Vec<VerdictRecord>, VerdictError> {
    let mut out = Vec::new();
    for (i, line) in reader.lines().enumerate() {
        let line_no = i + 1;
        let line = line.map_err(|error| VerdictError::Io {
            source_name: format!("{source_name}: line {line_no}"),
            error,
        })?;
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let mut rec: VerdictRecord =
            serde_json::from_str(text).map_err(|e| VerdictError::Parse {
                source_name: source_name.to_string(),
                line: line_no,
                message: e.to_string(),
            })?;
        exact::fix_numbers(&mut rec, text).map_err(|message| VerdictError::Parse {
            source_name: source_name.to_string(),
            line: line_no,
            message,
        })?;
        if let Some(c) = &rec.candidate {
            let actual = c.content_hash();
            if actual != rec.candidate_id {
                return Err(VerdictError::IdMismatch {
                    source_name: source_name.to_string(),
                    line: line_no,
                    recorded: rec.candidate_id,
                    actual,
                });
            }
        }
        out.push(rec);
    }
    Ok(out)
}

/// Reads a `verdicts.jsonl` file (see [`read_verdicts_from`]).
pub fn read_verdicts(path: &Path) -> Result<Vec<VerdictRecord>, VerdictError> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|error| VerdictError::Io {
        source_name: name.clone(),
        error,
    })?;
    read_verdicts_from(std::io::BufReader::new(file), &name)
}

/// Appends verdict records to a writer, one JSON line each, flushed at once
/// (a run that is killed keeps every verdict given so far).
#[derive(Debug)]
pub struct VerdictWriter<W: Write> {
    writer: W,
    name: String,
    written: usize,
}

impl<W: Write> VerdictWriter<W> {
    /// A writer; `name` labels errors (the file name).
    pub fn new(writer: W, name: &str) -> Self {
        Self {
            writer,
            name: name.to_string(),
            written: 0,
        }
    }

    /// Writes one record as a line and flushes.
    pub fn append(&mut self, record: &VerdictRecord) -> Result<(), VerdictError> {
        let io = |error| VerdictError::Io {
            source_name: self.name.clone(),
            error,
        };
        let line = record.to_json_line();
        self.writer
            .write_all(line.as_bytes())
            .and_then(|()| self.writer.write_all(b"\n"))
            .and_then(|()| self.writer.flush())
            .map_err(io)?;
        self.written += 1;
        Ok(())
    }

    /// Records written so far.
    pub fn written(&self) -> usize {
        self.written
    }

    /// The file name given at construction.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The inner writer.
    pub fn into_inner(self) -> W {
        self.writer
    }
}

impl VerdictWriter<std::fs::File> {
    /// Opens `path` for appending (creating it if needed).
    pub fn append_to(path: &Path) -> Result<Self, VerdictError> {
        let name = path.display().to_string();
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|error| VerdictError::Io {
                source_name: name.clone(),
                error,
            })?;
        Ok(Self::new(file, &name))
    }

    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<Self, VerdictError> {
        let name = path.display().to_string();
        let file = std::fs::File::create(path).map_err(|error| VerdictError::Io {
            source_name: name.clone(),
            error,
        })?;
        Ok(Self::new(file, &name))
    }
}

/// A clock for time stamps (swap it in tests for a fixed time).
pub type Clock = Box<dyn FnMut() -> SystemTime + Send>;

/// Wraps a teacher and records each of its verdicts (one flushed JSON line
/// each). Errors of the inner teacher pass through unrecorded. The name is
/// the inner teacher's, so records and summaries show who actually judged.
pub struct RecordingTeacher<T: Teacher, W: Write> {
    inner: T,
    writer: VerdictWriter<W>,
    scene: String,
    provenance: Option<Provenance>,
    store_candidates: bool,
    clock: Clock,
}

impl<T: Teacher, W: Write> RecordingTeacher<T, W> {
    /// Records `inner`'s verdicts on `scene` to `writer`, storing each candidate
    /// in its line (default) and stamping the system clock.
    pub fn new(inner: T, writer: VerdictWriter<W>, scene: &str) -> Self {
        Self {
            inner,
            writer,
            scene: scene.to_string(),
            provenance: None,
            store_candidates: true,
            clock: Box::new(SystemTime::now),
        }
    }

    /// Whether to store each candidate in its line (default true; about
    /// 20 bytes per value; `psps compare` needs them to re-judge).
    pub fn with_candidates(mut self, store: bool) -> Self {
        self.store_candidates = store;
        self
    }

    /// Stamps every record with `provenance` (what the verdicts are judged against).
    pub fn with_provenance(mut self, provenance: Provenance) -> Self {
        self.provenance = Some(provenance);
        self
    }

    /// Replaces the clock (for reproducible files in tests).
    pub fn with_clock(mut self, clock: Clock) -> Self {
        self.clock = clock;
        self
    }

    /// The wrapped teacher.
    pub fn inner(&self) -> &T {
        &self.inner
    }

    /// The verdict writer (e.g. for [`VerdictWriter::written`]).
    pub fn writer(&self) -> &VerdictWriter<W> {
        &self.writer
    }

    /// The wrapped teacher and the writer.
    pub fn into_parts(self) -> (T, VerdictWriter<W>) {
        (self.inner, self.writer)
    }

    fn record(
        &mut self,
        query: &Query<'_>,
        verdict: &Verdict,
        seed: Option<u64>,
    ) -> Result<(), TeacherError> {
        let mut rec = VerdictRecord::new(
            &self.scene,
            &self.inner.name(),
            query,
            verdict,
            (self.clock)(),
        );
        rec.seed = seed;
        rec.provenance = self.provenance.clone();
        if self.store_candidates {
            rec.candidate = Some(query.candidate.clone());
        }
        self.writer
            .append(&rec)
            .map_err(|e| TeacherError::Other(Box::new(e)))
    }
}

impl<T: Teacher, W: Write> Teacher for RecordingTeacher<T, W> {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        let v = self.inner.judge(query)?;
        self.record(query, &v, None)?;
        Ok(v)
    }

    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        let v = self.inner.judge_seeded(query, seed)?;
        self.record(query, &v, Some(seed))?;
        Ok(v)
    }

    fn name(&self) -> String {
        self.inner.name()
    }
}

/// Exact re-reading of the numbers of a record line that `serde_json` has
/// already validated: a minimal JSON scanner that keeps number tokens as text
/// and parses them with `str::parse::<f64>` (correctly rounded).
mod exact {
    use super::VerdictRecord;

    pub(super) enum J<'a> {
        Num(&'a str),
        Str,
        Lit,
        Arr(Vec<J<'a>>),
        Obj(Vec<(&'a str, J<'a>)>),
    }

    struct P<'a> {
        s: &'a str,
        i: usize,
    }

    impl<'a> P<'a> {
        fn ws(&mut self) {
            while self.i < self.s.len() && self.s.as_bytes()[self.i].is_ascii_whitespace() {
                self.i += 1;
            }
        }
        fn peek(&self) -> Option<u8> {
            self.s.as_bytes().get(self.i).copied()
        }
        fn eat(&mut self, c: u8) -> Option<()> {
            self.ws();
            (self.peek()? == c).then(|| self.i += 1)
        }
        /// A string's raw content (escapes left as they are; keys we look up have none).
        fn string(&mut self) -> Option<&'a str> {
            self.eat(b'"')?;
            let start = self.i;
            loop {
                match self.peek()? {
                    b'\\' => self.i += 2,
                    b'"' => {
                        self.i += 1;
                        return Some(&self.s[start..self.i - 1]);
                    }
                    _ => self.i += 1,
                }
            }
        }
        fn value(&mut self) -> Option<J<'a>> {
            self.ws();
            match self.peek()? {
                b'"' => self.string().map(|_| J::Str),
                b'[' => {
                    self.i += 1;
                    let mut v = Vec::new();
                    self.ws();
                    if self.peek()? == b']' {
                        self.i += 1;
                        return Some(J::Arr(v));
                    }
                    loop {
                        v.push(self.value()?);
                        self.ws();
                        match self.peek()? {
                            b',' => self.i += 1,
                            b']' => {
                                self.i += 1;
                                return Some(J::Arr(v));
                            }
                            _ => return None,
                        }
                    }
                }
                b'{' => {
                    self.i += 1;
                    let mut v = Vec::new();
                    self.ws();
                    if self.peek()? == b'}' {
                        self.i += 1;
                        return Some(J::Obj(v));
                    }
                    loop {
                        let k = self.string()?;
                        self.eat(b':')?;
                        v.push((k, self.value()?));
                        self.ws();
                        match self.peek()? {
                            b',' => self.i += 1,
                            b'}' => {
                                self.i += 1;
                                return Some(J::Obj(v));
                            }
                            _ => return None,
                        }
                    }
                }
                b'-' | b'0'..=b'9' => {
                    let start = self.i;
                    while matches!(
                        self.peek(),
                        Some(b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9')
                    ) {
                        self.i += 1;
                    }
                    Some(J::Num(&self.s[start..self.i]))
                }
                _ => {
                    while matches!(self.peek(), Some(b'a'..=b'z')) {
                        self.i += 1;
                    }
                    Some(J::Lit)
                }
            }
        }
    }

    fn get<'b, 'a>(obj: &'b [(&'a str, J<'a>)], key: &str) -> Option<&'b J<'a>> {
        obj.iter().rev().find(|(k, _)| *k == key).map(|(_, v)| v)
    }

    fn num(j: &J<'_>) -> Option<f64> {
        match j {
            J::Num(t) => t.parse().ok(),
            _ => None,
        }
    }

    fn nums(j: Option<&J<'_>>) -> Option<Vec<f64>> {
        match j? {
            J::Arr(v) => v.iter().map(num).collect(),
            _ => None,
        }
    }

    /// Replaces the record's numbers with exactly parsed ones. Fields that the
    /// scanner cannot find keep `serde_json`'s values.
    pub(super) fn fix_numbers(rec: &mut VerdictRecord, line: &str) -> Result<(), String> {
        let mut p = P { s: line, i: 0 };
        let Some(J::Obj(top)) = p.value() else {
            return Ok(());
        };
        if let Some(d) = get(&top, "delta").and_then(num) {
            rec.delta = d;
        }
        if let Some(t) = nums(get(&top, "failure_times")) {
            if t.len() == rec.failure_times.len() {
                rec.failure_times = t;
            }
        }
        if let Some(J::Obj(m)) = get(&top, "measurements") {
            for (k, v) in m {
                if let (Some(x), Some(slot)) = (num(v), rec.measurements.get_mut(*k)) {
                    *slot = x;
                }
            }
        }
        if let (Some(J::Obj(c)), Some(cand)) = (get(&top, "candidate"), rec.candidate.as_ref()) {
            let times = nums(get(c, "times"));
            let channels: Option<Vec<Vec<f64>>> = match get(c, "channels") {
                Some(J::Arr(v)) => v.iter().map(Some).map(nums).collect(),
                _ => None,
            };
            if let (Some(times), Some(channels)) = (times, channels) {
                let t = psps::Trajectory::from_columns(
                    times,
                    cand.names().to_vec(),
                    channels,
                    "candidate",
                )
                .map_err(|e| e.to_string())?;
                rec.candidate = Some(t);
            }
        }
        Ok(())
    }
}

/// Formats a time as RFC 3339 in UTC with milliseconds, e.g.
/// `2009-02-13T23:31:30.000Z`. Times before 1970 work too (proleptic
/// Gregorian calendar); sub-millisecond parts are truncated toward the past.
pub fn rfc3339_utc(t: SystemTime) -> String {
    // Milliseconds since the epoch, floored (so 1 ms before the epoch is 23:59:59.999).
    let ms: i128 = match t.duration_since(UNIX_EPOCH) {
        Ok(d) => d.as_millis() as i128,
        Err(e) => {
            let d = e.duration();
            -(d.as_nanos() as i128 + 999_999).div_euclid(1_000_000)
        }
    };
    format_epoch_millis(ms as i64)
}

/// Formats milliseconds since 1970-01-01T00:00:00Z as RFC 3339 UTC (see [`rfc3339_utc`]).
pub fn format_epoch_millis(ms: i64) -> String {
    let secs = ms.div_euclid(1000);
    let milli = ms.rem_euclid(1000);
    let days = secs.div_euclid(86_400);
    let sod = secs.rem_euclid(86_400);
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{milli:03}Z",
        sod / 3600,
        (sod % 3600) / 60,
        sod % 60
    )
}

/// Year, month (1-12), day (1-31) of the day `z` days after 1970-01-01
/// (Howard Hinnant's `civil_from_days`, proleptic Gregorian).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // [0, 146096]
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // [0, 365]
    let mp = (5 * doy + 2) / 153; // [0, 11], March = 0
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn epoch_values() {
        assert_eq!(format_epoch_millis(0), "1970-01-01T00:00:00.000Z");
        // `date -u -d @1234567890` = Fri Feb 13 23:31:30 UTC 2009
        assert_eq!(
            format_epoch_millis(1_234_567_890_000),
            "2009-02-13T23:31:30.000Z"
        );
        // leap day 2000-02-29 = 951782400
        assert_eq!(
            format_epoch_millis(951_782_400_123),
            "2000-02-29T00:00:00.123Z"
        );
        // 2100 is not a leap year: 2100-03-01 = 4107542400
        assert_eq!(
            format_epoch_millis(4_107_542_400_000),
            "2100-03-01T00:00:00.000Z"
        );
        // i32 overflow second: 2038-01-19T03:14:08Z = 2^31
        assert_eq!(
            format_epoch_millis(2_147_483_648_000),
            "2038-01-19T03:14:08.000Z"
        );
        assert_eq!(format_epoch_millis(-1), "1969-12-31T23:59:59.999Z");
        assert_eq!(
            format_epoch_millis(-86_400_000 * 365),
            "1969-01-01T00:00:00.000Z"
        );
    }

    #[test]
    fn system_time_before_and_after_epoch() {
        let t = UNIX_EPOCH + Duration::from_millis(1_234_567_890_456) + Duration::from_micros(999);
        assert_eq!(rfc3339_utc(t), "2009-02-13T23:31:30.456Z");
        let b = UNIX_EPOCH - Duration::from_micros(1);
        assert_eq!(rfc3339_utc(b), "1969-12-31T23:59:59.999Z");
        let b = UNIX_EPOCH - Duration::from_millis(1500);
        assert_eq!(rfc3339_utc(b), "1969-12-31T23:59:58.500Z");
    }

    #[test]
    fn civil_days_match_a_day_by_day_walk() {
        // Independent check: walk days forward from 1970-01-01 with month lengths.
        let (mut y, mut m, mut d) = (1970i64, 1u32, 1u32);
        for z in 0..(200 * 366) {
            assert_eq!(civil_from_days(z), (y, m, d), "day {z}");
            let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
            let len = [
                31,
                if leap { 29 } else { 28 },
                31,
                30,
                31,
                30,
                31,
                31,
                30,
                31,
                30,
                31,
            ][(m - 1) as usize];
            d += 1;
            if d > len {
                d = 1;
                m += 1;
                if m > 12 {
                    m = 1;
                    y += 1;
                }
            }
        }
    }
}
