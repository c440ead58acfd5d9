//! Time the cold-start guess (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};
use std::time::Instant;

fn main() -> Result<(), gait::GaitError> {
    let mut s = GaitSolver::new(
        Model::Aaslip,
        &Transcription::default(),
        gait::default_solver_options(),
    )?;
    for (h, v) in [(1.0, 1.0), (0.6, 0.6), (1.2, 0.6), (1.2, 1.6), (0.95, 1.6)] {
        let t = GaitTargets {
            apex_height: h,
            apex_velocity: v,
            alpha: 0.5,
        };
        let clock = Instant::now();
        let reps = 20;
        for _ in 0..reps {
            s.guess(&ModelParams::default(), &t)?;
        }
        println!(
            "h {h} v {v}: guess {:.1} us",
            clock.elapsed().as_secs_f64() / reps as f64 * 1e6
        );
    }
    Ok(())
}
