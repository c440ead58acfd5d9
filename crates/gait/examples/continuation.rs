//! Mesh continuation against direct solves over random gaits of the paper's range
//! (development aid): `target/release/examples/continuation [KNOTS] [GAITS] [hs]` prints, per
//! model, the total iterations and seconds of both, the fallbacks to a direct solve, and every
//! gait where the two end differently (status, or CoT by more than 1e-6 relative).
use gait::{GaitError, GaitSolver, Method, Model, Transcription};

#[path = "../benches/common/mod.rs"]
mod common;
use common::gait;

fn main() -> Result<(), GaitError> {
    let arg = |i: usize, default: usize| {
        std::env::args()
            .nth(i)
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    };
    let (knots, gaits) = (arg(1, 300), arg(2, 60));
    let mut seed = 12345u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let points: Vec<[f64; 4]> = (0..gaits)
        .map(|_| {
            [
                uniform(0.6, 1.2),
                uniform(0.6, 1.6),
                uniform(0.0, 1.0),
                uniform(0.1, 0.8),
            ]
        })
        .collect();
    let method = if std::env::args().any(|a| a == "hs") {
        Method::HermiteSimpson
    } else {
        Method::Trapezoid
    };
    let transcription = Transcription {
        knots,
        method,
        ..Transcription::default()
    };
    for model in [Model::Aslip, Model::Aaslip] {
        let mut continued = GaitSolver::new(model, &transcription, gait::default_solver_options())?;
        let mut direct = GaitSolver::new(model, &transcription, gait::default_solver_options())?;
        direct.set_continuation(None)?;
        let (mut iterations, mut seconds, mut fallbacks, mut differing) = ([0; 2], [0.0; 2], 0, 0);
        for &[h, v, alpha, damping] in &points {
            let (p, t) = gait(h, v, alpha, damping);
            let a = continued.solve(&p, &t)?;
            let b = direct.solve(&p, &t)?;
            iterations[0] += a.iterations;
            iterations[1] += b.iterations;
            seconds[0] += a.solve_seconds;
            seconds[1] += b.solve_seconds;
            fallbacks += usize::from(a.continued_from.is_none());
            if a.status != b.status || (a.is_optimal() && (a.cot - b.cot).abs() > 1e-6 * b.cot.abs()) {
                differing += 1;
                println!(
                    "  {model} h {h:.3} v {v:.3} α {alpha:.2} c {damping:.2}: continued {} {} | direct {} {}",
                    a.status, a.cot, b.status, b.cot
                );
            }
        }
        println!(
            "{model}, {gaits} gaits at {knots} knots: iterations {} continued / {} direct, \
             seconds {:.3} / {:.3}, {fallbacks} fallbacks, {differing} differing",
            iterations[0], iterations[1], seconds[0], seconds[1]
        );
    }
    Ok(())
}
