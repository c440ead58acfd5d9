//! Repeated cold solves of one gait, for profiling (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};

fn main() -> Result<(), gait::GaitError> {
    let model = if std::env::args().any(|a| a == "aaslip") {
        Model::Aaslip
    } else {
        Model::Aslip
    };
    let knots = std::env::var("KNOTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let transcription = Transcription {
        knots,
        ..Transcription::default()
    };
    let mut s = GaitSolver::new(model, &transcription, gait::default_solver_options())?;
    let clock = std::time::Instant::now();
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    for _ in 0..reps {
        s.solve(&ModelParams::default(), &GaitTargets::default())?;
    }
    println!(
        "{model}: {:.3} ms per cold solve",
        clock.elapsed().as_secs_f64() / reps as f64 * 1e3
    );
    Ok(())
}
