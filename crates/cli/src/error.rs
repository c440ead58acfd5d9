//! How commands fail: a message for one stderr line and an exit code.

use std::fmt;

/// Exit code of a successful run.
pub const EXIT_OK: u8 = 0;
/// Exit code when the work failed: the solver did not converge (the output is still written,
/// with its status), or a study command could not use its store or file, or a sweep failed.
pub const EXIT_FAILED: u8 = 1;
/// Exit code of invalid input (a bad flag value, an unwritable output file).
pub const EXIT_BAD_INPUT: u8 = 2;

/// A failed command: printed as `error: <message>` on stderr.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CliError {
    /// Process exit code.
    pub code: u8,
    /// What went wrong: one line for bad input, a study command's failure as it was given.
    pub message: String,
}

impl CliError {
    /// Bad input (exit code 2).
    pub fn bad_input(message: impl Into<String>) -> Self {
        Self {
            code: EXIT_BAD_INPUT,
            message: one_line(&message.into()),
        }
    }

    /// A study command that failed (exit code 1), its message as given.
    pub fn failed(message: impl Into<String>) -> Self {
        Self {
            code: EXIT_FAILED,
            message: message.into(),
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
