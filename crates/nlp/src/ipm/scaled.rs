//! IPOPT's gradient-based scaling, applied as a wrapper around the user's problem.

use crate::{EvalResult, Problem};

/// The user's problem with the objective multiplied by `obj_scale` and constraint `j` by
/// `con_scale[j]` (bounds of `g` scaled alike). Variables are not scaled.
pub(crate) struct Scaled<'a, P: ?Sized> {
    pub inner: &'a mut P,
    pub obj_scale: f64,
    pub con_scale: Vec<f64>,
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
