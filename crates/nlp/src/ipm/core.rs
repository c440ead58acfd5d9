//! The primal-dual barrier method with a filter line search (Wächter & Biegler 2006).
//!
//! The problem is brought to IPOPT's internal form: each inequality constraint `g_L ≤ g_j(x) ≤ g_U`
//! gets a slack `s`, so that the iterate is `w = (x, s)` with bounds `w_L ≤ w ≤ w_U` and the
//! constraints are `c̃(w) = 0`, where `c̃_j = g_j − g_L,j` for equalities and `c̃_j = g_j − s_k`
//! for inequalities. Variables whose bounds coincide are held fixed (IPOPT's `make_parameter`).

// Index loops over several parallel arrays read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use crate::kkt::{KktSolver, LinearSolverError};
use crate::{MuStrategy, Options, Problem, Statistics, Status};

/// Bounds beyond this magnitude are treated as absent (IPOPT's `nlp_lower_bound_inf`).
pub(crate) const INF_BOUND: f64 = 1e19;

// Constants of the algorithm, named as in the paper and in IPOPT's options.
const TAU_MIN: f64 = 0.99;
const KAPPA_SIGMA: f64 = 1e10;
const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const DELTA_SWITCH: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ETA_PHI: f64 = 1e-8;
const GAMMA_ALPHA: f64 = 0.05;
const KAPPA_SOC: f64 = 0.99;
const MAX_SOC: usize = 4;
const KAPPA_D: f64 = 1e-5;
const S_MAX: f64 = 100.0;
const DELTA_W_INIT: f64 = 1e-4;
const DELTA_W_MIN: f64 = 1e-20;
const DELTA_W_MAX: f64 = 1e40;
const KAPPA_W_MINUS: f64 = 1.0 / 3.0;
const KAPPA_W_PLUS: f64 = 8.0;
const KAPPA_W_PLUS_BAR: f64 = 100.0;
const DELTA_C_BAR: f64 = 1e-8;
const KAPPA_C: f64 = 0.25;
const MAX_REFINEMENT: usize = 10;
const RESIDUAL_RATIO_MAX: f64 = 1e-10;
const RESIDUAL_RATIO_SINGULAR: f64 = 1e-5;
const DIVERGING: f64 = 1e20;
const KAPPA_KKT: f64 = 0.9999;
const TINY_STEP_MAX_INFEASIBILITY: f64 = 1e-4;
const MONOTONE_INIT_FACTOR: f64 = 0.8;
const MU_MAX: f64 = 1e5;
const MU_MAX_FACTOR: f64 = 1e3;

/// Where a solve starts.
pub(crate) struct Start<'s> {
    pub x: &'s [f64],
    /// Slacks of the inequality constraints (`None`: from `g(x)`).
    pub s: Option<&'s [f64]>,
    /// Constraint multipliers (`None`: least-squares estimate).
    pub lambda: Option<&'s [f64]>,
    /// Bound multipliers over `w = (x, s)` (`None`: IPOPT's `bound_mult_init_val = 1`).
    pub z_lower: Option<&'s [f64]>,
    pub z_upper: Option<&'s [f64]>,
    pub mu: Option<f64>,
    /// Relative push of the start into the interior.
    pub bound_push: f64,
}

/// Functions the restoration phase gives the inner solve.
pub(crate) trait Monitor<P: ?Sized> {
    /// Called after each accepted step with the problem, `w` and `g(x)`; `true` stops the solve
    /// with [`Outcome::Stopped`].
    fn accept(&mut self, problem: &mut P, w: &[f64], g: &[f64]) -> bool;
}

/// The monitor of a top-level solve: never stops.
pub(crate) struct NoMonitor;
impl<P: ?Sized> Monitor<P> for NoMonitor {
    fn accept(&mut self, _: &mut P, _: &[f64], _: &[f64]) -> bool {
        false
    }
}

/// How the core loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    Status(Status),
    /// The monitor asked to stop (restoration succeeded).
    Stopped,
}

/// Settings of one run of the core loop.
pub(crate) struct RunSettings<'o> {
    pub options: &'o Options,
    /// Objective and constraint scaling of the problem, for the unscaled termination tests.
    pub obj_scale: f64,
    pub con_scale: &'o [f64],
    pub is_restoration: bool,
    pub start_time: Instant,
    pub iteration_offset: usize,
    /// Start with the `δc` regularization (a previous solve of this structure needed it).
    pub needs_delta_c: bool,
}

/// The filter: pairs `(θ, φ)` that a trial point must improve on.
#[derive(Default)]
pub(crate) struct Filter {
    entries: Vec<(f64, f64)>,
}

impl Filter {
    fn with_capacity(c: usize) -> Self {
        Self {
            entries: Vec::with_capacity(c),
        }
    }
    fn clear(&mut self) {
        self.entries.clear();
    }
    pub(crate) fn rejects(&self, theta: f64, phi: f64) -> bool {
        self.entries.iter().any(|&(t, p)| theta >= t && phi >= p)
    }
    pub(crate) fn add(&mut self, theta: f64, phi: f64) {
        self.entries.retain(|&(t, p)| !(t >= theta && p >= phi));
        self.entries.push((theta, phi));
    }
}

/// Bounds of the internal iterate `w = (x, s)`.
pub(crate) struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub has_lower: Vec<bool>,
    pub has_upper: Vec<bool>,
}

impl Bounds {
    /// The barrier function `f − μ Σ ln(slacks) + κ_d μ Σ (one-sided slacks)`.
    pub(crate) fn barrier(&self, f: f64, w: &[f64], mu: f64) -> f64 {
        let mut phi = f;
        for i in 0..w.len() {
            let (hl, hu) = (self.has_lower[i], self.has_upper[i]);
            if hl {
                let d = w[i] - self.lower[i];
                phi -= mu * d.ln();
                if !hu {
                    phi += KAPPA_D * mu * d;
                }
            }
            if hu {
                let d = self.upper[i] - w[i];
                phi -= mu * d.ln();
                if !hl {
                    phi += KAPPA_D * mu * d;
                }
            }
        }
        phi
    }
}

/// Structure of the problem in internal form.
pub(crate) struct Layout {
    pub n: usize,
    pub m: usize,
    /// Constraint index of each slack.
    pub ineq: Vec<usize>,
    /// Slack index of each constraint (`usize::MAX` for equalities).
    pub slack_of: Vec<usize>,
    pub fixed: Vec<bool>,
    pub jac_rows: Vec<usize>,
    pub jac_cols: Vec<usize>,
    pub hess_rows: Vec<usize>,
    pub hess_cols: Vec<usize>,
    /// Original (scaled, unrelaxed) bounds.
    pub x_lower: Vec<f64>,
    pub x_upper: Vec<f64>,
    pub g_lower: Vec<f64>,
    pub g_upper: Vec<f64>,
}

impl Layout {
    pub(crate) fn nw(&self) -> usize {
        self.n + self.ineq.len()
    }

    /// `c̃(w)` from `g(x)` and the slacks.
    pub(crate) fn residual(&self, w: &[f64], g: &[f64], c: &mut [f64]) {
        for j in 0..self.m {
            let k = self.slack_of[j];
            c[j] = if k == usize::MAX {
                g[j] - self.g_lower[j]
            } else {
                g[j] - w[self.n + k]
            };
        }
    }

    /// The same layout with constraint `j` (and its bounds) multiplied by `con_scale[j] > 0`.
    pub(crate) fn scaled(&self, con_scale: &[f64]) -> Self {
        let scale = |b: &[f64]| b.iter().zip(con_scale).map(|(v, s)| v * s).collect();
        Self {
            ineq: self.ineq.clone(),
            slack_of: self.slack_of.clone(),
            fixed: self.fixed.clone(),
            jac_rows: self.jac_rows.clone(),
            jac_cols: self.jac_cols.clone(),
            hess_rows: self.hess_rows.clone(),
            hess_cols: self.hess_cols.clone(),
            x_lower: self.x_lower.clone(),
            x_upper: self.x_upper.clone(),
            g_lower: scale(&self.g_lower),
            g_upper: scale(&self.g_upper),
            ..*self
        }
    }

    /// Reads and checks the problem's dimensions, bounds and structures.
    pub(crate) fn new<P: Problem + ?Sized>(p: &P) -> Result<Self, String> {
        let n = p.num_variables();
        let m = p.num_constraints();
        let mut x_lower = vec![0.0; n];
        let mut x_upper = vec![0.0; n];
        let mut g_lower = vec![0.0; m];
        let mut g_upper = vec![0.0; m];
        p.bounds(&mut x_lower, &mut x_upper, &mut g_lower, &mut g_upper);
        for v in x_lower.iter_mut().chain(g_lower.iter_mut()) {
            if *v <= -INF_BOUND {
                *v = f64::NEG_INFINITY;
            }
        }
        for v in x_upper.iter_mut().chain(g_upper.iter_mut()) {
            if *v >= INF_BOUND {
                *v = f64::INFINITY;
            }
        }
        for i in 0..n {
            if x_lower[i].is_nan() || x_upper[i].is_nan() || x_lower[i] > x_upper[i] {
                return Err(format!(
                    "variable {i} has bounds [{}, {}]",
                    x_lower[i], x_upper[i]
                ));
            }
            if x_lower[i] == f64::INFINITY || x_upper[i] == f64::NEG_INFINITY {
                return Err(format!("variable {i} has an infinite bound on the wrong side"));
            }
        }
        let mut ineq = Vec::new();
        let mut slack_of = vec![usize::MAX; m];
        for j in 0..m {
            if g_lower[j].is_nan() || g_upper[j].is_nan() || g_lower[j] > g_upper[j] {
                return Err(format!(
                    "constraint {j} has bounds [{}, {}]",
                    g_lower[j], g_upper[j]
                ));
            }
            if g_lower[j] != g_upper[j] {
                slack_of[j] = ineq.len();
                ineq.push(j);
            } else if !g_lower[j].is_finite() {
                return Err(format!("equality constraint {j} has an infinite right-hand side"));
            }
        }
        let fixed = (0..n).map(|i| x_lower[i] == x_upper[i]).collect();
        let (jac_rows, jac_cols): (Vec<_>, Vec<_>) = p.jacobian_structure().into_iter().unzip();
        let (hess_rows, hess_cols): (Vec<_>, Vec<_>) = p.hessian_structure().into_iter().unzip();
        if let Some(k) = (0..jac_rows.len()).find(|&k| jac_rows[k] >= m || jac_cols[k] >= n) {
            return Err(format!(
                "Jacobian entry ({}, {}) out of range",
                jac_rows[k], jac_cols[k]
            ));
        }
        if let Some(k) = (0..hess_rows.len()).find(|&k| hess_rows[k] >= n || hess_cols[k] > hess_rows[k]) {
            return Err(format!(
                "Hessian entry ({}, {}) is out of range or not in the lower triangle",
                hess_rows[k], hess_cols[k]
            ));
        }
        Ok(Self {
            n,
            m,
            ineq,
            slack_of,
            fixed,
            jac_rows,
            jac_cols,
            hess_rows,
            hess_cols,
            x_lower,
            x_upper,
            g_lower,
            g_upper,
        })
    }

    /// The KKT structure (lower triangle) in the order the core fills its values: Hessian,
    /// Jacobian, slack columns (−1), then every diagonal.
    pub(crate) fn kkt_structure(&self) -> (usize, Vec<usize>, Vec<usize>) {
        let nw = self.nw();
        let dim = nw + self.m;
        let cap = self.hess_rows.len() + self.jac_rows.len() + self.ineq.len() + dim;
        let mut rows = Vec::with_capacity(cap);
        let mut cols = Vec::with_capacity(cap);
        rows.extend_from_slice(&self.hess_rows);
        cols.extend_from_slice(&self.hess_cols);
        rows.extend(self.jac_rows.iter().map(|r| nw + r));
        cols.extend_from_slice(&self.jac_cols);
        for (k, &j) in self.ineq.iter().enumerate() {
            rows.push(nw + j);
            cols.push(self.n + k);
        }
        rows.extend(0..dim);
        cols.extend(0..dim);
        (dim, rows, cols)
    }
}

/// Final state of a run, in internal (scaled) form.
pub(crate) struct RunResult {
    pub outcome: Outcome,
    pub w: Vec<f64>,
    pub lambda: Vec<f64>,
    pub z_lower: Vec<f64>,
    pub z_upper: Vec<f64>,
    pub iterations: usize,
    /// Whether the KKT matrix needed the `δc` regularization.
    pub needs_delta_c: bool,
}

/// The state and work space of one run of the algorithm. Everything is allocated in
/// [`Core::new`]; the iterations reuse it.
pub(crate) struct Core<'a, K: KktSolver + ?Sized> {
    lay: &'a Layout,
    kkt: &'a mut K,
    settings: RunSettings<'a>,
    stats: &'a mut Statistics,
    nw: usize,
    bounds: Bounds,
    // iterate
    w: Vec<f64>,
    lam: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    mu: f64,
    tau: f64,
    // evaluations at the iterate
    f: f64,
    grad: Vec<f64>,
    g: Vec<f64>,
    cres: Vec<f64>,
    jac: Vec<f64>,
    hess: Vec<f64>,
    // trial point
    w_t: Vec<f64>,
    g_t: Vec<f64>,
    c_t: Vec<f64>,
    // directions and linear algebra
    kkt_rows: Vec<usize>,
    kkt_cols: Vec<usize>,
    kkt_vals: Vec<f64>,
    rhs: Vec<f64>,
    sol: Vec<f64>,
    res: Vec<f64>,
    cor: Vec<f64>,
    dw: Vec<f64>,
    dlam: Vec<f64>,
    dzl: Vec<f64>,
    dzu: Vec<f64>,
    grad_phi: Vec<f64>,
    c_soc: Vec<f64>,
    delta_w_last: f64,
    delta_w: f64,
    delta_c: f64,
    delta_c_sticky: bool,
    /// The run's first Newton matrix needed `δc` (structurally singular without it), or a
    /// previous run's did. Only this is handed on to later solves, so that they take the path
    /// this one took whatever was solved before.
    delta_c_structural: bool,
    /// A Newton matrix has been factorized in this run.
    factorized_once: bool,
    /// The last accepted step moved the iterate but its derivatives failed to evaluate.
    moved_without_derivatives: bool,
    /// Dual infeasibility of the current iterate, once computed.
    dual_cache: Option<f64>,
    /// `Jᵀλ` over the variables (zero at fixed ones) and `−λ` over the slacks, at the current
    /// iterate: both the dual infeasibility and the Newton right-hand side need it.
    jtl: Vec<f64>,
    jtl_ok: bool,
    /// `‖K‖∞` of the assembled matrix, once a solve needed it.
    kkt_norm: Option<f64>,
    /// Some variable is fixed by equal bounds (its rows and columns are masked in the KKT).
    any_fixed: bool,
    /// Adaptive barrier: free (probing) mode, its bound and the recent optimality errors.
    free_mode: bool,
    mu_max: f64,
    kkt_refs: [f64; 4],
    n_refs: usize,
    next_ref: usize,
    filter: Filter,
    theta_max: f64,
    theta_min: f64,
    tiny_steps: usize,
}

impl<'a, K: KktSolver + ?Sized> Core<'a, K> {
    /// Sets up the run; `kkt` must already have analysed `lay.kkt_structure()`.
    pub(crate) fn new(
        lay: &'a Layout,
        kkt: &'a mut K,
        settings: RunSettings<'a>,
        stats: &'a mut Statistics,
    ) -> Self {
        let nw = lay.nw();
        let n = lay.n;
        let m = lay.m;
        let o = settings.options;
        let needs_delta_c = settings.needs_delta_c;
        let mut lower = vec![f64::NEG_INFINITY; nw];
        let mut upper = vec![f64::INFINITY; nw];
        let mut has_lower = vec![false; nw];
        let mut has_upper = vec![false; nw];
        // Relax bounds as IPOPT does, but never by more than a tenth of the constraint
        // tolerance, so a point on a relaxed bound still satisfies the original one.
        let relax = |b: f64, scale: f64| {
            (o.bound_relax_factor * b.abs().max(1.0)).min(0.1 * o.constr_viol_tol * scale)
        };
        for i in 0..n {
            if lay.fixed[i] {
                continue;
            }
            if lay.x_lower[i].is_finite() {
                has_lower[i] = true;
                lower[i] = lay.x_lower[i] - relax(lay.x_lower[i], 1.0);
            }
            if lay.x_upper[i].is_finite() {
                has_upper[i] = true;
                upper[i] = lay.x_upper[i] + relax(lay.x_upper[i], 1.0);
            }
        }
        for (k, &j) in lay.ineq.iter().enumerate() {
            let i = n + k;
            let cs = settings.con_scale.get(j).copied().unwrap_or(1.0);
            if lay.g_lower[j].is_finite() {
                has_lower[i] = true;
                lower[i] = lay.g_lower[j] - relax(lay.g_lower[j], cs);
            }
            if lay.g_upper[j].is_finite() {
                has_upper[i] = true;
                upper[i] = lay.g_upper[j] + relax(lay.g_upper[j], cs);
            }
        }
        let (dim, kkt_rows, kkt_cols) = lay.kkt_structure();
        let nnz = kkt_rows.len();
        Self {
            lay,
            kkt,
            settings,
            stats,
            nw,
            bounds: Bounds {
                lower,
                upper,
                has_lower,
                has_upper,
            },
            w: vec![0.0; nw],
            lam: vec![0.0; m],
            zl: vec![0.0; nw],
            zu: vec![0.0; nw],
            mu: o.mu_init,
            tau: TAU_MIN,
            f: 0.0,
            grad: vec![0.0; n],
            g: vec![0.0; m],
            cres: vec![0.0; m],
            jac: vec![0.0; lay.jac_rows.len()],
            hess: vec![0.0; lay.hess_rows.len()],
            w_t: vec![0.0; nw],
            g_t: vec![0.0; m],
            c_t: vec![0.0; m],
            kkt_rows,
            kkt_cols,
            kkt_vals: vec![0.0; nnz],
            rhs: vec![0.0; dim],
            sol: vec![0.0; dim],
            res: vec![0.0; dim],
            cor: vec![0.0; dim],
            dw: vec![0.0; nw],
            dlam: vec![0.0; m],
            dzl: vec![0.0; nw],
            dzu: vec![0.0; nw],
            grad_phi: vec![0.0; nw],
            c_soc: vec![0.0; m],
            delta_w_last: 0.0,
            delta_w: 0.0,
            delta_c: 0.0,
            delta_c_sticky: needs_delta_c,
            delta_c_structural: needs_delta_c,
            factorized_once: false,
            moved_without_derivatives: false,
            dual_cache: None,
            jtl: vec![0.0; nw],
            jtl_ok: false,
            any_fixed: lay.fixed.iter().any(|&f| f),
            kkt_norm: None,
            free_mode: true,
            mu_max: 1e5,
            kkt_refs: [0.0; 4],
            n_refs: 0,
            next_ref: 0,
            filter: Filter::with_capacity(64),
            theta_max: 0.0,
            theta_min: 0.0,
            tiny_steps: 0,
        }
    }

    fn time_up(&self) -> bool {
        self.settings.start_time.elapsed().as_secs_f64() > self.settings.options.max_wall_time
    }

    // ----- evaluations -------------------------------------------------------------------

    fn timed<T>(stats: &mut Statistics, f: impl FnOnce(&mut Statistics) -> T) -> T {
        let t = Instant::now();
        let r = f(stats);
        stats.eval_seconds += t.elapsed().as_secs_f64();
        r
    }

    /// Objective and constraints at `w`, into `g`; returns `f` (`None` on evaluation failure).
    fn eval_fg<P: Problem + ?Sized>(
        p: &mut P,
        stats: &mut Statistics,
        w: &[f64],
        n: usize,
        g: &mut [f64],
    ) -> Option<f64> {
        Self::timed(stats, |stats| {
            stats.objective_evals += 1;
            stats.constraint_evals += 1;
            let f = p.objective(&w[..n]).ok()?;
            p.constraints(&w[..n], g).ok()?;
            (f.is_finite() && g.iter().all(|v| v.is_finite())).then_some(f)
        })
    }

    /// Gradient and Jacobian at the current iterate (after `f`, `g` are known).
    fn eval_derivatives<P: Problem + ?Sized>(&mut self, p: &mut P) -> bool {
        let n = self.lay.n;
        let (w, grad, jac, stats) = (&self.w, &mut self.grad, &mut self.jac, &mut *self.stats);
        Self::timed(stats, |stats| {
            stats.gradient_evals += 1;
            stats.jacobian_evals += 1;
            p.gradient(&w[..n], grad).is_ok()
                && p.jacobian_values(&w[..n], jac).is_ok()
                && grad.iter().chain(jac.iter()).all(|v| v.is_finite())
        })
    }

    fn eval_hessian<P: Problem + ?Sized>(&mut self, p: &mut P) -> bool {
        let n = self.lay.n;
        let (w, lam, hess, stats) = (&self.w, &self.lam, &mut self.hess, &mut *self.stats);
        Self::timed(stats, |stats| {
            stats.hessian_evals += 1;
            p.hessian_values(&w[..n], 1.0, lam, hess).is_ok() && hess.iter().all(|v| v.is_finite())
        })
    }

    // ----- measures ----------------------------------------------------------------------

    fn theta(c: &[f64]) -> f64 {
        c.iter().map(|v| v.abs()).sum()
    }

    /// The iterate or its multipliers changed: drop what was computed from them.
    fn invalidate_duals(&mut self) {
        self.dual_cache = None;
        self.jtl_ok = false;
    }

    /// Fill [`Core::jtl`] if stale.
    fn ensure_jtl(&mut self) {
        if self.jtl_ok {
            return;
        }
        let lay = self.lay;
        let (jtl, lam) = (&mut self.jtl, &self.lam);
        jtl.fill(0.0);
        for ((&r, &c), &v) in lay.jac_rows.iter().zip(&lay.jac_cols).zip(&self.jac) {
            jtl[c] += v * lam[r];
        }
        if self.any_fixed {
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

    /// `∇f + Ãᵀλ − z_L + z_U` into `out` (fixed variables zeroed).
    fn lagrangian_gradient(&mut self, out: &mut [f64]) {
        self.ensure_jtl();
        let lay = self.lay;
        out[..lay.n].copy_from_slice(&self.grad);
        out[lay.n..].fill(0.0);
        for i in 0..self.nw {
            out[i] += self.jtl[i] + self.zu[i] - self.zl[i];
        }
        if self.any_fixed {
            for i in 0..lay.n {
                if lay.fixed[i] {
                    out[i] = 0.0;
                }
            }
        }
    }

    /// Dual infeasibility, constraint violation and complementarity (max norms) at `mu`.
    fn errors(&mut self, mu: f64) -> (f64, f64, f64) {
        // The dual infeasibility is the costly part; it is asked for several times per iterate.
        let dual = match self.dual_cache {
            Some(d) => d,
            None => {
                let mut lg = std::mem::take(&mut self.res);
                self.lagrangian_gradient(&mut lg[..self.nw]);
                let d = max_abs(&lg[..self.nw]);
                self.res = lg;
                self.dual_cache = Some(d);
                d
            }
        };
        let primal = max_abs(&self.cres);
        let b = &self.bounds;
        let mut compl = 0.0f64;
        for i in 0..self.nw {
            if b.has_lower[i] {
                compl = compl.max(((self.w[i] - b.lower[i]) * self.zl[i] - mu).abs());
            }
            if b.has_upper[i] {
                compl = compl.max(((b.upper[i] - self.w[i]) * self.zu[i] - mu).abs());
            }
        }
        (dual, primal, compl)
    }

    /// IPOPT's scaled optimality error `E_μ`.
    fn optimality_error(&mut self, mu: f64) -> f64 {
        let (dual, primal, compl) = self.errors(mu);
        let (sd, sc) = self.error_scales();
        (dual / sd).max(primal).max(compl / sc)
    }

    fn error_scales(&self) -> (f64, f64) {
        let nb = (0..self.nw).filter(|&i| self.bounds.has_lower[i]).count()
            + (0..self.nw).filter(|&i| self.bounds.has_upper[i]).count();
        let zsum: f64 = self.zl.iter().chain(&self.zu).map(|v| v.abs()).sum();
        let lsum: f64 = self.lam.iter().map(|v| v.abs()).sum();
        let sd = ((lsum + zsum) / ((self.lay.m + nb).max(1) as f64)).max(S_MAX) / S_MAX;
        let sc = (zsum / (nb.max(1) as f64)).max(S_MAX) / S_MAX;
        (sd, sc)
    }

    // ----- initialization ----------------------------------------------------------------

    /// Moves `v` into the interior of `[l, u]` as IPOPT's `bound_push`/`bound_frac` do.
    fn push_into(v: f64, l: f64, u: f64, hl: bool, hu: bool, push: f64, frac: f64) -> f64 {
        let mut v = v;
        if hl && hu {
            let pl = (push * l.abs().max(1.0)).min(frac * (u - l));
            let pu = (push * u.abs().max(1.0)).min(frac * (u - l));
            v = v.max(l + pl).min(u - pu);
            if !(v > l && v < u) {
                v = 0.5 * (l + u);
            }
        } else if hl {
            v = v.max(l + push * l.abs().max(1.0));
        } else if hu {
            v = v.min(u - push * u.abs().max(1.0));
        }
        v
    }

    fn initialize<P: Problem + ?Sized>(&mut self, p: &mut P, start: &Start) -> Result<(), Status> {
        let lay = self.lay;
        let n = lay.n;
        let o = self.settings.options;
        let b = &self.bounds;
        for i in 0..n {
            self.w[i] = if lay.fixed[i] {
                lay.x_lower[i]
            } else {
                let v = if start.x[i].is_finite() { start.x[i] } else { 0.0 };
                Self::push_into(
                    v,
                    b.lower[i],
                    b.upper[i],
                    b.has_lower[i],
                    b.has_upper[i],
                    start.bound_push,
                    o.bound_frac.min(start.bound_push.max(1e-12)),
                )
            };
        }
        // Slacks start from g(x) unless given.
        if Self::eval_fg(p, self.stats, &self.w, n, &mut self.g_t).is_none() {
            return Err(Status::NumericalFailure);
        }
        for (k, &j) in lay.ineq.iter().enumerate() {
            let i = n + k;
            let v = start.s.map_or(self.g_t[j], |s| s[k]);
            self.w[i] = Self::push_into(
                v,
                b.lower[i],
                b.upper[i],
                b.has_lower[i],
                b.has_upper[i],
                start.bound_push,
                o.bound_frac.min(start.bound_push.max(1e-12)),
            );
        }
        self.mu = start.mu.unwrap_or(o.mu_init).max(o.mu_min);
        self.tau = TAU_MIN.max(1.0 - self.mu);
        for i in 0..self.nw {
            let (hl, hu) = (self.bounds.has_lower[i], self.bounds.has_upper[i]);
            // Warm-started multipliers keep their values but stay strictly positive.
            let floor = self.mu * 1e-3;
            self.zl[i] = if hl {
                start.z_lower.map_or(1.0, |z| z[i].max(floor))
            } else {
                0.0
            };
            self.zu[i] = if hu {
                start.z_upper.map_or(1.0, |z| z[i].max(floor))
            } else {
                0.0
            };
        }
        if !self.evaluate_iterate(p) {
            return Err(Status::NumericalFailure);
        }
        match start.lambda {
            Some(l) => self.lam.copy_from_slice(l),
            None => self.least_squares_multipliers(),
        }
        self.invalidate_duals();
        self.mu_max = MU_MAX
            .min(MU_MAX_FACTOR * self.average_complementarity().unwrap_or(1.0))
            .max(self.mu);
        let theta0 = Self::theta(&self.cres);
        self.theta_max = 1e4 * theta0.max(1.0);
        self.theta_min = 1e-4 * theta0.max(1.0);
        Ok(())
    }

    /// Evaluates `f`, `g`, `c̃`, `∇f` and the Jacobian at `w`.
    fn evaluate_iterate<P: Problem + ?Sized>(&mut self, p: &mut P) -> bool {
        let n = self.lay.n;
        match Self::eval_fg(p, self.stats, &self.w, n, &mut self.g) {
            Some(f) => self.f = f,
            None => return false,
        }
        self.lay.residual(&self.w, &self.g, &mut self.cres);
        self.invalidate_duals();
        self.eval_derivatives(p)
    }

    /// IPOPT's least-squares estimate of `λ` from `[I Ãᵀ; Ã 0]`, dropped if too large.
    fn least_squares_multipliers(&mut self) {
        self.invalidate_duals();
        self.lam.fill(0.0);
        if self.lay.m == 0 {
            return;
        }
        self.assemble(0.0, 0.0, true);
        let ok = match self.factorize() {
            Ok(inertia) => inertia.positive == self.nw && inertia.negative == self.lay.m,
            Err(_) => false,
        };
        if !ok {
            return;
        }
        let n = self.lay.n;
        for i in 0..self.nw {
            let gf = if i < n { self.grad[i] } else { 0.0 };
            self.rhs[i] = -(gf - self.zl[i] + self.zu[i]);
            if i < n && self.lay.fixed[i] {
                self.rhs[i] = 0.0;
            }
        }
        self.rhs[self.nw..].fill(0.0);
        if self.solve_refined().is_err() {
            return;
        }
        let big = max_abs(&self.sol[self.nw..]);
        if big.is_finite() && big <= self.settings.options.constr_mult_init_max {
            self.lam.copy_from_slice(&self.sol[self.nw..]);
        }
    }

    // ----- linear algebra ----------------------------------------------------------------

    /// Fills the KKT values: `[W + Σ + δw I, Ãᵀ; Ã, −δc I]`, or `[I, Ãᵀ; Ã, 0]` for the
    /// least-squares multipliers.
    fn assemble(&mut self, delta_w: f64, delta_c: f64, identity_block: bool) {
        let t = Instant::now();
        let lay = self.lay;
        let n = lay.n;
        let nh = self.hess.len();
        let nj = self.jac.len();
        self.kkt_norm = None;
        let v = &mut self.kkt_vals;
        if identity_block {
            v[..nh].fill(0.0);
        } else {
            v[..nh].copy_from_slice(&self.hess);
        }
        v[nh..nh + nj].copy_from_slice(&self.jac);
        if self.any_fixed {
            for k in 0..nh {
                if lay.fixed[lay.hess_rows[k]] || lay.fixed[lay.hess_cols[k]] {
                    v[k] = 0.0;
                }
            }
            for k in 0..nj {
                if lay.fixed[lay.jac_cols[k]] {
                    v[nh + k] = 0.0;
                }
            }
        }
        let ns = lay.ineq.len();
        v[nh + nj..nh + nj + ns].fill(-1.0);
        let d0 = nh + nj + ns;
        let b = &self.bounds;
        for i in 0..self.nw {
            v[d0 + i] = if (i < n && lay.fixed[i]) || identity_block {
                1.0
            } else {
                let mut s = delta_w;
                if b.has_lower[i] {
                    s += self.zl[i] / (self.w[i] - b.lower[i]);
                }
                if b.has_upper[i] {
                    s += self.zu[i] / (b.upper[i] - self.w[i]);
                }
                s
            };
        }
        v[d0 + self.nw..].fill(-delta_c);
        self.stats.assembly_seconds += t.elapsed().as_secs_f64();
    }

    fn factorize(&mut self) -> Result<crate::kkt::Inertia, LinearSolverError> {
        let t = Instant::now();
        self.stats.factorizations += 1;
        let r = self.kkt.factorize(&self.kkt_vals);
        self.stats.factor_seconds += t.elapsed().as_secs_f64();
        r
    }

    /// `res = rhs − K sol` over the assembled triplets.
    fn kkt_residual(&mut self) {
        let (res, sol) = (&mut self.res, &self.sol);
        res.copy_from_slice(&self.rhs);
        // The structure ends with the whole diagonal (see `Layout::kkt_structure`).
        let d0 = self.kkt_vals.len() - res.len();
        let (rows, cols, vals) = (&self.kkt_rows[..d0], &self.kkt_cols[..d0], &self.kkt_vals[..d0]);
        for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
            res[r] -= v * sol[c];
            if r != c {
                res[c] -= v * sol[r];
            }
        }
        for ((ri, &v), &x) in res.iter_mut().zip(&self.kkt_vals[d0..]).zip(sol.iter()) {
            *ri -= v * x;
        }
    }

    /// Solves `K sol = rhs` with iterative refinement against the assembled matrix, until the
    /// residual ratio `‖r‖ / (‖K‖‖sol‖ + ‖rhs‖)` is below IPOPT's `residual_ratio_max`.
    fn solve_refined(&mut self) -> Result<(), LinearSolverError> {
        let t = Instant::now();
        let r = self.solve_refined_inner();
        self.stats.solve_seconds += t.elapsed().as_secs_f64();
        r
    }

    fn solve_refined_inner(&mut self) -> Result<(), LinearSolverError> {
        self.sol.copy_from_slice(&self.rhs);
        self.kkt.solve(&mut self.sol)?;
        let norm_k = *self.kkt_norm.get_or_insert_with(|| max_abs(&self.kkt_vals));
        let norm_b = max_abs(&self.rhs);
        let mut last = f64::INFINITY;
        for step in 0..=MAX_REFINEMENT {
            self.kkt_residual();
            let r = max_abs(&self.res);
            let norm_x = max_abs(&self.sol);
            let ratio = r / (norm_k * norm_x + norm_b).max(f64::MIN_POSITIVE);
            if !ratio.is_finite() {
                return Err(LinearSolverError::Singular);
            }
            if ratio <= RESIDUAL_RATIO_MAX {
                return Ok(());
            }
            if step == MAX_REFINEMENT || r > 0.5 * last {
                // Refinement stalled: accept a reasonable solution, reject a bad one.
                return if ratio <= RESIDUAL_RATIO_SINGULAR {
                    Ok(())
                } else {
                    Err(LinearSolverError::Singular)
                };
            }
            last = r;
            self.cor.copy_from_slice(&self.res);
            self.kkt.solve(&mut self.cor)?;
            for (s, c) in self.sol.iter_mut().zip(&self.cor) {
                *s += c;
            }
        }
        Ok(())
    }

    /// Factorizes with IPOPT's inertia correction (Algorithm IC). `false` if no regularization
    /// gives the right inertia.
    fn factorize_with_correction(&mut self) -> bool {
        let want_pos = self.nw;
        let want_neg = self.lay.m;
        let mut delta_w = 0.0;
        // A structurally singular KKT matrix (a constraint pivoted before its variables in the
        // fill-reducing order) stays singular: once δc was needed, start with it.
        let delta_c_value = DELTA_C_BAR * self.mu.powf(KAPPA_C);
        let mut delta_c = if self.delta_c_sticky && want_neg > 0 {
            delta_c_value
        } else {
            0.0
        };
        loop {
            self.assemble(delta_w, delta_c, false);
            let r = self.factorize();
            let (good, singular) = match r {
                Ok(i) => (
                    i.positive == want_pos && i.negative == want_neg && i.zero == 0,
                    i.zero > 0,
                ),
                Err(_) => (false, true),
            };
            if good {
                self.delta_w = delta_w;
                self.delta_c = delta_c;
                if delta_w > 0.0 {
                    self.delta_w_last = delta_w;
                }
                if delta_c > 0.0 && delta_w == 0.0 {
                    self.delta_c_sticky = true;
                }
                self.factorized_once = true;
                return true;
            }
            if singular && delta_c == 0.0 && want_neg > 0 {
                if !self.factorized_once {
                    self.delta_c_structural = true;
                }
                delta_c = delta_c_value;
                continue;
            }
            if delta_w == 0.0 {
                delta_w = if self.delta_w_last == 0.0 {
                    DELTA_W_INIT
                } else {
                    DELTA_W_MIN.max(KAPPA_W_MINUS * self.delta_w_last)
                };
            } else {
                delta_w *= if self.delta_w_last == 0.0 {
                    KAPPA_W_PLUS_BAR
                } else {
                    KAPPA_W_PLUS
                };
            }
            if delta_w > DELTA_W_MAX {
                return false;
            }
        }
    }

    /// `∇φ_μ` over `w`.
    fn barrier_gradient(&mut self) {
        let n = self.lay.n;
        let b = &self.bounds;
        let mu = self.mu;
        for i in 0..self.nw {
            let mut v = if i < n { self.grad[i] } else { 0.0 };
            let (hl, hu) = (b.has_lower[i], b.has_upper[i]);
            if hl {
                v -= mu / (self.w[i] - b.lower[i]);
                if !hu {
                    v += KAPPA_D * mu;
                }
            }
            if hu {
                v += mu / (b.upper[i] - self.w[i]);
                if !hl {
                    v -= KAPPA_D * mu;
                }
            }
            if i < n && self.lay.fixed[i] {
                v = 0.0;
            }
            self.grad_phi[i] = v;
        }
    }

    /// Right-hand side `−(∇φ + Ãᵀλ; c)` for the constraint part `c`.
    fn set_rhs(&mut self, use_soc: bool) {
        self.ensure_jtl();
        let (top, bottom) = self.rhs.split_at_mut(self.nw);
        for ((r, &g), &j) in top.iter_mut().zip(&self.grad_phi).zip(&self.jtl) {
            *r = -g - j;
        }
        let c = if use_soc { &self.c_soc } else { &self.cres };
        for (r, &cj) in bottom.iter_mut().zip(c) {
            *r = -cj;
        }
    }

    /// Splits the solution into `dw`, `dλ` and recovers `dz`.
    fn unpack_direction(&mut self) {
        self.dw.copy_from_slice(&self.sol[..self.nw]);
        self.dlam.copy_from_slice(&self.sol[self.nw..]);
        let b = &self.bounds;
        let mu = self.mu;
        for i in 0..self.nw {
            self.dzl[i] = if b.has_lower[i] {
                let s = self.w[i] - b.lower[i];
                (mu - self.zl[i] * (s + self.dw[i])) / s
            } else {
                0.0
            };
            self.dzu[i] = if b.has_upper[i] {
                let s = b.upper[i] - self.w[i];
                (mu - self.zu[i] * (s - self.dw[i])) / s
            } else {
                0.0
            };
        }
    }

    /// Largest step in `(0, 1]` keeping every bound slack above `(1 − τ)` of its value.
    fn max_primal_step(&self, dw: &[f64]) -> f64 {
        let b = &self.bounds;
        let mut a = 1.0f64;
        for i in 0..self.nw {
            if b.has_lower[i] && dw[i] < 0.0 {
                a = a.min(-self.tau * (self.w[i] - b.lower[i]) / dw[i]);
            }
            if b.has_upper[i] && dw[i] > 0.0 {
                a = a.min(self.tau * (b.upper[i] - self.w[i]) / dw[i]);
            }
        }
        a
    }

    fn max_dual_step(&self) -> f64 {
        let mut a = 1.0f64;
        for i in 0..self.nw {
            if self.bounds.has_lower[i] && self.dzl[i] < 0.0 {
                a = a.min(-self.tau * self.zl[i] / self.dzl[i]);
            }
            if self.bounds.has_upper[i] && self.dzu[i] < 0.0 {
                a = a.min(-self.tau * self.zu[i] / self.dzu[i]);
            }
        }
        a
    }

    /// Mean complementarity `(w − w_L)ᵀz_L + (w_U − w)ᵀz_U` over the bounds (`None` without bounds).
    fn average_complementarity(&self) -> Option<f64> {
        let b = &self.bounds;
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..self.nw {
            if b.has_lower[i] {
                sum += (self.w[i] - b.lower[i]) * self.zl[i];
                count += 1;
            }
            if b.has_upper[i] {
                sum += (b.upper[i] - self.w[i]) * self.zu[i];
                count += 1;
            }
        }
        (count > 0).then(|| sum / count as f64)
    }

    /// Mehrotra's probing heuristic: the affine-scaling step (`μ = 0`) with the current
    /// factorization, and `μ = σ · mean complementarity` with `σ = (μ_aff / μ_mean)³`.
    fn probe_mu(&mut self) -> Option<f64> {
        let avg = self.average_complementarity()?;
        let mu = self.mu;
        self.mu = 0.0;
        self.barrier_gradient();
        self.set_rhs(false);
        let solved = self.solve_refined().is_ok();
        if solved {
            self.unpack_direction();
        }
        self.mu = mu;
        if !solved {
            return None;
        }
        let tau = self.tau;
        self.tau = 1.0;
        let a_pr = self.max_primal_step(&self.dw);
        let a_du = self.max_dual_step();
        self.tau = tau;
        let b = &self.bounds;
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..self.nw {
            if b.has_lower[i] {
                sum += (self.w[i] + a_pr * self.dw[i] - b.lower[i]) * (self.zl[i] + a_du * self.dzl[i]);
                count += 1;
            }
            if b.has_upper[i] {
                sum += (b.upper[i] - self.w[i] - a_pr * self.dw[i]) * (self.zu[i] + a_du * self.dzu[i]);
                count += 1;
            }
        }
        let mu_aff = (sum / count as f64).max(0.0);
        let sigma = (mu_aff / avg).powi(3).min(1.0);
        let new = sigma * avg;
        new.is_finite().then_some(new)
    }

    // ----- the main loop -----------------------------------------------------------------

    fn log_header(&self) {
        if self.settings.options.print_log && !self.settings.is_restoration {
            eprintln!("iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du alpha_pr  ls");
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn log_line(&mut self, iter: usize, a_du: f64, a_pr: f64, ls: usize, dnorm: f64) {
        if !self.settings.options.print_log {
            return;
        }
        let (dual, primal, _) = self.errors(0.0);
        let lg = |v: f64| {
            if v > 0.0 {
                format!("{:6.1}", v.log10())
            } else {
                "     -".into()
            }
        };
        eprintln!(
            "{:4}{} {:13.7e} {:8.2e} {:8.2e} {:5.1} {:8.2e} {} {:8.2e} {:8.2e} {:3}",
            iter,
            if self.settings.is_restoration { 'r' } else { ' ' },
            self.f / self.settings.obj_scale,
            primal,
            dual,
            self.mu.log10(),
            dnorm,
            lg(self.delta_w),
            a_du,
            a_pr,
            ls
        );
    }

    /// Whether the unscaled tolerances hold at the current iterate.
    fn unscaled_ok(&mut self) -> bool {
        let o = self.settings.options;
        self.unscaled_within(o.constr_viol_tol, o.dual_inf_tol, o.compl_inf_tol)
    }

    fn unscaled_within(&mut self, viol_tol: f64, dual_tol: f64, compl_tol: f64) -> bool {
        let (dual, _, compl) = self.errors(0.0);
        let os = self.settings.obj_scale;
        let viol = unscaled_violation(self.lay, self.settings.con_scale, &self.w, &self.g);
        viol <= viol_tol && dual / os <= dual_tol && compl / os <= compl_tol
    }

    /// The current point meets the acceptable tolerances (`e0` is its scaled error at `μ = 0`).
    fn acceptable_point(&mut self, e0: f64) -> bool {
        let o = self.settings.options;
        e0 <= o.acceptable_tol
            && self.unscaled_within(
                o.acceptable_constr_viol_tol,
                o.acceptable_dual_inf_tol,
                o.acceptable_compl_inf_tol,
            )
    }

    /// Runs the algorithm from `start`.
    pub(crate) fn run<P: Problem + ?Sized, M: Monitor<P>>(
        mut self,
        p: &mut P,
        start: &Start,
        monitor: &mut M,
        restoration: &mut dyn FnMut(&mut RestorationRequest<'_, P>) -> RestorationReply,
    ) -> RunResult {
        if let Err(s) = self.initialize(p, start) {
            return self.finish(Outcome::Status(s), 0);
        }
        let o = self.settings.options;
        self.log_header();
        let mut iter = 0usize;
        let (mut a_du, mut a_pr, mut ls) = (0.0, 0.0, 0usize);
        let mut dnorm = 0.0;
        let mut acceptable_run = 0usize;
        loop {
            // Convergence test at μ = 0 (scaled and unscaled).
            let e0 = self.optimality_error(0.0);
            self.log_line(self.settings.iteration_offset + iter, a_du, a_pr, ls, dnorm);
            if e0 <= o.tol && self.unscaled_ok() {
                return self.finish(Outcome::Status(Status::Optimal), iter);
            }
            let acceptable = !self.settings.is_restoration && self.acceptable_point(e0);
            acceptable_run = if acceptable { acceptable_run + 1 } else { 0 };
            if o.acceptable_iter > 0 && acceptable_run >= o.acceptable_iter {
                return self.finish(Outcome::Status(Status::Acceptable), iter);
            }
            if self.w.iter().any(|v| v.abs() > DIVERGING) {
                return self.finish(Outcome::Status(Status::Diverging), iter);
            }
            if self.settings.iteration_offset + iter >= o.max_iter {
                return self.finish(Outcome::Status(Status::IterationLimit), iter);
            }
            if self.time_up() {
                return self.finish(Outcome::Status(Status::TimeLimit), iter);
            }
            // Low enough for both the scaled and the unscaled complementarity tests: with `tol`
            // above `compl_inf_tol`, a floor of `tol / 10` would hold the complementarity above
            // what the termination test accepts (IPOPT's floor also uses the smaller one).
            let mu_floor = o.mu_min.max(o.tol.min(o.compl_inf_tol) / 10.0);
            let adaptive = o.mu_strategy == MuStrategy::Adaptive && !self.settings.is_restoration;
            if adaptive && self.free_mode {
                // Globalization of the free mode (IPOPT's kkt-error): the optimality error must
                // keep falling against the last few accepted iterates, else fall back to the
                // monotone strategy from the current complementarity.
                let worst_ref = self.kkt_refs[..self.n_refs].iter().fold(0.0f64, |a, &v| a.max(v));
                if self.n_refs > 0 && e0 > KAPPA_KKT * worst_ref {
                    self.free_mode = false;
                    let avg = self.average_complementarity().unwrap_or(self.mu);
                    self.mu = mu_floor.max(MONOTONE_INIT_FACTOR * avg);
                    self.tau = TAU_MIN.max(1.0 - self.mu);
                    self.filter.clear();
                } else {
                    self.kkt_refs[self.next_ref] = e0;
                    self.next_ref = (self.next_ref + 1) % self.kkt_refs.len();
                    self.n_refs = (self.n_refs + 1).min(self.kkt_refs.len());
                }
            }
            if !adaptive || !self.free_mode {
                // Monotone barrier update, possibly several times in one iteration.
                let mut forced = self.tiny_steps >= 2;
                let mut decreased = false;
                let (kappa_eps, kappa_mu, theta_mu) = (
                    o.barrier_tol_factor,
                    o.mu_linear_decrease_factor,
                    o.mu_superlinear_decrease_power,
                );
                while self.mu > mu_floor && (forced || self.optimality_error(self.mu) <= kappa_eps * self.mu)
                {
                    forced = false;
                    decreased = true;
                    self.tiny_steps = 0;
                    self.mu = mu_floor.max((kappa_mu * self.mu).min(self.mu.powf(theta_mu)));
                    self.tau = TAU_MIN.max(1.0 - self.mu);
                    self.filter.clear();
                }
                if adaptive && decreased {
                    // The barrier problem was solved: back to the free mode.
                    self.free_mode = true;
                    self.n_refs = 0;
                }
            }
            iter += 1;
            // Search direction with inertia correction.
            if !self.eval_hessian(p) {
                return self.finish(Outcome::Status(Status::NumericalFailure), iter);
            }
            let factorized = self.factorize_with_correction();
            if factorized && adaptive && self.free_mode {
                if let Some(mu) = self.probe_mu() {
                    let mu = mu.max(mu_floor).min(self.mu_max);
                    if mu != self.mu {
                        self.mu = mu;
                        self.tau = TAU_MIN.max(1.0 - mu);
                        self.filter.clear();
                    }
                }
            }
            self.barrier_gradient();
            let have_direction = factorized && {
                self.set_rhs(false);
                self.solve_refined().is_ok()
            };
            let theta = Self::theta(&self.cres);
            let phi = self.bounds.barrier(self.f, &self.w, self.mu);
            let step = if have_direction {
                self.unpack_direction();
                dnorm = max_abs(&self.dw);
                self.line_search(p, theta, phi)
            } else {
                None
            };
            match step {
                Some((alpha_pr, alpha_du, trials)) => {
                    a_pr = alpha_pr;
                    a_du = alpha_du;
                    ls = trials;
                }
                None => {
                    // No progress from a point that meets the looser tolerances: stop there
                    // (IPOPT's acceptable point) rather than restore feasibility it has.
                    if acceptable && !self.moved_without_derivatives {
                        return self.finish(Outcome::Status(Status::Acceptable), iter);
                    }
                    // Feasibility restoration.
                    if self.settings.is_restoration || self.lay.m == 0 {
                        let s = if self.settings.is_restoration {
                            Status::RestorationFailed
                        } else {
                            Status::NumericalFailure
                        };
                        return self.finish(Outcome::Status(s), iter);
                    }
                    self.filter.add(theta, phi);
                    let mut req = RestorationRequest {
                        problem: p,
                        layout: self.lay,
                        bounds: &self.bounds,
                        w: &self.w,
                        z_lower: &self.zl,
                        z_upper: &self.zu,
                        cres: &self.cres,
                        mu: self.mu,
                        theta,
                        filter: &self.filter,
                        iteration: self.settings.iteration_offset + iter,
                        stats: &mut *self.stats,
                    };
                    match restoration(&mut req) {
                        RestorationReply::Success {
                            w,
                            z_lower,
                            z_upper,
                            iterations,
                        } => {
                            iter += iterations;
                            self.w.copy_from_slice(&w);
                            for i in 0..self.nw {
                                self.zl[i] = if self.bounds.has_lower[i] { z_lower[i] } else { 0.0 };
                                self.zu[i] = if self.bounds.has_upper[i] { z_upper[i] } else { 0.0 };
                            }
                            if !self.evaluate_iterate(p) {
                                return self.finish(Outcome::Status(Status::NumericalFailure), iter);
                            }
                            self.least_squares_multipliers();
                            self.delta_w_last = 0.0;
                            a_pr = 1.0;
                            a_du = 1.0;
                            ls = 0;
                            continue;
                        }
                        RestorationReply::Failed { status, iterations } => {
                            iter += iterations;
                            return self.finish(Outcome::Status(status), iter);
                        }
                    }
                }
            }
            if self.settings.is_restoration && monitor.accept(p, &self.w, &self.g) {
                return self.finish(Outcome::Stopped, iter);
            }
        }
    }

    /// Filter line search with second-order corrections. On success the iterate has moved and
    /// been re-evaluated; returns `(α_primal, α_dual, trials)`, or `None` to call restoration.
    fn line_search<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        theta: f64,
        phi: f64,
    ) -> Option<(f64, f64, usize)> {
        let n = self.lay.n;
        let alpha_max = self.max_primal_step(&self.dw);
        let gd: f64 = self.grad_phi.iter().zip(&self.dw).map(|(a, b)| a * b).sum();
        // Tiny steps at a nearly feasible point: accept without search (IPOPT's tiny_step_tol);
        // at an infeasible one a null step means the linearization is stuck: restore instead.
        let nearly_feasible = self.cres.iter().all(|c| c.abs() <= TINY_STEP_MAX_INFEASIBILITY);
        let tiny = nearly_feasible
            && self
                .dw
                .iter()
                .zip(&self.w)
                .all(|(d, w)| d.abs() <= 10.0 * f64::EPSILON * (1.0 + w.abs()));
        let alpha_min = if gd < 0.0 {
            let a = GAMMA_THETA.min(-GAMMA_PHI * theta / gd);
            if theta <= self.theta_min {
                GAMMA_ALPHA * a.min(DELTA_SWITCH * theta.powf(S_THETA) / (-gd).powf(S_PHI))
            } else {
                GAMMA_ALPHA * a
            }
        } else {
            GAMMA_ALPHA * GAMMA_THETA
        };
        let mut alpha = alpha_max;
        let mut trials = 0usize;
        loop {
            trials += 1;
            for i in 0..self.nw {
                self.w_t[i] = self.w[i] + alpha * self.dw[i];
            }
            let accepted = if tiny {
                self.tiny_steps += 1;
                Self::eval_fg(p, self.stats, &self.w_t, n, &mut self.g_t).map(|f| (f, false))
            } else {
                self.try_point(p, alpha, theta, phi, gd)
            };
            if let Some((f_t, f_type)) = accepted {
                if !tiny {
                    self.tiny_steps = 0;
                }
                if !f_type {
                    self.filter
                        .add((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
                }
                return self.take_step(p, f_t, alpha, false);
            }
            if trials == 1 && self.lay.m > 0 && Self::theta(&self.c_t) >= theta {
                if let Some(r) = self.second_order_correction(p, alpha, theta, phi, gd) {
                    return Some(r);
                }
            }
            alpha *= 0.5;
            if alpha < alpha_min || trials > 60 {
                return None;
            }
        }
    }

    /// Evaluates the trial point `w_t` and applies the filter acceptance tests. Returns the
    /// objective and whether the step is of f-type, if accepted.
    fn try_point<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        alpha: f64,
        theta: f64,
        phi: f64,
        gd: f64,
    ) -> Option<(f64, bool)> {
        let n = self.lay.n;
        let f_t = match Self::eval_fg(p, self.stats, &self.w_t, n, &mut self.g_t) {
            Some(f) => f,
            None => {
                self.c_t.fill(f64::INFINITY);
                return None;
            }
        };
        self.lay.residual(&self.w_t, &self.g_t, &mut self.c_t);
        let theta_t = Self::theta(&self.c_t);
        let phi_t = self.bounds.barrier(f_t, &self.w_t, self.mu);
        self.acceptable(alpha, theta, phi, gd, theta_t, phi_t)
            .map(|ft| (f_t, ft))
    }

    /// The filter acceptance test; `Some(f_type)` if accepted.
    fn acceptable(
        &self,
        alpha: f64,
        theta: f64,
        phi: f64,
        gd: f64,
        theta_t: f64,
        phi_t: f64,
    ) -> Option<bool> {
        if !phi_t.is_finite() || theta_t > self.theta_max || self.filter.rejects(theta_t, phi_t) {
            return None;
        }
        let switching = gd < 0.0 && alpha * (-gd).powf(S_PHI) > DELTA_SWITCH * theta.powf(S_THETA);
        if theta <= self.theta_min && switching {
            // Armijo on the barrier function; relative slack for round-off as IPOPT does.
            let slack = 10.0 * f64::EPSILON * phi.abs();
            return (phi_t - phi - slack <= ETA_PHI * alpha * gd).then_some(true);
        }
        let slack = 10.0 * f64::EPSILON * phi.abs();
        (theta_t <= (1.0 - GAMMA_THETA) * theta || phi_t - phi - slack <= -GAMMA_PHI * theta).then_some(false)
    }

    fn second_order_correction<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        alpha: f64,
        theta: f64,
        phi: f64,
        gd: f64,
    ) -> Option<(f64, f64, usize)> {
        let n = self.lay.n;
        for j in 0..self.lay.m {
            self.c_soc[j] = alpha * self.cres[j] + self.c_t[j];
        }
        let mut theta_old = Self::theta(&self.c_t);
        for k in 0..MAX_SOC {
            self.set_rhs(true);
            if self.solve_refined().is_err() {
                return None;
            }
            let dw_soc: &[f64] = &self.sol[..self.nw];
            let a_soc = self.max_primal_step(dw_soc);
            for i in 0..self.nw {
                self.w_t[i] = self.w[i] + a_soc * self.sol[i];
            }
            let f_t = Self::eval_fg(p, self.stats, &self.w_t, n, &mut self.g_t)?;
            self.lay.residual(&self.w_t, &self.g_t, &mut self.c_t);
            let theta_t = Self::theta(&self.c_t);
            let phi_t = self.bounds.barrier(f_t, &self.w_t, self.mu);
            if let Some(f_type) = self.acceptable(alpha, theta, phi, gd, theta_t, phi_t) {
                if !f_type {
                    self.filter
                        .add((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
                }
                self.unpack_direction();
                return self.take_step(p, f_t, a_soc, true).map(|(a, b, _)| (a, b, k + 2));
            }
            if theta_t > KAPPA_SOC * theta_old {
                return None;
            }
            theta_old = theta_t;
            for j in 0..self.lay.m {
                self.c_soc[j] = a_soc * self.c_soc[j] + self.c_t[j];
            }
        }
        None
    }

    /// Moves to `w_t` (already evaluated: `f_t`, `g_t`), updates the multipliers with the
    /// κ_Σ safeguard and evaluates derivatives there.
    fn take_step<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        f_t: f64,
        alpha: f64,
        _soc: bool,
    ) -> Option<(f64, f64, usize)> {
        let alpha_du = self.max_dual_step();
        self.moved_without_derivatives = false;
        std::mem::swap(&mut self.w, &mut self.w_t);
        std::mem::swap(&mut self.g, &mut self.g_t);
        self.f = f_t;
        for j in 0..self.lay.m {
            self.lam[j] += alpha * self.dlam[j];
        }
        let b = &self.bounds;
        let mu = self.mu;
        for i in 0..self.nw {
            if b.has_lower[i] {
                let s = self.w[i] - b.lower[i];
                let z = self.zl[i] + alpha_du * self.dzl[i];
                self.zl[i] = z.min(KAPPA_SIGMA * mu / s).max(mu / (KAPPA_SIGMA * s));
            }
            if b.has_upper[i] {
                let s = b.upper[i] - self.w[i];
                let z = self.zu[i] + alpha_du * self.dzu[i];
                self.zu[i] = z.min(KAPPA_SIGMA * mu / s).max(mu / (KAPPA_SIGMA * s));
            }
        }
        self.lay.residual(&self.w, &self.g, &mut self.cres);
        self.invalidate_duals();
        if !self.eval_derivatives(p) {
            self.moved_without_derivatives = true;
            return None;
        }
        Some((alpha, alpha_du, 1))
    }

    fn finish(mut self, outcome: Outcome, iterations: usize) -> RunResult {
        let (dual, _, compl) = self.errors(0.0);
        let os = self.settings.obj_scale;
        self.stats.dual_infeasibility = dual / os;
        self.stats.complementarity = compl / os;
        self.stats.final_mu = self.mu;
        RunResult {
            outcome,
            w: self.w,
            lambda: self.lam,
            z_lower: self.zl,
            z_upper: self.zu,
            iterations,
            needs_delta_c: self.delta_c_structural,
        }
    }
}

/// Largest absolute value of `v` (0 when empty; NaN entries are skipped, as by `f64::max`).
#[inline]
pub(crate) fn max_abs(v: &[f64]) -> f64 {
    // Four running maxima: with one, every comparison waits for the previous one.
    let mut m = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for (mi, &x) in m.iter_mut().zip(c) {
            if x.abs() > *mi {
                *mi = x.abs();
            }
        }
    }
    for &x in tail {
        if x.abs() > m[0] {
            m[0] = x.abs();
        }
    }
    m.into_iter().fold(0.0, |a, x| if x > a { x } else { a })
}

/// Unscaled constraint violation (max norm, bounds included) of the original problem at `x`
/// with the scaled constraint values `g`.
pub(crate) fn unscaled_violation(lay: &Layout, con_scale: &[f64], x: &[f64], g: &[f64]) -> f64 {
    let mut v = 0.0f64;
    for i in 0..lay.n {
        v = v.max(lay.x_lower[i] - x[i]).max(x[i] - lay.x_upper[i]);
    }
    for j in 0..lay.m {
        let s = con_scale.get(j).copied().unwrap_or(1.0);
        v = v
            .max((lay.g_lower[j] - g[j]) / s)
            .max((g[j] - lay.g_upper[j]) / s);
    }
    v.max(0.0)
}

/// What the core hands the restoration phase.
pub(crate) struct RestorationRequest<'r, P: ?Sized> {
    pub problem: &'r mut P,
    pub layout: &'r Layout,
    pub bounds: &'r Bounds,
    pub w: &'r [f64],
    pub z_lower: &'r [f64],
    pub z_upper: &'r [f64],
    pub cres: &'r [f64],
    pub mu: f64,
    pub theta: f64,
    pub filter: &'r Filter,
    pub iteration: usize,
    pub stats: &'r mut Statistics,
}

/// What the restoration phase returns.
pub(crate) enum RestorationReply {
    Success {
        w: Vec<f64>,
        z_lower: Vec<f64>,
        z_upper: Vec<f64>,
        iterations: usize,
    },
    Failed {
        status: Status,
        iterations: usize,
    },
}

#[cfg(test)]
mod tests {
    use super::max_abs;

    #[test]
    fn max_abs_is_the_largest_magnitude() {
        assert_eq!(max_abs(&[]), 0.0);
        for len in 1..12 {
            for at in 0..len {
                let mut v: Vec<f64> = (0..len).map(|i| (i as f64 - 3.5) * 0.1).collect();
                v[at] = -7.0;
                assert_eq!(max_abs(&v), 7.0, "len {len}, at {at}");
                v[(at + 1) % len] = f64::NAN;
                let expect = if len == 1 { 0.0 } else { 7.0 };
                assert_eq!(max_abs(&v), expect, "NaN skipped: len {len}, at {at}");
            }
        }
    }
}
