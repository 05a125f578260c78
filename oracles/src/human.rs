//! The human teacher: a person at a terminal (or a script piping answers).
//!
//! For each candidate, [`HumanTeacher`] writes a plain-text summary (iteration,
//! delta, deviation from the demo per channel, duration, which channels moved
//! most, roughness against the demo's), lets a pluggable [`Presenter`] show the
//! candidate (write a CSV, log it to rerun) and reads ONE line:
//!
//! | answer | meaning |
//! |---|---|
//! | `y`, `yes` | success |
//! | `n`, `no` | failure |
//! | `n 2.5 4.0` (or `n 2.5, 4.0`) | failure at these times (s, the candidate's clock) |
//! | `q`, `quit` | stop the search now ([`TeacherError::Stopped`]) |
//!
//! Case and surrounding whitespace do not matter. Anything else (a typo, a
//! time that is not a number, a time outside `[t0, tn]`) prints why and asks
//! again; end of input stops cleanly with [`TeacherError::Stopped`], so the
//! search returns what it has. One line per candidate, so a script can pipe
//! answers in.

use std::fmt::Write as _;
use std::io::{BufRead, Write};
use std::path::PathBuf;

use psps::{Query, Teacher, TeacherError, Verdict};

/// One channel's deviation from the demo (in the channel's unit: rad or px).
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelDeviation {
    /// Channel name.
    pub name: String,
    /// RMS over waypoints of `q_i - q^d_i`.
    pub rms: f64,
    /// Largest `|q_i - q^d_i|`.
    pub max_abs: f64,
    /// Time (s) of the largest deviation.
    pub t_max: f64,
}

/// What the human is told about a candidate before answering.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateSummary {
    /// 0-based learning step.
    pub iteration: usize,
    /// The distance parameter (rad or px, RMS per waypoint).
    pub delta: f64,
    /// [`psps::Trajectory::content_hash`] of the candidate.
    pub candidate_id: String,
    /// Number of waypoints.
    pub waypoints: usize,
    /// First waypoint time (s).
    pub t0: f64,
    /// Last waypoint time (s).
    pub tn: f64,
    /// Deviation per waypoint from the demo, `sqrt(sum_i sum_j (q_ij - q^d_ij)^2 / n)`
    /// (unweighted; comparable with delta). `None` when the demo and the
    /// candidate do not have the same waypoints and channels.
    pub rms_deviation: Option<f64>,
    /// Per-channel deviations, in channel order (empty when not comparable).
    pub channels: Vec<ChannelDeviation>,
    /// The candidate's second-difference roughness `sum_j sum_i (q_{i+1} - 2 q_i + q_{i-1})^2`
    /// divided by the demo's (`None` when not comparable or the demo's is 0).
    pub roughness_ratio: Option<f64>,
    /// Why the candidate could not be compared with the demo, if it could not.
    pub note: Option<String>,
}

/// Deviations below this (in the channel's unit) count as "unchanged".
const UNCHANGED: f64 = 1e-9;

impl CandidateSummary {
    /// Summarizes `query`'s candidate against its demo.
    pub fn of(query: &Query<'_>) -> Self {
        let c = query.candidate;
        let d = query.demo;
        let mut s = Self {
            iteration: query.iteration,
            delta: query.delta,
            candidate_id: c.content_hash(),
            waypoints: c.len(),
            t0: c.times()[0],
            tn: c.times()[c.len() - 1],
            rms_deviation: None,
            channels: Vec::new(),
            roughness_ratio: None,
            note: None,
        };
        if c.len() != d.len() {
            s.note = Some(format!(
                "the candidate has {} waypoints and the demo {}: no deviation computed",
                c.len(),
                d.len()
            ));
            return s;
        }
        let mut total = 0.0;
        let mut rough = (0.0, 0.0);
        for (j, name) in c.names().iter().enumerate() {
            let Some(dq) = d.channel_by_name(name) else {
                s.note = Some(format!("the demo has no channel `{name}`"));
                s.channels.clear();
                return s;
            };
            let q = c.channel(j);
            let (mut sum2, mut max_abs, mut i_max) = (0.0, 0.0, 0);
            for i in 0..q.len() {
                let e = q[i] - dq[i];
                sum2 += e * e;
                if e.abs() > max_abs {
                    max_abs = e.abs();
                    i_max = i;
                }
            }
            total += sum2;
            rough.0 += second_difference_sum(q);
            rough.1 += second_difference_sum(dq);
            s.channels.push(ChannelDeviation {
                name: name.clone(),
                rms: (sum2 / q.len() as f64).sqrt(),
                max_abs,
                t_max: c.times()[i_max],
            });
        }
        s.rms_deviation = Some((total / c.len() as f64).sqrt());
        if rough.1 > 0.0 {
            s.roughness_ratio = Some(rough.0 / rough.1);
        }
        s
    }

    /// Duration `tn - t0` (s).
    pub fn duration(&self) -> f64 {
        self.tn - self.t0
    }

    /// Channels by decreasing RMS deviation, leaving out unchanged ones.
    pub fn most_changed(&self) -> Vec<&ChannelDeviation> {
        let mut v: Vec<&ChannelDeviation> = self
            .channels
            .iter()
            .filter(|c| c.max_abs > UNCHANGED)
            .collect();
        v.sort_by(|a, b| b.rms.total_cmp(&a.rms));
        v
    }

    /// The plain-text summary shown before the prompt (several lines, each ending in `\n`).
    pub fn to_text(&self) -> String {
        self.to_text_with_unit("")
    }

    /// [`CandidateSummary::to_text`], with the channels' unit (`rad`, `px`) after delta.
    pub fn to_text_with_unit(&self, unit: &str) -> String {
        let mut t = String::new();
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        let _ = writeln!(
            t,
            "--- iteration {}: delta = {}{unit} ---",
            self.iteration, self.delta
        );
        let _ = writeln!(
            t,
            "candidate {}: {} waypoints, t = {} .. {} s (duration {} s)",
            self.candidate_id,
            self.waypoints,
            num(self.t0),
            num(self.tn),
            num(self.duration())
        );
        if let Some(note) = &self.note {
            let _ = writeln!(t, "{note}");
        }
        let Some(rms) = self.rms_deviation else {
            return t;
        };
        let _ = writeln!(
            t,
            "deviation from the demo: RMS per waypoint {} (delta {})",
            num(rms),
            self.delta
        );
        let width = self
            .channels
            .iter()
            .map(|c| c.name.len())
            .max()
            .unwrap_or(0);
        let _ = writeln!(
            t,
            "  {:width$}  {:>10}  {:>10}  {:>8}",
            "channel", "RMS", "max |dev|", "at t (s)"
        );
        for c in &self.channels {
            let _ = writeln!(
                t,
                "  {:width$}  {:>10}  {:>10}  {:>8}",
                c.name,
                num(c.rms),
                num(c.max_abs),
                num(c.t_max)
            );
        }
        let changed = self.most_changed();
        if let Some(worst) = self
            .channels
            .iter()
            .max_by(|a, b| a.max_abs.total_cmp(&b.max_abs))
        {
            let _ = writeln!(
                t,
                "largest deviation: {} on {} at t = {} s",
                num(worst.max_abs),
                worst.name,
                num(worst.t_max)
            );
        }
        if changed.is_empty() {
            let _ = writeln!(t, "what it does: the same as the demo");
        } else {
            let names: Vec<&str> = changed.iter().take(3).map(|c| c.name.as_str()).collect();
            let unchanged = self.channels.len() - changed.len();
            let _ = write!(t, "what it does: changed most on {}", names.join(", "));
            if unchanged > 0 {
                let _ = write!(t, "; {unchanged} channel(s) unchanged");
            }
            let _ = writeln!(t);
        }
        if let Some(r) = self.roughness_ratio {
            let _ = writeln!(
                t,
                "roughness (sum of squared second differences): {} x the demo's",
                num(r)
            );
        }
        t
    }
}

fn second_difference_sum(q: &[f64]) -> f64 {
    q.windows(3)
        .map(|w| {
            let a = w[2] - 2.0 * w[1] + w[0];
            a * a
        })
        .sum()
}

/// A number with 4 significant digits, no exponent for everyday magnitudes.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..=6).contains(&mag) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Shows a candidate to the person before they answer: writes it to a file,
/// logs it to rerun, plots it. Returns lines to print under the summary
/// (e.g. `candidate written to out/cand-3.csv`). An error is printed and the
/// question is asked anyway.
pub trait Presenter {
    /// Shows `query`'s candidate.
    fn present(
        &mut self,
        query: &Query<'_>,
        summary: &CandidateSummary,
    ) -> Result<Vec<String>, Box<dyn std::error::Error + Send + Sync>>;
}

impl<F> Presenter for F
where
    F: FnMut(
        &Query<'_>,
        &CandidateSummary,
    ) -> Result<Vec<String>, Box<dyn std::error::Error + Send + Sync>>,
{
    fn present(
        &mut self,
        query: &Query<'_>,
        summary: &CandidateSummary,
    ) -> Result<Vec<String>, Box<dyn std::error::Error + Send + Sync>> {
        self(query, summary)
    }
}

/// A [`Presenter`] that writes each candidate as
/// `<dir>/candidate-<iteration>-<id>.csv` (header `t,<names>`), for the person
/// to open in a plotting tool.
#[derive(Debug, Clone)]
pub struct CsvPresenter {
    /// Folder for the files (created if missing).
    pub dir: PathBuf,
}

impl Presenter for CsvPresenter {
    fn present(
        &mut self,
        query: &Query<'_>,
        summary: &CandidateSummary,
    ) -> Result<Vec<String>, Box<dyn std::error::Error + Send + Sync>> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| format!("cannot create {}: {e}", self.dir.display()))?;
        let path = self.dir.join(format!(
            "candidate-{}-{}.csv",
            summary.iteration, summary.candidate_id
        ));
        query.candidate.write_csv(&path)?;
        Ok(vec![format!("candidate written to {}", path.display())])
    }
}

/// A [`Presenter`] that plays each candidate through another teacher and
/// throws its verdict away: e.g. the scale oracle with a rerun recording, so
/// the person watches the candidate's rollout (robot, spoon, grains) in the
/// viewer. The verdict, the reason and the measurements are NOT shown: the
/// person's answer must be their own (compare it with the oracle's later with
/// `psps compare`).
pub struct RolloutPresenter<'a> {
    inner: Box<dyn Teacher + 'a>,
    /// Where the rollout can be seen, for the line under the summary.
    shown_in: String,
}

impl<'a> RolloutPresenter<'a> {
    /// Plays candidates through `inner`; `shown_in` says where the person can
    /// watch (`the rerun viewer`, `out/run.rrd`).
    pub fn new(inner: Box<dyn Teacher + 'a>, shown_in: impl Into<String>) -> Self {
        Self {
            inner,
            shown_in: shown_in.into(),
        }
    }
}

impl Presenter for RolloutPresenter<'_> {
    fn present(
        &mut self,
        query: &Query<'_>,
        _summary: &CandidateSummary,
    ) -> Result<Vec<String>, Box<dyn std::error::Error + Send + Sync>> {
        let t = std::time::Instant::now();
        self.inner.judge(query).map_err(|e| e.to_string())?;
        Ok(vec![format!(
            "simulated in {:.1} s: watch `attempt/{}...` in {}",
            t.elapsed().as_secs_f64(),
            query.iteration,
            self.shown_in
        )])
    }
}

/// A parsed answer line.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// `y` / `yes`.
    Success,
    /// `n` / `no`, with failure times (s, sorted, deduplicated; may be empty).
    Failure(Vec<f64>),
    /// `q` / `quit`.
    Quit,
}

/// Most characters of a typed answer echoed back in an error message (a
/// pasted file would otherwise be printed back whole).
const ECHO_MAX_CHARS: usize = 60;

/// `text` as echoed in a message: at most [`ECHO_MAX_CHARS`] characters, the
/// rest replaced by how much was cut.
fn echo(text: &str) -> String {
    match text.char_indices().nth(ECHO_MAX_CHARS) {
        None => text.to_string(),
        Some((i, _)) => format!("{}... ({} more bytes)", &text[..i], text.len() - i),
    }
}

/// Parses one answer line for a candidate spanning `[t0, tn]` (s). The error
/// is the message to show before asking again.
pub fn parse_answer(line: &str, t0: f64, tn: f64) -> Result<Answer, String> {
    let lower = line.trim().to_lowercase();
    let mut tokens = lower
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty());
    let Some(first) = tokens.next() else {
        return Err("empty answer".into());
    };
    let rest: Vec<&str> = tokens.collect();
    match first {
        "y" | "yes" => {
            if rest.is_empty() {
                Ok(Answer::Success)
            } else {
                Err(format!(
                    "`{}`: a success takes no times (use `n {}` for a failure at those times)",
                    echo(line.trim()),
                    echo(&rest.join(" "))
                ))
            }
        }
        "q" | "quit" => {
            if rest.is_empty() {
                Ok(Answer::Quit)
            } else {
                Err(format!("`{}`: `q` takes nothing after it", echo(line.trim())))
            }
        }
        "n" | "no" => {
            // Typed times are rounded by the person: accept a hair outside.
            let eps = 1e-9 * tn.abs().max(t0.abs()).max(1.0);
            let mut times = Vec::with_capacity(rest.len());
            for tok in rest {
                let t: f64 = tok.parse().ok().filter(|t: &f64| t.is_finite()).ok_or_else(|| {
                    format!("`{}` is not a time: expected a number of seconds", echo(tok))
                })?;
                if t < t0 - eps || t > tn + eps {
                    return Err(format!(
                        "time {} s is outside the trajectory, which runs from {} to {} s",
                        echo(tok),
                        num(t0),
                        num(tn)
                    ));
                }
                times.push(t.clamp(t0, tn));
            }
            times.sort_by(f64::total_cmp);
            times.dedup();
            Ok(Answer::Failure(times))
        }
        other => Err(format!(
            "`{}` is not an answer: type y (success), n (failure), n followed by times in s (failure at those times), or q (stop)",
            echo(other)
        )),
    }
}

/// A person judging each candidate: a summary to `output`, one answer line
/// from `input` (see the module docs for the answers).
pub struct HumanTeacher<'p, R: BufRead, W: Write> {
    input: R,
    output: W,
    presenters: Vec<Box<dyn Presenter + 'p>>,
    unit: String,
    answered: usize,
}

impl HumanTeacher<'_, std::io::StdinLock<'static>, std::io::Stderr> {
    /// Reads answers from stdin and writes the summaries and prompts to
    /// stderr (stdout stays free for a run's machine-readable output).
    pub fn terminal() -> Self {
        Self::new(std::io::stdin().lock(), std::io::stderr())
    }
}

impl<'p, R: BufRead, W: Write> HumanTeacher<'p, R, W> {
    /// A human teacher reading answers from `input` and writing to `output`.
    pub fn new(input: R, output: W) -> Self {
        Self {
            input,
            output,
            presenters: Vec::new(),
            unit: String::new(),
            answered: 0,
        }
    }

    /// Shows each candidate with `presenter` before asking (after the
    /// presenters added before it).
    pub fn with_presenter(mut self, presenter: impl Presenter + 'p) -> Self {
        self.presenters.push(Box::new(presenter));
        self
    }

    /// [`HumanTeacher::with_presenter`] for an already boxed presenter.
    pub fn with_boxed_presenter(mut self, presenter: Box<dyn Presenter + 'p>) -> Self {
        self.presenters.push(presenter);
        self
    }

    /// The channels' unit (`rad`, `px`), printed after delta in the prompt.
    pub fn with_unit(mut self, unit: &str) -> Self {
        self.unit = unit.to_string();
        self
    }

    /// Candidates answered so far.
    pub fn answered(&self) -> usize {
        self.answered
    }

    /// The output (e.g. to read what was written, in tests).
    pub fn output(&self) -> &W {
        &self.output
    }

    /// The input and output.
    pub fn into_parts(self) -> (R, W) {
        (self.input, self.output)
    }

    fn say(&mut self, text: &str) -> Result<(), TeacherError> {
        self.output
            .write_all(text.as_bytes())
            .and_then(|()| self.output.flush())
            .map_err(|e| {
                TeacherError::Other(format!("human teacher: cannot write the prompt: {e}").into())
            })
    }
}

impl<R: BufRead, W: Write> Teacher for HumanTeacher<'_, R, W> {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        let summary = CandidateSummary::of(query);
        let mut text = summary.to_text_with_unit(&self.unit);
        for p in self.presenters.iter_mut() {
            match p.present(query, &summary) {
                Ok(lines) => {
                    for l in lines {
                        text.push_str(&l);
                        text.push('\n');
                    }
                }
                Err(e) => {
                    let _ = writeln!(text, "(could not show the candidate: {e})");
                }
            }
        }
        let prompt = format!(
            "success? [y / n / n <times in s, {} .. {}> / q]: ",
            num(summary.t0),
            num(summary.tn)
        );
        text.push_str(&prompt);
        self.say(&text)?;
        let mut buf = Vec::new();
        loop {
            buf.clear();
            let read = self.input.read_until(b'\n', &mut buf).map_err(|e| {
                TeacherError::Other(format!("human teacher: cannot read the answer: {e}").into())
            })?;
            if read == 0 {
                self.say("\n(end of input)\n")?;
                return Err(TeacherError::Stopped(format!(
                    "end of input after {} answer(s); iteration {} (delta {}) was not answered",
                    self.answered, query.iteration, query.delta
                )));
            }
            let line = String::from_utf8_lossy(&buf);
            match parse_answer(&line, summary.t0, summary.tn) {
                Ok(Answer::Success) => {
                    self.answered += 1;
                    self.say("-> success\n")?;
                    return Ok(Verdict {
                        reason: "human: success".into(),
                        ..Verdict::success()
                    });
                }
                Ok(Answer::Failure(times)) => {
                    self.answered += 1;
                    let reason = if times.is_empty() {
                        "human: failure".to_string()
                    } else {
                        let ts: Vec<String> = times.iter().map(|t| t.to_string()).collect();
                        format!("human: failure at {} s", ts.join(", "))
                    };
                    self.say(&format!("-> {}\n", reason.trim_start_matches("human: ")))?;
                    return Ok(Verdict::failure(reason).with_failure_times(times));
                }
                Ok(Answer::Quit) => {
                    self.say("-> stopping\n")?;
                    return Err(TeacherError::Stopped(format!(
                        "the person quit after {} answer(s), at iteration {} (delta {})",
                        self.answered, query.iteration, query.delta
                    )));
                }
                Err(msg) => {
                    self.say(&format!("{msg}\n{prompt}"))?;
                }
            }
        }
    }

    fn name(&self) -> String {
        "human".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn num_formats_four_significant_digits() {
        assert_eq!(num(0.15), "0.1500");
        assert_eq!(num(5.0), "5.000");
        assert_eq!(num(123.456), "123.5");
        assert_eq!(num(12345.6), "12346");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5e-7), "1.500e-7");
    }

    #[test]
    fn answers_parse() {
        assert_eq!(parse_answer(" Yes \n", 0.0, 9.0), Ok(Answer::Success));
        assert_eq!(parse_answer("N", 0.0, 9.0), Ok(Answer::Failure(vec![])));
        assert_eq!(
            parse_answer("no 4.0, 2.5 4", 0.0, 9.0),
            Ok(Answer::Failure(vec![2.5, 4.0]))
        );
        assert_eq!(
            parse_answer("n 9", 0.0, 9.0),
            Ok(Answer::Failure(vec![9.0]))
        );
        assert!(parse_answer("n 9.01", 0.0, 9.0)
            .unwrap_err()
            .contains("outside"));
        assert!(parse_answer("n -0.1", 0.0, 9.0)
            .unwrap_err()
            .contains("outside"));
        assert!(parse_answer("n 2.5x", 0.0, 9.0)
            .unwrap_err()
            .contains("`2.5x`"));
        assert!(parse_answer("n nan", 0.0, 9.0).is_err());
        assert!(parse_answer("n inf", 0.0, 9.0).is_err());
        assert!(parse_answer("yess", 0.0, 9.0).is_err());
        assert!(parse_answer("y 2", 0.0, 9.0).is_err());
        assert!(parse_answer("", 0.0, 9.0).is_err());
        assert_eq!(parse_answer("Q", 0.0, 9.0), Ok(Answer::Quit));
    }
}
