//! The cold-start guesses: a small family of stances in time, built from the gait targets (the
//! program samples one onto its mesh, see `start.rs`).
//!
//! A SLIP-like stance symmetric about mid-stance. The body moves at the apex speed `v`; its
//! height follows `y(t) = y_td + ẏ_td sin(ωt)/ω − D sin²(ωt)` with `ω = π/T`, so `ẏ` goes from
//! `ẏ_td` to `−ẏ_td` and the body dips by `D` more than a plain arc. The leg-spring set point
//! starts at the leg length (`r0 = r`, unloaded spring) and extends with a constant small
//! acceleration chosen so that the leg force vanishes at liftoff; the leg force is then that of
//! the model, and the dip `D` is chosen so that its vertical impulse returns the body's vertical
//! momentum. The members of the family ([`Guess`]) differ in where the stance touches down: the
//! standard guess at the apex (grounded running) when a leg of `0.97 l0` reaches the ground from
//! there, and below it otherwise; the grounded guess at the apex; the aerial guess below the
//! standard one. The stance time is the spring's half period `π sqrt(m/k)` unless that needs too
//! large a force or too short a leg (or, for the grounded guess, a leg longer than it may be).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::params::limits;
use crate::physics::{self, State};
use crate::{GaitTargets, ModelParams};

/// A member of the family of cold-start guesses. Which family a *solution* is in is computed
/// from the solution ([`crate::SolvedGait::family`]), never from the guess that found it: a
/// grounded guess may well converge to an aerial gait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Guess {
    /// The default of [`crate::GaitSolver::solve`]: touchdown at the apex where a leg of
    /// `0.97 l0` reaches the ground from there (no flight), below the apex otherwise (a flight
    /// phase).
    Standard,
    /// Grounded running: touchdown at the apex itself (no flight), the stance time shortened,
    /// if need be, until a leg of at most `0.999 l0` reaches from the apex. Where no stance does
    /// (an apex at `0.999 l0` or higher), or none does within the force and leg-length margins
    /// every guess keeps, touchdown as high as that leg reaches, the shortest flight.
    Grounded,
    /// Aerial running: touchdown `0.03 l0` below the standard guess's, so always with a flight
    /// phase (apex to touchdown `sqrt(0.06 l0 / g)` or longer).
    Aerial,
}

impl Guess {
    /// Every member, in the order the utility tries them.
    pub const ALL: [Guess; 3] = [Guess::Standard, Guess::Grounded, Guess::Aerial];

    /// The word used in outputs (`"standard"`, `"grounded"`, `"aerial"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Guess::Standard => "standard",
            Guess::Grounded => "grounded",
            Guess::Aerial => "aerial",
        }
    }

    /// The members of [`Guess::ALL`] whose guessed stances for this gait differ from every
    /// earlier member's, in order: where the standard guess already touches down at the apex,
    /// the grounded guess is the same stance and would only repeat its solve.
    pub fn distinct(params: &ModelParams, targets: &GaitTargets) -> Vec<Guess> {
        let mut seen: Vec<Stance> = Vec::new();
        let mut out = Vec::new();
        for g in Guess::ALL {
            let s = stance_of(params, targets, g);
            if !seen.contains(&s) {
                seen.push(s);
                out.push(g);
            }
        }
        out
    }
}

impl std::fmt::Display for Guess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Guess {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Guess::ALL
            .into_iter()
            .find(|g| g.as_str() == s)
            .ok_or_else(|| format!("unknown guess '{s}' (allowed: standard, grounded, aerial)"))
    }
}

/// Leg length at touchdown, as a fraction of `l0` (standard and aerial guesses).
const TOUCHDOWN_LEG: f64 = 0.97;
/// Longest leg at touchdown of the grounded guess, as a fraction of `l0` (the bound is `l0`).
const GROUNDED_LEG: f64 = 0.999;
/// How far below the standard guess's touchdown the aerial guess's is, as a fraction of `l0`.
const AERIAL_DROP: f64 = 0.03;
/// Largest horizontal foot offset at touchdown, as a fraction of `l0`.
const MAX_REACH: f64 = 0.9;
/// Peak force the guess aims to stay under, as a fraction of the bound.
const FORCE_MARGIN: f64 = 0.8;
/// Shortest leg the guess aims to stay above, as a fraction of `l0`.
const SHORTEST_LEG: f64 = 0.55;
/// Samples of the impulse quadrature.
const SAMPLES: usize = 64;

/// The guessed stance of a given duration, a trajectory in time from touchdown (`s = 0`) to
/// liftoff (`s = t`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Stance {
    /// Stance time.
    pub t: f64,
    /// Touchdown position relative to the foot.
    pub x_td: f64,
    /// Touchdown height.
    pub y_td: f64,
    /// Touchdown vertical velocity.
    pub vy_td: f64,
    /// Horizontal speed at touchdown and liftoff.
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

/// Where a guessed stance touches down: as high as a leg of `leg l0` reaches, at most at the
/// apex, then `drop l0` lower.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Touchdown {
    leg: f64,
    drop: f64,
}

impl Touchdown {
    fn of(guess: Guess) -> Self {
        match guess {
            Guess::Standard => Self {
                leg: TOUCHDOWN_LEG,
                drop: 0.0,
            },
            Guess::Grounded => Self {
                leg: GROUNDED_LEG,
                drop: 0.0,
            },
            Guess::Aerial => Self {
                leg: TOUCHDOWN_LEG,
                drop: AERIAL_DROP,
            },
        }
    }
}

impl Stance {
    fn new(p: &ModelParams, targets: &GaitTargets, td: Touchdown, trig: &Trig) -> Self {
        let t = trig.t;
        // The leg slows the body before mid-stance and speeds it up after: fit that once.
        let plain = Self::with_decel(p, targets, td, trig, 0.0);
        let w = PI / t;
        let mut first_half = 0.0;
        for i in 0..SAMPLES {
            let s = (i as f64 + 0.5) / SAMPLES as f64 * 0.5 * t;
            let st = plain.state_with(s, trig.at(2 * i + 1));
            let l = physics::leg(&st);
            first_half += physics::leg_force(p, &st, &l) * st.x * l.inv_r / p.mass;
        }
        first_half *= 0.5 * t / SAMPLES as f64;
        let decel = (-w * first_half).clamp(0.0, 0.8 * targets.apex_velocity * w);
        Self::with_decel(p, targets, td, trig, decel)
    }

    fn with_decel(p: &ModelParams, targets: &GaitTargets, td: Touchdown, trig: &Trig, decel: f64) -> Self {
        let t = trig.t;
        let (h, v, g) = (targets.apex_height, targets.apex_velocity, p.gravity);
        let l0 = p.leg_length;
        let w = PI / t;
        let x_td = -((v - decel / (2.0 * w)) * 0.5 * t).min(MAX_REACH * l0);
        let reach = ((td.leg * l0).powi(2) - x_td * x_td).max(0.0).sqrt();
        let y_td = h.min(reach) - td.drop * l0;
        let vy_td = -(2.0 * g * (h - y_td)).max(0.0).sqrt();
        let r_td = (x_td * x_td + y_td * y_td).sqrt();
        let mut stance = Self {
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
        let s_lo = stance.state_kin_with(t, trig.at(4 * SAMPLES));
        let r_dot_lo = (s_lo.0 * s_lo.2 + s_lo.1 * s_lo.3) / r_td;
        stance.b = p.damping * r_dot_lo / (p.stiffness * t * t + 2.0 * p.damping * t);
        // Dip so that ∫ F y/r dt = m (g T − 2 ẏ_td); the impulse grows with the dip.
        let need = p.mass * (g * t - 2.0 * vy_td);
        let plain = -vy_td * t / PI;
        let (lo, hi) = (-0.9 * plain, (y_td - plain - SHORTEST_LEG * l0).max(-0.9 * plain));
        // Only the height and its rate depend on the dip: the rest once for the whole search.
        let samples = stance.impulse_samples(trig);
        stance.dip = root_in(lo, hi, |dip| stance.impulse_at(p, &samples, dip) - need);
        stance
    }

    fn omega(&self) -> f64 {
        PI / self.t
    }

    /// `(x, y, ẋ, ẏ, ÿ)` at time `s` given `trig_at(ω, s)`.
    #[inline]
    fn state_kin_with(&self, s: f64, [sn, cs, sn2, cs2]: [f64; 4]) -> (f64, f64, f64, f64, f64) {
        let w = self.omega();
        let y = self.y_td + self.vy_td / w * sn - self.dip * sn * sn;
        let vy = self.vy_td * cs - self.dip * w * sn2;
        let ay = -self.vy_td * w * sn - 2.0 * self.dip * w * w * cs2;
        let q = self.decel / (2.0 * w);
        let x = self.x_td + self.v * s + q * (sn2 / (2.0 * w) - s);
        let vx = self.v + q * (cs2 - 1.0);
        (x, y, vx, vy, ay)
    }

    /// Time of sample `i` of the impulse quadrature.
    fn impulse_sample(&self, i: usize) -> f64 {
        (i as f64 + 0.5) / SAMPLES as f64 * self.t
    }

    /// The parts of every sample of the impulse quadrature that do not depend on the dip.
    fn impulse_samples(&self, trig: &Trig) -> [ImpulseSample; SAMPLES] {
        let w = self.omega();
        std::array::from_fn(|i| {
            let s = self.impulse_sample(i);
            let [sn, cs, sn2, _] = trig.at(2 * (2 * i + 1));
            // `state_with` at dip zero, term by term.
            let st = self.state_with(s, trig.at(2 * (2 * i + 1)));
            ImpulseSample {
                sn,
                sn2,
                y_rest: self.y_td + self.vy_td / w * sn,
                vy_rest: self.vy_td * cs,
                xx: st.x * st.x,
                xvx: st.x * st.vx,
                r0: st.r0,
                r0_dot: st.r0_dot,
            }
        })
    }

    /// The guessed state and leg acceleration at time `s`.
    pub fn at(&self, s: f64) -> (State<f64>, f64) {
        (self.state_with(s, trig_at(self.omega(), s)), 2.0 * self.b)
    }

    /// The guessed state at time `s` given `trig_at(ω, s)`.
    #[inline]
    fn state_with(&self, s: f64, trig: [f64; 4]) -> State<f64> {
        let (x, y, vx, vy, _) = self.state_kin_with(s, trig);
        State {
            x,
            y,
            vx,
            vy,
            r0: self.r_td + self.b * s * s,
            r0_dot: 2.0 * self.b * s,
        }
    }

    /// The guessed leg force at time `s`.
    #[cfg(test)]
    fn force(&self, p: &ModelParams, s: f64) -> f64 {
        let (st, _) = self.at(s);
        physics::leg_force(p, &st, &physics::leg(&st))
    }

    /// `∫ F y/r dt` by the midpoint rule at dip `dip`, given `self.impulse_samples(..)`: the
    /// operations of `state_with`, `physics::leg` and `physics::leg_force` in their order, with
    /// the dip-free parts taken from the samples.
    fn impulse_at(&self, p: &ModelParams, samples: &[ImpulseSample; SAMPLES], dip: f64) -> f64 {
        let dip_w = dip * self.omega();
        let mut total = 0.0;
        for q in samples {
            let y = q.y_rest - dip * q.sn * q.sn;
            let vy = q.vy_rest - dip_w * q.sn2;
            let r = (q.xx + y * y).sqrt();
            let inv_r = 1.0 / r;
            let r_dot = (q.xvx + y * vy) * inv_r;
            let force = (q.r0 - r) * p.stiffness + (q.r0_dot - r_dot) * p.damping;
            total += force * y * inv_r;
        }
        total * self.t / SAMPLES as f64
    }

    /// The largest leg force at the samples `i t / SAMPLES`, `i = 0..=SAMPLES`.
    fn peak_force(&self, p: &ModelParams, trig: &Trig) -> f64 {
        (0..=SAMPLES)
            .map(|i| {
                let st = self.state_with(i as f64 / SAMPLES as f64 * self.t, trig.at(4 * i));
                physics::leg_force(p, &st, &physics::leg(&st))
            })
            .fold(f64::MIN, f64::max)
    }

    fn shortest_leg(&self, trig: &Trig) -> f64 {
        (0..=SAMPLES)
            .map(|i| {
                let (x, y, ..) = self.state_kin_with(i as f64 / SAMPLES as f64 * self.t, trig.at(4 * i));
                (x * x + y * y).sqrt()
            })
            .fold(f64::MAX, f64::min)
    }

    fn acceptable(&self, p: &ModelParams, trig: &Trig) -> bool {
        self.peak_force(p, trig) <= FORCE_MARGIN * limits::F_MAX * p.mass * p.gravity
            && self.shortest_leg(trig) >= SHORTEST_LEG * p.leg_length
            && 2.0 * self.b.abs() <= 0.9 * limits::U_MAX * p.gravity
    }
}

/// The dip-free parts of one sample of the impulse quadrature.
#[derive(Debug, Clone, Copy)]
struct ImpulseSample {
    /// `sin(ωs)`, `sin(2ωs)`.
    sn: f64,
    sn2: f64,
    /// The height and its rate at dip zero.
    y_rest: f64,
    vy_rest: f64,
    /// `x²` and `x ẋ`.
    xx: f64,
    xvx: f64,
    r0: f64,
    r0_dot: f64,
}

/// Grid of the sampled angles: `ω s` at `s = k t / GRID`, for `k = 0..=2 GRID` (the samples
/// of the quadratures and the peak searches are at multiples of `t / GRID`, their double
/// angles at most at `2 ω t`).
const GRID: usize = 4 * SAMPLES;

/// The sines and cosines of the angles every sample of the stances of one duration `t` uses,
/// each once: the first-half samples at odd `k`, the impulse samples at `k ≡ 2 (mod 4)`, the
/// peak samples at multiples of 4, each also at `2k`. Entry `k` is `(sin, cos)` of
/// `ω · (k / GRID · t)`; since `2ω · s = ω · 2s` in floating point (doubling is exact), that is
/// bit for bit what [`trig_at`] gives for a sample at `s = (k / GRID) t` and its double angle.
struct Trig {
    t: f64,
    sc: [[f64; 2]; 2 * GRID + 1],
}

impl Trig {
    fn new(t: f64) -> Self {
        let w = PI / t;
        let mut sc = [[0.0; 2]; 2 * GRID + 1];
        for (k, e) in sc.iter_mut().enumerate() {
            let needed = if k <= GRID / 2 {
                true
            } else if k <= GRID {
                k % 2 == 0
            } else {
                k % 4 == 0
            };
            if needed {
                let a = w * (k as f64 / GRID as f64 * t);
                *e = [a.sin(), a.cos()];
            }
        }
        Self { t, sc }
    }

    /// `trig_at(ω, k t / GRID)` for the angles the table holds with their doubles: `k ≤ GRID / 2`,
    /// or `k ≤ GRID` even.
    #[inline]
    fn at(&self, k: usize) -> [f64; 4] {
        // Only these angles and their doubles are in the table (see `new`).
        debug_assert!(
            k <= GRID / 2 || (k <= GRID && k.is_multiple_of(2)),
            "angle {k} is not in the table"
        );
        let ([sn, cs], [sn2, cs2]) = (self.sc[k], self.sc[2 * k]);
        [sn, cs, sn2, cs2]
    }
}

/// `sin(ωs), cos(ωs), sin(2ωs), cos(2ωs)`.
#[inline]
fn trig_at(w: f64, s: f64) -> [f64; 4] {
    [
        (w * s).sin(),
        (w * s).cos(),
        (2.0 * w * s).sin(),
        (2.0 * w * s).cos(),
    ]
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

/// The guessed stance of member `guess` of the family for the gait `targets` of the model `p`.
pub(crate) fn stance_of(p: &ModelParams, targets: &GaitTargets, guess: Guess) -> Stance {
    let td = Touchdown::of(guess);
    let time_unit = (p.leg_length / p.gravity).sqrt();
    let (t_min, t_max) = (limits::T_MIN * time_unit * 4.0, limits::T_MAX * time_unit / 2.0);
    let natural = (PI * (p.mass / p.stiffness).sqrt()).clamp(t_min, t_max);
    let longest = (2.0 * MAX_REACH * p.leg_length / targets.apex_velocity).clamp(natural, t_max);
    if guess == Guess::Grounded {
        if let Some(s) = grounded(p, targets, td, natural, t_min) {
            return s;
        }
    }
    let shortest = (0.5 * natural).max(t_min);
    let ok = |s: &Stance, trig: &Trig| s.acceptable(p, trig);
    search(p, targets, td, natural, shortest, longest, ok)
        .unwrap_or_else(|| least_force(p, targets, td, natural, shortest, longest))
}

/// The grounded stance (touchdown at the apex) of duration `natural` if that is acceptable,
/// else of the longest duration in `[t_min, natural]` at which the leg still reaches from the
/// apex (the longer the stance, the farther the foot), or else the acceptable grounded one of
/// the durations searched below that closest to it; `None` if no duration gives one.
fn grounded(
    p: &ModelParams,
    targets: &GaitTargets,
    td: Touchdown,
    natural: f64,
    t_min: f64,
) -> Option<Stance> {
    let at_apex = |s: &Stance| s.y_td == targets.apex_height;
    let ok = |s: &Stance, trig: &Trig| at_apex(s) && s.acceptable(p, trig);
    let of = |t: f64| Stance::new(p, targets, td, &Trig::new(t));
    let trig = Trig::new(natural);
    let nominal = Stance::new(p, targets, td, &trig);
    if ok(&nominal, &trig) {
        return Some(nominal);
    }
    let (mut lo, mut hi) = (t_min, natural);
    if at_apex(&nominal) {
        lo = natural;
    } else if !at_apex(&of(lo)) {
        return None;
    }
    // Bisection for the longest stance touching down at the apex, within 1e-6 of it.
    while hi - lo > 1e-6 * natural {
        let mid = 0.5 * (lo + hi);
        if at_apex(&of(mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    search(p, targets, td, lo, t_min, lo, ok)
}

/// Steps of the stance-time search.
const STEPS: usize = 24;

/// The stance of duration `natural` if `ok`, else the `ok` one of the durations searched in
/// `[shortest, longest]` closest to `natural` (of equally close ones, the shorter).
fn search(
    p: &ModelParams,
    targets: &GaitTargets,
    td: Touchdown,
    natural: f64,
    shortest: f64,
    longest: f64,
    ok: impl Fn(&Stance, &Trig) -> bool,
) -> Option<Stance> {
    let trig = Trig::new(natural);
    let nominal = Stance::new(p, targets, td, &trig);
    if ok(&nominal, &trig) {
        return Some(nominal);
    }
    // Closest first (a stable sort: ties in grid order), so the first `ok` one is the answer
    // and the farther durations need no stance.
    let mut grid: [f64; STEPS + 1] =
        std::array::from_fn(|i| shortest + (longest - shortest) * i as f64 / STEPS as f64);
    grid.sort_by(|a, b| (a - natural).abs().total_cmp(&(b - natural).abs()));
    grid.into_iter().find_map(|t| {
        let trig = Trig::new(t);
        let candidate = Stance::new(p, targets, td, &trig);
        ok(&candidate, &trig).then_some(candidate)
    })
}

/// Of the stance of duration `natural` and those searched in `[shortest, longest]`, the one
/// needing the least peak force.
fn least_force(
    p: &ModelParams,
    targets: &GaitTargets,
    td: Touchdown,
    natural: f64,
    shortest: f64,
    longest: f64,
) -> Stance {
    let trig = Trig::new(natural);
    let mut best = Stance::new(p, targets, td, &trig);
    let mut best_force = best.peak_force(p, &trig);
    for i in 0..=STEPS {
        let t = shortest + (longest - shortest) * i as f64 / STEPS as f64;
        let trig = Trig::new(t);
        let candidate = Stance::new(p, targets, td, &trig);
        let force = candidate.peak_force(p, &trig);
        if force < best_force {
            best = candidate;
            best_force = force;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touchdown_at_apex_when_the_leg_reaches() {
        let p = ModelParams::default();
        let targets = GaitTargets {
            apex_height: 0.7,
            apex_velocity: 1.0,
            alpha: 0.5,
        };
        let guess = stance_of(&p, &targets, Guess::Standard);
        assert_eq!(guess.y_td, 0.7);
        assert_eq!(guess.vy_td, 0.0);
        // Unloaded spring at touchdown: only the damper pushes as the leg shortens; no force at
        // liftoff.
        let r_dot = guess.x_td * guess.v / guess.r_td;
        assert!((guess.force(&p, 0.0) + p.damping * r_dot).abs() < 1e-12);
        assert!(guess.force(&p, guess.t).abs() < 1e-9);
        assert!(guess.force(&p, 0.5 * guess.t) > 1.0);
    }

    /// The angle table gives, bit for bit, `trig_at` at every sample the stance uses (the
    /// first-half, impulse and peak samples, computed as they are), for several durations.
    #[test]
    fn angle_table_is_trig_at_at_every_sample() {
        let bits = |a: [f64; 4]| a.map(f64::to_bits);
        for t in [0.3, 0.41, 0.5 + 1e-9, 0.77, 1.0, 1.234_567, 2.9] {
            let trig = Trig::new(t);
            let w = PI / t;
            let stance = Stance {
                t,
                x_td: 0.0,
                y_td: 0.0,
                vy_td: 0.0,
                v: 0.0,
                dip: 0.0,
                r_td: 0.0,
                b: 0.0,
                decel: 0.0,
            };
            for i in 0..SAMPLES {
                let first_half = (i as f64 + 0.5) / SAMPLES as f64 * 0.5 * t;
                assert_eq!(
                    bits(trig.at(2 * i + 1)),
                    bits(trig_at(w, first_half)),
                    "t {t} i {i}"
                );
                let impulse = stance.impulse_sample(i);
                assert_eq!(
                    bits(trig.at(2 * (2 * i + 1))),
                    bits(trig_at(w, impulse)),
                    "t {t} i {i}"
                );
            }
            for i in 0..=SAMPLES {
                let peak = i as f64 / SAMPLES as f64 * t;
                assert_eq!(bits(trig.at(4 * i)), bits(trig_at(w, peak)), "t {t} i {i}");
            }
        }
    }

    /// The impulse from the dip-free sample parts is, bit for bit, the midpoint rule over the
    /// full states and the model's leg force, at any dip, for the stances of several gaits.
    #[test]
    fn impulse_from_samples_is_the_full_quadrature() {
        let p = ModelParams::default();
        for (h, v) in [(0.7, 1.0), (1.1, 1.0), (0.95, 1.6), (1.2, 0.6)] {
            let targets = GaitTargets {
                apex_height: h,
                apex_velocity: v,
                alpha: 0.5,
            };
            let mut stance = stance_of(&p, &targets, Guess::Standard);
            let trig = Trig::new(stance.t);
            let samples = stance.impulse_samples(&trig);
            for dip in [0.0, -0.02, 0.013, stance.dip] {
                stance.dip = dip;
                let mut total = 0.0;
                for i in 0..SAMPLES {
                    let s = stance.impulse_sample(i);
                    let st = stance.state_with(s, trig_at(stance.omega(), s));
                    let l = physics::leg(&st);
                    total += physics::leg_force(&p, &st, &l) * st.y * l.inv_r;
                }
                let full = total * stance.t / SAMPLES as f64;
                let fast = stance.impulse_at(&p, &samples, dip);
                assert_eq!(fast.to_bits(), full.to_bits(), "h {h} v {v} dip {dip}");
            }
        }
    }

    /// The closest-first search finds the stance a scan of the whole grid keeping the closest
    /// acceptable one finds, on a grid of gaits some of whose natural stance is not acceptable.
    #[test]
    fn closest_first_search_is_the_full_scan() {
        let mut searched = 0;
        for h in [0.6, 0.8, 0.95, 1.1, 1.2] {
            for v in [0.4, 0.6, 1.0, 1.6, 2.2] {
                for (stiffness, damping) in [(20.0, 0.1), (20.0, 0.8), (8.0, 0.4), (40.0, 0.4)] {
                    let p = ModelParams {
                        stiffness,
                        damping,
                        ..ModelParams::default()
                    };
                    let targets = GaitTargets {
                        apex_height: h,
                        apex_velocity: v,
                        alpha: 0.5,
                    };
                    let td = Touchdown::of(Guess::Standard);
                    let natural = PI * (p.mass / p.stiffness).sqrt();
                    let (shortest, longest) = (0.5 * natural, 2.0 * natural);
                    let ok = |s: &Stance, trig: &Trig| s.acceptable(&p, trig);
                    let trig = Trig::new(natural);
                    if ok(&Stance::new(&p, &targets, td, &trig), &trig) {
                        continue;
                    }
                    searched += 1;
                    let mut best_ok: Option<Stance> = None;
                    for i in 0..=STEPS {
                        let t = shortest + (longest - shortest) * i as f64 / STEPS as f64;
                        let trig = Trig::new(t);
                        let c = Stance::new(&p, &targets, td, &trig);
                        if ok(&c, &trig)
                            && !matches!(best_ok, Some(b) if (b.t - natural).abs() <= (c.t - natural).abs())
                        {
                            best_ok = Some(c);
                        }
                    }
                    let found = search(&p, &targets, td, natural, shortest, longest, ok);
                    assert_eq!(found, best_ok, "h {h} v {v} k {stiffness} c {damping}");
                }
            }
        }
        assert!(searched >= 5, "only {searched} gaits needed the search");
    }

    #[test]
    fn aerial_running_touches_down_below_the_apex() {
        let targets = GaitTargets {
            apex_height: 1.1,
            apex_velocity: 1.0,
            alpha: 0.5,
        };
        let guess = stance_of(&ModelParams::default(), &targets, Guess::Standard);
        assert!(guess.y_td < 1.0 && guess.vy_td < 0.0);
        assert!((guess.vy_td * guess.vy_td - 2.0 * (1.1 - guess.y_td)).abs() < 1e-12);
    }
}
