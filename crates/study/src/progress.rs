//! Progress reporting: a bar with rate and ETA on a terminal, plain periodic lines otherwise.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Writes one line to standard error, ignoring failures (a closed or full stderr must not stop
/// a sweep, and `eprintln!` would panic).
macro_rules! say {
    ($($arg:tt)*) => {{
        let mut err = std::io::stderr().lock();
        let _ = writeln!(err, $($arg)*);
        let _ = err.flush();
    }};
}

/// Receives progress of long jobs. Called from worker threads.
pub trait Progress: Sync {
    /// A new stage of `total` steps begins.
    fn begin(&self, stage: &str, total: u64);
    /// `n` more steps are done.
    fn advance(&self, n: u64);
    /// The stage is over.
    fn end(&self);
    /// A line of information between stages.
    fn note(&self, line: &str);
}

/// Reports nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;

impl Progress for Silent {
    fn begin(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn end(&self) {}
    fn note(&self, _: &str) {}
}

/// The right reporter for standard error: a bar if it is a terminal, plain lines otherwise.
pub fn auto() -> Box<dyn Progress + Send> {
    if std::io::stderr().is_terminal() {
        Box::new(Bar::default())
    } else {
        Box::new(Lines::new(Duration::from_secs(5)))
    }
}

/// An `indicatif` bar on standard error.
#[derive(Default)]
pub struct Bar {
    bar: Mutex<Option<ProgressBar>>,
}

impl Progress for Bar {
    fn begin(&self, stage: &str, total: u64) {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "{prefix:>22} [{elapsed_precise}] {wide_bar:.cyan/blue} {pos}/{len} {per_sec} ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_prefix(stage.to_string());
        bar.enable_steady_tick(Duration::from_millis(250));
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(bar);
        }
    }

    fn advance(&self, n: u64) {
        if let Ok(b) = self.bar.lock() {
            if let Some(bar) = b.as_ref() {
                bar.inc(n);
            }
        }
    }

    fn end(&self) {
        if let Ok(mut b) = self.bar.lock() {
            if let Some(bar) = b.take() {
                bar.finish();
            }
        }
    }

    fn note(&self, line: &str) {
        match self.bar.lock().ok().and_then(|b| b.clone()) {
            Some(bar) => bar.println(line),
            None => say!("{line}"),
        }
    }
}

struct LineState {
    stage: String,
    total: u64,
    done: u64,
    started: Instant,
    last: Instant,
}

/// Plain lines on standard error, at most one per `every` (and one at the end of each stage).
pub struct Lines {
    every: Duration,
    state: Mutex<Option<LineState>>,
}

impl Lines {
    /// Lines at most every `every`.
    pub fn new(every: Duration) -> Self {
        Self {
            every,
            state: Mutex::new(None),
        }
    }
}

/// `12/46 (26%), 1.3/s, ETA 27 s` for a stage that has done `done` of `total` in `elapsed`.
pub fn describe(done: u64, total: u64, elapsed: Duration) -> String {
    let secs = elapsed.as_secs_f64();
    let pct = if total > 0 {
        100.0 * done as f64 / total as f64
    } else {
        100.0
    };
    let rate = if secs > 0.0 { done as f64 / secs } else { 0.0 };
    let eta = if done > 0 && done < total {
        format!(", ETA {:.0} s", secs / done as f64 * (total - done) as f64)
    } else {
        String::new()
    };
    format!("{done}/{total} ({pct:.0}%), {rate:.2}/s, {secs:.1} s elapsed{eta}")
}

impl Progress for Lines {
    fn begin(&self, stage: &str, total: u64) {
        let now = Instant::now();
        if let Ok(mut s) = self.state.lock() {
            *s = Some(LineState {
                stage: stage.to_string(),
                total,
                done: 0,
                started: now,
                last: now,
            });
        }
        say!("{stage}: {total} to do");
    }

    fn advance(&self, n: u64) {
        let Ok(mut guard) = self.state.lock() else { return };
        let Some(s) = guard.as_mut() else { return };
        s.done += n;
        let now = Instant::now();
        if now.duration_since(s.last) >= self.every && s.done < s.total {
            s.last = now;
            say!(
                "{}: {}",
                s.stage,
                describe(s.done, s.total, now.duration_since(s.started))
            );
        }
    }

    fn end(&self) {
        let Ok(mut guard) = self.state.lock() else { return };
        if let Some(s) = guard.take() {
            say!(
                "{}: done, {}",
                s.stage,
                describe(s.done, s.total, s.started.elapsed())
            );
        }
    }

    fn note(&self, line: &str) {
        say!("{line}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn description_has_rate_and_eta() {
        let d = describe(10, 40, Duration::from_secs(5));
        assert!(d.starts_with("10/40 (25%), 2.00/s"), "{d}");
        assert!(d.ends_with("ETA 15 s"), "{d}");
        assert!(!describe(40, 40, Duration::from_secs(5)).contains("ETA"));
    }

    #[test]
    fn reporters_survive_any_call_order() {
        for p in [
            Box::new(Lines::new(Duration::ZERO)) as Box<dyn Progress>,
            Box::new(Silent),
        ] {
            p.advance(1);
            p.end();
            p.begin("x", 2);
            p.advance(1);
            p.advance(1);
            p.end();
            p.note("ok");
        }
    }
}
