//! Solver options the gait solver refuses: when built, and when replaced between solves.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{assert_same_solve, solver};
use gait::{GaitError, GaitSolver, GaitTargets, Model, ModelParams, Objective, Transcription};

/// Options with a negative convergence tolerance.
fn bad_options() -> nlp::Options {
    nlp::Options {
        tol: -1.0,
        ..gait::default_solver_options()
    }
}

/// A solver built with an option the interior-point solver refuses is an error naming the
/// option, for either objective (the smoothed one builds a second stage).
#[test]
fn a_bad_option_is_refused_when_building() {
    for objective in [Objective::Slack, Objective::Smooth] {
        let tr = Transcription {
            objective,
            ..Transcription::default()
        };
        match GaitSolver::new(Model::Aslip, &tr, bad_options()) {
            Err(e @ GaitError::InvalidOptions(_)) => {
                assert_eq!(e.parameter(), Some("tol"), "{objective:?}: {e}");
            }
            Err(e) => panic!("{objective:?}: wrong error {e}"),
            Ok(_) => panic!("{objective:?}: tol = -1 accepted"),
        }
    }
}

/// Replacing the options with a refused set is an error naming the option and keeps the old
/// options: the next solve equals one made before, bit for bit.
#[test]
fn a_bad_option_is_refused_between_solves() {
    let (p, t) = (ModelParams::default(), GaitTargets::default());
    let mut s = solver(Model::Aaslip, &Transcription::default());
    let before = s.solve(&p, &t).unwrap();
    let e = s.set_options(bad_options()).unwrap_err();
    assert!(matches!(e, GaitError::InvalidOptions(_)), "{e}");
    assert_eq!(e.parameter(), Some("tol"));
    assert_eq!(s.options(), &gait::default_solver_options());
    let after = s.solve(&p, &t).unwrap();
    assert!(after.is_optimal(), "{}", after.status);
    assert_same_solve(&before, &after, "after a refused set_options");
}
