//! The collocation transcription of the gait problem as an [`nlp::Problem`].
//!
//! Variables, per collocation point `p` (knots, plus midpoints for Hermite–Simpson):
//! `x, y, ẋ, ẏ, r0, ṙ0, u = r̈0, [τ], [s_leg, [s_ankle]]` (τ and the ankle slack only for the
//! AASLIP, slacks only for the slack objective), then three globals: stance time `T`, energy `E`
//! and apex-to-apex distance `d`. The objective is `(N − 1) E / (m g d)`, the cost of transport
//! scaled by the number of intervals.
//!
//! Every nonlinear function of the program is a weighted sum of the per-point outputs of
//! [`point_outputs`] (optionally times `T`) plus a linear part. One second-order pass per point
//! with the crate's lean forward-mode number ([`Hd`]) gives every output's value, gradient and
//! Hessian block when the Jacobian is evaluated; the Hessian of the Lagrangian is then only the
//! multiplier-weighted sum of the cached blocks (the solver always asks for the Jacobian at a
//! point before the Hessian there). The `T ×` factor contributes the cross terms `∂²/∂T∂z`,
//! which are gradients of the outputs. `num-dual` is the reference the tests check against.

use std::collections::HashMap;

use nlp::{EvalError, EvalResult, Problem};
use num_dual::{Dual2SVec64, DualSVec64};

use crate::hd::{self, Hd, NT};
use crate::params::limits;
use crate::physics::{self, Scalar, State};
use crate::{GaitTargets, Method, Model, ModelParams, Objective, Transcription};

/// Largest number of variables of one point (AASLIP with slacks).
pub(crate) const NJ: usize = hd::NG;

/// Local variable indices within a point (the first seven are always present).
pub(crate) mod local {
    pub const X: usize = 0;
    pub const Y: usize = 1;
    pub const VX: usize = 2;
    pub const VY: usize = 3;
    pub const R0: usize = 4;
    pub const R0_DOT: usize = 5;
    pub const U: usize = 6;
}

/// Outputs of [`point_outputs`].
pub(crate) mod out {
    /// The six components of the dynamics `f(z)`.
    pub const F0: usize = 0;
    pub const R: usize = 6;
    pub const FORCE: usize = 7;
    pub const COP_LO: usize = 8;
    pub const COP_HI: usize = 9;
    pub const GAP_LEG: usize = 10;
    pub const GAP_ANKLE: usize = 11;
    pub const RHO: usize = 12;
    pub const APEX: usize = 13;
    pub const UNLOAD: usize = 14;
    pub const COUNT: usize = 15;
    /// The outputs that can have a nonzero Hessian (the others are variables).
    pub const CURVED: [usize; 11] = [
        F0 + 2,
        F0 + 3,
        R,
        FORCE,
        COP_LO,
        COP_HI,
        GAP_LEG,
        GAP_ANKLE,
        RHO,
        APEX,
        UNLOAD,
    ];
}

/// Where each quantity of the program lives.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layout {
    pub model: Model,
    pub transcription: Transcription,
    /// Collocation points.
    pub points: usize,
    /// Variables per point.
    pub nvp: usize,
    pub tau: Option<usize>,
    pub s_leg: Option<usize>,
    pub s_ankle: Option<usize>,
    pub idx_t: usize,
    pub idx_e: usize,
    pub idx_d: usize,
    pub n: usize,
    /// Local indices of the variables the outputs depend on nonlinearly (the Hessian pass).
    pub nonlinear: Vec<usize>,
    /// Derivative slot of each local variable: the nonlinear ones first, in `nonlinear`'s order
    /// (the Hessian block of [`Hd`]), then the others.
    pub slot: [usize; NJ],
}

impl Layout {
    pub fn new(model: Model, transcription: &Transcription) -> Self {
        let points = transcription.points();
        let mut nvp = 7;
        let tau = model.has_ankle().then(|| {
            nvp += 1;
            nvp - 1
        });
        let slack = transcription.objective == Objective::Slack;
        let s_leg = slack.then(|| {
            nvp += 1;
            nvp - 1
        });
        let s_ankle = (slack && model.has_ankle()).then(|| {
            nvp += 1;
            nvp - 1
        });
        let idx_t = points * nvp;
        let mut nonlinear = vec![local::X, local::Y, local::VX, local::VY, local::R0, local::R0_DOT];
        if let Some(t) = tau {
            nonlinear.push(t);
        }
        debug_assert!(nonlinear.len() <= hd::NH && nvp <= NJ);
        let mut slot = [0; NJ];
        let mut next = nonlinear.len();
        for (l, s) in slot.iter_mut().enumerate().take(nvp) {
            *s = match nonlinear.iter().position(|&k| k == l) {
                Some(i) => i,
                None => {
                    next += 1;
                    next - 1
                }
            };
        }
        Self {
            model,
            transcription: *transcription,
            points,
            nvp,
            tau,
            s_leg,
            s_ankle,
            idx_t,
            idx_e: idx_t + 1,
            idx_d: idx_t + 2,
            n: idx_t + 3,
            nonlinear,
            slot,
        }
    }

    #[inline]
    pub fn var(&self, point: usize, l: usize) -> usize {
        point * self.nvp + l
    }

    /// Collocation point of knot `k`.
    pub fn knot_point(&self, k: usize) -> usize {
        match self.transcription.method {
            Method::Trapezoid => k,
            Method::HermiteSimpson => 2 * k,
        }
    }

    /// Time of point `p` as a fraction of the stance time.
    pub fn time_fraction(&self, p: usize) -> f64 {
        p as f64 / (self.points - 1) as f64
    }

    /// Quadrature weight `ω_p` of point `p`: `∫ ρ dt ≈ T Σ ω_p ρ_p`.
    pub fn cost_weight(&self, p: usize) -> f64 {
        let intervals = (self.transcription.knots - 1) as f64;
        let last = self.points - 1;
        match self.transcription.method {
            Method::Trapezoid => {
                if p == 0 || p == last {
                    0.5 / intervals
                } else {
                    1.0 / intervals
                }
            }
            Method::HermiteSimpson => {
                if p % 2 == 1 {
                    4.0 / 6.0 / intervals
                } else if p == 0 || p == last {
                    1.0 / 6.0 / intervals
                } else {
                    2.0 / 6.0 / intervals
                }
            }
        }
    }
}

/// The values a point's outputs depend on besides its variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ctx {
    pub params: ModelParams,
    pub targets: GaitTargets,
    pub objective: Objective,
    pub epsilon: f64,
}

/// A point's variables as the physics sees them (absent ones are zero).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PointVars<D> {
    pub state: State<D>,
    pub u: D,
    pub tau: D,
    pub s_leg: D,
    pub s_ankle: D,
}

/// All nonlinear (and some linear) functions of one point that the program uses.
#[inline(always)]
pub(crate) fn point_outputs<D: Scalar>(c: &Ctx, v: &PointVars<D>) -> [D; out::COUNT] {
    let p = &c.params;
    let s = &v.state;
    let l = physics::leg(s);
    let f = physics::leg_force(p, s, &l);
    let (ax, ay) = physics::accelerations(p, s, &l, f, v.tau);
    let (cop_lo, cop_hi) = physics::cop_margins(p, s, &l, f, v.tau);
    let leg_term = physics::leg_cost_term(p, c.targets.alpha, f, s.r0_dot);
    let ankle_term = physics::ankle_cost_term(p, c.targets.alpha, s, &l, v.tau);
    let rho = match c.objective {
        Objective::Slack => v.s_leg + v.s_ankle,
        Objective::Smooth => {
            physics::smooth_max(leg_term, c.epsilon) + physics::smooth_max(ankle_term, c.epsilon)
        }
    };
    [
        s.vx,
        s.vy,
        ax,
        ay,
        s.r0_dot,
        v.u,
        l.r,
        f,
        cop_lo,
        cop_hi,
        v.s_leg - leg_term,
        v.s_ankle - ankle_term,
        rho,
        physics::apex_residual(p, c.targets.apex_height, s),
        s.r0 - l.r,
    ]
}

/// The program's objective, `scale · E / (m g d)`.
#[inline]
pub(crate) fn objective_of<D: Scalar>(p: &ModelParams, scale: f64, energy: D, distance: D) -> D {
    energy / (distance * (p.mass * p.gravity / scale))
}

impl Layout {
    /// Scale of the objective: the cost of transport times the number of intervals, so that the
    /// cost's gradient with respect to each point's slack is O(1) (an unscaled CoT of ~0.05
    /// spread over ~30 points would let the barrier terms dominate early iterations).
    pub fn objective_scale(&self) -> f64 {
        (self.transcription.knots - 1) as f64
    }
}

impl Layout {
    /// A point's variables, with `make(value, local index)` building each present one.
    #[inline]
    pub(crate) fn point_vars<D: Scalar>(&self, xp: &[f64], make: impl Fn(f64, usize) -> D) -> PointVars<D> {
        let z = D::from(0.0);
        let get = |l: Option<usize>| l.map_or(z, |l| make(xp[l], l));
        PointVars {
            state: State {
                x: make(xp[local::X], local::X),
                y: make(xp[local::Y], local::Y),
                vx: make(xp[local::VX], local::VX),
                vy: make(xp[local::VY], local::VY),
                r0: make(xp[local::R0], local::R0),
                r0_dot: make(xp[local::R0_DOT], local::R0_DOT),
            },
            u: make(xp[local::U], local::U),
            tau: get(self.tau),
            s_leg: get(self.s_leg),
            s_ankle: get(self.s_ankle),
        }
    }
}

/// One linear entry of a row: `coef · x[var]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lin {
    pub row: usize,
    pub var: usize,
    pub coef: f64,
}

/// One nonlinear entry of a row: `coef · (T if times_t) · output[out] of point`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Term {
    pub row: usize,
    pub point: usize,
    pub out: usize,
    pub coef: f64,
    pub times_t: bool,
}

/// What each row is made of, and its bounds.
#[derive(Debug, Clone, Default)]
pub(crate) struct Rows {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub lin: Vec<Lin>,
    pub terms: Vec<Term>,
    /// What each row is, to map multipliers between programs of different layouts.
    pub keys: Vec<RowKey>,
}

/// The identity of a row, independent of the layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum RowKey {
    Radius(usize),
    Force(usize),
    CopLo(usize),
    CopHi(usize),
    TauZero(usize),
    GapLeg(usize),
    GapAnkle(usize),
    /// Interval, state component, 0 = trapezoid or Simpson, 1 = midpoint interpolation.
    Defect(usize, usize, u8),
    TouchdownVx,
    TouchdownApex,
    TouchdownUnload,
    LiftoffVx,
    LiftoffApex,
    Energy,
    Distance,
}

impl Rows {
    fn push(&mut self, key: RowKey, lower: f64, upper: f64) -> usize {
        self.keys.push(key);
        self.lower.push(lower);
        self.upper.push(upper);
        self.lower.len() - 1
    }

    fn lin(&mut self, row: usize, var: usize, coef: f64) {
        self.lin.push(Lin { row, var, coef });
    }

    fn term(&mut self, row: usize, point: usize, out: usize, coef: f64, times_t: bool) {
        self.terms.push(Term {
            row,
            point,
            out,
            coef,
            times_t,
        });
    }
}

/// The rows of the program. The entries (positions) never depend on `c`'s values, only on the
/// layout, so the structure is the same for every gait of one shape.
pub(crate) fn build_rows(lay: &Layout, c: &Ctx, rows: &mut Rows) {
    let p = &c.params;
    let (l0, mg) = (p.leg_length, p.mass * p.gravity);
    let v = c.targets.apex_velocity;
    let inf = f64::INFINITY;
    let last = lay.points - 1;
    rows.lower.clear();
    rows.upper.clear();
    rows.lin.clear();
    rows.terms.clear();
    rows.keys.clear();

    // Path constraints and slack rows at every point.
    for pt in 0..lay.points {
        let r = rows.push(RowKey::Radius(pt), limits::R_MIN * l0, limits::R_MAX * l0);
        rows.term(r, pt, out::R, 1.0, false);
        // Liftoff: the leg force is zero (this row doubles as the force bound).
        let fmax = if pt == last { 0.0 } else { limits::F_MAX * mg };
        let r = rows.push(RowKey::Force(pt), 0.0, fmax);
        rows.term(r, pt, out::FORCE, 1.0, false);
        if let Some(tau) = lay.tau {
            if pt == last {
                // With F = 0 the centre-of-pressure bound forces τ = 0; stating it directly
                // keeps the constraint gradients independent.
                let r = rows.push(RowKey::TauZero(pt), 0.0, 0.0);
                rows.lin(r, lay.var(pt, tau), 1.0);
            } else {
                let r = rows.push(RowKey::CopLo(pt), 0.0, inf);
                rows.term(r, pt, out::COP_LO, 1.0, false);
                let r = rows.push(RowKey::CopHi(pt), 0.0, inf);
                rows.term(r, pt, out::COP_HI, 1.0, false);
            }
        }
        if lay.s_leg.is_some() {
            let r = rows.push(RowKey::GapLeg(pt), 0.0, inf);
            rows.term(r, pt, out::GAP_LEG, 1.0, false);
        }
        if lay.s_ankle.is_some() {
            let r = rows.push(RowKey::GapAnkle(pt), 0.0, inf);
            rows.term(r, pt, out::GAP_ANKLE, 1.0, false);
        }
    }

    // Dynamics defects.
    let intervals = (lay.transcription.knots - 1) as f64;
    for k in 0..lay.transcription.knots - 1 {
        match lay.transcription.method {
            Method::Trapezoid => {
                let (a, b) = (k, k + 1);
                for i in 0..6 {
                    let r = rows.push(RowKey::Defect(k, i, 0), 0.0, 0.0);
                    rows.lin(r, lay.var(b, i), 1.0);
                    rows.lin(r, lay.var(a, i), -1.0);
                    rows.term(r, a, out::F0 + i, -0.5 / intervals, true);
                    rows.term(r, b, out::F0 + i, -0.5 / intervals, true);
                }
            }
            Method::HermiteSimpson => {
                let (a, m, b) = (2 * k, 2 * k + 1, 2 * k + 2);
                for i in 0..6 {
                    // Midpoint interpolation: X_m = (X_a + X_b)/2 + h/8 (f_a − f_b).
                    let r = rows.push(RowKey::Defect(k, i, 1), 0.0, 0.0);
                    rows.lin(r, lay.var(m, i), 1.0);
                    rows.lin(r, lay.var(a, i), -0.5);
                    rows.lin(r, lay.var(b, i), -0.5);
                    rows.term(r, a, out::F0 + i, -0.125 / intervals, true);
                    rows.term(r, b, out::F0 + i, 0.125 / intervals, true);
                    // Simpson: X_b − X_a = h/6 (f_a + 4 f_m + f_b).
                    let r = rows.push(RowKey::Defect(k, i, 0), 0.0, 0.0);
                    rows.lin(r, lay.var(b, i), 1.0);
                    rows.lin(r, lay.var(a, i), -1.0);
                    rows.term(r, a, out::F0 + i, -1.0 / 6.0 / intervals, true);
                    rows.term(r, m, out::F0 + i, -4.0 / 6.0 / intervals, true);
                    rows.term(r, b, out::F0 + i, -1.0 / 6.0 / intervals, true);
                }
            }
        }
    }

    // Touchdown: ẋ = v, ẏ² = 2 g (h − y), r0 = r.
    let r = rows.push(RowKey::TouchdownVx, v, v);
    rows.lin(r, lay.var(0, local::VX), 1.0);
    let r = rows.push(RowKey::TouchdownApex, 0.0, 0.0);
    rows.term(r, 0, out::APEX, 1.0, false);
    let r = rows.push(RowKey::TouchdownUnload, 0.0, 0.0);
    rows.term(r, 0, out::UNLOAD, 1.0, false);
    // Liftoff: ẋ = v, ẏ² = 2 g (h − y) (F = 0 is the last force row).
    let r = rows.push(RowKey::LiftoffVx, v, v);
    rows.lin(r, lay.var(last, local::VX), 1.0);
    let r = rows.push(RowKey::LiftoffApex, 0.0, 0.0);
    rows.term(r, last, out::APEX, 1.0, false);

    // Energy: E − T Σ ω_p ρ_p = 0.
    let r = rows.push(RowKey::Energy, 0.0, 0.0);
    rows.lin(r, lay.idx_e, 1.0);
    for pt in 0..lay.points {
        rows.term(r, pt, out::RHO, -lay.cost_weight(pt), true);
    }
    // Distance: d − [v (−ẏ_td/g) + (x_lo − x_td) + v ẏ_lo/g] = 0.
    let r = rows.push(RowKey::Distance, 0.0, 0.0);
    rows.lin(r, lay.idx_d, 1.0);
    rows.lin(r, lay.var(0, local::VY), v / p.gravity);
    rows.lin(r, lay.var(last, local::X), -1.0);
    rows.lin(r, lay.var(0, local::X), 1.0);
    rows.lin(r, lay.var(last, local::VY), -v / p.gravity);
}

/// Variable bounds.
pub(crate) fn variable_bounds(lay: &Layout, c: &Ctx, lower: &mut [f64], upper: &mut [f64]) {
    let p = &c.params;
    let inf = f64::INFINITY;
    lower.fill(-inf);
    upper.fill(inf);
    let umax = limits::U_MAX * p.gravity;
    let last = lay.points - 1;
    for pt in 0..lay.points {
        lower[lay.var(pt, local::U)] = -umax;
        upper[lay.var(pt, local::U)] = umax;
        for s in [lay.s_leg, lay.s_ankle].into_iter().flatten() {
            lower[lay.var(pt, s)] = 0.0;
        }
    }
    // The foot is ahead of the body at touchdown and behind it at liftoff; the body descends
    // into stance and rises out of it.
    upper[lay.var(0, local::X)] = 0.0;
    upper[lay.var(0, local::VY)] = 0.0;
    lower[lay.var(last, local::X)] = 0.0;
    lower[lay.var(last, local::VY)] = 0.0;
    let time_unit = (p.leg_length / p.gravity).sqrt();
    lower[lay.idx_t] = limits::T_MIN * time_unit;
    upper[lay.idx_t] = limits::T_MAX * time_unit;
    lower[lay.idx_d] = limits::D_MIN * p.leg_length;
}

/// Deterministic pseudo-random numbers for structure detection (and the crate's tests).
pub(crate) struct Lcg(pub(crate) u64);

impl Lcg {
    /// The next number, uniform in `[lo, hi)`.
    pub(crate) fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Generic values (no parameter zero) for detecting which derivatives can be nonzero.
fn generic_ctx(objective: Objective, rng: &mut Lcg) -> Ctx {
    Ctx {
        params: ModelParams {
            mass: rng.next(0.5, 2.0),
            gravity: rng.next(0.5, 2.0),
            stiffness: rng.next(5.0, 30.0),
            damping: rng.next(0.1, 1.0),
            leg_length: rng.next(0.5, 2.0),
            foot_length: rng.next(0.1, 0.5),
            r_leg: rng.next(0.01, 0.5),
            r_ankle: rng.next(0.01, 0.5),
        },
        targets: GaitTargets {
            apex_height: rng.next(0.5, 1.5),
            apex_velocity: rng.next(0.5, 1.5),
            alpha: rng.next(0.2, 0.8),
        },
        objective,
        epsilon: rng.next(0.1, 0.5),
    }
}

fn random_point(lay: &Layout, rng: &mut Lcg) -> [f64; NJ] {
    let mut xp = [0.0; NJ];
    for (l, v) in xp.iter_mut().enumerate().take(lay.nvp) {
        *v = match l {
            local::Y => rng.next(0.6, 1.0),
            _ => rng.next(-0.8, 0.8),
        };
    }
    xp
}

/// The derivative pass: every output's value, gradient over the point's variables (by
/// derivative slot, `lay.slot`) and packed Hessian block over the nonlinear variables (by
/// position in `lay.nonlinear`; only for the outputs in `out::CURVED`, the others' are zero).
#[inline]
fn derivative_pass(
    lay: &Layout,
    c: &Ctx,
    xp: &[f64],
    vals: &mut [f64; out::COUNT],
    grads: &mut [[f64; NJ]; out::COUNT],
    hess: &mut [[f64; NT]; out::COUNT],
) {
    let v: PointVars<Hd> = lay.point_vars(xp, |x, l| Hd::variable(x, lay.slot[l]));
    let o = point_outputs(c, &v);
    for j in 0..out::COUNT {
        vals[j] = o[j].re;
        grads[j] = o[j].g;
    }
    for j in out::CURVED {
        hess[j] = o[j].h;
    }
}

/// First-order pass with `num-dual` (the reference for the derivative pass's gradients).
#[cfg(test)]
fn jacobian_pass_num_dual(
    lay: &Layout,
    c: &Ctx,
    xp: &[f64],
    vals: &mut [f64; out::COUNT],
    grads: &mut [[f64; NJ]; out::COUNT],
) {
    let v: PointVars<DualSVec64<NJ>> = lay.point_vars(xp, |x, l| DualSVec64::<NJ>::from_re(x).derivative(l));
    let o = point_outputs(c, &v);
    for j in 0..out::COUNT {
        vals[j] = o[j].re;
        match &o[j].eps.0 {
            Some(e) => {
                for l in 0..NJ {
                    grads[j][l] = e[l];
                }
            }
            None => grads[j] = [0.0; NJ],
        }
    }
}

/// Hessian (over the nonlinear variables) of `Σ_j w_j output_j` with `num-dual`'s `Dual2Vec`
/// (the reference for the derivative pass's Hessian blocks).
#[cfg(test)]
fn hessian_pass_num_dual<const NH: usize>(
    lay: &Layout,
    c: &Ctx,
    xp: &[f64],
    w: &[f64; out::COUNT],
    h: &mut [[f64; NH]; NH],
) {
    let nl = &lay.nonlinear;
    let v: PointVars<Dual2SVec64<NH>> = lay.point_vars(xp, |x, l| match nl.iter().position(|&k| k == l) {
        Some(i) => Dual2SVec64::<NH>::from_re(x).derivative(i),
        None => Dual2SVec64::<NH>::from_re(x),
    });
    let o = point_outputs(c, &v);
    let mut acc = Dual2SVec64::<NH>::from_re(0.0);
    for j in 0..out::COUNT {
        if w[j] != 0.0 {
            acc += o[j] * w[j];
        }
    }
    match &acc.v2.0 {
        Some(m) => {
            for a in 0..NH {
                for b in 0..NH {
                    h[a][b] = m[(a, b)];
                }
            }
        }
        None => *h = [[0.0; NH]; NH],
    }
}

/// Position of `∂ output[out] / ∂ (derivative slot s)` of `point` in the flattened gradient cache.
fn grad_index(point: usize, out: usize, s: usize) -> usize {
    (point * out::COUNT + out) * NJ + s
}

/// One Jacobian entry fed by a term: `values[slot] += coef (T?) · cache[src]`, with `coef` the
/// term's coefficient (copied from the rows, see [`Structure::copy_coefs`]).
#[derive(Debug, Clone, Copy)]
struct JacTerm {
    slot: u32,
    src: u32,
    term: u32,
    coef: f64,
}

/// The sparsity structure and the plans that scatter per-point blocks into it.
#[derive(Debug, Clone)]
pub(crate) struct Structure {
    pub jac_positions: Vec<(usize, usize)>,
    /// `(slot, lin index)`.
    jac_lin: Vec<(usize, usize)>,
    /// `coef ∂out/∂z_l` for the terms without the `T` factor, from the flattened gradient cache
    /// (see [`grad_index`]).
    jac_grad: Vec<JacTerm>,
    /// The same for the terms with the `T` factor: `coef T ∂out/∂z_l`.
    jac_grad_t: Vec<JacTerm>,
    /// `coef out` in the `T` column, from the flattened value cache.
    jac_tcol: Vec<JacTerm>,
    pub hess_positions: Vec<(usize, usize)>,
    /// Per point: `(slot, k)` with `k` the packed index of nonlinear indices `a ≥ b`.
    hess_block: Vec<Vec<(usize, usize)>>,
    /// Outputs whose Hessian block can be nonzero.
    hess_outs: Vec<usize>,
    /// Per point: `(slot, derivative slot of z_l)` of the `(T, z_l)` cross terms.
    hess_tcross: Vec<Vec<(usize, usize)>>,
    /// Outputs that appear multiplied by `T`.
    tcross_outs: Vec<usize>,
    /// `(slot, a, b)` over `(E, d)` of the objective Hessian.
    hess_obj: Vec<(usize, usize, usize)>,
}

struct Slots {
    map: HashMap<(usize, usize), usize>,
    positions: Vec<(usize, usize)>,
}

impl Slots {
    fn new() -> Self {
        Self {
            map: HashMap::new(),
            positions: Vec::new(),
        }
    }
    fn slot(&mut self, row: usize, col: usize) -> usize {
        let n = self.positions.len();
        *self.map.entry((row, col)).or_insert_with(|| {
            self.positions.push((row, col));
            n
        })
    }
}

impl Structure {
    /// Copy the terms' coefficients into the Jacobian plans (after the rows were rebuilt).
    fn copy_coefs(&mut self, rows: &Rows) {
        for e in self
            .jac_grad
            .iter_mut()
            .chain(&mut self.jac_grad_t)
            .chain(&mut self.jac_tcol)
        {
            e.coef = rows.terms[e.term as usize].coef;
        }
    }

    pub fn new(lay: &Layout, rows: &Rows) -> Self {
        let mut rng = Lcg(0x5eed_1234_abcd_0042);
        // Which outputs depend on which variables, and the union Hessian pattern of a point.
        let mut out_pattern = vec![Vec::new(); out::COUNT];
        let nh = lay.nonlinear.len();
        let mut hess_nz = [false; NT];
        let mut hess_outs = Vec::new();
        for _ in 0..4 {
            let c = generic_ctx(lay.transcription.objective, &mut rng);
            let xp = random_point(lay, &mut rng);
            let mut vals = [0.0; out::COUNT];
            let mut grads = [[0.0; NJ]; out::COUNT];
            let mut hess = [[0.0; NT]; out::COUNT];
            derivative_pass(lay, &c, &xp, &mut vals, &mut grads, &mut hess);
            for j in 0..out::COUNT {
                for l in 0..lay.nvp {
                    if grads[j][lay.slot[l]] != 0.0 && !out_pattern[j].contains(&l) {
                        out_pattern[j].push(l);
                    }
                }
                for a in 0..nh {
                    for b in 0..=a {
                        if hess[j][hd::packed(a, b)] != 0.0 {
                            hess_nz[hd::packed(a, b)] = true;
                            if !hess_outs.contains(&j) {
                                hess_outs.push(j);
                            }
                        }
                    }
                }
            }
        }
        hess_outs.sort_unstable();
        debug_assert!(hess_outs.iter().all(|j| out::CURVED.contains(j)));
        for p in out_pattern.iter_mut() {
            p.sort_unstable();
        }

        // Jacobian.
        let mut js = Slots::new();
        let mut jac_lin = Vec::with_capacity(rows.lin.len());
        for (i, e) in rows.lin.iter().enumerate() {
            jac_lin.push((js.slot(e.row, e.var), i));
        }
        let (mut jac_grad, mut jac_grad_t) = (Vec::new(), Vec::new());
        let mut jac_tcol = Vec::new();
        for (i, t) in rows.terms.iter().enumerate() {
            let entry = |slot: usize, src: usize| JacTerm {
                slot: slot as u32,
                src: src as u32,
                term: i as u32,
                coef: t.coef,
            };
            for &l in &out_pattern[t.out] {
                let e = entry(
                    js.slot(t.row, lay.var(t.point, l)),
                    grad_index(t.point, t.out, lay.slot[l]),
                );
                if t.times_t {
                    jac_grad_t.push(e);
                } else {
                    jac_grad.push(e);
                }
            }
            if t.times_t {
                jac_tcol.push(entry(js.slot(t.row, lay.idx_t), t.point * out::COUNT + t.out));
            }
        }

        // Hessian (lower triangle).
        let mut hs = Slots::new();
        let lower = |a: usize, b: usize, hs: &mut Slots| hs.slot(a.max(b), a.min(b));
        let mut hess_block = vec![Vec::new(); lay.points];
        let mut hess_tcross = vec![Vec::new(); lay.points];
        let mut tcross_locals = vec![Vec::<usize>::new(); lay.points];
        let mut tcross_outs = Vec::new();
        for t in rows.terms.iter().filter(|t| t.times_t) {
            if !tcross_outs.contains(&t.out) {
                tcross_outs.push(t.out);
            }
            for &l in &out_pattern[t.out] {
                if !tcross_locals[t.point].contains(&l) {
                    tcross_locals[t.point].push(l);
                }
            }
        }
        for pt in 0..lay.points {
            for a in 0..nh {
                for b in 0..=a {
                    if hess_nz[hd::packed(a, b)] {
                        let (va, vb) = (lay.var(pt, lay.nonlinear[a]), lay.var(pt, lay.nonlinear[b]));
                        hess_block[pt].push((lower(va, vb, &mut hs), hd::packed(a, b)));
                    }
                }
            }
            tcross_locals[pt].sort_unstable();
            for &l in &tcross_locals[pt] {
                hess_tcross[pt].push((lower(lay.idx_t, lay.var(pt, l), &mut hs), lay.slot[l]));
            }
        }
        // Objective over (E, d): detect its pattern the same way.
        let mut hess_obj = Vec::new();
        {
            let c = generic_ctx(lay.transcription.objective, &mut rng);
            let e = Dual2SVec64::<2>::from_re(rng.next(0.5, 1.5)).derivative(0);
            let d = Dual2SVec64::<2>::from_re(rng.next(0.5, 1.5)).derivative(1);
            let f = objective_of(&c.params, lay.objective_scale(), e, d);
            let idx = [lay.idx_e, lay.idx_d];
            if let Some(m) = &f.v2.0 {
                for a in 0..2 {
                    for b in 0..=a {
                        if m[(a, b)] != 0.0 {
                            hess_obj.push((lower(idx[a], idx[b], &mut hs), a, b));
                        }
                    }
                }
            }
        }
        Self {
            jac_positions: js.positions,
            jac_lin,
            jac_grad,
            jac_grad_t,
            jac_tcol,
            hess_positions: hs.positions,
            hess_block,
            hess_outs,
            hess_tcross,
            tcross_outs,
            hess_obj,
        }
    }
}

/// The gait program for one shape (model and transcription); the gait (parameters and targets)
/// can be changed between solves without changing the structure.
#[derive(Debug, Clone)]
pub struct GaitProblem {
    pub(crate) lay: Layout,
    pub(crate) ctx: Ctx,
    pub(crate) rows: Rows,
    pub(crate) st: Structure,
    pub(crate) start: Vec<f64>,
    /// The Jacobian's constant part (the linear entries; zero elsewhere), the starting values
    /// of every Jacobian evaluation.
    jac_base: Vec<f64>,
    // Caches keyed on the point they were computed at.
    val_x: Vec<f64>,
    val_ok: bool,
    vals: Vec<[f64; out::COUNT]>,
    jac_x: Vec<f64>,
    /// Outputs at `jac_x` (kept apart from `vals`, which the line search overwrites at trial
    /// points while the Jacobian at the iterate stays valid).
    jac_vals: Vec<[f64; out::COUNT]>,
    jac_ok: bool,
    grads: Vec<[[f64; NJ]; out::COUNT]>,
    /// Packed Hessian blocks of every output of every point (from the derivative pass).
    hess: Vec<[[f64; NT]; out::COUNT]>,
    mu: Vec<[f64; out::COUNT]>,
    nu: Vec<[f64; out::COUNT]>,
}

impl GaitProblem {
    /// The program for `model` under `transcription`, set to the gait `params`, `targets`.
    /// Inputs must have been validated.
    pub(crate) fn new_unchecked(
        model: Model,
        transcription: &Transcription,
        params: &ModelParams,
        targets: &GaitTargets,
    ) -> Self {
        let lay = Layout::new(model, transcription);
        let ctx = Ctx {
            params: *params,
            targets: *targets,
            objective: transcription.objective,
            epsilon: transcription.smoothing_epsilon,
        };
        let mut rows = Rows::default();
        build_rows(&lay, &ctx, &mut rows);
        let st = Structure::new(&lay, &rows);
        let pts = lay.points;
        let n = lay.n;
        let mut me = Self {
            lay,
            ctx,
            rows,
            st,
            start: vec![0.0; n],
            jac_base: Vec::new(),
            val_x: vec![0.0; n],
            val_ok: false,
            vals: vec![[0.0; out::COUNT]; pts],
            jac_x: vec![0.0; n],
            jac_vals: vec![[0.0; out::COUNT]; pts],
            jac_ok: false,
            grads: vec![[[0.0; NJ]; out::COUNT]; pts],
            hess: vec![[[0.0; NT]; out::COUNT]; pts],
            mu: vec![[0.0; out::COUNT]; pts],
            nu: vec![[0.0; out::COUNT]; pts],
        };
        me.start = crate::guess::initial_point(&me.lay, &me.ctx);
        me.set_jac_base();
        me
    }

    /// Switch to another gait of the same shape (same structure, new values).
    pub(crate) fn set_gait(&mut self, params: &ModelParams, targets: &GaitTargets) {
        self.ctx.params = *params;
        self.ctx.targets = *targets;
        build_rows(&self.lay, &self.ctx, &mut self.rows);
        self.st.copy_coefs(&self.rows);
        self.set_jac_base();
        self.start = crate::guess::initial_point(&self.lay, &self.ctx);
        self.val_ok = false;
        self.jac_ok = false;
    }

    /// The Jacobian's linear entries, from the rows.
    fn set_jac_base(&mut self) {
        self.jac_base.clear();
        self.jac_base.resize(self.st.jac_positions.len(), 0.0);
        for &(slot, i) in &self.st.jac_lin {
            self.jac_base[slot] += self.rows.lin[i].coef;
        }
    }

    fn point_slice<'a>(&self, x: &'a [f64], p: usize) -> &'a [f64] {
        &x[p * self.lay.nvp..(p + 1) * self.lay.nvp]
    }

    /// Point outputs at `x` (cached).
    fn ensure_values(&mut self, x: &[f64]) -> EvalResult {
        if self.val_ok && self.val_x == x {
            return Ok(());
        }
        if self.jac_ok && self.jac_x == x {
            // The derivative pass already has the values.
            self.vals.copy_from_slice(&self.jac_vals);
            self.val_x.copy_from_slice(x);
            self.val_ok = true;
            return Ok(());
        }
        for p in 0..self.lay.points {
            let xp = self.point_slice(x, p);
            let v: PointVars<f64> = self.lay.point_vars(xp, |x, _| x);
            let o = point_outputs(&self.ctx, &v);
            if o.iter().any(|v| !v.is_finite()) {
                self.val_ok = false;
                return Err(EvalError::new("a point's model outputs are not finite"));
            }
            self.vals[p] = o;
        }
        self.val_x.copy_from_slice(x);
        self.val_ok = true;
        Ok(())
    }

    /// Point outputs and gradients at `x` (cached).
    fn ensure_jacobian(&mut self, x: &[f64]) -> EvalResult {
        if self.jac_ok && self.jac_x == x {
            return Ok(());
        }
        for p in 0..self.lay.points {
            let xp = &x[p * self.lay.nvp..(p + 1) * self.lay.nvp];
            let (vals, grads, hess) = (&mut self.jac_vals[p], &mut self.grads[p], &mut self.hess[p]);
            derivative_pass(&self.lay, &self.ctx, xp, vals, grads, hess);
            // `v · 0` is NaN exactly for a non-finite `v`; one sum checks all without branches.
            let nan = vals
                .iter()
                .chain(grads.as_flattened())
                .fold(0.0, |acc, v| acc + v * 0.0);
            if nan.is_nan() {
                self.jac_ok = false;
                self.val_ok = false;
                return Err(EvalError::new("a point's derivatives are not finite"));
            }
        }
        self.jac_x.copy_from_slice(x);
        self.jac_ok = true;
        self.vals.copy_from_slice(&self.jac_vals);
        self.val_x.copy_from_slice(x);
        self.val_ok = true;
        Ok(())
    }

    /// Constraint values from the cached outputs.
    fn fill_constraints(&self, x: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        let t = x[self.lay.idx_t];
        for e in &self.rows.lin {
            g[e.row] += e.coef * x[e.var];
        }
        for e in &self.rows.terms {
            let v = self.vals[e.point][e.out] * e.coef;
            g[e.row] += if e.times_t { v * t } else { v };
        }
    }

    /// Largest violation of any bound (variables and constraints) at `x`.
    pub(crate) fn max_violation(&mut self, x: &[f64]) -> f64 {
        let (n, m) = (self.num_variables(), self.num_constraints());
        let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
        self.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
        let mut g = vec![0.0; m];
        if self.constraints(x, &mut g).is_err() {
            return f64::INFINITY;
        }
        let mut worst = 0.0f64;
        for i in 0..n {
            worst = worst.max(xl[i] - x[i]).max(x[i] - xu[i]);
        }
        for i in 0..m {
            worst = worst.max(gl[i] - g[i]).max(g[i] - gu[i]);
        }
        worst
    }

    /// Indices of the ankle-torque variables (empty for the ASLIP).
    pub fn torque_variables(&self) -> Vec<usize> {
        match self.lay.tau {
            Some(t) => (0..self.lay.points).map(|p| self.lay.var(p, t)).collect(),
            None => Vec::new(),
        }
    }

    /// Cost of transport `E / (m g d)` of a point `x` of this program.
    pub fn cost_of_transport(&self, x: &[f64]) -> f64 {
        let p = &self.ctx.params;
        x[self.lay.idx_e] / (p.mass * p.gravity * x[self.lay.idx_d])
    }

    /// The outputs of every point at `x` (for reports).
    pub(crate) fn outputs_at(&mut self, x: &[f64]) -> Option<Vec<[f64; out::COUNT]>> {
        self.ensure_values(x).ok()?;
        Some(self.vals.clone())
    }
}

impl Problem for GaitProblem {
    fn num_variables(&self) -> usize {
        self.lay.n
    }

    fn num_constraints(&self) -> usize {
        self.rows.lower.len()
    }

    fn bounds(&self, x_lower: &mut [f64], x_upper: &mut [f64], g_lower: &mut [f64], g_upper: &mut [f64]) {
        variable_bounds(&self.lay, &self.ctx, x_lower, x_upper);
        g_lower.copy_from_slice(&self.rows.lower);
        g_upper.copy_from_slice(&self.rows.upper);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.start);
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.st.jac_positions.clone()
    }

    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.st.hess_positions.clone()
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        let (e, d) = (x[self.lay.idx_e], x[self.lay.idx_d]);
        if d <= 0.0 || !e.is_finite() || !d.is_finite() {
            return Err(EvalError::new(
                "the distance is not positive or the energy is not finite",
            ));
        }
        Ok(objective_of(&self.ctx.params, self.lay.objective_scale(), e, d))
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        let (e, d) = (x[self.lay.idx_e], x[self.lay.idx_d]);
        if d <= 0.0 || !e.is_finite() || !d.is_finite() {
            return Err(EvalError::new(
                "the distance is not positive or the energy is not finite",
            ));
        }
        let ed = DualSVec64::<2>::from_re(e).derivative(0);
        let dd = DualSVec64::<2>::from_re(d).derivative(1);
        let f = objective_of(&self.ctx.params, self.lay.objective_scale(), ed, dd);
        grad.fill(0.0);
        if let Some(g) = &f.eps.0 {
            grad[self.lay.idx_e] = g[0];
            grad[self.lay.idx_d] = g[1];
        }
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.ensure_values(x)?;
        self.fill_constraints(x, g);
        Ok(())
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        self.ensure_jacobian(x)?;
        values.copy_from_slice(&self.jac_base);
        let t = x[self.lay.idx_t];
        let grads = self.grads.as_flattened().as_flattened();
        for e in &self.st.jac_grad {
            values[e.slot as usize] += e.coef * grads[e.src as usize];
        }
        for e in &self.st.jac_grad_t {
            values[e.slot as usize] += e.coef * t * grads[e.src as usize];
        }
        let vals = self.jac_vals.as_flattened();
        for e in &self.st.jac_tcol {
            values[e.slot as usize] += e.coef * vals[e.src as usize];
        }
        Ok(())
    }

    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        self.ensure_jacobian(x)?;
        values.fill(0.0);
        let t = x[self.lay.idx_t];
        for (mu, nu) in self.mu.iter_mut().zip(self.nu.iter_mut()) {
            *mu = [0.0; out::COUNT];
            *nu = [0.0; out::COUNT];
        }
        for e in &self.rows.terms {
            let w = lambda[e.row] * e.coef;
            if e.times_t {
                self.mu[e.point][e.out] += w * t;
                self.nu[e.point][e.out] += w;
            } else {
                self.mu[e.point][e.out] += w;
            }
        }
        // Only the triangle of the nonlinear variables can be nonzero.
        let nt = hd::packed(self.lay.nonlinear.len(), 0);
        for p in 0..self.lay.points {
            let (mu, hess) = (&self.mu[p], &self.hess[p]);
            let mut h = [0.0; NT];
            for &j in &self.st.hess_outs {
                if mu[j] != 0.0 {
                    for (hk, bk) in h[..nt].iter_mut().zip(&hess[j][..nt]) {
                        *hk += mu[j] * bk;
                    }
                }
            }
            for &(slot, k) in &self.st.hess_block[p] {
                values[slot] += h[k];
            }
            // The (T, z) cross terms: the ν-weighted gradient of the T-multiplied outputs.
            let (nu, grads) = (&self.nu[p], &self.grads[p]);
            let mut gt = [0.0; NJ];
            for &j in &self.st.tcross_outs {
                for (gs, gj) in gt.iter_mut().zip(&grads[j]) {
                    *gs += nu[j] * gj;
                }
            }
            for &(slot, s) in &self.st.hess_tcross[p] {
                values[slot] += gt[s];
            }
        }
        if obj_factor != 0.0 {
            let (e, d) = (x[self.lay.idx_e], x[self.lay.idx_d]);
            let ed = Dual2SVec64::<2>::from_re(e).derivative(0);
            let dd = Dual2SVec64::<2>::from_re(d).derivative(1);
            let f = objective_of(&self.ctx.params, self.lay.objective_scale(), ed, dd);
            if let Some(m) = &f.v2.0 {
                for &(slot, a, b) in &self.st.hess_obj {
                    values[slot] += obj_factor * m[(a, b)];
                }
            }
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(EvalError::new("a Hessian value is not finite"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn specs() -> Vec<(Model, Transcription)> {
        let mut v = Vec::new();
        for model in [Model::Aaslip, Model::Aslip] {
            for method in [Method::Trapezoid, Method::HermiteSimpson] {
                for objective in [Objective::Slack, Objective::Smooth] {
                    // A large ε makes the smoothing's curvature visible to finite differences.
                    v.push((
                        model,
                        Transcription {
                            knots: 5,
                            method,
                            objective,
                            smoothing_epsilon: 0.05,
                        },
                    ));
                }
            }
        }
        v
    }

    /// A point near the guess, perturbed so that no derivative vanishes by symmetry.
    fn test_point(p: &GaitProblem, seed: u64) -> Vec<f64> {
        let mut x = vec![0.0; p.num_variables()];
        p.initial_point(&mut x);
        let mut rng = Lcg(seed);
        for (i, v) in x.iter_mut().enumerate() {
            *v += rng.next(-0.05, 0.05);
            if Some(i % p.lay.nvp) == p.lay.tau && i < p.lay.idx_t {
                *v = rng.next(-0.02, 0.02);
            }
        }
        x
    }

    fn dense(n: usize, m: usize, pos: &[(usize, usize)], vals: &[f64]) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; n]; m];
        for (&(r, c), v) in pos.iter().zip(vals) {
            d[r][c] += v;
        }
        d
    }

    fn close(a: f64, b: f64, what: &str) {
        let tol = 1e-6 * (1.0 + a.abs().max(b.abs()));
        assert!((a - b).abs() <= tol, "{what}: exact {a} vs finite difference {b}");
    }

    #[test]
    fn derivatives_match_central_differences() {
        let params = ModelParams::default();
        let targets = GaitTargets {
            apex_height: 1.05,
            apex_velocity: 1.1,
            alpha: 0.4,
        };
        for (model, tr) in specs() {
            let mut p = GaitProblem::new_unchecked(model, &tr, &params, &targets);
            let (n, m) = (p.num_variables(), p.num_constraints());
            let x = test_point(&p, 7);
            let jpos = p.jacobian_structure();
            let hpos = p.hessian_structure();
            assert!(hpos.iter().all(|&(r, c)| r >= c && r < n));
            assert!(jpos.iter().all(|&(r, c)| r < m && c < n));
            let mut rng = Lcg(99);
            let lambda: Vec<f64> = (0..m).map(|_| rng.next(-1.0, 1.0)).collect();
            let sigma = 0.7;
            let h = 1e-6;

            let mut grad = vec![0.0; n];
            p.gradient(&x, &mut grad).unwrap();
            let mut jv = vec![0.0; jpos.len()];
            p.jacobian_values(&x, &mut jv).unwrap();
            let jac = dense(n, m, &jpos, &jv);
            let mut hv = vec![0.0; hpos.len()];
            p.hessian_values(&x, sigma, &lambda, &mut hv).unwrap();
            let hess = dense(n, n, &hpos, &hv);

            // ∇ₓL = σ∇f + Jᵀλ, for the Hessian check.
            let lag_grad = |p: &mut GaitProblem, x: &[f64]| {
                let mut g = vec![0.0; n];
                p.gradient(x, &mut g).unwrap();
                let mut v = vec![0.0; jpos.len()];
                p.jacobian_values(x, &mut v).unwrap();
                let mut out: Vec<f64> = g.iter().map(|gi| sigma * gi).collect();
                for (&(r, c), val) in jpos.iter().zip(&v) {
                    out[c] += lambda[r] * val;
                }
                out
            };
            for j in 0..n {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[j] += h;
                xm[j] -= h;
                let fd = (p.objective(&xp).unwrap() - p.objective(&xm).unwrap()) / (2.0 * h);
                close(grad[j], fd, &format!("{model:?} {tr:?} gradient {j}"));
                let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
                p.constraints(&xp, &mut gp).unwrap();
                p.constraints(&xm, &mut gm).unwrap();
                for i in 0..m {
                    let fd = (gp[i] - gm[i]) / (2.0 * h);
                    close(
                        jac[i][j],
                        fd,
                        &format!("{model:?} {tr:?} jacobian ({i}, {j}) {:?}", p.rows.keys[i]),
                    );
                }
                let (lp, lm) = (lag_grad(&mut p, &xp), lag_grad(&mut p, &xm));
                for i in j..n {
                    let fd = (lp[i] - lm[i]) / (2.0 * h);
                    close(hess[i][j], fd, &format!("{model:?} {tr:?} hessian ({i}, {j})"));
                }
            }
        }
    }

    /// The derivative pass against `num-dual`, entry by entry: values and gradients against a
    /// first-order pass, the multiplier-weighted sum of the Hessian blocks against a second-order
    /// pass, on random points of both models and both objectives.
    #[test]
    fn derivative_pass_equals_num_dual() {
        let mut rng = Lcg(3);
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "{what}: {a} vs num-dual {b}"
            )
        };
        for model in [Model::Aaslip, Model::Aslip] {
            for objective in [Objective::Slack, Objective::Smooth] {
                let lay = Layout::new(
                    model,
                    &Transcription {
                        objective,
                        ..Transcription::default()
                    },
                );
                let nh = lay.nonlinear.len();
                for _ in 0..20 {
                    let c = generic_ctx(objective, &mut rng);
                    let xp = random_point(&lay, &mut rng);
                    let (mut vals, mut grads, mut hess) = (
                        [0.0; out::COUNT],
                        [[0.0; NJ]; out::COUNT],
                        [[0.0; NT]; out::COUNT],
                    );
                    derivative_pass(&lay, &c, &xp, &mut vals, &mut grads, &mut hess);
                    let (mut rv, mut rg) = ([0.0; out::COUNT], [[0.0; NJ]; out::COUNT]);
                    jacobian_pass_num_dual(&lay, &c, &xp, &mut rv, &mut rg);
                    for j in 0..out::COUNT {
                        close(vals[j], rv[j], &format!("{model:?} {objective:?} value {j}"));
                        for l in 0..NJ {
                            let g = if l < lay.nvp { grads[j][lay.slot[l]] } else { 0.0 };
                            close(g, rg[j][l], &format!("{model:?} {objective:?} d{j}/d{l}"));
                        }
                    }
                    let mut w = [0.0; out::COUNT];
                    for wj in w.iter_mut() {
                        *wj = rng.next(-2.0, 2.0);
                    }
                    let mut b = [[0.0; 7]; 7];
                    hessian_pass_num_dual::<7>(&lay, &c, &xp, &w, &mut b);
                    for i in 0..7 {
                        for k in 0..=i {
                            let a: f64 = if i < nh {
                                (0..out::COUNT).map(|j| w[j] * hess[j][hd::packed(i, k)]).sum()
                            } else {
                                0.0
                            };
                            close(a, b[i][k], &format!("{model:?} {objective:?} hessian ({i},{k})"));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn point_dynamics_are_the_physics_dynamics() {
        let c = Ctx {
            params: ModelParams::default(),
            targets: GaitTargets::default(),
            objective: Objective::Slack,
            epsilon: 1e-6,
        };
        let s = State {
            x: -0.2,
            y: 0.9,
            vx: 1.0,
            vy: -0.3,
            r0: 0.95,
            r0_dot: 0.1,
        };
        let v = PointVars {
            state: s,
            u: 0.3,
            tau: -0.01,
            s_leg: 0.0,
            s_ankle: 0.0,
        };
        let o = point_outputs(&c, &v);
        assert_eq!(&o[..6], &physics::dynamics(&c.params, &s, 0.3, -0.01));
    }

    #[test]
    fn structure_does_not_depend_on_the_gait() {
        let tr = Transcription::default();
        let a = GaitProblem::new_unchecked(
            Model::Aaslip,
            &tr,
            &ModelParams::default(),
            &GaitTargets::default(),
        );
        let params = ModelParams {
            damping: 0.0,
            r_leg: 0.0,
            ..ModelParams::default()
        };
        let targets = GaitTargets {
            apex_height: 0.7,
            apex_velocity: 1.5,
            alpha: 0.0,
        };
        let mut b = a.clone();
        b.set_gait(&params, &targets);
        let c = GaitProblem::new_unchecked(Model::Aaslip, &tr, &params, &targets);
        assert_eq!(a.jacobian_structure(), c.jacobian_structure());
        assert_eq!(a.hessian_structure(), c.hessian_structure());
        assert_eq!(b.rows.keys, c.rows.keys);
    }

    #[test]
    fn aslip_is_smaller() {
        let tr = Transcription::default();
        let a = GaitProblem::new_unchecked(
            Model::Aaslip,
            &tr,
            &ModelParams::default(),
            &GaitTargets::default(),
        );
        let s = GaitProblem::new_unchecked(
            Model::Aslip,
            &tr,
            &ModelParams::default(),
            &GaitTargets::default(),
        );
        assert_eq!(a.num_variables() - s.num_variables(), 2 * 30);
        assert!(s.num_constraints() < a.num_constraints());
    }
}
