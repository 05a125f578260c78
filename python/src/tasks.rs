//! `psps_bench.RiceServing` and `psps_bench.FeedingTwoD`: the lead's task object
//! (`psps_bench::task::Task`, the one the CLI's commands load) with Python methods. Rollouts and
//! judgements run with the GIL released.

use std::path::PathBuf;
use std::sync::Mutex;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use psps::{CandidateFactory, Query, Teacher, Trajectory};
use psps_bench::task::{Feeding2dTask, Overrides, RiceTask, Task, TaskError};
use psps_oracles::scale::ScaleOracle;
use psps_sim::rice::RolloutOptions;

use crate::errors;
use crate::search::PyVerdict;
use crate::smooth::smoother_kind;
use crate::traj::{numpy_array, PyTrajectory};

/// A task error as ValueError (bad input, exit 2 in the CLI) or RuntimeError.
pub fn task_err(e: TaskError) -> PyErr {
    if e.is_bad_input() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// A serializable value as the Python object `json.loads` makes of its JSON.
fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| errors::to_py(e.into()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Loads a scene (a name in scenes/ or a path) into a task, as the CLI's commands do.
fn load(scene: &str, overrides: &Overrides, factory: CandidateFactory) -> PyResult<Task> {
    let loc = psps_bench::scene::locate(scene).map_err(errors::to_py)?;
    let sc = psps_bench::scene::load(&loc).map_err(errors::to_py)?;
    Task::from_scene(&loc.name, sc, overrides, factory).map_err(task_err)
}

/// The candidate factory of `smoother=` and `endpoint_weight=`.
fn factory(smoother: &str, endpoint_weight: f64) -> PyResult<CandidateFactory> {
    CandidateFactory::new(
        smoother_kind(smoother)?,
        psps::DistanceConfig {
            endpoint_weight,
            ..psps::DistanceConfig::default()
        },
    )
    .map_err(|e| errors::to_py(psps_bench::run::flag_error(e)))
}

/// The scene's first delta of a rice-serving task (rad).
pub fn rice_delta0(t: &RiceTask) -> f64 {
    t.config().delta0()
}

/// The scene's first delta of a feeding-2d task (px).
pub fn feeding2d_delta0(t: &Feeding2dTask) -> f64 {
    t.scene().delta0
}

/// A one-off query about `traj` (judgements outside a search).
fn query<'a>(traj: &'a Trajectory, demo: &'a Trajectory) -> Query<'a> {
    Query {
        iteration: 0,
        delta: f64::NAN,
        candidate: traj,
        demo,
    }
}

/// The task's scale oracle, kept between `judge` calls so that the demonstration is rolled out
/// and weighed once.
struct KeptOracle(ScaleOracle<'static>);

// SAFETY: `ScaleOracle` is not `Send` only because of its optional rollout hook (a boxed
// `FnMut` that need not be `Send`) and its optional rerun stream reference; a `KeptOracle` is
// made by `RiceTask::oracle`, which sets neither, and is only reached through a `Mutex`. Its
// other fields (the settled pile, the demo, the configuration, the cached masses and attempts)
// are plain data.
unsafe impl Send for KeptOracle {}

/// Pepper serving rice in rapier3d, judged by the scale oracle (units: rad, s, m, g).
///
/// `scene`: a name in scenes/ or a scene file; `demo`: a demonstration file instead of the
/// scene's; `urdf`: your robot description; `physics_rate` (Hz) and `solver_iterations`
/// override the scene's physics; `food`: a key of the scene's `food_presets`; `seed`: the pile
/// seed of the oracle's rollouts (0: the scene's settled pile; K: pile K, see the scene's
/// `settle.seeds`); `threshold`: success
/// iff the target bowl holds at least this fraction of the demo's mass (the paper's 0.5);
/// `smoother`, `endpoint_weight`: how candidates are made. The pile is settled on first use.
#[pyclass(module = "psps_bench", frozen)]
pub struct RiceServing {
    pub task: RiceTask,
    kept: Mutex<Option<KeptOracle>>,
}

impl RiceServing {
    fn rollout_record(
        &self,
        traj: &Trajectory,
        seed: u64,
    ) -> Result<psps_sim::rice::RolloutRecord, PyErr> {
        let pile = self.task.pile().map_err(task_err)?;
        let opts = RolloutOptions {
            attempt: "python".into(),
            perturb_seed: (seed != 0).then_some(seed),
            settle: true,
            ..RolloutOptions::default()
        };
        psps_sim::rice::rollout_observed(
            &pile.settled,
            traj,
            &opts,
            &mut psps_sim::rice::NoObserver,
        )
        .map_err(|e| PyValueError::new_err(format!("rollout: {e}")))
    }
}

#[pymethods]
impl RiceServing {
    #[new]
    #[pyo3(signature = (scene = "rice-serving", demo = None, urdf = None, physics_rate = None, food = None, seed = 0, threshold = psps_bench::task::rice::DEFAULT_THRESHOLD, solver_iterations = None, smoother = "spline", endpoint_weight = psps::distance::DEFAULT_ENDPOINT_WEIGHT))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &str,
        demo: Option<PathBuf>,
        urdf: Option<PathBuf>,
        physics_rate: Option<f64>,
        food: Option<String>,
        seed: u64,
        threshold: f64,
        solver_iterations: Option<usize>,
        smoother: &str,
        endpoint_weight: f64,
    ) -> PyResult<Self> {
        let f = factory(smoother, endpoint_weight)?;
        let task = py.detach(|| -> PyResult<Task> {
            let urdf = psps_bench::run_rice::urdf_override(&psps_bench::bridge::UrdfArgs {
                urdf,
                ..Default::default()
            })
            .map_err(errors::to_py)?;
            let o = Overrides {
                demo,
                urdf,
                physics_rate_hz: physics_rate,
                solver_iterations,
                food,
                threshold: Some(threshold),
                seed: Some(seed),
                ..Overrides::default()
            };
            load(scene, &o, f)
        })?;
        match task {
            Task::RiceServing(t) => Ok(Self {
                task: *t,
                kept: Mutex::new(None),
            }),
            Task::Feeding2d(t) => Err(errors::bad_input(format!(
                "--scene {scene}: RiceServing needs a rice-serving scene; {} is a `feeding-2d` scene (field `kind`): use FeedingTwoD",
                t.scene_file().display()
            ))),
        }
    }

    /// The demonstration (rad; 91 waypoints over 14 s for the bundled scene).
    #[getter]
    fn demo(&self) -> PyTrajectory {
        PyTrajectory::new(self.task.demo().clone())
    }

    /// The scene's name (its file stem).
    #[getter]
    fn name(&self) -> String {
        self.task.name().to_string()
    }

    /// The scene file.
    #[getter]
    fn scene_file(&self) -> PathBuf {
        self.task.scene_file().to_path_buf()
    }

    /// The scene's first delta (rad).
    #[getter]
    fn delta0(&self) -> f64 {
        rice_delta0(&self.task)
    }

    /// Success threshold, a fraction of the demo's mass.
    #[getter]
    fn threshold(&self) -> f64 {
        self.task.threshold()
    }

    /// Pile seed of the oracle's rollouts (0: the scene's settled pile).
    #[getter]
    fn seed(&self) -> u64 {
        self.task.seed()
    }

    /// The unit of the channels and of delta.
    #[getter]
    fn unit(&self) -> &'static str {
        "rad"
    }

    /// The candidate the task makes for `delta` (rad, >= 0): what a search asks about first.
    fn candidate(&self, py: Python<'_>, delta: f64) -> PyResult<PyTrajectory> {
        py.detach(|| self.task.candidate(delta))
            .map(PyTrajectory::new)
            .map_err(task_err)
    }

    /// One rollout of `traj` (rad) from pile `seed` (0: the scene's settled pile), the
    /// GIL released. A dict: the summary (`target_mass_g`, `spoon_mass_g`, `source_mass_g`,
    /// `spilled_mass_g`, `total_mass_g`, `scale_target_g` in g, `lost_particles`, `sim_time_s`,
    /// `wall_time_s`, `valid`, `invalid_reason`, ...), `timings` (s per phase), `series` (numpy
    /// arrays over the record's samples: `t` in s, `spoon_g`, `target_g`, `source_g`, `table_g`,
    /// `floor_g`, `air_g`, `lost_g`, `scale_target_g` in g) and `final_positions` ((grains, 3), m,
    /// float32 as simulated). A rollout that blew up is `valid=False`, not an exception.
    #[pyo3(signature = (traj, seed = 0))]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        traj: PyRef<'py, PyTrajectory>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let t = traj.inner.clone();
        let rec = py.detach(|| self.rollout_record(&t, seed))?;
        let d = to_py(py, &rec.summary())?.cast_into::<PyDict>()?;
        d.set_item("timings", to_py(py, &rec.timings)?)?;
        let series = PyDict::new(py);
        let s = &rec.samples;
        series.set_item("t", numpy_array(py, &s.t, &[s.t.len()])?)?;
        type Region = fn(&psps_sim::rice::RegionMasses) -> f64;
        let regions: [(&str, Region); 7] = [
            ("spoon_g", |m| m.spoon_g),
            ("target_g", |m| m.target_g),
            ("source_g", |m| m.source_g),
            ("table_g", |m| m.table_g),
            ("floor_g", |m| m.floor_g),
            ("air_g", |m| m.air_g),
            ("lost_g", |m| m.lost_g),
        ];
        for (name, f) in regions {
            let v: Vec<f64> = s.masses.iter().map(f).collect();
            series.set_item(name, numpy_array(py, &v, &[v.len()])?)?;
        }
        series.set_item(
            "scale_target_g",
            numpy_array(py, &s.scale_target_g, &[s.scale_target_g.len()])?,
        )?;
        d.set_item("series", series)?;
        let pos: Vec<f64> = rec
            .final_positions
            .iter()
            .flat_map(|p| p.iter().map(|&x| f64::from(x)))
            .collect();
        let np = py.import("numpy")?;
        let arr = numpy_array(py, &pos, &[rec.final_positions.len(), 3])?
            .call_method1("astype", (np.getattr("float32")?,))?;
        d.set_item("final_positions", arr)?;
        Ok(d)
    }

    /// The scale oracle's verdict on `traj` (rad): success iff the target bowl holds at least
    /// `threshold` x the demo's mass; its measurements (g) and, on failure, the failure times
    /// (s). The demonstration is rolled out once, on the first call. The GIL is released.
    fn judge(&self, py: Python<'_>, traj: PyRef<'_, PyTrajectory>) -> PyResult<PyVerdict> {
        let t = traj.inner.clone();
        let v = py.detach(|| -> PyResult<psps::Verdict> {
            let mut slot = self
                .kept
                .lock()
                .map_err(|_| PyRuntimeError::new_err("the oracle panicked in another thread"))?;
            if slot.is_none() {
                *slot = Some(KeptOracle(self.task.oracle().map_err(task_err)?));
            }
            let oracle = &mut slot.as_mut().expect("just set").0;
            oracle
                .judge(&query(&t, self.task.demo()))
                .map_err(|e| PyValueError::new_err(format!("judge: {e}")))
        })?;
        Ok(PyVerdict { inner: v })
    }

    /// The safety pre-check (`psps precheck --json`) of a trajectory (rad) or of the candidate
    /// for a delta (rad), as a dict: `safe`, each check's result, the violations with time and
    /// link. The GIL is released.
    fn precheck<'py>(
        &self,
        py: Python<'py>,
        traj_or_delta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let cand = match traj_or_delta.cast::<PyTrajectory>() {
            Ok(t) => t.get().inner.clone(),
            Err(_) => {
                let d: f64 = traj_or_delta.extract().map_err(|_| {
                    errors::bad_input(format!(
                        "precheck: expected a Trajectory or a delta (rad), got {}",
                        traj_or_delta
                            .repr()
                            .map(|r| r.to_string())
                            .unwrap_or_default()
                    ))
                })?;
                if !(d.is_finite() && d >= 0.0) {
                    return Err(errors::bad_input(format!(
                        "--delta: must be a finite number >= 0 (rad), got {d}"
                    )));
                }
                py.detach(|| self.task.candidate(d)).map_err(task_err)?
            }
        };
        let json = py.detach(|| -> PyResult<String> {
            let pc = self
                .task
                .prechecker(&psps_oracles::precheck::PrecheckLimits::default())
                .map_err(task_err)?;
            let r = pc
                .check(&cand)
                .map_err(|e| errors::bad_input(e.to_string()))?;
            Ok(r.to_json_string())
        })?;
        py.import("json")?.call_method1("loads", (json,))
    }

    fn __repr__(&self) -> String {
        format!(
            "RiceServing(scene={:?}, demo={} waypoints, threshold={}, seed={})",
            self.task.name(),
            self.task.demo().len(),
            self.task.threshold(),
            self.task.seed()
        )
    }
}

/// The paper's 2D world (800 x 500 px, a table, two bowls) judged by the geometric oracle:
/// success iff the spoon's path enters the rice, then the target bowl, without crossing the
/// table or a wall (units: px, s).
#[pyclass(name = "FeedingTwoD", module = "psps_bench", frozen)]
pub struct FeedingTwoD {
    pub task: Feeding2dTask,
}

#[pymethods]
impl FeedingTwoD {
    /// `scene`: a name in scenes/ or a scene file; `demo`: a demonstration file instead of the
    /// scene's; `demo_seed`: draw one from the scene's generator instead; `smoother`,
    /// `endpoint_weight`: how candidates are made.
    #[new]
    #[pyo3(signature = (scene = "feeding-2d", demo = None, demo_seed = None, smoother = "spline", endpoint_weight = psps::distance::DEFAULT_ENDPOINT_WEIGHT))]
    fn new(
        scene: &str,
        demo: Option<PathBuf>,
        demo_seed: Option<u64>,
        smoother: &str,
        endpoint_weight: f64,
    ) -> PyResult<Self> {
        let o = Overrides {
            demo,
            demo_seed,
            ..Overrides::default()
        };
        match load(scene, &o, factory(smoother, endpoint_weight)?)? {
            Task::Feeding2d(t) => Ok(Self { task: *t }),
            Task::RiceServing(t) => Err(errors::bad_input(format!(
                "--scene {scene}: FeedingTwoD needs a feeding-2d scene; {} is a `rice-serving` scene (field `kind`): use RiceServing",
                t.scene_file().display()
            ))),
        }
    }

    /// The demonstration (px).
    #[getter]
    fn demo(&self) -> PyTrajectory {
        PyTrajectory::new(self.task.demo().clone())
    }

    /// The scene's name (its file stem).
    #[getter]
    fn name(&self) -> String {
        self.task.name().to_string()
    }

    /// The scene file.
    #[getter]
    fn scene_file(&self) -> PathBuf {
        self.task.scene_file().to_path_buf()
    }

    /// The scene's first delta (px).
    #[getter]
    fn delta0(&self) -> f64 {
        feeding2d_delta0(&self.task)
    }

    /// The unit of the channels and of delta.
    #[getter]
    fn unit(&self) -> &'static str {
        "px"
    }

    /// The candidate the task makes for `delta` (px, >= 0).
    fn candidate(&self, delta: f64) -> PyResult<PyTrajectory> {
        self.task
            .candidate(delta)
            .map(PyTrajectory::new)
            .map_err(task_err)
    }

    /// The geometric oracle's verdict on `traj` (px), with its reason and failure times (s).
    fn judge(&self, traj: PyRef<'_, PyTrajectory>) -> PyResult<PyVerdict> {
        self.task
            .oracle()
            .judge(&query(&traj.inner, self.task.demo()))
            .map(|inner| PyVerdict { inner })
            .map_err(|e| PyValueError::new_err(format!("judge: {e}")))
    }

    fn __repr__(&self) -> String {
        format!(
            "FeedingTwoD(scene={:?}, demo={} waypoints)",
            self.task.name(),
            self.task.demo().len()
        )
    }
}
