//! Starting points of the program: a guessed stance sampled onto the mesh (the cold start),
//! and the two repairs any start needs — slacks just above their terms, and the energy restated
//! from the points — shared with the warm-start mapping.

use crate::guess::{self, Guess};
use crate::layout::{local, Layout};
use crate::params::limits;
use crate::point::{out, point_outputs, Ctx, PointVars};

/// How far above its term the cold start puts each slack (a warm start, near an optimum already,
/// uses a much smaller margin).
pub(crate) const COLD_SLACK_MARGIN: f64 = 1e-2;

/// The slack variables of a point with the output that is their gap row.
pub(crate) fn slacks(lay: &Layout) -> impl Iterator<Item = (usize, usize)> {
    [(lay.s_leg, out::GAP_LEG), (lay.s_ankle, out::GAP_ANKLE)]
        .into_iter()
        .filter_map(|(l, o)| l.map(|l| (l, o)))
}

/// Set the slacks `which` (local index, gap output) of every point `margin` above their terms,
/// which keeps the start inside `s ≥ max(0, term)`; the other variables stay as they are.
pub(crate) fn lift_slacks(lay: &Layout, ctx: &Ctx, x: &mut [f64], which: &[(usize, usize)], margin: f64) {
    if which.is_empty() {
        return;
    }
    for pt in 0..lay.points {
        let xp = lay.point_mut(x, pt);
        for &(l, _) in which {
            xp[l] = 0.0;
        }
        let o = point_outputs(ctx, &PointVars::of(lay, xp, |x, _| x));
        for &(l, gap) in which {
            // With the slack at zero the gap row is −term.
            xp[l] = (-o[gap]).max(0.0) + margin;
        }
    }
}

/// The energy `Σ ω_p ρ_p` per unit stance time of the points of `x` (the energy row's sum).
pub(crate) fn energy_rate(lay: &Layout, ctx: &Ctx, x: &[f64]) -> f64 {
    let mut energy = 0.0;
    for pt in 0..lay.points {
        let v: PointVars<f64> = PointVars::of(lay, lay.point(x, pt), |x, _| x);
        energy += lay.cost_weight(pt) * point_outputs(ctx, &v)[out::RHO];
    }
    energy
}

/// The cold start from the standard guess (see [`cold_from`]).
pub(crate) fn cold(lay: &Layout, ctx: &Ctx) -> Vec<f64> {
    cold_from(lay, ctx, Guess::Standard)
}

/// The cold start from member `guess` of the family: its guessed stance sampled at every
/// collocation point (zero torque), its slacks [`COLD_SLACK_MARGIN`] above their terms, and the
/// globals that make the energy and distance rows hold.
pub(crate) fn cold_from(lay: &Layout, ctx: &Ctx, guess: Guess) -> Vec<f64> {
    let stance = guess::stance_of(&ctx.params, &ctx.targets, guess);
    let mut x = vec![0.0; lay.n];
    for pt in 0..lay.points {
        let (st, u) = stance.at(stance.t * lay.time_fraction(pt));
        lay.set_state(&mut x, pt, &st);
        x[lay.var(pt, local::U)] = u;
    }
    let which: Vec<(usize, usize)> = slacks(lay).collect();
    lift_slacks(lay, ctx, &mut x, &which, COLD_SLACK_MARGIN);
    // (Of the sampled points, before the ends are set exactly below.)
    let energy = energy_rate(lay, ctx, &x);
    let g = ctx.params.gravity;
    let v = ctx.targets.apex_velocity;
    let last = lay.points - 1;
    // The ends exactly as the boundary conditions want them (no round-off across the bounds).
    x[lay.var(0, local::X)] = stance.x_td;
    x[lay.var(0, local::VX)] = v;
    x[lay.var(last, local::VX)] = v;
    x[lay.var(0, local::VY)] = stance.vy_td;
    x[lay.var(last, local::X)] = -stance.x_td;
    x[lay.var(last, local::VY)] = -stance.vy_td;
    x[lay.var(last, local::Y)] = stance.y_td;
    let (x0, vy0) = (x[lay.var(0, local::X)], x[lay.var(0, local::VY)]);
    let (x1, vy1) = (x[lay.var(last, local::X)], x[lay.var(last, local::VY)]);
    x[lay.idx_t] = stance.t;
    x[lay.idx_e] = stance.t * energy;
    x[lay.idx_d] =
        (v * (-vy0 / g) + (x1 - x0) + v * vy1 / g).max(2.0 * limits::D_MIN * ctx.params.leg_length);
    x
}

#[cfg(test)]
mod tests {
    use nlp::Problem;

    use crate::guess::Guess;
    use crate::program::GaitProblem;
    use crate::rows::RowKey;
    use crate::{GaitTargets, Method, Model, ModelParams, Transcription};

    fn grid() -> Vec<(ModelParams, GaitTargets)> {
        let mut v = Vec::new();
        for h in [0.6, 0.8, 0.95, 1.0, 1.2] {
            for vel in [0.6, 1.0, 1.6] {
                if h > 1.1 && vel > 1.5 {
                    // No gait reaches these targets within the force bound (the solver reports
                    // them infeasible, also by continuation from feasible neighbours).
                    continue;
                }
                for c in [0.1, 0.4, 0.8] {
                    for alpha in [0.0, 1.0] {
                        let p = ModelParams {
                            damping: c,
                            ..ModelParams::default()
                        };
                        v.push((
                            p,
                            GaitTargets {
                                apex_height: h,
                                apex_velocity: vel,
                                alpha,
                            },
                        ));
                    }
                }
            }
        }
        v
    }

    /// Every guess of the family meets every boundary condition and bound exactly, and roughly the dynamics: the
    /// root-mean-square of the defects divided by the interval length (the mismatch between the
    /// guessed and the model's accelerations, averaged over the stance) stays below 1.5 g, where
    /// stance accelerations reach 5 g. The guess is kinematic, not a solution.
    #[test]
    fn guess_meets_boundary_conditions_and_roughly_the_dynamics() {
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            let tr = Transcription {
                method,
                ..Transcription::default()
            };
            for (model, guess) in [Model::Aaslip, Model::Aslip]
                .into_iter()
                .flat_map(|m| Guess::ALL.map(|g| (m, g)))
            {
                for (params, targets) in grid() {
                    let mut p = GaitProblem::new_unchecked(model, &tr, &params, &targets);
                    p.start = super::cold_from(&p.lay, &p.ctx, guess);
                    let (n, m) = (p.num_variables(), p.num_constraints());
                    let mut x = vec![0.0; n];
                    p.initial_point(&mut x);
                    let (mut xl, mut xu, mut gl, mut gu) =
                        (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
                    p.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
                    let mut g = vec![0.0; m];
                    p.constraints(&x, &mut g).unwrap();
                    let what = format!("{model:?} {guess} {method:?} {params:?} {targets:?}");
                    for i in 0..n {
                        assert!(
                            xl[i] <= x[i] && x[i] <= xu[i],
                            "{what}: variable {i} = {} out of bounds",
                            x[i]
                        );
                    }
                    let h = x[p.lay.idx_t] / (tr.knots - 1) as f64;
                    let mut worst_defect = 0.0f64;
                    let (mut sum_sq, mut count) = (0.0, 0usize);
                    for (i, key) in p.rows.keys.clone().iter().enumerate() {
                        let viol = (gl[i] - g[i]).max(g[i] - gu[i]).max(0.0);
                        match key {
                            RowKey::Defect(..) => {
                                worst_defect = worst_defect.max(g[i].abs());
                                sum_sq += (g[i] / h).powi(2);
                                count += 1;
                            }
                            RowKey::Radius(_) | RowKey::Force(_) | RowKey::CopLo(_) | RowKey::CopHi(_) => {
                                assert!(viol < 1e-9, "{what}: {key:?} violated by {viol}")
                            }
                            _ => assert!(viol < 1e-9, "{what}: {key:?} violated by {viol}"),
                        }
                    }
                    let rms = (sum_sq / count as f64).sqrt();
                    assert!(
                        rms < 1.5 * params.gravity,
                        "{what}: RMS acceleration mismatch {rms} (largest defect {worst_defect}, h = {h})"
                    );
                    let t = x[p.lay.idx_t];
                    assert!((0.3..=3.0).contains(&t), "{what}: stance time {t}");
                }
            }
        }
    }
}
