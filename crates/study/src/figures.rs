//! Figures of stored sweeps: a 0-D sweep (one gait) gives the gait cycle and its stance
//! trajectories, a 1-D sweep the utility curve, a 2-D sweep the utility map.

use crate::grid::ParamName;
use crate::plot::{save, ContourMap, GaitCycle, PlotError, StanceTrajectories, UtilityCurve};
use crate::store::{PointRecord, Store, StoreError, SweepInfo};
use gait::SolvedGait;
use std::path::{Path, PathBuf};

/// Isolines drawn (where present) on every utility map, in percent.
pub const ISOLINES: [f64; 6] = [1.0, 3.0, 5.0, 10.0, 15.0, 20.0];

/// What can go wrong making figures.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Drawing failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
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
    .filter_map(|n| sweep.def.fixed.get(&n).map(|v| format!("{} = {v}", symbol(n))))
    .collect::<Vec<_>>()
    .join(", ")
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

/// The utility curve (Fig. 4) of a 1-D sweep.
pub fn curve_figure(store: &Store, sweep: &SweepInfo) -> Result<UtilityCurve, FigureError> {
    let Some(axis) = sweep.def.grid.axes.first() else {
        return Err(PlotError::NoData(format!("sweep {} varies nothing", sweep.id)).into());
    };
    let points = store.points(sweep.id, false)?;
    let points: Vec<&PointRecord> = points.iter().filter(|p| p.index < axis.len()).collect();
    let at = |p: &&PointRecord| axis.values[p.index];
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
    })
}

/// The utility map (Fig. 5) of a 2-D sweep.
pub fn map_figure(store: &Store, sweep: &SweepInfo) -> Result<ContourMap, FigureError> {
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
        isolines: ISOLINES.to_vec(),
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
    make_dir(dir)?;
    let mut written = Vec::new();
    match sweep.def.grid.axes.len() {
        0 => {
            let (cycle, stance) = gait_figures(store, sweep)?;
            written.extend(save(&cycle, &dir.join(format!("{stem}-cycle")))?);
            written.extend(save(&stance, &dir.join(format!("{stem}-stance")))?);
        }
        1 => written.extend(save(
            &curve_figure(store, sweep)?,
            &dir.join(format!("{stem}-utility")),
        )?),
        _ => written.extend(save(
            &map_figure(store, sweep)?,
            &dir.join(format!("{stem}-map")),
        )?),
    }
    Ok(written)
}

/// Draws the figures of every sweep in the store into `dir` (`sweep<ID>-<label>-…`). Sweeps that
/// cannot be drawn (nothing converged yet) are reported in the second list, not fatal.
pub fn all_figures(store: &Store, dir: &Path) -> Result<(Vec<PathBuf>, Vec<String>), FigureError> {
    let mut written = Vec::new();
    let mut skipped = Vec::new();
    for sweep in store.sweeps()? {
        let label: String = sweep
            .def
            .label
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        let stem = format!("sweep{}-{}", sweep.id, label.trim_matches('-'));
        match sweep_figures(store, &sweep, dir, &stem) {
            Ok(files) => written.extend(files),
            Err(FigureError::Plot(PlotError::NoData(why))) => skipped.push(why),
            Err(e) => return Err(e),
        }
    }
    Ok((written, skipped))
}
