//! Factorize + solve of KKT matrices shaped like the gait collocation problem.
//!
//! `gait_kkt(30)` has 837 rows (the 30-knot default), `gait_kkt(300)` 8 397.
//!
//! The solvers are internal: run with `cargo bench -p aaslip-nlp --bench kkt --features bench-internals`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use nlp::bench_internals::{DenseBunchKaufman, KktSolver, SparseLdlt, SparseLdltMethod};

/// Lower-triangle triplets of a regularized KKT matrix `[W + Σ + δw I, Jᵀ; J, −δc I]` laid out
/// like a trapezoidal collocation with `knots` knots: per knot 8 state/control variables with a
/// dense Hessian block, 2 cost slacks and 6 inequality slacks (diagonal `Σ` only); a free final
/// time coupled to every state/control; 6 defect rows per interval (both knots and the final
/// time), 6 inequality rows per knot (the knot's variables and its slack), 2 boundary rows.
struct Kkt {
    dim: usize,
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

fn gait_kkt(knots: usize) -> Kkt {
    let (nx, ncost, nineq, ndef) = (8, 2, 6, 6);
    let per_knot = nx + ncost + nineq;
    let n = knots * per_knot + 1;
    let t_var = n - 1;
    let m = (knots - 1) * ndef + knots * nineq + 2;
    let dim = n + m;
    let mut k = Kkt {
        dim,
        rows: Vec::new(),
        cols: Vec::new(),
        vals: Vec::new(),
    };
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let push = |k: &mut Kkt, r: usize, c: usize, v: f64| {
        k.rows.push(r.max(c));
        k.cols.push(r.min(c));
        k.vals.push(v);
    };
    let var = |knot: usize, i: usize| knot * per_knot + i;
    for q in 0..knots {
        for i in 0..nx {
            for j in 0..i {
                push(&mut k, var(q, i), var(q, j), rand());
            }
            push(&mut k, t_var, var(q, i), 0.1 * rand());
        }
    }
    let mut row = n;
    for q in 0..knots - 1 {
        for _ in 0..ndef {
            for qq in [q, q + 1] {
                for i in 0..nx {
                    push(&mut k, row, var(qq, i), rand());
                }
            }
            push(&mut k, row, t_var, rand());
            row += 1;
        }
    }
    for q in 0..knots {
        for s in 0..nineq {
            for i in 0..nx {
                push(&mut k, row, var(q, i), rand());
            }
            push(&mut k, row, var(q, nx + ncost + s), -1.0);
            row += 1;
        }
        // Cost slacks enter the objective linearly, the `s ≥ term` rows are among the
        // inequalities above; here they only need their own diagonal.
    }
    for i in 0..nx / 2 {
        push(&mut k, row, var(0, i), rand());
        push(&mut k, row + 1, var(knots - 1, i), rand());
    }
    row += 2;
    assert_eq!(row, dim);
    // The diagonal, appended as the solver core does: W + Σ + δw on the primal part (Hessian
    // blocks made safely positive definite), −δc on the constraint part.
    for i in 0..dim {
        let v = if i >= n {
            -1e-8
        } else if i % per_knot < nx || i == t_var {
            4.0 + rand()
        } else {
            1.0 + 10.0 * (rand() + 0.5)
        };
        push(&mut k, i, i, v);
    }
    k
}

fn bench_sparse(c: &mut Criterion) {
    for knots in [30, 300] {
        let kkt = gait_kkt(knots);
        let mut group = c.benchmark_group(format!("kkt_{}", kkt.dim));
        group
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(3));
        for method in [
            SparseLdltMethod::Auto,
            SparseLdltMethod::Simplicial,
            SparseLdltMethod::Supernodal,
        ] {
            let mut solver = SparseLdlt::with_method(method);
            solver.analyze(kkt.dim, &kkt.rows, &kkt.cols).unwrap();
            let chosen = solver.chosen_method().unwrap();
            eprintln!(
                "dim {} nnz(K) {} method {method:?} -> {chosen:?}, nnz(L) {}",
                kkt.dim,
                kkt.rows.len(),
                solver.factor_len().unwrap()
            );
            let mut rhs = vec![0.0; kkt.dim];
            group.bench_function(format!("sparse_{method:?}_factorize_solve"), |b| {
                b.iter(|| {
                    let inertia = solver.factorize(black_box(&kkt.vals)).unwrap();
                    rhs.fill(1.0);
                    solver.solve(&mut rhs).unwrap();
                    black_box((inertia, rhs[0]))
                })
            });
            group.bench_function(format!("sparse_{method:?}_solve"), |b| {
                b.iter(|| {
                    rhs.fill(1.0);
                    solver.solve(&mut rhs).unwrap();
                    black_box(rhs[0])
                })
            });
        }
        group.bench_function("sparse_Auto_analyze", |b| {
            b.iter(|| {
                let mut solver = SparseLdlt::new();
                solver.analyze(kkt.dim, black_box(&kkt.rows), &kkt.cols).unwrap();
                black_box(solver.factor_len())
            })
        });
        if knots == 30 {
            let mut solver = DenseBunchKaufman::new();
            solver.analyze(kkt.dim, &kkt.rows, &kkt.cols).unwrap();
            let mut rhs = vec![0.0; kkt.dim];
            group.sample_size(20);
            group.bench_function("dense_factorize_solve", |b| {
                b.iter(|| {
                    let inertia = solver.factorize(black_box(&kkt.vals)).unwrap();
                    rhs.fill(1.0);
                    solver.solve(&mut rhs).unwrap();
                    black_box((inertia, rhs[0]))
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_sparse);
criterion_main!(benches);
