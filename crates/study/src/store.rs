//! The results store: one SQLite file holding any number of sweeps.
//!
//! - `sweeps`: one row per distinct sweep definition, keyed by its canonical JSON (which includes
//!   the grid, every fixed setting and the tool version), so a different sweep written into the
//!   same file becomes a separate sweep and results never mix. Once a sweep is complete it also
//!   holds how many rounds it ran and whether it stopped at the round cap.
//! - `points`: one row per finished grid point (the best of each model over all rounds), each
//!   committed in its own transaction; trajectories are compact binary records ([`encode_gait`]).
//! - `seeds`: while a sweep runs, one row per grid point and round: the round's best of each
//!   model with the optimizer point neighbours warm-start from. Only the rounds still needed are
//!   kept, and all are dropped when the sweep is complete (unless asked to keep them).
//!
//! The file is in WAL mode with `synchronous = NORMAL`: a killed process (even `kill -9`) loses
//! at most the transactions it had not committed, that is, the points in flight, and never
//! corrupts the file. A busy timeout lets several processes share one file. New files have
//! `auto_vacuum = INCREMENTAL`, and pages freed by dropped seeds are returned to the system.
//!
//! The layout has a version (`PRAGMA user_version`, [`SCHEMA_VERSION`]). An older file is brought
//! up to date by the [`MIGRATIONS`] in order, each one step in its own transaction; a newer file,
//! or a file with tables but no version, is refused ([`StoreError::SchemaVersion`]).

use crate::grid::{Grid, ParamName};
use gait::{Family, KnotRecord, RawPoint, SolvedGait};
use rusqlite::types::{FromSql, FromSqlError, FromSqlResult, ValueRef};
use rusqlite::{
    named_params, params, Connection, OptionalExtension, ToSql, Transaction, TransactionBehavior,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::Duration;

/// Version of the table layout this tool writes; older files are migrated, newer ones refused.
pub const SCHEMA_VERSION: i64 = 3;

/// Page size of new files, in bytes.
const PAGE_SIZE: i64 = 1024;

/// How long a writer waits for another process holding the file.
const BUSY_TIMEOUT: Duration = Duration::from_secs(60);

/// Most distinct optima kept per point and model (the lowest CoTs); the count saturates there.
pub const MAX_OPTIMA: usize = 16;

/// Relative CoT difference above which two optima are distinct.
pub const DISTINCT_OPTIMA: f64 = 1e-6;

/// What can go wrong with the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// SQLite reported an error.
    #[error("results store: {0}")]
    Sqlite(#[from] rusqlite::Error),
    /// Stored JSON did not parse.
    #[error("results store: bad stored JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The file was written by an incompatible version of the tool.
    #[error("results store has schema version {found}, this tool reads and writes version {expected}{}",
        if *found > *expected { " (written by a newer tool)" } else if *found >= 1 { " (written by an older version of this tool: `aaslip migrate --db FILE`, or any command that writes the store, upgrades it)" } else { " (not a store this tool can migrate)" })]
    SchemaVersion {
        /// Version in the file.
        found: i64,
        /// Version this tool writes ([`SCHEMA_VERSION`]).
        expected: i64,
    },
    /// No sweep with this id.
    #[error("results store has no sweep {0}")]
    NoSuchSweep(i64),
    /// The file is not a results store (empty, or another SQLite file); it was not changed.
    #[error("not an aaslip results store ({0}); the file was left unchanged")]
    NotAStore(String),
    /// Reading the file needs write access that is missing.
    #[error("results store: {0}")]
    NeedsWrite(String),
    /// A stored binary record is malformed.
    #[error("results store: bad stored record: {0}")]
    BadRecord(String),
}

/// Everything that determines a sweep's results; its canonical JSON is the sweep's key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepDef {
    /// Name and version of the tool that computes the points, e.g. `aaslip 0.1.0`.
    pub tool: String,
    /// A short name for people (not part of what makes sweeps differ in results, but part of the
    /// key, so that `reproduce` keeps its figures' sweeps apart from the user's).
    pub label: String,
    /// The varied parameters.
    pub grid: Grid,
    /// The value of every parameter that is not varied.
    pub fixed: BTreeMap<ParamName, f64>,
    /// All other solve settings (discretization, solver options, …) as plain JSON.
    pub settings: serde_json::Value,
    /// How each point is started (cold, warm from neighbours, …), so a change of strategy makes a
    /// new sweep.
    pub strategy: String,
}

impl SweepDef {
    /// The canonical JSON text: object keys sorted at every level, shortest round-trip floats.
    pub fn canonical_json(&self) -> Result<String, serde_json::Error> {
        Ok(canonical(serde_json::to_value(self)?).to_string())
    }

    /// Value of `name` at a grid point with varied `values`.
    pub fn value_at(&self, name: ParamName, values: &[(ParamName, f64)]) -> Option<f64> {
        values
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
            .or_else(|| self.fixed.get(&name).copied())
    }
}

/// `true` if SQLite could not open or read the file's WAL side files (a read-only folder).
fn is_cannot_open(e: &rusqlite::Error) -> bool {
    use rusqlite::ErrorCode;
    matches!(
        e.sqlite_error_code(),
        Some(ErrorCode::CannotOpen | ErrorCode::ReadOnly)
    )
}

/// Rebuilds `value` with every object's keys sorted (independent of serde_json's map features)
/// and −0 written as 0, so that equal settings always give the same key.
fn canonical(value: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match value {
        Value::Number(n) if n.as_f64() == Some(0.0) && n.is_f64() => Value::from(0.0),
        Value::Object(map) => {
            let sorted: BTreeMap<String, Value> = map.into_iter().map(|(k, v)| (k, canonical(v))).collect();
            Value::Object(sorted.into_iter().collect())
        }
        Value::Array(items) => Value::Array(items.into_iter().map(canonical).collect()),
        other => other,
    }
}

/// One distinct local optimum seen at a point for one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Optimum {
    /// Its cost of transport (the lowest seen among the solves within [`DISTINCT_OPTIMA`]).
    pub cot: f64,
    /// Its gait family (`None` only for optima migrated from a version 1 store that kept no
    /// solution of them).
    pub family: Option<Family>,
    /// The start that found it (see [`ModelOutcome::start`]).
    pub start: String,
    /// The round that found it.
    pub round: u32,
}

/// Adds `new` to `optima` (sorted by CoT, at most [`MAX_OPTIMA`]): an optimum within
/// [`DISTINCT_OPTIMA`] (relative) of one already there merges into it, the lower CoT kept; ties
/// keep the one already there.
pub fn add_optimum(optima: &mut Vec<Optimum>, new: Optimum) {
    if !new.cot.is_finite() {
        return;
    }
    let same = |a: f64, b: f64| (a - b).abs() <= DISTINCT_OPTIMA * a.abs().min(b.abs());
    if let Some(k) = optima.iter().position(|o| same(o.cot, new.cot)) {
        if new.cot < optima[k].cot {
            optima[k] = new;
        }
    } else {
        optima.push(new);
    }
    optima.sort_by(|a, b| a.cot.total_cmp(&b.cot));
    optima.truncate(MAX_OPTIMA);
}

/// The outcome for one model (ASLIP or AASLIP) at one grid point: its best solve over every start
/// and round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelOutcome {
    /// Solver status of the kept solution.
    pub status: nlp::Status,
    /// Cost of transport of the kept solution (`None` if no start produced one).
    pub cot: Option<f64>,
    /// Iterations of the kept solve.
    pub iterations: u64,
    /// Seconds spent on this model over all starts and rounds.
    pub seconds: f64,
    /// The start that found the kept optimum (`None` unless it is an optimum): a cold guess's
    /// name (`cold:standard`, `cold:grounded`, `cold:aerial`), `from-aslip` / `from-aaslip` (this point's other model),
    /// `neighbour:<axis>-` / `neighbour:<axis>+` (the lower / upper neighbour on that axis).
    pub start: Option<String>,
    /// The round that found the kept optimum (`None` unless it is an optimum).
    pub round: Option<u32>,
    /// The kept optimum's gait family (`None` unless it is an optimum).
    pub family: Option<Family>,
    /// The distinct optima seen, lowest CoT first (the kept one first).
    pub optima: Vec<Optimum>,
    /// The kept solution, with its per-knot trajectory (read only on request).
    #[serde(skip)]
    pub solution: Option<SolvedGait>,
}

impl ModelOutcome {
    /// `true` if the kept solution is an optimum.
    pub fn is_optimal(&self) -> bool {
        self.status.is_optimal() && self.cot.is_some()
    }

    /// The kept cost of transport if it is an optimum, else `None`.
    pub fn converged_cot(&self) -> Option<f64> {
        self.cot.filter(|_| self.is_optimal())
    }

    /// The lowest CoT of an optimum other than the kept one, if several were seen.
    pub fn runner_up(&self) -> Option<f64> {
        self.optima.get(1).map(|o| o.cot)
    }
}

/// One finished grid point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    /// Stable grid index.
    pub index: usize,
    /// Values of the varied parameters, in axis order.
    pub values: Vec<(ParamName, f64)>,
    /// The model without ankle.
    pub aslip: ModelOutcome,
    /// The model with ankle.
    pub aaslip: ModelOutcome,
    /// Ankle utility in percent from the two kept optima (`None` unless both are optima).
    pub utility_percent: Option<f64>,
}

impl PointRecord {
    /// `true` if either model has more than one distinct optimum here.
    pub fn several_optima(&self) -> bool {
        self.aslip.optima.len() > 1 || self.aaslip.optima.len() > 1
    }
}

/// One grid point's state after one round of a running sweep (a row of `seeds`).
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRecord {
    /// Stable grid index.
    pub index: usize,
    /// The round.
    pub round: u32,
    /// The ASLIP's best so far; its solution (when read with gaits) carries the optimizer point.
    pub aslip: ModelOutcome,
    /// The AASLIP's best so far, likewise.
    pub aaslip: ModelOutcome,
    /// Some model's best improved in this round by more than the sweep's threshold (always for
    /// round 0).
    pub improved: bool,
    /// Which models' best solutions were replaced in this round (ASLIP, AASLIP): their
    /// neighbours' starts change in the next round.
    pub changed: [bool; 2],
}

/// A row of `seeds` as stored, for copying between files without decoding it.
#[derive(Debug, Clone, PartialEq)]
pub struct RawSeed {
    /// Stable grid index.
    pub index: usize,
    /// Both models' outcomes without solutions (JSON).
    pub state: String,
    /// Some model improved in the round.
    pub improved: bool,
    /// Which models' best was replaced (bit 0 ASLIP, bit 1 AASLIP).
    pub changed: i64,
    /// The ASLIP's solution (a compact record), if any.
    pub gait_aslip: Option<Vec<u8>>,
    /// The AASLIP's solution, likewise.
    pub gait_aaslip: Option<Vec<u8>>,
}

impl RawSeed {
    /// The state this row holds, as [`Store::seed`] reads it (solutions with their optimizer
    /// points, where stored).
    pub fn decode(&self, round: u32) -> Result<SeedRecord, StoreError> {
        let (mut aslip, mut aaslip): (ModelOutcome, ModelOutcome) = {
            let s: SeedStateOwned = serde_json::from_str(&self.state)?;
            (s.aslip, s.aaslip)
        };
        aslip.solution = self.gait_aslip.as_deref().map(decode_gait).transpose()?;
        aaslip.solution = self.gait_aaslip.as_deref().map(decode_gait).transpose()?;
        Ok(SeedRecord {
            index: self.index,
            round,
            aslip,
            aaslip,
            improved: self.improved,
            changed: [self.changed & 1 != 0, self.changed & 2 != 0],
        })
    }
}

/// A round's progress in `seeds`: how many points it holds, and how many improved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RoundCount {
    /// The round.
    pub round: u32,
    /// Points stored for it.
    pub points: usize,
    /// Of them, points that improved.
    pub improved: usize,
}

/// A sweep held in the store.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepInfo {
    /// Row id.
    pub id: i64,
    /// The definition.
    pub def: SweepDef,
    /// When it was first created (UTC, ISO 8601).
    pub created: String,
    /// How many points are finished.
    pub finished: usize,
    /// Rounds after round 0 the complete sweep ran (`None` until complete, and for sweeps of a
    /// version 1 store, which had no rounds).
    pub rounds: Option<u32>,
    /// The complete sweep stopped at its round cap while still improving.
    pub round_cap_hit: bool,
}

/// An open results file.
pub struct Store {
    conn: Connection,
}

impl std::fmt::Debug for Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Store").field("path", &self.conn.path()).finish()
    }
}

/// One step of the layout: from version `to − 1` to `to`, run in one transaction. Adding a table
/// later is one more entry.
pub struct Migration {
    /// The version this step produces.
    pub to: i64,
    /// What it does.
    pub apply: fn(&Transaction<'_>) -> Result<(), StoreError>,
}

/// Every step from an empty file to [`SCHEMA_VERSION`], in order.
pub const MIGRATIONS: &[Migration] = &[
    Migration {
        to: 1,
        apply: create_v1,
    },
    Migration {
        to: 2,
        apply: migrate_v1_to_v2,
    },
    Migration {
        to: 3,
        apply: crate::refined::create_tables,
    },
];

/// The version 1 layout (sweeps, points with JSON trajectories, JSON seeds).
fn create_v1(tx: &Transaction<'_>) -> Result<(), StoreError> {
    tx.execute_batch(
        "
CREATE TABLE sweeps (
    id          INTEGER PRIMARY KEY,
    definition  TEXT NOT NULL UNIQUE,
    label       TEXT NOT NULL,
    created     TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE TABLE points (
    sweep_id                INTEGER NOT NULL REFERENCES sweeps(id),
    grid_index              INTEGER NOT NULL,
    params                  TEXT NOT NULL,
    value0                  REAL,
    value1                  REAL,
    utility_percent         REAL,
    neighbour_index         INTEGER,
    disagree                INTEGER NOT NULL,
    status_aslip            TEXT NOT NULL,
    cot_aslip               REAL,
    iterations_aslip        INTEGER NOT NULL,
    seconds_aslip           REAL NOT NULL,
    start_aslip             TEXT NOT NULL,
    cot_aslip_cold          REAL,
    cot_aslip_neighbour     REAL,
    disagree_aslip          INTEGER NOT NULL,
    trajectory_aslip        TEXT,
    status_aaslip           TEXT NOT NULL,
    cot_aaslip              REAL,
    iterations_aaslip       INTEGER NOT NULL,
    seconds_aaslip          REAL NOT NULL,
    start_aaslip            TEXT NOT NULL,
    cot_aaslip_cold         REAL,
    cot_aaslip_neighbour    REAL,
    disagree_aaslip         INTEGER NOT NULL,
    trajectory_aaslip       TEXT,
    finished                TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (sweep_id, grid_index)
) WITHOUT ROWID;
CREATE TABLE seeds (
    sweep_id    INTEGER NOT NULL REFERENCES sweeps(id),
    grid_index  INTEGER NOT NULL,
    data        TEXT NOT NULL,
    PRIMARY KEY (sweep_id, grid_index)
) WITHOUT ROWID;
",
    )?;
    Ok(())
}

/// Version 2's `points`: per model the kept start, round, family and distinct optima; beside them
/// `trajectories`, the kept solutions as compact binary records (a table of their own, so that
/// reading points never reads trajectories, and rows pack into pages with little waste).
const POINTS_V2: &str = "
CREATE TABLE points (
    sweep_id            INTEGER NOT NULL REFERENCES sweeps(id),
    grid_index          INTEGER NOT NULL,
    params              TEXT NOT NULL,
    value0              REAL,
    value1              REAL,
    utility_percent     REAL,
    status_aslip        TEXT NOT NULL,
    cot_aslip           REAL,
    iterations_aslip    INTEGER NOT NULL,
    seconds_aslip       REAL NOT NULL,
    start_aslip         TEXT,
    round_aslip         INTEGER,
    family_aslip        TEXT,
    optima_aslip        TEXT NOT NULL,
    status_aaslip       TEXT NOT NULL,
    cot_aaslip          REAL,
    iterations_aaslip   INTEGER NOT NULL,
    seconds_aaslip      REAL NOT NULL,
    start_aaslip        TEXT,
    round_aaslip        INTEGER,
    family_aaslip       TEXT,
    optima_aaslip       TEXT NOT NULL,
    finished            TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (sweep_id, grid_index)
);
CREATE TABLE trajectories (
    sweep_id    INTEGER NOT NULL REFERENCES sweeps(id),
    grid_index  INTEGER NOT NULL,
    aslip       BLOB,
    aaslip      BLOB,
    PRIMARY KEY (sweep_id, grid_index)
);
CREATE TABLE seeds (
    sweep_id     INTEGER NOT NULL REFERENCES sweeps(id),
    round        INTEGER NOT NULL,
    grid_index   INTEGER NOT NULL,
    state        TEXT NOT NULL,
    improved     INTEGER NOT NULL,
    changed      INTEGER NOT NULL,
    gait_aslip   BLOB,
    gait_aaslip  BLOB,
    PRIMARY KEY (sweep_id, round, grid_index)
);
";

/// Version 1 → 2: sweeps gain their rounds; points are rewritten (kept starts become start words
/// and rounds, the cold and neighbour stages' CoTs become distinct optima, JSON trajectories
/// become compact records, read back bit for bit); version 1 seeds are dropped (a version 1
/// sweep's definition names the old strategy, so this tool never resumes it).
fn migrate_v1_to_v2(tx: &Transaction<'_>) -> Result<(), StoreError> {
    tx.execute_batch(
        "ALTER TABLE sweeps ADD COLUMN rounds INTEGER;
         ALTER TABLE sweeps ADD COLUMN round_cap_hit INTEGER NOT NULL DEFAULT 0;
         ALTER TABLE points RENAME TO points_v1;
         DROP TABLE seeds;",
    )?;
    tx.execute_batch(POINTS_V2)?;
    let mut read = tx.prepare(
        "SELECT sweep_id, grid_index, params, value0, value1, utility_percent, finished,
                status_aslip, cot_aslip, iterations_aslip, seconds_aslip, start_aslip,
                cot_aslip_cold, cot_aslip_neighbour, trajectory_aslip,
                status_aaslip, cot_aaslip, iterations_aaslip, seconds_aaslip, start_aaslip,
                cot_aaslip_cold, cot_aaslip_neighbour, trajectory_aaslip
         FROM points_v1 ORDER BY sweep_id, grid_index",
    )?;
    let mut write = tx.prepare(&format!(
        "INSERT INTO points (sweep_id, grid_index, params, value0, value1, utility_percent, finished, {}, {})
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16,
                 ?17, ?18, ?19, ?20, ?21, ?22, ?23)",
        ModelColumns::ASLIP.names().join(", "),
        ModelColumns::AASLIP.names().join(", "),
    ))?;
    let mut write_trajectories =
        tx.prepare("INSERT INTO trajectories (sweep_id, grid_index, aslip, aaslip) VALUES (?1, ?2, ?3, ?4)")?;
    let mut rows = read.query([])?;
    while let Some(r) = rows.next()? {
        let model = |base: usize| -> Result<ModelOutcome, StoreError> {
            let status = r.get::<_, StatusWord>(base)?.0;
            let cot: Option<f64> = r.get(base + 1)?;
            let word: String = r.get(base + 4)?;
            let (cold, neighbour): (Option<f64>, Option<f64>) = (r.get(base + 5)?, r.get(base + 6)?);
            let solution = match r.get::<_, Option<String>>(base + 7)? {
                Some(json) => Some(serde_json::from_str::<SolvedGait>(&json)?),
                None => None,
            };
            let optimal = status.is_optimal() && cot.is_some();
            // Version 1 kept starts: the cold stage (round 0) or the neighbour stage (round 1).
            let round = match word.as_str() {
                "cold" | "aslip" => Some(0),
                "neighbour" | "neighbour_aslip" => Some(1),
                _ => None,
            }
            .filter(|_| optimal);
            let family = solution.as_ref().filter(|_| optimal).map(SolvedGait::family);
            let mut optima = Vec::new();
            if let (Some(c), Some(round)) = (cot.filter(|_| optimal), round) {
                add_optimum(
                    &mut optima,
                    Optimum {
                        cot: c,
                        family,
                        start: word.clone(),
                        round,
                    },
                );
            }
            for (c, stage, round) in [(cold, "cold-stage", 0), (neighbour, "neighbour-stage", 1)] {
                if let Some(c) = c {
                    add_optimum(
                        &mut optima,
                        Optimum {
                            cot: c,
                            family: None,
                            start: stage.into(),
                            round,
                        },
                    );
                }
            }
            Ok(ModelOutcome {
                status,
                cot,
                iterations: r.get::<_, i64>(base + 2)? as u64,
                seconds: r.get(base + 3)?,
                start: round.map(|_| word),
                round,
                family,
                optima,
                solution,
            })
        };
        let (aslip, aaslip) = (model(7)?, model(15)?);
        let mut values: Vec<Box<dyn ToSql>> = Vec::with_capacity(23);
        for i in 0..7 {
            values.push(Box::new(r.get::<_, rusqlite::types::Value>(i)?));
        }
        for m in [&aslip, &aaslip] {
            values.extend(ModelColumns::values(m)?);
        }
        write.execute(rusqlite::params_from_iter(values.iter().map(|v| v.as_ref())))?;
        write_trajectories.execute(params![
            r.get::<_, i64>(0)?,
            r.get::<_, i64>(1)?,
            trajectory(&aslip),
            trajectory(&aaslip)
        ])?;
    }
    drop(rows);
    drop(read);
    drop(write);
    drop(write_trajectories);
    tx.execute_batch("DROP TABLE points_v1;")?;
    Ok(())
}

impl Store {
    /// Opens (creating if needed) the results file at `path`, migrating an older layout.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, StoreError> {
        Self::from_connection(Connection::open(path)?)
    }

    /// Opens an existing results file for reading only: nothing is ever written to it (no
    /// schema into an empty or foreign file, no WAL checkpoint), so it works on a read-only
    /// file, folder or mount. A WAL store whose folder is read-only and which has no `-shm`
    /// file is opened as immutable when it has no `-wal` file either (nothing is pending);
    /// otherwise SQLite needs write access to the folder, and the error says so.
    pub fn open_read_only(path: impl AsRef<Path>) -> Result<Self, StoreError> {
        let path = path.as_ref();
        match Self::read_only_connection(path, false) {
            Ok(store) => Ok(store),
            Err(StoreError::Sqlite(e)) if is_cannot_open(&e) => {
                let mut wal = path.as_os_str().to_owned();
                wal.push("-wal");
                let pending = std::fs::metadata(&wal).map(|m| m.len() > 0).unwrap_or(false);
                if pending {
                    return Err(StoreError::NeedsWrite(format!(
                        "cannot read it without write access to its folder: SQLite must create \
                         its shared-memory file to read the pending write-ahead log ({e})"
                    )));
                }
                Self::read_only_connection(path, true)
            }
            Err(e) => Err(e),
        }
    }

    fn read_only_connection(path: &Path, immutable: bool) -> Result<Self, StoreError> {
        use rusqlite::OpenFlags;
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = if immutable {
            let mut uri = String::from("file:");
            for &b in path.as_os_str().as_encoded_bytes() {
                if b.is_ascii() && !matches!(b, b'?' | b'#' | b'%') {
                    uri.push(char::from(b));
                } else {
                    uri.push_str(&format!("%{b:02X}"));
                }
            }
            Connection::open_with_flags(format!("{uri}?immutable=1"), flags | OpenFlags::SQLITE_OPEN_URI)?
        } else {
            Connection::open_with_flags(path, flags)?
        };
        conn.busy_timeout(BUSY_TIMEOUT)?;
        let tables: i64 = conn.query_row(
            "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN ('sweeps', 'points')",
            [],
            |r| r.get(0),
        )?;
        if tables < 2 {
            return Err(StoreError::NotAStore("it has no sweeps and points tables".into()));
        }
        let version: i64 = conn.pragma_query_value(None, "user_version", |r| r.get(0))?;
        if version != SCHEMA_VERSION {
            return Err(StoreError::SchemaVersion {
                found: version,
                expected: SCHEMA_VERSION,
            });
        }
        Ok(Self { conn })
    }

    /// A store in memory (for tests and dry runs).
    pub fn in_memory() -> Result<Self, StoreError> {
        Self::from_connection(Connection::open_in_memory()?)
    }

    fn from_connection(mut conn: Connection) -> Result<Self, StoreError> {
        conn.busy_timeout(BUSY_TIMEOUT)?;
        // Must precede the first table; on an existing file they change nothing without a VACUUM.
        if !has_tables(&conn)? {
            // Small pages: a point's trajectories (~6 KB) fill overflow pages and leave little
            // unused, where 4 KB pages would waste up to one page per point. (Before
            // auto_vacuum, which fixes the page size.)
            conn.pragma_update(None, "page_size", PAGE_SIZE)?;
            conn.pragma_update(None, "auto_vacuum", "INCREMENTAL")?;
        }
        // WAL: readers never block the writer, and a commit is atomic even under kill -9.
        conn.pragma_update_and_check(None, "journal_mode", "WAL", |_| Ok(()))?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.pragma_update(None, "foreign_keys", true)?;
        loop {
            // Immediate: a second process migrating the same file waits, then sees it done.
            let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
            let version: i64 = tx.pragma_query_value(None, "user_version", |r| r.get(0))?;
            let refuse = StoreError::SchemaVersion {
                found: version,
                expected: SCHEMA_VERSION,
            };
            if version == SCHEMA_VERSION {
                break;
            }
            if version > SCHEMA_VERSION || (version == 0 && has_tables(&tx)?) {
                return Err(refuse);
            }
            let Some(step) = MIGRATIONS.iter().find(|m| m.to == version + 1) else {
                return Err(refuse);
            };
            (step.apply)(&tx)?;
            tx.pragma_update(None, "user_version", step.to)?;
            tx.commit()?;
        }
        Ok(Self { conn })
    }

    /// The open connection, for the tables other modules keep beside the grid (`refined.rs`).
    pub(crate) fn conn(&self) -> &Connection {
        &self.conn
    }

    /// Bytes of the file's pages in use (page count minus free pages, times the page size).
    pub fn used_bytes(&self) -> Result<u64, StoreError> {
        let pragma = |name: &str| -> Result<i64, StoreError> {
            Ok(self.conn.pragma_query_value(None, name, |r| r.get(0))?)
        };
        let used = pragma("page_count")? - pragma("freelist_count")?;
        Ok((used.max(0) as u64) * pragma("page_size")? as u64)
    }

    /// Returns free pages to the system (where the file was created with incremental auto-vacuum).
    pub fn reclaim(&self) -> Result<(), StoreError> {
        // The pragma frees one page per row it returns: step it to the end.
        let mut stmt = self.conn.prepare("PRAGMA incremental_vacuum")?;
        let mut rows = stmt.query([])?;
        while rows.next()?.is_some() {}
        Ok(())
    }

    /// The id of the sweep with this definition, creating it if new.
    pub fn sweep_id(&self, def: &SweepDef) -> Result<i64, StoreError> {
        let json = def.canonical_json()?;
        self.conn.execute(
            "INSERT INTO sweeps (definition, label) VALUES (?1, ?2) ON CONFLICT (definition) DO NOTHING",
            params![json, def.label],
        )?;
        Ok(self
            .conn
            .query_row("SELECT id FROM sweeps WHERE definition = ?1", [json], |r| {
                r.get(0)
            })?)
    }

    /// The id of the sweep with this definition, if the store has it.
    pub fn find_sweep(&self, def: &SweepDef) -> Result<Option<i64>, StoreError> {
        let json = def.canonical_json()?;
        Ok(self
            .conn
            .query_row("SELECT id FROM sweeps WHERE definition = ?1", [json], |r| {
                r.get(0)
            })
            .optional()?)
    }

    /// Every sweep in the store, oldest first.
    pub fn sweeps(&self) -> Result<Vec<SweepInfo>, StoreError> {
        self.query_sweeps(None)
    }

    /// One sweep by id.
    pub fn sweep(&self, id: i64) -> Result<SweepInfo, StoreError> {
        self.query_sweeps(Some(id))?
            .pop()
            .ok_or(StoreError::NoSuchSweep(id))
    }

    fn query_sweeps(&self, id: Option<i64>) -> Result<Vec<SweepInfo>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT s.id, s.definition, s.created, (SELECT count(*) FROM points p WHERE p.sweep_id = s.id),
                    s.rounds, s.round_cap_hit
             FROM sweeps s WHERE ?1 IS NULL OR s.id = ?1 ORDER BY s.id",
        )?;
        let rows = stmt.query_map([id], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, String>(2)?,
                r.get::<_, i64>(3)?,
                r.get::<_, Option<i64>>(4)?,
                r.get::<_, bool>(5)?,
            ))
        })?;
        let mut out = Vec::new();
        for row in rows {
            let (id, json, created, finished, rounds, round_cap_hit) = row?;
            out.push(SweepInfo {
                id,
                def: serde_json::from_str(&json)?,
                created,
                finished: finished as usize,
                rounds: rounds.map(|r| r as u32),
                round_cap_hit,
            });
        }
        Ok(out)
    }

    /// Records that a sweep is complete after `rounds` rounds, and whether it hit the cap.
    pub fn set_rounds(&self, sweep: i64, rounds: u32, cap_hit: bool) -> Result<(), StoreError> {
        self.conn.execute(
            "UPDATE sweeps SET rounds = ?2, round_cap_hit = ?3 WHERE id = ?1",
            params![sweep, rounds, cap_hit],
        )?;
        Ok(())
    }

    /// Grid indices of the finished points of a sweep.
    pub fn finished_indices(&self, sweep: i64) -> Result<BTreeSet<usize>, StoreError> {
        let mut out = BTreeSet::new();
        self.for_each_finished(sweep, |i| {
            out.insert(i);
        })?;
        Ok(out)
    }

    /// Calls `f` with the grid index of every finished point of a sweep, in order.
    pub fn for_each_finished(&self, sweep: i64, mut f: impl FnMut(usize)) -> Result<(), StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT grid_index FROM points WHERE sweep_id = ?1 ORDER BY grid_index")?;
        let mut rows = stmt.query([sweep])?;
        while let Some(r) = rows.next()? {
            f(r.get::<_, i64>(0)? as usize);
        }
        Ok(())
    }

    /// How many points of a sweep are finished.
    pub fn finished_count(&self, sweep: i64) -> Result<usize, StoreError> {
        Ok(self
            .conn
            .query_row("SELECT count(*) FROM points WHERE sweep_id = ?1", [sweep], |r| {
                r.get::<_, i64>(0)
            })? as usize)
    }

    /// The rounds of a sweep held in `seeds`, lowest first.
    pub fn seed_rounds(&self, sweep: i64) -> Result<Vec<RoundCount>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT round, count(*), sum(improved) FROM seeds WHERE sweep_id = ?1 GROUP BY round ORDER BY round",
        )?;
        let rows = stmt.query_map([sweep], |r| {
            Ok(RoundCount {
                round: r.get::<_, i64>(0)? as u32,
                points: r.get::<_, i64>(1)? as usize,
                improved: r.get::<_, i64>(2)? as usize,
            })
        })?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    /// Calls `f(index, changed)` for every point of `round` in `seeds`, in order.
    pub fn for_each_seed(
        &self,
        sweep: i64,
        round: u32,
        mut f: impl FnMut(usize, [bool; 2]),
    ) -> Result<(), StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT grid_index, changed FROM seeds WHERE sweep_id = ?1 AND round = ?2 ORDER BY grid_index",
        )?;
        let mut rows = stmt.query(params![sweep, round])?;
        while let Some(r) = rows.next()? {
            let changed: i64 = r.get(1)?;
            f(r.get::<_, i64>(0)? as usize, [changed & 1 != 0, changed & 2 != 0]);
        }
        Ok(())
    }

    /// Stores a point's state after a round (committed at once). A state already there is kept:
    /// rounds are deterministic, so a second copy would be identical.
    pub fn put_seed(&self, sweep: i64, s: &SeedRecord) -> Result<(), StoreError> {
        let state = serde_json::to_string(&SeedState {
            aslip: &s.aslip,
            aaslip: &s.aaslip,
        })?;
        let gait = |m: &ModelOutcome| m.solution.as_ref().and_then(|g| encode_gait(g, true));
        self.conn.execute(
            "INSERT INTO seeds (sweep_id, round, grid_index, state, improved, changed, gait_aslip, gait_aaslip)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8) ON CONFLICT DO NOTHING",
            params![
                sweep,
                s.round,
                s.index as i64,
                state,
                s.improved,
                i64::from(s.changed[0]) | (i64::from(s.changed[1]) << 1),
                gait(&s.aslip),
                gait(&s.aaslip),
            ],
        )?;
        Ok(())
    }

    /// A point's state after `round`, if stored; its solutions (with optimizer points) only
    /// `with_gaits`.
    pub fn seed(
        &self,
        sweep: i64,
        round: u32,
        index: usize,
        with_gaits: bool,
    ) -> Result<Option<SeedRecord>, StoreError> {
        let row = self
            .conn
            .query_row(
                &format!(
                    "SELECT state, improved, changed, {} FROM seeds
                     WHERE sweep_id = ?1 AND round = ?2 AND grid_index = ?3",
                    if with_gaits {
                        "gait_aslip, gait_aaslip"
                    } else {
                        "NULL, NULL"
                    }
                ),
                params![sweep, round, index as i64],
                |r| {
                    Ok((
                        r.get::<_, String>(0)?,
                        r.get::<_, bool>(1)?,
                        r.get::<_, i64>(2)?,
                        r.get::<_, Option<Vec<u8>>>(3)?,
                        r.get::<_, Option<Vec<u8>>>(4)?,
                    ))
                },
            )
            .optional()?;
        let Some((state, improved, changed, gait_aslip, gait_aaslip)) = row else {
            return Ok(None);
        };
        let raw = RawSeed {
            index,
            state,
            improved,
            changed,
            gait_aslip,
            gait_aaslip,
        };
        raw.decode(round).map(Some)
    }

    /// Drops a sweep's seeds of rounds before `round` (they are no longer read), returning how
    /// many rows went, and returns the freed pages.
    pub fn drop_seeds_before(&self, sweep: i64, round: u32) -> Result<usize, StoreError> {
        let n = self.conn.execute(
            "DELETE FROM seeds WHERE sweep_id = ?1 AND round < ?2",
            params![sweep, round],
        )?;
        self.reclaim()?;
        Ok(n)
    }

    /// Drops every seed of a sweep and returns the freed pages.
    pub fn clear_seeds(&self, sweep: i64) -> Result<usize, StoreError> {
        let n = self
            .conn
            .execute("DELETE FROM seeds WHERE sweep_id = ?1", [sweep])?;
        self.reclaim()?;
        Ok(n)
    }

    /// Calls `f` with every row of `round` in `seeds`, as stored (bytes, not decoded), in index
    /// order: what a merge copies.
    pub fn for_each_raw_seed(
        &self,
        sweep: i64,
        round: u32,
        f: impl FnMut(RawSeed) -> Result<(), StoreError>,
    ) -> Result<(), StoreError> {
        self.for_each_raw_seed_in(sweep, round, 0..usize::MAX, f)
    }

    /// [`Store::for_each_raw_seed`] for the grid indices in `range` only (a merge reads its
    /// shards a range at a time, to write the results in index order).
    pub fn for_each_raw_seed_in(
        &self,
        sweep: i64,
        round: u32,
        range: std::ops::Range<usize>,
        mut f: impl FnMut(RawSeed) -> Result<(), StoreError>,
    ) -> Result<(), StoreError> {
        let mut stmt = self.conn.prepare_cached(
            "SELECT grid_index, state, improved, changed, gait_aslip, gait_aaslip FROM seeds
             WHERE sweep_id = ?1 AND round = ?2 AND grid_index >= ?3 AND grid_index < ?4 ORDER BY grid_index",
        )?;
        let bound = |i: usize| i64::try_from(i).unwrap_or(i64::MAX);
        let mut rows = stmt.query(params![sweep, round, bound(range.start), bound(range.end)])?;
        while let Some(r) = rows.next()? {
            let index: i64 = r.get(0)?;
            f(RawSeed {
                index: usize::try_from(index)
                    .map_err(|_| StoreError::BadRecord(format!("negative grid index {index}")))?,
                state: r.get(1)?,
                improved: r.get(2)?,
                changed: r.get(3)?,
                gait_aslip: r.get(4)?,
                gait_aaslip: r.get(5)?,
            })?;
        }
        Ok(())
    }

    /// Stores a row read by [`Store::for_each_raw_seed`] under `sweep` and `round`, byte for
    /// byte. Returns `false` if the point's state was already there (it is kept).
    pub fn put_raw_seed(&self, sweep: i64, round: u32, s: &RawSeed) -> Result<bool, StoreError> {
        let mut stmt = self.conn.prepare_cached(
            "INSERT INTO seeds (sweep_id, round, grid_index, state, improved, changed, gait_aslip, gait_aaslip)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8) ON CONFLICT DO NOTHING",
        )?;
        Ok(stmt.execute(params![
            sweep,
            round,
            s.index as i64,
            s.state,
            s.improved,
            s.changed,
            s.gait_aslip,
            s.gait_aaslip
        ])? > 0)
    }

    /// Runs `f` in one immediate transaction: everything it stores is committed together, or,
    /// if it fails or the process dies, nothing (the file keeps its previous state).
    pub fn in_transaction<T, E: From<StoreError>>(
        &mut self,
        f: impl FnOnce(&mut Store) -> Result<T, E>,
    ) -> Result<T, E> {
        self.conn
            .execute_batch("BEGIN IMMEDIATE")
            .map_err(|e| E::from(e.into()))?;
        match f(self) {
            Ok(v) => {
                self.conn.execute_batch("COMMIT").map_err(|e| E::from(e.into()))?;
                Ok(v)
            }
            Err(e) => {
                // The error that stopped the transaction is the one to report.
                let _ = self.conn.execute_batch("ROLLBACK");
                Err(e)
            }
        }
    }

    /// Switches the file to a rollback journal (no `-wal` and `-shm` files): for a file that
    /// processes on other machines read over a network file system, where WAL does not work.
    /// The next [`Store::open`] switches it back to WAL.
    pub fn use_rollback_journal(&self) -> Result<(), StoreError> {
        let mode: String = self
            .conn
            .pragma_update_and_check(None, "journal_mode", "DELETE", |r| r.get(0))?;
        if !mode.eq_ignore_ascii_case("delete") {
            return Err(StoreError::BadRecord(format!(
                "cannot leave WAL mode (journal mode is {mode})"
            )));
        }
        Ok(())
    }

    /// Prepares a new file that is written once and then renamed into place (a merge's
    /// results): no write-ahead log, no sync (the caller syncs the closed file), and a cache
    /// of `cache_mb` MB. A crash leaves a broken file, which is never renamed into place.
    pub fn begin_bulk_load(&self, cache_mb: u32) -> Result<(), StoreError> {
        self.conn
            .pragma_update_and_check(None, "journal_mode", "MEMORY", |_| Ok(()))?;
        self.conn.pragma_update(None, "synchronous", "OFF")?;
        self.conn
            .pragma_update(None, "cache_size", -(i64::from(cache_mb) * 1024))?;
        Ok(())
    }

    /// Copies sweep `id` of `from` (its id, definition, label, creation time and rounds) into
    /// this store, which must not hold it yet.
    pub fn copy_sweep(&self, from: &Store, id: i64) -> Result<(), StoreError> {
        let row: (String, String, String, Option<i64>, bool) = from.conn.query_row(
            "SELECT definition, label, created, rounds, round_cap_hit FROM sweeps WHERE id = ?1",
            [id],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?)),
        )?;
        self.conn.execute(
            "INSERT INTO sweeps (id, definition, label, created, rounds, round_cap_hit) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![id, row.0, row.1, row.2, row.3, row.4],
        )?;
        Ok(())
    }

    /// Rows in `seeds` for a sweep.
    pub fn seed_count(&self, sweep: i64) -> Result<usize, StoreError> {
        Ok(self
            .conn
            .query_row("SELECT count(*) FROM seeds WHERE sweep_id = ?1", [sweep], |r| {
                r.get::<_, i64>(0)
            })? as usize)
    }

    /// Stores a finished point in its own transaction. A point already there is kept (results
    /// are deterministic, so another process's copy is the same).
    pub fn put_point(&mut self, sweep: i64, p: &PointRecord) -> Result<(), StoreError> {
        let params_json =
            serde_json::to_string(&p.values.iter().map(|(n, v)| (*n, *v)).collect::<BTreeMap<_, _>>())?;
        let mut columns: Vec<Column> = vec![
            ("sweep_id", Box::new(sweep)),
            ("grid_index", Box::new(p.index as i64)),
            ("params", Box::new(params_json)),
            ("value0", Box::new(p.values.first().map(|v| v.1))),
            ("value1", Box::new(p.values.get(1).map(|v| v.1))),
            ("utility_percent", Box::new(p.utility_percent)),
        ];
        for (cols, m) in [(ModelColumns::ASLIP, &p.aslip), (ModelColumns::AASLIP, &p.aaslip)] {
            columns.extend(cols.names().into_iter().zip(ModelColumns::values(m)?));
        }
        // Each value's parameter is named after its column, from the one list above.
        let names: Vec<String> = columns.iter().map(|(name, _)| format!(":{name}")).collect();
        let sql = format!(
            "INSERT INTO points ({}) VALUES ({}) ON CONFLICT (sweep_id, grid_index) DO NOTHING",
            columns
                .iter()
                .map(|(name, _)| *name)
                .collect::<Vec<_>>()
                .join(", "),
            names.join(", ")
        );
        let named: Vec<(&str, &dyn ToSql)> = names
            .iter()
            .zip(&columns)
            .map(|(name, (_, value))| (name.as_str(), value.as_ref()))
            .collect();
        // A savepoint: its own transaction, or part of an enclosing one (a merge's).
        let tx = self.conn.savepoint()?;
        // Cached: a merge stores a million points with these two statements.
        if tx.prepare_cached(&sql)?.execute(named.as_slice())? > 0 {
            tx.prepare_cached(
                "INSERT INTO trajectories (sweep_id, grid_index, aslip, aaslip) VALUES (?1, ?2, ?3, ?4)
                 ON CONFLICT (sweep_id, grid_index) DO NOTHING",
            )?
            .execute(params![
                sweep,
                p.index as i64,
                trajectory(&p.aslip),
                trajectory(&p.aaslip)
            ])?;
        }
        tx.commit()?;
        Ok(())
    }

    /// The finished points of a sweep, in grid-index order. With `with_solutions == false` the
    /// (large) trajectories are not read.
    pub fn points(&self, sweep: i64, with_solutions: bool) -> Result<Vec<PointRecord>, StoreError> {
        let mut out = Vec::new();
        self.for_each_point(sweep, with_solutions, |p| {
            out.push(p);
            Ok(())
        })?;
        Ok(out)
    }

    /// Calls `f` with every finished point of a sweep, in grid-index order, without holding them
    /// all.
    pub fn for_each_point(
        &self,
        sweep: i64,
        with_solutions: bool,
        f: impl FnMut(PointRecord) -> Result<(), StoreError>,
    ) -> Result<(), StoreError> {
        self.query_points(sweep, None, with_solutions, f)
    }

    /// One finished point, if stored.
    pub fn point(&self, sweep: i64, index: usize) -> Result<Option<PointRecord>, StoreError> {
        let mut out = None;
        self.query_points(sweep, Some(index), true, |p| {
            out = Some(p);
            Ok(())
        })?;
        Ok(out)
    }

    fn query_points(
        &self,
        sweep: i64,
        index: Option<usize>,
        with_solutions: bool,
        mut f: impl FnMut(PointRecord) -> Result<(), StoreError>,
    ) -> Result<(), StoreError> {
        let join = if with_solutions {
            "LEFT JOIN trajectories t ON t.sweep_id = p.sweep_id AND t.grid_index = p.grid_index"
        } else {
            ""
        };
        let sql = format!(
            "SELECT p.grid_index AS grid_index, params, utility_percent, {}, {}
             FROM points p {join} WHERE p.sweep_id = :sweep AND (:index IS NULL OR p.grid_index = :index)
             ORDER BY p.grid_index",
            ModelColumns::ASLIP.select(with_solutions),
            ModelColumns::AASLIP.select(with_solutions),
        );
        let def = self.sweep(sweep)?.def;
        let mut stmt = self.conn.prepare(&sql)?;
        let mut rows = stmt.query(named_params! { ":sweep": sweep, ":index": index.map(|i| i as i64) })?;
        while let Some(r) = rows.next()? {
            let index = r.get::<_, i64>("grid_index")? as usize;
            let stored: BTreeMap<ParamName, f64> = serde_json::from_str(&r.get::<_, String>("params")?)?;
            // Axis order comes from the definition; the JSON map is only sorted by name.
            let values = def
                .grid
                .axes
                .iter()
                .filter_map(|a| stored.get(&a.name).map(|v| (a.name, *v)))
                .collect();
            f(PointRecord {
                index,
                values,
                aslip: ModelColumns::ASLIP.read(r)?,
                aaslip: ModelColumns::AASLIP.read(r)?,
                utility_percent: r.get("utility_percent")?,
            })?;
        }
        Ok(())
    }
}

fn has_tables(conn: &Connection) -> Result<bool, StoreError> {
    Ok(conn.query_row(
        "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
        [],
        |r| r.get::<_, i64>(0),
    )? > 0)
}

/// A seed row's `state`: both models' outcomes without their solutions (stored as binary).
#[derive(Serialize)]
struct SeedState<'a> {
    aslip: &'a ModelOutcome,
    aaslip: &'a ModelOutcome,
}

#[derive(Deserialize)]
struct SeedStateOwned {
    aslip: ModelOutcome,
    aaslip: ModelOutcome,
}

/// A column of `points` and the value written to it.
type Column = (&'static str, Box<dyn ToSql>);

/// The columns of one model's outcome in `points` (the schema above has the same names), in the
/// order of [`ModelColumns::values`], and its column in `trajectories`.
struct ModelColumns {
    names: [&'static str; 8],
    trajectory: &'static str,
}

impl ModelColumns {
    const ASLIP: Self = Self {
        names: [
            "status_aslip",
            "cot_aslip",
            "iterations_aslip",
            "seconds_aslip",
            "start_aslip",
            "round_aslip",
            "family_aslip",
            "optima_aslip",
        ],
        trajectory: "aslip",
    };
    const AASLIP: Self = Self {
        names: [
            "status_aaslip",
            "cot_aaslip",
            "iterations_aaslip",
            "seconds_aaslip",
            "start_aaslip",
            "round_aaslip",
            "family_aaslip",
            "optima_aaslip",
        ],
        trajectory: "aaslip",
    };

    fn names(&self) -> [&'static str; 8] {
        self.names
    }

    /// The values written for `m` in `points`, in the order of the names.
    fn values(m: &ModelOutcome) -> Result<[Box<dyn ToSql>; 8], StoreError> {
        Ok([
            Box::new(m.status.as_str()),
            Box::new(m.cot),
            Box::new(m.iterations as i64),
            Box::new(m.seconds),
            Box::new(m.start.clone()),
            Box::new(m.round),
            Box::new(m.family.map(Family::as_str)),
            Box::new(serde_json::to_string(&m.optima)?),
        ])
    }

    /// The select list of these columns and the trajectory (`NULL` unless `with_solution`), as
    /// `trajectory_<model>`.
    fn select(&self, with_solution: bool) -> String {
        let trajectory = if with_solution {
            format!("t.{0} AS trajectory_{0}", self.trajectory)
        } else {
            format!("NULL AS trajectory_{}", self.trajectory)
        };
        format!("{}, {trajectory}", self.names.join(", "))
    }

    /// The outcome in a row selected with [`Self::select`].
    fn read(&self, r: &rusqlite::Row<'_>) -> Result<ModelOutcome, StoreError> {
        let n = self.names();
        Ok(ModelOutcome {
            status: r.get::<_, StatusWord>(n[0])?.0,
            cot: r.get(n[1])?,
            iterations: r.get::<_, i64>(n[2])? as u64,
            seconds: r.get(n[3])?,
            start: r.get(n[4])?,
            round: r.get(n[5])?,
            family: r.get::<_, Option<FamilyWord>>(n[6])?.map(|f| f.0),
            optima: serde_json::from_str(&r.get::<_, String>(n[7])?)?,
            solution: r
                .get::<_, Option<Vec<u8>>>(format!("trajectory_{}", self.trajectory).as_str())?
                .as_deref()
                .map(decode_gait)
                .transpose()?,
        })
    }
}

/// The stored trajectory of a model's kept solution: without the optimizer point.
fn trajectory(m: &ModelOutcome) -> Option<Vec<u8>> {
    m.solution.as_ref().and_then(|g| encode_gait(g, false))
}

/// A stored word this tool does not know (the file was written by something else).
#[derive(Debug, thiserror::Error)]
#[error("unknown {what} {word:?}")]
struct UnknownWord {
    what: &'static str,
    word: String,
}

fn unknown(what: &'static str, word: &str) -> FromSqlError {
    FromSqlError::Other(Box::new(UnknownWord {
        what,
        word: word.to_string(),
    }))
}

/// A status as stored: its word (`optimal`, `iteration_limit`, …).
struct StatusWord(nlp::Status);

impl FromSql for StatusWord {
    fn column_result(value: ValueRef<'_>) -> FromSqlResult<Self> {
        let word = value.as_str()?;
        word.parse().map(StatusWord).map_err(|_| unknown("status", word))
    }
}

/// A gait family as stored: its word (`grounded`, `aerial`).
struct FamilyWord(Family);

impl FromSql for FamilyWord {
    fn column_result(value: ValueRef<'_>) -> FromSqlResult<Self> {
        let word = value.as_str()?;
        word.parse().map(FamilyWord).map_err(|_| unknown("family", word))
    }
}

/// First bytes of a compact gait record.
const GAIT_MAGIC: &[u8; 4] = b"AGT1";

/// Length flag of an array all of whose values are `+0.0` (stored without its values).
const ZEROS: u32 = 1 << 31;

/// The per-knot fields of a trajectory, in stored order.
const KNOT_FIELDS: [fn(&KnotRecord) -> f64; 11] = [
    |k| k.t,
    |k| k.x,
    |k| k.y,
    |k| k.vx,
    |k| k.vy,
    |k| k.r0,
    |k| k.r0_dot,
    |k| k.r0_ddot,
    |k| k.tau,
    |k| k.leg_force,
    |k| k.cop,
];

/// A solved gait as a compact binary record: `AGT1`, then, deflated, the record without knots and
/// optimizer point as JSON (u32 length first) and the arrays (u32 count), each a u32 length and
/// its f64 values, little-endian, byte-plane shuffled (all first bytes, then all second bytes, …,
/// which lets deflate find the shared exponents) — the 11 knot fields, one array each, and,
/// `with_raw`, the optimizer point's `x`, `lambda`, `z_lower`, `z_upper`. An array of only `+0.0`
/// (the ASLIP's torque) is its length with the top bit set. Reads back bit for bit
/// ([`decode_gait`]); `None` if the record holds a value JSON cannot (a NaN, as a failed solve
/// may), which the store then keeps no solution for.
pub fn encode_gait(g: &SolvedGait, with_raw: bool) -> Option<Vec<u8>> {
    let meta = SolvedGait {
        knots: Vec::new(),
        raw: RawPoint::default(),
        ..g.clone()
    };
    let json = serde_json::to_vec(&meta).ok()?;
    if serde_json::from_slice::<SolvedGait>(&json).ok()? != meta {
        return None;
    }
    let raw_len = g.raw.x.len() + g.raw.lambda.len() + g.raw.z_lower.len() + g.raw.z_upper.len();
    let mut body = Vec::with_capacity(16 + json.len() + 8 * (11 * g.knots.len() + raw_len));
    body.extend_from_slice(&(json.len() as u32).to_le_bytes());
    body.extend_from_slice(&json);
    let arrays = if with_raw { 15u32 } else { 11 };
    body.extend_from_slice(&arrays.to_le_bytes());
    let mut put = |values: &[f64]| {
        let n = values.len() as u32;
        if values.iter().all(|v| v.to_bits() == 0) {
            body.extend_from_slice(&(n | ZEROS).to_le_bytes());
        } else {
            body.extend_from_slice(&n.to_le_bytes());
            for plane in 0..8 {
                body.extend(values.iter().map(|v| v.to_le_bytes()[plane]));
            }
        }
    };
    for field in KNOT_FIELDS {
        put(&g.knots.iter().map(field).collect::<Vec<_>>());
    }
    if with_raw {
        for a in [&g.raw.x, &g.raw.lambda, &g.raw.z_lower, &g.raw.z_upper] {
            put(a);
        }
    }
    let mut out = GAIT_MAGIC.to_vec();
    out.extend(deflate(&body)?);
    Some(out)
}

fn deflate(bytes: &[u8]) -> Option<Vec<u8>> {
    use std::io::Write;
    let mut e = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(bytes).ok()?;
    e.finish().ok()
}

fn inflate(bytes: &[u8]) -> Option<Vec<u8>> {
    use std::io::Read;
    let mut out = Vec::new();
    flate2::read::DeflateDecoder::new(bytes)
        .read_to_end(&mut out)
        .ok()?;
    Some(out)
}

/// Reads a record written by [`encode_gait`].
pub fn decode_gait(bytes: &[u8]) -> Result<SolvedGait, StoreError> {
    let bad = |what: &str| StoreError::BadRecord(format!("gait record: {what}"));
    let data = bytes
        .strip_prefix(GAIT_MAGIC.as_slice())
        .ok_or_else(|| bad("not a gait record"))?;
    let data = inflate(data).ok_or_else(|| bad("bad compressed data"))?;
    let mut pos = 0usize;
    let take = |pos: &mut usize, n: usize| -> Result<&[u8], StoreError> {
        let b = data
            .get(*pos..pos.saturating_add(n))
            .ok_or_else(|| bad("truncated"))?;
        *pos += n;
        Ok(b)
    };
    let read_u32 = |pos: &mut usize| -> Result<u32, StoreError> {
        let b = take(pos, 4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let json_len = read_u32(&mut pos)? as usize;
    let mut g: SolvedGait = serde_json::from_slice(take(&mut pos, json_len)?)?;
    let arrays = read_u32(&mut pos)?;
    if arrays != 11 && arrays != 15 {
        return Err(bad("unexpected number of arrays"));
    }
    let mut values: Vec<Vec<f64>> = Vec::with_capacity(arrays as usize);
    for _ in 0..arrays {
        let word = read_u32(&mut pos)?;
        let n = (word & !ZEROS) as usize;
        if word & ZEROS != 0 {
            values.push(vec![0.0; n]);
            continue;
        }
        let planes = take(&mut pos, n.saturating_mul(8))?;
        values.push(
            (0..n)
                .map(|k| f64::from_le_bytes(std::array::from_fn(|plane| planes[plane * n + k])))
                .collect(),
        );
    }
    if pos != data.len() {
        return Err(bad("trailing bytes"));
    }
    let knots = values[0].len();
    if values[..11].iter().any(|v| v.len() != knots) {
        return Err(bad("knot fields of different lengths"));
    }
    g.knots = (0..knots)
        .map(|k| KnotRecord {
            t: values[0][k],
            x: values[1][k],
            y: values[2][k],
            vx: values[3][k],
            vy: values[4][k],
            r0: values[5][k],
            r0_dot: values[6][k],
            r0_ddot: values[7][k],
            tau: values[8][k],
            leg_force: values[9][k],
            cop: values[10][k],
        })
        .collect();
    if arrays == 15 {
        let mut raw = values.split_off(11).into_iter();
        g.raw = RawPoint {
            x: raw.next().unwrap_or_default(),
            lambda: raw.next().unwrap_or_default(),
            z_lower: raw.next().unwrap_or_default(),
            z_upper: raw.next().unwrap_or_default(),
        };
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Axis;
    use crate::testutil::synthetic;
    use gait::Model;

    fn def(label: &str, spec: &str) -> SweepDef {
        let axis: Axis = spec.parse().unwrap();
        let grid = Grid::new(vec![axis]).unwrap();
        let fixed = ParamName::ALL
            .iter()
            .filter(|p| !grid.varies(**p))
            .map(|p| (*p, 1.0))
            .collect();
        SweepDef {
            tool: "aaslip test".into(),
            label: label.into(),
            grid,
            fixed,
            settings: serde_json::json!({ "knots": 30, "solver": { "tol": 1e-8, "max_iter": 3000 } }),
            strategy: "rounds".into(),
        }
    }

    /// A gait whose every stored number is distinct and awkward (not short decimals), with an
    /// optimizer point.
    fn gait(model: Model, cot: f64) -> SolvedGait {
        let mut g = synthetic(model);
        g.cot = cot;
        g.energy = cot / 3.0;
        for (k, knot) in g.knots.iter_mut().enumerate() {
            knot.x += (k as f64).sqrt() * 1e-13;
            knot.r0_dot = -0.0;
        }
        g.raw = RawPoint {
            x: (0..40).map(|i| (i as f64 * 0.37).sin() / 3.0).collect(),
            lambda: (0..25).map(|i| -(i as f64) / 7.0).collect(),
            z_lower: vec![0.0; 40],
            z_upper: (0..40).map(|i| f64::from_bits(i + 1)).collect(),
        };
        g
    }

    fn without_raw(mut g: SolvedGait) -> SolvedGait {
        g.raw = RawPoint::default();
        g
    }

    fn outcome(model: Model, cot: f64, round: u32) -> ModelOutcome {
        let mut optima = Vec::new();
        add_optimum(
            &mut optima,
            Optimum {
                cot,
                family: Some(Family::Aerial),
                start: "neighbour:apex_height-".into(),
                round,
            },
        );
        add_optimum(
            &mut optima,
            Optimum {
                cot: cot * 1.01,
                family: Some(Family::Grounded),
                start: "cold".into(),
                round: 0,
            },
        );
        ModelOutcome {
            status: nlp::Status::Optimal,
            cot: Some(cot),
            iterations: 17 + u64::from(round),
            seconds: 0.25,
            start: Some("neighbour:apex_height-".into()),
            round: Some(round),
            family: Some(Family::Aerial),
            optima,
            solution: Some(without_raw(gait(model, cot))),
        }
    }

    fn record(index: usize, value: f64) -> PointRecord {
        let a = outcome(Model::Aslip, 0.05 + value / 7.0, 2);
        let mut b = outcome(Model::Aaslip, 0.049 + value / 7.0, 0);
        b.start = Some("from-aslip".into());
        b.optima.truncate(1);
        let utility = gait::utility_percent(a.cot, b.cot);
        PointRecord {
            index,
            values: vec![(ParamName::ApexHeight, value)],
            aslip: a,
            aaslip: b,
            utility_percent: utility,
        }
    }

    /// A point whose AASLIP did not converge: no kept start, no utility, no solution stored
    /// (its record holds a NaN).
    fn failed(index: usize, value: f64) -> PointRecord {
        let mut r = record(index, value);
        r.aaslip.status = nlp::Status::IterationLimit;
        r.aaslip.start = None;
        r.aaslip.round = None;
        r.aaslip.family = None;
        r.aaslip.optima.clear();
        r.aaslip.cot = None;
        r.aaslip.solution = None;
        r.utility_percent = None;
        r
    }

    #[test]
    fn canonical_json_sorts_keys_and_is_stable() {
        let d = def("a", "apex-height=0.9:1:0.05");
        let j = d.canonical_json().unwrap();
        assert_eq!(j, d.canonical_json().unwrap());
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
        let mut sorted = keys.clone();
        sorted.sort();
        assert_eq!(keys, sorted);
        assert!(j.find("\"max_iter\"").unwrap() < j.find("\"tol\"").unwrap());
        let back: SweepDef = serde_json::from_str(&j).unwrap();
        assert_eq!(back, d);
    }

    #[test]
    fn gait_records_read_back_bit_for_bit() {
        for model in [Model::Aslip, Model::Aaslip] {
            let g = gait(model, 0.0412345678901234);
            for with_raw in [true, false] {
                let bytes = encode_gait(&g, with_raw).unwrap();
                let back = decode_gait(&bytes).unwrap();
                let expected = if with_raw {
                    g.clone()
                } else {
                    without_raw(g.clone())
                };
                assert_eq!(back, expected);
                // Bit for bit, signed zeros included.
                for (a, b) in back.knots.iter().zip(&expected.knots) {
                    for field in KNOT_FIELDS {
                        assert_eq!(field(a).to_bits(), field(b).to_bits());
                    }
                }
                for (a, b) in back.raw.z_upper.iter().zip(&expected.raw.z_upper) {
                    assert_eq!(a.to_bits(), b.to_bits());
                }
            }
        }
        // The ASLIP's all-zero torque costs no values.
        let mut a = gait(Model::Aaslip, 0.04);
        let with_torque = encode_gait(&a, false).unwrap().len();
        for k in &mut a.knots {
            k.tau = 0.0;
        }
        assert!(encode_gait(&a, false).unwrap().len() + 100 < with_torque);
        // A record JSON cannot hold is not stored; a damaged one is an error, not a guess.
        let mut nan = gait(Model::Aslip, f64::NAN);
        assert_eq!(encode_gait(&nan, true), None);
        nan.cot = 0.04;
        nan.energy = 0.01;
        let bytes = encode_gait(&nan, true).unwrap();
        for bad in [&bytes[..bytes.len() - 3], &bytes[1..], &bytes[..8]] {
            assert!(matches!(decode_gait(bad), Err(StoreError::BadRecord(_))));
        }
    }

    #[test]
    fn optima_merge_within_the_threshold_and_stay_sorted() {
        let o = |cot: f64, start: &str| Optimum {
            cot,
            family: None,
            start: start.into(),
            round: 0,
        };
        let mut v = Vec::new();
        add_optimum(&mut v, o(0.05, "a"));
        add_optimum(&mut v, o(0.04, "b"));
        add_optimum(&mut v, o(0.05 * (1.0 + 0.5e-6), "c"));
        add_optimum(&mut v, o(0.04 * (1.0 - 0.5e-6), "d"));
        add_optimum(&mut v, o(f64::NAN, "e"));
        let starts: Vec<&str> = v.iter().map(|o| o.start.as_str()).collect();
        assert_eq!(
            starts,
            ["d", "a"],
            "the lower of two equal optima is kept, sorted by CoT"
        );
        for k in 0..40 {
            add_optimum(&mut v, o(0.1 + k as f64 * 1e-3, "f"));
        }
        assert_eq!(v.len(), MAX_OPTIMA);
        assert_eq!(v[0].start, "d");
        assert!(v.windows(2).all(|w| w[0].cot < w[1].cot));
    }

    #[test]
    fn points_round_trip_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.sqlite");
        let d = def("a", "apex-height=0.9:1:0.05");
        let mut records: Vec<PointRecord> = (0..3).map(|i| record(i, 0.9 + 0.05 * i as f64)).collect();
        records.push(failed(3, 1.05));
        {
            let mut s = Store::open(&path).unwrap();
            let id = s.sweep_id(&d).unwrap();
            for r in records.iter().rev() {
                s.put_point(id, r).unwrap();
            }
        }
        let s = Store::open(&path).unwrap();
        let id = s.find_sweep(&d).unwrap().unwrap();
        assert_eq!(s.points(id, true).unwrap(), records);
        assert_eq!(s.point(id, 1).unwrap().unwrap(), records[1]);
        assert_eq!(s.point(id, 7).unwrap(), None);
        assert_eq!(
            s.finished_indices(id).unwrap(),
            [0, 1, 2, 3].into_iter().collect()
        );
        assert_eq!(s.finished_count(id).unwrap(), 4);
        let light = s.points(id, false).unwrap();
        assert!(light.iter().all(|p| p.aslip.solution.is_none()));
        assert_eq!(light[0].aslip.runner_up(), Some(records[0].aslip.optima[1].cot));
        assert!(light[0].several_optima() && light[3].aaslip.optima.is_empty());
        let info = s.sweep(id).unwrap();
        assert_eq!(
            (info.def, info.finished, info.rounds, info.round_cap_hit),
            (d, 4, None, false)
        );
        s.set_rounds(id, 3, true).unwrap();
        let info = s.sweep(id).unwrap();
        assert_eq!((info.rounds, info.round_cap_hit), (Some(3), true));
    }

    /// Statuses and families are stored as words, and a word the tool does not know is an error
    /// naming it, not a guess.
    #[test]
    fn statuses_and_families_are_stored_as_words() {
        let mut s = Store::in_memory().unwrap();
        let id = s.sweep_id(&def("a", "apex-height=0.9:1:0.05")).unwrap();
        s.put_point(id, &record(0, 0.9)).unwrap();
        s.put_point(id, &failed(1, 0.95)).unwrap();
        let words = |index: i64| -> [Option<String>; 4] {
            s.conn
                .query_row(
                    "SELECT status_aslip, family_aslip, status_aaslip, start_aaslip FROM points
                     WHERE sweep_id = ?1 AND grid_index = ?2",
                    params![id, index],
                    |r| Ok([r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?]),
                )
                .unwrap()
        };
        let some = |w: &str| Some(w.to_string());
        assert_eq!(
            words(0),
            [
                some("optimal"),
                some("aerial"),
                some("optimal"),
                some("from-aslip")
            ]
        );
        assert_eq!(
            words(1),
            [some("optimal"), some("aerial"), some("iteration_limit"), None]
        );
        for (column, word, what) in [
            ("status_aaslip", "error", "unknown status \"error\""),
            ("family_aslip", "hopping", "unknown family \"hopping\""),
        ] {
            s.conn
                .execute(
                    &format!("UPDATE points SET {column} = ?1 WHERE grid_index = 0"),
                    [word],
                )
                .unwrap();
            let err = s.points(id, false).unwrap_err().to_string();
            assert!(err.contains(what), "{err}");
            let good = if column == "family_aslip" {
                "aerial"
            } else {
                "optimal"
            };
            s.conn
                .execute(
                    &format!("UPDATE points SET {column} = ?1 WHERE grid_index = 0"),
                    [good],
                )
                .unwrap();
        }
        assert_eq!(s.points(id, false).unwrap().len(), 2);
    }

    #[test]
    fn different_sweeps_stay_apart_and_same_sweep_resumes() {
        let mut s = Store::in_memory().unwrap();
        let a = def("a", "apex-height=0.9:1:0.05");
        let b = def("a", "apex-height=0.9:1:0.025");
        let ia = s.sweep_id(&a).unwrap();
        let ib = s.sweep_id(&b).unwrap();
        assert_ne!(ia, ib);
        assert_eq!(s.sweep_id(&a).unwrap(), ia);
        let mut c = a.clone();
        c.settings["knots"] = serde_json::json!(40);
        assert_ne!(s.sweep_id(&c).unwrap(), ia);
        s.put_point(ia, &record(0, 0.9)).unwrap();
        assert_eq!(s.points(ib, false).unwrap(), vec![]);
        assert_eq!(s.points(ia, false).unwrap().len(), 1);
        // A second copy of a finished point does not replace the first.
        let mut again = record(0, 0.9);
        again.utility_percent = Some(-1.0);
        s.put_point(ia, &again).unwrap();
        assert_eq!(
            s.points(ia, false).unwrap()[0].utility_percent,
            record(0, 0.9).utility_percent
        );
        assert_eq!(s.sweeps().unwrap().len(), 3);
    }

    #[test]
    fn seeds_are_kept_by_round_until_dropped() {
        let s = Store::in_memory().unwrap();
        let id = s.sweep_id(&def("a", "alpha=0:1:0.5")).unwrap();
        let seed = |index: usize, round: u32, cot: f64| {
            let mut aslip = outcome(Model::Aslip, cot, round);
            let mut aaslip = outcome(Model::Aaslip, cot * 0.9, round);
            aslip.solution = Some(gait(Model::Aslip, cot));
            aaslip.solution = Some(gait(Model::Aaslip, cot * 0.9));
            SeedRecord {
                index,
                round,
                aslip,
                aaslip,
                improved: round == 0,
                changed: [true, round == 0],
            }
        };
        s.put_seed(id, &seed(2, 0, 0.05)).unwrap();
        s.put_seed(id, &seed(2, 0, 0.06)).unwrap();
        s.put_seed(id, &seed(1, 0, 0.05)).unwrap();
        s.put_seed(id, &seed(1, 1, 0.04)).unwrap();
        assert_eq!(
            s.seed(id, 0, 2, true).unwrap(),
            Some(seed(2, 0, 0.05)),
            "the first copy stays"
        );
        let light = s.seed(id, 1, 1, false).unwrap().unwrap();
        assert!(light.aslip.solution.is_none() && light.changed == [true, false] && !light.improved);
        assert_eq!(s.seed(id, 1, 2, false).unwrap(), None);
        assert_eq!(
            s.seed_rounds(id).unwrap(),
            [
                RoundCount {
                    round: 0,
                    points: 2,
                    improved: 2
                },
                RoundCount {
                    round: 1,
                    points: 1,
                    improved: 0
                }
            ]
        );
        let mut seen = Vec::new();
        s.for_each_seed(id, 0, |i, c| seen.push((i, c))).unwrap();
        assert_eq!(seen, [(1, [true, true]), (2, [true, true])]);
        assert_eq!(s.drop_seeds_before(id, 1).unwrap(), 2);
        assert_eq!(s.seed_count(id).unwrap(), 1);
        assert_eq!(s.clear_seeds(id).unwrap(), 1);
        assert_eq!(s.seed_count(id).unwrap(), 0);
    }

    #[test]
    fn new_files_are_wal_with_incremental_vacuum_and_other_versions_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.sqlite");
        {
            let s = Store::open(&path).unwrap();
            let mode: String = s
                .conn
                .pragma_query_value(None, "journal_mode", |r| r.get(0))
                .unwrap();
            assert_eq!(mode, "wal");
            let vacuum: i64 = s
                .conn
                .pragma_query_value(None, "auto_vacuum", |r| r.get(0))
                .unwrap();
            assert_eq!(vacuum, 2, "incremental");
            let page: i64 = s
                .conn
                .pragma_query_value(None, "page_size", |r| r.get(0))
                .unwrap();
            assert_eq!(page, PAGE_SIZE);
            let version: i64 = s
                .conn
                .pragma_query_value(None, "user_version", |r| r.get(0))
                .unwrap();
            assert_eq!(version, SCHEMA_VERSION);
            s.conn
                .pragma_update(None, "user_version", SCHEMA_VERSION + 1)
                .unwrap();
        }
        let err = Store::open(&path).unwrap_err();
        assert!(matches!(
            err,
            StoreError::SchemaVersion { found, expected } if found == SCHEMA_VERSION + 1 && expected == SCHEMA_VERSION
        ));
        let text = err.to_string();
        assert!(
            text.contains(&format!("version {}", SCHEMA_VERSION + 1))
                && text.contains(&format!("version {SCHEMA_VERSION}"))
                && text.contains("newer"),
            "{text}"
        );
        // Refused, and left as it was.
        let conn = Connection::open(&path).unwrap();
        let version: i64 = conn
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .unwrap();
        assert_eq!(version, SCHEMA_VERSION + 1);
        // A file with tables but no version is not a store: refused, not written to.
        let other = dir.path().join("other.sqlite");
        Connection::open(&other)
            .unwrap()
            .execute_batch("CREATE TABLE t (x); INSERT INTO t VALUES (1);")
            .unwrap();
        assert!(matches!(
            Store::open(&other),
            Err(StoreError::SchemaVersion {
                found: 0,
                expected: SCHEMA_VERSION
            })
        ));
        let tables: i64 = Connection::open(&other)
            .unwrap()
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
                [],
                |r| r.get(0),
            )
            .unwrap();
        assert_eq!(tables, 1);
    }

    /// Every migration step produces the next version, and the steps end at this version.
    #[test]
    fn migrations_are_one_step_each_up_to_this_version() {
        for (k, m) in MIGRATIONS.iter().enumerate() {
            assert_eq!(m.to, k as i64 + 1);
        }
        assert_eq!(MIGRATIONS.last().map(|m| m.to), Some(SCHEMA_VERSION));
    }
}
