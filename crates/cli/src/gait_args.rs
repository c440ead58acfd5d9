//! The gait, model and transcription flags shared by every command that solves gaits.

use clap::{Args, ValueEnum};
use gait::{GaitError, GaitTargets, Method, Model, ModelParams, Objective, Transcription};

use crate::error::CliError;

/// `--model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ModelArg {
    /// Ankle-actuated SLIP.
    #[default]
    Aaslip,
    /// Actuated SLIP without ankle torque.
    Aslip,
}

impl From<ModelArg> for Model {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Aaslip => Model::Aaslip,
            ModelArg::Aslip => Model::Aslip,
        }
    }
}

/// `--method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum MethodArg {
    /// Trapezoidal collocation.
    #[default]
    Trapezoid,
    /// Hermite–Simpson collocation.
    HermiteSimpson,
}

/// `--objective`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ObjectiveArg {
    /// Exact `max(0, ·)` with slack variables.
    #[default]
    Slack,
    /// The paper's smoothing of `max(0, ·)`.
    Smooth,
}

fn finite(s: &str, allowed: &str, ok: impl Fn(f64) -> bool) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        // `+ 0.0` turns −0 into 0, so `-0` and `0` are the same setting everywhere.
        Ok(v) if v.is_finite() && ok(v) => Ok(v + 0.0),
        Ok(v) if v.is_finite() => Err(format!("out of range, allowed: {allowed}")),
        Ok(_) => Err(format!("not a finite number, allowed: {allowed}")),
        Err(_) => Err(format!("not a number, allowed: {allowed}")),
    }
}

/// A finite number `> 0`.
pub fn positive(s: &str) -> Result<f64, String> {
    finite(s, "a finite number > 0", |v| v > 0.0)
}

/// A finite number `≥ 0`.
pub fn nonnegative(s: &str) -> Result<f64, String> {
    finite(s, "a finite number >= 0", |v| v >= 0.0)
}

/// A number in `[0, 1]`.
pub fn unit_interval(s: &str) -> Result<f64, String> {
    finite(s, "a number in [0, 1]", |v| (0.0..=1.0).contains(&v))
}

/// An integer in `[lo, hi]`; one too large for any integer type says so.
pub fn integer_in(s: &str, lo: usize, hi: usize) -> Result<usize, String> {
    use std::num::IntErrorKind;
    let allowed = format!("an integer in [{lo}, {hi}]");
    match s.trim().parse::<usize>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        Ok(_) => Err(format!("out of range, allowed: {allowed}")),
        Err(e) if *e.kind() == IntErrorKind::PosOverflow => Err(format!("too large, allowed: {allowed}")),
        Err(_)
            if s.trim()
                .strip_prefix('-')
                .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())) =>
        {
            Err(format!("out of range, allowed: {allowed}"))
        }
        Err(_) => Err(format!("not an integer, allowed: {allowed}")),
    }
}

/// A knot count in `[3, MAX_KNOTS]`.
pub fn knot_count(s: &str) -> Result<usize, String> {
    integer_in(s, 3, gait::MAX_KNOTS)
}

/// Most worker threads `--jobs` accepts (the sweep's own limit).
pub const MAX_JOBS: usize = study::sweep::MAX_JOBS;

/// A number of worker threads in `[1, MAX_JOBS]`.
pub fn jobs_count(s: &str) -> Result<usize, String> {
    integer_in(s, 1, MAX_JOBS)
}

/// Gait targets, model parameters and transcription settings. Defaults are the nominal values of
/// the formulation.
#[derive(Debug, Clone, Args)]
pub struct GaitArgs {
    /// Apex height h (> 0)
    #[arg(long, value_name = "H", default_value_t = 1.0, value_parser = positive, allow_hyphen_values = true)]
    pub apex_height: f64,
    /// Horizontal velocity at the apex v (> 0)
    #[arg(long, value_name = "V", default_value_t = 1.0, value_parser = positive, allow_hyphen_values = true)]
    pub apex_velocity: f64,
    /// Cost weight α in [0, 1] (0: positive mechanical work, 1: thermal losses)
    #[arg(long, value_name = "A", default_value_t = 0.5, value_parser = unit_interval, allow_hyphen_values = true)]
    pub alpha: f64,
    /// Leg damping c (>= 0)
    #[arg(long, value_name = "C", default_value_t = 0.4, value_parser = nonnegative, allow_hyphen_values = true)]
    pub damping: f64,
    /// Leg stiffness k (> 0)
    #[arg(long, value_name = "K", default_value_t = 20.0, value_parser = positive, allow_hyphen_values = true)]
    pub stiffness: f64,
    /// Body mass m (> 0)
    #[arg(long, value_name = "M", default_value_t = 1.0, value_parser = positive, allow_hyphen_values = true)]
    pub mass: f64,
    /// Gravitational acceleration g (> 0)
    #[arg(long, value_name = "G", default_value_t = 1.0, value_parser = positive, allow_hyphen_values = true)]
    pub gravity: f64,
    /// Nominal leg length l0 (> 0)
    #[arg(long, value_name = "L0", default_value_t = 1.0, value_parser = positive, allow_hyphen_values = true)]
    pub leg_length: f64,
    /// Foot length lf (>= 0)
    #[arg(long, value_name = "LF", default_value_t = 0.15, value_parser = nonnegative, allow_hyphen_values = true)]
    pub foot_length: f64,
    /// Thermal loss coefficient of the leg actuator (>= 0)
    #[arg(long, value_name = "R", default_value_t = 0.028, value_parser = nonnegative, allow_hyphen_values = true)]
    pub r_leg: f64,
    /// Thermal loss coefficient of the ankle actuator (>= 0)
    #[arg(long, value_name = "R", default_value_t = 0.50, value_parser = nonnegative, allow_hyphen_values = true)]
    pub r_ankle: f64,
    /// Number of knots N (3 to 2000)
    #[arg(long, value_name = "N", default_value_t = 30, value_parser = knot_count, allow_hyphen_values = true)]
    pub knots: usize,
    /// Collocation method
    #[arg(long, value_enum, default_value_t = MethodArg::Trapezoid)]
    pub method: MethodArg,
    /// Treatment of max(0, ·) in the cost: exact with slacks, or the paper's smoothing
    #[arg(long, value_enum, default_value_t = ObjectiveArg::Slack)]
    pub objective: ObjectiveArg,
}

impl GaitArgs {
    /// The model parameters.
    pub fn params(&self) -> ModelParams {
        ModelParams {
            mass: self.mass,
            gravity: self.gravity,
            stiffness: self.stiffness,
            damping: self.damping,
            leg_length: self.leg_length,
            foot_length: self.foot_length,
            r_leg: self.r_leg,
            r_ankle: self.r_ankle,
        }
    }

    /// The gait targets.
    pub fn targets(&self) -> GaitTargets {
        GaitTargets {
            apex_height: self.apex_height,
            apex_velocity: self.apex_velocity,
            alpha: self.alpha,
        }
    }

    /// The transcription settings.
    pub fn transcription(&self) -> Transcription {
        Transcription {
            knots: self.knots,
            method: match self.method {
                MethodArg::Trapezoid => Method::Trapezoid,
                MethodArg::HermiteSimpson => Method::HermiteSimpson,
            },
            objective: match self.objective {
                ObjectiveArg::Slack => Objective::Slack,
                ObjectiveArg::Smooth => Objective::Smooth,
            },
            ..Transcription::default()
        }
    }

    /// Check everything with the library's own rules.
    pub fn validate(&self) -> Result<(), CliError> {
        self.params().validate().map_err(gait_error)?;
        self.targets().validate().map_err(gait_error)?;
        self.transcription().validate().map_err(gait_error)
    }
}

/// The flag that sets a library parameter.
pub fn flag_of(parameter: &str) -> String {
    format!("--{}", parameter.replace('_', "-"))
}

/// A library error as a one-line bad-input error naming the flag.
pub fn gait_error(e: GaitError) -> CliError {
    match e {
        GaitError::InvalidParameter { name, value, allowed } => CliError::bad_input(format!(
            "invalid value '{}' for '{}': out of range, allowed: {allowed}",
            crate::output::num(value),
            flag_of(name)
        )),
        other => CliError::bad_input(other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

        /// Any text: a value in range or an error naming the allowed range, never a panic.
        #[test]
        fn number_parsers_accept_exactly_their_range(text in "\\PC{0,12}") {
            for (parse, ok) in [
                (positive as fn(&str) -> Result<f64, String>, (|v: f64| v > 0.0) as fn(f64) -> bool),
                (nonnegative, |v| v >= 0.0),
                (unit_interval, |v| (0.0..=1.0).contains(&v)),
            ] {
                match parse(&text) {
                    Ok(v) => {
                        prop_assert!(v.is_finite() && ok(v));
                        prop_assert!(v != 0.0 || v.is_sign_positive(), "-0 must become 0");
                    }
                    Err(e) => prop_assert!(e.contains("allowed: "), "{e}"),
                }
            }
        }

        /// Every finite double reads back exactly, −0 as 0.
        #[test]
        fn numbers_read_back_exactly(v in any::<f64>().prop_filter("finite", |v| v.is_finite())) {
            let r = finite(&v.to_string(), "any", |_| true);
            prop_assert_eq!(r, Ok(v + 0.0));
            prop_assert_eq!(finite(&format!("{v:e}"), "any", |_| true), Ok(v + 0.0));
        }

        /// Integers: in range parse, anything else names the range; digits past any integer
        /// type say "too large".
        #[test]
        fn integers_in_range_or_a_clear_error(text in prop_oneof!["[0-9]{1,30}", "-?[0-9]{1,4}", "\\PC{0,8}"]) {
            for (lo, hi, parse) in [
                (3, gait::MAX_KNOTS, knot_count as fn(&str) -> Result<usize, String>),
                (1, MAX_JOBS, jobs_count),
            ] {
                match parse(&text) {
                    Ok(n) => prop_assert!((lo..=hi).contains(&n)),
                    Err(e) => {
                        prop_assert!(e.contains(&format!("[{lo}, {hi}]")), "{e}");
                        let digits = text.trim();
                        if digits.len() > 20 && digits.bytes().all(|b| b.is_ascii_digit()) && digits.trim_start_matches('0').len() > 20 {
                            prop_assert!(e.starts_with("too large"), "{e}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn negative_zero_is_zero_and_huge_integers_are_too_large() {
        assert!(nonnegative("-0").unwrap().is_sign_positive());
        assert!(unit_interval("-0.0").unwrap().is_sign_positive());
        assert!(knot_count("99999999999999999999")
            .unwrap_err()
            .starts_with("too large"));
        assert!(knot_count("-5").unwrap_err().starts_with("out of range"));
        assert!(knot_count("many").unwrap_err().starts_with("not an integer"));
        assert_eq!(jobs_count("1024"), Ok(1024));
        assert!(jobs_count("1025").is_err() && jobs_count("0").is_err());
    }
}
