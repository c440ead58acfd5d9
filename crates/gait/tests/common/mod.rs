//! Helpers the gait integration tests share.
#![allow(dead_code)] // Each test file uses a part.

use gait::{GaitSolver, GaitTargets, Model, Transcription};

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
