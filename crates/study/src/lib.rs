//! aaslip study (work in progress).
