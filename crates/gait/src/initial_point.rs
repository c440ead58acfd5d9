//! A starting point of the program as plain data ([`InitialPoint`]): the variable vector with its
//! layout, and the gait and shape it belongs to. `aaslip solve --guess-out` writes our cold
//! start in this form and `--initial-point` solves from one, so that other solvers (the peer
//! benchmark, `bench/peers/`) can start from exactly the point ours starts from.

use serde::{Deserialize, Serialize};

use crate::guess::Guess;
use crate::layout::Layout;
use crate::program::GaitProblem;
use crate::start;
use crate::{GaitError, GaitSpec, Model, ModelParams, Objective, Transcription};

/// The value of [`InitialPoint::format`].
pub const INITIAL_POINT_FORMAT: &str = "aaslip-initial-point";

/// The version of the form [`InitialPoint`] is written in.
pub const INITIAL_POINT_VERSION: u32 = 1;

/// Where the variables of the program sit in [`InitialPoint::x`]: point after point
/// (`per_point` variables each, in that order), then the `globals`. Point `p`'s variable `l` is
/// `x[p * per_point.len() + l]`; global `j` is `x[points * per_point.len() + j]`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableLayout {
    /// Collocation points (the knots, plus the midpoints for Hermite–Simpson).
    pub points: usize,
    /// Names of one point's variables: `x, y, vx, vy, r0, r0_dot, u` (`u = r̈0`), then `tau`
    /// (AASLIP), `s_leg` (slack objective) and `s_ankle` (both).
    pub per_point: Vec<String>,
    /// Names of the global variables: stance time `T`, energy `E`, distance `d`.
    pub globals: Vec<String>,
}

impl VariableLayout {
    fn of(lay: &Layout) -> Self {
        let mut per_point: Vec<String> = ["x", "y", "vx", "vy", "r0", "r0_dot", "u"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for (name, at) in [("tau", lay.tau), ("s_leg", lay.s_leg), ("s_ankle", lay.s_ankle)] {
            if let Some(at) = at {
                debug_assert_eq!(at, per_point.len());
                per_point.push(name.to_string());
            }
        }
        Self {
            points: lay.points,
            per_point,
            globals: vec!["T".into(), "E".into(), "d".into()],
        }
    }

    /// The number of variables.
    pub fn len(&self) -> usize {
        self.points * self.per_point.len() + self.globals.len()
    }

    /// Whether the layout has no variables (never, for a valid program).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A primal starting point of the gait program of `spec`, in the program's own variables
/// (unscaled; the solver applies its bound push and scaling to it as to any start). Multipliers
/// are not part of it: a solve from it begins as a cold solve does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialPoint {
    /// Always [`INITIAL_POINT_FORMAT`].
    pub format: String,
    /// The form's version, [`INITIAL_POINT_VERSION`].
    pub format_version: u32,
    /// The version of the library that wrote it.
    pub tool_version: String,
    /// The gait and the shape of the program.
    pub spec: GaitSpec,
    /// The objective's scale: the program minimises `objective_scale · E / (m g d)`.
    pub objective_scale: f64,
    /// Where each variable sits in `x`.
    pub layout: VariableLayout,
    /// The variables.
    pub x: Vec<f64>,
}

impl InitialPoint {
    /// The cold start from member `guess` of the family of guesses, the point a direct cold
    /// solve of `spec` begins from (`spec` is validated).
    pub fn from_guess(spec: &GaitSpec, guess: Guess) -> Result<Self, GaitError> {
        let problem = GaitProblem::new(spec)?;
        let x = start::cold_from(&problem.lay, &problem.ctx, guess);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(GaitError::GuessNotFinite {
                reason: "the guessed start has a value that is not finite",
            });
        }
        Ok(Self::of_program(&problem, x))
    }

    fn of_program(problem: &GaitProblem, x: Vec<f64>) -> Self {
        Self {
            format: INITIAL_POINT_FORMAT.to_string(),
            format_version: INITIAL_POINT_VERSION,
            tool_version: crate::VERSION.to_string(),
            spec: GaitSpec {
                model: problem.lay.model,
                params: problem.ctx.params,
                targets: problem.ctx.targets,
                transcription: problem.lay.transcription,
            },
            objective_scale: problem.lay.objective_scale(),
            layout: VariableLayout::of(&problem.lay),
            x,
        }
    }

    /// Checks that this point is a start of the program for `model`, `params`, `targets` and
    /// `transcription`: the same form, the same model, transcription and gait (a point of
    /// another gait is refused rather than silently solved for this one), the layout of that
    /// program, and finite values of the right number.
    pub fn check_for(
        &self,
        model: Model,
        params: &ModelParams,
        targets: &crate::GaitTargets,
        transcription: &Transcription,
    ) -> Result<(), GaitError> {
        let mismatch = |reason: String| Err(GaitError::InitialPointMismatch { reason });
        if self.format != INITIAL_POINT_FORMAT || self.format_version != INITIAL_POINT_VERSION {
            return mismatch(format!(
                "the file is of form '{}' version {}, expected '{INITIAL_POINT_FORMAT}' version \
                 {INITIAL_POINT_VERSION}",
                self.format, self.format_version
            ));
        }
        let s = &self.spec;
        if s.model != model {
            return mismatch(format!("it is a start of the {} model, not the {model}", s.model));
        }
        let (a, b) = (&s.transcription, transcription);
        if a.knots != b.knots {
            return mismatch(format!("it has {} knots, the solve {}", a.knots, b.knots));
        }
        if a.method != b.method || a.objective != b.objective {
            return mismatch(format!(
                "it is for the {} method with the {} objective, the solve uses {} with {}",
                a.method.as_str(),
                a.objective.as_str(),
                b.method.as_str(),
                b.objective.as_str()
            ));
        }
        if b.objective == Objective::Smooth && a.smoothing_epsilon != b.smoothing_epsilon {
            return mismatch("it is for another smoothing epsilon".into());
        }
        if s.params != *params || s.targets != *targets {
            return mismatch(format!(
                "it belongs to another gait (apex height {}, apex velocity {}, alpha {}, and its \
                 model parameters); pass that gait's flags",
                s.targets.apex_height, s.targets.apex_velocity, s.targets.alpha
            ));
        }
        let expected = VariableLayout::of(&Layout::new(model, transcription));
        if self.layout != expected {
            return mismatch(format!(
                "its layout ({} points of [{}], then [{}]) is not the program's ({} points of [{}], then [{}])",
                self.layout.points,
                self.layout.per_point.join(", "),
                self.layout.globals.join(", "),
                expected.points,
                expected.per_point.join(", "),
                expected.globals.join(", ")
            ));
        }
        if self.x.len() != expected.len() {
            return mismatch(format!(
                "it has {} variables, the program {}",
                self.x.len(),
                expected.len()
            ));
        }
        if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
            return mismatch(format!("variable {i} is not a finite number"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GaitSolver, GaitTargets};

    fn spec(model: Model, knots: usize) -> GaitSpec {
        GaitSpec {
            model,
            transcription: Transcription {
                knots,
                ..Transcription::default()
            },
            ..GaitSpec::default()
        }
    }

    /// The exported point is the cold start, and solving from it is the direct cold solve:
    /// the same iterations and the same optimum, to the last bit.
    #[test]
    fn solving_from_the_exported_guess_is_the_direct_cold_solve() {
        for model in [Model::Aslip, Model::Aaslip] {
            let s = spec(model, 30);
            let point = InitialPoint::from_guess(&s, Guess::Standard).unwrap();
            point
                .check_for(model, &s.params, &s.targets, &s.transcription)
                .unwrap();
            assert_eq!(point.x.len(), point.layout.len());
            let text = serde_json::to_string(&point).unwrap();
            let back: InitialPoint = serde_json::from_str(&text).unwrap();
            assert_eq!(back, point, "the JSON form reads back exactly");
            let options = crate::default_solver_options();
            let mut solver = GaitSolver::new(model, &s.transcription, options).unwrap();
            let cold = solver.solve(&s.params, &s.targets).unwrap();
            let from = solver.solve_from_point(&s.params, &s.targets, &back.x).unwrap();
            assert!(cold.is_optimal() && from.is_optimal());
            assert_eq!(cold.iterations, from.iterations);
            assert_eq!(cold.cot.to_bits(), from.cot.to_bits());
        }
    }

    /// Another point reaches the same optimum by another path (the start is used).
    #[test]
    fn another_start_is_used() {
        let s = spec(Model::Aslip, 30);
        let grounded = InitialPoint::from_guess(&s, Guess::Aerial).unwrap();
        let standard = InitialPoint::from_guess(&s, Guess::Standard).unwrap();
        assert_ne!(grounded.x, standard.x);
        let mut solver =
            GaitSolver::new(Model::Aslip, &s.transcription, crate::default_solver_options()).unwrap();
        let a = solver
            .solve_from_point(&s.params, &s.targets, &grounded.x)
            .unwrap();
        let b = solver
            .solve_from_guess(&s.params, &s.targets, Guess::Aerial)
            .unwrap();
        assert_eq!(a.iterations, b.iterations);
        assert_eq!(a.cot.to_bits(), b.cot.to_bits());
    }

    #[test]
    fn mismatches_are_refused_with_a_reason() {
        let s = spec(Model::Aaslip, 30);
        let point = InitialPoint::from_guess(&s, Guess::Standard).unwrap();
        let (p, t, tr) = (s.params, s.targets, s.transcription);
        let reason = |r: Result<(), GaitError>| r.unwrap_err().to_string();
        assert!(reason(point.check_for(Model::Aslip, &p, &t, &tr)).contains("aaslip model"));
        let tr31 = Transcription { knots: 31, ..tr };
        assert!(reason(point.check_for(Model::Aaslip, &p, &t, &tr31)).contains("30 knots"));
        let t2 = GaitTargets {
            apex_height: 0.9,
            ..t
        };
        assert!(reason(point.check_for(Model::Aaslip, &p, &t2, &tr)).contains("another gait"));
        let mut short = point.clone();
        short.x.pop();
        assert!(reason(short.check_for(Model::Aaslip, &p, &t, &tr)).contains("variables"));
        let mut nan = point.clone();
        nan.x[3] = f64::NAN;
        assert!(reason(nan.check_for(Model::Aaslip, &p, &t, &tr)).contains("variable 3"));
        let mut renamed = point.clone();
        renamed.layout.per_point.swap(0, 1);
        assert!(reason(renamed.check_for(Model::Aaslip, &p, &t, &tr)).contains("layout"));
        let mut other = point;
        other.format_version = 2;
        assert!(reason(other.check_for(Model::Aaslip, &p, &t, &tr)).contains("version"));
        // The solver refuses a vector of the wrong length too (no panic).
        let mut solver = GaitSolver::new(Model::Aaslip, &tr, crate::default_solver_options()).unwrap();
        assert!(solver.solve_from_point(&p, &t, &[0.0; 5]).is_err());
    }
}
