//! Limits and failures end with the status that names them, never `Optimal`.

use nlp::{EvalError, EvalResult, Options, Problem, Solver, Status};

/// `min c·x` over `x ≥ lower` with `g(x) = x₀ + x₁` in `[1, upper]`: bounded or unbounded.
struct Linear {
    cost: [f64; 2],
    lower: f64,
    upper: f64,
    curvature: f64,
    fail_objective: bool,
}

impl Problem for Linear {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(self.lower);
        xu.fill(f64::INFINITY);
        gl[0] = 1.0;
        gu[0] = self.upper;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(2.0);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        if self.fail_objective {
            return Err(EvalError::new("the objective is made to fail"));
        }
        Ok(self.cost[0] * x[0] + self.cost[1] * x[1] + 0.5 * self.curvature * (x[0] * x[0] + x[1] * x[1]))
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = self.cost[0] + self.curvature * x[0];
        g[1] = self.cost[1] + self.curvature * x[1];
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
        v.fill(self.curvature * s);
        Ok(())
    }
}

fn bounded() -> Linear {
    Linear {
        cost: [1.0, 2.0],
        lower: 0.0,
        upper: 10.0,
        curvature: 0.02,
        fail_objective: false,
    }
}

/// A tolerance looser than `compl_inf_tol` still converges: the barrier parameter may fall
/// far enough for the unscaled complementarity test (it used to stop at `tol / 10` and stall
/// into the iteration limit).
#[test]
fn loose_tolerance_still_meets_the_complementarity_test() {
    for tol in [1e-2, 1e-3] {
        let options = Options {
            tol,
            max_iter: 200,
            ..Options::default()
        };
        let s = Solver::new(options.clone()).unwrap().solve(&mut bounded());
        assert_eq!(s.status, Status::Optimal, "tol {tol}: {s:?}");
        assert!(
            s.stats.iterations < 50,
            "tol {tol}: {} iterations",
            s.stats.iterations
        );
        // The active bound's complementarity meets the unscaled tolerance.
        assert!(s.x[1] * s.z_lower[1] <= options.compl_inf_tol, "tol {tol}: {s:?}");
    }
}

#[test]
fn bounded_problem_is_optimal() {
    let s = Solver::new(Options::default()).unwrap().solve(&mut bounded());
    assert_eq!(s.status, Status::Optimal);
    // The cheaper variable carries the whole constraint: x = (1, 0), to within the final
    // barrier parameter's offset from the active bounds.
    assert!(
        (s.x[0] + s.x[1] - 1.0).abs() <= 1e-8 && s.x[1] <= 1e-8,
        "{:?}",
        s.x
    );
    assert!(s.stats.iterations > 0 && s.stats.factorizations >= s.stats.iterations);
}

#[test]
fn iteration_limit() {
    let s = Solver::new(Options {
        max_iter: 2,
        ..Options::default()
    })
    .unwrap()
    .solve(&mut bounded());
    assert_eq!(s.status, Status::IterationLimit);
    assert_eq!(s.stats.iterations, 2);
}

#[test]
fn time_limit() {
    let s = Solver::new(Options {
        max_wall_time: 0.0,
        ..Options::default()
    })
    .unwrap()
    .solve(&mut bounded());
    assert_eq!(s.status, Status::TimeLimit);
}

#[test]
fn unbounded_problem_diverges() {
    // Minimising x₀ − x₁ with x₀ + x₁ ≥ 1 only: unbounded below.
    let mut p = Linear {
        cost: [1.0, -1.0],
        curvature: 0.0,
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        ..bounded()
    };
    let s = Solver::new(Options::default()).unwrap().solve(&mut p);
    assert_eq!(s.status, Status::Diverging, "{:?}", s.x);
}

#[test]
fn failing_evaluations_are_a_numerical_failure() {
    let mut p = Linear {
        fail_objective: true,
        ..bounded()
    };
    let s = Solver::new(Options::default()).unwrap().solve(&mut p);
    assert_eq!(s.status, Status::NumericalFailure);
}

#[test]
fn inconsistent_bounds_are_an_invalid_problem() {
    let mut p = Linear {
        upper: 0.5,
        ..bounded()
    };
    let s = Solver::new(Options::default()).unwrap().solve(&mut p);
    assert_eq!(s.status, Status::InvalidProblem);
}

/// Settings that could never decrease `μ`, or make the tests meaningless, are refused by
/// `Solver::new`, `set_options` and `nlp::solve`, naming the option.
#[test]
fn bad_settings_are_refused_naming_the_option() {
    for (o, option) in [
        (
            Options {
                mu_linear_decrease_factor: 1.0,
                ..Options::default()
            },
            "mu_linear_decrease_factor",
        ),
        (
            Options {
                mu_superlinear_decrease_power: 1.0,
                ..Options::default()
            },
            "mu_superlinear_decrease_power",
        ),
        (
            Options {
                tol: 0.0,
                ..Options::default()
            },
            "tol",
        ),
        (
            Options {
                max_wall_time: f64::NAN,
                ..Options::default()
            },
            "max_wall_time",
        ),
    ] {
        assert_eq!(o.check().map_err(|e| e.option()), Err(option));
        let e = Solver::new(o.clone()).err().map(|e| (e.option(), e.to_string()));
        assert!(
            matches!(&e, Some((name, text)) if *name == option && text.starts_with(option)),
            "{e:?}"
        );
        let mut solver = Solver::new(Options::default()).unwrap();
        assert_eq!(solver.set_options(o.clone()).map_err(|e| e.option()), Err(option));
        assert_eq!(
            solver.options(),
            &Options::default(),
            "a refused setting leaves the solver's"
        );
        let e = nlp::solve(&mut bounded(), &o).err();
        assert_eq!(e.map(|e| e.option()), Some(option), "nlp::solve refuses them too");
    }
    assert!(Options::default().check().is_ok());
}
