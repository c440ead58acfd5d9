//! A sparse primal-dual interior-point solver for nonlinear programs.
//!
//! The algorithm is the filter line-search barrier method of Wächter & Biegler (2006), as
//! IPOPT implements it. A problem implements [`Problem`]; [`Triplets`] writes its sparse
//! derivatives so that their positions and values come from one piece of code. See the
//! crate's README for an example.
//!
//! The KKT systems are factorized by a sparse LDLᵀ (this crate's up-looking kernel, or
//! `faer`'s supernodal one for factors with dense blocks, both on `faer`'s AMD ordering and
//! symbolic analysis, without pivoting; where that meets a zero pivot, a pivoting multifrontal
//! LDLᵀ in the same order) or, with [`LinearSolverKind::DenseBunchKaufman`], by `faer`'s dense
//! Bunch–Kaufman LBLᵀ. Both factorize every nonsingular KKT matrix; they judge zero pivots and
//! round differently, so the steps and iteration counts may differ.
#![warn(missing_docs)]

pub mod check;
mod ipm;
mod kkt;
mod limits;
mod options;
mod problem;
mod rng;
mod solution;
mod triplets;

pub use ipm::{all_finite, solve, Solver};
pub use limits::Limits;
pub use options::{LinearSolverKind, MuStrategy, Options, OptionsError};
pub use problem::{EvalError, EvalResult, Problem};
pub use solution::{Solution, Statistics, Status, UnknownStatus, WarmStart};
pub use triplets::{Entries, Triplets};

/// The KKT linear solvers, for the crate's benchmarks only (feature `bench-internals`): not a
/// stable interface.
#[cfg(feature = "bench-internals")]
#[doc(hidden)]
pub mod bench_internals {
    pub use crate::kkt::{
        DenseBunchKaufman, Inertia, KktSolver, LinearSolverError, SparseLdlt, SparseLdltMethod,
    };
}
