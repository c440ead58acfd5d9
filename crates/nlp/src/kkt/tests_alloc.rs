//! `factorize` and `solve` must not touch the heap once `analyze` and one warm-up call are done.
//!
//! A unit test because the solvers are internal; the counting allocator is the global one of
//! the crate's unit-test binary only, and counts only on threads that ask.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use super::test_support::Rng;
use super::{DenseBunchKaufman, KktSolver, SparseLdlt, SparseLdltMethod};

/// Counts the allocations made by threads that asked to be counted (per thread, so that tests
/// running in parallel do not see each other's).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<Option<usize>> = const { Cell::new(None) };
}

fn note() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get().map(|n| n + 1)));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by the current thread while running `f`.
fn allocations_in(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|c| c.set(Some(0)));
    f();
    ALLOCATIONS.with(|c| c.take()).unwrap_or(0)
}

/// A KKT matrix shaped like a collocation problem: `knots` blocks of `nv` variables with a dense
/// Hessian block each, one variable coupled to everything (a free final time), `nd` defect
/// constraints between consecutive knots and `np` path constraints per knot.
fn collocation_kkt(knots: usize, seed: u64) -> (usize, Vec<usize>, Vec<usize>, Vec<f64>) {
    let (nv, nd, np) = (8, 6, 4);
    let n = knots * nv + 1;
    let t_var = n - 1;
    let m = (knots - 1) * nd + knots * np;
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut rng = Rng::new(seed);
    let mut next = move || rng.range(-0.5, 0.5);
    let mut push = |r: usize, c: usize, x: f64| {
        rows.push(r.max(c));
        cols.push(r.min(c));
        vals.push(x);
    };
    for k in 0..knots {
        for i in 0..nv {
            for j in 0..=i {
                push(k * nv + i, k * nv + j, next());
            }
            push(t_var, k * nv + i, next());
        }
    }
    let mut row = n;
    for k in 0..knots - 1 {
        for _ in 0..nd {
            for j in 0..2 * nv {
                push(row, k * nv + j, next());
            }
            push(row, t_var, next());
            row += 1;
        }
    }
    for k in 0..knots {
        for _ in 0..np {
            for j in 0..nv {
                push(row, k * nv + j, next());
            }
            row += 1;
        }
    }
    let dim = n + m;
    for i in 0..dim {
        push(i, i, if i < n { 20.0 } else { -1e-8 });
    }
    (dim, rows, cols, vals)
}

/// Analyse, optionally warm up (the dense kernels of `faer` set up a per-thread buffer on first
/// use), then count the allocations of two factorize + solve rounds.
fn check<S: KktSolver>(name: &str, mut solver: S, knots: usize, warm_up: bool) {
    let (dim, rows, cols, vals) = collocation_kkt(knots, 3);
    let (_, _, _, vals2) = collocation_kkt(knots, 7);
    solver.analyze(dim, &rows, &cols).unwrap();
    let mut rhs = vec![1.0; dim];
    if warm_up {
        solver.factorize(&vals).unwrap();
        solver.solve(&mut rhs).unwrap();
    }
    let count = allocations_in(|| {
        for values in [&vals2, &vals] {
            solver.factorize(values).unwrap();
            rhs.fill(1.0);
            solver.solve(&mut rhs).unwrap();
        }
    });
    assert_eq!(count, 0, "{name}: {count} allocations in factorize + solve");
    assert!(rhs.iter().all(|x| x.is_finite()));
}

#[test]
fn factorize_and_solve_do_not_allocate() {
    for method in [
        SparseLdltMethod::Auto,
        SparseLdltMethod::Simplicial,
        SparseLdltMethod::Supernodal,
    ] {
        for knots in [30, 120] {
            check(
                &format!("sparse {method:?}, {knots} knots"),
                SparseLdlt::with_method(method),
                knots,
                true,
            );
        }
    }
    check("dense", DenseBunchKaufman::new(), 30, true);
}

#[test]
fn simplicial_kernel_needs_no_warm_up() {
    check(
        "sparse Simplicial, cold",
        SparseLdlt::with_method(SparseLdltMethod::Simplicial),
        30,
        false,
    );
}

#[test]
fn the_counter_counts() {
    let count = allocations_in(|| {
        let v = std::hint::black_box(vec![1u8; 100]);
        drop(v);
    });
    assert_eq!(count, 1);
}
