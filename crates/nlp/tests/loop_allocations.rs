//! The iteration loop allocates nothing beyond what the first iteration sets up: solving the
//! same problem with more iterations allowed performs exactly as many heap allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nlp::{EvalResult, LinearSolverKind, Options, Problem, Solver};

struct Counting;

thread_local! {
    // Per thread, so tests running in parallel do not disturb each other's counts.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    ALLOCATIONS.with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A discretized hanging chain: minimize potential energy with fixed link lengths and bounds.
struct Chain {
    links: usize,
}

impl Chain {
    fn h(&self) -> f64 {
        1.0 / self.links as f64
    }
}

/// Variables: heights y_1..y_{L-1} (ends fixed at 0) and horizontal offsets u_1..u_L.
impl Problem for Chain {
    fn num_variables(&self) -> usize {
        2 * self.links - 1
    }
    fn num_constraints(&self) -> usize {
        self.links + 1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        let l = self.links;
        xl[..l - 1].fill(-0.3);
        xu[..l - 1].fill(1e20);
        xl[l - 1..].fill(-1e20);
        xu[l - 1..].fill(1e20);
        // Link lengths: u_i² + (y_i − y_{i−1})² = (1.5 h)².
        let len = (1.5 * self.h()).powi(2);
        gl[..l].fill(len);
        gu[..l].fill(len);
        // Total span Σ u_i = 1.
        gl[l] = 1.0;
        gu[l] = 1.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        let l = self.links;
        // A sagging start: a flat chain would make the link Jacobian rank-deficient.
        for i in 1..l {
            x[i - 1] = -0.1 * (std::f64::consts::PI * i as f64 / l as f64).sin();
        }
        x[l - 1..].fill(self.h());
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let l = self.links;
        let mut s = Vec::new();
        for i in 0..l {
            if i > 0 {
                s.push((i, i - 1));
            }
            if i < l - 1 {
                s.push((i, i));
            }
            s.push((i, l - 1 + i));
            s.push((l, l - 1 + i));
        }
        s
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let l = self.links;
        let mut s = Vec::new();
        for i in 0..l - 1 {
            s.push((i, i));
            if i > 0 {
                s.push((i, i - 1));
            }
        }
        for i in 0..l {
            s.push((l - 1 + i, l - 1 + i));
        }
        s
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok(x[..self.links - 1].iter().sum::<f64>() * self.h())
    }
    fn gradient(&mut self, _x: &[f64], g: &mut [f64]) -> EvalResult {
        let l = self.links;
        g[..l - 1].fill(self.h());
        g[l - 1..].fill(0.0);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        let l = self.links;
        let y = |i: usize| if i == 0 || i == l { 0.0 } else { x[i - 1] };
        for i in 0..l {
            g[i] = x[l - 1 + i].powi(2) + (y(i + 1) - y(i)).powi(2);
        }
        g[l] = x[l - 1..].iter().sum();
        Ok(())
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> EvalResult {
        let l = self.links;
        let y = |i: usize| if i == 0 || i == l { 0.0 } else { x[i - 1] };
        let mut k = 0;
        for i in 0..l {
            let d = 2.0 * (y(i + 1) - y(i));
            if i > 0 {
                v[k] = -d;
                k += 1;
            }
            if i < l - 1 {
                v[k] = d;
                k += 1;
            }
            v[k] = 2.0 * x[l - 1 + i];
            v[k + 1] = 1.0;
            k += 2;
        }
        Ok(())
    }
    fn hessian_values(&mut self, _x: &[f64], _s: f64, lam: &[f64], v: &mut [f64]) -> EvalResult {
        let l = self.links;
        let mut k = 0;
        for i in 0..l - 1 {
            // y_{i+1} (index i) appears in links i and i+1.
            v[k] = 2.0 * (lam[i] + lam[i + 1]);
            k += 1;
            if i > 0 {
                v[k] = -2.0 * lam[i];
                k += 1;
            }
        }
        for (slot, l) in v[k..k + l].iter_mut().zip(lam) {
            *slot = 2.0 * l;
        }
        Ok(())
    }
}

fn allocations_for(kind: LinearSolverKind, max_iter: usize) -> (usize, usize) {
    let options = Options {
        max_iter,
        linear_solver: kind,
        ..Options::default()
    };
    let mut solver = Solver::new(options).unwrap();
    let mut problem = Chain { links: 40 };
    let before = allocations();
    let solution = solver.solve(&mut problem);
    let after = allocations();
    assert_eq!(
        solution.stats.restoration_iterations, 0,
        "the chain must not need restoration"
    );
    (after - before, solution.stats.iterations)
}

#[test]
fn iterations_allocate_nothing() {
    for kind in [
        LinearSolverKind::SparseLdltPivoting,
        LinearSolverKind::SparseLdlt,
        LinearSolverKind::DenseBunchKaufman,
    ] {
        // Libraries initialise some global state (e.g. cache sizes) on first use.
        allocations_for(kind, 1);
        let (few, it_few) = allocations_for(kind, 3);
        let (many, it_many) = allocations_for(kind, 12);
        assert_eq!(
            (it_few, it_many),
            (3, 12),
            "both solves must run to their iteration limits"
        );
        assert_eq!(
            few,
            many,
            "{kind:?}: 9 more iterations allocated {} more times",
            many as i64 - few as i64
        );
    }
}

#[test]
fn chain_converges() {
    let mut solver = Solver::new(Options::default()).unwrap();
    let solution = solver.solve(&mut Chain { links: 40 });
    assert!(solution.status.is_optimal(), "{:?}", solution.status);
    assert!(solution.stats.primal_infeasibility <= 1e-9);
}
