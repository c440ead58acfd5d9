//! The program's layout: which variables a collocation point has, where each variable of the
//! program lives, and the slices of one point.
//!
//! Variables, per collocation point `p` (knots, plus midpoints for Hermite–Simpson):
//! `x, y, ẋ, ẏ, r0, ṙ0, u = r̈0, [τ], [s_leg, [s_ankle]]` (τ and the ankle slack only for the
//! AASLIP, slacks only for the slack objective), then three globals: stance time `T`, energy `E`
//! and apex-to-apex distance `d`.

use crate::hd;
use crate::physics::State;
use crate::{Model, Objective, Transcription};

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
    /// (the Hessian block of [`hd::Hd`]), then the others.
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

    /// Index of local variable `l` of point `point`.
    #[inline]
    pub fn var(&self, point: usize, l: usize) -> usize {
        point * self.nvp + l
    }

    /// The variables of point `p` within the program's `x`.
    #[inline]
    pub fn point<'a>(&self, x: &'a [f64], p: usize) -> &'a [f64] {
        &x[p * self.nvp..(p + 1) * self.nvp]
    }

    /// The variables of point `p` within the program's `x`, to write.
    #[inline]
    pub fn point_mut<'a>(&self, x: &'a mut [f64], p: usize) -> &'a mut [f64] {
        &mut x[p * self.nvp..(p + 1) * self.nvp]
    }

    /// The state of point `p`.
    pub fn state(&self, x: &[f64], p: usize) -> State<f64> {
        let v = self.point(x, p);
        State::from_array([v[0], v[1], v[2], v[3], v[4], v[5]])
    }

    /// Set the state of point `p` to `st`.
    #[inline]
    pub fn set_state(&self, x: &mut [f64], p: usize, st: &State<f64>) {
        self.point_mut(x, p)[local::X..=local::R0_DOT].copy_from_slice(&st.to_array());
    }

    /// The controls `(u, τ)` of point `p` (`τ = 0` for the ASLIP).
    pub fn controls(&self, x: &[f64], p: usize) -> (f64, f64) {
        let v = self.point(x, p);
        (v[local::U], self.tau.map_or(0.0, |i| v[i]))
    }

    /// Collocation point of knot `k`.
    pub fn knot_point(&self, k: usize) -> usize {
        self.transcription.method.collocation().knot_point(k)
    }

    /// Time of point `p` as a fraction of the stance time.
    pub fn time_fraction(&self, p: usize) -> f64 {
        p as f64 / (self.points - 1) as f64
    }

    /// Quadrature weight `ω_p` of point `p`: `∫ ρ dt ≈ T Σ ω_p ρ_p`.
    pub fn cost_weight(&self, p: usize) -> f64 {
        let intervals = (self.transcription.knots - 1) as f64;
        self.transcription
            .method
            .collocation()
            .cost_weight(p, self.points - 1, intervals)
    }

    /// Scale of the objective: the cost of transport times the number of intervals, so that the
    /// cost's gradient with respect to each point's slack is O(1) (an unscaled CoT of ~0.05
    /// spread over ~30 points would let the barrier terms dominate early iterations).
    pub fn objective_scale(&self) -> f64 {
        (self.transcription.knots - 1) as f64
    }
}
