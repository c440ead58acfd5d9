//! `aaslip`: minimum cost-of-transport gaits of the ankle-actuated SLIP.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod study_cmds;

#[derive(Debug, Parser)]
#[command(name = "aaslip", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    #[command(flatten)]
    Study(study_cmds::StudyCommand),
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Study(c) => study_cmds::run(c),
    }
}
