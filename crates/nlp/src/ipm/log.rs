//! The iteration log on standard error (IPOPT's `IpOrigIterationOutput`).

use std::cell::Cell;

use super::iterate::Iterate;
use crate::Statistics;

/// What the log reports of the step that led to an iterate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StepReport {
    pub alpha_dual: f64,
    pub alpha_primal: f64,
    /// Trial points of the line search.
    pub trials: usize,
    /// `‖dw‖∞`.
    pub dnorm: f64,
}

pub(crate) struct Log {
    enabled: bool,
    restoration: bool,
    /// Divides the internal objective back to the user's.
    obj_scale: f64,
    /// `Statistics::pivoting_factorizations` at the last line.
    pivoting: Cell<usize>,
}

impl Log {
    /// `pivoting`: the solve's pivoting factorizations so far (a restoration phase's log starts
    /// within a solve).
    pub(crate) fn new(enabled: bool, restoration: bool, obj_scale: f64, pivoting: usize) -> Self {
        Self {
            enabled,
            restoration,
            obj_scale,
            pivoting: Cell::new(pivoting),
        }
    }

    /// Takes the pivoting factorizations so far as reported: a restoration phase's own lines
    /// reported those it made.
    pub(crate) fn reported(&self, stats: &Statistics) {
        self.pivoting.set(stats.pivoting_factorizations);
    }

    /// The column titles (once per solve: not again for the restoration phase).
    pub(crate) fn header(&self) {
        if self.enabled && !self.restoration {
            eprintln!("iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du alpha_pr  ls piv");
        }
    }

    /// One line for iterate `it` of iteration `iter`, reached by `step`; its last column
    /// (`piv`) counts the factorizations since the last line that needed the sparse solver's
    /// pivoting fallback.
    pub(crate) fn line(
        &self,
        it: &mut Iterate,
        iter: usize,
        mu: f64,
        delta_w: f64,
        step: &StepReport,
        stats: &Statistics,
    ) {
        let pivoting = stats.pivoting_factorizations - self.pivoting.replace(stats.pivoting_factorizations);
        if !self.enabled {
            return;
        }
        let (dual, primal, _) = it.errors(0.0);
        let lg = |v: f64| {
            if v > 0.0 {
                format!("{:6.1}", v.log10())
            } else {
                "     -".into()
            }
        };
        emit(format!(
            "{:4}{} {:13.7e} {:8.2e} {:8.2e} {:5.1} {:8.2e} {} {:8.2e} {:8.2e} {:3} {:3}",
            iter,
            if self.restoration { 'r' } else { ' ' },
            it.f / self.obj_scale,
            primal,
            dual,
            mu.log10(),
            step.dnorm,
            lg(delta_w),
            step.alpha_dual,
            step.alpha_primal,
            step.trials,
            pivoting
        ));
    }
}

/// One line saying why an evaluation failed (the solver then backs off or stops).
pub(crate) fn failed_evaluation(reason: &'static str) {
    emit(format!("evaluation failed: {reason}"));
}

#[cfg(test)]
thread_local! {
    /// The lines logged on this thread, for the tests.
    static LINES: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
}

fn emit(line: String) {
    #[cfg(test)]
    LINES.with(|l| l.borrow_mut().push(line.clone()));
    eprintln!("{line}");
}

#[cfg(test)]
mod tests {
    use super::super::sqrt_valley::SqrtValley;
    use super::LINES;
    use crate::{Options, Solver, Status};

    /// The `ls` column counts the trial points of the line search.
    #[test]
    fn the_log_counts_the_trial_points() {
        LINES.with(|l| l.borrow_mut().clear());
        let options = Options {
            print_log: true,
            ..Options::default()
        };
        let s = Solver::new(options).unwrap().solve(&mut SqrtValley { x0: 4.0 });
        assert!(s.status.is_optimal());
        let (failures, lines): (Vec<String>, Vec<String>) = LINES
            .with(|l| l.borrow().clone())
            .into_iter()
            .partition(|l| l.starts_with("evaluation failed"));
        // `ls` is the last column but one (`piv` the last).
        let ls = |line: &str| line.split_whitespace().rev().nth(1).map(str::to_owned);
        assert_eq!(lines.len(), s.stats.iterations + 1, "{lines:#?}");
        assert_eq!(ls(&lines[0]).as_deref(), Some("0"), "{lines:#?}");
        assert_eq!(ls(&lines[1]).as_deref(), Some("3"), "{lines:#?}");
        assert_eq!(failures.len(), 1, "{failures:#?}");
    }

    /// `min x₀x₁ + x₀x₂ + x₁x₂ + x₁ + x₂ + x₁² + x₂²` subject to `x₀ = 1`: the constraint row
    /// has one entry and every variable two or more neighbours, so AMD eliminates it first and
    /// every KKT matrix with `δc = 0` has a zero pivot in the fixed order.
    struct BoundaryRow;

    impl crate::Problem for BoundaryRow {
        fn num_variables(&self) -> usize {
            3
        }
        fn num_constraints(&self) -> usize {
            1
        }
        fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
            xl.fill(f64::NEG_INFINITY);
            xu.fill(f64::INFINITY);
            gl[0] = 1.0;
            gu[0] = 1.0;
        }
        fn initial_point(&self, x: &mut [f64]) {
            x.copy_from_slice(&[0.5, 1.0, -1.0]);
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0)]
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            vec![(1, 0), (2, 0), (2, 1), (1, 1), (2, 2)]
        }
        fn objective(&mut self, x: &[f64]) -> crate::EvalResult<f64> {
            Ok(x[0] * x[1] + x[0] * x[2] + x[1] * x[2] + x[1] + x[2] + x[1] * x[1] + x[2] * x[2])
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> crate::EvalResult {
            g[0] = x[1] + x[2];
            g[1] = x[0] + x[2] + 1.0 + 2.0 * x[1];
            g[2] = x[0] + x[1] + 1.0 + 2.0 * x[2];
            Ok(())
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> crate::EvalResult {
            g[0] = x[0];
            Ok(())
        }
        fn jacobian_values(&mut self, _x: &[f64], v: &mut [f64]) -> crate::EvalResult {
            v[0] = 1.0;
            Ok(())
        }
        fn hessian_values(&mut self, _x: &[f64], s: f64, _lam: &[f64], v: &mut [f64]) -> crate::EvalResult {
            v.copy_from_slice(&[s, s, s, 2.0 * s, 2.0 * s]);
            Ok(())
        }
    }

    /// The `piv` column counts the factorizations that needed the pivoting fallback, and all
    /// of them up to the last line are in it.
    #[test]
    fn the_log_counts_the_pivoting_factorizations() {
        LINES.with(|l| l.borrow_mut().clear());
        let options = Options {
            print_log: true,
            ..Options::default()
        };
        let s = Solver::new(options).unwrap().solve(&mut BoundaryRow);
        assert!(s.status.is_optimal(), "{:?}", s.status);
        // x₀ = 1, then x₁ = x₂ = −2/3.
        assert!((s.x[1] + 2.0 / 3.0).abs() < 1e-8, "{:?}", s.x);
        let lines = LINES.with(|l| l.borrow().clone());
        let piv: usize = lines
            .iter()
            .map(|l| l.split_whitespace().last().and_then(|p| p.parse::<usize>().ok()))
            .sum::<Option<usize>>()
            .unwrap_or_else(|| panic!("{lines:#?}"));
        assert!(piv > 0, "{lines:#?}");
        assert_eq!(piv, s.stats.pivoting_factorizations, "{:?}", s.stats);
        assert_eq!(s.stats.multiplier_estimates_dropped, 0);
        // The dense solver pivots anyway: nothing to count.
        let dense = Solver::new(Options {
            linear_solver: crate::LinearSolverKind::DenseBunchKaufman,
            ..Options::default()
        })
        .unwrap()
        .solve(&mut BoundaryRow);
        assert_eq!(dense.stats.pivoting_factorizations, 0);
        assert_eq!(dense.stats.iterations, s.stats.iterations);
    }

    /// A failed evaluation is logged with its reason, between the iterations it falls in.
    #[test]
    fn the_log_gives_the_reason_of_a_failed_evaluation() {
        LINES.with(|l| l.borrow_mut().clear());
        let options = Options {
            print_log: true,
            ..Options::default()
        };
        let s = Solver::new(options).unwrap().solve(&mut SqrtValley { x0: 4.0 });
        assert_eq!(s.stats.failed_evaluations, 1, "{:?}", s.stats);
        let lines = LINES.with(|l| l.borrow().clone());
        assert_eq!(
            lines.get(1).map(String::as_str),
            Some("evaluation failed: square root of a negative number"),
            "{lines:#?}"
        );
        // Without the log nothing is logged, and the failure is still counted.
        LINES.with(|l| l.borrow_mut().clear());
        let quiet = Solver::new(Options::default())
            .unwrap()
            .solve(&mut SqrtValley { x0: 4.0 });
        assert_eq!(quiet.stats.failed_evaluations, 1);
        assert!(LINES.with(|l| l.borrow().is_empty()));
    }

    /// The trial point `x = −4` of the first step fails; the step is halved (`x = 0`, then
    /// `x = 2`) and the solve goes on.
    #[test]
    fn a_failed_trial_point_is_a_counted_backoff() {
        let s = Solver::new(Options::default())
            .unwrap()
            .solve(&mut SqrtValley { x0: 4.0 });
        assert_eq!(s.status, Status::Optimal);
        assert!((s.x[0] - 1.0).abs() < 1e-8, "x = {}", s.x[0]);
        assert_eq!(s.stats.failed_evaluations, 1, "{:?}", s.stats);
    }

    #[test]
    fn no_failure_no_backoff() {
        let s = Solver::new(Options::default())
            .unwrap()
            .solve(&mut SqrtValley { x0: 1.5 });
        assert_eq!(s.status, Status::Optimal);
        assert_eq!(s.stats.failed_evaluations, 0, "{:?}", s.stats);
    }

    #[test]
    fn a_start_that_cannot_be_evaluated_is_one_backoff() {
        let s = Solver::new(Options::default())
            .unwrap()
            .solve(&mut SqrtValley { x0: -1.0 });
        assert_eq!(s.status, Status::NumericalFailure);
        assert_eq!(s.stats.failed_evaluations, 1);
        assert_eq!(s.stats.iterations, 0);
    }
}
