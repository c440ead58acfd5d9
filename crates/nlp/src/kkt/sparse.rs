//! Sparse LDLᵀ factorization with faer (work in progress).

use super::{Inertia, KktSolver, LinearSolverError};

/// Sparse LDLᵀ solver (faer).
#[derive(Debug, Default)]
pub struct SparseLdlt {}

impl KktSolver for SparseLdlt {
    fn analyze(&mut self, _dim: usize, _rows: &[usize], _cols: &[usize]) -> Result<(), LinearSolverError> {
        Err(LinearSolverError::NotReady("not implemented"))
    }
    fn factorize(&mut self, _values: &[f64]) -> Result<Inertia, LinearSolverError> {
        Err(LinearSolverError::NotReady("not implemented"))
    }
    fn solve(&mut self, _rhs: &mut [f64]) -> Result<(), LinearSolverError> {
        Err(LinearSolverError::NotReady("not implemented"))
    }
}
