//! Cold solves of the 9 gaits of the `range` benchmark, for counting instructions
//! (development aid):
//! `KNOTS=300 [COARSE=60|0] valgrind --tool=callgrind --collect-atstart=no
//! --toggle-collect='*measured_solve*' target/release/examples/range [aaslip]`
//! (`COARSE=0`: a direct solve; unset: the default mesh continuation).
use gait::{GaitError, GaitSolver, GaitTargets, Model, ModelParams, Transcription};

#[path = "../benches/common/mod.rs"]
mod common;
use common::{gait, RANGE_GAITS};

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
    for (h, v, alpha, damping) in RANGE_GAITS {
        let (p, t) = gait(h, v, alpha, damping);
        println!(
            "h {h} v {v} α {alpha} c {damping}: {} iterations",
            measured_solve(&mut s, &p, &t)?
        );
    }
    Ok(())
}
