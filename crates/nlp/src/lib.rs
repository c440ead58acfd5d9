//! A sparse primal-dual interior-point solver for nonlinear programs.
//!
//! The algorithm is the filter line-search barrier method of Wächter & Biegler (2006), as
//! IPOPT implements it. A problem implements [`Problem`]; [`Triplets`] writes its sparse
//! derivatives so that their positions and values come from one piece of code. See the
//! crate's README for an example.
//!
//! The KKT systems are factorized by a sparse LDLᵀ without pivoting (this crate's up-looking
//! kernel, or `faer`'s supernodal one for factors with dense blocks, both on `faer`'s AMD
//! ordering and symbolic analysis) or, with [`LinearSolverKind::DenseBunchKaufman`], by
//! `faer`'s dense Bunch–Kaufman LBLᵀ, which pivots. The choice changes the algorithm's path,
//! not only its speed: the two report zero pivots and inertia differently, so the inertia
//! correction (`δw`, `δc`), and with it the steps and iteration counts, differ.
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

pub use ipm::{solve, Solver};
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
