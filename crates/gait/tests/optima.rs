//! Properties of the optimal gaits: flight appears at the transition, and the cost of transport
//! does not depend on the units.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{rel, solver, targets};
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};

/// Below the transition the optimal gaits have almost no flight (touchdown a hair below the
/// apex: grounded running); above it a real aerial phase.
#[test]
fn flight_appears_at_the_transition() {
    let mut s = solver(Model::Aslip, &Transcription::default());
    let drop = |s: &mut GaitSolver, h: f64| {
        let g = s.solve(&ModelParams::default(), &targets(h, 1.0, 0.0)).unwrap();
        assert!(g.is_optimal());
        let td = g.knots[0];
        assert!(td.x < 0.0 && g.knots[29].x > 0.0 && td.vy <= 0.0);
        h - td.y
    };
    for h in [0.7, 0.8, 0.9] {
        let d = drop(&mut s, h);
        assert!(d < 0.005, "h = {h}: flight drop {d}");
    }
    for h in [1.0, 1.1] {
        let d = drop(&mut s, h);
        assert!(d > 0.05, "h = {h}: flight drop {d}");
    }
}

/// Dimensional consistency: the nominal gait in SI-like units (70 kg, 9.81 m/s², 0.9 m legs,
/// every parameter scaled accordingly) has the same cost of transport.
#[test]
fn dimensional_scaling_leaves_the_cot_unchanged() {
    let (m, g, l0) = (70.0, 9.81, 0.9);
    let s = f64::sqrt(g * l0);
    let p = ModelParams {
        mass: m,
        gravity: g,
        leg_length: l0,
        stiffness: 20.0 * m * g / l0,
        damping: 0.4 * m * g / s,
        foot_length: 0.15 * l0,
        r_leg: 0.028 * s / (m * g),
        r_ankle: 0.5 * s / (m * g * l0 * l0),
    };
    let t = targets(l0, s, 0.5);
    for model in [Model::Aslip, Model::Aaslip] {
        let nominal = solver(model, &Transcription::default())
            .solve(&ModelParams::default(), &GaitTargets::default())
            .unwrap();
        let scaled = solver(model, &Transcription::default()).solve(&p, &t).unwrap();
        assert!(
            nominal.is_optimal() && scaled.is_optimal(),
            "{model}: {}",
            scaled.status
        );
        assert!(
            rel(scaled.cot, nominal.cot) < 1e-6,
            "{model}: {} vs {}",
            scaled.cot,
            nominal.cot
        );
        assert!(rel(scaled.stance_time, nominal.stance_time * (l0 / g).sqrt()) < 1e-5);
        assert!(rel(scaled.distance, nominal.distance * l0) < 1e-5);
    }
}
