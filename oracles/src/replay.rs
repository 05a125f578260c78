//! Replay of recorded verdicts: answers each query from a `verdicts.jsonl`
//! file by candidate id ([`psps::Trajectory::content_hash`]), so a run can be
//! reproduced exactly without the person or the simulation.
//!
//! Matching rules:
//! - [`Teacher::judge`]: the records of the candidate's id are answered in the
//!   order they appear in the file; once they are used up, the last one is
//!   repeated (a deterministic teacher asked twice answers the same).
//! - [`Teacher::judge_seeded`]: the same, among the records of that id with
//!   that seed; if the id's records carry no seed at all, the seed is ignored.
//! - A candidate id (or id and seed) the file does not hold is a
//!   [`TeacherError::Failed`] naming the id, the iteration and the delta:
//!   replay never guesses.

use std::collections::HashMap;
use std::path::Path;

use psps::{Query, Teacher, TeacherError, Verdict};

use crate::verdicts::{read_verdicts, VerdictError, VerdictRecord};

/// Answers from recorded verdicts (see the module docs for the matching rules).
#[derive(Debug, Clone)]
pub struct ReplayTeacher {
    records: Vec<VerdictRecord>,
    /// Record indices per candidate id, in file order.
    by_id: HashMap<String, Vec<usize>>,
    /// How many records of each (id, seed) key were used.
    used: HashMap<(String, Option<u64>), usize>,
    source: String,
}

impl ReplayTeacher {
    /// Reads the records of a `verdicts.jsonl` file.
    pub fn from_path(path: &Path) -> Result<Self, VerdictError> {
        Ok(Self::from_records(
            read_verdicts(path)?,
            &path.display().to_string(),
        ))
    }

    /// Replays `records`; `source` (a file name) labels errors.
    pub fn from_records(records: Vec<VerdictRecord>, source: &str) -> Self {
        let mut by_id: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, r) in records.iter().enumerate() {
            by_id.entry(r.candidate_id.clone()).or_default().push(i);
        }
        Self {
            records,
            by_id,
            used: HashMap::new(),
            source: source.to_string(),
        }
    }

    /// The records, in file order.
    pub fn records(&self) -> &[VerdictRecord] {
        &self.records
    }

    /// The distinct teacher names in the records (who originally judged), sorted.
    pub fn recorded_teachers(&self) -> Vec<String> {
        let mut v: Vec<String> = self.records.iter().map(|r| r.teacher.clone()).collect();
        v.sort();
        v.dedup();
        v
    }

    fn answer(&mut self, query: &Query<'_>, seed: Option<u64>) -> Result<Verdict, TeacherError> {
        let id = query.candidate.content_hash();
        let Some(all) = self.by_id.get(&id) else {
            return Err(TeacherError::Failed(format!(
                "replay {}: no recorded verdict for candidate {id} (iteration {}, delta {}); the file holds {} verdict(s) on {} candidate(s)",
                self.source,
                query.iteration,
                query.delta,
                self.records.len(),
                self.by_id.len()
            )));
        };
        let any_seeded = all.iter().any(|&i| self.records[i].seed.is_some());
        let key_seed = if any_seeded { seed } else { None };
        let matching: Vec<usize> = all
            .iter()
            .copied()
            .filter(|&i| self.records[i].seed == key_seed)
            .collect();
        if matching.is_empty() {
            let seeds: Vec<String> = all
                .iter()
                .map(|&i| match self.records[i].seed {
                    Some(s) => s.to_string(),
                    None => "none".into(),
                })
                .collect();
            return Err(TeacherError::Failed(format!(
                "replay {}: candidate {id} (iteration {}, delta {}) was recorded with seed(s) [{}], not {}",
                self.source,
                query.iteration,
                query.delta,
                seeds.join(", "),
                match seed {
                    Some(s) => format!("seed {s}"),
                    None => "unseeded".into(),
                }
            )));
        }
        let used = self.used.entry((id, key_seed)).or_insert(0);
        let k = (*used).min(matching.len() - 1);
        *used += 1;
        Ok(self.records[matching[k]].verdict())
    }
}

impl Teacher for ReplayTeacher {
    fn judge(&mut self, query: &Query<'_>) -> Result<Verdict, TeacherError> {
        self.answer(query, None)
    }

    fn judge_seeded(&mut self, query: &Query<'_>, seed: u64) -> Result<Verdict, TeacherError> {
        self.answer(query, Some(seed))
    }

    fn name(&self) -> String {
        "replay".into()
    }
}
