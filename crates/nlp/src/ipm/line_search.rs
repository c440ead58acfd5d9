//! The backtracking line search with second-order corrections, and the move to the accepted
//! trial point (IPOPT's `IpBacktrackingLineSearch`, with the dual step and the `κ_Σ` safeguard
//! of `IpIpoptAlg`'s `AcceptTrialPoint`; Wächter & Biegler 2006, sections 2.3 and 2.4).

// Index loops over several parallel arrays read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::filter::{theta, FilterAcceptor, StepKind};
use super::iterate::{evaluate_fg, Direction, Iterate};
use super::newton::NewtonSystem;
use crate::kkt::KktSolver;
use crate::{Problem, Statistics};

const KAPPA_SIGMA: f64 = 1e10;
const KAPPA_SOC: f64 = 0.99;
const MAX_SOC: usize = 4;
const TINY_STEP_MAX_INFEASIBILITY: f64 = 1e-4;
/// Backtracking halves the step at most this many times.
const MAX_TRIALS: usize = 60;

/// Where a line search starts: the iterate, its direction and what the search needs of the
/// other parts of the algorithm.
pub(crate) struct SearchFrom<'c, 'a, K: KktSolver + ?Sized> {
    pub it: &'c mut Iterate<'a>,
    pub dir: &'c mut Direction,
    /// For second-order corrections; holds the factorization of the direction's matrix.
    pub newton: &'c mut NewtonSystem<'a, K>,
    pub filter: &'c mut FilterAcceptor,
    pub mu: f64,
    pub tau: f64,
    /// `θ` and `φ_μ` at the iterate.
    pub theta: f64,
    pub phi: f64,
}

/// A step taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Step {
    pub alpha_primal: f64,
    pub alpha_dual: f64,
    /// Trial points evaluated, second-order corrections included.
    pub trials: usize,
}

/// The trial point's work space and the line search's memory between iterations.
pub(crate) struct LineSearch {
    w_t: Vec<f64>,
    g_t: Vec<f64>,
    c_t: Vec<f64>,
    c_soc: Vec<f64>,
    /// `ln` of the bound slacks at `w_t`, valid when `phi_t` is known (the barrier function
    /// was evaluated there): they pass to the iterate with `w_t`.
    ln_lower: Vec<f64>,
    ln_upper: Vec<f64>,
    /// `(μ, φ_μ(w_t))` of the last barrier function at `w_t`.
    phi_t: Option<(f64, f64)>,
    /// Consecutive tiny steps (the monotone barrier update decreases `μ` after two).
    tiny_steps: usize,
    /// The last step moved the iterate but its derivatives failed to evaluate.
    derivatives_failed: bool,
}

impl LineSearch {
    pub(crate) fn new(nw: usize, m: usize) -> Self {
        Self {
            w_t: vec![0.0; nw],
            g_t: vec![0.0; m],
            c_t: vec![0.0; m],
            c_soc: vec![0.0; m],
            ln_lower: vec![0.0; nw],
            ln_upper: vec![0.0; nw],
            phi_t: None,
            tiny_steps: 0,
            derivatives_failed: false,
        }
    }

    /// The trial point's constraint values, as work space for the initialization.
    pub(crate) fn trial_g(&mut self) -> &mut [f64] {
        &mut self.g_t
    }

    pub(crate) fn tiny_steps(&self) -> usize {
        self.tiny_steps
    }

    /// The barrier parameter decreased: count tiny steps afresh.
    pub(crate) fn reset_tiny_steps(&mut self) {
        self.tiny_steps = 0;
    }

    /// Whether the last step moved to a point where the derivatives failed to evaluate.
    pub(crate) fn derivatives_failed(&self) -> bool {
        self.derivatives_failed
    }

    /// Filter line search with second-order corrections. On success the iterate has moved and
    /// been re-evaluated; `None` calls for the restoration phase.
    pub(crate) fn search<P: Problem + ?Sized, K: KktSolver + ?Sized>(
        &mut self,
        p: &mut P,
        stats: &mut Statistics,
        cx: &mut SearchFrom<'_, '_, K>,
    ) -> Option<Step> {
        let it = &*cx.it;
        let (nw, n, m) = (it.nw(), it.lay.n, it.lay.m);
        let alpha_max = Direction::max_primal_step(cx.dir.dw(), it, cx.tau);
        let gd: f64 = it.grad_phi.iter().zip(cx.dir.dw()).map(|(a, b)| a * b).sum();
        // Tiny steps at a nearly feasible point: accept without search (IPOPT's tiny_step_tol);
        // at an infeasible one a null step means the linearization is stuck: restore instead.
        let nearly_feasible = it.cres.iter().all(|c| c.abs() <= TINY_STEP_MAX_INFEASIBILITY);
        let tiny = nearly_feasible
            && cx
                .dir
                .dw()
                .iter()
                .zip(&it.w)
                .all(|(d, w)| d.abs() <= 10.0 * f64::EPSILON * (1.0 + w.abs()));
        let alpha_min = cx.filter.alpha_min(cx.theta, gd);
        let mut alpha = alpha_max;
        let mut trials = 0usize;
        loop {
            trials += 1;
            let it = &*cx.it;
            for ((t, &w), &d) in self.w_t[..nw].iter_mut().zip(&it.w).zip(cx.dir.dw()) {
                *t = w + alpha * d;
            }
            self.phi_t = None;
            let passed = if tiny {
                self.tiny_steps += 1;
                evaluate_fg(p, stats, it.print_failures, &self.w_t, n, &mut self.g_t)
                    .map(|f| (f, StepKind::HType))
            } else {
                self.try_point(p, stats, cx, alpha, gd)
            };
            if let Some((f_t, kind)) = passed {
                if !tiny {
                    self.tiny_steps = 0;
                }
                cx.filter.taken(kind, cx.theta, cx.phi);
                return self.take(p, stats, cx, f_t, alpha, trials);
            }
            if trials == 1 && m > 0 && theta(&self.c_t) >= cx.theta {
                if let Some(step) = self.second_order_correction(p, stats, cx, alpha, gd) {
                    return Some(step);
                }
            }
            alpha *= 0.5;
            if alpha < alpha_min || trials > MAX_TRIALS {
                return None;
            }
        }
    }

    /// The barrier function at `w_t` (objective `f_t`), keeping its logarithms.
    fn barrier_keeping_logs(&mut self, it: &Iterate, f_t: f64, mu: f64) -> f64 {
        let phi = it
            .bounds
            .barrier_keeping_logs(f_t, &self.w_t, mu, &mut self.ln_lower, &mut self.ln_upper);
        self.phi_t = Some((mu, phi));
        phi
    }

    /// Evaluates the trial point `w_t` and applies the filter test. Returns the objective and
    /// the kind of step, if it passes.
    fn try_point<P: Problem + ?Sized, K: KktSolver + ?Sized>(
        &mut self,
        p: &mut P,
        stats: &mut Statistics,
        cx: &SearchFrom<'_, '_, K>,
        alpha: f64,
        gd: f64,
    ) -> Option<(f64, StepKind)> {
        let it = &*cx.it;
        let Some(f_t) = evaluate_fg(p, stats, it.print_failures, &self.w_t, it.lay.n, &mut self.g_t) else {
            self.c_t.fill(f64::INFINITY);
            return None;
        };
        it.lay.residual(&self.w_t, &self.g_t, &mut self.c_t);
        let theta_t = theta(&self.c_t);
        let phi_t = self.barrier_keeping_logs(it, f_t, cx.mu);
        cx.filter
            .test(alpha, cx.theta, cx.phi, gd, theta_t, phi_t)
            .map(|kind| (f_t, kind))
    }

    /// Second-order corrections of the first trial step `alpha`, whose violation did not
    /// decrease.
    fn second_order_correction<P: Problem + ?Sized, K: KktSolver + ?Sized>(
        &mut self,
        p: &mut P,
        stats: &mut Statistics,
        cx: &mut SearchFrom<'_, '_, K>,
        alpha: f64,
        gd: f64,
    ) -> Option<Step> {
        let (nw, n, m) = (cx.it.nw(), cx.it.lay.n, cx.it.lay.m);
        for j in 0..m {
            self.c_soc[j] = alpha * cx.it.cres[j] + self.c_t[j];
        }
        let mut theta_old = theta(&self.c_t);
        for k in 0..MAX_SOC {
            cx.newton.set_rhs(cx.it, Some(&self.c_soc));
            if cx.newton.solve_refined(cx.it, stats).is_err() {
                return None;
            }
            let it = &*cx.it;
            let dw_soc = &cx.newton.sol[..nw];
            let a_soc = Direction::max_primal_step(dw_soc, it, cx.tau);
            for ((t, &w), &d) in self.w_t[..nw].iter_mut().zip(&it.w).zip(dw_soc) {
                *t = w + a_soc * d;
            }
            self.phi_t = None;
            let f_t = evaluate_fg(p, stats, it.print_failures, &self.w_t, n, &mut self.g_t)?;
            it.lay.residual(&self.w_t, &self.g_t, &mut self.c_t);
            let theta_t = theta(&self.c_t);
            let phi_t = self.barrier_keeping_logs(it, f_t, cx.mu);
            if let Some(kind) = cx.filter.test(alpha, cx.theta, cx.phi, gd, theta_t, phi_t) {
                cx.filter.taken(kind, cx.theta, cx.phi);
                cx.dir.unpack(&mut cx.newton.sol, cx.it, cx.mu);
                // The first trial point and the corrections up to this one.
                let trials = k + 2;
                return self.take(p, stats, cx, f_t, a_soc, trials);
            }
            if theta_t > KAPPA_SOC * theta_old {
                return None;
            }
            theta_old = theta_t;
            for j in 0..m {
                self.c_soc[j] = a_soc * self.c_soc[j] + self.c_t[j];
            }
        }
        None
    }

    /// [`LineSearch::accept`]s the trial point with primal step `alpha`, found after
    /// `trials` trial points: the step, or `None` if the derivatives failed there.
    fn take<P: Problem + ?Sized, K: KktSolver + ?Sized>(
        &mut self,
        p: &mut P,
        stats: &mut Statistics,
        cx: &mut SearchFrom<'_, '_, K>,
        f_t: f64,
        alpha: f64,
        trials: usize,
    ) -> Option<Step> {
        self.accept(p, stats, cx, f_t, alpha).map(|alpha_dual| Step {
            alpha_primal: alpha,
            alpha_dual,
            trials,
        })
    }

    /// Moves to `w_t` (already evaluated: `f_t`, `g_t`) with primal step `alpha`, updates the
    /// multipliers with the largest dual step and the `κ_Σ` safeguard, and evaluates the
    /// derivatives there. Returns the dual step, or `None` if the derivatives failed.
    fn accept<P: Problem + ?Sized, K: KktSolver + ?Sized>(
        &mut self,
        p: &mut P,
        stats: &mut Statistics,
        cx: &mut SearchFrom<'_, '_, K>,
        f_t: f64,
        alpha: f64,
    ) -> Option<f64> {
        let (it, dir, mu) = (&mut *cx.it, &*cx.dir, cx.mu);
        let alpha_du = dir.max_dual_step(it, cx.tau);
        self.derivatives_failed = false;
        std::mem::swap(&mut it.w, &mut self.w_t);
        std::mem::swap(&mut it.g, &mut self.g_t);
        if self.phi_t.is_some() {
            std::mem::swap(&mut it.ln_lower, &mut self.ln_lower);
            std::mem::swap(&mut it.ln_upper, &mut self.ln_upper);
        }
        it.logs_ok = self.phi_t.is_some();
        it.phi = self.phi_t.take();
        it.f = f_t;
        for (l, &d) in it.lam[..it.lay.m].iter_mut().zip(dir.dlam()) {
            *l += alpha * d;
        }
        let b = &it.bounds;
        // Every array sliced to the iterate's length: no bounds checks in the loop.
        let nw = it.w.len();
        let (w, zl, zu) = (&it.w[..], &mut it.zl[..nw], &mut it.zu[..nw]);
        let (dzl, dzu) = (&dir.dzl[..nw], &dir.dzu[..nw]);
        let (lower, upper) = (&b.lower[..nw], &b.upper[..nw]);
        let (has_lower, has_upper) = (&b.has_lower[..nw], &b.has_upper[..nw]);
        for i in 0..nw {
            if has_lower[i] {
                let s = w[i] - lower[i];
                let z = zl[i] + alpha_du * dzl[i];
                zl[i] = z.min(KAPPA_SIGMA * mu / s).max(mu / (KAPPA_SIGMA * s));
            }
            if has_upper[i] {
                let s = upper[i] - w[i];
                let z = zu[i] + alpha_du * dzu[i];
                zu[i] = z.min(KAPPA_SIGMA * mu / s).max(mu / (KAPPA_SIGMA * s));
            }
        }
        it.lay.residual(&it.w, &it.g, &mut it.cres);
        it.invalidate();
        if !it.evaluate_derivatives(p, stats) {
            self.derivatives_failed = true;
            return None;
        }
        Some(alpha_du)
    }
}
