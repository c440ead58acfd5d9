//! Solving gaits: [`GaitSolver`], which solves gaits of one shape again and again, cold (through
//! the stages of its plan) or warm, and records them.

use std::time::Instant;

use nlp::{Problem, Status};

use crate::program::GaitProblem;
use crate::record::{knot_records, RawPoint, SolvedGait, Start};
use crate::verify::verify;
use crate::{GaitError, GaitSpec, GaitTargets, Model, ModelParams, Objective, Transcription};

/// Iteration limit of [`GaitSolver::polish`].
pub const POLISH_MAX_ITER: usize = 15;

/// Default solver settings for gait problems: IPOPT's defaults, except
/// - a tolerance of 1e-9, so the CoTs of the two models are resolved finely enough to compare;
/// - an initial barrier parameter of 1e-2: the guess is close to the optimum's scale, and over
///   the paper's ranges this takes 10–15 % fewer iterations than 0.1;
/// - a looser solve of each barrier problem (`barrier_tol_factor` 300 instead of 10) and a
///   faster superlinear decrease of `μ` (power 1.7 instead of 1.5): the barrier problems'
///   optima lie close together along the central path here, so solving each tightly only costs
///   iterations. Over 18 cold solves spanning the paper's ranges (both models) this takes 15 %
///   fewer iterations at 30 knots and 17 % fewer at 300, reaching the same optima.
pub fn default_solver_options() -> nlp::Options {
    nlp::Options {
        tol: 1e-9,
        mu_init: 1e-2,
        barrier_tol_factor: 300.0,
        mu_superlinear_decrease_power: 1.7,
        ..nlp::Options::default()
    }
}

/// Meshes of at least this many knots are solved cold by mesh continuation by default (see
/// [`GaitSolver::set_continuation`]).
pub const CONTINUATION_MIN_KNOTS: usize = 100;

/// Tolerance of the coarse solve of a mesh continuation (or the fine solve's, if looser): its
/// optimum only starts the fine solve, which differs from it by the discretization anyway, and
/// over the paper's range this saves about 10 % against solving it to the fine tolerance.
pub const CONTINUATION_COARSE_TOL: f64 = 1e-5;

/// Iteration limit of the fine solve of a mesh continuation: beyond it the interpolated start
/// is taken to be poor, and the fine mesh is solved directly from the guess instead.
pub const CONTINUATION_MAX_ITER: usize = 100;

/// The coarse mesh of a default mesh continuation: a fifth of the knots, at least 30. (From a
/// tenth, the fine solve is as fast in the median but some gaits with bang-bang leg
/// acceleration take twice as long as a direct solve.)
pub fn default_coarse_knots(knots: usize) -> Option<usize> {
    (knots >= CONTINUATION_MIN_KNOTS).then(|| (knots / 5).max(30))
}

/// Solves gaits of one shape (model and transcription) again and again, reusing the problem
/// structure and the solver's symbolic analysis. Keep one per thread in sweeps.
pub struct GaitSolver {
    problem: GaitProblem,
    solver: nlp::Solver,
    /// For the smoothed objective: the exact (slack) program on the same mesh, whose optimum
    /// starts the smoothed solve.
    exact: Option<Box<GaitSolver>>,
    /// For mesh continuation: the same program on a coarser mesh, whose optimum starts the
    /// cold solve.
    coarse: Option<Box<GaitSolver>>,
}

impl GaitSolver {
    /// A solver for `model` under `transcription` with solver settings `options`.
    pub fn new(
        model: Model,
        transcription: &Transcription,
        options: nlp::Options,
    ) -> Result<Self, GaitError> {
        transcription.validate()?;
        let problem = GaitProblem::new_unchecked(
            model,
            transcription,
            &ModelParams::default(),
            &GaitTargets::default(),
        );
        let exact = match transcription.objective {
            Objective::Smooth => {
                let slack = Transcription {
                    objective: Objective::Slack,
                    ..*transcription
                };
                Some(Box::new(Self::new(model, &slack, options.clone())?))
            }
            Objective::Slack => None,
        };
        let mut me = Self {
            problem,
            solver: nlp::Solver::new(options),
            exact,
            coarse: None,
        };
        // (The exact program of a smoothed one has its own default already.)
        if me.exact.is_none() {
            me.set_continuation(default_coarse_knots(transcription.knots))?;
        }
        Ok(me)
    }

    /// Solve cold gaits by mesh continuation from a mesh of `coarse_knots` (`None`: directly).
    ///
    /// On fine meshes the interior-point iterations grow with the mesh: where the optimum's
    /// positive power starts or stops, the slacks of `max(0, ·)` reach their bound one point
    /// per iteration. Solving on a coarse mesh first and starting the fine solve from its
    /// optimum, interpolated, places those switches within a coarse interval and saves about a
    /// third of the time at 300 knots. The coarse mesh is solved to the looser
    /// [`CONTINUATION_COARSE_TOL`], itself by continuation if it is fine enough for the default
    /// to apply. The coarse solve's iterations and seconds are included in the result; if it
    /// fails, or the fine solve does not converge within [`CONTINUATION_MAX_ITER`] iterations,
    /// the fine mesh is solved directly from the guess instead. With the smoothed objective
    /// the continuation applies to its exact (slack) first solve.
    ///
    /// The default is [`default_coarse_knots`]. `coarse_knots` must be at least 3 and fewer
    /// than this mesh's knots.
    pub fn set_continuation(&mut self, coarse_knots: Option<usize>) -> Result<(), GaitError> {
        let tr = *self.transcription();
        if let Some(exact) = self.exact.as_mut() {
            return exact.set_continuation(coarse_knots);
        }
        self.coarse = match coarse_knots {
            None => None,
            Some(c) if c < 3 || c >= tr.knots => {
                return Err(GaitError::InvalidParameter {
                    name: "coarse_knots",
                    value: c as f64,
                    allowed: "3 or more, and fewer than the mesh's knots",
                })
            }
            Some(c) => {
                let coarse = Transcription { knots: c, ..tr };
                Some(Box::new(Self::new(
                    self.model(),
                    &coarse,
                    self.solver.options().clone(),
                )?))
            }
        };
        Ok(())
    }

    /// Knots of the coarse mesh that starts cold solves (`None`: they start from the guess).
    pub fn continuation(&self) -> Option<usize> {
        match &self.exact {
            Some(exact) => exact.continuation(),
            None => self.coarse.as_ref().map(|c| c.transcription().knots),
        }
    }

    /// The model solved.
    pub fn model(&self) -> Model {
        self.problem.lay.model
    }

    /// The transcription used.
    pub fn transcription(&self) -> &Transcription {
        &self.problem.lay.transcription
    }

    /// Solver settings, to change between solves.
    pub fn options_mut(&mut self) -> &mut nlp::Options {
        self.solver.options_mut()
    }

    /// The program, set to the last gait solved or guessed.
    pub fn problem(&mut self) -> &mut GaitProblem {
        &mut self.problem
    }

    fn set(&mut self, params: &ModelParams, targets: &GaitTargets) -> Result<(), GaitError> {
        params.validate()?;
        targets.validate()?;
        self.problem.set_gait(params, targets);
        Ok(())
    }

    /// Solve from the cold-start guess. The solver's `max_iter` and `max_wall_time` bound all
    /// the stages of the solve together (mesh continuation, smoothed objective).
    ///
    /// With the smoothed objective, the exact (slack) program is solved first from the guess and
    /// the smoothed one from its optimum: a direct interior-point solve of the `ε = 1e-6`
    /// smoothing from the guess stalls in the near-kinks of the smoothed `max`. Iterations and
    /// seconds then count both solves; a failed exact solve falls back to the direct one.
    pub fn solve(&mut self, params: &ModelParams, targets: &GaitTargets) -> Result<SolvedGait, GaitError> {
        let budget = self.solver.options().clone();
        let result = self.solve_within(&budget, params, targets);
        *self.solver.options_mut() = budget;
        result
    }

    /// The stages of a cold solve, which share `budget`'s iteration and time limits.
    fn solve_within(
        &mut self,
        budget: &nlp::Options,
        params: &ModelParams,
        targets: &GaitTargets,
    ) -> Result<SolvedGait, GaitError> {
        // Iterations and seconds of the attempts before the direct solve.
        let mut spent = (0, 0.0);
        if let Some(exact) = self.exact.as_mut() {
            *exact.solver.options_mut() = budget.clone();
            let first = exact.solve(params, targets)?;
            spent = (first.iterations, first.solve_seconds);
            if first.is_optimal() {
                self.limit(budget, spent, usize::MAX);
                let mut g = self.solve_warm(params, targets, &first)?;
                g.start = Start::Cold;
                g.iterations += spent.0;
                g.solve_seconds += spent.1;
                g.continued_from = first.continued_from;
                return Ok(g);
            }
        }
        if let Some(coarse) = self.coarse.as_mut() {
            {
                let o = coarse.solver.options_mut();
                *o = budget.clone();
                o.tol = o.tol.max(CONTINUATION_COARSE_TOL);
            }
            let first = coarse.solve(params, targets)?;
            spent = (first.iterations, first.solve_seconds);
            if matches!(first.status, Status::Optimal | Status::Acceptable) {
                self.limit(budget, spent, CONTINUATION_MAX_ITER);
                // A start that cannot be mapped is a failed attempt like any other.
                if let Ok(mut g) = self.solve_warm(params, targets, &first) {
                    g.iterations += spent.0;
                    g.solve_seconds += spent.1;
                    if g.is_optimal() {
                        g.start = Start::Cold;
                        g.continued_from = Some(first.transcription.knots);
                        return Ok(g);
                    }
                    spent = (g.iterations, g.solve_seconds);
                }
            }
        }
        self.limit(budget, spent, usize::MAX);
        self.set(params, targets)?;
        let clock = Instant::now();
        let sol = self.solver.solve(&mut self.problem);
        let secs = clock.elapsed().as_secs_f64();
        let mut g = self.record(&sol, secs, Start::Cold);
        g.iterations += spent.0;
        g.solve_seconds += spent.1;
        Ok(g)
    }

    /// Set the solver to what is left of `budget`'s limits after `spent` (iterations,
    /// seconds), with at most `cap` iterations.
    fn limit(&mut self, budget: &nlp::Options, spent: (usize, f64), cap: usize) {
        let o = self.solver.options_mut();
        o.max_iter = budget.max_iter.saturating_sub(spent.0).min(cap);
        o.max_wall_time = (budget.max_wall_time - spent.1).max(0.0);
    }

    /// Solve warm-started from `from`, a gait with the same collocation method: of the same
    /// model, or an ASLIP gait for an AASLIP solve (the torque starts at zero) or vice versa (the
    /// torque is dropped), and with either objective (slacks are dropped, or started just above
    /// their terms). A gait on another mesh is interpolated onto this one in time, its
    /// multipliers rescaled to this mesh.
    pub fn solve_warm(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        from: &SolvedGait,
    ) -> Result<SolvedGait, GaitError> {
        self.set(params, targets)?;
        let warm = self.problem.warm_start_from(from)?;
        let clock = Instant::now();
        let sol = self.solver.solve_warm(&mut self.problem, &warm);
        let secs = clock.elapsed().as_secs_f64();
        Ok(self.record(&sol, secs, Start::Warm))
    }

    /// Re-solve a converged gait warm-started from itself with the tolerance tightened to `tol`
    /// (at most [`POLISH_MAX_ITER`] iterations). An interior-point optimum carries an error of
    /// about the number of active inequalities times the final barrier parameter; polishing cuts
    /// it, typically in one or two iterations, which matters when two optima are compared (the
    /// ankle utility). Returns the polished gait (iterations and seconds include both solves)
    /// if that solve converged, `None` otherwise or if `gait` had not converged.
    pub fn polish(&mut self, gait: &SolvedGait, tol: f64) -> Result<Option<SolvedGait>, GaitError> {
        if !gait.is_optimal() {
            return Ok(None);
        }
        let saved = self.solver.options().clone();
        {
            let o = self.solver.options_mut();
            o.tol = tol;
            o.max_iter = POLISH_MAX_ITER;
        }
        let result = self.solve_warm(&gait.params, &gait.targets(), gait);
        *self.solver.options_mut() = saved;
        let mut q = result?;
        if !q.is_optimal() {
            return Ok(None);
        }
        q.iterations += gait.iterations;
        q.solve_seconds += gait.solve_seconds;
        q.start = gait.start;
        q.continued_from = gait.continued_from;
        q.polished = true;
        Ok(Some(q))
    }

    /// The cold-start guess for a gait, as a record (status `invalid_problem`, zero iterations),
    /// to inspect or plot.
    pub fn guess(&mut self, params: &ModelParams, targets: &GaitTargets) -> Result<SolvedGait, GaitError> {
        self.set(params, targets)?;
        let x = self.problem.start.clone();
        let sol = nlp::Solution {
            status: Status::InvalidProblem,
            objective: f64::NAN,
            g: Vec::new(),
            lambda: vec![0.0; self.problem.num_constraints()],
            z_lower: vec![0.0; x.len()],
            z_upper: vec![0.0; x.len()],
            x,
            stats: nlp::Statistics::default(),
        };
        Ok(self.record(&sol, 0.0, Start::Cold))
    }

    fn record(&mut self, sol: &nlp::Solution, secs: f64, start: Start) -> SolvedGait {
        let p = &mut self.problem;
        let (lay, ctx) = (p.lay.clone(), p.ctx);
        let x = &sol.x;
        let ok = x.len() == lay.n && x.iter().all(|v| v.is_finite());
        let (energy, distance, stance_time) = if ok {
            (x[lay.idx_e], x[lay.idx_d], x[lay.idx_t])
        } else {
            (f64::NAN, f64::NAN, f64::NAN)
        };
        let cot = energy / (ctx.params.mass * ctx.params.gravity * distance);
        let knots = if ok {
            p.outputs_at(x)
                .map_or_else(Vec::new, |outs| knot_records(&lay, x, &outs))
        } else {
            Vec::new()
        };
        let verification = if ok { verify(&lay, &ctx, x) } else { None };
        let max_constraint_violation = if ok { p.max_violation(x) } else { f64::INFINITY };
        SolvedGait {
            model: lay.model,
            status: sol.status,
            cot,
            energy,
            distance,
            stance_time,
            apex_height: ctx.targets.apex_height,
            apex_velocity: ctx.targets.apex_velocity,
            alpha: ctx.targets.alpha,
            params: ctx.params,
            transcription: lay.transcription,
            iterations: sol.stats.iterations,
            solve_seconds: secs,
            max_constraint_violation,
            start,
            polished: false,
            continued_from: None,
            verification,
            knots,
            solver_stats: sol.stats.clone(),
            raw: RawPoint {
                x: sol.x.clone(),
                lambda: sol.lambda.clone(),
                z_lower: sol.z_lower.clone(),
                z_upper: sol.z_upper.clone(),
            },
        }
    }
}

/// Solve one gait from the cold-start guess with default solver settings.
pub fn solve(spec: &GaitSpec) -> Result<SolvedGait, GaitError> {
    spec.validate()?;
    GaitSolver::new(spec.model, &spec.transcription, default_solver_options())?
        .solve(&spec.params, &spec.targets)
}

/// Solve one gait warm-started from `from` with default solver settings.
pub fn solve_warm(spec: &GaitSpec, from: &SolvedGait) -> Result<SolvedGait, GaitError> {
    spec.validate()?;
    GaitSolver::new(spec.model, &spec.transcription, default_solver_options())?.solve_warm(
        &spec.params,
        &spec.targets,
        from,
    )
}
