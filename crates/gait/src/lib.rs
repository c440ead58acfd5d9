//! Minimum cost-of-transport periodic gaits of the ankle-actuated spring-loaded inverted pendulum
//! (AASLIP) and of the actuated SLIP without ankle (ASLIP), and the ankle utility that compares
//! them, after Hector, Green, Sencer & Hurst, "Ankle Torque During Mid-Stance Does Not Lower
//! Energy Requirements of Steady Gaits".
//!
//! The stance phase is transcribed by direct collocation (trapezoidal by default,
//! Hermite–Simpson as an option) and solved with the project's interior-point solver
//! ([`nlp`]). Flight phases are ballistic and enter as boundary conditions.
//!
//! ```no_run
//! use gait::{GaitSolver, GaitTargets, Model, ModelParams, Transcription};
//!
//! let mut solver = GaitSolver::new(Model::Aaslip, &Transcription::default(), gait::default_solver_options())?;
//! let gait = solver.solve(&ModelParams::default(), &GaitTargets::default())?;
//! println!("{} CoT = {}", gait.status, gait.cot);
//! let utility = gait::ankle_utility(&ModelParams::default(), &GaitTargets::default(), &Transcription::default())?;
//! println!("U = {:?} %", utility.utility_percent);
//! # Ok::<(), gait::GaitError>(())
//! ```
#![warn(missing_docs)]
// Index loops over small fixed-size derivative blocks read more clearly than iterator chains.
#![allow(clippy::needless_range_loop)]

mod collocation;
mod error;
mod guess;
mod hd;
mod initial_point;
mod layout;
mod lcg;
mod params;
pub mod physics;
mod point;
mod program;
mod record;
mod rows;
mod sensitivity;
pub mod simulate;
mod solver;
mod start;
mod structure;
mod utility;
mod verify;
mod warm;

pub use error::GaitError;
pub use guess::Guess;
pub use initial_point::{InitialPoint, VariableLayout, INITIAL_POINT_FORMAT, INITIAL_POINT_VERSION};
pub use params::{GaitSpec, GaitTargets, Method, Model, ModelParams, Objective, Transcription, MAX_KNOTS};
pub use program::GaitProblem;
pub use record::{Family, KnotRecord, RawPoint, SolvedGait, Start, GROUNDED_FLIGHT_TIME};
pub use sensitivity::{sensitivities, Sensitivities};
pub use solver::{default_coarse_knots, default_solver_options, GaitSolver, EXTRA_START_MAX_ITER};
pub use utility::{
    ankle_utility, best_converged, utility_percent, AaslipStart, Attempt, ModelAttempt, UtilityResult,
    UtilitySolver, UtilityStart, POLISH_TOLS,
};
pub use verify::Verification;

/// The version of this library, recorded in every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
