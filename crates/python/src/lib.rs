//! The native part of the `aaslip` Python package (`aaslip._native`): thin wrappers of the
//! `gait` and `study` crates. The Python layer (`python/aaslip/__init__.py`) adds the keyword
//! defaults, NumPy arrays, pandas DataFrames, progress bars and plots.
//!
//! Every solve and sweep runs with the GIL released; sweeps and reproductions run on a worker
//! thread while the calling thread polls for Ctrl-C (and reports progress) every 50 ms.
#![warn(missing_docs)]

mod args;
mod convert;
mod gaits;
mod run;
mod studies;

use pyo3::prelude::*;

pyo3::create_exception!(
    aaslip,
    StoreError,
    pyo3::exceptions::PyOSError,
    "A results store or file could not be read or written (SQLite, I/O, a file that is not a \
     store, a store of another schema version)."
);

/// The `aaslip._native` module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("StoreError", m.py().get_type::<StoreError>())?;
    m.add("VERSION", gait::VERSION)?;
    m.add("MAX_KNOTS", gait::MAX_KNOTS)?;
    m.add("MAX_JOBS", study::sweep::MAX_JOBS)?;
    m.add_class::<gaits::Gait>()?;
    m.add_class::<gaits::Solver>()?;
    m.add_class::<gaits::Utility>()?;
    m.add_class::<studies::Store>()?;
    m.add_function(wrap_pyfunction!(gaits::defaults, m)?)?;
    m.add_function(wrap_pyfunction!(gaits::utility, m)?)?;
    m.add_function(wrap_pyfunction!(gaits::time_rust_solves, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(studies::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(studies::export_header, m)?)?;
    Ok(())
}
