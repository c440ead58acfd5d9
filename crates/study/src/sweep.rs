//! Running a sweep: the ankle utility at every grid point, in parallel, resumable, in rounds.
//!
//! - **Round 0**: every point by [`gait::UtilitySolver::compute`] without a neighbour (the cold
//!   guesses of both models, the AASLIP also from the ASLIP optimum).
//! - **Round r ≥ 1**: every point and model is re-solved warm from the previous round's best of
//!   every converged neighbour on every axis, both sides (`neighbour:<axis>-` / `+`), and from the
//!   same point's other model (`from-aslip`: the AASLIP from the ASLIP with τ = 0; `from-aaslip`:
//!   the ASLIP from the AASLIP with τ dropped). Candidates are polished like the utility's solves
//!   (1e-10, else 1e-9, [`POLISH_TOLS`]) so that CoTs compare at the same accuracy, and the best
//!   is kept; the previous best is always a candidate, so a point never gets worse.
//! - Rounds stop after the first round (r ≥ 1) that improves no point by more than
//!   [`IMPROVEMENT`] (relative), or after [`SweepSpec::max_rounds`] rounds (the cap, reported).
//!
//! Round r reads only round r − 1's stored states, never anything in memory, so the results do
//! not depend on the number of jobs, the order points finish in, or interruptions: each point's
//! state is committed in its own transaction, and a killed run loses only the points in flight.
//! A start from an input (a neighbour's or the other model's best) that did not change in round
//! r − 1 is the very solve made when that input last changed, whose result is already kept or
//! beaten: only the inputs that changed are solved from, and a point and model none of whose
//! inputs changed is not re-solved at all (its state is carried over). The result is the same as
//! re-solving from every input.
//! When the rounds end, the best of each model is written to `points` and the seeds are dropped.
//!
//! A sweep's memory does not grow with its grid beyond a few bits per point: states are read
//! from the store when a point or its neighbour needs them.

use crate::grid::{Grid, GridPoint, ParamName};
use crate::progress::Progress;
use crate::store::{
    add_optimum, ModelOutcome, Optimum, PointRecord, SeedRecord, Store, StoreError, SweepDef,
};
use gait::{
    GaitError, GaitSolver, GaitTargets, Model, ModelParams, SolvedGait, Transcription, UtilitySolver,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Relative margin above a point's best beyond which a round's candidate is not polished: it
/// cannot become the best (a polish changes a CoT by about 1e-7, relative).
pub const UNPOLISHED_MARGIN: f64 = 1e-5;

/// Relative CoT improvement above which a round counts as having improved a point.
pub const IMPROVEMENT: f64 = 1e-7;

/// Default cap on the rounds after round 0.
pub const MAX_ROUNDS: u32 = 10;

/// Tolerances a round's candidates are polished to, tightest first: those of
/// [`gait::UtilitySolver::compute`], so that CoTs of all rounds compare at the same accuracy.
pub use gait::POLISH_TOLS;

/// Most worker threads a sweep accepts: far more than any machine this runs on has cores, and
/// few enough to start at once (the CLI's `--jobs` and the Python package check against it).
pub const MAX_JOBS: usize = 1024;

/// Name of the multi-start strategy, recorded in every sweep definition.
pub const STRATEGY: &str = "round 0 cold (utility solver), then rounds warm from every axis neighbour's \
     and the other model's previous best, polished, best kept, until no point improves by more than 1e-7 \
     (v3: gait families split by their flight parts)";

/// What can go wrong running a sweep.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A grid point's settings are invalid, or a solve could not be set up.
    #[error("at {at}: {source}")]
    Gait {
        /// The grid point, described by its varied values.
        at: String,
        /// What gait said.
        source: GaitError,
    },
    /// A thread pool could not be built.
    #[error("cannot start {jobs} worker threads: {message}")]
    Threads {
        /// Jobs asked for.
        jobs: usize,
        /// What rayon said.
        message: String,
    },
    /// JSON (de)serialization of a stored result failed.
    #[error("stored result: {0}")]
    Json(#[from] serde_json::Error),
    /// The run stopped early, as asked by [`RunOptions::stop_after`].
    #[error("stopped after the requested number of point solves")]
    Interrupted,
    /// The run stopped early because its [`RunOptions::cancel`] flag was set; every finished
    /// point is stored and running the same sweep again resumes it.
    #[error("cancelled; every finished point is stored, run the same sweep again to resume")]
    Cancelled,
    /// A worker panicked while it held the store.
    #[error(transparent)]
    Poisoned(#[from] crate::search::Poisoned),
}

/// A flag another thread sets to stop a running sweep between point solves (e.g. on Ctrl-C).
/// Clones share the flag.
#[derive(Debug, Clone, Default)]
pub struct CancelFlag(Arc<AtomicBool>);

impl CancelFlag {
    /// A flag not set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the sweep to stop: points in flight finish and are stored, no new one starts.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether [`CancelFlag::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

impl PartialEq for CancelFlag {
    /// The same flag (clones of one another).
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Eq for CancelFlag {}

/// How to run a sweep (nothing here changes its results).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Keep the last round's seeds (optimizer points) when the sweep is complete, for later warm
    /// starts; by default they are dropped.
    pub keep_seeds: bool,
    /// Stop with [`SweepError::Interrupted`] after this many point solves (to test resumption).
    pub stop_after: Option<usize>,
    /// Stop with [`SweepError::Cancelled`] before the next point solve once this flag is set.
    pub cancel: Option<CancelFlag>,
}

/// A sweep as the user asks for it: a grid over fixed settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// A short name (part of the sweep's identity in the store).
    pub label: String,
    /// The varied parameters.
    pub grid: Grid,
    /// Model parameters (the varied ones are overridden at each point).
    pub params: ModelParams,
    /// Gait targets (the varied ones are overridden at each point).
    pub targets: GaitTargets,
    /// Transcription.
    pub transcription: Transcription,
    /// Solver settings.
    pub solver: nlp::Options,
    /// Rounds after round 0 at most ([`MAX_ROUNDS`] by default; part of the sweep's identity).
    pub max_rounds: u32,
}

/// The round cap a stored definition names (the `at most N rounds` of its strategy).
pub fn max_rounds_of(def: &SweepDef) -> Option<u32> {
    def.strategy
        .rsplit_once("; at most ")?
        .1
        .strip_suffix(" rounds")?
        .parse()
        .ok()
}

/// Value of parameter `name` in `params` / `targets`.
pub fn param_value(params: &ModelParams, targets: &GaitTargets, name: ParamName) -> f64 {
    let (mut p, mut t) = (*params, *targets);
    *param_slot(&mut p, &mut t, name)
}

/// Sets parameter `name` in `params` / `targets`.
pub fn set_param(params: &mut ModelParams, targets: &mut GaitTargets, name: ParamName, value: f64) {
    *param_slot(params, targets, name) = value;
}

/// Where parameter `name` lives: the one map from names to fields.
fn param_slot<'a>(params: &'a mut ModelParams, targets: &'a mut GaitTargets, name: ParamName) -> &'a mut f64 {
    match name {
        ParamName::ApexHeight => &mut targets.apex_height,
        ParamName::ApexVelocity => &mut targets.apex_velocity,
        ParamName::Alpha => &mut targets.alpha,
        ParamName::Damping => &mut params.damping,
        ParamName::Stiffness => &mut params.stiffness,
        ParamName::Mass => &mut params.mass,
        ParamName::Gravity => &mut params.gravity,
        ParamName::LegLength => &mut params.leg_length,
        ParamName::FootLength => &mut params.foot_length,
        ParamName::RLeg => &mut params.r_leg,
        ParamName::RAnkle => &mut params.r_ankle,
    }
}

/// `apex-height=0.95, alpha=0` for messages.
pub fn describe_point(values: &[(ParamName, f64)]) -> String {
    if values.is_empty() {
        return "the single point".into();
    }
    values
        .iter()
        .map(|(n, v)| format!("{n}={v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl SweepSpec {
    /// A sweep over `grid` with default (nominal) settings.
    pub fn new(label: impl Into<String>, grid: Grid) -> Self {
        Self {
            label: label.into(),
            grid,
            params: ModelParams::default(),
            targets: GaitTargets::default(),
            transcription: Transcription::default(),
            solver: gait::default_solver_options(),
            max_rounds: MAX_ROUNDS,
        }
    }

    /// The settings at a grid point.
    pub fn at(&self, point: &GridPoint) -> (ModelParams, GaitTargets) {
        let (mut p, mut t) = (self.params, self.targets);
        for (name, value) in &point.values {
            set_param(&mut p, &mut t, *name, *value);
        }
        (p, t)
    }

    /// The definition stored with the results (and used as their key).
    pub fn definition(&self) -> Result<SweepDef, SweepError> {
        let fixed = ParamName::ALL
            .into_iter()
            .filter(|n| !self.grid.varies(*n))
            .map(|n| (n, param_value(&self.params, &self.targets, n)))
            .collect();
        let mut settings = serde_json::json!({
            "transcription": serde_json::to_value(self.transcription)?,
            "solver": serde_json::to_value(&self.solver)?,
        });
        // Fine meshes are solved by the default mesh continuation; it is part of what a sweep
        // computed (and absent below its threshold, so those sweeps' identity is unchanged).
        if let Some(c) = gait::default_coarse_knots(self.transcription.knots) {
            settings["coarse_knots"] = serde_json::json!(c);
        }
        Ok(SweepDef {
            tool: format!(
                "aaslip-study {} (gait {})",
                env!("CARGO_PKG_VERSION"),
                gait::VERSION
            ),
            label: self.label.clone(),
            grid: self.grid.clone(),
            fixed,
            settings,
            strategy: format!("{STRATEGY}; at most {} rounds", self.max_rounds),
        })
    }

    /// Checks every grid point's settings before any solve starts.
    pub fn validate(&self) -> Result<(), SweepError> {
        self.transcription.validate().map_err(|source| SweepError::Gait {
            at: "the transcription".into(),
            source,
        })?;
        for point in self.grid.points() {
            let (p, t) = self.at(&point);
            p.validate()
                .and_then(|_| t.validate())
                .map_err(|source| SweepError::Gait {
                    at: describe_point(&point.values),
                    source,
                })?;
        }
        Ok(())
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The sweep's id in the store.
    pub sweep_id: i64,
    /// Grid points in the sweep.
    pub total: usize,
    /// Points already finished before this run.
    pub already_done: usize,
    /// Points finished by this run.
    pub computed: usize,
    /// Finished points where either model did not converge.
    pub failed: usize,
    /// Rounds after round 0 the sweep ran.
    pub rounds: u32,
    /// The rounds stopped at the cap while the last one still improved some point.
    pub round_cap_hit: bool,
    /// Finished points where either model has more than one distinct optimum.
    pub several_optima: usize,
    /// Wall-clock seconds of this run.
    pub seconds: f64,
}

/// One bit per grid point: what a run holds in memory about its points.
struct Bits(Vec<u64>);

impl Bits {
    fn new(n: usize) -> Self {
        Bits(vec![0; n.div_ceil(64)])
    }

    fn set(&mut self, i: usize) {
        if let Some(w) = self.0.get_mut(i / 64) {
            *w |= 1 << (i % 64);
        }
    }

    fn get(&self, i: usize) -> bool {
        self.0.get(i / 64).is_some_and(|w| w & (1 << (i % 64)) != 0)
    }

    fn count(&self) -> usize {
        self.0.iter().map(|w| w.count_ones() as usize).sum()
    }
}

/// Runs (or resumes) a sweep into `store` with `jobs` worker threads and default options.
pub fn run(
    store: &mut Store,
    spec: &SweepSpec,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<RunSummary, SweepError> {
    run_with(store, spec, jobs, progress, &RunOptions::default())
}

/// Runs (or resumes) a sweep into `store` with `jobs` worker threads.
pub fn run_with(
    store: &mut Store,
    spec: &SweepSpec,
    jobs: usize,
    progress: &dyn Progress,
    options: &RunOptions,
) -> Result<RunSummary, SweepError> {
    let clock = Instant::now();
    spec.validate()?;
    let def = spec.definition()?;
    let id = store.sweep_id(&def)?;
    let total = spec.grid.len();
    let already_done = store.finished_count(id)?;
    progress.note(&format!(
        "sweep {id} `{}`: {total} points, {already_done} already done, {} to do",
        spec.label,
        total - already_done.min(total)
    ));
    if already_done < total {
        let pool = crate::search::thread_pool(jobs).map_err(|e| SweepError::Threads {
            jobs,
            message: e.message,
        })?;
        let solves = AtomicUsize::new(0);
        let (last, cap_hit) = run_rounds(store, spec, id, &pool, progress, options, &solves)?;
        // Recorded first: an interrupted finish resumes from the same last round.
        store.set_rounds(id, last, cap_hit)?;
        finish(store, &spec.grid, id, last, progress)?;
        if options.keep_seeds {
            store.drop_seeds_before(id, last)?;
        }
    }
    if !options.keep_seeds && store.seed_count(id)? > 0 {
        store.clear_seeds(id)?;
    }
    summarize(store, id, total, already_done, clock)
}

/// Runs the rounds not yet complete; returns the last round and whether it was stopped by the cap.
fn run_rounds(
    store: &mut Store,
    spec: &SweepSpec,
    id: i64,
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
    options: &RunOptions,
    solves: &AtomicUsize,
) -> Result<(u32, bool), SweepError> {
    let total = spec.grid.len();
    let complete = |store: &Store| -> Result<Option<crate::store::RoundCount>, SweepError> {
        Ok(store.seed_rounds(id)?.into_iter().rfind(|c| c.points >= total))
    };
    let mut last = complete(store)?;
    loop {
        if let Some(c) = last {
            // Round c.round + 1 reads only round c.round.
            store.drop_seeds_before(id, c.round)?;
            let converged = c.round >= 1 && c.improved == 0;
            if converged || c.round >= spec.max_rounds {
                return Ok((c.round, !converged));
            }
        }
        let round = last.map_or(0, |c| c.round + 1);
        run_round(store, spec, id, round, pool, progress, options, solves)?;
        last = complete(store)?;
        match last {
            Some(c) if c.round == round => progress.note(&format!(
                "round {round}: {} of {total} points improved",
                c.improved
            )),
            _ => {
                return Err(StoreError::BadRecord(format!(
                    "sweep {id}: round {round} finished but is not complete in the store"
                ))
                .into())
            }
        }
    }
}

/// The rounds' stores, shared by the worker threads: the one states are written to, and the one
/// the previous round is read from (the same store in a local run; a shard reads the merged
/// results and writes its own file).
struct Shared<'a> {
    write: Mutex<&'a mut Store>,
    read: Option<Mutex<&'a mut Store>>,
}

/// The store the previous round is read from.
fn lock<'a, 'b>(shared: &'b Shared<'a>) -> Result<std::sync::MutexGuard<'b, &'a mut Store>, SweepError> {
    shared
        .read
        .as_ref()
        .unwrap_or(&shared.write)
        .lock()
        .map_err(|_| poisoned())
}

/// The store a round's states are written to.
fn lock_write<'a, 'b>(
    shared: &'b Shared<'a>,
) -> Result<std::sync::MutexGuard<'b, &'a mut Store>, SweepError> {
    shared.write.lock().map_err(|_| poisoned())
}

/// Where a round reads from and writes to, and which of its points it computes.
pub(crate) struct RoundIo<'a> {
    /// The store the round's states go to, and the sweep's id there.
    pub write: (&'a mut Store, i64),
    /// The store holding round − 1's states and the sweep's id there (`None`: the write store).
    pub read: Option<(&'a mut Store, i64)>,
    /// The points computed (all when `None`).
    pub points: Option<&'a (dyn Fn(usize) -> bool + Sync)>,
}

/// Computes and stores every point of `round` not stored yet.
#[allow(clippy::too_many_arguments)]
fn run_round(
    store: &mut Store,
    spec: &SweepSpec,
    id: i64,
    round: u32,
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
    options: &RunOptions,
    solves: &AtomicUsize,
) -> Result<(), SweepError> {
    let io = RoundIo {
        write: (store, id),
        read: None,
        points: None,
    };
    run_round_io(io, spec, round, pool, progress, options, solves)
}

/// [`run_round`] between the stores of `io`, over its points.
pub(crate) fn run_round_io(
    io: RoundIo<'_>,
    spec: &SweepSpec,
    round: u32,
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
    options: &RunOptions,
    solves: &AtomicUsize,
) -> Result<(), SweepError> {
    let total = spec.grid.len();
    let (store, write_id) = io.write;
    let (mut read, id) = match io.read {
        Some((r, rid)) => (Some(r), rid),
        None => (None, write_id),
    };
    let wanted = |i: usize| io.points.is_none_or(|f| f(i));
    let mut done = Bits::new(total);
    store.for_each_seed(write_id, round, |i, _| done.set(i))?;
    // Points not computed here count as done.
    for i in (0..total).filter(|&i| !wanted(i)) {
        done.set(i);
    }
    // Which models' best changed in the previous round (round 0's are all new).
    let mut changed = [Bits::new(total), Bits::new(total)];
    if round > 0 {
        read.as_deref()
            .unwrap_or(&*store)
            .for_each_seed(id, round - 1, |i, c| {
                for (bits, c) in changed.iter_mut().zip(c) {
                    if c {
                        bits.set(i);
                    }
                }
            })?;
    }
    let stage = if round == 0 {
        "round 0 (cold starts)".to_string()
    } else {
        format!("round {round} (warm from neighbours and the other model)")
    };
    progress.begin(&stage, (total - done.count()) as u64);
    let shared = Shared {
        write: Mutex::new(store),
        read: read.take().map(Mutex::new),
    };
    let (done, changed) = (&done, &changed);
    let new_solver = || UtilitySolver::new(&spec.transcription, spec.solver.clone());
    let result = pool.install(|| {
        (0..total)
            .into_par_iter()
            .filter(|&i| !done.get(i))
            .try_for_each_init(new_solver, |solver, i| -> Result<(), SweepError> {
                if options.cancel.as_ref().is_some_and(CancelFlag::is_cancelled) {
                    return Err(SweepError::Cancelled);
                }
                if let Some(limit) = options.stop_after {
                    if solves.fetch_add(1, Ordering::SeqCst) >= limit {
                        return Err(SweepError::Interrupted);
                    }
                }
                let point = spec.grid.point(i).ok_or(StoreError::NoSuchSweep(id))?;
                let at = || describe_point(&point.values);
                let solver = solver.as_mut().map_err(|e| SweepError::Gait {
                    at: at(),
                    source: e.clone(),
                })?;
                let record = if round == 0 {
                    round_zero(spec, solver, &point)
                } else {
                    next_round(spec, id, round, solver, &point, changed, &shared)
                }
                .map_err(|e| match e {
                    SweepError::Gait { source, .. } => SweepError::Gait { at: at(), source },
                    other => other,
                })?;
                lock_write(&shared)?.put_seed(write_id, &record)?;
                progress.advance(1);
                Ok(())
            })
    });
    progress.end();
    result
}

fn gait_err(source: GaitError) -> SweepError {
    SweepError::Gait {
        at: String::new(),
        source,
    }
}

/// A model's outcome from its kept solve `g`, found by `start` in `round`.
fn outcome_of(g: &SolvedGait, start: &str, round: u32, seconds: f64) -> ModelOutcome {
    let optimal = g.converged_cot().is_some();
    let mut optima = Vec::new();
    if let Some(cot) = g.converged_cot() {
        add_optimum(
            &mut optima,
            Optimum {
                cot,
                family: Some(g.family()),
                start: start.to_string(),
                round,
            },
        );
    }
    ModelOutcome {
        status: g.status,
        cot: g.cot.is_finite().then_some(g.cot),
        iterations: g.iterations as u64,
        seconds,
        start: optimal.then(|| start.to_string()),
        round: optimal.then_some(round),
        family: optimal.then(|| g.family()),
        optima,
        solution: Some(g.clone()),
    }
}

/// The start word of a round-0 solve (shared with the refinement).
use crate::search::start_word;

/// Round 0 of a point: the utility solver's cold guesses and cross-model starts. Every converged,
/// polished solve of a model is one of the optima it has seen.
fn round_zero(
    spec: &SweepSpec,
    solver: &mut UtilitySolver,
    point: &GridPoint,
) -> Result<SeedRecord, SweepError> {
    let (p, t) = spec.at(point);
    let u = solver.compute(&p, &t, None).map_err(gait_err)?;
    let aaslip_start = crate::search::aaslip_start(u.aaslip_start);
    let model_outcome = |g: &SolvedGait, word: String| {
        let attempts = u.all_attempts.iter().filter(|a| a.model == g.model);
        let seconds = attempts.clone().map(|a| a.solve_seconds).sum::<f64>();
        let mut o = outcome_of(g, &word, 0, if seconds > 0.0 { seconds } else { g.solve_seconds });
        if o.is_optimal() {
            for a in attempts.filter(|a| a.polished && a.status.is_optimal() && a.cot.is_finite()) {
                add_optimum(
                    &mut o.optima,
                    Optimum {
                        cot: a.cot,
                        family: a.family,
                        start: start_word(Some(a.start), a.guess),
                        round: 0,
                    },
                );
            }
        }
        o
    };
    Ok(SeedRecord {
        index: point.index,
        round: 0,
        aslip: model_outcome(&u.aslip, start_word(u.aslip_start, u.aslip_guess)),
        aaslip: model_outcome(&u.aaslip, start_word(Some(aaslip_start), u.aaslip_guess)),
        improved: true,
        changed: [true, true],
    })
}

/// The neighbours of a point on every axis, lower before upper, with their start words.
fn neighbours(spec: &SweepSpec, point: &GridPoint) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (k, axis) in spec.grid.axes.iter().enumerate() {
        let c = point.coords[k];
        let mut coords = point.coords.clone();
        for (side, to) in [
            ("-", c.checked_sub(1)),
            ("+", Some(c + 1).filter(|&n| n < axis.len())),
        ] {
            if let Some(to) = to {
                coords[k] = to;
                out.push((
                    format!("neighbour:{}{side}", axis.name.column()),
                    spec.grid.index_of(&coords),
                ));
            }
        }
    }
    out
}

/// `g` polished to the tightest of [`POLISH_TOLS`] it reaches (`None` if none, or not converged).
fn polish(solver: &mut GaitSolver, g: &SolvedGait) -> Result<Option<SolvedGait>, SweepError> {
    crate::search::polish(solver, g).map_err(gait_err)
}

/// The converged solution of a model's outcome, if any (what other solves may start from).
fn seed_of(m: &ModelOutcome) -> Option<&SolvedGait> {
    m.solution
        .as_ref()
        .filter(|g| m.is_optimal() && g.converged_cot().is_some())
}

/// Keeps the best of `prev` and `candidates` (in order; the previous best wins ties, so a point
/// never gets worse and an unchanged input changes nothing). Returns the new outcome, whether the
/// best was replaced, and whether it improved by more than [`IMPROVEMENT`].
fn keep_best(
    prev: &ModelOutcome,
    candidates: Vec<(String, SolvedGait)>,
    round: u32,
    seconds: f64,
) -> (ModelOutcome, bool, bool) {
    let mut next = prev.clone();
    next.seconds += seconds;
    let mut best_cot = prev.converged_cot();
    let mut replaced = false;
    for (start, g) in candidates {
        let Some(cot) = g.converged_cot() else {
            continue;
        };
        add_optimum(
            &mut next.optima,
            Optimum {
                cot,
                family: Some(g.family()),
                start: start.clone(),
                round,
            },
        );
        if best_cot.is_none_or(|b| cot < b) {
            best_cot = Some(cot);
            replaced = true;
            let optima = std::mem::take(&mut next.optima);
            next = ModelOutcome {
                optima,
                ..outcome_of(&g, &start, round, next.seconds)
            };
        }
    }
    let improved = match (prev.converged_cot(), next.converged_cot()) {
        (None, Some(_)) => true,
        (Some(a), Some(b)) => a - b > IMPROVEMENT * a.abs(),
        _ => false,
    };
    (next, replaced, improved)
}

/// Round `round` ≥ 1 of a point, from round `round − 1`'s stored states.
fn next_round(
    spec: &SweepSpec,
    id: i64,
    round: u32,
    solver: &mut UtilitySolver,
    point: &GridPoint,
    changed: &[Bits; 2],
    shared: &Shared<'_>,
) -> Result<SeedRecord, SweepError> {
    let i = point.index;
    let missing = |j: usize| {
        SweepError::Store(StoreError::BadRecord(format!(
            "sweep {id}: no state of point {j} after round {}",
            round - 1
        )))
    };
    let prev = lock(shared)?
        .seed(id, round - 1, i, true)?
        .ok_or_else(|| missing(i))?;
    let near = neighbours(spec, point);
    // Only the inputs whose best changed in the previous round give new candidates: a start from
    // an unchanged input is the very solve made when it last changed, already kept or beaten.
    let fresh_neighbour = |m: usize, j: usize| changed[m].get(j);
    // (Round 0's utility made its cross-model starts before its last ASLIP start, so round 1
    // starts each model from the other's best again.)
    let fresh_other = |m: usize| changed[1 - m].get(i);
    let redo = [0, 1].map(|m| fresh_other(m) || near.iter().any(|(_, j)| fresh_neighbour(m, *j)));
    let mut next = SeedRecord {
        index: i,
        round,
        aslip: prev.aslip.clone(),
        aaslip: prev.aaslip.clone(),
        improved: false,
        changed: [false, false],
    };
    if !redo.iter().any(|r| *r) {
        return Ok(next);
    }
    let mut from_neighbours = Vec::with_capacity(near.len());
    for (word, j) in &near {
        if (0..2).any(|m| fresh_neighbour(m, *j)) {
            let s = lock(shared)?
                .seed(id, round - 1, *j, true)?
                .ok_or_else(|| missing(*j))?;
            from_neighbours.push((word.clone(), *j, s));
        }
    }
    let (p, t) = spec.at(point);
    for (m, model) in [Model::Aslip, Model::Aaslip].into_iter().enumerate() {
        if !redo[m] {
            continue;
        }
        fn pick(s: &SeedRecord, m: usize) -> &ModelOutcome {
            if m == 0 {
                &s.aslip
            } else {
                &s.aaslip
            }
        }
        let mut starts: Vec<(String, &SolvedGait)> = from_neighbours
            .iter()
            .filter(|(_, j, _)| fresh_neighbour(m, *j))
            .filter_map(|(word, _, s)| seed_of(pick(s, m)).map(|g| (word.clone(), g)))
            .collect();
        let other = if m == 0 { &prev.aaslip } else { &prev.aslip };
        if let Some(g) = seed_of(other).filter(|_| fresh_other(m)) {
            let word = if model == Model::Aaslip {
                "from-aslip"
            } else {
                "from-aaslip"
            };
            starts.push((word.to_string(), g));
        }
        let gs = if model == Model::Aslip {
            solver.aslip_solver()
        } else {
            solver.aaslip_solver()
        };
        let mut candidates = Vec::with_capacity(starts.len());
        let mut seconds = 0.0;
        // Every start of a round is an extra one (the cold starts of round 0 are kept).
        gs.set_iteration_cap(Some(gait::EXTRA_START_MAX_ITER));
        let best = pick(&prev, m).converged_cot();
        for (word, from) in starts {
            let g = gs.solve_warm(&p, &t, from).map_err(gait_err)?;
            if crate::search::cannot_win(&g, best) {
                seconds += g.solve_seconds;
                candidates.push((word, g));
                continue;
            }
            // Unlike a refinement's start, a candidate whose polish fails is dropped.
            match polish(gs, &g)? {
                Some(q) => {
                    seconds += q.solve_seconds;
                    candidates.push((word, q));
                }
                None => seconds += g.solve_seconds,
            }
        }
        gs.set_iteration_cap(None);
        let (outcome, replaced, improved) = keep_best(pick(&prev, m), candidates, round, seconds);
        next.changed[m] = replaced;
        next.improved |= improved;
        if m == 0 {
            next.aslip = outcome;
        } else {
            next.aaslip = outcome;
        }
    }
    Ok(next)
}

/// Writes every point's best after round `last` to `points` (those not written yet).
pub(crate) fn finish(
    store: &mut Store,
    grid: &Grid,
    id: i64,
    last: u32,
    progress: &dyn Progress,
) -> Result<(), SweepError> {
    let total = grid.len();
    let mut done = Bits::new(total);
    store.for_each_finished(id, |i| done.set(i))?;
    progress.begin("storing results", (total - done.count()) as u64);
    for i in (0..total).filter(|&i| !done.get(i)) {
        let point = grid.point(i).ok_or(StoreError::NoSuchSweep(id))?;
        let s = store.seed(id, last, i, true)?.ok_or_else(|| {
            StoreError::BadRecord(format!("sweep {id}: no state of point {i} after round {last}"))
        })?;
        let strip = |mut m: ModelOutcome| {
            if let Some(g) = m.solution.as_mut() {
                g.raw = gait::RawPoint::default();
            }
            m
        };
        let (aslip, aaslip) = (strip(s.aslip), strip(s.aaslip));
        let record = PointRecord {
            index: i,
            values: point.values,
            utility_percent: gait::utility_percent(aslip.converged_cot(), aaslip.converged_cot()),
            aslip,
            aaslip,
        };
        store.put_point(id, &record)?;
        progress.advance(1);
    }
    progress.end();
    Ok(())
}

fn poisoned() -> SweepError {
    SweepError::Poisoned(crate::search::Poisoned)
}

fn summarize(
    store: &Store,
    id: i64,
    total: usize,
    already_done: usize,
    clock: Instant,
) -> Result<RunSummary, SweepError> {
    let (mut failed, mut several) = (0, 0);
    store.for_each_point(id, false, |p| {
        failed += usize::from(p.utility_percent.is_none());
        several += usize::from(p.several_optima());
        Ok(())
    })?;
    let info = store.sweep(id)?;
    Ok(RunSummary {
        sweep_id: id,
        total,
        already_done,
        computed: info.finished - already_done.min(info.finished),
        failed,
        rounds: info.rounds.unwrap_or(0),
        round_cap_hit: info.round_cap_hit,
        several_optima: several,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Axis;
    use crate::testutil::synthetic;

    fn grid(spec: &str) -> Grid {
        Grid::new(vec![spec.parse::<Axis>().unwrap()]).unwrap()
    }

    fn gait_with(model: Model, cot: f64, optimal: bool) -> SolvedGait {
        let mut g = synthetic(model);
        g.cot = cot;
        g.status = if optimal {
            nlp::Status::Optimal
        } else {
            nlp::Status::IterationLimit
        };
        g.solve_seconds = 0.5;
        g
    }

    #[test]
    fn every_parameter_reads_and_writes_its_own_field() {
        for name in ParamName::ALL {
            let (mut p, mut t) = (ModelParams::default(), GaitTargets::default());
            let before: Vec<f64> = ParamName::ALL.iter().map(|n| param_value(&p, &t, *n)).collect();
            set_param(&mut p, &mut t, name, 1234.5);
            for (other, was) in ParamName::ALL.into_iter().zip(before) {
                let expected = if other == name { 1234.5 } else { was };
                assert_eq!(param_value(&p, &t, other), expected, "set {name}, read {other}");
            }
        }
    }

    #[test]
    fn definition_names_fixed_values_and_omits_varied_ones() {
        let mut spec = SweepSpec::new("t", grid("alpha=0:1:0.5"));
        spec.params.damping = 0.3;
        let def = spec.definition().unwrap();
        assert!(!def.fixed.contains_key(&ParamName::Alpha));
        assert_eq!(def.fixed[&ParamName::Damping], 0.3);
        assert_eq!(def.fixed.len(), ParamName::ALL.len() - 1);
        // The value of a varied parameter in the fixed settings does not matter.
        let mut other = spec.clone();
        other.targets.alpha = 0.9;
        assert_eq!(
            other.definition().unwrap().canonical_json().unwrap(),
            def.canonical_json().unwrap()
        );
        // Anything else does, the round cap included.
        let mut capped = spec.clone();
        capped.max_rounds = 3;
        assert_ne!(
            capped.definition().unwrap().canonical_json().unwrap(),
            def.canonical_json().unwrap()
        );
        other.transcription.knots = 20;
        assert_ne!(
            other.definition().unwrap().canonical_json().unwrap(),
            def.canonical_json().unwrap()
        );
        let p = spec.grid.point(2).unwrap();
        assert_eq!(spec.at(&p).1.alpha, 1.0);
        // The mesh continuation of fine meshes is part of the definition, absent below it.
        assert!(def.settings.get("coarse_knots").is_none());
        other.transcription.knots = 150;
        assert_eq!(other.definition().unwrap().settings["coarse_knots"], 30);
        assert_eq!(max_rounds_of(&def), Some(MAX_ROUNDS));
        assert_eq!(max_rounds_of(&capped.definition().unwrap()), Some(3));
    }

    #[test]
    fn invalid_points_are_refused_before_solving() {
        let spec = SweepSpec::new("t", grid("alpha=0.5:1.5:0.5"));
        let err = spec.validate().unwrap_err().to_string();
        assert!(err.contains("alpha=1.5") && err.contains("[0, 1]"), "{err}");
        let mut store = Store::in_memory().unwrap();
        assert!(run(&mut store, &spec, 1, &crate::progress::Silent).is_err());
        assert!(
            store.sweeps().unwrap().is_empty(),
            "nothing stored for an invalid sweep"
        );
    }

    #[test]
    fn neighbours_are_every_axis_both_sides_with_their_words() {
        let g = Grid::new(vec![
            "apex-height=0.9:1.0:0.05".parse::<Axis>().unwrap(),
            "alpha=0:1:0.5".parse::<Axis>().unwrap(),
        ])
        .unwrap();
        let spec = SweepSpec::new("t", g);
        let middle = spec.grid.point(4).unwrap();
        assert_eq!(middle.coords, [1, 1]);
        let words: Vec<(String, usize)> = neighbours(&spec, &middle);
        let expected = [
            ("neighbour:apex_height-", 1),
            ("neighbour:apex_height+", 7),
            ("neighbour:alpha-", 3),
            ("neighbour:alpha+", 5),
        ];
        assert_eq!(words, expected.map(|(w, j)| (w.to_string(), j)).to_vec());
        let corner = spec.grid.point(0).unwrap();
        let near: Vec<usize> = neighbours(&spec, &corner).into_iter().map(|(_, j)| j).collect();
        assert_eq!(near, [3, 1]);
    }

    #[test]
    fn bits_hold_one_bit_per_point() {
        let mut b = Bits::new(130);
        for i in [0, 63, 64, 129] {
            b.set(i);
        }
        b.set(500);
        assert!(b.get(0) && b.get(63) && b.get(64) && b.get(129));
        assert!(!b.get(1) && !b.get(128) && !b.get(500));
        assert_eq!(b.count(), 4);
        assert_eq!(b.0.len(), 3);
    }

    fn prev(cot: Option<f64>) -> ModelOutcome {
        match cot {
            Some(c) => outcome_of(&gait_with(Model::Aslip, c, true), "cold", 0, 1.0),
            None => outcome_of(&gait_with(Model::Aslip, 0.07, false), "cold", 0, 1.0),
        }
    }

    fn cands(cots: &[(f64, bool)]) -> Vec<(String, SolvedGait)> {
        cots.iter()
            .enumerate()
            .map(|(k, &(c, ok))| (format!("s{k}"), gait_with(Model::Aslip, c, ok)))
            .collect()
    }

    #[test]
    fn the_best_is_never_worse_than_the_previous_best_or_any_candidate() {
        let (next, replaced, improved) = keep_best(
            &prev(Some(0.05)),
            cands(&[(0.06, true), (0.01, false), (0.045, true), (0.047, true)]),
            2,
            3.0,
        );
        assert!(replaced && improved);
        assert_eq!(next.cot, Some(0.045));
        assert_eq!((next.start.as_deref(), next.round), (Some("s2"), Some(2)));
        assert_eq!(next.seconds, 4.0);
        let cots: Vec<f64> = next.optima.iter().map(|o| o.cot).collect();
        assert_eq!(
            cots,
            [0.045, 0.047, 0.05, 0.06],
            "every converged optimum seen, sorted"
        );
        assert_eq!(next.runner_up(), Some(0.047));
        // Worse or equal candidates keep the previous best, which is then unchanged.
        let p = prev(Some(0.05));
        let (next, replaced, improved) = keep_best(&p, cands(&[(0.05, true), (0.08, true)]), 1, 0.0);
        assert!(!replaced && !improved);
        assert_eq!(
            (next.cot, next.start.as_deref(), next.round),
            (Some(0.05), Some("cold"), Some(0))
        );
        assert_eq!(next.solution, p.solution);
        // An improvement below the threshold replaces the best but does not count.
        let (next, replaced, improved) = keep_best(&p, cands(&[(0.05 * (1.0 - 1e-9), true)]), 1, 0.0);
        assert!(replaced && !improved);
        assert!(next.cot < p.cot);
        // A model that had not converged improves with its first optimum; none keeps the failure.
        let failed = prev(None);
        let (next, replaced, improved) = keep_best(&failed, cands(&[(0.06, true)]), 1, 0.0);
        assert!(replaced && improved && next.is_optimal());
        let (next, replaced, improved) = keep_best(&failed, cands(&[(0.01, false)]), 1, 0.0);
        assert!(!replaced && !improved && !next.is_optimal());
        assert_eq!(next.status, nlp::Status::IterationLimit);
    }

    /// Adding a start (anywhere in the list) never makes the kept optimum worse.
    #[test]
    fn the_best_is_monotonic_under_added_starts() {
        use proptest::prelude::*;
        let mut runner = proptest::test_runner::TestRunner::deterministic();
        let cot = prop_oneof![3 => (0.01f64..0.1).prop_map(Some), 1 => Just(None)];
        let start = (0.01f64..0.1, any::<bool>());
        runner
            .run(
                &(
                    cot,
                    proptest::collection::vec(start.clone(), 0..6),
                    start,
                    0usize..7,
                ),
                |(p, list, extra, at)| {
                    let p = prev(p);
                    let (fewer, _, _) = keep_best(&p, cands(&list), 1, 0.0);
                    let mut more = list.clone();
                    more.insert(at.min(list.len()), extra);
                    let (with_extra, _, _) = keep_best(&p, cands(&more), 1, 0.0);
                    if let Some(a) = fewer.converged_cot() {
                        prop_assert!(with_extra.converged_cot().is_some_and(|b| b <= a));
                    }
                    prop_assert!(fewer.converged_cot().is_none() || with_extra.is_optimal());
                    if let Some(c) = p.converged_cot() {
                        prop_assert!(fewer.converged_cot().is_some_and(|b| b <= c));
                    }
                    for (_, g) in cands(&more) {
                        if let Some(c) = g.converged_cot() {
                            prop_assert!(with_extra.converged_cot().is_some_and(|b| b <= c));
                        }
                    }
                    Ok(())
                },
            )
            .unwrap();
    }

    /// A point without what differs from run to run (times).
    fn strip(mut p: PointRecord) -> PointRecord {
        for m in [&mut p.aslip, &mut p.aaslip] {
            m.seconds = 0.0;
            if let Some(g) = m.solution.as_mut() {
                g.solve_seconds = 0.0;
                let s = &mut g.solver_stats;
                for t in [
                    &mut s.eval_seconds,
                    &mut s.assembly_seconds,
                    &mut s.factor_seconds,
                    &mut s.solve_seconds,
                    &mut s.total_seconds,
                ] {
                    *t = 0.0;
                }
            }
        }
        p
    }

    /// Compares point lists without printing them whole (they hold trajectories).
    fn same(a: &[PointRecord], b: &[PointRecord], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (p, q) in a.iter().zip(b) {
            assert!(
                p == q,
                "{what}: point {} differs:\n{:?}\n{:?}",
                p.index,
                (&p.aslip.cot, &p.aslip.start, &p.aaslip.cot, &p.aaslip.start),
                (&q.aslip.cot, &q.aslip.start, &q.aaslip.cot, &q.aaslip.start)
            );
        }
    }

    #[test]
    fn run_resumes_and_does_not_depend_on_jobs_or_interruption() {
        let mut spec = SweepSpec::new("t", grid("apex-height=0.9:1.0:0.05"));
        spec.transcription.knots = 10;
        let silent = &crate::progress::Silent;
        let mut one = Store::in_memory().unwrap();
        let s1 = run(&mut one, &spec, 1, silent).unwrap();
        assert_eq!((s1.total, s1.computed, s1.already_done), (3, 3, 0));
        assert!(s1.rounds >= 1 && !s1.round_cap_hit, "{s1:?}");
        let again = run(&mut one, &spec, 1, silent).unwrap();
        assert_eq!(
            (again.computed, again.already_done, again.rounds),
            (0, 3, s1.rounds)
        );
        assert_eq!(one.seed_count(s1.sweep_id).unwrap(), 0, "seeds dropped when done");
        let expected: Vec<PointRecord> = one
            .points(s1.sweep_id, true)
            .unwrap()
            .into_iter()
            .map(strip)
            .collect();
        assert!(expected
            .iter()
            .all(|p| p.aslip.solution.as_ref().is_some_and(|g| g.raw.x.is_empty())));
        let mut two = Store::in_memory().unwrap();
        run(&mut two, &spec, 2, silent).unwrap();
        let b: Vec<PointRecord> = two.points(1, true).unwrap().into_iter().map(strip).collect();
        same(&expected, &b, "jobs 1 and 2");
        // Stopped after k point solves, then resumed (with other jobs): the same results.
        for (k, jobs) in [(1, 1), (3, 2), (5, 1)] {
            let mut broken = Store::in_memory().unwrap();
            let stop = RunOptions {
                stop_after: Some(k),
                ..RunOptions::default()
            };
            let err = run_with(&mut broken, &spec, jobs, silent, &stop).unwrap_err();
            assert!(matches!(err, SweepError::Interrupted));
            assert!(broken.seed_count(1).unwrap() >= k.min(3));
            let s = run_with(&mut broken, &spec, 3 - jobs, silent, &RunOptions::default()).unwrap();
            assert_eq!(s.rounds, s1.rounds);
            let c: Vec<PointRecord> = broken.points(1, true).unwrap().into_iter().map(strip).collect();
            same(&expected, &c, &format!("stopped after {k}"));
        }
        // Kept seeds: the last round's, one per point.
        let mut kept = Store::in_memory().unwrap();
        let keep = RunOptions {
            keep_seeds: true,
            ..RunOptions::default()
        };
        run_with(&mut kept, &spec, 1, silent, &keep).unwrap();
        assert_eq!(kept.seed_count(1).unwrap(), 3);
        assert_eq!(kept.seed_rounds(1).unwrap()[0].round, s1.rounds);
        // Dropped by a later run that does not ask to keep them.
        run(&mut kept, &spec, 1, silent).unwrap();
        assert_eq!(kept.seed_count(1).unwrap(), 0);
    }

    #[test]
    fn a_cancelled_sweep_stops_before_its_next_point_and_resumes() {
        let mut spec = SweepSpec::new("t", grid("apex-height=0.9:0.95:0.05"));
        spec.transcription.knots = 10;
        let mut store = Store::in_memory().unwrap();
        let cancel = CancelFlag::new();
        cancel.cancel();
        let options = RunOptions {
            cancel: Some(cancel.clone()),
            ..RunOptions::default()
        };
        let err = run_with(&mut store, &spec, 1, &crate::progress::Silent, &options).unwrap_err();
        assert!(matches!(err, SweepError::Cancelled), "{err}");
        assert_eq!(store.seed_count(1).unwrap(), 0, "no point starts once cancelled");
        let s = run(&mut store, &spec, 1, &crate::progress::Silent).unwrap();
        assert_eq!((s.total, s.already_done, s.computed), (2, 0, 2));
    }

    #[test]
    fn the_round_cap_is_reported_and_stored() {
        let mut spec = SweepSpec::new("t", grid("apex-height=0.9:0.95:0.05"));
        spec.transcription.knots = 10;
        spec.max_rounds = 0;
        let mut store = Store::in_memory().unwrap();
        let s = run(&mut store, &spec, 1, &crate::progress::Silent).unwrap();
        assert_eq!((s.rounds, s.round_cap_hit), (0, true), "round 0 always improves");
        let info = store.sweep(s.sweep_id).unwrap();
        assert_eq!((info.rounds, info.round_cap_hit), (Some(0), true));
        let points = store.points(s.sweep_id, false).unwrap();
        assert!(points.iter().all(|p| p.aslip.round == Some(0)));
    }
}
