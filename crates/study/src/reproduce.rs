//! `aaslip reproduce`: every sweep and figure of the paper, and a report that sets the paper's
//! claims beside what the computed data show.
//!
//! All results go into one store (`results.sqlite`) in the output directory, so a second run
//! reuses them and only redraws the figures and the report.

use crate::analysis::{intervals_above, max_outside, peak, total_width, Trend, NEGATIVE_TOLERANCE};
use crate::figures::{self, solutions, FigureError};
use crate::grid::{Axis, Grid, GridError};
use crate::markdown::{paragraph, Block, Document, Section, Table};
use crate::plot::save;
use crate::progress::Progress;
use crate::store::{PointRecord, Store, StoreError, SweepInfo};
use crate::sweep::{self, RunSummary, SweepError, SweepSpec};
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
        runs.push(sweep::run(&mut store, &p.spec, jobs, progress)?);
    }
    progress.note("== figures");
    let mut figures_written = Vec::new();
    let mut figure_problems = Vec::new();
    let mut infos = Vec::new();
    for (p, run) in planned.iter().zip(&runs) {
        let info = store.sweep(run.sweep_id)?;
        let drawn = draw(&store, &info, p.role, out);
        match drawn {
            Ok(files) => figures_written.extend(files),
            Err(FigureError::Plot(e)) => figure_problems.push(format!("{}: {e}", p.spec.label)),
            Err(e) => return Err(e.into()),
        }
        infos.push(info);
    }
    let report = build_report(
        &store,
        &planned,
        &infos,
        &runs,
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

fn draw(store: &Store, info: &SweepInfo, role: Role, out: &Path) -> Result<Vec<PathBuf>, FigureError> {
    let mut files = Vec::new();
    match role {
        Role::Nominal => {
            let (cycle, stance) = figures::gait_figures(store, info)?;
            files.extend(save(&cycle, &out.join("fig1"))?);
            files.extend(save(&stance, &out.join("fig3"))?);
        }
        Role::ApexHeight => files.extend(save(&figures::curve_figure(store, info)?, &out.join("fig4"))?),
        _ => {
            let name = figure_names(role)[0];
            files.extend(save(&figures::map_figure(store, info)?, &out.join(name))?);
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

/// One row of a 2-D map: the utility along apex height at a fixed value of the other parameter.
struct Row {
    value: f64,
    x: Vec<f64>,
    u: Vec<Option<f64>>,
}

impl Row {
    fn peak(&self) -> Option<(f64, f64)> {
        peak(&self.x, &self.u)
    }

    /// The band: above 5 %, or (if nothing is) above half the peak.
    fn band(&self) -> (Vec<(f64, f64)>, bool) {
        let above = intervals_above(&self.x, &self.u, SIGNIFICANT);
        if !above.is_empty() {
            return (above, true);
        }
        match self.peak() {
            Some((_, p)) if p > 0.0 => (intervals_above(&self.x, &self.u, p / 2.0), false),
            _ => (Vec::new(), false),
        }
    }

    fn max_outside(&self) -> Option<(f64, f64)> {
        max_outside(&self.x, &self.u, &self.band().0)
    }

    fn width_above(&self, level: f64) -> f64 {
        total_width(&intervals_above(&self.x, &self.u, level))
    }
}

/// Rows of a 2-D sweep along its first axis (apex height), one per value of the second.
fn rows(points: &[PointRecord], info: &SweepInfo) -> Vec<Row> {
    let axes = &info.def.grid.axes;
    let (Some(ax), Some(ay)) = (axes.first(), axes.get(1)) else {
        return Vec::new();
    };
    (0..ay.len())
        .map(|j| {
            let mut u = vec![None; ax.len()];
            for p in points {
                let (i, jj) = (p.index / ay.len(), p.index % ay.len());
                if jj == j && i < ax.len() {
                    u[i] = p.utility_percent;
                }
            }
            Row {
                value: ay.values[j],
                x: ax.values.clone(),
                u,
            }
        })
        .collect()
}

/// Mean range of utility along apex height (per row) and along the other axis (per column).
fn variation(rows: &[Row]) -> (f64, f64) {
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
    let along_h: Vec<f64> = rows
        .iter()
        .filter_map(|r| range(r.u.iter().flatten().copied().collect()))
        .collect();
    let ncols = rows.first().map_or(0, |r| r.x.len());
    let along_other: Vec<f64> = (0..ncols)
        .filter_map(|i| range(rows.iter().filter_map(|r| r.u[i]).collect()))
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

fn intervals_text(iv: &[(f64, f64)]) -> String {
    if iv.is_empty() {
        return "none".into();
    }
    iv.iter()
        .map(|(a, b)| format!("{a:.3}–{b:.3}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn axis_text(a: &Axis) -> String {
    let (lo, hi) = (a.values[0], a.values[a.len() - 1]);
    let step = a
        .finest_step()
        .map(|s| format!(", finest step {}", crate::plot::tick(s)))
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

#[allow(clippy::too_many_arguments)]
fn build_report(
    store: &Store,
    planned: &[Planned],
    infos: &[SweepInfo],
    runs: &[RunSummary],
    figure_problems: &[String],
    quick: bool,
    seconds: f64,
) -> Result<String, ReproduceError> {
    let mut claims = Claims::new();
    let mut sections = Vec::new();
    let mut all_points: Vec<(String, PointRecord)> = Vec::new();
    for ((p, info), run) in planned.iter().zip(infos).zip(runs) {
        let points = store.points(info.id, false)?;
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
            Role::Nominal => nominal_section(store, info, &mut claims)?,
            Role::ApexHeight => apex_section(store, info, &points, &mut claims)?,
            role => map_section(role, info, &points, &mut claims),
        });
        sections.push(section);
        all_points.extend(points.into_iter().map(|pt| (info.def.label.clone(), pt)));
    }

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

    let tool = infos.first().map(|i| i.def.tool.clone()).unwrap_or_default();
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
    if let Some(info) = infos.first() {
        intro.push(paragraph(format!(
            "Solve settings (all sweeps): `{}`.",
            info.def.settings
        )));
    }
    intro.push(paragraph(format!(
        "Each point solves the ASLIP and the AASLIP from cold guesses (the AASLIP also from the ASLIP optimum), \
         then, in rounds, warm-started from the best of every converged neighbour on every axis and from the \
         other model at the same point, keeping the best optimum per model, until a round improves no point by \
         more than {} (relative). Optima whose CoTs differ by more than {} (relative) are counted as distinct \
         local optima. Verdict rules: peak “near 0.95” means within {PEAK_TOLERANCE}; a band is \
         “narrow” if narrower than {NARROW} in apex height; a trend is a Spearman rank correlation of at least \
         ±0.5; the band of a curve is where U > {SIGNIFICANT} % or, if nowhere, where U exceeds half its peak.",
        sweep::IMPROVEMENT,
        crate::store::DISTINCT_OPTIMA,
    )));
    let mut claimed = Section::new("The paper's claims beside the data");
    claimed.push(claims.0);
    if !figure_problems.is_empty() {
        claimed.push(paragraph("Figures that could not be drawn:"));
        claimed.push(Block::List(figure_problems.to_vec()));
    }
    let mut failures = Section::new("Failures and disagreements");
    let mut table = Table::new(["Sweep", "Points", "Failed", "Several optima", "Negative utility"]);
    for (info, run) in infos.iter().zip(runs) {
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
    points: &[PointRecord],
    claims: &mut Claims,
) -> Result<Vec<Block>, ReproduceError> {
    let Some(axis) = info.def.grid.axes.first() else {
        return Ok(Vec::new());
    };
    let mut u = vec![None; axis.len()];
    for p in points {
        if p.index < axis.len() {
            u[p.index] = p.utility_percent;
        }
    }
    let row = Row {
        value: 0.0,
        x: axis.values.clone(),
        u,
    };
    let Some((ph, pu)) = row.peak() else {
        claims.add(
            "4",
            "Utility peaks near h = 0.95.",
            "no converged point".into(),
            "n/a",
        );
        return Ok(vec![paragraph("No point converged.")]);
    };
    let above = intervals_above(&row.x, &row.u, SIGNIFICANT);
    let (band, is_significant) = row.band();
    let outside = row.max_outside();
    claims.add(
        "4",
        "Ankle utility is significant only in a narrow band of apex heights near 0.95 l0.",
        format!("peak U = {} at h = {ph}", pct(pu)),
        yes((ph - 0.95).abs() <= PEAK_TOLERANCE + 1e-9),
    );
    claims.add(
        "4",
        "The band of significant (> 5 %) utility is narrow.",
        if above.is_empty() {
            format!("no point above 5 %; the largest utility is {}", pct(pu))
        } else {
            format!(
                "U > 5 % for h in {} (width {:.3})",
                intervals_text(&above),
                total_width(&above)
            )
        },
        if above.is_empty() {
            "no"
        } else {
            yes(total_width(&above) <= NARROW)
        },
    );
    claims.add(
        "4",
        "Outside that band the ankle utility is negligible.",
        match outside {
            Some((x, v)) => {
                let far = row.x.iter().zip(&row.u).filter(|(h, _)| (**h - ph).abs() > 0.05 + 1e-9);
                let far = far.filter_map(|(_, u)| *u).fold(f64::NEG_INFINITY, f64::max);
                format!(
                    "largest utility outside the band ({}, {}) is {} at h = {x}; farther than 0.05 from the peak: {}",
                    intervals_text(&band),
                    if is_significant { "U > 5 %" } else { "U > half the peak" },
                    pct(v),
                    if far.is_finite() { pct(far) } else { "n/a".into() }
                )
            }
            None => "no converged point outside the band".into(),
        },
        outside.map_or("n/a", |(_, v)| yes(v < 1.0)),
    );
    let mut blocks = Vec::new();
    // Why: at the peak the ankle lets the leg touch down longer.
    let peak_index = axis.values.iter().position(|v| *v == ph);
    if let Some(point) = peak_index.map(|i| store.point(info.id, i)).transpose()?.flatten() {
        if let Some((a, b)) = solutions(&point) {
            if let (Some(ra), Some(rb)) = (touchdown_leg(&a), touchdown_leg(&b)) {
                claims.add(
                    "4 (caption)",
                    "In the band, the ankle allows a more extended leg at touchdown.",
                    format!("at the peak h = {ph}: touchdown leg length {rb:.6} with ankle, {ra:.6} without"),
                    yes(rb > ra + 1e-6),
                );
                blocks.push(paragraph(format!(
                    "At the peak (h = {ph}): CoT {:.6} without ankle, {:.6} with; stride {:.4} vs {:.4}; energy {:.5} vs {:.5}.",
                    a.cot, b.cot, a.distance, b.distance, a.energy, b.energy
                )));
            }
        }
    }
    let mut table = Table::new([
        "h",
        "U (%)",
        "CoT ASLIP",
        "CoT AASLIP",
        "local optima (ASLIP/AASLIP)",
    ]);
    for p in points {
        let h = axis.values.get(p.index).copied().unwrap_or(f64::NAN);
        table.row([
            h.to_string(),
            p.utility_percent.map_or("–".into(), |u| format!("{u:.4}")),
            num(p.aslip.cot),
            num(p.aaslip.cot),
            format!("{}/{}", p.aslip.optima.len(), p.aaslip.optima.len()),
        ]);
    }
    blocks.push(table.into());
    Ok(blocks)
}

fn map_section(role: Role, info: &SweepInfo, points: &[PointRecord], claims: &mut Claims) -> Vec<Block> {
    let rows = rows(points, info);
    let Some(other) = info.def.grid.axes.get(1).map(|a| a.name) else {
        return Vec::new();
    };
    let fig = figure_names(role)[0].trim_start_matches("fig");
    let mut table = Table::new([
        other.flag(),
        "peak U",
        "at h",
        "width U > 1 %",
        "width U > 5 %",
        "largest U outside band",
    ]);
    for row in &rows {
        let pk = row.peak();
        table.row([
            row.value.to_string(),
            opt_pct(pk.map(|p| p.1)),
            pk.map_or("–".into(), |p| p.0.to_string()),
            format!("{:.3}", row.width_above(1.0)),
            format!("{:.3}", row.width_above(SIGNIFICANT)),
            opt_pct(row.max_outside().map(|p| p.1)),
        ]);
    }
    let blocks = vec![table.into()];
    let with_peak: Vec<(&Row, (f64, f64))> = rows.iter().filter_map(|r| r.peak().map(|p| (r, p))).collect();
    if with_peak.is_empty() {
        claims.add(
            fig,
            "Utility maps over apex height and a second parameter.",
            "no converged point".into(),
            "n/a",
        );
        return blocks;
    }
    let values: Vec<f64> = with_peak.iter().map(|(r, _)| r.value).collect();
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
    claims.add(
        fig,
        "High utility lies in a narrow band around h = 0.95 for every value of the second parameter.",
        format!(
            "the peak lies at h = {lo_h}–{hi_h}; within 0.05 of 0.95 for {near} of {} rows",
            with_peak.len()
        ),
        yes(near == with_peak.len()),
    );
    let outside = rows
        .iter()
        .filter_map(|r| r.max_outside())
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let outside_claim = match role {
        Role::Alpha => "There is some utility outside that band, but less than 3 %.",
        _ => "No significant utility outside the transition band.",
    };
    claims.add(
        fig,
        outside_claim,
        if outside.is_finite() {
            format!("largest utility outside the band: {}", pct(outside))
        } else {
            "n/a".into()
        },
        if outside.is_finite() {
            yes(outside < OUTSIDE_BOUND)
        } else {
            "n/a"
        },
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
            with_peak.iter().map(|(r, _)| r.width_above(1.0)).collect(),
            "the width of U > 1 %",
        ),
    };
    let (trend, rho) = Trend::of(&values, &series);
    claims.add(
        fig,
        paper,
        format!(
            "{what} {} with {} (rank correlation {}); from {:.3} at {} = {} to {:.3} at {}",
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
    let (along_h, along_other) = variation(&rows);
    claims.add(
        fig,
        "Apex height is the dominant parameter for ankle utility.",
        format!(
            "mean range of U along apex height {along_h:.2} % vs along {} {along_other:.2} %",
            other.flag()
        ),
        yes(along_h > along_other),
    );
    blocks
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

    #[test]
    fn rows_and_variation_of_a_map() {
        // U depends on h only: variation along h dominates.
        let h = [0.9, 0.95, 1.0];
        let a = [0.0, 0.5, 1.0];
        let mut rows_v = Vec::new();
        for (j, av) in a.iter().enumerate() {
            rows_v.push(Row {
                value: *av,
                x: h.to_vec(),
                u: h.iter()
                    .map(|hv| Some(if *hv == 0.95 { 6.0 + j as f64 * 0.1 } else { 0.0 }))
                    .collect(),
            });
        }
        let (along_h, along_other) = variation(&rows_v);
        assert!(along_h > 5.0 && along_other < 0.5, "{along_h} {along_other}");
        let (band, significant) = rows_v[0].band();
        assert!(significant);
        assert_eq!(band.len(), 1);
        assert_eq!(rows_v[0].max_outside().map(|p| p.1), Some(0.0));
    }
}
