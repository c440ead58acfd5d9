//! A 100-point sweep of the ankle utility over apex height (both models, both stages), with one
//! and with two worker threads, into an in-memory store.
//!
//! Run with `cargo bench -p aaslip-study --bench sweep`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use study::grid::{Axis, Grid, ParamName};
use study::progress::Silent;
use study::store::Store;
use study::sweep::{run, SweepSpec};

fn spec() -> SweepSpec {
    let heights = (0..100).map(|i| 0.6 + 0.006 * i as f64);
    match Grid::new(vec![Axis::new(ParamName::ApexHeight, heights)]) {
        Ok(grid) => SweepSpec::new("bench", grid),
        Err(e) => panic!("{e}"),
    }
}

fn sweep(c: &mut Criterion) {
    let mut group = c.benchmark_group("sweep100");
    group.sample_size(10);
    for jobs in [1, 2] {
        group.bench_function(format!("jobs{jobs}"), |b| {
            b.iter(|| {
                let mut store = match Store::in_memory() {
                    Ok(s) => s,
                    Err(e) => panic!("{e}"),
                };
                black_box(run(&mut store, &spec(), jobs, &Silent).map(|s| s.computed))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
