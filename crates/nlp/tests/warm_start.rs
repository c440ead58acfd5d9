//! Warm starts: after a small change of a parameter, restarting from the previous solution
//! (primal point, multipliers, small barrier parameter) must take clearly fewer iterations
//! than a cold start, and reach the same optimum.

mod common;

use common::hs_problems::hs071;
use common::ocp::{VanDerPol, Y1_MIN};
use common::{verify_solution, Def, DefProblem};
use nlp::check::{check_derivatives, CheckSettings};
use nlp::{LinearSolverKind, Options, Problem, Solution, Solver, Status, WarmStart};

/// HS071 with the equality `Σ xᵢ² = radius2` as a parameter (40 in the book).
fn hs071_with_radius2(radius2: f64) -> Def {
    let mut def = hs071();
    def.gl[1] = radius2;
    def.gu[1] = radius2;
    def
}

fn options(kind: LinearSolverKind) -> Options {
    Options {
        linear_solver: kind,
        ..Options::default()
    }
}

fn warm_from(sol: &Solution) -> WarmStart {
    WarmStart {
        mu: Some(1e-6),
        ..WarmStart::from_solution(sol)
    }
}

/// Solve `base`, then `perturbed` cold and warm-started from the first solution, with one
/// solver (as a sweep would); returns (first, cold, warm).
fn cold_and_warm<P: Problem>(
    base: &mut P,
    perturbed: &mut P,
    kind: LinearSolverKind,
) -> (Solution, Solution, Solution) {
    let mut solver = Solver::new(options(kind));
    let first = solver.solve(base);
    assert_eq!(first.status, Status::Optimal, "base problem: {:?}", first.status);
    let cold = solver.solve(perturbed);
    let warm = solver.solve_warm(perturbed, &warm_from(&first));
    (first, cold, warm)
}

fn assert_warm_is_faster(name: &str, cold: &Solution, warm: &Solution) {
    assert_eq!(
        cold.status,
        Status::Optimal,
        "{name}: cold start {:?}",
        cold.status
    );
    assert_eq!(
        warm.status,
        Status::Optimal,
        "{name}: warm start {:?}",
        warm.status
    );
    let (c, w) = (cold.stats.iterations, warm.stats.iterations);
    eprintln!("{name}: cold {c} iterations, warm {w}");
    assert!(
        w > 0,
        "{name}: the warm start cannot be optimal without an iteration"
    );
    assert!(
        2 * w <= c,
        "{name}: warm start took {w} iterations, cold {c} (want at most half)"
    );
    let scale = cold.objective.abs().max(1.0);
    assert!(
        (cold.objective - warm.objective).abs() <= 1e-6 * scale,
        "{name}: cold objective {} but warm {}",
        cold.objective,
        warm.objective
    );
}

#[test]
fn hs071_warm_start_after_changing_the_radius() {
    for kind in [LinearSolverKind::SparseLdlt, LinearSolverKind::DenseBunchKaufman] {
        let (base, perturbed) = (hs071_with_radius2(40.0), hs071_with_radius2(40.5));
        let (first, cold, warm) = cold_and_warm(
            &mut DefProblem::new(&base),
            &mut DefProblem::new(&perturbed),
            kind,
        );
        // The unperturbed solve is the book's problem.
        if let Err(e) = verify_solution(&hs071(), &first) {
            panic!("{kind:?}: {e}");
        }
        assert_warm_is_faster(&format!("hs071 {kind:?}"), &cold, &warm);
        // The perturbed constraint holds at the warm solution.
        let r2: f64 = warm.x.iter().map(|v| v * v).sum();
        assert!((r2 - 40.5).abs() <= 1e-9 * 40.5, "Σx² = {r2}");
    }
}

#[test]
fn van_der_pol_derivatives() {
    let mut p = VanDerPol::new(20);
    let n = p.num_variables();
    // A point with every term active: nonzero states and controls.
    let x: Vec<f64> = (0..n).map(|i| 0.3 * ((i as f64) * 0.7).sin() + 0.1).collect();
    let report = check_derivatives(&mut p, &x, &CheckSettings::default()).unwrap();
    assert!(report.passed(), "{report}");
}

#[test]
fn van_der_pol_warm_start_after_changing_the_initial_state() {
    let intervals = 100;
    for kind in [LinearSolverKind::SparseLdlt, LinearSolverKind::DenseBunchKaufman] {
        let mut base = VanDerPol::new(intervals);
        let mut perturbed = VanDerPol {
            y2_initial: 1.02,
            ..VanDerPol::new(intervals)
        };
        let (first, cold, warm) = cold_and_warm(&mut base, &mut perturbed, kind);
        assert_warm_is_faster(&format!("van der pol N={intervals} {kind:?}"), &cold, &warm);
        // The solution uses the path constraint and the control bounds.
        let y1_min = warm.x.iter().step_by(3).fold(f64::INFINITY, |a, &b| a.min(b));
        assert!(y1_min >= Y1_MIN - 1e-9, "path constraint violated: {y1_min}");
        assert!(
            (y1_min - Y1_MIN).abs() < 1e-6,
            "path constraint inactive: min y1 = {y1_min}"
        );
        assert!(
            (warm.x[1] - 1.02).abs() <= 1e-9,
            "initial condition: {}",
            warm.x[1]
        );
        assert!(first.objective != warm.objective);
    }
}
