//! Forward simulation of the stance under given controls (Dormand–Prince 5(4), adaptive), used
//! to verify solved gaits independently of the collocation equations.

use serde::{Deserialize, Serialize};

use crate::physics::{self, State};
use crate::ModelParams;

/// Tolerances of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Relative tolerance per step.
    pub rtol: f64,
    /// Absolute tolerance per step.
    pub atol: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rtol: 1e-11,
            atol: 1e-13,
        }
    }
}

/// The integration failed (step size underflow, too many steps, or a non-finite state).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the simulation failed at t = {t}")]
pub struct SimulationError {
    /// Time reached.
    pub t: f64,
}

const MAX_STEPS: usize = 200_000;

/// Integrate `ẏ = f(t, y)` from `t0` to `t1` with Dormand–Prince 5(4) and step-size control;
/// returns the state at `t1` and the number of accepted steps.
pub fn dormand_prince<const N: usize>(
    f: impl Fn(f64, &[f64; N]) -> [f64; N],
    t0: f64,
    t1: f64,
    y0: [f64; N],
    tol: Tolerances,
) -> Result<([f64; N], usize), SimulationError> {
    const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
    const A: [[f64; 6]; 7] = [
        [0.0; 6],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ];
    // Fifth-order weights are the last row of A; these are the fourth-order ones.
    const B4: [f64; 7] = [
        5179.0 / 57600.0,
        0.0,
        7571.0 / 16695.0,
        393.0 / 640.0,
        -92097.0 / 339200.0,
        187.0 / 2100.0,
        1.0 / 40.0,
    ];
    let span = t1 - t0;
    if span <= 0.0 {
        return Ok((y0, 0));
    }
    let mut t = t0;
    let mut y = y0;
    let mut h = span / 16.0;
    let mut steps = 0;
    let mut k = [[0.0; N]; 7];
    k[0] = f(t, &y);
    for _ in 0..MAX_STEPS {
        if t >= t1 {
            return Ok((y, steps));
        }
        let last = t + h >= t1;
        if last {
            h = t1 - t;
        }
        // Stage `s`'s state and its weighted slope sums.
        let combine = |s: usize, k: &[[f64; N]; 7]| {
            let (mut ys, mut sums) = (y, [0.0; N]);
            for i in 0..N {
                let mut acc = 0.0;
                for (j, kj) in k.iter().enumerate().take(s) {
                    acc += A[s][j] * kj[i];
                }
                ys[i] += h * acc;
                sums[i] = acc;
            }
            (ys, sums)
        };
        for s in 1..6 {
            let (ys, _) = combine(s, &k);
            k[s] = f(t + C[s] * h, &ys);
        }
        // The last stage is at the fifth-order solution (its weights are A's last row).
        let (y5, d5) = combine(6, &k);
        k[6] = f(t + C[6] * h, &y5);
        let mut err = 0.0f64;
        for i in 0..N {
            let mut d4 = 0.0;
            for s in 0..7 {
                d4 += B4[s] * k[s][i];
            }
            let d5 = d5[i];
            let sc = tol.atol + tol.rtol * y[i].abs().max(y5[i].abs());
            err = err.max((h * (d5 - d4) / sc).abs());
        }
        if !err.is_finite() {
            return Err(SimulationError { t });
        }
        if err <= 1.0 {
            t = if last { t1 } else { t + h };
            y = y5;
            k[0] = k[6];
            steps += 1;
            if y.iter().any(|v| !v.is_finite()) {
                return Err(SimulationError { t });
            }
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        h *= factor;
        if h < 1e-14 * span {
            return Err(SimulationError { t });
        }
    }
    Err(SimulationError { t })
}

/// The stance dynamics with controls `controls(t) = (u, τ)`, integrated from `t0` to `t1`.
pub fn simulate_stance(
    params: &ModelParams,
    start: &State<f64>,
    controls: impl Fn(f64) -> (f64, f64),
    t0: f64,
    t1: f64,
    tol: Tolerances,
) -> Result<(State<f64>, usize), SimulationError> {
    let rhs = |t: f64, y: &[f64; 6]| {
        let (u, tau) = controls(t);
        physics::dynamics(params, &State::from_array(*y), u, tau)
    };
    let (y, steps) = dormand_prince(rhs, t0, t1, start.to_array(), tol)?;
    Ok((State::from_array(y), steps))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_harmonic_oscillator() {
        let f = |_t: f64, y: &[f64; 2]| [y[1], -y[0]];
        let (y, steps) = dormand_prince(f, 0.0, 10.0, [1.0, 0.0], Tolerances::default()).unwrap();
        assert!((y[0] - 10f64.cos()).abs() < 1e-9, "{}", y[0] - 10f64.cos());
        assert!((y[1] + 10f64.sin()).abs() < 1e-9);
        assert!(steps > 10);
    }

    #[test]
    fn ballistic_flight_is_exact() {
        // No leg force (r0 follows r), no torque: the body falls freely.
        let p = ModelParams {
            stiffness: 1e-9,
            damping: 0.0,
            ..ModelParams::default()
        };
        let s = State {
            x: -0.3,
            y: 0.9,
            vx: 1.0,
            vy: 0.2,
            r0: 0.0,
            r0_dot: 0.0,
        };
        let (end, _) = simulate_stance(
            &ModelParams { ..p },
            &s,
            |_| (0.0, 0.0),
            0.0,
            0.5,
            Tolerances::default(),
        )
        .unwrap();
        // A tiny spring force remains; it is far below the tolerance checked here.
        assert!((end.x - (s.x + 0.5)).abs() < 1e-8);
        assert!((end.y - (s.y + 0.2 * 0.5 - 0.5 * 0.25)).abs() < 1e-8);
    }
}
