//! A scalable sparse test problem: the Van der Pol oscillator optimal control problem,
//! transcribed by trapezoidal collocation on `N` intervals.
//!
//! ```text
//!   min  ∫₀ᵀ y1² + y2² + u² dt
//!   s.t. y1' = (1 − y2²) y1 − y2 + u,   y2' = y1,   y(0) = (0, y20),
//!        −1 ≤ u ≤ 1 (bounds),   y1 ≥ −0.25 (path inequality, active on an arc)
//! ```
//!
//! Variables per knot `k = 0..=N`: `[y1_k, y2_k, u_k]` (`3(N + 1)` in all). Constraints: two
//! initial conditions, `2N` collocation defects (equalities), and `N + 1` path inequalities.
//! Shared by the warm-start test and the `solve` benchmark.
#![allow(dead_code)]

use nlp::{EvalResult, Problem};

/// Lower bound of the path constraint on `y1`.
pub const Y1_MIN: f64 = -0.25;

/// The transcribed problem.
#[derive(Debug, Clone)]
pub struct VanDerPol {
    /// Number of intervals.
    pub intervals: usize,
    /// Horizon.
    pub horizon: f64,
    /// Initial value of `y2` (the parameter the warm-start test perturbs).
    pub y2_initial: f64,
}

impl VanDerPol {
    /// `intervals` intervals on a horizon of 10 from `y(0) = (0, 1)`.
    pub fn new(intervals: usize) -> Self {
        Self {
            intervals,
            horizon: 10.0,
            y2_initial: 1.0,
        }
    }

    fn h(&self) -> f64 {
        self.horizon / self.intervals as f64
    }

    /// Trapezoidal quadrature weight of knot `k`.
    fn weight(&self, k: usize) -> f64 {
        if k == 0 || k == self.intervals {
            0.5 * self.h()
        } else {
            self.h()
        }
    }
}

/// The right-hand side `f(y, u)` and its Jacobian rows `[∂/∂y1, ∂/∂y2, ∂/∂u]`.
fn rhs(y1: f64, y2: f64, u: f64) -> ([f64; 2], [[f64; 3]; 2]) {
    let f = [(1.0 - y2 * y2) * y1 - y2 + u, y1];
    let df = [[1.0 - y2 * y2, -2.0 * y1 * y2 - 1.0, 1.0], [1.0, 0.0, 0.0]];
    (f, df)
}

impl Problem for VanDerPol {
    fn num_variables(&self) -> usize {
        3 * (self.intervals + 1)
    }

    fn num_constraints(&self) -> usize {
        2 + 2 * self.intervals + self.intervals + 1
    }

    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        for k in 0..=self.intervals {
            xl[3 * k] = f64::NEG_INFINITY;
            xu[3 * k] = f64::INFINITY;
            xl[3 * k + 1] = f64::NEG_INFINITY;
            xu[3 * k + 1] = f64::INFINITY;
            xl[3 * k + 2] = -1.0;
            xu[3 * k + 2] = 1.0;
        }
        gl[0] = 0.0;
        gu[0] = 0.0;
        gl[1] = self.y2_initial;
        gu[1] = self.y2_initial;
        let defects = 2..2 + 2 * self.intervals;
        gl[defects.clone()].fill(0.0);
        gu[defects].fill(0.0);
        let path = 2 + 2 * self.intervals..;
        gl[path.clone()].fill(Y1_MIN);
        gu[path].fill(f64::INFINITY);
    }

    fn initial_point(&self, x: &mut [f64]) {
        for k in 0..=self.intervals {
            x[3 * k] = 0.0;
            x[3 * k + 1] = self.y2_initial;
            x[3 * k + 2] = 0.0;
        }
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = vec![(0, 0), (1, 1)];
        for k in 0..self.intervals {
            let (r, a, b) = (2 + 2 * k, 3 * k, 3 * (k + 1));
            for c in [a, a + 1, a + 2, b, b + 1, b + 2] {
                s.push((r, c));
            }
            for c in [a, a + 1, b, b + 1] {
                s.push((r + 1, c));
            }
        }
        for k in 0..=self.intervals {
            s.push((2 + 2 * self.intervals + k, 3 * k));
        }
        s
    }

    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::with_capacity(4 * (self.intervals + 1));
        for k in 0..=self.intervals {
            let a = 3 * k;
            s.extend_from_slice(&[(a, a), (a + 1, a), (a + 1, a + 1), (a + 2, a + 2)]);
        }
        s
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok((0..=self.intervals)
            .map(|k| self.weight(k) * (x[3 * k].powi(2) + x[3 * k + 1].powi(2) + x[3 * k + 2].powi(2)))
            .sum())
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        for k in 0..=self.intervals {
            let w = self.weight(k);
            for i in 0..3 {
                grad[3 * k + i] = 2.0 * w * x[3 * k + i];
            }
        }
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        let half_h = 0.5 * self.h();
        g[0] = x[0];
        g[1] = x[1];
        for k in 0..self.intervals {
            let (a, b) = (3 * k, 3 * (k + 1));
            let (fa, _) = rhs(x[a], x[a + 1], x[a + 2]);
            let (fb, _) = rhs(x[b], x[b + 1], x[b + 2]);
            for i in 0..2 {
                g[2 + 2 * k + i] = x[b + i] - x[a + i] - half_h * (fa[i] + fb[i]);
            }
        }
        for k in 0..=self.intervals {
            g[2 + 2 * self.intervals + k] = x[3 * k];
        }
        Ok(())
    }

    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> EvalResult {
        let half_h = 0.5 * self.h();
        v[0] = 1.0;
        v[1] = 1.0;
        let mut p = 2;
        for k in 0..self.intervals {
            let (a, b) = (3 * k, 3 * (k + 1));
            let (_, da) = rhs(x[a], x[a + 1], x[a + 2]);
            let (_, db) = rhs(x[b], x[b + 1], x[b + 2]);
            // Row of the y1 defect: [y1_k, y2_k, u_k, y1_k+1, y2_k+1, u_k+1].
            v[p] = -1.0 - half_h * da[0][0];
            v[p + 1] = -half_h * da[0][1];
            v[p + 2] = -half_h * da[0][2];
            v[p + 3] = 1.0 - half_h * db[0][0];
            v[p + 4] = -half_h * db[0][1];
            v[p + 5] = -half_h * db[0][2];
            // Row of the y2 defect: [y1_k, y2_k, y1_k+1, y2_k+1].
            v[p + 6] = -half_h * da[1][0];
            v[p + 7] = -1.0 - half_h * da[1][1];
            v[p + 8] = -half_h * db[1][0];
            v[p + 9] = 1.0 - half_h * db[1][1];
            p += 10;
        }
        v[p..].fill(1.0);
        Ok(())
    }

    fn hessian_values(&mut self, x: &[f64], obj_factor: f64, lambda: &[f64], v: &mut [f64]) -> EvalResult {
        let half_h = 0.5 * self.h();
        for k in 0..=self.intervals {
            let a = 3 * k;
            let w = 2.0 * obj_factor * self.weight(k);
            // Multiplier sum of the y1 defects this knot enters (intervals k − 1 and k).
            let mut l1 = 0.0;
            if k > 0 {
                l1 += lambda[2 + 2 * (k - 1)];
            }
            if k < self.intervals {
                l1 += lambda[2 + 2 * k];
            }
            // ∂²f1: (y2, y1) = −2 y2, (y2, y2) = −2 y1; each defect carries −h/2 f1.
            v[4 * k] = w;
            v[4 * k + 1] = -half_h * l1 * (-2.0 * x[a + 1]);
            v[4 * k + 2] = w - half_h * l1 * (-2.0 * x[a]);
            v[4 * k + 3] = w;
        }
        Ok(())
    }
}
