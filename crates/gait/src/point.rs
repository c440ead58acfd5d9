//! The functions of one collocation point: every output of a point that the program uses (the
//! dynamics, the path-constraint functions, the cost integrand, …), written once over any
//! [`Scalar`], and the derivative pass that gives their values, gradients and Hessian blocks in
//! one second-order pass with the crate's lean forward-mode number ([`Hd`]). `num-dual` is the
//! reference the tests check that pass against.

#[cfg(test)]
use num_dual::{Dual2SVec64, DualSVec64};

use crate::hd::{self, Hd, NT};
use crate::layout::{local, Layout, NJ};
use crate::lcg::Lcg;
use crate::physics::{self, Scalar, State};
use crate::{GaitTargets, ModelParams, Objective};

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

impl<D: Scalar> PointVars<D> {
    /// A point's variables, with `make(value, local index)` building each present one.
    #[inline]
    pub(crate) fn of(lay: &Layout, xp: &[f64], make: impl Fn(f64, usize) -> D) -> Self {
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
            tau: get(lay.tau),
            s_leg: get(lay.s_leg),
            s_ankle: get(lay.s_ankle),
        }
    }
}

/// Generic values (no parameter zero) for detecting which derivatives can be nonzero.
pub(crate) fn generic_ctx(objective: Objective, rng: &mut Lcg) -> Ctx {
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

pub(crate) fn random_point(lay: &Layout, rng: &mut Lcg) -> [f64; NJ] {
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
pub(crate) fn derivative_pass(
    lay: &Layout,
    c: &Ctx,
    xp: &[f64],
    vals: &mut [f64; out::COUNT],
    grads: &mut [[f64; NJ]; out::COUNT],
    hess: &mut [[f64; NT]; out::COUNT],
) {
    match (lay.tau.is_some(), lay.s_leg.is_some()) {
        (false, false) => derivative_pass_of::<false, false, true, true>(c, xp, vals, grads, hess),
        (false, true) => derivative_pass_of::<false, true, true, true>(c, xp, vals, grads, hess),
        (true, false) => derivative_pass_of::<true, false, true, true>(c, xp, vals, grads, hess),
        (true, true) => derivative_pass_of::<true, true, true, true>(c, xp, vals, grads, hess),
    }
}

/// [`derivative_pass`] for the program's callbacks: every value, but the derivatives only of
/// the outputs the rows can use at a point of this layout at an end of the mesh (`end`) or
/// inside it ([`rows_use`]), and only their nonzero leading parts; the other derivatives are
/// left as they were (the callbacks never read them). The derivatives it does write are the
/// full pass's, bit for bit (the same operations; the rest is dead code to the compiler). So
/// the Jacobian's finiteness check sees only derivatives that enter it: a non-finite
/// derivative of an output no row uses there no longer fails an evaluation.
#[inline]
pub(crate) fn derivative_pass_used(
    lay: &Layout,
    c: &Ctx,
    xp: &[f64],
    end: bool,
    vals: &mut [f64; out::COUNT],
    grads: &mut [[f64; NJ]; out::COUNT],
    hess: &mut [[f64; NT]; out::COUNT],
) {
    match (lay.tau.is_some(), lay.s_leg.is_some(), end) {
        (false, false, false) => derivative_pass_of::<false, false, false, false>(c, xp, vals, grads, hess),
        (false, false, true) => derivative_pass_of::<false, false, false, true>(c, xp, vals, grads, hess),
        (false, true, false) => derivative_pass_of::<false, true, false, false>(c, xp, vals, grads, hess),
        (false, true, true) => derivative_pass_of::<false, true, false, true>(c, xp, vals, grads, hess),
        (true, false, false) => derivative_pass_of::<true, false, false, false>(c, xp, vals, grads, hess),
        (true, false, true) => derivative_pass_of::<true, false, false, true>(c, xp, vals, grads, hess),
        (true, true, false) => derivative_pass_of::<true, true, false, false>(c, xp, vals, grads, hess),
        (true, true, true) => derivative_pass_of::<true, true, false, true>(c, xp, vals, grads, hess),
    }
}

/// Whether the rows (`rows.rs`) can use output `j` at a point of the layout with (`ankle`) or
/// without the ankle, with (`slack`) or without slacks, at an end of the mesh (`end`) or
/// inside it: the centre-of-pressure margins only with the ankle, each slack's gap row only
/// with that slack, the apex and unloading rows only at the ends (a test checks it).
pub(crate) const fn rows_use(ankle: bool, slack: bool, end: bool, j: usize) -> bool {
    match j {
        out::COP_LO | out::COP_HI => ankle,
        out::GAP_LEG => slack,
        out::GAP_ANKLE => ankle && slack,
        out::APEX | out::UNLOAD => end,
        _ => true,
    }
}

/// Local index and derivative slot of the torque, the leg slack, the ankle slack and `u` in
/// the point layout with (`ANKLE`) or without the ankle, with (`SLACK`) or without slacks, as
/// [`Layout::new`] places them (a test checks it).
const fn fixed_places(ankle: bool, slack: bool) -> [(usize, usize); 4] {
    let u = local::U;
    match (ankle, slack) {
        (false, false) => [(NJ, NJ), (NJ, NJ), (NJ, NJ), (u, 6)],
        (false, true) => [(NJ, NJ), (7, 7), (NJ, NJ), (u, 6)],
        (true, false) => [(7, 6), (NJ, NJ), (NJ, NJ), (u, 7)],
        (true, true) => [(7, 6), (8, 8), (9, 9), (u, 7)],
    }
}

/// [`derivative_pass`] for one point layout, whose variables' derivative slots are then
/// constants: every width of the forward-mode numbers is known at compile time (and the
/// ASLIP's zero torque folds away), so the width dispatch of each operation disappears.
/// `ALL`: every derivative, as [`derivative_pass`]; else those [`derivative_pass_used`] writes
/// for a point at an end of the mesh (`END`) or inside it.
#[inline(always)]
fn derivative_pass_of<const ANKLE: bool, const SLACK: bool, const ALL: bool, const END: bool>(
    c: &Ctx,
    xp: &[f64],
    vals: &mut [f64; out::COUNT],
    grads: &mut [[f64; NJ]; out::COUNT],
    hess: &mut [[f64; NT]; out::COUNT],
) {
    let [tau, s_leg, s_ankle, u] = const { fixed_places(ANKLE, SLACK) };
    let var = |(l, slot): (usize, usize)| {
        if l < NJ {
            Hd::variable(xp[l], slot)
        } else {
            Hd::constant(0.0)
        }
    };
    let v = PointVars {
        state: State {
            x: var((local::X, 0)),
            y: var((local::Y, 1)),
            vx: var((local::VX, 2)),
            vy: var((local::VY, 3)),
            r0: var((local::R0, 4)),
            r0_dot: var((local::R0_DOT, 5)),
        },
        u: var(u),
        tau: var(tau),
        s_leg: var(s_leg),
        s_ankle: var(s_ankle),
    };
    let o = point_outputs(c, &v);
    // The variables and the nonlinear ones of the layout: the gradient and Hessian entries
    // beyond them are zero in every output.
    let nvp = const { 7 + ANKLE as usize + SLACK as usize + (ANKLE && SLACK) as usize };
    let nt = const { hd::packed(6 + ANKLE as usize, 0) };
    for j in 0..out::COUNT {
        vals[j] = o[j].re;
        if ALL {
            grads[j] = o[j].g;
        } else if rows_use(ANKLE, SLACK, END, j) {
            grads[j][..nvp].copy_from_slice(&o[j].g[..nvp]);
        }
    }
    for j in out::CURVED {
        if ALL {
            hess[j] = o[j].h;
        } else if rows_use(ANKLE, SLACK, END, j) && !(SLACK && j == out::RHO) {
            // (With slacks the cost integrand is their sum: its Hessian is zero, as left.)
            hess[j][..nt].copy_from_slice(&o[j].h[..nt]);
        }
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
    let v: PointVars<DualSVec64<NJ>> =
        PointVars::of(lay, xp, |x, l| DualSVec64::<NJ>::from_re(x).derivative(l));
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
    let v: PointVars<Dual2SVec64<NH>> =
        PointVars::of(lay, xp, |x, l| match nl.iter().position(|&k| k == l) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hd;
    use crate::Model;
    use crate::Transcription;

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

    /// The callbacks' pass writes, bit for bit, the full pass's derivatives of every output a
    /// row uses at the point ([`rows_use`] covers every row term of both models, both
    /// objectives, both methods, at the ends and inside), and every value; the Hessian it
    /// leaves (the slack program's cost integrand) is zero in the full pass.
    #[test]
    fn used_pass_is_the_full_pass_where_the_rows_read() {
        let mut rng = Lcg(23);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for model in [Model::Aaslip, Model::Aslip] {
            for objective in [Objective::Slack, Objective::Smooth] {
                for method in [crate::Method::Trapezoid, crate::Method::HermiteSimpson] {
                    let tr = Transcription {
                        objective,
                        method,
                        knots: 6,
                        ..Transcription::default()
                    };
                    let lay = Layout::new(model, &tr);
                    let c = generic_ctx(objective, &mut rng);
                    let mut rows = crate::rows::Rows::default();
                    crate::rows::build_rows(&lay, &c, &mut rows);
                    let last = lay.points - 1;
                    let (ankle, slack) = (lay.tau.is_some(), lay.s_leg.is_some());
                    for t in &rows.terms {
                        let end = t.point == 0 || t.point == last;
                        assert!(
                            rows_use(ankle, slack, end, t.out),
                            "{model:?} {objective:?} {t:?}"
                        );
                    }
                    for pt in [0, 1, last] {
                        let end = pt == 0 || pt == last;
                        let xp = random_point(&lay, &mut rng);
                        let (mut fv, mut fg, mut fh) = (
                            [0.0; out::COUNT],
                            [[0.0; NJ]; out::COUNT],
                            [[0.0; NT]; out::COUNT],
                        );
                        derivative_pass(&lay, &c, &xp, &mut fv, &mut fg, &mut fh);
                        let (mut uv, mut ug, mut uh) = (
                            [0.0; out::COUNT],
                            [[0.0; NJ]; out::COUNT],
                            [[0.0; NT]; out::COUNT],
                        );
                        derivative_pass_used(&lay, &c, &xp, end, &mut uv, &mut ug, &mut uh);
                        let what = format!("{model:?} {objective:?} {method:?} point {pt}");
                        assert_eq!(bits(&uv), bits(&fv), "{what} values");
                        let nt = hd::packed(lay.nonlinear.len(), 0);
                        for j in (0..out::COUNT).filter(|&j| rows_use(ankle, slack, end, j)) {
                            assert_eq!(bits(&ug[j][..lay.nvp]), bits(&fg[j][..lay.nvp]), "{what} d{j}");
                            assert!(fg[j][lay.nvp..].iter().all(|&g| g == 0.0), "{what} d{j}");
                            assert_eq!(bits(&uh[j][..nt]), bits(&fh[j][..nt]), "{what} hessian {j}");
                            assert!(fh[j][nt..].iter().all(|&h| h == 0.0), "{what} hessian {j}");
                        }
                    }
                }
            }
        }
    }

    /// The constant places of the derivative pass are the layouts' own.
    #[test]
    fn fixed_places_are_the_layouts() {
        for model in [Model::Aaslip, Model::Aslip] {
            for objective in [Objective::Slack, Objective::Smooth] {
                let tr = Transcription {
                    objective,
                    ..Transcription::default()
                };
                let lay = Layout::new(model, &tr);
                let places = fixed_places(lay.tau.is_some(), lay.s_leg.is_some());
                let expect = [lay.tau, lay.s_leg, lay.s_ankle, Some(local::U)]
                    .map(|l| l.map_or((NJ, NJ), |l| (l, lay.slot[l])));
                assert_eq!(places, expect, "{model:?} {objective:?}");
                for l in local::X..=local::R0_DOT {
                    assert_eq!(lay.slot[l], l);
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
}
