//! Sensitivities of the optimal CoT (`gait::sensitivities`): against finite differences of warm
//! re-solves on the same family, against dimensional analysis, for the smoothed objective, and
//! only for converged gaits.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::targets;
use gait::{
    GaitSolver, GaitTargets, Method, Model, ModelParams, Objective, Sensitivities, SolvedGait, Transcription,
};

/// The field `name` (of `Sensitivities::NAMES`) of the parameters or targets.
fn field<'a>(p: &'a mut ModelParams, t: &'a mut GaitTargets, name: &str) -> &'a mut f64 {
    match name {
        "mass" => &mut p.mass,
        "gravity" => &mut p.gravity,
        "stiffness" => &mut p.stiffness,
        "damping" => &mut p.damping,
        "leg_length" => &mut p.leg_length,
        "foot_length" => &mut p.foot_length,
        "r_leg" => &mut p.r_leg,
        "r_ankle" => &mut p.r_ankle,
        "apex_height" => &mut t.apex_height,
        "apex_velocity" => &mut t.apex_velocity,
        "alpha" => &mut t.alpha,
        _ => panic!("unknown parameter {name}"),
    }
}

fn value(g: &SolvedGait, name: &str) -> f64 {
    let (mut p, mut t) = (g.params, g.targets());
    *field(&mut p, &mut t, name)
}

/// Solver settings of the reference solves: tolerance 1e-10, so that the CoTs differenced carry
/// an interior-point error well below the change they measure.
fn tight() -> nlp::Options {
    nlp::Options {
        tol: 1e-10,
        ..gait::default_solver_options()
    }
}

/// `dCoT/dp` by finite differences of warm re-solves from `g` (each one checked converged and on
/// `g`'s family), with the step `rel_step` of `p` (of 1 for `α`). Central, except for `α` at 0,
/// where `α` cannot decrease: there the one-sided second-order formula.
fn finite_difference(s: &mut GaitSolver, g: &SolvedGait, name: &str, rel_step: f64) -> f64 {
    let v0 = value(g, name);
    let h = rel_step * if name == "alpha" { 1.0 } else { v0.abs() };
    let mut cot = |d: f64| {
        let (mut p, mut t) = (g.params, g.targets());
        *field(&mut p, &mut t, name) = v0 + d;
        let r = s.solve_warm(&p, &t, g).unwrap();
        assert!(r.is_optimal(), "{name} {d:+e}: {}", r.status);
        assert_eq!(
            r.family(),
            g.family(),
            "{name} {d:+e}: the re-solve left the family"
        );
        r.cot
    };
    if name == "alpha" && v0 == 0.0 {
        let (c1, c2) = (cot(h), cot(2.0 * h));
        (-3.0 * g.cot + 4.0 * c1 - c2) / (2.0 * h)
    } else {
        (cot(h) - cot(-h)) / (2.0 * h)
    }
}

/// The gaits checked: the nominal gait, and at the band (h 0.95, α 0) both the cold optimum and
/// the one continued from h 0.945 (the ASLIP's is grounded there, the AASLIP's aerial with a short
/// flight: the band's low optima, whose elasticities are largest).
fn gaits(model: Model, method: Method) -> Vec<(&'static str, GaitSolver, SolvedGait)> {
    let tr = Transcription {
        method,
        ..Transcription::default()
    };
    let p = ModelParams::default();
    let mut out = Vec::new();
    for (what, t, from) in [
        ("nominal", GaitTargets::default(), None),
        ("h 0.95 α 0, cold", targets(0.95, 1.0, 0.0), None),
        (
            "h 0.95 α 0, continued from h 0.945",
            targets(0.95, 1.0, 0.0),
            Some(targets(0.945, 1.0, 0.0)),
        ),
    ] {
        let mut s = GaitSolver::new(model, &tr, tight()).unwrap();
        let g = match from {
            None => s.solve(&p, &t).unwrap(),
            Some(f) => {
                let before = s.solve(&p, &f).unwrap();
                assert!(
                    before.is_optimal(),
                    "{model} {method:?} {what}: {}",
                    before.status
                );
                s.solve_warm(&p, &t, &before).unwrap()
            }
        };
        assert!(g.is_optimal(), "{model} {method:?} {what}: {}", g.status);
        out.push((what, s, g));
    }
    out
}

/// Every derivative, both models and both methods, at the nominal gait and in the band, against
/// central differences of warm re-solves (tolerance 1e-10) with a step of 1e-5 of the parameter.
///
/// Compared in elasticity units (`|Δ dCoT/dp| · p / CoT`, with `p`'s scale 1 for `α`), where the
/// finite difference's own error is: the re-solved CoTs are reproducible to about 5e-10
/// relative (measured at the grounded band gaits; 1e-11 at the nominal one), which a step of
/// 1e-5 turns into up to 5e-5; the truncation error is below 1e-6 at that step. A step of 1e-4,
/// as one would first take, is too long in the band: the optimum's active set changes within
/// about 5e-5 of the apex height and leg length there, and such differences straddle it (errors
/// up to 3e-3). The tolerance 5e-5 is 1e-6 of the band's largest elasticities (about 40) and
/// far below what a missing term or a wrong sign would give (an elasticity of 0.01 or more).
///
/// At `α = 0` the multipliers give a lower bound on the right derivative only: where the optimum
/// idles the leg actuator under load (`ṙ0 = 0`, `F > 0`), both bounds of those slacks
/// (`s ≥ 0`, `s ≥ F ṙ0 + α R F²`) are active, the interior point splits their weight between
/// the two, and increasing `α` loads only the second (Gauvin's directional derivative takes the
/// largest split). The gap is measured at up to 7e-5 in elasticity units (7e-4 relative); the
/// test allows 2e-4 and requires the sign.
#[test]
fn sensitivities_match_finite_differences_of_warm_resolves() {
    const TOL: f64 = 5e-5;
    const ALPHA_AT_ZERO_GAP: f64 = 2e-4;
    for model in [Model::Aaslip, Model::Aslip] {
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            for (what, mut s, g) in gaits(model, method) {
                let sens = gait::sensitivities(&g).unwrap().unwrap();
                for (name, d) in sens.entries() {
                    let case = format!("{model} {method:?} {what} ({}): d CoT / d {name}", g.family());
                    let fd = finite_difference(&mut s, &g, name, 1e-5);
                    if !model.has_ankle() && matches!(name, "foot_length" | "r_ankle") {
                        // Neither enters the ASLIP's program: the re-solves are the same solve.
                        assert_eq!((d, fd), (0.0, 0.0), "{case}");
                        continue;
                    }
                    let unit = if name == "alpha" {
                        1.0
                    } else {
                        value(&g, name).abs()
                    } / g.cot;
                    let err = (d - fd) * unit;
                    if name == "alpha" && g.alpha == 0.0 {
                        assert!(
                            (-TOL..=ALPHA_AT_ZERO_GAP).contains(&-err),
                            "{case}: multipliers {d:e}, finite difference {fd:e}"
                        );
                    } else {
                        assert!(
                            err.abs() <= TOL,
                            "{case}: multipliers {d:e}, finite difference {fd:e} ({err:.1e} in elasticity units)"
                        );
                    }
                }
            }
        }
    }
}

/// CoT is dimensionless and every bound scales with `l0`, `m g` and `g`, so scaling the unit of
/// mass, length or time leaves it unchanged: `Σ (exponent of the unit in p) · elasticity(p) = 0`
/// for each unit (Euler's identity for a function homogeneous of degree 0). With `k ~ M T⁻²`,
/// `c ~ M T⁻¹`, `g ~ L T⁻²`, `v ~ L T⁻¹`, `R_leg ~ M⁻¹ T` (`R F²` is a power) and
/// `R_ankle ~ M⁻¹ L⁻² T` (`R τ²` is a power). A check independent of any re-solve; the
/// elasticities are accurate to about 1e-9 of their size (up to 40 in the band).
#[test]
fn elasticities_obey_dimensional_analysis() {
    for model in [Model::Aaslip, Model::Aslip] {
        for (what, _, g) in gaits(model, Method::Trapezoid) {
            let e = gait::sensitivities(&g).unwrap().unwrap().elasticities(&g);
            let mass = e.mass + e.stiffness + e.damping - e.r_leg - e.r_ankle;
            let length =
                e.gravity + e.leg_length + e.foot_length + e.apex_height + e.apex_velocity - 2.0 * e.r_ankle;
            let time =
                -2.0 * e.gravity - 2.0 * e.stiffness - e.damping - e.apex_velocity + e.r_leg + e.r_ankle;
            for (unit, sum) in [("mass", mass), ("length", length), ("time", time)] {
                assert!(
                    sum.abs() < 1e-6,
                    "{model} {what}: unit of {unit}: {sum:e} ({e:?})"
                );
            }
            // And the elasticities are the sensitivities scaled by p / CoT.
            let d = gait::sensitivities(&g).unwrap().unwrap();
            assert_eq!(e.apex_height, d.apex_height * g.apex_height / g.cot);
            assert_eq!(e.alpha, d.alpha * g.alpha / g.cot);
        }
    }
}

/// With the smoothed objective (its warm re-solves at tolerance 1e-10 stall in the near-kinks
/// of the smoothed `max`, so no finite differences), the sensitivities are those of the exact
/// program up to the smoothing: it moves the optimum by at most `ε T / (m g d)`, 1e-5 to 2e-5 of
/// the CoT, and the sensitivities by as much of their elasticity scale (measured: up to 4e-4 in
/// elasticity units where the elasticities reach 15). Allowed: 1e-4 · (1 + |elasticity|).
#[test]
fn smoothed_objective_has_the_exact_sensitivities_up_to_the_smoothing() {
    let p = ModelParams::default();
    for model in [Model::Aaslip, Model::Aslip] {
        for t in [GaitTargets::default(), targets(0.95, 1.0, 0.5)] {
            let exact_tr = Transcription::default();
            let smooth_tr = Transcription {
                objective: Objective::Smooth,
                ..exact_tr
            };
            let exact = GaitSolver::new(model, &exact_tr, tight())
                .unwrap()
                .solve(&p, &t)
                .unwrap();
            let smooth = GaitSolver::new(model, &smooth_tr, gait::default_solver_options())
                .unwrap()
                .solve_warm(&p, &t, &exact)
                .unwrap();
            assert!(exact.is_optimal() && smooth.is_optimal(), "{model} {t:?}");
            let a = gait::sensitivities(&exact).unwrap().unwrap().elasticities(&exact);
            let b = gait::sensitivities(&smooth)
                .unwrap()
                .unwrap()
                .elasticities(&smooth);
            for ((name, x), (_, y)) in a.entries().into_iter().zip(b.entries()) {
                assert!(
                    (x - y).abs() <= 1e-4 * (1.0 + x.abs()),
                    "{model} {t:?} {name}: exact {x}, smoothed {y}"
                );
            }
        }
    }
}

/// No sensitivities for a gait that did not converge, or whose optimizer point is missing (a
/// record read back without it); the fields are named as the parameters and targets.
#[test]
fn only_converged_gaits_have_sensitivities() {
    let mut s = common::solver(Model::Aaslip, &Transcription::default());
    let g = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
    assert!(gait::sensitivities(&g).unwrap().is_some());
    let mut failed = g.clone();
    failed.status = nlp::Status::IterationLimit;
    assert_eq!(gait::sensitivities(&failed).unwrap(), None);
    let mut bare = g.clone();
    bare.raw = gait::RawPoint::default();
    assert_eq!(gait::sensitivities(&bare).unwrap(), None);
    // Targets no gait reaches within the leg-force bound: the solve fails, and so no
    // sensitivities.
    let far = s
        .solve(&ModelParams::default(), &targets(1.0, 10.0, 0.5))
        .unwrap();
    assert!(!far.is_optimal());
    assert_eq!(gait::sensitivities(&far).unwrap(), None);
    let json = serde_json::to_value(gait::sensitivities(&g).unwrap().unwrap()).unwrap();
    let mut keys: Vec<&str> = json.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut names = Sensitivities::NAMES.to_vec();
    names.sort_unstable();
    assert_eq!(keys, names);
}
