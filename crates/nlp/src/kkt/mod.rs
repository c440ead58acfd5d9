//! Linear solvers for the symmetric indefinite KKT systems of the interior-point method.
//!
//! The solver core talks to [`KktSolver`] (analyse a structure once, factorize values and
//! report the inertia, solve). Two implementations, chosen by
//! [`Options::linear_solver`](crate::Options::linear_solver); both are internal, not a plug-in
//! point:
//!
//! * [`SparseLdlt`] (the default): first LDLᵀ **without pivoting** in the order of an AMD
//!   fill-reducing permutation. `faer` supplies the ordering and the symbolic analysis; the
//!   numeric factorization is this crate's up-looking kernel (`uplooking.rs`) for very sparse
//!   factors such as the gait problems', or `faer`'s supernodal one where `faer`'s heuristic
//!   finds dense blocks. When that fixed order meets a zero pivot (a constraint eliminated
//!   before its variables with `δc = 0` gives an exact one), the same matrix is refactored by
//!   a **pivoting** multifrontal LDLᵀ (`pivoting.rs`: threshold 1×1 and 2×2 pivots, delayed
//!   pivots; MA57's scheme), so every nonsingular matrix is factorized with its true inertia,
//!   and what it still finds zero is a true zero pivot. The fallback is counted
//!   ([`KktSolver::last_factorization_pivoted`], `Statistics::pivoting_factorizations`) and
//!   logged (the log's `piv` column); on the gait matrices it costs 17 (N = 30) to 43
//!   (N = 300) times the fixed-order factorization. [`SparseLdlt::fixed_order`]
//!   (`LinearSolverKind::SparseLdlt`, which the gait problems choose for that cost)
//!   leaves the fallback out and reports the zero pivot.
//! * [`DenseBunchKaufman`]: `faer`'s dense LBLᵀ with Bunch–Kaufman pivoting, `O(dim³)`: for
//!   small problems and as the reference of the tests.
//!
//! Both now factorize a KKT matrix with `δc = 0` whenever it is nonsingular, so the core adds
//! `δc > 0` only for a truly singular one (a rank-deficient Jacobian). They still judge zero
//! pivots differently, and their rounding differs, so a solve may take another path (other
//! steps, occasionally other iteration counts) to the same optimum.

mod dense;
mod pivoting;
mod sparse;
#[cfg(test)]
mod test_support;
#[cfg(test)]
mod tests_alloc;
mod uplooking;

pub use dense::DenseBunchKaufman;
pub use sparse::SparseLdlt;
#[cfg(any(test, feature = "bench-internals"))]
pub use sparse::SparseLdltMethod;

/// Default relative threshold under which a pivot counts as zero.
///
/// Both solvers judge a pivot by the numbers it was computed from, not by the size of the
/// matrix: in the elimination order, pivot `k` is `d_k = a_kk − Σ_{j<k} L_kj² d_j` (with the
/// 2×2 blocks of `B` in place of `d_j` for Bunch–Kaufman), and it counts as zero when
/// `|d_k| ≤ tol · (|a_kk| + Σ_{j<k} L_kj² |d_j|)`, i.e. when it is what is left after the
/// cancellation of much larger terms (rounding noise for an exactly singular matrix). The test
/// is invariant under diagonal scaling, so the wide range of `Σ` in an interior-point method
/// does not make legitimate small pivots (such as `−J Σ⁻¹ Jᵀ` next to an active bound) look
/// singular.
pub const DEFAULT_ZERO_PIVOT_TOLERANCE: f64 = 1e-14;

/// Inertia of a symmetric matrix: the numbers of positive, negative and zero eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Inertia {
    /// Number of positive eigenvalues.
    pub positive: usize,
    /// Number of negative eigenvalues.
    pub negative: usize,
    /// Number of zero eigenvalues (pivots judged numerically zero).
    pub zero: usize,
}

/// Failure of a linear solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearSolverError {
    /// The structure passed to [`KktSolver::analyze`] is not valid.
    #[error("invalid matrix structure: {0}")]
    InvalidStructure(String),
    /// The matrix is singular (or numerically so) and cannot be factorized as it is.
    #[error("the matrix is singular")]
    Singular,
    /// [`KktSolver::solve`] or [`KktSolver::factorize`] was called out of order.
    #[error("the solver is not ready: {0}")]
    NotReady(&'static str),
}

/// A solver for a symmetric matrix `K` of fixed sparsity structure.
///
/// The structure is given once as the lower-triangle positions `(row, column)`, `row ≥ column`,
/// of its entries; positions may repeat (values are summed). Each later factorization receives
/// the values in the same order. Implementations do their symbolic work in
/// [`KktSolver::analyze`] and must not allocate in [`KktSolver::factorize`] or
/// [`KktSolver::solve`].
pub trait KktSolver {
    /// Analyse the structure of a `dim × dim` symmetric matrix (lower triangle triplets).
    fn analyze(&mut self, dim: usize, rows: &[usize], cols: &[usize]) -> Result<(), LinearSolverError>;
    /// Factorize the matrix with the given values (one per structure entry) and return its
    /// inertia. A singular matrix may be reported either as an error or through `zero > 0`.
    fn factorize(&mut self, values: &[f64]) -> Result<Inertia, LinearSolverError>;
    /// Solve `K x = rhs` in place with the last factorization.
    fn solve(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError>;
    /// Solve `K x = rhs` into `x` (of the same length) with the last factorization. The
    /// default copies `rhs` into `x` and solves in place; a solver that permutes anyway reads
    /// `rhs` directly and saves the copy.
    fn solve_into(&mut self, rhs: &[f64], x: &mut [f64]) -> Result<(), LinearSolverError> {
        if rhs.len() != x.len() {
            return Err(LinearSolverError::InvalidStructure(format!(
                "right-hand side of length {} for a solution of length {}",
                rhs.len(),
                x.len()
            )));
        }
        x.copy_from_slice(rhs);
        self.solve(x)
    }
    /// Whether the last successful factorization needed a pivoting fallback (the sparse
    /// solver's fixed order met a zero pivot and the matrix was refactored with pivoting).
    fn last_factorization_pivoted(&self) -> bool {
        false
    }
}

/// Check that the triplets are in the lower triangle of a `dim × dim` matrix.
fn check_lower_triplets(dim: usize, rows: &[usize], cols: &[usize]) -> Result<(), LinearSolverError> {
    if rows.len() != cols.len() {
        return Err(LinearSolverError::InvalidStructure(format!(
            "{} row indices but {} column indices",
            rows.len(),
            cols.len()
        )));
    }
    for (t, (&r, &c)) in rows.iter().zip(cols).enumerate() {
        if r >= dim || c > r {
            return Err(LinearSolverError::InvalidStructure(format!(
                "entry {t} at ({r}, {c}) is not in the lower triangle of a {dim}×{dim} matrix"
            )));
        }
    }
    Ok(())
}
