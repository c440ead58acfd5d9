//! A lean second-order forward-mode number for the Hessian hot path.
//!
//! `num-dual`'s `Dual2Vec` computes the same value, gradient and Hessian (and is used to check
//! this type in the tests), but its derivative parts are `Option`-wrapped matrices that the
//! compiler does not keep in registers; this plain-array version with only the lower triangle
//! computed is several times faster for the 6–7 variables of a collocation point, which makes
//! the Hessian callback cheap enough for millisecond solves.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::physics::Scalar;

/// Value, gradient and (lower triangle of the) Hessian with respect to `N` variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hd<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub g: [f64; N],
    /// Hessian; only entries `h[a][b]` with `b ≤ a` are meaningful.
    pub h: [[f64; N]; N],
}

impl<const N: usize> Hd<N> {
    /// A constant.
    #[inline(always)]
    pub fn constant(re: f64) -> Self {
        Self {
            re,
            g: [0.0; N],
            h: [[0.0; N]; N],
        }
    }

    /// Variable number `i` with value `re`.
    #[inline(always)]
    pub fn variable(re: f64, i: usize) -> Self {
        let mut v = Self::constant(re);
        v.g[i] = 1.0;
        v
    }

    /// `f(self)` given `f`, `f'` and `f''` at `self.re`.
    #[inline(always)]
    fn chain(&self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut out = Self::constant(f0);
        for a in 0..N {
            out.g[a] = f1 * self.g[a];
            let ga = f2 * self.g[a];
            for b in 0..=a {
                out.h[a][b] = f1 * self.h[a][b] + ga * self.g[b];
            }
        }
        out
    }

    /// Scale every part by `s`.
    #[inline(always)]
    fn scaled(&self, s: f64) -> Self {
        let mut out = *self;
        out.re *= s;
        for a in 0..N {
            out.g[a] *= s;
            for b in 0..=a {
                out.h[a][b] *= s;
            }
        }
        out
    }
}

impl<const N: usize> Add for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for a in 0..N {
            self.g[a] += o.g[a];
            for b in 0..=a {
                self.h[a][b] += o.h[a][b];
            }
        }
        self
    }
}

impl<const N: usize> Sub for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for a in 0..N {
            self.g[a] -= o.g[a];
            for b in 0..=a {
                self.h[a][b] -= o.h[a][b];
            }
        }
        self
    }
}

impl<const N: usize> Mul for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut out = Self::constant(self.re * o.re);
        for a in 0..N {
            out.g[a] = self.g[a] * o.re + o.g[a] * self.re;
            for b in 0..=a {
                out.h[a][b] =
                    self.h[a][b] * o.re + o.h[a][b] * self.re + self.g[a] * o.g[b] + o.g[a] * self.g[b];
            }
        }
        out
    }
}

impl<const N: usize> Div for Hd<N> {
    type Output = Self;
    // a / b = a · (1/b): the reciprocal carries the quotient's derivatives.
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

impl<const N: usize> Neg for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.scaled(-1.0)
    }
}

impl<const N: usize> Add<f64> for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}

impl<const N: usize> Sub<f64> for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}

impl<const N: usize> Mul<f64> for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.scaled(o)
    }
}

impl<const N: usize> Div<f64> for Hd<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self.scaled(1.0 / o)
    }
}

impl<const N: usize> AddAssign for Hd<N> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const N: usize> SubAssign for Hd<N> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<const N: usize> MulAssign for Hd<N> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const N: usize> From<f64> for Hd<N> {
    #[inline(always)]
    fn from(re: f64) -> Self {
        Self::constant(re)
    }
}

impl<const N: usize> Scalar for Hd<N> {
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
