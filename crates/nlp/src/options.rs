//! Solver settings.

use serde::{Deserialize, Serialize};

use crate::Limits;

/// How the barrier parameter `μ` is driven to zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum MuStrategy {
    /// Fiacco–McCormick: solve each barrier problem to a tolerance, then decrease `μ`
    /// superlinearly (IPOPT's default).
    #[default]
    Monotone,
    /// Choose `μ` at every iteration by Mehrotra's probing heuristic, falling back to the
    /// monotone strategy whenever the optimality error stops decreasing (IPOPT's
    /// `mu_strategy adaptive` with `mu_oracle probing` and `kkt-error` globalization).
    Adaptive,
}

/// Which factorization solves the KKT systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum LinearSolverKind {
    /// `faer`'s sparse LDLᵀ with an AMD ordering (symbolic analysis done once per structure),
    /// refactored with pivoting where its fixed order meets a zero pivot, so that every
    /// nonsingular KKT matrix is factorized with its inertia (the default).
    #[default]
    SparseLdltPivoting,
    /// Dense Bunch–Kaufman (pivoting LBLᵀ); for small problems and tests.
    DenseBunchKaufman,
    /// The same sparse LDLᵀ in its fixed order only, without the pivoting fallback (what this
    /// name meant before the fallback existed, so stored settings keep their meaning): a zero
    /// pivot met in that order (a constraint eliminated before its variables, with `δc = 0`)
    /// makes the matrix count as singular, so the core regularizes the Newton matrix with
    /// `δc > 0` and drops the least-squares multiplier estimate (counted in
    /// `Statistics::multiplier_estimates_dropped`). For problems on which that path converges
    /// as well and the fallback costs more: the gait problems (see the repository README's
    /// *A factorization that never fails*).
    SparseLdlt,
}

/// Settings of the interior-point solver. Defaults follow IPOPT's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Options {
    /// Overall (scaled) convergence tolerance (IPOPT `tol`).
    pub tol: f64,
    /// Absolute tolerance on the unscaled constraint violation (IPOPT `constr_viol_tol`).
    pub constr_viol_tol: f64,
    /// Absolute tolerance on the unscaled dual infeasibility (IPOPT `dual_inf_tol`).
    pub dual_inf_tol: f64,
    /// Absolute tolerance on the unscaled complementarity (IPOPT `compl_inf_tol`).
    pub compl_inf_tol: f64,
    /// Maximum number of iterations (restoration iterations included).
    pub max_iter: usize,
    /// Wall-clock limit in seconds (`f64::INFINITY` for none).
    pub max_wall_time: f64,
    /// Initial barrier parameter.
    pub mu_init: f64,
    /// Barrier strategy.
    pub mu_strategy: MuStrategy,
    /// Smallest barrier parameter.
    pub mu_min: f64,
    /// Scaled optimality error below which a point is acceptable (IPOPT `acceptable_tol`): a
    /// solve whose line search stalls at such a point ends with [`crate::Status::Acceptable`].
    pub acceptable_tol: f64,
    /// Stop with [`crate::Status::Acceptable`] after this many consecutive acceptable iterates
    /// (IPOPT `acceptable_iter`; 0: never after a run of them, though a line search that fails
    /// at an acceptable point still stops there).
    pub acceptable_iter: usize,
    /// Unscaled constraint violation an acceptable point may have (IPOPT
    /// `acceptable_constr_viol_tol`).
    pub acceptable_constr_viol_tol: f64,
    /// Unscaled dual infeasibility an acceptable point may have (IPOPT
    /// `acceptable_dual_inf_tol`).
    pub acceptable_dual_inf_tol: f64,
    /// Unscaled complementarity an acceptable point may have (IPOPT
    /// `acceptable_compl_inf_tol`).
    pub acceptable_compl_inf_tol: f64,
    /// Monotone strategy: a barrier problem counts as solved when its error is below this
    /// factor times `μ` (IPOPT `barrier_tol_factor`, `κ_ε`).
    pub barrier_tol_factor: f64,
    /// Monotone strategy: linear factor of the `μ` decrease (IPOPT `mu_linear_decrease_factor`,
    /// `κ_μ`), in `(0, 1)`.
    pub mu_linear_decrease_factor: f64,
    /// Monotone strategy: superlinear power of the `μ` decrease (IPOPT
    /// `mu_superlinear_decrease_power`, `θ_μ`), in `(1, 2)`; the new `μ` is
    /// `min(κ_μ μ, μ^θ_μ)`.
    pub mu_superlinear_decrease_power: f64,
    /// Relative relaxation of the bounds (IPOPT `bound_relax_factor`).
    pub bound_relax_factor: f64,
    /// Gradient-based scaling: scale any function whose gradient at the start exceeds this norm.
    pub nlp_scaling_max_gradient: f64,
    /// Relative push of the starting point into the interior (IPOPT `bound_push`).
    pub bound_push: f64,
    /// Absolute-relative push for two-sided bounds (IPOPT `bound_frac`).
    pub bound_frac: f64,
    /// Least-squares estimate of the initial constraint multipliers, kept only if below this.
    pub constr_mult_init_max: f64,
    /// Use the primal and dual values of a [`crate::WarmStart`] as given (no push into the interior
    /// beyond `warm_start_bound_push`).
    pub warm_start_bound_push: f64,
    /// Linear solver for the KKT systems.
    pub linear_solver: LinearSolverKind,
    /// Print an iteration log in IPOPT's style to standard error.
    pub print_log: bool,
}

/// A setting the solver refuses: one that would make the barrier update stall or the
/// termination tests meaningless.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum OptionsError {
    /// The option must be a positive, finite number.
    #[error("{option} = {value} is not allowed: it must be positive and finite")]
    NotPositive {
        /// The option's field name in [`Options`].
        option: &'static str,
        /// The refused value.
        value: f64,
    },
    /// The option must lie strictly between two numbers.
    #[error("{option} = {value} is not allowed: it must lie in ({lower}, {upper})")]
    OutsideInterval {
        /// The option's field name in [`Options`].
        option: &'static str,
        /// The refused value.
        value: f64,
        /// Lower end of the allowed open interval.
        lower: f64,
        /// Upper end of the allowed open interval.
        upper: f64,
    },
    /// The option must not be NaN.
    #[error("{option} = {value} is not allowed: it must be {expected}")]
    NotANumber {
        /// The option's field name in [`Options`].
        option: &'static str,
        /// The refused value.
        value: f64,
        /// What the option must be instead (e.g. `"a number of seconds (infinity for no
        /// limit)"`).
        expected: &'static str,
    },
}

impl OptionsError {
    /// The field name of the refused option (`"tol"`, `"mu_init"`, …).
    pub fn option(&self) -> &'static str {
        match *self {
            OptionsError::NotPositive { option, .. }
            | OptionsError::OutsideInterval { option, .. }
            | OptionsError::NotANumber { option, .. } => option,
        }
    }
}

impl Options {
    /// Checks the settings that would make the barrier update stall or the termination tests
    /// meaningless; `Err` names the first bad one. [`crate::Solver::new`] and
    /// [`crate::Solver::set_options`] refuse such settings.
    pub fn check(&self) -> Result<(), OptionsError> {
        Limits::of(self).check()?;
        let positive = [
            ("mu_init", self.mu_init),
            ("mu_min", self.mu_min),
            ("barrier_tol_factor", self.barrier_tol_factor),
        ];
        for (option, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(OptionsError::NotPositive { option, value });
            }
        }
        let intervals = [
            (
                "mu_linear_decrease_factor",
                self.mu_linear_decrease_factor,
                0.0,
                1.0,
            ),
            (
                "mu_superlinear_decrease_power",
                self.mu_superlinear_decrease_power,
                1.0,
                2.0,
            ),
        ];
        for (option, value, lower, upper) in intervals {
            if !(value > lower && value < upper) {
                return Err(OptionsError::OutsideInterval {
                    option,
                    value,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }
}

impl Default for Options {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            constr_viol_tol: 1e-9,
            dual_inf_tol: 1.0,
            compl_inf_tol: 1e-4,
            max_iter: 3000,
            max_wall_time: f64::INFINITY,
            mu_init: 0.1,
            mu_strategy: MuStrategy::Monotone,
            mu_min: 1e-11,
            acceptable_tol: 1e-6,
            acceptable_iter: 15,
            acceptable_constr_viol_tol: 1e-2,
            acceptable_dual_inf_tol: 1e10,
            acceptable_compl_inf_tol: 1e-2,
            barrier_tol_factor: 10.0,
            mu_linear_decrease_factor: 0.2,
            mu_superlinear_decrease_power: 1.5,
            bound_relax_factor: 1e-8,
            nlp_scaling_max_gradient: 100.0,
            bound_push: 1e-2,
            bound_frac: 1e-2,
            constr_mult_init_max: 1e3,
            warm_start_bound_push: 1e-9,
            linear_solver: LinearSolverKind::SparseLdltPivoting,
            print_log: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::OptionsError;
    use crate::Limits;

    /// The message says what the refused option must be, from the error's own data.
    #[test]
    fn a_nan_is_refused_saying_what_the_option_must_be() {
        let limits = Limits {
            max_wall_time: f64::NAN,
            ..Limits::of(&Default::default())
        };
        let text = limits.check().map_err(|e| e.to_string());
        assert_eq!(
            text,
            Err(
                "max_wall_time = NaN is not allowed: it must be a number of seconds (infinity for no limit)"
                    .into()
            )
        );
        let other = OptionsError::NotANumber {
            option: "some_factor",
            value: f64::NAN,
            expected: "a number",
        };
        assert_eq!(
            other.to_string(),
            "some_factor = NaN is not allowed: it must be a number"
        );
    }
}
