//! Callbacks that fail on part of the domain: the solver backs off, and counts it.

use nlp::{EvalError, EvalResult, Options, Problem, Solver, Status};

/// `min x − 2√x` over the real line: the minimizer is `x = 1`, and the callbacks fail for
/// `x < 0`. From `x = 4` the first Newton step goes to `x = −4`.
struct SqrtValley {
    x0: f64,
}

fn sqrt(x: f64) -> EvalResult<f64> {
    if x < 0.0 {
        Err(EvalError::new("square root of a negative number"))
    } else {
        Ok(x.sqrt())
    }
}

impl Problem for SqrtValley {
    fn num_variables(&self) -> usize {
        1
    }
    fn num_constraints(&self) -> usize {
        0
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], _: &mut [f64], _: &mut [f64]) {
        xl[0] = f64::NEG_INFINITY;
        xu[0] = f64::INFINITY;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = self.x0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        Vec::new()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0)]
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok(x[0] - 2.0 * sqrt(x[0])?)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = 1.0 - 1.0 / sqrt(x[0])?;
        Ok(())
    }
    fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult {
        Ok(())
    }
    fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult {
        Ok(())
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, _: &[f64], h: &mut [f64]) -> EvalResult {
        h[0] = s * 0.5 / (x[0] * sqrt(x[0])?);
        Ok(())
    }
}

#[test]
fn a_failed_trial_point_is_a_counted_backoff() {
    let s = Solver::new(Options::default())
        .unwrap()
        .solve(&mut SqrtValley { x0: 4.0 });
    assert_eq!(s.status, Status::Optimal);
    assert!((s.x[0] - 1.0).abs() < 1e-8, "x = {}", s.x[0]);
    // The trial point x = −4 of the first step; the step is halved (x = 0, then x = 2).
    assert_eq!(s.stats.failed_evaluations, 1, "{:?}", s.stats);
}

#[test]
fn no_failure_no_backoff() {
    let s = Solver::new(Options::default())
        .unwrap()
        .solve(&mut SqrtValley { x0: 1.5 });
    assert_eq!(s.status, Status::Optimal);
    assert_eq!(s.stats.failed_evaluations, 0, "{:?}", s.stats);
}

#[test]
fn a_start_that_cannot_be_evaluated_is_one_backoff() {
    let s = Solver::new(Options::default())
        .unwrap()
        .solve(&mut SqrtValley { x0: -1.0 });
    assert_eq!(s.status, Status::NumericalFailure);
    assert_eq!(s.stats.failed_evaluations, 1);
    assert_eq!(s.stats.iterations, 0);
}
