//! The verification of a solved gait by simulation: the optimized controls, interpolated as the
//! collocation method assumes, drive the continuous dynamics from the touchdown knot, knot to
//! knot, and then a ballistic flight to the next apex.

use serde::{Deserialize, Serialize};

use crate::layout::Layout;
use crate::physics;
use crate::point::Ctx;
use crate::simulate::{self, Tolerances};

/// The optimized gait replayed by simulation: how well the collocation solution satisfies the
/// continuous dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    /// Apex height reached after liftoff (simulated stance, then ballistic flight) minus the
    /// target.
    pub apex_height_error: f64,
    /// Horizontal velocity at that apex minus the target.
    pub apex_velocity_error: f64,
    /// Largest absolute difference between a simulated state component and the knot's.
    pub max_state_deviation: f64,
    /// Integrator steps taken.
    pub steps: usize,
    /// Integrator tolerances.
    pub tolerances: Tolerances,
}

/// Controls `(u, τ)` at time `t`, interpolated as the transcription assumes: linearly between
/// knots (trapezoid), quadratically through knot, midpoint, knot (Hermite–Simpson).
fn controls_at(lay: &Layout, x: &[f64], t: f64) -> (f64, f64) {
    let t_total = x[lay.idx_t];
    let intervals = lay.transcription.knots - 1;
    let s = (t / t_total * intervals as f64).clamp(0.0, intervals as f64);
    let k = (s.floor() as usize).min(intervals - 1);
    let frac = s - k as f64;
    let ctrl = |pt: usize| lay.controls(x, pt);
    lay.transcription.method.collocation().interpolate(k, frac, &ctrl)
}

/// Replay the stance by simulation from the touchdown knot, knot to knot, then fly to the apex.
pub(crate) fn verify(lay: &Layout, ctx: &Ctx, x: &[f64]) -> Option<Verification> {
    let tol = Tolerances::default();
    let t_total = x[lay.idx_t];
    let knot_state = |k: usize| lay.state(x, lay.knot_point(k));
    let intervals = lay.transcription.knots - 1;
    let mut s = knot_state(0);
    let mut worst = 0.0f64;
    let mut steps = 0;
    for k in 0..intervals {
        let t0 = t_total * k as f64 / intervals as f64;
        let t1 = t_total * (k + 1) as f64 / intervals as f64;
        // Controls sampled inside this interval, so its own interpolant is used at both ends.
        let ctrl = |t: f64| controls_at(lay, x, t.clamp(t0 + 1e-12 * (t1 - t0), t1 - 1e-12 * (t1 - t0)));
        let (next, n) = simulate::simulate_stance(&ctx.params, &s, ctrl, t0, t1, tol).ok()?;
        steps += n;
        s = next;
        let knot = knot_state(k + 1);
        for (a, b) in s.to_array().iter().zip(knot.to_array()) {
            worst = worst.max((a - b).abs());
        }
    }
    Some(Verification {
        apex_height_error: physics::ballistic_apex_height(&ctx.params, &s) - ctx.targets.apex_height,
        apex_velocity_error: s.vx - ctx.targets.apex_velocity,
        max_state_deviation: worst,
        steps,
        tolerances: tol,
    })
}
