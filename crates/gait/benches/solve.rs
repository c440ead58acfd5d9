//! Cold and warm solves of the nominal gaits, and the derivative callbacks, at N = 30.

use criterion::{criterion_group, criterion_main, Criterion};
use gait::{GaitProblem, GaitSolver, GaitSpec, GaitTargets, Model, ModelParams, Transcription};
use nlp::Problem;

fn solves(c: &mut Criterion) {
    let tr = Transcription::default();
    let p = ModelParams::default();
    let t = GaitTargets::default();
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = GaitSolver::new(model, &tr, gait::default_solver_options()).unwrap();
        let first = s.solve(&p, &t).unwrap();
        assert!(first.is_optimal());
        c.bench_function(&format!("{model} cold solve N=30"), |b| {
            b.iter(|| s.solve(&p, &t).unwrap())
        });
        let near = GaitTargets {
            apex_height: 1.01,
            ..t
        };
        c.bench_function(&format!("{model} warm solve from a neighbour N=30"), |b| {
            b.iter(|| s.solve_warm(&p, &near, &first).unwrap())
        });
    }
}

fn callbacks(c: &mut Criterion) {
    for model in [Model::Aslip, Model::Aaslip] {
        let mut p = GaitProblem::new(&GaitSpec {
            model,
            ..GaitSpec::default()
        })
        .unwrap();
        let (n, m) = (p.num_variables(), p.num_constraints());
        let mut x = vec![0.0; n];
        p.initial_point(&mut x);
        let lambda = vec![0.3; m];
        let mut jv = vec![0.0; p.jacobian_structure().len()];
        let mut hv = vec![0.0; p.hessian_structure().len()];
        let mut flip = 1e-12;
        c.bench_function(&format!("{model} jacobian N=30"), |b| {
            b.iter(|| {
                // A new point each time, so the cache does not answer.
                flip = -flip;
                x[0] += flip;
                p.jacobian_values(&x, &mut jv).unwrap()
            })
        });
        c.bench_function(&format!("{model} hessian N=30"), |b| {
            b.iter(|| p.hessian_values(&x, 1.0, &lambda, &mut hv).unwrap())
        });
    }
}

criterion_group!(benches, solves, callbacks);
criterion_main!(benches);
