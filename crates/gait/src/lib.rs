//! aaslip gait (work in progress).
