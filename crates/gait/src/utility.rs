//! The ankle utility `U = 100 (CoT_ASLIP − CoT_AASLIP) / CoT_ASLIP`, computed honestly: each
//! model from every member of the family of cold guesses ([`Guess`]), the AASLIP also from the
//! best ASLIP (where `τ ≡ 0` is feasible) and the ASLIP from the best AASLIP (its torque
//! dropped), keeping each model's best. The converged solves are polished (see
//! [`GaitSolver::polish`]) to a common tolerance, so that the CoTs are compared at the same,
//! tight accuracy.

use serde::{Deserialize, Serialize};

use crate::{
    Family, GaitError, GaitSolver, GaitTargets, Guess, Model, ModelParams, SolvedGait, Transcription,
    EXTRA_START_MAX_ITER,
};

/// Where an AASLIP solve started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AaslipStart {
    /// A cold-start guess built from the targets (which one: [`UtilityResult::aaslip_guess`]).
    Cold,
    /// The best ASLIP solve of the same gait, with zero ankle torque.
    FromAslip,
    /// A neighbouring gait's AASLIP optimum.
    FromNeighbour,
}

/// Where a solve of either model in a utility computation started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UtilityStart {
    /// A member of the family of cold-start guesses.
    Cold,
    /// The best ASLIP solve of the same gait, with zero ankle torque (AASLIP solves).
    FromAslip,
    /// The best AASLIP solve of the same gait, its torque dropped (ASLIP solves).
    FromAaslip,
    /// A neighbouring gait's optimum of the same model.
    FromNeighbour,
}

impl UtilityStart {
    /// The word used in outputs (`"cold"`, `"from-aslip"`, `"from-aaslip"`, `"from-neighbour"`).
    pub fn as_str(self) -> &'static str {
        match self {
            UtilityStart::Cold => "cold",
            UtilityStart::FromAslip => "from-aslip",
            UtilityStart::FromAaslip => "from-aaslip",
            UtilityStart::FromNeighbour => "from-neighbour",
        }
    }
}

impl std::fmt::Display for UtilityStart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One solve, of either model, of a utility computation (after polishing, if it was polished).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelAttempt {
    /// Which model.
    pub model: Model,
    /// Where it started.
    pub start: UtilityStart,
    /// The cold guess it started from (`None` for a warm start).
    pub guess: Option<Guess>,
    /// The family of the gait it found, from the solution itself (`None` unless converged).
    pub family: Option<Family>,
    /// How it ended.
    pub status: nlp::Status,
    /// Its cost of transport.
    pub cot: f64,
    /// Solver iterations (with its polish, if polished).
    pub iterations: usize,
    /// Seconds in the solver (with its polish, if polished).
    pub solve_seconds: f64,
    /// Whether it was polished.
    pub polished: bool,
}

/// One AASLIP solve of a utility computation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Where it started.
    pub start: AaslipStart,
    /// How it ended.
    pub status: nlp::Status,
    /// Its cost of transport.
    pub cot: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Seconds in the solver.
    pub solve_seconds: f64,
}

/// The ankle utility of one gait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UtilityResult {
    /// The kept ASLIP solve, by [`best_converged`] over the ASLIP solves in the order tried.
    pub aslip: SolvedGait,
    /// The kept AASLIP solve, by [`best_converged`] over the attempts in the order tried: the
    /// converged one of least CoT, or the first attempt if none converged.
    pub aaslip: SolvedGait,
    /// `100 (CoT_ASLIP − CoT_AASLIP) / CoT_ASLIP` ([`utility_percent`]); absent unless both
    /// solves converged.
    pub utility_percent: Option<f64>,
    /// Which start gave `aaslip`.
    pub aaslip_start: AaslipStart,
    /// Least CoT of the AASLIP from the cold guesses (absent if none was tried or converged).
    pub aaslip_cold_cot: Option<f64>,
    /// CoT of the AASLIP warm-started from the ASLIP optimum (absent if not tried or not
    /// converged).
    pub aaslip_warm_cot: Option<f64>,
    /// CoT of the AASLIP warm-started from a neighbour (absent if not tried or not converged).
    pub aaslip_neighbour_cot: Option<f64>,
    /// Every AASLIP solve made, in order.
    pub attempts: Vec<Attempt>,
    /// Which start gave `aslip` (`None` only in a result stored before it was recorded).
    #[serde(default)]
    pub aslip_start: Option<UtilityStart>,
    /// The cold guess that gave `aslip` (`None` if a warm start did, or in a result stored
    /// before it was recorded).
    #[serde(default)]
    pub aslip_guess: Option<Guess>,
    /// The cold guess that gave `aaslip` (`None` if a warm start did, or in a result stored
    /// before it was recorded).
    #[serde(default)]
    pub aaslip_guess: Option<Guess>,
    /// Every solve of both models, in the order made: the ASLIP from the neighbour and from each
    /// distinct guess ([`Guess::distinct`]), the AASLIP likewise and from the best ASLIP, then
    /// the ASLIP from the best AASLIP (empty in a result stored before it was recorded).
    #[serde(default)]
    pub all_attempts: Vec<ModelAttempt>,
    /// Tolerance all the compared solves were polished to: 1e-10, or 1e-9 if one of them cannot
    /// reach 1e-10 (absent if polishing failed and the solver's own tolerance applies).
    pub polish_tol: Option<f64>,
}

/// The ankle utility `100 (CoT_ASLIP − CoT_AASLIP) / CoT_ASLIP` from the CoTs of converged
/// solves ([`SolvedGait::converged_cot`]): `None` unless both are given.
pub fn utility_percent(aslip_cot: Option<f64>, aaslip_cot: Option<f64>) -> Option<f64> {
    match (aslip_cot, aaslip_cot) {
        (Some(a), Some(b)) => Some(100.0 * (a - b) / a),
        _ => None,
    }
}

/// Which of several solves of one gait to keep, the solves listed in order of preference (for
/// a utility, the order tried; for a sweep, its own stage first): the index of the converged one
/// of least CoT ([`SolvedGait::converged_cot`]; the first of equal ones). If none converged,
/// the first: the preferred start's failure is the one reported, whatever was tried after it.
/// `None` only for no solves.
pub fn best_converged<'a>(gaits: impl IntoIterator<Item = &'a SolvedGait>) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    let mut any = false;
    for (i, g) in gaits.into_iter().enumerate() {
        any = true;
        if let Some(cot) = g.converged_cot() {
            match best {
                Some((_, b)) if b <= cot => {}
                _ => best = Some((i, cot)),
            }
        }
    }
    best.map(|(i, _)| i).or(any.then_some(0))
}

/// Tolerances tried, tightest first, to polish the compared solves to a common accuracy (the
/// utility's, a sweep's rounds' and a refinement's, so that all their CoTs compare).
pub const POLISH_TOLS: [f64; 2] = [1e-10, 1e-9];

impl UtilityResult {
    /// Whether both the ASLIP and the kept AASLIP solve converged to a finite CoT
    /// ([`SolvedGait::converged_cot`]), as [`utility_percent`] needs.
    pub fn is_optimal(&self) -> bool {
        self.aslip.converged_cot().is_some() && self.aaslip.converged_cot().is_some()
    }
}

/// A pair of solvers (ASLIP and AASLIP) of one transcription, for repeated utility computations.
pub struct UtilitySolver {
    aslip: GaitSolver,
    aaslip: GaitSolver,
}

impl UtilitySolver {
    /// Solvers for both models under `transcription`.
    pub fn new(transcription: &Transcription, options: nlp::Options) -> Result<Self, GaitError> {
        Ok(Self {
            aslip: GaitSolver::new(Model::Aslip, transcription, options.clone())?,
            aaslip: GaitSolver::new(Model::Aaslip, transcription, options)?,
        })
    }

    /// Solve both models' cold gaits by mesh continuation from `coarse_knots` (see
    /// [`GaitSolver::set_continuation`]).
    pub fn set_continuation(&mut self, coarse_knots: Option<usize>) -> Result<(), GaitError> {
        self.aslip.set_continuation(coarse_knots)?;
        self.aaslip.set_continuation(coarse_knots)
    }

    /// The ASLIP solver.
    pub fn aslip_solver(&mut self) -> &mut GaitSolver {
        &mut self.aslip
    }

    /// The AASLIP solver.
    pub fn aaslip_solver(&mut self) -> &mut GaitSolver {
        &mut self.aaslip
    }

    /// The utility of the gait `params`, `targets`: each model solved from every distinct member
    /// of the family of cold guesses ([`Guess::distinct`]), the AASLIP also from the best ASLIP
    /// (with `τ = 0`) and the ASLIP from the best AASLIP (its torque dropped); with `neighbour`
    /// (a utility result of the same transcription at nearby values), each model also from the
    /// neighbour's, first. Every converged solve is polished to a common tolerance, and each
    /// model keeps its best by [`best_converged`] in the order tried, so adding a start can only
    /// lower a kept CoT.
    pub fn compute(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        neighbour: Option<&UtilityResult>,
    ) -> Result<UtilityResult, GaitError> {
        params.validate()?;
        targets.validate()?;
        let guesses = Guess::distinct(params, targets);
        // Every start but the standard guess is an extra one, with a smaller budget.
        let caps = (self.aslip.iteration_cap(), self.aaslip.iteration_cap());
        let result = self.compute_starts(params, targets, neighbour, &guesses);
        self.aslip.set_iteration_cap(caps.0);
        self.aaslip.set_iteration_cap(caps.1);
        result
    }

    /// Sets the iteration cap of both solvers to that of a start from `guess` (`None` for a
    /// warm start): the standard guess keeps the options' budget, every other start
    /// [`EXTRA_START_MAX_ITER`].
    fn cap_for(&mut self, guess: Option<Guess>) {
        let cap = (guess != Some(Guess::Standard)).then_some(EXTRA_START_MAX_ITER);
        self.aslip.set_iteration_cap(cap);
        self.aaslip.set_iteration_cap(cap);
    }

    fn compute_starts(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        neighbour: Option<&UtilityResult>,
        guesses: &[Guess],
    ) -> Result<UtilityResult, GaitError> {
        let mut aslip: Vec<Candidate> = Vec::new();
        if let Some(n) = neighbour {
            self.cap_for(None);
            let g = self.aslip.solve_warm(params, targets, &n.aslip)?;
            aslip.push(Candidate::neighbour(g));
        }
        for &guess in guesses {
            self.cap_for(Some(guess));
            let g = self.aslip.solve_from_guess(params, targets, guess)?;
            aslip.push(Candidate::new(UtilityStart::Cold, Some(guess), g));
        }

        let mut aaslip: Vec<Candidate> = Vec::new();
        if let Some(n) = neighbour {
            self.cap_for(None);
            let g = self.aaslip.solve_warm(params, targets, &n.aaslip)?;
            aaslip.push(Candidate::neighbour(g));
        }
        for &guess in guesses {
            self.cap_for(Some(guess));
            let g = self.aaslip.solve_from_guess(params, targets, guess)?;
            aaslip.push(Candidate::new(UtilityStart::Cold, Some(guess), g));
        }
        // The formulation's own start, the AASLIP from the ASLIP optimum, keeps the full budget.
        self.cap_for(Some(Guess::Standard));
        for from in cross_starts(&aslip) {
            let g = self.aaslip.solve_warm(params, targets, &aslip[from].gait)?;
            let mut c = Candidate::new(UtilityStart::FromAslip, None, g);
            c.from_neighbour = aslip[from].from_neighbour;
            aaslip.push(c);
        }
        self.cap_for(None);
        for from in cross_starts(&aaslip) {
            let g = self.aslip.solve_warm(params, targets, &aaslip[from].gait)?;
            let mut c = Candidate::new(UtilityStart::FromAaslip, None, g);
            c.from_neighbour = aaslip[from].from_neighbour;
            aslip.push(c);
        }

        // Compare at a common accuracy: polish every converged solve of both models at the
        // tightest tolerance all of them reach.
        let mut polish_tol = None;
        'tols: for tol in POLISH_TOLS {
            let (mut pa, mut pb) = (Vec::new(), Vec::new());
            for (solver, list, out) in [
                (&mut self.aslip, &aslip, &mut pa),
                (&mut self.aaslip, &aaslip, &mut pb),
            ] {
                for c in list.iter() {
                    let gait = if c.gait.is_optimal() {
                        match solver.polish(&c.gait, tol)? {
                            Some(q) => q,
                            None => continue 'tols,
                        }
                    } else {
                        c.gait.clone()
                    };
                    out.push(Candidate { gait, ..*c });
                }
            }
            aslip = pa;
            aaslip = pb;
            polish_tol = Some(tol);
            break;
        }

        let all_attempts: Vec<ModelAttempt> = aslip.iter().chain(&aaslip).map(Candidate::attempt).collect();
        let attempts: Vec<Attempt> = aaslip
            .iter()
            .map(|c| Attempt {
                start: c.aaslip_start(),
                status: c.gait.status,
                cot: c.gait.cot,
                iterations: c.gait.iterations,
                solve_seconds: c.gait.solve_seconds,
            })
            .collect();
        let least = |start: UtilityStart| {
            aaslip
                .iter()
                .filter(|c| c.start == start)
                .filter_map(|c| c.gait.converged_cot())
                .reduce(f64::min)
        };
        let (aaslip_cold_cot, aaslip_warm_cot, aaslip_neighbour_cot) = (
            least(UtilityStart::Cold),
            least(UtilityStart::FromAslip),
            least(UtilityStart::FromNeighbour),
        );
        // (Each list holds at least one solve: `Guess::distinct` is never empty.)
        let take = |mut list: Vec<Candidate>| -> Result<Candidate, GaitError> {
            match best_converged(list.iter().map(|c| &c.gait)) {
                Some(i) => Ok(list.swap_remove(i)),
                None => Err(GaitError::InvalidParameter {
                    name: "guesses",
                    value: 0.0,
                    allowed: "at least one guess",
                }),
            }
        };
        let (a, b) = (take(aslip)?, take(aaslip)?);
        let utility_percent = utility_percent(a.gait.converged_cot(), b.gait.converged_cot());
        Ok(UtilityResult {
            aaslip_start: b.aaslip_start(),
            aslip_start: Some(a.start),
            aslip_guess: a.guess,
            aaslip_guess: b.guess,
            aslip: a.gait,
            aaslip: b.gait,
            utility_percent,
            aaslip_cold_cot,
            aaslip_warm_cot,
            aaslip_neighbour_cot,
            attempts,
            all_attempts,
            polish_tol,
        })
    }
}

/// One solve of a utility computation, with where it started.
struct Candidate {
    start: UtilityStart,
    guess: Option<Guess>,
    /// Whether a neighbour's optimum started it, or the solve that started it.
    from_neighbour: bool,
    gait: SolvedGait,
}

impl Candidate {
    fn new(start: UtilityStart, guess: Option<Guess>, gait: SolvedGait) -> Self {
        Self {
            start,
            guess,
            from_neighbour: false,
            gait,
        }
    }

    fn neighbour(gait: SolvedGait) -> Self {
        Self {
            from_neighbour: true,
            ..Self::new(UtilityStart::FromNeighbour, None, gait)
        }
    }

    fn attempt(&self) -> ModelAttempt {
        let g = &self.gait;
        ModelAttempt {
            model: g.model,
            start: self.start,
            guess: self.guess,
            family: g.converged_cot().map(|_| g.family()),
            status: g.status,
            cot: g.cot,
            iterations: g.iterations,
            solve_seconds: g.solve_seconds,
            polished: g.polished,
        }
    }

    /// The start in the AASLIP's own words (an AASLIP solve never starts from an AASLIP).
    fn aaslip_start(&self) -> AaslipStart {
        match self.start {
            UtilityStart::Cold | UtilityStart::FromAaslip => AaslipStart::Cold,
            UtilityStart::FromAslip => AaslipStart::FromAslip,
            UtilityStart::FromNeighbour => AaslipStart::FromNeighbour,
        }
    }
}

/// The solves of one model that start the other model: the best converged one owing nothing to
/// a neighbour, and the best converged one of all if that is another. The first is the start a
/// computation without the neighbour makes too, so a neighbour only adds starts: it can never
/// make a kept optimum worse.
fn cross_starts(list: &[Candidate]) -> Vec<usize> {
    let best = |own: bool| -> Option<usize> {
        let idx: Vec<usize> = (0..list.len())
            .filter(|&i| !(own && list[i].from_neighbour))
            .collect();
        let i = idx[best_converged(idx.iter().map(|&i| &list[i].gait))?];
        list[i].gait.converged_cot().map(|_| i)
    };
    let mut out: Vec<usize> = best(true).into_iter().collect();
    if let Some(i) = best(false).filter(|i| !out.contains(i)) {
        out.push(i);
    }
    out
}

/// The ankle utility of one gait with default solver settings.
pub fn ankle_utility(
    params: &ModelParams,
    targets: &GaitTargets,
    transcription: &Transcription,
) -> Result<UtilityResult, GaitError> {
    params.validate()?;
    targets.validate()?;
    UtilitySolver::new(transcription, crate::default_solver_options())?.compute(params, targets, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gait(cot: f64, status: nlp::Status) -> SolvedGait {
        let tr = Transcription {
            knots: 5,
            ..Transcription::default()
        };
        let mut g = GaitSolver::new(Model::Aslip, &tr, crate::default_solver_options())
            .and_then(|mut s| s.solve(&ModelParams::default(), &GaitTargets::default()))
            .unwrap();
        g.cot = cot;
        g.status = status;
        g
    }

    #[test]
    fn best_converged_keeps_the_least_cot_or_else_the_first() {
        use nlp::Status::{Acceptable, IterationLimit, Optimal};
        let (fail, ok) = (|c| gait(c, IterationLimit), |c| gait(c, Optimal));
        let best = |v: &[SolvedGait]| best_converged(v);
        assert_eq!(best(&[fail(0.01), ok(0.05), ok(0.04), ok(0.04)]), Some(2));
        assert_eq!(best(&[ok(f64::NAN), ok(0.05)]), Some(1));
        // Acceptable is not converged; nothing converged keeps the first.
        assert_eq!(best(&[fail(0.01), gait(0.02, Acceptable), fail(0.03)]), Some(0));
        assert_eq!(best(&[]), None);
    }

    #[test]
    fn utility_percent_needs_both_converged_cots() {
        assert_eq!(
            utility_percent(Some(0.05), Some(0.04)),
            Some(100.0 * (0.05 - 0.04) / 0.05)
        );
        assert_eq!(utility_percent(None, Some(0.04)), None);
        assert_eq!(utility_percent(Some(0.05), None), None);
        assert_eq!(gait(0.05, nlp::Status::Optimal).converged_cot(), Some(0.05));
        assert_eq!(gait(f64::INFINITY, nlp::Status::Optimal).converged_cot(), None);
        assert_eq!(gait(0.05, nlp::Status::Acceptable).converged_cot(), None);
    }

    /// A utility is optimal exactly when both kept solves have a converged CoT: a converged
    /// status with a non-finite CoT is not optimal (as it gives no utility percent).
    #[test]
    fn is_optimal_needs_both_converged_cots() {
        let result = |aslip: SolvedGait, aaslip: SolvedGait| UtilityResult {
            utility_percent: utility_percent(aslip.converged_cot(), aaslip.converged_cot()),
            aslip,
            aaslip,
            aaslip_start: AaslipStart::Cold,
            aaslip_cold_cot: None,
            aaslip_warm_cot: None,
            aaslip_neighbour_cot: None,
            attempts: Vec::new(),
            aslip_start: Some(UtilityStart::Cold),
            aslip_guess: Some(Guess::Standard),
            aaslip_guess: Some(Guess::Standard),
            all_attempts: Vec::new(),
            polish_tol: None,
        };
        let ok = |c| gait(c, nlp::Status::Optimal);
        let r = result(ok(0.05), ok(0.04));
        assert!(r.is_optimal() && r.utility_percent.is_some());
        for bad in [f64::NAN, f64::INFINITY] {
            for r in [result(ok(bad), ok(0.04)), result(ok(0.05), ok(bad))] {
                assert!(r.aslip.is_optimal() && r.aaslip.is_optimal());
                assert!(!r.is_optimal());
                assert_eq!(r.utility_percent, None);
            }
        }
    }

    /// A result stored before the guess family (without its fields) still reads, the new fields
    /// empty.
    #[test]
    fn a_result_stored_before_the_family_reads() {
        let ok = gait(0.05, nlp::Status::Optimal);
        let r = UtilityResult {
            utility_percent: Some(0.0),
            aslip: ok.clone(),
            aaslip: ok,
            aaslip_start: AaslipStart::Cold,
            aaslip_cold_cot: Some(0.05),
            aaslip_warm_cot: None,
            aaslip_neighbour_cot: None,
            attempts: Vec::new(),
            aslip_start: Some(UtilityStart::Cold),
            aslip_guess: Some(Guess::Grounded),
            aaslip_guess: Some(Guess::Standard),
            all_attempts: Vec::new(),
            polish_tol: Some(1e-10),
        };
        let mut v = serde_json::to_value(&r).unwrap();
        for key in ["aslip_start", "aslip_guess", "aaslip_guess", "all_attempts"] {
            assert!(v.as_object_mut().unwrap().remove(key).is_some(), "{key}");
        }
        let old: UtilityResult = serde_json::from_value(v).unwrap();
        assert_eq!(
            (old.aslip_start, old.aslip_guess, old.aaslip_guess),
            (None, None, None)
        );
        assert!(old.all_attempts.is_empty());
        assert_eq!(old.aslip, r.aslip);
    }

    /// When no AASLIP solve converges, the utility keeps the first attempt (the standard cold
    /// guess), not a later one (another guess, or the one from the ASLIP optimum).
    #[test]
    fn nothing_converged_keeps_the_first_attempt() {
        let mut u = UtilitySolver::new(&Transcription::default(), crate::default_solver_options()).unwrap();
        let one = nlp::Options {
            max_iter: 1,
            ..u.aaslip_solver().options().clone()
        };
        u.aaslip_solver().set_options(one).unwrap();
        let r = u
            .compute(&ModelParams::default(), &GaitTargets::default(), None)
            .unwrap();
        assert!(r.aslip.is_optimal());
        let starts: Vec<AaslipStart> = r.attempts.iter().map(|a| a.start).collect();
        let guesses = Guess::distinct(&ModelParams::default(), &GaitTargets::default());
        let mut want = vec![AaslipStart::Cold; guesses.len()];
        want.push(AaslipStart::FromAslip);
        assert_eq!(starts, want);
        assert!(r.attempts.iter().all(|a| a.status == nlp::Status::IterationLimit));
        assert_eq!(r.aaslip_start, AaslipStart::Cold);
        assert_eq!(r.aaslip_guess, Some(Guess::Standard));
        // No AASLIP converged, so the ASLIP is not tried from one.
        assert!(r.all_attempts.iter().all(|a| a.start != UtilityStart::FromAaslip));
        assert_eq!(r.aaslip.start, crate::Start::Cold);
        assert_eq!(r.utility_percent, None);
    }

    /// With a neighbour, when no AASLIP solve converges (from the neighbour, from the cold
    /// guesses, nor from the ASLIP optimum), the utility keeps the first attempt: the
    /// neighbour's.
    #[test]
    fn nothing_converged_from_a_neighbour_keeps_the_first_attempt() {
        let mut u = UtilitySolver::new(&Transcription::default(), crate::default_solver_options()).unwrap();
        let params = ModelParams::default();
        let near = GaitTargets {
            apex_velocity: 1.1,
            ..GaitTargets::default()
        };
        let neighbour = u.compute(&params, &near, None).unwrap();
        assert!(neighbour.is_optimal());
        let one = nlp::Options {
            max_iter: 1,
            ..u.aaslip_solver().options().clone()
        };
        u.aaslip_solver().set_options(one).unwrap();
        let r = u
            .compute(&params, &GaitTargets::default(), Some(&neighbour))
            .unwrap();
        assert!(r.aslip.is_optimal());
        let starts: Vec<AaslipStart> = r.attempts.iter().map(|a| a.start).collect();
        let guesses = Guess::distinct(&params, &GaitTargets::default());
        let mut want = vec![AaslipStart::FromNeighbour];
        want.extend(vec![AaslipStart::Cold; guesses.len()]);
        // From the best ASLIP of the cold guesses, and from the best of all if that is the one
        // from the neighbour.
        let from_aslip = starts.len() - want.len();
        assert!((1..=2).contains(&from_aslip), "{starts:?}");
        want.extend(vec![AaslipStart::FromAslip; from_aslip]);
        assert_eq!(starts, want);
        assert!(r.attempts.iter().all(|a| a.status == nlp::Status::IterationLimit));
        assert_eq!(r.aaslip_start, AaslipStart::FromNeighbour);
        assert_eq!(r.aaslip.start, crate::Start::Warm);
        assert_eq!(r.aaslip.status, nlp::Status::IterationLimit);
        assert_eq!(r.utility_percent, None);
    }
}
