//! The ankle utility `U = 100 (CoT_ASLIP − CoT_AASLIP) / CoT_ASLIP`, computed honestly: the
//! ASLIP first, then the AASLIP from several starts (cold, and warm from the ASLIP optimum, where
//! `τ ≡ 0` is feasible), keeping the best. The converged solves are polished (see
//! [`GaitSolver::polish`]) to a common tolerance, so that the CoTs are compared at the same,
//! tight accuracy.

use serde::{Deserialize, Serialize};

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
    /// The kept AASLIP solve, by [`best_converged`] over the attempts in the order tried: the
    /// converged one of least CoT, or the first attempt if none converged.
    pub aaslip: SolvedGait,
    /// `100 (CoT_ASLIP − CoT_AASLIP) / CoT_ASLIP` ([`utility_percent`]); absent unless both
    /// solves converged.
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

/// Tolerances tried, tightest first, to polish the compared solves to a common accuracy.
const POLISH_TOLS: [f64; 2] = [1e-10, 1e-9];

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
                .find_map(|(s, g)| if *s == start { g.converged_cot() } else { None })
        };
        let (aaslip_cold_cot, aaslip_warm_cot, aaslip_neighbour_cot) = (
            cot_of(AaslipStart::Cold),
            cot_of(AaslipStart::FromAslip),
            cot_of(AaslipStart::FromNeighbour),
        );
        // (`results` holds at least the first attempt.)
        let best = best_converged(results.iter().map(|(_, g)| g)).unwrap_or(0);
        let (aaslip_start, aaslip) = results.swap_remove(best);
        let utility_percent = utility_percent(aslip.converged_cot(), aaslip.converged_cot());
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

    /// When no AASLIP solve converges, the utility keeps the first attempt (the cold one), not
    /// the last (the one from the ASLIP optimum).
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
        assert_eq!(starts, [AaslipStart::Cold, AaslipStart::FromAslip]);
        assert!(r.attempts.iter().all(|a| a.status == nlp::Status::IterationLimit));
        assert_eq!(r.aaslip_start, AaslipStart::Cold);
        assert_eq!(r.aaslip.start, crate::Start::Cold);
        assert_eq!(r.utility_percent, None);
    }

    /// With a neighbour, when no AASLIP solve converges (from the neighbour, from the ASLIP
    /// optimum, nor the cold fallback), the utility keeps the first attempt: the neighbour's.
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
        assert_eq!(
            starts,
            [
                AaslipStart::FromNeighbour,
                AaslipStart::FromAslip,
                AaslipStart::Cold
            ]
        );
        assert!(r.attempts.iter().all(|a| a.status == nlp::Status::IterationLimit));
        assert_eq!(r.aaslip_start, AaslipStart::FromNeighbour);
        assert_eq!(r.aaslip.start, crate::Start::Warm);
        assert_eq!(r.aaslip.status, nlp::Status::IterationLimit);
        assert_eq!(r.utility_percent, None);
    }
}
