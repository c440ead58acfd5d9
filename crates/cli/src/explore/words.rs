//! A solve's status in words, for the page: a failure says why, never a blank.

use nlp::Status;

/// What a status means for the person looking at the page.
pub fn status_words(status: Status) -> &'static str {
    match status {
        Status::Optimal => "optimal: the least cost of transport for these targets",
        Status::Acceptable => {
            "not converged: the solver stalled at a point meeting only its looser acceptable tolerances"
        }
        Status::LocallyInfeasible => {
            "no gait reaches these targets within the leg-force, leg-length and actuator bounds"
        }
        Status::RestorationFailed => {
            "no feasible gait found: the solver could not get back to the constraints (restoration failed)"
        }
        Status::IterationLimit => "not converged within the solver's iteration limit",
        Status::TimeLimit => "not converged within the solver's time limit",
        Status::Diverging => "the solver's iterates grew without bound",
        Status::NumericalFailure => "a solver step could not be computed (numerical failure)",
        Status::InvalidProblem => "the program could not be set up for these values",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_status_has_distinct_words() {
        let words: std::collections::HashSet<&str> = Status::ALL.iter().map(|&s| status_words(s)).collect();
        assert_eq!(words.len(), Status::ALL.len());
        assert!(words.iter().all(|w| !w.is_empty()));
    }
}
