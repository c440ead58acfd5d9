//! A solve that stalls at a point meeting the looser "acceptable" tolerances ends there with
//! `Status::Acceptable` (IPOPT's "solved to acceptable level"): after `acceptable_iter`
//! acceptable iterates in a row, or at once when the line search fails there (instead of a
//! futile restoration phase from a feasible point; tested with the gait problems).

use nlp::{EvalResult, Options, Problem, Solver, Status};

/// `min (x₀ − 1)² + (x₁ − 2)²` over `x₀ + x₁ ≥ 0`, with the objective rounded to multiples of
/// 1e-9 (as a simulation-based objective might be) while the gradient is exact: near the
/// minimizer `(1, 2)` the objective stops changing and the iterates stall.
struct Noisy;

impl Problem for Noisy {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(f64::NEG_INFINITY);
        xu.fill(f64::INFINITY);
        gl[0] = 0.0;
        gu[0] = f64::INFINITY;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[3.0, -1.0]);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok((((x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2)) * 1e9).round() * 1e-9)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = 2.0 * (x[0] - 1.0);
        g[1] = 2.0 * (x[1] - 2.0);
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
        v.fill(2.0 * s);
        Ok(())
    }
}

#[test]
fn stalled_solve_at_an_acceptable_point_is_acceptable() {
    let options = Options {
        tol: 1e-14,
        ..Options::default()
    };
    let s = Solver::new(options.clone()).solve(&mut Noisy);
    assert_eq!(s.status, Status::Acceptable, "{s:?}");
    assert!(!s.status.is_optimal());
    assert!(
        (s.x[0] - 1.0).abs() < 1e-4 && (s.x[1] - 2.0).abs() < 1e-4,
        "{:?}",
        s.x
    );
    assert!(s.stats.iterations < 100, "{} iterations", s.stats.iterations);
    // Without the early stop it runs into the iteration limit.
    let never = Options {
        acceptable_iter: 0,
        max_iter: 200,
        ..options
    };
    assert_eq!(
        Solver::new(never).solve(&mut Noisy).status,
        Status::IterationLimit
    );
}
