//! Issue 10, Fig. 5a along α = 0.9: the ASLIP's CoT jumps near h = 0.9655 (v 1, c 0.4). Below,
//! its best gait lifts off at the apex itself and flies only down to touchdown
//! (`liftoff-at-apex`), its leg actuator pushing at `+g` for a short arc after touchdown and then
//! pulling at `−g`; the push arc shrinks as the apex rises and the gait ends where it vanishes.
//! Above, the ASLIP's best is a gait with flight both ways (`aerial`), far costlier, while the
//! AASLIP keeps lifting off at the apex: a change of the ASLIP's family, not a missed optimum.
//! A dense multi-start computed here (every guess and both models' optima at nearby targets as
//! warm starts, and a continuation in steps of 1e-5) finds no better ASLIP gait than the
//! utility's.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{solver, targets};
use gait::{Family, GaitTargets, Guess, Model, ModelParams, SolvedGait, Transcription, UtilitySolver};

const ALPHA: f64 = 0.9;
// Inputs, not results: two apex heights 2e-4 apart on either side of the change that the
// refinement brackets there (Fig. 5a's jump near 0.9655). The test does not trust them: it
// asserts the families on both sides itself, so a change that moved out of [BELOW, ABOVE]
// fails the first test rather than passing unnoticed. Locating the change here instead would
// take a bisection of full utility solves (about fourteen) for the same two points.
const BELOW: f64 = 0.9654;
const ABOVE: f64 = 0.9656;

fn utility(h: f64) -> gait::UtilityResult {
    let mut u = UtilitySolver::new(&Transcription::default(), gait::default_solver_options()).unwrap();
    u.compute(&ModelParams::default(), &targets(h, 1.0, ALPHA), None)
        .unwrap()
}

/// Knots where the leg actuator is at `+g` (within 1e-4 g).
fn pushing(g: &SolvedGait) -> usize {
    g.knots
        .iter()
        .filter(|k| k.r0_ddot >= (1.0 - 1e-4) * g.params.gravity)
        .count()
}

#[test]
fn the_aslip_liftoff_at_apex_gait_ends_and_the_family_changes() {
    let (lo, hi) = (utility(BELOW), utility(ABOVE));
    assert!(lo.is_optimal() && hi.is_optimal());
    assert_eq!(lo.aslip.family(), Family::LiftoffAtApex);
    assert_eq!(lo.aaslip.family(), Family::LiftoffAtApex);
    assert_eq!(hi.aslip.family(), Family::Aerial);
    assert_eq!(hi.aaslip.family(), Family::LiftoffAtApex);
    // The ASLIP's CoT jumps (the AASLIP's does not): U steps up across the change.
    assert!(
        hi.aslip.cot > 1.2 * lo.aslip.cot,
        "{} {}",
        lo.aslip.cot,
        hi.aslip.cot
    );
    assert!((hi.aaslip.cot - lo.aaslip.cot).abs() < 0.01 * lo.aaslip.cot);
    assert!(hi.utility_percent.unwrap() > lo.utility_percent.unwrap() + 10.0);
    // Below the change the liftoff-at-apex ASLIP still pushes at +g after touchdown.
    assert!(pushing(&lo.aslip) >= 1, "{}", pushing(&lo.aslip));
}

#[test]
fn no_start_finds_a_better_aslip_gait_above_the_change() {
    let kept = utility(ABOVE).aslip;
    let p = ModelParams::default();
    let tr = Transcription::default();
    let (mut a, mut b, mut w) = (
        solver(Model::Aslip, &tr),
        solver(Model::Aaslip, &tr),
        solver(Model::Aslip, &tr),
    );
    // Starts that head for `infeasible` would otherwise spend thousands of iterations.
    for s in [&mut a, &mut b, &mut w] {
        s.set_iteration_cap(Some(gait::EXTRA_START_MAX_ITER));
    }
    let here = targets(ABOVE, 1.0, ALPHA);
    let mut tried = 0;
    let mut best = f64::INFINITY;
    let mut consider = |g: &SolvedGait, from: &str| {
        if let Some(c) = g.converged_cot() {
            best = best.min(c);
            assert!(
                c >= kept.cot * (1.0 - 1e-6),
                "a start from {from} finds ASLIP {c} < kept {}",
                kept.cot
            );
        }
    };
    // Warm starts from both models' optima, from every guess, at nearby targets.
    for h in [0.96, 0.964, 0.9654, 0.9656, 0.966, 0.97] {
        for alpha in [0.8, 0.9, 1.0] {
            let t = GaitTargets {
                alpha,
                ..targets(h, 1.0, ALPHA)
            };
            for guess in Guess::ALL {
                for solver in [&mut a, &mut b] {
                    let Ok(seed) = solver.solve_from_guess(&p, &t, guess) else {
                        continue;
                    };
                    if !seed.is_optimal() {
                        continue;
                    }
                    let what = format!("{} {guess} at h {h}, α {alpha}", seed.model);
                    if let Ok(g) = w.solve_warm(&p, &here, &seed) {
                        tried += 1;
                        consider(&g, &what);
                    }
                }
            }
        }
    }
    // A continuation of the liftoff-at-apex ASLIP gait from below in steps of 1e-5.
    let mut from = utility(BELOW).aslip;
    let mut last_liftoff = BELOW;
    for i in 1..=20 {
        let h = BELOW + 1e-5 * i as f64;
        let g = a.solve_warm(&p, &targets(h, 1.0, ALPHA), &from).unwrap();
        if !g.is_optimal() {
            continue;
        }
        if g.family() == Family::LiftoffAtApex {
            last_liftoff = h;
        }
        if i == 20 {
            tried += 1;
            consider(&g, "the continuation");
        }
        from = g;
    }
    assert!(tried >= 60, "{tried} starts");
    assert!(best >= kept.cot * (1.0 - 1e-6));
    // The branch ends between the two sides (it is not continued to ABOVE).
    assert!(last_liftoff < ABOVE, "{last_liftoff}");
}
