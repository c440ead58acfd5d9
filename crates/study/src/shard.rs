//! One round of one shard of a sweep, for running a sweep on many machines (a Slurm array task,
//! a Kubernetes indexed Job, GNU parallel): `aaslip sweep … --shard K/N --round R --dir D`.
//!
//! Shard `K` of `N` computes the points whose grid index is `K` modulo `N` (interleaved, so
//! that the costly points of a band, which sit together on the grid, spread over the shards).
//! Round 0 needs nothing; round `R ≥ 1` reads round `R − 1`'s merged states from
//! `D/results.sqlite` ([`crate::merge`]), exactly what a local run's round `R` reads, so the
//! merged rounds equal a local run's. Each shard writes its own store,
//! `D/round-R/shard-K-of-N.sqlite`, one transaction per point: a killed task loses only its
//! points in flight, and its rerun (a requeue) resumes and gives the same states.

use crate::progress::Progress;
use crate::store::{Store, StoreError, SweepDef};
use crate::sweep::{run_round_io, RoundIo, RunOptions, SweepError, SweepSpec};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::AtomicUsize;

/// The merged results' file in a sweep's directory.
pub const RESULTS_FILE: &str = "results.sqlite";

/// Most shards of a sweep.
pub const MAX_SHARDS: usize = 100_000;

/// Shard `k` of `n` (from 0, as Slurm's array index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardId {
    /// This shard, `0 ≤ k < n`.
    pub k: usize,
    /// How many shards.
    pub n: usize,
}

impl ShardId {
    /// Whether grid point `index` belongs to this shard.
    pub fn has(&self, index: usize) -> bool {
        index % self.n == self.k
    }

    /// How many of a grid's `total` points this shard has.
    pub fn count(&self, total: usize) -> usize {
        if self.k >= total {
            0
        } else {
            (total - self.k).div_ceil(self.n)
        }
    }

    /// The shard's file in `dir` for `round`.
    pub fn path(&self, dir: &Path, round: u32) -> PathBuf {
        round_dir(dir, round).join(format!("shard-{}-of-{}.sqlite", self.k, self.n))
    }

    /// The shard whose file name this is (`shard-K-of-N.sqlite`).
    pub fn from_file_name(name: &str) -> Option<ShardId> {
        let (k, n) = name
            .strip_prefix("shard-")?
            .strip_suffix(".sqlite")?
            .split_once("-of-")?;
        let id = ShardId {
            k: k.parse().ok()?,
            n: n.parse().ok()?,
        };
        (id.k < id.n && id.n <= MAX_SHARDS && id.to_file_name() == name).then_some(id)
    }

    fn to_file_name(self) -> String {
        format!("shard-{}-of-{}.sqlite", self.k, self.n)
    }
}

impl fmt::Display for ShardId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for ShardId {
    type Err = String;

    /// Parses `K/N` with `0 ≤ K < N ≤` [`MAX_SHARDS`].
    fn from_str(text: &str) -> Result<Self, String> {
        let bad = || format!("`{text}`: expected K/N with 0 <= K < N <= {MAX_SHARDS}");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n) = (
            k.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if n == 0 || k >= n || n > MAX_SHARDS {
            return Err(bad());
        }
        Ok(ShardId { k, n })
    }
}

/// The folder of a round's shard files.
pub fn round_dir(dir: &Path, round: u32) -> PathBuf {
    dir.join(format!("round-{round}"))
}

/// What can go wrong running a shard.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// The sweep failed (a store, a solve set-up).
    #[error(transparent)]
    Sweep(#[from] SweepError),
    /// The previous round is not merged yet.
    #[error("{0}")]
    NotReady(String),
    /// A file in the directory holds another sweep.
    #[error("{0}")]
    OtherSweep(String),
    /// The directory could not be made.
    #[error("cannot create {path}: {source}")]
    Io {
        /// The folder.
        path: String,
        /// What the system said.
        source: std::io::Error,
    },
}

impl From<StoreError> for ShardError {
    fn from(e: StoreError) -> Self {
        ShardError::Sweep(SweepError::Store(e))
    }
}

/// What a shard run found or did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardOutcome {
    /// The shard's points of the round are stored in its file (`computed` of them by this run).
    Done {
        /// The shard's file.
        path: PathBuf,
        /// The shard's points.
        points: usize,
        /// Points computed by this run (the others were there already).
        computed: usize,
    },
    /// The round is already merged into the results (a late requeue): nothing to do.
    AlreadyMerged,
    /// The sweep is complete after `rounds` rounds: nothing to do.
    Complete {
        /// Rounds after round 0 the sweep ran.
        rounds: u32,
    },
}

/// The id of the sweep `def` in `store`, which must hold no other sweep.
pub(crate) fn only_sweep(store: &Store, def: &SweepDef, what: &Path) -> Result<Option<i64>, ShardError> {
    let json = def.canonical_json().map_err(StoreError::from)?;
    let mut found = None;
    for s in store.sweeps()? {
        if s.def.canonical_json().map_err(StoreError::from)? == json {
            found = Some(s.id);
        } else {
            return Err(ShardError::OtherSweep(format!(
                "{} holds another sweep (`{}`, a different definition): use another --dir for this sweep",
                what.display(),
                s.def.label
            )));
        }
    }
    Ok(found)
}

/// Where the merged results of `dir` are for round `round` of `def`: `Ok(None)` when round
/// `round − 1` is merged (or `round` is 0 and nothing is), else what the shard should report.
fn results_state(
    dir: &Path,
    def: &SweepDef,
    round: u32,
) -> Result<Result<Option<Store>, ShardOutcome>, ShardError> {
    let path = dir.join(RESULTS_FILE);
    if !path.exists() {
        if round == 0 {
            return Ok(Ok(None));
        }
        return Err(ShardError::NotReady(format!(
            "round {round} reads round {} from {}, which does not exist yet: merge round {} first \
             (`aaslip merge --dir {} --round {}`)",
            round - 1,
            path.display(),
            round - 1,
            dir.display(),
            round - 1
        )));
    }
    let store = Store::open_read_only(&path)?;
    let Some(id) = only_sweep(&store, def, &path)? else {
        if round == 0 {
            return Ok(Ok(None));
        }
        return Err(ShardError::NotReady(format!(
            "{} has no round {} of this sweep",
            path.display(),
            round - 1
        )));
    };
    let info = store.sweep(id)?;
    if let Some(rounds) = info.rounds {
        return Ok(Err(ShardOutcome::Complete { rounds }));
    }
    let total = def.grid.len();
    let rounds = store.seed_rounds(id)?;
    if rounds.iter().any(|c| c.round >= round && c.points >= total) {
        return Ok(Err(ShardOutcome::AlreadyMerged));
    }
    if round == 0 {
        return Ok(Ok(None));
    }
    if rounds.iter().any(|c| c.round == round - 1 && c.points >= total) {
        return Ok(Ok(Some(store)));
    }
    Err(ShardError::NotReady(format!(
        "{} does not hold round {} of this sweep complete: merge it first (`aaslip merge --dir {} --round {}`)",
        path.display(),
        round - 1,
        dir.display(),
        round - 1
    )))
}

/// Computes (or resumes) round `round` of shard `shard` of the sweep `spec` in `dir`, with
/// `jobs` worker threads.
pub fn run_shard(
    dir: &Path,
    spec: &SweepSpec,
    shard: ShardId,
    round: u32,
    jobs: usize,
    progress: &dyn Progress,
    options: &RunOptions,
) -> Result<ShardOutcome, ShardError> {
    spec.validate()?;
    let def = spec.definition()?;
    if round > spec.max_rounds {
        return Err(ShardError::NotReady(format!(
            "round {round} is past the sweep's cap of {} rounds",
            spec.max_rounds
        )));
    }
    let mut read = match results_state(dir, &def, round)? {
        Ok(store) => store,
        Err(outcome) => return Ok(outcome),
    };
    let read_id = match read.as_ref() {
        Some(r) => only_sweep(r, &def, &dir.join(RESULTS_FILE))?,
        None => None,
    };
    let path = shard.path(dir, round);
    let folder = round_dir(dir, round);
    std::fs::create_dir_all(&folder).map_err(|source| ShardError::Io {
        path: folder.display().to_string(),
        source,
    })?;
    if !path.exists() {
        create_shard_file(&path, &def)?;
    }
    let mut store = Store::open(&path)?;
    only_sweep(&store, &def, &path)?;
    let id = store.sweep_id(&def)?;
    let total = spec.grid.len();
    let points = shard.count(total);
    let before = seeds_of(&store, id, round)?;
    progress.note(&format!(
        "shard {shard}, round {round} of sweep `{}`: {points} of {total} points, {before} already done",
        spec.label
    ));
    if before < points {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .build()
            .map_err(|e| SweepError::Threads {
                jobs,
                message: e.to_string(),
            })?;
        let has = move |i: usize| shard.has(i);
        let io = RoundIo {
            write: (&mut store, id),
            read: match (read.as_mut(), read_id) {
                (Some(r), Some(rid)) => Some((r, rid)),
                _ => None,
            },
            points: Some(&has),
        };
        run_round_io(io, spec, round, &pool, progress, options, &AtomicUsize::new(0))?;
    }
    let after = seeds_of(&store, id, round)?;
    if after != points {
        return Err(StoreError::BadRecord(format!(
            "{}: {after} points of round {round} stored, {points} expected",
            path.display()
        ))
        .into());
    }
    // The merge may run on another machine: leave no WAL behind.
    store.use_rollback_journal()?;
    Ok(ShardOutcome::Done {
        path,
        points,
        computed: after - before,
    })
}

/// Creates the shard file `path` holding sweep `def` and nothing else, under a temporary name
/// linked into place once initialised: a task killed while creating it leaves no empty or
/// half-made shard file for the merge to find.
fn create_shard_file(path: &Path, def: &SweepDef) -> Result<(), ShardError> {
    let temp = crate::atomic::temp_path(path, "");
    let made = Store::open(&temp).and_then(|store| {
        store.sweep_id(def)?;
        // Nodes read it over a network file system: no write-ahead log.
        store.use_rollback_journal()
    });
    if let Err(e) = made {
        // With its side files: SQLite may have made a write-ahead log before failing.
        for f in crate::atomic::store_files(&temp) {
            let _ = std::fs::remove_file(f);
        }
        return Err(e.into());
    }
    // A link, not a rename: it never replaces a file another run of the same shard made
    // meanwhile (and may be writing), it finds it there and uses it.
    let linked = std::fs::hard_link(&temp, path);
    let _ = std::fs::remove_file(&temp);
    match linked {
        Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => Err(ShardError::Io {
            path: path.display().to_string(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Points of `round` in a store's `seeds` for sweep `id`.
pub(crate) fn seeds_of(store: &Store, id: i64, round: u32) -> Result<usize, StoreError> {
    let mut n = 0;
    store.for_each_seed(id, round, |_, _| n += 1)?;
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_point_is_in_exactly_one_shard() {
        for total in [0, 1, 7, 64, 101] {
            for n in [1, 2, 3, 4, 7, 64, 200] {
                let shards: Vec<ShardId> = (0..n).map(|k| ShardId { k, n }).collect();
                for i in 0..total {
                    assert_eq!(
                        shards.iter().filter(|s| s.has(i)).count(),
                        1,
                        "point {i} of {total}, {n} shards"
                    );
                }
                assert_eq!(shards.iter().map(|s| s.count(total)).sum::<usize>(), total);
                for s in &shards {
                    assert_eq!(s.count(total), (0..total).filter(|&i| s.has(i)).count());
                }
                // Balanced: counts differ by at most one.
                let counts: Vec<usize> = shards.iter().map(|s| s.count(total)).collect();
                assert!(counts.iter().max().unwrap() - counts.iter().min().unwrap() <= 1);
            }
        }
    }

    #[test]
    fn shard_ids_parse_and_name_their_files() {
        let s: ShardId = "2/4".parse().unwrap();
        assert_eq!(s, ShardId { k: 2, n: 4 });
        assert_eq!(s.to_string(), "2/4");
        for bad in ["4/4", "1/0", "-1/4", "1", "a/b", "1/100001", ""] {
            assert!(bad.parse::<ShardId>().is_err(), "{bad}");
        }
        let p = s.path(Path::new("d"), 3);
        assert_eq!(p, Path::new("d/round-3/shard-2-of-4.sqlite"));
        let name = p.file_name().unwrap().to_str().unwrap();
        assert_eq!(ShardId::from_file_name(name), Some(s));
        for bad in [
            "shard-4-of-4.sqlite",
            "shard-02-of-4.sqlite",
            "shard-1-of-4.sqlite-wal",
            "x.sqlite",
        ] {
            assert_eq!(ShardId::from_file_name(bad), None, "{bad}");
        }
    }
}
