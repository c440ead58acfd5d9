//! Locating, not sampling: along each line of a sweep over apex height, the maximum of the ankle
//! utility `U(h)`, the apex heights where `U` crosses 1 % and 5 %, the jumps of `U` and where each
//! model's best gait family changes, each to [`TOLERANCE`] in apex height.
//!
//! Two layers:
//!
//! - [`locate`], a pure function over a closure `h ↦` [`Probe`] (the utility and both models'
//!   families at `h`). It brackets from the grid and then searches: golden section on `U` for the
//!   peak, the chord of `U` for the crossings and the vanishing flight time for a change between
//!   a grounded gait and one flying to or from the apex only (both guarded by bisection), plain
//!   bisection on a model's family for other family changes, and bisection keeping the half of
//!   larger `|ΔU|` for a jump within one family.
//! - [`refine`], the driver: each evaluation of `U(h)` is a full utility computation at `h`
//!   warm-started from the nearest known points on both sides (the stored grid points, the points
//!   already evaluated on this line) and, for honesty, also from the whole cold guess family of
//!   [`gait::UtilitySolver::compute`]; each model keeps its best polished optimum. Every evaluated
//!   point is stored with its full solutions ([`crate::refined`]), so refining again reuses them:
//!   a line's probes are a deterministic sequence, and a stored probe replaces its recomputation.
//!   Lines run in parallel, each line sequentially, so the result is the same for any `--jobs`.

use crate::grid::ParamName;
use crate::progress::Progress;
use crate::refined::{self, RefinedPoint};
use crate::search::{self, Poisoned, StartErrors, ThreadsError};
use crate::store::{Store, StoreError, SweepDef};
use crate::sweep::CancelFlag;
use crate::sweep::{describe_point, set_param};
use gait::{
    Family, GaitError, GaitSolver, GaitTargets, Model, ModelParams, SolvedGait, Transcription, UtilitySolver,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::sync::Mutex;

/// The stored refined lines of a sweep (also at [`crate::refined::refined_lines`]).
pub use crate::refined::refined_lines;

/// Precision of every located apex height: the final bracket of a search is at most this wide.
pub const TOLERANCE: f64 = 1e-4;

/// The utility levels (percent) whose crossings are located.
pub const LEVELS: [f64; 2] = [1.0, 5.0];

/// Smallest change of `U` (percentage points) across a final bracket that can count as a jump.
pub const JUMP_MIN: f64 = 0.05;

/// Name of the refinement method, stored with every refined point and line: a changed method
/// never reuses another's points. Version 1 re-solved every grid point with the cold family;
/// version 2 used the finer gait families of [`gait::Family`] (its family words and so its family
/// brackets differ from version 1's); version 3 also takes the grid points as the sweep stored
/// them and starts the points between them warm from their bracketing neighbours (the cold family
/// only where that does not settle a model), then the family and jump brackets, the
/// golden-section peak and bisected crossings; each model also from the other's best until
/// neither changes, polished to 1e-10 (or 1e-9). Since then the crossings and the changes to and
/// from a grounded gait aim their steps (`guided`) instead of bisecting: that changes which apex
/// heights are probed, not how a point is evaluated, so the name (and every stored point) stays.
pub const METHOD: &str = "refine-v3";

/// Searches of one line that end in no new probe stop after this many passes.
const MAX_PASSES: usize = 4;

/// Steps of one search before it gives up (a bisection from 1 to 1e-4 takes 14).
const MAX_STEPS: usize = 60;

/// `1 − 1/φ`: the golden-section fraction.
const GOLDEN: f64 = 0.381_966_011_250_105_2;

/// One evaluation of the line at an apex height: what the locator sees of it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// Apex height.
    pub h: f64,
    /// Ankle utility in percent (`None` unless both models converged).
    pub utility: Option<f64>,
    /// The ASLIP's best CoT (`None` if no start converged).
    pub cot_aslip: Option<f64>,
    /// The AASLIP's best CoT.
    pub cot_aaslip: Option<f64>,
    /// The family of the ASLIP's best optimum.
    pub aslip: Option<Family>,
    /// The family of the AASLIP's best optimum.
    pub aaslip: Option<Family>,
    /// The flight time of the ASLIP's best optimum ([`SolvedGait::flight_time`]; not used by
    /// the searches).
    pub flight_aslip: Option<f64>,
    /// The flight time of the AASLIP's best optimum.
    pub flight_aaslip: Option<f64>,
}

impl Probe {
    /// The flight time of `model`'s best optimum.
    pub fn flight(&self, model: Model) -> Option<f64> {
        match model {
            Model::Aslip => self.flight_aslip,
            Model::Aaslip => self.flight_aaslip,
        }
    }

    /// The family of `model`'s best optimum.
    pub fn family(&self, model: Model) -> Option<Family> {
        match model {
            Model::Aslip => self.aslip,
            Model::Aaslip => self.aaslip,
        }
    }

    /// The best CoT of `model`.
    pub fn cot(&self, model: Model) -> Option<f64> {
        match model {
            Model::Aslip => self.cot_aslip,
            Model::Aaslip => self.cot_aaslip,
        }
    }
}

/// The located maximum of `U` on a line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// Apex height of the largest `U` evaluated.
    pub h: f64,
    /// That utility, percent.
    pub utility: f64,
    /// The nearest evaluated apex heights on either side (`hi − lo ≤` [`TOLERANCE`] for an
    /// interior peak, unless an evaluation failed there); equal to `h` on a line's end.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// `false` if the largest `U` is at an end of the line (a monotone or flat line): then
    /// there is no interior maximum and `h` is that end.
    pub interior: bool,
    /// The ASLIP's family at the peak.
    pub aslip: Option<Family>,
    /// The AASLIP's family at the peak.
    pub aaslip: Option<Family>,
    /// The ASLIP's flight time at the peak.
    pub flight_aslip: Option<f64>,
    /// The AASLIP's flight time at the peak.
    pub flight_aaslip: Option<f64>,
}

/// Where `U` crosses a level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// The level, percent.
    pub level: f64,
    /// The middle of the final bracket.
    pub h: f64,
    /// The bracket: `U(lo)` and `U(hi)` lie on either side of the level.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// `U` at `lo`.
    pub utility_lo: f64,
    /// `U` at `hi`.
    pub utility_hi: f64,
    /// `true` if `U` rises through the level with apex height.
    pub rising: bool,
}

/// Where one model's best family changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FamilyChange {
    /// The model.
    pub model: Model,
    /// The bracket: the family at `lo` is `below`, at `hi` it is `above`.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// The family below the change.
    pub below: Family,
    /// The family above it.
    pub above: Family,
    /// `U` at `lo` (`None` if the other model did not converge there).
    pub utility_lo: Option<f64>,
    /// `U` at `hi`.
    pub utility_hi: Option<f64>,
}

/// Why `U` jumps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum JumpCause {
    /// A model's best family changes inside the bracket.
    FamilyChange {
        /// The model.
        model: Model,
        /// Its family below.
        below: Family,
        /// Its family above.
        above: Family,
    },
    /// Another local optimum of the same family takes over.
    SameFamily {
        /// The model whose CoT jumps more (relative).
        model: Model,
    },
}

/// A jump of `U`: across a bracket at most [`TOLERANCE`] wide, `U` changes by more than
/// [`JUMP_MIN`] and by more than half its total variation over the bracket four times as wide
/// (a smooth `U` changes about a quarter as much over a quarter of the width).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Jump {
    /// The bracket.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// `U` just below the jump.
    pub utility_lo: f64,
    /// `U` just above it.
    pub utility_hi: f64,
    /// The ASLIP's CoT below and above.
    pub cot_aslip: (Option<f64>, Option<f64>),
    /// The AASLIP's CoT below and above.
    pub cot_aaslip: (Option<f64>, Option<f64>),
    /// The cause.
    pub cause: JumpCause,
}

/// What [`locate`] finds on one line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Located {
    /// Every probe, by apex height.
    pub probes: Vec<Probe>,
    /// The maximum of `U` (`None` if no probe has a utility).
    pub peak: Option<Peak>,
    /// The crossings of [`LEVELS`], by level then apex height.
    pub crossings: Vec<Crossing>,
    /// The jumps, by apex height.
    pub jumps: Vec<Jump>,
    /// Each model's family changes, by apex height (ASLIP first at equal heights).
    pub family_changes: Vec<FamilyChange>,
}

/// The probes of a line, kept sorted by apex height, each height evaluated once.
struct Probes<'f, E> {
    list: Vec<Probe>,
    eval: &'f mut dyn FnMut(f64) -> Result<Probe, E>,
}

impl<E> Probes<'_, E> {
    fn at(&mut self, h: f64) -> Result<Probe, E> {
        match self.list.binary_search_by(|p| p.h.total_cmp(&h)) {
            Ok(i) => Ok(self.list[i]),
            Err(i) => {
                let mut p = (self.eval)(h)?;
                p.h = h;
                self.list.insert(i, p);
                Ok(p)
            }
        }
    }

    fn len(&self) -> usize {
        self.list.len()
    }

    /// Total variation of `U` over the probes in `[lo, hi]` (those with a utility).
    fn variation(&self, lo: f64, hi: f64) -> f64 {
        let u: Vec<f64> = self
            .list
            .iter()
            .filter(|p| p.h >= lo && p.h <= hi)
            .filter_map(|p| p.utility)
            .collect();
        u.windows(2).map(|w| (w[1] - w[0]).abs()).sum()
    }
}

/// The first model whose family differs between `a` and `b` (both known).
fn family_differs(a: &Probe, b: &Probe) -> Option<Model> {
    [Model::Aslip, Model::Aaslip]
        .into_iter()
        .find(|&m| matches!((a.family(m), b.family(m)), (Some(x), Some(y)) if x != y))
}

/// `|ΔU|` between two probes (infinite if either has none, so such a half is kept).
fn du(a: &Probe, b: &Probe) -> f64 {
    match (a.utility, b.utility) {
        (Some(x), Some(y)) => (y - x).abs(),
        _ => f64::INFINITY,
    }
}

/// Locates the peak, crossings, jumps and family changes of `U` on a line sampled at `grid`
/// (apex heights, any order), evaluating `eval` at the grid and wherever the searches need it
/// (each apex height at most once, in a deterministic order). A failed evaluation is a probe
/// without utility; the searches stop at it (their bracket then stays wider than
/// [`TOLERANCE`]). An `Err` from `eval` ends the search.
pub fn locate<E>(grid: &[f64], eval: &mut dyn FnMut(f64) -> Result<Probe, E>) -> Result<Located, E> {
    let mut heights: Vec<f64> = grid.to_vec();
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    let mut probes = Probes {
        list: Vec::new(),
        eval,
    };
    for &h in &heights {
        probes.at(h)?;
    }
    let grid_probes = probes.list.clone();
    // Final brackets of the searches (family, jump, crossing), each with the bracket two
    // halvings wider: where a jump may be.
    let mut brackets: Vec<Bracket> = Vec::new();
    for pass in 0..MAX_PASSES {
        let before = probes.len();
        // Family changes between any two neighbouring probes.
        let mut i = 0;
        while i + 1 < probes.list.len() {
            let (a, b) = (probes.list[i], probes.list[i + 1]);
            if b.h - a.h > TOLERANCE {
                if let Some(model) = family_differs(&a, &b) {
                    let found = bisect_family(&mut probes, a, b, model)?;
                    brackets.push(found);
                }
            }
            i += 1;
        }
        // Jumps within one family, where the grid shows a step much steeper than a neighbour.
        if pass == 0 {
            for (a, b) in jump_candidates(&grid_probes) {
                let found = bisect_jump(&mut probes, a, b)?;
                brackets.push(found);
            }
        }
        golden_peak(&mut probes)?;
        for level in LEVELS {
            let mut i = 0;
            while i + 1 < probes.list.len() {
                let (a, b) = (probes.list[i], probes.list[i + 1]);
                if let (Some(ua), Some(ub)) = (a.utility, b.utility) {
                    if (ua < level) != (ub < level) && b.h - a.h > TOLERANCE {
                        brackets.push(bisect_level(&mut probes, a, b, level)?);
                    }
                }
                i += 1;
            }
        }
        if probes.len() == before {
            break;
        }
    }
    Ok(summarize(&probes, &brackets))
}

/// A final bracket `[lo, hi]` of a search and the bracket two halvings before it (or the first).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bracket {
    lo: f64,
    hi: f64,
    wide: (f64, f64),
}

/// Halves `[a, b]` until it is at most [`TOLERANCE`] wide, keeping the lower half where
/// `keep_lower(a, mid, b)` says so (`None`: stop).
fn bisect<E>(
    probes: &mut Probes<'_, E>,
    mut a: Probe,
    mut b: Probe,
    keep_lower: &dyn Fn(&Probe, &Probe, &Probe) -> Option<bool>,
) -> Result<Bracket, E> {
    let mut history = vec![(a.h, b.h)];
    for _ in 0..MAX_STEPS {
        if b.h - a.h <= TOLERANCE {
            break;
        }
        let mid = 0.5 * (a.h + b.h);
        if mid <= a.h || mid >= b.h {
            break;
        }
        let m = probes.at(mid)?;
        match keep_lower(&a, &m, &b) {
            Some(true) => b = m,
            Some(false) => a = m,
            None => break,
        }
        history.push((a.h, b.h));
    }
    Ok(Bracket {
        lo: a.h,
        hi: b.h,
        wide: history[history.len().saturating_sub(3)],
    })
}

/// Brackets the change of `model`'s family between `a` and `b`. Where one side is grounded and
/// the other flies to or from the apex only (`liftoff-at-apex`, `touchdown-at-apex`), the flight
/// time shrinks to zero at the change: the steps aim where the line through the two nearest
/// probes of the flying side reaches zero flight ([`guided`]); other changes (an `aerial` gait
/// takes over, a jump) are bisected.
fn bisect_family<E>(probes: &mut Probes<'_, E>, a: Probe, b: Probe, model: Model) -> Result<Bracket, E> {
    let keep = move |a: &Probe, m: &Probe, _: &Probe| m.family(model).map(|f| Some(f) != a.family(model));
    let guess = move |list: &[Probe], a: &Probe, b: &Probe| zero_flight(list, a, b, model);
    guided(probes, a, b, &keep, &guess)
}

/// Where `model`'s flight time reaches zero between `a` and `b`, extrapolated linearly from the
/// flying end and the next probe beyond it of the same family (`None` unless one end is
/// grounded and the other flies to or from the apex only, or if the line leaves `(a, b)`).
fn zero_flight(list: &[Probe], a: &Probe, b: &Probe, model: Model) -> Option<f64> {
    let flies = |p: &Probe| {
        matches!(
            p.family(model),
            Some(Family::LiftoffAtApex | Family::TouchdownAtApex)
        )
    };
    let (end, upward) = match (a.family(model), b.family(model)) {
        (Some(Family::Grounded), _) if flies(b) => (b, true),
        (_, Some(Family::Grounded)) if flies(a) => (a, false),
        _ => return None,
    };
    let beyond = if upward {
        list.iter().find(|p| p.h > end.h)
    } else {
        list.iter().rev().find(|p| p.h < end.h)
    }
    .filter(|p| p.family(model) == end.family(model))?;
    let (f1, f2) = (end.flight(model)?, beyond.flight(model)?);
    if f1 <= 0.0 {
        // The flight vanishes at the end itself: the change is just beside it.
        return Some(end.h);
    }
    if f2 == f1 {
        return None;
    }
    let x = end.h - f1 * (end.h - beyond.h) / (f1 - f2);
    (x >= a.h && x <= b.h).then_some(x)
}

/// Brackets a jump of `U` between `a` and `b`: the half with the larger `|ΔU|` is kept.
fn bisect_jump<E>(probes: &mut Probes<'_, E>, a: Probe, b: Probe) -> Result<Bracket, E> {
    let keep = |a: &Probe, m: &Probe, b: &Probe| m.utility.map(|_| du(a, m) >= du(m, b));
    bisect(probes, a, b, &keep)
}

/// Brackets the crossing of `level` between `a` and `b`: the steps aim where the chord through
/// the bracket's ends crosses the level ([`guided`]).
fn bisect_level<E>(probes: &mut Probes<'_, E>, a: Probe, b: Probe, level: f64) -> Result<Bracket, E> {
    let keep = move |a: &Probe, m: &Probe, _: &Probe| match (a.utility, m.utility) {
        (Some(ua), Some(um)) => Some((ua < level) != (um < level)),
        _ => None,
    };
    let chord = move |_: &[Probe], a: &Probe, b: &Probe| {
        let (ua, ub) = (a.utility?, b.utility?);
        // (`ua` and `ub` lie on either side of the level, so they differ.)
        Some(a.h + (level - ua) / (ub - ua) * (b.h - a.h))
    };
    guided(probes, a, b, &keep, &chord)
}

/// Where a search estimates the change between the bracket's ends `a` and `b` lies, from every
/// probe so far (`None`: no estimate).
type Estimate<'g> = dyn Fn(&[Probe], &Probe, &Probe) -> Option<f64> + 'g;

/// Shrinks `[a, b]` to at most [`TOLERANCE`] like [`bisect`] (`keep_lower` as there), but each
/// step probes at `guess`'s estimate of where the change lies, moved `0.45 ×` [`TOLERANCE`] on
/// towards the end that did not move last (twice that if it did not move the time before
/// either, and so on), so that a good estimate is soon bracketed from both sides: three to five
/// probes from a grid bracket of 0.01 where bisection takes seven. It
/// bisects where `guess` has none, and where two steps did not halve the bracket (a kink or a
/// jump inside), so it never takes much more than twice bisection's probes.
///
/// The bracket four times as wide as the final one (around it, inside `[a, b]`) is where a jump
/// would be judged ([`jump_at`]), as a bisection's bracket two halvings before; its ends are
/// probed only if `U` changes across the final bracket by more than [`JUMP_MIN`], the least
/// step a jump can have.
fn guided<E>(
    probes: &mut Probes<'_, E>,
    mut a: Probe,
    mut b: Probe,
    keep_lower: &dyn Fn(&Probe, &Probe, &Probe) -> Option<bool>,
    guess: &Estimate<'_>,
) -> Result<Bracket, E> {
    let mut history = vec![(a.h, b.h)];
    // Which end the last probe replaced (`Some(true)`: the lower), and how many times in a row.
    let mut moved_lo: Option<bool> = None;
    let mut streak = 0;
    let mut guessed = false;
    for _ in 0..MAX_STEPS {
        let w = b.h - a.h;
        if w <= TOLERANCE {
            break;
        }
        let (lo2, hi2) = history[history.len().saturating_sub(3)];
        let slow = history.len() >= 3 && w > 0.5 * (hi2 - lo2);
        let mid = 0.5 * (a.h + b.h);
        let x = match guess(&probes.list, &a, &b).filter(|x| x.is_finite() && !slow) {
            Some(g) => {
                guessed = true;
                // Doubled each time the same end moves again (an estimate biased to one side,
                // as a chord of a convex `U` is).
                let step = 0.45 * TOLERANCE * f64::from(1u32 << streak.min(10));
                let nudge = match moved_lo {
                    Some(true) => step,
                    Some(false) => -step,
                    None => 0.0,
                };
                let margin = 0.25 * TOLERANCE.min(w);
                (g + nudge).clamp(a.h + margin, b.h - margin)
            }
            None => mid,
        };
        if !(x > a.h && x < b.h) {
            break;
        }
        let m = probes.at(x)?;
        let lower = match keep_lower(&a, &m, &b) {
            Some(true) => {
                b = m;
                false
            }
            Some(false) => {
                a = m;
                true
            }
            None => break,
        };
        streak = if moved_lo == Some(lower) { streak + 1 } else { 0 };
        moved_lo = Some(lower);
        history.push((a.h, b.h));
    }
    // A search that only bisected ends as `bisect` does, its bracket two halvings before as wide.
    if !guessed {
        return Ok(Bracket {
            lo: a.h,
            hi: b.h,
            wide: history[history.len().saturating_sub(3)],
        });
    }
    let (w, mid) = (b.h - a.h, 0.5 * (a.h + b.h));
    let (first_lo, first_hi) = history[0];
    let wide = ((mid - 2.0 * w).max(first_lo), (mid + 2.0 * w).min(first_hi));
    if w <= TOLERANCE && du(&a, &b) > JUMP_MIN {
        for h in [wide.0, wide.1] {
            probes.at(h)?;
        }
    }
    Ok(Bracket {
        lo: a.h,
        hi: b.h,
        wide,
    })
}

/// Grid intervals where `U` steps by more than [`JUMP_MIN`], at least three times as steeply as
/// on one of its neighbouring intervals, with no family change (those are bracketed anyway).
fn jump_candidates(grid: &[Probe]) -> Vec<(Probe, Probe)> {
    let slope = |i: usize| -> Option<f64> {
        let (a, b) = (grid.get(i)?, grid.get(i + 1)?);
        Some((b.utility? - a.utility?).abs() / (b.h - a.h))
    };
    let mut out = Vec::new();
    for i in 0..grid.len().saturating_sub(1) {
        let (a, b) = (grid[i], grid[i + 1]);
        let Some(s) = slope(i) else { continue };
        if du(&a, &b) <= JUMP_MIN || family_differs(&a, &b).is_some() {
            continue;
        }
        let around: Vec<f64> = [i.checked_sub(1).and_then(slope), slope(i + 1)]
            .into_iter()
            .flatten()
            .collect();
        if around.iter().any(|&t| s > 3.0 * t) {
            out.push((a, b));
        }
    }
    out
}

/// The probe of largest `U` (the first of equal ones) and its index.
fn best(list: &[Probe]) -> Option<(usize, Probe)> {
    let mut top: Option<(usize, Probe)> = None;
    for (i, p) in list.iter().enumerate() {
        if let Some(u) = p.utility {
            if top.is_none_or(|(_, t)| t.utility.is_some_and(|tu| u > tu)) {
                top = Some((i, *p));
            }
        }
    }
    top
}

/// Golden-section search for the maximum of `U` between the neighbours of the largest probe,
/// until they are at most [`TOLERANCE`] apart (nothing at a line's end).
fn golden_peak<E>(probes: &mut Probes<'_, E>) -> Result<(), E> {
    let Some((i, _)) = best(&probes.list) else {
        return Ok(());
    };
    if i == 0 || i + 1 == probes.list.len() {
        return Ok(());
    }
    let (mut a, mut b, mut c) = (probes.list[i - 1], probes.list[i], probes.list[i + 1]);
    let u = |p: &Probe| p.utility.unwrap_or(f64::NEG_INFINITY);
    for _ in 0..MAX_STEPS {
        if c.h - a.h <= TOLERANCE {
            break;
        }
        // Probe the larger side, a golden fraction into it from the middle point.
        let x = if b.h - a.h > c.h - b.h {
            b.h - GOLDEN * (b.h - a.h)
        } else {
            b.h + GOLDEN * (c.h - b.h)
        };
        if x <= a.h || x >= c.h || x == b.h {
            break;
        }
        let p = probes.at(x)?;
        if p.utility.is_none() {
            break;
        }
        match (x < b.h, u(&p) > u(&b)) {
            (true, true) => (c, b) = (b, p),
            (true, false) => a = p,
            (false, true) => (a, b) = (b, p),
            (false, false) => c = p,
        }
    }
    Ok(())
}

/// The findings, read off the final probes (and the brackets the searches ended in).
fn summarize<E>(probes: &Probes<'_, E>, brackets: &[Bracket]) -> Located {
    let list = &probes.list;
    let peak = best(list).map(|(i, p)| {
        let interior = i > 0 && i + 1 < list.len();
        let (lo, hi) = if interior {
            (list[i - 1].h, list[i + 1].h)
        } else {
            (p.h, p.h)
        };
        Peak {
            h: p.h,
            utility: p.utility.unwrap_or(f64::NAN),
            lo,
            hi,
            interior,
            aslip: p.aslip,
            aaslip: p.aaslip,
            flight_aslip: p.flight_aslip,
            flight_aaslip: p.flight_aaslip,
        }
    });
    let mut crossings = Vec::new();
    for level in LEVELS {
        let with_u: Vec<(f64, f64)> = list.iter().filter_map(|p| Some((p.h, p.utility?))).collect();
        for w in with_u.windows(2) {
            let ((lo, ua), (hi, ub)) = (w[0], w[1]);
            if (ua < level) != (ub < level) {
                crossings.push(Crossing {
                    level,
                    h: 0.5 * (lo + hi),
                    lo,
                    hi,
                    utility_lo: ua,
                    utility_hi: ub,
                    rising: ub > ua,
                });
            }
        }
    }
    let mut family_changes = Vec::new();
    for model in [Model::Aslip, Model::Aaslip] {
        let known: Vec<&Probe> = list.iter().filter(|p| p.family(model).is_some()).collect();
        for w in known.windows(2) {
            let (a, b) = (w[0], w[1]);
            if let (Some(fa), Some(fb)) = (a.family(model), b.family(model)) {
                if fa != fb {
                    family_changes.push(FamilyChange {
                        model,
                        lo: a.h,
                        hi: b.h,
                        below: fa,
                        above: fb,
                        utility_lo: a.utility,
                        utility_hi: b.utility,
                    });
                }
            }
        }
    }
    family_changes.sort_by(|x, y| x.lo.total_cmp(&y.lo));
    let mut seen: Vec<Bracket> = brackets.to_vec();
    seen.sort_by(|x, y| x.lo.total_cmp(&y.lo).then(x.hi.total_cmp(&y.hi)));
    seen.dedup_by(|x, y| (x.lo, x.hi) == (y.lo, y.hi));
    let jumps = seen.iter().filter_map(|b| jump_at(probes, b)).collect();
    Located {
        probes: list.clone(),
        peak,
        crossings,
        jumps,
        family_changes,
    }
}

/// The jump in a final bracket, if `U` jumps there (see [`Jump`]): between the neighbouring
/// probes inside it (later searches may have probed inside) of largest `|ΔU|`.
fn jump_at<E>(probes: &Probes<'_, E>, bracket: &Bracket) -> Option<Jump> {
    if bracket.hi - bracket.lo > TOLERANCE {
        return None;
    }
    let inside: Vec<Probe> = probes
        .list
        .iter()
        .filter(|p| p.h >= bracket.lo && p.h <= bracket.hi)
        .copied()
        .collect();
    let (a, b) = inside
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|(a, b)| du(a, b).is_finite())
        .fold(None, |top: Option<(Probe, Probe)>, (a, b)| match top {
            Some((x, y)) if du(&x, &y) >= du(&a, &b) => top,
            _ => Some((a, b)),
        })?;
    let (lo, hi) = (a.h, b.h);
    let (ua, ub) = (a.utility?, b.utility?);
    let step = (ub - ua).abs();
    let wide = probes.variation(bracket.wide.0, bracket.wide.1);
    if step <= JUMP_MIN || step <= 0.5 * wide {
        return None;
    }
    let cause = match family_differs(&a, &b) {
        Some(model) => JumpCause::FamilyChange {
            model,
            below: a.family(model)?,
            above: b.family(model)?,
        },
        None => {
            let rel = |m: Model| match (a.cot(m), b.cot(m)) {
                (Some(x), Some(y)) => (y - x).abs() / x.abs().min(y.abs()),
                _ => 0.0,
            };
            let model = if rel(Model::Aaslip) > rel(Model::Aslip) {
                Model::Aaslip
            } else {
                Model::Aslip
            };
            JumpCause::SameFamily { model }
        }
    };
    Some(Jump {
        lo,
        hi,
        utility_lo: ua,
        utility_hi: ub,
        cot_aslip: (a.cot_aslip, b.cot_aslip),
        cot_aaslip: (a.cot_aaslip, b.cot_aaslip),
        cause,
    })
}

/// A stretch of apex heights (its ends are located edges, or a line's ends).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Span {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Span {
    /// `hi − lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

/// The stretches where consecutive probes satisfy `inside`: each ends halfway to the first
/// probe outside it (a located edge, to within half a final bracket), or at the last probe.
/// Probes for which `inside` is `None` (unknown) end a stretch without extending it.
pub fn spans(probes: &[Probe], inside: impl Fn(&Probe) -> Option<bool>) -> Vec<Span> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (i, p) in probes.iter().enumerate() {
        let here = inside(p);
        let prev = i.checked_sub(1).map(|j| &probes[j]);
        match (here, start) {
            (Some(true), None) => {
                start = Some(match prev {
                    Some(q) if inside(q) == Some(false) => 0.5 * (q.h + p.h),
                    _ => p.h,
                });
            }
            (Some(true), Some(_)) => {}
            (other, Some(lo)) => {
                let q = prev.map_or(p.h, |q| q.h);
                let hi = if other == Some(false) { 0.5 * (q + p.h) } else { q };
                out.push(Span { lo, hi });
                start = None;
            }
            (_, None) => {}
        }
    }
    if let (Some(lo), Some(last)) = (start, probes.last()) {
        out.push(Span { lo, hi: last.h });
    }
    out
}

/// A stretch of a line where both models' best families stay the same.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FamilyStretch {
    /// Where: from the line's start or halfway from the last probe of the stretch before, to
    /// halfway to the first probe of the next or the line's end.
    pub span: Span,
    /// The ASLIP's family (`None` where it did not converge).
    pub aslip: Option<Family>,
    /// The AASLIP's family.
    pub aaslip: Option<Family>,
}

/// The probes cut into [`FamilyStretch`]es.
pub fn family_stretches(probes: &[Probe]) -> Vec<FamilyStretch> {
    let mut out: Vec<FamilyStretch> = Vec::new();
    for (i, p) in probes.iter().enumerate() {
        match out.last_mut() {
            Some(s) if (s.aslip, s.aaslip) == (p.aslip, p.aaslip) => s.span.hi = p.h,
            last => {
                let lo = match (last, i.checked_sub(1)) {
                    (Some(s), Some(j)) => {
                        let mid = 0.5 * (probes[j].h + p.h);
                        s.span.hi = mid;
                        mid
                    }
                    _ => p.h,
                };
                out.push(FamilyStretch {
                    span: Span { lo, hi: p.h },
                    aslip: p.aslip,
                    aaslip: p.aaslip,
                });
            }
        }
    }
    out
}

/// One refined line of a sweep along apex height: what [`refine`] located on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefinedLine {
    /// The sweep.
    pub sweep_id: i64,
    /// The line: its index along the sweep's other axis (0 for a 1-D sweep).
    pub line: usize,
    /// The other axis's value on this line (`None` for a 1-D sweep); every other parameter has
    /// the sweep's fixed value.
    pub fixed: Option<(ParamName, f64)>,
    /// The values the slice it was refined in (`refine --at`) fixed besides `fixed`, in the
    /// sweep's axis order: empty but for sweeps of three or more axes, whose other axes the
    /// slice fixes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub slice: Vec<(ParamName, f64)>,
    /// The grid's apex heights on this line.
    pub grid: Vec<f64>,
    /// The largest utility the stored grid points have (apex height, percent), before refining.
    pub grid_peak: Option<(f64, f64)>,
    /// The located maximum of `U`.
    pub peak: Option<Peak>,
    /// Where `U` crosses 1 % and 5 %.
    pub crossings: Vec<Crossing>,
    /// Where `U` is above each level of [`LEVELS`]: `(level, stretches)`.
    pub above: Vec<(f64, Vec<Span>)>,
    /// The jumps of `U`.
    pub jumps: Vec<Jump>,
    /// Where each model's best family changes.
    pub family_changes: Vec<FamilyChange>,
    /// The line cut into stretches of one pair of best families (ASLIP, AASLIP), in order:
    /// where each model runs which gait.
    pub stretches: Vec<FamilyStretch>,
    /// Points evaluated on the line (grid points re-evaluated included).
    pub probes: usize,
    /// Of them, points where a model did not converge (no utility).
    pub failed: usize,
    /// Starts that could not be made (an error, not a solver status), skipped.
    #[serde(default)]
    pub start_errors: usize,
    /// The first such error's message.
    #[serde(default)]
    pub first_start_error: Option<String>,
}

impl RefinedLine {
    /// Total width of the apex heights where `U` exceeds `level` (0 if never; `None` if the
    /// level was not located).
    pub fn width_above(&self, level: f64) -> Option<f64> {
        self.above
            .iter()
            .find(|(l, _)| *l == level)
            .map(|(_, s)| s.iter().map(Span::width).sum())
    }

    /// The stretches where the ASLIP's best is of the coarse family ([`Family::coarse`]) of
    /// `aslip` and the AASLIP's of that of `aaslip` (e.g. the AASLIP grounded while the ASLIP
    /// runs aerial).
    pub fn where_families(&self, aslip: Family, aaslip: Family) -> Vec<Span> {
        let coarse = |f: Option<Family>| f.map(Family::coarse);
        self.stretches
            .iter()
            .filter(|s| coarse(s.aslip) == Some(aslip.coarse()) && coarse(s.aaslip) == Some(aaslip.coarse()))
            .map(|s| s.span)
            .collect()
    }

    fn describe(&self) -> String {
        let all: Vec<String> = self
            .fixed
            .iter()
            .chain(&self.slice)
            .map(|(name, v)| format!("{name} = {v}"))
            .collect();
        if all.is_empty() {
            "1-D".to_string()
        } else {
            all.join(", ")
        }
    }
}

/// What can go wrong refining.
#[derive(Debug, thiserror::Error)]
pub enum RefineError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A sweep that does not vary apex height has no line to refine.
    #[error("sweep {0} does not vary apex height: nothing to refine")]
    NoApexHeight(i64),
    /// A sweep's stored settings do not describe a solve.
    #[error("sweep {sweep}: stored settings: {message}")]
    Settings {
        /// The sweep.
        sweep: i64,
        /// What is wrong.
        message: String,
    },
    /// A solve could not be set up or its settings are invalid.
    #[error("at {at}: {source}")]
    Gait {
        /// The point, by its values.
        at: String,
        /// What gait said.
        source: GaitError,
    },
    /// A thread pool could not be built.
    #[error(transparent)]
    Threads(#[from] ThreadsError),
    /// A worker panicked while it held the store.
    #[error(transparent)]
    Poisoned(#[from] Poisoned),
    /// A slice (`--at`) that is not of the sweep's grid.
    #[error(transparent)]
    Slice(#[from] crate::grid::GridError),
    /// The refinement stopped early because its cancel flag was set; every evaluated point is
    /// stored, so refining again resumes where it stopped.
    #[error("cancelled; every evaluated point is stored, refine again to resume")]
    Cancelled,
    /// The sweep is not finished: refining it would read points it has not stored yet.
    #[error("sweep {sweep} is not finished ({finished} of {total} points stored): run the same sweep again to finish it, then refine")]
    Unfinished {
        /// The sweep.
        sweep: i64,
        /// Points stored.
        finished: usize,
        /// Points of its grid.
        total: usize,
    },
}

/// Everything a line's solves need, read from a sweep's definition.
#[derive(Debug, Clone)]
struct Setup {
    params: ModelParams,
    targets: GaitTargets,
    transcription: Transcription,
    solver: nlp::Options,
    coarse_knots: Option<usize>,
}

impl Setup {
    fn of(sweep: i64, def: &SweepDef) -> Result<Self, RefineError> {
        let bad = |message: String| RefineError::Settings { sweep, message };
        let (mut params, mut targets) = (ModelParams::default(), GaitTargets::default());
        for (name, v) in &def.fixed {
            set_param(&mut params, &mut targets, *name, *v);
        }
        let field = |name: &str| {
            def.settings
                .get(name)
                .cloned()
                .ok_or_else(|| bad(format!("no `{name}`")))
        };
        let transcription = serde_json::from_value(field("transcription")?)
            .map_err(|e| bad(format!("transcription: {e}")))?;
        // JSON has no infinity: a stored `null` is a non-finite option (the time limit of
        // infinity), which is the default of an absent one.
        let solver = match field("solver")? {
            serde_json::Value::Object(stored) => {
                serde_json::Value::Object(stored.into_iter().filter(|(_, v)| !v.is_null()).collect())
            }
            other => return Err(bad(format!("solver: not an object: {other}"))),
        };
        let solver = serde_json::from_value(solver).map_err(|e| bad(format!("solver: {e}")))?;
        let coarse_knots = match def.settings.get("coarse_knots") {
            Some(v) => Some(
                v.as_u64()
                    .and_then(|c| usize::try_from(c).ok())
                    .ok_or_else(|| bad(format!("coarse_knots: {v}")))?,
            ),
            None => None,
        };
        Ok(Self {
            params,
            targets,
            transcription,
            solver,
            coarse_knots,
        })
    }

    fn solver(&self) -> Result<UtilitySolver, GaitError> {
        let mut u = UtilitySolver::new(&self.transcription, self.solver.clone())?;
        if self.coarse_knots.is_some() {
            u.set_continuation(self.coarse_knots)?;
        }
        Ok(u)
    }
}

/// One line to refine: the other axis's value and the grid indices along it.
struct LineTask {
    line: usize,
    fixed: Option<(ParamName, f64)>,
    /// See [`RefinedLine::slice`].
    slice: Vec<(ParamName, f64)>,
    /// Apex height and grid index of each grid point of the line.
    grid: Vec<(f64, usize)>,
}

/// A stored grid point of a line: its best solves (with their raw points if the sweep kept its
/// seeds) and utility.
struct GridSolves {
    h: f64,
    aslip: Option<SolvedGait>,
    aaslip: Option<SolvedGait>,
    utility: Option<f64>,
}

/// A converged solution with its raw point: one a warm start can be made from.
fn startable(g: &SolvedGait) -> bool {
    g.is_optimal() && !g.raw.x.is_empty()
}

/// `g` polished (kept as it is if it is already, failed, or polishing fails; a polish that
/// fails with an error is counted).
fn polished(solver: &mut GaitSolver, g: SolvedGait, errors: &mut StartErrors) -> SolvedGait {
    if g.polished || !g.is_optimal() {
        return g;
    }
    errors.ok(search::polish(solver, &g)).flatten().unwrap_or(g)
}

/// A warm solve from `from` (an extra start: capped), polished unless it cannot win
/// ([`search::cannot_win`], as in a sweep's rounds; a failed polish keeps it unpolished);
/// `None` if the start could not be made (its error counted).
fn warm(
    solver: &mut GaitSolver,
    p: &ModelParams,
    t: &GaitTargets,
    from: &SolvedGait,
    best: Option<f64>,
    errors: &mut StartErrors,
) -> Option<SolvedGait> {
    let g = errors.ok(search::warm_capped(solver, p, t, from))?;
    if search::cannot_win(&g, best) {
        return Some(g);
    }
    Some(polished(solver, g, errors))
}

/// The least converged CoT of `candidates`.
fn least(candidates: &[(String, SolvedGait)]) -> Option<f64> {
    candidates
        .iter()
        .filter_map(|(_, g)| g.converged_cot())
        .min_by(f64::total_cmp)
}

/// The best of `candidates` (in order of preference) by [`gait::best_converged`]; `None` if
/// there are none.
fn pick(mut candidates: Vec<(String, SolvedGait)>) -> Option<(String, SolvedGait)> {
    let i = gait::best_converged(candidates.iter().map(|(_, g)| g))?;
    Some(candidates.swap_remove(i))
}

/// The neighbours a point at `h` starts from: per model, the nearest known solution below and
/// above with a raw point (refined points of this line first at equal distance, then stored
/// grid points).
struct Known<'a> {
    refined: &'a [RefinedPoint],
    grid: &'a [GridSolves],
}

impl Known<'_> {
    fn nearest(&self, h: f64, model: Model, below: bool) -> Option<&SolvedGait> {
        let side = |x: f64| if below { x < h } else { x > h };
        let of_refined = self.refined.iter().filter(|p| side(p.apex_height)).map(|p| {
            let g = match model {
                Model::Aslip => &p.aslip,
                Model::Aaslip => &p.aaslip,
            };
            (p.apex_height, g)
        });
        let of_grid = self.grid.iter().filter(|p| side(p.h)).filter_map(|p| {
            let g = match model {
                Model::Aslip => p.aslip.as_ref(),
                Model::Aaslip => p.aaslip.as_ref(),
            }?;
            Some((p.h, g))
        });
        let mut best: Option<(f64, &SolvedGait)> = None;
        for (x, g) in of_refined.chain(of_grid).filter(|(_, g)| startable(g)) {
            if best.is_none_or(|(b, _)| (x - h).abs() < (b - h).abs()) {
                best = Some((x, g));
            }
        }
        best.map(|(_, g)| g)
    }

    fn grid_point(&self, h: f64) -> Option<&GridSolves> {
        self.grid.iter().find(|p| p.h == h)
    }
}

/// Per model: the candidates found so far, and the families of the solutions it started from.
#[derive(Default)]
struct Candidates {
    list: Vec<(String, SolvedGait)>,
    source_families: Vec<Family>,
}

impl Candidates {
    /// Whether the warm starts settle this model: one converged, to the family of a source.
    fn settled(&self) -> bool {
        gait::best_converged(self.list.iter().map(|(_, g)| g))
            .and_then(|i| self.list.get(i))
            .is_some_and(|(_, g)| g.converged_cot().is_some() && self.source_families.contains(&g.family()))
    }
}

/// The utility at apex height `h` of a line.
///
/// - A grid point whose stored best solves (the sweep's, after all its rounds) both have their
///   raw point is taken as stored: no solve.
/// - Between grid points, each model is started warm from the nearest known points below and
///   above (the bracketing neighbours). Only where that does not settle a model (no warm start
///   converged, or the best is of a family neither neighbour had) the whole cold guess family
///   ([`gait::UtilitySolver::compute`]) is added.
/// - A grid point without raw points (a sweep that did not keep its seeds) is solved again: the
///   cold family and the warm starts (its stored solves, lacking raw points, cannot be kept).
///
/// Then each model is started from the other's best, again as long as that changes a best
/// (so the AASLIP is also started from an ASLIP best that was found from the AASLIP). Every
/// candidate is polished; each model keeps its best.
fn evaluate(
    u: &mut UtilitySolver,
    p: &ModelParams,
    t: &GaitTargets,
    line: usize,
    known: &Known<'_>,
    errors: &mut StartErrors,
) -> Result<RefinedPoint, GaitError> {
    let h = t.apex_height;
    let grid = known.grid_point(h);
    if let Some(g) = grid {
        if let (Some(a), Some(b)) = (g.aslip.as_ref(), g.aaslip.as_ref()) {
            // The sweep's own best, with its raw point: taken as it is.
            if startable(a) && startable(b) {
                return Ok(RefinedPoint {
                    line,
                    apex_height: h,
                    utility_percent: gait::utility_percent(a.converged_cot(), b.converged_cot()),
                    aslip: a.clone(),
                    aaslip: b.clone(),
                    aslip_start: "grid".into(),
                    aaslip_start: "grid".into(),
                });
            }
        }
    }
    let column = ParamName::ApexHeight.column();
    let mut c = [Candidates::default(), Candidates::default()];
    if let Some(g) = grid {
        for (m, stored) in [&g.aslip, &g.aaslip].into_iter().enumerate() {
            // Only with its raw point: a refined point keeps its full solutions.
            if let Some(s) = stored.as_ref().filter(|s| startable(s)) {
                c[m].list.push(("grid".into(), s.clone()));
            }
        }
    }
    for (m, model) in [Model::Aslip, Model::Aaslip].into_iter().enumerate() {
        for below in [true, false] {
            if let Some(from) = known.nearest(h, model, below) {
                c[m].source_families.push(from.family());
                let solver = solver_of(u, model);
                let best = least(&c[m].list);
                if let Some(g) = warm(solver, p, t, from, best, errors) {
                    c[m].list.push((search::neighbour_word(column, below), g));
                }
            }
        }
    }
    if grid.is_some() || !c.iter().all(Candidates::settled) {
        let cold = u.compute(p, t, None)?;
        let (wa, wb) = search::utility_words(&cold);
        c[0].list.push((wa, cold.aslip));
        c[1].list.push((wb, cold.aaslip));
    }
    let [ca, cb] = c;
    // (Not settled means the cold family was added, so neither list is empty.)
    let (mut sa, mut a, mut sb, mut b) = match (pick(ca.list), pick(cb.list)) {
        (Some((sa, a)), Some((sb, b))) => (sa, a, sb, b),
        _ => {
            let cold = u.compute(p, t, None)?;
            let (wa, wb) = search::utility_words(&cold);
            (wa, cold.aslip, wb, cold.aaslip)
        }
    };
    // Across models until neither best changes (each source tried once).
    let (mut tried_a, mut tried_b): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for _ in 0..4 {
        let mut changed = false;
        if let Some(ca) = a
            .converged_cot()
            .filter(|x| startable(&a) && !tried_a.contains(x))
        {
            tried_a.push(ca);
            if let Some(g) = warm(u.aaslip_solver(), p, t, &a, b.converged_cot(), errors) {
                if let Some((s, g)) = pick(vec![(sb.clone(), b.clone()), ("from-aslip".into(), g)]) {
                    // By the CoT, not the word: a second from-aslip start can improve the best too.
                    changed |= g.converged_cot() != b.converged_cot();
                    (sb, b) = (s, g);
                }
            }
        }
        if let Some(cb) = b
            .converged_cot()
            .filter(|x| startable(&b) && !tried_b.contains(x))
        {
            tried_b.push(cb);
            if let Some(g) = warm(u.aslip_solver(), p, t, &b, a.converged_cot(), errors) {
                if let Some((s, g)) = pick(vec![(sa.clone(), a.clone()), ("from-aaslip".into(), g)]) {
                    changed |= g.converged_cot() != a.converged_cot();
                    (sa, a) = (s, g);
                }
            }
        }
        if !changed {
            break;
        }
    }
    Ok(RefinedPoint {
        line,
        apex_height: h,
        utility_percent: gait::utility_percent(a.converged_cot(), b.converged_cot()),
        aslip: a,
        aaslip: b,
        aslip_start: sa,
        aaslip_start: sb,
    })
}

fn solver_of(u: &mut UtilitySolver, model: Model) -> &mut GaitSolver {
    match model {
        Model::Aslip => u.aslip_solver(),
        Model::Aaslip => u.aaslip_solver(),
    }
}

/// The stored grid points of a line: the sweep's best solves, with their raw points from the
/// last round's seeds where the sweep kept them.
fn grid_solves(
    store: &Store,
    sweep: i64,
    seeds: Option<u32>,
    task: &LineTask,
) -> Result<Vec<GridSolves>, StoreError> {
    let mut out = Vec::with_capacity(task.grid.len());
    for &(h, index) in &task.grid {
        let stored = store.point(sweep, index)?;
        let seed = match seeds {
            Some(round) => store.seed(sweep, round, index, true)?,
            None => None,
        };
        let pick = |m: Model| -> Option<SolvedGait> {
            let of = |o: &crate::store::ModelOutcome| o.solution.clone().filter(|_| o.is_optimal());
            let from_seed = seed
                .as_ref()
                .and_then(|s| of(if m == Model::Aslip { &s.aslip } else { &s.aaslip }));
            from_seed.or_else(|| {
                stored
                    .as_ref()
                    .and_then(|p| of(if m == Model::Aslip { &p.aslip } else { &p.aaslip }))
            })
        };
        out.push(GridSolves {
            h,
            aslip: pick(Model::Aslip),
            aaslip: pick(Model::Aaslip),
            utility: stored.as_ref().and_then(|p| p.utility_percent),
        });
    }
    Ok(out)
}

/// Refines one line: locates on it, each probe read from the store if there, else evaluated
/// and stored.
fn refine_line(
    sweep: i64,
    setup: &Setup,
    task: &LineTask,
    seeds: Option<u32>,
    u: &mut UtilitySolver,
    store: &Mutex<&mut Store>,
    cancel: Option<&CancelFlag>,
) -> Result<RefinedLine, RefineError> {
    let lock = || store.lock().map_err(|_| RefineError::Poisoned(Poisoned));
    let grid = grid_solves(&**lock()?, sweep, seeds, task)?;
    let mut refined: Vec<RefinedPoint> = Vec::new();
    let mut errors = StartErrors::default();
    let (mut p, mut t) = (setup.params, setup.targets);
    if let Some((name, v)) = task.fixed {
        set_param(&mut p, &mut t, name, v);
    }
    let mut eval = |h: f64| -> Result<Probe, RefineError> {
        let stored = refined::point(&**lock()?, sweep, task.line, h)?;
        let point = match stored {
            Some(point) => point,
            None => {
                if cancel.is_some_and(CancelFlag::is_cancelled) {
                    return Err(RefineError::Cancelled);
                }
                let mut t = t;
                t.apex_height = h;
                let known = Known {
                    refined: &refined,
                    grid: &grid,
                };
                let point = evaluate(u, &p, &t, task.line, &known, &mut errors).map_err(|source| {
                    let mut values = vec![(ParamName::ApexHeight, h)];
                    values.extend(task.fixed);
                    values.extend(task.slice.iter().copied());
                    RefineError::Gait {
                        at: describe_point(&values),
                        source,
                    }
                })?;
                refined::put_point(&**lock()?, sweep, &point)?;
                point
            }
        };
        let probe = point.probe();
        let at = refined.partition_point(|q| q.apex_height < h);
        refined.insert(at, point);
        Ok(probe)
    };
    let heights: Vec<f64> = task.grid.iter().map(|g| g.0).collect();
    let found = locate(&heights, &mut eval)?;
    let grid_peak =
        grid.iter()
            .filter_map(|g| Some((g.h, g.utility?)))
            .fold(None, |top: Option<(f64, f64)>, (h, u)| match top {
                Some((_, b)) if b >= u => top,
                _ => Some((h, u)),
            });
    let above = LEVELS
        .iter()
        .map(|&l| (l, spans(&found.probes, |q| q.utility.map(|u| u > l))))
        .collect();
    let stretches = family_stretches(&found.probes);
    let line = RefinedLine {
        sweep_id: sweep,
        line: task.line,
        fixed: task.fixed,
        slice: task.slice.clone(),
        grid: heights,
        grid_peak,
        peak: found.peak,
        crossings: found.crossings,
        above,
        jumps: found.jumps,
        family_changes: found.family_changes,
        stretches,
        probes: found.probes.len(),
        failed: found.probes.iter().filter(|q| q.utility.is_none()).count(),
        start_errors: errors.count,
        first_start_error: errors.first,
    };
    refined::put_line(&**lock()?, &line)?;
    Ok(line)
}

/// The round whose seeds hold a sweep's final best solves with their raw points, if the sweep
/// kept them ([`crate::sweep::RunOptions::keep_seeds`]) and they are complete.
fn kept_seeds(store: &Store, sweep: i64, info: &crate::store::SweepInfo) -> Result<Option<u32>, StoreError> {
    let Some(last) = info.rounds else {
        return Ok(None);
    };
    let total = info.def.grid.len();
    Ok(store
        .seed_rounds(sweep)?
        .into_iter()
        .any(|c| c.round == last && c.points >= total)
        .then_some(last))
}

/// Refines every line along apex height of sweep `sweep` (a 1-D sweep over apex height is one
/// line; a 2-D sweep with apex height as an axis has one line per value of the other axis),
/// with `jobs` lines at a time, storing every evaluated point and each line's result
/// ([`crate::refined`]). Points already stored by an earlier refinement are reused, so a second
/// run repeats no solve and returns the same lines; the result does not depend on `jobs`.
///
/// The grid points' values are the sweep's own; if the sweep kept its seeds, their raw points
/// start the solves between them and no grid point is solved again. A sweep whose points are
/// not all stored yet is refused ([`RefineError::Unfinished`]).
pub fn refine(
    store: &mut Store,
    sweep: i64,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<Vec<RefinedLine>, RefineError> {
    refine_at(store, sweep, &[], jobs, progress)
}

/// [`refine`] of the lines in the slice of the sweep at `at` (`--at alpha=0.5`; each a grid
/// value of a varied axis other than apex height), which must be 1-D or 2-D: the only way to
/// refine a sweep of more than two axes. A line's number is its index over the sweep's axes
/// other than apex height (row-major), so a line has the same number, and reuses the same
/// stored points, in every slice that holds it.
pub fn refine_at(
    store: &mut Store,
    sweep: i64,
    at: &[crate::grid::At],
    jobs: usize,
    progress: &dyn Progress,
) -> Result<Vec<RefinedLine>, RefineError> {
    refine_at_with(store, sweep, at, jobs, progress, None)
}

/// [`refine_at`] that stops with [`RefineError::Cancelled`] before its next solve once `cancel`
/// is set (points in flight finish and are stored).
pub fn refine_at_with(
    store: &mut Store,
    sweep: i64,
    at: &[crate::grid::At],
    jobs: usize,
    progress: &dyn Progress,
    cancel: Option<&CancelFlag>,
) -> Result<Vec<RefinedLine>, RefineError> {
    let info = store.sweep(sweep)?;
    let def = &info.def;
    let total = def.grid.len();
    if info.finished < total {
        return Err(RefineError::Unfinished {
            sweep,
            finished: info.finished,
            total,
        });
    }
    let mut setup = Setup::of(sweep, def)?;
    if !def.grid.varies(ParamName::ApexHeight) {
        return Err(RefineError::NoApexHeight(sweep));
    }
    if at.iter().any(|a| a.name == ParamName::ApexHeight) {
        return Err(crate::grid::GridError::BadSlice(
            "--at apex-height: the lines run along apex height; fix other axes".into(),
        )
        .into());
    }
    // The lines are those of the slice; its fixed values are the lines' settings.
    let slice = def.grid.slice(at)?;
    for &(name, v) in &slice.fixed {
        set_param(&mut setup.params, &mut setup.targets, name, v);
    }
    let axes = &slice.grid.axes;
    let k = axes
        .iter()
        .position(|a| a.name == ParamName::ApexHeight)
        .ok_or(RefineError::NoApexHeight(sweep))?;
    if axes.len() > 2 {
        return Err(RefineError::Settings {
            sweep,
            message: format!(
                "it varies {} parameters; lines are refined in 1-D and 2-D sweeps or slices: fix all but one of {} with --at",
                def.grid.axes.len(),
                def.grid.axes.iter().filter(|a| a.name != ParamName::ApexHeight).map(|a| a.name.flag()).collect::<Vec<_>>().join(", ")
            ),
        });
    }
    let other = (axes.len() == 2).then(|| &axes[1 - k]);
    // A 1-D slice of a 2-D sweep is one of its lines, named by the fixed axis as there.
    let full_other = (def.grid.axes.len() == 2)
        .then(|| def.grid.axes.iter().find(|a| a.name != ParamName::ApexHeight))
        .flatten()
        .and_then(|a| slice.fixed.iter().find(|f| f.0 == a.name).copied());
    // (A 2-D sweep's 1-D slice fixes only the axis `full_other` names already.)
    let slice_fixed = if def.grid.axes.len() > 2 {
        slice.fixed.clone()
    } else {
        Vec::new()
    };
    let seeds = kept_seeds(store, sweep, &info)?;
    let n_lines = other.map_or(1, |o| o.len());
    let tasks: Vec<LineTask> = (0..n_lines)
        .map(|j| {
            let grid: Vec<(f64, usize)> = (0..axes[k].len())
                .map(|i| {
                    let mut coords = vec![0; axes.len()];
                    coords[k] = i;
                    if other.is_some() {
                        coords[1 - k] = j;
                    }
                    (axes[k].values[i], slice.indices[slice.grid.index_of(&coords)])
                })
                .collect();
            LineTask {
                line: line_number(&def.grid, grid.first().map_or(0, |g| g.1)),
                fixed: other.map(|o| (o.name, o.values[j])).or(full_other),
                slice: slice_fixed.clone(),
                grid,
            }
        })
        .collect();
    let pool = search::thread_pool(jobs)?;
    progress.note(&format!(
        "refining sweep {sweep} `{}`: {n_lines} line(s) along apex height{}",
        def.label,
        if seeds.is_some() {
            " (grid points from the kept seeds)"
        } else {
            " (no kept seeds: grid points solved again)"
        }
    ));
    progress.begin("refine lines", n_lines as u64);
    let shared = Mutex::new(store);
    let setup = &setup;
    let lines = pool.install(|| {
        tasks
            .par_iter()
            .map_init(
                || setup.solver(),
                |solver, task| -> Result<RefinedLine, RefineError> {
                    let u = solver.as_mut().map_err(|e| RefineError::Gait {
                        at: "the sweep's transcription".into(),
                        source: e.clone(),
                    })?;
                    let line = refine_line(sweep, setup, task, seeds, u, &shared, cancel)?;
                    progress.advance(1);
                    Ok(line)
                },
            )
            .collect::<Result<Vec<_>, _>>()
    })?;
    progress.end();
    let errors: usize = lines.iter().map(|l| l.start_errors).sum();
    if let Some(first) = lines.iter().find_map(|l| l.first_start_error.as_deref()) {
        progress.note(&format!(
            "sweep {sweep}: {errors} start(s) could not be made (skipped); the first: {first}"
        ));
    }
    Ok(lines)
}

/// The number of the line through grid point `index`: its index over the grid's axes other
/// than apex height, row-major (the other axis's index in a 2-D sweep, 0 in a 1-D one).
fn line_number(grid: &crate::grid::Grid, index: usize) -> usize {
    grid.coords(index)
        .into_iter()
        .zip(&grid.axes)
        .filter(|(_, a)| a.name != ParamName::ApexHeight)
        .fold(0, |n, (c, a)| n * a.len() + c)
}

/// Apex height to four decimals.
fn h4(h: f64) -> String {
    format!("{h:.4}")
}

fn pct(u: Option<f64>) -> String {
    u.map_or("–".into(), |u| format!("{u:.2} %"))
}

fn family(f: Option<Family>) -> &'static str {
    f.map_or("none", Family::as_str)
}

fn flight(t: Option<f64>) -> String {
    t.map_or("–".into(), |t| format!("{t:.2e}"))
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Aslip => "ASLIP",
        Model::Aaslip => "AASLIP",
    }
}

/// The refined lines as text: a table with one row per line (peak, band edges), then each
/// line's jumps and family changes. Apex heights to four decimals.
pub fn format_lines(lines: &[RefinedLine]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| sweep | line | peak U | at h | interior | grid best | U > 1 % | U > 5 % | jumps | family changes |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    let stretch = |l: &RefinedLine, level: f64| -> String {
        let spans: Vec<String> = l
            .above
            .iter()
            .find(|(x, _)| *x == level)
            .map(|(_, v)| {
                v.iter()
                    .map(|sp| format!("{}–{}", h4(sp.lo), h4(sp.hi)))
                    .collect()
            })
            .unwrap_or_default();
        match (spans.is_empty(), l.width_above(level)) {
            (true, _) => "none".into(),
            (false, Some(w)) => format!("{} (width {})", spans.join(", "), h4(w)),
            (false, None) => spans.join(", "),
        }
    };
    for l in lines {
        let (peak_u, peak_h, interior) = match &l.peak {
            Some(p) => (
                pct(Some(p.utility)),
                h4(p.h),
                if p.interior { "yes" } else { "no (end)" },
            ),
            None => ("–".into(), "–".into(), "–"),
        };
        let grid = l
            .grid_peak
            .map_or("–".into(), |(h, u)| format!("{} at {}", pct(Some(u)), h4(h)));
        let _ = writeln!(
            s,
            "| {} | {} | {peak_u} | {peak_h} | {interior} | {grid} | {} | {} | {} | {} |",
            l.sweep_id,
            l.describe(),
            stretch(l, 1.0),
            stretch(l, 5.0),
            l.jumps.len(),
            l.family_changes.len()
        );
    }
    for l in lines {
        let _ = writeln!(
            s,
            "\nsweep {} line {} ({}; {} grid points, {} points evaluated, {} without utility):",
            l.sweep_id,
            l.line,
            l.describe(),
            l.grid.len(),
            l.probes,
            l.failed
        );
        if let Some(p) = &l.peak {
            let _ = writeln!(
                s,
                "  peak U = {:.2} % at h = {} (between {} and {}; ASLIP {}, flight {}; AASLIP {}, flight {}){}",
                p.utility,
                h4(p.h),
                h4(p.lo),
                h4(p.hi),
                family(p.aslip),
                flight(p.flight_aslip),
                family(p.aaslip),
                flight(p.flight_aaslip),
                if p.interior {
                    ""
                } else {
                    " — at the line's end: no interior maximum"
                }
            );
        }
        for c in &l.crossings {
            let _ = writeln!(
                s,
                "  U {} {} % at h = {} (between {} and {}: {} → {})",
                if c.rising {
                    "rises through"
                } else {
                    "falls through"
                },
                c.level,
                h4(c.h),
                h4(c.lo),
                h4(c.hi),
                pct(Some(c.utility_lo)),
                pct(Some(c.utility_hi))
            );
        }
        for j in &l.jumps {
            let cause = match &j.cause {
                JumpCause::FamilyChange { model, below, above } => {
                    format!("{} family {below} → {above}", model_name(*model))
                }
                JumpCause::SameFamily { model } => {
                    format!(
                        "another local optimum of the same family ({})",
                        model_name(*model)
                    )
                }
            };
            let _ = writeln!(
                s,
                "  jump of U between h = {} and {}: {} → {} ({cause})",
                h4(j.lo),
                h4(j.hi),
                pct(Some(j.utility_lo)),
                pct(Some(j.utility_hi))
            );
        }
        for f in &l.family_changes {
            let _ = writeln!(
                s,
                "  {} best family {} → {} between h = {} and {} (U {} → {})",
                model_name(f.model),
                f.below,
                f.above,
                h4(f.lo),
                h4(f.hi),
                pct(f.utility_lo),
                pct(f.utility_hi)
            );
        }
        let stretch: Vec<String> = l
            .stretches
            .iter()
            .map(|f| {
                format!(
                    "{}–{} ASLIP {} / AASLIP {}",
                    h4(f.span.lo),
                    h4(f.span.hi),
                    family(f.aslip),
                    family(f.aaslip)
                )
            })
            .collect();
        let _ = writeln!(s, "  best families: {}", stretch.join("; "));
        let split = l.where_families(Family::Aerial, Family::Grounded);
        if split.is_empty() {
            let _ = writeln!(
                s,
                "  the AASLIP runs grounded while the ASLIP runs aerial: nowhere on this line"
            );
        }
        for sp in split {
            let _ = writeln!(
                s,
                "  the AASLIP runs grounded while the ASLIP runs aerial: h = {}–{} (width {})",
                h4(sp.lo),
                h4(sp.hi),
                h4(sp.width())
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    /// Apex heights 0.90, 0.91, …, 1.00.
    fn grid() -> Vec<f64> {
        (0..=10).map(|i| 0.9 + 0.01 * f64::from(i)).collect()
    }

    fn probe(h: f64, u: f64, aslip: Family, aaslip: Family) -> Probe {
        Probe {
            h,
            utility: Some(u),
            cot_aslip: Some(0.05),
            cot_aaslip: Some(0.05 * (1.0 - u / 100.0)),
            aslip: Some(aslip),
            aaslip: Some(aaslip),
            flight_aslip: None,
            flight_aaslip: None,
        }
    }

    /// Runs the locator on a synthetic line, counting evaluations.
    fn run(f: impl Fn(f64) -> Probe) -> (Located, usize) {
        let mut n = 0;
        let mut eval = |h: f64| -> Result<Probe, Infallible> {
            n += 1;
            Ok(f(h))
        };
        let found = match locate(&grid(), &mut eval) {
            Ok(found) => found,
            Err(e) => match e {},
        };
        (found, n)
    }

    use Family::{Aerial, Grounded};

    #[test]
    fn finds_a_smooth_maximum_between_grid_points_to_the_tolerance() {
        let top = 0.951_23;
        let (found, n) = run(|h| probe(h, 6.0 - 2.0e4 * (h - top).powi(2), Aerial, Aerial));
        let peak = found.peak.unwrap();
        assert!(peak.interior);
        assert!((peak.h - top).abs() <= TOLERANCE, "{peak:?}");
        assert!(peak.hi - peak.lo <= TOLERANCE && peak.lo <= top && top <= peak.hi);
        assert!(peak.utility <= 6.0 && peak.utility > 6.0 - 2.0e4 * TOLERANCE.powi(2));
        assert!(
            found.jumps.is_empty(),
            "a smooth peak has no jump: {:?}",
            found.jumps
        );
        assert!(found.family_changes.is_empty());
        assert!(n < 80, "{n} evaluations");
        // Each apex height is evaluated once.
        assert_eq!(n, found.probes.len());
    }

    #[test]
    fn crossings_are_bisected_to_the_tolerance() {
        // U = 5 exactly at 0.93 + 1/300 and 0.97 − 1/700, 1 at the peak ± 0.05.
        let top = 0.95;
        let u = |h: f64| 7.0 - 6.0 * ((h - top) / 0.05).powi(2);
        let (found, _) = run(|h| probe(h, u(h), Aerial, Aerial));
        let exact = |level: f64, rising: bool| {
            let d = 0.05 * ((7.0 - level) / 6.0f64).sqrt();
            if rising {
                top - d
            } else {
                top + d
            }
        };
        let fives: Vec<&Crossing> = found.crossings.iter().filter(|c| c.level == 5.0).collect();
        assert_eq!(fives.len(), 2);
        for c in &fives {
            let x = exact(5.0, c.rising);
            assert!(c.hi - c.lo <= TOLERANCE && c.lo <= x && x <= c.hi, "{c:?} vs {x}");
            assert!((c.h - x).abs() <= TOLERANCE / 2.0);
            assert!((c.utility_lo < 5.0) == c.rising && (c.utility_hi < 5.0) != c.rising);
        }
        // U = 1 exactly at both ends of the grid: a crossing there is not inside the line.
        assert!(found
            .crossings
            .iter()
            .all(|c| c.level == 5.0 || (c.hi - c.lo) <= TOLERANCE));
        let w = spans(&found.probes, |p| p.utility.map(|u| u > 5.0));
        assert_eq!(w.len(), 1);
        assert!((w[0].width() - (exact(5.0, false) - exact(5.0, true))).abs() <= TOLERANCE);
    }

    #[test]
    fn a_jump_at_a_family_change_is_bracketed_with_utility_on_both_sides() {
        // The ASLIP switches from grounded to aerial at 0.9537; U drops from about 6 to 3 there.
        let at = 0.953_7;
        let (found, _) = run(|h| {
            if h < at {
                probe(h, 2.0 + 70.0 * (h - 0.9), Grounded, Grounded)
            } else {
                probe(h, 3.0 - 20.0 * (h - at), Aerial, Grounded)
            }
        });
        assert_eq!(found.jumps.len(), 1, "{:?}", found.jumps);
        let j = &found.jumps[0];
        assert!(j.lo < at && at <= j.hi && j.hi - j.lo <= TOLERANCE, "{j:?}");
        assert!((j.utility_lo - (2.0 + 70.0 * (j.lo - 0.9))).abs() < 1e-12);
        assert!((j.utility_hi - 3.0).abs() < 0.01);
        assert_eq!(
            j.cause,
            JumpCause::FamilyChange {
                model: Model::Aslip,
                below: Grounded,
                above: Aerial
            }
        );
        assert_eq!(found.family_changes.len(), 1);
        let f = &found.family_changes[0];
        assert_eq!(
            (f.model, f.below, f.above, f.lo, f.hi),
            (Model::Aslip, Grounded, Aerial, j.lo, j.hi)
        );
        // The peak is the top of the jump: the largest U evaluated, just below it.
        let peak = found.peak.unwrap();
        assert_eq!(peak.h, j.lo);
        assert!(peak.interior && peak.hi == j.hi);
        // The AASLIP stays grounded throughout: the hypothesis' stretch starts at the change.
        let stretches = family_stretches(&found.probes);
        assert_eq!(stretches.len(), 2, "{stretches:?}");
        let (below, above) = (stretches[0], stretches[1]);
        assert_eq!((below.aslip, below.aaslip), (Some(Grounded), Some(Grounded)));
        assert_eq!((above.aslip, above.aaslip), (Some(Aerial), Some(Grounded)));
        assert_eq!((below.span.lo, above.span.hi), (0.9, 1.0));
        assert!(below.span.hi == above.span.lo && (above.span.lo - at).abs() <= TOLERANCE);
    }

    #[test]
    fn a_jump_within_one_family_is_found_and_said_so() {
        // Another ASLIP optimum of the same family takes over at 0.9712: U jumps up by 4 points.
        let at = 0.971_2;
        let (found, _) = run(|h| {
            let u = 1.0 + 10.0 * (h - 0.9) + if h >= at { 4.0 } else { 0.0 };
            probe(h, u, Aerial, Aerial)
        });
        assert_eq!(found.jumps.len(), 1, "{:?}", found.jumps);
        let j = &found.jumps[0];
        assert!(j.lo < at && at <= j.hi && j.hi - j.lo <= TOLERANCE, "{j:?}");
        assert!(matches!(j.cause, JumpCause::SameFamily { .. }));
        assert!((j.utility_hi - j.utility_lo - 4.0).abs() < 0.01);
        assert!(found.family_changes.is_empty());
        // A monotone line: the largest U is at its end, reported as such.
        let peak = found.peak.unwrap();
        assert!(!peak.interior && peak.h == 1.0 && peak.lo == peak.hi);
    }

    #[test]
    fn a_jump_onto_a_narrow_hump_is_found_beside_its_peak() {
        // At 0.9654 another optimum of the same family takes over and U leaps from 0.05 % onto a
        // hump peaking at 25 % at 0.9685, gone by 0.98: both grid steps around it are steep.
        let (at, top) = (0.965_4, 0.968_5);
        let (found, _) = run(|h| {
            let u = if h < at {
                0.05
            } else {
                25.0 - 2.0e5 * (h - top).powi(2)
            };
            probe(h, u, Aerial, Aerial)
        });
        let jumps: Vec<&Jump> = found
            .jumps
            .iter()
            .filter(|j| j.utility_hi > j.utility_lo)
            .collect();
        assert_eq!(jumps.len(), 1, "{:?}", found.jumps);
        let j = jumps[0];
        assert!(j.lo < at && at <= j.hi && j.hi - j.lo <= TOLERANCE, "{j:?}");
        assert!(matches!(j.cause, JumpCause::SameFamily { .. }));
        let peak = found.peak.unwrap();
        assert!(peak.interior && (peak.h - top).abs() <= TOLERANCE, "{peak:?}");
        // U crosses 1 % and 5 % upward at the jump itself.
        for level in LEVELS {
            let up: Vec<&Crossing> = found
                .crossings
                .iter()
                .filter(|c| c.level == level && c.rising)
                .collect();
            assert_eq!(up.len(), 1);
            assert!(up[0].lo < at && at <= up[0].hi);
        }
    }

    #[test]
    fn a_steep_smooth_rise_is_not_a_jump() {
        // 6 points over 0.002 around 0.95: steeper than the grid's neighbours, but smooth.
        let (found, _) = run(|h| probe(h, 2.0 + 3.0 * ((h - 0.955) / 0.001).tanh(), Aerial, Aerial));
        assert!(found.jumps.is_empty(), "{:?}", found.jumps);
        assert!(found.probes.len() > grid().len() + 5, "the step was searched");
    }

    #[test]
    fn flat_and_monotone_lines_report_the_end() {
        let (flat, n) = run(|h| probe(h, 0.5, Aerial, Aerial));
        let peak = flat.peak.unwrap();
        assert!(!peak.interior && peak.h == 0.9, "first of equal values: {peak:?}");
        assert_eq!(n, grid().len(), "nothing to search on a flat line");
        assert!(flat.crossings.is_empty() && flat.jumps.is_empty());
        let (down, _) = run(|h| probe(h, 10.0 - 50.0 * (h - 0.9), Aerial, Aerial));
        let peak = down.peak.unwrap();
        assert!(!peak.interior && peak.h == 0.9 && (peak.utility - 10.0).abs() < 1e-12);
        // It falls through 5 % at 1.0 exactly: the grid's end, where U is 5, is not below it.
        assert!(down.crossings.is_empty(), "{:?}", down.crossings);
    }

    #[test]
    fn failed_points_stop_a_search_but_not_the_line() {
        let (found, _) = run(|h| {
            let mut p = probe(h, 6.0 - 2.0e4 * (h - 0.9512).powi(2), Aerial, Aerial);
            if (0.925..0.935).contains(&h) || (0.95..0.9505).contains(&h) {
                p.utility = None;
                p.cot_aslip = None;
                p.aslip = None;
            }
            p
        });
        let peak = found.peak.unwrap();
        assert!((peak.h - 0.9512).abs() <= 2.0 * TOLERANCE, "{peak:?}");
        assert!(found.probes.iter().any(|p| p.utility.is_none()));
    }

    /// Runs `search` on a fresh set of probes of `f` that holds `start`, counting evaluations.
    fn count<T>(
        start: &[f64],
        f: impl Fn(f64) -> Probe,
        search: impl FnOnce(&mut Probes<'_, Infallible>) -> Result<T, Infallible>,
    ) -> (T, usize) {
        let mut n = 0;
        let mut eval = |h: f64| -> Result<Probe, Infallible> {
            n += 1;
            Ok(f(h))
        };
        let mut probes = Probes {
            list: Vec::new(),
            eval: &mut eval,
        };
        for &h in start {
            let Ok(_) = probes.at(h);
        }
        let Ok(out) = search(&mut probes);
        (out, n - start.len())
    }

    #[test]
    fn a_smooth_crossing_takes_fewer_probes_than_bisection() {
        // Level 5, crossed convexly, concavely, and falling: a chord alone would creep up on the
        // first two from one side.
        let hump = |h: f64| 7.0 - 6.0 * ((h - 0.95) / 0.05).powi(2);
        type Line<'a> = &'a dyn Fn(f64) -> f64;
        let cases: [(Line<'_>, f64, f64); 3] = [
            (
                &|h: f64| 0.5 + 1.0e4 * (h - 0.9).powi(2),
                0.9 + 4.5e-4f64.sqrt(),
                0.92,
            ),
            (&hump, 0.95 - 0.05 / 3f64.sqrt(), 0.92),
            (&hump, 0.95 + 0.05 / 3f64.sqrt(), 0.97),
        ];
        for (u, x, lo) in cases {
            let hi = lo + 0.01;
            let (b, n) = count(
                &[lo, hi],
                |h| probe(h, u(h), Aerial, Aerial),
                |p| {
                    let (a, c) = (p.at(lo)?, p.at(hi)?);
                    bisect_level(p, a, c, 5.0)
                },
            );
            assert!(b.hi - b.lo <= TOLERANCE && b.lo <= x && x <= b.hi, "{b:?} vs {x}");
            assert!(n <= 5, "{n} probes at {x}; bisection takes 7");
        }
    }

    #[test]
    fn a_change_to_flight_at_the_apex_is_aimed_where_the_flight_time_vanishes() {
        // The ASLIP is grounded below 0.9437 and lifts off at the apex above it, with a flight
        // time growing linearly from zero; the AASLIP flies throughout.
        let z = 0.943_7;
        let f = |h: f64| {
            let grounded = h < z;
            let mut p = probe(
                h,
                2.0,
                if grounded { Grounded } else { Family::LiftoffAtApex },
                Aerial,
            );
            p.flight_aslip = Some(if grounded { 0.0 } else { 0.4 * (h - z) });
            p
        };
        let (b, n) = count(&[0.94, 0.95, 0.96], f, |p| {
            let (a, c) = (p.at(0.94)?, p.at(0.95)?);
            bisect_family(p, a, c, Model::Aslip)
        });
        assert!(b.hi - b.lo <= TOLERANCE && b.lo < z && z <= b.hi, "{b:?}");
        assert!(n <= 3, "{n} probes; bisection takes 7");
        // Without the flight times (or another kind of change) it bisects, as before.
        let g = |h: f64| Probe {
            flight_aslip: None,
            ..f(h)
        };
        let (b, n) = count(&[0.94, 0.95, 0.96], g, |p| {
            let (a, c) = (p.at(0.94)?, p.at(0.95)?);
            bisect_family(p, a, c, Model::Aslip)
        });
        assert!(b.hi - b.lo <= TOLERANCE && b.lo < z && z <= b.hi, "{b:?}");
        assert_eq!(n, 7);
    }

    #[test]
    fn spans_end_halfway_to_the_first_point_outside() {
        let ps: Vec<Probe> = [(0.1, 0.0), (0.2, 2.0), (0.3, 2.0), (0.4, 0.0), (0.5, 3.0)]
            .iter()
            .map(|&(h, u)| probe(h, u, Aerial, Aerial))
            .collect();
        let s = spans(&ps, |p| p.utility.map(|u| u > 1.0));
        assert_eq!(s.len(), 2);
        assert!((s[0].lo - 0.15).abs() < 1e-12 && (s[0].hi - 0.35).abs() < 1e-12);
        assert!((s[1].lo - 0.45).abs() < 1e-12 && s[1].hi == 0.5);
        assert!(spans(&ps, |_| None).is_empty());
    }
}
