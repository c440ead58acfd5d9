//! Locally infeasible problems: the solver must say so (`LocallyInfeasible`, or
//! `RestorationFailed`), never report `Optimal`.

mod common;

use common::{solve, verify_derivatives, Def, DefProblem, INF};
use nlp::{LinearSolverKind, Status};

/// `x² + 1 ≤ 0`: no real point satisfies it; the violation is smallest at `x = 0`.
fn square_plus_one() -> Def {
    Def {
        name: "square_plus_one",
        x0: vec![2.0],
        xl: vec![-INF],
        xu: vec![INF],
        gl: vec![-INF],
        gu: vec![0.0],
        f: |x| (x[0] - 1.0).powi(2),
        grad: |x, g| g[0] = 2.0 * (x[0] - 1.0),
        c: |x, c| c[0] = x[0] * x[0] + 1.0,
        jac: |x, j| j.add(0, 0, 2.0 * x[0]),
        hess: |_, s, l, h| h.add(0, 0, 2.0 * s + 2.0 * l[0]),
        optima: vec![],
        note: "one infeasible nonlinear inequality",
    }
}

/// Two circle equalities that do not meet: `|x| = 1` and `|x − (3, 0)| = 1`.
fn disjoint_circles() -> Def {
    Def {
        name: "disjoint_circles",
        x0: vec![0.5, 1.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![1.0, 1.0],
        gu: vec![1.0, 1.0],
        f: |x| x[0] + x[1],
        grad: |_, g| g.fill(1.0),
        c: |x, c| {
            c[0] = x[0] * x[0] + x[1] * x[1];
            c[1] = (x[0] - 3.0).powi(2) + x[1] * x[1];
        },
        jac: |x, j| {
            j.add(0, 0, 2.0 * x[0]);
            j.add(0, 1, 2.0 * x[1]);
            j.add(1, 0, 2.0 * (x[0] - 3.0));
            j.add(1, 1, 2.0 * x[1]);
        },
        hess: |_, _, l, h| {
            h.add(0, 0, 2.0 * (l[0] + l[1]));
            h.add(1, 1, 2.0 * (l[0] + l[1]));
        },
        optima: vec![],
        note: "two incompatible nonlinear equalities",
    }
}

/// Two incompatible linear equalities `x1 + x2 = 1` and `x1 + x2 = 2` (rank-deficient
/// Jacobian).
fn parallel_planes() -> Def {
    Def {
        name: "parallel_planes",
        x0: vec![0.0, 0.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![1.0, 2.0],
        gu: vec![1.0, 2.0],
        f: |x| x[0] * x[0] + x[1] * x[1],
        grad: |x, g| {
            g[0] = 2.0 * x[0];
            g[1] = 2.0 * x[1];
        },
        c: |x, c| {
            c[0] = x[0] + x[1];
            c[1] = x[0] + x[1];
        },
        jac: |_, j| {
            for r in 0..2 {
                j.add(r, 0, 1.0);
                j.add(r, 1, 1.0);
            }
        },
        hess: |_, s, _, h| {
            h.add(0, 0, 2.0 * s);
            h.add(1, 1, 2.0 * s);
        },
        optima: vec![],
        note: "incompatible linear equalities",
    }
}

/// A linear system with bounds and no solution: `x ∈ [0, 1]³`, `x1 + x2 + x3 ≥ 2.5`,
/// `x1 + x2 ≤ 1`.
fn boxed_linear_system() -> Def {
    Def {
        name: "boxed_linear_system",
        x0: vec![0.5; 3],
        xl: vec![0.0; 3],
        xu: vec![1.0; 3],
        gl: vec![2.5, -INF],
        gu: vec![INF, 1.0],
        f: |x| x.iter().map(|v| (v - 0.2).powi(2)).sum(),
        grad: |x, g| {
            for (gi, v) in g.iter_mut().zip(x) {
                *gi = 2.0 * (v - 0.2);
            }
        },
        c: |x, c| {
            c[0] = x[0] + x[1] + x[2];
            c[1] = x[0] + x[1];
        },
        jac: |_, j| {
            for i in 0..3 {
                j.add(0, i, 1.0);
            }
            j.add(1, 0, 1.0);
            j.add(1, 1, 1.0);
        },
        hess: |_, s, _, h| {
            for i in 0..3 {
                h.add(i, i, 2.0 * s);
            }
        },
        optima: vec![],
        note: "infeasible linear inequalities with bounds",
    }
}

/// The unit disc and the half-plane `x1 + x2 ≥ 3` do not intersect.
fn disc_and_half_plane() -> Def {
    Def {
        name: "disc_and_half_plane",
        x0: vec![-1.0, 2.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![-INF, 3.0],
        gu: vec![1.0, INF],
        f: |x| x[0] - 2.0 * x[1],
        grad: |_, g| {
            g[0] = 1.0;
            g[1] = -2.0;
        },
        c: |x, c| {
            c[0] = x[0] * x[0] + x[1] * x[1];
            c[1] = x[0] + x[1];
        },
        jac: |x, j| {
            j.add(0, 0, 2.0 * x[0]);
            j.add(0, 1, 2.0 * x[1]);
            j.add(1, 0, 1.0);
            j.add(1, 1, 1.0);
        },
        hess: |_, _, l, h| {
            h.add(0, 0, 2.0 * l[0]);
            h.add(1, 1, 2.0 * l[0]);
        },
        optima: vec![],
        note: "convex but disjoint constraints",
    }
}

fn assert_detected(def: &Def) {
    if let Err(e) = verify_derivatives(def) {
        panic!("{e}");
    }
    let mut failures = Vec::new();
    for kind in [
        LinearSolverKind::SparseLdltPivoting,
        LinearSolverKind::DenseBunchKaufman,
    ] {
        let sol = solve(def, kind, false);
        let ok = matches!(sol.status, Status::LocallyInfeasible | Status::RestorationFailed);
        if !ok {
            eprintln!(
                "===== {} with {kind:?}: status {:?}\n===== solver log:",
                def.name, sol.status
            );
            let _ = solve(def, kind, true);
            failures.push(format!(
                "{} with {kind:?}: status {:?} after {} iterations (expected LocallyInfeasible or RestorationFailed)",
                def.name, sol.status, sol.stats.iterations
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn infeasible_square_plus_one() {
    assert_detected(&square_plus_one());
}

#[test]
fn infeasible_disjoint_circles() {
    assert_detected(&disjoint_circles());
}

#[test]
fn infeasible_parallel_planes() {
    assert_detected(&parallel_planes());
}

#[test]
fn infeasible_boxed_linear_system() {
    assert_detected(&boxed_linear_system());
}

#[test]
fn infeasible_disc_and_half_plane() {
    assert_detected(&disc_and_half_plane());
}

/// Whatever the solver returns on these, it must never be `Optimal` (a weaker statement than
/// the tests above, kept separate so that a wrong `Optimal` is named as such).
#[test]
fn infeasible_problems_are_never_optimal() {
    for def in [
        square_plus_one(),
        disjoint_circles(),
        parallel_planes(),
        boxed_linear_system(),
        disc_and_half_plane(),
    ] {
        let sol = nlp::Solver::new(nlp::Options::default())
            .unwrap()
            .solve(&mut DefProblem::new(&def));
        assert_ne!(
            sol.status,
            Status::Optimal,
            "{} reported optimal at {:?}",
            def.name,
            sol.x
        );
    }
}
