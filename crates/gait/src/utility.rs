//! The ankle utility `U = 100 (CoT_ASLIP − CoT_AASLIP) / CoT_ASLIP`, computed honestly: the
//! ASLIP first, then the AASLIP from several starts (cold, and warm from the ASLIP optimum, where
//! `τ ≡ 0` is feasible), keeping the best. The converged solves are polished (see
//! [`GaitSolver::polish`]) to a common tolerance, so that the CoTs are compared at the same,
//! tight accuracy.

use serde::{Deserialize, Serialize};

use crate::record::status_word;
use crate::{GaitError, GaitSolver, GaitTargets, Model, ModelParams, SolvedGait, Transcription};

/// Where an AASLIP solve started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AaslipStart {
    /// The cold-start guess built from the targets.
    Cold,
    /// The ASLIP optimum of the same gait, with zero ankle torque.
    FromAslip,
    /// A neighbouring gait's AASLIP optimum.
    FromNeighbour,
}

/// One AASLIP solve of a utility computation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Where it started.
    pub start: AaslipStart,
    /// How it ended.
    #[serde(with = "status_word")]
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
    /// The ASLIP optimum.
    pub aslip: SolvedGait,
    /// The best AASLIP optimum found.
    pub aaslip: SolvedGait,
    /// `100 (CoT_ASLIP − CoT_AASLIP) / CoT_ASLIP`; absent unless both solves converged.
    pub utility_percent: Option<f64>,
    /// Which start gave `aaslip`.
    pub aaslip_start: AaslipStart,
    /// CoT of the AASLIP from the cold guess (absent if not tried or not converged).
    pub aaslip_cold_cot: Option<f64>,
    /// CoT of the AASLIP warm-started from the ASLIP optimum (absent if not tried or not
    /// converged).
    pub aaslip_warm_cot: Option<f64>,
    /// CoT of the AASLIP warm-started from a neighbour (absent if not tried or not converged).
    pub aaslip_neighbour_cot: Option<f64>,
    /// Every AASLIP solve made, in order.
    pub attempts: Vec<Attempt>,
    /// Tolerance all the compared solves were polished to: 1e-10, or 1e-9 if one of them cannot
    /// reach 1e-10 (absent if polishing failed and the solver's own tolerance applies).
    pub polish_tol: Option<f64>,
}

/// Tolerances tried, tightest first, to polish the compared solves to a common accuracy.
const POLISH_TOLS: [f64; 2] = [1e-10, 1e-9];

impl UtilityResult {
    /// Whether both the ASLIP and the kept AASLIP solve converged.
    pub fn is_optimal(&self) -> bool {
        self.aslip.is_optimal() && self.aaslip.is_optimal()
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

    /// The utility of the gait `params`, `targets`. With `neighbour` (a utility result of the
    /// same transcription at nearby values), the ASLIP starts from the neighbour's ASLIP and the
    /// AASLIP from the neighbour's AASLIP instead of cold (falling back to cold solves if those
    /// fail); the AASLIP is always also started from this gait's ASLIP optimum.
    pub fn compute(
        &mut self,
        params: &ModelParams,
        targets: &GaitTargets,
        neighbour: Option<&UtilityResult>,
    ) -> Result<UtilityResult, GaitError> {
        let mut aslip = match neighbour {
            Some(n) => self.aslip.solve_warm(params, targets, &n.aslip)?,
            None => self.aslip.solve(params, targets)?,
        };
        if !aslip.is_optimal() && neighbour.is_some() {
            aslip = self.aslip.solve(params, targets)?;
        }

        let mut results: Vec<(AaslipStart, SolvedGait)> = Vec::new();
        match neighbour {
            Some(n) => results.push((
                AaslipStart::FromNeighbour,
                self.aaslip.solve_warm(params, targets, &n.aaslip)?,
            )),
            None => results.push((AaslipStart::Cold, self.aaslip.solve(params, targets)?)),
        }
        if aslip.is_optimal() {
            results.push((
                AaslipStart::FromAslip,
                self.aaslip.solve_warm(params, targets, &aslip)?,
            ));
        }
        if !results.iter().any(|(_, g)| g.is_optimal()) && neighbour.is_some() {
            results.push((AaslipStart::Cold, self.aaslip.solve(params, targets)?));
        }

        // Compare at a common accuracy: polish the ASLIP and every converged AASLIP at the
        // tightest tolerance all of them reach.
        let mut polish_tol = None;
        for tol in POLISH_TOLS {
            let Some(a) = self.aslip.polish(&aslip, tol)? else {
                continue;
            };
            let mut polished = Vec::with_capacity(results.len());
            let mut all = true;
            for (s, g) in &results {
                if g.is_optimal() {
                    match self.aaslip.polish(g, tol)? {
                        Some(q) => polished.push((*s, q)),
                        None => {
                            all = false;
                            break;
                        }
                    }
                } else {
                    polished.push((*s, g.clone()));
                }
            }
            if all {
                aslip = a;
                results = polished;
                polish_tol = Some(tol);
                break;
            }
        }
        let attempts: Vec<Attempt> = results
            .iter()
            .map(|(s, g)| Attempt {
                start: *s,
                status: g.status,
                cot: g.cot,
                iterations: g.iterations,
                solve_seconds: g.solve_seconds,
            })
            .collect();
        let cot_of = |start: AaslipStart| {
            results
                .iter()
                .find(|(s, g)| *s == start && g.is_optimal())
                .map(|(_, g)| g.cot)
        };
        let (aaslip_cold_cot, aaslip_warm_cot, aaslip_neighbour_cot) = (
            cot_of(AaslipStart::Cold),
            cot_of(AaslipStart::FromAslip),
            cot_of(AaslipStart::FromNeighbour),
        );
        // Keep the converged solve of least CoT; if none converged, the last one tried.
        let best = results
            .iter()
            .enumerate()
            .filter(|(_, (_, g))| g.is_optimal())
            .min_by(|a, b| a.1 .1.cot.total_cmp(&b.1 .1.cot))
            .map_or(results.len() - 1, |(i, _)| i);
        let (aaslip_start, aaslip) = results.swap_remove(best);
        let utility_percent =
            (aslip.is_optimal() && aaslip.is_optimal()).then(|| 100.0 * (aslip.cot - aaslip.cot) / aslip.cot);
        Ok(UtilityResult {
            aslip,
            aaslip,
            utility_percent,
            aaslip_start,
            aaslip_cold_cot,
            aaslip_warm_cot,
            aaslip_neighbour_cot,
            attempts,
            polish_tol,
        })
    }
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
