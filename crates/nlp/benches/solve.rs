//! Cold solves of a scalable sparse problem: the Van der Pol optimal control problem
//! (bounds on the control, collocation equalities, a path inequality) transcribed by
//! trapezoidal collocation on 100 and 1000 intervals, i.e. 303 and 3003 variables.
//!
//! Run with `cargo bench -p aaslip-nlp --bench solve`.

use criterion::{criterion_group, criterion_main, Criterion};
use nlp::{Options, Problem, Solver};

#[path = "../tests/common/ocp.rs"]
mod ocp;

fn cold_solves(c: &mut Criterion) {
    let mut group = c.benchmark_group("van_der_pol_cold");
    group.sample_size(10);
    for intervals in [100, 1000] {
        let n = ocp::VanDerPol::new(intervals).num_variables();
        // Say once what is being timed, so a failing solve is not mistaken for a fast one.
        let sol = Solver::new(Options::default())
            .expect("valid options")
            .solve(&mut ocp::VanDerPol::new(intervals));
        eprintln!(
            "van der pol, {n} variables: {:?} after {} iterations, objective {:.8}",
            sol.status, sol.stats.iterations, sol.objective
        );
        group.bench_function(format!("{n}_variables"), |b| {
            b.iter(|| {
                let mut problem = ocp::VanDerPol::new(intervals);
                let mut solver = Solver::new(Options::default()).expect("valid options");
                std::hint::black_box(solver.solve(&mut problem))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, cold_solves);
criterion_main!(benches);
