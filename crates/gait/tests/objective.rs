//! The smoothed objective against the exact (slack) one: the same optima up to the smoothing's
//! bias, and cold smoothed solves through the exact program.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{solver, targets};
use gait::{GaitTargets, Model, ModelParams, Objective, SolvedGait, Transcription};

/// `smooth`'s CoT lies above `exact`'s by at most the smoothing's bias bound (below), give or
/// take `rel_tol` of the CoT for the solvers' own errors.
fn within_smoothing_bias(
    exact: &SolvedGait,
    smooth: &SolvedGait,
    tr: &Transcription,
    rel_tol: f64,
    what: &str,
) {
    let p = &exact.params;
    let bias = tr.smoothing_epsilon * exact.stance_time / (p.mass * p.gravity * exact.distance);
    let diff = smooth.cot - exact.cot;
    let solver_tol = rel_tol * exact.cot;
    assert!(
        -solver_tol <= diff && diff <= bias + solver_tol,
        "{what}: slack {} smooth {} (bias bound {bias})",
        exact.cot,
        smooth.cot
    );
}

/// The smoothed objective's optimum is the exact one's, up to the smoothing's own bias: for any
/// trajectory `(z + sqrt(z² + ε²))/2 − max(0, z) ∈ (0, ε/2]`, so with two terms the smoothed
/// CoT exceeds the exact one by at most `ε T / (m g d)`. The smooth solves start from the slack
/// optimum (see `smooth_cold_solves_converge` for cold starts).
#[test]
fn slack_and_smooth_agree() {
    let slack = Transcription::default();
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..Transcription::default()
    };
    let p = ModelParams::default();
    for model in [Model::Aslip, Model::Aaslip] {
        let (mut a, mut b) = (solver(model, &slack), solver(model, &smooth));
        for t in [
            targets(1.0, 1.0, 0.5),
            targets(0.9, 1.2, 0.0),
            targets(1.1, 0.8, 1.0),
        ] {
            let ga = a.solve(&p, &t).unwrap();
            let gb = b.solve_warm(&p, &t, &ga).unwrap();
            assert!(
                ga.is_optimal() && gb.is_optimal(),
                "{model} {t:?}: {} / {}",
                ga.status,
                gb.status
            );
            within_smoothing_bias(&ga, &gb, &smooth, 1e-7, &format!("{model} {t:?}"));
        }
    }
}

/// At the band's centre the smoothed ASLIP problem is badly conditioned: its solve used to reach
/// the optimum to about 1e-8, stall in the line search and wander through 3000 restoration
/// iterations from a feasible point. It now stops at that point as `acceptable` (or converges),
/// quickly, within the smoothing's bias of the exact optimum.
#[test]
fn stalled_smooth_solve_stops_at_the_acceptable_point() {
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..Transcription::default()
    };
    let p = ModelParams::default();
    let (mut a, mut b) = (
        solver(Model::Aslip, &Transcription::default()),
        solver(Model::Aslip, &smooth),
    );
    for alpha in [0.0, 0.5, 1.0] {
        let t = targets(0.95, 1.0, alpha);
        let ga = a.solve(&p, &t).unwrap();
        let gb = b.solve(&p, &t).unwrap();
        assert!(ga.is_optimal(), "slack α = {alpha}: {}", ga.status);
        assert!(
            matches!(gb.status, nlp::Status::Optimal | nlp::Status::Acceptable),
            "smooth α = {alpha}: {} after {} iterations",
            gb.status,
            gb.iterations
        );
        assert!(gb.iterations < 200, "α = {alpha}: {} iterations", gb.iterations);
        assert!(
            gb.max_constraint_violation <= 1e-9,
            "α = {alpha}: {}",
            gb.max_constraint_violation
        );
        // An acceptable point carries the looser tolerance's error.
        within_smoothing_bias(&ga, &gb, &smooth, 1e-6, &format!("α = {alpha}"));
    }
}

/// Cold solves with the paper's smoothing (`ε = 1e-6`), through the exact program's optimum.
#[test]
fn smooth_cold_solves_converge() {
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..Transcription::default()
    };
    for model in [Model::Aslip, Model::Aaslip] {
        let g = solver(model, &smooth)
            .solve(&ModelParams::default(), &GaitTargets::default())
            .unwrap();
        assert!(g.is_optimal(), "{model}: {}", g.status);
    }
}
