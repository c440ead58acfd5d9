//! Merging the shards of a round into a sweep directory's results: `aaslip merge --dir D
//! --round R`.
//!
//! The merge checks before it changes anything: every shard file of the round present, each
//! of the same sweep definition (and the results' own, if any), each holding exactly its own
//! points (grid index `K` modulo `N`) of the round, so that every grid point is present exactly
//! once. Missing or incomplete shards are listed and nothing is merged. Then the new results
//! are written to a temporary file beside `D/results.sqlite` and renamed over it (a crash
//! mid-merge leaves the previous state): the sweep, the round's states copied byte for byte
//! in grid-index order (the previous round's are not carried over), and, if the round ends
//! the sweep (no point improved by more than [`crate::sweep::IMPROVEMENT`] in a round ≥ 1, or
//! the round cap), instead the best of each model in `points`, exactly as a local run
//! finishes: the results then equal a local run's. Writing a fresh file once, in index order,
//! is what makes a merge of a million rows take seconds rather than half an hour.

use crate::shard::{round_dir, ShardId, RESULTS_FILE};
use crate::store::{ModelOutcome, PointRecord, SeedRecord, Store, StoreError, SweepDef};
use crate::sweep::{max_rounds_of, SweepError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What can go wrong merging.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A shard file cannot be read as a store, or holds what no shard of this round can.
    #[error("damaged shard {path}: {reason}")]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Shards (or the results) of different sweeps, or of different shard counts.
    #[error("{0}")]
    Mismatch(String),
    /// The previous round is not merged.
    #[error("{0}")]
    NotReady(String),
    /// The results store failed.
    #[error("{}: {source}", path.display())]
    Results {
        /// The results file.
        path: PathBuf,
        /// What the store said.
        source: SweepError,
    },
    /// The directory could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// Stopped while writing the new results, as asked by [`MergeOptions::stop_after_shards`].
    #[error("merge stopped after copying the requested number of shards")]
    Interrupted,
}

/// How to merge (for tests of interruption).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MergeOptions {
    /// The shard count the round must have (otherwise taken from the files).
    pub shards: Option<usize>,
    /// Fail after copying this many shards' worth of rows (nothing is merged).
    pub stop_after_shards: Option<usize>,
    /// Only check and report (what `aaslip slurm status` shows): nothing is written.
    pub dry_run: bool,
    /// Keep the last round's states when the sweep ends (as `sweep --keep-seeds` does), for
    /// `refine` to start from.
    pub keep_seeds: bool,
}

/// What comes after a merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// Shards of the round are missing or incomplete: run them, then merge again.
    Shards,
    /// Another round is needed.
    Round(u32),
    /// The sweep is complete.
    Done {
        /// Rounds after round 0.
        rounds: u32,
        /// Stopped at the round cap while still improving.
        cap_hit: bool,
    },
}

/// What a merge found and did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeReport {
    /// The round.
    pub round: u32,
    /// Shards of the round (`None` if no shard file was found and none was named).
    pub shards: Option<usize>,
    /// Shards without a file.
    pub missing: Vec<usize>,
    /// Shards with a file but not all their points: `(shard, stored, expected)`.
    pub incomplete: Vec<(usize, usize, usize)>,
    /// This call merged the round (false when already merged, or shards are missing).
    pub merged: bool,
    /// The round was already merged before.
    pub already_merged: bool,
    /// Grid points.
    pub total: usize,
    /// Points of the round that improved (when merged now or before).
    pub improved: Option<usize>,
    /// What to do next.
    pub next: Next,
    /// The results file.
    pub results: PathBuf,
}

fn damaged(path: &Path, reason: impl std::fmt::Display) -> MergeError {
    MergeError::Damaged {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// The shard files of a round in `dir`, by shard.
pub fn shard_files(dir: &Path, round: u32) -> Result<BTreeMap<ShardId, PathBuf>, MergeError> {
    let folder = round_dir(dir, round);
    let mut out = BTreeMap::new();
    let entries = match std::fs::read_dir(&folder) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(source) => return Err(MergeError::Io { path: folder, source }),
    };
    for entry in entries {
        let entry = entry.map_err(|source| MergeError::Io {
            path: folder.clone(),
            source,
        })?;
        if let Some(id) = entry.file_name().to_str().and_then(ShardId::from_file_name) {
            out.insert(id, entry.path());
        }
    }
    Ok(out)
}

impl PartialOrd for ShardId {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for ShardId {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (self.n, self.k).cmp(&(other.n, other.k))
    }
}

/// What follows round `round` of a sweep whose rounds are capped at `cap`, given how many of
/// its points improved (the local run's rule).
fn after(round: u32, improved: usize, cap: u32) -> Next {
    let converged = round >= 1 && improved == 0;
    if converged || round >= cap {
        Next::Done {
            rounds: round,
            cap_hit: !converged,
        }
    } else {
        Next::Round(round + 1)
    }
}

/// The sweep's state in the results file: complete, or its highest complete round and how
/// many of its points improved.
enum Merged {
    Complete { rounds: u32, cap_hit: bool },
    Round { round: u32, improved: usize },
    Nothing,
}

fn merged_state(store: &Store, id: i64, total: usize) -> Result<Merged, StoreError> {
    let info = store.sweep(id)?;
    if let Some(rounds) = info.rounds {
        return Ok(Merged::Complete {
            rounds,
            cap_hit: info.round_cap_hit,
        });
    }
    Ok(
        match store.seed_rounds(id)?.into_iter().rfind(|c| c.points >= total) {
            Some(c) => Merged::Round {
                round: c.round,
                improved: c.improved,
            },
            None => Merged::Nothing,
        },
    )
}

/// Merges round `round` of the shards in `dir` into `dir/results.sqlite` (see the module).
pub fn merge(dir: &Path, round: u32, options: &MergeOptions) -> Result<MergeReport, MergeError> {
    let results = dir.join(RESULTS_FILE);
    let results_err = |e: SweepError| MergeError::Results {
        path: results.clone(),
        source: e,
    };
    let files = shard_files(dir, round)?;
    let counts: std::collections::BTreeSet<usize> = files.keys().map(|s| s.n).collect();
    if counts.len() > 1 || options.shards.is_some_and(|n| counts.iter().any(|&c| c != n)) {
        return Err(MergeError::Mismatch(format!(
            "{} holds shards of {} counts ({}){}: one sweep directory holds one sharding; remove the stray files",
            round_dir(dir, round).display(),
            counts.len(),
            counts.iter().map(|n| format!("of {n}")).collect::<Vec<_>>().join(", "),
            options.shards.map(|n| format!(", expected {n}")).unwrap_or_default()
        )));
    }
    let n = options.shards.or(counts.first().copied());
    // Results left in WAL mode (by a writer killed before it switched back, or opened by a
    // writing command): checkpoint them and leave no journal files, so that nodes can read
    // them over a network file system and the rename below leaves no stale log behind.
    if !options.dry_run && side_file(&results, "-wal").exists() && results.exists() {
        Store::open(&results)
            .and_then(|s| s.use_rollback_journal())
            .map_err(|e| results_err(e.into()))?;
    }
    // The results' sweep, if any: every shard must be of it.
    let existing = if results.exists() {
        let store = Store::open_read_only(&results).map_err(|e| results_err(e.into()))?;
        let sweeps = store.sweeps().map_err(|e| results_err(e.into()))?;
        if sweeps.len() > 1 {
            return Err(MergeError::Mismatch(format!(
                "{} holds {} sweeps: not a sweep directory's results",
                results.display(),
                sweeps.len()
            )));
        }
        sweeps.into_iter().next().map(|s| (store, s))
    } else {
        None
    };
    let mut reference: Option<(SweepDef, String)> = match &existing {
        Some((_, s)) => Some((
            s.def.clone(),
            s.def
                .canonical_json()
                .map_err(|e| results_err(StoreError::from(e).into()))?,
        )),
        None => None,
    };
    let mut opened: Vec<(ShardId, PathBuf, Store, i64)> = Vec::new();
    let mut incomplete = Vec::new();
    for (id, path) in &files {
        let store = Store::open_read_only(path).map_err(|e| damaged(path, e))?;
        let sweeps = store.sweeps().map_err(|e| damaged(path, e))?;
        let [s] = sweeps.as_slice() else {
            return Err(damaged(
                path,
                format!("it holds {} sweeps, a shard holds one", sweeps.len()),
            ));
        };
        let json = s.def.canonical_json().map_err(|e| damaged(path, e))?;
        match &reference {
            Some((_, r)) if *r != json => {
                return Err(MergeError::Mismatch(format!(
                    "{} is of another sweep than {}: shards of different sweeps are not merged \
                     (were the sweep flags changed? use a new --dir for a new sweep)",
                    path.display(),
                    if existing.is_some() {
                        results.display().to_string()
                    } else {
                        "the other shards".to_string()
                    }
                )))
            }
            Some(_) => {}
            None => reference = Some((s.def.clone(), json)),
        }
        let total = s.def.grid.len();
        let mut stored = 0;
        let mut stray = None;
        store
            .for_each_seed(s.id, round, |i, _| {
                stored += 1;
                if i >= total || !id.has(i) {
                    stray = Some(i);
                }
            })
            .map_err(|e| damaged(path, e))?;
        if let Some(i) = stray {
            return Err(damaged(
                path,
                format!("it holds point {i}, which is not shard {id}'s"),
            ));
        }
        let expected = id.count(total);
        if stored < expected {
            incomplete.push((id.k, stored, expected));
        }
        opened.push((*id, path.clone(), store, s.id));
    }
    let missing: Vec<usize> = match n {
        Some(n) => (0..n)
            .filter(|k| !files.contains_key(&ShardId { k: *k, n }))
            .collect(),
        None => Vec::new(),
    };
    let Some((def, _)) = reference else {
        // No shard and no results: nothing is known yet.
        return Ok(MergeReport {
            round,
            shards: n,
            missing,
            incomplete,
            merged: false,
            already_merged: false,
            total: 0,
            improved: None,
            next: Next::Shards,
            results,
        });
    };
    let total = def.grid.len();
    let cap = max_rounds_of(&def).ok_or_else(|| {
        MergeError::Mismatch(format!(
            "the sweep's strategy names no round cap: `{}`",
            def.strategy
        ))
    })?;
    let report = |merged, already, improved, next, missing: Vec<usize>, incomplete| MergeReport {
        round,
        shards: n,
        missing,
        incomplete,
        merged,
        already_merged: already,
        total,
        improved,
        next,
        results: results.clone(),
    };
    // Already merged (a rerun after a successful merge): say what follows.
    if let Some((store, s)) = &existing {
        match merged_state(store, s.id, total).map_err(|e| results_err(e.into()))? {
            // Complete: a merge of its last round or of a round never needed changes nothing.
            Merged::Complete { rounds, cap_hit } => {
                return Ok(report(
                    false,
                    true,
                    None,
                    Next::Done { rounds, cap_hit },
                    missing,
                    incomplete,
                ))
            }
            Merged::Round { round: r, improved } if r >= round => {
                let improved = (r == round).then_some(improved);
                return Ok(report(
                    false,
                    true,
                    improved,
                    after(r, improved.unwrap_or(1), cap),
                    missing,
                    incomplete,
                ));
            }
            Merged::Round { round: r, .. } if round > 0 && r == round - 1 => {}
            _ if round == 0 => {}
            _ => {
                return Err(MergeError::NotReady(format!(
                    "{} does not hold round {} complete: merge it before round {round}",
                    results.display(),
                    round - 1
                )))
            }
        }
    } else if round > 0 {
        return Err(MergeError::NotReady(format!(
            "{} does not exist: merge round 0 first",
            results.display()
        )));
    }
    if n.is_none() || !missing.is_empty() || !incomplete.is_empty() || options.dry_run {
        return Ok(report(false, false, None, Next::Shards, missing, incomplete));
    }
    // Whether the round ends the sweep: from the shards' own counts, before anything is written.
    let mut improved = 0;
    for (_, path, shard, sid) in &opened {
        improved += shard
            .seed_rounds(*sid)
            .map_err(|e| damaged(path, e))?
            .iter()
            .find(|c| c.round == round)
            .map_or(0, |c| c.improved);
    }
    let next = after(round, improved, cap);
    // The new results are written to a file of their own and renamed over the old ones: a
    // crash leaves the previous state, and the file is written once, in index order, with
    // no journal to replay and no dropped rows to vacuum.
    let temp = crate::atomic::temp_path(&results, "");
    let built = build(
        &temp,
        existing.as_ref().map(|(store, s)| (store, s.id)),
        &def,
        &opened,
        round,
        next,
        options,
    );
    let synced = built.and_then(|()| {
        std::fs::File::open(&temp)
            .and_then(|f| f.sync_all())
            .map_err(|source| MergeError::Io {
                path: temp.clone(),
                source,
            })
    });
    drop(existing);
    if let Err(e) = synced {
        remove_with_side_files(&temp);
        return Err(e);
    }
    crate::atomic::rename_into_place(&temp, &results).map_err(|source| MergeError::Io {
        path: results.clone(),
        source,
    })?;
    Ok(report(true, false, Some(improved), next, Vec::new(), Vec::new()))
}

/// Rows read from the shards and written at a time (a batch holds at most this many states).
const BATCH: usize = 512;

/// Writes the results after round `round` into the new file `temp`: the sweep (copied from
/// the previous results, if any), the round's states unless the sweep ends (then its points,
/// as a local run's finish writes them, and its states only with `keep_seeds`).
fn build(
    temp: &Path,
    previous: Option<(&Store, i64)>,
    def: &SweepDef,
    shards: &[(ShardId, PathBuf, Store, i64)],
    round: u32,
    next: Next,
    options: &MergeOptions,
) -> Result<(), MergeError> {
    let results_err = |e: StoreError| MergeError::Results {
        path: temp.to_path_buf(),
        source: e.into(),
    };
    let mut st = Store::open(temp).map_err(results_err)?;
    st.begin_bulk_load(64).map_err(results_err)?;
    let total = def.grid.len();
    let done = matches!(next, Next::Done { .. });
    let seeds = !done || options.keep_seeds;
    // Where a test asks the merge to stop: after this many shards' worth of rows.
    let stop = options
        .stop_after_shards
        .filter(|&s| s < shards.len())
        .map(|s| s * total / shards.len().max(1));
    st.in_transaction(|st| -> Result<(), MergeError> {
        let rid = match previous {
            Some((from, id)) => {
                st.copy_sweep(from, id).map_err(results_err)?;
                id
            }
            None => st.sweep_id(def).map_err(results_err)?,
        };
        let mut batch = Vec::with_capacity(BATCH);
        for lo in (0..total).step_by(BATCH) {
            if stop.is_some_and(|s| lo >= s) {
                return Err(MergeError::Interrupted);
            }
            let hi = (lo + BATCH).min(total);
            batch.clear();
            for (_, path, shard, sid) in shards {
                shard
                    .for_each_raw_seed_in(*sid, round, lo..hi, |raw| {
                        batch.push((raw, path));
                        Ok(())
                    })
                    .map_err(|e| damaged(path, e))?;
            }
            batch.sort_by_key(|(raw, _)| raw.index);
            // Every point of the range exactly once (the checks before saw each shard hold
            // only its own points; this sees them all together).
            if let Some(w) = batch.windows(2).find(|w| w[0].0.index == w[1].0.index) {
                return Err(damaged(
                    w[1].1,
                    format!("point {} of round {round} is in two shards", w[1].0.index),
                ));
            }
            if batch.len() != hi - lo {
                return Err(MergeError::Mismatch(format!(
                    "round {round}: {} of the {} points {lo}..{hi} in the shards",
                    batch.len(),
                    hi - lo
                )));
            }
            for (raw, path) in &batch {
                if seeds {
                    st.put_raw_seed(rid, round, raw).map_err(results_err)?;
                }
                if done {
                    let record = point_record(&def.grid, raw.decode(round).map_err(|e| damaged(path, e))?)
                        .map_err(|e| damaged(path, e))?;
                    st.put_point(rid, &record).map_err(results_err)?;
                }
            }
        }
        if stop.is_some() {
            return Err(MergeError::Interrupted);
        }
        if let Next::Done { rounds, cap_hit } = next {
            st.set_rounds(rid, rounds, cap_hit).map_err(results_err)?;
        }
        Ok(())
    })?;
    st.use_rollback_journal().map_err(results_err)?;
    Ok(())
}

/// A point's result from its state after the last round, exactly as a local run's finish
/// ([`crate::sweep`]) stores it: the best of each model without its optimizer point, and the
/// utility of the two.
fn point_record(grid: &crate::grid::Grid, s: SeedRecord) -> Result<PointRecord, StoreError> {
    let point = grid
        .point(s.index)
        .ok_or_else(|| StoreError::BadRecord(format!("point {} is not of the grid", s.index)))?;
    let strip = |mut m: ModelOutcome| {
        if let Some(g) = m.solution.as_mut() {
            g.raw = gait::RawPoint::default();
        }
        m
    };
    let (aslip, aaslip) = (strip(s.aslip), strip(s.aaslip));
    Ok(PointRecord {
        index: s.index,
        values: point.values,
        utility_percent: gait::utility_percent(aslip.converged_cot(), aaslip.converged_cot()),
        aslip,
        aaslip,
    })
}

/// `path` with `suffix` appended to its name (SQLite's side files: `-wal`, `-shm`, `-journal`).
fn side_file(path: &Path, suffix: &str) -> PathBuf {
    let mut p = path.as_os_str().to_owned();
    p.push(suffix);
    PathBuf::from(p)
}

/// Removes a store file and its journal side files (a merge's unfinished results).
fn remove_with_side_files(path: &Path) {
    for suffix in ["", "-journal", "-wal", "-shm"] {
        let _ = std::fs::remove_file(side_file(path, suffix));
    }
}

/// A store error of the results' transaction itself (its begin or commit).
impl From<StoreError> for MergeError {
    fn from(e: StoreError) -> Self {
        MergeError::Results {
            path: PathBuf::from(RESULTS_FILE),
            source: e.into(),
        }
    }
}
