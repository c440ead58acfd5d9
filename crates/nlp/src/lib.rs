//! A sparse primal-dual interior-point solver for nonlinear programs.
//!
//! The algorithm is the filter line-search barrier method of Wächter & Biegler (2006), as
//! IPOPT implements it. See the crate's README for an example.
#![warn(missing_docs)]

pub mod check;
mod ipm;
pub mod kkt;
mod limits;
mod options;
mod problem;
mod solution;

pub use ipm::{solve, Solver};
pub use limits::Limits;
pub use options::{LinearSolverKind, MuStrategy, Options, OptionsError};
pub use problem::{EvalError, EvalResult, Problem};
pub use solution::{Solution, Statistics, Status, WarmStart};
