//! The warm-start mapping: a solved gait (of either model and objective, on any mesh of the
//! same collocation method) turned into a start of another program — variables by their time
//! fraction, multipliers by the kind of row ([`MeshMap`]).

use std::collections::HashMap;

use nlp::WarmStart;

use crate::layout::{local, Layout};
use crate::point::Ctx;
use crate::rows::{build_rows, RowKey, Rows};
use crate::start;
use crate::{GaitError, SolvedGait};

/// How far above its term a warm start puts a slack its source lacks (the source is an optimum:
/// the slack should start near its own).
const WARM_SLACK_MARGIN: f64 = 1e-6;

/// The start of the program `lay`, `ctx`, `rows` warm from `from`.
pub(crate) fn map(lay: &Layout, ctx: &Ctx, rows: &Rows, from: &SolvedGait) -> Result<WarmStart, GaitError> {
    let (a, b) = (&from.transcription, &lay.transcription);
    // A record read from a file may hold any mesh.
    a.validate()?;
    if a.method != b.method {
        return Err(GaitError::WarmStartMismatch {
            reason: format!(
                "it uses {} collocation; this solve uses {} collocation",
                a.method.as_str(),
                b.method.as_str()
            ),
        });
    }
    let src = Layout::new(from.model, a);
    // The rows' keys depend on the layout alone: on the same layout they are this program's,
    // and each multiplier maps onto itself.
    let same = src == *lay;
    let mut src_rows = Rows::default();
    let src_keys = if same {
        &rows.keys
    } else {
        build_rows(
            &src,
            &Ctx {
                params: from.params,
                targets: from.targets(),
                ..*ctx
            },
            &mut src_rows,
        );
        &src_rows.keys
    };
    let raw = &from.raw;
    let (n_src, m_src) = (src.n, src_keys.len());
    if raw.x.len() != n_src
        || raw.lambda.len() != m_src
        || raw.z_lower.len() != n_src
        || raw.z_upper.len() != n_src
    {
        return Err(GaitError::WarmStartMismatch {
            reason: "its raw point does not match its own model and transcription".into(),
        });
    }
    if raw
        .x
        .iter()
        .chain(&raw.lambda)
        .chain(&raw.z_lower)
        .chain(&raw.z_upper)
        .any(|v| !v.is_finite())
    {
        return Err(GaitError::WarmStartMismatch {
            reason: "its raw point is not finite".into(),
        });
    }
    let mut x = vec![0.0; lay.n];
    let mut zl = vec![0.0; lay.n];
    let mut zu = vec![0.0; lay.n];
    // Variables: shared ones copied; τ starts at zero; a slack the source lacks starts just
    // above its term, with the bound multiplier that makes its dual residual vanish.
    let map_local = |l: usize| -> Option<usize> {
        if l <= local::U {
            Some(l)
        } else if Some(l) == lay.tau {
            src.tau
        } else if Some(l) == lay.s_leg {
            src.s_leg
        } else if Some(l) == lay.s_ankle {
            src.s_ankle
        } else {
            None
        }
    };
    let src_t = raw.x[src.idx_t];
    let mesh = MeshMap::new(&src, lay);
    let energy_row = src_keys.iter().rposition(|k| *k == RowKey::Energy);
    let lambda_e = energy_row.map_or(0.0, |r| raw.lambda[r]) * mesh.ratio;
    for pt in 0..lay.points {
        let (s0, s1, w) = mesh.point(pt);
        let mix = |v: &[f64], sl: usize| (1.0 - w) * v[src.var(s0, sl)] + w * v[src.var(s1, sl)];
        for l in 0..lay.nvp {
            if let Some(sl) = map_local(l) {
                let dst = lay.var(pt, l);
                x[dst] = mix(&raw.x, sl);
                zl[dst] = mesh.bound(pt, l, sl, &raw.z_lower);
                zu[dst] = mesh.bound(pt, l, sl, &raw.z_upper);
            }
        }
    }
    let new_slacks: Vec<(usize, usize)> = start::slacks(lay)
        .filter(|&(l, _)| map_local(l).is_none())
        .collect();
    start::lift_slacks(lay, ctx, &mut x, &new_slacks, WARM_SLACK_MARGIN);
    for pt in 0..lay.points {
        for &(l, _) in &new_slacks {
            zl[lay.var(pt, l)] = (-lambda_e * src_t * lay.cost_weight(pt)).max(1e-8);
        }
    }
    for (d, s) in [
        (lay.idx_t, src.idx_t),
        (lay.idx_e, src.idx_e),
        (lay.idx_d, src.idx_d),
    ] {
        x[d] = raw.x[s];
        zl[d] = raw.z_lower[s] * mesh.ratio;
        zu[d] = raw.z_upper[s] * mesh.ratio;
    }
    let lambda = if same {
        raw.lambda.clone()
    } else {
        // Another layout: restate the energy so that its defining row holds at the start.
        x[lay.idx_e] = src_t * start::energy_rate(lay, ctx, &x);
        let index: HashMap<RowKey, usize> = src_keys.iter().enumerate().map(|(i, k)| (*k, i)).collect();
        rows.keys
            .iter()
            .map(|k| mesh.multiplier(*k, &|k| index.get(&k).map(|&i| raw.lambda[i])))
            .collect()
    };
    Ok(WarmStart {
        x,
        lambda,
        z_lower: zl,
        z_upper: zu,
        mu: None,
    })
}

/// How a gait on one mesh maps onto another of the same collocation method: points by their
/// time fraction, linearly interpolated, and multipliers by the kind of row.
///
/// The objective is scaled by the number of intervals, so the multipliers of conditions stated
/// once per program (boundary conditions and bounds, energy, distance) and of the dynamics
/// defects (the discrete costate) grow with it and are rescaled; those of Hermite–Simpson's
/// midpoint rows (an interval's length times the costate) do not. Those of conditions at every
/// point (path bounds, slack gaps, control bounds) carry that point's share of the quadrature:
/// they are interpolated as densities, divided by the source point's weight and multiplied by
/// the destination point's.
struct MeshMap<'a> {
    src: &'a Layout,
    dst: &'a Layout,
    /// Ratio of the destination's intervals to the source's.
    ratio: f64,
}

impl<'a> MeshMap<'a> {
    fn new(src: &'a Layout, dst: &'a Layout) -> Self {
        let (si, di) = (src.transcription.knots - 1, dst.transcription.knots - 1);
        Self {
            src,
            dst,
            ratio: di as f64 / si as f64,
        }
    }

    fn same(&self) -> bool {
        self.src.points == self.dst.points
    }

    /// The source points around destination point `p`, and the weight of the second.
    fn point(&self, p: usize) -> (usize, usize, f64) {
        let (nd, ns) = (self.dst.points, self.src.points);
        // In integers, so that points the meshes share (all, on the same mesh) map exactly.
        let (num, den) = (p * (ns - 1), nd - 1);
        let j = (num / den).min(ns - 2);
        (j, j + 1, (num - j * den) as f64 / den as f64)
    }

    /// The source intervals around destination interval `k` (by their midpoints).
    fn interval(&self, k: usize) -> (usize, usize, f64) {
        let (di, si) = (self.dst.transcription.knots - 1, self.src.transcription.knots - 1);
        if di == si || si < 2 {
            return (k.min(si - 1), k.min(si - 1), 0.0);
        }
        // Midpoint positions: destination `(k + ½) / di` is source interval `(2k + 1) si / (2 di) − ½`.
        let (num, den) = (((2 * k + 1) * si).saturating_sub(di), 2 * di);
        let j = (num / den).min(si - 2);
        (j, j + 1, ((num - j * den) as f64 / den as f64).min(1.0))
    }

    /// Point `p`'s quadrature weight relative to an interior trapezoid point.
    fn weight(lay: &Layout, p: usize) -> f64 {
        lay.cost_weight(p) * (lay.transcription.knots - 1) as f64
    }

    /// A per-point multiplier at destination point `p`, from the source's `of(point)` (`None`
    /// where the source has no such condition).
    fn density(&self, p: usize, of: impl Fn(usize) -> Option<f64>) -> f64 {
        let (a, b, w) = self.point(p);
        let d = |q: usize| of(q).map(|v| v / Self::weight(self.src, q));
        let v = match (d(a), d(b)) {
            (Some(x), Some(y)) => (1.0 - w) * x + w * y,
            (Some(x), None) => x,
            (None, Some(y)) => y,
            (None, None) => 0.0,
        };
        v * Self::weight(self.dst, p)
    }

    /// The bound multiplier of destination variable `l` (a source variable `sl`) at point `p`.
    fn bound(&self, p: usize, l: usize, sl: usize, z: &[f64]) -> f64 {
        if self.same() {
            return z[self.src.var(p, sl)];
        }
        let (last_d, last_s) = (self.dst.points - 1, self.src.points - 1);
        // The bounds on the touchdown and liftoff states are boundary conditions.
        let boundary =
            |l: usize, q: usize, last: usize| (l == local::X || l == local::VY) && (q == 0 || q == last);
        if boundary(l, p, last_d) {
            let q = if p == 0 { 0 } else { last_s };
            return z[self.src.var(q, sl)] * self.ratio;
        }
        self.density(p, |q| (!boundary(sl, q, last_s)).then(|| z[self.src.var(q, sl)]))
    }

    /// The multiplier of destination row `key`, from the source's multipliers `of` (zero for a
    /// row the source lacks).
    fn multiplier(&self, key: RowKey, of: &dyn Fn(RowKey) -> Option<f64>) -> f64 {
        let (last_d, last_s) = (self.dst.points - 1, self.src.points - 1);
        if self.same() {
            return of(key).unwrap_or(0.0);
        }
        match key {
            RowKey::Radius(p) => self.density(p, |q| of(RowKey::Radius(q))),
            // The last force row is the liftoff condition.
            RowKey::Force(p) if p == last_d => of(RowKey::Force(last_s)).unwrap_or(0.0) * self.ratio,
            RowKey::Force(p) => self.density(p, |q| (q != last_s).then(|| of(RowKey::Force(q))).flatten()),
            RowKey::CopLo(p) => self.density(p, |q| of(RowKey::CopLo(q))),
            RowKey::CopHi(p) => self.density(p, |q| of(RowKey::CopHi(q))),
            RowKey::TauZero(_) => of(RowKey::TauZero(last_s)).unwrap_or(0.0) * self.ratio,
            RowKey::GapLeg(p) => self.density(p, |q| of(RowKey::GapLeg(q))),
            RowKey::GapAnkle(p) => self.density(p, |q| of(RowKey::GapAnkle(q))),
            RowKey::Defect(k, i, part) => {
                let (a, b, w) = self.interval(k);
                let x = of(RowKey::Defect(a, i, part)).unwrap_or(0.0);
                let y = of(RowKey::Defect(b, i, part)).unwrap_or(0.0);
                let scale = if part.scales_with_mesh() { self.ratio } else { 1.0 };
                ((1.0 - w) * x + w * y) * scale
            }
            other => of(other).unwrap_or(0.0) * self.ratio,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collocation::DefectPart;
    use crate::{
        default_solver_options, GaitSolver, GaitTargets, Method, Model, ModelParams, Objective, Transcription,
    };

    fn mesh(knots: usize, method: Method) -> Transcription {
        Transcription {
            knots,
            method,
            ..Transcription::default()
        }
    }

    /// The nominal gait of `model`, solved cold on `tr`.
    fn nominal(model: Model, tr: &Transcription) -> SolvedGait {
        let g = GaitSolver::new(model, tr, default_solver_options())
            .and_then(|mut s| s.solve(&ModelParams::default(), &GaitTargets::default()))
            .unwrap();
        assert!(g.is_optimal());
        g
    }

    /// Multipliers mapped from a coarse mesh are near the fine mesh's own, kind by kind: the
    /// once-per-program and defect rows rescaled by the ratio of intervals, Hermite–Simpson's
    /// midpoint rows not, the per-point rows as densities.
    #[test]
    fn mapped_multipliers_match_the_fine_optimum() {
        let p = ModelParams::default();
        let t = GaitTargets::default();
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            let tr = |knots| mesh(knots, method);
            let coarse = nominal(Model::Aslip, &tr(25));
            let mut fine = GaitSolver::new(Model::Aslip, &tr(73), default_solver_options()).unwrap();
            fine.set_continuation(None).unwrap();
            let direct = fine.solve(&p, &t).unwrap();
            assert!(direct.is_optimal());
            let problem = fine.problem();
            let last = problem.lay.points - 1;
            let warm = problem.warm_start_from(&coarse).unwrap();
            let keys = problem.rows.keys.clone();
            let lam = &direct.raw.lambda;
            let (mut once, mut defects, mut midpoints, mut gaps) = (vec![], vec![], vec![], vec![]);
            for (i, k) in keys.iter().enumerate() {
                let err = (warm.lambda[i] - lam[i]).abs() / lam[i].abs().max(1e-3);
                match k {
                    RowKey::Energy | RowKey::Distance | RowKey::TouchdownVx | RowKey::LiftoffVx => {
                        once.push(err)
                    }
                    RowKey::Defect(_, _, DefectPart::Step) if lam[i].abs() > 1.0 => defects.push(err),
                    RowKey::Defect(_, _, _) if lam[i].abs() > 0.1 => midpoints.push(err),
                    RowKey::GapLeg(pt) if *pt > 0 && *pt < last && lam[i].abs() > 0.1 => gaps.push(err),
                    _ => {}
                }
            }
            let median = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            assert!(once.iter().all(|&e| e < 0.05), "{method:?} {once:?}");
            assert!(
                defects.len() > 100 && median(&mut defects) < 0.05,
                "{method:?} {defects:?}"
            );
            assert!(gaps.len() > 20 && median(&mut gaps) < 0.05, "{method:?} {gaps:?}");
            if method == Method::HermiteSimpson {
                assert!(
                    midpoints.len() > 50 && median(&mut midpoints) < 0.1,
                    "{midpoints:?}"
                );
            }
        }
    }

    /// A row's key names it uniquely in every layout, and the keys depend on the layout alone
    /// (not on the parameters or targets), so that on the same layout the mapping of
    /// multipliers by key is the identity the warm start takes.
    #[test]
    fn row_keys_are_unique_and_of_the_layout_alone() {
        let other = Ctx {
            params: ModelParams {
                leg_length: 0.9,
                ..ModelParams::default()
            },
            targets: GaitTargets {
                apex_height: 0.95,
                apex_velocity: 1.4,
                alpha: 0.3,
            },
            objective: Objective::Slack,
            epsilon: 1e-3,
        };
        for model in [Model::Aslip, Model::Aaslip] {
            for method in [Method::Trapezoid, Method::HermiteSimpson] {
                for objective in [Objective::Slack, Objective::Smooth] {
                    for knots in [3, 7, 12] {
                        let tr = Transcription {
                            objective,
                            ..mesh(knots, method)
                        };
                        let lay = Layout::new(model, &tr);
                        let ctx = Ctx {
                            params: ModelParams::default(),
                            targets: GaitTargets::default(),
                            objective,
                            epsilon: tr.smoothing_epsilon,
                        };
                        let (mut rows, mut again) = (Rows::default(), Rows::default());
                        build_rows(&lay, &ctx, &mut rows);
                        build_rows(&lay, &Ctx { objective, ..other }, &mut again);
                        let what = format!("{model:?} {method:?} {objective:?} {knots} knots");
                        let keys: std::collections::HashSet<_> = rows.keys.iter().collect();
                        assert!(rows.keys.len() >= 6 * (knots - 1), "{what}");
                        assert_eq!(keys.len(), rows.keys.len(), "{what}");
                        assert_eq!(again.keys, rows.keys, "{what}");
                    }
                }
            }
        }
    }

    /// Onto a mesh with every interval halved, the source points land on every other point:
    /// their states are copied, and the points between get the mean of their neighbours. A
    /// gait mapped onto its own mesh is copied unchanged.
    #[test]
    fn refined_mesh_copies_the_shared_points() {
        let p = ModelParams::default();
        let t = GaitTargets::default();
        for method in [Method::Trapezoid, Method::HermiteSimpson] {
            let tr = |knots| mesh(knots, method);
            let coarse = nominal(Model::Aaslip, &tr(12));
            let (src, dst) = (
                Layout::new(Model::Aaslip, &tr(12)),
                Layout::new(Model::Aaslip, &tr(23)),
            );
            let mut fine = GaitSolver::new(Model::Aaslip, &tr(23), default_solver_options()).unwrap();
            fine.problem().set_gait(&p, &t);
            let w = fine.problem().warm_start_from(&coarse).unwrap();
            let x = &coarse.raw.x;
            for q in 0..src.points {
                for l in 0..6 {
                    assert_eq!(w.x[dst.var(2 * q, l)], x[src.var(q, l)], "{method:?} point {q}");
                    if q + 1 < src.points {
                        let mid = 0.5 * (x[src.var(q, l)] + x[src.var(q + 1, l)]);
                        assert!((w.x[dst.var(2 * q + 1, l)] - mid).abs() <= 1e-15 * (1.0 + mid.abs()));
                    }
                }
            }
            assert_eq!(w.x[dst.idx_t], x[src.idx_t]);
            let mut same = GaitSolver::new(Model::Aaslip, &tr(12), default_solver_options()).unwrap();
            same.problem().set_gait(&p, &t);
            let own = same.problem().warm_start_from(&coarse).unwrap();
            assert_eq!(own.x, coarse.raw.x);
            assert_eq!(own.lambda, coarse.raw.lambda);
            assert_eq!(
                (own.z_lower, own.z_upper),
                (coarse.raw.z_lower.clone(), coarse.raw.z_upper.clone())
            );
        }
    }
}
