//! A solve that stalls at a point meeting the looser "acceptable" tolerances ends there with
//! `Status::Acceptable` (IPOPT's "solved to acceptable level"): after `acceptable_iter`
//! acceptable iterates in a row, or at once when the line search fails there (instead of a
//! futile restoration phase from a feasible point; tested with the gait problems).

mod common;

use common::{sum_c, sum_jac, Def, DefProblem, INF};
use nlp::{Options, Solver, Status};

/// `min (x₀ − 1)² + (x₁ − 2)²` over `x₀ + x₁ ≥ 0`, with the objective rounded to multiples of
/// 1e-9 (as a simulation-based objective might be) while the gradient is exact: near the
/// minimizer `(1, 2)` the objective stops changing and the iterates stall.
fn noisy() -> Def {
    Def {
        name: "noisy",
        x0: vec![3.0, -1.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![0.0],
        gu: vec![INF],
        f: |x| (((x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2)) * 1e9).round() * 1e-9,
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 1.0);
            g[1] = 2.0 * (x[1] - 2.0);
        },
        c: sum_c,
        jac: sum_jac,
        hess: |_, s, _, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 1, 2.0 * s);
        },
        optima: vec![],
        note: "objective rounded to 1e-9",
    }
}

#[test]
fn stalled_solve_at_an_acceptable_point_is_acceptable() {
    let options = Options {
        tol: 1e-14,
        ..Options::default()
    };
    let s = Solver::new(options.clone())
        .unwrap()
        .solve(&mut DefProblem::new(&noisy()));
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
        Solver::new(never)
            .unwrap()
            .solve(&mut DefProblem::new(&noisy()))
            .status,
        Status::IterationLimit
    );
}
