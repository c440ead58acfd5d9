//! The collocation's accuracy: the verification by simulation as knots are added, and
//! Hermite–Simpson against the trapezoid.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{rel, solver};
use gait::{GaitTargets, Method, Model, ModelParams, Transcription};

/// Simulating the optimized controls reproduces the gait better and better as knots are added.
#[test]
fn verification_errors_shrink_with_knots() {
    for method in [Method::Trapezoid, Method::HermiteSimpson] {
        let mut last: Option<(f64, f64, f64)> = None;
        for knots in [15, 30, 60] {
            let tr = Transcription {
                knots,
                method,
                ..Transcription::default()
            };
            let g = solver(Model::Aaslip, &tr)
                .solve(&ModelParams::default(), &GaitTargets::default())
                .unwrap();
            assert!(g.is_optimal(), "{method:?} N = {knots}: {}", g.status);
            let v = g.verification.unwrap();
            let now = (
                v.apex_height_error.abs(),
                v.apex_velocity_error.abs(),
                v.max_state_deviation,
            );
            if let Some(prev) = last {
                assert!(
                    now.0 < prev.0 && now.1 < prev.1 && now.2 < prev.2,
                    "{method:?} N = {knots}: {now:?} vs {prev:?}"
                );
            }
            last = Some(now);
        }
    }
}

/// Hermite–Simpson is more accurate than the trapezoid at the same mesh, and both agree on the
/// optimum to the trapezoid's accuracy.
#[test]
fn hermite_simpson_agrees_and_is_more_accurate() {
    let trap = solver(Model::Aslip, &Transcription::default())
        .solve(&ModelParams::default(), &GaitTargets::default())
        .unwrap();
    let hs_tr = Transcription {
        method: Method::HermiteSimpson,
        ..Transcription::default()
    };
    let hs = solver(Model::Aslip, &hs_tr)
        .solve(&ModelParams::default(), &GaitTargets::default())
        .unwrap();
    assert!(trap.is_optimal() && hs.is_optimal());
    assert!(rel(hs.cot, trap.cot) < 1e-2, "{} vs {}", hs.cot, trap.cot);
    let (vt, vh) = (trap.verification.unwrap(), hs.verification.unwrap());
    assert!(vh.max_state_deviation < vt.max_state_deviation);
    assert_eq!(hs.knots.len(), 30);
}
