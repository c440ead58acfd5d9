//! Standard output and error without panics: a closed pipe ends output quietly, any other
//! write error (a full disk) is an I/O error (exit code 3).

use std::io::{ErrorKind, Write};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::CliError;

/// Set once standard output is found closed (`EPIPE`): later output is dropped.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `text` to standard output and flushes it. A closed pipe is not an error (the reader
/// chose to stop, as with `| head`): the output ends there and the command keeps its exit code.
pub fn print(text: &str) -> Result<(), CliError> {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    let result = out.write_all(text.as_bytes()).and_then(|_| out.flush());
    stdout_result(result)
}

/// The outcome of a write to standard output: `Ok` for success or a closed pipe.
pub fn stdout_result(result: std::io::Result<()>) -> Result<(), CliError> {
    match result {
        Ok(()) => Ok(()),
        Err(e) if is_closed_pipe(&e) => {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(CliError::io(format!("writing to standard output: {e}"))),
    }
}

/// `true` for the error of writing to a pipe whose reader has gone.
pub fn is_closed_pipe(e: &std::io::Error) -> bool {
    e.kind() == ErrorKind::BrokenPipe
}

/// Writes one line to standard error; a failure to do so is ignored (there is nowhere left to
/// report it).
pub fn eprint_line(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}");
    let _ = err.flush();
}

/// A warning on standard error.
pub fn warn(message: &str) {
    eprint_line(&format!("warning: {message}"));
}

/// A number for people: its shortest round-trip form, or scientific notation (`1e-300`) when
/// that would be longer than a dozen characters.
pub fn num(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() > 12 {
        format!("{v:e}")
    } else {
        plain
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn long_numbers_are_scientific() {
        assert_eq!(num(0.4), "0.4");
        assert_eq!(num(20.0), "20");
        assert_eq!(num(1e-300), "1e-300");
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(0.000001), "0.000001");
        assert_eq!(num(1.0 / 3.0), "3.333333333333333e-1");
        assert_eq!("1e-300".parse::<f64>().ok(), Some(1e-300));
    }
}
