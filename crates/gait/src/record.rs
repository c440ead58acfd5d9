//! The record of a solved (or attempted) gait: [`SolvedGait`], one [`KnotRecord`] per knot, the
//! optimizer's [`RawPoint`] and how the solve started ([`Start`]).

use nlp::Status;
use serde::{Deserialize, Serialize};

use crate::layout::Layout;
use crate::physics;
use crate::point::out;
use crate::verify::Verification;
use crate::{GaitSpec, GaitTargets, Model, ModelParams, Transcription};

/// How a solve was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Start {
    /// From the guess built from the targets.
    Cold,
    /// From another solved gait (of either model, on this or another mesh).
    Warm,
}

/// The kind of gait a solution is, computed from the solution itself (never from the guess that
/// found it): see [`SolvedGait::family`]. A stride's flight has two parts, the fall from the
/// apex to touchdown and the rise from liftoff to the next apex; which of them the gait has is
/// which of the two boundary bounds `ẏ_td ≤ 0`, `ẏ_lo ≥ 0` are active, so a change of family is
/// a change of the optimum's active set. [`Family::Grounded`] and the three others (together
/// *aerial* in the coarse sense, [`Family::has_flight`]) are the families of issue 10; the
/// split of the aerial one is finer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Grounded running: touchdown and liftoff at the apex, no flight phase (flight time below
    /// [`GROUNDED_FLIGHT_TIME`]).
    Grounded,
    /// Aerial running: a flight phase both before touchdown and after liftoff.
    Aerial,
    /// A flight before touchdown only: the body lifts off at the apex itself (`ẏ_lo = 0`) and
    /// falls to the next touchdown.
    LiftoffAtApex,
    /// A flight after liftoff only: touchdown at the apex itself (`ẏ_td = 0`).
    TouchdownAtApex,
}

impl Family {
    /// Every family, in a fixed order.
    pub const ALL: [Family; 4] = [
        Family::Grounded,
        Family::Aerial,
        Family::LiftoffAtApex,
        Family::TouchdownAtApex,
    ];

    /// The word used in outputs and stores (`"grounded"`, `"aerial"`, `"liftoff-at-apex"`,
    /// `"touchdown-at-apex"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Family::Grounded => "grounded",
            Family::Aerial => "aerial",
            Family::LiftoffAtApex => "liftoff-at-apex",
            Family::TouchdownAtApex => "touchdown-at-apex",
        }
    }

    /// Whether the stride has a flight phase (every family but [`Family::Grounded`]): the
    /// coarse grounded/aerial split.
    pub fn has_flight(self) -> bool {
        self != Family::Grounded
    }

    /// The coarse family: [`Family::Grounded`], or [`Family::Aerial`] for any gait with a
    /// flight phase.
    pub fn coarse(self) -> Family {
        if self.has_flight() {
            Family::Aerial
        } else {
            Family::Grounded
        }
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Family {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Family::ALL.into_iter().find(|f| f.as_str() == s).ok_or_else(|| {
            format!(
                "unknown gait family '{s}' (allowed: grounded, aerial, liftoff-at-apex, touchdown-at-apex)"
            )
        })
    }
}

/// Flight time (apex to touchdown plus liftoff to apex, in units of `sqrt(l0 / g)`) below which a
/// gait is [`Family::Grounded`]; a part of the flight (the fall to touchdown or the rise from
/// liftoff) shorter than half of it counts as absent.
pub const GROUNDED_FLIGHT_TIME: f64 = 1e-6;

/// One knot of a solved gait.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KnotRecord {
    /// Time since touchdown.
    pub t: f64,
    /// Horizontal body position relative to the foot.
    pub x: f64,
    /// Body height.
    pub y: f64,
    /// Horizontal velocity.
    pub vx: f64,
    /// Vertical velocity.
    pub vy: f64,
    /// Leg-spring set point.
    pub r0: f64,
    /// Its rate.
    pub r0_dot: f64,
    /// Leg actuator acceleration (the control).
    pub r0_ddot: f64,
    /// Ankle torque (zero for the ASLIP).
    pub tau: f64,
    /// Leg force.
    pub leg_force: f64,
    /// Centre of pressure `−τ r / (F y)` (zero where both `F` and `τ` vanish).
    pub cop: f64,
}

/// The raw optimizer point, enough to warm-start a neighbouring solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct RawPoint {
    /// Primal variables.
    pub x: Vec<f64>,
    /// Constraint multipliers.
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers.
    pub z_lower: Vec<f64>,
    /// Upper-bound multipliers.
    pub z_upper: Vec<f64>,
}

/// A solved (or attempted) gait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolvedGait {
    /// Which model.
    pub model: Model,
    /// How the solve ended (`"optimal"` when converged).
    pub status: Status,
    /// Cost of transport `E / (m g d)`.
    pub cot: f64,
    /// Energy per stride `E`.
    pub energy: f64,
    /// Apex-to-apex distance `d`.
    pub distance: f64,
    /// Stance time `T`.
    pub stance_time: f64,
    /// Target apex height.
    pub apex_height: f64,
    /// Target apex velocity.
    pub apex_velocity: f64,
    /// Cost weight.
    pub alpha: f64,
    /// Model parameters.
    pub params: ModelParams,
    /// Transcription settings.
    pub transcription: Transcription,
    /// Solver iterations.
    pub iterations: usize,
    /// Wall-clock seconds in the solver.
    pub solve_seconds: f64,
    /// Largest violation of any constraint or bound at the returned point.
    pub max_constraint_violation: f64,
    /// How the solve was started.
    pub start: Start,
    /// Whether the result was polished by a warm re-solve at a tighter tolerance (see
    /// [`crate::GaitSolver::polish`]); iterations and seconds then include both solves.
    #[serde(default)]
    pub polished: bool,
    /// Knots of the coarser mesh whose optimum started this cold solve (mesh continuation,
    /// see [`crate::GaitSolver::set_continuation`]); iterations and seconds then include that solve.
    #[serde(default)]
    pub continued_from: Option<usize>,
    /// Simulation check of the result (absent if the simulation failed).
    pub verification: Option<Verification>,
    /// One record per knot.
    pub knots: Vec<KnotRecord>,
    /// The solver's counters and timings (evaluations, factorizations, time per phase).
    pub solver_stats: nlp::Statistics,
    /// The optimizer's point and multipliers.
    pub raw: RawPoint,
}

impl SolvedGait {
    /// Whether the solve converged.
    pub fn is_optimal(&self) -> bool {
        self.status.is_optimal()
    }

    /// The cost of transport if the solve converged (and it is finite), else `None`.
    pub fn converged_cot(&self) -> Option<f64> {
        (self.is_optimal() && self.cot.is_finite()).then_some(self.cot)
    }

    /// Flight time of the stride, apex to touchdown plus liftoff to apex, `(ẏ_lo − ẏ_td) / g`, in
    /// the problem's time unit (`NaN` without knots).
    pub fn flight_time(&self) -> f64 {
        match (self.knots.first(), self.knots.last()) {
            (Some(td), Some(lo)) => (lo.vy.max(0.0) - td.vy.min(0.0)) / self.params.gravity,
            _ => f64::NAN,
        }
    }

    /// The fall from the apex to touchdown and the rise from liftoff to the apex, `(−ẏ_td / g,
    /// ẏ_lo / g)`, each at least 0 (`NaN` without knots); they sum to [`SolvedGait::flight_time`].
    pub fn flight_parts(&self) -> (f64, f64) {
        match (self.knots.first(), self.knots.last()) {
            (Some(td), Some(lo)) => (
                (-td.vy).max(0.0) / self.params.gravity,
                lo.vy.max(0.0) / self.params.gravity,
            ),
            _ => (f64::NAN, f64::NAN),
        }
    }

    /// The gait's family, from its own flight ([`SolvedGait::flight_parts`]), in units of
    /// `sqrt(l0 / g)`: [`Family::Grounded`] if the whole flight is below
    /// [`GROUNDED_FLIGHT_TIME`]; otherwise [`Family::LiftoffAtApex`] if the rise from liftoff
    /// is below half of it, [`Family::TouchdownAtApex`] if the fall to touchdown is, else
    /// [`Family::Aerial`] (also for a record without knots).
    pub fn family(&self) -> Family {
        let eps = GROUNDED_FLIGHT_TIME * (self.params.leg_length / self.params.gravity).sqrt();
        let (fall, rise) = self.flight_parts();
        if fall + rise < eps {
            Family::Grounded
        } else if rise < 0.5 * eps {
            Family::LiftoffAtApex
        } else if fall < 0.5 * eps {
            Family::TouchdownAtApex
        } else {
            Family::Aerial
        }
    }

    /// The targets the gait was solved for.
    pub fn targets(&self) -> GaitTargets {
        GaitTargets {
            apex_height: self.apex_height,
            apex_velocity: self.apex_velocity,
            alpha: self.alpha,
        }
    }

    /// The full problem specification.
    pub fn spec(&self) -> GaitSpec {
        GaitSpec {
            model: self.model,
            params: self.params,
            targets: self.targets(),
            transcription: self.transcription,
        }
    }
}

/// One record per knot of the program's point `x`, whose point outputs are `outs`.
pub(crate) fn knot_records(lay: &Layout, x: &[f64], outs: &[[f64; out::COUNT]]) -> Vec<KnotRecord> {
    let t_total = x[lay.idx_t];
    (0..lay.transcription.knots)
        .map(|k| {
            let pt = lay.knot_point(k);
            let st = lay.state(x, pt);
            let (u, tau) = lay.controls(x, pt);
            let f = outs[pt][out::FORCE];
            KnotRecord {
                t: t_total * lay.time_fraction(pt),
                x: st.x,
                y: st.y,
                vx: st.vx,
                vy: st.vy,
                r0: st.r0,
                r0_dot: st.r0_dot,
                r0_ddot: u,
                tau,
                leg_force: f,
                cop: physics::centre_of_pressure(&st, f, tau),
            }
        })
        .collect()
}
