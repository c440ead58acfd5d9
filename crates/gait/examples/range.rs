//! Cold solves of the 9 gaits of the `range` benchmark, for counting instructions
//! (development aid):
//! `KNOTS=300 [COARSE=60|0] valgrind --tool=callgrind --collect-atstart=no
//! --toggle-collect='*measured_solve*' target/release/examples/range [aaslip]`
//! (`COARSE=0`: a direct solve; unset: the default mesh continuation).
use gait::{GaitError, GaitSolver, GaitTargets, Model, ModelParams, Transcription};

/// Apex height, apex velocity, α and damping of each gait (as in the `range` benchmark).
const POINTS: [(f64, f64, f64, f64); 9] = [
    (0.6, 1.0, 0.5, 0.4),
    (0.8, 0.6, 0.0, 0.1),
    (0.9, 1.6, 1.0, 0.8),
    (0.95, 1.0, 0.0, 0.4),
    (0.97, 1.2, 0.5, 0.8),
    (1.0, 1.0, 0.5, 0.4),
    (1.05, 0.8, 1.0, 0.1),
    (1.1, 1.2, 0.0, 0.4),
    (1.2, 1.0, 0.5, 0.4),
];

#[inline(never)]
fn measured_solve(s: &mut GaitSolver, p: &ModelParams, t: &GaitTargets) -> Result<usize, GaitError> {
    s.solve(p, t).map(|g| g.iterations)
}

fn main() -> Result<(), GaitError> {
    let model = if std::env::args().any(|a| a == "aaslip") {
        Model::Aaslip
    } else {
        Model::Aslip
    };
    let env = |name: &str| std::env::var(name).ok().and_then(|s| s.parse::<usize>().ok());
    let transcription = Transcription {
        knots: env("KNOTS").unwrap_or(30),
        ..Transcription::default()
    };
    let mut s = GaitSolver::new(model, &transcription, gait::default_solver_options())?;
    if let Some(c) = env("COARSE") {
        s.set_continuation((c > 0).then_some(c))?;
    }
    // Outside the measured calls: the structures and symbolic analyses.
    s.solve(&ModelParams::default(), &GaitTargets::default())?;
    for (h, v, alpha, damping) in POINTS {
        let t = GaitTargets {
            apex_height: h,
            apex_velocity: v,
            alpha,
        };
        let p = ModelParams {
            damping,
            ..ModelParams::default()
        };
        println!(
            "h {h} v {v} α {alpha} c {damping}: {} iterations",
            measured_solve(&mut s, &p, &t)?
        );
    }
    Ok(())
}
