//! What a solve returns.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// How a solve ended.
///
/// Written and read (serde, [`Display`](std::fmt::Display), [`FromStr`](std::str::FromStr)) as
/// the lowercase words of [`Status::as_str`]: `"optimal"`, `"acceptable"`, `"infeasible"`, ….
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
    /// Every status, in declaration order.
    pub const ALL: [Status; 9] = [
        Status::Optimal,
        Status::Acceptable,
        Status::LocallyInfeasible,
        Status::RestorationFailed,
        Status::IterationLimit,
        Status::TimeLimit,
        Status::Diverging,
        Status::NumericalFailure,
        Status::InvalidProblem,
    ];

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

/// A word that is not the name of any [`Status`] (it holds the word).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownStatus(pub String);

impl std::fmt::Display for UnknownStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "unknown solver status {:?} (known:", self.0)?;
        for s in Status::ALL {
            write!(f, " {s}")?;
        }
        f.write_str(")")
    }
}

impl std::error::Error for UnknownStatus {}

impl std::str::FromStr for Status {
    type Err = UnknownStatus;

    /// The status whose [`Status::as_str`] is `word`.
    fn from_str(word: &str) -> Result<Self, Self::Err> {
        Status::ALL
            .into_iter()
            .find(|s| s.as_str() == word)
            .ok_or_else(|| UnknownStatus(word.to_owned()))
    }
}

impl Serialize for Status {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Status {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let word = String::deserialize(d)?;
        word.parse().map_err(serde::de::Error::custom)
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
    /// Evaluations that failed: a callback returned [`crate::EvalError`] or a value that is
    /// not finite (each callback group counts once: `f` with `g`, `∇f` with the Jacobian, the
    /// Hessian), in the iterations and in the restoration phase (not the final evaluations
    /// that choose the reported point). Each made the solver back off: a trial
    /// point of the line search (or a second-order correction) refused, so that the step is
    /// shortened, or, where there is no step to shorten (the start, the derivatives after a
    /// step, the Hessian, the point restoration returns), a restoration phase or the end of
    /// the solve (or of the restoration phase). With `print_log` the log gives each one's
    /// reason on a line of its own.
    #[serde(default)]
    pub failed_evaluations: usize,
    /// Factorizations (of those in `factorizations`) that the sparse solver's fixed-order
    /// kernel could not do because it met a zero pivot, and that its pivoting fallback did
    /// ([`LinearSolverKind::SparseLdltPivoting`](crate::LinearSolverKind::SparseLdltPivoting)); always 0 with the dense solver, which pivots
    /// anyway. The log's `piv` column counts them per iteration.
    #[serde(default)]
    pub pivoting_factorizations: usize,
    /// Least-squares estimates of the constraint multipliers that were dropped (`λ = 0`
    /// instead), as IPOPT drops them: the matrix `[I Jᵀ; J 0]` did not have the inertia
    /// `(n + m_ineq, m, 0)` (`J` rank-deficient) or its solve failed, or the estimate was larger
    /// than `Options::constr_mult_init_max`.
    #[serde(default)]
    pub multiplier_estimates_dropped: usize,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_has_every_status_once_in_declaration_order() {
        // No wildcard: a new variant does not compile until it gets its place here, which is
        // its place in `Status::ALL`.
        let place = |s: Status| match s {
            Status::Optimal => 0,
            Status::Acceptable => 1,
            Status::LocallyInfeasible => 2,
            Status::RestorationFailed => 3,
            Status::IterationLimit => 4,
            Status::TimeLimit => 5,
            Status::Diverging => 6,
            Status::NumericalFailure => 7,
            Status::InvalidProblem => 8,
        };
        for (i, &s) in Status::ALL.iter().enumerate() {
            assert_eq!(place(s), i, "{s:?}");
            assert_eq!(s as usize, i, "{s:?} out of declaration order");
        }
        assert_eq!(Status::ALL.len(), place(Status::InvalidProblem) + 1);
        let mut words: Vec<&str> = Status::ALL.iter().map(|s| s.as_str()).collect();
        words.sort_unstable();
        words.dedup();
        assert_eq!(words.len(), Status::ALL.len(), "two statuses share a word");
    }

    #[test]
    fn every_status_round_trips_through_its_word() {
        for s in Status::ALL {
            let json = serde_json::to_string(&s).unwrap();
            assert_eq!(json, format!("\"{}\"", s.as_str()));
            assert_eq!(serde_json::from_str::<Status>(&json).unwrap(), s);
            assert_eq!(s.as_str().parse::<Status>(), Ok(s));
            assert_eq!(s.to_string().parse::<Status>(), Ok(s));
        }
        assert_eq!(Status::LocallyInfeasible.as_str(), "infeasible");
    }

    #[test]
    fn unknown_words_are_refused_by_name() {
        let e = "Optimal".parse::<Status>().unwrap_err();
        assert_eq!(e, UnknownStatus("Optimal".into()));
        assert!(
            e.to_string().starts_with("unknown solver status \"Optimal\""),
            "{e}"
        );
        assert!(e.to_string().contains(" optimal "), "{e}");
        let e = serde_json::from_str::<Status>("\"converged\"").unwrap_err();
        assert!(e.to_string().contains("\"converged\""), "{e}");
        assert!(serde_json::from_str::<Status>("3").is_err());
    }
}
