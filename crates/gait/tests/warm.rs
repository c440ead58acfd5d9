//! Warm starts: from a gait's own optimum, from a neighbour, from another model and from another
//! mesh; mismatched records are errors.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{rel, solver, targets};
use gait::{GaitProblem, GaitSpec, GaitTargets, Method, Model, ModelParams, Transcription};
use nlp::Problem;

/// A warm start from a gait's own optimum returns it at once; from a neighbour, it converges
/// to the neighbour's cold optimum.
#[test]
fn warm_starts() {
    let tr = Transcription::default();
    let mut s = solver(Model::Aaslip, &tr);
    let p = ModelParams::default();
    let a = s.solve(&p, &GaitTargets::default()).unwrap();
    let again = s.solve_warm(&p, &GaitTargets::default(), &a).unwrap();
    assert!(again.is_optimal());
    assert!(rel(again.cot, a.cot) < 1e-8);
    assert!(again.iterations < a.iterations);
    let next = targets(1.02, 1.0, 0.5);
    let warm = s.solve_warm(&p, &next, &a).unwrap();
    let cold = s.solve(&p, &next).unwrap();
    assert!(warm.is_optimal() && cold.is_optimal());
    assert!(rel(warm.cot, cold.cot) < 1e-6);
    assert!(warm.iterations < cold.iterations);
    // A record with an impossible mesh (say, edited by hand) is an error, not a panic.
    let mut broken = a.clone();
    broken.transcription.knots = 1;
    assert_eq!(
        s.solve_warm(&p, &next, &broken).unwrap_err().parameter(),
        Some("knots")
    );
    // Another collocation method is an error, not a bad start.
    let mut other = solver(
        Model::Aaslip,
        &Transcription {
            method: Method::HermiteSimpson,
            ..tr
        },
    );
    assert!(matches!(
        other.solve_warm(&p, &next, &a),
        Err(gait::GaitError::WarmStartMismatch { .. })
    ));
}

/// A gait on a coarse mesh, interpolated onto a finer one, starts near the fine optimum (much
/// nearer than the guess) and converges to the fine mesh's cold optimum, for both methods and
/// from either model.
#[test]
fn warm_starts_from_another_mesh() {
    let p = ModelParams::default();
    let t = targets(1.0, 1.2, 0.5);
    for method in [Method::Trapezoid, Method::HermiteSimpson] {
        let coarse_tr = Transcription {
            knots: 20,
            method,
            ..Transcription::default()
        };
        let fine_tr = Transcription {
            knots: 47,
            ..coarse_tr
        };
        for (from_model, model) in [(Model::Aaslip, Model::Aaslip), (Model::Aslip, Model::Aaslip)] {
            let from = solver(from_model, &coarse_tr).solve(&p, &t).unwrap();
            let mut fine = solver(model, &fine_tr);
            fine.set_continuation(None).unwrap();
            let cold = fine.solve(&p, &t).unwrap();
            assert!(from.is_optimal() && cold.is_optimal());
            // The mapped start against the guess, state by state at the knots.
            let problem = GaitProblem::new(&GaitSpec {
                model,
                params: p,
                targets: t,
                transcription: fine_tr,
            })
            .unwrap();
            let warm_start = problem.warm_start_from(&from).unwrap();
            let mut guess = vec![0.0; cold.raw.x.len()];
            problem.initial_point(&mut guess);
            let points = fine_tr.points();
            let nvp = (cold.raw.x.len() - 3) / points;
            // The six states of every point (controls may switch between knots).
            let dist = |x: &[f64]| {
                (0..points * nvp)
                    .filter(|i| i % nvp < 6)
                    .map(|i| (x[i] - cold.raw.x[i]).abs())
                    .fold(0.0, f64::max)
            };
            let stance = |x: &[f64]| x[x.len() - 3];
            // The models' optima differ: only a gait of the same model must start near.
            let same = from_model == model;
            assert!(
                !same || (stance(&warm_start.x) - cold.stance_time).abs() < 0.02 * cold.stance_time,
                "{method:?} {from_model}: T {} vs {}",
                stance(&warm_start.x),
                cold.stance_time
            );
            let (d_warm, d_guess) = (dist(&warm_start.x), dist(&guess));
            assert!(
                !same || d_warm < 0.15 * d_guess,
                "{method:?} {from_model}: mapped start {d_warm} from the optimum, guess {d_guess}"
            );
            let warm = fine.solve_warm(&p, &t, &from).unwrap();
            assert!(warm.is_optimal(), "{method:?} {from_model}: {}", warm.status);
            assert!(rel(warm.cot, cold.cot) < 1e-7, "{} vs {}", warm.cot, cold.cot);
            assert_eq!(warm.knots.len(), 47);
        }
    }
}
