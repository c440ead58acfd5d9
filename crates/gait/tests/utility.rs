//! The ankle utility: the formulation's reference rows, its sign across apex heights, and its
//! computation warm-started from a neighbour.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{rel, targets};
use gait::{ModelParams, Transcription, UtilitySolver};

/// The reference rows of the formulation (nominal parameters, N = 30): each of the table's
/// optima is found (a converged solve of each model has the table's CoT to 1e-5 relative), and
/// the kept one is no worse. Where both kept optima are the table's, the utility is the
/// table's to two decimals. At h = 0.95, α = 0 the table's are the aerial optima; the grounded
/// guess finds a better, grounded ASLIP optimum (issue 10), so there the kept ones differ.
#[test]
fn reference_rows() {
    let rows = [
        (1.00, 1.0, 0.5, 0.055513, 0.054580, 1.68),
        (0.95, 1.0, 0.0, 0.033088, 0.031774, 3.97),
        (0.80, 1.0, 0.5, 0.029508, 0.029508, 0.00),
    ];
    let mut u = UtilitySolver::new(&Transcription::default(), gait::default_solver_options()).unwrap();
    for (h, v, alpha, cot_aslip, cot_aaslip, util) in rows {
        let r = u
            .compute(&ModelParams::default(), &targets(h, v, alpha), None)
            .unwrap();
        assert!(
            r.is_optimal(),
            "h = {h}: {} / {}",
            r.aslip.status,
            r.aaslip.status
        );
        // The table's CoTs are rounded to six decimals: half a unit of the last place on top of
        // the 1e-5 relative agreement.
        let near = |a: f64, c: f64| (a - c).abs() <= 1e-5 * c + 5e-7;
        let mut table_kept = true;
        for (model, kept, table) in [
            (gait::Model::Aslip, &r.aslip, cot_aslip),
            (gait::Model::Aaslip, &r.aaslip, cot_aaslip),
        ] {
            let found = r
                .all_attempts
                .iter()
                .any(|a| a.model == model && a.family.is_some() && near(a.cot, table));
            assert!(found, "h = {h}: no {model} optimum at {table}");
            assert!(kept.cot <= table + 5e-7, "h = {h}: {model} CoT {}", kept.cot);
            table_kept &= near(kept.cot, table);
        }
        assert_eq!(table_kept, h != 0.95, "h = {h}");
        if table_kept {
            let got = r.utility_percent.unwrap();
            assert!((got - util).abs() <= 0.005 + 1e-9, "h = {h}: U = {got}");
        }
    }
}

/// The ankle never hurts: U ≥ −1e-6 % across apex heights (α = 0 and 0.5).
#[test]
fn utility_is_nonnegative_across_apex_heights() {
    let mut u = UtilitySolver::new(&Transcription::default(), gait::default_solver_options()).unwrap();
    for alpha in [0.0, 0.5] {
        for i in 0..=12 {
            let h = 0.6 + 0.05 * i as f64;
            let r = u
                .compute(&ModelParams::default(), &targets(h, 1.0, alpha), None)
                .unwrap();
            assert!(
                r.is_optimal(),
                "h = {h}, α = {alpha}: {} / {}",
                r.aslip.status,
                r.aaslip.status
            );
            let util = r.utility_percent.unwrap();
            assert!(util >= -1e-6, "h = {h}, α = {alpha}: U = {util}");
        }
    }
}

/// The utility warm-started from a neighbouring gait's result agrees with the cold computation.
#[test]
fn utility_from_a_neighbour() {
    let mut u = UtilitySolver::new(&Transcription::default(), gait::default_solver_options()).unwrap();
    let p = ModelParams::default();
    let first = u.compute(&p, &targets(1.0, 1.0, 0.5), None).unwrap();
    let next = targets(1.02, 1.0, 0.5);
    let warm = u.compute(&p, &next, Some(&first)).unwrap();
    let cold = u.compute(&p, &next, None).unwrap();
    assert!(warm.is_optimal() && cold.is_optimal());
    assert!(warm.aaslip_neighbour_cot.is_some() && warm.aaslip_cold_cot.is_some());
    assert!(cold.aaslip_neighbour_cot.is_none());
    assert!(cold.aaslip_cold_cot.is_some() && cold.aaslip_warm_cot.is_some());
    assert!(rel(warm.aslip.cot, cold.aslip.cot) < 1e-7);
    assert!(rel(warm.aaslip.cot, cold.aaslip.cot) < 1e-7);
    assert!((warm.utility_percent.unwrap() - cold.utility_percent.unwrap()).abs() < 1e-4);
    assert!(warm.polish_tol.is_some());
}

/// Regression (issue 11, item 9): here the AASLIP's polish used to stop at a barrier parameter
/// ten times the ASLIP's, and the larger barrier error of its CoT made U = −2.9e-6 %. Polished
/// to the same barrier parameter, U ≥ −1e-6 %; each polished solve ends at the floor.
#[test]
fn utility_is_nonnegative_where_the_polish_used_to_stop_early() {
    let tr = Transcription {
        method: gait::Method::HermiteSimpson,
        ..Transcription::default()
    };
    let p = ModelParams {
        damping: 0.338,
        ..ModelParams::default()
    };
    let mut u = UtilitySolver::new(&tr, gait::default_solver_options()).unwrap();
    let r = u.compute(&p, &targets(0.676, 0.773, 0.0), None).unwrap();
    assert!(r.is_optimal(), "{} / {}", r.aslip.status, r.aaslip.status);
    let util = r.utility_percent.unwrap();
    assert!(util >= -1e-6, "U = {util} %");
    let tol = r.polish_tol.unwrap();
    let floor = gait::default_solver_options().mu_min.max(tol / 10.0);
    for g in [&r.aslip, &r.aaslip] {
        assert!(g.polished);
        assert!(
            g.solver_stats.final_mu <= floor * (1.0 + 1e-12),
            "{}: μ = {}",
            g.model,
            g.solver_stats.final_mu
        );
    }
}
