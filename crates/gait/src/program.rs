//! The gait program for one shape (model and transcription) as an [`nlp::Problem`]:
//! [`GaitProblem`], its evaluation caches and its callbacks.
//!
//! The objective is `(N − 1) E / (m g d)`, the cost of transport scaled by the number of
//! intervals. Every nonlinear function of the program is a weighted sum of the per-point outputs
//! (optionally times `T`) plus a linear part (the rows). One derivative pass per point gives
//! every output's value, gradient and Hessian block when the Jacobian is evaluated; the Hessian
//! of the Lagrangian is then only the multiplier-weighted sum of the cached blocks (the solver
//! always asks for the Jacobian at a point before the Hessian there). The `T ×` factor
//! contributes the cross terms `∂²/∂T∂z`, which are gradients of the outputs.

use nlp::{EvalError, EvalResult, Problem, WarmStart};
use num_dual::{Dual2SVec64, DualSVec64};

use crate::hd::{self, NT};
use crate::layout::{Layout, NJ};
use crate::point::{derivative_pass_used, objective_of, out, point_outputs, Ctx, PointVars};
use crate::rows::{build_rows, variable_bounds, Rows};
use crate::start;
use crate::structure::{JacTerm, Structure};
use crate::warm;
use crate::{GaitError, GaitSpec, GaitTargets, Model, ModelParams, SolvedGait, Transcription};

/// Adds `value(e)` into slot `slot(e)` of `values` for each entry of `list`, except that the
/// first `n_first` entries (each the first to write its slot, see `Structure::jac_first` and
/// `Structure::hess_first`) set their slot to `start(slot) + value(e)`: the sums of adding every
/// entry to slots holding `start`, in the same order, without setting the slots first.
#[inline(always)]
fn scatter<T>(
    values: &mut [f64],
    list: &[T],
    n_first: usize,
    slot: impl Fn(&T) -> usize,
    start: impl Fn(usize) -> f64,
    value: impl Fn(&T) -> f64,
) {
    let (first, rest) = list.split_at(n_first);
    for e in first {
        let s = slot(e);
        values[s] = start(s) + value(e);
    }
    for e in rest {
        values[slot(e)] += value(e);
    }
}

/// The gait program for one shape (model and transcription); the gait (parameters and targets)
/// can be changed between solves without changing the structure.
#[derive(Debug, Clone)]
pub struct GaitProblem {
    pub(crate) lay: Layout,
    pub(crate) ctx: Ctx,
    pub(crate) rows: Rows,
    pub(crate) st: Structure,
    /// A hash of the dimensions and structures ([`Problem::structure_id`]); they never change.
    structure_id: u64,
    /// The start point (`initial_point`); the standard guess of the gait unless set otherwise.
    pub(crate) start: Vec<f64>,
    /// `start` is not yet the standard guess of the current gait (a solve that sets its own
    /// start, or a warm one, need not build it): [`GaitProblem::ensure_start`] builds it.
    start_stale: bool,
    /// The Jacobian's constant part (the linear entries; zero elsewhere), the starting values
    /// of every Jacobian evaluation.
    jac_base: Vec<f64>,
    // Caches keyed on the point they were computed at.
    val_x: Vec<f64>,
    val_ok: bool,
    vals: Vec<[f64; out::COUNT]>,
    /// The current outputs are `jac_vals` at `jac_x` (those of the last derivative pass), not
    /// `vals`: read through [`GaitProblem::current_vals`], so they need no copy.
    vals_in_jac: bool,
    jac_x: Vec<f64>,
    /// Outputs at `jac_x` (kept apart from `vals`, which the line search overwrites at trial
    /// points while the Jacobian at the iterate stays valid).
    jac_vals: Vec<[f64; out::COUNT]>,
    jac_ok: bool,
    grads: Vec<[[f64; NJ]; out::COUNT]>,
    /// Packed Hessian blocks of every output of every point (from the derivative pass).
    hess: Vec<[[f64; NT]; out::COUNT]>,
    /// Per point and output, the weight of the output's Hessian block in the Hessian of the
    /// Lagrangian: `Σ λ_row coef (T if times_t)` over the terms of the output.
    hess_weights: Vec<[f64; out::COUNT]>,
    /// Per point and output, the weight of the output's gradient in the `(T, z)` cross terms:
    /// `Σ λ_row coef` over the terms of the output that are multiplied by `T`.
    tcross_weights: Vec<[f64; out::COUNT]>,
}

/// A hash of `n`, `m` and the structures' positions (FNV-1a over their words), so that
/// programs of different structures practically never share an id.
fn structure_hash(n: usize, m: usize, st: &Structure) -> u64 {
    let (jac, hess) = (&st.jac_positions, &st.hess_positions);
    let words = [n, m, jac.len(), hess.len()]
        .into_iter()
        .chain(jac.iter().chain(hess).flat_map(|&(r, c)| [r, c]));
    words.fold(0xcbf2_9ce4_8422_2325, |h, w| {
        (h ^ w as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl GaitProblem {
    /// A program for `spec` (validated), for direct use with an [`nlp::Solver`] or the
    /// derivative checker.
    pub fn new(spec: &GaitSpec) -> Result<Self, GaitError> {
        spec.validate()?;
        Ok(Self::new_unchecked(
            spec.model,
            &spec.transcription,
            &spec.params,
            &spec.targets,
        ))
    }

    /// A warm start from `from`, mapped into this program's layout (see
    /// [`crate::GaitSolver::solve_warm`] for what may differ).
    pub fn warm_start_from(&self, from: &SolvedGait) -> Result<WarmStart, GaitError> {
        warm::map(&self.lay, &self.ctx, &self.rows, from)
    }

    /// The program for `model` under `transcription`, set to the gait `params`, `targets`.
    /// Inputs must have been validated.
    pub(crate) fn new_unchecked(
        model: Model,
        transcription: &Transcription,
        params: &ModelParams,
        targets: &GaitTargets,
    ) -> Self {
        let mut me = Self::new_without_start(model, transcription, params, targets);
        me.ensure_start();
        me
    }

    /// [`GaitProblem::new_unchecked`] without building the start (for a solver that sets the
    /// gait before every solve).
    pub(crate) fn new_without_start(
        model: Model,
        transcription: &Transcription,
        params: &ModelParams,
        targets: &GaitTargets,
    ) -> Self {
        let lay = Layout::new(model, transcription);
        let ctx = Ctx {
            params: *params,
            targets: *targets,
            objective: transcription.objective,
            epsilon: transcription.smoothing_epsilon,
        };
        let mut rows = Rows::default();
        build_rows(&lay, &ctx, &mut rows);
        let st = Structure::new(&lay, &rows);
        let structure_id = structure_hash(lay.n, rows.lower.len(), &st);
        let pts = lay.points;
        let n = lay.n;
        let mut me = Self {
            lay,
            ctx,
            rows,
            st,
            structure_id,
            start: vec![0.0; n],
            start_stale: true,
            jac_base: Vec::new(),
            val_x: vec![0.0; n],
            val_ok: false,
            vals_in_jac: false,
            vals: vec![[0.0; out::COUNT]; pts],
            jac_x: vec![0.0; n],
            jac_vals: vec![[0.0; out::COUNT]; pts],
            jac_ok: false,
            grads: vec![[[0.0; NJ]; out::COUNT]; pts],
            hess: vec![[[0.0; NT]; out::COUNT]; pts],
            hess_weights: vec![[0.0; out::COUNT]; pts],
            tcross_weights: vec![[0.0; out::COUNT]; pts],
        };
        me.set_jac_base();
        me
    }

    /// Switch to another gait of the same shape (same structure, new values).
    pub(crate) fn set_gait(&mut self, params: &ModelParams, targets: &GaitTargets) {
        self.set_gait_without_start(params, targets);
        self.ensure_start();
    }

    /// [`GaitProblem::set_gait`] without building the standard guess (built when the start is
    /// next read through [`GaitProblem::ensure_start`] or `initial_point`, or replaced by
    /// [`GaitProblem::set_start`]).
    pub(crate) fn set_gait_without_start(&mut self, params: &ModelParams, targets: &GaitTargets) {
        self.ctx.params = *params;
        self.ctx.targets = *targets;
        build_rows(&self.lay, &self.ctx, &mut self.rows);
        self.st.copy_coefs(&self.rows);
        self.set_jac_base();
        self.start_stale = true;
        self.val_ok = false;
        self.jac_ok = false;
    }

    /// Makes `start` the standard guess of the current gait if it is stale.
    pub(crate) fn ensure_start(&mut self) {
        if self.start_stale {
            self.start = start::cold(&self.lay, &self.ctx);
            self.start_stale = false;
        }
    }

    /// Sets the start point (of the program's length).
    pub(crate) fn set_start(&mut self, x: &[f64]) {
        self.start.copy_from_slice(x);
        self.start_stale = false;
    }

    /// The Jacobian's linear entries, from the rows.
    fn set_jac_base(&mut self) {
        self.jac_base.clear();
        self.jac_base.resize(self.st.jac_positions.len(), 0.0);
        for &(slot, i) in &self.st.jac_lin {
            self.jac_base[slot] += self.rows.lin[i].coef;
        }
    }

    /// The outputs at the point of the last successful [`GaitProblem::ensure_values`] (every
    /// reader calls it first).
    fn current_vals(&self) -> &[[f64; out::COUNT]] {
        if self.vals_in_jac {
            &self.jac_vals
        } else {
            &self.vals
        }
    }

    /// Point outputs at `x` (cached).
    fn ensure_values(&mut self, x: &[f64]) -> EvalResult {
        // (Points compare as `f64`s, ±0 alike, as the caches always have.)
        if self.jac_ok && self.jac_x == x {
            // The derivative pass already has the values.
            self.vals_in_jac = true;
            return Ok(());
        }
        self.vals_in_jac = false;
        // (The value pass is deterministic: values kept at `x` are those it would give.)
        if self.val_ok && self.val_x == x {
            return Ok(());
        }
        for p in 0..self.lay.points {
            let xp = self.lay.point(x, p);
            let v: PointVars<f64> = PointVars::of(&self.lay, xp, |x, _| x);
            let o = point_outputs(&self.ctx, &v);
            if o.iter().any(|v| !v.is_finite()) {
                self.val_ok = false;
                return Err(EvalError::new("a point's model outputs are not finite"));
            }
            self.vals[p] = o;
        }
        self.val_x.copy_from_slice(x);
        self.val_ok = true;
        Ok(())
    }

    /// Point outputs and gradients at `x` (cached).
    fn ensure_jacobian(&mut self, x: &[f64]) -> EvalResult {
        if self.jac_ok && self.jac_x == x {
            return Ok(());
        }
        let last = self.lay.points - 1;
        for p in 0..self.lay.points {
            let xp = self.lay.point(x, p);
            let (vals, grads, hess) = (&mut self.jac_vals[p], &mut self.grads[p], &mut self.hess[p]);
            derivative_pass_used(&self.lay, &self.ctx, xp, p == 0 || p == last, vals, grads, hess);
            if !nlp::all_finite(vals) || !nlp::all_finite(grads.as_flattened()) {
                self.jac_ok = false;
                self.val_ok = false;
                return Err(EvalError::new("a point's derivatives are not finite"));
            }
        }
        self.jac_x.copy_from_slice(x);
        self.jac_ok = true;
        self.vals_in_jac = true;
        Ok(())
    }

    /// Constraint values from the cached outputs.
    fn fill_constraints(&self, x: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        let t = x[self.lay.idx_t];
        for e in &self.rows.lin {
            g[e.row] += e.coef * x[e.var];
        }
        // (Each row's terms are all in one list, in the rows' order: see `Structure::val_terms_t`.)
        let vals = self.current_vals().as_flattened();
        for e in &self.st.val_terms {
            g[e.row as usize] += vals[e.src as usize] * e.coef;
        }
        for e in &self.st.val_terms_t {
            g[e.row as usize] += vals[e.src as usize] * e.coef * t;
        }
    }

    /// Largest violation of any bound (variables and constraints) at `x`, whose constraint
    /// values are `g` (infinite if either has the wrong length).
    pub(crate) fn max_violation(&self, x: &[f64], g: &[f64]) -> f64 {
        let (n, m) = (self.num_variables(), self.num_constraints());
        if x.len() != n || g.len() != m {
            return f64::INFINITY;
        }
        let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
        self.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
        let mut worst = 0.0f64;
        for i in 0..n {
            worst = worst.max(xl[i] - x[i]).max(x[i] - xu[i]);
        }
        for i in 0..m {
            worst = worst.max(gl[i] - g[i]).max(g[i] - gu[i]);
        }
        worst
    }

    /// Indices of the ankle-torque variables (empty for the ASLIP).
    pub fn torque_variables(&self) -> Vec<usize> {
        match self.lay.tau {
            Some(t) => (0..self.lay.points).map(|p| self.lay.var(p, t)).collect(),
            None => Vec::new(),
        }
    }

    /// Cost of transport `E / (m g d)` of a point `x` of this program.
    pub fn cost_of_transport(&self, x: &[f64]) -> f64 {
        let p = &self.ctx.params;
        x[self.lay.idx_e] / (p.mass * p.gravity * x[self.lay.idx_d])
    }

    /// The outputs of every point at `x` (for reports).
    pub(crate) fn outputs_at(&mut self, x: &[f64]) -> EvalResult<Vec<[f64; out::COUNT]>> {
        self.ensure_values(x)?;
        Ok(self.current_vals().to_vec())
    }
}

impl Problem for GaitProblem {
    fn num_variables(&self) -> usize {
        self.lay.n
    }

    fn num_constraints(&self) -> usize {
        self.rows.lower.len()
    }

    fn bounds(&self, x_lower: &mut [f64], x_upper: &mut [f64], g_lower: &mut [f64], g_upper: &mut [f64]) {
        variable_bounds(&self.lay, &self.ctx, x_lower, x_upper);
        g_lower.copy_from_slice(&self.rows.lower);
        g_upper.copy_from_slice(&self.rows.upper);
    }

    fn initial_point(&self, x: &mut [f64]) {
        if self.start_stale {
            x.copy_from_slice(&start::cold(&self.lay, &self.ctx));
        } else {
            x.copy_from_slice(&self.start);
        }
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.st.jac_positions.clone()
    }

    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.st.hess_positions.clone()
    }

    fn structure_id(&self) -> Option<u64> {
        Some(self.structure_id)
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        let (e, d) = (x[self.lay.idx_e], x[self.lay.idx_d]);
        if d <= 0.0 || !e.is_finite() || !d.is_finite() {
            return Err(EvalError::new(
                "the distance is not positive or the energy is not finite",
            ));
        }
        Ok(objective_of(&self.ctx.params, self.lay.objective_scale(), e, d))
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        let (e, d) = (x[self.lay.idx_e], x[self.lay.idx_d]);
        if d <= 0.0 || !e.is_finite() || !d.is_finite() {
            return Err(EvalError::new(
                "the distance is not positive or the energy is not finite",
            ));
        }
        let ed = DualSVec64::<2>::from_re(e).derivative(0);
        let dd = DualSVec64::<2>::from_re(d).derivative(1);
        let f = objective_of(&self.ctx.params, self.lay.objective_scale(), ed, dd);
        grad.fill(0.0);
        if let Some(g) = &f.eps.0 {
            grad[self.lay.idx_e] = g[0];
            grad[self.lay.idx_d] = g[1];
        }
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.ensure_values(x)?;
        self.fill_constraints(x, g);
        Ok(())
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        self.ensure_jacobian(x)?;
        // `base + Σ terms`, summed as after a copy of `base`, but each slot's first term starts
        // from `base` itself (see `Structure::jac_first`): no copy of the whole constant part.
        let base = &self.jac_base;
        for &s in &self.st.jac_base_only {
            values[s] = base[s];
        }
        let t = x[self.lay.idx_t];
        let grads = self.grads.as_flattened().as_flattened();
        let [n_grad, n_grad_t, n_tcol] = self.st.jac_first;
        let slot = |e: &JacTerm| e.slot as usize;
        let from_base = |s: usize| base[s];
        scatter(values, &self.st.jac_grad, n_grad, slot, from_base, |e| {
            e.coef * grads[e.src as usize]
        });
        scatter(values, &self.st.jac_grad_t, n_grad_t, slot, from_base, |e| {
            e.coef * t * grads[e.src as usize]
        });
        let vals = self.jac_vals.as_flattened();
        scatter(values, &self.st.jac_tcol, n_tcol, slot, from_base, |e| {
            e.coef * vals[e.src as usize]
        });
        Ok(())
    }

    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        self.ensure_jacobian(x)?;
        // Each slot's first entry sets it (`0.0 +` as into a zeroed slot; see
        // `Structure::hess_first`), the others add: no zeroing of `values` first.
        let t = x[self.lay.idx_t];
        for (hw, tw) in self.hess_weights.iter_mut().zip(self.tcross_weights.iter_mut()) {
            *hw = [0.0; out::COUNT];
            *tw = [0.0; out::COUNT];
        }
        // (Each output's terms are all in one list, in the rows' order.)
        let (hw, tw) = (
            self.hess_weights.as_flattened_mut(),
            self.tcross_weights.as_flattened_mut(),
        );
        for e in &self.st.val_terms {
            hw[e.src as usize] += lambda[e.row as usize] * e.coef;
        }
        for e in &self.st.val_terms_t {
            let w = lambda[e.row as usize] * e.coef;
            hw[e.src as usize] += w * t;
            tw[e.src as usize] += w;
        }
        // Only the triangle of the nonlinear variables can be nonzero.
        let nt = hd::packed(self.lay.nonlinear.len(), 0);
        for p in 0..self.lay.points {
            let (hw, hess) = (&self.hess_weights[p], &self.hess[p]);
            let mut h = [0.0; NT];
            for &j in &self.st.hess_outs {
                if hw[j] != 0.0 {
                    for (hk, bk) in h[..nt].iter_mut().zip(&hess[j][..nt]) {
                        *hk += hw[j] * bk;
                    }
                }
            }
            let [n_block, n_tcross] = self.st.hess_first[p];
            scatter(
                values,
                &self.st.hess_block[p],
                n_block,
                |e| e.0,
                |_| 0.0,
                |e| h[e.1],
            );
            // The (T, z) cross terms: the weighted gradient of the T-multiplied outputs.
            let (tw, grads) = (&self.tcross_weights[p], &self.grads[p]);
            let mut gt = [0.0; NJ];
            for &j in &self.st.tcross_outs {
                for (gs, gj) in gt.iter_mut().zip(&grads[j]) {
                    *gs += tw[j] * gj;
                }
            }
            scatter(
                values,
                &self.st.hess_tcross[p],
                n_tcross,
                |e| e.0,
                |_| 0.0,
                |e| gt[e.1],
            );
        }
        let (obj, n_obj) = (&self.st.hess_obj, self.st.hess_obj_first);
        let mut objective_set = false;
        if obj_factor != 0.0 {
            let (e, d) = (x[self.lay.idx_e], x[self.lay.idx_d]);
            let ed = Dual2SVec64::<2>::from_re(e).derivative(0);
            let dd = Dual2SVec64::<2>::from_re(d).derivative(1);
            let f = objective_of(&self.ctx.params, self.lay.objective_scale(), ed, dd);
            if let Some(m) = &f.v2.0 {
                scatter(
                    values,
                    obj,
                    n_obj,
                    |e| e.0,
                    |_| 0.0,
                    |e| obj_factor * m[(e.1, e.2)],
                );
                objective_set = true;
            }
        }
        if !objective_set {
            // The slots only the objective writes.
            for &(slot, ..) in &obj[..n_obj] {
                values[slot] = 0.0;
            }
        }
        if !nlp::all_finite(values) {
            return Err(EvalError::new("a Hessian value is not finite"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcg::Lcg;
    use crate::{Method, Objective};

    /// Programs share a structure id exactly when their structures are the same: the gait
    /// (parameters, targets) changes neither, the model, mesh and method change both.
    #[test]
    fn structure_ids_follow_the_structures() {
        let program = |model, knots, method, apex_height| {
            let tr = Transcription {
                knots,
                method,
                ..Transcription::default()
            };
            let targets = GaitTargets {
                apex_height,
                ..GaitTargets::default()
            };
            let params = ModelParams {
                damping: apex_height - 0.5,
                ..ModelParams::default()
            };
            GaitProblem::new_unchecked(model, &tr, &params, &targets)
        };
        let key = |p: &GaitProblem| {
            let dims = (p.num_variables(), p.num_constraints());
            (dims, p.jacobian_structure(), p.hessian_structure())
        };
        let mut programs = Vec::new();
        for model in [Model::Aslip, Model::Aaslip] {
            for knots in [9, 10, 30] {
                for method in [Method::Trapezoid, Method::HermiteSimpson] {
                    for apex in [0.9, 1.0] {
                        programs.push(program(model, knots, method, apex));
                    }
                }
            }
        }
        let mut set_later = program(Model::Aaslip, 10, Method::Trapezoid, 0.9);
        set_later.set_gait_without_start(&ModelParams::default(), &GaitTargets::default());
        programs.push(set_later);
        for a in &programs {
            for b in &programs {
                let same = key(a) == key(b);
                assert_eq!(a.structure_id() == b.structure_id(), same);
            }
        }
    }

    fn specs() -> Vec<(Model, Transcription)> {
        let mut v = Vec::new();
        for model in [Model::Aaslip, Model::Aslip] {
            for method in [Method::Trapezoid, Method::HermiteSimpson] {
                for objective in [Objective::Slack, Objective::Smooth] {
                    // A large ε makes the smoothing's curvature visible to finite differences.
                    v.push((
                        model,
                        Transcription {
                            knots: 5,
                            method,
                            objective,
                            smoothing_epsilon: 0.05,
                        },
                    ));
                }
            }
        }
        v
    }

    /// A point near the guess, perturbed so that no derivative vanishes by symmetry.
    fn test_point(p: &GaitProblem, seed: u64) -> Vec<f64> {
        let mut x = vec![0.0; p.num_variables()];
        p.initial_point(&mut x);
        let mut rng = Lcg(seed);
        for (i, v) in x.iter_mut().enumerate() {
            *v += rng.next(-0.05, 0.05);
            if Some(i % p.lay.nvp) == p.lay.tau && i < p.lay.idx_t {
                *v = rng.next(-0.02, 0.02);
            }
        }
        x
    }

    fn dense(n: usize, m: usize, pos: &[(usize, usize)], vals: &[f64]) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; n]; m];
        for (&(r, c), v) in pos.iter().zip(vals) {
            d[r][c] += v;
        }
        d
    }

    fn close(a: f64, b: f64, what: &str) {
        let tol = 1e-6 * (1.0 + a.abs().max(b.abs()));
        assert!((a - b).abs() <= tol, "{what}: exact {a} vs finite difference {b}");
    }

    #[test]
    fn derivatives_match_central_differences() {
        let params = ModelParams::default();
        let targets = GaitTargets {
            apex_height: 1.05,
            apex_velocity: 1.1,
            alpha: 0.4,
        };
        for (model, tr) in specs() {
            let mut p = GaitProblem::new_unchecked(model, &tr, &params, &targets);
            let (n, m) = (p.num_variables(), p.num_constraints());
            let x = test_point(&p, 7);
            let jpos = p.jacobian_structure();
            let hpos = p.hessian_structure();
            assert!(hpos.iter().all(|&(r, c)| r >= c && r < n));
            assert!(jpos.iter().all(|&(r, c)| r < m && c < n));
            let mut rng = Lcg(99);
            let lambda: Vec<f64> = (0..m).map(|_| rng.next(-1.0, 1.0)).collect();
            let sigma = 0.7;
            let h = 1e-6;

            let mut grad = vec![0.0; n];
            p.gradient(&x, &mut grad).unwrap();
            let mut jv = vec![0.0; jpos.len()];
            p.jacobian_values(&x, &mut jv).unwrap();
            let jac = dense(n, m, &jpos, &jv);
            let mut hv = vec![0.0; hpos.len()];
            p.hessian_values(&x, sigma, &lambda, &mut hv).unwrap();
            let hess = dense(n, n, &hpos, &hv);

            // ∇ₓL = σ∇f + Jᵀλ, for the Hessian check.
            let lag_grad = |p: &mut GaitProblem, x: &[f64]| {
                let mut g = vec![0.0; n];
                p.gradient(x, &mut g).unwrap();
                let mut v = vec![0.0; jpos.len()];
                p.jacobian_values(x, &mut v).unwrap();
                let mut out: Vec<f64> = g.iter().map(|gi| sigma * gi).collect();
                for (&(r, c), val) in jpos.iter().zip(&v) {
                    out[c] += lambda[r] * val;
                }
                out
            };
            for j in 0..n {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[j] += h;
                xm[j] -= h;
                let fd = (p.objective(&xp).unwrap() - p.objective(&xm).unwrap()) / (2.0 * h);
                close(grad[j], fd, &format!("{model:?} {tr:?} gradient {j}"));
                let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
                p.constraints(&xp, &mut gp).unwrap();
                p.constraints(&xm, &mut gm).unwrap();
                for i in 0..m {
                    let fd = (gp[i] - gm[i]) / (2.0 * h);
                    close(
                        jac[i][j],
                        fd,
                        &format!("{model:?} {tr:?} jacobian ({i}, {j}) {:?}", p.rows.keys[i]),
                    );
                }
                let (lp, lm) = (lag_grad(&mut p, &xp), lag_grad(&mut p, &xm));
                for i in j..n {
                    let fd = (lp[i] - lm[i]) / (2.0 * h);
                    close(hess[i][j], fd, &format!("{model:?} {tr:?} hessian ({i}, {j})"));
                }
            }
        }
    }

    /// The Jacobian and Hessian callbacks set every entry whatever the buffer held (each slot
    /// starts from its first term, not from a zeroed buffer), with and without the objective.
    #[test]
    fn callbacks_overwrite_the_whole_buffer() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (params, targets) = (ModelParams::default(), GaitTargets::default());
        for (model, tr) in specs() {
            let mut p = GaitProblem::new_unchecked(model, &tr, &params, &targets);
            let x = test_point(&p, 3);
            let mut rng = Lcg(5);
            let lambda: Vec<f64> = (0..p.num_constraints()).map(|_| rng.next(-1.0, 1.0)).collect();
            let nj = p.jacobian_structure().len();
            let (mut zeroed, mut stale) = (vec![0.0; nj], vec![f64::NAN; nj]);
            p.jacobian_values(&x, &mut zeroed).unwrap();
            p.jacobian_values(&x, &mut stale).unwrap();
            assert_eq!(bits(&zeroed), bits(&stale), "{model:?} {tr:?} Jacobian");
            let nh = p.hessian_structure().len();
            for sigma in [0.7, 0.0] {
                let (mut zeroed, mut stale) = (vec![0.0; nh], vec![f64::NAN; nh]);
                p.hessian_values(&x, sigma, &lambda, &mut zeroed).unwrap();
                p.hessian_values(&x, sigma, &lambda, &mut stale).unwrap();
                assert_eq!(bits(&zeroed), bits(&stale), "{model:?} {tr:?} Hessian, σ {sigma}");
            }
        }
    }

    /// The constraint values follow the last point asked, through both caches (the outputs of
    /// the derivative pass where it ran at that point, else the value pass's), bit for bit as
    /// in a program that saw only that point. (The two passes agree bit for bit here, so what
    /// this checks is that no cache answers for another point.)
    #[test]
    fn cached_outputs_follow_the_last_point() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (params, targets) = (ModelParams::default(), GaitTargets::default());
        for (model, tr) in specs() {
            let fresh = GaitProblem::new_unchecked(model, &tr, &params, &targets);
            let (m, nj) = (fresh.num_constraints(), fresh.jacobian_structure().len());
            let (x1, x2) = (test_point(&fresh, 7), test_point(&fresh, 8));
            // `with_jacobian`: the reference program takes a derivative pass at `x` first.
            let reference = |x: &[f64], with_jacobian: bool| {
                let mut q = fresh.clone();
                if with_jacobian {
                    q.jacobian_values(x, &mut vec![0.0; nj]).unwrap();
                }
                let mut g = vec![0.0; m];
                q.constraints(x, &mut g).unwrap();
                bits(&g)
            };
            let mut p = fresh.clone();
            let mut g = vec![0.0; m];
            let mut jac = vec![0.0; nj];
            let mut check = |p: &mut GaitProblem, x: &[f64], with_jacobian: bool, step: &str| {
                p.constraints(x, &mut g).unwrap();
                assert_eq!(bits(&g), reference(x, with_jacobian), "{model:?} {tr:?}: {step}");
            };
            p.jacobian_values(&x1, &mut jac).unwrap();
            check(&mut p, &x1, true, "after the derivative pass");
            check(&mut p, &x2, false, "a trial point");
            check(&mut p, &x1, true, "back at the derivative pass's point");
            check(&mut p, &x2, false, "the trial point again");
            p.jacobian_values(&x2, &mut jac).unwrap();
            check(&mut p, &x2, true, "a derivative pass at the trial point");
            check(&mut p, &x1, false, "the first point, now without derivatives");
            let outputs = p.outputs_at(&x2).unwrap();
            let flat: Vec<f64> = outputs.iter().flatten().copied().collect();
            assert_eq!(
                bits(&flat),
                bits(p.jac_vals.as_flattened()),
                "{model:?} {tr:?}: outputs"
            );
        }
    }

    /// The split term lists are the rows' terms (coefficients refreshed with the gait), a
    /// row's terms and an output's all in one list, so the constraints are bit for bit the
    /// rows' sums in the rows' order.
    #[test]
    fn value_terms_are_the_row_terms_split_by_the_t_factor() {
        let params = ModelParams {
            damping: 0.3,
            ..ModelParams::default()
        };
        let targets = GaitTargets {
            apex_height: 0.9,
            apex_velocity: 1.4,
            alpha: 0.2,
        };
        for (model, tr) in specs() {
            let a = GaitProblem::new_unchecked(model, &tr, &ModelParams::default(), &GaitTargets::default());
            let mut b = a.clone();
            b.set_gait(&params, &targets);
            for mut p in [a, b] {
                let terms = &p.rows.terms;
                let mut row_t = vec![None; p.num_constraints()];
                let mut out_t = std::collections::HashMap::new();
                for t in terms {
                    assert_eq!(*row_t[t.row].get_or_insert(t.times_t), t.times_t, "{t:?}");
                    assert_eq!(
                        *out_t.entry((t.point, t.out)).or_insert(t.times_t),
                        t.times_t,
                        "{t:?}"
                    );
                }
                for (list, times_t) in [(&p.st.val_terms, false), (&p.st.val_terms_t, true)] {
                    assert!(list.windows(2).all(|w| w[0].term < w[1].term));
                    for e in list {
                        let t = &terms[e.term as usize];
                        assert_eq!(t.times_t, times_t);
                        assert_eq!(
                            (e.row as usize, e.src as usize),
                            (t.row, t.point * out::COUNT + t.out)
                        );
                        assert_eq!(e.coef.to_bits(), t.coef.to_bits());
                    }
                }
                assert_eq!(p.st.val_terms.len() + p.st.val_terms_t.len(), terms.len());
                let x = test_point(&p, 11);
                let mut g = vec![0.0; p.num_constraints()];
                p.constraints(&x, &mut g).unwrap();
                let mut want = vec![0.0; g.len()];
                for e in &p.rows.lin {
                    want[e.row] += e.coef * x[e.var];
                }
                for e in &p.rows.terms {
                    let v = p.current_vals()[e.point][e.out] * e.coef;
                    want[e.row] += if e.times_t { v * x[p.lay.idx_t] } else { v };
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&g), bits(&want), "{model:?} {tr:?}");
            }
        }
    }

    #[test]
    fn structure_does_not_depend_on_the_gait() {
        let tr = Transcription::default();
        let a = GaitProblem::new_unchecked(
            Model::Aaslip,
            &tr,
            &ModelParams::default(),
            &GaitTargets::default(),
        );
        let params = ModelParams {
            damping: 0.0,
            r_leg: 0.0,
            ..ModelParams::default()
        };
        let targets = GaitTargets {
            apex_height: 0.7,
            apex_velocity: 1.5,
            alpha: 0.0,
        };
        let mut b = a.clone();
        b.set_gait(&params, &targets);
        let c = GaitProblem::new_unchecked(Model::Aaslip, &tr, &params, &targets);
        assert_eq!(a.jacobian_structure(), c.jacobian_structure());
        assert_eq!(a.hessian_structure(), c.hessian_structure());
        assert_eq!(b.rows.keys, c.rows.keys);
    }

    #[test]
    fn aslip_is_smaller() {
        let tr = Transcription::default();
        let a = GaitProblem::new_unchecked(
            Model::Aaslip,
            &tr,
            &ModelParams::default(),
            &GaitTargets::default(),
        );
        let s = GaitProblem::new_unchecked(
            Model::Aslip,
            &tr,
            &ModelParams::default(),
            &GaitTargets::default(),
        );
        assert_eq!(a.num_variables() - s.num_variables(), 2 * 30);
        assert!(s.num_constraints() < a.num_constraints());
    }
}
