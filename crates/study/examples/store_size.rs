//! Store size of a sweep at N = 30 knots: bytes per point at the peak (during the rounds) and at
//! the end (complete, seeds dropped, pages returned).
//!
//! Run with `cargo run --release -p aaslip-study --example store_size [-- SIDE [JOBS]]` (a
//! SIDE × SIDE sweep over apex height and α, default 10 × 10 on 2 jobs).

use rusqlite::{Connection, OpenFlags};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use study::grid::{Axis, Grid, ParamName};
use study::progress::Progress;
use study::store::Store;
use study::sweep::{self, SweepSpec};

/// What the file holds at one moment.
#[derive(Debug, Clone, Copy, Default)]
struct Sample {
    /// Bytes of the file's pages in use.
    used: u64,
    /// Bytes of the main file.
    file: u64,
    /// Bytes of the write-ahead log.
    wal: u64,
    /// Bytes of the seeds' values (state and gait records).
    seeds: u64,
}

fn sample(path: &Path) -> Option<Sample> {
    let conn = Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY).ok()?;
    let q = |sql: &str| -> Option<i64> {
        conn.query_row(sql, [], |r| r.get::<_, Option<i64>>(0))
            .ok()
            .flatten()
    };
    let pages = q("PRAGMA page_count")? - q("PRAGMA freelist_count")?;
    let seeds = q("SELECT sum(length(state) + coalesce(length(gait_aslip), 0) + coalesce(length(gait_aaslip), 0)) FROM seeds")
        .unwrap_or(0);
    let size = |p: PathBuf| std::fs::metadata(p).map_or(0, |m| m.len());
    let mut wal = path.as_os_str().to_owned();
    wal.push("-wal");
    Some(Sample {
        used: (pages * q("PRAGMA page_size")?) as u64,
        file: size(path.to_path_buf()),
        wal: size(PathBuf::from(wal)),
        seeds: seeds as u64,
    })
}

/// Samples the file after every finished point; keeps the peaks.
struct Watch {
    path: PathBuf,
    /// The samples of most pages in use, of most pages in use besides the seeds, of the largest
    /// file and WAL.
    peak: Mutex<[Sample; 3]>,
}

impl Watch {
    fn take(&self) {
        let Some(s) = sample(&self.path) else {
            return;
        };
        if let Ok(mut peak) = self.peak.lock() {
            let [by_used, by_rest, by_file] = &mut *peak;
            if s.used > by_used.used {
                *by_used = s;
            }
            if s.used.saturating_sub(s.seeds) > by_rest.used.saturating_sub(by_rest.seeds) {
                *by_rest = s;
            }
            if s.file + s.wal > by_file.file + by_file.wal {
                *by_file = s;
            }
        }
    }
}

impl Progress for Watch {
    fn begin(&self, stage: &str, total: u64) {
        eprintln!("{stage}: {total} points");
    }
    fn advance(&self, _: u64) {
        self.take();
    }
    fn end(&self) {
        self.take();
    }
    fn note(&self, line: &str) {
        eprintln!("{line}");
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let side: usize = args.next().map_or(Ok(10), |a| a.parse())?;
    let jobs: usize = args.next().map_or(Ok(2), |a| a.parse())?;
    let step = |lo: f64, hi: f64| move |i: usize| lo + (hi - lo) * i as f64 / (side.max(2) - 1) as f64;
    let grid = Grid::new(vec![
        Axis::new(ParamName::ApexHeight, (0..side).map(step(0.85, 1.0))),
        Axis::new(ParamName::Alpha, (0..side).map(step(0.0, 1.0))),
    ])?;
    let spec = SweepSpec::new("store size", grid);
    assert_eq!(spec.transcription.knots, 30);
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("size.sqlite");
    let mut store = Store::open(&path)?;
    let watch = Watch {
        path: path.clone(),
        peak: Mutex::new(Default::default()),
    };
    let summary = sweep::run(&mut store, &spec, jobs, &watch)?;
    drop(store);
    let end = sample(&path).ok_or("cannot read the finished store")?;
    let [by_used, by_rest, by_file] = *watch.peak.lock().map_err(|_| "poisoned")?;
    let n = summary.total as f64;
    let kb = |b: u64| b as f64 / n / 1024.0;
    println!(
        "{side} x {side} points, N = 30, {} rounds, {:.0} s on {jobs} jobs",
        summary.rounds, summary.seconds
    );
    println!(
        "end:  file {:.2} KB/point (pages in use {:.2} KB/point, WAL {} bytes)",
        kb(end.file),
        kb(end.used),
        end.wal
    );
    println!(
        "peak: pages in use {:.2} KB/point, of which live seeds {:.2} KB/point",
        kb(by_used.used),
        kb(by_used.seeds),
    );
    let rest = by_rest.used.saturating_sub(by_rest.seeds);
    println!(
        "peak of pages in use besides the live seeds: {:.2} KB/point = {:.2} x the final size",
        kb(rest),
        rest as f64 / end.used as f64
    );
    println!(
        "peak: file + WAL {:.2} KB/point (file {:.2}, WAL {:.2})",
        kb(by_file.file + by_file.wal),
        kb(by_file.file),
        kb(by_file.wal)
    );
    Ok(())
}
