//! The interior-point algorithm (work in progress).

use crate::{Options, Problem, Solution, Statistics, Status, WarmStart};

/// An interior-point solver. Keep one per problem shape: it reuses the symbolic analysis of the
/// KKT matrix across solves of problems with the same structure.
pub struct Solver {
    options: Options,
}

impl Solver {
    /// A solver with the given settings.
    pub fn new(options: Options) -> Self {
        Self { options }
    }

    /// The settings.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// The settings, to change between solves.
    pub fn options_mut(&mut self) -> &mut Options {
        &mut self.options
    }

    /// Solve from the problem's initial point.
    pub fn solve<P: Problem + ?Sized>(&mut self, problem: &mut P) -> Solution {
        self.run(problem, None)
    }

    /// Solve from a warm start (primal point, multipliers and barrier parameter).
    pub fn solve_warm<P: Problem + ?Sized>(&mut self, problem: &mut P, warm: &WarmStart) -> Solution {
        self.run(problem, Some(warm))
    }

    fn run<P: Problem + ?Sized>(&mut self, problem: &mut P, _warm: Option<&WarmStart>) -> Solution {
        let n = problem.num_variables();
        let m = problem.num_constraints();
        Solution {
            status: Status::NumericalFailure,
            x: vec![0.0; n],
            objective: f64::NAN,
            g: vec![0.0; m],
            lambda: vec![0.0; m],
            z_lower: vec![0.0; n],
            z_upper: vec![0.0; n],
            stats: Statistics::default(),
        }
    }
}

/// Solve `problem` once with `options` from its initial point.
pub fn solve<P: Problem + ?Sized>(problem: &mut P, options: &Options) -> Solution {
    Solver::new(options.clone()).solve(problem)
}
