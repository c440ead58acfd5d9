//! The iterate, the evaluations at it and the quantities computed from them (IPOPT's
//! `IpIteratesVector`, the evaluation counting of `IpOrigIpoptNLP` and the optimality errors
//! of `IpIpoptCalculatedQuantities`), and the search direction.

// Index loops over several parallel arrays read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::layout::{Bounds, Layout};
use super::log;
use super::{all_finite, max_abs};
use crate::{EvalError, Problem, Statistics};

/// Scale of the optimality error's multipliers (IPOPT's `s_max`).
const S_MAX: f64 = 100.0;

/// Runs an evaluation, adding its time to the statistics.
fn timed<T>(stats: &mut Statistics, f: impl FnOnce(&mut Statistics) -> T) -> T {
    let t = Instant::now();
    let r = f(stats);
    stats.eval_seconds += t.elapsed().as_secs_f64();
    r
}

/// Counts a failed evaluation and, when `print` (the options' `print_log`), logs its reason:
/// the caller backs off (a shorter step) or stops.
fn counted<T>(stats: &mut Statistics, print: bool, r: Result<T, &'static str>) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(reason) => {
            stats.failed_evaluations += 1;
            if print {
                log::failed_evaluation(reason);
            }
            None
        }
    }
}

/// `Ok(v)` when every value is finite, else the error `reason`.
fn finite<T>(v: T, all_finite: bool, reason: &'static str) -> Result<T, &'static str> {
    if all_finite {
        Ok(v)
    } else {
        Err(reason)
    }
}

/// Objective and constraints at `w`, into `g`; returns `f` (`None` when a callback failed or
/// returned a non-finite value; with `print`, the log says which).
pub(crate) fn evaluate_fg<P: Problem + ?Sized>(
    p: &mut P,
    stats: &mut Statistics,
    print: bool,
    w: &[f64],
    n: usize,
    g: &mut [f64],
) -> Option<f64> {
    let f = timed(stats, |stats| {
        stats.objective_evals += 1;
        stats.constraint_evals += 1;
        let f = p.objective(&w[..n]).map_err(EvalError::reason)?;
        p.constraints(&w[..n], g).map_err(EvalError::reason)?;
        let ok = f.is_finite() && all_finite(g);
        finite(f, ok, "the objective or a constraint is not finite")
    });
    counted(stats, print, f)
}

/// The primal-dual iterate `(w, λ, z_L, z_U)` with the function values and derivatives at `w`.
pub(crate) struct Iterate<'a> {
    pub lay: &'a Layout,
    pub bounds: Bounds,
    pub w: Vec<f64>,
    pub lam: Vec<f64>,
    pub zl: Vec<f64>,
    pub zu: Vec<f64>,
    pub f: f64,
    pub grad: Vec<f64>,
    pub g: Vec<f64>,
    /// `c̃(w)`.
    pub cres: Vec<f64>,
    /// The values of the Newton matrix in the order of [`Layout::kkt_structure`]: the Hessian
    /// and the Jacobian are evaluated in place (the Newton system masks them in place), the
    /// slacks' `−1` are written once, the diagonal by each assembly; the factorization reads
    /// them without a copy.
    pub kkt: Vec<f64>,
    /// `∇φ_μ` at the `μ` of the last [`Iterate::barrier_gradient`].
    pub grad_phi: Vec<f64>,
    /// The current iterate's error measures, each once computed.
    measures: Measures,
    /// Number of bounds (lower and upper) of `bounds`.
    bound_count: usize,
    /// `Jᵀλ` over the variables (zero at fixed ones) and `−λ` over the slacks, at the current
    /// iterate once [`Iterate::ensure_jtl`] ran: both the dual infeasibility and the Newton
    /// right-hand side need it.
    pub jtl: Vec<f64>,
    jtl_ok: bool,
    /// Work space of the Lagrangian gradient.
    scratch: Vec<f64>,
    /// `ln` of each bound's slack at `w` (where it has the bound), valid when `logs_ok`: the
    /// line search computes them for the trial point it accepts, so the barrier function at
    /// the new iterate needs no logarithm.
    pub ln_lower: Vec<f64>,
    pub ln_upper: Vec<f64>,
    pub logs_ok: bool,
    /// `(μ, φ_μ)` at the iterate, if known (from the line search's trial point).
    pub phi: Option<(f64, f64)>,
    /// Log the reason of each failed evaluation (the options' `print_log`).
    pub(crate) print_failures: bool,
}

/// Error measures of one iterate, computed when first asked for: the log, the convergence test
/// and the barrier update each ask.
#[derive(Default)]
struct Measures {
    /// Dual infeasibility.
    dual: Option<f64>,
    /// Constraint violation.
    primal: Option<f64>,
    /// The largest and the smallest product `slack · z` over the bounds (NaN skipped;
    /// `(−∞, ∞)` without any): the complementarity at every `μ` follows.
    products: Option<(f64, f64)>,
    /// The optimality error's scales `(s_d, s_c)`.
    scales: Option<(f64, f64)>,
}

impl<'a> Iterate<'a> {
    /// Zeroed work space for `lay`'s iterates within `bounds`; `print_failures` logs the reason
    /// of each failed evaluation.
    pub(crate) fn new(lay: &'a Layout, bounds: Bounds, print_failures: bool) -> Self {
        let (n, m, nw) = (lay.n, lay.m, lay.nw());
        let bound_count = (0..nw).filter(|&i| bounds.has_lower[i]).count()
            + (0..nw).filter(|&i| bounds.has_upper[i]).count();
        Self {
            lay,
            bounds,
            w: vec![0.0; nw],
            lam: vec![0.0; m],
            zl: vec![0.0; nw],
            zu: vec![0.0; nw],
            f: 0.0,
            grad: vec![0.0; n],
            g: vec![0.0; m],
            cres: vec![0.0; m],
            kkt: {
                let (nh, nj, ns) = (lay.hess_rows().len(), lay.jac_rows().len(), lay.ineq.len());
                let mut kkt = vec![0.0; nh + nj + ns + nw + m];
                kkt[nh + nj..nh + nj + ns].fill(-1.0);
                kkt
            },
            grad_phi: vec![0.0; nw],
            measures: Measures::default(),
            bound_count,
            jtl: vec![0.0; nw],
            jtl_ok: false,
            scratch: vec![0.0; nw],
            ln_lower: vec![0.0; nw],
            ln_upper: vec![0.0; nw],
            logs_ok: false,
            phi: None,
            print_failures,
        }
    }

    pub(crate) fn nw(&self) -> usize {
        self.w.len()
    }

    // ----- evaluations -------------------------------------------------------------------

    /// Evaluates `f`, `g`, `c̃`, `∇f` and the Jacobian at `w`.
    pub(crate) fn evaluate<P: Problem + ?Sized>(&mut self, p: &mut P, stats: &mut Statistics) -> bool {
        // A new point from outside the line search: nothing cached is of it (also when its
        // evaluation fails, so that no later request reads the old point's values).
        self.invalidate();
        self.logs_ok = false;
        self.phi = None;
        match evaluate_fg(p, stats, self.print_failures, &self.w, self.lay.n, &mut self.g) {
            Some(f) => self.f = f,
            None => return false,
        }
        self.lay.residual(&self.w, &self.g, &mut self.cres);
        self.evaluate_derivatives(p, stats)
    }

    /// Gradient and Jacobian at `w` (after `f`, `g` are known).
    pub(crate) fn evaluate_derivatives<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        stats: &mut Statistics,
    ) -> bool {
        let (n, nh, nj) = (self.lay.n, self.lay.hess_rows().len(), self.lay.jac_rows().len());
        let (w, grad, jac) = (&self.w, &mut self.grad, &mut self.kkt[nh..nh + nj]);
        let r = timed(stats, |stats| {
            stats.gradient_evals += 1;
            stats.jacobian_evals += 1;
            p.gradient(&w[..n], grad).map_err(EvalError::reason)?;
            p.jacobian_values(&w[..n], jac).map_err(EvalError::reason)?;
            let ok = all_finite(grad) && all_finite(jac);
            finite((), ok, "the gradient or the Jacobian has a non-finite entry")
        });
        counted(stats, self.print_failures, r).is_some()
    }

    /// Hessian of the Lagrangian at `(w, λ)`.
    pub(crate) fn evaluate_hessian<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        stats: &mut Statistics,
    ) -> bool {
        let (n, nh) = (self.lay.n, self.lay.hess_rows().len());
        let (w, lam, hess) = (&self.w, &self.lam, &mut self.kkt[..nh]);
        let r = timed(stats, |stats| {
            stats.hessian_evals += 1;
            p.hessian_values(&w[..n], 1.0, lam, hess)
                .map_err(EvalError::reason)?;
            let ok = all_finite(hess);
            finite((), ok, "the Hessian has a non-finite entry")
        });
        counted(stats, self.print_failures, r).is_some()
    }

    // ----- calculated quantities ---------------------------------------------------------

    /// The iterate or its multipliers changed: drop what was computed from them.
    pub(crate) fn invalidate(&mut self) {
        self.measures = Measures::default();
        self.jtl_ok = false;
    }

    /// Fills [`Iterate::jtl`] if stale.
    pub(crate) fn ensure_jtl(&mut self) {
        if !self.jtl_ok {
            let lay = self.lay;
            let nh = lay.hess_rows().len();
            let (jtl, lam, jac) = (&mut self.jtl, &self.lam, &self.kkt[nh..nh + lay.jac_rows().len()]);
            // Only the variables' part: every slack's entry is written below.
            jtl[..lay.n].fill(0.0);
            lay.add_jac_transpose_times(jac, lam, jtl);
            if lay.any_fixed {
                for i in 0..lay.n {
                    if lay.fixed[i] {
                        jtl[i] = 0.0;
                    }
                }
            }
            for (k, &j) in lay.ineq.iter().enumerate() {
                jtl[lay.n + k] = -lam[j];
            }
            self.jtl_ok = true;
        }
    }

    /// `∇f + Ãᵀλ − z_L + z_U` into `out` (fixed variables zeroed).
    fn lagrangian_gradient(&mut self, out: &mut [f64]) {
        self.ensure_jtl();
        let lay = self.lay;
        out[..lay.n].copy_from_slice(&self.grad);
        out[lay.n..].fill(0.0);
        for (((o, &j), &u), &l) in out.iter_mut().zip(&self.jtl).zip(&self.zu).zip(&self.zl) {
            *o += j + u - l;
        }
        if lay.any_fixed {
            for i in 0..lay.n {
                if lay.fixed[i] {
                    out[i] = 0.0;
                }
            }
        }
    }

    /// Dual infeasibility, constraint violation and complementarity (max norms) at `mu`.
    pub(crate) fn errors(&mut self, mu: f64) -> (f64, f64, f64) {
        // The dual infeasibility is the costly part; it is asked for several times per iterate.
        let dual = match self.measures.dual {
            Some(d) => d,
            None => {
                let mut lg = std::mem::take(&mut self.scratch);
                self.lagrangian_gradient(&mut lg);
                let d = max_abs(&lg);
                self.scratch = lg;
                self.measures.dual = Some(d);
                d
            }
        };
        // The iterate's errors are asked for up to four times (the log, the convergence
        // check, the barrier update): each is computed once per iterate (and `μ`).
        let primal = *self.measures.primal.get_or_insert_with(|| max_abs(&self.cres));
        let (p_max, p_min) = match self.measures.products {
            Some(r) => r,
            None => {
                let b = &self.bounds;
                // Every array sliced to the iterate's length: no bounds checks in the loop.
                let nw = self.w.len();
                let (w, zl, zu) = (&self.w[..], &self.zl[..nw], &self.zu[..nw]);
                let (lower, upper) = (&b.lower[..nw], &b.upper[..nw]);
                let (has_lower, has_upper) = (&b.has_lower[..nw], &b.has_upper[..nw]);
                let (mut p_max, mut p_min) = (f64::NEG_INFINITY, f64::INFINITY);
                for i in 0..nw {
                    if has_lower[i] {
                        let p = (w[i] - lower[i]) * zl[i];
                        (p_max, p_min) = (p_max.max(p), p_min.min(p));
                    }
                    if has_upper[i] {
                        let p = (upper[i] - w[i]) * zu[i];
                        (p_max, p_min) = (p_max.max(p), p_min.min(p));
                    }
                }
                self.measures.products = Some((p_max, p_min));
                (p_max, p_min)
            }
        };
        // `max |p − μ|` over the products `p`: rounding is monotone, so it is reached at the
        // largest or the smallest one, and is exactly the maximum over all of them.
        let compl = if p_max >= p_min {
            0.0f64.max((p_max - mu).abs()).max((p_min - mu).abs())
        } else {
            0.0
        };
        (dual, primal, compl)
    }

    /// IPOPT's scaled optimality error `E_μ`.
    pub(crate) fn optimality_error(&mut self, mu: f64) -> f64 {
        let (dual, primal, compl) = self.errors(mu);
        let (sd, sc) = self.error_scales();
        (dual / sd).max(primal).max(compl / sc)
    }

    /// The scales `s_d`, `s_c` of the dual infeasibility and the complementarity in `E_μ`.
    fn error_scales(&mut self) -> (f64, f64) {
        if let Some(s) = self.measures.scales {
            return s;
        }
        let nb = self.bound_count;
        let zsum: f64 = self.zl.iter().chain(&self.zu).map(|v| v.abs()).sum();
        let lsum: f64 = self.lam.iter().map(|v| v.abs()).sum();
        let sd = ((lsum + zsum) / ((self.lay.m + nb).max(1) as f64)).max(S_MAX) / S_MAX;
        let sc = (zsum / (nb.max(1) as f64)).max(S_MAX) / S_MAX;
        self.measures.scales = Some((sd, sc));
        (sd, sc)
    }

    /// Mean complementarity over the bounds (`None` without bounds).
    pub(crate) fn average_complementarity(&self) -> Option<f64> {
        self.bounds.average_complementarity(&self.w, &self.zl, &self.zu)
    }

    /// `∇φ_μ` over `w` into [`Iterate::grad_phi`].
    pub(crate) fn barrier_gradient(&mut self, mu: f64) {
        self.bounds
            .barrier_gradient(self.lay, &self.grad, &self.w, mu, &mut self.grad_phi);
    }

    /// The barrier function at the iterate (known for the `μ` of the step to it, else from the
    /// logarithms kept at `w`, if any).
    pub(crate) fn barrier(&mut self, mu: f64) -> f64 {
        if let Some((m, phi)) = self.phi {
            if m.to_bits() == mu.to_bits() {
                return phi;
            }
        }
        let (b, f, w) = (&self.bounds, self.f, &self.w);
        if self.logs_ok {
            b.barrier_from_logs(f, w, mu, &self.ln_lower, &self.ln_upper)
        } else {
            self.logs_ok = true;
            b.barrier_keeping_logs(f, w, mu, &mut self.ln_lower, &mut self.ln_upper)
        }
    }
}

/// A primal-dual search direction.
pub(crate) struct Direction {
    /// `(dw, dλ)`, the Newton solution itself (see [`Direction::unpack`]).
    d: Vec<f64>,
    nw: usize,
    pub dzl: Vec<f64>,
    pub dzu: Vec<f64>,
}

impl Direction {
    pub(crate) fn new(lay: &Layout) -> Self {
        let (m, nw) = (lay.m, lay.nw());
        Self {
            d: vec![0.0; nw + m],
            nw,
            dzl: vec![0.0; nw],
            dzu: vec![0.0; nw],
        }
    }

    /// The primal step `dw`.
    pub(crate) fn dw(&self) -> &[f64] {
        &self.d[..self.nw]
    }

    /// The multipliers' step `dλ`.
    pub(crate) fn dlam(&self) -> &[f64] {
        &self.d[self.nw..]
    }

    /// Takes the Newton solution `sol = (dw, dλ)` and recovers `dz` at `mu`. The vectors are
    /// swapped, not copied: `sol` is left holding the previous direction, which the next
    /// solve overwrites whole.
    pub(crate) fn unpack(&mut self, sol: &mut Vec<f64>, it: &Iterate, mu: f64) {
        debug_assert_eq!(sol.len(), self.d.len());
        std::mem::swap(&mut self.d, sol);
        let nw = self.nw;
        let b = &it.bounds;
        // Every array sliced to `nw`: no bounds checks in the loop.
        let (dw, dzl, dzu) = (&self.d[..nw], &mut self.dzl[..nw], &mut self.dzu[..nw]);
        let (w, zl, zu) = (&it.w[..nw], &it.zl[..nw], &it.zu[..nw]);
        let (lower, upper) = (&b.lower[..nw], &b.upper[..nw]);
        let (has_lower, has_upper) = (&b.has_lower[..nw], &b.has_upper[..nw]);
        for i in 0..nw {
            dzl[i] = if has_lower[i] {
                let s = w[i] - lower[i];
                (mu - zl[i] * (s + dw[i])) / s
            } else {
                0.0
            };
            dzu[i] = if has_upper[i] {
                let s = upper[i] - w[i];
                (mu - zu[i] * (s - dw[i])) / s
            } else {
                0.0
            };
        }
    }

    /// Largest step in `(0, 1]` along `dw` keeping every bound slack above `(1 − τ)` of its
    /// value (the fraction to the boundary).
    pub(crate) fn max_primal_step(dw: &[f64], it: &Iterate, tau: f64) -> f64 {
        let b = &it.bounds;
        // Every array sliced to `nw`: no bounds checks in the loop.
        let nw = it.nw();
        let (dw, w) = (&dw[..nw], &it.w[..]);
        let (lower, upper) = (&b.lower[..nw], &b.upper[..nw]);
        let (has_lower, has_upper) = (&b.has_lower[..nw], &b.has_upper[..nw]);
        let mut a = 1.0f64;
        for i in 0..nw {
            if has_lower[i] && dw[i] < 0.0 {
                a = a.min(-tau * (w[i] - lower[i]) / dw[i]);
            }
            if has_upper[i] && dw[i] > 0.0 {
                a = a.min(tau * (upper[i] - w[i]) / dw[i]);
            }
        }
        a
    }

    /// Largest step in `(0, 1]` along `dz` keeping the bound multipliers above `(1 − τ)` of
    /// their values.
    pub(crate) fn max_dual_step(&self, it: &Iterate, tau: f64) -> f64 {
        // Every array sliced to `nw`: no bounds checks in the loop.
        let nw = it.nw();
        let (dzl, dzu, zl, zu) = (&self.dzl[..nw], &self.dzu[..nw], &it.zl[..nw], &it.zu[..nw]);
        let (has_lower, has_upper) = (&it.bounds.has_lower[..nw], &it.bounds.has_upper[..nw]);
        let mut a = 1.0f64;
        for i in 0..nw {
            if has_lower[i] && dzl[i] < 0.0 {
                a = a.min(-tau * zl[i] / dzl[i]);
            }
            if has_upper[i] && dzu[i] < 0.0 {
                a = a.min(-tau * zu[i] / dzu[i]);
            }
        }
        a
    }
}
