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
        for eps in std::env::var("EPS")
            .map(|e| e.split(',').filter_map(|x| x.parse().ok()).collect::<Vec<f64>>())
            .unwrap_or(vec![1e-2, 1e-3, 1e-4, 1e-5, 1e-6])
        {
            let tr = Transcription {
                objective: Objective::Smooth,
                smoothing_epsilon: eps,
                ..Transcription::default()
            };
            let mut o = gait::default_solver_options();
            if std::env::var("ADAPTIVE").is_ok() {
                o.mu_strategy = nlp::MuStrategy::Adaptive;
            }
            let mut s = GaitSolver::new(model, &tr, o)?;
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
