//! `aaslip`: minimum cost-of-transport gaits of the ankle-actuated SLIP and the ankle utility.
//!
//! Exit codes: 0 success, 1 the solver did not converge (output still written, with its
//! status), 2 invalid input (one line on stderr naming the flag and the allowed range).

mod error;
mod gait_args;
mod solve_cmds;
mod study_cmds;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{clap_one_line, CliError, EXIT_BAD_INPUT, EXIT_OK};

/// Minimum cost-of-transport periodic gaits of the actuated spring-loaded inverted pendulum with
/// and without an actuated ankle (AASLIP / ASLIP), and how much the ankle helps.
#[derive(Debug, Parser)]
#[command(name = "aaslip", version, about, color = clap::ColorChoice::Never)]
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
    /// Sweeps, export, figures and the paper's reproduction.
    #[command(flatten)]
    Study(study_cmds::StudyCommand),
}

fn run(cli: &Cli) -> Result<u8, CliError> {
    match &cli.command {
        Command::Solve(a) => solve_cmds::run_solve(a),
        Command::Utility(a) => solve_cmds::run_utility(a),
        Command::Study(_) => Ok(EXIT_OK),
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
                    eprintln!("error: {}", clap_one_line(&e));
                    ExitCode::from(EXIT_BAD_INPUT)
                }
            };
        }
    };
    if let Command::Study(c) = cli.command {
        return study_cmds::run(c);
    }
    match run(&cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(e.code)
        }
    }
}
