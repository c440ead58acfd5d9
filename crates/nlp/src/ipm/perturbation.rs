//! The inertia correction: the regularizations `δ_w`, `δ_c` of the KKT matrix (IPOPT's
//! `IpPDPerturbationHandler`; Algorithm IC of Wächter & Biegler 2006, section 3.1).

const DELTA_W_INIT: f64 = 1e-4;
const DELTA_W_MIN: f64 = 1e-20;
const DELTA_W_MAX: f64 = 1e40;
const KAPPA_W_MINUS: f64 = 1.0 / 3.0;
const KAPPA_W_PLUS: f64 = 8.0;
const KAPPA_W_PLUS_BAR: f64 = 100.0;
const DELTA_C_BAR: f64 = 1e-8;
const KAPPA_C: f64 = 0.25;

/// The regularization tried for one factorization: `[W + Σ + δ_w I, Jᵀ; J, −δ_c I]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Perturbation {
    pub delta_w: f64,
    pub delta_c: f64,
}

/// The δ state kept across the factorizations of a run.
pub(crate) struct PerturbationHandler {
    /// `δ_w` of the last successful factorization (for the log).
    delta_w: f64,
    /// The last positive `δ_w`, from which the next correction starts.
    delta_w_last: f64,
    /// A structurally singular KKT matrix (a constraint pivoted before its variables in the
    /// fill-reducing order) stays singular: once `δ_c` was needed, start with it.
    delta_c_sticky: bool,
    /// The run's first Newton matrix needed `δ_c`, or a previous run's did. Only this is handed
    /// on to later solves, so that they take the path this one took whatever was solved before.
    delta_c_structural: bool,
    /// A Newton matrix has been factorized in this run.
    factorized_once: bool,
    /// The trial in progress, with the `δ_c` it would switch to and whether there are
    /// constraints to regularize.
    trial: Perturbation,
    delta_c_value: f64,
    has_constraints: bool,
}

impl PerturbationHandler {
    /// `needs_delta_c`: a previous solve of this structure found `δ_c` necessary.
    pub(crate) fn new(needs_delta_c: bool) -> Self {
        Self {
            delta_w: 0.0,
            delta_w_last: 0.0,
            delta_c_sticky: needs_delta_c,
            delta_c_structural: needs_delta_c,
            factorized_once: false,
            trial: Perturbation {
                delta_w: 0.0,
                delta_c: 0.0,
            },
            delta_c_value: 0.0,
            has_constraints: false,
        }
    }

    /// The first regularization to try for a new matrix at barrier parameter `mu`.
    pub(crate) fn first(&mut self, mu: f64, has_constraints: bool) -> Perturbation {
        self.has_constraints = has_constraints;
        self.delta_c_value = DELTA_C_BAR * mu.powf(KAPPA_C);
        let delta_c = if self.delta_c_sticky && has_constraints {
            self.delta_c_value
        } else {
            0.0
        };
        self.trial = Perturbation {
            delta_w: 0.0,
            delta_c,
        };
        self.trial
    }

    /// The next regularization after the factorization with the last one was singular or had
    /// the wrong inertia; `None` when `δ_w` would exceed its maximum.
    pub(crate) fn next(&mut self, singular: bool) -> Option<Perturbation> {
        let t = &mut self.trial;
        if singular && t.delta_c == 0.0 && self.has_constraints {
            if !self.factorized_once {
                self.delta_c_structural = true;
            }
            t.delta_c = self.delta_c_value;
            return Some(*t);
        }
        if t.delta_w == 0.0 {
            t.delta_w = if self.delta_w_last == 0.0 {
                DELTA_W_INIT
            } else {
                DELTA_W_MIN.max(KAPPA_W_MINUS * self.delta_w_last)
            };
        } else {
            t.delta_w *= if self.delta_w_last == 0.0 {
                KAPPA_W_PLUS_BAR
            } else {
                KAPPA_W_PLUS
            };
        }
        if t.delta_w > DELTA_W_MAX {
            return None;
        }
        Some(*t)
    }

    /// The last regularization gave the right inertia.
    pub(crate) fn succeeded(&mut self) {
        let t = self.trial;
        self.delta_w = t.delta_w;
        if t.delta_w > 0.0 {
            self.delta_w_last = t.delta_w;
        }
        if t.delta_c > 0.0 && t.delta_w == 0.0 {
            self.delta_c_sticky = true;
        }
        self.factorized_once = true;
    }

    /// Start the next correction afresh (after the restoration phase moved the iterate).
    pub(crate) fn forget_last_delta_w(&mut self) {
        self.delta_w_last = 0.0;
    }

    /// `δ_w` of the last successful factorization.
    pub(crate) fn delta_w(&self) -> f64 {
        self.delta_w
    }

    /// Whether later solves of this structure should start with `δ_c`.
    pub(crate) fn needs_delta_c(&self) -> bool {
        self.delta_c_structural
    }
}
