//! Keyword arguments to library settings, with the library's own validation, and library errors
//! to Python exceptions.

use gait::{GaitError, GaitTargets, Method, Model, ModelParams, Objective, Transcription};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt};
use study::grid::ParamName;
use study::store::StoreError as LibStoreError;
use study::sweep::SweepError;

use crate::StoreError;

/// `ValueError: invalid value 'V' for 'NAME': WHY, allowed: RANGE`, the CLI's message with the
/// keyword argument's name for the flag.
pub fn bad_value(name: &str, value: impl std::fmt::Display, why: &str, allowed: &str) -> PyErr {
    PyValueError::new_err(format!(
        "invalid value '{value}' for '{name}': {why}, allowed: {allowed}"
    ))
}

/// A library error as a Python exception: bad input is a `ValueError` naming the argument.
pub fn gait_error(e: GaitError) -> PyErr {
    match e {
        GaitError::InvalidParameter { name, value, allowed } => {
            bad_value(name, value, "out of range", allowed)
        }
        GaitError::WarmStartMismatch { .. } => {
            PyValueError::new_err(format!("invalid value for 'warm': {e}"))
        }
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A store error as `aaslip.StoreError` (an `OSError`), naming the file.
pub fn store_error(path: &str, e: LibStoreError) -> PyErr {
    match e {
        LibStoreError::NoSuchSweep(id) => bad_value(
            "sweep_id",
            id,
            &format!("{path} has no sweep {id}"),
            "an id listed by Store.sweeps()",
        ),
        other => StoreError::new_err(format!("{path}: {other}")),
    }
}

/// A sweep error: bad grid values are `ValueError`s naming `vary`, a cancel `KeyboardInterrupt`.
pub fn sweep_error(path: &str, e: SweepError) -> PyErr {
    match e {
        SweepError::Store(e) => store_error(path, e),
        SweepError::Gait { at, source } if at != "the transcription" && !at.is_empty() => {
            PyValueError::new_err(format!("invalid value for 'vary' at {at}: {source}"))
        }
        SweepError::Gait { source, .. } => gait_error(source),
        SweepError::Threads { .. } | SweepError::Poisoned(_) => PyOSError::new_err(e.to_string()),
        SweepError::Json(_) => StoreError::new_err(format!("{path}: {e}")),
        SweepError::Interrupted | SweepError::Cancelled => PyKeyboardInterrupt::new_err(e.to_string()),
    }
}

/// A float argument: any real number; `-0` becomes `0` (the same setting, as in the CLI).
pub fn float_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    if value.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "'{name}' must be a number, not bool"
        )));
    }
    value
        .extract::<f64>()
        .map(|v| v + 0.0)
        .map_err(|_| PyTypeError::new_err(format!("'{name}' must be a number")))
}

/// An integer argument in `[lo, hi]`, with the CLI's wording of the range.
pub fn int_arg(name: &str, value: &Bound<'_, PyAny>, lo: usize, hi: usize) -> PyResult<usize> {
    let allowed = format!("an integer in [{lo}, {hi}]");
    if value.is_instance_of::<PyBool>() || !value.is_instance_of::<PyInt>() {
        return Err(PyTypeError::new_err(format!(
            "'{name}' must be an integer ({allowed})"
        )));
    }
    match value.extract::<i64>() {
        Ok(n) if n >= 0 && (lo..=hi).contains(&(n as usize)) => Ok(n as usize),
        Ok(n) => Err(bad_value(name, n, "out of range", &allowed)),
        // Beyond i64: too large (or too small) for any count.
        Err(_) => Err(bad_value(name, value, "too large", &allowed)),
    }
}

/// `"aaslip"` or `"aslip"`.
pub fn model_arg(value: &str) -> PyResult<Model> {
    match value.to_ascii_lowercase().as_str() {
        "aaslip" => Ok(Model::Aaslip),
        "aslip" => Ok(Model::Aslip),
        _ => Err(bad_value("model", value, "unknown model", "aaslip, aslip")),
    }
}

/// The transcription from `knots`, `method` and `objective`, validated.
pub fn transcription(knots: &Bound<'_, PyAny>, method: &str, objective: &str) -> PyResult<Transcription> {
    let knots = int_arg("knots", knots, 3, gait::MAX_KNOTS)?;
    let method = match method.to_ascii_lowercase().replace('_', "-").as_str() {
        "trapezoid" => Method::Trapezoid,
        "hermite-simpson" => Method::HermiteSimpson,
        _ => {
            return Err(bad_value(
                "method",
                method,
                "unknown method",
                "trapezoid, hermite-simpson",
            ))
        }
    };
    let objective = match objective.to_ascii_lowercase().as_str() {
        "slack" => Objective::Slack,
        "smooth" => Objective::Smooth,
        _ => {
            return Err(bad_value(
                "objective",
                objective,
                "unknown objective",
                "slack, smooth",
            ))
        }
    };
    let t = Transcription {
        knots,
        method,
        objective,
        ..Transcription::default()
    };
    t.validate().map_err(gait_error)?;
    Ok(t)
}

/// The coarse mesh of the mesh continuation, as the CLI's `--coarse-knots` / `--no-continuation`.
pub fn continuation(
    knots: usize,
    coarse_knots: Option<&Bound<'_, PyAny>>,
    no_continuation: bool,
) -> PyResult<Option<usize>> {
    match (coarse_knots, no_continuation) {
        (Some(_), true) => Err(PyValueError::new_err(
            "'coarse_knots' and 'no_continuation=True' cannot be given together",
        )),
        (Some(c), false) => Ok(Some(int_arg("coarse_knots", c, 3, gait::MAX_KNOTS)?)),
        (None, true) => Ok(None),
        (None, false) => Ok(gait::default_coarse_knots(knots)),
    }
}

/// Model parameters and targets: the nominal ones with the entries of `settings` (keyword names
/// = the CLI flags with underscores) set, each validated by the library.
pub fn settings(settings: Option<&Bound<'_, PyDict>>) -> PyResult<(ModelParams, GaitTargets)> {
    let mut params = ModelParams::default();
    let mut targets = GaitTargets::default();
    if let Some(d) = settings {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let name = param_name(&key)?;
            study::sweep::set_param(&mut params, &mut targets, name, float_arg(&key, &v)?);
        }
    }
    params.validate().map_err(gait_error)?;
    targets.validate().map_err(gait_error)?;
    Ok((params, targets))
}

/// A parameter's name (`apex_height`, …, or its flag spelling `apex-height`).
pub fn param_name(key: &str) -> PyResult<ParamName> {
    ParamName::from_flag(key).ok_or_else(|| {
        let names: Vec<&str> = ParamName::ALL.iter().map(|p| p.column()).collect();
        PyTypeError::new_err(format!(
            "unexpected keyword argument '{key}' (parameters: {})",
            names.join(", ")
        ))
    })
}

/// Solver options: the library's defaults, with the log on standard error if asked.
pub fn options(solver_log: bool) -> nlp::Options {
    let mut o = gait::default_solver_options();
    o.print_log = solver_log;
    o
}

/// Worker threads: `jobs`, or all cores.
pub fn jobs(value: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    match value {
        Some(v) => int_arg("jobs", v, 1, study::sweep::MAX_JOBS),
        None => Ok(std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, study::sweep::MAX_JOBS)),
    }
}
