//! `aaslip reproduce`: every sweep and figure of the paper, and a report that sets the paper's
//! claims beside what the computed data show.
//!
//! All results go into one store (`results.sqlite`) in the output directory, so a second run
//! reuses them and only redraws the figures and the report.

use crate::analysis::{
    explain_peak_steps, utility_derivative, FamilyStep, LineFacts, Trend, NEGATIVE_TOLERANCE,
};
use crate::figures::{self, solutions, FigureError};
use crate::grid::{Axis, Grid, GridError};
use crate::markdown::{paragraph, Block, Document, Section, Table};
use crate::plot::{save, tick};
use crate::progress::Progress;
use crate::store::{PointRecord, Store, StoreError, SweepInfo};
use crate::sweep::{self, RunSummary, SweepError, SweepSpec};
use gait::{Family, GaitSolver, Model, Sensitivities, SolvedGait};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Name of the results file inside the output directory.
pub const STORE_FILE: &str = "results.sqlite";
/// Name of the report inside the output directory.
pub const REPORT_FILE: &str = "REPORT.md";

/// What can go wrong reproducing.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A sweep failed.
    #[error(transparent)]
    Sweep(#[from] SweepError),
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A figure failed.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// The refinement failed.
    #[error(transparent)]
    Refine(#[from] crate::refine::RefineError),
    /// The cancel flag was set after the refinement, before the sensitivities' solves; every
    /// sweep and refinement is stored, so running again finishes the reproduction.
    #[error("cancelled; every sweep and refinement is stored, run again to finish")]
    Cancelled,
    /// A built-in grid is invalid (a bug).
    #[error("built-in grid: {0}")]
    Grid(#[from] GridError),
    /// Files could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// Which of the paper's figures a sweep is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The nominal gait: Figs. 1 and 3.
    Nominal,
    /// Utility against apex height at α = 0: Fig. 4.
    ApexHeight,
    /// Map over apex height and α: Fig. 5a.
    Alpha,
    /// Map over apex height and apex velocity: Fig. 5b.
    Velocity,
    /// Map over apex height and damping: Fig. 5c.
    Damping,
}

/// One sweep of the reproduction.
#[derive(Debug, Clone)]
pub struct Planned {
    /// What it is for.
    pub role: Role,
    /// The sweep.
    pub spec: SweepSpec,
}

fn axis(text: &str) -> Result<Axis, GridError> {
    text.parse()
}

/// The sweeps of the reproduction. The full plan resolves apex height to 0.005 (Fig. 4) and
/// 0.01 (Fig. 5) between 0.9 and 1.0, coarser elsewhere; `quick` is a small version for CI.
pub fn plan(quick: bool) -> Result<Vec<Planned>, GridError> {
    let (h_line, h_map, alpha, velocity, damping) = if quick {
        (
            "apex-height=0.8:0.9:0.05,0.9:1.0:0.025,1.0:1.1:0.05",
            "apex-height=0.85:1.05:0.05",
            "alpha=0:1:0.5",
            "apex-velocity=0.8:1.2:0.2",
            "damping=0.2:0.6:0.2",
        )
    } else {
        (
            "apex-height=0.6:0.9:0.02,0.9:1.0:0.005,1.0:1.2:0.02",
            "apex-height=0.6:0.9:0.05,0.9:1.0:0.01,1.0:1.2:0.05",
            "alpha=0:1:0.1",
            "apex-velocity=0.6:1.6:0.1",
            "damping=0.1:0.8:0.1",
        )
    };
    let mode = if quick { "quick" } else { "full" };
    let spec = |name: &str, axes: Vec<Axis>| -> Result<SweepSpec, GridError> {
        Ok(SweepSpec::new(
            format!("reproduce {mode}: {name}"),
            Grid::new(axes)?,
        ))
    };
    let mut fig4 = spec("fig4 apex height", vec![axis(h_line)?])?;
    fig4.targets.alpha = 0.0;
    Ok(vec![
        Planned {
            role: Role::Nominal,
            spec: spec("fig1+fig3 nominal gait", vec![])?,
        },
        Planned {
            role: Role::ApexHeight,
            spec: fig4,
        },
        Planned {
            role: Role::Alpha,
            spec: spec("fig5a apex height x alpha", vec![axis(h_map)?, axis(alpha)?])?,
        },
        Planned {
            role: Role::Velocity,
            spec: spec(
                "fig5b apex height x apex velocity",
                vec![axis(h_map)?, axis(velocity)?],
            )?,
        },
        Planned {
            role: Role::Damping,
            spec: spec("fig5c apex height x damping", vec![axis(h_map)?, axis(damping)?])?,
        },
    ])
}

/// What a reproduction did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The report's path.
    pub report: PathBuf,
    /// Every figure file written.
    pub figures: Vec<PathBuf>,
    /// One summary per sweep, in plan order.
    pub runs: Vec<RunSummary>,
}

/// Runs the reproduction into `out` with `jobs` workers.
pub fn reproduce(
    out: &Path,
    quick: bool,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<Outcome, ReproduceError> {
    reproduce_with(out, quick, jobs, progress, None)
}

/// [`reproduce`] that, once `cancel` is set, stops before the next solve of its sweeps or
/// refinement (with their `Cancelled` error) or before its sensitivities
/// ([`ReproduceError::Cancelled`]); every finished solve is stored, so running it again
/// resumes.
pub fn reproduce_with(
    out: &Path,
    quick: bool,
    jobs: usize,
    progress: &dyn Progress,
    cancel: Option<&sweep::CancelFlag>,
) -> Result<Outcome, ReproduceError> {
    let clock = Instant::now();
    std::fs::create_dir_all(out).map_err(|source| ReproduceError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let mut store = Store::open(out.join(STORE_FILE))?;
    let planned = plan(quick)?;
    let mut runs = Vec::new();
    for p in &planned {
        progress.note(&format!("== {}", p.spec.label));
        // The last round's seeds (raw optimizer points) start the refinement's solves; they are
        // dropped once the sweep is refined.
        let keep = sweep::RunOptions {
            keep_seeds: p.role != Role::Nominal,
            cancel: cancel.cloned(),
            ..Default::default()
        };
        runs.push(sweep::run_with(&mut store, &p.spec, jobs, progress, &keep)?);
    }
    let mut infos = Vec::new();
    for run in &runs {
        infos.push(store.sweep(run.sweep_id)?);
    }
    // Locate, don't sample: every line along apex height of every sweep but the nominal gait.
    for (p, run) in planned.iter().zip(&runs) {
        if p.role != Role::Nominal {
            progress.note(&format!("== refine {}", p.spec.label));
            crate::refine::refine_at_with(&mut store, run.sweep_id, &[], jobs, progress, cancel)?;
            store.clear_seeds(run.sweep_id)?;
        }
    }
    let mut lines = Vec::new();
    for (p, info) in planned.iter().zip(&infos) {
        lines.push(match p.role {
            Role::Nominal => Vec::new(),
            _ => figures::lines(&store, info)?,
        });
    }
    progress.note("== figures");
    let mut figures_written = Vec::new();
    let mut figure_problems = Vec::new();
    for ((p, info), l) in planned.iter().zip(&infos).zip(&lines) {
        match draw(&store, info, p.role, l, out) {
            Ok(files) => figures_written.extend(files),
            Err(FigureError::Plot(e)) => figure_problems.push(format!("{}: {e}", p.spec.label)),
            Err(e) => return Err(e.into()),
        }
    }
    let ridge_panels: Vec<(String, String, &[LineFacts])> = planned
        .iter()
        .zip(&infos)
        .zip(&lines)
        .filter(|((p, _), _)| matches!(p.role, Role::Alpha | Role::Velocity | Role::Damping))
        .map(|((p, info), l)| {
            let other = info.def.grid.axes.get(1).map_or("", |a| a.name.label());
            (
                format!("{}: {other}", figure_names(p.role)[0].replace("fig", "Fig. ")),
                other.to_string(),
                l.as_slice(),
            )
        })
        .collect();
    match figures::ridge_figure(ridge_panels).and_then(|fig| Ok(save(&fig, &out.join(RIDGE_FIGURE))?)) {
        Ok(files) => figures_written.extend(files),
        Err(FigureError::Plot(e)) => figure_problems.push(format!("fig6: {e}")),
        Err(e) => return Err(e.into()),
    }
    // The sensitivities solve gaits again: a cancel stops before them too.
    if cancel.is_some_and(sweep::CancelFlag::is_cancelled) {
        return Err(ReproduceError::Cancelled);
    }
    progress.note("== sensitivities");
    let sens = sensitivity_points(&store, &planned, &infos, &lines);
    let report = build_report(
        &Context {
            store: &store,
            planned: &planned,
            infos: &infos,
            runs: &runs,
            lines: &lines,
            sens: &sens,
        },
        &figure_problems,
        quick,
        clock.elapsed().as_secs_f64(),
    )?;
    let path = out.join(REPORT_FILE);
    crate::atomic::write_atomic(&path, &crate::atomic::store_files(&out.join(STORE_FILE)), |w| {
        w.write_all(report.as_bytes())
    })
    .map_err(|source| ReproduceError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(Outcome {
        report: path,
        figures: figures_written,
        runs,
    })
}

/// File stem of the ridge figure (not in the paper).
pub const RIDGE_FIGURE: &str = "fig6";

/// The figure file stems of a role.
pub fn figure_names(role: Role) -> &'static [&'static str] {
    match role {
        Role::Nominal => &["fig1", "fig3"],
        Role::ApexHeight => &["fig4"],
        Role::Alpha => &["fig5a"],
        Role::Velocity => &["fig5b"],
        Role::Damping => &["fig5c"],
    }
}

fn draw(
    store: &Store,
    info: &SweepInfo,
    role: Role,
    lines: &[LineFacts],
    out: &Path,
) -> Result<Vec<PathBuf>, FigureError> {
    let mut files = Vec::new();
    match role {
        Role::Nominal => {
            let (cycle, stance) = figures::gait_figures(store, info)?;
            files.extend(save(&cycle, &out.join("fig1"))?);
            files.extend(save(&stance, &out.join("fig3"))?);
        }
        Role::ApexHeight => {
            let mut optima = figures::grid_optima(store, info)?;
            // The refined points' best optima join the grid's.
            for l in lines.iter().filter(|l| l.located) {
                for p in &l.points {
                    for (model, fam, cot) in [
                        (Model::Aslip, p.aslip, p.cot_aslip),
                        (Model::Aaslip, p.aaslip, p.cot_aaslip),
                    ] {
                        if let (Some(f), Some(c)) = (fam, cot) {
                            optima.push((p.h, model, f, c));
                        }
                    }
                }
            }
            let families = figures::family_series(optima);
            let curve = figures::curve_figure(store, info, lines.first(), families)?;
            files.extend(save(&curve, &out.join("fig4"))?);
        }
        _ => {
            let name = figure_names(role)[0];
            files.extend(save(&figures::map_figure(store, info, lines)?, &out.join(name))?);
        }
    }
    Ok(files)
}

/// The paper's 5 % threshold of "significant" utility.
const SIGNIFICANT: f64 = 5.0;
/// The paper's bound on utility outside the band in Fig. 5a.
const OUTSIDE_BOUND: f64 = 3.0;
/// How close to h = 0.95 the peak must be to count as "near 0.95".
const PEAK_TOLERANCE: f64 = 0.025;
/// Widest band (in apex height) still called "narrow": a sixth of the paper's 0.6–1.2 range.
const NARROW: f64 = 0.1;
/// "Far from the peak": farther than this in apex height (half the width of the paper's band
/// "around 0.95" on its 0.6–1.2 axes).
const FAR: f64 = 0.05;
/// A change of peak utility from one row to the next that must be explained, in points.
const PEAK_STEP: f64 = 1.0;
/// How far (in apex height) a peak may lie from a located family change's bracket and still sit
/// on it: twice the refinement's tolerance.
const ON_CHANGE: f64 = 2e-4;

/// Everything the report is computed from.
struct Context<'a> {
    store: &'a Store,
    planned: &'a [Planned],
    infos: &'a [SweepInfo],
    runs: &'a [RunSummary],
    /// Per sweep: its lines along apex height (empty for the nominal gait).
    lines: &'a [Vec<LineFacts>],
    sens: &'a [SensitivityPoint],
}

/// Mean range of utility along apex height (per line) and along the other axis (per grid apex
/// height), over the lines' grid points.
fn variation(lines: &[LineFacts]) -> (f64, f64) {
    let range = |v: Vec<f64>| -> Option<f64> {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (v.len() > 1).then_some(hi - lo)
    };
    let mean = |v: Vec<f64>| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    // The grid's apex heights are those of every line; a refined point is of its line only.
    let heights: Vec<f64> = lines.first().map_or(Vec::new(), |first| {
        first
            .points
            .iter()
            .map(|p| p.h)
            .filter(|h| lines.iter().all(|l| l.points.iter().any(|p| p.h == *h)))
            .collect()
    });
    let along_h: Vec<f64> = lines
        .iter()
        .filter_map(|l| {
            range(
                l.points
                    .iter()
                    .filter(|p| heights.contains(&p.h))
                    .filter_map(|p| p.u)
                    .collect(),
            )
        })
        .collect();
    let along_other: Vec<f64> = heights
        .iter()
        .filter_map(|h| {
            range(
                lines
                    .iter()
                    .filter_map(|l| l.points.iter().find(|p| p.h == *h).and_then(|p| p.u))
                    .collect(),
            )
        })
        .collect();
    (mean(along_h), mean(along_other))
}

fn yes(ok: bool) -> &'static str {
    if ok {
        "yes"
    } else {
        "no"
    }
}

fn pct(v: f64) -> String {
    format!("{v:.2} %")
}

fn opt_pct(v: Option<f64>) -> String {
    v.map_or("n/a".to_string(), pct)
}

/// A located apex height, to four decimals.
fn h4(h: f64) -> String {
    format!("{h:.4}")
}

fn intervals_text(iv: &[(f64, f64)]) -> String {
    if iv.is_empty() {
        return "none".into();
    }
    iv.iter()
        .map(|(a, b)| format!("{}–{}", h4(*a), h4(*b)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn family_text(f: Option<Family>) -> &'static str {
    f.map_or("–", Family::as_str)
}

fn axis_text(a: &Axis) -> String {
    let (lo, hi) = (a.values[0], a.values[a.len() - 1]);
    let step = a
        .finest_step()
        .map(|s| format!(", finest step {}", tick(s)))
        .unwrap_or_default();
    format!("{} from {lo} to {hi} ({} values{step})", a.name, a.len())
}

/// The paper's claims beside what the data show: the report's first table.
struct Claims(Table);

impl Claims {
    fn new() -> Self {
        Claims(Table::new([
            "Figure",
            "The paper says",
            "The data show",
            "Agrees",
        ]))
    }

    fn add(&mut self, figure: &str, paper: &str, found: String, verdict: &str) {
        self.0
            .row([figure.to_string(), paper.to_string(), found, verdict.to_string()]);
    }
}

/// Leg length at touchdown.
fn touchdown_leg(g: &gait::SolvedGait) -> Option<f64> {
    g.knots.first().map(|k| (k.x * k.x + k.y * k.y).sqrt())
}

/// `located` or `sampled`, for the values of a line.
fn how(line: &LineFacts) -> &'static str {
    if line.located {
        "located"
    } else {
        "largest grid sample"
    }
}

fn build_report(
    cx: &Context<'_>,
    figure_problems: &[String],
    quick: bool,
    seconds: f64,
) -> Result<String, ReproduceError> {
    let mut claims = Claims::new();
    let mut sections = Vec::new();
    let mut all_points: Vec<(String, PointRecord)> = Vec::new();
    for (((p, info), run), lines) in cx.planned.iter().zip(cx.infos).zip(cx.runs).zip(cx.lines) {
        let points = cx.store.points(info.id, false)?;
        let mut section = Section::new(section_title(p.role));
        for name in figure_names(p.role) {
            section.push(Block::Figure(name));
        }
        let grid = if info.def.grid.axes.is_empty() {
            "a single gait".to_string()
        } else {
            info.def
                .grid
                .axes
                .iter()
                .map(axis_text)
                .collect::<Vec<_>>()
                .join("; ")
        };
        section.push(paragraph(format!(
            "Sweep {} (`{}`): {grid}; fixed {}. {} points ({} computed in this run, {} reused), {} failed, \
             {} with several local optima; {} rounds{}.",
            info.id,
            info.def.label,
            figures::caption_settings(info),
            run.total,
            run.computed,
            run.already_done,
            run.failed,
            run.several_optima,
            run.rounds,
            if run.round_cap_hit {
                " (stopped at the round cap)"
            } else {
                ""
            },
        )));
        section.blocks.extend(match p.role {
            Role::Nominal => nominal_section(cx.store, info, &mut claims)?,
            Role::ApexHeight => apex_section(cx.store, info, lines, &mut claims)?,
            role => map_section(role, info, lines, &mut claims),
        });
        sections.push(section);
        all_points.extend(points.into_iter().map(|pt| (info.def.label.clone(), pt)));
    }
    let mut ridge = Section::new("Fig. 6: the ridge (not in the paper)");
    ridge.push(Block::Figure(RIDGE_FIGURE));
    ridge.push(paragraph(
        "The peak of U along apex height and its apex height against the second parameter of each map \
         (from the lines of Figs. 5a–c), with the stretches of apex height where U > 1 % and > 5 % and \
         their widths. The trend verdicts above are computed from these values.",
    ));
    sections.push(ridge);
    sections.push(sensitivity_section(cx.sens, &mut claims));
    sections.push(optima_section(cx));
    sections.push(differences_section(cx));

    // Utility never negative.
    let utilities: Vec<f64> = all_points.iter().filter_map(|(_, p)| p.utility_percent).collect();
    let min_u = utilities.iter().copied().fold(f64::INFINITY, f64::min);
    let negative: Vec<&(String, PointRecord)> = all_points
        .iter()
        .filter(|(_, p)| p.utility_percent.is_some_and(|u| u < -NEGATIVE_TOLERANCE))
        .collect();
    claims.add(
        "all",
        "Utility is never negative: with τ ≡ 0 the AASLIP is the ASLIP.",
        if utilities.is_empty() {
            "no converged point".into()
        } else {
            format!(
                "smallest utility {min_u:.2e} % over {} converged points; {} below −{NEGATIVE_TOLERANCE} %",
                utilities.len(),
                negative.len()
            )
        },
        if utilities.is_empty() {
            "n/a"
        } else {
            yes(negative.is_empty())
        },
    );

    let tool = cx.infos.first().map(|i| i.def.tool.clone()).unwrap_or_default();
    let mut intro = vec![paragraph(format!(
        "Generated by `aaslip reproduce{}` ({tool}). Every number below is computed from the results in \
         `{STORE_FILE}`; the paper's statements are quoted for comparison. Total time of this run: {seconds:.1} s.",
        if quick { " --quick" } else { "" }
    ))];
    if quick {
        intro.push(paragraph(
            "**Quick mode**: coarse grids for a fast check; the verdicts are indicative only.",
        ));
    }
    if let Some(info) = cx.infos.first() {
        intro.push(paragraph(format!(
            "Solve settings (all sweeps): `{}`.",
            info.def.settings
        )));
    }
    let located = cx.lines.iter().flatten().any(|l| l.located);
    intro.push(paragraph(format!(
        "Each point solves the ASLIP and the AASLIP from cold guesses (the AASLIP also from the ASLIP optimum), \
         then, in rounds, warm-started from the best of every converged neighbour on every axis and from the \
         other model at the same point, keeping the best optimum per model, until a round improves no point by \
         more than {} (relative). Optima whose CoTs differ by more than {} (relative) are counted as distinct \
         local optima. {} Verdict rules: peak “near 0.95” means within {PEAK_TOLERANCE}; a band is “narrow” if \
         narrower than {NARROW} in apex height; a trend is a Spearman rank correlation of at least ±0.5 over the \
         rows' peaks; the band of a line is where U > {SIGNIFICANT} % (its ends half-way between the evaluated \
         points on either side of 5 %: the located crossings where refined); “far from the peak” means farther \
         than {FAR} in apex height; the band is “the transition from grounded to aerial running” if each of its \
         stretches holds a change of a model's best family between grounded and aerial. A gait is *grounded* if \
         its flight time is below {:e} √(l0/g), else *aerial*; an aerial gait is further *liftoff-at-apex* (no \
         rise after liftoff), *touchdown-at-apex* (no fall before touchdown) or *aerial* (both), and a change \
         between these is a family change too.",
        sweep::IMPROVEMENT,
        crate::store::DISTINCT_OPTIMA,
        if located {
            "Along every line of apex height the peak of U, its 1 % and 5 % crossings and each model's family \
             changes are then *located* by refinement to 1e-4 in apex height; the report's values are those."
        } else {
            "**Not refined**: the peaks, crossings and family changes below are grid samples (the crossings \
             half-way between grid points), not located values."
        },
        gait::GROUNDED_FLIGHT_TIME,
    )));
    let mut claimed = Section::new("The paper's claims beside the data");
    claimed.push(claims.0);
    if !figure_problems.is_empty() {
        claimed.push(paragraph("Figures that could not be drawn:"));
        claimed.push(Block::List(figure_problems.to_vec()));
    }
    let mut failures = Section::new("Failures and disagreements");
    let mut table = Table::new(["Sweep", "Points", "Failed", "Several optima", "Negative utility"]);
    for (info, run) in cx.infos.iter().zip(cx.runs) {
        let neg = negative.iter().filter(|(l, _)| *l == info.def.label).count();
        table.row([
            info.def.label.clone(),
            run.total.to_string(),
            run.failed.to_string(),
            run.several_optima.to_string(),
            neg.to_string(),
        ]);
    }
    failures.push(table);
    let listed: Vec<String> = all_points
        .iter()
        .filter(|(_, p)| p.utility_percent.is_none() || p.several_optima())
        .take(40)
        .map(|(label, p)| {
            let what = if p.utility_percent.is_none() {
                format!("failed (ASLIP {}, AASLIP {})", p.aslip.status, p.aaslip.status)
            } else {
                let optima = |m: &crate::store::ModelOutcome| {
                    m.optima
                        .iter()
                        .map(|o| num(Some(o.cot)))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                format!(
                    "several optima: ASLIP {}; AASLIP {}",
                    optima(&p.aslip),
                    optima(&p.aaslip)
                )
            };
            format!("{label}, {}: {what}", sweep::describe_point(&p.values))
        })
        .collect();
    if !listed.is_empty() {
        failures.push(paragraph(format!("First {} such points:", listed.len())));
        failures.push(Block::List(listed));
    }
    let mut all_sections = vec![claimed];
    all_sections.extend(sections);
    all_sections.push(failures);
    Ok(Document {
        title: "Reproduction: “Ankle Torque During Mid-Stance Does Not Lower Energy Requirements of Steady Gaits”"
            .into(),
        intro,
        sections: all_sections,
    }
    .to_string())
}

fn num(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.6}"))
}

fn section_title(role: Role) -> &'static str {
    match role {
        Role::Nominal => "Figs. 1 and 3: the nominal optimal gait",
        Role::ApexHeight => "Fig. 4: utility against apex height (α = 0)",
        Role::Alpha => "Fig. 5a: utility over apex height and α",
        Role::Velocity => "Fig. 5b: utility over apex height and apex velocity",
        Role::Damping => "Fig. 5c: utility over apex height and damping",
    }
}

fn nominal_section(
    store: &Store,
    info: &SweepInfo,
    claims: &mut Claims,
) -> Result<Vec<Block>, ReproduceError> {
    let Some(p) = store.point(info.id, 0)? else {
        return Ok(vec![paragraph("The nominal gait has not been computed.")]);
    };
    let Some((aslip, aaslip)) = solutions(&p) else {
        claims.add(
            "1, 3",
            "A sample optimal AASLIP gait at nominal parameters.",
            "did not converge".into(),
            "n/a",
        );
        return Ok(vec![paragraph(format!(
            "The nominal gait did not converge (ASLIP {}, AASLIP {}).",
            p.aslip.status, p.aaslip.status
        ))]);
    };
    let max_f = aaslip.knots.iter().map(|k| k.leg_force).fold(0.0, f64::max);
    let max_fa = aaslip
        .knots
        .iter()
        .map(|k| (k.tau / (k.x * k.x + k.y * k.y).sqrt()).abs())
        .fold(0.0, f64::max);
    let active: Vec<f64> = aaslip
        .knots
        .iter()
        .map(|k| k.tau)
        .filter(|t| t.abs() > 1e-6)
        .collect();
    let negative = active.iter().filter(|t| **t < 0.0).count();
    let flight_in = aaslip
        .knots
        .first()
        .map_or(0.0, |k| -k.vy / aaslip.params.gravity);
    let mut table = Table::new(["", "ASLIP", "AASLIP"]);
    let leg = |g| touchdown_leg(g).unwrap_or(f64::NAN);
    table.row([
        "CoT".into(),
        format!("{:.6}", aslip.cot),
        format!("{:.6}", aaslip.cot),
    ]);
    table.row([
        "stance time".into(),
        format!("{:.4}", aslip.stance_time),
        format!("{:.4}", aaslip.stance_time),
    ]);
    table.row([
        "stride distance".into(),
        format!("{:.4}", aslip.distance),
        format!("{:.4}", aaslip.distance),
    ]);
    table.row([
        "leg length at touchdown".into(),
        format!("{:.4}", leg(&aslip)),
        format!("{:.4}", leg(&aaslip)),
    ]);
    table.row([
        "iterations".into(),
        aslip.iterations.to_string(),
        aaslip.iterations.to_string(),
    ]);
    let blocks = vec![
        table.into(),
        paragraph(format!(
            "Utility {}. Largest leg force {max_f:.3}, largest ankle force |τ|/r {max_fa:.2e}; the ankle torque is \
             non-zero (|τ| > 1e-6) at {} of {} knots, negative at {negative}. Fall from apex to touchdown takes {flight_in:.3}.",
            opt_pct(p.utility_percent),
            active.len(),
            aaslip.knots.len()
        )),
    ];
    claims.add(
        "4 (text)",
        "There is little ankle utility in the nominal case (α = 0.5).",
        format!("U = {} at h = 1, v = 1, α = 0.5", opt_pct(p.utility_percent)),
        p.utility_percent.map_or("n/a", |u| yes(u < SIGNIFICANT)),
    );
    let small = max_f > 0.0 && max_fa < 0.1 * max_f;
    let pushes = active.is_empty() || negative * 5 >= active.len() * 4;
    claims.add(
        "3",
        "The ankle shows little activation; negative τ propels the body forward, with a force very small next to the leg force.",
        format!(
            "largest ankle force {max_fa:.2e} vs leg force {max_f:.3} ({:.1} %); τ < 0 at {negative} of {} active knots",
            if max_f > 0.0 { 100.0 * max_fa / max_f } else { 0.0 },
            active.len()
        ),
        yes(small && pushes),
    );
    Ok(blocks)
}

fn apex_section(
    store: &Store,
    info: &SweepInfo,
    lines: &[LineFacts],
    claims: &mut Claims,
) -> Result<Vec<Block>, ReproduceError> {
    let (Some(axis), Some(line)) = (info.def.grid.axes.first(), lines.first()) else {
        return Ok(vec![paragraph("The sweep is not along apex height.")]);
    };
    let Some((ph, pu)) = line.peak else {
        claims.add(
            "4",
            "Utility peaks near h = 0.95.",
            "no converged point".into(),
            "n/a",
        );
        return Ok(vec![paragraph("No point converged.")]);
    };
    let above = line.above(SIGNIFICANT);
    claims.add(
        "4",
        "Ankle utility is significant only in a narrow band of apex heights near 0.95 l0.",
        format!("peak U = {} at h = {} ({})", pct(pu), h4(ph), how(line)),
        yes((ph - 0.95).abs() <= PEAK_TOLERANCE + 1e-9),
    );
    claims.add(
        "4",
        "The band of significant (> 5 %) utility is narrow.",
        if above.is_empty() {
            format!("U > 5 % nowhere; the largest utility is {}", pct(pu))
        } else {
            format!(
                "U > 5 % for h in {} (width {:.4}{})",
                intervals_text(&above),
                crate::analysis::total_width(&above),
                if line.located {
                    ", between located 5 % crossings"
                } else {
                    ", half-way between grid points"
                }
            )
        },
        if above.is_empty() {
            "no"
        } else {
            yes(crate::analysis::total_width(&above) <= NARROW)
        },
    );
    let outside = line.max_outside(&above);
    let far = line.max_farther_than(FAR);
    claims.add(
        "4",
        "Outside that band the ankle utility is negligible.",
        format!(
            "largest utility outside the band (U > 5 %): {}; farther than {FAR} from the peak: {}",
            outside.map_or("n/a".into(), |(h, u)| format!("{} at h = {}", pct(u), h4(h))),
            far.map_or("n/a".into(), |(h, u)| format!("{} at h = {}", pct(u), h4(h))),
        ),
        far.map_or("n/a", |(_, u)| yes(u < 1.0)),
    );
    let ankle_grounded = line.grounded_ankle_only();
    let aslip_grounded = line.where_families(Family::Grounded, Family::Aerial);
    // The band holds a model's grounded/aerial transition if a located family change lies in it.
    let holds_change = |(a, b): (f64, f64)| {
        line.changes
            .iter()
            .any(|c| c.below.coarse() != c.above.coarse() && c.hi >= a - ON_CHANGE && c.lo <= b + ON_CHANGE)
    };
    claims.add(
        "4 (text)",
        "The band is the transition from grounded running (minimal or no flight phase) to aerial running.",
        format!(
            "U > 5 % for h in {}; family changes: {}; the ASLIP runs grounded while the AASLIP runs aerial for h in \
             {}; the AASLIP runs grounded while the ASLIP runs aerial for h in {}",
            intervals_text(&above),
            changes_text(&line.changes),
            intervals_text(&aslip_grounded),
            intervals_text(&ankle_grounded)
        ),
        if above.is_empty() {
            "n/a"
        } else {
            yes(above.iter().all(|iv| holds_change(*iv)))
        },
    );
    let mut blocks = Vec::new();
    let points = store.points(info.id, false)?;
    // Why: at the peak the ankle lets the leg touch down longer (the refined peak, else the grid
    // point of largest U).
    let at_peak: Option<(String, (SolvedGait, SolvedGait))> = match refined_peak(store, info, line) {
        Some(rp) => Some((
            format!("the located peak (h = {})", h4(rp.apex_height)),
            (rp.aslip, rp.aaslip),
        )),
        None => {
            let best_grid = points
                .iter()
                .filter_map(|p| Some((p, p.utility_percent?)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(p, _)| p.index);
            best_grid
                .map(|i| store.point(info.id, i))
                .transpose()?
                .flatten()
                .and_then(|point| {
                    let gh = axis.values.get(point.index).copied().unwrap_or(f64::NAN);
                    Some((
                        format!("the grid point of largest U (h = {gh})"),
                        solutions(&point)?,
                    ))
                })
        }
    };
    if let Some((where_, (a, b))) = at_peak {
        if let (Some(ra), Some(rb)) = (touchdown_leg(&a), touchdown_leg(&b)) {
            claims.add(
                "4 (caption)",
                "In the band, the ankle allows a more extended leg at touchdown.",
                format!("at {where_}: touchdown leg length {rb:.6} with ankle, {ra:.6} without"),
                yes(rb > ra + 1e-6),
            );
            blocks.push(paragraph(format!(
                "At {where_}: CoT {:.6} without ankle ({}), {:.6} with ({}); stride {:.4} vs {:.4}; energy {:.5} vs {:.5}.",
                a.cot,
                a.family(),
                b.cot,
                b.family(),
                a.distance,
                b.distance,
                a.energy,
                b.energy
            )));
        }
    }
    blocks.push(changes_block(line, "h"));
    let by_h: std::collections::HashMap<u64, &PointRecord> = points
        .iter()
        .filter_map(|p| Some((axis.values.get(p.index)?.to_bits(), p)))
        .collect();
    let mut table = Table::new([
        "h",
        "U (%)",
        "CoT ASLIP",
        "CoT AASLIP",
        "families (ASLIP / AASLIP)",
        "local optima (ASLIP/AASLIP)",
        "",
    ]);
    for p in &line.points {
        let grid = by_h.get(&p.h.to_bits());
        table.row([
            if grid.is_some() { p.h.to_string() } else { h4(p.h) },
            p.u.map_or("–".into(), |u| format!("{u:.4}")),
            num(p.cot_aslip),
            num(p.cot_aaslip),
            format!("{} / {}", family_text(p.aslip), family_text(p.aaslip)),
            grid.map_or("–".into(), |g| {
                format!("{}/{}", g.aslip.optima.len(), g.aaslip.optima.len())
            }),
            if grid.is_none() { "refined" } else { "" }.to_string(),
        ]);
    }
    blocks.push(table.into());
    Ok(blocks)
}

/// The located family changes of a line, as a list (or a sentence saying there are none).
fn changes_block(line: &LineFacts, name: &str) -> Block {
    let _ = name;
    if line.changes.is_empty() {
        return paragraph(if line.located {
            "Neither model's best family changes along this line."
        } else {
            "Family changes are not located (no refinement)."
        });
    }
    Block::List(
        line.changes
            .iter()
            .map(crate::analysis::describe_change)
            .collect(),
    )
}

fn changes_text(changes: &[FamilyStep]) -> String {
    if changes.is_empty() {
        return "none".into();
    }
    changes
        .iter()
        .map(|c| {
            format!(
                "{} {}→{} at {}",
                match c.model {
                    Model::Aslip => "ASLIP",
                    Model::Aaslip => "AASLIP",
                },
                c.below,
                c.above,
                h4(c.h())
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn map_section(role: Role, info: &SweepInfo, lines: &[LineFacts], claims: &mut Claims) -> Vec<Block> {
    let Some(other) = info.def.grid.axes.get(1).map(|a| a.name) else {
        return Vec::new();
    };
    let fig = figure_names(role)[0].trim_start_matches("fig");
    let mut table = Table::new([
        other.flag(),
        "peak U",
        "at h",
        "families at peak (ASLIP / AASLIP)",
        "width U > 1 %",
        "width U > 5 %",
        "largest U outside the 5 % band",
        "ASLIP grounded, AASLIP aerial",
        "AASLIP grounded, ASLIP aerial",
        "family changes",
    ]);
    for l in lines {
        table.row([
            l.value.to_string(),
            opt_pct(l.peak.map(|p| p.1)),
            l.peak.map_or("–".into(), |p| h4(p.0)),
            format!(
                "{} / {}",
                family_text(l.peak_families.0),
                family_text(l.peak_families.1)
            ),
            format!("{:.4}", l.width_above(1.0)),
            format!("{:.4}", l.width_above(SIGNIFICANT)),
            opt_pct(l.max_outside(&l.above(SIGNIFICANT)).map(|p| p.1)),
            intervals_text(&l.where_families(Family::Grounded, Family::Aerial)),
            intervals_text(&l.grounded_ankle_only()),
            changes_text(&l.changes),
        ]);
    }
    let mut blocks: Vec<Block> = vec![table.into()];
    let steps = explain_peak_steps(lines, other.flag(), PEAK_STEP, ON_CHANGE);
    if steps.is_empty() {
        blocks.push(paragraph(format!(
            "No change of peak U by more than {PEAK_STEP} point from one row to the next."
        )));
    } else {
        let explained = steps.iter().filter(|s| s.explanation.is_some()).count();
        blocks.push(paragraph(format!(
            "Changes of peak U by more than {PEAK_STEP} point from one row to the next: {} of {} explained by a \
             located family change{}.",
            explained,
            steps.len(),
            if lines.iter().any(|l| l.located) {
                ""
            } else {
                " (not refined: a family change is known only to lie between two grid points)"
            }
        )));
        blocks.push(Block::List(
            steps.iter().map(|s| s.sentence(other.flag())).collect(),
        ));
    }
    let with_peak: Vec<(&LineFacts, (f64, f64))> =
        lines.iter().filter_map(|l| l.peak.map(|p| (l, p))).collect();
    if with_peak.is_empty() {
        claims.add(
            fig,
            "Utility maps over apex height and a second parameter.",
            "no converged point".into(),
            "n/a",
        );
        return blocks;
    }
    let values: Vec<f64> = with_peak.iter().map(|(l, _)| l.value).collect();
    let peaks: Vec<f64> = with_peak.iter().map(|(_, p)| p.1).collect();
    let near = with_peak
        .iter()
        .filter(|(_, p)| (p.0 - 0.95).abs() <= 0.05)
        .count();
    let (lo_h, hi_h) = with_peak
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, p)| {
            (a.min(p.0), b.max(p.0))
        });
    let kind = if with_peak.iter().all(|(l, _)| l.located) {
        "located"
    } else {
        "sampled"
    };
    claims.add(
        fig,
        "High utility lies in a narrow band around h = 0.95 for every value of the second parameter.",
        format!(
            "the {kind} peak lies at h = {}–{}; within 0.05 of 0.95 for {near} of {} rows",
            h4(lo_h),
            h4(hi_h),
            with_peak.len()
        ),
        yes(near == with_peak.len()),
    );
    let outside = lines
        .iter()
        .filter_map(|l| l.max_outside(&l.above(SIGNIFICANT)).map(|p| (l, p)))
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
    let far = lines
        .iter()
        .filter_map(|l| l.max_farther_than(FAR).map(|p| (l, p)))
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
    let at = |x: Option<(&LineFacts, (f64, f64))>| {
        x.map_or("n/a".into(), |(l, (h, u))| {
            format!("{} at h = {}, {} = {}", pct(u), h4(h), other.flag(), l.value)
        })
    };
    let (outside_claim, verdict) = match role {
        Role::Alpha => (
            "There is some utility outside that band, but less than 3 %.",
            outside.map_or("n/a", |(_, (_, u))| yes(u < OUTSIDE_BOUND)),
        ),
        _ => (
            "No significant utility outside the transition band.",
            far.map_or("n/a", |(_, (_, u))| yes(u < SIGNIFICANT)),
        ),
    };
    claims.add(
        fig,
        outside_claim,
        format!(
            "largest utility outside the band (U > 5 %): {}; farther than {FAR} from the row's peak: {}",
            at(outside),
            at(far)
        ),
        verdict,
    );
    let (paper, series, what): (&str, Vec<f64>, &str) = match role {
        Role::Alpha => (
            "As α increases, ankle utility increases.",
            peaks.clone(),
            "the peak utility",
        ),
        Role::Velocity => (
            "Higher apex velocity makes the ankle more advantageous (more utility).",
            peaks.clone(),
            "the peak utility",
        ),
        _ => (
            "At higher damping the band of utility widens.",
            with_peak.iter().map(|(l, _)| l.width_above(1.0)).collect(),
            "the width of U > 1 %",
        ),
    };
    let (trend, rho) = Trend::of(&values, &series);
    claims.add(
        fig,
        paper,
        format!(
            "{what} ({kind}) {} with {} (rank correlation {}); from {:.4} at {} = {} to {:.4} at {}",
            trend.words(),
            other.flag(),
            rho.map_or("n/a".into(), |r| format!("{r:.2}")),
            series.first().copied().unwrap_or(f64::NAN),
            other.flag(),
            values.first().copied().unwrap_or(f64::NAN),
            series.last().copied().unwrap_or(f64::NAN),
            values.last().copied().unwrap_or(f64::NAN),
        ),
        yes(trend == Trend::Increasing),
    );
    let (along_h, along_other) = variation(lines);
    claims.add(
        fig,
        "Apex height is the dominant parameter for ankle utility.",
        format!(
            "mean range of U along apex height {along_h:.2} % vs along {} {along_other:.2} % (grid points)",
            other.flag()
        ),
        yes(along_h > along_other),
    );
    blocks
}

/// Both models' optimal CoT sensitivities at one gait of the study.
#[derive(Debug, Clone)]
struct SensitivityPoint {
    /// Which gait (e.g. `the nominal gait (h = 1, v = 1, α = 0.5)`).
    what: String,
    /// The two re-solved optima and their sensitivities, or why there are none.
    result: Result<SensitivityValues, String>,
}

#[derive(Debug, Clone)]
struct SensitivityValues {
    aslip: SolvedGait,
    aaslip: SolvedGait,
    d_aslip: Sensitivities,
    d_aaslip: Sensitivities,
    /// The stored best CoTs of the point (ASLIP, AASLIP), to compare with the re-solved ones.
    stored: (Option<f64>, Option<f64>),
}

/// The value of every entry of [`Sensitivities::NAMES`] at a gait.
fn parameter_values(g: &SolvedGait) -> [f64; 11] {
    let (p, t) = (g.params, g.targets());
    [
        p.mass,
        p.gravity,
        p.stiffness,
        p.damping,
        p.leg_length,
        p.foot_length,
        p.r_leg,
        p.r_ankle,
        t.apex_height,
        t.apex_velocity,
        t.alpha,
    ]
}

/// Re-solves both models cold with a sweep's settings at `(params, targets)` (the stored
/// solutions carry no multipliers) and takes their sensitivities.
fn sensitivities_at(
    spec: &SweepSpec,
    params: &gait::ModelParams,
    targets: &gait::GaitTargets,
    stored: (Option<f64>, Option<f64>),
) -> Result<SensitivityValues, String> {
    let solve = |model: Model| -> Result<(SolvedGait, Sensitivities), String> {
        let mut solver =
            GaitSolver::new(model, &spec.transcription, spec.solver.clone()).map_err(|e| e.to_string())?;
        let g = solver.solve(params, targets).map_err(|e| e.to_string())?;
        if !g.is_optimal() {
            return Err(format!("the {model} re-solve did not converge ({})", g.status));
        }
        let d = gait::sensitivities(&g)
            .map_err(|e| e.to_string())?
            .ok_or_else(|| format!("no sensitivities for the {model} optimum"))?;
        Ok((g, d))
    };
    let (aslip, d_aslip) = solve(Model::Aslip)?;
    let (aaslip, d_aaslip) = solve(Model::Aaslip)?;
    Ok(SensitivityValues {
        aslip,
        aaslip,
        d_aslip,
        d_aaslip,
        stored,
    })
}

/// The refined point at the peak of a located line (line 0 of the sweep: the 1-D Fig. 4), with
/// its solutions in full.
fn refined_peak(store: &Store, info: &SweepInfo, line: &LineFacts) -> Option<crate::refined::RefinedPoint> {
    let (h, _) = line.peak.filter(|_| line.located)?;
    crate::refined::refined_points(store, info.id, true)
        .ok()?
        .into_iter()
        .find(|p| p.line == 0 && p.apex_height == h)
}

/// The sensitivities of two stored optima that carry their multipliers.
fn of_solutions(
    aslip: SolvedGait,
    aaslip: SolvedGait,
    stored: (Option<f64>, Option<f64>),
) -> Result<SensitivityValues, String> {
    let d = |g: &SolvedGait| -> Result<Sensitivities, String> {
        gait::sensitivities(g)
            .map_err(|e| e.to_string())?
            .ok_or_else(|| format!("no sensitivities for the stored {} optimum", g.model))
    };
    Ok(SensitivityValues {
        d_aslip: d(&aslip)?,
        d_aaslip: d(&aaslip)?,
        aslip,
        aaslip,
        stored,
    })
}

/// The gaits whose sensitivities the report states: the nominal gait and the Fig. 4 peak.
fn sensitivity_points(
    store: &Store,
    planned: &[Planned],
    infos: &[SweepInfo],
    lines: &[Vec<LineFacts>],
) -> Vec<SensitivityPoint> {
    let mut out = Vec::new();
    for ((p, info), l) in planned.iter().zip(infos).zip(lines) {
        match p.role {
            Role::Nominal => {
                let stored = store.point(info.id, 0).ok().flatten().map_or((None, None), |pt| {
                    (pt.aslip.converged_cot(), pt.aaslip.converged_cot())
                });
                out.push(SensitivityPoint {
                    what: format!(
                        "the nominal gait (h = {}, v = {}, α = {})",
                        p.spec.targets.apex_height, p.spec.targets.apex_velocity, p.spec.targets.alpha
                    ),
                    result: sensitivities_at(&p.spec, &p.spec.params, &p.spec.targets, stored),
                });
            }
            Role::ApexHeight => {
                let Some(line) = l.first() else { continue };
                let Some((h, _)) = line.peak else { continue };
                let stored = line
                    .points
                    .iter()
                    .find(|q| q.h == h)
                    .map_or((None, None), |q| (q.cot_aslip, q.cot_aaslip));
                let mut targets = p.spec.targets;
                targets.apex_height = h;
                // A refined peak is stored with its multipliers: no re-solve.
                let result = match refined_peak(store, info, line) {
                    Some(rp) => of_solutions(rp.aslip, rp.aaslip, stored),
                    None => sensitivities_at(&p.spec, &p.spec.params, &targets, stored),
                };
                out.push(SensitivityPoint {
                    what: format!("the Fig. 4 peak (h = {}, α = {})", h4(h), targets.alpha),
                    result,
                });
            }
            _ => {}
        }
    }
    out
}

/// `(name, value, elasticity of the ASLIP's CoT, of the AASLIP's, change of U in points per
/// +1 % of the parameter)` for every parameter and target.
fn sensitivity_rows(v: &SensitivityValues) -> Vec<(&'static str, f64, f64, f64, f64)> {
    let values = parameter_values(&v.aaslip);
    let (ea, eb) = (
        v.d_aslip.elasticities(&v.aslip),
        v.d_aaslip.elasticities(&v.aaslip),
    );
    let (da, db) = (v.d_aslip.entries(), v.d_aaslip.entries());
    (0..Sensitivities::NAMES.len())
        .map(|k| {
            let du = utility_derivative(v.aslip.cot, da[k].1, v.aaslip.cot, db[k].1);
            (
                Sensitivities::NAMES[k],
                values[k],
                ea.entries()[k].1,
                eb.entries()[k].1,
                values[k] * du / 100.0,
            )
        })
        .collect()
}

fn sensitivity_section(points: &[SensitivityPoint], claims: &mut Claims) -> Section {
    let mut section = Section::new("Sensitivities: is apex height the dominant parameter?");
    section.push(paragraph(
        "dCoT/dp of each model's optimum for every model parameter and gait target, from the optimal multipliers \
         (`gait::sensitivities`); the elasticity is (p / CoT) dCoT/dp, the relative change of the CoT per relative \
         change of p. U = 100 (1 − CoT_AASLIP / CoT_ASLIP), so dU/dp = 100 (B/A)(dA/A − dB/B) follows from the two \
         models' dCoT/dp; the last column is p dU/dp / 100, the change of U in points for a 1 % increase of p. \
         A refined point is stored with its multipliers and used as it is; any other gait (the nominal one) is \
         re-solved cold with its sweep's settings for its multipliers (grid solutions are stored without \
         them), and its CoTs are compared with the stored best ones. The derivatives hold while the optimum's active \
         set and family stay: they say nothing about another local optimum taking over. Mass, gravity and leg \
         length set the units (the CoT is dimensionless), so their elasticities reflect the scaling of every \
         other quantity with them.",
    ));
    let mut verdicts = Vec::new();
    for sp in points {
        let v = match &sp.result {
            Ok(v) => v,
            Err(why) => {
                section.push(paragraph(format!("At {}: no sensitivities ({why}).", sp.what)));
                continue;
            }
        };
        let u = 100.0 * (1.0 - v.aaslip.cot / v.aslip.cot);
        let same = |stored: Option<f64>, cot: f64| stored.is_some_and(|s| (s - cot).abs() <= 1e-6 * s.abs());
        section.push(paragraph(format!(
            "At {}: CoT {:.6} ({}) without ankle, {:.6} ({}) with, U = {}; stored best {} / {}{}.",
            sp.what,
            v.aslip.cot,
            v.aslip.family(),
            v.aaslip.cot,
            v.aaslip.family(),
            pct(u),
            num(v.stored.0),
            num(v.stored.1),
            if same(v.stored.0, v.aslip.cot) && same(v.stored.1, v.aaslip.cot) {
                " (the same optima)"
            } else {
                " (**another optimum** than the stored best: these sensitivities are of the re-solved one)"
            }
        )));
        let rows = sensitivity_rows(v);
        let mut table = Table::new([
            "parameter",
            "value",
            "elasticity CoT ASLIP",
            "elasticity CoT AASLIP",
            "ΔU per +1 % (points)",
        ]);
        for (name, value, ea, eb, du) in &rows {
            table.row([
                name.to_string(),
                format!("{value}"),
                format!("{ea:+.4}"),
                format!("{eb:+.4}"),
                format!("{du:+.4}"),
            ]);
        }
        section.push(table);
        let mut by_u = rows.clone();
        by_u.sort_by(|a, b| b.4.abs().total_cmp(&a.4.abs()));
        let mut by_cot = rows.clone();
        by_cot.sort_by(|a, b| b.3.abs().total_cmp(&a.3.abs()));
        let rank = |v: &[(&str, f64, f64, f64, f64)]| {
            v.iter().position(|r| r.0 == "apex_height").map_or(0, |i| i + 1)
        };
        // The paper's claim compares the parameters it varies.
        let varied: Vec<(&str, f64, f64, f64, f64)> =
            by_u.iter().copied().filter(|r| VARIED.contains(&r.0)).collect();
        let text = format!(
            "at {}: apex height ranks {} of the {} parameters the paper varies by |ΔU per 1 %| ({}), {} of all {} \
             (largest: {} {:+.4}), and {} of all by the AASLIP's |elasticity| (largest: {} {:+.3})",
            sp.what,
            rank(&varied),
            varied.len(),
            varied
                .iter()
                .map(|r| format!("{} {:+.4}", r.0, r.4))
                .collect::<Vec<_>>()
                .join(", "),
            rank(&by_u),
            rows.len(),
            by_u[0].0,
            by_u[0].4,
            rank(&by_cot),
            by_cot[0].0,
            by_cot[0].3
        );
        section.push(paragraph(format!("{}.", capitalise(&text))));
        verdicts.push((text, rank(&varied) == 1));
    }
    if !verdicts.is_empty() {
        claims.add(
            "5 (caption)",
            "Apex height is the dominant parameter for ankle utility (local sensitivities).",
            verdicts
                .iter()
                .map(|v| v.0.clone())
                .collect::<Vec<_>>()
                .join("; "),
            yes(verdicts.iter().all(|v| v.1)),
        );
    }
    section.push(paragraph(
        "At a smooth interior peak dU/dh is zero by definition, so there the local sensitivity of U to apex height \
         is small whatever its global role; its dominance shows in the widths of the band instead (Fig. 6 and the \
         Fig. 5 tables: U falls from its peak to below 1 % within the width of the U > 1 % stretch, a small \
         fraction of h, while the peak moves little over the whole range of α, v and c).",
    ));
    section
}

/// The parameters the paper varies with apex height (Figs. 4 and 5).
const VARIED: [&str; 4] = ["apex_height", "alpha", "apex_velocity", "damping"];

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// Per sweep and model: how many points have several distinct local optima, and where.
fn optima_section(cx: &Context<'_>) -> Section {
    let mut section = Section::new("Local optima");
    section.push(paragraph(format!(
        "Every start of every round that converged is kept as a local optimum of its point and model when its CoT \
         differs from the others' by more than {} (relative); the kept optimum is the lowest, the runner-up the \
         next. Counted per sweep and model, with how many of those points have optima of both families and the \
         span of apex heights where they lie:",
        crate::store::DISTINCT_OPTIMA
    )));
    let mut table = Table::new([
        "Sweep",
        "Model",
        "Points",
        "With several optima",
        "Of both families",
        "Apex heights",
        "First 3 (best / runner-up)",
    ]);
    for info in cx.infos {
        let points = match cx.store.points(info.id, false) {
            Ok(p) => p,
            Err(e) => {
                section.push(paragraph(format!("{}: {e}", info.def.label)));
                continue;
            }
        };
        for (model, name) in [(Model::Aslip, "ASLIP"), (Model::Aaslip, "AASLIP")] {
            let outcome = |p: &PointRecord| match model {
                Model::Aslip => p.aslip.clone(),
                Model::Aaslip => p.aaslip.clone(),
            };
            let several: Vec<(&PointRecord, crate::store::ModelOutcome)> = points
                .iter()
                .map(|p| (p, outcome(p)))
                .filter(|(_, m)| m.optima.len() > 1)
                .collect();
            let both = several
                .iter()
                .filter(|(_, m)| {
                    Family::ALL
                        .iter()
                        .all(|f| m.optima.iter().any(|o| o.family == Some(*f)))
                })
                .count();
            let heights: Vec<f64> = several
                .iter()
                .filter_map(|(p, _)| info.def.value_at(crate::grid::ParamName::ApexHeight, &p.values))
                .collect();
            let span = match (
                heights.iter().copied().reduce(f64::min),
                heights.iter().copied().reduce(f64::max),
            ) {
                (Some(lo), Some(hi)) => format!("{lo}–{hi}"),
                _ => "–".into(),
            };
            let fam = |f: Option<Family>| f.map_or("?", Family::as_str);
            let listed: Vec<String> = several
                .iter()
                .take(3)
                .map(|(p, m)| {
                    let best = &m.optima[0];
                    let next = &m.optima[1];
                    format!(
                        "{}: {:.6} ({}) / {:.6} ({})",
                        sweep::describe_point(&p.values),
                        best.cot,
                        fam(best.family),
                        next.cot,
                        fam(next.family)
                    )
                })
                .collect();
            table.row([
                info.def.label.clone(),
                name.to_string(),
                points.len().to_string(),
                several.len().to_string(),
                both.to_string(),
                span,
                if listed.is_empty() {
                    "–".into()
                } else {
                    listed.join("; ")
                },
            ]);
        }
    }
    section.push(table);
    section
}

/// Where our formulation's numbers differ from the paper's, plainly.
fn differences_section(cx: &Context<'_>) -> Section {
    let mut section = Section::new("Where our numbers differ from the paper's");
    let mut items = Vec::new();
    for (p, lines) in cx.planned.iter().zip(cx.lines) {
        if lines.is_empty() {
            continue;
        }
        let name = figure_names(p.role)[0];
        let widths: Vec<f64> = lines.iter().map(|l| l.width_above(SIGNIFICANT)).collect();
        let rows_above = widths.iter().filter(|w| **w > 0.0).count();
        let widest = widths.iter().copied().fold(0.0, f64::max);
        let finest = cx
            .infos
            .iter()
            .find(|i| i.def.label == p.spec.label)
            .and_then(|i| i.def.grid.axes.first())
            .and_then(|a| a.finest_step());
        let narrower = finest.map_or(0, |f| widths.iter().filter(|w| **w > 0.0 && **w < f).count());
        items.push(format!(
            "{name}, the paper's “> 5 %” band: U > 5 % in {rows_above} of {} lines, at most {:.4} wide in apex \
             height{}.",
            lines.len(),
            widest,
            finest.map_or(String::new(), |f| format!(
                "; in {narrower} of them narrower than the grid's finest step ({}), so a grid alone would miss or \
                 alias it",
                tick(f)
            ))
        ));
        if p.role == Role::Alpha {
            let outside: Vec<(f64, f64)> = lines
                .iter()
                .filter_map(|l| l.max_outside(&l.above(SIGNIFICANT)).map(|(_, u)| (l.value, u)))
                .collect();
            let holds = outside.iter().filter(|(_, u)| *u < OUTSIDE_BOUND).count();
            items.push(format!(
                "{name}, the paper's “< 3 % outside the band”: holds in {holds} of {} lines. Where the band's edge is \
                 continuous, U passes through 3–5 % just outside it, so the literal claim can hold only where the edge \
                 is a jump (a family change); farther than {FAR} from each line's peak the largest U is {}.",
                outside.len(),
                lines
                    .iter()
                    .filter_map(|l| l.max_farther_than(FAR).map(|p| p.1))
                    .reduce(f64::max)
                    .map_or("n/a".into(), pct)
            ));
        }
    }
    if items.is_empty() {
        section.push(paragraph("No line along apex height was computed."));
    } else {
        section.push(Block::List(items));
    }
    section
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ParamName;

    #[test]
    fn plans_resolve_the_band() {
        for quick in [false, true] {
            let p = plan(quick).unwrap();
            assert_eq!(p.len(), 5);
            for s in &p {
                if let Some(h) = s.spec.grid.axes.first() {
                    assert_eq!(h.name, ParamName::ApexHeight);
                    let near: Vec<f64> = h
                        .values
                        .iter()
                        .copied()
                        .filter(|v| (0.9..=1.0).contains(v))
                        .collect();
                    let step = near.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
                    if !quick {
                        assert!(step <= 0.01 + 1e-12, "{}: step {step}", s.spec.label);
                        assert_eq!(h.values[0], 0.6);
                        assert_eq!(*h.values.last().unwrap(), 1.2);
                    }
                }
            }
            assert_eq!(p[1].spec.targets.alpha, 0.0);
            let labels: std::collections::HashSet<&str> = p.iter().map(|s| s.spec.label.as_str()).collect();
            assert_eq!(labels.len(), 5);
        }
    }

    /// A set cancel flag stops the reproduction before its first solve, with no report.
    #[test]
    fn a_cancelled_reproduction_stops_before_solving() {
        let dir = tempfile::tempdir().unwrap();
        let cancel = sweep::CancelFlag::new();
        cancel.cancel();
        let err = reproduce_with(dir.path(), true, 1, &crate::progress::Silent, Some(&cancel)).unwrap_err();
        assert!(
            matches!(err, ReproduceError::Sweep(SweepError::Cancelled)),
            "{err}"
        );
        assert!(!dir.path().join(REPORT_FILE).exists());
        let store = Store::open(dir.path().join(STORE_FILE)).unwrap();
        assert!(store.sweeps().unwrap().iter().all(|s| s.finished == 0));
    }

    /// Sets the flag when the figures start: after every sweep and refinement.
    struct CancelAtFigures(sweep::CancelFlag);

    impl crate::progress::Progress for CancelAtFigures {
        fn begin(&self, _: &str, _: u64) {}
        fn advance(&self, _: u64) {}
        fn end(&self) {}
        fn note(&self, line: &str) {
            if line == "== figures" {
                self.0.cancel();
            }
        }
    }

    /// A cancel after the refinement stops before the sensitivities' solves, with no report;
    /// the next run finishes from the store.
    #[test]
    fn a_reproduction_cancelled_after_its_refinement_stops_before_the_sensitivities() {
        let dir = tempfile::tempdir().unwrap();
        let cancel = sweep::CancelFlag::new();
        let err = reproduce_with(
            dir.path(),
            true,
            2,
            &CancelAtFigures(cancel.clone()),
            Some(&cancel),
        )
        .unwrap_err();
        assert!(matches!(err, ReproduceError::Cancelled), "{err}");
        assert!(!dir.path().join(REPORT_FILE).exists());
        let done = reproduce(dir.path(), true, 2, &crate::progress::Silent).unwrap();
        assert!(done.report.exists());
        assert!(
            done.runs.iter().all(|r| r.computed == 0),
            "every point was stored"
        );
    }

    #[test]
    fn variation_of_a_map() {
        // U depends on h only: variation along h dominates.
        let h = [0.9, 0.95, 1.0];
        let lines: Vec<LineFacts> = [0.0, 0.5, 1.0]
            .iter()
            .enumerate()
            .map(|(j, av)| LineFacts {
                value: *av,
                points: h
                    .iter()
                    .map(|hv| crate::analysis::LinePoint {
                        h: *hv,
                        u: Some(if *hv == 0.95 { 6.0 + j as f64 * 0.1 } else { 0.0 }),
                        aslip: None,
                        aaslip: None,
                        cot_aslip: None,
                        cot_aaslip: None,
                    })
                    .collect(),
                peak: None,
                peak_families: (None, None),
                changes: vec![],
                jumps: vec![],
                located: false,
                above_levels: vec![],
            })
            .collect();
        let (along_h, along_other) = variation(&lines);
        assert!(along_h > 5.0 && along_other < 0.5, "{along_h} {along_other}");
        // A refined point of one line is not a grid point: it changes neither measure.
        let mut refined = lines.clone();
        let mut extra = refined[0].points[0];
        (extra.h, extra.u) = (0.951, Some(40.0));
        refined[0].points.insert(2, extra);
        assert_eq!(variation(&refined), (along_h, along_other));
        assert_eq!(lines[0].above(SIGNIFICANT), vec![(0.925, 0.975)]);
        assert_eq!(
            lines[0].max_outside(&lines[0].above(SIGNIFICANT)).map(|p| p.1),
            Some(0.0)
        );
    }

    fn located_line(value: f64, peak: (f64, f64), changes: Vec<FamilyStep>) -> LineFacts {
        let mut heights: Vec<f64> = (0..=20).map(|i| 0.9 + 0.005 * i as f64).collect();
        heights.push(peak.0);
        heights.sort_by(f64::total_cmp);
        let points = heights
            .iter()
            .map(|&h| crate::analysis::LinePoint {
                h,
                u: Some((peak.1 - 400.0 * (h - peak.0).abs()).max(0.0)),
                aslip: Some(if h < peak.0 {
                    Family::Aerial
                } else {
                    Family::Grounded
                }),
                aaslip: Some(Family::Grounded),
                cot_aslip: Some(0.03),
                cot_aaslip: Some(0.029),
            })
            .collect();
        LineFacts {
            value,
            points,
            peak: Some(peak),
            peak_families: (Some(Family::Grounded), Some(Family::Grounded)),
            changes,
            jumps: vec![],
            located: true,
            above_levels: vec![],
        }
    }

    /// An unfinished sweep over apex height 0.9–1.0 and `alpha` (an axis), as the store gives it.
    fn alpha_map(alpha: &str) -> SweepInfo {
        let spec = SweepSpec::new(
            "t",
            Grid::new(vec![
                axis("apex-height=0.9:1.0:0.05").unwrap(),
                axis(alpha).unwrap(),
            ])
            .unwrap(),
        );
        SweepInfo {
            id: 1,
            def: spec.definition().unwrap(),
            created: String::new(),
            finished: 0,
            rounds: None,
            round_cap_hit: false,
        }
    }

    /// A step no located family change accounts for is flagged in the report.
    #[test]
    fn map_section_flags_an_unexplained_peak_step() {
        let info = alpha_map("alpha=0:0.1:0.1");
        // The same families at both peaks, no change on either line: nothing explains +4 points.
        let mut lines = vec![
            located_line(0.0, (0.95, 3.0), vec![]),
            located_line(0.1, (0.951, 7.0), vec![]),
        ];
        for l in &mut lines {
            l.peak_families = (None, None);
        }
        let text: String = map_section(Role::Alpha, &info, &lines, &mut Claims::new())
            .iter()
            .map(|b| b.to_string())
            .collect();
        assert!(text.contains("0 of 1 explained"), "{text}");
        assert!(
            text.contains("- alpha 0 → 0.1: +4.00 points: **unexplained**."),
            "{text}"
        );
    }

    #[test]
    fn map_section_states_located_values_and_explains_peak_steps() {
        let info = alpha_map("alpha=0:0.2:0.1");
        let change = FamilyStep {
            model: Model::Aslip,
            lo: 0.96115,
            hi: 0.96125,
            below: Family::Aerial,
            above: Family::Grounded,
            u_lo: Some(2.1),
            u_hi: Some(10.0),
        };
        let lines = vec![
            located_line(0.0, (0.95, 3.0), vec![]),
            located_line(0.1, (0.9612, 10.0), vec![change]),
            located_line(0.2, (0.95, 9.5), vec![]),
        ];
        let mut claims = Claims::new();
        let blocks = map_section(Role::Alpha, &info, &lines, &mut claims);
        let text: String = blocks.iter().map(|b| b.to_string()).collect();
        assert!(text.contains("| 0.1 | 10.00 % | 0.9612 |"), "{text}");
        assert!(
            text.contains(
                "- alpha 0 → 0.1: +7.00 points: along alpha = 0.1, the peak sits where the ASLIP's best family \
                 changes from aerial to grounded at h = 0.9612 (U 2.10 % below, 10.00 % above)."
            ),
            "{text}"
        );
        assert!(text.contains("1 of 1 explained"), "{text}");
        assert!(!text.contains("unexplained"), "{text}");
        let claims = claims.0.to_string();
        assert!(
            claims.contains("the located peak lies at h = 0.9500–0.9612"),
            "{claims}"
        );
        // The widths come from the points: U > 5 % within 0.005 of the peak at 400 %/h.
        assert!((lines[0].width_above(5.0)).abs() < 1e-12);
    }
}
