//! The Newton system of the primal-dual equations: assembly of the KKT matrix, its
//! factorization with inertia correction, and solves with iterative refinement (IPOPT's
//! `IpPDFullSpaceSolver` with `IpStdAugSystemSolver`).

// Index loops over several parallel arrays read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::iterate::Iterate;
use super::layout::Layout;
use super::perturbation::{Perturbation, PerturbationHandler};
use super::{all_finite, max_abs};
use crate::kkt::{Inertia, KktSolver, LinearSolverError};
use crate::Statistics;

const MAX_REFINEMENT: usize = 10;
const RESIDUAL_RATIO_MAX: f64 = 1e-10;
const RESIDUAL_RATIO_SINGULAR: f64 = 1e-5;

/// The KKT matrix `[W + Σ + δ_w I, Ãᵀ; Ã, −δ_c I]` (lower triangle, in the order of
/// [`Layout::kkt_structure`]), its factorization and the right-hand side and solution of one
/// system. The matrix's values are the iterate's [`Iterate::kkt`]: between an assembly and the
/// solves with its factorization the iterate's derivatives must not be re-evaluated (they are
/// not: the line search evaluates only `f` and `g` before it accepts a point). Everything is
/// allocated in [`NewtonSystem::new`].
pub(crate) struct NewtonSystem<'a, K: KktSolver + ?Sized> {
    kkt: &'a mut K,
    /// The layout whose [`Layout::kkt_structure`] `kkt` analysed (its products make the
    /// residual).
    lay: &'a Layout,
    /// Right-hand side, set by [`NewtonSystem::set_rhs`] (or directly).
    pub rhs: Vec<f64>,
    /// Solution of the last [`NewtonSystem::solve_refined`], until `Direction::unpack` swaps
    /// it out.
    pub sol: Vec<f64>,
    res: Vec<f64>,
    cor: Vec<f64>,
    /// `‖K‖∞` of the assembled matrix, once a solve needed it.
    norm: Option<f64>,
}

impl<'a, K: KktSolver + ?Sized> NewtonSystem<'a, K> {
    /// `kkt` must already have analysed `lay.kkt_structure()`.
    pub(crate) fn new(kkt: &'a mut K, lay: &'a Layout) -> Self {
        let dim = lay.nw() + lay.m;
        Self {
            kkt,
            lay,
            rhs: vec![0.0; dim],
            sol: vec![0.0; dim],
            res: vec![0.0; dim],
            cor: vec![0.0; dim],
            norm: None,
        }
    }

    /// Fills the KKT values at `it` (in [`Iterate::kkt`], around its derivatives):
    /// `[W + Σ + δ_w I, Ãᵀ; Ã, −δ_c I]`, or `[I, Ãᵀ; Ã, 0]` (`identity_block`, which zeroes the
    /// Hessian's values) for the least-squares multipliers. Entries of fixed variables are
    /// zeroed in place (again at every assembly; the Jacobian's only meet `Jᵀλ` at columns it
    /// zeroes too).
    pub(crate) fn assemble(
        &mut self,
        it: &mut Iterate,
        d: Perturbation,
        identity_block: bool,
        stats: &mut Statistics,
    ) {
        let t = Instant::now();
        let lay = it.lay;
        let n = lay.n;
        let nw = it.nw();
        let nh = lay.hess_rows().len();
        let nj = lay.jac_rows().len();
        self.norm = None;
        let v = &mut it.kkt;
        if identity_block {
            v[..nh].fill(0.0);
        }
        if lay.any_fixed {
            for k in 0..nh {
                if lay.fixed[lay.hess_rows()[k]] || lay.fixed[lay.hess_cols()[k]] {
                    v[k] = 0.0;
                }
            }
            for k in 0..nj {
                if lay.fixed[lay.jac_cols()[k]] {
                    v[nh + k] = 0.0;
                }
            }
        }
        // The slacks' `−1` were written with the iterate.
        let d0 = nh + nj + lay.ineq.len();
        let b = &it.bounds;
        // Every array sliced to its length in the loop: no bounds checks.
        let (diag, fixed) = (&mut v[d0..d0 + nw], &lay.fixed[..n]);
        let (w, zl, zu) = (&it.w[..nw], &it.zl[..nw], &it.zu[..nw]);
        let (lower, upper) = (&b.lower[..nw], &b.upper[..nw]);
        let (has_lower, has_upper) = (&b.has_lower[..nw], &b.has_upper[..nw]);
        for i in 0..nw {
            diag[i] = if (i < n && fixed[i]) || identity_block {
                1.0
            } else {
                let mut s = d.delta_w;
                if has_lower[i] {
                    s += zl[i] / (w[i] - lower[i]);
                }
                if has_upper[i] {
                    s += zu[i] / (upper[i] - w[i]);
                }
                s
            };
        }
        v[d0 + nw..].fill(-d.delta_c);
        stats.assembly_seconds += t.elapsed().as_secs_f64();
    }

    /// Factorizes the matrix assembled at `it`.
    pub(crate) fn factorize(
        &mut self,
        it: &Iterate,
        stats: &mut Statistics,
    ) -> Result<Inertia, LinearSolverError> {
        let t = Instant::now();
        stats.factorizations += 1;
        let r = self.kkt.factorize(&it.kkt);
        stats.factor_seconds += t.elapsed().as_secs_f64();
        if r.is_ok() && self.kkt.last_factorization_pivoted() {
            stats.pivoting_factorizations += 1;
        }
        r
    }

    /// Assembles and factorizes the Newton matrix at `it`, regularized by `handler` until the
    /// inertia is `(nw, m, 0)`. `false` if no regularization gives it.
    pub(crate) fn factorize_with_correction(
        &mut self,
        it: &mut Iterate,
        handler: &mut PerturbationHandler,
        mu: f64,
        stats: &mut Statistics,
    ) -> bool {
        let (want_pos, want_neg) = (it.nw(), it.lay.m);
        let mut d = handler.first(mu, want_neg > 0);
        loop {
            self.assemble(it, d, false, stats);
            let (good, singular) = match self.factorize(it, stats) {
                Ok(i) => (
                    i.positive == want_pos && i.negative == want_neg && i.zero == 0,
                    i.zero > 0,
                ),
                Err(_) => (false, true),
            };
            if good {
                handler.succeeded();
                return true;
            }
            match handler.next(singular) {
                Some(next) => d = next,
                None => return false,
            }
        }
    }

    /// Right-hand side `−(∇φ + Ãᵀλ; c)` at `it`, with `c = c̃(w)` or a second-order
    /// correction's `c_soc`.
    pub(crate) fn set_rhs(&mut self, it: &mut Iterate, c_soc: Option<&[f64]>) {
        let nw = it.nw();
        it.ensure_jtl();
        let (top, bottom) = self.rhs.split_at_mut(nw);
        for ((r, &g), &j) in top.iter_mut().zip(&it.grad_phi).zip(&it.jtl) {
            *r = -g - j;
        }
        let c = c_soc.unwrap_or(&it.cres);
        for (r, &cj) in bottom.iter_mut().zip(c) {
            *r = -cj;
        }
    }

    /// `res = rhs − K sol` over the matrix assembled in `vals`.
    fn residual(&mut self, vals: &[f64]) {
        self.res.copy_from_slice(&self.rhs);
        self.lay.subtract_kkt_times(vals, &self.sol, &mut self.res);
    }

    /// Solves `K sol = rhs` with iterative refinement against the matrix assembled at `it`,
    /// until the residual ratio `‖r‖ / (‖K‖‖sol‖ + ‖rhs‖)` is below IPOPT's
    /// `residual_ratio_max`.
    pub(crate) fn solve_refined(
        &mut self,
        it: &Iterate,
        stats: &mut Statistics,
    ) -> Result<(), LinearSolverError> {
        let t = Instant::now();
        let r = self.solve_refined_inner(&it.kkt);
        stats.solve_seconds += t.elapsed().as_secs_f64();
        r
    }

    fn solve_refined_inner(&mut self, vals: &[f64]) -> Result<(), LinearSolverError> {
        self.kkt.solve_into(&self.rhs, &mut self.sol)?;
        let norm_b = max_abs(&self.rhs);
        let mut last = f64::INFINITY;
        for step in 0..=MAX_REFINEMENT {
            self.residual(vals);
            let r = max_abs(&self.res);
            // `‖K‖‖sol‖ ≥ 0` only enlarges the ratio's denominator, and rounding is monotone: a
            // residual small against `‖rhs‖` alone passes the test below whatever they are
            // (then finite: `K` is, and is not zero), so they are computed only when needed.
            if r / norm_b.max(f64::MIN_POSITIVE) <= RESIDUAL_RATIO_MAX {
                return self.finite_solution();
            }
            let norm_k = *self.norm.get_or_insert_with(|| max_abs(vals));
            let norm_x = max_abs(&self.sol);
            let ratio = r / (norm_k * norm_x + norm_b).max(f64::MIN_POSITIVE);
            if !ratio.is_finite() {
                return Err(LinearSolverError::Singular);
            }
            if ratio <= RESIDUAL_RATIO_MAX {
                return self.finite_solution();
            }
            if step == MAX_REFINEMENT || r > 0.5 * last {
                // Refinement stalled: accept a reasonable solution, reject a bad one.
                return if ratio <= RESIDUAL_RATIO_SINGULAR {
                    self.finite_solution()
                } else {
                    Err(LinearSolverError::Singular)
                };
            }
            last = r;
            self.kkt.solve_into(&self.res, &mut self.cor)?;
            for (s, c) in self.sol.iter_mut().zip(&self.cor) {
                *s += c;
            }
        }
        self.finite_solution()
    }

    /// `Ok` for a finite solution. A NaN in it passes the residual test unseen (its residual
    /// entry is NaN too, which `max_abs` skips), so it is refused here.
    fn finite_solution(&self) -> Result<(), LinearSolverError> {
        if all_finite(&self.sol) {
            Ok(())
        } else {
            Err(LinearSolverError::Singular)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipm::sqrt_valley::SqrtValley;
    use crate::kkt::Inertia;

    /// A solver of `K = [k]` (1×1) that answers `x = rhs / k`, or NaN when `nan`.
    struct OneByOne {
        k: f64,
        nan: bool,
    }

    impl KktSolver for OneByOne {
        fn analyze(&mut self, _: usize, _: &[usize], _: &[usize]) -> Result<(), LinearSolverError> {
            Ok(())
        }
        fn factorize(&mut self, _: &[f64]) -> Result<Inertia, LinearSolverError> {
            Ok(Inertia {
                positive: 1,
                negative: 0,
                zero: 0,
            })
        }
        fn solve(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolverError> {
            rhs[0] = if self.nan { f64::NAN } else { rhs[0] / self.k };
            Ok(())
        }
    }

    /// A NaN solution is an error, a right one is not (same matrix, same right-hand side).
    #[test]
    fn a_nan_solution_is_refused() {
        let lay = Layout::new(&SqrtValley { x0: 4.0 }).unwrap();
        // The Hessian's (0, 0) and the diagonal: `K = [2]`.
        let vals = [1.5, 0.5];
        for nan in [false, true] {
            let mut k = OneByOne { k: 2.0, nan };
            let mut sys = NewtonSystem::new(&mut k, &lay);
            sys.rhs[0] = 3.0;
            let r = sys.solve_refined_inner(&vals);
            if nan {
                assert!(matches!(r, Err(LinearSolverError::Singular)));
            } else {
                assert!(r.is_ok());
                assert_eq!(sys.sol[0], 1.5);
            }
        }
    }
}
