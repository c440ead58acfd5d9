//! `aaslip`: minimum cost-of-transport gaits of the ankle-actuated SLIP and the ankle utility.
//!
//! Exit codes ([`error::EXIT_CODES_HELP`]): 0 success, 1 the solver did not converge (output
//! still written, with its status) or `plot` found nothing to draw, 2 invalid input (one line on
//! stderr naming the flag and the allowed range), 3 a store, file or resource error.

mod cluster;
mod error;
mod explore;
mod gait_args;
mod migrate_cmd;
mod output;
mod solve_cmds;
mod study_cmds;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{clap_one_line, CliError, EXIT_BAD_INPUT, EXIT_CODES_HELP, EXIT_OK};
use crate::output::eprint_line;

/// Minimum cost-of-transport periodic gaits of the actuated spring-loaded inverted pendulum with
/// and without an actuated ankle (AASLIP / ASLIP), and how much the ankle helps.
#[derive(Debug, Parser)]
#[command(name = "aaslip", version, about, after_help = EXIT_CODES_HELP, color = clap::ColorChoice::Never)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands. Each variant's arguments live in the module that runs it.
#[derive(Debug, Subcommand)]
enum Command {
    /// Solve one gait: the minimum cost-of-transport stance for the targets
    Solve(solve_cmds::SolveArgs),
    /// Solve the ASLIP and the AASLIP for the same gait and report the ankle utility
    Utility(solve_cmds::UtilityArgs),
    /// Compute the ankle utility over a grid of one to five parameters into a resumable store
    /// (or one round of one shard of it, --shard).
    Sweep(Box<study_cmds::SweepArgs>),
    /// Merge the shards of a round into DIR/results.sqlite and say whether another round is needed.
    Merge(cluster::MergeArgs),
    /// Run a sharded sweep on a Slurm cluster: submit it, follow it.
    #[command(subcommand)]
    Slurm(cluster::SlurmCommand),
    /// Write a store's finished points as CSV, one row per grid point.
    Export(study_cmds::ExportArgs),
    /// Draw the figures of every sweep in a store (PNG and SVG).
    Plot(study_cmds::PlotArgs),
    /// Locate the peak of the utility, its 1 % and 5 % crossings, its jumps and the family
    /// changes along apex height in a stored sweep, to 1e-4.
    Refine(study_cmds::RefineArgs),
    /// List the sweeps in a store: id, points done/total, label, varied parameters.
    Sweeps(study_cmds::SweepsArgs),
    /// Recompute every sweep and figure of the paper and write REPORT.md beside them.
    Reproduce(study_cmds::ReproduceArgs),
    /// Serve a local page where both models re-solve and animate while a slider moves.
    Explore(explore::ExploreArgs),
    /// Upgrade a store written by an older version to this version's layout.
    Migrate(migrate_cmd::MigrateArgs),
}

fn run(command: Command) -> Result<u8, CliError> {
    match command {
        Command::Solve(a) => solve_cmds::run_solve(&a),
        Command::Utility(a) => solve_cmds::run_utility(&a),
        Command::Sweep(a) => study_cmds::sweep(*a),
        Command::Export(a) => study_cmds::export(a),
        Command::Merge(a) => cluster::merge(a),
        Command::Slurm(c) => cluster::slurm(c),
        Command::Plot(a) => study_cmds::plot(a),
        Command::Refine(a) => study_cmds::refine(a),
        Command::Sweeps(a) => study_cmds::sweeps(a),
        Command::Reproduce(a) => study_cmds::reproduce(a),
        Command::Explore(a) => explore::run_explore(&a),
        Command::Migrate(a) => migrate_cmd::migrate(a),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    let _ = e.print();
                    ExitCode::from(EXIT_OK)
                }
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    let _ = e.print();
                    ExitCode::from(EXIT_BAD_INPUT)
                }
                _ => {
                    eprint_line(&format!("error: {}", clap_one_line(&e)));
                    ExitCode::from(EXIT_BAD_INPUT)
                }
            };
        }
    };
    match run(cli.command) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprint_line(&e.to_string());
            ExitCode::from(e.code)
        }
    }
}
