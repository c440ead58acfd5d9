//! The barrier parameter `μ` and the fraction to the boundary `τ`: the monotone
//! (Fiacco–McCormick) update and the adaptive one, Mehrotra's probing with the kkt-error
//! globalization (IPOPT's `IpMonotoneMuUpdate`, `IpAdaptiveMuUpdate` and `IpProbingMuOracle`).

use super::iterate::{Direction, Iterate};
use super::newton::NewtonSystem;
use crate::kkt::KktSolver;
use crate::{Limits, MuStrategy, Options, Statistics};

const TAU_MIN: f64 = 0.99;
/// The free mode must reduce the optimality error below this fraction of the worst of the
/// recent ones (IPOPT's `adaptive_mu_kkterror_red_fact`).
const KAPPA_KKT: f64 = 0.9999;
/// The monotone mode starts from this fraction of the mean complementarity.
const MONOTONE_INIT_FACTOR: f64 = 0.8;
const MU_MAX: f64 = 1e5;
const MU_MAX_FACTOR: f64 = 1e3;
/// Optimality errors remembered by the free mode (IPOPT's `adaptive_mu_kkterror_red_iters`).
const KKT_REFS: usize = 4;

/// What a barrier update changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct BarrierChange {
    /// `μ` changed: the filter belongs to another barrier problem.
    pub reset_filter: bool,
    /// The monotone rule decreased `μ` (the barrier problem was solved, or steps were tiny).
    pub decreased: bool,
}

/// `μ`, `τ` and the state of the adaptive strategy.
pub(crate) struct BarrierUpdate {
    mu: f64,
    tau: f64,
    /// The adaptive strategy applies (never in the restoration phase).
    adaptive: bool,
    /// Adaptive strategy: probing (free) mode, else monotone.
    free_mode: bool,
    /// Adaptive strategy: upper bound of a probed `μ`.
    mu_max: f64,
    /// Adaptive strategy: ring buffer of the optimality errors of recent free-mode iterates.
    kkt_refs: [f64; KKT_REFS],
    n_refs: usize,
    next_ref: usize,
    /// Low enough for both the scaled and the unscaled complementarity tests: with `tol`
    /// above `compl_inf_tol`, a floor of `tol / 10` would hold the complementarity above what
    /// the termination test accepts (IPOPT's floor also uses the smaller one).
    floor: f64,
    mu_init: f64,
    mu_min: f64,
    kappa_eps: f64,
    kappa_mu: f64,
    theta_mu: f64,
}

impl BarrierUpdate {
    pub(crate) fn new(o: &Options, limits: &Limits, is_restoration: bool) -> Self {
        Self {
            mu: o.mu_init,
            tau: TAU_MIN,
            adaptive: o.mu_strategy == MuStrategy::Adaptive && !is_restoration,
            free_mode: true,
            mu_max: MU_MAX,
            kkt_refs: [0.0; KKT_REFS],
            n_refs: 0,
            next_ref: 0,
            floor: o.mu_min.max(limits.tol.min(o.compl_inf_tol) / 10.0),
            mu_init: o.mu_init,
            mu_min: o.mu_min,
            kappa_eps: o.barrier_tol_factor,
            kappa_mu: o.mu_linear_decrease_factor,
            theta_mu: o.mu_superlinear_decrease_power,
        }
    }

    pub(crate) fn mu(&self) -> f64 {
        self.mu
    }

    pub(crate) fn tau(&self) -> f64 {
        self.tau
    }

    fn set(&mut self, mu: f64) {
        self.mu = mu;
        self.tau = TAU_MIN.max(1.0 - mu);
    }

    /// The initial `μ`: `mu` if given (a warm start), else `mu_init`; not below `mu_min`.
    pub(crate) fn start(&mut self, mu: Option<f64>) {
        self.set(mu.unwrap_or(self.mu_init).max(self.mu_min));
    }

    /// Bounds the probed `μ` by the initial complementarity (once the start is known).
    pub(crate) fn start_mu_max(&mut self, average_complementarity: Option<f64>) {
        self.mu_max = MU_MAX
            .min(MU_MAX_FACTOR * average_complementarity.unwrap_or(1.0))
            .max(self.mu);
    }

    /// The update at the start of an iteration whose optimality error at `μ = 0` is `e0`;
    /// `tiny_steps` consecutive tiny steps force a monotone decrease.
    pub(crate) fn update(&mut self, it: &mut Iterate, e0: f64, tiny_steps: usize) -> BarrierChange {
        let mut change = BarrierChange::default();
        if self.adaptive && self.free_mode {
            // Globalization of the free mode (IPOPT's kkt-error): the optimality error must
            // keep falling against the last few accepted iterates, else fall back to the
            // monotone strategy from the current complementarity.
            let worst_ref = self.kkt_refs[..self.n_refs].iter().fold(0.0f64, |a, &v| a.max(v));
            if self.n_refs > 0 && e0 > KAPPA_KKT * worst_ref {
                self.free_mode = false;
                let avg = it.average_complementarity().unwrap_or(self.mu);
                self.set(self.floor.max(MONOTONE_INIT_FACTOR * avg));
                change.reset_filter = true;
            } else {
                self.kkt_refs[self.next_ref] = e0;
                self.next_ref = (self.next_ref + 1) % KKT_REFS;
                self.n_refs = (self.n_refs + 1).min(KKT_REFS);
            }
        }
        if !self.adaptive || !self.free_mode {
            // Monotone barrier update, possibly several times in one iteration.
            let mut forced = tiny_steps >= 2;
            while self.mu > self.floor && (forced || it.optimality_error(self.mu) <= self.kappa_eps * self.mu)
            {
                forced = false;
                change.decreased = true;
                self.set(
                    self.floor
                        .max((self.kappa_mu * self.mu).min(self.mu.powf(self.theta_mu))),
                );
                change.reset_filter = true;
            }
            if self.adaptive && change.decreased {
                // The barrier problem was solved: back to the free mode.
                self.free_mode = true;
                self.n_refs = 0;
            }
        }
        change
    }

    /// Whether `μ` is chosen by probing after the factorization of this iteration.
    pub(crate) fn probing(&self) -> bool {
        self.adaptive && self.free_mode
    }

    /// Free mode: `μ` from Mehrotra's probing with the factorized Newton matrix, within
    /// `[floor, mu_max]`. Returns whether `μ` changed.
    pub(crate) fn probe<K: KktSolver + ?Sized>(
        &mut self,
        it: &mut Iterate,
        dir: &mut Direction,
        newton: &mut NewtonSystem<'_, K>,
        stats: &mut Statistics,
    ) -> bool {
        let Some(mu) = probe_mu(it, dir, newton, stats) else {
            return false;
        };
        let mu = mu.max(self.floor).min(self.mu_max);
        if mu == self.mu {
            return false;
        }
        self.set(mu);
        true
    }
}

/// Mehrotra's probing heuristic: the affine-scaling step (`μ = 0`) with the current
/// factorization, and `μ = σ · mean complementarity` with `σ = (μ_aff / μ_mean)³`. Leaves the
/// affine direction in `dir` and `it.grad_phi` at `μ = 0`.
fn probe_mu<K: KktSolver + ?Sized>(
    it: &mut Iterate,
    dir: &mut Direction,
    newton: &mut NewtonSystem<'_, K>,
    stats: &mut Statistics,
) -> Option<f64> {
    let avg = it.average_complementarity()?;
    it.barrier_gradient(0.0);
    newton.set_rhs(it, None);
    if newton.solve_refined(it, stats).is_err() {
        return None;
    }
    dir.unpack(&mut newton.sol, it, 0.0);
    let a_pr = Direction::max_primal_step(dir.dw(), it, 1.0);
    let a_du = dir.max_dual_step(it, 1.0);
    let (b, dw) = (&it.bounds, dir.dw());
    let (mut sum, mut count) = (0.0, 0usize);
    for (i, &d) in dw.iter().enumerate() {
        if b.has_lower[i] {
            sum += (it.w[i] + a_pr * d - b.lower[i]) * (it.zl[i] + a_du * dir.dzl[i]);
            count += 1;
        }
        if b.has_upper[i] {
            sum += (b.upper[i] - it.w[i] - a_pr * d) * (it.zu[i] + a_du * dir.dzu[i]);
            count += 1;
        }
    }
    let mu_aff = (sum / count as f64).max(0.0);
    let sigma = (mu_aff / avg).powi(3).min(1.0);
    let new = sigma * avg;
    new.is_finite().then_some(new)
}
