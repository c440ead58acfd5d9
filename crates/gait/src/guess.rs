//! The cold-start guess, built from the gait targets.
//!
//! A SLIP-like stance symmetric about mid-stance: the body moves at the apex speed `v`, its
//! height follows `y(t) = y_td + ẏ_td (T/π) sin(π t/T)` (so `ẏ` goes from `ẏ_td` to `−ẏ_td`),
//! and the leg force is a half sine `F(t) = A sin(π t/T)` whose vertical impulse returns the
//! body's vertical momentum. The set point `r0` is the exact solution of `c ė + k e = F` with
//! `e = r0 − r`, `e(0) = 0`, so the touchdown (`r0 = r`) and liftoff (`F = 0`) conditions hold,
//! as do the ballistic apex conditions. The stance time is the spring's half period
//! `π sqrt(m/k)` unless that needs too large a force, and touchdown is at the apex (grounded
//! running) when the leg reaches the ground from there.

use std::f64::consts::PI;

use crate::params::limits;
#[cfg(test)]
use crate::physics;
use crate::physics::State;
use crate::transcription::{local, out, point_outputs, Ctx, Layout, PointVars};

/// Leg length at touchdown, as a fraction of `l0`.
const TOUCHDOWN_LEG: f64 = 0.97;
/// Largest horizontal foot offset at touchdown, as a fraction of `l0`.
const MAX_REACH: f64 = 0.9;
/// Peak force the guess aims to stay under, as a fraction of the bound.
const FORCE_MARGIN: f64 = 0.6;
/// Samples of the impulse quadrature.
const SAMPLES: usize = 200;

/// The guessed stance of a given duration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Arc {
    pub t: f64,
    pub x_td: f64,
    pub y_td: f64,
    pub vy_td: f64,
    pub v: f64,
    /// Peak leg force.
    pub a: f64,
}

impl Arc {
    fn new(ctx: &Ctx, t: f64) -> Self {
        let p = &ctx.params;
        let (h, v, g) = (ctx.targets.apex_height, ctx.targets.apex_velocity, p.gravity);
        let l0 = p.leg_length;
        let x_td = -(0.5 * v * t).min(MAX_REACH * l0);
        let reach = ((TOUCHDOWN_LEG * l0).powi(2) - x_td * x_td).max(0.0).sqrt();
        let y_td = h.min(reach);
        let vy_td = -(2.0 * g * (h - y_td)).max(0.0).sqrt();
        let mut arc = Self {
            t,
            x_td,
            y_td,
            vy_td,
            v,
            a: 0.0,
        };
        // ∫ A sin(ωt) y/r dt = m (g T − 2 ẏ_td): the vertical momentum is returned.
        let mut integral = 0.0;
        for i in 0..SAMPLES {
            let s = (i as f64 + 0.5) / SAMPLES as f64 * t;
            let (x, y) = (arc.x(s), arc.y(s));
            integral += (PI * s / t).sin() * y / (x * x + y * y).sqrt() * (t / SAMPLES as f64);
        }
        arc.a = p.mass * (g * t - 2.0 * vy_td) / integral.max(1e-9);
        arc
    }

    fn omega(&self) -> f64 {
        PI / self.t
    }
    fn x(&self, s: f64) -> f64 {
        self.x_td + self.v * s
    }
    fn y(&self, s: f64) -> f64 {
        self.y_td + self.vy_td / self.omega() * (self.omega() * s).sin()
    }
    fn vy(&self, s: f64) -> f64 {
        self.vy_td * (self.omega() * s).cos()
    }
    fn ay(&self, s: f64) -> f64 {
        -self.vy_td * self.omega() * (self.omega() * s).sin()
    }
}

/// Stance duration of the guess.
pub(crate) fn stance_time(ctx: &Ctx) -> Arc {
    let p = &ctx.params;
    let time_unit = (p.leg_length / p.gravity).sqrt();
    let natural = (PI * (p.mass / p.stiffness).sqrt())
        .clamp(limits::T_MIN * time_unit * 4.0, limits::T_MAX * time_unit / 2.0);
    let nominal = Arc::new(ctx, natural);
    let fmax = FORCE_MARGIN * limits::F_MAX * p.mass * p.gravity;
    if nominal.a <= fmax {
        return nominal;
    }
    // Too much force: the closest duration that keeps the force down, or the one needing the
    // least force.
    let longest = (2.0 * MAX_REACH * p.leg_length / ctx.targets.apex_velocity).min(limits::T_MAX * time_unit);
    let mut best = nominal;
    let mut best_ok: Option<Arc> = None;
    let steps = 60;
    for i in 0..=steps {
        let t = natural * 0.5 + (longest - natural * 0.5) * i as f64 / steps as f64;
        if t <= 0.0 {
            continue;
        }
        let arc = Arc::new(ctx, t);
        if arc.a.is_finite() && arc.a < best.a {
            best = arc;
        }
        if arc.a <= fmax && best_ok.map_or(true, |b: Arc| (arc.t - natural).abs() < (b.t - natural).abs()) {
            best_ok = Some(arc);
        }
    }
    best_ok.unwrap_or(best)
}

/// Offset `e = r0 − r` and its first two derivatives solving `c ė + k e = A sin(ωt)`, `e(0) = 0`.
fn spring_offset(k: f64, c: f64, a: f64, w: f64, s: f64) -> (f64, f64, f64) {
    let (sn, cs) = ((w * s).sin(), (w * s).cos());
    if c <= 0.0 {
        return (a * sn / k, a * w * cs / k, -a * w * w * sn / k);
    }
    let den = k * k + c * c * w * w;
    let ex = (-k * s / c).exp();
    let e = a / den * (k * sn - c * w * cs + c * w * ex);
    let de = a / den * (k * w * cs + c * w * w * sn - k * w * ex);
    let dde = a / den * (-k * w * w * sn + c * w * w * w * cs + k * k * w / c * ex);
    (e, de, dde)
}

/// The guessed state and controls at time `s` of the stance.
pub(crate) fn guess_at(ctx: &Ctx, arc: &Arc, s: f64) -> (State<f64>, f64) {
    let p = &ctx.params;
    let (x, y, vx, vy, ay) = (arc.x(s), arc.y(s), arc.v, arc.vy(s), arc.ay(s));
    let r = (x * x + y * y).sqrt();
    let r_dot = (x * vx + y * vy) / r;
    let r_ddot = (vx * vx + vy * vy + y * ay) / r - r_dot * r_dot / r;
    let (e, de, dde) = spring_offset(p.stiffness, p.damping, arc.a, arc.omega(), s);
    let umax = 0.95 * limits::U_MAX * p.gravity;
    let u = (r_ddot + dde).clamp(-umax, umax);
    (
        State {
            x,
            y,
            vx,
            vy,
            r0: r + e,
            r0_dot: r_dot + de,
        },
        u,
    )
}

/// The full starting point of the program.
pub(crate) fn initial_point(lay: &Layout, ctx: &Ctx) -> Vec<f64> {
    let arc = stance_time(ctx);
    let mut x = vec![0.0; lay.n];
    let mut energy = 0.0;
    for pt in 0..lay.points {
        let s = arc.t * lay.time_fraction(pt);
        let (st, u) = guess_at(ctx, &arc, s);
        let base = pt * lay.nvp;
        let xp = &mut x[base..base + lay.nvp];
        xp[..6].copy_from_slice(&st.to_array());
        xp[local::U] = u;
        // Slacks a little above their terms keep the start inside `s ≥ max(0, term)`.
        let v = PointVars {
            state: st,
            u,
            tau: 0.0,
            s_leg: 0.0,
            s_ankle: 0.0,
        };
        let o = point_outputs(ctx, &v);
        if let Some(i) = lay.s_leg {
            xp[i] = (-o[out::GAP_LEG]).max(0.0) + 1e-2;
        }
        if let Some(i) = lay.s_ankle {
            xp[i] = (-o[out::GAP_ANKLE]).max(0.0) + 1e-2;
        }
        let vp: PointVars<f64> = lay.point_vars(xp, |x, _| x);
        energy += lay.cost_weight(pt) * point_outputs(ctx, &vp)[out::RHO];
    }
    let g = ctx.params.gravity;
    let v = ctx.targets.apex_velocity;
    let last = lay.points - 1;
    let (x0, vy0) = (x[lay.var(0, local::X)], x[lay.var(0, local::VY)]);
    let (x1, vy1) = (x[lay.var(last, local::X)], x[lay.var(last, local::VY)]);
    x[lay.idx_t] = arc.t;
    x[lay.idx_e] = arc.t * energy;
    x[lay.idx_d] =
        (v * (-vy0 / g) + (x1 - x0) + v * vy1 / g).max(2.0 * limits::D_MIN * ctx.params.leg_length);
    x
}

/// The guessed leg force at time `s` (for tests).
#[cfg(test)]
pub(crate) fn leg_force_at(ctx: &Ctx, arc: &Arc, s: f64) -> f64 {
    let (st, _) = guess_at(ctx, arc, s);
    let l = physics::leg(&st);
    physics::leg_force(&ctx.params, &st, &l)
}
