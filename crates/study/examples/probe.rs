fn main() {
    let t0 = std::time::Instant::now();
    let mut targets = gait::GaitTargets::default();
    targets.apex_height = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    targets.alpha = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(0.5);
    let r = gait::ankle_utility(&gait::ModelParams::default(), &targets, &gait::Transcription::default()).unwrap();
    println!("aslip {} {} it {} | aaslip {} {} it {} | U {:?} | {:?} | {:.2}s", r.aslip.status, r.aslip.cot, r.aslip.iterations, r.aaslip.status, r.aaslip.cot, r.aaslip.iterations, r.utility_percent, r.attempts.iter().map(|a| (a.start, a.status.as_str(), a.cot, a.iterations)).collect::<Vec<_>>(), t0.elapsed().as_secs_f64());
}
