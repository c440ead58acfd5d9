//! The optima satisfy the first-order conditions of the program as its plain values define it:
//! the Lagrangian's gradient, by central differences of the objective and constraint values
//! (the `f64` evaluation, not the derivative pass the solver used), vanishes at the returned
//! point and multipliers. A wrong Jacobian in the derivative pass would move the optimum and
//! fail this; a wrong Hessian only changes the path (the derivative tests catch it).
//! Run with `--release`: each solve takes milliseconds there.

mod common;

use common::{solver, targets};
use gait::{Model, ModelParams, Transcription};
use nlp::Problem;

/// Gaits across the paper's range: apex height, velocity, α, damping.
const GAITS: [(f64, f64, f64, f64); 4] = [
    (0.6, 1.0, 0.5, 0.4),
    (0.95, 1.0, 0.0, 0.4),
    (1.05, 0.8, 1.0, 0.1),
    (1.2, 1.0, 0.5, 0.4),
];

#[test]
fn optima_are_stationary_by_finite_differences() {
    for model in [Model::Aslip, Model::Aaslip] {
        let mut s = solver(model, &Transcription::default());
        for (h, v, alpha, damping) in GAITS {
            let params = ModelParams {
                damping,
                ..ModelParams::default()
            };
            let g = s.solve(&params, &targets(h, v, alpha)).unwrap();
            assert!(
                g.is_optimal(),
                "{model:?} {h} {v} {alpha} {damping}: {:?}",
                g.status
            );
            let raw = g.raw.clone();
            let p = s.problem();
            let (n, m) = (p.num_variables(), p.num_constraints());
            assert_eq!((raw.x.len(), raw.lambda.len()), (n, m));
            let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
            p.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
            let (mut cp, mut cm) = (vec![0.0; m], vec![0.0; m]);
            let mut worst = 0.0f64;
            let mut scale = 1.0f64;
            for i in (0..n).filter(|&i| xl[i] < xu[i]) {
                let step = 1e-6 * raw.x[i].abs().max(1.0);
                let (mut xp, mut xm) = (raw.x.clone(), raw.x.clone());
                xp[i] += step;
                xm[i] -= step;
                let df = (p.objective(&xp).unwrap() - p.objective(&xm).unwrap()) / (2.0 * step);
                p.constraints(&xp, &mut cp).unwrap();
                p.constraints(&xm, &mut cm).unwrap();
                let jtl: f64 = (0..m)
                    .map(|j| raw.lambda[j] * (cp[j] - cm[j]) / (2.0 * step))
                    .sum();
                let r = df + jtl - raw.z_lower[i] + raw.z_upper[i];
                worst = worst.max(r.abs());
                scale = scale.max(df.abs()).max(jtl.abs());
            }
            // Central differences are good to about 1e-9 here; a wrong derivative is off by O(1).
            assert!(
                worst <= 1e-6 * scale,
                "{model:?} h {h} v {v} α {alpha} c {damping}: stationarity {worst:e} (scale {scale:e})"
            );
        }
    }
}
