//! The termination tests (IPOPT's `IpOptErrorConvCheck`): optimality, the acceptable level,
//! divergence and the iteration and time limits.

use super::algorithm::RunSettings;
use super::iterate::Iterate;
use super::layout::unscaled_violation;
use crate::Status;

/// Iterates beyond this magnitude count as diverging (IPOPT's `diverging_iterates_tol`).
const DIVERGING: f64 = 1e20;

/// The verdict on an iterate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// Go on; `at_acceptable_level` says whether the iterate meets the acceptable tolerances
    /// (a line search failing there stops the solve as [`Status::Acceptable`]).
    Continue {
        at_acceptable_level: bool,
    },
    Stop(Status),
}

/// The tests, with the count of consecutive iterates at the acceptable level.
#[derive(Default)]
pub(crate) struct ConvergenceCheck {
    acceptable_level_run: usize,
}

impl ConvergenceCheck {
    /// Tests the iterate `it` of iteration `iteration` (restoration iterations included),
    /// whose scaled optimality error at `μ = 0` is `e0`.
    pub(crate) fn check(&mut self, s: &RunSettings, it: &mut Iterate, e0: f64, iteration: usize) -> Verdict {
        let o = s.options;
        if e0 <= s.limits.tol && unscaled_within(s, it, o.constr_viol_tol, o.dual_inf_tol, o.compl_inf_tol) {
            return Verdict::Stop(Status::Optimal);
        }
        let at_acceptable_level = !s.is_restoration
            && e0 <= o.acceptable_tol
            && unscaled_within(
                s,
                it,
                o.acceptable_constr_viol_tol,
                o.acceptable_dual_inf_tol,
                o.acceptable_compl_inf_tol,
            );
        self.acceptable_level_run = if at_acceptable_level {
            self.acceptable_level_run + 1
        } else {
            0
        };
        if o.acceptable_iter > 0 && self.acceptable_level_run >= o.acceptable_iter {
            return Verdict::Stop(Status::Acceptable);
        }
        if it.w.iter().any(|v| v.abs() > DIVERGING) {
            return Verdict::Stop(Status::Diverging);
        }
        if iteration >= s.limits.max_iter {
            return Verdict::Stop(Status::IterationLimit);
        }
        if s.start_time.elapsed().as_secs_f64() > s.limits.max_wall_time {
            return Verdict::Stop(Status::TimeLimit);
        }
        Verdict::Continue { at_acceptable_level }
    }
}

/// Whether the unscaled violation, dual infeasibility and complementarity of `it` are within
/// the given tolerances.
fn unscaled_within(s: &RunSettings, it: &mut Iterate, viol_tol: f64, dual_tol: f64, compl_tol: f64) -> bool {
    let (dual, _, compl) = it.errors(0.0);
    let os = s.obj_scale;
    let viol = unscaled_violation(it.lay, s.con_scale, &it.w, &it.g);
    viol <= viol_tol && dual / os <= dual_tol && compl / os <= compl_tol
}
