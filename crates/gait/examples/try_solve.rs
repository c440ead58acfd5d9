//! Solve one gait and print a summary (development aid).
use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};

fn main() -> Result<(), gait::GaitError> {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let h = args.first().copied().unwrap_or(1.0);
    let v = args.get(1).copied().unwrap_or(1.0);
    let alpha = args.get(2).copied().unwrap_or(0.5);
    let log = std::env::var("LOG").is_ok();
    let targets = GaitTargets {
        apex_height: h,
        apex_velocity: v,
        alpha,
    };
    for model in [Model::Aslip, Model::Aaslip] {
        let mut opts = gait::default_solver_options();
        opts.print_log = log;
        if std::env::var("DENSE").is_ok() {
            opts.linear_solver = nlp::LinearSolverKind::DenseBunchKaufman;
        }
        let mut s = GaitSolver::new(model, &Transcription::default(), opts)?;
        let g = s.solve(&ModelParams::default(), &targets)?;
        println!(
            "{model}: {} cot {:.6} E {:.6} d {:.6} T {:.4} it {} {:.2} ms viol {:.1e} ver {:?}",
            g.status,
            g.cot,
            g.energy,
            g.distance,
            g.stance_time,
            g.iterations,
            g.solve_seconds * 1e3,
            g.max_constraint_violation,
            g.verification
                .map(|v| (v.apex_height_error, v.apex_velocity_error, v.max_state_deviation))
        );
        let st = &g.solver_stats;
        println!(
            "   evals {:.2} ms (obj {} con {} jac {} hess {}), assembly {:.2} ms, factor {:.2} ms ({}), solves {:.2} ms, total {:.2} ms",
            st.eval_seconds * 1e3,
            st.objective_evals,
            st.constraint_evals,
            st.jacobian_evals,
            st.hessian_evals,
            st.assembly_seconds * 1e3,
            st.factor_seconds * 1e3,
            st.factorizations,
            st.solve_seconds * 1e3,
            st.total_seconds * 1e3
        );
    }
    Ok(())
}
