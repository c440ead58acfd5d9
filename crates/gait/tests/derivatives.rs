//! The transcription's exact derivatives against finite differences, with the solver's checker.

use gait::{GaitProblem, GaitSpec, GaitTargets, Method, Model, Objective, Transcription};
use nlp::check::{check_derivatives, CheckSettings};
use nlp::Problem;

#[test]
fn derivatives_pass_the_solver_checker() {
    for model in [Model::Aaslip, Model::Aslip] {
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            for objective in [Objective::Slack, Objective::Smooth] {
                // A coarse smoothing keeps its curvature within reach of finite differences.
                let transcription = Transcription {
                    knots: 30,
                    method,
                    objective,
                    smoothing_epsilon: 0.05,
                };
                let spec = GaitSpec {
                    model,
                    transcription,
                    targets: GaitTargets {
                        apex_height: 1.05,
                        apex_velocity: 1.1,
                        alpha: 0.3,
                    },
                    ..GaitSpec::default()
                };
                let mut p = GaitProblem::new(&spec).unwrap();
                let mut x = vec![0.0; p.num_variables()];
                p.initial_point(&mut x);
                // Off the guess's symmetries, with a nonzero torque.
                for (i, v) in x.iter_mut().enumerate() {
                    *v += 0.01 * ((i as f64 * 0.7).sin());
                }
                for &i in &p.torque_variables() {
                    x[i] = 0.01 * (i as f64).cos();
                }
                let report = check_derivatives(&mut p, &x, &CheckSettings::default()).unwrap();
                assert!(report.passed(), "{model:?} {method:?} {objective:?}:\n{report}");
            }
        }
    }
}
