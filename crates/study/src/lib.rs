//! Parameter sweeps of the ankle utility, a resumable SQLite store, the paper's figures and the
//! one-command reproduction.
//!
//! - [`grid`]: `--vary NAME=START:STOP:STEP` axes and grids with stable point indices.
//! - [`sweep`]: runs a grid in parallel, in rounds (cold, then warm from every converged axis
//!   neighbour and the other model, until no point improves), deterministic for any number of
//!   jobs and across interruptions.
//! - [`store`]: the SQLite results file (WAL, one transaction per finished point, versioned
//!   layout with migrations, compact binary trajectories).
//! - [`export`], [`figures`], [`plot`]: CSV and PNG/SVG figures of stored sweeps.
//! - [`refine`], [`refined`]: along each line of a sweep over apex height, the peak of the
//!   utility, its 1 % and 5 % crossings, its jumps and the family changes, located to 1e-4 and
//!   stored beside the grid.
//! - [`atomic`]: every output file written atomically, never over an input.
//! - [`reproduce`]: every sweep and figure of the paper plus a report computed from the data.
//!
//! ```no_run
//! use study::{grid::{Axis, Grid}, progress::Silent, store::Store, sweep::{self, SweepSpec}};
//!
//! let axis: Axis = "apex-height=0.9:1.0:0.01".parse()?;
//! let mut spec = SweepSpec::new("band", Grid::new(vec![axis])?);
//! spec.targets.alpha = 0.0;
//! let mut store = Store::open("band.sqlite")?;
//! let summary = sweep::run(&mut store, &spec, 2, &Silent)?;
//! for p in store.points(summary.sweep_id, false)? {
//!     println!("{:?}: U = {:?} %", p.values, p.utility_percent);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod atomic;
pub mod export;
pub mod figures;
pub mod gait_json;
pub mod grid;
mod markdown;
pub mod merge;
pub mod plot;
pub mod progress;
pub mod refine;
pub mod refined;
pub mod reproduce;
pub mod search;
pub mod shard;
pub mod store;
pub mod sweep;

#[cfg(test)]
pub(crate) mod testutil;
