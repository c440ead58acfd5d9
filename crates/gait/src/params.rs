//! Plain-data settings: model parameters, gait targets and the transcription.

use serde::{Deserialize, Serialize};

use crate::GaitError;

/// Which model is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Ankle-actuated SLIP: leg actuator and ankle torque.
    #[default]
    Aaslip,
    /// Actuated SLIP: the same model with the ankle torque fixed at zero (the torque and its
    /// cost slack are left out of the program).
    Aslip,
}

impl Model {
    /// `"aaslip"` or `"aslip"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Model::Aaslip => "aaslip",
            Model::Aslip => "aslip",
        }
    }

    /// Whether the ankle torque is a decision variable.
    pub fn has_ankle(self) -> bool {
        matches!(self, Model::Aaslip)
    }
}

impl std::fmt::Display for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Model parameters, in any consistent units: the formulation's bounds scale with `l0`, `m g` and
/// `g`. The defaults are the paper's nominal values, in units of body mass, gravity and leg
/// length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    /// Body mass `m` (> 0).
    pub mass: f64,
    /// Gravitational acceleration `g` (> 0).
    pub gravity: f64,
    /// Leg spring stiffness `k` (> 0).
    pub stiffness: f64,
    /// Leg damping `c` (≥ 0).
    pub damping: f64,
    /// Nominal leg length `l0` (> 0); the leg-length bounds are `0.5 l0 ≤ r ≤ l0`.
    pub leg_length: f64,
    /// Foot length `lf` (≥ 0); the centre of pressure stays within `±lf/2` of the ankle.
    pub foot_length: f64,
    /// Thermal loss coefficient of the leg actuator `R_leg` (≥ 0).
    pub r_leg: f64,
    /// Thermal loss coefficient of the ankle actuator `R_ankle` (≥ 0).
    pub r_ankle: f64,
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            mass: 1.0,
            gravity: 1.0,
            stiffness: 20.0,
            damping: 0.4,
            leg_length: 1.0,
            foot_length: 0.15,
            r_leg: 0.028,
            r_ankle: 0.50,
        }
    }
}

fn check(name: &'static str, value: f64, ok: bool, allowed: &'static str) -> Result<(), GaitError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(GaitError::InvalidParameter { name, value, allowed })
    }
}

impl ModelParams {
    /// Check every parameter's range.
    pub fn validate(&self) -> Result<(), GaitError> {
        check("mass", self.mass, self.mass > 0.0, "a finite number > 0")?;
        check("gravity", self.gravity, self.gravity > 0.0, "a finite number > 0")?;
        check(
            "stiffness",
            self.stiffness,
            self.stiffness > 0.0,
            "a finite number > 0",
        )?;
        check(
            "damping",
            self.damping,
            self.damping >= 0.0,
            "a finite number >= 0",
        )?;
        check(
            "leg_length",
            self.leg_length,
            self.leg_length > 0.0,
            "a finite number > 0",
        )?;
        check(
            "foot_length",
            self.foot_length,
            self.foot_length >= 0.0,
            "a finite number >= 0",
        )?;
        check("r_leg", self.r_leg, self.r_leg >= 0.0, "a finite number >= 0")?;
        check(
            "r_ankle",
            self.r_ankle,
            self.r_ankle >= 0.0,
            "a finite number >= 0",
        )?;
        Ok(())
    }
}

/// What the gait must achieve: the apex it starts from and returns to, and the cost weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitTargets {
    /// Apex height `h` (> 0).
    pub apex_height: f64,
    /// Horizontal velocity at the apex `v` (> 0).
    pub apex_velocity: f64,
    /// Cost weight `α ∈ [0, 1]`: 0 counts positive mechanical work only, 1 thermal losses only.
    pub alpha: f64,
}

impl Default for GaitTargets {
    fn default() -> Self {
        Self {
            apex_height: 1.0,
            apex_velocity: 1.0,
            alpha: 0.5,
        }
    }
}

impl GaitTargets {
    /// Check every target's range.
    pub fn validate(&self) -> Result<(), GaitError> {
        check(
            "apex_height",
            self.apex_height,
            self.apex_height > 0.0,
            "a finite number > 0",
        )?;
        check(
            "apex_velocity",
            self.apex_velocity,
            self.apex_velocity > 0.0,
            "a finite number > 0",
        )?;
        check(
            "alpha",
            self.alpha,
            (0.0..=1.0).contains(&self.alpha),
            "a number in [0, 1]",
        )?;
        Ok(())
    }
}

/// The collocation scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Trapezoidal collocation; controls piecewise linear; cost by the trapezoid rule.
    #[default]
    Trapezoid,
    /// Hermite–Simpson collocation (separated form: midpoint states and controls are
    /// variables); controls piecewise quadratic through knot, midpoint, knot; cost by Simpson's
    /// rule; path constraints at knots and midpoints.
    HermiteSimpson,
}

impl Method {
    /// `"trapezoid"` or `"hermite-simpson"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Trapezoid => "trapezoid",
            Method::HermiteSimpson => "hermite-simpson",
        }
    }
}

/// How `max(0, ·)` in the cost is treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// Exactly, with one slack per point and term (`s ≥ 0`, `s ≥ term`, integrate `s`).
    #[default]
    Slack,
    /// The paper's smoothing `(z + sqrt(z² + ε²)) / 2`.
    Smooth,
}

impl Objective {
    /// `"slack"` or `"smooth"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Objective::Slack => "slack",
            Objective::Smooth => "smooth",
        }
    }
}

/// How the continuous problem is turned into a nonlinear program.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Transcription {
    /// Number of knots `N` (≥ 3), uniform over the stance.
    pub knots: usize,
    /// Collocation scheme.
    pub method: Method,
    /// Treatment of `max(0, ·)`.
    pub objective: Objective,
    /// `ε` of the smoothing (used with [`Objective::Smooth`] only; > 0).
    pub smoothing_epsilon: f64,
}

impl Default for Transcription {
    fn default() -> Self {
        Self {
            knots: 30,
            method: Method::Trapezoid,
            objective: Objective::Slack,
            smoothing_epsilon: 1e-6,
        }
    }
}

/// The largest number of knots accepted (keeps memory and time bounded).
pub const MAX_KNOTS: usize = 2000;

impl Transcription {
    /// Check the settings' ranges.
    pub fn validate(&self) -> Result<(), GaitError> {
        if !(3..=MAX_KNOTS).contains(&self.knots) {
            return Err(GaitError::InvalidParameter {
                name: "knots",
                value: self.knots as f64,
                allowed: "an integer in [3, 2000]",
            });
        }
        check(
            "smoothing_epsilon",
            self.smoothing_epsilon,
            self.smoothing_epsilon > 0.0,
            "a finite number > 0",
        )?;
        Ok(())
    }
}

/// Everything that defines one gait problem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct GaitSpec {
    /// Which model.
    pub model: Model,
    /// Model parameters.
    pub params: ModelParams,
    /// Apex targets and cost weight.
    pub targets: GaitTargets,
    /// Transcription settings.
    pub transcription: Transcription,
}

impl GaitSpec {
    /// Check every part.
    pub fn validate(&self) -> Result<(), GaitError> {
        self.params.validate()?;
        self.targets.validate()?;
        self.transcription.validate()
    }
}

/// The bounds of the formulation, in units of `l0`, `m g`, `g` and `sqrt(l0/g)`.
pub(crate) mod limits {
    /// `0.5 l0 ≤ r`.
    pub const R_MIN: f64 = 0.5;
    /// `r ≤ l0`.
    pub const R_MAX: f64 = 1.0;
    /// `F ≤ 5 m g`.
    pub const F_MAX: f64 = 5.0;
    /// `|r̈0| ≤ g`.
    pub const U_MAX: f64 = 1.0;
    /// `0.05 sqrt(l0/g) ≤ T`.
    pub const T_MIN: f64 = 0.05;
    /// `T ≤ 10 sqrt(l0/g)`.
    pub const T_MAX: f64 = 10.0;
    /// `d ≥ 1e-3 l0`.
    pub const D_MIN: f64 = 1e-3;
}
