//! Solved gaits against the reference figures of the formulation and against each other.
//! Run with `--release`: each solve takes milliseconds there.

use gait::{
    GaitProblem, GaitSolver, GaitSpec, GaitTargets, Method, Model, ModelParams, Objective, SolvedGait,
    Transcription, UtilitySolver,
};
use nlp::Problem;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn targets(apex_height: f64, apex_velocity: f64, alpha: f64) -> GaitTargets {
    GaitTargets {
        apex_height,
        apex_velocity,
        alpha,
    }
}

fn solver(model: Model, tr: &Transcription) -> GaitSolver {
    GaitSolver::new(model, tr, gait::default_solver_options()).unwrap()
}

/// The reference rows of the formulation (nominal parameters, N = 30): both CoTs to 1e-5
/// relative, the utility to the table's two decimals.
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
        let tol = |c: f64| 1e-5 * c + 5e-7;
        assert!(
            (r.aslip.cot - cot_aslip).abs() <= tol(cot_aslip),
            "h = {h}: ASLIP CoT {}",
            r.aslip.cot
        );
        assert!(
            (r.aaslip.cot - cot_aaslip).abs() <= tol(cot_aaslip),
            "h = {h}: AASLIP CoT {}",
            r.aaslip.cot
        );
        let got = r.utility_percent.unwrap();
        assert!((got - util).abs() <= 0.005 + 1e-9, "h = {h}: U = {got}");
    }
}

/// `smooth`'s CoT lies above `exact`'s by at most the smoothing's bias bound (below), give or
/// take `rel_tol` of the CoT for the solvers' own errors.
fn within_smoothing_bias(
    exact: &SolvedGait,
    smooth: &SolvedGait,
    tr: &Transcription,
    rel_tol: f64,
    what: &str,
) {
    let p = &exact.params;
    let bias = tr.smoothing_epsilon * exact.stance_time / (p.mass * p.gravity * exact.distance);
    let diff = smooth.cot - exact.cot;
    let solver_tol = rel_tol * exact.cot;
    assert!(
        -solver_tol <= diff && diff <= bias + solver_tol,
        "{what}: slack {} smooth {} (bias bound {bias})",
        exact.cot,
        smooth.cot
    );
}

/// The smoothed objective's optimum is the exact one's, up to the smoothing's own bias: for any
/// trajectory `(z + sqrt(z² + ε²))/2 − max(0, z) ∈ (0, ε/2]`, so with two terms the smoothed
/// CoT exceeds the exact one by at most `ε T / (m g d)`. The smooth solves start from the slack
/// optimum (see `smooth_cold_solves_converge` for cold starts).
#[test]
fn slack_and_smooth_agree() {
    let slack = Transcription::default();
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..Transcription::default()
    };
    let p = ModelParams::default();
    for model in [Model::Aslip, Model::Aaslip] {
        let (mut a, mut b) = (solver(model, &slack), solver(model, &smooth));
        for t in [
            targets(1.0, 1.0, 0.5),
            targets(0.9, 1.2, 0.0),
            targets(1.1, 0.8, 1.0),
        ] {
            let ga = a.solve(&p, &t).unwrap();
            let gb = b.solve_warm(&p, &t, &ga).unwrap();
            assert!(
                ga.is_optimal() && gb.is_optimal(),
                "{model} {t:?}: {} / {}",
                ga.status,
                gb.status
            );
            within_smoothing_bias(&ga, &gb, &smooth, 1e-7, &format!("{model} {t:?}"));
        }
    }
}

/// At the band's centre the smoothed ASLIP problem is badly conditioned: its solve used to reach
/// the optimum to about 1e-8, stall in the line search and wander through 3000 restoration
/// iterations from a feasible point. It now stops at that point as `acceptable` (or converges),
/// quickly, within the smoothing's bias of the exact optimum.
#[test]
fn stalled_smooth_solve_stops_at_the_acceptable_point() {
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..Transcription::default()
    };
    let p = ModelParams::default();
    let (mut a, mut b) = (
        solver(Model::Aslip, &Transcription::default()),
        solver(Model::Aslip, &smooth),
    );
    for alpha in [0.0, 0.5, 1.0] {
        let t = targets(0.95, 1.0, alpha);
        let ga = a.solve(&p, &t).unwrap();
        let gb = b.solve(&p, &t).unwrap();
        assert!(ga.is_optimal(), "slack α = {alpha}: {}", ga.status);
        assert!(
            matches!(gb.status, nlp::Status::Optimal | nlp::Status::Acceptable),
            "smooth α = {alpha}: {} after {} iterations",
            gb.status,
            gb.iterations
        );
        assert!(gb.iterations < 200, "α = {alpha}: {} iterations", gb.iterations);
        assert!(
            gb.max_constraint_violation <= 1e-9,
            "α = {alpha}: {}",
            gb.max_constraint_violation
        );
        // An acceptable point carries the looser tolerance's error.
        within_smoothing_bias(&ga, &gb, &smooth, 1e-6, &format!("α = {alpha}"));
    }
}

/// Cold solves with the paper's smoothing (`ε = 1e-6`), through the exact program's optimum.
#[test]
fn smooth_cold_solves_converge() {
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..Transcription::default()
    };
    for model in [Model::Aslip, Model::Aaslip] {
        let g = solver(model, &smooth)
            .solve(&ModelParams::default(), &GaitTargets::default())
            .unwrap();
        assert!(g.is_optimal(), "{model}: {}", g.status);
    }
}

/// The AASLIP program with every torque fixed at zero.
struct ZeroTorque {
    inner: GaitProblem,
    torque: Vec<usize>,
}

impl Problem for ZeroTorque {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        self.inner.bounds(xl, xu, gl, gu);
        for &i in &self.torque {
            xl[i] = 0.0;
            xu[i] = 0.0;
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.hessian_structure()
    }
    fn objective(&mut self, x: &[f64]) -> nlp::EvalResult<f64> {
        self.inner.objective(x)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> nlp::EvalResult {
        self.inner.gradient(x, g)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> nlp::EvalResult {
        self.inner.constraints(x, g)
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> nlp::EvalResult {
        self.inner.jacobian_values(x, v)
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> nlp::EvalResult {
        self.inner.hessian_values(x, s, l, v)
    }
}

/// The AASLIP with τ forced to zero is the ASLIP.
#[test]
fn aaslip_with_zero_torque_is_aslip() {
    zero_torque_equals_aslip(Objective::Slack);
}

/// The same with the smoothed objective.
#[test]
fn aaslip_with_zero_torque_is_aslip_smooth() {
    zero_torque_equals_aslip(Objective::Smooth);
}

fn zero_torque_equals_aslip(objective: Objective) {
    let tr = Transcription {
        objective,
        ..Transcription::default()
    };
    let p = ModelParams::default();
    for t in [targets(1.0, 1.0, 0.5), targets(0.95, 1.0, 0.0)] {
        // The ASLIP optimum (smooth: from the slack optimum, as in `slack_and_smooth_agree`).
        let mut aslip_solver = solver(Model::Aslip, &tr);
        let aslip = match objective {
            Objective::Slack => aslip_solver.solve(&p, &t).unwrap(),
            Objective::Smooth => {
                let exact = solver(Model::Aslip, &Transcription::default())
                    .solve(&p, &t)
                    .unwrap();
                aslip_solver.solve_warm(&p, &t, &exact).unwrap()
            }
        };
        assert!(aslip.is_optimal(), "{objective:?} {t:?}: ASLIP {}", aslip.status);
        let spec = GaitSpec {
            model: Model::Aaslip,
            targets: t,
            transcription: tr,
            ..GaitSpec::default()
        };
        let inner = GaitProblem::new(&spec).unwrap();
        let torque = inner.torque_variables();
        assert_eq!(torque.len(), 30);
        // Slack: a cold start; smooth: from the ASLIP optimum (τ = 0 already).
        let warm = match objective {
            Objective::Slack => None,
            Objective::Smooth => Some(inner.warm_start_from(&aslip).unwrap()),
        };
        let mut zt = ZeroTorque { inner, torque };
        let mut s = nlp::Solver::new(gait::default_solver_options());
        let sol = match &warm {
            None => s.solve(&mut zt),
            Some(w) => s.solve_warm(&mut zt, w),
        };
        assert!(sol.status.is_optimal(), "{objective:?} {t:?}: {}", sol.status);
        assert!(zt.torque.iter().all(|&i| sol.x[i] == 0.0));
        let zero_torque = zt.inner.cost_of_transport(&sol.x);
        // Both are interior-point optima, each off by its barrier terms (about 1e-7 relative
        // here): equal to well within 1e-6.
        assert!(
            rel(zero_torque, aslip.cot) < 1e-6,
            "{objective:?} {t:?}: {zero_torque} vs {}",
            aslip.cot
        );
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

/// Simulating the optimized controls reproduces the gait better and better as knots are added.
#[test]
fn verification_errors_shrink_with_knots() {
    for method in [Method::Trapezoid, Method::HermiteSimpson] {
        let mut last: Option<(f64, f64, f64)> = None;
        for knots in [15, 30, 60] {
            let tr = Transcription {
                knots,
                method,
                ..Transcription::default()
            };
            let g = solver(Model::Aaslip, &tr)
                .solve(&ModelParams::default(), &GaitTargets::default())
                .unwrap();
            assert!(g.is_optimal(), "{method:?} N = {knots}: {}", g.status);
            let v = g.verification.unwrap();
            let now = (
                v.apex_height_error.abs(),
                v.apex_velocity_error.abs(),
                v.max_state_deviation,
            );
            if let Some(prev) = last {
                assert!(
                    now.0 < prev.0 && now.1 < prev.1 && now.2 < prev.2,
                    "{method:?} N = {knots}: {now:?} vs {prev:?}"
                );
            }
            last = Some(now);
        }
    }
}

/// Hermite–Simpson is more accurate than the trapezoid at the same mesh, and both agree on the
/// optimum to the trapezoid's accuracy.
#[test]
fn hermite_simpson_agrees_and_is_more_accurate() {
    let trap = solver(Model::Aslip, &Transcription::default())
        .solve(&ModelParams::default(), &GaitTargets::default())
        .unwrap();
    let hs_tr = Transcription {
        method: Method::HermiteSimpson,
        ..Transcription::default()
    };
    let hs = solver(Model::Aslip, &hs_tr)
        .solve(&ModelParams::default(), &GaitTargets::default())
        .unwrap();
    assert!(trap.is_optimal() && hs.is_optimal());
    assert!(rel(hs.cot, trap.cot) < 1e-2, "{} vs {}", hs.cot, trap.cot);
    let (vt, vh) = (trap.verification.unwrap(), hs.verification.unwrap());
    assert!(vh.max_state_deviation < vt.max_state_deviation);
    assert_eq!(hs.knots.len(), 30);
}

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

/// A warm start from a gait's own optimum returns it at once; from a neighbour, it converges
/// to the neighbour's cold optimum.
#[test]
fn warm_starts() {
    let tr = Transcription::default();
    let mut s = solver(Model::Aaslip, &tr);
    let p = ModelParams::default();
    let a = s.solve(&p, &GaitTargets::default()).unwrap();
    let again = s.solve_warm(&p, &GaitTargets::default(), &a).unwrap();
    assert!(again.is_optimal());
    assert!(rel(again.cot, a.cot) < 1e-8);
    assert!(again.iterations < a.iterations);
    let next = targets(1.02, 1.0, 0.5);
    let warm = s.solve_warm(&p, &next, &a).unwrap();
    let cold = s.solve(&p, &next).unwrap();
    assert!(warm.is_optimal() && cold.is_optimal());
    assert!(rel(warm.cot, cold.cot) < 1e-6);
    assert!(warm.iterations < cold.iterations);
    // A record with an impossible mesh (say, edited by hand) is an error, not a panic.
    let mut broken = a.clone();
    broken.transcription.knots = 1;
    assert_eq!(
        s.solve_warm(&p, &next, &broken).unwrap_err().parameter(),
        Some("knots")
    );
    // Another collocation method is an error, not a bad start.
    let mut other = solver(
        Model::Aaslip,
        &Transcription {
            method: Method::HermiteSimpson,
            ..tr
        },
    );
    assert!(matches!(
        other.solve_warm(&p, &next, &a),
        Err(gait::GaitError::WarmStartMismatch { .. })
    ));
}

/// A gait on a coarse mesh, interpolated onto a finer one, starts near the fine optimum (much
/// nearer than the guess) and converges to the fine mesh's cold optimum, for both methods and
/// from either model.
#[test]
fn warm_starts_from_another_mesh() {
    let p = ModelParams::default();
    let t = targets(1.0, 1.2, 0.5);
    for method in [Method::Trapezoid, Method::HermiteSimpson] {
        let coarse_tr = Transcription {
            knots: 20,
            method,
            ..Transcription::default()
        };
        let fine_tr = Transcription {
            knots: 47,
            ..coarse_tr
        };
        for (from_model, model) in [(Model::Aaslip, Model::Aaslip), (Model::Aslip, Model::Aaslip)] {
            let from = solver(from_model, &coarse_tr).solve(&p, &t).unwrap();
            let mut fine = solver(model, &fine_tr);
            fine.set_continuation(None).unwrap();
            let cold = fine.solve(&p, &t).unwrap();
            assert!(from.is_optimal() && cold.is_optimal());
            // The mapped start against the guess, state by state at the knots.
            let problem = GaitProblem::new(&GaitSpec {
                model,
                params: p,
                targets: t,
                transcription: fine_tr,
            })
            .unwrap();
            let warm_start = problem.warm_start_from(&from).unwrap();
            let mut guess = vec![0.0; cold.raw.x.len()];
            problem.initial_point(&mut guess);
            let points = fine_tr.points();
            let nvp = (cold.raw.x.len() - 3) / points;
            // The six states of every point (controls may switch between knots).
            let dist = |x: &[f64]| {
                (0..points * nvp)
                    .filter(|i| i % nvp < 6)
                    .map(|i| (x[i] - cold.raw.x[i]).abs())
                    .fold(0.0, f64::max)
            };
            let stance = |x: &[f64]| x[x.len() - 3];
            // The models' optima differ: only a gait of the same model must start near.
            let same = from_model == model;
            assert!(
                !same || (stance(&warm_start.x) - cold.stance_time).abs() < 0.02 * cold.stance_time,
                "{method:?} {from_model}: T {} vs {}",
                stance(&warm_start.x),
                cold.stance_time
            );
            let (d_warm, d_guess) = (dist(&warm_start.x), dist(&guess));
            assert!(
                !same || d_warm < 0.15 * d_guess,
                "{method:?} {from_model}: mapped start {d_warm} from the optimum, guess {d_guess}"
            );
            let warm = fine.solve_warm(&p, &t, &from).unwrap();
            assert!(warm.is_optimal(), "{method:?} {from_model}: {}", warm.status);
            assert!(rel(warm.cot, cold.cot) < 1e-7, "{} vs {}", warm.cot, cold.cot);
            assert_eq!(warm.knots.len(), 47);
        }
    }
}

/// Cold solves on a fine mesh go through a coarse one by default and reach the direct
/// solve's optimum.
#[test]
fn mesh_continuation_reaches_the_direct_optimum() {
    let tr = Transcription {
        knots: 160,
        ..Transcription::default()
    };
    assert_eq!(gait::default_coarse_knots(160), Some(32));
    assert_eq!(gait::default_coarse_knots(99), None);
    assert_eq!(gait::default_coarse_knots(100), Some(30));
    assert_eq!(gait::default_coarse_knots(2000), Some(400));
    for model in [Model::Aslip, Model::Aaslip] {
        let mut cont = solver(model, &tr);
        assert_eq!(cont.continuation(), Some(32));
        let mut direct = solver(model, &tr);
        direct.set_continuation(None).unwrap();
        assert_eq!(direct.continuation(), None);
        for (h, v, alpha, c) in [(0.6, 1.0, 0.5, 0.4), (0.95, 1.0, 0.0, 0.4), (1.1, 1.2, 1.0, 0.8)] {
            let p = ModelParams {
                damping: c,
                ..ModelParams::default()
            };
            let a = cont.solve(&p, &targets(h, v, alpha)).unwrap();
            let b = direct.solve(&p, &targets(h, v, alpha)).unwrap();
            assert!(
                a.is_optimal() && b.is_optimal(),
                "{model} h {h}: {} / {}",
                a.status,
                b.status
            );
            assert_eq!(a.continued_from, Some(32));
            assert_eq!(b.continued_from, None);
            assert_eq!(a.start, gait::Start::Cold);
            assert!(rel(a.cot, b.cot) < 1e-7, "{model} h {h}: {} vs {}", a.cot, b.cot);
            // The iterations include the coarse solve's.
            assert!(a.iterations > a.solver_stats.iterations);
        }
    }
    // The smoothed objective continues its exact first solve.
    let smooth = Transcription {
        objective: Objective::Smooth,
        ..tr
    };
    let mut s = solver(Model::Aslip, &smooth);
    assert_eq!(s.continuation(), Some(32));
    let g = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
    assert!(g.is_optimal(), "{}", g.status);
    assert_eq!(g.continued_from, Some(32));
    // The utility's polished gaits keep the record of it (the ASLIP has only the cold start).
    let mut u = UtilitySolver::new(&tr, gait::default_solver_options()).unwrap();
    let r = u
        .compute(&ModelParams::default(), &GaitTargets::default(), None)
        .unwrap();
    assert!(r.aslip.polished);
    assert_eq!(r.aslip.continued_from, Some(32));
}

/// The iteration limit bounds all the stages of a cold solve together.
#[test]
fn the_iteration_limit_covers_every_stage() {
    let tr = Transcription {
        knots: 160,
        ..Transcription::default()
    };
    for (model, objective) in [
        (Model::Aslip, Objective::Slack),
        (Model::Aaslip, Objective::Smooth),
    ] {
        let tr = Transcription { objective, ..tr };
        let options = nlp::Options {
            max_iter: 12,
            ..gait::default_solver_options()
        };
        let mut s = GaitSolver::new(model, &tr, options).unwrap();
        let g = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
        assert!(
            g.iterations <= 12,
            "{model} {objective:?}: {} iterations",
            g.iterations
        );
        assert_eq!(g.status, nlp::Status::IterationLimit, "{model} {objective:?}");
        // The limit is the solver's again afterwards.
        assert_eq!(s.options_mut().max_iter, 12);
    }
}

/// A continuation from a mesh that is not coarser, or too coarse to hold a gait, is refused.
#[test]
fn bad_coarse_meshes_are_refused() {
    let mut s = solver(Model::Aslip, &Transcription::default());
    for c in [0, 2, 30, 31] {
        let e = s.set_continuation(Some(c)).unwrap_err();
        assert_eq!(e.parameter(), Some("coarse_knots"), "{c}");
    }
    s.set_continuation(Some(10)).unwrap();
    assert_eq!(s.continuation(), Some(10));
    let g = s.solve(&ModelParams::default(), &GaitTargets::default()).unwrap();
    assert!(g.is_optimal());
    assert_eq!(g.continued_from, Some(10));
}

/// The solved-gait record survives a JSON round trip.
#[test]
fn solved_gait_json_round_trip() {
    let tr = Transcription {
        knots: 10,
        ..Transcription::default()
    };
    let g = solver(Model::Aslip, &tr)
        .solve(&ModelParams::default(), &GaitTargets::default())
        .unwrap();
    let text = serde_json::to_string(&g).unwrap();
    let back: SolvedGait = serde_json::from_str(&text).unwrap();
    assert_eq!(back.status, g.status);
    assert_eq!(back.knots.len(), g.knots.len());
    // serde_json reads floats back to within an ulp or so.
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    for (a, b) in back.knots.iter().zip(&g.knots) {
        assert!(close(a.x, b.x) && close(a.vy, b.vy) && close(a.leg_force, b.leg_force) && close(a.t, b.t));
    }
    assert!(back.raw.x.iter().zip(&g.raw.x).all(|(a, b)| close(*a, *b)));
    assert!(back
        .raw
        .lambda
        .iter()
        .zip(&g.raw.lambda)
        .all(|(a, b)| close(*a, *b)));
    assert!(close(back.cot, g.cot));
    assert!(text.contains("\"status\":\"optimal\""));
}

/// Below the transition the optimal gaits have almost no flight (touchdown a hair below the
/// apex: grounded running); above it a real aerial phase.
#[test]
fn flight_appears_at_the_transition() {
    let mut s = solver(Model::Aslip, &Transcription::default());
    let drop = |s: &mut GaitSolver, h: f64| {
        let g = s.solve(&ModelParams::default(), &targets(h, 1.0, 0.0)).unwrap();
        assert!(g.is_optimal());
        let td = g.knots[0];
        assert!(td.x < 0.0 && g.knots[29].x > 0.0 && td.vy <= 0.0);
        h - td.y
    };
    for h in [0.7, 0.8, 0.9] {
        let d = drop(&mut s, h);
        assert!(d < 0.005, "h = {h}: flight drop {d}");
    }
    for h in [1.0, 1.1] {
        let d = drop(&mut s, h);
        assert!(d > 0.05, "h = {h}: flight drop {d}");
    }
}

/// Dimensional consistency: the nominal gait in SI-like units (70 kg, 9.81 m/s², 0.9 m legs,
/// every parameter scaled accordingly) has the same cost of transport.
#[test]
fn dimensional_scaling_leaves_the_cot_unchanged() {
    let (m, g, l0) = (70.0, 9.81, 0.9);
    let s = f64::sqrt(g * l0);
    let p = ModelParams {
        mass: m,
        gravity: g,
        leg_length: l0,
        stiffness: 20.0 * m * g / l0,
        damping: 0.4 * m * g / s,
        foot_length: 0.15 * l0,
        r_leg: 0.028 * s / (m * g),
        r_ankle: 0.5 * s / (m * g * l0 * l0),
    };
    let t = targets(l0, s, 0.5);
    for model in [Model::Aslip, Model::Aaslip] {
        let nominal = solver(model, &Transcription::default())
            .solve(&ModelParams::default(), &GaitTargets::default())
            .unwrap();
        let scaled = solver(model, &Transcription::default()).solve(&p, &t).unwrap();
        assert!(
            nominal.is_optimal() && scaled.is_optimal(),
            "{model}: {}",
            scaled.status
        );
        assert!(
            rel(scaled.cot, nominal.cot) < 1e-6,
            "{model}: {} vs {}",
            scaled.cot,
            nominal.cot
        );
        assert!(rel(scaled.stance_time, nominal.stance_time * (l0 / g).sqrt()) < 1e-5);
        assert!(rel(scaled.distance, nominal.distance * l0) < 1e-5);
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
    assert!(warm.aaslip_neighbour_cot.is_some() && warm.aaslip_cold_cot.is_none());
    assert!(cold.aaslip_cold_cot.is_some() && cold.aaslip_warm_cot.is_some());
    assert!(rel(warm.aslip.cot, cold.aslip.cot) < 1e-7);
    assert!(rel(warm.aaslip.cot, cold.aaslip.cot) < 1e-7);
    assert!((warm.utility_percent.unwrap() - cold.utility_percent.unwrap()).abs() < 1e-4);
    assert!(warm.polish_tol.is_some());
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
