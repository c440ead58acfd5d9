//! The gaits the benchmarks and the profiling examples share.
#![allow(dead_code)] // Each includer uses a part.

use gait::{GaitTargets, ModelParams};

/// Apex height, apex velocity, α and damping of 9 gaits spanning the paper's range (apex
/// heights 0.6–1.2 with the band at 0.95, velocities 0.6–1.6, α 0–1, damping 0.1–0.8).
pub const RANGE_GAITS: [(f64, f64, f64, f64); 9] = [
    (0.6, 1.0, 0.5, 0.4),
    (0.8, 0.6, 0.0, 0.1),
    (0.9, 1.6, 1.0, 0.8),
    (0.95, 1.0, 0.0, 0.4),
    (0.97, 1.2, 0.5, 0.8),
    (1.0, 1.0, 0.5, 0.4),
    (1.05, 0.8, 1.0, 0.1),
    (1.1, 1.2, 0.0, 0.4),
    (1.2, 1.0, 0.5, 0.4),
];

/// The nominal model with damping `damping`, and the targets `(h, v, α)`.
pub fn gait(apex_height: f64, apex_velocity: f64, alpha: f64, damping: f64) -> (ModelParams, GaitTargets) {
    (
        ModelParams {
            damping,
            ..ModelParams::default()
        },
        GaitTargets {
            apex_height,
            apex_velocity,
            alpha,
        },
    )
}
