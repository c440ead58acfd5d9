//! Long jobs (sweeps, reproductions) on a worker thread, with the GIL released: the calling
//! thread wakes every [`POLL`] to check for Ctrl-C (Python only sees signals on the main thread,
//! with the GIL) and to report progress to a Python callback.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Mutex};
use std::time::Duration;

use pyo3::prelude::*;
use study::progress::Progress;
use study::sweep::CancelFlag;

/// How often the calling thread checks for signals and progress.
const POLL: Duration = Duration::from_millis(50);

/// Progress shared between the worker threads and the polling thread.
#[derive(Default)]
pub struct Shared {
    stage: Mutex<String>,
    notes: Mutex<Vec<String>>,
    /// Stages ended since the last report, with their last counts: a stage shorter than a
    /// poll is still reported once.
    ended: Mutex<Vec<(String, u64, u64)>>,
    total: AtomicU64,
    done: AtomicU64,
    /// Bumped on every change, so the poller calls back only when something changed.
    version: AtomicU64,
}

impl Progress for Shared {
    fn begin(&self, stage: &str, total: u64) {
        if let Ok(mut s) = self.stage.lock() {
            *s = stage.to_string();
        }
        self.done.store(0, Ordering::SeqCst);
        self.total.store(total, Ordering::SeqCst);
        self.version.fetch_add(1, Ordering::SeqCst);
    }
    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::SeqCst);
        self.version.fetch_add(1, Ordering::SeqCst);
    }
    fn end(&self) {
        let stage = self.stage.lock().map(|s| s.clone()).unwrap_or_default();
        let counts = (
            self.done.load(Ordering::SeqCst),
            self.total.load(Ordering::SeqCst),
        );
        if let Ok(mut e) = self.ended.lock() {
            e.push((stage, counts.0, counts.1));
        }
        self.version.fetch_add(1, Ordering::SeqCst);
    }
    fn note(&self, line: &str) {
        if let Ok(mut n) = self.notes.lock() {
            n.push(line.to_string());
        }
        self.version.fetch_add(1, Ordering::SeqCst);
    }
}

impl Shared {
    /// Calls `callback(done, total, stage, notes)` for each stage ended since the last call (its
    /// last counts), then for the current state unless that is the last one just reported; the
    /// notes since the last call go with the first.
    fn report(&self, py: Python<'_>, callback: &Bound<'_, PyAny>) -> PyResult<()> {
        let _ = py;
        let mut notes: Vec<String> = self
            .notes
            .lock()
            .map(|mut n| std::mem::take(&mut *n))
            .unwrap_or_default();
        let ended: Vec<(String, u64, u64)> = self
            .ended
            .lock()
            .map(|mut e| std::mem::take(&mut *e))
            .unwrap_or_default();
        let current = (
            self.stage.lock().map(|s| s.clone()).unwrap_or_default(),
            self.done.load(Ordering::SeqCst),
            self.total.load(Ordering::SeqCst),
        );
        let repeat = ended.last() == Some(&current);
        for (stage, done, total) in ended {
            callback.call1((done, total, stage, std::mem::take(&mut notes)))?;
        }
        if !repeat {
            let (stage, done, total) = current;
            callback.call1((done, total, stage, notes))?;
        }
        Ok(())
    }
}

/// Runs `job` on a worker thread. Ctrl-C (or an exception raised by `progress`) sets the cancel
/// flag the job was given, waits for the job to stop (points in flight finish and are stored)
/// and raises that exception.
pub fn interruptible<R: Send>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    job: impl FnOnce(&CancelFlag, &Shared) -> PyResult<R> + Send,
) -> PyResult<R> {
    let cancel = CancelFlag::new();
    let shared = Shared::default();
    let (tx, rx) = mpsc::channel::<PyResult<R>>();
    // A receiver is not `Sync`; the mutex lets the GIL-free wait borrow it.
    let rx = Mutex::new(rx);
    std::thread::scope(|scope| {
        let (cancel_ref, shared_ref) = (&cancel, &shared);
        let worker = std::thread::Builder::new()
            .name("aaslip-job".into())
            .spawn_scoped(scope, move || {
                let _ = tx.send(job(cancel_ref, shared_ref));
            })
            .map_err(|e| {
                pyo3::exceptions::PyOSError::new_err(format!("cannot start a worker thread: {e}"))
            })?;
        let mut pending: Option<PyErr> = None;
        let mut seen = u64::MAX;
        loop {
            let got = py.detach(|| match rx.lock() {
                Ok(rx) => rx.recv_timeout(POLL),
                Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
            });
            match got {
                Ok(result) => {
                    let _ = worker.join();
                    if let Some(cb) = progress {
                        // The last state, then the outcome; a failing callback is ignored here.
                        let _ = shared.report(py, cb);
                    }
                    return match pending {
                        Some(e) => Err(e),
                        None => result,
                    };
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    let _ = worker.join();
                    return Err(pending.unwrap_or_else(|| {
                        pyo3::exceptions::PyRuntimeError::new_err(
                            "the worker thread stopped without a result",
                        )
                    }));
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
            }
            if pending.is_some() {
                continue;
            }
            let mut failed = py.check_signals().err();
            if failed.is_none() {
                if let Some(cb) = progress {
                    let now = shared.version.load(Ordering::SeqCst);
                    if now != seen {
                        seen = now;
                        failed = shared.report(py, cb).err();
                    }
                }
            }
            if let Some(e) = failed {
                cancel.cancel();
                pending = Some(e);
            }
        }
    })
}
