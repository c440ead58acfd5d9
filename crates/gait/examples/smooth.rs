//! Smoothing continuation experiment (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Objective, Transcription};

fn main() -> Result<(), gait::GaitError> {
    let p = ModelParams::default();
    let t = GaitTargets::default();
    for model in [Model::Aslip, Model::Aaslip] {
        let slack = GaitSolver::new(model, &Transcription::default(), gait::default_solver_options())?
            .solve(&p, &t)?;
        let mut prev = None;
        let mut total = 0;
        for eps in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
            let tr = Transcription {
                objective: Objective::Smooth,
                smoothing_epsilon: eps,
                ..Transcription::default()
            };
            let mut s = GaitSolver::new(model, &tr, gait::default_solver_options())?;
            let g = match &prev {
                None => s.solve(&p, &t)?,
                Some(g) => s.solve_warm(&p, &t, g)?,
            };
            total += g.iterations;
            println!(
                "{model} eps {eps:e}: {} {:.10} in {} it (slack {:.10})",
                g.status, g.cot, g.iterations, slack.cot
            );
            prev = Some(g);
        }
        println!("total {total}");
    }
    Ok(())
}
