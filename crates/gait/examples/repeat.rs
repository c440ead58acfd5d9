//! Repeated solves of one gait, for profiling (development aid): cold solves of the default
//! gait, or with `WARM=1` the `warm` bench's solve (from the default optimum to a gait 0.005
//! higher), `REPS` times. `LOG=1` prints the solver's log and the last solve's statistics and
//! verification. Under callgrind, `--toggle-collect='*measured_solve*'` counts the solves alone.
use gait::{GaitError, GaitSolver, GaitTargets, Model, ModelParams, SolvedGait, Transcription};

#[inline(never)]
fn measured_solve(
    s: &mut GaitSolver,
    p: &ModelParams,
    t: &GaitTargets,
    from: Option<&SolvedGait>,
) -> Result<SolvedGait, GaitError> {
    match from {
        Some(f) => s.solve_warm(p, t, f),
        None => s.solve(p, t),
    }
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
    let mut options = gait::default_solver_options();
    let options_log = env("LOG").is_some_and(|l| l > 0);
    options.print_log = options_log;
    let mut s = GaitSolver::new(model, &transcription, options)?;
    let p = ModelParams::default();
    let from = s.solve(&p, &GaitTargets::default())?;
    let warm = env("WARM").is_some_and(|w| w > 0);
    let t = if warm {
        GaitTargets {
            apex_height: GaitTargets::default().apex_height + 0.005,
            ..GaitTargets::default()
        }
    } else {
        GaitTargets::default()
    };
    let reps = env("REPS").unwrap_or(300);
    let clock = std::time::Instant::now();
    let mut last = None;
    for _ in 0..reps {
        last = Some(measured_solve(&mut s, &p, &t, warm.then_some(&from))?);
    }
    let iterations = last.as_ref().map_or(0, |g| g.iterations);
    if let Some(g) = last.as_ref().filter(|_| options_log) {
        eprintln!("{:?}", g.solver_stats);
        eprintln!("{:?}", g.verification);
    }
    println!(
        "{model}: {:.3} ms per {} solve, {iterations} iterations",
        clock.elapsed().as_secs_f64() / reps.max(1) as f64 * 1e3,
        if warm { "warm" } else { "cold" }
    );
    Ok(())
}
