//! `aaslip migrate`: brings a results store written by an older version of the tool to this
//! version's layout (what any writing command does on opening it), so that the reading commands
//! (`export`, `sweeps`, `plot`), which never write, can read it.

use clap::Args;
use std::path::PathBuf;
use study::store::{Store, SCHEMA_VERSION};

use crate::error::{CliError, EXIT_OK};
use crate::output::print;

/// `aaslip migrate`.
#[derive(Debug, Args)]
pub struct MigrateArgs {
    /// Results file to upgrade in place (it must exist).
    #[arg(long, value_name = "FILE")]
    pub db: PathBuf,
}

/// `aaslip migrate`.
pub fn migrate(a: MigrateArgs) -> Result<u8, CliError> {
    if !a.db.exists() {
        return Err(CliError::io(format!("{}: no such results file", a.db.display())));
    }
    Store::open(&a.db).map_err(|e| CliError::io(format!("{}: {e}", a.db.display())))?;
    print(&format!("{}: schema version {SCHEMA_VERSION}\n", a.db.display()))?;
    Ok(EXIT_OK)
}
