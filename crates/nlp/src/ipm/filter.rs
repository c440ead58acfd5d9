//! The filter and its test of trial points (IPOPT's `IpFilter` and `IpFilterLSAcceptor`;
//! Wächter & Biegler 2006, section 2.3).

const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const DELTA_SWITCH: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ETA_PHI: f64 = 1e-8;
const GAMMA_ALPHA: f64 = 0.05;

/// The constraint violation `θ = ‖c‖₁` of the filter.
pub(crate) fn theta(c: &[f64]) -> f64 {
    c.iter().map(|v| v.abs()).sum()
}

/// The filter: pairs `(θ, φ)` that a trial point must improve on.
pub(crate) struct Filter {
    entries: Vec<(f64, f64)>,
}

impl Filter {
    fn with_capacity(c: usize) -> Self {
        Self {
            entries: Vec::with_capacity(c),
        }
    }

    /// Whether `(θ, φ)` is dominated by an entry.
    pub(crate) fn rejects(&self, theta: f64, phi: f64) -> bool {
        self.entries.iter().any(|&(t, p)| theta >= t && phi >= p)
    }

    /// Adds `(θ, φ)`, dropping the entries it dominates.
    pub(crate) fn add(&mut self, theta: f64, phi: f64) {
        self.entries.retain(|&(t, p)| !(t >= theta && p >= phi));
        self.entries.push((theta, phi));
    }
}

/// How a trial point passed the filter test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StepKind {
    /// The switching condition held and the barrier function decreased enough (Armijo): the
    /// filter is left as it is.
    FType,
    /// The constraint violation or the barrier function decreased enough: the filter is
    /// augmented with the current point.
    HType,
}

/// The filter with the bounds on the constraint violation it works within.
pub(crate) struct FilterAcceptor {
    filter: Filter,
    /// Trial points above this violation are refused.
    theta_max: f64,
    /// Below this violation the switching condition may make a step f-type.
    theta_min: f64,
}

impl FilterAcceptor {
    pub(crate) fn new() -> Self {
        Self {
            filter: Filter::with_capacity(64),
            theta_max: 0.0,
            theta_min: 0.0,
        }
    }

    /// Sets the violation bounds from the starting point's violation `theta0`.
    pub(crate) fn start(&mut self, theta0: f64) {
        self.theta_max = 1e4 * theta0.max(1.0);
        self.theta_min = 1e-4 * theta0.max(1.0);
    }

    /// Empties the filter (the barrier problem changed).
    pub(crate) fn reset(&mut self) {
        self.filter.entries.clear();
    }

    pub(crate) fn filter(&self) -> &Filter {
        &self.filter
    }

    /// Adds the current point `(θ, φ)` itself (before the restoration phase).
    pub(crate) fn add(&mut self, theta: f64, phi: f64) {
        self.filter.add(theta, phi);
    }

    /// The smallest step before the line search gives up, from the current `θ` and the
    /// directional derivative `gd` of the barrier function.
    pub(crate) fn alpha_min(&self, theta: f64, gd: f64) -> f64 {
        if gd < 0.0 {
            let a = GAMMA_THETA.min(-GAMMA_PHI * theta / gd);
            if theta <= self.theta_min {
                GAMMA_ALPHA * a.min(DELTA_SWITCH * theta.powf(S_THETA) / (-gd).powf(S_PHI))
            } else {
                GAMMA_ALPHA * a
            }
        } else {
            GAMMA_ALPHA * GAMMA_THETA
        }
    }

    /// The acceptance test of the trial point `(θ_t, φ_t)` reached with step `alpha` from
    /// `(θ, φ)`; `Some` if it passes.
    pub(crate) fn test(
        &self,
        alpha: f64,
        theta: f64,
        phi: f64,
        gd: f64,
        theta_t: f64,
        phi_t: f64,
    ) -> Option<StepKind> {
        if !phi_t.is_finite() || theta_t > self.theta_max || self.filter.rejects(theta_t, phi_t) {
            return None;
        }
        let switching = gd < 0.0 && alpha * (-gd).powf(S_PHI) > DELTA_SWITCH * theta.powf(S_THETA);
        if theta <= self.theta_min && switching {
            // Armijo on the barrier function; relative slack for round-off as IPOPT does.
            let slack = 10.0 * f64::EPSILON * phi.abs();
            return (phi_t - phi - slack <= ETA_PHI * alpha * gd).then_some(StepKind::FType);
        }
        let slack = 10.0 * f64::EPSILON * phi.abs();
        (theta_t <= (1.0 - GAMMA_THETA) * theta || phi_t - phi - slack <= -GAMMA_PHI * theta)
            .then_some(StepKind::HType)
    }

    /// A step of `kind` from `(θ, φ)` was taken: augment the filter after an h-type one.
    pub(crate) fn taken(&mut self, kind: StepKind, theta: f64, phi: f64) {
        if kind == StepKind::HType {
            self.filter
                .add((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
        }
    }
}
