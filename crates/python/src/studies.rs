//! Sweeps, the results store and the reproduction.

use std::path::PathBuf;

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PySequence, PyString, PyTuple};
use serde_json::Value;
use study::export::{self, Columns};
use study::grid::{Axis, Grid};
use study::reproduce::ReproduceError;
use study::sweep::{RunOptions, SweepSpec};

use crate::args;
use crate::convert::to_py;
use crate::gaits::Gait;
use crate::run::interruptible;
use crate::StoreError;

/// One axis: `(name, "START:STOP:STEP[,…]")`, `(name, (start, stop, step))` or
/// `(name, [values…])`.
fn axis(name: &str, spec: &Bound<'_, PyAny>) -> PyResult<Axis> {
    let bad = |e: &dyn std::fmt::Display| PyValueError::new_err(format!("invalid value for 'vary': {e}"));
    if let Ok(text) = spec.cast::<PyString>() {
        return format!("{name}={}", text.to_cow()?).parse().map_err(|e| bad(&e));
    }
    let param = args::param_name(name).map_err(|_| {
        let names: Vec<&str> = study::grid::ParamName::ALL.iter().map(|p| p.column()).collect();
        bad(&format!(
            "unknown parameter '{name}' (parameters: {})",
            names.join(", ")
        ))
    })?;
    if let Ok(t) = spec.cast::<PyTuple>() {
        if t.len() != 3 {
            return Err(bad(&format!(
                "'{name}': a tuple is (start, stop, step), got {} numbers",
                t.len()
            )));
        }
        let [a, b, c] = [0, 1, 2].map(|i| t.get_item(i).and_then(|v| args::float_arg(name, &v)));
        return Axis::range(param, a?, b?, c?).map_err(|e| bad(&e));
    }
    let seq = spec.cast::<PySequence>().map_err(|_| {
        bad(&format!(
            "'{name}': give \"START:STOP:STEP\", (start, stop, step) or a list of values"
        ))
    })?;
    let mut values = Vec::new();
    for i in 0..seq.len()? {
        let v = args::float_arg(name, &seq.get_item(i)?)?;
        if !v.is_finite() {
            return Err(bad(&format!("'{name}': {v} is not a finite number")));
        }
        values.push(v);
    }
    Ok(Axis::new(param, values))
}

/// Runs (or resumes) a sweep into `db`; returns the run's summary. Ctrl-C stops it between
/// point solves, every finished point stored (then `KeyboardInterrupt`).
#[pyfunction]
#[pyo3(signature = (vary, db, settings=None, knots=None, method="trapezoid", objective="slack", label="sweep", jobs=None, keep_seeds=false, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    vary: &Bound<'py, PyAny>,
    db: PathBuf,
    settings: Option<&Bound<'py, PyDict>>,
    knots: Option<&Bound<'py, PyAny>>,
    method: &str,
    objective: &str,
    label: &str,
    jobs: Option<&Bound<'py, PyAny>>,
    keep_seeds: bool,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut axes = Vec::new();
    let items: Vec<(String, Bound<'py, PyAny>)> = match vary.cast::<PyDict>() {
        Ok(d) => d
            .iter()
            .map(|(k, v)| Ok((k.extract::<String>()?, v)))
            .collect::<PyResult<_>>()?,
        Err(_) => vary
            .extract()
            .map_err(|_| PyValueError::new_err("'vary' must be a dict {name: range}"))?,
    };
    for (name, spec) in &items {
        axes.push(axis(name, spec)?);
    }
    let grid =
        Grid::new(axes).map_err(|e| PyValueError::new_err(format!("invalid value for 'vary': {e}")))?;
    let (params, targets) = args::settings(settings)?;
    let default_knots = gait::Transcription::default().knots.into_pyobject(py)?.into_any();
    let transcription = args::transcription(knots.unwrap_or(&default_knots), method, objective)?;
    let jobs = args::jobs(jobs)?;
    let mut spec = SweepSpec::new(label, grid);
    spec.params = params;
    spec.targets = targets;
    spec.transcription = transcription;
    let path = db.display().to_string();
    spec.validate().map_err(|e| args::sweep_error(&path, e))?;
    let summary = interruptible(py, progress, |cancel, shared| {
        let mut store = study::store::Store::open(&db).map_err(|e| args::store_error(&path, e))?;
        let options = RunOptions {
            keep_seeds,
            cancel: Some(cancel.clone()),
            ..RunOptions::default()
        };
        study::sweep::run_with(&mut store, &spec, jobs, shared, &options)
            .map_err(|e| args::sweep_error(&path, e))
    })?;
    to_py(py, &serde_json::to_value(&summary).unwrap_or(Value::Null))
}

/// Runs the paper's reproduction into `out` (figures, `REPORT.md`, the store); returns the
/// report's and figures' paths and the sweeps' summaries.
#[pyfunction]
#[pyo3(signature = (out, quick=false, jobs=None, progress=None))]
pub fn reproduce<'py>(
    py: Python<'py>,
    out: PathBuf,
    quick: bool,
    jobs: Option<&Bound<'py, PyAny>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let jobs = args::jobs(jobs)?;
    let path = out.display().to_string();
    let outcome = interruptible(py, progress, |cancel, shared| {
        study::reproduce::reproduce_with(&out, quick, jobs, shared, Some(cancel)).map_err(|e| match e {
            ReproduceError::Sweep(e) => args::sweep_error(&path, e),
            ReproduceError::Store(e) => args::store_error(&path, e),
            ReproduceError::Grid(e) => PyRuntimeError::new_err(e.to_string()),
            e @ (ReproduceError::Refine(study::refine::RefineError::Cancelled)
            | ReproduceError::Cancelled) => PyKeyboardInterrupt::new_err(e.to_string()),
            other => StoreError::new_err(format!("{path}: {other}")),
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("report", outcome.report)?;
    d.set_item("figures", outcome.figures)?;
    d.set_item(
        "runs",
        to_py(py, &serde_json::to_value(&outcome.runs).unwrap_or(Value::Null))?,
    )?;
    Ok(d.into_any())
}

/// The export's column names (`aaslip export --csv`), with the solve times if `times`.
#[pyfunction]
#[pyo3(signature = (times=false))]
pub fn export_header(times: bool) -> Vec<String> {
    export::header(Columns { times })
}

/// A results file, opened for reading only (it is never written).
#[pyclass(module = "aaslip._native", frozen)]
pub struct Store {
    path: String,
    store: std::sync::Mutex<study::store::Store>,
}

#[pymethods]
impl Store {
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        let name = path.display().to_string();
        if !path.exists() {
            return Err(StoreError::new_err(format!("{name}: no such results file")));
        }
        let store = study::store::Store::open_read_only(&path).map_err(|e| args::store_error(&name, e))?;
        Ok(Self {
            path: name,
            store: std::sync::Mutex::new(store),
        })
    }

    /// The file's path.
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }

    /// Every sweep: a list of dicts (id, label, points, finished, rounds, round_cap_hit,
    /// created, varied, fixed).
    fn sweeps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = {
            let mut guard = self.lock()?;
            let store: &mut study::store::Store = &mut guard;
            py.detach(move || store.sweeps())
                .map_err(|e| args::store_error(&self.path, e))?
        };
        let out = PyList::empty(py);
        for s in list {
            let d = PyDict::new(py);
            d.set_item("id", s.id)?;
            d.set_item("label", &s.def.label)?;
            d.set_item("points", s.def.grid.len())?;
            d.set_item("finished", s.finished)?;
            d.set_item("rounds", s.rounds)?;
            d.set_item("round_cap_hit", s.round_cap_hit)?;
            d.set_item("created", &s.created)?;
            let varied: Vec<&str> = s.def.grid.axes.iter().map(|a| a.name.column()).collect();
            d.set_item("varied", varied)?;
            let fixed = PyDict::new(py);
            for (k, v) in &s.def.fixed {
                fixed.set_item(k.column(), v)?;
            }
            d.set_item("fixed", fixed)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The finished points of sweep `sweep_id` as the export's columns: `(header, columns)`,
    /// each column a list of the export's text fields (exact numbers, empty when missing).
    #[pyo3(signature = (sweep_id, times=false))]
    fn export_columns(
        &self,
        py: Python<'_>,
        sweep_id: i64,
        times: bool,
    ) -> PyResult<(Vec<String>, Vec<Vec<String>>)> {
        let columns = Columns { times };
        let header = export::header(columns);
        let mut guard = self.lock()?;
        let store: &mut study::store::Store = &mut guard;
        let header_len = header.len();
        let cols = py
            .detach(move || -> Result<Vec<Vec<String>>, study::store::StoreError> {
                let info = store.sweep(sweep_id)?;
                let mut cols = vec![Vec::new(); header_len];
                store.for_each_point(sweep_id, false, |p| {
                    for (c, v) in cols.iter_mut().zip(export::row(&info, &p, columns)) {
                        c.push(v);
                    }
                    Ok(())
                })?;
                Ok(cols)
            })
            .map_err(|e| args::store_error(&self.path, e))?;
        Ok((header, cols))
    }

    /// The stored solution of `model` (`"aslip"` or `"aaslip"`) at grid point `index` of sweep
    /// `sweep_id`, or `None` if the point is not finished or kept no solution.
    fn gait(&self, py: Python<'_>, sweep_id: i64, index: usize, model: &str) -> PyResult<Option<Gait>> {
        let model = args::model_arg(model)?;
        let mut guard = self.lock()?;
        let store: &mut study::store::Store = &mut guard;
        let point = py
            .detach(move || {
                store.sweep(sweep_id)?;
                store.point(sweep_id, index)
            })
            .map_err(|e| args::store_error(&self.path, e))?;
        Ok(point.and_then(|p| {
            let outcome = if model == gait::Model::Aslip {
                p.aslip
            } else {
                p.aaslip
            };
            outcome.solution.map(|gait| Gait {
                gait,
                guess: None,
                interval: None,
            })
        }))
    }
}

impl Store {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, study::store::Store>> {
        self.store
            .lock()
            .map_err(|_| PyRuntimeError::new_err("a previous read of this store panicked"))
    }
}
