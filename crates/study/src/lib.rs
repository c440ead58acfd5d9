//! Parameter sweeps of the ankle utility, a resumable SQLite store, the paper's figures and the
//! one-command reproduction.
#![warn(missing_docs)]

pub mod analysis;
pub mod export;
pub mod figures;
pub mod grid;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod store;
pub mod sweep;

#[cfg(test)]
pub(crate) mod testutil;
