//! A test problem whose callbacks fail on part of the domain, shared by the tests of the log
//! and of failed evaluations.

use crate::{EvalError, EvalResult, Problem};

/// `min x − 2√x` over the real line: the minimizer is `x = 1`, and the callbacks fail for
/// `x < 0`. From `x0 = 4` the first Newton step goes to `x = −4`, which fails, then `x = 0`,
/// which the filter refuses, then `x = 2`.
pub(crate) struct SqrtValley {
    pub x0: f64,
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
