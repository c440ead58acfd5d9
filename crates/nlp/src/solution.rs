//! What a solve returns.

use serde::{Deserialize, Serialize};

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// Converged to a point satisfying the scaled and unscaled optimality tolerances.
    Optimal,
    /// Stopped at a point that meets the looser acceptable tolerances
    /// ([`crate::Options::acceptable_tol`] and its unscaled companions) because no step made
    /// progress from it (IPOPT's "solved to acceptable level").
    Acceptable,
    /// The restoration phase converged to a (local) minimizer of the constraint violation that
    /// is not feasible: the problem is locally infeasible.
    LocallyInfeasible,
    /// The restoration phase could not make progress.
    RestorationFailed,
    /// Stopped at the iteration limit.
    IterationLimit,
    /// Stopped at the wall-clock limit.
    TimeLimit,
    /// The iterates grew without bound (the problem may be unbounded).
    Diverging,
    /// A step could not be computed (linear algebra failed or evaluations kept failing).
    NumericalFailure,
    /// The problem's dimensions, structure or bounds are inconsistent.
    InvalidProblem,
}

impl Status {
    /// `true` only for [`Status::Optimal`].
    pub fn is_optimal(self) -> bool {
        matches!(self, Status::Optimal)
    }

    /// A short lowercase word for the status (`"optimal"`, `"infeasible"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Acceptable => "acceptable",
            Status::LocallyInfeasible => "infeasible",
            Status::RestorationFailed => "restoration_failed",
            Status::IterationLimit => "iteration_limit",
            Status::TimeLimit => "time_limit",
            Status::Diverging => "diverging",
            Status::NumericalFailure => "numerical_failure",
            Status::InvalidProblem => "invalid_problem",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Counters and timings of a solve.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Statistics {
    /// Iterations, restoration iterations included.
    pub iterations: usize,
    /// Of which in the restoration phase.
    pub restoration_iterations: usize,
    /// Objective evaluations.
    pub objective_evals: usize,
    /// Constraint evaluations.
    pub constraint_evals: usize,
    /// Gradient evaluations.
    pub gradient_evals: usize,
    /// Jacobian evaluations.
    pub jacobian_evals: usize,
    /// Hessian evaluations.
    pub hessian_evals: usize,
    /// KKT factorizations (inertia corrections included).
    pub factorizations: usize,
    /// Seconds spent in the problem's callbacks.
    pub eval_seconds: f64,
    /// Seconds spent assembling KKT matrices.
    pub assembly_seconds: f64,
    /// Seconds spent in numeric factorizations (and symbolic analysis).
    pub factor_seconds: f64,
    /// Seconds spent in triangular solves.
    pub solve_seconds: f64,
    /// Wall-clock seconds of the whole solve.
    pub total_seconds: f64,
    /// Final unscaled constraint violation (max norm, bounds included).
    pub primal_infeasibility: f64,
    /// Final unscaled dual infeasibility (max norm).
    pub dual_infeasibility: f64,
    /// Final unscaled complementarity (max norm, at `μ = 0`).
    pub complementarity: f64,
    /// Final barrier parameter.
    pub final_mu: f64,
    /// Evaluations that failed (a callback returned [`crate::EvalError`] or a non-finite
    /// value), each of which made the solver back off: a trial point of the line search
    /// refused, so that the step is shortened, or, where there is no step to shorten (the
    /// start, the derivatives after a step, the Hessian), the end of the solve or the
    /// restoration phase.
    #[serde(default)]
    pub eval_error_backoffs: usize,
}

/// The result of a solve: the final point, its multipliers and how the solve ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// Final primal point (`n`).
    pub x: Vec<f64>,
    /// Objective at `x` (unscaled).
    pub objective: f64,
    /// Constraint values at `x` (`m`).
    pub g: Vec<f64>,
    /// Constraint multipliers (`m`), in the sign convention `∇f + Jᵀλ − z_L + z_U = 0`.
    pub lambda: Vec<f64>,
    /// Multipliers of the lower variable bounds (`n`, ≥ 0).
    pub z_lower: Vec<f64>,
    /// Multipliers of the upper variable bounds (`n`, ≥ 0).
    pub z_upper: Vec<f64>,
    /// Counters and timings.
    pub stats: Statistics,
}

/// A starting point taken from an earlier solution of a neighbouring problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WarmStart {
    /// Primal point (`n`).
    pub x: Vec<f64>,
    /// Constraint multipliers (`m`).
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers (`n`).
    pub z_lower: Vec<f64>,
    /// Upper-bound multipliers (`n`).
    pub z_upper: Vec<f64>,
    /// Barrier parameter to start from (`None`: derived from the complementarity).
    pub mu: Option<f64>,
}

impl WarmStart {
    /// The warm start that continues from `solution`.
    pub fn from_solution(solution: &Solution) -> Self {
        Self {
            x: solution.x.clone(),
            lambda: solution.lambda.clone(),
            z_lower: solution.z_lower.clone(),
            z_upper: solution.z_upper.clone(),
            mu: None,
        }
    }
}
