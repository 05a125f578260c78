//! `psps_bench.Teacher`: a task's oracle or a simulated person around it (issue 14's teacher
//! models), as `psps run --teacher SPEC --trials K --seed S` makes it: the CLI's parsing, checks
//! and wrapping (`psps_bench::teacher_cli::TaskTeacher`), nothing computed here.

use std::path::PathBuf;

use pyo3::prelude::*;

use psps_bench::teacher_cli::TaskTeacher;

use crate::errors;
use crate::tasks::{FeedingTwoD, RiceServing};

/// The task a teacher judges on.
pub enum TaskObj {
    /// A rice-serving task.
    Rice(Py<RiceServing>),
    /// A feeding-2d task.
    TwoD(Py<FeedingTwoD>),
}

/// A teacher for `search`: the task's oracle (`"oracle"`), or a simulated person judging
/// through it: `"noisy:sigma=S"`, `"flip:p=P"`, `"strict:f=F"`, `"lenient:f=F"`, `"myopic"`,
/// `"fitted:FILE"` (all but flip need RiceServing), each candidate judged `trials` times (with
/// different pile seeds; RiceServing only), the draws seeded by `seed` (default: the task's seed
/// on RiceServing, 0 on FeedingTwoD). Exactly `psps run --teacher SPEC --trials K --seed S`: the
/// same verdicts for the same seed. A `fitted:FILE` is fitted when the Teacher is made (the
/// candidates re-judged on the task's pile if the file has no masses), its files written into
/// `out` if given. Bad input raises ValueError naming the flag.
#[pyclass(name = "Teacher", module = "psps_bench", frozen)]
pub struct PyTeacher {
    pub task: TaskObj,
    pub inner: TaskTeacher,
}

#[pymethods]
impl PyTeacher {
    #[new]
    #[pyo3(signature = (task, spec = "oracle", trials = 1, seed = None, out = None))]
    fn new(
        py: Python<'_>,
        task: &Bound<'_, PyAny>,
        spec: &str,
        trials: usize,
        seed: Option<u64>,
        out: Option<PathBuf>,
    ) -> PyResult<Self> {
        let obj = if let Ok(r) = task.cast::<RiceServing>() {
            TaskObj::Rice(r.clone().unbind())
        } else if let Ok(d) = task.cast::<FeedingTwoD>() {
            TaskObj::TwoD(d.clone().unbind())
        } else {
            return Err(errors::bad_input(format!(
                "task: expected RiceServing or FeedingTwoD, got {}",
                task.repr()?
            )));
        };
        // A fit without `out` writes its files into a scratch folder, removed after.
        let scratch = out.is_none().then(|| {
            std::env::temp_dir().join(format!(
                "psps-bench-teacher-{}-{:x}",
                std::process::id(),
                task.as_ptr() as usize
            ))
        });
        let dir = out.or_else(|| scratch.clone()).expect("one of the two");
        let rice = match &obj {
            TaskObj::Rice(r) => Some(&r.get().task),
            TaskObj::TwoD(_) => None,
        };
        let made = py.detach(|| TaskTeacher::new(spec, rice, trials, seed, &dir));
        if let Some(s) = scratch {
            let _ = std::fs::remove_dir_all(s);
        }
        Ok(Self {
            task: obj,
            inner: made.map_err(errors::to_py)?,
        })
    }

    /// The `--teacher` text (`oracle`, `flip:p=0.1`, ...).
    #[getter]
    fn spec(&self) -> String {
        self.inner.spec().to_string()
    }

    /// Judgements per candidate.
    #[getter]
    fn trials(&self) -> usize {
        self.inner.trials()
    }

    /// The seed of the draws and of the trials.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed()
    }

    /// A `fitted:FILE` teacher's logistic curve as a dict (`midpoint` and `slope` of
    /// P(success | delivered / demo mass), their 95% intervals `midpoint_ci`, `slope_ci`, `n`,
    /// `successes`, `log_likelihood`); None for the other teachers.
    #[getter]
    fn fit<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner
            .fit()
            .map(|f| {
                let text = serde_json::to_string(f).map_err(|e| errors::to_py(e.into()))?;
                py.import("json")?.call_method1("loads", (text,))
            })
            .transpose()
    }

    fn __repr__(&self) -> String {
        format!(
            "Teacher({:?}, trials={}, seed={})",
            self.inner.spec(),
            self.inner.trials(),
            self.inner.seed()
        )
    }
}
