//! Cold solves of the 9 gaits of the `range` benchmark, for counting instructions
//! (development aid):
//! `KNOTS=300 [COARSE=60|0] valgrind --tool=callgrind --collect-atstart=no
//! --toggle-collect='*measured_solve*' target/release/examples/range [aaslip]`
//! (`COARSE=0`: a direct solve; unset: the default mesh continuation). `WARM=1` measures warm
//! starts instead: each gait from its optimum 0.005 lower in apex height (as the `warm` bench).
//! `ONLY=i` solves only the `i`-th gait (0–8), for per-gait counts. Each line gives the
//! iterations and the CoT in full precision, to diff against another build.
use gait::{GaitError, GaitSolver, GaitTargets, Model, ModelParams, Transcription};

#[path = "../benches/common/mod.rs"]
mod common;
use common::{gait, RANGE_GAITS};

#[inline(never)]
fn measured_warm_solve(
    s: &mut GaitSolver,
    p: &ModelParams,
    t: &GaitTargets,
    from: &gait::SolvedGait,
) -> Result<gait::SolvedGait, GaitError> {
    s.solve_warm(p, t, from)
}

#[inline(never)]
fn measured_solve(
    s: &mut GaitSolver,
    p: &ModelParams,
    t: &GaitTargets,
) -> Result<gait::SolvedGait, GaitError> {
    s.solve(p, t)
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
    for (i, (h, v, alpha, damping)) in RANGE_GAITS.into_iter().enumerate() {
        if env("ONLY").is_some_and(|only| only != i) {
            continue;
        }
        let (p, t) = gait(h, v, alpha, damping);
        if env("WARM").is_some_and(|w| w > 0) {
            let below = GaitTargets {
                apex_height: h - 0.005,
                ..t
            };
            let from = s.solve(&p, &below)?;
            let g = measured_warm_solve(&mut s, &p, &t, &from)?;
            println!(
                "h {h} v {v} α {alpha} c {damping}: {} warm iterations, CoT {:e}",
                g.iterations, g.cot
            );
            continue;
        }
        let g = measured_solve(&mut s, &p, &t)?;
        println!(
            "h {h} v {v} α {alpha} c {damping}: {} iterations, CoT {:e}",
            g.iterations, g.cot
        );
    }
    Ok(())
}
