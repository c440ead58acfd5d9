//! The starting iterate: the primal point pushed into the interior, the bound multipliers and
//! the least-squares constraint multipliers (IPOPT's `IpDefaultIterateInitializer` and
//! `IpLeastSquareMults`).

// Index loops over several parallel arrays read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::iterate::{evaluate_fg, Iterate};
use super::max_abs;
use super::newton::NewtonSystem;
use super::perturbation::Perturbation;
use crate::kkt::KktSolver;
use crate::{Problem, Statistics};

/// Where a run starts.
pub(crate) struct InitialIterate<'s> {
    pub x: &'s [f64],
    /// Slacks of the inequality constraints (`None`: from `g(x)`).
    pub s: Option<&'s [f64]>,
    /// Constraint multipliers (`None`: least-squares estimate).
    pub lambda: Option<&'s [f64]>,
    /// Bound multipliers over `w = (x, s)` (`None`: IPOPT's `bound_mult_init_val = 1`).
    pub z_lower: Option<&'s [f64]>,
    pub z_upper: Option<&'s [f64]>,
    pub mu: Option<f64>,
    /// Relative push of the start into the interior.
    pub bound_push: f64,
}

/// Moves `v` into the interior of `[l, u]` as IPOPT's `bound_push`/`bound_frac` do.
fn push_into(v: f64, l: f64, u: f64, hl: bool, hu: bool, push: f64, frac: f64) -> f64 {
    let mut v = v;
    if hl && hu {
        let pl = (push * l.abs().max(1.0)).min(frac * (u - l));
        let pu = (push * u.abs().max(1.0)).min(frac * (u - l));
        v = v.max(l + pl).min(u - pu);
        if !(v > l && v < u) {
            v = 0.5 * (l + u);
        }
    } else if hl {
        v = v.max(l + push * l.abs().max(1.0));
    } else if hu {
        v = v.min(u - push * u.abs().max(1.0));
    }
    v
}

/// The primal point `w = (x, s)` of `start` inside the bounds; the slacks start from `g(x)`,
/// evaluated into `g` (work space), unless given. `false` if `g(x)` cannot be evaluated.
pub(crate) fn primal_point<P: Problem + ?Sized>(
    p: &mut P,
    stats: &mut Statistics,
    it: &mut Iterate,
    start: &InitialIterate,
    bound_frac: f64,
    g: &mut [f64],
) -> bool {
    let lay = it.lay;
    let n = lay.n;
    let b = &it.bounds;
    let frac = bound_frac.min(start.bound_push.max(1e-12));
    // `v` pushed into the bounds of component `i` of `w`.
    let push = |i: usize, v: f64| {
        push_into(
            v,
            b.lower[i],
            b.upper[i],
            b.has_lower[i],
            b.has_upper[i],
            start.bound_push,
            frac,
        )
    };
    for i in 0..n {
        it.w[i] = if lay.fixed[i] {
            lay.x_lower[i]
        } else {
            push(i, if start.x[i].is_finite() { start.x[i] } else { 0.0 })
        };
    }
    if evaluate_fg(p, stats, it.print_failures, &it.w, n, g).is_none() {
        return false;
    }
    for (k, &j) in lay.ineq.iter().enumerate() {
        let i = n + k;
        it.w[i] = push(i, start.s.map_or(g[j], |s| s[k]));
    }
    true
}

/// The bound multipliers of `start` at barrier parameter `mu`: given ones kept but strictly
/// positive, else 1.
pub(crate) fn bound_multipliers(it: &mut Iterate, start: &InitialIterate, mu: f64) {
    for i in 0..it.nw() {
        let (hl, hu) = (it.bounds.has_lower[i], it.bounds.has_upper[i]);
        let floor = mu * 1e-3;
        it.zl[i] = if hl {
            start.z_lower.map_or(1.0, |z| z[i].max(floor))
        } else {
            0.0
        };
        it.zu[i] = if hu {
            start.z_upper.map_or(1.0, |z| z[i].max(floor))
        } else {
            0.0
        };
    }
}

/// IPOPT's least-squares estimate of `λ` from `[I Ãᵀ; Ã 0]`, dropped (`λ = 0`) if larger
/// than `max`.
pub(crate) fn least_squares_multipliers<K: KktSolver + ?Sized>(
    it: &mut Iterate,
    newton: &mut NewtonSystem<'_, K>,
    stats: &mut Statistics,
    max: f64,
) {
    it.lam.fill(0.0);
    estimate_multipliers(it, newton, stats, max);
    // After λ's last change, whichever way the estimate ended.
    it.invalidate();
}

/// Sets `it.lam` to the least-squares estimate if it can be computed and is at most `max`;
/// otherwise it is left at zero and counted in `stats.multiplier_estimates_dropped`.
fn estimate_multipliers<K: KktSolver + ?Sized>(
    it: &mut Iterate,
    newton: &mut NewtonSystem<'_, K>,
    stats: &mut Statistics,
    max: f64,
) {
    if it.lay.m > 0 && !estimate_into(it, newton, stats, max) {
        stats.multiplier_estimates_dropped += 1;
    }
}

/// The estimate of [`estimate_multipliers`]; `false` if it was dropped.
fn estimate_into<K: KktSolver + ?Sized>(
    it: &mut Iterate,
    newton: &mut NewtonSystem<'_, K>,
    stats: &mut Statistics,
    max: f64,
) -> bool {
    let (n, m, nw) = (it.lay.n, it.lay.m, it.nw());
    let none = Perturbation {
        delta_w: 0.0,
        delta_c: 0.0,
    };
    newton.assemble(it, none, true, stats);
    let ok = match newton.factorize(it, stats) {
        Ok(inertia) => inertia.positive == nw && inertia.negative == m,
        Err(_) => false,
    };
    if !ok {
        return false;
    }
    for i in 0..nw {
        let gf = if i < n { it.grad[i] } else { 0.0 };
        newton.rhs[i] = -(gf - it.zl[i] + it.zu[i]);
        if i < n && it.lay.fixed[i] {
            newton.rhs[i] = 0.0;
        }
    }
    newton.rhs[nw..].fill(0.0);
    if newton.solve_refined(it, stats).is_err() {
        return false;
    }
    let big = max_abs(&newton.sol[nw..]);
    if !(big.is_finite() && big <= max) {
        return false;
    }
    it.lam.copy_from_slice(&newton.sol[nw..]);
    true
}
