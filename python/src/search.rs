//! `psps_bench.search`: Algorithm 1 (`psps::search`) with a Python teacher and, if asked, a
//! Python schedule. The loop runs with the GIL released; each callback takes it back. An
//! exception raised in a callback ends the search and is re-raised as it was, traceback and all.

use std::cell::RefCell;
use std::collections::BTreeMap;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use psps::{Feedback, Query, Schedule, SearchOutcome, Teacher, TeacherError, Trajectory, Verdict};
use psps_bench::run::{flag_error, RunConfig};

use crate::errors;
use crate::smooth::smoother_kind;
use crate::traj::PyTrajectory;

/// A teacher's answer: success, the failure times (s) if it can tell, its measurements (e.g.
/// `target_mass_g`) and a short reason.
#[pyclass(name = "Verdict", module = "psps_bench", frozen)]
#[derive(Clone)]
pub struct PyVerdict {
    pub inner: Verdict,
}

#[pymethods]
impl PyVerdict {
    /// A verdict: `success`; on failure the `failure_times` (s, on the candidate's clock) when
    /// it went wrong; `measurements` (name -> number); `reason`.
    #[new]
    #[pyo3(signature = (success, failure_times = Vec::new(), measurements = BTreeMap::new(), reason = String::new()))]
    fn new(
        success: bool,
        failure_times: Vec<f64>,
        measurements: BTreeMap<String, f64>,
        reason: String,
    ) -> Self {
        Self {
            inner: Verdict {
                success,
                failure_times,
                measurements,
                reason,
            },
        }
    }

    /// Whether the candidate completed the task.
    #[getter]
    fn success(&self) -> bool {
        self.inner.success
    }

    /// On failure, when it went wrong (s), if the teacher can tell.
    #[getter]
    fn failure_times(&self) -> Vec<f64> {
        self.inner.failure_times.clone()
    }

    /// Measurements by name (rice-serving: `target_mass_g`, `threshold_g`, ... in g).
    #[getter]
    fn measurements(&self) -> BTreeMap<String, f64> {
        self.inner.measurements.clone()
    }

    /// A short human-readable reason.
    #[getter]
    fn reason(&self) -> String {
        self.inner.reason.clone()
    }

    fn __bool__(&self) -> bool {
        self.inner.success
    }

    fn __repr__(&self) -> String {
        format!(
            "Verdict(success={}, failure_times={:?}, measurements={:?}, reason={:?})",
            if self.inner.success { "True" } else { "False" },
            self.inner.failure_times,
            self.inner.measurements,
            self.inner.reason
        )
    }
}

/// What the search asks the teacher about: the 0-based `iteration`, the `delta` (rad or px) that
/// made the candidate, and the `demo` it came from.
#[pyclass(name = "Query", module = "psps_bench", frozen)]
pub struct PyQuery {
    /// 0-based learning step.
    #[pyo3(get)]
    iteration: usize,
    /// The delta of the candidate (rad or px, RMS per waypoint).
    #[pyo3(get)]
    delta: f64,
    /// The demonstration.
    #[pyo3(get)]
    demo: Py<PyTrajectory>,
}

#[pymethods]
impl PyQuery {
    fn __repr__(&self) -> String {
        format!("Query(iteration={}, delta={})", self.iteration, self.delta)
    }
}

/// The bracket `[lo, hi]` of the threshold delta (rad or px); `hi` is None while no failure is
/// known. Unpacks like a pair (`lo, hi = bracket`) and compares equal to one; to pandas it is one
/// value (not a list), so `pandas.DataFrame(search(...))` takes the result as is.
#[pyclass(module = "psps_bench", frozen)]
#[derive(Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Largest delta known to succeed (0 if none).
    #[pyo3(get)]
    lo: f64,
    /// Smallest delta known to fail (None if none).
    #[pyo3(get)]
    hi: Option<f64>,
}

#[pymethods]
impl Bracket {
    fn __len__(&self) -> usize {
        2
    }

    /// Equal to another bracket or to a pair `(lo, hi)` with the same values.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        if let Ok(b) = other.cast::<Bracket>() {
            return *b.get() == *self;
        }
        other
            .extract::<(f64, Option<f64>)>()
            .is_ok_and(|(lo, hi)| lo == self.lo && hi == self.hi)
    }

    fn __getitem__(&self, py: Python<'_>, i: isize) -> PyResult<Py<PyAny>> {
        match i {
            0 | -2 => Ok(self.lo.into_pyobject(py)?.into_any().unbind()),
            1 | -1 => Ok(self.hi.into_pyobject(py)?.into_any().unbind()),
            _ => Err(pyo3::exceptions::PyIndexError::new_err(
                "Bracket index out of range (0: lo, 1: hi)",
            )),
        }
    }

    fn __repr__(&self) -> String {
        match self.hi {
            Some(hi) => format!("Bracket(lo={}, hi={hi})", self.lo),
            None => format!("Bracket(lo={}, hi=None)", self.lo),
        }
    }
}

/// A Python callable as the search's teacher: `teacher(candidate, query)` returning a bool,
/// `(bool, failure_times)` or a `Verdict`.
pub struct CallableTeacher {
    f: Py<PyAny>,
    demo: Py<PyTrajectory>,
    name: String,
    /// The exception a call raised; the search stops at it and `search` re-raises it.
    pub error: Option<PyErr>,
}

/// A short name of a Python object for records: its `name` attribute if a string, else its
/// `__qualname__`, else its type's name.
fn py_name(obj: &Bound<'_, PyAny>) -> String {
    for attr in ["name", "__qualname__"] {
        if let Ok(s) = obj.getattr(attr).and_then(|a| a.extract::<String>()) {
            return s;
        }
    }
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// A teacher's return value as a verdict.
fn verdict_of(r: &Bound<'_, PyAny>) -> PyResult<Verdict> {
    if let Ok(v) = r.cast::<PyVerdict>() {
        return Ok(v.get().inner.clone());
    }
    if let Ok(t) = r.cast::<PyTuple>() {
        if t.len() == 2 {
            let success: bool = t.get_item(0)?.extract()?;
            let times: Vec<f64> = t.get_item(1)?.extract()?;
            return Ok(Verdict::default().with_failure_times(times).tap(success));
        }
    }
    match r.extract::<bool>() {
        Ok(success) => Ok(Verdict::default().tap(success)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "teacher: expected it to return a bool, (bool, failure_times) or a Verdict, got {}",
            r.repr().map(|s| s.to_string()).unwrap_or_default()
        ))),
    }
}

trait Tap {
    fn tap(self, success: bool) -> Self;
}

impl Tap for Verdict {
    fn tap(mut self, success: bool) -> Self {
        self.success = success;
        self
    }
}

impl CallableTeacher {
    pub fn new(f: &Bound<'_, PyAny>, demo: Py<PyTrajectory>) -> Self {
        Self {
            name: format!("python:{}", py_name(f)),
            f: f.clone().unbind(),
            demo,
            error: None,
        }
    }
}

impl Teacher for CallableTeacher {
    fn judge(&mut self, q: &Query<'_>) -> Result<Verdict, TeacherError> {
        let r = Python::attach(|py| -> PyResult<Verdict> {
            let cand = Py::new(py, PyTrajectory::new(q.candidate.clone()))?;
            let query = PyQuery {
                iteration: q.iteration,
                delta: q.delta,
                demo: self.demo.clone_ref(py),
            };
            let r = self.f.bind(py).call1((cand, query))?;
            verdict_of(&r)
        });
        r.map_err(|e| {
            self.error = Some(e);
            TeacherError::Failed("the Python teacher raised an exception".into())
        })
    }

    fn name(&self) -> String {
        self.name.clone()
    }
}

/// A Python object with `next_delta(history)` and `observe(delta, success)` as the schedule;
/// `history` is the list of `(delta, success)` pairs so far. `next_delta` may return None to
/// stop. An optional `bracket()` returning `(lo, hi)` replaces the bracket derived from the
/// history (the largest success, the smallest failure).
pub struct PySchedule {
    obj: Py<PyAny>,
    name: String,
    history: Vec<(f64, bool)>,
    /// The first exception a method raised; the schedule stops there and `search` re-raises it.
    pub error: RefCell<Option<PyErr>>,
}

impl PySchedule {
    pub fn new(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        for m in ["next_delta", "observe"] {
            if !obj.hasattr(m)? {
                return Err(errors::bad_input(format!(
                    "schedule: expected \"paper\", \"pbisect\", \"majority\" or an object with next_delta(history) and observe(delta, success); {} has no `{m}`",
                    obj.repr()?
                )));
            }
        }
        Ok(Self {
            name: format!("python:{}", py_name(obj)),
            obj: obj.clone().unbind(),
            history: Vec::new(),
            error: RefCell::new(None),
        })
    }

    fn keep<T>(&self, r: PyResult<T>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.error.borrow_mut().get_or_insert(e);
                None
            }
        }
    }

    fn derived_bracket(&self) -> (f64, Option<f64>) {
        let hi = self
            .history
            .iter()
            .filter(|h| !h.1)
            .map(|h| h.0)
            .reduce(f64::min);
        let lo = self
            .history
            .iter()
            .filter(|h| h.1 && hi.is_none_or(|hi| h.0 < hi))
            .map(|h| h.0)
            .fold(0.0, f64::max);
        (lo, hi)
    }
}

impl Schedule for PySchedule {
    fn next_delta(&mut self) -> Option<f64> {
        if self.error.borrow().is_some() {
            return None;
        }
        let r = Python::attach(|py| -> PyResult<Option<f64>> {
            let h = PyList::new(py, &self.history)?;
            self.obj
                .bind(py)
                .call_method1("next_delta", (h,))?
                .extract()
        });
        self.keep(r).flatten()
    }

    fn observe(&mut self, delta: f64, success: bool) {
        self.history.push((delta, success));
        let r = Python::attach(|py| {
            self.obj
                .bind(py)
                .call_method1("observe", (delta, success))
                .map(|_| ())
        });
        self.keep(r);
    }

    fn bracket(&self) -> (f64, Option<f64>) {
        let r = Python::attach(|py| -> PyResult<Option<(f64, Option<f64>)>> {
            let o = self.obj.bind(py);
            if !o.hasattr("bracket")? {
                return Ok(None);
            }
            o.call_method0("bracket")?.extract().map(Some)
        });
        self.keep(r)
            .flatten()
            .unwrap_or_else(|| self.derived_bracket())
    }

    fn name(&self) -> String {
        self.name.clone()
    }
}

/// `feedback=` as the CLI's `--feedback` (with `--feedback-window`, `--feedback-gain`).
fn feedback(kind: &str, window_s: f64, gain: f64) -> PyResult<Feedback> {
    // checked even when off, as the CLI does
    let temporal = Feedback::Temporal { window_s, gain };
    temporal
        .validate()
        .map_err(|e| errors::to_py(flag_error(e)))?;
    match kind {
        "none" => Ok(Feedback::None),
        "temporal" => Ok(temporal),
        _ => Err(errors::bad_input(format!(
            "--feedback: expected `none` or `temporal`, found `{kind}`"
        ))),
    }
}

/// The result dict: one list per iteration column, plus single values.
fn outcome_dict<'py>(
    py: Python<'py>,
    o: &SearchOutcome,
    schedule: &str,
    teacher: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let h = &o.history;
    let d = PyDict::new(py);
    d.set_item(
        "iteration",
        h.iter().map(|r| r.iteration).collect::<Vec<_>>(),
    )?;
    d.set_item("deltas", h.iter().map(|r| r.delta).collect::<Vec<_>>())?;
    d.set_item(
        "successes",
        h.iter().map(|r| r.verdict.success).collect::<Vec<_>>(),
    )?;
    d.set_item("costs", h.iter().map(|r| r.cost).collect::<Vec<_>>())?;
    d.set_item("fd_costs", h.iter().map(|r| r.fd_cost).collect::<Vec<_>>())?;
    d.set_item(
        "distances",
        h.iter().map(|r| r.distance).collect::<Vec<_>>(),
    )?;
    d.set_item("budgets", h.iter().map(|r| r.budget).collect::<Vec<_>>())?;
    d.set_item("lambdas", h.iter().map(|r| r.lambda).collect::<Vec<_>>())?;
    d.set_item(
        "masses",
        h.iter()
            .map(|r| {
                // the trials' mean under repeated trials, as `psps run`'s masses_g
                psps_oracles::measurements::Measurement::TargetMassG
                    .of(&r.verdict.measurements)
                    .unwrap_or(f64::NAN)
            })
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "failure_times",
        h.iter()
            .map(|r| r.verdict.failure_times.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "reasons",
        h.iter()
            .map(|r| r.verdict.reason.clone())
            .collect::<Vec<_>>(),
    )?;
    let verdicts = h
        .iter()
        .map(|r| {
            Py::new(
                py,
                PyVerdict {
                    inner: r.verdict.clone(),
                },
            )
        })
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("verdicts", verdicts)?;
    let cands = h
        .iter()
        .map(|r| Py::new(py, PyTrajectory::new(r.candidate.clone())))
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("candidates", cands)?;
    d.set_item(
        "candidate_ids",
        h.iter()
            .map(|r| r.candidate.content_hash())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "bracket",
        Bracket {
            lo: o.bracket.0,
            hi: o.bracket.1,
        },
    )?;
    d.set_item("learned", PyTrajectory::new(o.best.clone()))?;
    d.set_item("learned_delta", o.best_delta)?;
    d.set_item("learned_hash", o.best.content_hash())?;
    d.set_item("demo_cost", o.demo_fd_cost)?;
    d.set_item("learned_cost", o.best_fd_cost())?;
    d.set_item("cost_ratio", o.cost_ratio())?;
    d.set_item("demo_spline_cost", o.demo_cost)?;
    d.set_item("learned_spline_cost", o.best_cost())?;
    d.set_item("stopped", o.stopped.clone())?;
    d.set_item("schedule", schedule)?;
    d.set_item("teacher", teacher)?;
    Ok(d)
}

/// The schedule of a search: one of the library's, or a Python object.
enum AnySchedule {
    Builtin(Box<dyn Schedule + Send>),
    Python(PySchedule),
}

impl AnySchedule {
    /// The schedule `schedule=` names, or the Python object.
    fn new(schedule: &Bound<'_, PyAny>, cfg: &RunConfig, demo: &Trajectory) -> PyResult<Self> {
        match schedule.extract::<String>() {
            Ok(s) => match s.parse::<psps::BuiltinSchedule>() {
                Ok(k) => k
                    .build(cfg.delta0, cfg.growth, cfg.split, &cfg.factory(), demo)
                    .map(Self::Builtin)
                    .map_err(|e| errors::to_py(flag_error(e))),
                Err(_) => Err(errors::bad_input(format!(
                    "schedule: expected \"paper\", \"pbisect\", \"majority\" or an object with next_delta(history) and observe(delta, success), found `{s}`"
                ))),
            },
            Err(_) => Ok(Self::Python(PySchedule::new(schedule)?)),
        }
    }

    fn as_dyn(&mut self) -> &mut dyn Schedule {
        match self {
            Self::Builtin(s) => &mut **s,
            Self::Python(s) => s,
        }
    }

    /// The exception a Python schedule raised, if any.
    fn take_error(&mut self) -> Option<PyErr> {
        match self {
            Self::Builtin(_) => None,
            Self::Python(s) => s.error.get_mut().take(),
        }
    }
}

/// PSPS (Algorithm 1): up to `iterations` queries of `teacher` about the smoothest candidates
/// within a delta of `demo`, the deltas chosen by `schedule`. Returns a dict that
/// `pandas.DataFrame` takes as is: one list per iteration (`iteration`, `deltas` (rad or px),
/// `successes`, `verdicts`, `costs` (spline roughness, unit²/s³), `fd_costs` (unit²/s⁴),
/// `distances` and `budgets` (unit²), `lambdas`, `masses` (g, the trials' mean under repeated
/// trials, NaN where the teacher measured none), `failure_times` (s), `reasons`, `candidates`, `candidate_ids`) and single values
/// (`bracket`, `learned`, `learned_delta`, `learned_hash`, `demo_cost`, `learned_cost`,
/// `cost_ratio`, `demo_spline_cost`, `learned_spline_cost`, `stopped`, `schedule`, `teacher`).
///
/// `teacher`: a task (its oracle judges), a `Teacher` (the task's oracle or a simulated person
/// around it, as `psps run --teacher`), or a callable: `teacher(candidate, query)` returns a
/// bool, `(bool, failure_times)` or a `Verdict`.
/// `schedule`: `"paper"` (delta0, then times `growth` until the first failure, then the bracket
/// split at `split`), `"pbisect"` (probabilistic bisection, for noisy teachers), `"majority"`
/// (the paper's, each delta asked until 2 of 3 answers agree; the decided answers move the
/// bracket and the search learns the last decided success) or an object with
/// `next_delta(history)` and `observe(delta, success)`. `feedback`: `"none"` or `"temporal"`
/// (raise the distance weights within `feedback_window` s of each failure time by
/// `feedback_gain`). Bad input raises ValueError with the CLI's message; an exception in a
/// callback propagates unchanged.
#[pyfunction]
#[pyo3(signature = (teacher, demo = None, schedule = None, iterations = psps::search::DEFAULT_ITERATIONS, delta0 = None, growth = psps::schedule::DEFAULT_GROWTH, split = psps::schedule::DEFAULT_SPLIT, feedback = "none", feedback_window = psps::feedback::DEFAULT_WINDOW_S, feedback_gain = psps::feedback::DEFAULT_GAIN, smoother = None, endpoint_weight = None))]
#[allow(clippy::too_many_arguments)]
pub fn search<'py>(
    py: Python<'py>,
    teacher: &Bound<'py, PyAny>,
    demo: Option<Py<PyTrajectory>>,
    schedule: Option<&Bound<'py, PyAny>>,
    iterations: usize,
    delta0: Option<f64>,
    growth: f64,
    split: f64,
    feedback: &str,
    feedback_window: f64,
    feedback_gain: f64,
    smoother: Option<&str>,
    endpoint_weight: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let task = TaskTeacher::of(teacher);
    if task.is_some() && (smoother.is_some() || endpoint_weight.is_some()) {
        return Err(errors::bad_input(
            "smoother / endpoint_weight: a task makes its own candidates; give them to the task (RiceServing(smoother=..., endpoint_weight=...))",
        ));
    }
    let factory = match &task {
        Some(t) => t.factory(),
        None => psps::CandidateFactory {
            smoother: smoother_kind(smoother.unwrap_or("spline"))?,
            distance: psps::DistanceConfig {
                endpoint_weight: endpoint_weight.unwrap_or(psps::distance::DEFAULT_ENDPOINT_WEIGHT),
                ..psps::DistanceConfig::default()
            },
        },
    };
    let Some(delta0) = delta0.or(task.as_ref().map(|t| t.delta0())) else {
        return Err(errors::bad_input(
            "--delta0: give the first delta (rad or px, > 0): a Python teacher has no scene to take it from",
        ));
    };
    let cfg = RunConfig {
        iterations,
        delta0,
        growth,
        split,
        feedback: self::feedback(feedback, feedback_window, feedback_gain)?,
        smoother: factory.smoother,
        endpoint_weight: factory.distance.endpoint_weight,
        schedule: psps::BuiltinSchedule::Paper,
    };
    cfg.search_config()
        .validate()
        .map_err(|e| errors::to_py(flag_error(e)))?;
    cfg.schedule().map_err(errors::to_py)?;
    if task.is_none() && !teacher.is_callable() {
        return Err(errors::bad_input(format!(
            "teacher: expected a task (RiceServing, FeedingTwoD), a Teacher or a callable (candidate, query) -> bool | (bool, failure_times) | Verdict, got {}",
            teacher.repr()?
        )));
    }
    let demo = match (demo, &task) {
        (Some(d), _) => d,
        (None, Some(t)) => Py::new(py, PyTrajectory::new(t.demo().clone()))?,
        (None, None) => {
            return Err(errors::bad_input(
                "demo: give the demonstration (a Trajectory): a Python teacher has no scene to take it from",
            ))
        }
    };
    let demo_traj = demo.get().inner.clone();
    let default = pyo3::types::PyString::new(py, "paper");
    let mut sched = AnySchedule::new(schedule.unwrap_or(&default), &cfg, &demo_traj)?;
    let sc = cfg.search_config();
    let (r, teacher_name) = match task {
        Some(t) => py.detach(|| t.search(&demo_traj, &sc, sched.as_dyn()))?,
        None => {
            let mut t = CallableTeacher::new(teacher, demo);
            let r =
                py.detach(|| psps::search(&demo_traj, &sc, sched.as_dyn(), &mut t, &mut |_| {}));
            if let Some(e) = t.error.take() {
                return Err(e);
            }
            (r, t.name())
        }
    };
    if let Some(e) = sched.take_error() {
        return Err(e);
    }
    let schedule_name = sched.as_dyn().name();
    let o = r.map_err(|e| errors::to_py(e.into()))?;
    outcome_dict(py, &o, &schedule_name, &teacher_name)
}

/// A task as the teacher: its oracle judges (the scale oracle, or the 2D geometric oracle), as
/// it is or inside a `Teacher` (a simulated person around it, its trials).
struct TaskTeacher<'a> {
    task: TaskRef<'a>,
    model: Option<&'a psps_bench::teacher_cli::TaskTeacher>,
}

/// The task of a [`TaskTeacher`].
enum TaskRef<'a> {
    Rice(&'a psps_bench::task::RiceTask),
    TwoD(&'a psps_bench::task::Feeding2dTask),
}

impl<'a> TaskTeacher<'a> {
    fn of(obj: &'a Bound<'_, PyAny>) -> Option<Self> {
        if let Ok(t) = obj.cast::<crate::teachers::PyTeacher>() {
            let t = t.get();
            let task = match &t.task {
                crate::teachers::TaskObj::Rice(r) => TaskRef::Rice(&r.get().task),
                crate::teachers::TaskObj::TwoD(d) => TaskRef::TwoD(&d.get().task),
            };
            return Some(Self {
                task,
                model: Some(&t.inner),
            });
        }
        let task = if let Ok(t) = obj.cast::<crate::tasks::RiceServing>() {
            TaskRef::Rice(&t.get().task)
        } else {
            TaskRef::TwoD(&obj.cast::<crate::tasks::FeedingTwoD>().ok()?.get().task)
        };
        Some(Self { task, model: None })
    }

    fn factory(&self) -> psps::CandidateFactory {
        match self.task {
            TaskRef::Rice(t) => *t.factory(),
            TaskRef::TwoD(t) => *t.factory(),
        }
    }

    fn delta0(&self) -> f64 {
        match self.task {
            TaskRef::Rice(t) => crate::tasks::rice_delta0(t),
            TaskRef::TwoD(t) => crate::tasks::feeding2d_delta0(t),
        }
    }

    fn demo(&self) -> &Trajectory {
        match self.task {
            TaskRef::Rice(t) => t.demo(),
            TaskRef::TwoD(t) => t.demo(),
        }
    }

    /// The search with the task's oracle (built here, on the search's thread), wrapped in the
    /// `Teacher`'s model and trials if any; and the teacher's name.
    fn search(
        &self,
        demo: &Trajectory,
        cfg: &psps::SearchConfig,
        schedule: &mut dyn Schedule,
    ) -> PyResult<(Result<SearchOutcome, psps::SearchError>, String)> {
        match self.task {
            TaskRef::Rice(t) => {
                let o = t.oracle().map_err(crate::tasks::task_err)?;
                judged(self.model, Box::new(o), demo, cfg, schedule)
            }
            TaskRef::TwoD(t) => judged(self.model, Box::new(t.oracle()), demo, cfg, schedule),
        }
    }
}

/// The search with `oracle`, wrapped in `model` (a `Teacher`'s simulated person and trials) if
/// given; and the teacher's name.
fn judged<'t>(
    model: Option<&psps_bench::teacher_cli::TaskTeacher>,
    oracle: Box<dyn Teacher + 't>,
    demo: &Trajectory,
    cfg: &psps::SearchConfig,
    schedule: &mut dyn Schedule,
) -> PyResult<(Result<SearchOutcome, psps::SearchError>, String)> {
    let mut t = match model {
        Some(m) => m.wrap(oracle).map_err(errors::to_py)?,
        None => oracle,
    };
    let r = psps::search(demo, cfg, schedule, t.as_mut(), &mut |_| {});
    Ok((r, t.name()))
}
