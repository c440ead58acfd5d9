//! The collocation methods, one type each: where a mesh's points lie, the quadrature weights of
//! the cost, the dynamics defects of an interval and the controls between points. Everything
//! that differs between the trapezoid and Hermite–Simpson is here; [`crate::Method`] picks one
//! (`Method::collocation`, below: the only place that chooses behaviour by method).

use crate::{Method, Transcription};

impl Method {
    /// The method's weights, defects and control interpolant.
    pub(crate) fn collocation(self) -> &'static dyn Collocation {
        match self {
            Method::Trapezoid => &Trapezoid,
            Method::HermiteSimpson => &HermiteSimpson,
        }
    }
}

impl Transcription {
    /// Number of collocation points (knots, plus midpoints for Hermite–Simpson).
    pub fn points(&self) -> usize {
        self.method.collocation().points(self.knots)
    }
}

/// One collocation method on a uniform mesh of `knots` knots (`knots − 1` intervals).
pub(crate) trait Collocation: Sync {
    /// Collocation points of the mesh (knots, plus any interior points of the intervals).
    fn points(&self, knots: usize) -> usize;

    /// The point of knot `k` (also the first point of interval `k`).
    fn knot_point(&self, k: usize) -> usize;

    /// Quadrature weight `ω_p` of point `p`, the last point being `last`: `∫ ρ dt ≈ T Σ ω_p ρ_p`.
    fn cost_weight(&self, p: usize, last: usize, intervals: f64) -> f64;

    /// The defect rows of one interval, per state component.
    fn defects(&self) -> &'static [Defect];

    /// The controls of interval `k` as the method interpolates them, from `ctrl(point)`.
    fn interpolant(&self, k: usize, ctrl: &dyn Fn(usize) -> (f64, f64)) -> Interpolant;
}

/// The controls `(u, τ)` of one interval as a function of the fraction of it, from the
/// controls of its points: evaluated many times by the simulation of the interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Interpolant {
    /// Linear between the interval's knots (trapezoid).
    Linear([(f64, f64); 2]),
    /// Quadratic through knot, midpoint, knot (Hermite–Simpson).
    Quadratic([(f64, f64); 3]),
}

impl Interpolant {
    /// The controls at fraction `frac ∈ [0, 1]` of the interval.
    #[inline]
    pub(crate) fn at(&self, frac: f64) -> (f64, f64) {
        match *self {
            Interpolant::Linear([a, b]) => (a.0 + (b.0 - a.0) * frac, a.1 + (b.1 - a.1) * frac),
            Interpolant::Quadratic([a, m, b]) => {
                let la = (2.0 * frac - 1.0) * (frac - 1.0);
                let lm = 4.0 * frac * (1.0 - frac);
                let lb = frac * (2.0 * frac - 1.0);
                (a.0 * la + m.0 * lm + b.0 * lb, a.1 * la + m.1 * lm + b.1 * lb)
            }
        }
    }
}

/// One defect row of an interval, for each state component `i`:
/// `Σ_states c X_i(point) + Σ_slopes c T f_i(point) / (N − 1) = 0`, with the points counted from
/// the interval's first ([`Collocation::knot_point`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Defect {
    /// What the row states.
    pub part: DefectPart,
    /// `(point offset, coefficient)` of the state terms, in row order.
    pub states: &'static [(usize, f64)],
    /// `(point offset, coefficient)` of the dynamics terms `T f_i / (N − 1)`, in row order.
    pub slopes: &'static [(usize, f64)],
}

/// The kind of a defect row, which decides how its multiplier maps between meshes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum DefectPart {
    /// The state's change over the interval (trapezoid, Simpson): its multiplier is a discrete
    /// costate, which grows with the number of intervals (the objective is scaled by them).
    Step,
    /// Hermite–Simpson's midpoint interpolation: its multiplier weighs an interval's length times
    /// a costate, which does not change with the mesh.
    Midpoint,
}

impl DefectPart {
    /// Whether the row's multiplier scales with the number of intervals.
    pub fn scales_with_mesh(self) -> bool {
        matches!(self, DefectPart::Step)
    }
}

/// Trapezoidal collocation: controls piecewise linear, cost by the trapezoid rule.
pub(crate) struct Trapezoid;

/// Hermite–Simpson collocation, separated form: midpoint states and controls are variables;
/// controls piecewise quadratic through knot, midpoint, knot; cost by Simpson's rule.
pub(crate) struct HermiteSimpson;

impl Collocation for Trapezoid {
    fn points(&self, knots: usize) -> usize {
        knots
    }

    fn knot_point(&self, k: usize) -> usize {
        k
    }

    fn cost_weight(&self, p: usize, last: usize, intervals: f64) -> f64 {
        if p == 0 || p == last {
            0.5 / intervals
        } else {
            1.0 / intervals
        }
    }

    fn defects(&self) -> &'static [Defect] {
        // X_b − X_a = h/2 (f_a + f_b).
        &[Defect {
            part: DefectPart::Step,
            states: &[(1, 1.0), (0, -1.0)],
            slopes: &[(0, -0.5), (1, -0.5)],
        }]
    }

    fn interpolant(&self, k: usize, ctrl: &dyn Fn(usize) -> (f64, f64)) -> Interpolant {
        Interpolant::Linear([ctrl(k), ctrl(k + 1)])
    }
}

impl Collocation for HermiteSimpson {
    fn points(&self, knots: usize) -> usize {
        2 * knots - 1
    }

    fn knot_point(&self, k: usize) -> usize {
        2 * k
    }

    fn cost_weight(&self, p: usize, last: usize, intervals: f64) -> f64 {
        if p % 2 == 1 {
            4.0 / 6.0 / intervals
        } else if p == 0 || p == last {
            1.0 / 6.0 / intervals
        } else {
            2.0 / 6.0 / intervals
        }
    }

    fn defects(&self) -> &'static [Defect] {
        &[
            // Midpoint interpolation: X_m = (X_a + X_b)/2 + h/8 (f_a − f_b).
            Defect {
                part: DefectPart::Midpoint,
                states: &[(1, 1.0), (0, -0.5), (2, -0.5)],
                slopes: &[(0, -0.125), (2, 0.125)],
            },
            // Simpson: X_b − X_a = h/6 (f_a + 4 f_m + f_b).
            Defect {
                part: DefectPart::Step,
                states: &[(2, 1.0), (0, -1.0)],
                slopes: &[(0, -1.0 / 6.0), (1, -4.0 / 6.0), (2, -1.0 / 6.0)],
            },
        ]
    }

    fn interpolant(&self, k: usize, ctrl: &dyn Fn(usize) -> (f64, f64)) -> Interpolant {
        Interpolant::Quadratic([ctrl(2 * k), ctrl(2 * k + 1), ctrl(2 * k + 2)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights integrate constants exactly, and every defect row's slopes sum to the
    /// interval's share of the stance time (it integrates a constant slope exactly).
    #[test]
    fn quadrature_and_defects_are_exact_for_constants() {
        let methods: [&dyn Collocation; 2] = [&Trapezoid, &HermiteSimpson];
        for c in methods {
            let knots = 7;
            let (points, intervals) = (c.points(knots), (knots - 1) as f64);
            let total: f64 = (0..points).map(|p| c.cost_weight(p, points - 1, intervals)).sum();
            assert!((total - 1.0).abs() < 1e-14);
            assert_eq!(c.knot_point(knots - 1), points - 1);
            for d in c.defects() {
                let x: f64 = d.states.iter().map(|&(o, w)| w * o as f64).sum();
                let f: f64 = d.slopes.iter().map(|&(_, w)| w).sum();
                // A state rising at unit slope: X(point o) = o / (points per interval).
                let per = (points - 1) as f64 / intervals;
                assert!((x / per + f).abs() < 1e-15, "{:?}", d.part);
            }
            let ctrl = |p: usize| (p as f64, 2.0 * p as f64);
            let (u, tau) = c.interpolant(2, &ctrl).at(0.5);
            let mid = c.knot_point(2) as f64 + 0.5 * (points - 1) as f64 / intervals;
            assert!((u - mid).abs() < 1e-15 && (tau - 2.0 * mid).abs() < 1e-15);
        }
    }
}
