//! IPOPT's gradient-based scaling, applied as a wrapper around the user's problem.

use crate::{EvalResult, Problem};

/// The user's problem with the objective multiplied by `obj_scale` and constraint `j` by
/// `con_scale[j]` (bounds of `g` scaled alike). Variables are not scaled.
pub(crate) struct Scaled<'a, P: ?Sized> {
    pub inner: &'a mut P,
    pub obj_scale: f64,
    /// Private: `jac_scale` and `unit_constraints` are computed from it once.
    con_scale: Vec<f64>,
    lambda_buf: Vec<f64>,
    /// `con_scale` of each Jacobian entry's row (empty when every constraint's scale is 1): one
    /// vectorizable product per entry instead of a lookup through the row.
    jac_scale: Vec<f64>,
    /// Every constraint's scale is 1: the constraints, their Jacobian and the multipliers pass
    /// through unchanged (a product with 1 is exact).
    unit_constraints: bool,
}

impl<'a, P: Problem + ?Sized> Scaled<'a, P> {
    /// Unit scaling.
    pub fn identity(inner: &'a mut P) -> Self {
        let m = inner.num_constraints();
        Self {
            inner,
            obj_scale: 1.0,
            con_scale: vec![1.0; m],
            lambda_buf: vec![0.0; m],
            jac_scale: Vec::new(),
            unit_constraints: true,
        }
    }

    /// IPOPT's `gradient-based` scaling at `x0`: any function whose gradient's max norm exceeds
    /// `max_gradient` is scaled down to it (never up), with a floor of `min_factor`.
    pub fn gradient_based(
        inner: &'a mut P,
        x0: &[f64],
        jac_rows: &[usize],
        max_gradient: f64,
        min_factor: f64,
    ) -> Self {
        let mut s = Self::identity(inner);
        let n = s.inner.num_variables();
        let mut grad = vec![0.0; n];
        if s.inner.gradient(x0, &mut grad).is_ok() {
            let gmax = super::max_abs(&grad);
            if gmax.is_finite() && gmax > max_gradient {
                s.obj_scale = (max_gradient / gmax).max(min_factor);
            }
        }
        let mut vals = vec![0.0; jac_rows.len()];
        if s.inner.jacobian_values(x0, &mut vals).is_ok() {
            let mut rmax = vec![0.0f64; s.con_scale.len()];
            for (&r, v) in jac_rows.iter().zip(&vals) {
                rmax[r] = rmax[r].max(v.abs());
            }
            for (c, r) in s.con_scale.iter_mut().zip(rmax) {
                if r.is_finite() && r > max_gradient {
                    *c = (max_gradient / r).max(min_factor);
                }
            }
        }
        s.unit_constraints = s.con_scale.iter().all(|&c| c == 1.0);
        if !s.unit_constraints {
            s.jac_scale = jac_rows.iter().map(|&r| s.con_scale[r]).collect();
        }
        s
    }

    /// The scale of each constraint (fixed at construction: what passes through follows).
    pub fn con_scale(&self) -> &[f64] {
        &self.con_scale
    }
}

impl<P: Problem + ?Sized> Problem for Scaled<'_, P> {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn bounds(&self, x_lower: &mut [f64], x_upper: &mut [f64], g_lower: &mut [f64], g_upper: &mut [f64]) {
        self.inner.bounds(x_lower, x_upper, g_lower, g_upper);
        for ((l, u), s) in g_lower.iter_mut().zip(g_upper.iter_mut()).zip(&self.con_scale) {
            *l *= s;
            *u *= s;
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.hessian_structure()
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok(self.inner.objective(x)? * self.obj_scale)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        self.inner.gradient(x, grad)?;
        if self.obj_scale != 1.0 {
            grad.iter_mut().for_each(|v| *v *= self.obj_scale);
        }
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.inner.constraints(x, g)?;
        if !self.unit_constraints {
            g.iter_mut().zip(&self.con_scale).for_each(|(v, s)| *v *= s);
        }
        Ok(())
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        self.inner.jacobian_values(x, values)?;
        for (v, &c) in values.iter_mut().zip(&self.jac_scale) {
            *v *= c;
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
        if self.unit_constraints {
            return self
                .inner
                .hessian_values(x, obj_factor * self.obj_scale, lambda, values);
        }
        for ((b, l), s) in self.lambda_buf.iter_mut().zip(lambda).zip(&self.con_scale) {
            *b = l * s;
        }
        self.inner
            .hessian_values(x, obj_factor * self.obj_scale, &self.lambda_buf, values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three constraints over two variables, `g = (100 x0 + x1, x0 − x1, x0 x1)`, and the
    /// objective `f = 50 x0²`: its own derivatives at any `x`, so the scaled ones can be
    /// checked against them. The Hessian's entry (1, 0) reads the multiplier `λ_reads`.
    struct Mixed {
        reads: usize,
    }

    impl Problem for Mixed {
        fn num_variables(&self) -> usize {
            2
        }
        fn num_constraints(&self) -> usize {
            3
        }
        fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
            xl.fill(-10.0);
            xu.fill(10.0);
            gl.copy_from_slice(&[1.0, -2.0, 0.5]);
            gu.copy_from_slice(&[1.0, 3.0, f64::INFINITY]);
        }
        fn initial_point(&self, x: &mut [f64]) {
            x.copy_from_slice(&[1.0, 2.0]);
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)]
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (1, 0)]
        }
        fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
            Ok(50.0 * x[0] * x[0])
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
            g.copy_from_slice(&[100.0 * x[0], 0.0]);
            Ok(())
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
            g.copy_from_slice(&[100.0 * x[0] + x[1], x[0] - x[1], x[0] * x[1]]);
            Ok(())
        }
        fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> EvalResult {
            v.copy_from_slice(&[100.0, 1.0, 1.0, -1.0, x[1], x[0]]);
            Ok(())
        }
        fn hessian_values(&mut self, _: &[f64], s: f64, l: &[f64], h: &mut [f64]) -> EvalResult {
            h.copy_from_slice(&[100.0 * s, l[self.reads]]);
            Ok(())
        }
    }

    fn jac_rows() -> Vec<usize> {
        Mixed { reads: 2 }
            .jacobian_structure()
            .into_iter()
            .map(|(r, _)| r)
            .collect()
    }

    /// With `max_gradient = 10` the objective and constraint 0 (gradients 100) are scaled by
    /// 0.1, constraints 1 and 2 keep 1 (gradients ≤ 2 at `x0 = (1, 2)`): every callback
    /// scales exactly the scaled rows, also the Hessian's multipliers.
    #[test]
    fn mixed_factors_scale_only_their_rows() {
        let x0 = [1.0, 2.0];
        let mut p = Mixed { reads: 2 };
        let mut s = Scaled::gradient_based(&mut p, &x0, &jac_rows(), 10.0, 1e-8);
        assert_eq!(s.obj_scale, 0.1);
        assert_eq!(s.con_scale(), &[0.1, 1.0, 1.0]);
        assert!(!s.unit_constraints);
        let x = [0.5, -3.0];
        let mut g = [0.0; 3];
        s.constraints(&x, &mut g).unwrap();
        let mut g_raw = [0.0; 3];
        Mixed { reads: 2 }.constraints(&x, &mut g_raw).unwrap();
        assert_eq!(g, [g_raw[0] * 0.1, g_raw[1], g_raw[2]]);
        let mut j = [0.0; 6];
        s.jacobian_values(&x, &mut j).unwrap();
        let mut j_raw = [0.0; 6];
        Mixed { reads: 2 }.jacobian_values(&x, &mut j_raw).unwrap();
        assert_eq!(
            j,
            [
                j_raw[0] * 0.1,
                j_raw[1] * 0.1,
                j_raw[2],
                j_raw[3],
                j_raw[4],
                j_raw[5]
            ]
        );
        let (mut gl, mut gu) = ([0.0; 3], [0.0; 3]);
        s.bounds(&mut [0.0; 2], &mut [0.0; 2], &mut gl, &mut gu);
        assert_eq!(gl, [0.1, -2.0, 0.5]);
        assert_eq!(gu, [0.1, 3.0, f64::INFINITY]);
        // The multiplier of the Hessian's entry (1, 0) is constraint 2's (scale 1); the
        // objective factor carries `obj_scale`.
        let mut h = [0.0; 2];
        s.hessian_values(&x, 1.0, &[4.0, 5.0, 6.0], &mut h).unwrap();
        assert_eq!(h, [100.0 * 0.1, 6.0]);
        // A scaled constraint's multiplier is scaled: the same problem with the entry (1, 0)
        // reading `λ_0` instead.
        let mut q = Mixed { reads: 0 };
        let mut s = Scaled::gradient_based(&mut q, &x0, &jac_rows(), 10.0, 1e-8);
        s.hessian_values(&x, 1.0, &[4.0, 5.0, 6.0], &mut h).unwrap();
        assert_eq!(h, [100.0 * 0.1, 4.0 * 0.1]);
    }

    /// With every factor 1 everything passes through unchanged (the pass-through flag's
    /// path), the objective's own scale still applied.
    #[test]
    fn unit_factors_pass_through() {
        let x0 = [1.0, 2.0];
        let mut p = Mixed { reads: 2 };
        // Constraint 0's gradient is 100: below the threshold 200, so every factor is 1, and
        // so is the objective's.
        let mut s = Scaled::gradient_based(&mut p, &x0, &jac_rows(), 200.0, 1e-8);
        assert_eq!(s.obj_scale, 1.0);
        assert_eq!(s.con_scale(), &[1.0; 3]);
        assert!(s.unit_constraints && s.jac_scale.is_empty());
        let x = [0.5, -3.0];
        let (mut g, mut g_raw) = ([0.0; 3], [0.0; 3]);
        s.constraints(&x, &mut g).unwrap();
        Mixed { reads: 2 }.constraints(&x, &mut g_raw).unwrap();
        assert_eq!(g, g_raw);
        let (mut j, mut j_raw) = ([0.0; 6], [0.0; 6]);
        s.jacobian_values(&x, &mut j).unwrap();
        Mixed { reads: 2 }.jacobian_values(&x, &mut j_raw).unwrap();
        assert_eq!(j, j_raw);
        let mut h = [0.0; 2];
        s.hessian_values(&x, 2.0, &[4.0, 5.0, 6.0], &mut h).unwrap();
        assert_eq!(h, [200.0, 6.0]);
        // Only the objective scaled (its gradient 200 at `(2, 2)`, the constraints' ≤ 100): the
        // constraints still pass through.
        let mut s2 = Scaled::gradient_based(&mut p, &[2.0, 2.0], &jac_rows(), 150.0, 1e-8);
        assert_eq!(s2.obj_scale, 0.75);
        assert!(s2.unit_constraints);
        s2.hessian_values(&x, 1.0, &[4.0, 5.0, 6.0], &mut h).unwrap();
        assert_eq!(h, [75.0, 6.0]);
        let mut gr = [0.0; 2];
        s2.gradient(&x, &mut gr).unwrap();
        assert_eq!(gr, [50.0 * 0.75, 0.0]);
        s2.constraints(&x, &mut g).unwrap();
        assert_eq!(g, g_raw);
    }
}
