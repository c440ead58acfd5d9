//! The interior-point solver: set-up, scaling, the main run and the mapping of results.

mod core;
mod resto;
mod scaled;

use std::time::Instant;

use self::core::{unscaled_violation, Core, Layout, NoMonitor, Outcome, RunSettings, Start};
use self::resto::Restoration;
use self::scaled::Scaled;
use crate::kkt::{DenseBunchKaufman, KktSolver, SparseLdlt};
use crate::{LinearSolverKind, Options, Problem, Solution, Statistics, Status, WarmStart};

/// A KKT solver with the structure it analysed.
pub(crate) struct Analysis {
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
    pub solver: Box<dyn KktSolver + Send>,
    /// The matrix was found structurally singular without the `δc` regularization (a constraint
    /// ordered before its variables), so later solves start with it instead of rediscovering it
    /// by a failed factorization.
    pub needs_delta_c: bool,
}

/// The analysis kept between solves, if any.
pub(crate) type CachedKkt = Option<Analysis>;

/// An interior-point solver. Keep one per problem shape: it reuses the symbolic analysis of the
/// KKT matrix (and of the restoration phase's) across solves of problems with the same structure,
/// and whether that structure needs the `δc` regularization from the start (known from the
/// first matrix of a solve, so it does not depend on which problems were solved before).
pub struct Solver {
    options: Options,
    kkt: CachedKkt,
    kkt_restoration: CachedKkt,
}

impl Solver {
    /// A solver with the given settings.
    pub fn new(options: Options) -> Self {
        Self {
            options,
            kkt: None,
            kkt_restoration: None,
        }
    }

    /// The settings.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// The settings, to change between solves.
    pub fn options_mut(&mut self) -> &mut Options {
        &mut self.options
    }

    /// Solve from the problem's initial point.
    pub fn solve<P: Problem + ?Sized>(&mut self, problem: &mut P) -> Solution {
        self.run(problem, None)
    }

    /// Solve from a warm start (primal point, multipliers and barrier parameter), typically the
    /// solution of a neighbouring problem.
    pub fn solve_warm<P: Problem + ?Sized>(&mut self, problem: &mut P, warm: &WarmStart) -> Solution {
        self.run(problem, Some(warm))
    }

    fn make_kkt(kind: LinearSolverKind) -> Box<dyn KktSolver + Send> {
        match kind {
            LinearSolverKind::SparseLdlt => Box::new(SparseLdlt::default()),
            LinearSolverKind::DenseBunchKaufman => Box::new(DenseBunchKaufman::default()),
        }
    }

    fn run<P: Problem + ?Sized>(&mut self, problem: &mut P, warm: Option<&WarmStart>) -> Solution {
        let start_time = Instant::now();
        let n = problem.num_variables();
        let m = problem.num_constraints();
        let mut stats = Statistics::default();
        let fail = |status: Status, stats: Statistics| Solution {
            status,
            x: vec![f64::NAN; n],
            objective: f64::NAN,
            g: vec![f64::NAN; m],
            lambda: vec![0.0; m],
            z_lower: vec![0.0; n],
            z_upper: vec![0.0; n],
            stats,
        };
        if let Err(e) = self.options.check() {
            if self.options.print_log {
                eprintln!("invalid options: {e}");
            }
            return fail(Status::InvalidProblem, stats);
        }
        let layout = match Layout::new(&*problem) {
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
            &layout.jac_rows,
            opts.nlp_scaling_max_gradient,
            1e-8,
        );
        // The scaled problem's layout: the same structure, with the constraint bounds scaled.
        let lay = layout.scaled(&scaled.con_scale);
        let (dim, rows, cols) = lay.kkt_structure();
        let reuse = matches!(&self.kkt, Some(a) if a.rows == rows && a.cols == cols);
        if !reuse {
            let t = Instant::now();
            let mut solver = Self::make_kkt(opts.linear_solver);
            let ok = solver.analyze(dim, &rows, &cols).is_ok();
            stats.factor_seconds += t.elapsed().as_secs_f64();
            if !ok {
                self.kkt = None;
                return fail(Status::NumericalFailure, stats);
            }
            self.kkt = Some(Analysis {
                rows,
                cols,
                solver,
                needs_delta_c: false,
            });
        }
        let obj_scale = scaled.obj_scale;
        let con_scale = scaled.con_scale.clone();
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
        let start = Start {
            x: &x0,
            s: None,
            lambda: ws.as_ref().map(|w| w.0.as_slice()),
            z_lower: ws.as_ref().map(|w| w.1.as_slice()),
            z_upper: ws.as_ref().map(|w| w.2.as_slice()),
            mu: warm.map(|w| w.mu.unwrap_or_else(|| warm_mu(&layout, w, &opts))),
            bound_push: if warm.is_some() {
                opts.warm_start_bound_push
            } else {
                opts.bound_push
            },
        };
        let Some(analysis) = self.kkt.as_mut() else {
            return fail(Status::NumericalFailure, stats);
        };
        let settings = RunSettings {
            options: &opts,
            obj_scale,
            con_scale: &con_scale,
            is_restoration: false,
            start_time,
            iteration_offset: 0,
            needs_delta_c: analysis.needs_delta_c,
        };
        let kind = opts.linear_solver;
        let make = move || Self::make_kkt(kind);
        let mut restoration = Restoration {
            options: &opts,
            con_scale: &con_scale,
            kkt: &mut self.kkt_restoration,
            make_kkt: &make,
            start_time,
        };
        let result = Core::new(&lay, analysis.solver.as_mut(), settings, &mut stats).run(
            &mut scaled,
            &start,
            &mut NoMonitor,
            &mut |req| restoration.run(req),
        );
        analysis.needs_delta_c = result.needs_delta_c;
        drop(scaled);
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
        let mut evaluate = |x: &[f64]| -> Option<(f64, Vec<f64>, f64)> {
            let f = problem.objective(x).ok()?;
            let mut g = vec![0.0; m];
            problem.constraints(x, &mut g).ok()?;
            let v = unscaled_violation(&layout, &unit, x, &g);
            (f.is_finite() && v.is_finite()).then_some((f, g, v))
        };
        let best = match (evaluate(&x_proj), evaluate(&x_raw)) {
            (Some(a), Some(b)) if b.2 < a.2 => Some((x_raw, b)),
            (Some(a), _) => Some((x_proj, a)),
            (None, Some(b)) => Some((x_raw, b)),
            (None, None) => None,
        };
        let Some((x, (objective, g, violation))) = best else {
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

/// Solve `problem` once with `options` from its initial point.
pub fn solve<P: Problem + ?Sized>(problem: &mut P, options: &Options) -> Solution {
    Solver::new(options.clone()).solve(problem)
}
