//! The feasibility restoration phase (IPOPT's `IpRestoMinC_1Nrm` and `IpRestoIpoptNLP`;
//! Wächter & Biegler 2006, section 3.3).
//!
//! The restoration problem
//!
//! ```text
//!   min  ρ Σ (p + n) + ζ/2 ‖D_R (x − x_R)‖²   s.t.  g(x) − p + n ∈ [g_L, g_U],  p, n ≥ 0
//! ```
//!
//! is itself solved by the same [`Algorithm`]; it stops as soon as the original problem's
//! filter accepts the iterate with a sufficient reduction of the constraint violation.

#![allow(clippy::needless_range_loop)]

use super::algorithm::{Algorithm, Monitor, Outcome, RestorationReply, RestorationRequest, RunSettings};
use super::filter::{theta, Filter};
use super::init::InitialIterate;
use super::layout::{unscaled_violation, Bounds, Layout};
use super::{max_abs, KktCache};
use crate::{EvalResult, Limits, Options, Problem, Status};

const RHO: f64 = 1000.0;
const KAPPA_RESTO: f64 = 0.9;

/// The restoration problem around the (scaled) original problem.
pub(crate) struct RestorationProblem<'p, P: ?Sized> {
    pub inner: &'p mut P,
    n: usize,
    m: usize,
    x_ref: Vec<f64>,
    d_ref: Vec<f64>,
    zeta: f64,
    nh: usize,
    nj: usize,
}

impl<P: Problem + ?Sized> Problem for RestorationProblem<'_, P> {
    fn num_variables(&self) -> usize {
        self.n + 2 * self.m
    }
    fn num_constraints(&self) -> usize {
        self.m
    }
    fn bounds(&self, x_lower: &mut [f64], x_upper: &mut [f64], g_lower: &mut [f64], g_upper: &mut [f64]) {
        let n = self.n;
        self.inner
            .bounds(&mut x_lower[..n], &mut x_upper[..n], g_lower, g_upper);
        x_lower[n..].fill(0.0);
        x_upper[n..].fill(f64::INFINITY);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[..self.n].copy_from_slice(&self.x_ref);
        x[self.n..].fill(1.0);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = self.inner.jacobian_structure();
        s.extend((0..self.m).map(|j| (j, self.n + j)));
        s.extend((0..self.m).map(|j| (j, self.n + self.m + j)));
        s
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = self.inner.hessian_structure();
        s.extend((0..self.n).map(|i| (i, i)));
        s
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        let n = self.n;
        let pn: f64 = x[n..].iter().sum();
        let prox: f64 = (0..n)
            .map(|i| (self.d_ref[i] * (x[i] - self.x_ref[i])).powi(2))
            .sum::<f64>()
            * 0.5
            * self.zeta;
        Ok(RHO * pn + prox)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        let n = self.n;
        for i in 0..n {
            grad[i] = self.zeta * self.d_ref[i] * self.d_ref[i] * (x[i] - self.x_ref[i]);
        }
        grad[n..].fill(RHO);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        let (n, m) = (self.n, self.m);
        self.inner.constraints(&x[..n], g)?;
        for j in 0..m {
            g[j] += x[n + m + j] - x[n + j];
        }
        Ok(())
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        let (nj, m) = (self.nj, self.m);
        self.inner.jacobian_values(&x[..self.n], &mut values[..nj])?;
        values[nj..nj + m].fill(-1.0);
        values[nj + m..].fill(1.0);
        Ok(())
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        let nh = self.nh;
        self.inner
            .hessian_values(&x[..self.n], 0.0, lambda, &mut values[..nh])?;
        for i in 0..self.n {
            values[nh + i] = obj_factor * self.zeta * self.d_ref[i] * self.d_ref[i];
        }
        Ok(())
    }
}

/// Stops the restoration solve once the original problem's filter takes the iterate with a
/// sufficient reduction of the violation (IPOPT's `IpRestoFilterConvCheck`).
struct OriginalFilterCheck<'r> {
    layout: &'r Layout,
    bounds: &'r Bounds,
    filter: &'r Filter,
    mu: f64,
    theta_ref: f64,
    w: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
}

impl OriginalFilterCheck<'_> {
    /// Maps the restoration iterate to the original `w = (x, s)` and `g(x)`.
    fn map(&mut self, w_r: &[f64], g_r: &[f64]) {
        let (n, m) = (self.layout.n, self.layout.m);
        self.w[..n].copy_from_slice(&w_r[..n]);
        self.w[n..].copy_from_slice(&w_r[n + 2 * m..]);
        for j in 0..m {
            self.g[j] = g_r[j] + w_r[n + j] - w_r[n + m + j];
        }
    }
}

impl<P: Problem + ?Sized> Monitor<RestorationProblem<'_, P>> for OriginalFilterCheck<'_> {
    fn stop_after_step(&mut self, problem: &mut RestorationProblem<'_, P>, w_r: &[f64], g_r: &[f64]) -> bool {
        self.map(w_r, g_r);
        self.layout.residual(&self.w, &self.g, &mut self.c);
        let theta = theta(&self.c);
        if theta > KAPPA_RESTO * self.theta_ref {
            return false;
        }
        let Ok(f) = problem.inner.objective(&self.w[..self.layout.n]) else {
            return false;
        };
        let phi = self.bounds.barrier(f, &self.w, self.mu);
        phi.is_finite() && !self.filter.rejects(theta, phi)
    }
}

/// Reusable state of the restoration phase: its KKT solver, kept across calls.
pub(crate) struct Restoration<'s> {
    pub options: &'s Options,
    pub limits: Limits,
    pub con_scale: &'s [f64],
    pub kkt: &'s mut KktCache,
    pub start_time: std::time::Instant,
}

impl Restoration<'_> {
    /// Runs the restoration phase from the failing iterate of `req`.
    pub(crate) fn run<P: Problem + ?Sized>(
        &mut self,
        req: &mut RestorationRequest<'_, P>,
    ) -> RestorationReply {
        let lay = req.layout;
        let (n, m) = (lay.n, lay.m);
        let ni = lay.ineq.len();
        let mu = req.mu.max(max_abs(req.cres));
        let x_ref = req.w[..n].to_vec();
        let d_ref = x_ref.iter().map(|v| 1.0f64.min(1.0 / v.abs())).collect();
        let nh = lay.hess_rows().len();
        let nj = lay.jac_rows().len();
        let mut rp = RestorationProblem {
            inner: &mut *req.problem,
            n,
            m,
            x_ref,
            d_ref,
            zeta: mu.sqrt(),
            nh,
            nj,
        };
        let lay_r = match Layout::new(&rp) {
            Ok(l) => l,
            Err(_) => {
                return RestorationReply::Failed {
                    status: Status::RestorationFailed,
                    iterations: 0,
                }
            }
        };
        // Start: x and s where they are, p and n from the closed form of IPOPT (eq. 33).
        let nw_r = n + 2 * m + ni;
        let mut x0 = vec![0.0; n + 2 * m];
        x0[..n].copy_from_slice(&req.w[..n]);
        for j in 0..m {
            let c = req.cres[j];
            let a = (mu - RHO * c) / (2.0 * RHO);
            let nn = a + (a * a + mu * c / (2.0 * RHO)).sqrt();
            x0[n + m + j] = nn.max(1e-12);
            x0[n + j] = (c + nn).max(1e-12);
        }
        let s0 = req.w[n..].to_vec();
        let mut zl = vec![0.0; nw_r];
        let mut zu = vec![0.0; nw_r];
        for i in 0..n {
            zl[i] = req.z_lower[i].min(RHO);
            zu[i] = req.z_upper[i].min(RHO);
        }
        for j in 0..2 * m {
            zl[n + j] = mu / x0[n + j];
        }
        for k in 0..ni {
            zl[n + 2 * m + k] = req.z_lower[n + k].min(RHO);
            zu[n + 2 * m + k] = req.z_upper[n + k].min(RHO);
        }
        let lam0 = vec![0.0; m];
        let start = InitialIterate {
            x: &x0,
            s: Some(&s0),
            lambda: Some(&lam0),
            z_lower: Some(&zl),
            z_upper: Some(&zu),
            mu: Some(mu),
            bound_push: 1e-12,
        };
        let analysis = match self.kkt.prepare(self.options.linear_solver, &lay_r, req.stats) {
            Ok(a) => a,
            Err(_) => {
                return RestorationReply::Failed {
                    status: Status::NumericalFailure,
                    iterations: 0,
                }
            }
        };
        let settings = RunSettings {
            options: self.options,
            limits: self.limits,
            obj_scale: 1.0,
            con_scale: self.con_scale,
            is_restoration: true,
            start_time: self.start_time,
            iteration_offset: req.iteration,
            needs_delta_c: analysis.needs_delta_c,
        };
        let mut acc = OriginalFilterCheck {
            layout: lay,
            bounds: req.bounds,
            filter: req.filter,
            mu: req.mu,
            theta_ref: req.theta,
            w: vec![0.0; n + ni],
            g: vec![0.0; m],
            c: vec![0.0; m],
        };
        let algorithm = Algorithm::new(&lay_r, analysis.solver.as_mut(), settings, &mut *req.stats);
        let mut no_nested =
            |_: &mut RestorationRequest<'_, RestorationProblem<'_, P>>| RestorationReply::Failed {
                status: Status::RestorationFailed,
                iterations: 0,
            };
        let result = algorithm.run(&mut rp, &start, &mut acc, &mut no_nested);
        analysis.needs_delta_c = result.needs_delta_c;
        req.stats.restoration_iterations += result.iterations;
        let iterations = result.iterations;
        let mut g_r = vec![0.0; m];
        let evaluated = rp.constraints(&result.w[..n + 2 * m], &mut g_r).is_ok();
        let feasible = evaluated && {
            acc.map(&result.w, &g_r);
            unscaled_violation(lay, self.con_scale, &acc.w[..n], &acc.g) <= self.options.constr_viol_tol
        };
        let success = |acc: &OriginalFilterCheck| {
            let mut z_lower = vec![0.0; n + ni];
            let mut z_upper = vec![0.0; n + ni];
            z_lower[..n].copy_from_slice(&result.z_lower[..n]);
            z_upper[..n].copy_from_slice(&result.z_upper[..n]);
            z_lower[n..].copy_from_slice(&result.z_lower[n + 2 * m..]);
            z_upper[n..].copy_from_slice(&result.z_upper[n + 2 * m..]);
            RestorationReply::Success {
                w: acc.w.clone(),
                z_lower,
                z_upper,
                iterations,
            }
        };
        match result.outcome {
            Outcome::Stopped => success(&acc),
            Outcome::Status(Status::Optimal) if feasible => success(&acc),
            Outcome::Status(Status::Optimal) => RestorationReply::Failed {
                status: Status::LocallyInfeasible,
                iterations,
            },
            Outcome::Status(s @ (Status::IterationLimit | Status::TimeLimit)) => RestorationReply::Failed {
                status: s,
                iterations,
            },
            Outcome::Status(_) => RestorationReply::Failed {
                status: Status::RestorationFailed,
                iterations,
            },
        }
    }
}
