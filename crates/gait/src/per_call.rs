//! Per-call solver limits: a stand-in with the shape of the nlp API being added
//! (`nlp::Limits`, `nlp::Solver::solve_with`), the one place that sets and restores the
//! solver's options until it lands. Swapping it for nlp's: delete this file, import
//! `nlp::Limits`, and call `solver.solve_with(problem, warm, limits)`.

use nlp::{Problem, Solution, WarmStart};

/// Limits of one solve, overriding the solver's options for that call only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Limits {
    /// Convergence tolerance.
    pub tol: f64,
    /// Iteration limit.
    pub max_iter: usize,
    /// Wall-clock limit in seconds.
    pub max_wall_time: f64,
}

impl Limits {
    /// The options' own limits.
    pub fn of(options: &nlp::Options) -> Self {
        Self {
            tol: options.tol,
            max_iter: options.max_iter,
            max_wall_time: options.max_wall_time,
        }
    }
}

/// Solve `problem` (from `warm`, or from its initial point) within `limits`, the solver's other
/// options unchanged.
pub(crate) fn solve_with<P: Problem + ?Sized>(
    solver: &mut nlp::Solver,
    problem: &mut P,
    warm: Option<&WarmStart>,
    limits: &Limits,
) -> Solution {
    let set = |o: &mut nlp::Options, l: &Limits| {
        o.tol = l.tol;
        o.max_iter = l.max_iter;
        o.max_wall_time = l.max_wall_time;
    };
    let saved = Limits::of(solver.options());
    set(solver.options_mut(), limits);
    let sol = match warm {
        Some(w) => solver.solve_warm(problem, w),
        None => solver.solve(problem),
    };
    set(solver.options_mut(), &saved);
    sol
}
