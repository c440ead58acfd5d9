//! The program's rows: what each constraint is made of (linear entries and weighted point
//! outputs), its bounds and its identity ([`RowKey`]), and the bounds on the variables. The
//! rows depend on the gait's values, their entries (positions) only on the layout.

use crate::collocation::DefectPart;
use crate::layout::{local, Layout};
use crate::params::limits;
use crate::point::{out, Ctx};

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
    /// Interval, state component and the kind of defect row.
    Defect(usize, usize, DefectPart),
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

    // Dynamics defects, per interval and state component.
    let collocation = lay.transcription.method.collocation();
    let intervals = (lay.transcription.knots - 1) as f64;
    for k in 0..lay.transcription.knots - 1 {
        let first = collocation.knot_point(k);
        for i in 0..6 {
            for d in collocation.defects() {
                let r = rows.push(RowKey::Defect(k, i, d.part), 0.0, 0.0);
                for &(o, coef) in d.states {
                    rows.lin(r, lay.var(first + o, i), coef);
                }
                for &(o, coef) in d.slopes {
                    rows.term(r, first + o, out::F0 + i, coef / intervals, true);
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
