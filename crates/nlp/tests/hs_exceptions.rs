//! Hock–Schittkowski problems where the published optimum is not what a local method with our
//! tolerances can reach from the standard start, and what is checked instead:
//!
//! - hs016 and hs108: the standard start leads to another local minimizer, identified here by
//!   its active constraints; the solver must find it exactly.
//! - hs013: the minimizer violates LICQ at a cusp (`(1 − x₁)³ ≥ x₂`), so no multipliers exist
//!   there; a point feasible to `c` can have `x₁ = 1 + c^{1/3}`, so the objective can only be
//!   guaranteed to `(1 − c^{1/3})²`.

mod common;

use common::hs_problems as hs;
use common::{max_violation, solve, FEAS_TOL};
use nlp::{LinearSolverKind, Status};

const KINDS: [LinearSolverKind; 2] = [
    LinearSolverKind::SparseLdltPivoting,
    LinearSolverKind::DenseBunchKaufman,
];

#[test]
fn hs016_reaches_the_vertex_local_minimum() {
    let def = hs::hs016();
    // Vertex x₁ = −0.5 (bound), x₁ + x₂² = 0 (constraint 1): x₂ = √0.5.
    let x2 = 0.5f64.sqrt();
    let local = 100.0 * (x2 - 0.25).powi(2) + 1.5f64.powi(2);
    for kind in KINDS {
        let sol = solve(&def, kind, false);
        assert_eq!(sol.status, Status::Optimal, "{kind:?}");
        assert!(
            (sol.x[0] + 0.5).abs() <= 1e-8 && (sol.x[1] - x2).abs() <= 1e-8,
            "{kind:?}: {:?}",
            sol.x
        );
        assert!(
            (sol.objective - local).abs() <= 1e-6 * local,
            "{kind:?}: {} vs {local}",
            sol.objective
        );
        assert!(max_violation(&def, &sol.x).0 <= FEAS_TOL, "{kind:?}");
    }
}

#[test]
fn hs108_reaches_grahams_hexagon() {
    let def = hs::hs108();
    // Area of Graham's largest small hexagon (1975), a local maximum of the area of a hexagon
    // of unit diameter, to the digits published.
    let graham = -0.674981;
    for kind in KINDS {
        let sol = solve(&def, kind, false);
        assert_eq!(sol.status, Status::Optimal, "{kind:?}");
        assert!(
            (sol.objective - graham).abs() <= 1e-6,
            "{kind:?}: {}",
            sol.objective
        );
        assert!(max_violation(&def, &sol.x).0 <= FEAS_TOL, "{kind:?}");
    }
}

#[test]
fn hs013_degenerate_cusp_within_the_attainable_accuracy() {
    let def = hs::hs013();
    let worst = (1.0 - FEAS_TOL.cbrt()).powi(2);
    for kind in KINDS {
        let sol = solve(&def, kind, false);
        assert_eq!(sol.status, Status::Optimal, "{kind:?}");
        assert!(max_violation(&def, &sol.x).0 <= FEAS_TOL, "{kind:?}");
        assert!(
            sol.objective >= worst && sol.objective <= 1.0 + 1e-6,
            "{kind:?}: {} outside [{worst}, 1]",
            sol.objective
        );
    }
}
