//! Trajectories: waypoints `(t_i, q_i)` with strictly increasing times (s) and
//! `m` named channels (joint angles in rad, or `x`,`y` in px).

use std::io::{Read, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

/// Fewest waypoints a trajectory may have (a cubic spline needs four).
pub const MIN_WAYPOINTS: usize = 4;

/// What is wrong with a trajectory or its file. Every variant names where.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The file could not be opened, read or written.
    #[error("{source_name}: {error}")]
    Io {
        /// File name (or `<stdin>`, `<memory>`).
        source_name: String,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The file has no header or no data rows.
    #[error("{source_name}: empty file: expected a header `t,<name1>,<name2>,...` and at least {MIN_WAYPOINTS} rows")]
    Empty {
        /// File name.
        source_name: String,
    },
    /// The header is not `t,<names...>`, or a name is empty or repeated.
    #[error("{source_name}: line {line}: {message}")]
    Header {
        /// File name.
        source_name: String,
        /// 1-based line of the header (1 for in-memory data).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A row has the wrong number of fields.
    #[error("{source_name}: line {line}: expected {expected} fields (t and {channels} channels), found {found}")]
    Ragged {
        /// File name.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// Fields expected.
        expected: usize,
        /// Channels in the header.
        channels: usize,
        /// Fields found.
        found: usize,
    },
    /// A field is not a finite number.
    #[error("{source_name}: line {line}, column {column} (`{name}`): expected a finite number, found `{text}`")]
    BadNumber {
        /// File name.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// The column's name.
        name: String,
        /// What was there.
        text: String,
    },
    /// Times are not strictly increasing.
    #[error("{source_name}: line {line}: time {t} s is not after the previous time {prev} s (times must strictly increase)")]
    NonIncreasingTime {
        /// File name.
        source_name: String,
        /// 1-based line number (for in-memory data: waypoint index + 2).
        line: usize,
        /// This time (s).
        t: f64,
        /// The previous time (s).
        prev: f64,
    },
    /// Fewer than [`MIN_WAYPOINTS`] waypoints.
    #[error("{source_name}: {found} waypoints, at least {MIN_WAYPOINTS} are needed")]
    TooShort {
        /// File name.
        source_name: String,
        /// Waypoints found.
        found: usize,
    },
    /// Values whose shape does not match the times and names.
    #[error("{source_name}: {message}")]
    Shape {
        /// File name.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// The JSON does not parse.
    #[error("{source_name}: {message}")]
    Json {
        /// File name.
        source_name: String,
        /// serde_json's message (with line and column).
        message: String,
    },
}

/// A trajectory: `n` waypoints of `m` named channels at strictly increasing
/// times. Immutable once built: operations return new trajectories.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trajectory {
    /// Waypoint times (s), strictly increasing.
    times: Vec<f64>,
    /// Channel names (joint names, or `x`, `y`).
    names: Vec<String>,
    /// Values, one `Vec` per channel, each of length `n` (rad or px).
    channels: Vec<Vec<f64>>,
}

/// The JSON form of a trajectory: `{"names": [...], "times": [...], "channels": [[...], ...]}`.
#[derive(Deserialize)]
struct TrajectoryJson {
    names: Vec<String>,
    times: Vec<f64>,
    channels: Vec<Vec<f64>>,
}

impl Trajectory {
    /// Builds a trajectory from its times (s), channel names and one column of
    /// values per channel. `source_name` labels errors (a file name or `<memory>`).
    pub fn from_columns(
        times: Vec<f64>,
        names: Vec<String>,
        channels: Vec<Vec<f64>>,
        source_name: &str,
    ) -> Result<Self, TrajectoryError> {
        let src = || source_name.to_string();
        if names.len() != channels.len() {
            return Err(TrajectoryError::Shape {
                source_name: src(),
                message: format!("{} names but {} channels", names.len(), channels.len()),
            });
        }
        if names.is_empty() {
            return Err(TrajectoryError::Shape {
                source_name: src(),
                message: "no channels".into(),
            });
        }
        check_names(&names).map_err(|message| TrajectoryError::Header {
            source_name: src(),
            line: 1,
            message,
        })?;
        for (name, c) in names.iter().zip(&channels) {
            if c.len() != times.len() {
                return Err(TrajectoryError::Shape {
                    source_name: src(),
                    message: format!(
                        "channel `{name}` has {} values for {} times",
                        c.len(),
                        times.len()
                    ),
                });
            }
            if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                return Err(TrajectoryError::BadNumber {
                    source_name: src(),
                    line: i + 2,
                    column: names.iter().position(|n| n == name).unwrap_or(0) + 2,
                    name: name.clone(),
                    text: c[i].to_string(),
                });
            }
        }
        if let Some(i) = times.iter().position(|v| !v.is_finite()) {
            return Err(TrajectoryError::BadNumber {
                source_name: src(),
                line: i + 2,
                column: 1,
                name: "t".into(),
                text: times[i].to_string(),
            });
        }
        for i in 1..times.len() {
            if times[i] <= times[i - 1] {
                return Err(TrajectoryError::NonIncreasingTime {
                    source_name: src(),
                    line: i + 2,
                    t: times[i],
                    prev: times[i - 1],
                });
            }
        }
        if times.len() < MIN_WAYPOINTS {
            return Err(TrajectoryError::TooShort {
                source_name: src(),
                found: times.len(),
            });
        }
        Ok(Self {
            times,
            names,
            channels,
        })
    }

    /// A trajectory with the same times and names and new channel values.
    pub fn with_channels(&self, channels: Vec<Vec<f64>>) -> Result<Self, TrajectoryError> {
        Self::from_columns(self.times.clone(), self.names.clone(), channels, "<memory>")
    }

    /// Number of waypoints `n`.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Always false: a trajectory has at least [`MIN_WAYPOINTS`] waypoints.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Number of channels `m`.
    pub fn dim(&self) -> usize {
        self.names.len()
    }

    /// Waypoint times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Channel names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// All channels, each of length `n`.
    pub fn channels(&self) -> &[Vec<f64>] {
        &self.channels
    }

    /// Channel `j`'s values.
    pub fn channel(&self, j: usize) -> &[f64] {
        &self.channels[j]
    }

    /// The channel called `name`, if any.
    pub fn channel_by_name(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.channels[j].as_slice())
    }

    /// Waypoint `i` as a vector of `m` values.
    pub fn point(&self, i: usize) -> Vec<f64> {
        self.channels.iter().map(|c| c[i]).collect()
    }

    /// Duration `t_{n-1} - t_0` (s).
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// Reads a CSV file with header `t,<name1>,<name2>,...`.
    pub fn read_csv(path: &Path) -> Result<Self, TrajectoryError> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|error| TrajectoryError::Io {
            source_name: name.clone(),
            error,
        })?;
        Self::from_csv_reader(file, &name)
    }

    /// Parses CSV text from a reader; `source_name` labels errors.
    pub fn from_csv_reader<R: Read>(reader: R, source_name: &str) -> Result<Self, TrajectoryError> {
        let src = || source_name.to_string();
        let mut text = String::new();
        std::io::BufReader::new(reader)
            .read_to_string(&mut text)
            .map_err(|error| TrajectoryError::Io {
                source_name: src(),
                error,
            })?;
        // A UTF-8 byte order mark (spreadsheet exports) is not part of the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((hline, header)) = lines.next() else {
            return Err(TrajectoryError::Empty { source_name: src() });
        };
        let fields: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        if fields[0] != "t" {
            return Err(TrajectoryError::Header {
                source_name: src(),
                line: hline,
                message: format!(
                    "the first column must be `t` (time, s), found `{}`",
                    fields[0]
                ),
            });
        }
        let names: Vec<String> = fields[1..].to_vec();
        if names.is_empty() {
            return Err(TrajectoryError::Header {
                source_name: src(),
                line: hline,
                message: "no channel columns after `t`".into(),
            });
        }
        check_names(&names).map_err(|message| TrajectoryError::Header {
            source_name: src(),
            line: hline,
            message,
        })?;
        let m = names.len();
        let mut times = Vec::new();
        let mut channels = vec![Vec::new(); m];
        for (line, row) in lines {
            let vals: Vec<&str> = row.split(',').map(str::trim).collect();
            if vals.len() != m + 1 {
                return Err(TrajectoryError::Ragged {
                    source_name: src(),
                    line,
                    expected: m + 1,
                    channels: m,
                    found: vals.len(),
                });
            }
            for (col, text) in vals.iter().enumerate() {
                let v: f64 = text
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| TrajectoryError::BadNumber {
                        source_name: src(),
                        line,
                        column: col + 1,
                        name: if col == 0 {
                            "t".into()
                        } else {
                            names[col - 1].clone()
                        },
                        text: text.to_string(),
                    })?;
                if col == 0 {
                    if let Some(&prev) = times.last() {
                        if v <= prev {
                            return Err(TrajectoryError::NonIncreasingTime {
                                source_name: src(),
                                line,
                                t: v,
                                prev,
                            });
                        }
                    }
                    times.push(v);
                } else {
                    channels[col - 1].push(v);
                }
            }
        }
        if times.is_empty() {
            return Err(TrajectoryError::Empty { source_name: src() });
        }
        Self::from_columns(times, names, channels, source_name)
    }

    /// Writes CSV (header `t,<names>`, full `f64` precision, round-trips exactly).
    pub fn write_csv_to<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        write!(w, "t")?;
        for n in &self.names {
            write!(w, ",{n}")?;
        }
        writeln!(w)?;
        for i in 0..self.len() {
            write!(w, "{}", self.times[i])?;
            for c in &self.channels {
                write!(w, ",{}", c[i])?;
            }
            writeln!(w)?;
        }
        Ok(())
    }

    /// Writes a CSV file.
    pub fn write_csv(&self, path: &Path) -> Result<(), TrajectoryError> {
        let io = |error| TrajectoryError::Io {
            source_name: path.display().to_string(),
            error,
        };
        let f = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(f);
        self.write_csv_to(&mut w).map_err(io)?;
        w.flush().map_err(io)
    }

    /// Parses the JSON form `{"names": [...], "times": [...], "channels": [[...], ...]}`.
    pub fn from_json_str(text: &str, source_name: &str) -> Result<Self, TrajectoryError> {
        let j: TrajectoryJson = serde_json::from_str(text).map_err(|e| TrajectoryError::Json {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        Self::from_columns(j.times, j.names, j.channels, source_name)
    }

    /// The JSON form (see [`Trajectory::from_json_str`]).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string(self).expect("a trajectory of finite numbers serializes")
    }

    /// Reads a trajectory file: JSON if the name ends in `.json`, CSV otherwise.
    pub fn read(path: &Path) -> Result<Self, TrajectoryError> {
        if path.extension().is_some_and(|e| e == "json") {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|error| TrajectoryError::Io {
                source_name: name.clone(),
                error,
            })?;
            Self::from_json_str(&text, &name)
        } else {
            Self::read_csv(path)
        }
    }

    /// A stable 64-bit FNV-1a hash of the times, names and values (bit patterns),
    /// as 16 hex digits: the candidate id used in verdict records.
    pub fn content_hash(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for b in bytes {
                h ^= u64::from(*b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        for n in &self.names {
            eat(n.as_bytes());
            eat(&[0]);
        }
        for t in &self.times {
            eat(&t.to_bits().to_le_bytes());
        }
        for c in &self.channels {
            for v in c {
                eat(&v.to_bits().to_le_bytes());
            }
        }
        format!("{h:016x}")
    }
}

fn check_names(names: &[String]) -> Result<(), String> {
    for (i, n) in names.iter().enumerate() {
        if n.is_empty() {
            return Err(format!("column {} has an empty name", i + 2));
        }
        if n == "t" {
            return Err(format!(
                "column {} is called `t`, which is the time column",
                i + 2
            ));
        }
        if names[..i].contains(n) {
            return Err(format!("column {} repeats the name `{n}`", i + 2));
        }
    }
    Ok(())
}
