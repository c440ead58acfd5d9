//! The cold-start guess, built from the gait targets.
//!
//! A SLIP-like stance symmetric about mid-stance. The body moves at the apex speed `v`; its
//! height follows `y(t) = y_td + ẏ_td sin(ωt)/ω − D sin²(ωt)` with `ω = π/T`, so `ẏ` goes from
//! `ẏ_td` to `−ẏ_td` and the body dips by `D` more than a plain arc. The leg-spring set point
//! starts at the leg length (`r0 = r`, unloaded spring) and extends with a constant small
//! acceleration chosen so that the leg force vanishes at liftoff; the leg force is then that of
//! the model, and the dip `D` is chosen so that its vertical impulse returns the body's vertical
//! momentum. Touchdown is at the apex (grounded running) when the leg reaches the ground from
//! there, and below it otherwise; the stance time is the spring's half period `π sqrt(m/k)`
//! unless that needs too large a force or too short a leg.

use std::f64::consts::PI;

use crate::params::limits;
use crate::physics::{self, State};
use crate::transcription::{local, out, point_outputs, Ctx, Layout, PointVars};

/// Leg length at touchdown, as a fraction of `l0`.
const TOUCHDOWN_LEG: f64 = 0.97;
/// Largest horizontal foot offset at touchdown, as a fraction of `l0`.
const MAX_REACH: f64 = 0.9;
/// Peak force the guess aims to stay under, as a fraction of the bound.
const FORCE_MARGIN: f64 = 0.8;
/// Shortest leg the guess aims to stay above, as a fraction of `l0`.
const SHORTEST_LEG: f64 = 0.55;
/// Samples of the impulse quadrature.
const SAMPLES: usize = 64;

/// The guessed stance of a given duration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Arc {
    pub t: f64,
    pub x_td: f64,
    pub y_td: f64,
    pub vy_td: f64,
    pub v: f64,
    /// Extra dip at mid-stance.
    pub dip: f64,
    /// Touchdown leg length.
    pub r_td: f64,
    /// `r̈0 / 2`.
    pub b: f64,
    /// Amplitude of the horizontal deceleration `ẍ = −A sin(2ωt)`.
    pub decel: f64,
}

impl Arc {
    fn new(ctx: &Ctx, t: f64) -> Self {
        // The leg slows the body before mid-stance and speeds it up after: fit that once.
        let plain = Self::with_decel(ctx, t, 0.0);
        let w = PI / t;
        let mut first_half = 0.0;
        for i in 0..SAMPLES {
            let s = (i as f64 + 0.5) / SAMPLES as f64 * 0.5 * t;
            let (st, _) = plain.at(s);
            let l = physics::leg(&st);
            first_half += physics::leg_force(&ctx.params, &st, &l) * st.x * l.inv_r / ctx.params.mass;
        }
        first_half *= 0.5 * t / SAMPLES as f64;
        let decel = (-w * first_half).clamp(0.0, 0.8 * ctx.targets.apex_velocity * w);
        Self::with_decel(ctx, t, decel)
    }

    fn with_decel(ctx: &Ctx, t: f64, decel: f64) -> Self {
        let p = &ctx.params;
        let (h, v, g) = (ctx.targets.apex_height, ctx.targets.apex_velocity, p.gravity);
        let l0 = p.leg_length;
        let w = PI / t;
        let x_td = -((v - decel / (2.0 * w)) * 0.5 * t).min(MAX_REACH * l0);
        let reach = ((TOUCHDOWN_LEG * l0).powi(2) - x_td * x_td).max(0.0).sqrt();
        let y_td = h.min(reach);
        let vy_td = -(2.0 * g * (h - y_td)).max(0.0).sqrt();
        let r_td = (x_td * x_td + y_td * y_td).sqrt();
        let mut arc = Self {
            t,
            x_td,
            y_td,
            vy_td,
            v,
            dip: 0.0,
            r_td,
            b: 0.0,
            decel,
        };
        // Leg force zero at liftoff: k b T² + c (2 b T − ṙ_lo) = 0 with r0(t) = r_td + b t².
        let s_lo = arc.state_kin(t);
        let r_dot_lo = (s_lo.0 * s_lo.2 + s_lo.1 * s_lo.3) / r_td;
        arc.b = p.damping * r_dot_lo / (p.stiffness * t * t + 2.0 * p.damping * t);
        // Dip so that ∫ F y/r dt = m (g T − 2 ẏ_td); the impulse grows with the dip.
        let need = p.mass * (g * t - 2.0 * vy_td);
        let plain = -vy_td * t / PI;
        let (lo, hi) = (-0.9 * plain, (y_td - plain - SHORTEST_LEG * l0).max(-0.9 * plain));
        arc.dip = root_in(lo, hi, |dip| {
            arc.dip = dip;
            arc.impulse(ctx) - need
        });
        arc
    }

    fn omega(&self) -> f64 {
        PI / self.t
    }

    /// `(x, y, ẋ, ẏ, ÿ)` at time `s`.
    fn state_kin(&self, s: f64) -> (f64, f64, f64, f64, f64) {
        let w = self.omega();
        let (sn, cs) = ((w * s).sin(), (w * s).cos());
        let y = self.y_td + self.vy_td / w * sn - self.dip * sn * sn;
        let vy = self.vy_td * cs - self.dip * w * (2.0 * w * s).sin();
        let ay = -self.vy_td * w * sn - 2.0 * self.dip * w * w * (2.0 * w * s).cos();
        let q = self.decel / (2.0 * w);
        let x = self.x_td + self.v * s + q * ((2.0 * w * s).sin() / (2.0 * w) - s);
        let vx = self.v + q * ((2.0 * w * s).cos() - 1.0);
        (x, y, vx, vy, ay)
    }

    /// The guessed state and leg acceleration at time `s`.
    fn at(&self, s: f64) -> (State<f64>, f64) {
        let (x, y, vx, vy, _) = self.state_kin(s);
        (
            State {
                x,
                y,
                vx,
                vy,
                r0: self.r_td + self.b * s * s,
                r0_dot: 2.0 * self.b * s,
            },
            2.0 * self.b,
        )
    }

    fn force(&self, ctx: &Ctx, s: f64) -> f64 {
        let (st, _) = self.at(s);
        physics::leg_force(&ctx.params, &st, &physics::leg(&st))
    }

    fn impulse(&self, ctx: &Ctx) -> f64 {
        let mut total = 0.0;
        for i in 0..SAMPLES {
            let s = (i as f64 + 0.5) / SAMPLES as f64 * self.t;
            let (st, _) = self.at(s);
            let l = physics::leg(&st);
            total += physics::leg_force(&ctx.params, &st, &l) * st.y * l.inv_r;
        }
        total * self.t / SAMPLES as f64
    }

    fn peak_force(&self, ctx: &Ctx) -> f64 {
        (0..=SAMPLES)
            .map(|i| self.force(ctx, i as f64 / SAMPLES as f64 * self.t))
            .fold(f64::MIN, f64::max)
    }

    fn shortest_leg(&self) -> f64 {
        (0..=SAMPLES)
            .map(|i| {
                let (x, y, ..) = self.state_kin(i as f64 / SAMPLES as f64 * self.t);
                (x * x + y * y).sqrt()
            })
            .fold(f64::MAX, f64::min)
    }

    fn acceptable(&self, ctx: &Ctx) -> bool {
        let p = &ctx.params;
        self.peak_force(ctx) <= FORCE_MARGIN * limits::F_MAX * p.mass * p.gravity
            && self.shortest_leg() >= SHORTEST_LEG * p.leg_length
            && 2.0 * self.b.abs() <= 0.9 * limits::U_MAX * p.gravity
    }
}

/// A root of the increasing function `f` in `[lo, hi]` by the Illinois variant of regula falsi
/// (the nearer end if `f` does not change sign there).
fn root_in(mut lo: f64, mut hi: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let (mut flo, mut fhi) = (f(lo), f(hi));
    if flo >= 0.0 {
        return lo;
    }
    if fhi <= 0.0 {
        return hi;
    }
    let mut side = 0;
    for _ in 0..60 {
        let x = (lo * fhi - hi * flo) / (fhi - flo);
        let fx = f(x);
        if fx.abs() <= 1e-12 || (hi - lo) <= 1e-12 * (1.0 + x.abs()) {
            return x;
        }
        if fx < 0.0 {
            lo = x;
            flo = fx;
            if side == -1 {
                fhi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            fhi = fx;
            if side == 1 {
                flo *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (lo + hi)
}

/// The guessed stance.
pub(crate) fn stance_time(ctx: &Ctx) -> Arc {
    let p = &ctx.params;
    let time_unit = (p.leg_length / p.gravity).sqrt();
    let (t_min, t_max) = (limits::T_MIN * time_unit * 4.0, limits::T_MAX * time_unit / 2.0);
    let natural = (PI * (p.mass / p.stiffness).sqrt()).clamp(t_min, t_max);
    let nominal = Arc::new(ctx, natural);
    if nominal.acceptable(ctx) {
        return nominal;
    }
    // The closest acceptable duration, or else the one needing the least force.
    let longest = (2.0 * MAX_REACH * p.leg_length / ctx.targets.apex_velocity).clamp(natural, t_max);
    let shortest = (0.5 * natural).max(t_min);
    let mut best = nominal;
    let mut best_ok: Option<Arc> = None;
    let steps = 24;
    for i in 0..=steps {
        let t = shortest + (longest - shortest) * i as f64 / steps as f64;
        let arc = Arc::new(ctx, t);
        if arc.peak_force(ctx) < best.peak_force(ctx) {
            best = arc;
        }
        if arc.acceptable(ctx)
            && !matches!(best_ok, Some(b) if (b.t - natural).abs() <= (arc.t - natural).abs())
        {
            best_ok = Some(arc);
        }
    }
    best_ok.unwrap_or(best)
}

/// The guessed state and controls at time `s` of the stance.
pub(crate) fn guess_at(_ctx: &Ctx, arc: &Arc, s: f64) -> (State<f64>, f64) {
    arc.at(s)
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
    // The ends exactly as the boundary conditions want them (no round-off across the bounds).
    x[lay.var(0, local::X)] = arc.x_td;
    x[lay.var(0, local::VX)] = v;
    x[lay.var(last, local::VX)] = v;
    x[lay.var(0, local::VY)] = arc.vy_td;
    x[lay.var(last, local::X)] = -arc.x_td;
    x[lay.var(last, local::VY)] = -arc.vy_td;
    x[lay.var(last, local::Y)] = arc.y_td;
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
    arc.force(ctx, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transcription::{GaitProblem, RowKey};
    use crate::{GaitTargets, Method, Model, ModelParams, Objective, Transcription};
    use nlp::Problem;

    fn grid() -> Vec<(ModelParams, GaitTargets)> {
        let mut v = Vec::new();
        for h in [0.6, 0.8, 0.95, 1.0, 1.2] {
            for vel in [0.6, 1.0, 1.6] {
                if h > 1.1 && vel > 1.5 {
                    // No gait reaches these targets within the force bound (the solver reports
                    // them infeasible, also by continuation from feasible neighbours).
                    continue;
                }
                for c in [0.1, 0.4, 0.8] {
                    for alpha in [0.0, 1.0] {
                        let p = ModelParams {
                            damping: c,
                            ..ModelParams::default()
                        };
                        v.push((
                            p,
                            GaitTargets {
                                apex_height: h,
                                apex_velocity: vel,
                                alpha,
                            },
                        ));
                    }
                }
            }
        }
        v
    }

    /// The guess meets every boundary condition and bound exactly, and roughly the dynamics: the
    /// root-mean-square of the defects divided by the interval length (the mismatch between the
    /// guessed and the model's accelerations, averaged over the stance) stays below 1.5 g, where
    /// stance accelerations reach 5 g. The guess is kinematic, not a solution.
    #[test]
    fn guess_meets_boundary_conditions_and_roughly_the_dynamics() {
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            let tr = Transcription {
                method,
                ..Transcription::default()
            };
            for model in [Model::Aaslip, Model::Aslip] {
                for (params, targets) in grid() {
                    let mut p = GaitProblem::new_unchecked(model, &tr, &params, &targets);
                    let (n, m) = (p.num_variables(), p.num_constraints());
                    let mut x = vec![0.0; n];
                    p.initial_point(&mut x);
                    let (mut xl, mut xu, mut gl, mut gu) =
                        (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
                    p.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
                    let mut g = vec![0.0; m];
                    p.constraints(&x, &mut g).unwrap();
                    let what = format!("{model:?} {method:?} {params:?} {targets:?}");
                    for i in 0..n {
                        assert!(
                            xl[i] <= x[i] && x[i] <= xu[i],
                            "{what}: variable {i} = {} out of bounds",
                            x[i]
                        );
                    }
                    let h = x[p.lay.idx_t] / (tr.knots - 1) as f64;
                    let mut worst_defect = 0.0f64;
                    let (mut sum_sq, mut count) = (0.0, 0usize);
                    for (i, key) in p.rows.keys.clone().iter().enumerate() {
                        let viol = (gl[i] - g[i]).max(g[i] - gu[i]).max(0.0);
                        match key {
                            RowKey::Defect(..) => {
                                worst_defect = worst_defect.max(g[i].abs());
                                sum_sq += (g[i] / h).powi(2);
                                count += 1;
                            }
                            RowKey::Radius(_) | RowKey::Force(_) | RowKey::CopLo(_) | RowKey::CopHi(_) => {
                                assert!(viol < 1e-9, "{what}: {key:?} violated by {viol}")
                            }
                            _ => assert!(viol < 1e-9, "{what}: {key:?} violated by {viol}"),
                        }
                    }
                    let rms = (sum_sq / count as f64).sqrt();
                    assert!(
                        rms < 1.5 * params.gravity,
                        "{what}: RMS acceleration mismatch {rms} (largest defect {worst_defect}, h = {h})"
                    );
                    let t = x[p.lay.idx_t];
                    assert!((0.3..=3.0).contains(&t), "{what}: stance time {t}");
                }
            }
        }
    }

    #[test]
    fn touchdown_at_apex_when_the_leg_reaches() {
        let ctx = Ctx {
            params: ModelParams::default(),
            targets: GaitTargets {
                apex_height: 0.7,
                apex_velocity: 1.0,
                alpha: 0.5,
            },
            objective: Objective::Slack,
            epsilon: 1e-6,
        };
        let arc = stance_time(&ctx);
        assert_eq!(arc.y_td, 0.7);
        assert_eq!(arc.vy_td, 0.0);
        // Unloaded spring at touchdown: only the damper pushes as the leg shortens; no force at
        // liftoff.
        let r_dot = arc.x_td * arc.v / arc.r_td;
        assert!((leg_force_at(&ctx, &arc, 0.0) + ctx.params.damping * r_dot).abs() < 1e-12);
        assert!(leg_force_at(&ctx, &arc, arc.t).abs() < 1e-9);
        assert!(leg_force_at(&ctx, &arc, 0.5 * arc.t) > 1.0);
    }

    #[test]
    fn aerial_running_touches_down_below_the_apex() {
        let ctx = Ctx {
            params: ModelParams::default(),
            targets: GaitTargets {
                apex_height: 1.1,
                apex_velocity: 1.0,
                alpha: 0.5,
            },
            objective: Objective::Slack,
            epsilon: 1e-6,
        };
        let arc = stance_time(&ctx);
        assert!(arc.y_td < 1.0 && arc.vy_td < 0.0);
        assert!((arc.vy_td * arc.vy_td - 2.0 * (1.1 - arc.y_td)).abs() < 1e-12);
    }
}
