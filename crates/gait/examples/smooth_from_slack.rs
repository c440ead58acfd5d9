//! Smooth objective warm-started from the slack optimum (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Objective, Transcription};

fn main() -> Result<(), gait::GaitError> {
    let p = ModelParams::default();
    for t in [
        GaitTargets::default(),
        GaitTargets {
            apex_height: 0.9,
            apex_velocity: 1.2,
            alpha: 0.0,
        },
    ] {
        for model in [Model::Aslip, Model::Aaslip] {
            let slack = GaitSolver::new(model, &Transcription::default(), gait::default_solver_options())?
                .solve(&p, &t)?;
            let tr = Transcription {
                objective: Objective::Smooth,
                ..Transcription::default()
            };
            let mut s = GaitSolver::new(model, &tr, gait::default_solver_options())?;
            let g = s.solve_warm(&p, &t, &slack)?;
            println!(
                "{model}: slack {:.10} smooth {} {:.10} in {} it (rel {:.1e})",
                slack.cot,
                g.status,
                g.cot,
                g.iterations,
                (g.cot - slack.cot) / slack.cot
            );
        }
    }
    Ok(())
}
