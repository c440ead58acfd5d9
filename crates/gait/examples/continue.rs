//! Continuation in apex height from a solved gait (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};

fn main() -> Result<(), gait::GaitError> {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (v, alpha, c) = (a[0], a[1], a[2]);
    let model = if a.get(3).copied().unwrap_or(0.0) > 0.5 {
        Model::Aaslip
    } else {
        Model::Aslip
    };
    let p = ModelParams {
        damping: c,
        ..ModelParams::default()
    };
    let mut s = GaitSolver::new(model, &Transcription::default(), gait::default_solver_options())?;
    let mut prev = s.solve(
        &p,
        &GaitTargets {
            apex_height: 1.0,
            apex_velocity: v,
            alpha,
        },
    )?;
    println!("h 1.0: {} {}", prev.status, prev.cot);
    let mut h = 1.0;
    while h < 1.3 {
        h += 0.02;
        let t = GaitTargets {
            apex_height: h,
            apex_velocity: v,
            alpha,
        };
        let g = s.solve_warm(&p, &t, &prev)?;
        let cold = s.solve(&p, &t)?;
        let fmax = g.knots.iter().map(|k| k.leg_force).fold(0.0, f64::max);
        println!(
            "h {h:.2}: warm {} {:.6} it {} (Fmax {fmax:.3}, T {:.3}) | cold {} {:.6} it {}",
            g.status, g.cot, g.iterations, g.stance_time, cold.status, cold.cot, cold.iterations
        );
        if !g.is_optimal() {
            break;
        }
        prev = g;
    }
    Ok(())
}
