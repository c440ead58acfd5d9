//! Errors of the gait library.

/// What went wrong before or around a solve. A solve that runs but does not converge is not an
/// error: it returns a [`crate::SolvedGait`] whose status says how it ended.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// A parameter is outside its allowed range (or not a finite number).
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    InvalidParameter {
        /// The parameter's name as it appears in the serialized settings (`apex_height`,
        /// `damping`, `knots`, …).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words (`"> 0"`, `"[0, 1]"`, …).
        allowed: &'static str,
    },
    /// A warm start was taken from a gait of another shape (mesh or formulation).
    #[error("cannot warm-start from this gait: {reason}")]
    WarmStartMismatch {
        /// Why the two gaits are incompatible.
        reason: String,
    },
    /// The cold-start guess of a gait cannot be evaluated (parameters and targets each in
    /// range, but together beyond what the model's arithmetic holds), so it has no knots.
    #[error("the cold-start guess cannot be evaluated: {reason}")]
    GuessNotFinite {
        /// What went wrong in the evaluation.
        reason: &'static str,
    },
    /// An initial point ([`crate::InitialPoint`]) is not a start of the program it is to start.
    #[error("cannot solve from this initial point: {reason}")]
    InitialPointMismatch {
        /// Why the point does not fit.
        reason: String,
    },
    /// The interior-point solver refuses its options.
    #[error("invalid solver options: {0}")]
    InvalidOptions(#[from] nlp::OptionsError),
}

impl GaitError {
    /// The offending parameter's name, if the error is about one.
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            GaitError::InvalidParameter { name, .. } => Some(name),
            GaitError::WarmStartMismatch { .. }
            | GaitError::InitialPointMismatch { .. }
            | GaitError::GuessNotFinite { .. } => None,
            GaitError::InvalidOptions(e) => Some(e.option()),
        }
    }
}
