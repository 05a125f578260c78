//! `psps_bench.Trajectory`: a `psps::Trajectory` (waypoint times in s, named channels in rad or
//! px), to and from numpy arrays and the CLI's CSV and JSON files.

use std::path::PathBuf;

use pyo3::buffer::PyBuffer;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict, PyType};

use psps::{Cost, FdRoughness, SplineRoughness, Trajectory};

use crate::errors;

/// A trajectory: n waypoints of d named channels at strictly increasing times.
///
/// Times are in seconds; values in the channels' unit (rad for rice-serving's joints, px for
/// feeding-2d's x, y). Immutable: build a new one to change it. Files use the CLI's formats:
/// CSV `t,<name>,...` with one row per waypoint, or JSON `{"names", "times", "channels"}`.
#[pyclass(name = "Trajectory", module = "psps_bench", frozen)]
#[derive(Clone)]
pub struct PyTrajectory {
    pub inner: Trajectory,
}

impl PyTrajectory {
    pub fn new(inner: Trajectory) -> Self {
        Self { inner }
    }
}

/// `obj` as a C-contiguous float64 array: its values (row-major) and shape.
fn f64_array(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let arr = np.call_method("ascontiguousarray", (obj,), Some(&kwargs))?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    let buf = PyBuffer::<f64>::get(&arr)?;
    Ok((buf.to_vec(py)?, shape))
}

/// A new writable float64 numpy array holding `values` (row-major) with `shape`.
pub fn numpy_array<'py>(
    py: Python<'py>,
    values: &[f64],
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_ne_bytes()).collect();
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let flat = np.call_method("frombuffer", (PyByteArray::new(py, &bytes),), Some(&kwargs))?;
    flat.call_method1("reshape", (shape.to_vec(),))
}

#[pymethods]
impl PyTrajectory {
    /// Builds a trajectory from numpy data: `times` (n,) in s, strictly increasing; `names`, d
    /// channel names; `q` (n, d), one row per waypoint (rad or px). Raises ValueError naming what
    /// is wrong (a shape, a non-finite value with its row, a time that does not increase).
    #[classmethod]
    #[pyo3(signature = (times, names, q))]
    fn from_numpy(
        _cls: &Bound<'_, PyType>,
        times: &Bound<'_, PyAny>,
        names: Vec<String>,
        q: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (t, tshape) = f64_array(times)?;
        if tshape.len() != 1 {
            return Err(PyValueError::new_err(format!(
                "times: expected a 1-D array of n times (s), got shape {tshape:?}"
            )));
        }
        let (v, qshape) = f64_array(q)?;
        let (n, d) = match qshape[..] {
            [n, d] => (n, d),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "q: expected a 2-D array (n waypoints, d channels), got shape {qshape:?}"
                )))
            }
        };
        if n != t.len() || d != names.len() {
            return Err(PyValueError::new_err(format!(
                "q: shape ({n}, {d}) does not match {} times and {} names",
                t.len(),
                names.len()
            )));
        }
        let channels: Vec<Vec<f64>> = (0..d)
            .map(|j| (0..n).map(|i| v[i * d + j]).collect())
            .collect();
        Trajectory::from_columns(t, names, channels, "<numpy>")
            .map(Self::new)
            .map_err(errors::trajectory)
    }

    /// `(times, names, q)`: times (n,) in s, the d channel names, q (n, d) in rad or px; new
    /// arrays (writable copies).
    fn to_numpy<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Vec<String>, Bound<'py, PyAny>)> {
        Ok((self.times(py)?, self.names(), self.q(py)?))
    }

    /// Waypoint times (s), a new (n,) array.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        numpy_array(py, self.inner.times(), &[self.inner.len()])
    }

    /// Channel names (joint names, or `x`, `y`).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().to_vec()
    }

    /// Values, a new (n, d) array, one row per waypoint (rad or px).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (n, d) = (self.inner.len(), self.inner.dim());
        let rows: Vec<f64> = (0..n)
            .flat_map(|i| self.inner.channels().iter().map(move |c| c[i]))
            .collect();
        numpy_array(py, &rows, &[n, d])
    }

    /// Number of channels d.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// Last time minus first time (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// A stable 64-bit FNV-1a hash of times, names and values (bit patterns), 16 hex digits: the
    /// candidate id of verdict records and `learned_hash` of summary.json.
    #[getter]
    fn content_hash(&self) -> String {
        self.inner.content_hash()
    }

    /// Spline roughness: the integral of the squared second derivative of the natural cubic
    /// spline through the waypoints, summed over channels (unit²/s³).
    #[getter]
    fn roughness(&self) -> f64 {
        SplineRoughness.cost(&self.inner)
    }

    /// Finite-difference roughness: the sum of squared second divided differences (unit²/s⁴; the
    /// paper's reported number, `demo_cost` / `learned_cost` in summary.json).
    #[getter]
    fn fd_roughness(&self) -> f64 {
        FdRoughness.cost(&self.inner)
    }

    /// Reads a trajectory file in the CLI's formats: JSON if the name ends in `.json`, else CSV.
    /// Raises ValueError naming the file, line and column of what is wrong.
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Self> {
        Trajectory::read(&path)
            .map(Self::new)
            .map_err(errors::trajectory)
    }

    /// Parses CSV text (`t,<names>` header, one row per waypoint); `source` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>"))]
    fn from_csv(text: &str, source: &str) -> PyResult<Self> {
        Trajectory::from_csv_reader(text.as_bytes(), source)
            .map(Self::new)
            .map_err(errors::trajectory)
    }

    /// Parses the JSON form `{"names": [...], "times": [...], "channels": [[...], ...]}`.
    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>"))]
    fn from_json(text: &str, source: &str) -> PyResult<Self> {
        Trajectory::from_json_str(text, source)
            .map(Self::new)
            .map_err(errors::trajectory)
    }

    /// The CSV text the CLI writes (shortest round-trip decimals: reading it back gives the same
    /// bits).
    fn to_csv(&self) -> String {
        let mut out = Vec::new();
        self.inner
            .write_csv_to(&mut out)
            .expect("writing to memory cannot fail");
        String::from_utf8(out).expect("the CSV is UTF-8")
    }

    /// The JSON text (see `from_json`).
    fn to_json(&self) -> String {
        self.inner.to_json_string()
    }

    /// Writes the trajectory to `path`: JSON if the name ends in `.json`, else CSV (the formats
    /// `read` and the CLI's `--demo` take).
    fn write(&self, path: PathBuf) -> PyResult<()> {
        let r = if path.extension().is_some_and(|e| e == "json") {
            std::fs::write(&path, self.inner.to_json_string()).map_err(anyhow::Error::from)
        } else {
            self.inner.write_csv(&path).map_err(anyhow::Error::from)
        };
        r.map_err(|e| errors::to_py(psps_bench::exit::write_failed("path", &path, e)))
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyTrajectory>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __hash__(&self) -> u64 {
        u64::from_str_radix(&self.inner.content_hash(), 16).unwrap_or(0)
    }

    fn __repr__(&self) -> String {
        let names = self.inner.names();
        let shown = if names.len() > 4 {
            format!("{}, ... ({} channels)", names[..3].join(", "), names.len())
        } else {
            names.join(", ")
        };
        format!(
            "Trajectory(n={}, channels=[{}], t=[{}, {}] s, hash={})",
            self.inner.len(),
            shown,
            self.inner.times()[0],
            self.inner.times()[self.inner.len() - 1],
            self.inner.content_hash()
        )
    }
}
