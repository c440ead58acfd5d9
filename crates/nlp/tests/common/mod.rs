//! Shared helpers of the integration tests: a compact way to write small test problems with
//! exact hand derivatives ([`Def`], their sparse derivatives written once with
//! [`nlp::Triplets`]), an adapter implementing [`nlp::Problem`] for them, and the checks every
//! Hock–Schittkowski test runs.
#![allow(dead_code, clippy::needless_range_loop)]

pub mod hs_problems;
pub mod ocp;

use nlp::check::{check_derivatives, CheckSettings};
use nlp::{
    Entries, EvalError, EvalResult, LinearSolverKind, Options, Problem, Solution, Solver, Status, Triplets,
};

/// No bound.
pub const INF: f64 = f64::INFINITY;

/// A published optimal objective value.
#[derive(Debug, Clone, Copy)]
pub enum Published {
    /// Known exactly (integer, rational or closed form).
    Exact(f64),
    /// Published as a decimal with the given digits only.
    Digits(&'static str),
}

impl Published {
    /// The value.
    pub fn value(self) -> f64 {
        match self {
            Published::Exact(v) => v,
            Published::Digits(s) => s.parse().expect("published value must be a decimal"),
        }
    }

    /// How close a computed objective must be: `1e-6` relative (`1e-6` absolute at 0), widened
    /// to one unit of the last published digit when the value was published with fewer digits
    /// than that (so agreement is asked to the digits given, never beyond them).
    pub fn tolerance(self) -> f64 {
        let v = self.value();
        let base = if v == 0.0 { 1e-6 } else { 1e-6 * v.abs() };
        match self {
            Published::Exact(_) => base,
            Published::Digits(s) => {
                let decimals = s.split('.').nth(1).map_or(0, str::len);
                base.max(10f64.powi(-(decimals as i32)))
            }
        }
    }
}

/// Objective value (`x`).
pub type ObjFn = fn(&[f64]) -> f64;
/// Dense gradient into the zeroed slice.
pub type GradFn = fn(&[f64], &mut [f64]);
/// Constraint values.
pub type ConFn = fn(&[f64], &mut [f64]);
/// Jacobian entries, the same positions at every `x`.
pub type JacFn = fn(&[f64], &mut Entries<'_>);
/// Hessian of the Lagrangian `σ ∇²f + Σ λᵢ ∇²gᵢ`, given `(x, σ, λ)`: entries of either
/// triangle (mirrored into the lower one), the same positions at every point.
pub type HessFn = fn(&[f64], f64, &[f64], &mut Entries<'_>);

/// A small test problem with exact hand derivatives.
pub struct Def {
    /// Name, e.g. `"hs071"`.
    pub name: &'static str,
    /// Standard starting point.
    pub x0: Vec<f64>,
    /// Variable bounds.
    pub xl: Vec<f64>,
    /// Variable bounds.
    pub xu: Vec<f64>,
    /// Constraint bounds (equal for an equality).
    pub gl: Vec<f64>,
    /// Constraint bounds.
    pub gu: Vec<f64>,
    /// Objective.
    pub f: ObjFn,
    /// Gradient.
    pub grad: GradFn,
    /// Constraints.
    pub c: ConFn,
    /// Jacobian.
    pub jac: JacFn,
    /// Hessian of the Lagrangian.
    pub hess: HessFn,
    /// Published optimal values: the first is the book's; further ones are other published
    /// local minima (reached from the standard start by local methods).
    pub optima: Vec<Published>,
    /// What is special about the problem.
    pub note: &'static str,
}

impl Def {
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.x0.len()
    }
    /// Number of constraints.
    pub fn m(&self) -> usize {
        self.gl.len()
    }
}

/// Unconstrained bounds for `n` variables.
pub fn free(n: usize) -> (Vec<f64>, Vec<f64>) {
    (vec![-INF; n], vec![INF; n])
}

/// The one constraint `x₀ + x₁` of several two-variable problems.
pub fn sum_c(x: &[f64], c: &mut [f64]) {
    c[0] = x[0] + x[1];
}
/// Jacobian of [`sum_c`].
pub fn sum_jac(_: &[f64], j: &mut Entries<'_>) {
    j.add(0, 0, 1.0);
    j.add(0, 1, 1.0);
}

/// No constraints.
pub fn no_c(_: &[f64], _: &mut [f64]) {}
/// No Jacobian.
pub fn no_jac(_: &[f64], _: &mut Entries<'_>) {}

/// Adapter from a [`Def`] to [`nlp::Problem`].
pub struct DefProblem<'a> {
    pub def: &'a Def,
    jac: Triplets,
    hess: Triplets,
}

impl<'a> DefProblem<'a> {
    /// Adapter with duplicate positions merged into one structure entry.
    pub fn new(def: &'a Def) -> Self {
        Self::with_merging(def, true)
    }

    /// Adapter that keeps repeated positions as separate structure entries when `merge` is
    /// false (the solver must then sum them).
    pub fn with_merging(def: &'a Def, merge: bool) -> Self {
        let jac = Triplets::general(|j| (def.jac)(&def.x0, j));
        let hess = Triplets::lower_triangle(|h| (def.hess)(&def.x0, 1.0, &vec![1.0; def.m()], h));
        let (jac, hess) = if merge {
            (jac, hess)
        } else {
            (jac.keep_repeats(), hess.keep_repeats())
        };
        Self { def, jac, hess }
    }

    /// Number of declared Jacobian and Hessian entries.
    pub fn nnz(&self) -> (usize, usize) {
        (self.jac.len(), self.hess.len())
    }
}

fn finite(values: &[f64]) -> EvalResult {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(EvalError::new("a value is not finite"))
    }
}

/// A definition whose positions depend on `x` is a bug of the test suite, not an evaluation
/// failure: stop there.
fn same_positions(name: &str, what: &str, filled: EvalResult) {
    if let Err(e) = filled {
        panic!("{name}: {what}: {e} (positions must not depend on x)");
    }
}

impl Problem for DefProblem<'_> {
    fn num_variables(&self) -> usize {
        self.def.n()
    }
    fn num_constraints(&self) -> usize {
        self.def.m()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.copy_from_slice(&self.def.xl);
        xu.copy_from_slice(&self.def.xu);
        gl.copy_from_slice(&self.def.gl);
        gu.copy_from_slice(&self.def.gu);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.def.x0);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jac.structure().to_vec()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.hess.structure().to_vec()
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        let f = (self.def.f)(x);
        finite(&[f])?;
        Ok(f)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        grad.fill(0.0);
        (self.def.grad)(x, grad);
        finite(grad)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        (self.def.c)(x, g);
        finite(g)
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        let filled = self.jac.fill(values, |j| (self.def.jac)(x, j));
        same_positions(self.def.name, "jacobian", filled);
        finite(values)
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        let filled = self
            .hess
            .fill(values, |h| (self.def.hess)(x, obj_factor, lambda, h));
        same_positions(self.def.name, "hessian", filled);
        finite(values)
    }
}

/// A deterministic point near the start: each coordinate moved by up to 10 % of
/// `max(1, |x0|)`, then clamped into the bounds.
pub fn perturbed_start(def: &Def) -> Vec<f64> {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15 ^ def.name.bytes().fold(0, |h, b| h * 31 + u64::from(b));
    def.x0
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            (x + 0.1 * x.abs().max(1.0) * u).clamp(def.xl[i], def.xu[i])
        })
        .collect()
}

/// Check the derivatives of `def` at its start and at a perturbed point; the error lists what
/// failed.
pub fn verify_derivatives(def: &Def) -> Result<(), String> {
    let mut problem = DefProblem::new(def);
    let mut failures = Vec::new();
    for (label, x) in [
        ("start point", def.x0.clone()),
        ("perturbed point", perturbed_start(def)),
    ] {
        match check_derivatives(&mut problem, &x, &CheckSettings::default()) {
            Ok(report) if report.passed() => {}
            Ok(report) => failures.push(format!("{}: derivatives at the {label}:\n{report}", def.name)),
            Err(_) => failures.push(format!("{}: evaluation failed at the {label} {x:?}", def.name)),
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures.join("\n"))
    }
}

/// Solve `def` from its start with default options and the given linear solver.
pub fn solve(def: &Def, kind: LinearSolverKind, print_log: bool) -> Solution {
    let options = Options {
        linear_solver: kind,
        print_log,
        ..Options::default()
    };
    Solver::new(options).unwrap().solve(&mut DefProblem::new(def))
}

/// Everything of a solution but its timings, floats as bits.
pub fn fingerprint(s: &Solution) -> String {
    let bits = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{:x}", x.to_bits()))
            .collect::<Vec<_>>()
            .join(",")
    };
    let t = &s.stats;
    format!(
        "{} f={:x} x=[{}] g=[{}] lambda=[{}] zl=[{}] zu=[{}] it={} resto={} evals={},{},{},{},{} \
         factorizations={} inf={:x},{:x},{:x} mu={:x}",
        s.status,
        s.objective.to_bits(),
        bits(&s.x),
        bits(&s.g),
        bits(&s.lambda),
        bits(&s.z_lower),
        bits(&s.z_upper),
        t.iterations,
        t.restoration_iterations,
        t.objective_evals,
        t.constraint_evals,
        t.gradient_evals,
        t.jacobian_evals,
        t.hessian_evals,
        t.factorizations,
        t.primal_infeasibility.to_bits(),
        t.dual_infeasibility.to_bits(),
        t.complementarity.to_bits(),
        t.final_mu.to_bits(),
    )
}

/// Largest violation of bounds and constraints at `x`, each relative to `max(1, |bound|)`.
pub fn max_violation(def: &Def, x: &[f64]) -> (f64, String) {
    let mut worst = (0.0, String::from("none"));
    let mut consider = |v: f64, bound: f64, what: String| {
        if bound.is_infinite() {
            return;
        }
        let v = v / bound.abs().max(1.0);
        if v > worst.0 || v.is_nan() {
            worst = (v, what);
        }
    };
    for i in 0..def.n() {
        consider(
            def.xl[i] - x[i],
            def.xl[i],
            format!("x[{i}] = {:.12e} below {}", x[i], def.xl[i]),
        );
        consider(
            x[i] - def.xu[i],
            def.xu[i],
            format!("x[{i}] = {:.12e} above {}", x[i], def.xu[i]),
        );
    }
    let mut g = vec![0.0; def.m()];
    (def.c)(x, &mut g);
    for i in 0..def.m() {
        consider(
            def.gl[i] - g[i],
            def.gl[i],
            format!("g[{i}] = {:.12e} below {}", g[i], def.gl[i]),
        );
        consider(
            g[i] - def.gu[i],
            def.gu[i],
            format!("g[{i}] = {:.12e} above {}", g[i], def.gu[i]),
        );
    }
    worst
}

/// Feasibility tolerance of the solutions (relative to `max(1, |bound|)`).
pub const FEAS_TOL: f64 = 1e-9;

/// Check a solution of `def`: status optimal, objective at a published optimum, bounds and
/// constraints satisfied to [`FEAS_TOL`].
pub fn verify_solution(def: &Def, sol: &Solution) -> Result<(), String> {
    let mut problems = Vec::new();
    if sol.status != Status::Optimal {
        problems.push(format!(
            "status {:?} after {} iterations",
            sol.status, sol.stats.iterations
        ));
    }
    if sol.x.len() != def.n() || sol.x.iter().any(|v| !v.is_finite()) {
        problems.push(format!("bad final point {:?}", sol.x));
        return Err(problems.join("; "));
    }
    let f = (def.f)(&sol.x);
    let matched = def.optima.iter().any(|p| (f - p.value()).abs() <= p.tolerance());
    if !matched {
        let listed: Vec<String> = def
            .optima
            .iter()
            .map(|p| format!("{} (± {:.1e})", p.value(), p.tolerance()))
            .collect();
        problems.push(format!("objective {f:.12e}, published {}", listed.join(" or ")));
    }
    let gap = (sol.objective - f).abs();
    if gap.is_nan() || gap > 1e-9 * f.abs().max(1.0) {
        problems.push(format!(
            "reported objective {:.12e} differs from f(x) = {f:.12e}",
            sol.objective
        ));
    }
    let (violation, what) = max_violation(def, &sol.x);
    if violation.is_nan() || violation > FEAS_TOL {
        problems.push(format!("infeasible by {violation:.3e}: {what}"));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("; "))
    }
}

/// The whole test of one problem: derivative checks, then a solve with each linear solver.
/// A failed solve is repeated with the iteration log on, so the log lands in the test output.
pub fn run(def: &Def) {
    let mut failures = Vec::new();
    if let Err(e) = verify_derivatives(def) {
        failures.push(e);
    }
    for kind in [
        LinearSolverKind::SparseLdltPivoting,
        LinearSolverKind::DenseBunchKaufman,
    ] {
        let sol = solve(def, kind, false);
        if let Err(e) = verify_solution(def, &sol) {
            eprintln!("===== {} with {kind:?}: {e}\n===== solver log:", def.name);
            let _ = solve(def, kind, true);
            failures.push(format!("{} with {kind:?}: {e}", def.name));
        } else {
            eprintln!(
                "{} with {kind:?}: optimal, f = {:.10e}, {} iterations",
                def.name, sol.objective, sol.stats.iterations
            );
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
