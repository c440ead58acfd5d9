//! Per-call limits of a solve.

use crate::{Options, OptionsError};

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

    /// Checks the limits as [`Options::check`] does the options': `tol` positive and finite,
    /// `max_wall_time` not NaN (any `max_iter` will do; a wall time of 0 or less stops at once).
    pub fn check(&self) -> Result<(), OptionsError> {
        if !(self.tol > 0.0 && self.tol.is_finite()) {
            return Err(OptionsError::NotPositive {
                option: "tol",
                value: self.tol,
            });
        }
        if self.max_wall_time.is_nan() {
            return Err(OptionsError::NotANumber {
                option: "max_wall_time",
                value: self.max_wall_time,
                expected: "a number of seconds (infinity for no limit)",
            });
        }
        Ok(())
    }
}
