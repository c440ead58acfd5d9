//! Warm starts: after a small change of a parameter, restarting from the previous solution
//! (primal point, multipliers, small barrier parameter) must take clearly fewer iterations
//! than a cold start, and reach the same optimum.

mod common;

use common::hs_problems::hs071;
use common::ocp::{VanDerPol, Y1_MIN};
use common::{verify_solution, Def, DefProblem};
use nlp::check::{check_derivatives, CheckSettings};
use nlp::{LinearSolverKind, MuStrategy, Options, Problem, Solution, Solver, Status, WarmStart};

/// HS071 with the equality `Σ xᵢ² = radius2` as a parameter (40 in the book).
fn hs071_with_radius2(radius2: f64) -> Def {
    let mut def = hs071();
    def.gl[1] = radius2;
    def.gu[1] = radius2;
    def
}

fn options(kind: LinearSolverKind, mu_strategy: MuStrategy, print_log: bool) -> Options {
    Options {
        linear_solver: kind,
        mu_strategy,
        print_log,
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
    mu_strategy: MuStrategy,
    print_log: bool,
) -> (Solution, Solution, Solution) {
    let mut solver = Solver::new(options(kind, mu_strategy, print_log)).unwrap();
    let first = solver.solve(base);
    let cold = solver.solve(perturbed);
    let warm = solver.solve_warm(perturbed, &warm_from(&first));
    (first, cold, warm)
}

fn check_warm_is_faster(
    name: &str,
    first: &Solution,
    cold: &Solution,
    warm: &Solution,
) -> Result<(), String> {
    for (what, sol) in [
        ("base problem", first),
        ("cold start", cold),
        ("warm start", warm),
    ] {
        if sol.status != Status::Optimal {
            return Err(format!(
                "{name}: {what} ended {:?} after {} iterations",
                sol.status, sol.stats.iterations
            ));
        }
    }
    let (c, w) = (cold.stats.iterations, warm.stats.iterations);
    eprintln!("{name}: cold {c} iterations, warm {w}");
    if w == 0 {
        return Err(format!(
            "{name}: the perturbed problem cannot be optimal at the unperturbed solution"
        ));
    }
    if 2 * w > c {
        return Err(format!(
            "{name}: warm start took {w} iterations, cold {c} (want at most half)"
        ));
    }
    let scale = cold.objective.abs().max(1.0);
    if (cold.objective - warm.objective).abs() > 1e-6 * scale {
        return Err(format!(
            "{name}: cold objective {} but warm {}",
            cold.objective, warm.objective
        ));
    }
    Ok(())
}

/// Run the three solves and `check`; on failure run them again with the log on, then panic.
fn run_case<P: Problem>(
    name: &str,
    make: impl Fn() -> (P, P),
    kind: LinearSolverKind,
    mu_strategy: MuStrategy,
    check: impl Fn(&Solution, &Solution, &Solution) -> Result<(), String>,
) {
    let (mut base, mut perturbed) = make();
    let (first, cold, warm) = cold_and_warm(&mut base, &mut perturbed, kind, mu_strategy, false);
    let verdict = check_warm_is_faster(name, &first, &cold, &warm).and_then(|()| check(&first, &cold, &warm));
    if let Err(e) = verdict {
        eprintln!("===== {e}\n===== solver logs (base, cold, warm):");
        let (mut base, mut perturbed) = make();
        let _ = cold_and_warm(&mut base, &mut perturbed, kind, mu_strategy, true);
        panic!("{e}");
    }
}

#[test]
fn hs071_warm_start_after_changing_the_radius() {
    let (base, perturbed) = (hs071_with_radius2(40.0), hs071_with_radius2(40.5));
    let cases = [
        LinearSolverKind::SparseLdltPivoting,
        LinearSolverKind::DenseBunchKaufman,
    ]
    .into_iter()
    .flat_map(|k| [(k, MuStrategy::Monotone), (k, MuStrategy::Adaptive)]);
    for (kind, mu_strategy) in cases {
        let make = || (DefProblem::new(&base), DefProblem::new(&perturbed));
        run_case(
            &format!("hs071 {kind:?} {mu_strategy:?}"),
            make,
            kind,
            mu_strategy,
            |first, _, warm| {
                // The unperturbed solve is the book's problem; the perturbed constraint holds.
                verify_solution(&hs071(), first)?;
                let r2: f64 = warm.x.iter().map(|v| v * v).sum();
                if (r2 - 40.5).abs() > 1e-9 * 40.5 {
                    return Err(format!("warm solution has Σx² = {r2}"));
                }
                Ok(())
            },
        );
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

/// The changed initial state moves the path constraint's active set, which the monotone barrier
/// handles by fraction-to-boundary cuts after each decrease of μ; the adaptive barrier (IPOPT's
/// usual companion of warm starts) is used for both the cold and the warm solves.
#[test]
fn van_der_pol_warm_start_after_changing_the_initial_state() {
    let intervals = 100;
    for kind in [
        LinearSolverKind::SparseLdltPivoting,
        LinearSolverKind::DenseBunchKaufman,
    ] {
        let make = || {
            (
                VanDerPol::new(intervals),
                VanDerPol {
                    y2_initial: 1.02,
                    ..VanDerPol::new(intervals)
                },
            )
        };
        run_case(
            &format!("van der pol N={intervals} {kind:?}"),
            make,
            kind,
            MuStrategy::Adaptive,
            |first, _, warm| {
                // The solution runs along the path constraint and meets the new initial state.
                let y1_min = warm.x.iter().step_by(3).fold(f64::INFINITY, |a, &b| a.min(b));
                if y1_min < Y1_MIN - 1e-9 {
                    return Err(format!("path constraint violated: min y1 = {y1_min}"));
                }
                if (y1_min - Y1_MIN).abs() > 1e-6 {
                    return Err(format!("path constraint inactive: min y1 = {y1_min}"));
                }
                if (warm.x[1] - 1.02).abs() > 1e-9 {
                    return Err(format!("initial condition: y2(0) = {}", warm.x[1]));
                }
                if first.objective == warm.objective {
                    return Err("the perturbation did not change the optimum".into());
                }
                Ok(())
            },
        );
    }
}
