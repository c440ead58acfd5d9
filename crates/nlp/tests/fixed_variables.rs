//! Variables fixed by equal bounds are held at their value and left out of the Newton systems.

mod common;

use common::{sum_c, sum_jac, Def, DefProblem, INF};
use nlp::{LinearSolverKind, Options, Solver, Status};

/// `min (x₀ − 2)² + (x₁ − 2)² + x₀ x₁` subject to `x₀ + x₁ ≤ 1`, with `x₁` fixed at `fix` by
/// its bounds when `fix` is given (and free in `[0, 1]` otherwise).
fn coupled(fix: Option<f64>) -> Def {
    let (lo, hi) = fix.map_or((0.0, 1.0), |v| (v, v));
    Def {
        name: "coupled",
        x0: vec![-1.0, fix.unwrap_or(0.9)],
        xl: vec![-INF, lo],
        xu: vec![INF, hi],
        gl: vec![-INF],
        gu: vec![1.0],
        f: |x| (x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2) + x[0] * x[1],
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 2.0) + x[1];
            g[1] = 2.0 * (x[1] - 2.0) + x[0];
        },
        c: sum_c,
        jac: sum_jac,
        hess: |_, s, _, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 0, s);
            h.add(1, 1, 2.0 * s);
        },
        optima: vec![],
        note: "one variable fixed by equal bounds",
    }
}

/// With `x₁ = 0.2` fixed the problem is `min (x₀ − 2)² + 0.2 x₀` over `x₀ ≤ 0.8`, whose
/// unconstrained minimizer 1.9 is cut off: `x₀ = 0.8` with multiplier `2.2`, from both linear
/// solvers. Freed in `[0, 1]`, `x₁` moves to the symmetric optimum `(0.5, 0.5)`, so the bounds
/// did hold it.
#[test]
fn a_fixed_variable_stays_at_its_value() {
    for kind in [
        LinearSolverKind::SparseLdltPivoting,
        LinearSolverKind::DenseBunchKaufman,
    ] {
        let options = Options {
            linear_solver: kind,
            ..Options::default()
        };
        let s = Solver::new(options.clone())
            .unwrap()
            .solve(&mut DefProblem::new(&coupled(Some(0.2))));
        assert_eq!(s.status, Status::Optimal, "{kind:?}");
        assert_eq!(s.x[1], 0.2, "{kind:?}");
        assert!((s.x[0] - 0.8).abs() < 1e-7, "{kind:?}: {:?}", s.x);
        assert!((s.lambda[0] - 2.2).abs() < 1e-6, "{kind:?}: λ = {}", s.lambda[0]);
        let free = Solver::new(options)
            .unwrap()
            .solve(&mut DefProblem::new(&coupled(None)));
        assert_eq!(free.status, Status::Optimal, "{kind:?}");
        assert!(
            (free.x[0] - 0.5).abs() < 1e-7 && (free.x[1] - 0.5).abs() < 1e-7,
            "{kind:?}: {:?}",
            free.x
        );
    }
}
