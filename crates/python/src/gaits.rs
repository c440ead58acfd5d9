//! Gaits, the reusable gait solver and the ankle utility.

use std::sync::Mutex;
use std::time::Instant;

use gait::{GaitSolver, Guess, SolvedGait, UtilityResult, UtilitySolver};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{json, Value};

use crate::args;
use crate::convert::to_py;

/// The knot fields, in the order of the CLI's CSV columns.
pub const KNOT_FIELDS: [&str; 11] = [
    "t",
    "x",
    "y",
    "vx",
    "vy",
    "r0",
    "r0_dot",
    "r0_ddot",
    "tau",
    "leg_force",
    "cop",
];

/// One solved gait (converged or not: `status` says).
#[pyclass(module = "aaslip._native", frozen)]
pub struct Gait {
    pub(crate) gait: SolvedGait,
    pub(crate) guess: Option<Guess>,
    /// Unix seconds at the start and end of the call that computed it, measured with the GIL
    /// released (`None` for gaits read from a store or taken from a utility).
    pub(crate) interval: Option<(f64, f64)>,
}

/// Seconds since the Unix epoch (comparable across threads).
fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl Gait {
    /// The gait as the CLI's JSON object: without the raw optimizer point, with its `family`
    /// and, if a cold guess started it, that `guess`.
    pub fn json(&self) -> Value {
        study::gait_json::gait_json(&self.gait, self.guess)
    }
}

#[pymethods]
impl Gait {
    /// `"aaslip"` or `"aslip"`.
    #[getter]
    fn model(&self) -> &'static str {
        self.gait.model.as_str()
    }
    /// How the solve ended: `"optimal"`, `"acceptable"`, `"max-iter"`, ….
    #[getter]
    fn status(&self) -> String {
        self.gait.status.to_string()
    }
    /// Whether the solver reached its requested tolerances.
    #[getter]
    fn converged(&self) -> bool {
        self.gait.is_optimal()
    }
    /// Cost of transport.
    #[getter]
    fn cot(&self) -> f64 {
        self.gait.cot
    }
    /// Energy of one step.
    #[getter]
    fn energy(&self) -> f64 {
        self.gait.energy
    }
    /// Distance travelled in one step.
    #[getter]
    fn distance(&self) -> f64 {
        self.gait.distance
    }
    /// Stance time.
    #[getter]
    fn stance_time(&self) -> f64 {
        self.gait.stance_time
    }
    /// Flight time (apex to touchdown plus liftoff to apex).
    #[getter]
    fn flight_time(&self) -> f64 {
        self.gait.flight_time()
    }
    /// The gait family: `"grounded"`, `"liftoff-at-apex"`, `"touchdown-at-apex"` or `"aerial"`.
    #[getter]
    fn family(&self) -> &'static str {
        self.gait.family().as_str()
    }
    /// Interior-point iterations.
    #[getter]
    fn iterations(&self) -> usize {
        self.gait.iterations
    }
    /// Wall-clock seconds of the solve.
    #[getter]
    fn solve_seconds(&self) -> f64 {
        self.gait.solve_seconds
    }
    /// Largest constraint violation at the returned point.
    #[getter]
    fn max_constraint_violation(&self) -> f64 {
        self.gait.max_constraint_violation
    }
    /// Apex height target.
    #[getter]
    fn apex_height(&self) -> f64 {
        self.gait.apex_height
    }
    /// Apex velocity target.
    #[getter]
    fn apex_velocity(&self) -> f64 {
        self.gait.apex_velocity
    }
    /// Cost weight.
    #[getter]
    fn alpha(&self) -> f64 {
        self.gait.alpha
    }
    /// Number of knots.
    #[getter]
    fn knot_count(&self) -> usize {
        self.gait.knots.len()
    }
    /// The cold guess that started the solve, if one did.
    #[getter]
    fn guess(&self) -> Option<String> {
        self.guess.map(|g| g.to_string())
    }
    /// `(start, end)` of the solve call in Unix seconds, measured while the GIL was released
    /// (`None` for gaits not returned by a solve).
    #[getter]
    fn solve_interval(&self) -> Option<(f64, f64)> {
        self.interval
    }
    /// The simulation check as a dict, or `None` if the simulation failed.
    #[getter]
    fn verification<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(self.gait.verification).unwrap_or(Value::Null);
        to_py(py, &v)
    }
    /// Every knot field as a list of floats, keyed by field name.
    fn knot_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let k = &self.gait.knots;
        let cols: [Vec<f64>; 11] = [
            k.iter().map(|k| k.t).collect(),
            k.iter().map(|k| k.x).collect(),
            k.iter().map(|k| k.y).collect(),
            k.iter().map(|k| k.vx).collect(),
            k.iter().map(|k| k.vy).collect(),
            k.iter().map(|k| k.r0).collect(),
            k.iter().map(|k| k.r0_dot).collect(),
            k.iter().map(|k| k.r0_ddot).collect(),
            k.iter().map(|k| k.tau).collect(),
            k.iter().map(|k| k.leg_force).collect(),
            k.iter().map(|k| k.cop).collect(),
        ];
        for (name, col) in KNOT_FIELDS.iter().zip(cols) {
            d.set_item(name, col)?;
        }
        Ok(d)
    }
    /// The gait as a dict (the CLI's JSON object without the settings block).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json())
    }
    /// The gait as JSON text (the CLI's JSON object without the settings block).
    #[pyo3(signature = (indent=None))]
    fn to_json(&self, indent: Option<usize>) -> String {
        let v = self.json();
        match indent {
            Some(_) => serde_json::to_string_pretty(&v).unwrap_or_default(),
            None => v.to_string(),
        }
    }
}

/// Solves gaits of one model and mesh, keeping the problem's structure between solves.
#[pyclass(module = "aaslip._native", frozen)]
pub struct Solver {
    solver: Mutex<GaitSolver>,
}

#[pymethods]
impl Solver {
    #[new]
    #[pyo3(signature = (model, knots, method, objective, coarse_knots=None, no_continuation=false, solver_log=false))]
    fn new(
        model: &str,
        knots: &Bound<'_, PyAny>,
        method: &str,
        objective: &str,
        coarse_knots: Option<&Bound<'_, PyAny>>,
        no_continuation: bool,
        solver_log: bool,
    ) -> PyResult<Self> {
        let model = args::model_arg(model)?;
        let tr = args::transcription(knots, method, objective)?;
        let coarse = args::continuation(tr.knots, coarse_knots, no_continuation)?;
        let mut solver = GaitSolver::new(model, &tr, args::options(solver_log)).map_err(args::gait_error)?;
        if coarse != gait::default_coarse_knots(tr.knots) {
            solver.set_continuation(coarse).map_err(args::gait_error)?;
        }
        Ok(Self {
            solver: Mutex::new(solver),
        })
    }

    /// Solve one gait (the GIL is released meanwhile). `settings`: parameters and targets by
    /// name; `warm`: a gait to start from; `all_guesses`: every distinct cold guess, the best
    /// kept (as `aaslip solve --all-guesses`).
    #[pyo3(signature = (settings=None, warm=None, all_guesses=false))]
    fn solve(
        &self,
        py: Python<'_>,
        settings: Option<&Bound<'_, PyDict>>,
        warm: Option<&Bound<'_, Gait>>,
        all_guesses: bool,
    ) -> PyResult<Gait> {
        let (params, targets) = args::settings(settings)?;
        let warm = warm.map(|w| w.get());
        py.detach(|| {
            let start = unix_now();
            let mut solver = self
                .solver
                .lock()
                .map_err(|_| PyRuntimeError::new_err("a previous solve of this solver panicked"))?;
            if let Some(from) = warm {
                let g = solver
                    .solve_warm(&params, &targets, &from.gait)
                    .map_err(args::gait_error)?;
                return Ok(Gait {
                    gait: g,
                    guess: None,
                    interval: Some((start, unix_now())),
                });
            }
            let guesses = if all_guesses {
                Guess::distinct(&params, &targets)
            } else {
                vec![Guess::Standard]
            };
            let mut tried = Vec::with_capacity(guesses.len());
            for guess in guesses {
                let g = solver
                    .solve_from_guess(&params, &targets, guess)
                    .map_err(args::gait_error)?;
                tried.push((guess, g));
            }
            let best = gait::best_converged(tried.iter().map(|(_, g)| g)).unwrap_or(0);
            if best >= tried.len() {
                return Err(PyRuntimeError::new_err("no guess to solve from"));
            }
            let (guess, g) = tried.swap_remove(best);
            Ok(Gait {
                gait: g,
                guess: Some(guess),
                interval: Some((start, unix_now())),
            })
        })
    }

    /// `"aaslip"` or `"aslip"`.
    #[getter]
    fn model(&self) -> PyResult<&'static str> {
        Ok(self.lock()?.model().as_str())
    }
    /// Number of knots.
    #[getter]
    fn knots(&self) -> PyResult<usize> {
        Ok(self.lock()?.transcription().knots)
    }
    /// The coarse mesh of the mesh continuation (`None`: none).
    #[getter]
    fn coarse_knots(&self) -> PyResult<Option<usize>> {
        Ok(self.lock()?.continuation())
    }
    /// `"trapezoid"` or `"hermite-simpson"`.
    #[getter]
    fn method(&self) -> PyResult<&'static str> {
        Ok(self.lock()?.transcription().method.as_str())
    }
    /// `"slack"` or `"smooth"`.
    #[getter]
    fn objective(&self) -> PyResult<&'static str> {
        Ok(self.lock()?.transcription().objective.as_str())
    }
}

impl Solver {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, GaitSolver>> {
        self.solver
            .lock()
            .map_err(|_| PyRuntimeError::new_err("a previous solve of this solver panicked"))
    }
}

/// The ASLIP and AASLIP optima of one gait and the ankle utility.
#[pyclass(module = "aaslip._native", frozen)]
pub struct Utility {
    result: UtilityResult,
}

#[pymethods]
impl Utility {
    /// Percent decrease of the CoT with the ankle (`None` if either model did not converge).
    #[getter]
    fn utility_percent(&self) -> Option<f64> {
        self.result.utility_percent
    }
    /// The kept ASLIP gait.
    #[getter]
    fn aslip(&self) -> Gait {
        Gait {
            gait: self.result.aslip.clone(),
            guess: self.result.aslip_guess,
            interval: None,
        }
    }
    /// The kept AASLIP gait.
    #[getter]
    fn aaslip(&self) -> Gait {
        Gait {
            gait: self.result.aaslip.clone(),
            guess: self.result.aaslip_guess,
            interval: None,
        }
    }
    /// Whether both models converged.
    #[getter]
    fn converged(&self) -> bool {
        self.result.is_optimal()
    }
    /// Every solve of both models, as dicts (model, start, guess, family, status, cot, …).
    #[getter]
    fn attempts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(
            py,
            &serde_json::to_value(&self.result.all_attempts).unwrap_or(Value::Null),
        )
    }
    /// The result as the CLI's `aaslip utility --json` object, without the settings block.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json())
    }
    /// The same as JSON text.
    fn to_json(&self) -> String {
        self.json().to_string()
    }
}

impl Utility {
    fn json(&self) -> Value {
        study::gait_json::utility_json(&self.result)
    }
}

/// The ankle utility of one gait (the GIL is released meanwhile).
#[pyfunction]
#[pyo3(signature = (settings, knots, method, objective, coarse_knots=None, no_continuation=false, solver_log=false))]
#[allow(clippy::too_many_arguments)]
pub fn utility(
    py: Python<'_>,
    settings: Option<&Bound<'_, PyDict>>,
    knots: &Bound<'_, PyAny>,
    method: &str,
    objective: &str,
    coarse_knots: Option<&Bound<'_, PyAny>>,
    no_continuation: bool,
    solver_log: bool,
) -> PyResult<Utility> {
    let (params, targets) = args::settings(settings)?;
    let tr = args::transcription(knots, method, objective)?;
    let coarse = args::continuation(tr.knots, coarse_knots, no_continuation)?;
    let options = args::options(solver_log);
    py.detach(|| {
        let mut solver = UtilitySolver::new(&tr, options).map_err(args::gait_error)?;
        if coarse != gait::default_coarse_knots(tr.knots) {
            solver.set_continuation(coarse).map_err(args::gait_error)?;
        }
        let result = solver
            .compute(&params, &targets, None)
            .map_err(args::gait_error)?;
        Ok(Utility { result })
    })
}

/// The nominal settings: every parameter, target and transcription default, by keyword name.
#[pyfunction]
pub fn defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    let v = json!({
        "params": gait::ModelParams::default(),
        "targets": gait::GaitTargets::default(),
        "transcription": gait::Transcription::default(),
    });
    to_py(py, &v)
}

/// For the overhead benchmark: `repeats` solves of `solver`'s gait at `settings`, timed in Rust
/// around each library call (GIL released); returns each solve's wall seconds.
#[pyfunction]
#[pyo3(signature = (solver, repeats, settings=None))]
pub fn time_rust_solves(
    py: Python<'_>,
    solver: &Bound<'_, Solver>,
    repeats: usize,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<f64>> {
    let (params, targets) = args::settings(settings)?;
    let solver = solver.get();
    py.detach(|| {
        let mut s = solver.lock()?;
        let mut times = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let clock = Instant::now();
            let g = s.solve(&params, &targets).map_err(args::gait_error)?;
            times.push(clock.elapsed().as_secs_f64());
            std::hint::black_box(g);
        }
        Ok(times)
    })
}
