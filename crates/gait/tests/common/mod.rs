//! Helpers the gait integration tests share.
#![allow(dead_code)] // Each test file uses a part.

use gait::{GaitSolver, GaitTargets, Model, SolvedGait, Transcription};

/// Relative difference of `a` from `b`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Gait targets.
pub fn targets(apex_height: f64, apex_velocity: f64, alpha: f64) -> GaitTargets {
    GaitTargets {
        apex_height,
        apex_velocity,
        alpha,
    }
}

/// A gait solver with the default settings.
pub fn solver(model: Model, tr: &Transcription) -> GaitSolver {
    GaitSolver::new(model, tr, gait::default_solver_options()).unwrap()
}

/// Assert that two solves ended bit for bit alike: status, CoT, iterations and raw point.
pub fn assert_same_solve(a: &SolvedGait, b: &SolvedGait, what: &str) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(a.status, b.status, "{what}: status");
    assert_eq!(
        a.cot.to_bits(),
        b.cot.to_bits(),
        "{what}: cot {} vs {}",
        a.cot,
        b.cot
    );
    assert_eq!(a.iterations, b.iterations, "{what}: iterations");
    assert_eq!(bits(&a.raw.x), bits(&b.raw.x), "{what}: raw x");
}
