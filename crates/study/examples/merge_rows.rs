//! The cost of `aaslip merge` on many synthetic shard rows: ROWS points (a square 2-D grid) in
//! SHARDS shard files of round 0, each row a realistic state (both models optimal, two optima
//! each) without trajectories, merged into `results.sqlite` with the sweep finished (the round
//! cap set to 0, so the merge also writes every point), the way the last round's merge does.
//!
//! Run with `cargo run --release -p aaslip-study --example merge_rows [-- ROWS [SHARDS [DIR]]]`
//! (default 1 000 000 rows in 64 shards, in a temporary folder). It prints the merge's wall
//! time and, on Linux, its CPU time (load-independent, unlike the wall time).

use std::path::PathBuf;
use std::time::Instant;
use study::grid::{Axis, Grid, ParamName};
use study::merge::{merge, MergeOptions};
use study::shard::ShardId;
use study::store::{ModelOutcome, Optimum, SeedRecord, Store};
use study::sweep::SweepSpec;

fn outcome(i: usize, model: usize) -> ModelOutcome {
    let cot = 0.03 + (i % 997) as f64 * 1e-5 + model as f64 * 1e-3;
    let optimum = |cot: f64, start: &str, round| Optimum {
        cot,
        family: Some(gait::Family::Aerial),
        start: start.to_string(),
        round,
    };
    ModelOutcome {
        status: nlp::Status::Optimal,
        cot: Some(cot),
        iterations: 20 + (i % 13) as u64,
        seconds: 0.01,
        start: Some("neighbour:apex_height-".into()),
        round: Some(1),
        family: Some(gait::Family::Aerial),
        optima: vec![
            optimum(cot, "neighbour:apex_height-", 1),
            optimum(cot * 1.01, "cold:standard", 0),
        ],
        solution: None,
    }
}

/// CPU seconds (user + system) this process has used so far, where Linux's `/proc/self/stat`
/// says (at its usual 100 ticks per second); `None` elsewhere.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name, which is in parentheses and may hold spaces.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rows: usize = args.first().map_or(Ok(1_000_000), |a| a.parse())?;
    let shards: usize = args.get(1).map_or(Ok(64), |a| a.parse())?;
    let tmp = tempfile::tempdir()?;
    let dir = args
        .get(2)
        .map_or_else(|| tmp.path().to_path_buf(), PathBuf::from);
    let side = (rows as f64).sqrt().ceil() as usize;
    let axis = |name, n: usize| Axis {
        name,
        values: (0..n).map(|k| 1.0 + k as f64).collect(),
    };
    let other = rows.div_ceil(side);
    let mut spec = SweepSpec::new(
        "merge-bench",
        Grid::new(vec![
            axis(ParamName::ApexHeight, side),
            axis(ParamName::Alpha, other),
        ])?,
    );
    spec.max_rounds = 0;
    let def = spec.definition()?;
    let total = spec.grid.len();
    let clock = Instant::now();
    for k in 0..shards {
        let shard = ShardId { k, n: shards };
        std::fs::create_dir_all(study::shard::round_dir(&dir, 0))?;
        let mut store = Store::open(shard.path(&dir, 0))?;
        let id = store.sweep_id(&def)?;
        store.in_transaction(|st| -> Result<(), study::store::StoreError> {
            for i in (k..total).step_by(shards) {
                st.put_seed(
                    id,
                    &SeedRecord {
                        index: i,
                        round: 0,
                        aslip: outcome(i, 0),
                        aaslip: outcome(i, 1),
                        improved: true,
                        changed: [true, true],
                    },
                )?;
            }
            Ok(())
        })?;
        store.use_rollback_journal()?;
    }
    let written = clock.elapsed().as_secs_f64();
    let bytes: u64 = std::fs::read_dir(study::shard::round_dir(&dir, 0))?
        .filter_map(|e| e.ok()?.metadata().ok())
        .map(|m| m.len())
        .sum();
    let clock = Instant::now();
    let cpu = cpu_seconds();
    let report = merge(&dir, 0, &MergeOptions::default())?;
    let merged = clock.elapsed().as_secs_f64();
    let cpu = match (cpu, cpu_seconds()) {
        (Some(a), Some(b)) => format!("{:.1} s of CPU", b - a),
        _ => "CPU time unknown".into(),
    };
    let results = std::fs::metadata(dir.join(study::shard::RESULTS_FILE))?.len();
    println!(
        "{total} rows in {shards} shards ({:.0} MB) written in {written:.1} s; merged and finished in {merged:.1} s \
         wall, {cpu} ({:.1} µs per row; results {:.0} MB); next: {:?}",
        bytes as f64 / 1e6,
        merged / total as f64 * 1e6,
        results as f64 / 1e6,
        report.next
    );
    Ok(())
}
