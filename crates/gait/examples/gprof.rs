use gait::*;
fn main() {
    let mut gs = GaitSolver::new(Model::Aslip, &Transcription::default(), default_solver_options()).unwrap();
    for _ in 0..20 {
        let _ = gs
            .solve(&ModelParams::default(), &GaitTargets::default())
            .unwrap();
    }
}
