//! Synthetic data for tests.
#![allow(missing_docs)]

use gait::{KnotRecord, Model, ModelParams, SolvedGait, Transcription};

/// A made-up but self-consistent stance: the body swings over the foot on a circle-ish arc.
pub fn synthetic(model: Model) -> SolvedGait {
    let n = 30;
    let t_total = 0.8;
    let knots: Vec<KnotRecord> = (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            let t = t_total * s;
            let x = -0.35 + 0.7 * s;
            let y = 0.93 - 0.08 * (std::f64::consts::PI * s).sin();
            let tau = if model == Model::Aaslip {
                -0.02 * (std::f64::consts::PI * s).sin()
            } else {
                0.0
            };
            let f = 2.5 * (std::f64::consts::PI * s).sin();
            KnotRecord {
                t,
                x,
                y,
                vx: 1.0,
                vy: -0.3 * (std::f64::consts::PI * s).cos(),
                r0: (x * x + y * y).sqrt() - 0.05 * (std::f64::consts::PI * s).sin(),
                r0_dot: 0.0,
                r0_ddot: if s < 0.5 { -1.0 } else { 1.0 },
                tau,
                leg_force: f,
                cop: if f > 0.0 { -tau / (f * y) } else { 0.0 },
            }
        })
        .collect();
    SolvedGait {
        model,
        status: nlp::Status::Optimal,
        solver_stats: nlp::Statistics::default(),
        polished: false,
        continued_from: None,
        cot: 0.05,
        energy: 0.05,
        distance: 1.0,
        stance_time: t_total,
        apex_height: 1.0,
        apex_velocity: 1.0,
        alpha: 0.5,
        params: ModelParams::default(),
        transcription: Transcription::default(),
        iterations: 20,
        solve_seconds: 0.1,
        max_constraint_violation: 0.0,
        start: gait::Start::Cold,
        verification: None,
        knots,
        raw: gait::RawPoint::default(),
    }
}
