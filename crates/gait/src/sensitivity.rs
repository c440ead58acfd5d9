//! Sensitivities of an optimal cost of transport to every model parameter and gait target:
//! [`Sensitivities`], [`sensitivities`].
//!
//! By the envelope theorem, at a local optimum `x*(p)` with multipliers `(λ, z_L, z_U)` (and an
//! active set that does not change with `p`), `dV/dp = ∂L/∂p` at fixed `(x*, λ, z)`, where `L`
//! is the Lagrangian in the solver's convention (`∇f + Jᵀλ − z_L + z_U = 0`, multipliers
//! returned unscaled):
//!
//! ```text
//! L = f(x; p) + Σᵢ λᵢ gᵢ(x; p) − Σᵢ λᵢ⁺ g_Uᵢ(p) + Σᵢ λᵢ⁻ g_Lᵢ(p)
//!       − Σⱼ z_Lⱼ (xⱼ − x_Lⱼ(p)) + Σⱼ z_Uⱼ (xⱼ − x_Uⱼ(p))
//! ```
//!
//! (a row's upper bound binds where `λ > 0`, its lower bound where `λ < 0`; both are the same
//! value for an equality). Every way the gait enters the program is in it: the objective
//! `(N − 1) E / (m g d)` (`m` and `g`), the physics in the constraint functions, the bounds
//! that scale with `l0`, `m g` and `g`, the apex targets in the boundary rows and the distance,
//! `α` in the cost rows. The program's objective is `(N − 1)·CoT`, so `dCoT/dp = (∂L/∂p)/(N − 1)`.
//!
//! **How `∂L/∂p` is evaluated.** By a central difference of `L` in `p` at fixed `(x, λ, z)`,
//! with the program rebuilt for `p ± δ` (the same code that builds it for a solve, so no way
//! `p` enters can be missed). At fixed `x` the exact program is a low-degree polynomial or a
//! smooth rational function of each parameter, so with `δ = 1e-5` of the parameter's scale the
//! truncation error is about `δ²` relative and the rounding error about `1e-16 / δ` times the
//! size of the Lagrangian's terms, both near 1e-10. Dual numbers would be exact, but the physics
//! takes its parameters as `f64` and would have to become generic in them as well as in the
//! variables: a change across the whole derivative pass for a gain of one or two digits.
//! The smoothed objective (`(z + sqrt(z² + ε²))/2`) is as smooth in principle but curves on the
//! scale `ε` (of a power), which such a step would cross: it takes a relative step of `1e-3 ε`
//! in the gait's unit of power (1e-9 for the default `ε = 1e-6`; measured: the truncation error
//! is then about 1e-7 and the rounding error about 1e-6 relative, where 1e-8 leaves 1e-5 and
//! 1e-6 leaves 7 %), still far below the difference between the two objectives' optima.
//!
//! For the ASLIP the foot length and `R_ankle` do not enter the program (no torque), so their
//! derivatives are exactly 0.
//!
//! Where the multipliers are not unique the derivative is one-sided, and the interior point's
//! multipliers give only a bound on it. The case met is `α = 0`: where the optimum idles the leg
//! actuator under load (`ṙ0 = 0`, `F > 0`), both bounds of a cost slack (`s ≥ 0` and
//! `s ≥ (1 − α) F ṙ0 + α R F²`) are active, the interior point splits their weight, and an
//! increase of `α` loads only the second; the `α`-derivative there is then low by up to 7e-4
//! relative (measured against finite differences, in the tests).

use nlp::Problem;
use serde::{Deserialize, Serialize};

use crate::program::GaitProblem;
use crate::{GaitError, GaitTargets, ModelParams, Objective, SolvedGait};

/// Relative step of the central difference of the Lagrangian (exact objective).
const STEP: f64 = 1e-5;

/// The relative step of the central difference of the smoothed objective's Lagrangian, per unit
/// of `ε` in the gait's unit of power: small against the smoothing's curvature scale.
const SMOOTH_STEP_PER_EPSILON: f64 = 1e-3;

/// The smallest relative step (below it rounding dominates).
const MIN_STEP: f64 = 1e-10;

/// `dCoT/dp` for every model parameter and gait target of an optimal gait (or, from
/// [`Sensitivities::elasticities`], the elasticities `(p / CoT) dCoT/dp` under the same names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sensitivities {
    /// Body mass `m`.
    pub mass: f64,
    /// Gravitational acceleration `g`.
    pub gravity: f64,
    /// Leg stiffness `k`.
    pub stiffness: f64,
    /// Leg damping `c`.
    pub damping: f64,
    /// Nominal leg length `l0`.
    pub leg_length: f64,
    /// Foot length `lf` (0 for the ASLIP).
    pub foot_length: f64,
    /// Leg actuator loss coefficient `R_leg`.
    pub r_leg: f64,
    /// Ankle actuator loss coefficient `R_ankle` (0 for the ASLIP).
    pub r_ankle: f64,
    /// Apex height `h`.
    pub apex_height: f64,
    /// Apex velocity `v`.
    pub apex_velocity: f64,
    /// Cost weight `α`.
    pub alpha: f64,
}

/// The value of parameter or target `k` (of [`Sensitivities::NAMES`]).
fn value(p: &ModelParams, t: &GaitTargets, k: usize) -> f64 {
    let mut p = *p;
    let mut t = *t;
    *slot(&mut p, &mut t, k)
}

/// The field of parameter or target `k` (of [`Sensitivities::NAMES`]).
fn slot<'a>(p: &'a mut ModelParams, t: &'a mut GaitTargets, k: usize) -> &'a mut f64 {
    match k {
        0 => &mut p.mass,
        1 => &mut p.gravity,
        2 => &mut p.stiffness,
        3 => &mut p.damping,
        4 => &mut p.leg_length,
        5 => &mut p.foot_length,
        6 => &mut p.r_leg,
        7 => &mut p.r_ankle,
        8 => &mut t.apex_height,
        9 => &mut t.apex_velocity,
        _ => &mut t.alpha,
    }
}

/// The natural scale of parameter `k` in the gait's own units, the floor of its step (so that a
/// parameter at zero, such as `c = 0` or `α = 0`, still gets a step of the right size).
fn scale(p: &ModelParams, t: &GaitTargets, k: usize) -> f64 {
    let time = (p.leg_length / p.gravity).sqrt();
    let natural = match k {
        // c in units of m / time, R_leg in time / m, R_ankle in time / (m l0²).
        3 => p.mass / time,
        5 => p.leg_length,
        6 => time / p.mass,
        7 => time / (p.mass * p.leg_length * p.leg_length),
        10 => 1.0,
        _ => 0.0,
    };
    value(p, t, k).abs().max(natural)
}

impl Sensitivities {
    /// The fields' names (those of [`ModelParams`] and [`GaitTargets`]), in the order of
    /// [`Sensitivities::entries`].
    pub const NAMES: [&'static str; 11] = [
        "mass",
        "gravity",
        "stiffness",
        "damping",
        "leg_length",
        "foot_length",
        "r_leg",
        "r_ankle",
        "apex_height",
        "apex_velocity",
        "alpha",
    ];

    /// Every field, as `(name, value)`, in the order of [`Sensitivities::NAMES`].
    pub fn entries(&self) -> [(&'static str, f64); 11] {
        let v = [
            self.mass,
            self.gravity,
            self.stiffness,
            self.damping,
            self.leg_length,
            self.foot_length,
            self.r_leg,
            self.r_ankle,
            self.apex_height,
            self.apex_velocity,
            self.alpha,
        ];
        std::array::from_fn(|k| (Self::NAMES[k], v[k]))
    }

    fn from_values(v: [f64; 11]) -> Self {
        Self {
            mass: v[0],
            gravity: v[1],
            stiffness: v[2],
            damping: v[3],
            leg_length: v[4],
            foot_length: v[5],
            r_leg: v[6],
            r_ankle: v[7],
            apex_height: v[8],
            apex_velocity: v[9],
            alpha: v[10],
        }
    }

    /// The elasticities `(p / CoT) dCoT/dp` at `gait` (the gait these sensitivities are of): the
    /// relative change of the CoT per relative change of each parameter, comparable across
    /// parameters of different units (0 for a parameter at 0, such as `α = 0`).
    pub fn elasticities(&self, gait: &SolvedGait) -> Sensitivities {
        let (p, t) = (gait.params, gait.targets());
        let d = self.entries();
        Self::from_values(std::array::from_fn(|k| value(&p, &t, k) / gait.cot * d[k].1))
    }

    /// The entries ordered by decreasing magnitude.
    pub fn largest(&self) -> Vec<(&'static str, f64)> {
        let mut e = self.entries().to_vec();
        e.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        e
    }
}

/// The p-dependent parts of the Lagrangian at a fixed point.
struct Parts {
    f: f64,
    g: Vec<f64>,
    g_lower: Vec<f64>,
    g_upper: Vec<f64>,
    x_lower: Vec<f64>,
    x_upper: Vec<f64>,
}

fn parts(prob: &mut GaitProblem, x: &[f64]) -> Result<Parts, nlp::EvalError> {
    let (n, m) = (prob.num_variables(), prob.num_constraints());
    let mut q = Parts {
        f: 0.0,
        g: vec![0.0; m],
        g_lower: vec![0.0; m],
        g_upper: vec![0.0; m],
        x_lower: vec![0.0; n],
        x_upper: vec![0.0; n],
    };
    prob.bounds(&mut q.x_lower, &mut q.x_upper, &mut q.g_lower, &mut q.g_upper);
    q.f = prob.objective(x)?;
    prob.constraints(x, &mut q.g)?;
    Ok(q)
}

/// `L(p⁺) − L(p⁻)` at fixed `(x, λ, z)`, term by term (each term's difference is formed before
/// the sum, so that nothing large cancels).
fn lagrangian_difference(plus: &Parts, minus: &Parts, raw: &crate::RawPoint) -> f64 {
    let diff = |a: f64, b: f64| {
        if a.is_finite() && b.is_finite() {
            a - b
        } else {
            0.0
        }
    };
    let mut s = plus.f - minus.f;
    for (i, &l) in raw.lambda.iter().enumerate() {
        s += l * (plus.g[i] - minus.g[i]);
        if l > 0.0 {
            s -= l * diff(plus.g_upper[i], minus.g_upper[i]);
        } else {
            s -= l * diff(plus.g_lower[i], minus.g_lower[i]);
        }
    }
    for j in 0..raw.x.len() {
        s += raw.z_lower[j] * diff(plus.x_lower[j], minus.x_lower[j]);
        s -= raw.z_upper[j] * diff(plus.x_upper[j], minus.x_upper[j]);
    }
    s
}

/// `dCoT/dp` for every model parameter and gait target of `gait`, from its optimal multipliers
/// (see the module's documentation for the method).
///
/// `Ok(None)` if the gait did not converge ([`SolvedGait::is_optimal`]) or carries no optimizer
/// point of its program's size (a record read back without it); an error if its settings are
/// invalid. The sensitivities hold while the optimum's active set stays (they are one-sided
/// where it changes, and say nothing about another local optimum taking over).
pub fn sensitivities(gait: &SolvedGait) -> Result<Option<Sensitivities>, GaitError> {
    if !gait.is_optimal() {
        return Ok(None);
    }
    let mut prob = GaitProblem::new(&gait.spec())?;
    let raw = &gait.raw;
    let (n, m) = (prob.num_variables(), prob.num_constraints());
    if raw.x.len() != n || raw.z_lower.len() != n || raw.z_upper.len() != n || raw.lambda.len() != m {
        return Ok(None);
    }
    let step = match gait.transcription.objective {
        Objective::Slack => STEP,
        Objective::Smooth => {
            let p = &gait.params;
            let power = p.mass * p.gravity * (p.gravity * p.leg_length).sqrt();
            (SMOOTH_STEP_PER_EPSILON * gait.transcription.smoothing_epsilon / power).clamp(MIN_STEP, STEP)
        }
    };
    let (params, targets) = (gait.params, gait.targets());
    let intervals = prob.lay.objective_scale();
    let ankle = gait.model.has_ankle();
    let mut d = [0.0; 11];
    for (k, dk) in d.iter_mut().enumerate() {
        if !ankle && matches!(Sensitivities::NAMES[k], "foot_length" | "r_ankle") {
            // Neither enters the ASLIP's program.
            continue;
        }
        let h = step * scale(&params, &targets, k);
        let mut eval = |sign: f64| {
            let (mut p, mut t) = (params, targets);
            *slot(&mut p, &mut t, k) += sign * h;
            // Values past a parameter's range (`c < 0`, `α < 0`) are fine here: at fixed `x` the
            // program is the same formula on either side.
            // (The values at `raw.x` need no start point: none is built.)
            prob.set_gait_without_start(&p, &t);
            parts(&mut prob, &raw.x)
        };
        let (plus, minus) = match (eval(1.0), eval(-1.0)) {
            (Ok(a), Ok(b)) => (a, b),
            // An optimum the program cannot evaluate next to itself: no sensitivities.
            _ => return Ok(None),
        };
        *dk = lagrangian_difference(&plus, &minus, raw) / (2.0 * h) / intervals;
    }
    Ok(Some(Sensitivities::from_values(d)))
}
