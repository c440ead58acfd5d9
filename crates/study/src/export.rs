//! CSV export of stored sweeps: one row per finished grid point (columns: README, "Export
//! columns"), streamed from the store; for a sweep not finished yet (a shard's file), one row
//! per point of its latest round.

use crate::grid::ParamName;
use crate::store::{ModelOutcome, PointRecord, Store, StoreError, SweepInfo};
use std::io::Write;

/// What can go wrong exporting.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Writing failed.
    #[error("writing CSV: {0}")]
    Io(#[from] std::io::Error),
    /// The requested sweep is not in the store.
    #[error("no sweep {0} in the store (`aaslip sweeps --db FILE` lists them)")]
    NoSuchSweep(i64),
}

/// Which columns to write besides the always-present ones.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Columns {
    /// Add the solve times (`seconds_aslip`, `seconds_aaslip`), which differ from run to run.
    pub times: bool,
}

/// The header row.
pub fn header(columns: Columns) -> Vec<String> {
    let mut h: Vec<String> = vec!["sweep_id".into(), "sweep_label".into(), "grid_index".into()];
    h.extend(ParamName::ALL.iter().map(|p| p.column().to_string()));
    h.extend(
        [
            "cot_aslip",
            "cot_aaslip",
            "status_aslip",
            "status_aaslip",
            "utility_percent",
            "iterations_aslip",
            "iterations_aaslip",
            "start_aslip",
            "start_aaslip",
            "round_aslip",
            "round_aaslip",
            "family_aslip",
            "family_aaslip",
            "optima_aslip",
            "optima_aaslip",
            "runner_up_aslip",
            "runner_up_aaslip",
        ]
        .map(String::from),
    );
    if columns.times {
        h.extend(["seconds_aslip", "seconds_aaslip"].map(String::from));
    }
    h
}

/// Shortest text that reads back as the same double; empty for missing or non-finite values.
fn num(v: Option<f64>) -> String {
    v.filter(|v| v.is_finite())
        .map(|v| v.to_string())
        .unwrap_or_default()
}

/// Quotes a field if it needs it.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The kept start's word, or `none` if no start converged.
fn start(m: &ModelOutcome) -> String {
    field(m.start.as_deref().unwrap_or("none"))
}

/// One CSV row for a point of `sweep`.
pub fn row(sweep: &SweepInfo, p: &PointRecord, columns: Columns) -> Vec<String> {
    let mut r = vec![sweep.id.to_string(), field(&sweep.def.label), p.index.to_string()];
    r.extend(
        ParamName::ALL
            .iter()
            .map(|n| num(sweep.def.value_at(*n, &p.values))),
    );
    r.extend([
        num(p.aslip.cot),
        num(p.aaslip.cot),
        field(p.aslip.status.as_str()),
        field(p.aaslip.status.as_str()),
        num(p.utility_percent),
        p.aslip.iterations.to_string(),
        p.aaslip.iterations.to_string(),
        start(&p.aslip),
        start(&p.aaslip),
        p.aslip.round.map(|r| r.to_string()).unwrap_or_default(),
        p.aaslip.round.map(|r| r.to_string()).unwrap_or_default(),
        p.aslip.family.map(|f| f.to_string()).unwrap_or_default(),
        p.aaslip.family.map(|f| f.to_string()).unwrap_or_default(),
        p.aslip.optima.len().to_string(),
        p.aaslip.optima.len().to_string(),
        num(p.aslip.runner_up()),
        num(p.aaslip.runner_up()),
    ]);
    if columns.times {
        r.extend([num(Some(p.aslip.seconds)), num(Some(p.aaslip.seconds))]);
    }
    r
}

/// The states of a sweep's latest round in `seeds` as points (empty if it has none): what a
/// shard's file, or an unfinished sweep, holds.
pub fn round_states(store: &Store, sweep: &SweepInfo) -> Result<Vec<PointRecord>, StoreError> {
    let Some(last) = store.seed_rounds(sweep.id)?.last().map(|c| c.round) else {
        return Ok(Vec::new());
    };
    let mut indices = Vec::new();
    store.for_each_seed(sweep.id, last, |i, _| indices.push(i))?;
    let mut out = Vec::with_capacity(indices.len());
    for i in indices {
        let (Some(s), Some(point)) = (store.seed(sweep.id, last, i, false)?, sweep.def.grid.point(i)) else {
            continue;
        };
        out.push(PointRecord {
            index: i,
            values: point.values,
            utility_percent: gait::utility_percent(s.aslip.converged_cot(), s.aaslip.converged_cot()),
            aslip: s.aslip,
            aaslip: s.aaslip,
        });
    }
    Ok(out)
}

/// What is not final in the export of `sweep`, one sentence, or `None` for a complete sweep:
/// a sweep still in its rounds (a shard's file, an interrupted local run) exports its latest
/// round's states, which a later round may still improve.
pub fn unfinished(store: &Store, sweep: &SweepInfo) -> Result<Option<String>, StoreError> {
    let total = sweep.def.grid.len();
    if sweep.finished >= total {
        return Ok(None);
    }
    let what = format!("sweep {} `{}` is not finished", sweep.id, sweep.def.label);
    if sweep.finished > 0 {
        return Ok(Some(format!(
            "{what}: only {} of its {total} points are stored, the others have no row",
            sweep.finished
        )));
    }
    Ok(Some(match store.seed_rounds(sweep.id)?.last() {
        Some(c) => format!(
            "{what}: its rows are the states of {} of its {total} points after round {}, not final \
             results (a later round may still improve them)",
            c.points, c.round
        ),
        None => format!("{what}: no point has a result yet"),
    }))
}

/// Writes the finished points of the chosen sweep (or of every sweep) as CSV, returning the
/// number of rows written. A sweep with no finished point yet (a shard's file, a sweep in its
/// rounds) gives the states of its latest round instead, and the file then starts with a
/// comment line (`# …`, see [`unfinished`]) per such sweep, saying its rows are not final.
pub fn write_csv(
    store: &Store,
    sweep: Option<i64>,
    columns: Columns,
    out: &mut dyn Write,
) -> Result<usize, ExportError> {
    let sweeps: Vec<SweepInfo> = match sweep {
        Some(id) => vec![store
            .sweeps()?
            .into_iter()
            .find(|s| s.id == id)
            .ok_or(ExportError::NoSuchSweep(id))?],
        None => store.sweeps()?,
    };
    for s in &sweeps {
        if let Some(note) = unfinished(store, s)? {
            writeln!(out, "# {note}")?;
        }
    }
    writeln!(out, "{}", header(columns).join(","))?;
    let mut rows = 0;
    for s in &sweeps {
        let mut io = Ok(());
        if s.finished == 0 {
            // A shard's file, or a sweep still in its rounds: its latest round's states.
            for p in round_states(store, s)? {
                writeln!(out, "{}", row(s, &p, columns).join(","))?;
                rows += 1;
            }
            continue;
        }
        store.for_each_point(s.id, false, |p| {
            if io.is_ok() {
                io = writeln!(out, "{}", row(s, &p, columns).join(","));
                rows += 1;
            }
            Ok(())
        })?;
        io?;
    }
    out.flush()?;
    Ok(rows)
}
