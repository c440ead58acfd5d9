//! Figures of stored sweeps: a 0-D sweep (one gait) gives the gait cycle and its stance
//! trajectories, a 1-D sweep the utility curve, a 2-D sweep the utility map.

use crate::grid::ParamName;
use crate::plot::{save_checked, ContourMap, GaitCycle, PlotError, StanceTrajectories, UtilityCurve};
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
    make_dir(dir)?;
    let mut written = Vec::new();
    match sweep.def.grid.axes.len() {
        0 => {
            let (cycle, stance) = gait_figures(store, sweep)?;
            written.extend(save_checked(&cycle, &dir.join(format!("{stem}-cycle")), inputs)?);
            written.extend(save_checked(
                &stance,
                &dir.join(format!("{stem}-stance")),
                inputs,
            )?);
        }
        1 => written.extend(save_checked(
            &curve_figure(store, sweep)?,
            &dir.join(format!("{stem}-utility")),
            inputs,
        )?),
        _ => written.extend(save_checked(
            &map_figure(store, sweep)?,
            &dir.join(format!("{stem}-map")),
            inputs,
        )?),
    }
    Ok(written)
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
    let mut out = AllFigures::default();
    let sweeps = store.sweeps()?;
    out.sweeps = sweeps.len();
    if sweeps.is_empty() {
        return Ok(out);
    }
    make_dir(dir)?;
    for sweep in sweeps {
        let stem = figure_stem(&sweep);
        match sweep_figures_checked(store, &sweep, dir, &stem, inputs) {
            Ok(files) => out.written.extend(files),
            Err(FigureError::Plot(PlotError::NoData(why))) => out.skipped.push(why),
            Err(e) => out.failed.push(format!("sweep {}: {e}", sweep.id)),
        }
    }
    Ok(out)
}
