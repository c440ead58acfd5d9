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
        eprintln!(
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
        );
    }
}
