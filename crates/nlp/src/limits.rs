//! Per-call limits of a solve.

use crate::Options;

/// Limits of one solve, overriding the solver's options for that call only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Scaled optimality tolerance (as [`Options::tol`]).
    pub tol: f64,
    /// Iteration limit, restoration iterations included (as [`Options::max_iter`]).
    pub max_iter: usize,
    /// Wall-clock limit in seconds (as [`Options::max_wall_time`]).
    pub max_wall_time: f64,
}

impl Limits {
    /// The options' own limits.
    pub fn of(options: &Options) -> Self {
        Self {
            tol: options.tol,
            max_iter: options.max_iter,
            max_wall_time: options.max_wall_time,
        }
    }
}
