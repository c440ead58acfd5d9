//! The verification of a solved gait by simulation: the optimized controls, interpolated as the
//! collocation method assumes, drive the continuous dynamics from the touchdown knot, knot to
//! knot, and then a ballistic flight to the next apex.

use serde::{Deserialize, Serialize};

use crate::collocation::Interpolant;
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
    let (k, frac) = place(lay, x, t);
    interpolant(lay, x, k).at(frac)
}

/// The interval of time `t` and the fraction of it.
#[inline]
fn place(lay: &Layout, x: &[f64], t: f64) -> (usize, f64) {
    let t_total = x[lay.idx_t];
    let intervals = lay.transcription.knots - 1;
    let s = (t / t_total * intervals as f64).clamp(0.0, intervals as f64);
    let k = (s.floor() as usize).min(intervals - 1);
    (k, s - k as f64)
}

/// The controls of interval `k`.
fn interpolant(lay: &Layout, x: &[f64], k: usize) -> Interpolant {
    let ctrl = |pt: usize| lay.controls(x, pt);
    lay.transcription.method.collocation().interpolant(k, &ctrl)
}

/// The controls of interval `k` (from `t0` to `t1`) at time `t`: sampled inside the interval,
/// so that its own interpolant is used at both ends, built once for the interval
/// (`controls_at` should the time fall in another).
fn interval_controls<'a>(
    lay: &'a Layout,
    x: &'a [f64],
    k: usize,
    t0: f64,
    t1: f64,
) -> impl Fn(f64) -> (f64, f64) + 'a {
    let (lo, hi) = (t0 + 1e-12 * (t1 - t0), t1 - 1e-12 * (t1 - t0));
    let own = interpolant(lay, x, k);
    move |t: f64| {
        let t = t.clamp(lo, hi);
        match place(lay, x, t) {
            (j, frac) if j == k => own.at(frac),
            _ => controls_at(lay, x, t),
        }
    }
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
        let ctrl = interval_controls(lay, x, k, t0, t1);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcg::Lcg;
    use crate::{Method, Model, Transcription};

    /// An interval's controls, from the interpolant built once for it, are bit for bit those
    /// interpolated afresh at each time (clamped into the interval), for both methods and
    /// models, at the ends and inside every interval.
    #[test]
    fn interval_controls_are_controls_at() {
        let mut rng = Lcg(17);
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            for model in [Model::Aaslip, Model::Aslip] {
                let tr = Transcription {
                    method,
                    knots: 9,
                    ..Transcription::default()
                };
                let lay = Layout::new(model, &tr);
                let mut x: Vec<f64> = (0..lay.n).map(|_| rng.next(-1.0, 1.0)).collect();
                x[lay.idx_t] = 0.73;
                let intervals = tr.knots - 1;
                for k in 0..intervals {
                    let t0 = 0.73 * k as f64 / intervals as f64;
                    let t1 = 0.73 * (k + 1) as f64 / intervals as f64;
                    let ctrl = interval_controls(&lay, &x, k, t0, t1);
                    let (lo, hi) = (t0 + 1e-12 * (t1 - t0), t1 - 1e-12 * (t1 - t0));
                    for i in 0..=20 {
                        let t = t0 + (t1 - t0) * i as f64 / 20.0;
                        let (a, b) = (ctrl(t), controls_at(&lay, &x, t.clamp(lo, hi)));
                        assert_eq!(
                            (a.0.to_bits(), a.1.to_bits()),
                            (b.0.to_bits(), b.1.to_bits()),
                            "{method:?} {model:?} interval {k} t {t}"
                        );
                    }
                }
            }
        }
    }
}
