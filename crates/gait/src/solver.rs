//! Solving gaits: [`GaitSolver`], which solves gaits of one shape again and again, cold (through
//! the stages of its plan) or warm, and records them.

use std::time::Instant;

use nlp::{Limits, Status};

use crate::guess::Guess;
use crate::program::GaitProblem;
use crate::record::{knot_records, KnotRecord, RawPoint, SolvedGait, Start};
use crate::start;
use crate::verify::verify;
use crate::{GaitError, GaitTargets, Model, ModelParams, Objective, Transcription};

/// Iteration limit of [`GaitSolver::polish`].
pub(crate) const POLISH_MAX_ITER: usize = 15;

/// Default solver settings for gait problems: IPOPT's defaults, except
/// - a tolerance of 1e-9, so the CoTs of the two models are resolved finely enough to compare;
/// - an initial barrier parameter of 1e-2: the guess is close to the optimum's scale, and over
///   the paper's ranges this takes fewer iterations than 0.1;
/// - a looser solve of each barrier problem (`barrier_tol_factor` 300 instead of 10) and a
///   faster superlinear decrease of `μ` (power 1.7 instead of 1.5): the barrier problems'
///   optima lie close together along the central path here, so solving each tightly only costs
///   iterations. Over cold solves spanning the paper's ranges (both models, coarse and fine
///   meshes) this takes fewer iterations and reaches the same optima (the README's *Solver
///   settings* gives the figures);
/// - the sparse LDLᵀ in its fixed order only ([`nlp::LinearSolverKind::SparseLdlt`]):
///   every Newton matrix of a gait meets a zero pivot in that order at `δc = 0`, and the
///   pivoting fallback of the default [`nlp::LinearSolverKind::SparseLdltPivoting`] that
///   factors it makes the solves several times dearer for about as many iterations, where the
///   fixed order's `δc > 0` reaches the same optima (the repository README's *A factorization
///   that never fails* gives the figures).
pub fn default_solver_options() -> nlp::Options {
    nlp::Options {
        tol: 1e-9,
        mu_init: 1e-2,
        barrier_tol_factor: 300.0,
        mu_superlinear_decrease_power: 1.7,
        // The fixed order (see above); also the name stored sweeps' settings have.
        linear_solver: nlp::LinearSolverKind::SparseLdlt,
        ..nlp::Options::default()
    }
}

/// Meshes of at least this many knots are solved cold by mesh continuation by default (see
/// [`GaitSolver::set_continuation`]).
pub(crate) const CONTINUATION_MIN_KNOTS: usize = 100;

/// Tolerance of the coarse solve of a mesh continuation (or the fine solve's, if looser): its
/// optimum only starts the fine solve, which differs from it by the discretization anyway, so
/// solving it to the fine tolerance would only cost time.
pub(crate) const CONTINUATION_COARSE_TOL: f64 = 1e-5;

/// Iteration limit of the fine solve of a mesh continuation: beyond it the interpolated start
/// is taken to be poor, and the fine mesh is solved directly from the guess instead.
pub(crate) const CONTINUATION_MAX_ITER: usize = 100;

/// The coarse mesh of a default mesh continuation: from 100 knots on, a fifth of the knots, at
/// least 30. (From a tenth, the fine solve is as fast in the median, but some gaits with
/// bang-bang leg acceleration take longer than a direct solve.)
pub fn default_coarse_knots(knots: usize) -> Option<usize> {
    (knots >= CONTINUATION_MIN_KNOTS).then(|| (knots / 5).max(30))
}

/// How a stage of the cold-solve plan carries on from the result of the stage before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Carry {
    /// Mesh continuation: from the coarser mesh's optimum (optimal or acceptable),
    /// interpolated, within [`CONTINUATION_MAX_ITER`] iterations. A start that cannot be mapped,
    /// or that does not converge, falls back to the stage's direct solve from the guess. The
    /// result records the coarse mesh (`continued_from`).
    Refine,
    /// Smoothing: from the exact (slack) optimum on the same mesh (optimal only); the result
    /// stands whatever its status, and keeps the exact solve's `continued_from`.
    Smooth,
}

impl Carry {
    /// Whether a stage result of this status starts the next stage.
    fn accepts(self, status: Status) -> bool {
        match self {
            Carry::Refine => matches!(status, Status::Optimal | Status::Acceptable),
            Carry::Smooth => status.is_optimal(),
        }
    }

    /// Iteration cap of the carried solve (the budget's remainder bounds it too).
    fn max_iter(self) -> usize {
        match self {
            Carry::Refine => CONTINUATION_MAX_ITER,
            Carry::Smooth => usize::MAX,
        }
    }

    /// Whether a carried solve that fails (to map, or to converge) gives way to a direct solve.
    fn falls_back(self) -> bool {
        matches!(self, Carry::Refine)
    }

    /// The `continued_from` of a result carried on from `from`.
    fn continued_from(self, from: &SolvedGait) -> Option<usize> {
        match self {
            Carry::Refine => Some(from.transcription.knots),
            Carry::Smooth => from.continued_from,
        }
    }
}

/// One stage of the cold-solve plan: a program, the solver that keeps its symbolic analysis,
/// and how the stage carries on from the one before it.
struct Stage {
    problem: GaitProblem,
    solver: nlp::Solver,
    /// `None` for a stage solved from the guess only (the first).
    carry: Option<Carry>,
    /// A coarse mesh of a continuation, solved to at least [`CONTINUATION_COARSE_TOL`].
    coarse: bool,
}

impl Stage {
    fn new(
        model: Model,
        transcription: &Transcription,
        options: &nlp::Options,
        carry: Option<Carry>,
        coarse: bool,
    ) -> Result<Self, GaitError> {
        Ok(Self {
            // `attempt_at_mu` sets the gait and the start before every solve.
            problem: GaitProblem::new_without_start(
                model,
                transcription,
                &ModelParams::default(),
                &GaitTargets::default(),
            ),
            solver: nlp::Solver::new(options.clone())?,
            carry,
            coarse,
        })
    }

    /// One solve of this stage's program for the gait `params`, `targets`: from `from` mapped
    /// into the program, or from the cold-start guess `guess`, with the settings `options`
    /// within `limits`.
    fn attempt(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        from: Origin<'_>,
        options: &nlp::Options,
        limits: &Limits,
    ) -> Result<SolvedGait, GaitError> {
        self.attempt_at_mu(params, targets, from, None, options, limits)
    }

    /// [`Stage::attempt`], a warm start beginning at the barrier parameter `mu` (`None`: the
    /// solver's choice from the start's complementarity).
    fn attempt_at_mu(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        from: Origin<'_>,
        mu: Option<f64>,
        options: &nlp::Options,
        limits: &Limits,
    ) -> Result<SolvedGait, GaitError> {
        // The start is built below for the origin that needs one (a warm start needs none).
        self.problem.set_gait_without_start(params, targets);
        let (from, guess) = match from {
            Origin::Warm(g) => (Some(g), None),
            Origin::Cold(guess) => (None, Some(guess)),
            Origin::Point(x) => {
                if x.len() != self.problem.start.len() {
                    return Err(GaitError::InitialPointMismatch {
                        reason: format!(
                            "{} variables, the program has {}",
                            x.len(),
                            self.problem.start.len()
                        ),
                    });
                }
                self.problem.set_start(x);
                (None, None)
            }
        };
        if let Some(guess) = guess {
            let x = start::cold_from(&self.problem.lay, &self.problem.ctx, guess);
            self.problem.set_start(&x);
        }
        let mut warm = from.map(|f| self.problem.warm_start_from(f)).transpose()?;
        if let (Some(w), Some(mu)) = (warm.as_mut(), mu) {
            w.mu = Some(mu);
        }
        if self.solver.options() != options {
            self.solver.set_options(options.clone())?;
        }
        let clock = Instant::now();
        let sol = self.solver.solve_with(&mut self.problem, warm.as_ref(), limits)?;
        let secs = clock.elapsed().as_secs_f64();
        let start = if warm.is_some() { Start::Warm } else { Start::Cold };
        Ok(record(&mut self.problem, &sol, secs, start))
    }
}

/// Where one solve of a stage starts.
#[derive(Clone, Copy)]
enum Origin<'a> {
    /// From a member of the family of cold-start guesses.
    Cold(Guess),
    /// From another gait, mapped into the program.
    Warm(&'a SolvedGait),
    /// From a primal point of the program (multipliers as for a cold start).
    Point(&'a [f64]),
}

/// Iterations and seconds spent by the solves of one cold solve so far.
#[derive(Debug, Clone, Copy, Default)]
struct Spent {
    iterations: usize,
    seconds: f64,
}

impl Spent {
    fn add(&mut self, g: &SolvedGait) {
        self.iterations += g.iterations;
        self.seconds += g.solve_seconds;
    }
}

/// One cold solve under way: the gait, the settings, the limits all its solves share, and what
/// they have spent so far.
struct Run<'a> {
    params: &'a ModelParams,
    targets: &'a GaitTargets,
    guess: Guess,
    options: &'a nlp::Options,
    budget: Limits,
    /// At most this many iterations per solve of the run ([`GaitSolver::set_iteration_cap`]).
    stage_cap: Option<usize>,
    spent: Spent,
}

impl Run<'_> {
    /// What is left of the budget, with at most `cap` iterations, at the tolerance of `stage`.
    fn limits(&self, stage: &Stage, cap: usize) -> Limits {
        let b = &self.budget;
        Limits {
            tol: if stage.coarse {
                b.tol.max(CONTINUATION_COARSE_TOL)
            } else {
                b.tol
            },
            max_iter: b
                .max_iter
                .saturating_sub(self.spent.iterations)
                .min(cap)
                .min(self.stage_cap.unwrap_or(usize::MAX)),
            max_wall_time: (b.max_wall_time - self.spent.seconds).max(0.0),
        }
    }

    /// The result of `stage`: carried on from `previous` (the result of the stage before) if its
    /// carry accepts it and succeeds, else a direct solve from the guess. Iterations and seconds
    /// are those of every solve of the run so far.
    fn stage(&mut self, stage: &mut Stage, previous: Option<&SolvedGait>) -> Result<SolvedGait, GaitError> {
        let mut result = None;
        if let (Some(carry), Some(from)) = (stage.carry, previous) {
            if carry.accepts(from.status) {
                let limits = self.limits(stage, carry.max_iter());
                match stage.attempt(
                    self.params,
                    self.targets,
                    Origin::Warm(from),
                    self.options,
                    &limits,
                ) {
                    Ok(mut g) => {
                        self.spent.add(&g);
                        if g.is_optimal() || !carry.falls_back() {
                            g.start = Start::Cold;
                            g.continued_from = carry.continued_from(from);
                            result = Some(g);
                        }
                    }
                    // A start that cannot be mapped is a failed attempt like any other.
                    Err(_) if carry.falls_back() => {}
                    Err(e) => return Err(e),
                }
            }
        }
        let mut g = match result {
            Some(g) => g,
            None => {
                let limits = self.limits(stage, usize::MAX);
                let from = Origin::Cold(self.guess);
                let g = stage.attempt(self.params, self.targets, from, self.options, &limits)?;
                self.spent.add(&g);
                g
            }
        };
        g.iterations = self.spent.iterations;
        g.solve_seconds = self.spent.seconds;
        Ok(g)
    }
}

/// Solves gaits of one shape (model and transcription) again and again, reusing the problem
/// structure and the solver's symbolic analysis. Keep one per thread in sweeps.
///
/// A cold solve follows a plan, a list of stages solved in order, each starting from the
/// result of the one before it: the coarse meshes of a mesh continuation (coarsest first), the
/// exact (slack) program for the smoothed objective, then this solver's own program. The
/// solver's iteration and time limits bound all the stages together.
pub struct GaitSolver {
    /// Settings of every stage's solves (the per-call limits aside).
    options: nlp::Options,
    /// The stages of the plan before this solver's own program.
    before: Vec<Stage>,
    /// This solver's own program: the last stage of a cold solve, and the program of warm
    /// solves.
    own: Stage,
    /// A cap on the iterations of each solve, below the options' `max_iter` (see
    /// [`GaitSolver::set_iteration_cap`]).
    cap: Option<usize>,
}

/// Iterations an *extra* start of a multi-start search may take ([`GaitSolver::set_iteration_cap`]):
/// the utility's non-standard cold guesses and cross-model starts, a sweep's and a refinement's
/// warm starts. Converging starts take 2–60 iterations over the paper's range; a start that has
/// not converged by this cap is abandoned (reported `iteration_limit`) rather than pursued for
/// hundreds of iterations to an `infeasible` verdict, as a grounded guess above the band is.
pub const EXTRA_START_MAX_ITER: usize = 100;

impl GaitSolver {
    /// A solver for `model` under `transcription` with solver settings `options`.
    pub fn new(
        model: Model,
        transcription: &Transcription,
        options: nlp::Options,
    ) -> Result<Self, GaitError> {
        transcription.validate()?;
        let smooth = transcription.objective == Objective::Smooth;
        let own = Stage::new(
            model,
            transcription,
            &options,
            smooth.then_some(Carry::Smooth),
            false,
        )?;
        let before = if smooth {
            let slack = Transcription {
                objective: Objective::Slack,
                ..*transcription
            };
            vec![Stage::new(model, &slack, &options, None, false)?]
        } else {
            Vec::new()
        };
        let mut me = Self {
            options,
            before,
            own,
            cap: None,
        };
        me.set_continuation(default_coarse_knots(transcription.knots))?;
        Ok(me)
    }

    /// Solve cold gaits by mesh continuation from a mesh of `coarse_knots` (`None`: directly).
    ///
    /// On fine meshes the interior-point iterations grow with the mesh: where the optimum's
    /// positive power starts or stops, the slacks of `max(0, ·)` reach their bound one point
    /// per iteration. Solving on a coarse mesh first and starting the fine solve from its
    /// optimum, interpolated, places those switches within a coarse interval and saves time on
    /// fine meshes (the README's *How the cost grows with the mesh* gives the figures). The
    /// coarse mesh is solved to the looser tolerance 1e-5 (or the solver's, if looser), itself
    /// by continuation if it is fine enough for the default to apply. The coarse solve's
    /// iterations and seconds are included in the result; if it fails, or the fine solve does
    /// not converge within 100 iterations, the fine mesh is solved directly from the guess
    /// instead. With the smoothed objective the continuation applies to its exact (slack)
    /// first solve.
    ///
    /// The default is [`default_coarse_knots`]. `coarse_knots` must be at least 3 and fewer
    /// than this mesh's knots.
    pub fn set_continuation(&mut self, coarse_knots: Option<usize>) -> Result<(), GaitError> {
        let tr = *self.transcription();
        if let Some(c) = coarse_knots {
            if c < 3 || c >= tr.knots {
                return Err(GaitError::InvalidParameter {
                    name: "coarse_knots",
                    value: c as f64,
                    allowed: "3 or more, and fewer than the mesh's knots",
                });
            }
        }
        // The coarse meshes, finest first: `coarse_knots`, then each one's own default.
        let mut meshes = Vec::new();
        let mut next = coarse_knots;
        while let Some(knots) = next {
            meshes.push(knots);
            next = default_coarse_knots(knots);
        }
        let slack = Transcription {
            objective: Objective::Slack,
            ..tr
        };
        let (model, options) = (self.model(), &self.options);
        let mut before = meshes
            .iter()
            .rev()
            .enumerate()
            .map(|(i, &knots)| {
                let carry = (i > 0).then_some(Carry::Refine);
                Stage::new(model, &Transcription { knots, ..slack }, options, carry, true)
            })
            .collect::<Result<Vec<Stage>, GaitError>>()?;
        let carry = coarse_knots.map(|_| Carry::Refine);
        // The exact program follows: the smoothed objective's first stage, or this solver's own.
        let exact = match self.own.carry {
            Some(Carry::Smooth) => self.before.pop(),
            _ => None,
        };
        match exact {
            Some(mut exact) => {
                exact.carry = carry;
                before.push(exact);
            }
            None => self.own.carry = carry,
        }
        self.before = before;
        Ok(())
    }

    /// Knots of the coarse mesh that starts cold solves (`None`: they start from the guess).
    pub fn continuation(&self) -> Option<usize> {
        let stages: Vec<&Stage> = self.before.iter().chain([&self.own]).collect();
        // The exact (slack) program's stage, and the coarse mesh before it.
        let exact = stages
            .iter()
            .rposition(|s| s.problem.lay.transcription.objective == Objective::Slack)?;
        match stages[exact].carry {
            Some(Carry::Refine) => Some(stages.get(exact.checked_sub(1)?)?.problem.lay.transcription.knots),
            _ => None,
        }
    }

    /// The model solved.
    pub fn model(&self) -> Model {
        self.own.problem.lay.model
    }

    /// The transcription used.
    pub fn transcription(&self) -> &Transcription {
        &self.own.problem.lay.transcription
    }

    /// Caps the iterations of every following solve (a warm solve, and each stage of a cold one;
    /// not the polish, which has its own) at `cap`, below the options' `max_iter`; `None` lifts
    /// the cap.
    pub fn set_iteration_cap(&mut self, cap: Option<usize>) {
        self.cap = cap;
    }

    /// The iteration cap set by [`GaitSolver::set_iteration_cap`].
    pub fn iteration_cap(&self) -> Option<usize> {
        self.cap
    }

    /// The options' limits with the iteration cap applied.
    fn capped_limits(&self) -> Limits {
        let mut limits = Limits::of(&self.options);
        if let Some(cap) = self.cap {
            limits.max_iter = limits.max_iter.min(cap);
        }
        limits
    }

    /// The solver settings.
    pub fn options(&self) -> &nlp::Options {
        &self.options
    }

    /// Replace the solver settings between solves; settings the solver refuses leave the old
    /// ones in place.
    pub fn set_options(&mut self, options: nlp::Options) -> Result<(), GaitError> {
        options.check()?;
        self.options = options;
        Ok(())
    }

    /// The program, set to the last gait solved or guessed.
    pub fn problem(&mut self) -> &mut GaitProblem {
        self.own.problem.ensure_start();
        &mut self.own.problem
    }

    /// Solve from the cold-start guess. The solver's `max_iter` and `max_wall_time` bound all
    /// the stages of the solve together (mesh continuation, smoothed objective).
    ///
    /// With the smoothed objective, the exact (slack) program is solved first from the guess and
    /// the smoothed one from its optimum: a direct interior-point solve of the `ε = 1e-6`
    /// smoothing from the guess stalls in the near-kinks of the smoothed `max`. Iterations and
    /// seconds then count both solves; a failed exact solve falls back to the direct one.
    ///
    /// The guess is the family's standard one ([`Guess::Standard`]); see
    /// [`GaitSolver::solve_from_guess`] for the others.
    pub fn solve(&mut self, params: &ModelParams, targets: &GaitTargets) -> Result<SolvedGait, GaitError> {
        self.solve_from_guess(params, targets, Guess::Standard)
    }

    /// Solve from member `guess` of the family of cold-start guesses, through the same stages as
    /// [`GaitSolver::solve`] (each stage's direct solve starts from that guess on its mesh).
    pub fn solve_from_guess(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        guess: Guess,
    ) -> Result<SolvedGait, GaitError> {
        params.validate()?;
        targets.validate()?;
        let mut run = Run {
            params,
            targets,
            guess,
            options: &self.options,
            budget: Limits::of(&self.options),
            stage_cap: self.cap,
            spent: Spent::default(),
        };
        let mut previous = None;
        for stage in &mut self.before {
            previous = Some(run.stage(stage, previous.as_ref())?);
        }
        run.stage(&mut self.own, previous.as_ref())
    }

    /// Solve this solver's own program directly (no mesh continuation, no exact first stage of
    /// the smoothed objective) from the primal point `x` of it, e.g. an
    /// [`crate::InitialPoint`] checked with [`crate::InitialPoint::check_for`]. The solve begins
    /// as a cold one does (bound push, least-squares multipliers) and is recorded as
    /// [`Start::Cold`]; from the point of the standard guess it is the direct cold solve.
    pub fn solve_from_point(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        x: &[f64],
    ) -> Result<SolvedGait, GaitError> {
        params.validate()?;
        targets.validate()?;
        let limits = self.capped_limits();
        self.own
            .attempt(params, targets, Origin::Point(x), &self.options, &limits)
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
        params.validate()?;
        targets.validate()?;
        let limits = self.capped_limits();
        self.own
            .attempt(params, targets, Origin::Warm(from), &self.options, &limits)
    }

    /// Re-solve a converged gait warm-started from itself with the tolerance tightened to `tol`
    /// (at most 15 iterations). An interior-point optimum carries an error of
    /// about the number of active inequalities times the final barrier parameter; polishing cuts
    /// it, typically in one or two iterations, which matters when two optima are compared (the
    /// ankle utility). Returns the polished gait (iterations and seconds include both solves)
    /// if that solve converged, `None` otherwise or if `gait` had not converged.
    ///
    /// The polish starts at the barrier floor of `tol` ([`polish_mu`]), not at the barrier
    /// parameter the solver would derive from the start: the termination test bounds the
    /// *largest* complementarity product, while the CoT's error is their *sum*, so a solve
    /// stopping at the first iterate that passes the test may keep a barrier parameter up to ten
    /// times the floor, and with it ten times the error. Two gaits polished to the same `tol`
    /// thus end on the same barrier parameter, and their CoTs carry errors of the same small
    /// size (the AASLIP's, with its ankle slacks, about twice the ASLIP's).
    pub fn polish(&mut self, gait: &SolvedGait, tol: f64) -> Result<Option<SolvedGait>, GaitError> {
        if !gait.is_optimal() {
            return Ok(None);
        }
        let (params, targets) = (gait.params, gait.targets());
        params.validate()?;
        targets.validate()?;
        let limits = Limits {
            tol,
            max_iter: POLISH_MAX_ITER,
            max_wall_time: self.options.max_wall_time,
        };
        let mu = polish_mu(&self.options, tol);
        let mut q = self.own.attempt_at_mu(
            &params,
            &targets,
            Origin::Warm(gait),
            Some(mu),
            &self.options,
            &limits,
        )?;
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

    /// The cold-start guess for a gait, knot by knot, to inspect or plot: the point a cold solve
    /// of this program starts from (no solve is made, so there is no status or cost).
    /// [`GaitError::GuessNotFinite`] if the guess's model outputs are not finite numbers.
    pub fn guess(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
    ) -> Result<Vec<KnotRecord>, GaitError> {
        self.guess_from(params, targets, Guess::Standard)
    }

    /// The cold-start guess `guess` of the family for a gait, knot by knot, as
    /// [`GaitSolver::guess`] gives the standard one.
    pub fn guess_from(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        guess: Guess,
    ) -> Result<Vec<KnotRecord>, GaitError> {
        params.validate()?;
        targets.validate()?;
        let p = &mut self.own.problem;
        p.set_gait(params, targets);
        if guess != Guess::Standard {
            p.start = start::cold_from(&p.lay, &p.ctx, guess);
        }
        let x = p.start.clone();
        let lay = p.lay.clone();
        let outs = p
            .outputs_at(&x)
            .map_err(|e| GaitError::GuessNotFinite { reason: e.reason() })?;
        Ok(knot_records(&lay, &x, &outs))
    }
}

/// The barrier parameter a polish to `tol` starts and ends at: the solver's floor for that
/// tolerance, `max(mu_min, min(tol, compl_inf_tol) / 10)`.
pub(crate) fn polish_mu(options: &nlp::Options, tol: f64) -> f64 {
    options.mu_min.max(tol.min(options.compl_inf_tol) / 10.0)
}

/// The record of solution `sol` of program `p`, found in `secs` seconds from `start`.
fn record(p: &mut GaitProblem, sol: &nlp::Solution, secs: f64, start: Start) -> SolvedGait {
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
            .map_or_else(|_| Vec::new(), |outs| knot_records(&lay, x, &outs))
    } else {
        Vec::new()
    };
    let verification = if ok { verify(&lay, &ctx, x) } else { None };
    // The solver's constraint values are of `x`.
    let max_constraint_violation = if ok {
        p.max_violation(x, &sol.g)
    } else {
        f64::INFINITY
    };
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

#[cfg(test)]
mod tests {
    use super::*;

    fn targets(apex_height: f64, apex_velocity: f64, alpha: f64) -> GaitTargets {
        GaitTargets {
            apex_height,
            apex_velocity,
            alpha,
        }
    }

    fn solver(model: Model, tr: &Transcription) -> GaitSolver {
        GaitSolver::new(model, tr, default_solver_options()).unwrap()
    }

    /// The plan's stages, in order: (knots, objective, coarse).
    fn plan(s: &GaitSolver) -> Vec<(usize, Objective, bool)> {
        s.before
            .iter()
            .chain([&s.own])
            .map(|st| {
                let tr = st.problem.lay.transcription;
                (tr.knots, tr.objective, st.coarse)
            })
            .collect()
    }

    /// The plan lists every stage of a cold solve: each coarse mesh's own default continuation,
    /// then the exact program, then the smoothed one; a new continuation replaces the coarse
    /// stages and keeps the others.
    #[test]
    fn the_plan_lists_every_stage() {
        let smooth = Transcription {
            knots: 2000,
            objective: Objective::Smooth,
            ..Transcription::default()
        };
        let mut s = solver(Model::Aslip, &smooth);
        let (slack, sm) = (Objective::Slack, Objective::Smooth);
        assert_eq!(
            plan(&s),
            [
                (80, slack, true),
                (400, slack, true),
                (2000, slack, false),
                (2000, sm, false)
            ]
        );
        let carries: Vec<_> = s.before.iter().chain([&s.own]).map(|st| st.carry).collect();
        let refine = Some(Carry::Refine);
        assert_eq!(carries, [None, refine, refine, Some(Carry::Smooth)]);
        assert_eq!(s.continuation(), Some(400));
        s.set_continuation(None).unwrap();
        assert_eq!(plan(&s), [(2000, slack, false), (2000, sm, false)]);
        assert_eq!(s.before[0].carry, None);
        assert_eq!(s.continuation(), None);
        let mut d = solver(Model::Aslip, &Transcription::default());
        assert_eq!(plan(&d), [(30, slack, false)]);
        d.set_continuation(Some(10)).unwrap();
        assert_eq!(plan(&d), [(10, slack, true), (30, slack, false)]);
        assert_eq!(d.own.carry, refine);
    }

    /// The guess is the cold start's point, knot by knot: from touchdown at `t = 0` ahead of the
    /// foot to an unloaded liftoff behind it.
    #[test]
    fn the_guess_is_the_cold_start() {
        let mut s = solver(Model::Aaslip, &Transcription::default());
        let knots = s.guess(&ModelParams::default(), &GaitTargets::default()).unwrap();
        assert_eq!(knots.len(), 30);
        let x = s.problem().start.clone();
        let (first, last) = (knots[0], knots[29]);
        assert_eq!(first.t, 0.0);
        assert_eq!(last.t, x[s.own.problem.lay.idx_t]);
        assert!(first.x < 0.0 && last.x > 0.0);
        assert!(last.leg_force.abs() < 1e-9, "{}", last.leg_force);
        assert!(knots.iter().all(|k| k.tau == 0.0));
        assert!(s
            .guess(&ModelParams::default(), &targets(-1.0, 1.0, 0.5))
            .is_err());
    }

    /// Targets each in range but beyond the model's arithmetic (an apex speed of 1e100) give a
    /// guess that cannot be evaluated: an error, not an empty list of knots.
    #[test]
    fn a_guess_that_cannot_be_evaluated_is_an_error() {
        for model in [Model::Aslip, Model::Aaslip] {
            let mut s = solver(model, &Transcription::default());
            let e = s
                .guess(&ModelParams::default(), &targets(1.0, 1e100, 0.5))
                .unwrap_err();
            assert!(matches!(e, GaitError::GuessNotFinite { .. }), "{model}: {e}");
            assert_eq!(e.parameter(), None);
        }
    }

    /// When the fine solve from the coarse optimum does not converge within its iteration limit,
    /// the fine mesh is solved directly: here from a 3-knot mesh, whose optimum is too crude a
    /// start in the grounded-running band. Every attempt's iterations are counted.
    #[test]
    fn a_failed_continuation_falls_back_to_the_direct_solve() {
        let tr = Transcription {
            knots: 160,
            ..Transcription::default()
        };
        let t = targets(0.95, 1.0, 0.0);
        let p = ModelParams::default();
        let mut s = solver(Model::Aaslip, &tr);
        s.set_continuation(Some(3)).unwrap();
        let g = s.solve(&p, &t).unwrap();
        let mut direct = solver(Model::Aaslip, &tr);
        direct.set_continuation(None).unwrap();
        let d = direct.solve(&p, &t).unwrap();
        assert!(g.is_optimal() && d.is_optimal(), "{} / {}", g.status, d.status);
        assert_eq!(g.continued_from, None);
        assert_eq!(g.solver_stats.iterations, d.iterations);
        assert!(
            g.iterations > d.iterations + CONTINUATION_MAX_ITER,
            "{}",
            g.iterations
        );
        assert_eq!(g.cot, d.cot);
    }
}
