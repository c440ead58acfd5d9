//! The KKT analysis a kept `Solver` caches is keyed by the linear solver: switched between
//! `SparseLdlt` and `DenseBunchKaufman` with `set_options`, it gives, bit for bit, what a fresh
//! solver of that kind gives.

mod common;

use common::{fingerprint, hs_problems, DefProblem};
use nlp::{LinearSolverKind, Options, Solver};

#[test]
fn a_kept_solver_switched_between_linear_solvers_equals_a_fresh_one() {
    use LinearSolverKind::{DenseBunchKaufman, SparseLdlt};
    let with = |kind| Options {
        linear_solver: kind,
        ..Options::default()
    };
    let mut paths_differ = 0;
    for def in hs_problems::all() {
        // One kept solver per problem: one that solved a problem of the same structure with the
        // same kind remembers whether it needs `δc` and skips a failed factorization, so only
        // its factorization count would differ from a fresh solver's.
        let mut kept = Solver::new(with(DenseBunchKaufman)).unwrap();
        let mut by_kind = Vec::new();
        // Each switch finds the structure analysed by the other kind: that must not be reused.
        for kind in [SparseLdlt, DenseBunchKaufman, SparseLdlt, DenseBunchKaufman] {
            let fresh = Solver::new(with(kind)).unwrap().solve(&mut DefProblem::new(&def));
            kept.set_options(with(kind)).unwrap();
            let got = kept.solve(&mut DefProblem::new(&def));
            assert_eq!(fingerprint(&got), fingerprint(&fresh), "{} {kind:?}", def.name);
            by_kind.push(fingerprint(&fresh));
        }
        paths_differ += usize::from(by_kind[0] != by_kind[1]);
    }
    // The two factorizations take different paths on some problems, so a solver of the wrong
    // kind would show.
    assert!(paths_differ > 0, "no problem tells the linear solvers apart");
}
