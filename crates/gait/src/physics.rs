//! The stance physics, written once and generic over the scalar type.
//!
//! Every function here works with `f64` (the simulator, reports), with the crate's lean
//! second-order number `Hd` (the transcription's exact Jacobians and Hessians, in one pass per
//! point) and with `num-dual` numbers (the tests' reference for those derivatives). Frame: foot
//! (ankle pin) at the origin, body at `(x, y)` travelling toward `+x`; negative ankle torque
//! pushes the body forward.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use num_dual::DualNum;

use crate::ModelParams;

/// A scalar the physics can be evaluated with: `f64`, any `num-dual` number over `f64`, or the
/// crate's lean second-order number. Only the operations the physics uses are required.
pub trait Scalar:
    Copy
    + From<f64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Square root.
    fn sqrt(&self) -> Self;
    /// Reciprocal `1 / x`.
    fn recip(&self) -> Self;
}

impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {
    #[inline]
    fn sqrt(&self) -> Self {
        DualNum::sqrt(self)
    }
    #[inline]
    fn recip(&self) -> Self {
        DualNum::recip(self)
    }
}

/// The stance state: body position and velocity, leg-spring set point and its rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<D> {
    /// Horizontal body position relative to the foot.
    pub x: D,
    /// Body height.
    pub y: D,
    /// Horizontal velocity.
    pub vx: D,
    /// Vertical velocity.
    pub vy: D,
    /// Leg-spring set point `r0`.
    pub r0: D,
    /// Its rate `ṙ0`.
    pub r0_dot: D,
}

impl<D: Copy> State<D> {
    /// The state as an array `[x, y, vx, vy, r0, r0_dot]`.
    pub fn to_array(&self) -> [D; 6] {
        [self.x, self.y, self.vx, self.vy, self.r0, self.r0_dot]
    }

    /// The state from an array `[x, y, vx, vy, r0, r0_dot]`.
    pub fn from_array(a: [D; 6]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            vx: a[2],
            vy: a[3],
            r0: a[4],
            r0_dot: a[5],
        }
    }
}

/// Leg length, its rate and its inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg<D> {
    /// `r = sqrt(x² + y²)`.
    pub r: D,
    /// `1 / r`.
    pub inv_r: D,
    /// `1 / r²`.
    pub inv_r2: D,
    /// `ṙ = (x ẋ + y ẏ) / r`.
    pub r_dot: D,
}

/// Leg length and rate of a state.
#[inline(always)]
pub fn leg<D: Scalar>(s: &State<D>) -> Leg<D> {
    let r = (s.x * s.x + s.y * s.y).sqrt();
    let inv_r = r.recip();
    let r_dot = (s.x * s.vx + s.y * s.vy) * inv_r;
    Leg {
        r,
        inv_r,
        inv_r2: inv_r * inv_r,
        r_dot,
    }
}

/// Leg force along the leg, `F = k (r0 − r) + c (ṙ0 − ṙ)`.
#[inline(always)]
pub fn leg_force<D: Scalar>(p: &ModelParams, s: &State<D>, leg: &Leg<D>) -> D {
    (s.r0 - leg.r) * p.stiffness + (s.r0_dot - leg.r_dot) * p.damping
}

/// Body accelerations `(ẍ, ÿ)` under leg force `f_leg` and ankle torque `tau`:
/// `m ẍ = F x/r + Fa y/r`, `m ÿ = F y/r − Fa x/r − m g` with `Fa = −τ/r`.
#[inline(always)]
pub fn accelerations<D: Scalar>(p: &ModelParams, s: &State<D>, leg: &Leg<D>, f_leg: D, tau: D) -> (D, D) {
    // Grouped as (F/r) x − (τ/r²) y: fewer products of two nonlinear factors (the cost of the
    // derivative pass) than F x/r + Fa y/r.
    let f_r = f_leg * leg.inv_r;
    let tau_r2 = tau * leg.inv_r2;
    let ax = (f_r * s.x - tau_r2 * s.y) * (1.0 / p.mass);
    let ay = (f_r * s.y + tau_r2 * s.x) * (1.0 / p.mass) - p.gravity;
    (ax, ay)
}

/// Time derivative of the state under controls `u = r̈0` and `tau`.
#[inline(always)]
pub fn dynamics<D: Scalar>(p: &ModelParams, s: &State<D>, u: D, tau: D) -> [D; 6] {
    let l = leg(s);
    let f = leg_force(p, s, &l);
    let (ax, ay) = accelerations(p, s, &l, f, tau);
    [s.vx, s.vy, ax, ay, s.r0_dot, u]
}

/// Mechanical power of the leg actuator, `P_leg = F ṙ0`.
#[inline(always)]
pub fn leg_power<D: Scalar>(f_leg: D, r0_dot: D) -> D {
    f_leg * r0_dot
}

/// Mechanical power of the ankle, `P_ankle = −τ (ẋ y − x ẏ) / r²` (the ankle force times the
/// body's velocity across the leg).
#[inline(always)]
pub fn ankle_power<D: Scalar>(s: &State<D>, leg: &Leg<D>, tau: D) -> D {
    -(tau * cross_rate(s, leg))
}

/// `(ẋ y − x ẏ) / r²`, the leg's angular rate (clockwise).
#[inline(always)]
fn cross_rate<D: Scalar>(s: &State<D>, leg: &Leg<D>) -> D {
    (s.vx * s.y - s.x * s.vy) * leg.inv_r2
}

/// The leg's cost integrand before `max(0, ·)`: `(1−α) P_leg + α R_leg F²`.
#[inline(always)]
pub fn leg_cost_term<D: Scalar>(p: &ModelParams, alpha: f64, f_leg: D, r0_dot: D) -> D {
    // F ((1−α) ṙ0 + α R F): one product of two nonlinear factors instead of two.
    f_leg * (r0_dot * (1.0 - alpha) + f_leg * (alpha * p.r_leg))
}

/// The ankle's cost integrand before `max(0, ·)`: `(1−α) P_ankle + α R_ankle τ²`.
#[inline(always)]
pub fn ankle_cost_term<D: Scalar>(p: &ModelParams, alpha: f64, s: &State<D>, leg: &Leg<D>, tau: D) -> D {
    // τ (α R τ − (1−α) ω) with ω the cross rate: P_ankle = −τ ω, grouped for one product.
    tau * (tau * (alpha * p.r_ankle) - cross_rate(s, leg) * (1.0 - alpha))
}

/// The paper's smooth `max(0, z) ≈ (z + sqrt(z² + ε²)) / 2`.
#[inline(always)]
pub fn smooth_max<D: Scalar>(z: D, epsilon: f64) -> D {
    (z + (z * z + epsilon * epsilon).sqrt()) * 0.5
}

/// Centre-of-pressure margins `(lf/2) F y/r + τ` and `(lf/2) F y/r − τ`, both `≥ 0` when
/// `|x_cop| ≤ lf/2` (the paper's `x_cop = −τ / (F sin θ)` without the division).
#[inline(always)]
pub fn cop_margins<D: Scalar>(p: &ModelParams, s: &State<D>, leg: &Leg<D>, f_leg: D, tau: D) -> (D, D) {
    // (F/r) y, as in `accelerations` (the same products, for the compiler to share).
    let reach = f_leg * leg.inv_r * s.y * (0.5 * p.foot_length);
    (reach + tau, reach - tau)
}

/// Centre of pressure `x_cop = −τ r / (F y)` for reports; zero where the leg is unloaded and the
/// torque is zero (the ratio is undefined there).
pub fn centre_of_pressure(s: &State<f64>, f_leg: f64, tau: f64) -> f64 {
    let l = leg(s);
    let den = f_leg * s.y;
    if tau == 0.0 || den.abs() < 1e-300 {
        0.0
    } else {
        -tau * l.r / den
    }
}

/// Residual of the ballistic apex condition `ẏ² − 2 g (h − y)`: zero when a flight from (or to)
/// an apex at height `h` passes through this state.
#[inline(always)]
pub fn apex_residual<D: Scalar>(p: &ModelParams, apex_height: f64, s: &State<D>) -> D {
    s.vy * s.vy - (-s.y + apex_height) * (2.0 * p.gravity)
}

/// Apex height reached ballistically from a state: `y + ẏ² / (2 g)`.
pub fn ballistic_apex_height(p: &ModelParams, s: &State<f64>) -> f64 {
    s.y + s.vy * s.vy / (2.0 * p.gravity)
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{first_derivative, Dual64};

    fn state() -> State<f64> {
        State {
            x: -0.3,
            y: 0.9,
            vx: 1.1,
            vy: -0.4,
            r0: 1.0,
            r0_dot: 0.2,
        }
    }

    #[test]
    fn negative_torque_pushes_forward() {
        let p = ModelParams::default();
        let s = state();
        let l = leg(&s);
        let (ax0, _) = accelerations(&p, &s, &l, 1.0, 0.0);
        let (ax1, _) = accelerations(&p, &s, &l, 1.0, -0.05);
        assert!(ax1 > ax0);
        // The ankle force is across the leg: it does no work along the leg.
        let (ax, ay) = accelerations(&p, &s, &l, 0.0, -0.05);
        let along = ax * s.x + (ay + p.gravity) * s.y;
        assert!(along.abs() < 1e-14);
    }

    #[test]
    fn ankle_power_is_force_times_velocity() {
        let p = ModelParams::default();
        let s = state();
        let l = leg(&s);
        let tau = -0.07;
        let (ax, ay) = accelerations(&p, &s, &l, 0.0, tau);
        let power = p.mass * (ax * s.vx + (ay + p.gravity) * s.vy);
        assert!((power - ankle_power(&s, &l, tau)).abs() < 1e-14);
    }

    #[test]
    fn leg_rate_is_derivative_of_length() {
        let s = state();
        let (_, dr) = first_derivative(
            |t: Dual64| {
                let st = State {
                    x: t * s.vx + s.x,
                    y: t * s.vy + s.y,
                    vx: Dual64::from(s.vx),
                    vy: Dual64::from(s.vy),
                    r0: Dual64::from(s.r0),
                    r0_dot: Dual64::from(s.r0_dot),
                };
                leg(&st).r
            },
            0.0,
        );
        assert!((dr - leg(&s).r_dot).abs() < 1e-14);
    }

    #[test]
    fn cost_terms_are_the_weighted_powers() {
        let p = ModelParams::default();
        let s = state();
        let l = leg(&s);
        let (alpha, f, tau) = (0.3, 1.7, -0.06);
        let leg_plain = (1.0 - alpha) * leg_power(f, s.r0_dot) + alpha * p.r_leg * f * f;
        assert!((leg_cost_term(&p, alpha, f, s.r0_dot) - leg_plain).abs() < 1e-14);
        let ankle_plain = (1.0 - alpha) * ankle_power(&s, &l, tau) + alpha * p.r_ankle * tau * tau;
        assert!((ankle_cost_term(&p, alpha, &s, &l, tau) - ankle_plain).abs() < 1e-14);
        assert!((l.inv_r2 * l.r * l.r - 1.0).abs() < 1e-14);
    }

    #[test]
    fn smooth_max_limits() {
        assert!((smooth_max(1.0f64, 1e-6) - 1.0).abs() < 1e-12);
        assert!(smooth_max(-1.0f64, 1e-6).abs() < 1e-12);
        assert!((smooth_max(0.0f64, 1e-6) - 5e-7).abs() < 1e-18);
    }

    #[test]
    fn cop_margins_bound_the_centre_of_pressure() {
        let p = ModelParams::default();
        let s = state();
        let l = leg(&s);
        let f = 2.0;
        let tau_max = 0.5 * p.foot_length * f * s.y / l.r;
        let (lo, hi) = cop_margins(&p, &s, &l, f, tau_max);
        assert!(hi.abs() < 1e-14 && lo > 0.0);
        assert!((centre_of_pressure(&s, f, tau_max) + 0.5 * p.foot_length).abs() < 1e-14);
    }
}
