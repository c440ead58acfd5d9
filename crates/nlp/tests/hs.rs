//! The Hock–Schittkowski test suite: every problem is solved from its standard start with both
//! linear solvers and must reach its published optimal value (1e-6 relative, 1e-6 absolute at
//! 0, or the digits published), with bounds and constraints satisfied to 1e-9; its hand-written
//! derivatives are first checked against finite differences at the start and a perturbed point.

mod common;

use common::hs_problems as hs;
use common::{run, verify_derivatives, DefProblem, Published};

macro_rules! hs_tests {
    ($($name:ident),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                run(&hs::$name());
            }
        )*
    };
}

hs_tests!(
    hs001, hs002, hs003, hs004, hs005, hs006, hs007, hs010, hs011, hs012, hs014, hs015, hs018, hs019, hs021,
    hs023, hs024, hs026, hs027, hs028, hs029, hs030, hs032, hs034, hs035, hs036, hs037, hs038, hs039, hs040,
    hs041, hs042, hs043, hs044, hs045, hs046, hs047, hs048, hs049, hs050, hs051, hs052, hs053, hs056, hs060,
    hs063, hs065, hs066, hs071, hs073, hs076, hs077, hs078, hs079, hs080, hs081, hs093, hs100, hs104, hs106,
    hs110, hs113, hs116, hs118,
);

/// Independent of the solver: every problem's derivatives agree with finite differences.
#[test]
fn all_derivatives_match_finite_differences() {
    let failures: Vec<String> = hs::all()
        .iter()
        .filter_map(|def| verify_derivatives(def).err())
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The suite is what it claims: enough distinct problems, consistent dimensions, published
/// values whose tolerance is at least as strict as 1e-6 relative unless digits are missing.
#[test]
fn suite_is_well_formed() {
    let all = hs::all();
    assert!(all.len() >= 45, "only {} problems", all.len());
    let mut names: Vec<&str> = all.iter().map(|d| d.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), all.len(), "duplicate problem names");
    for def in &all {
        assert_eq!(def.xl.len(), def.n(), "{}", def.name);
        assert_eq!(def.xu.len(), def.n(), "{}", def.name);
        assert_eq!(def.gu.len(), def.m(), "{}", def.name);
        assert!(!def.optima.is_empty(), "{}", def.name);
        let problem = DefProblem::new(def);
        let (jac_nnz, hess_nnz) = problem.nnz();
        assert!(
            jac_nnz <= def.n() * def.m() && hess_nnz <= def.n() * (def.n() + 1) / 2,
            "{}",
            def.name
        );
        for p in &def.optima {
            if let Published::Digits(s) = p {
                let digits = s.chars().filter(char::is_ascii_digit).collect::<String>();
                let significant = digits.trim_start_matches('0').len();
                // Values published with at least 7 significant digits are held to 1e-6.
                if significant >= 7 {
                    assert!(p.tolerance() <= 1e-6 * p.value().abs(), "{}: {s}", def.name);
                }
            }
        }
    }
}

/// Repeated structure positions are summed by the solver: problems whose Hessian code adds
/// several terms at one position, solved with the repeats kept as separate structure entries,
/// follow exactly the same iterates as with the repeats merged.
#[test]
fn duplicate_structure_entries() {
    let mut failures = Vec::new();
    for def in [
        hs::hs040(),
        hs::hs046(),
        hs::hs071(),
        hs::hs081(),
        hs::hs108(),
        hs::hs116(),
    ] {
        let mut kept = DefProblem::with_merging(&def, false);
        let mut merged = DefProblem::new(&def);
        assert!(
            kept.nnz().1 > merged.nnz().1,
            "{}: no repeated Hessian positions",
            def.name
        );
        let a = nlp::Solver::new(nlp::Options::default())
            .unwrap()
            .solve(&mut kept);
        let b = nlp::Solver::new(nlp::Options::default())
            .unwrap()
            .solve(&mut merged);
        let same_x =
            a.x.iter()
                .zip(&b.x)
                .all(|(u, v)| (u - v).abs() <= 1e-8 * v.abs().max(1.0));
        if a.status != b.status || a.stats.iterations != b.stats.iterations || !same_x {
            failures.push(format!(
                "{}: repeated entries {:?} after {} iterations at {:?}; merged {:?} after {} at {:?}",
                def.name, a.status, a.stats.iterations, a.x, b.status, b.stats.iterations, b.x
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The derivative verification used above does catch defects in a definition.
#[test]
fn derivative_verification_catches_defects() {
    let mut def = hs::hs071();
    // Hessian without the constraint terms.
    def.hess = |x, s, _, h| (hs::hs071().hess)(x, s, &[0.0, 0.0], h);
    assert!(verify_derivatives(&def).is_err());

    let mut def = hs::hs071();
    // Jacobian without the entry (1, 3).
    def.jac = |x, j| {
        for i in 0..4 {
            j.add(
                0,
                i,
                x.iter()
                    .enumerate()
                    .filter(|(k, _)| *k != i)
                    .map(|(_, v)| v)
                    .product(),
            );
        }
        for (i, xi) in x.iter().enumerate().take(3) {
            j.add(1, i, 2.0 * xi);
        }
    };
    let err = verify_derivatives(&def).unwrap_err();
    assert!(err.contains("NOT IN STRUCTURE"), "{err}");

    let mut def = hs::hs104();
    // A wrong exponent in the objective gradient.
    def.grad = |x, g| {
        (hs::hs104().grad)(x, g);
        g[6] *= 1.001;
    };
    assert!(verify_derivatives(&def).is_err());
}

/// The crate README shows `examples/hs071.rs` in full; keep them the same.
#[test]
fn readme_shows_the_hs071_example() {
    let readme = include_str!("../README.md");
    let example = include_str!("../examples/hs071.rs");
    let code = &example[example.find("use nlp::check").unwrap()..];
    assert!(
        readme.contains(&format!("```rust\n{code}```")),
        "README.md and examples/hs071.rs differ"
    );
}

/// The barrier-update options take effect and keep the solver sound: with a loose solve of
/// each barrier problem and a fast superlinear `μ` decrease (the gait crate's settings), every
/// problem of the suite still reaches its published optimum, and the iteration counts change.
#[test]
fn faster_barrier_update_reaches_the_same_optima() {
    // Other local minimizers or a cusp from the standard start (see hs_exceptions.rs).
    let exceptions = ["hs013", "hs016", "hs108"];
    let fast = nlp::Options {
        barrier_tol_factor: 300.0,
        mu_superlinear_decrease_power: 1.7,
        ..nlp::Options::default()
    };
    let (mut failures, mut changed) = (Vec::new(), 0);
    for def in hs::all().iter().filter(|d| !exceptions.contains(&d.name)) {
        let base = nlp::Solver::new(nlp::Options::default())
            .unwrap()
            .solve(&mut DefProblem::new(def));
        let sol = nlp::Solver::new(fast.clone())
            .unwrap()
            .solve(&mut DefProblem::new(def));
        if let Err(e) = common::verify_solution(def, &sol) {
            failures.push(format!("{}: {e}", def.name));
        }
        if sol.stats.iterations != base.stats.iterations {
            changed += 1;
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(changed > 0, "the barrier options changed no iteration count");
}

/// A solver reused on the same structure remembers that its KKT matrix needs the `δc`
/// regularization: the second solve takes the same path (iterations, optimum; rounding can
/// differ in the last bit) with no more factorizations, and one fewer wherever the first had
/// to discover it. The default sparse solver pivots past the zero pivots of constraints ordered
/// before their variables, so there only a rank-deficient Jacobian needs `δc`, and no problem of
/// the suite has one at its start: none saves a factorization. In the fixed order only
/// (`SparseLdlt`, as the gait problems solve) those zero pivots need `δc`, and some
/// problems save the factorization that discovers it.
#[test]
fn reused_solver_remembers_the_constraint_regularization() {
    for (kind, saves) in [
        (nlp::LinearSolverKind::SparseLdltPivoting, false),
        (nlp::LinearSolverKind::SparseLdlt, true),
    ] {
        let saved = reuse_savings(kind);
        assert_eq!(saved > 0, saves, "{kind:?}: {saved} factorizations saved");
    }
}

/// Factorizations a second solve of each HS problem with the same solver saves (see
/// [`reused_solver_remembers_the_constraint_regularization`]).
fn reuse_savings(kind: nlp::LinearSolverKind) -> usize {
    let mut saved = 0;
    for def in hs::all() {
        let options = nlp::Options {
            linear_solver: kind,
            ..nlp::Options::default()
        };
        let mut solver = nlp::Solver::new(options).unwrap();
        let first = solver.solve(&mut DefProblem::new(&def));
        let second = solver.solve(&mut DefProblem::new(&def));
        assert_eq!(first.status, second.status, "{}", def.name);
        assert_eq!(first.stats.iterations, second.stats.iterations, "{}", def.name);
        assert!(
            (first.objective - second.objective).abs() <= 1e-12 * first.objective.abs().max(1.0),
            "{}: {} vs {}",
            def.name,
            first.objective,
            second.objective
        );
        assert!(
            second.stats.factorizations <= first.stats.factorizations,
            "{}",
            def.name
        );
        saved += first.stats.factorizations - second.stats.factorizations;
    }
    saved
}
