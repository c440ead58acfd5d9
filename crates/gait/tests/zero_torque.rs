//! The AASLIP with every ankle torque fixed at zero is the ASLIP.
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{rel, solver, targets};
use gait::{GaitProblem, GaitSpec, Model, ModelParams, Objective, Transcription};
use nlp::Problem;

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
        let mut s = nlp::Solver::new(gait::default_solver_options()).unwrap();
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
