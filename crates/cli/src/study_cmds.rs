//! The study subcommands: `sweep`, `export`, `plot`, `reproduce`.

use clap::Args;
use std::path::PathBuf;
use study::grid::{Axis, Grid};
use study::store::Store;
use study::sweep::SweepSpec;

use crate::error::{CliError, EXIT_OK};
use crate::gait_args::GaitArgs;

/// Parses `NAME=START:STOP:STEP[,…]` for clap (a bad spec is a usage error, exit 2).
fn parse_axis(text: &str) -> Result<Axis, String> {
    text.parse::<Axis>().map_err(|e| e.to_string())
}

/// `aaslip sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A varied parameter: NAME=START:STOP:STEP (STOP included), or several comma-separated
    /// ranges and values to refine part of the axis. Give once or twice.
    #[arg(long = "vary", value_name = "NAME=START:STOP:STEP", value_parser = parse_axis, required = true)]
    pub vary: Vec<Axis>,
    /// Results file (SQLite); rerunning the same sweep resumes it.
    #[arg(long, value_name = "FILE", default_value = "sweep.sqlite")]
    pub db: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// A name for the sweep (part of its identity in the store).
    #[arg(long, default_value = "sweep")]
    pub label: String,
    /// Keep the last round's warm-start seeds in the store when the sweep is complete (by default
    /// they are dropped).
    #[arg(long)]
    pub keep_seeds: bool,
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
    /// Only this sweep (default: every sweep in the file).
    #[arg(long, value_name = "ID")]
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
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
}

fn default_jobs(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

fn fail(message: impl std::fmt::Display) -> CliError {
    CliError::failed(message.to_string())
}

fn usage(message: impl std::fmt::Display) -> CliError {
    CliError::bad_input(message.to_string())
}

/// `aaslip sweep`.
pub fn sweep(a: SweepArgs) -> Result<u8, CliError> {
    let grid = Grid::new(a.vary).map_err(usage)?;
    let mut spec = SweepSpec::new(a.label, grid);
    spec.params = a.gait.params();
    spec.targets = a.gait.targets();
    spec.transcription = a.gait.transcription();
    spec.validate().map_err(usage)?;
    let mut store = Store::open(&a.db).map_err(|e| fail(format!("{}: {e}", a.db.display())))?;
    let progress = study::progress::auto();
    let options = study::sweep::RunOptions {
        keep_seeds: a.keep_seeds,
        ..Default::default()
    };
    match study::sweep::run_with(
        &mut store,
        &spec,
        default_jobs(a.jobs),
        progress.as_ref(),
        &options,
    ) {
        Ok(s) => {
            println!(
                "sweep {} in {}: {} points ({} computed now, {} reused), {} failed, {} with several local optima, \
                 {} rounds{}, {:.1} s",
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
            );
            Ok(EXIT_OK)
        }
        Err(e) => Err(fail(e)),
    }
}

fn open_existing(db: &std::path::Path) -> Result<Store, CliError> {
    if !db.exists() {
        return Err(fail(format!("{}: no such results file", db.display())));
    }
    Store::open(db).map_err(|e| fail(format!("{}: {e}", db.display())))
}

/// `aaslip export`.
pub fn export(a: ExportArgs) -> Result<u8, CliError> {
    let store = open_existing(&a.db)?;
    let columns = study::export::Columns { times: a.times };
    let result = if a.csv.as_os_str() == "-" {
        study::export::write_csv(&store, a.sweep, columns, &mut std::io::stdout().lock())
    } else {
        match std::fs::File::create(&a.csv) {
            Ok(f) => study::export::write_csv(&store, a.sweep, columns, &mut std::io::BufWriter::new(f)),
            Err(e) => return Err(fail(format!("{}: {e}", a.csv.display()))),
        }
    };
    match result {
        Ok(rows) => {
            if a.csv.as_os_str() != "-" {
                eprintln!("wrote {rows} rows to {}", a.csv.display());
            }
            Ok(EXIT_OK)
        }
        // A closed pipe (`| head`) is the reader's choice, not a failure.
        Err(study::export::ExportError::Io(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(EXIT_OK),
        Err(e) => Err(fail(e)),
    }
}

/// `aaslip plot`.
pub fn plot(a: PlotArgs) -> Result<u8, CliError> {
    let store = open_existing(&a.db)?;
    match study::figures::all_figures(&store, &a.out) {
        Ok((files, skipped)) => {
            for s in &skipped {
                eprintln!("skipped: {s}");
            }
            for f in &files {
                println!("{}", f.display());
            }
            Ok(EXIT_OK)
        }
        Err(e) => Err(fail(e)),
    }
}

/// `aaslip reproduce`.
pub fn reproduce(a: ReproduceArgs) -> Result<u8, CliError> {
    let progress = study::progress::auto();
    match study::reproduce::reproduce(&a.out, a.quick, default_jobs(a.jobs), progress.as_ref()) {
        Ok(o) => {
            println!("report: {}", o.report.display());
            println!("figures: {}", o.figures.len());
            Ok(EXIT_OK)
        }
        Err(e) => Err(fail(e)),
    }
}
