//! The iteration log on standard error (IPOPT's `IpOrigIterationOutput`).

use super::iterate::Iterate;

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
}

impl Log {
    pub(crate) fn new(enabled: bool, restoration: bool, obj_scale: f64) -> Self {
        Self {
            enabled,
            restoration,
            obj_scale,
        }
    }

    /// The column titles (once per solve: not again for the restoration phase).
    pub(crate) fn header(&self) {
        if self.enabled && !self.restoration {
            eprintln!("iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du alpha_pr  ls");
        }
    }

    /// One line for iterate `it` of iteration `iter`, reached by `step`.
    pub(crate) fn line(&self, it: &mut Iterate, iter: usize, mu: f64, delta_w: f64, step: &StepReport) {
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
            "{:4}{} {:13.7e} {:8.2e} {:8.2e} {:5.1} {:8.2e} {} {:8.2e} {:8.2e} {:3}",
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
            step.trials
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
    use super::LINES;
    use crate::{EvalError, EvalResult, Options, Problem, Solver};

    /// `min x − 2√x`, undefined for `x < 0`: from `x = 4` the first Newton step goes to
    /// `x = −4`, which fails, then `x = 0`, which the filter refuses, then `x = 2`.
    struct SqrtValley;

    fn sqrt(x: f64) -> EvalResult<f64> {
        if x < 0.0 {
            Err(EvalError::new("square root of a negative number"))
        } else {
            Ok(x.sqrt())
        }
    }

    impl Problem for SqrtValley {
        fn num_variables(&self) -> usize {
            1
        }
        fn num_constraints(&self) -> usize {
            0
        }
        fn bounds(&self, xl: &mut [f64], xu: &mut [f64], _: &mut [f64], _: &mut [f64]) {
            xl[0] = f64::NEG_INFINITY;
            xu[0] = f64::INFINITY;
        }
        fn initial_point(&self, x: &mut [f64]) {
            x[0] = 4.0;
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            Vec::new()
        }
        fn hessian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0)]
        }
        fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
            Ok(x[0] - 2.0 * sqrt(x[0])?)
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
            g[0] = 1.0 - 1.0 / sqrt(x[0])?;
            Ok(())
        }
        fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult {
            Ok(())
        }
        fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult {
            Ok(())
        }
        fn hessian_values(&mut self, x: &[f64], s: f64, _: &[f64], h: &mut [f64]) -> EvalResult {
            h[0] = s * 0.5 / (x[0] * sqrt(x[0])?);
            Ok(())
        }
    }

    /// The `ls` column counts the trial points of the line search.
    #[test]
    fn the_log_counts_the_trial_points() {
        LINES.with(|l| l.borrow_mut().clear());
        let options = Options {
            print_log: true,
            ..Options::default()
        };
        let s = Solver::new(options).unwrap().solve(&mut SqrtValley);
        assert!(s.status.is_optimal());
        let (failures, lines): (Vec<String>, Vec<String>) = LINES
            .with(|l| l.borrow().clone())
            .into_iter()
            .partition(|l| l.starts_with("evaluation failed"));
        let ls = |line: &str| line.split_whitespace().last().map(str::to_owned);
        assert_eq!(lines.len(), s.stats.iterations + 1, "{lines:#?}");
        assert_eq!(ls(&lines[0]).as_deref(), Some("0"), "{lines:#?}");
        assert_eq!(ls(&lines[1]).as_deref(), Some("3"), "{lines:#?}");
        assert_eq!(failures.len(), 1, "{failures:#?}");
    }

    /// A failed evaluation is logged with its reason, between the iterations it falls in.
    #[test]
    fn the_log_gives_the_reason_of_a_failed_evaluation() {
        LINES.with(|l| l.borrow_mut().clear());
        let options = Options {
            print_log: true,
            ..Options::default()
        };
        let s = Solver::new(options).unwrap().solve(&mut SqrtValley);
        assert_eq!(s.stats.failed_evaluations, 1, "{:?}", s.stats);
        let lines = LINES.with(|l| l.borrow().clone());
        assert_eq!(
            lines.get(1).map(String::as_str),
            Some("evaluation failed: square root of a negative number"),
            "{lines:#?}"
        );
        // Without the log nothing is logged, and the failure is still counted.
        LINES.with(|l| l.borrow_mut().clear());
        let quiet = Solver::new(Options::default()).unwrap().solve(&mut SqrtValley);
        assert_eq!(quiet.stats.failed_evaluations, 1);
        assert!(LINES.with(|l| l.borrow().is_empty()));
    }
}
