//! Merging the shards of a round into a sweep directory's results: `aaslip merge --dir D
//! --round R`.
//!
//! The merge checks before it changes anything: every shard file of the round present, each
//! of the same sweep definition (and the results' own, if any), each holding exactly its own
//! points (grid index `K` modulo `N`) of the round, so that every grid point is present exactly
//! once. Missing or incomplete shards are listed and nothing is merged. Then, in one SQLite
//! transaction on `D/results.sqlite` (a crash mid-merge leaves the previous state), the round's
//! states are copied byte for byte, the previous round's are dropped, and, if the round ends
//! the sweep (no point improved by more than [`crate::sweep::IMPROVEMENT`] in a round ≥ 1, or
//! the round cap), the best of each model is written to `points`, exactly as a local run
//! finishes: the results then equal a local run's.

use crate::progress::Silent;
use crate::shard::{round_dir, ShardId, RESULTS_FILE};
use crate::store::{Store, StoreError, SweepDef};
use crate::sweep::{finish, max_rounds_of, SweepError};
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
    /// Stopped inside the merge's transaction, as asked by [`MergeOptions::stop_after_shards`].
    #[error("merge stopped after copying the requested number of shards")]
    Interrupted,
}

/// How to merge (for tests of interruption).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MergeOptions {
    /// The shard count the round must have (otherwise taken from the files).
    pub shards: Option<usize>,
    /// Fail inside the transaction after copying this many shards (nothing is merged).
    pub stop_after_shards: Option<usize>,
    /// Only check and report (what `aaslip slurm status` shows): nothing is written.
    pub dry_run: bool,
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
    drop(existing);
    let mut store = Store::open(&results).map_err(|e| results_err(e.into()))?;
    let (next, improved) = store.in_transaction(|st| -> Result<(Next, usize), MergeError> {
        let rid = st.sweep_id(&def).map_err(|e| results_err(e.into()))?;
        for (copied, (_, path, shard, sid)) in opened.iter().enumerate() {
            if options.stop_after_shards == Some(copied) {
                return Err(MergeError::Interrupted);
            }
            let mut dup = None;
            shard
                .for_each_raw_seed(*sid, round, |raw| {
                    if !st.put_raw_seed(rid, round, &raw)? {
                        dup = Some(raw.index);
                    }
                    Ok(())
                })
                .map_err(|e| damaged(path, e))?;
            if let Some(i) = dup {
                return Err(damaged(
                    path,
                    format!("point {i} of round {round} is in two shards"),
                ));
            }
        }
        let count = st
            .seed_rounds(rid)
            .map_err(|e| results_err(e.into()))?
            .into_iter()
            .find(|c| c.round == round);
        let Some(c) = count.filter(|c| c.points == total) else {
            return Err(MergeError::Mismatch(format!(
                "round {round}: {} of {total} points after the merge",
                count.map_or(0, |c| c.points)
            )));
        };
        st.drop_seeds_before(rid, round)
            .map_err(|e| results_err(e.into()))?;
        let next = after(round, c.improved, cap);
        if let Next::Done { rounds, cap_hit } = next {
            st.set_rounds(rid, rounds, cap_hit)
                .map_err(|e| results_err(e.into()))?;
            finish(st, &def.grid, rid, round, &Silent).map_err(results_err)?;
            st.clear_seeds(rid).map_err(|e| results_err(e.into()))?;
        }
        Ok((next, c.improved))
    })?;
    store.reclaim().map_err(|e| results_err(e.into()))?;
    // Shards on other machines read the results next: leave no WAL behind.
    store.use_rollback_journal().map_err(|e| results_err(e.into()))?;
    Ok(report(true, false, Some(improved), next, Vec::new(), Vec::new()))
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
