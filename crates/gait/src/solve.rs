//! Solving gaits: [`GaitSolver`] and the solved-gait record.

use std::collections::HashMap;
use std::time::Instant;

use nlp::{Problem, Status, WarmStart};
use serde::{Deserialize, Serialize};

use crate::physics::{self, State};
use crate::simulate::{self, Tolerances};
use crate::transcription::{
    build_rows, local, out, point_outputs, Ctx, GaitProblem, Layout, PointVars, RowKey, Rows,
};
use crate::{GaitError, GaitSpec, GaitTargets, Method, Model, ModelParams, Objective, Transcription};

/// Serialize a solver status as its lowercase word (`"optimal"`, `"infeasible"`, …).
pub mod status_word {
    use nlp::Status;
    use serde::{Deserialize, Deserializer, Serializer};

    const ALL: [Status; 9] = [
        Status::Optimal,
        Status::Acceptable,
        Status::LocallyInfeasible,
        Status::RestorationFailed,
        Status::IterationLimit,
        Status::TimeLimit,
        Status::Diverging,
        Status::NumericalFailure,
        Status::InvalidProblem,
    ];

    /// Write the status word.
    pub fn serialize<S: Serializer>(status: &Status, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(status.as_str())
    }

    /// Read a status word.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Status, D::Error> {
        let word = String::deserialize(d)?;
        parse(&word).ok_or_else(|| serde::de::Error::custom(format!("unknown status {word:?}")))
    }

    /// The status of a word.
    pub fn parse(word: &str) -> Option<Status> {
        ALL.into_iter().find(|s| s.as_str() == word)
    }
}

/// How a solve was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Start {
    /// From the guess built from the targets.
    Cold,
    /// From another solved gait (of either model, on this or another mesh).
    Warm,
}

/// One knot of a solved gait.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KnotRecord {
    /// Time since touchdown.
    pub t: f64,
    /// Horizontal body position relative to the foot.
    pub x: f64,
    /// Body height.
    pub y: f64,
    /// Horizontal velocity.
    pub vx: f64,
    /// Vertical velocity.
    pub vy: f64,
    /// Leg-spring set point.
    pub r0: f64,
    /// Its rate.
    pub r0_dot: f64,
    /// Leg actuator acceleration (the control).
    pub r0_ddot: f64,
    /// Ankle torque (zero for the ASLIP).
    pub tau: f64,
    /// Leg force.
    pub leg_force: f64,
    /// Centre of pressure `−τ r / (F y)` (zero where both `F` and `τ` vanish).
    pub cop: f64,
}

/// The optimized gait replayed by simulation: how well the collocation solution satisfies the
/// continuous dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    /// Apex height reached after liftoff (simulated stance, then ballistic flight) minus the
    /// target.
    pub apex_height_error: f64,
    /// Horizontal velocity at that apex minus the target.
    pub apex_velocity_error: f64,
    /// Largest absolute difference between a simulated state component and the knot's.
    pub max_state_deviation: f64,
    /// Integrator steps taken.
    pub steps: usize,
    /// Integrator tolerances.
    pub tolerances: Tolerances,
}

/// The raw optimizer point, enough to warm-start a neighbouring solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct RawPoint {
    /// Primal variables.
    pub x: Vec<f64>,
    /// Constraint multipliers.
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers.
    pub z_lower: Vec<f64>,
    /// Upper-bound multipliers.
    pub z_upper: Vec<f64>,
}

/// A solved (or attempted) gait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolvedGait {
    /// Which model.
    pub model: Model,
    /// How the solve ended (`"optimal"` when converged).
    #[serde(with = "status_word")]
    pub status: Status,
    /// Cost of transport `E / (m g d)`.
    pub cot: f64,
    /// Energy per stride `E`.
    pub energy: f64,
    /// Apex-to-apex distance `d`.
    pub distance: f64,
    /// Stance time `T`.
    pub stance_time: f64,
    /// Target apex height.
    pub apex_height: f64,
    /// Target apex velocity.
    pub apex_velocity: f64,
    /// Cost weight.
    pub alpha: f64,
    /// Model parameters.
    pub params: ModelParams,
    /// Transcription settings.
    pub transcription: Transcription,
    /// Solver iterations.
    pub iterations: usize,
    /// Wall-clock seconds in the solver.
    pub solve_seconds: f64,
    /// Largest violation of any constraint or bound at the returned point.
    pub max_constraint_violation: f64,
    /// How the solve was started.
    pub start: Start,
    /// Whether the result was polished by a warm re-solve at a tighter tolerance (see
    /// [`GaitSolver::polish`]); iterations and seconds then include both solves.
    #[serde(default)]
    pub polished: bool,
    /// Knots of the coarser mesh whose optimum started this cold solve (mesh continuation,
    /// see [`GaitSolver::set_continuation`]); iterations and seconds then include that solve.
    #[serde(default)]
    pub continued_from: Option<usize>,
    /// Simulation check of the result (absent if the simulation failed).
    pub verification: Option<Verification>,
    /// One record per knot.
    pub knots: Vec<KnotRecord>,
    /// The solver's counters and timings (evaluations, factorizations, time per phase).
    pub solver_stats: nlp::Statistics,
    /// The optimizer's point and multipliers.
    pub raw: RawPoint,
}

impl SolvedGait {
    /// Whether the solve converged.
    pub fn is_optimal(&self) -> bool {
        self.status.is_optimal()
    }

    /// The targets the gait was solved for.
    pub fn targets(&self) -> GaitTargets {
        GaitTargets {
            apex_height: self.apex_height,
            apex_velocity: self.apex_velocity,
            alpha: self.alpha,
        }
    }

    /// The full problem specification.
    pub fn spec(&self) -> GaitSpec {
        GaitSpec {
            model: self.model,
            params: self.params,
            targets: self.targets(),
            transcription: self.transcription,
        }
    }
}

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
            solver: nlp::Solver::new(options)?,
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

    /// Solver settings.
    pub fn options(&self) -> &nlp::Options {
        self.solver.options()
    }

    /// Replace the solver settings between solves.
    pub fn set_options(&mut self, options: nlp::Options) -> Result<(), GaitError> {
        Ok(self.solver.set_options(options)?)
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
        self.solver.set_options(budget)?;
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
            exact.solver.set_options(budget.clone())?;
            let first = exact.solve(params, targets)?;
            spent = (first.iterations, first.solve_seconds);
            if first.is_optimal() {
                self.limit(budget, spent, usize::MAX)?;
                let mut g = self.solve_warm(params, targets, &first)?;
                g.start = Start::Cold;
                g.iterations += spent.0;
                g.solve_seconds += spent.1;
                g.continued_from = first.continued_from;
                return Ok(g);
            }
        }
        if let Some(coarse) = self.coarse.as_mut() {
            coarse.solver.set_options(nlp::Options {
                tol: budget.tol.max(CONTINUATION_COARSE_TOL),
                ..budget.clone()
            })?;
            let first = coarse.solve(params, targets)?;
            spent = (first.iterations, first.solve_seconds);
            if matches!(first.status, Status::Optimal | Status::Acceptable) {
                self.limit(budget, spent, CONTINUATION_MAX_ITER)?;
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
        self.limit(budget, spent, usize::MAX)?;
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
    fn limit(&mut self, budget: &nlp::Options, spent: (usize, f64), cap: usize) -> Result<(), GaitError> {
        Ok(self.solver.set_options(nlp::Options {
            max_iter: budget.max_iter.saturating_sub(spent.0).min(cap),
            max_wall_time: (budget.max_wall_time - spent.1).max(0.0),
            ..self.solver.options().clone()
        })?)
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
        let warm = self.problem.map_warm_start(from)?;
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
        self.solver.set_options(nlp::Options {
            tol,
            max_iter: POLISH_MAX_ITER,
            ..saved.clone()
        })?;
        let result = self.solve_warm(&gait.params, &gait.targets(), gait);
        self.solver.set_options(saved)?;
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
        let knots = if ok { knot_records(&lay, p, x) } else { Vec::new() };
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

fn knot_records(lay: &Layout, p: &mut GaitProblem, x: &[f64]) -> Vec<KnotRecord> {
    let Some(outs) = p.outputs_at(x) else {
        return Vec::new();
    };
    let t_total = x[lay.idx_t];
    (0..lay.transcription.knots)
        .map(|k| {
            let pt = lay.knot_point(k);
            let v = &x[pt * lay.nvp..(pt + 1) * lay.nvp];
            let tau = lay.tau.map_or(0.0, |i| v[i]);
            let st = State::from_array([v[0], v[1], v[2], v[3], v[4], v[5]]);
            let f = outs[pt][out::FORCE];
            KnotRecord {
                t: t_total * lay.time_fraction(pt),
                x: st.x,
                y: st.y,
                vx: st.vx,
                vy: st.vy,
                r0: st.r0,
                r0_dot: st.r0_dot,
                r0_ddot: v[local::U],
                tau,
                leg_force: f,
                cop: physics::centre_of_pressure(&st, f, tau),
            }
        })
        .collect()
}

/// Controls `(u, τ)` at time `t`, interpolated as the transcription assumes: linearly between
/// knots (trapezoid), quadratically through knot, midpoint, knot (Hermite–Simpson).
pub(crate) fn controls_at(lay: &Layout, x: &[f64], t: f64) -> (f64, f64) {
    let t_total = x[lay.idx_t];
    let intervals = lay.transcription.knots - 1;
    let s = (t / t_total * intervals as f64).clamp(0.0, intervals as f64);
    let k = (s.floor() as usize).min(intervals - 1);
    let frac = s - k as f64;
    let ctrl = |pt: usize| {
        let v = &x[pt * lay.nvp..(pt + 1) * lay.nvp];
        (v[local::U], lay.tau.map_or(0.0, |i| v[i]))
    };
    match lay.transcription.method {
        Method::Trapezoid => {
            let (a, b) = (ctrl(k), ctrl(k + 1));
            (a.0 + (b.0 - a.0) * frac, a.1 + (b.1 - a.1) * frac)
        }
        Method::HermiteSimpson => {
            let (a, m, b) = (ctrl(2 * k), ctrl(2 * k + 1), ctrl(2 * k + 2));
            let la = (2.0 * frac - 1.0) * (frac - 1.0);
            let lm = 4.0 * frac * (1.0 - frac);
            let lb = frac * (2.0 * frac - 1.0);
            (a.0 * la + m.0 * lm + b.0 * lb, a.1 * la + m.1 * lm + b.1 * lb)
        }
    }
}

/// Replay the stance by simulation from the touchdown knot, knot to knot, then fly to the apex.
pub(crate) fn verify(lay: &Layout, ctx: &Ctx, x: &[f64]) -> Option<Verification> {
    let tol = Tolerances::default();
    let t_total = x[lay.idx_t];
    let knot_state = |k: usize| {
        let pt = lay.knot_point(k);
        let v = &x[pt * lay.nvp..pt * lay.nvp + 6];
        State::from_array([v[0], v[1], v[2], v[3], v[4], v[5]])
    };
    let intervals = lay.transcription.knots - 1;
    let mut s = knot_state(0);
    let mut worst = 0.0f64;
    let mut steps = 0;
    for k in 0..intervals {
        let t0 = t_total * k as f64 / intervals as f64;
        let t1 = t_total * (k + 1) as f64 / intervals as f64;
        // Controls sampled inside this interval, so its own interpolant is used at both ends.
        let ctrl = |t: f64| controls_at(lay, x, t.clamp(t0 + 1e-12 * (t1 - t0), t1 - 1e-12 * (t1 - t0)));
        let (next, n) = simulate::simulate_stance(&ctx.params, &s, ctrl, t0, t1, tol).ok()?;
        steps += n;
        s = next;
        let knot = knot_state(k + 1);
        for (a, b) in s.to_array().iter().zip(knot.to_array()) {
            worst = worst.max((a - b).abs());
        }
    }
    Some(Verification {
        apex_height_error: physics::ballistic_apex_height(&ctx.params, &s) - ctx.targets.apex_height,
        apex_velocity_error: s.vx - ctx.targets.apex_velocity,
        max_state_deviation: worst,
        steps,
        tolerances: tol,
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
    /// [`GaitSolver::solve_warm`] for what may differ).
    pub fn warm_start_from(&self, from: &SolvedGait) -> Result<WarmStart, GaitError> {
        self.map_warm_start(from)
    }

    /// The starting point of a warm start from `from`, mapped into this program's layout.
    pub(crate) fn map_warm_start(&self, from: &SolvedGait) -> Result<WarmStart, GaitError> {
        let (a, b) = (&from.transcription, &self.lay.transcription);
        // A record read from a file may hold any mesh.
        a.validate()?;
        if a.method != b.method {
            return Err(GaitError::WarmStartMismatch {
                reason: format!(
                    "it uses {} collocation; this solve uses {} collocation",
                    a.method.as_str(),
                    b.method.as_str()
                ),
            });
        }
        let src = Layout::new(from.model, a);
        let mut src_rows = Rows::default();
        build_rows(
            &src,
            &Ctx {
                params: from.params,
                targets: from.targets(),
                ..self.ctx
            },
            &mut src_rows,
        );
        let raw = &from.raw;
        let (n_src, m_src) = (src.n, src_rows.lower.len());
        if raw.x.len() != n_src
            || raw.lambda.len() != m_src
            || raw.z_lower.len() != n_src
            || raw.z_upper.len() != n_src
        {
            return Err(GaitError::WarmStartMismatch {
                reason: "its raw point does not match its own model and transcription".into(),
            });
        }
        if raw
            .x
            .iter()
            .chain(&raw.lambda)
            .chain(&raw.z_lower)
            .chain(&raw.z_upper)
            .any(|v| !v.is_finite())
        {
            return Err(GaitError::WarmStartMismatch {
                reason: "its raw point is not finite".into(),
            });
        }
        let lay = &self.lay;
        let mut x = vec![0.0; lay.n];
        let mut zl = vec![0.0; lay.n];
        let mut zu = vec![0.0; lay.n];
        // Variables: shared ones copied; τ starts at zero; a slack the source lacks starts just
        // above its term, with the bound multiplier that makes its dual residual vanish.
        let map_local = |l: usize| -> Option<usize> {
            if l <= local::U {
                Some(l)
            } else if Some(l) == lay.tau {
                src.tau
            } else if Some(l) == lay.s_leg {
                src.s_leg
            } else if Some(l) == lay.s_ankle {
                src.s_ankle
            } else {
                None
            }
        };
        let src_t = raw.x[src.idx_t];
        let index: HashMap<RowKey, usize> = src_rows.keys.iter().enumerate().map(|(i, k)| (*k, i)).collect();
        let mesh = MeshMap::new(&src, lay);
        let lambda_e = index.get(&RowKey::Energy).map_or(0.0, |&r| raw.lambda[r]) * mesh.ratio;
        for pt in 0..lay.points {
            let (s0, s1, w) = mesh.point(pt);
            let mix = |v: &[f64], sl: usize| (1.0 - w) * v[src.var(s0, sl)] + w * v[src.var(s1, sl)];
            for l in 0..lay.nvp {
                if let Some(sl) = map_local(l) {
                    let dst = lay.var(pt, l);
                    x[dst] = mix(&raw.x, sl);
                    zl[dst] = mesh.bound(pt, l, sl, &raw.z_lower);
                    zu[dst] = mesh.bound(pt, l, sl, &raw.z_upper);
                }
            }
            let new_slacks: Vec<(usize, usize)> = [(lay.s_leg, out::GAP_LEG), (lay.s_ankle, out::GAP_ANKLE)]
                .into_iter()
                .filter_map(|(l, o)| l.filter(|&l| map_local(l).is_none()).map(|l| (l, o)))
                .collect();
            if !new_slacks.is_empty() {
                let base = pt * lay.nvp;
                for &(l, _) in &new_slacks {
                    x[base + l] = 0.0;
                }
                let v: PointVars<f64> = lay.point_vars(&x[base..base + lay.nvp], |x, _| x);
                let o = point_outputs(&self.ctx, &v);
                for (l, gap) in new_slacks {
                    // With the slack at zero the gap row is −term.
                    x[base + l] = (-o[gap]).max(0.0) + 1e-6;
                    zl[base + l] = (-lambda_e * src_t * lay.cost_weight(pt)).max(1e-8);
                }
            }
        }
        for (d, s) in [
            (lay.idx_t, src.idx_t),
            (lay.idx_e, src.idx_e),
            (lay.idx_d, src.idx_d),
        ] {
            x[d] = raw.x[s];
            zl[d] = raw.z_lower[s] * mesh.ratio;
            zu[d] = raw.z_upper[s] * mesh.ratio;
        }
        if src != *lay {
            // Another layout: restate the energy so that its defining row holds at the start.
            let mut energy = 0.0;
            for pt in 0..lay.points {
                let base = pt * lay.nvp;
                let v: PointVars<f64> = lay.point_vars(&x[base..base + lay.nvp], |x, _| x);
                energy += lay.cost_weight(pt) * point_outputs(&self.ctx, &v)[out::RHO];
            }
            x[lay.idx_e] = src_t * energy;
        }
        let lambda = self
            .rows
            .keys
            .iter()
            .map(|k| mesh.multiplier(*k, &|k| index.get(&k).map(|&i| raw.lambda[i])))
            .collect();
        Ok(WarmStart {
            x,
            lambda,
            z_lower: zl,
            z_upper: zu,
            mu: None,
        })
    }
}

/// How a gait on one mesh maps onto another of the same collocation method: points by their
/// time fraction, linearly interpolated, and multipliers by the kind of row.
///
/// The objective is scaled by the number of intervals, so the multipliers of conditions stated
/// once per program (boundary conditions and bounds, energy, distance) and of the dynamics
/// defects (the discrete costate) grow with it and are rescaled; those of Hermite–Simpson's
/// midpoint rows (an interval's length times the costate) do not. Those of conditions at every
/// point (path bounds, slack gaps, control bounds) carry that point's share of the quadrature:
/// they are interpolated as densities, divided by the source point's weight and multiplied by
/// the destination point's.
struct MeshMap<'a> {
    src: &'a Layout,
    dst: &'a Layout,
    /// Ratio of the destination's intervals to the source's.
    ratio: f64,
}

impl<'a> MeshMap<'a> {
    fn new(src: &'a Layout, dst: &'a Layout) -> Self {
        let (si, di) = (src.transcription.knots - 1, dst.transcription.knots - 1);
        Self {
            src,
            dst,
            ratio: di as f64 / si as f64,
        }
    }

    fn same(&self) -> bool {
        self.src.points == self.dst.points
    }

    /// The source points around destination point `p`, and the weight of the second.
    fn point(&self, p: usize) -> (usize, usize, f64) {
        let (nd, ns) = (self.dst.points, self.src.points);
        // In integers, so that points the meshes share (all, on the same mesh) map exactly.
        let (num, den) = (p * (ns - 1), nd - 1);
        let j = (num / den).min(ns - 2);
        (j, j + 1, (num - j * den) as f64 / den as f64)
    }

    /// The source intervals around destination interval `k` (by their midpoints).
    fn interval(&self, k: usize) -> (usize, usize, f64) {
        let (di, si) = (self.dst.transcription.knots - 1, self.src.transcription.knots - 1);
        if di == si || si < 2 {
            return (k.min(si - 1), k.min(si - 1), 0.0);
        }
        // Midpoint positions: destination `(k + ½) / di` is source interval `(2k + 1) si / (2 di) − ½`.
        let (num, den) = (((2 * k + 1) * si).saturating_sub(di), 2 * di);
        let j = (num / den).min(si - 2);
        (j, j + 1, ((num - j * den) as f64 / den as f64).min(1.0))
    }

    /// Point `p`'s quadrature weight relative to an interior trapezoid point.
    fn weight(lay: &Layout, p: usize) -> f64 {
        lay.cost_weight(p) * (lay.transcription.knots - 1) as f64
    }

    /// A per-point multiplier at destination point `p`, from the source's `of(point)` (`None`
    /// where the source has no such condition).
    fn density(&self, p: usize, of: impl Fn(usize) -> Option<f64>) -> f64 {
        let (a, b, w) = self.point(p);
        let d = |q: usize| of(q).map(|v| v / Self::weight(self.src, q));
        let v = match (d(a), d(b)) {
            (Some(x), Some(y)) => (1.0 - w) * x + w * y,
            (Some(x), None) => x,
            (None, Some(y)) => y,
            (None, None) => 0.0,
        };
        v * Self::weight(self.dst, p)
    }

    /// The bound multiplier of destination variable `l` (a source variable `sl`) at point `p`.
    fn bound(&self, p: usize, l: usize, sl: usize, z: &[f64]) -> f64 {
        if self.same() {
            return z[self.src.var(p, sl)];
        }
        let (last_d, last_s) = (self.dst.points - 1, self.src.points - 1);
        // The bounds on the touchdown and liftoff states are boundary conditions.
        let boundary =
            |l: usize, q: usize, last: usize| (l == local::X || l == local::VY) && (q == 0 || q == last);
        if boundary(l, p, last_d) {
            let q = if p == 0 { 0 } else { last_s };
            return z[self.src.var(q, sl)] * self.ratio;
        }
        self.density(p, |q| (!boundary(sl, q, last_s)).then(|| z[self.src.var(q, sl)]))
    }

    /// The multiplier of destination row `key`, from the source's multipliers `of` (zero for a
    /// row the source lacks).
    fn multiplier(&self, key: RowKey, of: &dyn Fn(RowKey) -> Option<f64>) -> f64 {
        let (last_d, last_s) = (self.dst.points - 1, self.src.points - 1);
        if self.same() {
            return of(key).unwrap_or(0.0);
        }
        match key {
            RowKey::Radius(p) => self.density(p, |q| of(RowKey::Radius(q))),
            // The last force row is the liftoff condition.
            RowKey::Force(p) if p == last_d => of(RowKey::Force(last_s)).unwrap_or(0.0) * self.ratio,
            RowKey::Force(p) => self.density(p, |q| (q != last_s).then(|| of(RowKey::Force(q))).flatten()),
            RowKey::CopLo(p) => self.density(p, |q| of(RowKey::CopLo(q))),
            RowKey::CopHi(p) => self.density(p, |q| of(RowKey::CopHi(q))),
            RowKey::TauZero(_) => of(RowKey::TauZero(last_s)).unwrap_or(0.0) * self.ratio,
            RowKey::GapLeg(p) => self.density(p, |q| of(RowKey::GapLeg(q))),
            RowKey::GapAnkle(p) => self.density(p, |q| of(RowKey::GapAnkle(q))),
            RowKey::Defect(k, i, part) => {
                let (a, b, w) = self.interval(k);
                let x = of(RowKey::Defect(a, i, part)).unwrap_or(0.0);
                let y = of(RowKey::Defect(b, i, part)).unwrap_or(0.0);
                // Hermite–Simpson's midpoint rows weigh the interval's length times a costate
                // (which grows with the intervals): they do not change with the mesh.
                let scale = if part == 1 { 1.0 } else { self.ratio };
                ((1.0 - w) * x + w * y) * scale
            }
            other => of(other).unwrap_or(0.0) * self.ratio,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(knots: usize, method: Method) -> Transcription {
        Transcription {
            knots,
            method,
            ..Transcription::default()
        }
    }

    /// The nominal gait of `model`, solved cold on `tr`.
    fn nominal(model: Model, tr: &Transcription) -> SolvedGait {
        let g = GaitSolver::new(model, tr, default_solver_options())
            .and_then(|mut s| s.solve(&ModelParams::default(), &GaitTargets::default()))
            .unwrap();
        assert!(g.is_optimal());
        g
    }

    /// Multipliers mapped from a coarse mesh are near the fine mesh's own, kind by kind: the
    /// once-per-program and defect rows rescaled by the ratio of intervals, Hermite–Simpson's
    /// midpoint rows not, the per-point rows as densities.
    #[test]
    fn mapped_multipliers_match_the_fine_optimum() {
        let p = ModelParams::default();
        let t = GaitTargets::default();
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            let tr = |knots| mesh(knots, method);
            let coarse = nominal(Model::Aslip, &tr(25));
            let mut fine = GaitSolver::new(Model::Aslip, &tr(73), default_solver_options()).unwrap();
            fine.set_continuation(None).unwrap();
            let direct = fine.solve(&p, &t).unwrap();
            assert!(direct.is_optimal());
            let problem = fine.problem();
            let last = problem.lay.points - 1;
            let warm = problem.map_warm_start(&coarse).unwrap();
            let keys = problem.rows.keys.clone();
            let lam = &direct.raw.lambda;
            let (mut once, mut defects, mut midpoints, mut gaps) = (vec![], vec![], vec![], vec![]);
            for (i, k) in keys.iter().enumerate() {
                let err = (warm.lambda[i] - lam[i]).abs() / lam[i].abs().max(1e-3);
                match k {
                    RowKey::Energy | RowKey::Distance | RowKey::TouchdownVx | RowKey::LiftoffVx => {
                        once.push(err)
                    }
                    RowKey::Defect(_, _, 0) if lam[i].abs() > 1.0 => defects.push(err),
                    RowKey::Defect(_, _, _) if lam[i].abs() > 0.1 => midpoints.push(err),
                    RowKey::GapLeg(pt) if *pt > 0 && *pt < last && lam[i].abs() > 0.1 => gaps.push(err),
                    _ => {}
                }
            }
            let median = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            assert!(once.iter().all(|&e| e < 0.05), "{method:?} {once:?}");
            assert!(
                defects.len() > 100 && median(&mut defects) < 0.05,
                "{method:?} {defects:?}"
            );
            assert!(gaps.len() > 20 && median(&mut gaps) < 0.05, "{method:?} {gaps:?}");
            if method == Method::HermiteSimpson {
                assert!(
                    midpoints.len() > 50 && median(&mut midpoints) < 0.1,
                    "{midpoints:?}"
                );
            }
        }
    }

    /// Onto a mesh with every interval halved, the source points land on every other point:
    /// their states are copied, and the points between get the mean of their neighbours. A
    /// gait mapped onto its own mesh is copied unchanged.
    #[test]
    fn refined_mesh_copies_the_shared_points() {
        let p = ModelParams::default();
        let t = GaitTargets::default();
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            let tr = |knots| mesh(knots, method);
            let coarse = nominal(Model::Aaslip, &tr(12));
            let (src, dst) = (
                Layout::new(Model::Aaslip, &tr(12)),
                Layout::new(Model::Aaslip, &tr(23)),
            );
            let mut fine = GaitSolver::new(Model::Aaslip, &tr(23), default_solver_options()).unwrap();
            fine.set(&p, &t).unwrap();
            let w = fine.problem().map_warm_start(&coarse).unwrap();
            let x = &coarse.raw.x;
            for q in 0..src.points {
                for l in 0..6 {
                    assert_eq!(w.x[dst.var(2 * q, l)], x[src.var(q, l)], "{method:?} point {q}");
                    if q + 1 < src.points {
                        let mid = 0.5 * (x[src.var(q, l)] + x[src.var(q + 1, l)]);
                        assert!((w.x[dst.var(2 * q + 1, l)] - mid).abs() <= 1e-15 * (1.0 + mid.abs()));
                    }
                }
            }
            assert_eq!(w.x[dst.idx_t], x[src.idx_t]);
            let mut same = GaitSolver::new(Model::Aaslip, &tr(12), default_solver_options()).unwrap();
            same.set(&p, &t).unwrap();
            let own = same.problem().map_warm_start(&coarse).unwrap();
            assert_eq!(own.x, coarse.raw.x);
            assert_eq!(own.lambda, coarse.raw.lambda);
            assert_eq!(
                (own.z_lower, own.z_upper),
                (coarse.raw.z_lower.clone(), coarse.raw.z_upper.clone())
            );
        }
    }
}
