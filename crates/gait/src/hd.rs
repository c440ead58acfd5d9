//! A lean second-order forward-mode number for the derivative hot path.
//!
//! `num-dual`'s `Dual2Vec` computes the same value, gradient and Hessian (and is used to check
//! this type in the tests), but its derivative parts are `Option`-wrapped matrices that the
//! compiler does not keep in registers, and it always works on every variable. This number
//! carries a gradient over all `NG` variables of a collocation point and the lower triangle of
//! the Hessian over the first `NH` of them (the ones the outputs depend on nonlinearly; the
//! Hessian block of the others is zero), and it tracks how many leading variables it depends
//! on: the leg geometry depends on the first two to four variables only, and for the ASLIP the
//! torque is a constant, so most operations touch a small corner of the arrays.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::physics::Scalar;

/// Number of gradient entries (every variable of a point).
pub(crate) const NG: usize = 10;
/// Size of the Hessian block (the leading, nonlinear, variables).
pub(crate) const NH: usize = 7;
/// Entries of the packed lower triangle of an `NH × NH` block.
pub(crate) const NT: usize = NH * (NH + 1) / 2;

/// Position of Hessian entry `(a, b)`, `b ≤ a`, in a packed lower triangle.
#[inline(always)]
pub(crate) const fn packed(a: usize, b: usize) -> usize {
    a * (a + 1) / 2 + b
}

/// Value, gradient and packed lower triangle of the leading Hessian block.
///
/// Invariant: every gradient entry `k ≥ n` and every Hessian entry in a row `a ≥ n` is zero,
/// so the operations only work on the first `n` variables (rounded up to a width class, for
/// straight-line kernels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hd {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub g: [f64; NG],
    /// Hessian, lower triangle packed by [`packed`].
    pub h: [f64; NT],
    /// The number depends on variables `0..n` only.
    n: usize,
    /// Whether the Hessian may be nonzero (`false`: a constant or affine number, whose Hessian
    /// is exactly zero, so that products skip its terms).
    curved: bool,
}

/// Run `$kernel::<K>(args)` with `K` the smallest width class holding `$n` variables: the
/// kernels' loops then have constant trip counts and unroll into straight-line code.
macro_rules! by_width {
    ($n:expr, $kernel:ident($($arg:expr),*)) => {
        by_width!($n, $kernel[]($($arg),*))
    };
    ($n:expr, $kernel:ident[$($extra:expr),*]($($arg:expr),*)) => {
        match $n {
            0..=2 => $kernel::<2, $($extra),*>($($arg),*),
            3..=4 => $kernel::<4, $($extra),*>($($arg),*),
            5..=6 => $kernel::<6, $($extra),*>($($arg),*),
            7 => $kernel::<7, $($extra),*>($($arg),*),
            _ => $kernel::<NG, $($extra),*>($($arg),*),
        }
    };
}

/// Hessian rows of a width class.
#[inline(always)]
const fn rows(k: usize) -> usize {
    if k < NH {
        k
    } else {
        NH
    }
}

/// `out = s · o` on the first `K` variables (`out` holds zeros beyond them); `SC` / `OC`:
/// whether `s` / `o` is curved. The Hessian terms of an uncurved factor are exact zeros that
/// lead the sum, so leaving them out changes no rounding.
#[inline(always)]
fn mul_k<const K: usize, const SC: bool, const OC: bool>(s: &Hd, o: &Hd, out: &mut Hd) {
    for a in 0..K {
        out.g[a] = s.g[a] * o.re + o.g[a] * s.re;
    }
    for a in 0..rows(K) {
        for b in 0..=a {
            let k = packed(a, b);
            let cross = s.g[a] * o.g[b];
            out.h[k] = match (SC, OC) {
                (true, true) => s.h[k] * o.re + o.h[k] * s.re + cross + o.g[a] * s.g[b],
                (true, false) => s.h[k] * o.re + cross + o.g[a] * s.g[b],
                (false, true) => o.h[k] * s.re + cross + o.g[a] * s.g[b],
                (false, false) => cross + o.g[a] * s.g[b],
            };
        }
    }
}

/// `x ← x + s o` on the first `K` variables.
#[inline(always)]
fn add_scaled_k<const K: usize>(x: &mut Hd, o: &Hd, s: f64) {
    for a in 0..K {
        x.g[a] += s * o.g[a];
    }
    for k in 0..packed(rows(K), 0) {
        x.h[k] += s * o.h[k];
    }
}

/// `x ← s x` on the first `K` variables.
#[inline(always)]
fn scale_k<const K: usize>(x: &mut Hd, s: f64) {
    for a in 0..K {
        x.g[a] *= s;
    }
    for k in 0..packed(rows(K), 0) {
        x.h[k] *= s;
    }
}

/// `x ← f(x)` given `f'` and `f''`, on the first `K` variables (the value is set by the caller).
#[inline(always)]
fn chain_k<const K: usize>(x: &mut Hd, f1: f64, f2: f64) {
    for a in 0..rows(K) {
        let ga = f2 * x.g[a];
        for b in 0..=a {
            let k = packed(a, b);
            x.h[k] = f1 * x.h[k] + ga * x.g[b];
        }
    }
    for a in 0..K {
        x.g[a] *= f1;
    }
}

impl Hd {
    /// A constant.
    #[inline(always)]
    pub fn constant(re: f64) -> Self {
        Self {
            re,
            g: [0.0; NG],
            h: [0.0; NT],
            n: 0,
            curved: false,
        }
    }

    /// Variable number `i < NG` with value `re`.
    #[inline(always)]
    pub fn variable(re: f64, i: usize) -> Self {
        let mut v = Self::constant(re);
        v.g[i] = 1.0;
        v.n = i + 1;
        v
    }

    /// `f(self)` given `f`, `f'` and `f''` at `self.re`.
    #[inline(always)]
    fn chain(mut self, f0: f64, f1: f64, f2: f64) -> Self {
        self.re = f0;
        by_width!(self.n, chain_k(&mut self, f1, f2));
        self.curved |= self.n > 0;
        self
    }

    /// Scale every part by `s`.
    #[inline(always)]
    fn scaled(mut self, s: f64) -> Self {
        self.re *= s;
        by_width!(self.n, scale_k(&mut self, s));
        self
    }

    /// `self + s o`.
    #[inline(always)]
    fn add_scaled(mut self, o: &Self, s: f64) -> Self {
        self.re += s * o.re;
        by_width!(o.n, add_scaled_k(&mut self, o, s));
        self.n = self.n.max(o.n);
        self.curved |= o.curved;
        self
    }
}

impl Add for Hd {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.add_scaled(&o, 1.0)
    }
}

impl Sub for Hd {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.add_scaled(&o, -1.0)
    }
}

impl Mul for Hd {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        // A constant factor scales; an exact zero one (the ASLIP's torque) ends the chain,
        // unless the other value is not finite: then the product must not be (as in `f64`).
        if o.n == 0 {
            return if o.re == 0.0 && self.re.is_finite() {
                o
            } else {
                self.scaled(o.re)
            };
        }
        if self.n == 0 {
            return if self.re == 0.0 && o.re.is_finite() {
                self
            } else {
                o.scaled(self.re)
            };
        }
        let mut out = Self::constant(self.re * o.re);
        out.n = self.n.max(o.n);
        out.curved = true;
        match (self.curved, o.curved) {
            (true, true) => by_width!(out.n, mul_k[true, true](&self, &o, &mut out)),
            (true, false) => by_width!(out.n, mul_k[true, false](&self, &o, &mut out)),
            (false, true) => by_width!(out.n, mul_k[false, true](&self, &o, &mut out)),
            (false, false) => by_width!(out.n, mul_k[false, false](&self, &o, &mut out)),
        }
        out
    }
}

impl Div for Hd {
    type Output = Self;
    // a / b = a · (1/b): the reciprocal carries the quotient's derivatives.
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

impl Neg for Hd {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.scaled(-1.0)
    }
}

impl Add<f64> for Hd {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}

impl Sub<f64> for Hd {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}

impl Mul<f64> for Hd {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.scaled(o)
    }
}

impl Div<f64> for Hd {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self.scaled(1.0 / o)
    }
}

impl AddAssign for Hd {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl SubAssign for Hd {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl MulAssign for Hd {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl From<f64> for Hd {
    #[inline(always)]
    fn from(re: f64) -> Self {
        Self::constant(re)
    }
}

impl Scalar for Hd {
    #[inline(always)]
    fn sqrt(&self) -> Self {
        let s = self.re.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.re))
    }

    #[inline(always)]
    fn recip(&self) -> Self {
        let r = 1.0 / self.re;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcg::Lcg;
    use num_dual::Dual2SVec64;

    /// A function using every operation, with some arguments constant and some reused, so that
    /// operands of every width meet.
    fn f<D: Scalar>(v: &[D; NG], c: f64) -> D {
        let a = v[0] * v[1] + v[2] / v[3] - v[4] * c;
        let b = (v[5] * v[5] + v[0] * v[0] + 1.0).sqrt() * v[6] - D::from(c) * v[1];
        let k = D::from(c) * D::from(2.0) + v[7];
        let mut e = (a * b + k).recip() * v[8] + -(v[9] * a) - v[2] / 3.0;
        e += b * b;
        e -= a;
        e *= v[1] - 0.5;
        let z = D::from(c) - v[8] * v[9] * b;
        // An exact zero factor (the ASLIP's torque) on either side.
        let zero = D::from(0.0) * b + a * D::from(0.0);
        e * z + k * a - v[0] * v[6] / (v[6] + 4.0) + zero * e
    }

    #[test]
    fn matches_num_dual_on_random_points() {
        let mut rng = Lcg(11);
        for _ in 0..50 {
            let x: Vec<f64> = (0..NG).map(|_| rng.next(0.3, 1.5)).collect();
            let c = rng.next(-2.0, 2.0);
            // Some variables held constant, to exercise the constant shortcuts.
            let fixed: Vec<bool> = (0..NG).map(|_| rng.next(0.0, 1.0) < 0.25).collect();
            let hv: [Hd; NG] = std::array::from_fn(|i| {
                if fixed[i] {
                    Hd::constant(x[i])
                } else {
                    Hd::variable(x[i], i)
                }
            });
            let dv: [Dual2SVec64<NG>; NG] = std::array::from_fn(|i| {
                if fixed[i] {
                    Dual2SVec64::from_re(x[i])
                } else {
                    Dual2SVec64::from_re(x[i]).derivative(i)
                }
            });
            let (a, b) = (f(&hv, c), f(&dv, c));
            let close = |p: f64, q: f64| assert!((p - q).abs() <= 1e-12 * (1.0 + q.abs()), "{p} vs {q}");
            close(a.re, b.re);
            let g = |i: usize| b.v1.0.as_ref().map_or(0.0, |m| m[i]);
            let h = |i: usize, j: usize| b.v2.0.as_ref().map_or(0.0, |m| m[(i, j)]);
            for i in 0..NG {
                close(a.g[i], g(i));
            }
            for i in 0..NH {
                for j in 0..=i {
                    close(a.h[packed(i, j)], h(i, j));
                }
            }
        }
    }

    /// A product with an exact zero constant is zero, without touching the derivatives, but
    /// stays non-finite when the other factor's value is, as an `f64` product would.
    #[test]
    fn zero_constant_products_keep_non_finite_values() {
        let zero = Hd::constant(0.0);
        let x = Hd::variable(2.0, 1);
        let z = x * zero;
        assert_eq!(z.re, 0.0);
        assert!(z.g.iter().chain(&z.h).all(|&v| v == 0.0));
        for bad in [f64::NAN, f64::INFINITY] {
            let b = Hd::variable(bad, 1);
            assert!(!(b * zero).re.is_finite(), "{bad} · 0");
            assert!(!(zero * b).re.is_finite(), "0 · {bad}");
            assert!(!(Hd::constant(bad) * zero).re.is_finite());
        }
    }
}
