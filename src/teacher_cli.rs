//! `--teacher`: which teacher judges the candidates, and the wrapping that
//! records every verdict. Shared by `psps run` on both scenes.

use std::path::{Path, PathBuf};

use anyhow::Result;
use psps::Teacher;

use crate::exit::{bad_input, internal};

/// Who judges the candidates (`--teacher`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TeacherChoice {
    /// The scene's automated oracle.
    Oracle,
    /// A person at the terminal.
    Human,
    /// Recorded verdicts.
    Replay(PathBuf),
}

/// Parses `--teacher`.
pub fn teacher_choice(s: &str) -> Result<TeacherChoice> {
    match s {
        "oracle" => Ok(TeacherChoice::Oracle),
        "human" => Ok(TeacherChoice::Human),
        _ => match s.strip_prefix("replay:") {
            Some(f) if !f.is_empty() => Ok(TeacherChoice::Replay(PathBuf::from(f))),
            _ => Err(bad_input(format!(
                "--teacher: expected `oracle`, `human` or `replay:FILE`, found `{s}`"
            ))),
        },
    }
}

/// Wraps `oracle` as `--teacher` asks, recording every verdict to
/// `<out>/verdicts.jsonl`. A human also gets each candidate as a CSV under
/// `<out>/candidates/`, and shown by `show` if given (e.g. its rollout
/// logged to rerun).
pub fn make_teacher<'a>(
    choice: &TeacherChoice,
    oracle: Box<dyn Teacher + 'a>,
    show: Option<Box<dyn psps_oracles::human::Presenter + 'a>>,
    out: &Path,
    scene: &str,
    unit: &str,
) -> Result<Box<dyn Teacher + 'a>> {
    use psps_oracles::human::{CsvPresenter, HumanTeacher};
    use psps_oracles::replay::ReplayTeacher;
    use psps_oracles::verdicts::{RecordingTeacher, VerdictWriter};
    let inner: Box<dyn Teacher + 'a> = match choice {
        TeacherChoice::Oracle => oracle,
        TeacherChoice::Human => {
            let mut h = HumanTeacher::terminal()
                .with_unit(unit)
                .with_presenter(CsvPresenter {
                    dir: out.join("candidates"),
                });
            if let Some(p) = show {
                h = h.with_boxed_presenter(p);
            }
            Box::new(h)
        }
        TeacherChoice::Replay(f) => Box::new(
            ReplayTeacher::from_path(f)
                .map_err(|e| bad_input(format!("--teacher replay:{}: {e}", f.display())))?,
        ),
    };
    let path = out.join("verdicts.jsonl");
    let w = VerdictWriter::create(&path)
        .map_err(|e| internal(format!("creating {}", path.display()), e))?;
    Ok(Box::new(RecordingTeacher::new(inner, w, scene)))
}
