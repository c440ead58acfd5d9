//! The three linear solvers of `aaslip-nlp` on gait problems: the default sparse path with its
//! pivoting fallback must follow the dense Bunch–Kaufman (Optimal, no more iterations, the same
//! CoT), and the fixed order the gait problems use must reach the same optimum.
//! Run with `--release`: each solve takes milliseconds there (the dense ones longer).

mod common;

use common::{rel, targets};
use gait::{GaitSolver, Model, ModelParams, Transcription};
use nlp::LinearSolverKind;

fn solve(model: Model, kind: LinearSolverKind, p: &ModelParams, t: &gait::GaitTargets) -> gait::SolvedGait {
    let options = nlp::Options {
        linear_solver: kind,
        ..gait::default_solver_options()
    };
    GaitSolver::new(model, &Transcription::default(), options)
        .unwrap()
        .solve(p, t)
        .unwrap()
}

/// At the nominal gait and at (h 0.6, v 1.6, α 0, c 0.1), where a 2×2 pivot whose determinant
/// comes from cancellation once made the fallback stall (525 iterations, against the dense
/// solver's 18), for both models.
#[test]
fn the_pivoting_sparse_path_follows_the_dense_bunch_kaufman() {
    let slow = ModelParams {
        damping: 0.1,
        ..ModelParams::default()
    };
    let gaits = [
        (ModelParams::default(), gait::GaitTargets::default()),
        (slow, targets(0.6, 1.6, 0.0)),
    ];
    for model in [Model::Aslip, Model::Aaslip] {
        for (p, t) in &gaits {
            let dense = solve(model, LinearSolverKind::DenseBunchKaufman, p, t);
            let pivoting = solve(model, LinearSolverKind::SparseLdltPivoting, p, t);
            let fixed = solve(model, LinearSolverKind::SparseLdlt, p, t);
            let what = format!("{model} {t:?} c {}", p.damping);
            assert!(
                dense.is_optimal() && pivoting.is_optimal() && fixed.is_optimal(),
                "{what}"
            );
            assert!(
                pivoting.iterations <= dense.iterations,
                "{what}: pivoting {} iterations, dense {}",
                pivoting.iterations,
                dense.iterations
            );
            // The same path to rounding; the fixed order's δc > 0 path to the solver's accuracy.
            assert!(
                rel(pivoting.cot, dense.cot) < 1e-11,
                "{what}: {} {}",
                pivoting.cot,
                dense.cot
            );
            assert!(
                rel(fixed.cot, dense.cot) < 1e-7,
                "{what}: {} {}",
                fixed.cot,
                dense.cot
            );
        }
    }
}
