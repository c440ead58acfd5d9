//! The solved-gait record.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::solver;
use gait::{GaitTargets, Model, ModelParams, SolvedGait, Transcription};

/// The solved-gait record survives a JSON round trip.
#[test]
fn solved_gait_json_round_trip() {
    let tr = Transcription {
        knots: 10,
        ..Transcription::default()
    };
    let g = solver(Model::Aslip, &tr)
        .solve(&ModelParams::default(), &GaitTargets::default())
        .unwrap();
    let text = serde_json::to_string(&g).unwrap();
    let back: SolvedGait = serde_json::from_str(&text).unwrap();
    assert_eq!(back.status, g.status);
    assert_eq!(back.knots.len(), g.knots.len());
    // serde_json reads floats back to within an ulp or so.
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    for (a, b) in back.knots.iter().zip(&g.knots) {
        assert!(close(a.x, b.x) && close(a.vy, b.vy) && close(a.leg_force, b.leg_force) && close(a.t, b.t));
    }
    assert!(back.raw.x.iter().zip(&g.raw.x).all(|(a, b)| close(*a, *b)));
    assert!(back
        .raw
        .lambda
        .iter()
        .zip(&g.raw.lambda)
        .all(|(a, b)| close(*a, *b)));
    assert!(close(back.cot, g.cot));
    assert!(text.contains("\"status\":\"optimal\""));
}

/// A gait's family is read from its own touchdown and liftoff velocities, in units of
/// `sqrt(l0 / g)`.
#[test]
fn family_from_the_solution() {
    let tr = Transcription {
        knots: 10,
        ..Transcription::default()
    };
    let mut g = solver(Model::Aslip, &tr)
        .solve(&ModelParams::default(), &GaitTargets::default())
        .unwrap();
    let (td, lo) = (g.knots[0].vy, g.knots[tr.knots - 1].vy);
    assert!(td < 0.0 && lo > 0.0, "the nominal gait has a flight phase");
    assert_eq!(g.flight_time(), (lo - td) / g.params.gravity);
    assert_eq!(g.family(), gait::Family::Aerial);
    g.knots[0].vy = -0.4e-6;
    g.knots[tr.knots - 1].vy = 0.4e-6;
    assert_eq!(g.family(), gait::Family::Grounded);
    // Four times the gravity halves the time unit: the same flight time is now aerial.
    g.params.gravity = 4.0;
    g.knots[0].vy = -1.6e-6;
    g.knots[tr.knots - 1].vy = 1.6e-6;
    assert_eq!(g.family(), gait::Family::Aerial);
    // One part of the flight alone: lifting off at the apex, or touching down there.
    g.params.gravity = 1.0;
    g.knots[0].vy = -0.1;
    g.knots[tr.knots - 1].vy = 0.2e-6;
    assert_eq!(g.family(), gait::Family::LiftoffAtApex);
    assert_eq!(g.flight_parts(), (0.1, 0.2e-6));
    g.knots[0].vy = -0.2e-6;
    g.knots[tr.knots - 1].vy = 0.1;
    assert_eq!(g.family(), gait::Family::TouchdownAtApex);
    g.knots[0].vy = -0.6e-6;
    g.knots[tr.knots - 1].vy = 0.6e-6;
    assert_eq!(g.family(), gait::Family::Aerial);
    for f in gait::Family::ALL {
        assert_eq!(f.as_str().parse::<gait::Family>(), Ok(f));
        assert_eq!(f.has_flight(), f != gait::Family::Grounded);
        assert_eq!(f.coarse().has_flight(), f.has_flight());
    }
    assert_eq!(gait::Family::LiftoffAtApex.coarse(), gait::Family::Aerial);
    assert_eq!("grounded".parse::<gait::Family>(), Ok(gait::Family::Grounded));
    assert!("flying".parse::<gait::Family>().is_err());
}
