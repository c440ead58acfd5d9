//! Utility at one gait under several solver tolerances (development aid).
use gait::{GaitTargets, ModelParams, Transcription, UtilitySolver};

fn main() -> Result<(), gait::GaitError> {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let t = GaitTargets { apex_height: a[0], apex_velocity: 1.0, alpha: a[1] };
    for tol in [1e-8, 1e-9, 1e-10, 1e-11] {
        let mut o = gait::default_solver_options();
        o.tol = tol;
        let mut u = UtilitySolver::new(&Transcription::default(), o)?;
        let r = u.compute(&ModelParams::default(), &t, None)?;
        println!(
            "tol {tol:e}: U {:?} aslip {:.12} ({} it) aaslip {:.12} start {:?} attempts {:?}",
            r.utility_percent,
            r.aslip.cot,
            r.aslip.iterations,
            r.aaslip.cot,
            r.aaslip_start,
            r.attempts.iter().map(|a| (a.status.as_str(), a.cot, a.iterations)).collect::<Vec<_>>()
        );
    }
    Ok(())
}
