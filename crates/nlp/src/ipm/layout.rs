//! The problem in internal form and the bounds of its iterate (IPOPT's `IpTNLPAdapter`, which
//! adds the slacks and holds variables with equal bounds fixed, and the bound relaxation of
//! `IpOrigIpoptNLP`).
//!
//! Each inequality constraint `g_L ≤ g_j(x) ≤ g_U` gets a slack `s`, so that the iterate is
//! `w = (x, s)` with bounds `w_L ≤ w ≤ w_U` and the constraints are `c̃(w) = 0`, where
//! `c̃_j = g_j − g_L,j` for equalities and `c̃_j = g_j − s_k` for inequalities. Variables whose
//! bounds coincide are held fixed (IPOPT's `make_parameter`).

// Index loops over several parallel arrays read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;

use crate::{Options, Problem};

/// Bounds beyond this magnitude are treated as absent (IPOPT's `nlp_lower_bound_inf`).
pub(crate) const INF_BOUND: f64 = 1e19;

/// Weight of the linear damping term of one-sided bounds in the barrier function (`κ_d`).
const KAPPA_D: f64 = 1e-5;

/// `f(r, c, v)` for every triplet of `(rows, cols, vals)`, in order, four per step: the
/// loop's own instructions were a quarter to a sixth of the work at one.
#[inline(always)]
fn each_triplet(rows: &[usize], cols: &[usize], vals: &[f64], mut f: impl FnMut(usize, usize, f64)) {
    let (cols, vals) = (&cols[..rows.len()], &vals[..rows.len()]);
    let (mut rs, mut cs, mut vs) = (rows.chunks_exact(4), cols.chunks_exact(4), vals.chunks_exact(4));
    for ((r, c), v) in (&mut rs).zip(&mut cs).zip(&mut vs) {
        f(r[0], c[0], v[0]);
        f(r[1], c[1], v[1]);
        f(r[2], c[2], v[2]);
        f(r[3], c[3], v[3]);
    }
    for ((&r, &c), &v) in rs.remainder().iter().zip(cs.remainder()).zip(vs.remainder()) {
        f(r, c, v);
    }
}

/// The Jacobian's and the Hessian's triplet positions, as read from a problem and checked:
/// Jacobian rows below `m` and columns below `n`, Hessian entries `(r, c)` with `c ≤ r < n`.
pub(crate) struct Triplets {
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    /// `(m, n)`.
    checked: (usize, usize),
}

impl Triplets {
    /// Reads the structures of `p`, of `m` constraints and `n` variables, and checks them.
    fn read<P: Problem + ?Sized>(p: &P, m: usize, n: usize) -> Result<Self, String> {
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
            jac_rows,
            jac_cols,
            hess_rows,
            hess_cols,
            checked: (m, n),
        })
    }
}

/// The structures last read for a [`Problem::structure_id`], kept between solves.
#[derive(Default)]
pub(crate) struct StructureCache(Option<(u64, Arc<Triplets>)>);

/// Structure of the problem in internal form.
pub(crate) struct Layout {
    pub n: usize,
    pub m: usize,
    /// Constraint index of each slack.
    pub ineq: Vec<usize>,
    /// Slack index of each constraint (`usize::MAX` for equalities).
    pub slack_of: Vec<usize>,
    pub fixed: Vec<bool>,
    /// Some variable is fixed by equal bounds (its rows and columns are masked in the KKT).
    pub any_fixed: bool,
    /// The structures, checked and never changed after: the products below index with them
    /// unchecked.
    tri: Arc<Triplets>,
    /// The problem's [`Problem::structure_id`].
    pub structure_id: Option<u64>,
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

    /// The triplets, shared with the structure cache.
    pub(crate) fn triplets(&self) -> &Arc<Triplets> {
        &self.tri
    }

    /// Rows of the Jacobian's triplets.
    pub(crate) fn jac_rows(&self) -> &[usize] {
        &self.tri.jac_rows
    }

    /// Columns of the Jacobian's triplets.
    pub(crate) fn jac_cols(&self) -> &[usize] {
        &self.tri.jac_cols
    }

    /// Rows of the Hessian's triplets (lower triangle).
    pub(crate) fn hess_rows(&self) -> &[usize] {
        &self.tri.hess_rows
    }

    /// Columns of the Hessian's triplets.
    pub(crate) fn hess_cols(&self) -> &[usize] {
        &self.tri.hess_cols
    }

    /// `out[c] += v λ_r` over the Jacobian's triplets `(r, c)` with values `jac`, in their
    /// order (`out` has at least `n` entries, `λ` at least `m`).
    pub(crate) fn add_jac_transpose_times(&self, jac: &[f64], lam: &[f64], out: &mut [f64]) {
        let (m, n) = self.tri.checked;
        let (lam, out) = (&lam[..m], &mut out[..n]);
        // SAFETY: `Triplets::read` checked every row below `m = lam.len()` and every column
        // below `n = out.len()`, and the triplets' private fields are not changed after.
        each_triplet(&self.tri.jac_rows, &self.tri.jac_cols, jac, |r, c, v| unsafe {
            *out.get_unchecked_mut(c) += v * *lam.get_unchecked(r);
        });
    }

    /// `res −= K sol` over the KKT matrix's entries in the order of
    /// [`Layout::kkt_structure`] (its values `vals`): each triplet `(r, c, v)` of the Hessian,
    /// the Jacobian and the slacks does `res_r −= v sol_c`, then (off the diagonal)
    /// `res_c −= v sol_r`, and the diagonal comes last. `sol` and `res` have `nw + m` entries.
    pub(crate) fn subtract_kkt_times(&self, vals: &[f64], sol: &[f64], res: &mut [f64]) {
        let ((m, n), nw) = (self.tri.checked, self.nw());
        let dim = sol.len();
        let (nh, nj, ns) = (self.tri.hess_rows.len(), self.tri.jac_rows.len(), self.ineq.len());
        assert!(
            res.len() == dim && n <= dim && nw + m <= dim && vals.len() == nh + nj + ns + dim,
            "a KKT vector of the wrong length"
        );
        // SAFETY (the two unchecked loops): `Triplets::read` checked Hessian rows and columns
        // below `n` and Jacobian rows below `m` (so `nw + r < dim`) and columns below `n`, and
        // the triplets' private fields are not changed after; `n ≤ dim`, `nw + m ≤ dim`, and
        // `sol` and `res` have `dim` entries (asserted above).
        each_triplet(
            &self.tri.hess_rows,
            &self.tri.hess_cols,
            &vals[..nh],
            |r, c, v| unsafe {
                *res.get_unchecked_mut(r) -= v * *sol.get_unchecked(c);
                if r != c {
                    *res.get_unchecked_mut(c) -= v * *sol.get_unchecked(r);
                }
            },
        );
        // The Jacobian's triplets lie below the diagonal (row ≥ nw > column).
        let vals_j = &vals[nh..nh + nj];
        each_triplet(&self.tri.jac_rows, &self.tri.jac_cols, vals_j, |r, c, v| unsafe {
            *res.get_unchecked_mut(nw + r) -= v * *sol.get_unchecked(c);
            *res.get_unchecked_mut(c) -= v * *sol.get_unchecked(nw + r);
        });
        // Slack `k` of inequality `j` is the triplet `(nw + j, n + k)`.
        for (k, (&j, &v)) in self.ineq.iter().zip(&vals[nh + nj..nh + nj + ns]).enumerate() {
            let (r, c) = (nw + j, n + k);
            res[r] -= v * sol[c];
            res[c] -= v * sol[r];
        }
        for ((ri, &v), &x) in res.iter_mut().zip(&vals[nh + nj + ns..]).zip(sol) {
            *ri -= v * x;
        }
    }

    /// `c̃(w)` from `g(x)` and the slacks.
    pub(crate) fn residual(&self, w: &[f64], g: &[f64], c: &mut [f64]) {
        let m = self.m;
        // Sliced to `m`: only the slack's index is checked in the loop.
        let (c, g, g_lower, slack_of) = (&mut c[..m], &g[..m], &self.g_lower[..m], &self.slack_of[..m]);
        for j in 0..m {
            let k = slack_of[j];
            c[j] = if k == usize::MAX {
                g[j] - g_lower[j]
            } else {
                g[j] - w[self.n + k]
            };
        }
    }

    /// Multiplies the bounds of constraint `j` by `con_scale[j] > 0`: the layout of the scaled
    /// problem (the same structure).
    pub(crate) fn scale_constraints(&mut self, con_scale: &[f64]) {
        for b in [&mut self.g_lower, &mut self.g_upper] {
            for (v, s) in b.iter_mut().zip(con_scale) {
                *v *= s;
            }
        }
    }

    /// Reads and checks the problem's dimensions, bounds and structures.
    pub(crate) fn new<P: Problem + ?Sized>(p: &P) -> Result<Self, String> {
        Self::with_cache(p, &mut StructureCache::default())
    }

    /// [`Layout::new`], taking the structures from `cache` if they were read for the problem's
    /// [`Problem::structure_id`] and the same dimensions, else reading them and keeping them
    /// there under the id (a problem without one empties the cache).
    pub(crate) fn with_cache<P: Problem + ?Sized>(p: &P, cache: &mut StructureCache) -> Result<Self, String> {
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
        let fixed: Vec<bool> = (0..n).map(|i| x_lower[i] == x_upper[i]).collect();
        let any_fixed = fixed.iter().any(|&f| f);
        let structure_id = p.structure_id();
        let tri = match &cache.0 {
            Some((id, tri)) if Some(*id) == structure_id && tri.checked == (m, n) => Arc::clone(tri),
            _ => {
                let tri = Arc::new(Triplets::read(p, m, n)?);
                cache.0 = structure_id.map(|id| (id, Arc::clone(&tri)));
                tri
            }
        };
        Ok(Self {
            n,
            m,
            ineq,
            slack_of,
            fixed,
            any_fixed,
            tri,
            structure_id,
            x_lower,
            x_upper,
            g_lower,
            g_upper,
        })
    }

    /// The KKT structure (lower triangle) in the order the Newton system fills its values:
    /// Hessian, Jacobian, slack columns (−1), then every diagonal.
    pub(crate) fn kkt_structure(&self) -> (usize, Vec<usize>, Vec<usize>) {
        let nw = self.nw();
        let dim = nw + self.m;
        let cap = self.tri.hess_rows.len() + self.tri.jac_rows.len() + self.ineq.len() + dim;
        let mut rows = Vec::with_capacity(cap);
        let mut cols = Vec::with_capacity(cap);
        rows.extend_from_slice(&self.tri.hess_rows);
        cols.extend_from_slice(&self.tri.hess_cols);
        rows.extend(self.tri.jac_rows.iter().map(|r| nw + r));
        cols.extend_from_slice(&self.tri.jac_cols);
        for (k, &j) in self.ineq.iter().enumerate() {
            rows.push(nw + j);
            cols.push(self.n + k);
        }
        rows.extend(0..dim);
        cols.extend(0..dim);
        (dim, rows, cols)
    }
}

/// Bounds of the internal iterate `w = (x, s)`, relaxed; fixed variables have none.
pub(crate) struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub has_lower: Vec<bool>,
    pub has_upper: Vec<bool>,
}

impl Bounds {
    /// The bounds of `lay`'s iterate, relaxed as IPOPT does (`bound_relax_factor`) but never by
    /// more than a tenth of the constraint tolerance, so that a point on a relaxed bound still
    /// satisfies the original one. `con_scale` scales the tolerance of each slack's constraint.
    pub(crate) fn relaxed(lay: &Layout, o: &Options, con_scale: &[f64]) -> Self {
        let (n, nw) = (lay.n, lay.nw());
        let mut lower = vec![f64::NEG_INFINITY; nw];
        let mut upper = vec![f64::INFINITY; nw];
        let mut has_lower = vec![false; nw];
        let mut has_upper = vec![false; nw];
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
            let cs = con_scale.get(j).copied().unwrap_or(1.0);
            if lay.g_lower[j].is_finite() {
                has_lower[i] = true;
                lower[i] = lay.g_lower[j] - relax(lay.g_lower[j], cs);
            }
            if lay.g_upper[j].is_finite() {
                has_upper[i] = true;
                upper[i] = lay.g_upper[j] + relax(lay.g_upper[j], cs);
            }
        }
        Self {
            lower,
            upper,
            has_lower,
            has_upper,
        }
    }

    /// The barrier function `f − μ Σ ln(slacks) + κ_d μ Σ (one-sided slacks)`.
    pub(crate) fn barrier(&self, f: f64, w: &[f64], mu: f64) -> f64 {
        self.barrier_with(f, w, mu, |_, _, d| d.ln())
    }

    /// [`Bounds::barrier`], keeping the logarithm of each bound's slack in `ln_lower` and
    /// `ln_upper` (length `w.len()`) for [`Bounds::barrier_from_logs`] at the same `w`.
    pub(crate) fn barrier_keeping_logs(
        &self,
        f: f64,
        w: &[f64],
        mu: f64,
        ln_lower: &mut [f64],
        ln_upper: &mut [f64],
    ) -> f64 {
        let nw = w.len();
        let (ln_lower, ln_upper) = (&mut ln_lower[..nw], &mut ln_upper[..nw]);
        self.barrier_with(f, w, mu, |i, upper, d| {
            let l = d.ln();
            if upper {
                ln_upper[i] = l;
            } else {
                ln_lower[i] = l;
            }
            l
        })
    }

    /// [`Bounds::barrier`] at the `w` the logarithms were kept at by
    /// [`Bounds::barrier_keeping_logs`] (for another `μ`): the same value without a logarithm.
    pub(crate) fn barrier_from_logs(
        &self,
        f: f64,
        w: &[f64],
        mu: f64,
        ln_lower: &[f64],
        ln_upper: &[f64],
    ) -> f64 {
        let nw = w.len();
        let (ln_lower, ln_upper) = (&ln_lower[..nw], &ln_upper[..nw]);
        self.barrier_with(
            f,
            w,
            mu,
            |i, upper, _| if upper { ln_upper[i] } else { ln_lower[i] },
        )
    }

    /// The barrier function with `ln(i, upper, d)` the logarithm of bound slack `d` of
    /// component `i`: one sum, in one order, for every way of getting the logarithms.
    #[inline(always)]
    fn barrier_with(&self, f: f64, w: &[f64], mu: f64, mut ln: impl FnMut(usize, bool, f64) -> f64) -> f64 {
        let mut phi = f;
        // Every array sliced to `w`'s length: no bounds checks in the loop.
        let nw = w.len();
        let (lower, upper) = (&self.lower[..nw], &self.upper[..nw]);
        let (has_lower, has_upper) = (&self.has_lower[..nw], &self.has_upper[..nw]);
        for i in 0..nw {
            let (hl, hu) = (has_lower[i], has_upper[i]);
            if hl {
                let d = w[i] - lower[i];
                phi -= mu * ln(i, false, d);
                if !hu {
                    phi += KAPPA_D * mu * d;
                }
            }
            if hu {
                let d = upper[i] - w[i];
                phi -= mu * ln(i, true, d);
                if !hl {
                    phi += KAPPA_D * mu * d;
                }
            }
        }
        phi
    }

    /// `∇φ_μ` over `w` into `out`, from the objective gradient `grad` over `x` (zero at fixed
    /// variables).
    pub(crate) fn barrier_gradient(&self, lay: &Layout, grad: &[f64], w: &[f64], mu: f64, out: &mut [f64]) {
        let n = lay.n;
        // Every array sliced to `out`'s length: no bounds checks in the loop.
        let nw = out.len();
        let (w, lower, upper) = (&w[..nw], &self.lower[..nw], &self.upper[..nw]);
        let (has_lower, has_upper) = (&self.has_lower[..nw], &self.has_upper[..nw]);
        for i in 0..nw {
            let mut v = if i < n { grad[i] } else { 0.0 };
            let (hl, hu) = (has_lower[i], has_upper[i]);
            if hl {
                v -= mu / (w[i] - lower[i]);
                if !hu {
                    v += KAPPA_D * mu;
                }
            }
            if hu {
                v += mu / (upper[i] - w[i]);
                if !hl {
                    v -= KAPPA_D * mu;
                }
            }
            if i < n && lay.fixed[i] {
                v = 0.0;
            }
            out[i] = v;
        }
    }

    /// Mean complementarity `(w − w_L)ᵀz_L + (w_U − w)ᵀz_U` over the bounds (`None` without
    /// bounds).
    pub(crate) fn average_complementarity(&self, w: &[f64], zl: &[f64], zu: &[f64]) -> Option<f64> {
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..w.len() {
            if self.has_lower[i] {
                sum += (w[i] - self.lower[i]) * zl[i];
                count += 1;
            }
            if self.has_upper[i] {
                sum += (self.upper[i] - w[i]) * zu[i];
                count += 1;
            }
        }
        (count > 0).then(|| sum / count as f64)
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::EvalResult;

    /// A problem that is only a structure (its callbacks are never called here).
    struct Structure {
        n: usize,
        m: usize,
        jac: Vec<(usize, usize)>,
        hess: Vec<(usize, usize)>,
    }

    impl Problem for Structure {
        fn num_variables(&self) -> usize {
            self.n
        }
        fn num_constraints(&self) -> usize {
            self.m
        }
        fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
            xl.fill(-1.0);
            xu.fill(1.0);
            // Every third constraint an inequality (a slack), the others equalities.
            for j in 0..self.m {
                gl[j] = 0.0;
                gu[j] = if j % 3 == 0 { 1.0 } else { 0.0 };
            }
        }
        fn initial_point(&self, x: &mut [f64]) {
            x.fill(0.0);
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            self.jac.clone()
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            self.hess.clone()
        }
        fn objective(&mut self, _: &[f64]) -> EvalResult<f64> {
            Ok(0.0)
        }
        fn gradient(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult {
            Ok(())
        }
        fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult {
            Ok(())
        }
        fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult {
            Ok(())
        }
        fn hessian_values(&mut self, _: &[f64], _: f64, _: &[f64], _: &mut [f64]) -> EvalResult {
            Ok(())
        }
    }

    /// The unchecked triplet products are the plain ones over [`Layout::kkt_structure`], bit
    /// for bit: random structures with repeated triplets, diagonal Hessian entries, slacks and
    /// lengths that are not multiples of four (so each loop's remainder).
    #[test]
    fn triplet_products_are_the_plain_ones() {
        let mut rng = Rng::new(11);
        for case in 0..30 {
            let (n, m) = (1 + rng.below(9), rng.below(7));
            let jac = (0..rng.below(4 * n * m + 1))
                .map(|_| (rng.below(m), rng.below(n)))
                .collect();
            let hess = (0..rng.below(3 * n + 1))
                .map(|_| {
                    let r = rng.below(n);
                    (r, if case % 2 == 0 { r } else { rng.below(r + 1) })
                })
                .collect();
            let lay = Layout::new(&Structure { n, m, jac, hess }).unwrap();
            let (dim, rows, cols) = lay.kkt_structure();
            let vals: Vec<f64> = rows.iter().map(|_| rng.range(-2.0, 2.0)).collect();
            let sol: Vec<f64> = (0..dim).map(|_| rng.range(-2.0, 2.0)).collect();
            let start: Vec<f64> = (0..dim).map(|_| rng.range(-2.0, 2.0)).collect();
            // res −= K sol over every triplet of the structure, one by one.
            let mut want = start.clone();
            let off = lay.hess_rows().len() + lay.jac_rows().len();
            for k in 0..rows.len() {
                let (r, c, v) = (rows[k], cols[k], vals[k]);
                want[r] -= v * sol[c];
                if r != c {
                    want[c] -= v * sol[r];
                }
            }
            let mut got = start.clone();
            lay.subtract_kkt_times(&vals, &sol, &mut got);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "case {case}: residual");
            // Jᵀλ added into `out`, one triplet at a time.
            let lam: Vec<f64> = (0..m).map(|_| rng.range(-2.0, 2.0)).collect();
            let jac_vals = &vals[lay.hess_rows().len()..off];
            let mut want = start[..lay.nw()].to_vec();
            for ((&r, &c), &v) in lay.jac_rows().iter().zip(lay.jac_cols()).zip(jac_vals) {
                want[c] += v * lam[r];
            }
            let mut got = start[..lay.nw()].to_vec();
            lay.add_jac_transpose_times(jac_vals, &lam, &mut got);
            assert_eq!(bits(&got), bits(&want), "case {case}: Jᵀλ");
        }
    }

    /// A KKT vector of the wrong length is refused (the products index unchecked).
    #[test]
    #[should_panic(expected = "a KKT vector of the wrong length")]
    fn a_short_kkt_vector_is_refused() {
        let p = Structure {
            n: 3,
            m: 2,
            jac: vec![(1, 2), (0, 0)],
            hess: vec![(2, 1)],
        };
        let lay = Layout::new(&p).unwrap();
        let (dim, rows, _) = lay.kkt_structure();
        let vals = vec![1.0; rows.len()];
        lay.subtract_kkt_times(&vals, &vec![1.0; dim - 1], &mut vec![0.0; dim - 1]);
    }

    /// The barrier from kept logarithms is the barrier with fresh ones, bit for bit, at any
    /// `μ`, with lower, upper, two-sided and absent bounds mixed (so each branch of the sum).
    #[test]
    fn barrier_from_kept_logarithms_is_the_barrier() {
        let mut rng = Rng::new(7);
        let nw = 40;
        let mut b = Bounds {
            lower: vec![f64::NEG_INFINITY; nw],
            upper: vec![f64::INFINITY; nw],
            has_lower: vec![false; nw],
            has_upper: vec![false; nw],
        };
        let mut w = vec![0.0; nw];
        for i in 0..nw {
            let kind = rng.below(4);
            w[i] = rng.range(-2.0, 2.0);
            if kind == 1 || kind == 3 {
                b.has_lower[i] = true;
                b.lower[i] = w[i] - rng.range(1e-8, 3.0);
            }
            if kind == 2 || kind == 3 {
                b.has_upper[i] = true;
                b.upper[i] = w[i] + rng.range(1e-8, 3.0);
            }
        }
        let (mut ln_lower, mut ln_upper) = (vec![f64::NAN; nw], vec![f64::NAN; nw]);
        let f = 0.37;
        let kept = b.barrier_keeping_logs(f, &w, 0.1, &mut ln_lower, &mut ln_upper);
        assert_eq!(kept.to_bits(), b.barrier(f, &w, 0.1).to_bits());
        for mu in [0.1, 1e-3, 2.5e-9, 0.0] {
            let fresh = b.barrier(f, &w, mu);
            assert!(fresh.is_finite());
            assert_eq!(
                b.barrier_from_logs(f, &w, mu, &ln_lower, &ln_upper).to_bits(),
                fresh.to_bits()
            );
        }
        // The test can tell: logarithms kept at another point give another value.
        let moved: Vec<f64> = w.iter().map(|v| v * 0.999).collect();
        assert_ne!(
            b.barrier_from_logs(f, &moved, 0.1, &ln_lower, &ln_upper)
                .to_bits(),
            b.barrier(f, &moved, 0.1).to_bits()
        );
    }
}
