//! The interior-point solver: its public face, the set-up of a solve (checks, scaling,
//! warm-start multipliers, the cached KKT analysis) and the mapping of the result back to the
//! user's problem (IPOPT's `IpIpoptApplication` and `IpTNLPAdapter`'s finalization). The
//! algorithm itself is [`algorithm::Algorithm`].

mod algorithm;
mod barrier;
mod convergence;
mod filter;
mod init;
mod iterate;
mod layout;
mod line_search;
mod log;
mod newton;
mod perturbation;
mod resto;
mod scaled;
#[cfg(test)]
mod sqrt_valley;

use std::sync::Arc;
use std::time::Instant;

use self::algorithm::{Algorithm, NoMonitor, Outcome, RunSettings};
use self::init::InitialIterate;
use self::layout::{unscaled_violation, Layout, StructureCache, Triplets};
use self::resto::Restoration;
use self::scaled::Scaled;
use crate::kkt::{DenseBunchKaufman, KktSolver, LinearSolverError, SparseLdlt};
use crate::{
    Limits, LinearSolverKind, Options, OptionsError, Problem, Solution, Statistics, Status, WarmStart,
};

/// A KKT solver with the structure it analysed.
pub(crate) struct KktAnalysis {
    kind: LinearSolverKind,
    /// The analysed structure ([`Layout::kkt_structure`]).
    rows: Vec<usize>,
    cols: Vec<usize>,
    /// The triplets, `n`, `m` and inequalities of the layout the structure was built for, if
    /// its triplets came from the structure cache (its problem had a [`Problem::structure_id`]).
    source: Option<(Arc<Triplets>, usize, usize, Vec<usize>)>,
    pub solver: Box<dyn KktSolver + Send>,
    /// The matrix was found structurally singular without the `δc` regularization (a constraint
    /// ordered before its variables), so later solves start with it instead of rediscovering it
    /// by a failed factorization.
    pub needs_delta_c: bool,
}

/// The analysis of a KKT structure kept between solves, if any.
#[derive(Default)]
pub(crate) struct KktCache {
    analysis: Option<KktAnalysis>,
    /// How many times [`KktCache::prepare`] built a KKT structure (to compare or analyse it),
    /// and analysed one.
    #[cfg(test)]
    structures_built: usize,
    #[cfg(test)]
    analyses: usize,
}

impl KktCache {
    /// A solver of `kind` that has analysed the KKT structure of `lay`: the cached one if it
    /// did, else a new one (its analysis timed in `stats.factor_seconds`).
    pub(crate) fn prepare(
        &mut self,
        kind: LinearSolverKind,
        lay: &Layout,
        stats: &mut Statistics,
    ) -> Result<&mut KktAnalysis, LinearSolverError> {
        // The very triplets (kept alive here, so no other can take their address) with the same
        // dimensions and inequalities give the same KKT structure.
        let same_source = |a: &KktAnalysis| {
            matches!(&a.source, Some((tri, n, m, ineq))
                if Arc::ptr_eq(tri, lay.triplets()) && (*n, *m) == (lay.n, lay.m) && *ineq == lay.ineq)
        };
        if matches!(&self.analysis, Some(a) if a.kind == kind && same_source(a)) {
            return self
                .analysis
                .as_mut()
                .ok_or(LinearSolverError::NotReady("no analysis"));
        }
        let (dim, rows, cols) = lay.kkt_structure();
        #[cfg(test)]
        {
            self.structures_built += 1;
        }
        // Only triplets from the structure cache can come again.
        let source = lay
            .structure_id
            .map(|_| (Arc::clone(lay.triplets()), lay.n, lay.m, lay.ineq.clone()));
        let cached = matches!(&self.analysis, Some(a) if a.kind == kind && a.rows == rows && a.cols == cols);
        if cached {
            if let Some(a) = self.analysis.as_mut() {
                a.source = source;
            }
        } else {
            self.analysis = None;
            let t = Instant::now();
            let mut solver: Box<dyn KktSolver + Send> = match kind {
                LinearSolverKind::SparseLdltPivoting => Box::new(SparseLdlt::default()),
                LinearSolverKind::SparseLdlt => Box::new(SparseLdlt::fixed_order()),
                LinearSolverKind::DenseBunchKaufman => Box::new(DenseBunchKaufman::default()),
            };
            let analysed = solver.analyze(dim, &rows, &cols);
            #[cfg(test)]
            {
                self.analyses += 1;
            }
            stats.factor_seconds += t.elapsed().as_secs_f64();
            analysed?;
            self.analysis = Some(KktAnalysis {
                kind,
                rows,
                cols,
                source,
                solver,
                needs_delta_c: false,
            });
        }
        self.analysis
            .as_mut()
            .ok_or(LinearSolverError::NotReady("no analysis"))
    }
}

/// An interior-point solver. Keep one per problem shape: it reuses the symbolic analysis of the
/// KKT matrix (and of the restoration phase's) across solves of problems with the same structure,
/// and whether that structure needs the `δc` regularization from the start (known from the
/// first matrix of a solve, so the iterates do not depend on which problems were solved before;
/// only `Statistics::factorizations` does, by the failed factorization the memory saves).
pub struct Solver {
    options: Options,
    /// The problem's structures, for a problem with a [`Problem::structure_id`].
    structures: StructureCache,
    kkt: KktCache,
    kkt_restoration: KktCache,
}

impl Solver {
    /// A solver with the given settings, if the solver accepts them ([`Options::check`]).
    pub fn new(options: Options) -> Result<Self, OptionsError> {
        options.check()?;
        Ok(Self {
            options,
            structures: StructureCache::default(),
            kkt: KktCache::default(),
            kkt_restoration: KktCache::default(),
        })
    }

    /// The settings.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Replaces the settings between solves; refused settings leave the current ones.
    pub fn set_options(&mut self, options: Options) -> Result<(), OptionsError> {
        options.check()?;
        self.options = options;
        Ok(())
    }

    /// Solve from the problem's initial point.
    pub fn solve<P: Problem + ?Sized>(&mut self, problem: &mut P) -> Solution {
        // The options were checked, their limits with them.
        let limits = Limits::of(&self.options);
        self.solve_checked(problem, None, limits)
    }

    /// Solve from a warm start (primal point, multipliers and barrier parameter), typically the
    /// solution of a neighbouring problem.
    pub fn solve_warm<P: Problem + ?Sized>(&mut self, problem: &mut P, warm: &WarmStart) -> Solution {
        let limits = Limits::of(&self.options);
        self.solve_checked(problem, Some(warm), limits)
    }

    /// Solve from a warm start or, with `None`, the problem's initial point, with this call's
    /// tolerance and limits in place of the options' (the restoration phase's too). Limits the
    /// solver refuses ([`Limits::check`]) are an `Err` naming the first bad one, and nothing is
    /// solved.
    pub fn solve_with<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        warm: Option<&WarmStart>,
        limits: &Limits,
    ) -> Result<Solution, OptionsError> {
        limits.check()?;
        Ok(self.solve_checked(problem, warm, *limits))
    }

    /// A solve within `limits`, already checked.
    fn solve_checked<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        warm: Option<&WarmStart>,
        limits: Limits,
    ) -> Solution {
        let start_time = Instant::now();
        let n = problem.num_variables();
        let m = problem.num_constraints();
        let mut stats = Statistics::default();
        let fail = |status: Status, stats: Statistics| failed(status, n, m, stats);
        let mut layout = match Layout::with_cache(&*problem, &mut self.structures) {
            Ok(l) => l,
            Err(e) => {
                if self.options.print_log {
                    eprintln!("invalid problem: {e}");
                }
                return fail(Status::InvalidProblem, stats);
            }
        };
        let wrong_len = |v: &[f64], len: usize| v.len() != len;
        if let Some(w) = warm {
            if wrong_len(&w.x, n)
                || wrong_len(&w.lambda, m)
                || wrong_len(&w.z_lower, n)
                || wrong_len(&w.z_upper, n)
            {
                return fail(Status::InvalidProblem, stats);
            }
        }
        let mut x0 = vec![0.0; n];
        match warm {
            Some(w) => x0.copy_from_slice(&w.x),
            None => problem.initial_point(&mut x0),
        }
        // Scaling is computed at the start point, clipped into the bounds.
        let x_scale: Vec<f64> = (0..n)
            .map(|i| x0[i].max(layout.x_lower[i]).min(layout.x_upper[i]))
            .collect();
        let opts = self.options.clone();
        let mut scaled = Scaled::gradient_based(
            &mut *problem,
            &x_scale,
            layout.jac_rows(),
            opts.nlp_scaling_max_gradient,
            1e-8,
        );
        // The scaled problem's layout: the same structure, with the constraint bounds scaled (the
        // original ones are back for the final check).
        let g_bounds = (layout.g_lower.clone(), layout.g_upper.clone());
        layout.scale_constraints(scaled.con_scale());
        let lay = &layout;
        let analysis = match self.kkt.prepare(opts.linear_solver, lay, &mut stats) {
            Ok(a) => a,
            Err(_) => return fail(Status::NumericalFailure, stats),
        };
        let obj_scale = scaled.obj_scale;
        let con_scale = scaled.con_scale().to_vec();
        // Warm-start multipliers in internal (scaled) form.
        let nw = lay.nw();
        let ws = warm.map(|w| {
            let lambda: Vec<f64> = (0..m).map(|j| w.lambda[j] * obj_scale / con_scale[j]).collect();
            let mut zl = vec![0.0; nw];
            let mut zu = vec![0.0; nw];
            for i in 0..n {
                zl[i] = w.z_lower[i] * obj_scale;
                zu[i] = w.z_upper[i] * obj_scale;
            }
            for (k, &j) in lay.ineq.iter().enumerate() {
                zl[n + k] = (-lambda[j]).max(0.0);
                zu[n + k] = lambda[j].max(0.0);
            }
            (lambda, zl, zu)
        });
        let start = InitialIterate {
            x: &x0,
            s: None,
            lambda: ws.as_ref().map(|w| w.0.as_slice()),
            z_lower: ws.as_ref().map(|w| w.1.as_slice()),
            z_upper: ws.as_ref().map(|w| w.2.as_slice()),
            mu: warm.map(|w| w.mu.unwrap_or_else(|| warm_mu(lay, w, &opts))),
            bound_push: if warm.is_some() {
                opts.warm_start_bound_push
            } else {
                opts.bound_push
            },
        };
        let settings = RunSettings {
            options: &opts,
            limits,
            obj_scale,
            con_scale: &con_scale,
            is_restoration: false,
            start_time,
            iteration_offset: 0,
            needs_delta_c: analysis.needs_delta_c,
        };
        let mut restoration = Restoration {
            options: &opts,
            limits,
            con_scale: &con_scale,
            kkt: &mut self.kkt_restoration,
            start_time,
        };
        let result = Algorithm::new(lay, analysis.solver.as_mut(), settings, &mut stats).run(
            &mut scaled,
            &start,
            &mut NoMonitor,
            &mut |req| restoration.run(req),
        );
        analysis.needs_delta_c = result.needs_delta_c;
        drop(scaled);
        (layout.g_lower, layout.g_upper) = g_bounds;
        let mut status = match result.outcome {
            Outcome::Status(s) => s,
            Outcome::Stopped => Status::NumericalFailure,
        };
        // Report the point in the original bounds (IPOPT's honor_original_bounds) when that
        // does not worsen the constraint violation.
        let x_raw = result.w[..n].to_vec();
        let x_proj: Vec<f64> = (0..n)
            .map(|i| x_raw[i].max(layout.x_lower[i]).min(layout.x_upper[i]))
            .collect();
        let unit = vec![1.0; m];
        // Both buffers up front, so a solve allocates the same whichever point it reports.
        let (mut g_proj, mut g_raw) = (vec![0.0; m], vec![0.0; m]);
        let mut evaluate = |x: &[f64], g: &mut [f64]| -> Option<(f64, f64)> {
            let f = problem.objective(x).ok()?;
            problem.constraints(x, g).ok()?;
            let v = unscaled_violation(&layout, &unit, x, g);
            (f.is_finite() && v.is_finite()).then_some((f, v))
        };
        let same_bits = x_proj.iter().zip(&x_raw).all(|(a, b)| a.to_bits() == b.to_bits());
        let best = if same_bits {
            // Inside the bounds already: one point to evaluate.
            evaluate(&x_raw, &mut g_raw).map(|(f, v)| (x_raw, f, g_raw, v))
        } else {
            match (evaluate(&x_proj, &mut g_proj), evaluate(&x_raw, &mut g_raw)) {
                (Some(a), Some(b)) if b.1 < a.1 => Some((x_raw, b.0, g_raw, b.1)),
                (Some(a), _) => Some((x_proj, a.0, g_proj, a.1)),
                (None, Some(b)) => Some((x_raw, b.0, g_raw, b.1)),
                (None, None) => None,
            }
        };
        let Some((x, objective, g, violation)) = best else {
            return fail(Status::NumericalFailure, stats);
        };
        stats.iterations = result.iterations;
        stats.primal_infeasibility = violation;
        stats.total_seconds = start_time.elapsed().as_secs_f64();
        if (status == Status::Optimal && violation > opts.constr_viol_tol)
            || (status == Status::Acceptable && violation > opts.acceptable_constr_viol_tol)
        {
            // Never call a point optimal (or acceptable) that violates the constraints beyond
            // its tolerance.
            status = Status::NumericalFailure;
        }
        let lambda = (0..m)
            .map(|j| result.lambda[j] * con_scale[j] / obj_scale)
            .collect();
        let z_lower = (0..n).map(|i| result.z_lower[i] / obj_scale).collect();
        let z_upper = (0..n).map(|i| result.z_upper[i] / obj_scale).collect();
        Solution {
            status,
            x,
            objective,
            g,
            lambda,
            z_lower,
            z_upper,
            stats,
        }
    }
}

/// Barrier parameter for a warm start that gives none: the mean complementarity of the
/// variable bounds, within `[mu_min, mu_init]`.
fn warm_mu(layout: &Layout, w: &WarmStart, o: &Options) -> f64 {
    let mut sum = 0.0;
    let mut count = 0usize;
    for i in 0..layout.n {
        if layout.x_lower[i].is_finite() && layout.x_lower[i] < layout.x_upper[i] {
            sum += w.z_lower[i].abs() * (w.x[i] - layout.x_lower[i]).abs();
            count += 1;
        }
        if layout.x_upper[i].is_finite() && layout.x_lower[i] < layout.x_upper[i] {
            sum += w.z_upper[i].abs() * (layout.x_upper[i] - w.x[i]).abs();
            count += 1;
        }
    }
    let mean = if count > 0 { sum / count as f64 } else { 1e-6 };
    mean.max(o.mu_min).min(o.mu_init)
}

/// The solution of a solve that ended before it could iterate.
fn failed(status: Status, n: usize, m: usize, stats: Statistics) -> Solution {
    Solution {
        status,
        x: vec![f64::NAN; n],
        objective: f64::NAN,
        g: vec![f64::NAN; m],
        lambda: vec![0.0; m],
        z_lower: vec![0.0; n],
        z_upper: vec![0.0; n],
        stats,
    }
}

/// Solve `problem` once with `options` from its initial point; settings the solver refuses
/// ([`Options::check`]) are an `Err` naming the first bad one, and nothing is solved.
pub fn solve<P: Problem + ?Sized>(problem: &mut P, options: &Options) -> Result<Solution, OptionsError> {
    Ok(Solver::new(options.clone())?.solve(problem))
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

/// Whether every entry of `v` is finite. `x · 0` is NaN exactly for a non-finite `x`, and a NaN
/// survives any order of summation, so four independent sums (which vectorize) decide it.
/// (Public for callbacks that check their values the same way, as the gait problems do.)
#[inline]
pub fn all_finite(v: &[f64]) -> bool {
    let mut s = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for (si, &x) in s.iter_mut().zip(c) {
            *si += x * 0.0;
        }
    }
    for &x in tail {
        s[0] += x * 0.0;
    }
    !(s[0] + s[1] + s[2] + s[3]).is_nan()
}

#[cfg(test)]
mod tests {
    use super::layout::{Layout, StructureCache};
    use super::{all_finite, max_abs, KktCache};
    use crate::{EvalResult, LinearSolverKind, Problem, Statistics};

    /// `min x₀² + x₁²` subject to `0 ≤ x₀ + x₁ ≤ upper` (an equality when `upper` is 0), with
    /// the structure id `id`.
    struct Pair {
        id: Option<u64>,
        upper: f64,
    }

    impl Problem for Pair {
        fn num_variables(&self) -> usize {
            2
        }
        fn num_constraints(&self) -> usize {
            1
        }
        fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
            xl.fill(-10.0);
            xu.fill(10.0);
            (gl[0], gu[0]) = (0.0, self.upper);
        }
        fn initial_point(&self, x: &mut [f64]) {
            x.fill(1.0);
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (0, 1)]
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (1, 1)]
        }
        fn structure_id(&self) -> Option<u64> {
            self.id
        }
        fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
            Ok(x[0] * x[0] + x[1] * x[1])
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
            (g[0], g[1]) = (2.0 * x[0], 2.0 * x[1]);
            Ok(())
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
            g[0] = x[0] + x[1];
            Ok(())
        }
        fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) -> EvalResult {
            v.fill(1.0);
            Ok(())
        }
        fn hessian_values(&mut self, _: &[f64], s: f64, _: &[f64], h: &mut [f64]) -> EvalResult {
            h.fill(2.0 * s);
            Ok(())
        }
    }

    /// The KKT cache skips building the KKT structure exactly when the layout's triplets are
    /// the very ones of its analysis (a problem with a structure id, read once into the
    /// structure cache) with the same dimensions and inequalities; otherwise it builds the
    /// structure and compares it, and reuses the analysis only if it is the same.
    #[test]
    fn the_kkt_structure_is_built_only_when_it_may_differ() {
        let kind = LinearSolverKind::SparseLdltPivoting;
        let mut stats = Statistics::default();
        let mut prepare = |kkt: &mut KktCache, structures: &mut StructureCache, p: &Pair| {
            let lay = Layout::with_cache(p, structures).unwrap();
            kkt.prepare(kind, &lay, &mut stats).unwrap();
            (kkt.structures_built, kkt.analyses)
        };
        let (inequality, equality) = (1.0, 0.0);
        // Counts: (structures built, analyses).
        // With an id: built and analysed once, then skipped.
        let (mut kkt, mut structures) = (KktCache::default(), StructureCache::default());
        let p = Pair {
            id: Some(7),
            upper: inequality,
        };
        for _ in 0..4 {
            assert_eq!(prepare(&mut kkt, &mut structures, &p), (1, 1));
        }
        // The inequality made an equality under the same id: one slack fewer, a new analysis.
        let q = Pair {
            id: Some(7),
            upper: equality,
        };
        for _ in 0..2 {
            assert_eq!(prepare(&mut kkt, &mut structures, &q), (2, 2));
        }
        // Without an id: built (and compared) every time, the analysis reused.
        let (mut kkt, mut structures) = (KktCache::default(), StructureCache::default());
        let p = Pair {
            id: None,
            upper: inequality,
        };
        for k in 1..=4 {
            assert_eq!(prepare(&mut kkt, &mut structures, &p), (k, 1));
        }
    }

    #[test]
    fn all_finite_finds_any_infinity_or_nan() {
        assert!(all_finite(&[]));
        for len in 1..12 {
            let v: Vec<f64> = (0..len).map(|i| (i as f64 - 3.5) * 1e300).collect();
            assert!(all_finite(&v), "len {len}");
            for at in 0..len {
                for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                    let mut w = v.clone();
                    w[at] = bad;
                    assert!(!all_finite(&w), "len {len}, at {at}, {bad}");
                }
            }
        }
    }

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
