//! The study subcommands: `sweep`, `export`, `plot`, `refine`, `reproduce`.

use clap::Args;
use std::path::{Path, PathBuf};
use study::atomic::{self, AtomicFile};
use study::export::ExportError;
use study::figures::FigureError;
use study::grid::{Axis, Grid};
use study::store::{Store, StoreError};
use study::sweep::{SweepError, SweepSpec};

use crate::error::{CliError, EXIT_OK};
use crate::gait_args::{gait_error, jobs_count, GaitArgs, MAX_JOBS};
use crate::output::{eprint_line, num, print, stdout_result};

/// Parses `NAME=START:STOP:STEP[,…]` for clap (a bad spec is a usage error, exit 2).
fn parse_axis(text: &str) -> Result<Axis, String> {
    text.parse::<Axis>().map_err(|e| e.to_string())
}

/// A sweep id: an integer (a too-large one says so).
fn sweep_id(text: &str) -> Result<i64, String> {
    use std::num::IntErrorKind;
    text.trim().parse::<i64>().map_err(|e| match e.kind() {
        IntErrorKind::PosOverflow | IntErrorKind::NegOverflow => "too large, allowed: a sweep id".to_string(),
        _ => "not an integer, allowed: a sweep id".to_string(),
    })
}

/// `aaslip sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A varied parameter: NAME=START:STOP:STEP (STOP included), or several comma-separated
    /// ranges and values to refine part of the axis. Give one to five.
    #[arg(long = "vary", value_name = "NAME=START:STOP:STEP", value_parser = parse_axis, required = true)]
    pub vary: Vec<Axis>,
    /// Results file (SQLite); rerunning the same sweep resumes it.
    #[arg(long, value_name = "FILE", default_value = "sweep.sqlite")]
    pub db: PathBuf,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_name = "J", value_parser = jobs_count, allow_hyphen_values = true)]
    pub jobs: Option<usize>,
    /// A name for the sweep (part of its identity in the store).
    #[arg(long, default_value = "sweep", allow_hyphen_values = true)]
    pub label: String,
    /// Keep the last round's warm-start seeds in the store when the sweep is complete (by default
    /// they are dropped).
    #[arg(long)]
    pub keep_seeds: bool,
    /// Compute only shard K of N (K from 0) of one round (--round) into its own file under
    /// --dir, reading the previous round's merged results there (see `aaslip merge`).
    #[arg(long, value_name = "K/N", value_parser = crate::cluster::parse_shard, requires_all = ["round", "dir"])]
    pub shard: Option<study::shard::ShardId>,
    /// The round a shard computes (0 first; with --shard).
    #[arg(long, value_name = "R", requires = "shard")]
    pub round: Option<u32>,
    /// A sharded sweep's directory (with --shard; replaces --db): DIR/round-R/shard-K-of-N.sqlite
    /// and the merged DIR/results.sqlite.
    #[arg(long, value_name = "DIR", requires = "shard", conflicts_with = "db")]
    pub dir: Option<PathBuf>,
    /// The fixed settings; a varied parameter's flag is overridden by the grid.
    #[command(flatten)]
    pub gait: GaitArgs,
}

/// `aaslip export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Results file.
    #[arg(long, value_name = "FILE")]
    pub db: PathBuf,
    /// Output CSV file (`-` for standard output).
    #[arg(long, value_name = "OUT")]
    pub csv: PathBuf,
    /// Only this sweep (default: every sweep in the file; `aaslip sweeps` lists them).
    #[arg(long, value_name = "ID", value_parser = sweep_id, allow_hyphen_values = true)]
    pub sweep: Option<i64>,
    /// Also write solve times (which differ from run to run).
    #[arg(long)]
    pub times: bool,
}

/// `aaslip plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Results file.
    #[arg(long, value_name = "FILE")]
    pub db: PathBuf,
    /// Directory for the figures.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Draw the 1-D or 2-D slice of each sweep with this parameter fixed at one of its grid
    /// values (repeatable: `--at alpha=0.5 --at damping=0.4`).
    #[arg(long, value_name = "NAME=VALUE")]
    pub at: Vec<study::grid::At>,
}

/// `aaslip sweeps`.
#[derive(Debug, Args)]
pub struct SweepsArgs {
    /// Results file.
    #[arg(long, value_name = "FILE")]
    pub db: PathBuf,
}

/// `aaslip reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory (figures, REPORT.md, results.sqlite; reused on a second run).
    #[arg(long, value_name = "DIR", default_value = "reproduction")]
    pub out: PathBuf,
    /// Coarse grids for a quick check (CI).
    #[arg(long)]
    pub quick: bool,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_name = "J", value_parser = jobs_count, allow_hyphen_values = true)]
    pub jobs: Option<usize>,
}

pub(crate) fn default_jobs(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, MAX_JOBS)
}

fn usage(message: impl std::fmt::Display) -> CliError {
    CliError::bad_input(message.to_string())
}

/// A store error of the file `db`: a sweep that is not there is bad input (exit 2), anything
/// else a store error (exit 3).
pub(crate) fn store_error(db: &Path, e: StoreError) -> CliError {
    match e {
        StoreError::NoSuchSweep(id) => no_such_sweep(db, id),
        other => {
            let text = other.to_string();
            // Only a sweep (or reproduce) writes to a store: say why it needs to.
            let hint = if text.contains("readonly") || text.contains("read-only") {
                " (this command writes its results into the store, so it needs write access to the file and its folder)"
            } else {
                ""
            };
            CliError::io(format!("{}: {text}{hint}", db.display()))
        }
    }
}

fn no_such_sweep(db: &Path, id: i64) -> CliError {
    usage(format!(
        "invalid value '{id}' for '--sweep': {} has no sweep {id} (`aaslip sweeps --db {}` lists them)",
        db.display(),
        db.display()
    ))
}

/// The exit code and message of a failed sweep.
pub(crate) fn sweep_error(db: &Path, e: SweepError) -> CliError {
    match e {
        SweepError::Store(e) => store_error(db, e),
        // The fixed flags are checked by their parsers, so a bad value here comes from the grid.
        SweepError::Gait { at, source } if at != "the transcription" => {
            usage(format!("invalid value for '--vary' at {at}: {source}"))
        }
        SweepError::Gait { source, .. } => gait_error(source),
        SweepError::Threads { .. } | SweepError::Json(_) | SweepError::Poisoned(_) => {
            CliError::io(e.to_string())
        }
        SweepError::Interrupted | SweepError::Cancelled => CliError::failed(e.to_string()),
    }
}

/// The sweep that `aaslip sweep`'s flags define, checked.
pub fn sweep_spec(a: &SweepArgs) -> Result<SweepSpec, CliError> {
    let grid = Grid::new(a.vary.clone()).map_err(|e| usage(format!("invalid value for '--vary': {e}")))?;
    let mut spec = SweepSpec::new(a.label.clone(), grid);
    spec.params = a.gait.params();
    spec.targets = a.gait.targets();
    spec.transcription = a.gait.transcription();
    spec.validate().map_err(|e| sweep_error(&a.db, e))?;
    Ok(spec)
}

/// `aaslip sweep`.
pub fn sweep(a: SweepArgs) -> Result<u8, CliError> {
    let spec = sweep_spec(&a)?;
    if a.shard.is_some() && a.keep_seeds {
        // A shard keeps its round's states in its own file anyway; which states the results
        // keep is the merge's choice.
        return Err(usage(
            "invalid value for '--keep-seeds': a shard ignores it; pass --keep-seeds to `aaslip merge` \
             (or `aaslip slurm submit`), which keeps the last round's seeds in the results",
        ));
    }
    if let (Some(shard), Some(round), Some(dir)) = (a.shard, a.round, a.dir.as_deref()) {
        return crate::cluster::run_shard(&spec, shard, round, dir, default_jobs(a.jobs));
    }
    let mut store = Store::open(&a.db).map_err(|e| store_error(&a.db, e))?;
    let progress = study::progress::auto();
    let options = study::sweep::RunOptions {
        keep_seeds: a.keep_seeds,
        ..Default::default()
    };
    let s = study::sweep::run_with(
        &mut store,
        &spec,
        default_jobs(a.jobs),
        progress.as_ref(),
        &options,
    )
    .map_err(|e| sweep_error(&a.db, e))?;
    print(&format!(
        "sweep {} in {}: {} points ({} computed now, {} reused), {} failed, {} with several local optima, \
         {} rounds{}, {:.1} s\n",
        s.sweep_id,
        a.db.display(),
        s.total,
        s.computed,
        s.already_done,
        s.failed,
        s.several_optima,
        s.rounds,
        if s.round_cap_hit {
            " (stopped at the round cap, still improving)"
        } else {
            ""
        },
        s.seconds
    ))?;
    Ok(EXIT_OK)
}

/// Opens an existing store for reading only (it is never written, whatever it holds).
fn open_existing(db: &Path) -> Result<Store, CliError> {
    if !db.exists() {
        return Err(CliError::io(format!("{}: no such results file", db.display())));
    }
    Store::open_read_only(db).map_err(|e| store_error(db, e))
}

/// `aaslip export`.
pub fn export(a: ExportArgs) -> Result<u8, CliError> {
    let inputs = atomic::store_files(&a.db);
    let to_stdout = a.csv.as_os_str() == "-";
    // Standard output redirected into the store (`>> r.sqlite`) would corrupt it too.
    let out_path = if to_stdout {
        PathBuf::from("/dev/stdout")
    } else {
        a.csv.clone()
    };
    if atomic::check_not_input(&out_path, &inputs).is_err() {
        let what = if to_stdout { "standard output is" } else { "it is" };
        return Err(usage(format!(
            "invalid value '{}' for '--csv': {what} the results file given to --db (choose another output file)",
            a.csv.display()
        )));
    }
    let store = open_existing(&a.db)?;
    let columns = study::export::Columns { times: a.times };
    let export_error = |e: ExportError| match e {
        ExportError::NoSuchSweep(id) => no_such_sweep(&a.db, id),
        ExportError::Store(e) => store_error(&a.db, e),
        ExportError::Io(e) => CliError::io(format!("writing {}: {e}", a.csv.display())),
    };
    // Rows that are not final results are said so on stderr too (the file's first lines say
    // it as comments).
    for s in store.sweeps().map_err(|e| store_error(&a.db, e))? {
        if a.sweep.is_none_or(|id| id == s.id) {
            if let Some(note) = study::export::unfinished(&store, &s).map_err(|e| store_error(&a.db, e))? {
                eprint_line(&format!("note: {note}"));
            }
        }
    }
    if to_stdout {
        let mut out = std::io::stdout().lock();
        return match study::export::write_csv(&store, a.sweep, columns, &mut out) {
            Ok(_) => Ok(EXIT_OK),
            Err(ExportError::Io(e)) => {
                stdout_result(Err(e))?;
                Ok(EXIT_OK)
            }
            Err(e) => Err(export_error(e)),
        };
    }
    let mut file = AtomicFile::create(&a.csv, &inputs)
        .map_err(|e| CliError::io(format!("cannot write '{}' (--csv): {e}", a.csv.display())))?;
    let rows = study::export::write_csv(&store, a.sweep, columns, &mut file).map_err(export_error)?;
    file.commit()
        .map_err(|e| CliError::io(format!("cannot write '{}' (--csv): {e}", a.csv.display())))?;
    eprint_line(&format!("wrote {rows} rows to {}", a.csv.display()));
    Ok(EXIT_OK)
}

/// `aaslip sweeps`: one line per sweep in the store.
pub fn sweeps(a: SweepsArgs) -> Result<u8, CliError> {
    let store = open_existing(&a.db)?;
    let list = store.sweeps().map_err(|e| store_error(&a.db, e))?;
    let mut text = String::from("id\tpoints\tlabel\tvaried\n");
    for s in &list {
        let varied = if s.def.grid.axes.is_empty() {
            "nothing (one gait)".to_string()
        } else {
            s.def
                .grid
                .axes
                .iter()
                .map(|ax| match (ax.values.first(), ax.values.last()) {
                    (Some(lo), Some(hi)) => {
                        format!("{} {}..{} ({} values)", ax.name, num(*lo), num(*hi), ax.len())
                    }
                    _ => format!("{} (no values)", ax.name),
                })
                .collect::<Vec<_>>()
                .join(" x ")
        };
        let label: String = s
            .def
            .label
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        text.push_str(&format!(
            "{}\t{}/{}\t{}\t{}\n",
            s.id,
            s.finished,
            s.def.grid.len(),
            label,
            varied
        ));
    }
    print(&text)?;
    if list.is_empty() {
        eprint_line(&format!("{}: no sweeps", a.db.display()));
    }
    Ok(EXIT_OK)
}

/// `aaslip plot`.
pub fn plot(a: PlotArgs) -> Result<u8, CliError> {
    let store = open_existing(&a.db)?;
    let inputs = atomic::store_files(&a.db);
    let done = study::figures::all_figures_at(&store, &a.out, &inputs, &a.at).map_err(|e| match e {
        FigureError::Store(e) => store_error(&a.db, e),
        FigureError::Slice(e) => usage(format!("invalid value for '--at': {e}")),
        other => CliError::io(other.to_string()),
    })?;
    for s in &done.skipped {
        eprint_line(&format!("skipped: {s}"));
    }
    for f in &done.failed {
        eprint_line(&format!("error: {f}"));
    }
    let listing: String = done
        .written
        .iter()
        .map(|f| format!("{}\n", f.display()))
        .collect();
    print(&listing)?;
    if !done.failed.is_empty() {
        return Err(CliError::io(format!(
            "the figures of {} of {} sweeps could not be written (the others were)",
            done.failed.len(),
            done.sweeps
        )));
    }
    if done.written.is_empty() {
        return Err(CliError::failed(if done.sweeps == 0 {
            format!("nothing to plot: {} has no sweeps", a.db.display())
        } else {
            format!(
                "nothing to plot: no sweep in {} has a converged point yet",
                a.db.display()
            )
        }));
    }
    Ok(EXIT_OK)
}

/// `aaslip reproduce`.
pub fn reproduce(a: ReproduceArgs) -> Result<u8, CliError> {
    use study::reproduce::ReproduceError;
    let progress = study::progress::auto();
    let db = a.out.join(study::reproduce::STORE_FILE);
    match study::reproduce::reproduce(&a.out, a.quick, default_jobs(a.jobs), progress.as_ref()) {
        Ok(o) => {
            print(&format!(
                "report: {}\nfigures: {}\n",
                o.report.display(),
                o.figures.len()
            ))?;
            Ok(EXIT_OK)
        }
        Err(ReproduceError::Sweep(e)) => Err(sweep_error(&db, e)),
        Err(ReproduceError::Store(e)) => Err(store_error(&db, e)),
        Err(e) => Err(CliError::io(e.to_string())),
    }
}

/// `aaslip refine`.
#[derive(Debug, Args)]
pub struct RefineArgs {
    /// Results file holding the sweep(s); the refined points and lines are stored in it.
    #[arg(long, value_name = "FILE")]
    pub db: PathBuf,
    /// Only this sweep (default: every sweep in the file that varies apex height).
    #[arg(long, value_name = "ID", value_parser = sweep_id, allow_hyphen_values = true)]
    pub sweep: Option<i64>,
    /// Lines refined at once, 1 to 1024 (default: all cores); the result does not depend on it.
    #[arg(long, value_name = "J", value_parser = jobs_count, allow_hyphen_values = true)]
    pub jobs: Option<usize>,
    /// Print the refined lines as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Refine only the lines of the slice with this parameter fixed at one of its grid values
    /// (repeatable); a sweep of more than two axes needs all but one other axis fixed.
    #[arg(long, value_name = "NAME=VALUE")]
    pub at: Vec<study::grid::At>,
}

/// The exit code and message of a failed refinement.
fn refine_error(db: &Path, e: study::refine::RefineError) -> CliError {
    use study::refine::RefineError;
    match e {
        RefineError::Store(e) => store_error(db, e),
        RefineError::NoApexHeight(id) => usage(format!(
            "invalid value '{id}' for '--sweep': sweep {id} does not vary apex height, so it has no line to refine"
        )),
        RefineError::Gait { source, .. } => gait_error(source),
        e @ RefineError::Unfinished { .. } => usage(format!("invalid value for '--sweep': {}: {e}", db.display())),
        RefineError::Slice(e) => usage(format!("invalid value for '--at': {e}")),
        other => CliError::io(format!("{}: {other}", db.display())),
    }
}

/// `aaslip refine`.
pub fn refine(a: RefineArgs) -> Result<u8, CliError> {
    if !a.db.exists() {
        return Err(CliError::io(format!("{}: no such results file", a.db.display())));
    }
    // Refined points are stored beside the grid, so this command writes to the store.
    let mut store = Store::open(&a.db).map_err(|e| store_error(&a.db, e))?;
    let ids: Vec<i64> = match a.sweep {
        Some(id) => {
            store.sweep(id).map_err(|e| store_error(&a.db, e))?;
            vec![id]
        }
        None => store
            .sweeps()
            .map_err(|e| store_error(&a.db, e))?
            .into_iter()
            .filter(|s| s.def.grid.varies(study::grid::ParamName::ApexHeight))
            .map(|s| s.id)
            .collect(),
    };
    if ids.is_empty() {
        return Err(CliError::failed(format!(
            "{}: no sweep varies apex height: nothing to refine",
            a.db.display()
        )));
    }
    let progress = study::progress::auto();
    let mut lines = Vec::new();
    for id in ids {
        let found = study::refine::refine_at(&mut store, id, &a.at, default_jobs(a.jobs), progress.as_ref())
            .map_err(|e| refine_error(&a.db, e))?;
        lines.extend(found);
    }
    let text = if a.json {
        serde_json::to_string_pretty(&lines).map_err(|e| CliError::io(e.to_string()))? + "\n"
    } else {
        study::refine::format_lines(&lines)
    };
    print(&text)?;
    Ok(EXIT_OK)
}
