//! Gait solve benchmarks (issue 5): cold solves at several mesh sizes, warm-started
//! neighbours, and the phases of one interior-point iteration at the default mesh.
//!
//! Run with `cargo bench -p aaslip-gait --bench gait`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use gait::{default_solver_options, GaitSolver, GaitTargets, Model, ModelParams, Transcription};
use nlp::bench_internals::{KktSolver, SparseLdlt};
use nlp::Problem;
use std::hint::black_box;

mod common;
use common::{gait, RANGE_GAITS};

fn solver(model: Model, knots: usize) -> GaitSolver {
    let transcription = Transcription {
        knots,
        ..Transcription::default()
    };
    match GaitSolver::new(model, &transcription, default_solver_options()) {
        Ok(s) => s,
        Err(e) => panic!("cannot build the gait solver: {e}"),
    }
}

fn direct_solver(model: Model, knots: usize) -> GaitSolver {
    let mut s = solver(model, knots);
    if let Err(e) = s.set_continuation(None) {
        panic!("cannot turn the continuation off: {e}");
    }
    s
}

/// Cold solves of the nominal gait from the default guess, with the default mesh continuation
/// (from 100 knots on) and, in `direct`, without it.
fn cold(c: &mut Criterion) {
    let mut group = c.benchmark_group("cold");
    group.sample_size(10);
    let params = ModelParams::default();
    let targets = GaitTargets::default();
    for model in [Model::Aslip, Model::Aaslip] {
        for knots in [30, 100, 300] {
            let mut s = solver(model, knots);
            group.bench_with_input(BenchmarkId::new(format!("{model:?}"), knots), &knots, |b, _| {
                b.iter(|| black_box(s.solve(&params, &targets).map(|g| g.cot)))
            });
        }
    }
    group.finish();
    let mut group = c.benchmark_group("direct");
    group.sample_size(10);
    for model in [Model::Aslip, Model::Aaslip] {
        for knots in [100, 300] {
            let mut s = direct_solver(model, knots);
            group.bench_with_input(BenchmarkId::new(format!("{model:?}"), knots), &knots, |b, _| {
                b.iter(|| black_box(s.solve(&params, &targets).map(|g| g.cot)))
            });
        }
    }
    group.finish();
}

/// Cold solves over the paper's range: apex heights 0.6–1.2 (with the band at 0.95),
/// velocities 0.6–1.6, α 0–1 and damping 0.1–0.8, at N = 30 (`range`) and at N = 300 with
/// (`range300`) and without (`range300direct`) the mesh continuation; the README reports
/// their medians.
fn range(c: &mut Criterion) {
    for (name, knots, continued) in [
        ("range", 30, true),
        ("range300", 300, true),
        ("range300direct", 300, false),
    ] {
        range_at(c, name, knots, continued);
    }
}

fn range_at(c: &mut Criterion, name: &str, knots: usize, continued: bool) {
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = if continued {
            solver(model, knots)
        } else {
            direct_solver(model, knots)
        };
        for (h, v, alpha, damping) in RANGE_GAITS {
            let (params, targets) = gait(h, v, alpha, damping);
            let id = format!("{model:?}/h{h}_v{v}_a{alpha}_c{damping}");
            group.bench_function(id, |b| {
                b.iter(|| black_box(s.solve(&params, &targets).map(|g| g.cot)))
            });
        }
    }
    group.finish();
}

/// Warm start from the optimum of a neighbour 0.005 lower in apex height, as in a sweep.
fn warm(c: &mut Criterion) {
    let mut group = c.benchmark_group("warm");
    let params = ModelParams::default();
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = solver(model, 30);
        let from = match s.solve(&params, &GaitTargets::default()) {
            Ok(g) => g,
            Err(e) => panic!("{e}"),
        };
        let next = GaitTargets {
            apex_height: GaitTargets::default().apex_height + 0.005,
            ..GaitTargets::default()
        };
        group.bench_function(format!("{model:?}/30"), |b| {
            b.iter(|| black_box(s.solve_warm(&params, &next, &from).map(|g| g.cot)))
        });
    }
    group.finish();
}

/// One iteration's phases at N = 30: problem evaluation (all callbacks), and the
/// factorization and solve of a KKT matrix of the gait problem's structure.
fn phases(c: &mut Criterion) {
    let mut group = c.benchmark_group("phases");
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = solver(model, 30);
        let optimum = match s.solve(&ModelParams::default(), &GaitTargets::default()) {
            Ok(g) => g,
            Err(e) => panic!("{e}"),
        };
        let p = s.problem();
        let (n, m) = (p.num_variables(), p.num_constraints());
        let x = optimum.raw.x.clone();
        let lambda = optimum.raw.lambda.clone();
        let jac_s = p.jacobian_structure();
        let hess_s = p.hessian_structure();
        let mut g = vec![0.0; m];
        let mut grad = vec![0.0; n];
        let mut jac = vec![0.0; jac_s.len()];
        let mut hess = vec![0.0; hess_s.len()];
        let mut y = x.clone();
        let mut flip = false;
        group.bench_function(format!("{model:?}/evaluate"), |b| {
            b.iter(|| {
                // Alternate between two points, so no callback can reuse a cached result.
                flip = !flip;
                y[0] = x[0] + if flip { 1e-12 } else { -1e-12 };
                let f = p.objective(&y);
                let _ = p.constraints(&y, &mut g);
                let _ = p.gradient(&y, &mut grad);
                let _ = p.jacobian_values(&y, &mut jac);
                let _ = p.hessian_values(&y, 1.0, &lambda, &mut hess);
                black_box((f, hess[0]))
            })
        });
        // The KKT matrix [W + Σ, Jᵀ; J, −δc I] at the optimum, with unit barrier terms.
        let dim = n + m;
        let mut rows: Vec<usize> = hess_s.iter().map(|e| e.0).collect();
        let mut cols: Vec<usize> = hess_s.iter().map(|e| e.1).collect();
        rows.extend(jac_s.iter().map(|e| n + e.0));
        cols.extend(jac_s.iter().map(|e| e.1));
        rows.extend(0..dim);
        cols.extend(0..dim);
        let mut vals = hess.clone();
        vals.extend_from_slice(&jac);
        vals.extend((0..dim).map(|i| if i < n { 1.0 } else { -1e-9 }));
        let mut kkt = SparseLdlt::default();
        if let Err(e) = kkt.analyze(dim, &rows, &cols) {
            panic!("{e}");
        }
        let mut rhs = vec![1.0; dim];
        group.bench_function(format!("{model:?}/factorize"), |b| {
            b.iter(|| black_box(kkt.factorize(&vals)))
        });
        group.bench_function(format!("{model:?}/solve"), |b| {
            b.iter(|| {
                rhs.fill(1.0);
                black_box(kkt.solve(&mut rhs))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, cold, range, warm, phases);
criterion_main!(benches);
