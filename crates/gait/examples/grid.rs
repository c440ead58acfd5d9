//! Cold-solve the paper's parameter ranges and report failures (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};

fn main() -> Result<(), gait::GaitError> {
    let tr = Transcription::default();
    let mut fails = 0;
    let mut total = 0;
    let mut iters = 0;
    for model in [Model::Aslip, Model::Aaslip] {
        let mut o = gait::default_solver_options();
        if let Some(t) = std::env::var("TOL").ok().and_then(|t| t.parse().ok()) {
            o.tol = t;
        }
        let mut s = GaitSolver::new(model, &tr, o)?;
        for h in [0.6, 0.7, 0.8, 0.9, 0.95, 1.0, 1.1, 1.2] {
            for v in [0.6, 1.0, 1.3, 1.6] {
                for alpha in [0.0, 0.5, 1.0] {
                    for c in [0.1, 0.4, 0.8] {
                        let p = ModelParams {
                            damping: c,
                            ..ModelParams::default()
                        };
                        let t = GaitTargets {
                            apex_height: h,
                            apex_velocity: v,
                            alpha,
                        };
                        let g = s.solve(&p, &t)?;
                        total += 1;
                        iters += g.iterations;
                        if !g.is_optimal() {
                            fails += 1;
                            println!(
                                "{model} h {h} v {v} alpha {alpha} c {c}: {} after {} it",
                                g.status, g.iterations
                            );
                        }
                    }
                }
            }
        }
    }
    println!(
        "{fails} of {total} failed; mean iterations {:.1}",
        iters as f64 / total as f64
    );
    Ok(())
}
