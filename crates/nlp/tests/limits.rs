//! Per-call limits: `Solver::solve_with` gives, bit for bit, what a solver whose options hold
//! those limits gives, and leaves the solver's options alone.

mod common;

use common::{fingerprint, hs_problems, DefProblem};
use nlp::{Limits, LinearSolverKind, Options, Solver, Status, WarmStart};

/// Limits that change the path: a loose tolerance (and with it the barrier parameter's
/// floor), an iteration limit that cuts most solves short, and an immediate time limit.
fn limit_sets() -> Vec<Limits> {
    let d = Limits::of(&Options::default());
    vec![
        Limits { tol: 1e-3, ..d },
        Limits { max_iter: 4, ..d },
        Limits {
            tol: 1e-5,
            max_iter: 9,
            ..d
        },
        Limits {
            max_wall_time: 0.0,
            ..d
        },
    ]
}

/// Fresh solvers, and two solvers kept across the whole sequence of solves (the analysis
/// they cache, and what it remembers of `δc`, included): one passes the limits per call, the
/// other has its options set to them before each solve.
#[test]
fn solve_with_limits_equals_a_solve_with_options_set_to_them() {
    let mut restored = 0;
    for kind in [
        LinearSolverKind::SparseLdltPivoting,
        LinearSolverKind::DenseBunchKaufman,
    ] {
        let base = Options {
            linear_solver: kind,
            ..Options::default()
        };
        let mut per_call = Solver::new(base.clone()).unwrap();
        let mut mutated = Solver::new(base.clone()).unwrap();
        for def in hs_problems::all() {
            for limits in limit_sets() {
                let set = Options {
                    tol: limits.tol,
                    max_iter: limits.max_iter,
                    max_wall_time: limits.max_wall_time,
                    ..base.clone()
                };
                let case = format!("{} {kind:?} {limits:?}", def.name);
                let fresh = Solver::new(set.clone())
                    .unwrap()
                    .solve(&mut DefProblem::new(&def));
                let fresh_with = Solver::new(base.clone())
                    .unwrap()
                    .solve_with(&mut DefProblem::new(&def), None, &limits)
                    .unwrap();
                assert_eq!(fingerprint(&fresh_with), fingerprint(&fresh), "fresh: {case}");
                mutated.set_options(set).unwrap();
                let expected = mutated.solve(&mut DefProblem::new(&def));
                let got = per_call
                    .solve_with(&mut DefProblem::new(&def), None, &limits)
                    .unwrap();
                assert_eq!(fingerprint(&got), fingerprint(&expected), "kept: {case}");
                assert_eq!(per_call.options(), &base, "solve_with leaves the options alone");
                restored += usize::from(got.stats.restoration_iterations > 0);
            }
        }
    }
    // The restoration phase sees the limits too.
    assert!(restored > 0, "no solve went through the restoration phase");
}

#[test]
fn warm_solve_with_limits_equals_a_warm_solve_with_options_set_to_them() {
    let def = hs_problems::hs071();
    let cold = Solver::new(Options::default())
        .unwrap()
        .solve(&mut DefProblem::new(&def));
    assert_eq!(cold.status, Status::Optimal);
    let warm = WarmStart {
        mu: Some(1e-6),
        ..WarmStart::from_solution(&cold)
    };
    let mut shared = Solver::new(Options::default()).unwrap();
    for limits in limit_sets() {
        let set = Options {
            tol: limits.tol,
            max_iter: limits.max_iter,
            max_wall_time: limits.max_wall_time,
            ..Options::default()
        };
        let expected = Solver::new(set)
            .unwrap()
            .solve_warm(&mut DefProblem::new(&def), &warm);
        let got = shared
            .solve_with(&mut DefProblem::new(&def), Some(&warm), &limits)
            .unwrap();
        assert_eq!(fingerprint(&got), fingerprint(&expected), "{limits:?}");
    }
}

#[test]
fn invalid_limits_are_refused_naming_the_limit() {
    let d = Limits::of(&Options::default());
    let mut solver = Solver::new(Options::default()).unwrap();
    for (limits, option) in [
        (Limits { tol: 0.0, ..d }, "tol"),
        (Limits { tol: -1e-8, ..d }, "tol"),
        (Limits { tol: f64::NAN, ..d }, "tol"),
        (
            Limits {
                max_wall_time: f64::NAN,
                ..d
            },
            "max_wall_time",
        ),
    ] {
        assert_eq!(limits.check().map_err(|e| e.option()), Err(option));
        let e = solver
            .solve_with(&mut DefProblem::new(&hs_problems::hs071()), None, &limits)
            .err();
        assert_eq!(e.map(|e| e.option()), Some(option), "{limits:?}");
    }
    assert!(d.check().is_ok());
}
