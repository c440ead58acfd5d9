//! Time the problem callbacks (development aid).
use gait::{GaitProblem, GaitSpec, Model};
use nlp::Problem;
use std::time::Instant;

fn main() -> Result<(), gait::GaitError> {
    for model in [Model::Aslip, Model::Aaslip] {
        let mut p = GaitProblem::new(&GaitSpec {
            model,
            ..GaitSpec::default()
        })?;
        let (n, m) = (p.num_variables(), p.num_constraints());
        let mut x = vec![0.0; n];
        p.initial_point(&mut x);
        let nj = p.jacobian_structure().len();
        let nh = p.hessian_structure().len();
        let mut g = vec![0.0; m];
        let mut jv = vec![0.0; nj];
        let mut hv = vec![0.0; nh];
        let lambda = vec![0.3; m];
        let reps = 2000;
        let t = Instant::now();
        for i in 0..reps {
            x[0] += 1e-12 * (i % 2) as f64 - 0.5e-12;
            p.constraints(&x, &mut g).unwrap();
        }
        let tc = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        for i in 0..reps {
            x[0] += 1e-12 * (i % 2) as f64 - 0.5e-12;
            p.jacobian_values(&x, &mut jv).unwrap();
        }
        let tj = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        for _ in 0..reps {
            p.hessian_values(&x, 1.0, &lambda, &mut hv).unwrap();
        }
        let th = t.elapsed().as_secs_f64() / reps as f64;
        println!(
            "{model}: n {n} m {m} nnz_jac {nj} nnz_hess {nh}: constraints {:.1} us, jacobian {:.1} us, hessian {:.1} us",
            tc * 1e6,
            tj * 1e6,
            th * 1e6
        );
    }
    Ok(())
}
