//! Mesh continuation: the direct solve's optimum, one iteration budget for every stage, and
//! refused coarse meshes.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{assert_same_solve, rel, solver, targets};
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Objective, Transcription, UtilitySolver};

/// Cold solves on a fine mesh go through a coarse one by default and reach the direct
/// solve's optimum.
#[test]
fn mesh_continuation_reaches_the_direct_optimum() {
    let tr = Transcription {
        knots: 160,
        ..Transcription::default()
    };
    assert_eq!(gait::default_coarse_knots(160), Some(32));
    assert_eq!(gait::default_coarse_knots(99), None);
    assert_eq!(gait::default_coarse_knots(100), Some(30));
    assert_eq!(gait::default_coarse_knots(2000), Some(400));
    for model in [Model::Aslip, Model::Aaslip] {
        let mut cont = solver(model, &tr);
        assert_eq!(cont.continuation(), Some(32));
        let mut direct = solver(model, &tr);
        direct.set_continuation(None).unwrap();
        assert_eq!(direct.continuation(), None);
        for (h, v, alpha, c) in [(0.6, 1.0, 0.5, 0.4), (0.95, 1.0, 0.0, 0.4), (1.1, 1.2, 1.0, 0.8)] {
            let p = ModelParams {
                damping: c,
                ..ModelParams::default()
            };
            let a = cont.solve(&p, &targets(h, v, alpha)).unwrap();
            let b = direct.solve(&p, &targets(h, v, alpha)).unwrap();
            assert!(
                a.is_optimal() && b.is_optimal(),
                "{model} h {h}: {} / {}",
                a.status,
                b.status
            );
            assert_eq!(a.continued_from, Some(32));
            assert_eq!(b.continued_from, None);
            assert_eq!(a.start, gait::Start::Cold);
            assert!(rel(a.cot, b.cot) < 1e-7, "{model} h {h}: {} vs {}", a.cot, b.cot);
            // The iterations include the coarse solve's.
            assert!(a.iterations > a.solver_stats.iterations);
        }
    }
    // The smoothed objective continues its exact first solve.
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..tr
    };
    let mut s = solver(Model::Aslip, &smooth);
    assert_eq!(s.continuation(), Some(32));
    let g = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
    assert!(g.is_optimal(), "{}", g.status);
    assert_eq!(g.continued_from, Some(32));
    // A polished gait keeps the record of it, and so does the utility's kept cold solve.
    let mut c = solver(Model::Aslip, &tr);
    let g = c.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
    let q = c.polish(&g, 1e-10).unwrap().unwrap();
    assert!(q.polished);
    assert_eq!(q.continued_from, Some(32));
    let mut u = UtilitySolver::new(&tr, gait::default_solver_options()).unwrap();
    let r = u
        .compute(&ModelParams::default(), &GaitTargets::default(), None)
        .unwrap();
    for kept in [&r.aslip, &r.aaslip] {
        assert!(kept.polished);
        if kept.start == gait::Start::Cold {
            assert_eq!(kept.continued_from, Some(32));
        }
    }
}

/// The iteration limit bounds all the stages of a cold solve together.
#[test]
fn the_iteration_limit_covers_every_stage() {
    let tr = Transcription {
        knots: 160,
        ..Transcription::default()
    };
    for (model, objective) in [
        (Model::Aslip, Objective::Slack),
        (Model::Aaslip, Objective::Smooth),
    ] {
        let tr = Transcription { objective, ..tr };
        let options = nlp::Options {
            max_iter: 12,
            ..gait::default_solver_options()
        };
        let mut s = GaitSolver::new(model, &tr, options.clone()).unwrap();
        let g = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
        assert!(
            g.iterations <= 12,
            "{model} {objective:?}: {} iterations",
            g.iterations
        );
        assert_eq!(g.status, nlp::Status::IterationLimit, "{model} {objective:?}");
        // The stages' shares of the limit do not outlive the solve: the same solver solves
        // again exactly as a fresh one with the same options.
        let again = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
        let fresh = GaitSolver::new(model, &tr, options)
            .and_then(|mut f| f.solve(&ModelParams::default(), &GaitTargets::default()))
            .unwrap();
        assert_same_solve(&again, &fresh, &format!("{model} {objective:?}"));
    }
}

/// A continuation from a mesh that is not coarser, or too coarse to hold a gait, is refused.
#[test]
fn bad_coarse_meshes_are_refused() {
    let mut s = solver(Model::Aslip, &Transcription::default());
    for c in [0, 2, 30, 31] {
        let e = s.set_continuation(Some(c)).unwrap_err();
        assert_eq!(e.parameter(), Some("coarse_knots"), "{c}");
    }
    s.set_continuation(Some(10)).unwrap();
    assert_eq!(s.continuation(), Some(10));
    let g = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
    assert!(g.is_optimal());
    assert_eq!(g.continued_from, Some(10));
}
