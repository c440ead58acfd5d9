//! Figures of stored sweeps: a 0-D sweep (one gait) gives the gait cycle and its stance
//! trajectories, a 1-D sweep the utility curve, a 2-D sweep the utility map.

use crate::analysis::{FamilyStep, LineFacts, LinePoint, SameFamilyJump};
use crate::grid::{At, GridError, ParamName};
use crate::plot::{
    save_checked, ContourMap, Edge, FamilyCot, GaitCycle, PlotError, RidgeFigure, RidgePanel, RidgeRow,
    StanceTrajectories, UtilityCurve, UTILITY_LEVELS,
};
use crate::refine::{JumpCause, RefinedLine};
use crate::store::{PointRecord, Store, StoreError, SweepInfo};
use gait::{Family, Model, SolvedGait};
use std::path::{Path, PathBuf};

/// The levels whose located crossings are drawn on the maps and in the ridge figure, percent.
pub const EDGE_LEVELS: [f64; 2] = [1.0, 5.0];

/// Isolines drawn (where present) on every utility map, in percent: 1 %, the paper's 3 % bound
/// outside the band and its 5 % threshold.
pub const ISOLINES: [f64; 3] = [1.0, 3.0, 5.0];

/// What can go wrong making figures.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Drawing failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A slice (`--at`) that is not of the sweep's grid.
    #[error(transparent)]
    Slice(#[from] GridError),
    /// The output directory could not be created.
    #[error("creating {path}: {source}")]
    Io {
        /// The directory.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// The fixed settings worth naming in a caption: the gait targets and damping, unless varied.
pub fn caption_settings(sweep: &SweepInfo) -> String {
    [
        ParamName::ApexHeight,
        ParamName::ApexVelocity,
        ParamName::Alpha,
        ParamName::Damping,
    ]
    .into_iter()
    .filter_map(|n| {
        sweep
            .def
            .fixed
            .get(&n)
            .map(|v| format!("{} = {}", symbol(n), short_number(*v)))
    })
    .collect::<Vec<_>>()
    .join(", ")
}

/// A number for a caption: its shortest exact form, or scientific notation past 12 characters
/// (so `1e-300` is not 300 digits wide).
pub fn short_number(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() > 12 {
        format!("{v:e}")
    } else {
        plain
    }
}

fn symbol(n: ParamName) -> &'static str {
    match n {
        ParamName::ApexHeight => "h",
        ParamName::ApexVelocity => "v",
        ParamName::Alpha => "α",
        ParamName::Damping => "c",
        other => other.column(),
    }
}

/// A kept solution of a point, if it converged and has its trajectory.
pub fn solution(g: &Option<SolvedGait>) -> Option<SolvedGait> {
    g.as_ref()
        .filter(|g| g.is_optimal() && !g.knots.is_empty())
        .cloned()
}

/// The ASLIP and AASLIP solutions of a point, if both converged.
pub fn solutions(p: &PointRecord) -> Option<(SolvedGait, SolvedGait)> {
    Some((solution(&p.aslip.solution)?, solution(&p.aaslip.solution)?))
}

/// The gait cycle (Fig. 1) and stance trajectories (Fig. 3) of the single point of a 0-D sweep.
pub fn gait_figures(
    store: &Store,
    sweep: &SweepInfo,
) -> Result<(GaitCycle, StanceTrajectories), FigureError> {
    let settings = caption_settings(sweep);
    let point = store.point(sweep.id, 0)?;
    let Some((aslip, aaslip)) = point.as_ref().and_then(solutions) else {
        return Err(PlotError::NoData(format!("sweep {}: the gait did not converge", sweep.id)).into());
    };
    let u = point
        .and_then(|p| p.utility_percent)
        .map(|u| format!(", U = {u:.2} %"))
        .unwrap_or_default();
    let cycle = GaitCycle {
        title: format!("Optimal AASLIP gait cycle ({settings}{u})"),
        gait: aaslip.clone(),
        compare: Some(aslip.clone()),
        instants: 6,
    };
    let stance = StanceTrajectories {
        title: format!("Stance trajectories, ASLIP and AASLIP ({settings})"),
        aslip,
        aaslip,
    };
    Ok((cycle, stance))
}

/// The utility curve (Fig. 4) of a 1-D sweep, with the points of `line` off the grid marked as
/// refined and each model's CoT per gait family drawn where found (`families`, e.g. from
/// [`grid_families`]).
pub fn curve_figure(
    store: &Store,
    sweep: &SweepInfo,
    line: Option<&LineFacts>,
    families: Vec<FamilyCot>,
) -> Result<UtilityCurve, FigureError> {
    let Some(axis) = sweep.def.grid.axes.first() else {
        return Err(PlotError::NoData(format!("sweep {} varies nothing", sweep.id)).into());
    };
    let points = store.points(sweep.id, false)?;
    let points: Vec<&PointRecord> = points.iter().filter(|p| p.index < axis.len()).collect();
    let at = |p: &&PointRecord| axis.values[p.index];
    let refined = line
        .filter(|l| l.located)
        .map(|l| {
            l.points
                .iter()
                .filter(|p| !axis.values.contains(&p.h))
                .filter_map(|p| Some((p.h, p.u?)))
                .collect()
        })
        .unwrap_or_default();
    Ok(UtilityCurve {
        title: format!(
            "Ankle utility against {} ({})",
            axis.name.label(),
            caption_settings(sweep)
        ),
        x_label: axis.name.label().to_string(),
        x: points.iter().map(at).collect(),
        utility: points.iter().map(|p| p.utility_percent).collect(),
        cot_aslip: points
            .iter()
            .map(|p| p.aslip.cot.filter(|_| p.aslip.is_optimal()))
            .collect(),
        cot_aaslip: points
            .iter()
            .map(|p| p.aaslip.cot.filter(|_| p.aaslip.is_optimal()))
            .collect(),
        disagree: points.iter().filter(|p| p.several_optima()).map(at).collect(),
        reference_levels: vec![5.0],
        refined,
        families,
    })
}

/// Each model's CoT per family from `(apex height, model, family, CoT)` optima: the lowest CoT
/// of each family at each apex height, one series per model and family found, the AASLIP's
/// first.
pub fn family_series(optima: impl IntoIterator<Item = (f64, Model, Family, f64)>) -> Vec<FamilyCot> {
    let mut out: Vec<FamilyCot> = Vec::new();
    for (h, model, family, cot) in optima {
        if !(h.is_finite() && cot.is_finite()) {
            continue;
        }
        let i = match out.iter().position(|f| f.model == model && f.family == family) {
            Some(i) => i,
            None => {
                out.push(FamilyCot {
                    model,
                    family,
                    points: Vec::new(),
                });
                out.len() - 1
            }
        };
        let pts = &mut out[i].points;
        match pts.iter_mut().find(|p| p.0 == h) {
            Some(p) => p.1 = p.1.min(cot),
            None => pts.push((h, cot)),
        }
    }
    for f in &mut out {
        f.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    // The AASLIP first: the ASLIP is drawn over it where they coincide (U = 0).
    out.sort_by_key(|f| (f.model != Model::Aaslip, f.family != Family::Aerial));
    out
}

/// Every stored local optimum of each model at each grid point of a 1-D sweep along its axis,
/// with its family, as `(value, model, family, CoT)` (optima of unknown family are left out).
pub fn grid_optima(store: &Store, sweep: &SweepInfo) -> Result<Vec<(f64, Model, Family, f64)>, FigureError> {
    let Some(axis) = sweep.def.grid.axes.first() else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for p in store.points(sweep.id, false)? {
        let Some(&h) = axis.values.get(p.index) else {
            continue;
        };
        for (model, m) in [(Model::Aslip, &p.aslip), (Model::Aaslip, &p.aaslip)] {
            for o in &m.optima {
                if let Some(f) = o.family {
                    out.push((h, model, f, o.cot));
                }
            }
        }
    }
    Ok(out)
}

/// The lines along apex height (the first axis) of a 1-D or 2-D sweep from its grid points
/// alone: every point's utility and families, the largest sample as the peak, each model's
/// family changes bracketed by the two grid points around them; nothing located. Empty unless
/// the first axis is apex height.
pub fn grid_lines(store: &Store, sweep: &SweepInfo) -> Result<Vec<LineFacts>, FigureError> {
    let axes = &sweep.def.grid.axes;
    let Some(ax) = axes.first().filter(|a| a.name == ParamName::ApexHeight) else {
        return Ok(Vec::new());
    };
    let (values, stride) = match axes.get(1) {
        Some(ay) => (ay.values.clone(), ay.len()),
        None => (vec![0.0], 1),
    };
    let mut lines: Vec<LineFacts> = values
        .iter()
        .map(|v| LineFacts {
            value: *v,
            points: Vec::new(),
            peak: None,
            peak_families: (None, None),
            changes: Vec::new(),
            jumps: Vec::new(),
            located: false,
            above_levels: Vec::new(),
        })
        .collect();
    let family = |m: &crate::store::ModelOutcome| m.family.filter(|_| m.is_optimal());
    for p in store.points(sweep.id, false)? {
        let (i, j) = (p.index / stride, p.index % stride);
        let (Some(&h), Some(line)) = (ax.values.get(i), lines.get_mut(j)) else {
            continue;
        };
        line.points.push(LinePoint {
            h,
            u: p.utility_percent,
            aslip: family(&p.aslip),
            aaslip: family(&p.aaslip),
            cot_aslip: p.aslip.converged_cot(),
            cot_aaslip: p.aaslip.converged_cot(),
        });
    }
    for line in &mut lines {
        line.points.sort_by(|a, b| a.h.total_cmp(&b.h));
        // Family changes between neighbouring grid points (bracketed by the grid only).
        for w in line.points.windows(2) {
            for model in [Model::Aslip, Model::Aaslip] {
                if let (Some(below), Some(above)) = (w[0].family(model), w[1].family(model)) {
                    if below != above {
                        line.changes.push(FamilyStep {
                            model,
                            lo: w[0].h,
                            hi: w[1].h,
                            below,
                            above,
                            u_lo: w[0].u,
                            u_hi: w[1].u,
                        });
                    }
                }
            }
        }
        let top = line
            .points
            .iter()
            .filter_map(|p| Some((p, p.u?)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((p, u)) = top {
            line.peak = Some((p.h, u));
            line.peak_families = (p.aslip, p.aaslip);
        }
    }
    Ok(lines)
}

/// A refined line as the figures and the report see it: every evaluated point (grid points
/// re-evaluated included), the located peak, the refinement's stretches above each level, each
/// model's family changes and the jumps within one family.
pub fn line_facts(line: &RefinedLine, probes: &[crate::refine::Probe]) -> LineFacts {
    LineFacts {
        value: line.fixed.map_or(0.0, |(_, v)| v),
        points: probes
            .iter()
            .map(|p| LinePoint {
                h: p.h,
                u: p.utility,
                aslip: p.aslip,
                aaslip: p.aaslip,
                cot_aslip: p.cot_aslip,
                cot_aaslip: p.cot_aaslip,
            })
            .collect(),
        peak: line.peak.as_ref().map(|p| (p.h, p.utility)),
        peak_families: line.peak.as_ref().map_or((None, None), |p| (p.aslip, p.aaslip)),
        changes: line
            .family_changes
            .iter()
            .map(|c| FamilyStep {
                model: c.model,
                lo: c.lo,
                hi: c.hi,
                below: c.below,
                above: c.above,
                u_lo: c.utility_lo,
                u_hi: c.utility_hi,
            })
            .collect(),
        jumps: line
            .jumps
            .iter()
            .filter_map(|j| match j.cause {
                JumpCause::SameFamily { model } => Some(SameFamilyJump {
                    model,
                    lo: j.lo,
                    hi: j.hi,
                    u_lo: j.utility_lo,
                    u_hi: j.utility_hi,
                }),
                JumpCause::FamilyChange { .. } => None,
            })
            .collect(),
        located: true,
        above_levels: line
            .above
            .iter()
            .map(|(l, spans)| (*l, spans.iter().map(|s| (s.lo, s.hi)).collect()))
            .collect(),
    }
}

/// The refined lines of a sweep (empty if it was never refined), in line order.
pub fn refined_lines(store: &Store, sweep: &SweepInfo) -> Result<Vec<LineFacts>, FigureError> {
    let lines = crate::refined::refined_lines(store, sweep.id)?;
    if lines.is_empty() {
        return Ok(Vec::new());
    }
    let probes = crate::refined::refined_probes(store, sweep.id)?;
    Ok(lines
        .iter()
        .map(|l| {
            let own: Vec<crate::refine::Probe> = probes
                .iter()
                .filter(|(i, _)| *i == l.line)
                .map(|(_, p)| *p)
                .collect();
            line_facts(l, &own)
        })
        .collect())
}

/// The lines of a sweep along apex height: the refined ones if it was refined, else the grid's.
pub fn lines(store: &Store, sweep: &SweepInfo) -> Result<Vec<LineFacts>, FigureError> {
    let refined = refined_lines(store, sweep)?;
    if refined.is_empty() {
        grid_lines(store, sweep)
    } else {
        Ok(refined)
    }
}

/// The overlays of a map from its located lines (in row order): the ridge through each row's
/// peak `(h, row value, peak U)`, and for each of [`EDGE_LEVELS`] the edges of the stretch above the level that holds
/// the peak (its lower ends joined row to row, its upper ends likewise; an edge at a line's end
/// is not a crossing and is left out). Crossings of other stretches are drawn as single
/// markers. Nothing for lines that were not located.
pub fn overlays(lines: &[LineFacts]) -> (Vec<(f64, f64, f64)>, Vec<Edge>) {
    let located: Vec<&LineFacts> = lines.iter().filter(|l| l.located).collect();
    let ridge = located
        .iter()
        .filter_map(|l| l.peak.map(|(h, u)| (h, l.value, u)))
        .collect();
    let mut edges = Vec::new();
    for level in EDGE_LEVELS {
        let mut lower: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        let mut upper: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        let mut single: Vec<Vec<(f64, f64)>> = Vec::new();
        for l in &located {
            let (Some(first), Some(last)) = (l.points.first(), l.points.last()) else {
                continue;
            };
            let (start, end) = (first.h, last.h);
            let peak_h = l.peak.map(|p| p.0);
            let mut lo_here = None;
            let mut hi_here = None;
            for (a, b) in l.above(level) {
                let holds_peak = peak_h.is_some_and(|h| h >= a && h <= b);
                for (x, is_lower) in [(a, true), (b, false)] {
                    if x == start || x == end {
                        continue;
                    }
                    match (holds_peak, is_lower) {
                        (true, true) => lo_here = Some((x, l.value)),
                        (true, false) => hi_here = Some((x, l.value)),
                        _ => single.push(vec![(x, l.value)]),
                    }
                }
            }
            for (chains, here) in [(&mut lower, lo_here), (&mut upper, hi_here)] {
                match (here, chains.last_mut()) {
                    (Some(p), Some(chain)) => chain.push(p),
                    (None, Some(chain)) if !chain.is_empty() => chains.push(Vec::new()),
                    _ => {}
                }
            }
        }
        let lines: Vec<Vec<(f64, f64)>> = lower
            .into_iter()
            .chain(upper)
            .chain(single)
            .filter(|c| !c.is_empty())
            .collect();
        if !lines.is_empty() {
            edges.push(Edge { level, lines });
        }
    }
    (ridge, edges)
}

/// One panel of the ridge figure from a map's lines.
pub fn ridge_panel(title: String, x_label: String, lines: &[LineFacts]) -> RidgePanel {
    RidgePanel {
        title,
        x_label,
        rows: lines
            .iter()
            .map(|l| RidgeRow {
                x: l.value,
                peak_u: l.peak.map(|p| p.1),
                peak_h: l.peak.map(|p| p.0),
                bands: EDGE_LEVELS.iter().map(|lv| (*lv, l.above(*lv))).collect(),
            })
            .collect(),
    }
}

/// The ridge figure (fig6) of the maps' lines: `(caption, second parameter's label, lines)`.
pub fn ridge_figure(panels: Vec<(String, String, &[LineFacts])>) -> Result<RidgeFigure, FigureError> {
    let located = panels.iter().any(|(_, _, l)| l.iter().any(|l| l.located));
    let fig = RidgeFigure {
        title: format!(
            "The ridge: peak ankle utility and where U > 1 % and > 5 %, {}",
            if located {
                "located by refinement"
            } else {
                "sampled at grid points (not refined)"
            }
        ),
        panels: panels
            .into_iter()
            .map(|(title, x, lines)| ridge_panel(title, x, lines))
            .collect(),
    };
    fig.check()?;
    Ok(fig)
}

/// The utility map (Fig. 5) of a 2-D sweep, with the ridge and edges of its located `lines`
/// (see [`overlays`]; none if not located).
pub fn map_figure(store: &Store, sweep: &SweepInfo, lines: &[LineFacts]) -> Result<ContourMap, FigureError> {
    let axes = &sweep.def.grid.axes;
    let (Some(ax), Some(ay)) = (axes.first(), axes.get(1)) else {
        return Err(PlotError::NoData(format!("sweep {} is not two-dimensional", sweep.id)).into());
    };
    let mut z = vec![None; ax.len() * ay.len()];
    for p in store.points(sweep.id, false)? {
        if let Some(slot) = z.get_mut(p.index) {
            *slot = p.utility_percent;
        }
    }
    let (ridge, edges) = overlays(lines);
    Ok(ContourMap {
        title: format!(
            "Ankle utility over {} and {} ({})",
            ax.name.label(),
            ay.name.label(),
            caption_settings(sweep)
        ),
        x_label: ax.name.label().to_string(),
        y_label: ay.name.label().to_string(),
        z_label: "ankle utility U (%)".into(),
        x: ax.values.clone(),
        y: ay.values.clone(),
        z,
        levels: UTILITY_LEVELS.to_vec(),
        below_tolerance: crate::analysis::NEGATIVE_TOLERANCE,
        isolines: ISOLINES.to_vec(),
        ridge: ridge.iter().map(|r| (r.0, r.1)).collect(),
        ridge_values: ridge.iter().map(|r| r.2).collect(),
        edges,
    })
}

fn make_dir(dir: &Path) -> Result<(), FigureError> {
    std::fs::create_dir_all(dir).map_err(|source| FigureError::Io {
        path: dir.display().to_string(),
        source,
    })
}

/// Draws the figures of one sweep into `dir` with file names starting with `stem`; returns the
/// files written (PNG and SVG of each figure).
pub fn sweep_figures(
    store: &Store,
    sweep: &SweepInfo,
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>, FigureError> {
    sweep_figures_checked(store, sweep, dir, stem, &[])
}

/// [`sweep_figures`], refusing to replace any of `inputs`.
pub fn sweep_figures_checked(
    store: &Store,
    sweep: &SweepInfo,
    dir: &Path,
    stem: &str,
    inputs: &[PathBuf],
) -> Result<Vec<PathBuf>, FigureError> {
    figures_with_lines(store, sweep, dir, stem, inputs, None)
}

/// [`sweep_figures_checked`] with the refined lines given (`None`: the sweep's own, read from
/// `store`), as a slice takes them from the sweep it was cut from.
fn figures_with_lines(
    store: &Store,
    sweep: &SweepInfo,
    dir: &Path,
    stem: &str,
    inputs: &[PathBuf],
    refined: Option<Vec<LineFacts>>,
) -> Result<Vec<PathBuf>, FigureError> {
    let refined = |store: &Store| match refined {
        Some(lines) => Ok(lines),
        None => refined_lines(store, sweep),
    };
    make_dir(dir)?;
    let mut written = Vec::new();
    match sweep.def.grid.axes.len() {
        n if n > 2 => {
            return Err(PlotError::NoData(format!(
                "sweep {} varies {n} parameters: the figures draw 1-D and 2-D sweeps (draw a slice with --at, e.g. {})",
                sweep.id,
                sweep.def.grid.axes[2..]
                    .iter()
                    .map(|a| format!("--at {}={}", a.name.flag(), a.values.first().copied().unwrap_or_default()))
                    .collect::<Vec<_>>()
                    .join(" ")
            ))
            .into())
        }
        0 => {
            let (cycle, stance) = gait_figures(store, sweep)?;
            written.extend(save_checked(&cycle, &dir.join(format!("{stem}-cycle")), inputs)?);
            written.extend(save_checked(
                &stance,
                &dir.join(format!("{stem}-stance")),
                inputs,
            )?);
        }
        1 => {
            let families = family_series(grid_optima(store, sweep)?);
            let lines = refined(store)?;
            written.extend(save_checked(
                &curve_figure(store, sweep, lines.first(), families)?,
                &dir.join(format!("{stem}-utility")),
                inputs,
            )?)
        }
        _ => written.extend(save_checked(
            &map_figure(store, sweep, &refined(store)?)?,
            &dir.join(format!("{stem}-map")),
            inputs,
        )?),
    }
    Ok(written)
}

/// The slice of a sweep at `at` (each a grid value of a varied axis, else
/// [`FigureError::Slice`] naming the axis and its values) as a sweep of its own, in a store in
/// memory: the kept axes as its grid, the fixed ones among its fixed parameters, and its
/// finished points renumbered in the slice's order, so it is drawn exactly as a sweep of the
/// kept axes with those values fixed. Refined lines are not carried over; [`slice_lines`] gives
/// them.
pub fn slice_sweep(store: &Store, sweep: &SweepInfo, at: &[At]) -> Result<(Store, SweepInfo), FigureError> {
    let slice = sweep.def.grid.slice(at)?;
    let mut def = sweep.def.clone();
    def.fixed.extend(slice.fixed.iter().copied());
    def.grid = slice.grid;
    let mut out = Store::in_memory()?;
    let id = out.sweep_id(&def)?;
    // Trajectories are read only for a 0-D slice (its gait figures).
    let with_solutions = def.grid.axes.is_empty();
    for (j, &i) in slice.indices.iter().enumerate() {
        if let Some(mut p) = store.point(sweep.id, i)? {
            p.index = j;
            p.values.retain(|(n, _)| def.grid.varies(*n));
            if !with_solutions {
                p.aslip.solution = None;
                p.aaslip.solution = None;
            }
            out.put_point(id, &p)?;
        }
    }
    if let Some(rounds) = sweep.rounds {
        out.set_rounds(id, rounds, sweep.round_cap_hit)?;
    }
    let info = out.sweep(id)?;
    Ok((out, info))
}

/// The refined lines of `sweep` that lie in its slice at `at` (see [`slice_sweep`]), as the
/// slice's own lines: in its line order, each valued by the slice's axis other than apex height
/// (0 for a 1-D slice), as [`refined_lines`] gives them for a sweep of the slice's axes. A
/// stored line's `fixed` names the other axis of the slice it was refined in, which in a sweep
/// of three or more axes need not be this slice's, so its place is read from its number.
pub fn slice_lines(store: &Store, sweep: &SweepInfo, at: &[At]) -> Result<Vec<LineFacts>, FigureError> {
    let full = &sweep.def.grid;
    let slice = full.slice(at)?;
    let stored = crate::refined::refined_lines(store, sweep.id)?;
    if stored.is_empty() || !full.varies(ParamName::ApexHeight) {
        return Ok(Vec::new());
    }
    let probes = crate::refined::refined_probes(store, sweep.id)?;
    let kept_other = slice
        .grid
        .axes
        .iter()
        .position(|a| a.name != ParamName::ApexHeight);
    let mut out = Vec::new();
    for line in &stored {
        // A line's number is its index over the axes other than apex height, row-major; its
        // first grid point (apex height's first value) tells whether the slice holds it.
        let mut coords = vec![0; full.axes.len()];
        let mut rest = line.line;
        for (k, axis) in full.axes.iter().enumerate().rev() {
            if axis.name != ParamName::ApexHeight {
                coords[k] = rest % axis.len().max(1);
                rest /= axis.len().max(1);
            }
        }
        let first = full.index_of(&coords);
        let Some(j) = slice.indices.iter().position(|&i| i == first) else {
            continue;
        };
        let own: Vec<crate::refine::Probe> = probes
            .iter()
            .filter(|(i, _)| *i == line.line)
            .map(|(_, p)| *p)
            .collect();
        let mut facts = line_facts(line, &own);
        facts.value = kept_other.map_or(0.0, |k| slice.grid.axes[k].values[slice.grid.coords(j)[k]]);
        out.push(facts);
    }
    Ok(out)
}

/// Most characters of a sweep's label that go into its figures' file names.
pub const MAX_LABEL_IN_FILE_NAME: usize = 64;

/// The stem of a sweep's figure files: `sweep<ID>-<label>`, the label reduced to ASCII letters,
/// digits, `-` and `_` and to [`MAX_LABEL_IN_FILE_NAME`] characters.
pub fn figure_stem(sweep: &SweepInfo) -> String {
    format!(
        "sweep{}-{}",
        sweep.id,
        crate::atomic::file_name_part(&sweep.def.label, MAX_LABEL_IN_FILE_NAME)
    )
}

/// What [`all_figures`] did.
#[derive(Debug, Default)]
pub struct AllFigures {
    /// Every file written.
    pub written: Vec<PathBuf>,
    /// Sweeps with nothing to draw yet (nothing converged), one line each.
    pub skipped: Vec<String>,
    /// Sweeps whose figures could not be written, one line each (the other sweeps are still
    /// drawn).
    pub failed: Vec<String>,
    /// Sweeps in the store.
    pub sweeps: usize,
}

/// Draws the figures of every sweep in the store into `dir` (`sweep<ID>-<label>-…`, see
/// [`figure_stem`]), never over any of `inputs`. A sweep that cannot be drawn (nothing
/// converged yet, or its files cannot be written) is reported and the others are still drawn;
/// only a store that cannot be read or a folder that cannot be made stops it.
pub fn all_figures(store: &Store, dir: &Path, inputs: &[PathBuf]) -> Result<AllFigures, FigureError> {
    all_figures_at(store, dir, inputs, &[])
}

/// [`all_figures`] of the slices at `at` (`--at alpha=0.5`, see [`slice_sweep`]) of the sweeps
/// that vary every parameter `at` names; the others are skipped with a note. A value that is
/// not a grid value of its axis is an error ([`FigureError::Slice`]), as is an `at` that no
/// sweep can take. Slices' files are named `<stem>-at-<name><value>…`.
pub fn all_figures_at(
    store: &Store,
    dir: &Path,
    inputs: &[PathBuf],
    at: &[At],
) -> Result<AllFigures, FigureError> {
    let mut out = AllFigures::default();
    let sweeps = store.sweeps()?;
    out.sweeps = sweeps.len();
    if sweeps.is_empty() {
        return Ok(out);
    }
    let varies_all = |s: &SweepInfo| at.iter().all(|a| s.def.grid.varies(a.name));
    if !at.is_empty() && !sweeps.iter().any(varies_all) {
        // No sweep can take the slice: the first sweep's grid says why.
        sweeps[0].def.grid.slice(at)?;
    }
    make_dir(dir)?;
    for sweep in sweeps {
        if !varies_all(&sweep) {
            out.skipped.push(format!(
                "sweep {}: it does not vary every parameter of --at",
                sweep.id
            ));
            continue;
        }
        let mut stem = figure_stem(&sweep);
        let sliced;
        let (store, sweep, lines) = if at.is_empty() {
            (store, sweep, None)
        } else {
            let lines = slice_lines(store, &sweep, at)?;
            let (s, info) = slice_sweep(store, &sweep, at)?;
            for a in at {
                stem.push_str(&format!(
                    "-at-{}",
                    crate::atomic::file_name_part(&format!("{}{}", a.name.flag(), a.value), 32)
                ));
            }
            sliced = s;
            (&sliced, info, Some(lines))
        };
        match figures_with_lines(store, &sweep, dir, &stem, inputs, lines) {
            Ok(files) => out.written.extend(files),
            Err(FigureError::Plot(PlotError::NoData(why))) => out.skipped.push(why),
            Err(e) => out.failed.push(format!("sweep {}: {e}", sweep.id)),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A located line with U = peak − 400 |h − h_peak| on a 0.001 mesh from 0.93 to 0.99.
    fn line(value: f64, peak: (f64, f64)) -> LineFacts {
        LineFacts {
            value,
            points: (0..=60)
                .map(|i| {
                    let h = 0.93 + 0.001 * i as f64;
                    LinePoint {
                        h,
                        u: Some((peak.1 - 400.0 * (h - peak.0).abs()).max(0.0)),
                        aslip: Some(Family::Aerial),
                        aaslip: Some(Family::Aerial),
                        cot_aslip: Some(0.03),
                        cot_aaslip: Some(0.029),
                    }
                })
                .collect(),
            peak: Some(peak),
            peak_families: (Some(Family::Aerial), Some(Family::Aerial)),
            changes: vec![],
            jumps: vec![],
            located: true,
            above_levels: vec![],
        }
    }

    #[test]
    fn overlays_join_each_rows_peak_and_edges() {
        let mut lines = vec![
            line(0.0, (0.95, 8.0)),
            line(0.5, (0.96, 3.0)),
            line(1.0, (0.955, 10.0)),
        ];
        let (ridge, edges) = overlays(&lines);
        assert_eq!(
            ridge,
            vec![(0.95, 0.0, 8.0), (0.96, 0.5, 3.0), (0.955, 1.0, 10.0)]
        );
        assert_eq!(edges.iter().map(|e| e.level).collect::<Vec<_>>(), vec![1.0, 5.0]);
        // U > 1 % in every row: one lower and one upper edge through all three rows.
        let one = &edges[0];
        assert_eq!(one.lines.len(), 2, "{:?}", one.lines);
        assert!(one.lines.iter().all(|l| l.len() == 3));
        let lower = &one.lines[0];
        assert!(
            (lower[0].0 - 0.9325).abs() < 1e-9 && lower[0].1 == 0.0,
            "{lower:?}"
        );
        // U > 5 % in rows 0 and 2 only: each edge breaks at row 1 into two single points.
        let five = &edges[1];
        assert_eq!(five.lines.len(), 4, "{:?}", five.lines);
        assert!(five.lines.iter().all(|l| l.len() == 1));
        // Unlocated lines have no overlays.
        for l in &mut lines {
            l.located = false;
        }
        let (ridge, edges) = overlays(&lines);
        assert!(ridge.is_empty() && edges.is_empty());
    }

    use crate::grid::{Axis, Grid};
    use crate::store::{ModelOutcome, SweepDef};

    fn sweep_def(axes: &[&str], fixed: &[(ParamName, f64)]) -> SweepDef {
        let grid = Grid::new(axes.iter().map(|a| a.parse::<Axis>().unwrap()).collect()).unwrap();
        SweepDef {
            tool: "aaslip test".into(),
            label: "slice".into(),
            fixed: ParamName::ALL
                .iter()
                .filter(|p| !grid.varies(**p))
                .map(|p| (*p, fixed.iter().find(|f| f.0 == *p).map_or(1.0, |f| f.1)))
                .collect(),
            grid,
            settings: serde_json::json!({}),
            strategy: "rounds".into(),
        }
    }

    /// A point's made-up result from its values: both models optimal (but one failed
    /// point), the utility a function of every value.
    fn point(index: usize, values: Vec<(ParamName, f64)>, def: &SweepDef) -> PointRecord {
        let weight = |n: ParamName| ParamName::ALL.iter().position(|x| *x == n).unwrap_or(0) as f64 + 1.7;
        // Summed in one order of the parameters, whichever are varied.
        let mut all: Vec<(ParamName, f64)> = values
            .iter()
            .copied()
            .chain(def.fixed.iter().map(|(n, x)| (*n, *x)))
            .collect();
        all.sort_by(|a, b| weight(a.0).total_cmp(&weight(b.0)));
        let v: f64 = all.iter().map(|(n, x)| x * weight(*n)).sum();
        let outcome = |cot: f64| ModelOutcome {
            status: nlp::Status::Optimal,
            cot: Some(cot),
            iterations: 10,
            seconds: 0.1,
            start: Some("cold:standard".into()),
            round: Some(0),
            family: Some(Family::Aerial),
            optima: vec![],
            solution: None,
        };
        let (a, b) = (outcome(0.05 + v / 50.0), outcome(0.049 + v / 70.0));
        let failed = (v * 1000.0).round() as i64 % 7 == 0;
        PointRecord {
            index,
            values,
            utility_percent: if failed {
                None
            } else {
                gait::utility_percent(a.cot, b.cot)
            },
            aslip: a,
            aaslip: b,
        }
    }

    fn fill(store: &mut Store, def: &SweepDef) -> SweepInfo {
        let id = store.sweep_id(def).unwrap();
        for i in 0..def.grid.len() {
            let p = def.grid.point(i).unwrap();
            store.put_point(id, &point(i, p.values, def)).unwrap();
        }
        store.sweep(id).unwrap()
    }

    /// An apex height × α × damping sweep (3 × 3 × 3 points) in `store`.
    fn three_axes(store: &mut Store) -> SweepInfo {
        fill(
            store,
            &sweep_def(
                &["apex-height=0.9:1.0:0.05", "alpha=0:1:0.5", "damping=0.2:0.6:0.2"],
                &[],
            ),
        )
    }

    /// `--at` values: `at("alpha=0.5 damping=0.4")`.
    fn at(s: &str) -> Vec<At> {
        s.split(' ').map(|a| a.parse().unwrap()).collect()
    }

    /// `--at alpha=0.5` of an apex height × α × damping sweep draws what a sweep over apex
    /// height and damping at α = 0.5 draws, and a 1-D slice what a 1-D sweep draws.
    #[test]
    fn a_slice_draws_the_same_figures_as_a_sweep_of_its_axes() {
        let mut store = Store::in_memory().unwrap();
        let three = three_axes(&mut store);
        let two = fill(
            &mut store,
            &sweep_def(
                &["apex-height=0.9:1.0:0.05", "damping=0.2:0.6:0.2"],
                &[(ParamName::Alpha, 0.5)],
            ),
        );
        let one = fill(
            &mut store,
            &sweep_def(
                &["apex-height=0.9:1.0:0.05"],
                &[(ParamName::Alpha, 1.0), (ParamName::Damping, 0.4)],
            ),
        );
        let (sliced, info) = slice_sweep(&store, &three, &at("alpha=0.5")).unwrap();
        let map = map_figure(&sliced, &info, &[]).unwrap();
        assert_eq!(map, map_figure(&store, &two, &[]).unwrap());
        assert!(map.z.iter().any(Option::is_none) && map.z.iter().any(Option::is_some));
        let (sliced, info) = slice_sweep(&store, &three, &at("damping=0.4 alpha=1")).unwrap();
        let curve = curve_figure(&sliced, &info, None, vec![]).unwrap();
        assert_eq!(curve, curve_figure(&store, &one, None, vec![]).unwrap());
        // A value off the grid, an axis not varied, an axis twice: errors naming the axis.
        for (bad, says) in [
            ("alpha=0.25", "its values: 0, 0.5, 1"),
            ("mass=1", "does not vary mass"),
            ("alpha=0 alpha=0", "given twice"),
        ] {
            let e = slice_sweep(&store, &three, &at(bad)).unwrap_err().to_string();
            assert!(
                e.contains(says) && e.contains(bad.split('=').next().unwrap()),
                "{bad}: {e}"
            );
        }
        // The files: the slice's own names; a sweep that does not vary α is skipped.
        let dir = tempfile::tempdir().unwrap();
        let done = all_figures_at(&store, dir.path(), &[], &at("alpha=0.5")).unwrap();
        assert_eq!(done.written.len(), 2, "{:?}", done.written);
        assert!(
            done.written[0]
                .to_string_lossy()
                .contains("sweep1-slice-at-alpha0-5-map"),
            "{:?}",
            done.written
        );
        assert_eq!(done.skipped.len(), 2);
        assert!(matches!(
            all_figures_at(&store, dir.path(), &[], &at("alpha=0.3")),
            Err(FigureError::Slice(_))
        ));
    }

    /// A refined line of `sweep` with its peak at `(h, u)`, stored as the refinement stores it;
    /// `fixed` as a slice's refinement names it.
    fn store_line(store: &Store, sweep: i64, line: usize, fixed: (ParamName, f64), peak: (f64, f64)) {
        let l = RefinedLine {
            sweep_id: sweep,
            line,
            fixed: Some(fixed),
            slice: vec![],
            grid: vec![0.9, 0.95, 1.0],
            grid_peak: None,
            peak: Some(crate::refine::Peak {
                h: peak.0,
                utility: peak.1,
                lo: peak.0,
                hi: peak.0,
                interior: true,
                aslip: None,
                aaslip: None,
                flight_aslip: None,
                flight_aaslip: None,
            }),
            crossings: vec![],
            above: vec![],
            jumps: vec![],
            family_changes: vec![],
            stretches: vec![],
            probes: 0,
            failed: 0,
            start_errors: 0,
            first_start_error: None,
        };
        crate::refined::put_line(store, &l).unwrap();
    }

    /// A slice of a 3-axis sweep takes the refined lines it holds, each valued by the slice's
    /// own other axis whichever slice refined it, and draws their peaks on its map.
    #[test]
    fn a_slice_draws_the_refined_lines_it_holds() {
        let mut store = Store::in_memory().unwrap();
        let three = three_axes(&mut store);
        // Line number = 3 × (α index) + (damping index). The lines at damping = 0.4 were refined
        // by `--at damping=0.4` (named by α), line (α 0.5, damping 0.6) by `--at alpha=0.5`.
        for (i, alpha) in [0.0, 0.5, 1.0].into_iter().enumerate() {
            store_line(
                &store,
                three.id,
                3 * i + 1,
                (ParamName::Alpha, alpha),
                (0.95, 5.0 + i as f64),
            );
        }
        store_line(&store, three.id, 5, (ParamName::Damping, 0.6), (0.96, 9.0));
        let peaks = |lines: &[LineFacts]| -> Vec<(f64, Option<(f64, f64)>)> {
            lines.iter().map(|l| (l.value, l.peak)).collect()
        };
        let lines = slice_lines(&store, &three, &at("damping=0.4")).unwrap();
        assert_eq!(
            peaks(&lines),
            [
                (0.0, Some((0.95, 5.0))),
                (0.5, Some((0.95, 6.0))),
                (1.0, Some((0.95, 7.0)))
            ]
        );
        // The other way: line 4 (α 0.5, damping 0.4) is named by α where it was refined, but in
        // this slice its value is its damping.
        let lines = slice_lines(&store, &three, &at("alpha=0.5")).unwrap();
        assert_eq!(
            peaks(&lines),
            [(0.4, Some((0.95, 6.0))), (0.6, Some((0.96, 9.0)))]
        );
        // A 1-D slice holds one line, valued 0 as a 1-D sweep's; a line never refined, none.
        let lines = slice_lines(&store, &three, &at("alpha=1 damping=0.4")).unwrap();
        assert_eq!(peaks(&lines), [(0.0, Some((0.95, 7.0)))]);
        assert!(slice_lines(&store, &three, &at("alpha=1 damping=0.2"))
            .unwrap()
            .is_empty());
        // The map of the slice carries them: its ridge runs through the three peaks.
        let (sliced, info) = slice_sweep(&store, &three, &at("damping=0.4")).unwrap();
        let with = map_figure(
            &sliced,
            &info,
            &slice_lines(&store, &three, &at("damping=0.4")).unwrap(),
        )
        .unwrap();
        assert_ne!(with, map_figure(&sliced, &info, &[]).unwrap());
        let (ridge, _) = overlays(&slice_lines(&store, &three, &at("damping=0.4")).unwrap());
        assert_eq!(ridge, [(0.95, 0.0, 5.0), (0.95, 0.5, 6.0), (0.95, 1.0, 7.0)]);
    }

    #[test]
    fn family_series_keep_each_familys_lowest_cot_per_height() {
        let series = family_series([
            (0.95, Model::Aslip, Family::Aerial, 0.033),
            (0.95, Model::Aslip, Family::Grounded, 0.0316),
            (0.95, Model::Aslip, Family::Grounded, 0.0315),
            (0.94, Model::Aslip, Family::Grounded, 0.030),
            (0.95, Model::Aaslip, Family::Aerial, 0.0298),
            (f64::NAN, Model::Aaslip, Family::Aerial, 0.1),
        ]);
        type Key = (Model, Family, Vec<(f64, f64)>);
        let key: Vec<Key> = series
            .into_iter()
            .map(|f| (f.model, f.family, f.points))
            .collect();
        assert_eq!(
            key,
            vec![
                (Model::Aaslip, Family::Aerial, vec![(0.95, 0.0298)]),
                (Model::Aslip, Family::Aerial, vec![(0.95, 0.033)]),
                (
                    Model::Aslip,
                    Family::Grounded,
                    vec![(0.94, 0.030), (0.95, 0.0315)]
                ),
            ]
        );
    }
}
