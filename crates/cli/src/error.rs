//! How commands fail: a message for one stderr line and an exit code.

use std::fmt;

/// Exit code of a successful run.
pub const EXIT_OK: u8 = 0;
/// Exit code when the work did not give its result: the solver did not converge (the output
/// is still written, with its status), or `plot` found nothing to draw.
pub const EXIT_FAILED: u8 = 1;
/// Exit code of invalid input: a bad flag value, an output that would replace an input.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a store, file or resource error: I/O (a file that cannot be read or written,
/// a full disk), SQLite, a store of another schema version, worker threads that cannot start.
pub const EXIT_IO: u8 = 3;

/// The exit-code table, for `--help` and the README.
pub const EXIT_CODES_HELP: &str = "Exit codes:
  0  success (also when standard output is closed early, as by `| head`)
  1  the solver did not converge (the output is still written, with its status), or `plot`
     found nothing to draw
  2  invalid input: a bad flag value (one line on stderr naming the flag), an output file
     that would replace an input
  3  a store, file or resource error: a file that cannot be read or written, a full disk,
     SQLite, a store of another schema version, worker threads that cannot start";

/// A failed command: printed as `error: <message>` on stderr.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CliError {
    /// Process exit code.
    pub code: u8,
    /// What went wrong, on one line.
    pub message: String,
}

impl CliError {
    /// Bad input (exit code 2).
    pub fn bad_input(message: impl Into<String>) -> Self {
        Self::with_code(EXIT_BAD_INPUT, message)
    }

    /// Work that did not give its result (exit code 1).
    pub fn failed(message: impl Into<String>) -> Self {
        Self::with_code(EXIT_FAILED, message)
    }

    /// A store, file or resource error (exit code 3).
    pub fn io(message: impl Into<String>) -> Self {
        Self::with_code(EXIT_IO, message)
    }

    fn with_code(code: u8, message: impl Into<String>) -> Self {
        Self {
            code,
            message: one_line(&message.into()),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "error: {}", self.message)
    }
}

/// Collapse a message onto one line.
pub fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// One line for a command-line parsing error: clap's first line (without the `error:` prefix),
/// plus the accepted values where clap lists them.
pub fn clap_one_line(err: &clap::Error) -> String {
    use clap::error::{ContextKind, ContextValue};
    let rendered = err.to_string();
    let first = rendered.lines().next().unwrap_or("invalid arguments").trim();
    let mut line = first.strip_prefix("error:").unwrap_or(first).trim().to_string();
    if let Some(ContextValue::Strings(valid)) = err.get(ContextKind::ValidValue) {
        if !valid.is_empty() && !line.contains("possible values") {
            line.push_str(&format!(" (possible values: {})", valid.join(", ")));
        }
    }
    one_line(&line)
}
