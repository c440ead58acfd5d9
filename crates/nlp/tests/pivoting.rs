//! Problems whose KKT matrices the sparse solver's fixed elimination order cannot factor: with
//! `δc = 0` AMD eliminates low-degree constraint rows before their variables, an exactly zero
//! pivot. The pivoting fallback must factor them, so that the default sparse solver follows the
//! dense Bunch–Kaufman solver (least-squares multipliers, Newton steps at `δc = 0`) and takes no
//! more iterations than it.

use nlp::{EvalResult, LinearSolverKind, Options, Problem, Solution, Solver, Status};

/// A hanging chain of `links` links of length `1.5 / links` from `(0, 0)`, its other end held
/// at height 0 and pulled sideways by a unit force, with a **linear** objective (potential
/// energy `h Σ y_i − Σ u_i`): the Hessian of the Lagrangian lives in the constraints only.
///
/// Variables `y_1..y_L` (node heights; `y_0 = 0`) then `u_1..u_L` (horizontal run of each
/// link): `n = 2L`. Constraints: first the boundary condition `y_L = 0`, then the `L` link
/// lengths `u_i² + (y_i − y_{i−1})² = (1.5 h)²`: `m = L + 1` (n = 100 with 51 equalities for
/// `L = 50`). The boundary row has one entry, so AMD eliminates it before its variable: with
/// `δc = 0` an exactly zero pivot in the fixed order, in the least-squares multiplier matrix
/// and in the Newton matrices alike.
struct LinearChain {
    links: usize,
}

impl LinearChain {
    fn h(&self) -> f64 {
        1.0 / self.links as f64
    }
    fn y(x: &[f64], i: usize) -> f64 {
        if i == 0 {
            0.0
        } else {
            x[i - 1]
        }
    }
}

impl Problem for LinearChain {
    fn num_variables(&self) -> usize {
        2 * self.links
    }
    fn num_constraints(&self) -> usize {
        self.links + 1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(-1e20);
        xu.fill(1e20);
        gl[0] = 0.0;
        gu[0] = 0.0;
        let len = (1.5 * self.h()).powi(2);
        gl[1..].fill(len);
        gu[1..].fill(len);
    }
    fn initial_point(&self, x: &mut [f64]) {
        let l = self.links;
        // A sagging start (a flat chain makes the link Jacobian rank-deficient).
        for i in 1..=l {
            let t = i as f64 / l as f64;
            x[i - 1] = -1.2 * t * (1.0 - t);
        }
        x[l..].fill(self.h());
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let l = self.links;
        let mut s = vec![(0, l - 1)];
        for i in 1..=l {
            if i > 1 {
                s.push((i, i - 2));
            }
            s.push((i, i - 1));
            s.push((i, l + i - 1));
        }
        s
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let l = self.links;
        let mut s = Vec::new();
        for i in 0..l {
            s.push((i, i));
            if i > 0 {
                s.push((i, i - 1));
            }
        }
        s.extend((l..2 * l).map(|i| (i, i)));
        s
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        let l = self.links;
        Ok(x[..l].iter().sum::<f64>() * self.h() - x[l..].iter().sum::<f64>())
    }
    fn gradient(&mut self, _x: &[f64], g: &mut [f64]) -> EvalResult {
        let l = self.links;
        g[..l].fill(self.h());
        g[l..].fill(-1.0);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        let l = self.links;
        g[0] = x[l - 1];
        for i in 1..=l {
            g[i] = x[l + i - 1].powi(2) + (Self::y(x, i) - Self::y(x, i - 1)).powi(2);
        }
        Ok(())
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> EvalResult {
        let l = self.links;
        v[0] = 1.0;
        let mut k = 1;
        for i in 1..=l {
            let d = 2.0 * (Self::y(x, i) - Self::y(x, i - 1));
            if i > 1 {
                v[k] = -d;
                k += 1;
            }
            v[k] = d;
            v[k + 1] = 2.0 * x[l + i - 1];
            k += 2;
        }
        Ok(())
    }
    fn hessian_values(&mut self, _x: &[f64], _s: f64, lam: &[f64], v: &mut [f64]) -> EvalResult {
        let l = self.links;
        // Link i (constraint i) has multiplier lam[i]; y_{i+1} (index i) is in links i + 1 and
        // i + 2 (the last height in one only).
        let mut k = 0;
        for i in 0..l {
            v[k] = 2.0 * (lam[i + 1] + if i + 1 < l { lam[i + 2] } else { 0.0 });
            k += 1;
            if i > 0 {
                v[k] = -2.0 * lam[i + 1];
                k += 1;
            }
        }
        for (slot, &li) in v[k..].iter_mut().zip(&lam[1..]) {
            *slot = 2.0 * li;
        }
        Ok(())
    }
}

fn solve(links: usize, kind: LinearSolverKind) -> Solution {
    let options = Options {
        linear_solver: kind,
        ..Options::default()
    };
    Solver::new(options).unwrap().solve(&mut LinearChain { links })
}

/// The sparse default and the dense Bunch–Kaufman on the same chain: both optimal, at the same
/// objective, the sparse one in no more iterations, its fixed order having failed (so the test
/// exercises the fallback) and its least-squares multipliers kept.
fn compare(links: usize) {
    let sparse = solve(links, LinearSolverKind::SparseLdltPivoting);
    let dense = solve(links, LinearSolverKind::DenseBunchKaufman);
    assert_eq!(sparse.status, Status::Optimal, "{:?}", sparse.stats);
    assert_eq!(dense.status, Status::Optimal, "{:?}", dense.stats);
    let rel = (sparse.objective - dense.objective).abs() / dense.objective.abs();
    assert!(
        rel < 1e-8,
        "objectives {} and {}",
        sparse.objective,
        dense.objective
    );
    assert!(
        sparse.stats.iterations <= dense.stats.iterations,
        "sparse {} iterations, dense {}",
        sparse.stats.iterations,
        dense.stats.iterations
    );
    assert!(sparse.stats.pivoting_factorizations > 0, "{:?}", sparse.stats);
    assert_eq!(dense.stats.pivoting_factorizations, 0);
    assert_eq!(sparse.stats.multiplier_estimates_dropped, 0, "{:?}", sparse.stats);
    assert_eq!(dense.stats.multiplier_estimates_dropped, 0, "{:?}", dense.stats);
    // In the fixed order only, the same zero pivot drops the estimate (counted, not silent),
    // nothing pivots, and the solve still converges to the same objective, in more iterations.
    let fixed = solve(links, LinearSolverKind::SparseLdlt);
    assert_eq!(fixed.status, Status::Optimal, "{:?}", fixed.stats);
    assert!((fixed.objective - dense.objective).abs() < 1e-8 * dense.objective.abs());
    assert_eq!(fixed.stats.pivoting_factorizations, 0, "{:?}", fixed.stats);
    assert_eq!(fixed.stats.multiplier_estimates_dropped, 1, "{:?}", fixed.stats);
    assert!(
        fixed.stats.iterations > sparse.stats.iterations,
        "fixed order {} iterations, with the fallback {}",
        fixed.stats.iterations,
        sparse.stats.iterations
    );
}

#[test]
fn linear_chain_100_variables_51_equalities() {
    compare(50);
}

#[test]
fn linear_chain_1000_variables_501_equalities() {
    compare(500);
}
