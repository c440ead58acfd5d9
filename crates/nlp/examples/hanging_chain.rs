//! A hanging chain, solved with `nlp`, its derivatives written once with [`nlp::Triplets`].
//!
//! A chain of `N` rigid links of length `l` hangs between the points `(0, 0)` and `(a, 0)`,
//! `a < N l`. Its joints `p₁ … p_{N−1}` (the variables; `p₀`, `p_N` are the ends) come to rest
//! where its potential energy is least:
//!
//! ```text
//!   min  l Σⱼ yⱼ   s.t.  |p_k − p_{k−1}|² = l²,  k = 1 … N
//! ```
//!
//! (each link weighs `l` and sits at the mean height of its two joints). The minimizer is
//! known: the horizontal tension `H` is the same in every link and the vertical one grows by a
//! link's weight at every joint, so the slopes are `tan θ_k = (k − (N + 1)/2) l / H`, with `H`
//! the one value for which the links span `a`. [`catenary`] computes it by bisection, and
//! `cargo test -p aaslip-nlp --example hanging_chain` checks the solver against it.
//!
//! Run with `cargo run -p aaslip-nlp --example hanging_chain`.

use nlp::{Entries, EvalResult, Options, OptionsError, Problem, Solution, Status, Triplets};

/// The chain's shape: `links` links of length `link` between `(0, 0)` and `(span, 0)`.
#[derive(Debug, Clone, Copy)]
struct Chain {
    links: usize,
    link: f64,
    span: f64,
}

impl Chain {
    /// Index of coordinate `c` (0: x, 1: y) of joint `j`, `None` for the fixed ends.
    fn var(self, j: usize, c: usize) -> Option<usize> {
        (1..self.links).contains(&j).then(|| 2 * (j - 1) + c)
    }

    /// Joint `j` at the point `x`.
    fn joint(self, x: &[f64], j: usize) -> (f64, f64) {
        match (self.var(j, 0), self.var(j, 1)) {
            (Some(i), Some(k)) => (x[i], x[k]),
            _ if j == 0 => (0.0, 0.0),
            _ => (self.span, 0.0),
        }
    }

    /// The Jacobian of the link constraints: row `k − 1` involves joints `k − 1` and `k`.
    fn jacobian(self, x: &[f64], jac: &mut Entries<'_>) {
        for k in 1..=self.links {
            let ((x0, y0), (x1, y1)) = (self.joint(x, k - 1), self.joint(x, k));
            let d = [2.0 * (x1 - x0), 2.0 * (y1 - y0)];
            for (j, sign) in [(k - 1, -1.0), (k, 1.0)] {
                for (c, dc) in d.iter().enumerate() {
                    if let Some(i) = self.var(j, c) {
                        jac.add(k - 1, i, sign * dc);
                    }
                }
            }
        }
    }

    /// The Hessian of the Lagrangian: the objective is linear, each constraint contributes
    /// `2 λ_k` on its joints' diagonal and `−2 λ_k` between them (diagonal repeats are merged).
    fn hessian(self, lambda: &[f64], hess: &mut Entries<'_>) {
        for k in 1..=self.links {
            let w = 2.0 * lambda[k - 1];
            for c in 0..2 {
                let (a, b) = (self.var(k - 1, c), self.var(k, c));
                for i in [a, b].into_iter().flatten() {
                    hess.add(i, i, w);
                }
                if let (Some(a), Some(b)) = (a, b) {
                    hess.add(b, a, -w);
                }
            }
        }
    }
}

/// The chain as a [`Problem`].
struct HangingChain {
    chain: Chain,
    jac: Triplets,
    hess: Triplets,
}

impl HangingChain {
    fn new(chain: Chain) -> Self {
        // The positions do not depend on the point or the multipliers: record them anywhere.
        let x = vec![0.0; 2 * (chain.links - 1)];
        Self {
            chain,
            jac: Triplets::general(|j| chain.jacobian(&x, j)),
            hess: Triplets::lower_triangle(|h| chain.hessian(&vec![0.0; chain.links], h)),
        }
    }
}

impl Problem for HangingChain {
    fn num_variables(&self) -> usize {
        2 * (self.chain.links - 1)
    }

    fn num_constraints(&self) -> usize {
        self.chain.links
    }

    fn bounds(&self, x_lower: &mut [f64], x_upper: &mut [f64], g_lower: &mut [f64], g_upper: &mut [f64]) {
        x_lower.fill(f64::NEG_INFINITY);
        x_upper.fill(f64::INFINITY);
        g_lower.fill(self.chain.link * self.chain.link);
        g_upper.fill(self.chain.link * self.chain.link);
    }

    fn initial_point(&self, x: &mut [f64]) {
        // Evenly spaced, sagging on a half sine wave.
        let Chain { links, span, .. } = self.chain;
        for j in 1..links {
            let t = j as f64 / links as f64;
            x[2 * (j - 1)] = t * span;
            x[2 * (j - 1) + 1] = -0.5 * (std::f64::consts::PI * t).sin();
        }
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jac.structure().to_vec()
    }

    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.hess.structure().to_vec()
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok(self.chain.link * x.iter().skip(1).step_by(2).sum::<f64>())
    }

    fn gradient(&mut self, _x: &[f64], grad: &mut [f64]) -> EvalResult {
        for (i, g) in grad.iter_mut().enumerate() {
            *g = if i % 2 == 1 { self.chain.link } else { 0.0 };
        }
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        for (k, gk) in g.iter_mut().enumerate() {
            let ((x0, y0), (x1, y1)) = (self.chain.joint(x, k), self.chain.joint(x, k + 1));
            *gk = (x1 - x0).powi(2) + (y1 - y0).powi(2);
        }
        Ok(())
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        let chain = self.chain;
        self.jac.fill(values, |j| chain.jacobian(x, j))
    }

    fn hessian_values(
        &mut self,
        _x: &[f64],
        _obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        let chain = self.chain;
        self.hess.fill(values, |h| chain.hessian(lambda, h))
    }
}

/// The exact resting chain: its joints (as the solver's `x`), its energy and the constraint
/// multipliers `λ_k = T_k / (2 l)` (`T_k` the tension of link `k`).
fn catenary(chain: Chain) -> (Vec<f64>, f64, Vec<f64>) {
    let Chain { links, link, span } = chain;
    // slope[k] = tan θ of link k + 1 for s = l / H.
    let slope = |s: f64, k: usize| (k as f64 + 1.0 - (links as f64 + 1.0) / 2.0) * s;
    let reach = |s: f64| (0..links).map(|k| link / slope(s, k).hypot(1.0)).sum::<f64>();
    let (mut lo, mut hi) = (0.0, 1.0);
    while reach(hi) > span {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if reach(mid) > span {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    let (mut x, mut p) = (Vec::new(), (0.0, 0.0));
    for k in 0..links - 1 {
        let t = slope(s, k);
        p = (p.0 + link / t.hypot(1.0), p.1 + link * t / t.hypot(1.0));
        x.extend([p.0, p.1]);
    }
    let energy = link * x.iter().skip(1).step_by(2).sum::<f64>();
    let lambda = (0..links).map(|k| slope(s, k).hypot(1.0) / (2.0 * s)).collect();
    (x, energy, lambda)
}

/// Twenty links of length 0.1 between points 1 apart.
const CHAIN: Chain = Chain {
    links: 20,
    link: 0.1,
    span: 1.0,
};

fn solve(print_log: bool) -> Result<Solution, OptionsError> {
    let options = Options {
        print_log,
        ..Options::default()
    };
    nlp::solve(&mut HangingChain::new(CHAIN), &options)
}

fn main() {
    let solution = match solve(true) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("options: {e}");
            std::process::exit(1);
        }
    };
    let (_, energy, _) = catenary(CHAIN);
    println!("status:       {}", solution.status);
    println!("energy:       {:.12} (exact {energy:.12})", solution.objective);
    println!("iterations:   {}", solution.stats.iterations);
    println!("lowest joint: y = {:.8}", solution.x[CHAIN.links - 1]);
    if solution.status != Status::Optimal {
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nlp::check::{check_derivatives, CheckSettings};

    #[test]
    fn derivatives_match_finite_differences() {
        let mut problem = HangingChain::new(CHAIN);
        let mut x = vec![0.0; problem.num_variables()];
        problem.initial_point(&mut x);
        let report = check_derivatives(&mut problem, &x, &CheckSettings::default()).unwrap();
        assert!(report.passed(), "{report}");
    }

    #[test]
    fn the_solver_finds_the_catenary() {
        let (x, energy, lambda) = catenary(CHAIN);
        let solution = solve(false).unwrap();
        assert_eq!(solution.status, Status::Optimal);
        assert!(
            (solution.objective - energy).abs() < 1e-9 * energy.abs(),
            "energy {} against {energy}",
            solution.objective
        );
        for (i, (found, exact)) in solution.x.iter().zip(&x).enumerate() {
            assert!((found - exact).abs() < 1e-7, "x[{i}] = {found} against {exact}");
        }
        for (k, (found, exact)) in solution.lambda.iter().zip(&lambda).enumerate() {
            assert!(
                (found - exact).abs() < 1e-6 * exact,
                "lambda[{k}] = {found} against {exact}"
            );
        }
    }
}
