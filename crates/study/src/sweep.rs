//! Running a sweep: the ankle utility at every grid point, in parallel, resumable.
//!
//! Every point is solved in two stages, so that results depend only on the sweep definition —
//! not on the number of jobs, the order points finish in, or whether the run was interrupted:
//!
//! 1. **Cold stage** (all points, in parallel): [`gait::UtilitySolver::compute`] without a
//!    neighbour — the ASLIP from its cold guess, the AASLIP from its cold guess and from the
//!    ASLIP optimum. The result is stored as the point's *seed*.
//! 2. **Neighbour stage** (all points, in parallel): each point is solved again warm-started
//!    from the seed of its nearest neighbour whose seed converged for both models (nearest in
//!    grid steps, in the fixed order of [`Grid::neighbours_by_distance`]). For each model the
//!    better optimum of the two stages is kept; when both converged but their CoTs differ by more
//!    than [`DISAGREEMENT`] (relative), the point is flagged: a sign of several local optima.
//!
//! Seeds are deterministic, so a seed recomputed after a crash equals the lost one. Each
//! finished point is committed in its own transaction; a killed run loses only points in flight.

use crate::grid::{Grid, GridPoint, ParamName};
use crate::progress::Progress;
use crate::store::{KeptStart, ModelOutcome, PointRecord, Store, StoreError, SweepDef};
use gait::{
    AaslipStart, GaitError, GaitTargets, ModelParams, SolvedGait, Transcription, UtilityResult, UtilitySolver,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;
use std::time::Instant;

/// Relative CoT difference above which the cold and neighbour starts are said to disagree.
pub const DISAGREEMENT: f64 = 1e-4;

/// Name of the multi-start strategy, recorded in every sweep definition.
pub const STRATEGY: &str =
    "cold-stage, then warm from nearest converged neighbour's cold stage; keep best (v1)";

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
            strategy: STRATEGY.to_string(),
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
    /// Finished points where the cold and neighbour starts disagreed.
    pub disagreements: usize,
    /// Wall-clock seconds of this run.
    pub seconds: f64,
}

/// A seed as stored: its JSON, or `null` if it would not read back as the same result.
fn encode_seed(result: &UtilityResult) -> Result<String, serde_json::Error> {
    let text = serde_json::to_string(result)?;
    match serde_json::from_str::<UtilityResult>(&text) {
        Ok(back) if &back == result => Ok(text),
        _ => Ok("null".to_string()),
    }
}

/// A stored seed (`None` for `null`).
fn decode_seed(text: &str) -> Result<Option<UtilityResult>, serde_json::Error> {
    serde_json::from_str(text)
}

/// What is known of a point's seed (its cold-stage result) without holding it: seeds stay in
/// the store and are read back when a point or its neighbour needs them, so a sweep's memory
/// does not grow with its grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SeedState {
    /// Not stored faithfully (JSON has no NaN; a failed solve's record may hold some): it is
    /// recomputed when needed — it is deterministic.
    Missing,
    /// Stored, not converged: no neighbour starts from it.
    Stored,
    /// Stored and converged: neighbours may start from it.
    Usable,
}

impl SeedState {
    fn of(result: Option<&UtilityResult>) -> Self {
        match result {
            None => SeedState::Missing,
            Some(r) if r.is_optimal() => SeedState::Usable,
            Some(_) => SeedState::Stored,
        }
    }
}

/// Runs (or resumes) a sweep into `store` with `jobs` worker threads.
pub fn run(
    store: &mut Store,
    spec: &SweepSpec,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<RunSummary, SweepError> {
    let clock = Instant::now();
    spec.validate()?;
    let def = spec.definition()?;
    let id = store.sweep_id(&def)?;
    let total = spec.grid.len();
    let finished = store.finished_indices(id)?;
    let already_done = finished.len();
    let todo: Vec<usize> = (0..total).filter(|i| !finished.contains(i)).collect();
    progress.note(&format!(
        "sweep {id} `{}`: {total} points, {already_done} already done, {} to do",
        spec.label,
        todo.len()
    ));
    if todo.is_empty() {
        store.clear_seeds(id)?;
        return summarize(store, id, total, already_done, 0, clock);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| SweepError::Threads {
            jobs,
            message: e.to_string(),
        })?;

    // Stage 1: seeds. Note the stored ones; compute the missing ones.
    let mut seeds = vec![SeedState::Missing; total];
    let stored = store.seed_indices(id)?;
    for &i in &stored {
        if let Some(text) = store.seed(id, i)? {
            seeds[i] = SeedState::of(decode_seed(&text)?.as_ref());
        }
    }
    let missing: Vec<usize> = (0..total).filter(|i| !stored.contains(i)).collect();
    let shared = Mutex::new(&mut *store);
    let point_of = |i: usize| spec.grid.point(i).ok_or(StoreError::NoSuchSweep(id));
    // One solver per worker thread, reused for its points.
    let new_solver = || UtilitySolver::new(&spec.transcription, spec.solver.clone());
    // Point `i`'s utility, cold or from `neighbour`, with errors that name the point.
    let compute = |solver: &mut Result<UtilitySolver, GaitError>,
                   i: usize,
                   neighbour: Option<&UtilityResult>|
     -> Result<UtilityResult, SweepError> {
        let point = point_of(i)?;
        let at = || describe_point(&point.values);
        let solver = solver.as_mut().map_err(|e| SweepError::Gait {
            at: at(),
            source: e.clone(),
        })?;
        let (p, t) = spec.at(&point);
        solver
            .compute(&p, &t, neighbour)
            .map_err(|source| SweepError::Gait { at: at(), source })
    };
    if !missing.is_empty() {
        progress.begin("cold starts", missing.len() as u64);
        let computed: Vec<(usize, SeedState)> = pool.install(|| {
            missing
                .par_iter()
                .map_init(
                    new_solver,
                    |solver, &i| -> Result<(usize, SeedState), SweepError> {
                        let result = compute(solver, i, None)?;
                        let text = encode_seed(&result)?;
                        shared.lock().map_err(|_| poisoned())?.put_seed(id, i, &text)?;
                        progress.advance(1);
                        Ok((i, SeedState::of((text != "null").then_some(&result))))
                    },
                )
                .collect::<Result<Vec<_>, SweepError>>()
        })?;
        progress.end();
        for (i, state) in computed {
            seeds[i] = state;
        }
    }

    // Stage 2: neighbour warm starts and the finished points.
    progress.begin("neighbour starts", todo.len() as u64);
    let seeds = &seeds;
    // Exactly what a resumed run reads back: the stored seed.
    let read_seed = |i: usize| -> Result<Option<UtilityResult>, SweepError> {
        let text = shared.lock().map_err(|_| poisoned())?.seed(id, i)?;
        Ok(match text {
            Some(text) => decode_seed(&text)?,
            None => None,
        })
    };
    pool.install(|| {
        todo.par_iter()
            .try_for_each_init(new_solver, |solver, &i| -> Result<(), SweepError> {
                let point = point_of(i)?;
                // A seed that could not be stored is recomputed (identically).
                let own = match seeds[i] {
                    SeedState::Missing => None,
                    _ => read_seed(i)?,
                };
                let own = match own {
                    Some(s) => s,
                    None => compute(solver, i, None)?,
                };
                let neighbour = spec
                    .grid
                    .neighbours_by_distance(i)
                    .into_iter()
                    .find(|&j| seeds[j] == SeedState::Usable);
                let from = match neighbour {
                    Some(j) => read_seed(j)?,
                    None => None,
                };
                let warm = match &from {
                    Some(n) => Some(compute(solver, i, Some(n))?),
                    None => None,
                };
                let neighbour = neighbour.filter(|_| from.is_some());
                let record = combine(&point, &own, warm.as_ref(), neighbour);
                shared.lock().map_err(|_| poisoned())?.put_point(id, &record)?;
                progress.advance(1);
                Ok(())
            })
    })?;
    progress.end();
    if store.finished_indices(id)?.len() == total {
        store.clear_seeds(id)?;
    }
    summarize(store, id, total, already_done, todo.len(), clock)
}

fn poisoned() -> SweepError {
    SweepError::Store(StoreError::Sqlite(rusqlite::Error::InvalidQuery))
}

fn summarize(
    store: &Store,
    id: i64,
    total: usize,
    already_done: usize,
    computed: usize,
    clock: Instant,
) -> Result<RunSummary, SweepError> {
    let points = store.points(id, false)?;
    Ok(RunSummary {
        sweep_id: id,
        total,
        already_done,
        computed,
        failed: points.iter().filter(|p| p.utility_percent.is_none()).count(),
        disagreements: points.iter().filter(|p| p.disagree()).count(),
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// The kept solution's record for the store: its trajectory, without the raw optimizer point.
fn solution_json(g: &SolvedGait) -> Option<String> {
    let mut light = g.clone();
    light.raw = gait::RawPoint::default();
    serde_json::to_string(&light).ok()
}

fn disagree(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() > DISAGREEMENT * a.abs().min(b.abs()),
        _ => false,
    }
}

/// Of candidates in order of preference, the one [`gait::best_converged`] keeps.
fn pick<'a>(candidates: &[(KeptStart, &'a SolvedGait)]) -> (KeptStart, &'a SolvedGait) {
    candidates[gait::best_converged(candidates.iter().map(|&(_, g)| g)).unwrap_or(0)]
}

fn outcome(
    kept: (KeptStart, &SolvedGait),
    seconds: f64,
    cot_cold: Option<f64>,
    cot_neighbour: Option<f64>,
) -> ModelOutcome {
    let (start, g) = kept;
    ModelOutcome {
        status: g.status,
        cot: g.cot.is_finite().then_some(g.cot),
        iterations: g.iterations as u64,
        seconds,
        start: g.is_optimal().then_some(start),
        cot_cold,
        cot_neighbour,
        disagree: disagree(cot_cold, cot_neighbour),
        solution_json: solution_json(g),
    }
}

fn aaslip_start(stage_is_neighbour: bool, s: AaslipStart) -> KeptStart {
    match (stage_is_neighbour, s) {
        (_, AaslipStart::Cold) => KeptStart::Cold,
        (false, AaslipStart::FromAslip) => KeptStart::Aslip,
        (true, AaslipStart::FromAslip) => KeptStart::NeighbourAslip,
        (_, AaslipStart::FromNeighbour) => KeptStart::Neighbour,
    }
}

fn aaslip_seconds(r: &UtilityResult) -> f64 {
    r.attempts.iter().map(|a| a.solve_seconds).sum()
}

/// Merges the cold stage and the (optional) neighbour stage of one point.
fn combine(
    point: &GridPoint,
    cold: &UtilityResult,
    warm: Option<&UtilityResult>,
    neighbour: Option<usize>,
) -> PointRecord {
    let mut aslip_c: Vec<(KeptStart, &SolvedGait)> = vec![(KeptStart::Cold, &cold.aslip)];
    let mut aaslip_c: Vec<(KeptStart, &SolvedGait)> =
        vec![(aaslip_start(false, cold.aaslip_start), &cold.aaslip)];
    let (mut aslip_secs, mut aaslip_secs) = (cold.aslip.solve_seconds, aaslip_seconds(cold));
    if let Some(w) = warm {
        let s = if w.aslip.start == gait::Start::Warm {
            KeptStart::Neighbour
        } else {
            KeptStart::Cold
        };
        aslip_c.push((s, &w.aslip));
        aaslip_c.push((aaslip_start(true, w.aaslip_start), &w.aaslip));
        aslip_secs += w.aslip.solve_seconds;
        aaslip_secs += aaslip_seconds(w);
    }
    let aslip = outcome(
        pick(&aslip_c),
        aslip_secs,
        cold.aslip.converged_cot(),
        warm.and_then(|w| w.aslip.converged_cot()),
    );
    let aaslip = outcome(
        pick(&aaslip_c),
        aaslip_secs,
        cold.aaslip.converged_cot(),
        warm.and_then(|w| w.aaslip.converged_cot()),
    );
    let utility_percent = gait::utility_percent(aslip.converged_cot(), aaslip.converged_cot());
    PointRecord {
        index: point.index,
        values: point.values.clone(),
        aslip,
        aaslip,
        utility_percent,
        neighbour: warm.and(neighbour),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Axis;
    use crate::testutil::synthetic;
    use gait::{Attempt, Model};

    fn grid(spec: &str) -> Grid {
        Grid::new(vec![spec.parse::<Axis>().unwrap()]).unwrap()
    }

    fn gait_with(model: Model, cot: f64, optimal: bool, warm: bool) -> SolvedGait {
        let mut g = synthetic(model);
        g.cot = cot;
        g.status = if optimal {
            nlp::Status::Optimal
        } else {
            nlp::Status::IterationLimit
        };
        g.start = if warm {
            gait::Start::Warm
        } else {
            gait::Start::Cold
        };
        g.solve_seconds = 0.5;
        g
    }

    fn result(aslip: SolvedGait, aaslip: SolvedGait, start: AaslipStart) -> UtilityResult {
        let attempt = Attempt {
            start,
            status: aaslip.status,
            cot: aaslip.cot,
            iterations: aaslip.iterations,
            solve_seconds: aaslip.solve_seconds,
        };
        let u = gait::utility_percent(aslip.converged_cot(), aaslip.converged_cot());
        UtilityResult {
            aslip,
            aaslip,
            utility_percent: u,
            aaslip_start: start,
            aaslip_cold_cot: None,
            aaslip_warm_cot: None,
            aaslip_neighbour_cot: None,
            attempts: vec![attempt],
            polish_tol: None,
            aslip_start: None,
            aslip_guess: None,
            aaslip_guess: None,
            all_attempts: Vec::new(),
        }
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
        // Anything else does.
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
    fn combine_keeps_the_better_start_and_flags_disagreement() {
        let point = grid("alpha=0:1:0.5").point(1).unwrap();
        let cold = result(
            gait_with(Model::Aslip, 0.050, true, false),
            gait_with(Model::Aaslip, 0.049, true, false),
            AaslipStart::FromAslip,
        );
        let warm = result(
            gait_with(Model::Aslip, 0.048, true, true),
            gait_with(Model::Aaslip, 0.0490000001, true, true),
            AaslipStart::FromNeighbour,
        );
        let r = combine(&point, &cold, Some(&warm), Some(0));
        assert_eq!(r.aslip.start, Some(KeptStart::Neighbour));
        assert_eq!(r.aslip.cot, Some(0.048));
        assert!(r.aslip.disagree, "0.050 vs 0.048 is beyond the threshold");
        assert_eq!(
            r.aaslip.start,
            Some(KeptStart::Aslip),
            "cold stage wins, ties within threshold do not flag"
        );
        assert!(!r.aaslip.disagree);
        assert_eq!(r.neighbour, Some(0));
        assert!((r.utility_percent.unwrap() - 100.0 * (0.048 - 0.049) / 0.048).abs() < 1e-12);
        assert_eq!(r.aslip.seconds, 1.0);
        // The stored solution carries the trajectory but not the optimizer's raw point.
        let g: SolvedGait = serde_json::from_str(r.aaslip.solution_json.as_deref().unwrap()).unwrap();
        assert_eq!(g.knots.len(), 30);
        assert!(g.raw.x.is_empty());
    }

    #[test]
    fn combine_without_neighbour_or_convergence() {
        let point = grid("alpha=0:1:0.5").point(0).unwrap();
        let cold = result(
            gait_with(Model::Aslip, 0.05, false, false),
            gait_with(Model::Aaslip, 0.04, true, false),
            AaslipStart::Cold,
        );
        let r = combine(&point, &cold, None, Some(3));
        assert_eq!(r.neighbour, None);
        assert_eq!(r.aslip.status, nlp::Status::IterationLimit);
        assert_eq!(r.aslip.start, None);
        assert_eq!(r.utility_percent, None);
        assert_eq!(r.aaslip.start, Some(KeptStart::Cold));
        assert_eq!(r.aaslip.cot_neighbour, None);
    }

    #[test]
    fn seeds_with_nan_are_marked_for_recomputation() {
        let ok = result(
            gait_with(Model::Aslip, 0.05, true, false),
            gait_with(Model::Aaslip, 0.04, true, false),
            AaslipStart::Cold,
        );
        let text = encode_seed(&ok).unwrap();
        assert_eq!(decode_seed(&text).unwrap().as_ref(), Some(&ok));
        let mut bad = ok.clone();
        bad.aslip.cot = f64::NAN;
        assert_eq!(encode_seed(&bad).unwrap(), "null");
    }

    #[test]
    fn run_resumes_and_does_not_depend_on_jobs() {
        let spec = SweepSpec::new("t", grid("apex-height=0.95:1.0:0.05"));
        let strip = |mut p: PointRecord| {
            for m in [&mut p.aslip, &mut p.aaslip] {
                m.seconds = 0.0;
                m.solution_json = None;
            }
            p
        };
        let mut one = Store::in_memory().unwrap();
        let s1 = run(&mut one, &spec, 1, &crate::progress::Silent).unwrap();
        assert_eq!((s1.total, s1.computed, s1.already_done), (2, 2, 0));
        let again = run(&mut one, &spec, 1, &crate::progress::Silent).unwrap();
        assert_eq!((again.computed, again.already_done), (0, 2));
        let mut two = Store::in_memory().unwrap();
        run(&mut two, &spec, 2, &crate::progress::Silent).unwrap();
        let a: Vec<PointRecord> = one
            .points(s1.sweep_id, true)
            .unwrap()
            .into_iter()
            .map(strip)
            .collect();
        let b: Vec<PointRecord> = two
            .points(s1.sweep_id, true)
            .unwrap()
            .into_iter()
            .map(strip)
            .collect();
        assert_eq!(a, b);
        assert_eq!(
            one.seed_indices(s1.sweep_id).unwrap().len(),
            0,
            "seeds dropped when done"
        );
    }
}
