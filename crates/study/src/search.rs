//! The pieces of the multi-start search that sweeps ([`crate::sweep`]) and refinement
//! ([`crate::refine`]) share: the polish ladder, warm starts with the extra starts' iteration
//! cap, the start words, the worker pool and the error of a poisoned store lock.

use gait::{
    AaslipStart, GaitError, GaitSolver, GaitTargets, Guess, ModelParams, SolvedGait, UtilityResult,
    UtilityStart,
};

/// A worker thread panicked while it held the shared store, so the store's state is unknown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("a worker thread panicked while it held the results store; nothing after its last committed point was written")]
pub struct Poisoned;

/// A worker pool could not be started.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot start {jobs} worker threads: {message}")]
pub struct ThreadsError {
    /// Jobs asked for.
    pub jobs: usize,
    /// What rayon said.
    pub message: String,
}

/// A pool of `jobs` worker threads (at least one).
pub fn thread_pool(jobs: usize) -> Result<rayon::ThreadPool, ThreadsError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| ThreadsError {
            jobs,
            message: e.to_string(),
        })
}

/// Whether a warm start's converged CoT is more than [`crate::sweep::UNPOLISHED_MARGIN`]
/// (relative) above `best`: a polish moves a CoT by about 1e-7, so such a candidate cannot win
/// and is kept unpolished, as an optimum seen at the solver's own accuracy.
pub fn cannot_win(g: &SolvedGait, best: Option<f64>) -> bool {
    matches!((g.converged_cot(), best), (Some(c), Some(b)) if c > b * (1.0 + crate::sweep::UNPOLISHED_MARGIN))
}

/// `g` polished to the tightest of [`gait::POLISH_TOLS`] it reaches (`None` if none, or not
/// converged).
pub fn polish(solver: &mut GaitSolver, g: &SolvedGait) -> Result<Option<SolvedGait>, GaitError> {
    for tol in gait::POLISH_TOLS {
        if let Some(q) = solver.polish(g, tol)? {
            return Ok(Some(q));
        }
    }
    Ok(None)
}

/// A warm solve from `from` with at most [`gait::EXTRA_START_MAX_ITER`] iterations (an extra
/// start), the solver's own cap restored after it.
pub fn warm_capped(
    solver: &mut GaitSolver,
    params: &ModelParams,
    targets: &GaitTargets,
    from: &SolvedGait,
) -> Result<SolvedGait, GaitError> {
    let cap = solver.iteration_cap();
    solver.set_iteration_cap(Some(gait::EXTRA_START_MAX_ITER));
    let g = solver.solve_warm(params, targets, from);
    solver.set_iteration_cap(cap);
    g
}

/// The start word of a utility's kept solve: `cold:<guess>` for a cold guess, else the
/// utility's word (`from-aslip`, `from-aaslip`, `from-neighbour`).
pub fn start_word(start: Option<UtilityStart>, guess: Option<Guess>) -> String {
    match (guess, start) {
        (Some(g), _) => format!("cold:{g}"),
        (None, Some(s)) => s.as_str().to_string(),
        (None, None) => "cold".to_string(),
    }
}

/// The [`UtilityStart`] of an AASLIP start.
pub fn aaslip_start(s: AaslipStart) -> UtilityStart {
    match s {
        AaslipStart::Cold => UtilityStart::Cold,
        AaslipStart::FromAslip => UtilityStart::FromAslip,
        AaslipStart::FromNeighbour => UtilityStart::FromNeighbour,
    }
}

/// The start words of a utility result's kept ASLIP and AASLIP.
pub fn utility_words(u: &UtilityResult) -> (String, String) {
    (
        start_word(u.aslip_start, u.aslip_guess),
        start_word(Some(aaslip_start(u.aaslip_start)), u.aaslip_guess),
    )
}

/// The start word of a warm start from a grid neighbour along `column` (`-` below, `+` above).
pub fn neighbour_word(column: &str, below: bool) -> String {
    format!("neighbour:{column}{}", if below { "-" } else { "+" })
}

/// Starts whose errors were counted rather than fatal: how many, and the first one's message.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StartErrors {
    /// Starts that failed with an error (not a solver status: a start that could not be made).
    pub count: usize,
    /// The first such error.
    pub first: Option<String>,
}

impl StartErrors {
    /// Counts `e`.
    pub fn note(&mut self, e: &GaitError) {
        self.count += 1;
        if self.first.is_none() {
            self.first = Some(e.to_string());
        }
    }

    /// `r`'s value, or `None` with its error counted.
    pub fn ok<T>(&mut self, r: Result<T, GaitError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.note(&e);
                None
            }
        }
    }

    /// Adds another count.
    pub fn merge(&mut self, other: &StartErrors) {
        self.count += other.count;
        if self.first.is_none() {
            self.first.clone_from(&other.first);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_words_follow_the_sweep_vocabulary() {
        assert_eq!(
            start_word(Some(UtilityStart::Cold), Some(Guess::Grounded)),
            "cold:grounded"
        );
        assert_eq!(start_word(Some(UtilityStart::FromAslip), None), "from-aslip");
        assert_eq!(start_word(None, None), "cold");
        assert_eq!(neighbour_word("apex_height", true), "neighbour:apex_height-");
        assert_eq!(neighbour_word("apex_height", false), "neighbour:apex_height+");
    }

    #[test]
    fn start_errors_count_and_keep_the_first_message() {
        let mut e = StartErrors::default();
        assert_eq!(e.ok::<u8>(Ok(3)), Some(3));
        let bad = || {
            Err::<u8, _>(GaitError::WarmStartMismatch {
                reason: "first".into(),
            })
        };
        assert_eq!(e.ok(bad()), None);
        assert_eq!(e.ok(bad()), None);
        assert_eq!(e.count, 2);
        assert!(e.first.as_deref().is_some_and(|m| m.contains("first")));
        let mut total = StartErrors::default();
        total.merge(&e);
        assert_eq!(total, e);
    }

    #[test]
    fn a_pool_of_zero_jobs_has_one_thread() {
        assert_eq!(thread_pool(0).map(|p| p.current_num_threads()), Ok(1));
    }
}
