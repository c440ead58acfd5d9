//! Polishing a converged gait with a tighter tolerance (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};

fn main() -> Result<(), gait::GaitError> {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let t = GaitTargets {
        apex_height: a[0],
        apex_velocity: a.get(2).copied().unwrap_or(1.0),
        alpha: a[1],
    };
    let p = ModelParams::default();
    let mut cots = Vec::new();
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = GaitSolver::new(model, &Transcription::default(), gait::default_solver_options())?;
        let g = s.solve(&p, &t)?;
        let mu = g.solver_stats.final_mu;
        s.set_options(nlp::Options {
            tol: std::env::var("PTOL")
                .ok()
                .and_then(|t| t.parse().ok())
                .unwrap_or(1e-10),
            max_iter: 30,
            print_log: std::env::var("LOG").is_ok(),
            ..s.options().clone()
        })?;
        let q = s.solve_warm(&p, &t, &g)?;
        println!(
            "{model}: {} {:.12} (mu {mu:e}) -> polish {} {:.12} in {} it (mu {:e})",
            g.status, g.cot, q.status, q.cot, q.iterations, q.solver_stats.final_mu
        );
        cots.push((g.cot, q.cot));
    }
    println!(
        "U before {:e} after {:e}",
        100.0 * (cots[0].0 - cots[1].0) / cots[0].0,
        100.0 * (cots[0].1 - cots[1].1) / cots[0].1
    );
    Ok(())
}
