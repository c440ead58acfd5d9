//! Variables fixed by equal bounds are held at their value and left out of the Newton systems.

use nlp::{EvalResult, LinearSolverKind, Options, Problem, Solver, Status};

/// `min (x₀ − 2)² + (x₁ − 2)² + x₀ x₁` subject to `x₀ + x₁ ≤ 1`, with `x₁` fixed at `fix` by
/// its bounds when `fix` is given (and free in `[0, 1]` otherwise).
struct Coupled {
    fix: Option<f64>,
}

impl Problem for Coupled {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl[0] = f64::NEG_INFINITY;
        xu[0] = f64::INFINITY;
        (xl[1], xu[1]) = match self.fix {
            Some(v) => (v, v),
            None => (0.0, 1.0),
        };
        gl[0] = f64::NEG_INFINITY;
        gu[0] = 1.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = -1.0;
        x[1] = self.fix.unwrap_or(0.9);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok((x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2) + x[0] * x[1])
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = 2.0 * (x[0] - 2.0) + x[1];
        g[1] = 2.0 * (x[1] - 2.0) + x[0];
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = x[0] + x[1];
        Ok(())
    }
    fn jacobian_values(&mut self, _x: &[f64], v: &mut [f64]) -> EvalResult {
        v.fill(1.0);
        Ok(())
    }
    fn hessian_values(&mut self, _x: &[f64], s: f64, _l: &[f64], v: &mut [f64]) -> EvalResult {
        v.copy_from_slice(&[2.0 * s, s, 2.0 * s]);
        Ok(())
    }
}

/// With `x₁ = 0.2` fixed the problem is `min (x₀ − 2)² + 0.2 x₀` over `x₀ ≤ 0.8`, whose
/// unconstrained minimizer 1.9 is cut off: `x₀ = 0.8` with multiplier `2.2`, from both linear
/// solvers. Freed in `[0, 1]`, `x₁` moves to the symmetric optimum `(0.5, 0.5)`, so the bounds
/// did hold it.
#[test]
fn a_fixed_variable_stays_at_its_value() {
    for kind in [LinearSolverKind::SparseLdlt, LinearSolverKind::DenseBunchKaufman] {
        let options = Options {
            linear_solver: kind,
            ..Options::default()
        };
        let s = Solver::new(options.clone()).solve(&mut Coupled { fix: Some(0.2) });
        assert_eq!(s.status, Status::Optimal, "{kind:?}");
        assert_eq!(s.x[1], 0.2, "{kind:?}");
        assert!((s.x[0] - 0.8).abs() < 1e-7, "{kind:?}: {:?}", s.x);
        assert!((s.lambda[0] - 2.2).abs() < 1e-6, "{kind:?}: λ = {}", s.lambda[0]);
        let free = Solver::new(options).solve(&mut Coupled { fix: None });
        assert_eq!(free.status, Status::Optimal, "{kind:?}");
        assert!(
            (free.x[0] - 0.5).abs() < 1e-7 && (free.x[1] - 0.5).abs() < 1e-7,
            "{kind:?}: {:?}",
            free.x
        );
    }
}
