//! Cold solves: convergence over the paper's ranges, a status (not an error) for unreachable
//! targets, and reused solvers that match fresh ones bit for bit.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{solver, targets};
use gait::{GaitTargets, Model, ModelParams, Transcription};

/// Cold solves converge over the paper's ranges (apex height 0.6–1.2, velocity 0.6–1.6, α 0–1,
/// damping 0.1–0.8), except where no gait exists within the force bound (apex height 1.2 at the
/// highest speeds).
#[test]
fn cold_solves_converge_across_the_paper_ranges() {
    let tr = Transcription::default();
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = solver(model, &tr);
        for h in [0.6, 0.8, 0.95, 1.1, 1.2] {
            for v in [0.6, 1.0, 1.6] {
                if h > 1.15 && v > 1.5 {
                    continue;
                }
                for alpha in [0.0, 0.5, 1.0] {
                    for c in [0.1, 0.8] {
                        let p = ModelParams {
                            damping: c,
                            ..ModelParams::default()
                        };
                        let g = s.solve(&p, &targets(h, v, alpha)).unwrap();
                        assert!(
                            g.is_optimal(),
                            "{model} h {h} v {v} α {alpha} c {c}: {}",
                            g.status
                        );
                        assert!(g.max_constraint_violation < 1e-8);
                    }
                }
            }
        }
    }
}

/// Targets no gait reaches (far beyond the force bound) end with a failure status, not an error.
#[test]
fn unreachable_targets_report_a_status() {
    let tr = Transcription {
        knots: 10,
        ..Transcription::default()
    };
    let g = solver(Model::Aslip, &tr)
        .solve(&ModelParams::default(), &targets(1.0, 10.0, 0.5))
        .unwrap();
    assert!(!g.is_optimal());
}

/// A solver reused over many gaits returns, bit for bit, what a fresh solver returns for each:
/// a sweep's results then do not depend on which thread solved which point before. Also with
/// the mesh continuation, whose coarse solver is reused too.
#[test]
fn reused_solvers_match_fresh_ones_bit_for_bit() {
    let gaits = [
        (0.62, 1.4, 0.9, 0.2),
        (0.95, 1.0, 0.0, 0.4),
        (1.17, 0.7, 0.3, 0.7),
        (0.85, 1.1, 0.6, 0.1),
        (1.03, 1.5, 0.1, 0.5),
    ];
    for (model, knots) in [(Model::Aslip, 30), (Model::Aaslip, 30), (Model::Aaslip, 120)] {
        let tr = Transcription {
            knots,
            ..Transcription::default()
        };
        let mut reused = solver(model, &tr);
        for (h, v, alpha, c) in gaits {
            let p = ModelParams {
                damping: c,
                ..ModelParams::default()
            };
            let t = targets(h, v, alpha);
            let a = reused.solve(&p, &t).unwrap();
            let b = solver(model, &tr).solve(&p, &t).unwrap();
            assert!(a.is_optimal(), "{model} N {knots} h {h}: {}", a.status);
            assert_eq!(a.raw, b.raw, "{model} N {knots} h {h}");
            assert_eq!(a.iterations, b.iterations, "{model} N {knots} h {h}");
        }
    }
}

/// An iteration cap bounds every solve until it is lifted, without touching the options.
#[test]
fn an_iteration_cap_bounds_each_solve() {
    let tr = Transcription::default();
    let (p, t) = (ModelParams::default(), GaitTargets::default());
    let mut s = solver(Model::Aslip, &tr);
    let full = s.solve(&p, &t).unwrap();
    assert!(full.is_optimal() && full.iterations > 5, "{}", full.iterations);
    s.set_iteration_cap(Some(5));
    assert_eq!(s.iteration_cap(), Some(5));
    let capped = s.solve(&p, &t).unwrap();
    assert_eq!(capped.status, nlp::Status::IterationLimit);
    assert!(capped.iterations <= 5);
    let far = GaitTargets {
        apex_height: 1.1,
        ..t
    };
    let warm = s.solve_warm(&p, &far, &full).unwrap();
    assert!(warm.iterations <= 5);
    s.set_iteration_cap(None);
    assert_eq!(s.solve(&p, &t).unwrap().cot, full.cot);
}
