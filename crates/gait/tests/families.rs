//! The family of cold guesses and the utility's search over it: the members differ where both
//! gait types exist and each solves; each model's kept optimum is never worse than any single
//! guess's; the optima issue 10 names are found.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{solver, targets};
use gait::{
    Family, GaitTargets, Guess, Model, ModelParams, SolvedGait, Transcription, UtilityResult, UtilitySolver,
    UtilityStart,
};

fn params(damping: f64) -> ModelParams {
    ModelParams {
        damping,
        ..ModelParams::default()
    }
}

/// The grounded guess touches down at the apex with no vertical speed, the aerial one below it
/// with a downward speed that its fall from the apex explains; the standard one lies between.
/// At h = 0.95 (the band) the three differ; at h = 0.7, where the standard guess is already
/// grounded, the grounded guess is the same stance and `distinct` drops it.
#[test]
fn guesses_span_the_gait_types() {
    let tr = Transcription::default();
    let p = ModelParams::default();
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = solver(model, &tr);
        for (h, distinct) in [
            (0.95, vec![Guess::Standard, Guess::Grounded, Guess::Aerial]),
            (0.7, vec![Guess::Standard, Guess::Aerial]),
        ] {
            let t = targets(h, 1.0, 0.0);
            assert_eq!(Guess::distinct(&p, &t), distinct, "h = {h}");
            let mut td = |g| s.guess_from(&p, &t, g).unwrap()[0];
            let (std, grounded, aerial) = (td(Guess::Standard), td(Guess::Grounded), td(Guess::Aerial));
            assert_eq!((grounded.y, grounded.vy), (h, 0.0), "h = {h}");
            assert!(aerial.y < h && aerial.vy < 0.0, "h = {h}: {aerial:?}");
            assert!((aerial.vy * aerial.vy - 2.0 * p.gravity * (h - aerial.y)).abs() < 1e-12);
            assert!(aerial.y < std.y && std.y <= h, "h = {h}");
            if distinct.contains(&Guess::Grounded) {
                assert!(std.y < h, "h = {h}: the standard guess is aerial here");
            } else {
                assert_eq!(
                    s.guess_from(&p, &t, Guess::Grounded).unwrap(),
                    s.guess(&p, &t).unwrap()
                );
            }
        }
    }
}

/// Every member solves, both models, at the nominal gait and in the band; the words round-trip.
#[test]
fn every_guess_solves_at_the_nominal_gait() {
    let tr = Transcription::default();
    let p = ModelParams::default();
    for t in [GaitTargets::default(), targets(0.95, 1.0, 0.0)] {
        assert_eq!(Guess::distinct(&p, &t), Guess::ALL.to_vec(), "{t:?}");
        for model in [Model::Aslip, Model::Aaslip] {
            let mut s = solver(model, &tr);
            for g in Guess::ALL {
                let r = s.solve_from_guess(&p, &t, g).unwrap();
                assert!(r.is_optimal(), "{model} {g} {t:?}: {}", r.status);
            }
        }
    }
    for g in Guess::ALL {
        assert_eq!(g.as_str().parse::<Guess>(), Ok(g));
        assert_eq!(serde_json::to_value(g).unwrap(), g.as_str());
    }
    assert!("flying".parse::<Guess>().is_err());
}

/// `solve` is `solve_from_guess` with the standard guess, bit for bit.
#[test]
fn solve_is_the_standard_guess() {
    let tr = Transcription::default();
    let (p, t) = (ModelParams::default(), targets(0.95, 1.0, 0.0));
    let mut s = solver(Model::Aslip, &tr);
    let a = s.solve(&p, &t).unwrap();
    let _ = s.solve_from_guess(&p, &t, Guess::Grounded).unwrap();
    let b = s.solve_from_guess(&p, &t, Guess::Standard).unwrap();
    common::assert_same_solve(&a, &b, "standard");
}

/// Each single guess's optimum of `model`, polished at `tol`, in the order of `Guess::distinct`.
fn single_optima(model: Model, p: &ModelParams, t: &GaitTargets, tol: f64) -> Vec<(Guess, SolvedGait)> {
    let mut s = solver(model, &Transcription::default());
    Guess::distinct(p, t)
        .into_iter()
        .filter_map(|g| {
            let r = s.solve_from_guess(p, t, g).unwrap();
            s.polish(&r, tol).unwrap().map(|q| (g, q))
        })
        .collect()
}

/// Each model's kept optimum is at most every single guess's converged optimum (polished to the
/// same tolerance; 1e-12 relative for round-off), and every attempt is recorded.
fn assert_never_worse_than_a_guess(r: &UtilityResult, p: &ModelParams, t: &GaitTargets) {
    let tol = r.polish_tol.unwrap();
    assert!(r.is_optimal(), "{t:?}");
    for (model, kept) in [(Model::Aslip, &r.aslip), (Model::Aaslip, &r.aaslip)] {
        for (g, single) in single_optima(model, p, t, tol) {
            assert!(
                kept.cot <= single.cot * (1.0 + 1e-12),
                "{model} {t:?}: kept {} > {g} guess's {}",
                kept.cot,
                single.cot
            );
        }
        let cold = r
            .all_attempts
            .iter()
            .filter(|a| a.model == model && a.start == UtilityStart::Cold)
            .count();
        assert_eq!(cold, Guess::distinct(p, t).len(), "{model}");
        let best = r
            .all_attempts
            .iter()
            .filter(|a| a.model == model && a.family.is_some())
            .map(|a| a.cot)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(kept.cot, best, "{model}: the kept solve is the least recorded");
    }
}

/// Issue 10, Fig. 5b: at h 0.95, v 1.5, α 0.5, c 0.4 the ASLIP optimum 0.036613 (missed by
/// the standard guess, which finds 0.046591) is found.
#[test]
fn finds_the_missed_aslip_optimum_of_fig5b() {
    let (p, t) = (params(0.4), targets(0.95, 1.5, 0.5));
    let mut u = UtilitySolver::new(&Transcription::default(), gait::default_solver_options()).unwrap();
    let r = u.compute(&p, &t, None).unwrap();
    assert!(r.aslip.cot <= 0.036614, "ASLIP {}", r.aslip.cot);
    assert_never_worse_than_a_guess(&r, &p, &t);
}

/// Issue 10, Fig. 4: at h 0.95, α 0 (v 1, c 0.4) the grounded ASLIP optimum 0.031567 is found,
/// and it is grounded; the AASLIP is at least as good as the ASLIP.
#[test]
fn finds_the_grounded_aslip_optimum_of_fig4() {
    let (p, t) = (params(0.4), targets(0.95, 1.0, 0.0));
    let mut u = UtilitySolver::new(&Transcription::default(), gait::default_solver_options()).unwrap();
    let r = u.compute(&p, &t, None).unwrap();
    assert!(r.aslip.cot <= 0.031567, "ASLIP {}", r.aslip.cot);
    assert_eq!(r.aslip.family(), Family::Grounded);
    assert_eq!(r.aslip_guess, Some(Guess::Grounded));
    assert!(r.utility_percent.unwrap() >= -1e-6);
    assert_never_worse_than_a_guess(&r, &p, &t);
}

/// Across apex heights in and around the band, both models' kept optima are never worse than
/// any single guess's, and adding a neighbour's starts never makes a kept optimum worse.
#[test]
fn adding_starts_never_makes_a_point_worse() {
    let p = ModelParams::default();
    let mut u = UtilitySolver::new(&Transcription::default(), gait::default_solver_options()).unwrap();
    let mut previous: Option<UtilityResult> = None;
    for h in [0.9, 0.94, 0.95, 0.96, 1.0] {
        let t = targets(h, 1.0, 0.0);
        let r = u.compute(&p, &t, None).unwrap();
        assert_never_worse_than_a_guess(&r, &p, &t);
        if let Some(n) = &previous {
            let w = u.compute(&p, &t, Some(n)).unwrap();
            assert!(w.is_optimal(), "h = {h}");
            let same_tol = w.polish_tol == r.polish_tol;
            let slack = if same_tol { 1e-12 } else { 1e-8 };
            for (with, without) in [(&w.aslip, &r.aslip), (&w.aaslip, &r.aaslip)] {
                assert!(
                    with.cot <= without.cot * (1.0 + slack),
                    "h = {h} {}: with a neighbour {} > {}",
                    with.model,
                    with.cot,
                    without.cot
                );
            }
        }
        previous = Some(r);
    }
}
