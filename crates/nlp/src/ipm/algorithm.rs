//! The primal-dual barrier method with a filter line search (Wächter & Biegler 2006): the
//! parts put together and the main loop (IPOPT's `IpIpoptAlg`).

use std::time::Instant;

use super::barrier::BarrierUpdate;
use super::convergence::{ConvergenceCheck, Verdict};
use super::filter::{theta, Filter, FilterAcceptor};
use super::init::{bound_multipliers, least_squares_multipliers, primal_point, InitialIterate};
use super::iterate::{Direction, Iterate};
use super::layout::{Bounds, Layout};
use super::line_search::{LineSearch, SearchFrom, Step};
use super::log::{Log, StepReport};
use super::max_abs;
use super::newton::NewtonSystem;
use super::perturbation::PerturbationHandler;
use crate::kkt::KktSolver;
use crate::{Limits, Options, Problem, Statistics, Status};

/// Functions the restoration phase gives the inner solve.
pub(crate) trait Monitor<P: ?Sized> {
    /// Called after each step taken with the problem, `w` and `g(x)`; `true` stops the solve
    /// with [`Outcome::Stopped`].
    fn stop_after_step(&mut self, problem: &mut P, w: &[f64], g: &[f64]) -> bool;
}

/// The monitor of a top-level solve: never stops.
pub(crate) struct NoMonitor;
impl<P: ?Sized> Monitor<P> for NoMonitor {
    fn stop_after_step(&mut self, _: &mut P, _: &[f64], _: &[f64]) -> bool {
        false
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    Status(Status),
    /// The monitor asked to stop (restoration succeeded).
    Stopped,
}

/// Settings of one run.
pub(crate) struct RunSettings<'o> {
    pub options: &'o Options,
    /// The tolerance and limits of this solve (in place of the options' own).
    pub limits: Limits,
    /// Objective and constraint scaling of the problem, for the unscaled termination tests.
    pub obj_scale: f64,
    pub con_scale: &'o [f64],
    pub is_restoration: bool,
    pub start_time: Instant,
    pub iteration_offset: usize,
    /// Start with the `δc` regularization (a previous solve of this structure needed it).
    pub needs_delta_c: bool,
}

/// Final state of a run, in internal (scaled) form.
pub(crate) struct RunResult {
    pub outcome: Outcome,
    pub w: Vec<f64>,
    pub lambda: Vec<f64>,
    pub z_lower: Vec<f64>,
    pub z_upper: Vec<f64>,
    pub iterations: usize,
    /// Whether the KKT matrix needed the `δc` regularization.
    pub needs_delta_c: bool,
}

/// What the algorithm hands the restoration phase.
pub(crate) struct RestorationRequest<'r, P: ?Sized> {
    pub problem: &'r mut P,
    pub layout: &'r Layout,
    pub bounds: &'r Bounds,
    pub w: &'r [f64],
    pub z_lower: &'r [f64],
    pub z_upper: &'r [f64],
    pub cres: &'r [f64],
    pub mu: f64,
    pub theta: f64,
    pub filter: &'r Filter,
    pub iteration: usize,
    pub stats: &'r mut Statistics,
}

/// What the restoration phase returns.
pub(crate) enum RestorationReply {
    Success {
        w: Vec<f64>,
        z_lower: Vec<f64>,
        z_upper: Vec<f64>,
        iterations: usize,
    },
    Failed {
        status: Status,
        iterations: usize,
    },
}

/// One run of the algorithm: its parts, each with its own state. Everything is allocated in
/// [`Algorithm::new`]; the iterations reuse it.
pub(crate) struct Algorithm<'a, K: KktSolver + ?Sized> {
    settings: RunSettings<'a>,
    stats: &'a mut Statistics,
    it: Iterate<'a>,
    dir: Direction,
    newton: NewtonSystem<'a, K>,
    perturbation: PerturbationHandler,
    barrier: BarrierUpdate,
    filter: FilterAcceptor,
    line_search: LineSearch,
    convergence: ConvergenceCheck,
    log: Log,
}

impl<'a, K: KktSolver + ?Sized> Algorithm<'a, K> {
    /// Sets up the run; `kkt` must already have analysed `lay.kkt_structure()`.
    pub(crate) fn new(
        lay: &'a Layout,
        kkt: &'a mut K,
        settings: RunSettings<'a>,
        stats: &'a mut Statistics,
    ) -> Self {
        let o = settings.options;
        let bounds = Bounds::relaxed(lay, o, settings.con_scale);
        Self {
            it: Iterate::new(lay, bounds, o.print_log),
            dir: Direction::new(lay),
            newton: NewtonSystem::new(kkt, lay),
            perturbation: PerturbationHandler::new(settings.needs_delta_c),
            barrier: BarrierUpdate::new(o, &settings.limits, settings.is_restoration),
            filter: FilterAcceptor::new(),
            line_search: LineSearch::new(lay.nw(), lay.m),
            convergence: ConvergenceCheck::default(),
            log: Log::new(
                o.print_log,
                settings.is_restoration,
                settings.obj_scale,
                stats.pivoting_factorizations,
            ),
            settings,
            stats,
        }
    }

    /// Runs the algorithm from `start`.
    pub(crate) fn run<P: Problem + ?Sized, M: Monitor<P>>(
        mut self,
        p: &mut P,
        start: &InitialIterate,
        monitor: &mut M,
        restoration: &mut dyn FnMut(&mut RestorationRequest<'_, P>) -> RestorationReply,
    ) -> RunResult {
        if let Err(s) = self.initialize(p, start) {
            return self.finish(Outcome::Status(s), 0);
        }
        self.log.header();
        let mut iter = 0usize;
        let mut step = StepReport::default();
        loop {
            let e0 = self.it.optimality_error(0.0);
            let iteration = self.settings.iteration_offset + iter;
            let mu = self.barrier.mu();
            self.log.line(
                &mut self.it,
                iteration,
                mu,
                self.perturbation.delta_w(),
                &step,
                self.stats,
            );
            let at_acceptable_level =
                match self
                    .convergence
                    .check(&self.settings, &mut self.it, e0, iteration)
                {
                    Verdict::Stop(s) => return self.finish(Outcome::Status(s), iter),
                    Verdict::Continue { at_acceptable_level } => at_acceptable_level,
                };
            self.update_barrier_parameter(e0);
            iter += 1;
            if !self.it.evaluate_hessian(p, self.stats) {
                return self.finish(Outcome::Status(Status::NumericalFailure), iter);
            }
            let have_direction = self.compute_search_direction();
            let theta = theta(&self.it.cres);
            let phi = self.it.barrier(self.barrier.mu());
            let found = if have_direction {
                step.dnorm = max_abs(self.dir.dw());
                self.search_step(p, theta, phi)
            } else {
                None
            };
            let Some(s) = found else {
                let iteration = self.settings.iteration_offset + iter;
                match self.without_a_step(p, restoration, at_acceptable_level, theta, phi, iteration) {
                    Ok(iterations) => {
                        iter += iterations;
                        step = StepReport {
                            alpha_dual: 1.0,
                            alpha_primal: 1.0,
                            trials: 0,
                            ..step
                        };
                        continue;
                    }
                    Err((status, iterations)) => {
                        return self.finish(Outcome::Status(status), iter + iterations);
                    }
                }
            };
            step.alpha_primal = s.alpha_primal;
            step.alpha_dual = s.alpha_dual;
            step.trials = s.trials;
            if self.settings.is_restoration && monitor.stop_after_step(p, &self.it.w, &self.it.g) {
                return self.finish(Outcome::Stopped, iter);
            }
        }
    }

    /// The starting iterate, `μ` and the filter's bounds.
    fn initialize<P: Problem + ?Sized>(&mut self, p: &mut P, start: &InitialIterate) -> Result<(), Status> {
        let o = self.settings.options;
        let trial_g = self.line_search.trial_g();
        if !primal_point(p, self.stats, &mut self.it, start, o.bound_frac, trial_g) {
            return Err(Status::NumericalFailure);
        }
        self.barrier.start(start.mu);
        bound_multipliers(&mut self.it, start, self.barrier.mu());
        if !self.it.evaluate(p, self.stats) {
            return Err(Status::NumericalFailure);
        }
        match start.lambda {
            Some(l) => self.it.lam.copy_from_slice(l),
            None => {
                least_squares_multipliers(&mut self.it, &mut self.newton, self.stats, o.constr_mult_init_max)
            }
        }
        self.it.invalidate();
        self.barrier.start_mu_max(self.it.average_complementarity());
        self.filter.start(theta(&self.it.cres));
        Ok(())
    }

    /// The barrier update at the start of an iteration (`e0`: the optimality error at `μ = 0`).
    fn update_barrier_parameter(&mut self, e0: f64) {
        let change = self
            .barrier
            .update(&mut self.it, e0, self.line_search.tiny_steps());
        if change.decreased {
            self.line_search.reset_tiny_steps();
        }
        if change.reset_filter {
            self.filter.reset();
        }
    }

    /// Factorizes the Newton matrix with inertia correction, lets the adaptive barrier probe
    /// `μ`, and solves for the direction. `false` if there is none.
    fn compute_search_direction(&mut self) -> bool {
        let factorized = self.newton.factorize_with_correction(
            &mut self.it,
            &mut self.perturbation,
            self.barrier.mu(),
            self.stats,
        );
        if factorized
            && self.barrier.probing()
            && self
                .barrier
                .probe(&mut self.it, &mut self.dir, &mut self.newton, self.stats)
        {
            self.filter.reset();
        }
        let mu = self.barrier.mu();
        self.it.barrier_gradient(mu);
        let solved = factorized && {
            self.newton.set_rhs(&mut self.it, None);
            self.newton.solve_refined(&self.it, self.stats).is_ok()
        };
        if solved {
            self.dir.unpack(&mut self.newton.sol, &self.it, mu);
        }
        solved
    }

    /// The filter line search along the direction from the current iterate (`θ`, `φ`): the
    /// step taken, now the iterate, if any.
    fn search_step<P: Problem + ?Sized>(&mut self, p: &mut P, theta: f64, phi: f64) -> Option<Step> {
        self.line_search.search(
            p,
            self.stats,
            &mut SearchFrom {
                it: &mut self.it,
                dir: &mut self.dir,
                newton: &mut self.newton,
                filter: &mut self.filter,
                mu: self.barrier.mu(),
                tau: self.barrier.tau(),
                theta,
                phi,
            },
        )
    }

    /// When no step was found from the current iterate (`θ`, `φ`): stop at a point of the
    /// acceptable level, fail where there is nothing to restore (in the restoration phase, or
    /// without constraints), else run the restoration phase. As [`Algorithm::restore`]:
    /// `Ok(iterations)` to go on from the restored point, `Err((status, iterations))` when the
    /// solve ends.
    fn without_a_step<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        restoration: &mut dyn FnMut(&mut RestorationRequest<'_, P>) -> RestorationReply,
        at_acceptable_level: bool,
        theta: f64,
        phi: f64,
        iteration: usize,
    ) -> Result<usize, (Status, usize)> {
        // No progress from a point that meets the looser tolerances: stop there (IPOPT's
        // acceptable level) rather than restore feasibility it has.
        if at_acceptable_level && !self.line_search.derivatives_failed() {
            return Err((Status::Acceptable, 0));
        }
        if self.settings.is_restoration {
            return Err((Status::RestorationFailed, 0));
        }
        if self.it.lay.m == 0 {
            return Err((Status::NumericalFailure, 0));
        }
        self.restore(p, restoration, theta, phi, iteration)
    }

    /// The restoration phase from the current iterate (`θ`, `φ`), which the filter first
    /// takes in. `Ok(iterations)` when it returned a point the filter accepts, now the
    /// iterate; `Err((status, iterations))` when the solve ends.
    fn restore<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        restoration: &mut dyn FnMut(&mut RestorationRequest<'_, P>) -> RestorationReply,
        theta: f64,
        phi: f64,
        iteration: usize,
    ) -> Result<usize, (Status, usize)> {
        self.filter.add(theta, phi);
        let it = &self.it;
        let mut req = RestorationRequest {
            problem: p,
            layout: it.lay,
            bounds: &it.bounds,
            w: &it.w,
            z_lower: &it.zl,
            z_upper: &it.zu,
            cres: &it.cres,
            mu: self.barrier.mu(),
            theta,
            filter: self.filter.filter(),
            iteration,
            stats: &mut *self.stats,
        };
        let (w, z_lower, z_upper, iterations) = match restoration(&mut req) {
            RestorationReply::Success {
                w,
                z_lower,
                z_upper,
                iterations,
            } => (w, z_lower, z_upper, iterations),
            RestorationReply::Failed { status, iterations } => return Err((status, iterations)),
        };
        self.log.reported(self.stats);
        let it = &mut self.it;
        it.w.copy_from_slice(&w);
        for i in 0..it.w.len() {
            it.zl[i] = if it.bounds.has_lower[i] { z_lower[i] } else { 0.0 };
            it.zu[i] = if it.bounds.has_upper[i] { z_upper[i] } else { 0.0 };
        }
        if !it.evaluate(p, self.stats) {
            return Err((Status::NumericalFailure, iterations));
        }
        let max = self.settings.options.constr_mult_init_max;
        least_squares_multipliers(it, &mut self.newton, self.stats, max);
        self.perturbation.forget_last_delta_w();
        Ok(iterations)
    }

    fn finish(mut self, outcome: Outcome, iterations: usize) -> RunResult {
        let (dual, _, compl) = self.it.errors(0.0);
        let os = self.settings.obj_scale;
        self.stats.dual_infeasibility = dual / os;
        self.stats.complementarity = compl / os;
        self.stats.final_mu = self.barrier.mu();
        RunResult {
            outcome,
            w: self.it.w,
            lambda: self.it.lam,
            z_lower: self.it.zl,
            z_upper: self.it.zu,
            iterations,
            needs_delta_c: self.perturbation.needs_delta_c(),
        }
    }
}
