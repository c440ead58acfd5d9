//! The interface a nonlinear program implements to be solved.

/// An evaluation could not be carried out at the given point (for example a square root of a
/// negative number). The solver reacts by shortening its step, as IPOPT does.
///
/// It carries a reason, a static string so that failing allocates nothing (the solver's
/// iteration loop does not allocate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the problem could not be evaluated at this point: {reason}")]
pub struct EvalError {
    reason: &'static str,
}

impl EvalError {
    /// An evaluation failure, with what went wrong (e.g. `"negative argument of a square root"`).
    pub const fn new(reason: &'static str) -> Self {
        Self { reason }
    }

    /// What went wrong.
    pub const fn reason(self) -> &'static str {
        self.reason
    }
}

/// Result of one evaluation callback.
pub type EvalResult<T = ()> = Result<T, EvalError>;

/// A nonlinear program
///
/// ```text
///   min f(x)   subject to   g_L ≤ g(x) ≤ g_U,   x_L ≤ x ≤ x_U
/// ```
///
/// with `n` variables and `m` constraints. A constraint whose two bounds are equal is an
/// equality; a bound of `±f64::INFINITY` (or beyond `±1e19`) is absent.
///
/// Sparse derivatives are passed as values on a structure the problem declares once:
/// [`Problem::jacobian_structure`] lists the `(row, column)` positions of the constraint Jacobian
/// and [`Problem::hessian_structure`] the positions of the **lower triangle** (`row ≥ column`) of
/// the Hessian of the Lagrangian. The value callbacks then fill slices in exactly that order.
/// A position may appear more than once; its values are summed. To write the positions and
/// the values in one piece of code, so that they cannot disagree, record them with
/// [`Triplets`](crate::Triplets).
///
/// **Output slices do not arrive zeroed.** The gradient, constraint, Jacobian and Hessian
/// callbacks write into buffers the solver reuses from call to call, so they hold earlier
/// values: write every entry (code that accumulates must clear the slice first, as
/// [`Triplets::fill`](crate::Triplets::fill) does). `bounds` and `initial_point` happen to get
/// fresh zeroed slices, but write every entry there too.
///
/// Callbacks take `&mut self` so that a problem may cache work shared between callbacks at the
/// same point (the `x` slice changes exactly when the solver moves to a new point).
pub trait Problem {
    /// Number of variables `n`.
    fn num_variables(&self) -> usize;
    /// Number of constraints `m`.
    fn num_constraints(&self) -> usize;
    /// Fill the variable bounds (`n` each) and constraint bounds (`m` each).
    fn bounds(&self, x_lower: &mut [f64], x_upper: &mut [f64], g_lower: &mut [f64], g_upper: &mut [f64]);
    /// Fill the starting point (`n`). The solver moves it inside the bounds if needed.
    fn initial_point(&self, x: &mut [f64]);
    /// Positions `(row, column)` of the nonzeros of the constraint Jacobian, `row < m`, `column < n`.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// Positions `(row, column)` with `row ≥ column` of the lower triangle of the Hessian of the
    /// Lagrangian.
    fn hessian_structure(&self) -> Vec<(usize, usize)>;
    /// A fingerprint of the structures, for a [`Solver`](crate::Solver) that solves the
    /// problem again and again: `Some(id)` promises that every problem answering `id` has the
    /// same `n`, `m`, [`Problem::jacobian_structure`] and [`Problem::hessian_structure`], so
    /// the solver reads and checks them once while the `id` stays the same instead of at every
    /// solve (a hash of the structures is a good `id`). `None`, the default: they are read at
    /// every solve. A wrong promise gives wrong results or panics, never memory errors.
    fn structure_id(&self) -> Option<u64> {
        None
    }
    /// Objective `f(x)`.
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64>;
    /// Objective gradient `∇f(x)` into `grad` (`n`).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult;
    /// Constraint values `g(x)` into `g` (`m`).
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult;
    /// Jacobian values in the order of [`Problem::jacobian_structure`]. Every entry must be
    /// written at every call: the solver reuses the buffer, so what it held before is not the
    /// last call's values.
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult;
    /// Values of the lower triangle of `σ ∇²f(x) + Σᵢ λᵢ ∇²gᵢ(x)` in the order of
    /// [`Problem::hessian_structure`]. Every entry must be written at every call, as for
    /// [`Problem::jacobian_values`].
    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult;
}
