//! Finite-difference check of a problem's derivatives.
//!
//! [`check_derivatives`] compares, at one point, the derivatives a [`Problem`] supplies with
//! central differences of its own function values:
//!
//! * the objective gradient against differences of [`Problem::objective`];
//! * every Jacobian column against differences of [`Problem::constraints`];
//! * the lower triangle of the Hessian of the Lagrangian `σ ∇²f + Σᵢ λᵢ ∇²gᵢ` against
//!   differences of the supplied gradient and Jacobian, `σ ∇f + Jᵀλ` (so the first-order
//!   derivatives should be right before the Hessian is trusted).
//!
//! Differences are taken column by column over the whole vector of functions, so a derivative
//! that is nonzero at a position the problem did not declare in its sparsity structure is
//! found too ("missing" entries). Positions that break the structure rules (out of range, or
//! above the diagonal of the Hessian) are reported as structure issues.
//!
//! Memory is `O(n + m + nnz)`; the cost is `2n` evaluations of each callback involved.
//!
//! ```
//! use nlp::check::{check_derivatives, CheckSettings};
//! # use nlp::{EvalResult, Problem};
//! # struct Rosenbrock;
//! # impl Problem for Rosenbrock {
//! #     fn num_variables(&self) -> usize { 2 }
//! #     fn num_constraints(&self) -> usize { 0 }
//! #     fn bounds(&self, xl: &mut [f64], xu: &mut [f64], _: &mut [f64], _: &mut [f64]) {
//! #         xl.fill(f64::NEG_INFINITY); xu.fill(f64::INFINITY);
//! #     }
//! #     fn initial_point(&self, x: &mut [f64]) { x.copy_from_slice(&[-1.2, 1.0]); }
//! #     fn jacobian_structure(&self) -> Vec<(usize, usize)> { vec![] }
//! #     fn hessian_structure(&self) -> Vec<(usize, usize)> { vec![(0, 0), (1, 0), (1, 1)] }
//! #     fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
//! #         Ok(100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2))
//! #     }
//! #     fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
//! #         g[0] = -400.0 * x[0] * (x[1] - x[0] * x[0]) - 2.0 * (1.0 - x[0]);
//! #         g[1] = 200.0 * (x[1] - x[0] * x[0]);
//! #         Ok(())
//! #     }
//! #     fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult { Ok(()) }
//! #     fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult { Ok(()) }
//! #     fn hessian_values(&mut self, x: &[f64], s: f64, _: &[f64], h: &mut [f64]) -> EvalResult {
//! #         h[0] = s * (1200.0 * x[0] * x[0] - 400.0 * x[1] + 2.0);
//! #         h[1] = s * (-400.0 * x[0]);
//! #         h[2] = s * 200.0;
//! #         Ok(())
//! #     }
//! # }
//! let mut problem = Rosenbrock;
//! let report = check_derivatives(&mut problem, &[-1.2, 1.0], &CheckSettings::default())?;
//! assert!(report.passed(), "{report}");
//! # Ok::<(), nlp::EvalError>(())
//! ```

use crate::rng::Rng;
use crate::{EvalError, Problem};
use std::fmt;

/// How [`check_derivatives`] perturbs the point and judges the differences.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckSettings {
    /// Relative step of the central differences: variable `j` moves by
    /// `step · max(1, |x_j|)` each way. The default `ε^{1/3} ≈ 6e-6` balances truncation and
    /// rounding errors.
    pub step: f64,
    /// Absolute tolerance. An entry is wrong only if its absolute error exceeds `abs_tol`
    /// **and** its relative error exceeds `rel_tol`; a derivative undeclared in the structure is
    /// reported missing when its finite difference exceeds `abs_tol` in magnitude.
    pub abs_tol: f64,
    /// Relative tolerance (relative to `max(|analytic|, |finite difference|)`).
    pub rel_tol: f64,
    /// Objective factor `σ` of the Hessian check; `None` draws one from `[0.5, 1.5]`.
    pub obj_factor: Option<f64>,
    /// Constraint multipliers `λ` (`m`) of the Hessian check; `None` draws each from `[-1, 1]`.
    pub lambda: Option<Vec<f64>>,
    /// Seed of the random objective factor and multipliers.
    pub seed: u64,
    /// Check the Hessian of the Lagrangian (set `false` for problems without one).
    pub check_hessian: bool,
    /// How many failing entries the report lists (all are counted).
    pub max_listed: usize,
}

impl Default for CheckSettings {
    fn default() -> Self {
        Self {
            step: f64::EPSILON.cbrt(),
            abs_tol: 1e-6,
            rel_tol: 1e-5,
            obj_factor: None,
            lambda: None,
            seed: 0x5eed_0fd1_ff00,
            check_hessian: true,
            max_listed: 20,
        }
    }
}

/// Which derivative an entry belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The objective gradient; `row` is always 0 and `col` the variable.
    Gradient,
    /// The constraint Jacobian; `row` is the constraint and `col` the variable.
    Jacobian,
    /// The lower triangle of the Hessian of the Lagrangian, `row ≥ col`.
    Hessian,
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Part::Gradient => "gradient",
            Part::Jacobian => "jacobian",
            Part::Hessian => "hessian",
        })
    }
}

/// One compared derivative entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    /// Which derivative.
    pub part: Part,
    /// Row (0 for the gradient).
    pub row: usize,
    /// Column (the variable).
    pub col: usize,
    /// The value the problem supplied (0 for an entry not in the declared structure).
    pub analytic: f64,
    /// The central-difference estimate.
    pub finite_difference: f64,
    /// Whether the position is in the declared structure (always `true` for the gradient).
    pub declared: bool,
}

impl Entry {
    /// `|analytic − finite difference|`.
    pub fn abs_error(&self) -> f64 {
        (self.analytic - self.finite_difference).abs()
    }

    /// `|analytic − finite difference| / max(|analytic|, |finite difference|)`, 0 when both are 0.
    pub fn rel_error(&self) -> f64 {
        let scale = self.analytic.abs().max(self.finite_difference.abs());
        if scale == 0.0 {
            0.0
        } else {
            self.abs_error() / scale
        }
    }
}

impl fmt::Display for Entry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}[{},{}]: analytic {:.10e}, finite difference {:.10e} (abs error {:.3e}, rel error {:.3e}){}",
            self.part,
            self.row,
            self.col,
            self.analytic,
            self.finite_difference,
            self.abs_error(),
            self.rel_error(),
            if self.declared { "" } else { ", NOT IN STRUCTURE" }
        )
    }
}

/// Worst errors over the entries of one derivative.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PartSummary {
    /// Number of entries compared (declared positions, duplicates merged).
    pub compared: usize,
    /// The entry with the largest absolute error, if any entry was compared.
    pub worst_abs: Option<Entry>,
    /// The entry with the largest relative error, if any entry was compared. Tiny entries can
    /// have large relative errors from rounding alone; that is why an entry fails only when
    /// both tolerances are exceeded.
    pub worst_rel: Option<Entry>,
    /// Entries beyond both tolerances.
    pub wrong: usize,
    /// Nonzero finite differences at undeclared positions.
    pub missing: usize,
}

impl PartSummary {
    fn record(&mut self, e: Entry) {
        if !self.worst_abs.is_some_and(|w| w.abs_error() >= e.abs_error()) {
            self.worst_abs = Some(e);
        }
        if !self.worst_rel.is_some_and(|w| w.rel_error() >= e.rel_error()) {
            self.worst_rel = Some(e);
        }
    }

    /// Largest absolute error (0 if nothing was compared).
    pub fn max_abs_error(&self) -> f64 {
        self.worst_abs.map_or(0.0, |e| e.abs_error())
    }

    /// Largest relative error (0 if nothing was compared).
    pub fn max_rel_error(&self) -> f64 {
        self.worst_rel.map_or(0.0, |e| e.rel_error())
    }
}

/// A declared structure position that breaks the rules of [`Problem`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StructureIssue {
    /// Jacobian or Hessian.
    pub part: Part,
    /// Index of the entry in the declared structure.
    pub index: usize,
    /// Declared row.
    pub row: usize,
    /// Declared column.
    pub col: usize,
    /// What is wrong with it.
    pub kind: StructureIssueKind,
}

/// What is wrong with a declared structure position.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StructureIssueKind {
    /// Row or column beyond the dimensions.
    OutOfRange,
    /// A Hessian position with `row < col` (only the lower triangle may be declared).
    UpperTriangle,
}

impl fmt::Display for StructureIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.kind {
            StructureIssueKind::OutOfRange => "out of range",
            StructureIssueKind::UpperTriangle => "above the diagonal",
        };
        write!(
            f,
            "{} structure entry {} at ({}, {}) is {what}",
            self.part, self.index, self.row, self.col
        )
    }
}

/// What [`check_derivatives`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeReport {
    /// The point checked.
    pub x: Vec<f64>,
    /// Objective factor used in the Hessian check.
    pub obj_factor: f64,
    /// Multipliers used in the Hessian check.
    pub lambda: Vec<f64>,
    /// Tolerances the verdict used.
    pub abs_tol: f64,
    /// Tolerances the verdict used.
    pub rel_tol: f64,
    /// Gradient summary.
    pub gradient: PartSummary,
    /// Jacobian summary.
    pub jacobian: PartSummary,
    /// Hessian summary (`None` if the Hessian was not checked).
    pub hessian: Option<PartSummary>,
    /// The first failing entries (wrong or missing), at most `max_listed` of them.
    pub failures: Vec<Entry>,
    /// Invalid declared structure positions.
    pub structure_issues: Vec<StructureIssue>,
}

impl DerivativeReport {
    /// `true` if no entry is wrong, none is missing from the structure, and the structure is
    /// valid.
    pub fn passed(&self) -> bool {
        self.num_failures() == 0 && self.structure_issues.is_empty()
    }

    /// Number of wrong plus missing entries over all parts.
    pub fn num_failures(&self) -> usize {
        let h = self.hessian.map_or(0, |h| h.wrong + h.missing);
        self.gradient.wrong + self.jacobian.wrong + self.jacobian.missing + h
    }
}

impl fmt::Display for DerivativeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let verdict = if self.passed() { "passed" } else { "FAILED" };
        writeln!(
            f,
            "derivative check {verdict} (abs tol {:.1e}, rel tol {:.1e}, σ = {:.4})",
            self.abs_tol, self.rel_tol, self.obj_factor
        )?;
        let mut parts = vec![(Part::Gradient, self.gradient), (Part::Jacobian, self.jacobian)];
        if let Some(h) = self.hessian {
            parts.push((Part::Hessian, h));
        }
        for (part, s) in parts {
            writeln!(
                f,
                "  {part}: {} compared, {} wrong, {} missing, max abs error {:.3e}, max rel error {:.3e}",
                s.compared,
                s.wrong,
                s.missing,
                s.max_abs_error(),
                s.max_rel_error()
            )?;
            if let Some(e) = s.worst_abs {
                writeln!(f, "    worst absolute: {e}")?;
            }
        }
        for issue in &self.structure_issues {
            writeln!(f, "  {issue}")?;
        }
        if !self.failures.is_empty() {
            writeln!(f, "  failing entries (first {}):", self.failures.len())?;
            for e in &self.failures {
                writeln!(f, "    {e}")?;
            }
        }
        Ok(())
    }
}

/// Compare the derivatives `problem` supplies at `x` with central differences.
///
/// Returns [`EvalError`] if a callback fails at `x` or at a perturbed point, or if `x` (or
/// `settings.lambda`) does not have the problem's dimension. See the [module](self)
/// documentation for what is compared.
pub fn check_derivatives<P: Problem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    settings: &CheckSettings,
) -> Result<DerivativeReport, EvalError> {
    let n = problem.num_variables();
    let m = problem.num_constraints();
    if x.len() != n {
        return Err(EvalError::new(
            "the point's length is not the number of variables",
        ));
    }
    let mut rng = Rng::new(settings.seed);
    let obj_factor = settings.obj_factor.unwrap_or_else(|| 0.5 + rng.uniform());
    let lambda = match &settings.lambda {
        Some(l) if l.len() == m => l.clone(),
        Some(_) => {
            return Err(EvalError::new(
                "the multipliers' length is not the number of constraints",
            ))
        }
        None => (0..m).map(|_| 2.0 * rng.uniform() - 1.0).collect(),
    };

    let mut report = DerivativeReport {
        x: x.to_vec(),
        obj_factor,
        lambda,
        abs_tol: settings.abs_tol,
        rel_tol: settings.rel_tol,
        gradient: PartSummary::default(),
        jacobian: PartSummary::default(),
        hessian: None,
        failures: Vec::new(),
        structure_issues: Vec::new(),
    };
    let judge = Judge {
        abs_tol: settings.abs_tol,
        rel_tol: settings.rel_tol,
        max_listed: settings.max_listed,
    };

    let jac_structure = problem.jacobian_structure();
    let jac_columns = Columns::new(Part::Jacobian, &jac_structure, m, n, &mut report.structure_issues);
    let hess_structure = if settings.check_hessian {
        problem.hessian_structure()
    } else {
        Vec::new()
    };
    let hess_columns = Columns::new(Part::Hessian, &hess_structure, n, n, &mut report.structure_issues);

    // Analytic derivatives at x.
    let mut grad = vec![0.0; n];
    problem.gradient(x, &mut grad)?;
    let mut jac_values = vec![0.0; jac_structure.len()];
    problem.jacobian_values(x, &mut jac_values)?;
    let mut hess_values = vec![0.0; hess_structure.len()];
    if settings.check_hessian {
        problem.hessian_values(x, obj_factor, &report.lambda, &mut hess_values)?;
    }

    let mut xp = x.to_vec();
    let mut g_plus = vec![0.0; m];
    let mut g_minus = vec![0.0; m];
    let mut lag_plus = vec![0.0; n];
    let mut lag_minus = vec![0.0; n];
    let mut scratch = LagrangianScratch {
        grad: vec![0.0; n],
        jac: vec![0.0; jac_structure.len()],
    };
    let mut declared = vec![false; m.max(n)];
    let mut hessian = PartSummary::default();

    for j in 0..n {
        let h = settings.step * x[j].abs().max(1.0);
        let two_h = 2.0 * h;

        // Gradient entry j.
        xp[j] = x[j] + h;
        let f_plus = problem.objective(&xp)?;
        xp[j] = x[j] - h;
        let f_minus = problem.objective(&xp)?;
        let entry = Entry {
            part: Part::Gradient,
            row: 0,
            col: j,
            analytic: grad[j],
            finite_difference: (f_plus - f_minus) / two_h,
            declared: true,
        };
        judge.declared(entry, &mut report.gradient, &mut report.failures);

        // Jacobian column j.
        if m > 0 {
            xp[j] = x[j] + h;
            problem.constraints(&xp, &mut g_plus)?;
            xp[j] = x[j] - h;
            problem.constraints(&xp, &mut g_minus)?;
            let fd = |row: usize| (g_plus[row] - g_minus[row]) / two_h;
            jac_columns.compare(
                j,
                &jac_values,
                fd,
                &mut declared,
                0,
                m,
                &judge,
                &mut report.jacobian,
                &mut report.failures,
            );
        }

        // Hessian column j, lower part (rows ≥ j).
        if settings.check_hessian {
            xp[j] = x[j] + h;
            lagrangian_gradient(
                problem,
                &xp,
                obj_factor,
                &report.lambda,
                &jac_structure,
                &mut scratch,
                &mut lag_plus,
            )?;
            xp[j] = x[j] - h;
            lagrangian_gradient(
                problem,
                &xp,
                obj_factor,
                &report.lambda,
                &jac_structure,
                &mut scratch,
                &mut lag_minus,
            )?;
            let fd = |row: usize| (lag_plus[row] - lag_minus[row]) / two_h;
            hess_columns.compare(
                j,
                &hess_values,
                fd,
                &mut declared,
                j,
                n,
                &judge,
                &mut hessian,
                &mut report.failures,
            );
        }
        xp[j] = x[j];
    }
    if settings.check_hessian {
        report.hessian = Some(hessian);
    }
    Ok(report)
}

struct Judge {
    abs_tol: f64,
    rel_tol: f64,
    max_listed: usize,
}

impl Judge {
    fn declared(&self, e: Entry, summary: &mut PartSummary, failures: &mut Vec<Entry>) {
        summary.compared += 1;
        summary.record(e);
        if e.abs_error() > self.abs_tol && e.rel_error() > self.rel_tol {
            summary.wrong += 1;
            self.list(e, failures);
        }
    }

    fn undeclared(&self, e: Entry, summary: &mut PartSummary, failures: &mut Vec<Entry>) {
        if e.finite_difference.abs() > self.abs_tol {
            summary.missing += 1;
            self.list(e, failures);
        }
    }

    fn list(&self, e: Entry, failures: &mut Vec<Entry>) {
        if failures.len() < self.max_listed {
            failures.push(e);
        }
    }
}

/// A declared structure regrouped by column: for each column the distinct rows and the indices
/// of the value slots that add up to each.
struct Columns {
    part: Part,
    /// `start[j]..start[j + 1]` indexes `rows` for column `j`.
    start: Vec<usize>,
    rows: Vec<usize>,
    /// For each distinct (row, column), the value slots summed into it.
    slots_start: Vec<usize>,
    slots: Vec<usize>,
}

impl Columns {
    fn new(
        part: Part,
        structure: &[(usize, usize)],
        nrows: usize,
        ncols: usize,
        issues: &mut Vec<StructureIssue>,
    ) -> Self {
        let mut valid: Vec<(usize, usize, usize)> = Vec::with_capacity(structure.len());
        for (index, &(row, col)) in structure.iter().enumerate() {
            let kind = if row >= nrows || col >= ncols {
                Some(StructureIssueKind::OutOfRange)
            } else if part == Part::Hessian && row < col {
                Some(StructureIssueKind::UpperTriangle)
            } else {
                None
            };
            match kind {
                Some(kind) => issues.push(StructureIssue {
                    part,
                    index,
                    row,
                    col,
                    kind,
                }),
                None => valid.push((col, row, index)),
            }
        }
        valid.sort_unstable();
        let mut start = vec![0; ncols + 1];
        let mut rows = Vec::new();
        let mut slots_start = vec![0];
        let mut slots = Vec::new();
        let mut k = 0;
        for (col, col_start) in start.iter_mut().enumerate().take(ncols) {
            *col_start = rows.len();
            while k < valid.len() && valid[k].0 == col {
                let row = valid[k].1;
                while k < valid.len() && valid[k].0 == col && valid[k].1 == row {
                    slots.push(valid[k].2);
                    k += 1;
                }
                rows.push(row);
                slots_start.push(slots.len());
            }
        }
        start[ncols] = rows.len();
        Self {
            part,
            start,
            rows,
            slots_start,
            slots,
        }
    }

    /// Compare column `col` of the analytic values with `fd(row)` for rows in `lo..hi`.
    #[allow(clippy::too_many_arguments)]
    fn compare(
        &self,
        col: usize,
        values: &[f64],
        fd: impl Fn(usize) -> f64,
        declared: &mut [bool],
        lo: usize,
        hi: usize,
        judge: &Judge,
        summary: &mut PartSummary,
        failures: &mut Vec<Entry>,
    ) {
        let range = self.start[col]..self.start[col + 1];
        for k in range.clone() {
            let row = self.rows[k];
            declared[row] = true;
            let analytic: f64 = self.slots[self.slots_start[k]..self.slots_start[k + 1]]
                .iter()
                .map(|&s| values[s])
                .sum();
            let e = Entry {
                part: self.part,
                row,
                col,
                analytic,
                finite_difference: fd(row),
                declared: true,
            };
            judge.declared(e, summary, failures);
        }
        for (row, is_declared) in declared.iter().enumerate().take(hi).skip(lo) {
            if !is_declared {
                let e = Entry {
                    part: self.part,
                    row,
                    col,
                    analytic: 0.0,
                    finite_difference: fd(row),
                    declared: false,
                };
                judge.undeclared(e, summary, failures);
            }
        }
        for k in range {
            declared[self.rows[k]] = false;
        }
    }
}

struct LagrangianScratch {
    grad: Vec<f64>,
    jac: Vec<f64>,
}

/// `out = σ ∇f(x) + J(x)ᵀ λ` from the problem's first derivatives.
fn lagrangian_gradient<P: Problem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    obj_factor: f64,
    lambda: &[f64],
    jac_structure: &[(usize, usize)],
    scratch: &mut LagrangianScratch,
    out: &mut [f64],
) -> Result<(), EvalError> {
    problem.gradient(x, &mut scratch.grad)?;
    for (o, g) in out.iter_mut().zip(&scratch.grad) {
        *o = obj_factor * g;
    }
    if !jac_structure.is_empty() {
        problem.jacobian_values(x, &mut scratch.jac)?;
        for (&(row, col), v) in jac_structure.iter().zip(&scratch.jac) {
            if row < lambda.len() && col < out.len() {
                out[col] += lambda[row] * v;
            }
        }
    }
    Ok(())
}
