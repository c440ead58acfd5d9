//! The results store: one SQLite file holding any number of sweeps.
//!
//! - `sweeps`: one row per distinct sweep definition, keyed by its canonical JSON (which includes
//!   the grid, every fixed setting and the tool version), so a different sweep written into the
//!   same file becomes a separate sweep and results never mix.
//! - `points`: one row per finished grid point, each committed in its own transaction.
//! - `seeds`: the cold-start stage of each point, which neighbouring points warm-start from.
//!
//! The file is in WAL mode with `synchronous = NORMAL`: a killed process (even `kill -9`) loses
//! at most the transactions it had not committed, that is, the points in flight, and never
//! corrupts the file. A busy timeout lets several processes share one file.

use crate::grid::{Grid, ParamName};
use rusqlite::types::{FromSql, FromSqlError, FromSqlResult, ValueRef};
use rusqlite::{named_params, params, Connection, OptionalExtension, ToSql};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::Duration;

/// Version of the table layout; a file with another version is refused.
pub const SCHEMA_VERSION: i64 = 1;

/// How long a writer waits for another process holding the file.
const BUSY_TIMEOUT: Duration = Duration::from_secs(60);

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
    #[error("results store has schema version {found}, this tool writes version {SCHEMA_VERSION}")]
    SchemaVersion {
        /// Version in the file.
        found: i64,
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

/// Which start produced the kept optimum of one model at one point (a model none of whose
/// starts converged has none: `Option<KeptStart>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeptStart {
    /// The model's cold guess.
    Cold,
    /// (AASLIP only) warm-started from the same point's ASLIP optimum.
    Aslip,
    /// Warm-started from the neighbouring point's solution of the same model.
    Neighbour,
    /// (AASLIP only) warm-started from this point's ASLIP optimum that came from the neighbour.
    NeighbourAslip,
}

impl KeptStart {
    /// Every kept start.
    pub const ALL: [KeptStart; 4] = [
        KeptStart::Cold,
        KeptStart::Aslip,
        KeptStart::Neighbour,
        KeptStart::NeighbourAslip,
    ];

    /// The name stored in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            KeptStart::Cold => "cold",
            KeptStart::Aslip => "aslip",
            KeptStart::Neighbour => "neighbour",
            KeptStart::NeighbourAslip => "neighbour_aslip",
        }
    }
}

/// The word stored (and exported) for a model's kept start: its name, or `none`.
pub fn start_word(start: Option<KeptStart>) -> &'static str {
    start.map_or(NO_START, KeptStart::as_str)
}

/// The stored word of a model no start of which converged.
const NO_START: &str = "none";

/// The outcome for one model (ASLIP or AASLIP) at one grid point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelOutcome {
    /// Solver status of the kept solution.
    pub status: nlp::Status,
    /// Cost of transport of the kept solution (`None` if no start produced one).
    pub cot: Option<f64>,
    /// Iterations of the kept solve.
    pub iterations: u64,
    /// Seconds spent on this model over all starts.
    pub seconds: f64,
    /// Which start was kept (`None` unless the kept solution is an optimum).
    pub start: Option<KeptStart>,
    /// Best CoT among the cold-stage starts (`None` if none was optimal).
    pub cot_cold: Option<f64>,
    /// Best CoT among the neighbour-stage starts (`None` if none ran or none was optimal).
    pub cot_neighbour: Option<f64>,
    /// The cold and neighbour stages found optima differing by more than the relative threshold.
    pub disagree: bool,
    /// The kept solution (gait's result type) as JSON, with its per-knot trajectory.
    pub solution_json: Option<String>,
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
    /// Ankle utility in percent (`None` unless both models are optimal).
    pub utility_percent: Option<f64>,
    /// Grid index of the neighbour whose solutions seeded the warm starts.
    pub neighbour: Option<usize>,
}

impl PointRecord {
    /// `true` if either model's cold and neighbour starts disagreed.
    pub fn disagree(&self) -> bool {
        self.aslip.disagree || self.aaslip.disagree
    }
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

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS sweeps (
    id          INTEGER PRIMARY KEY,
    definition  TEXT NOT NULL UNIQUE,
    label       TEXT NOT NULL,
    created     TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE TABLE IF NOT EXISTS points (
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
CREATE TABLE IF NOT EXISTS seeds (
    sweep_id    INTEGER NOT NULL REFERENCES sweeps(id),
    grid_index  INTEGER NOT NULL,
    data        TEXT NOT NULL,
    PRIMARY KEY (sweep_id, grid_index)
) WITHOUT ROWID;
";

impl Store {
    /// Opens (creating if needed) the results file at `path`.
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
            return Err(StoreError::SchemaVersion { found: version });
        }
        Ok(Self { conn })
    }

    /// A store in memory (for tests and dry runs).
    pub fn in_memory() -> Result<Self, StoreError> {
        Self::from_connection(Connection::open_in_memory()?)
    }

    fn from_connection(conn: Connection) -> Result<Self, StoreError> {
        conn.busy_timeout(BUSY_TIMEOUT)?;
        // WAL: readers never block the writer, and a commit is atomic even under kill -9.
        conn.pragma_update_and_check(None, "journal_mode", "WAL", |_| Ok(()))?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.pragma_update(None, "foreign_keys", true)?;
        let version: i64 = conn.pragma_query_value(None, "user_version", |r| r.get(0))?;
        let has_tables: bool = conn.query_row(
            "SELECT count(*) FROM sqlite_master WHERE type = 'table'",
            [],
            |r| r.get::<_, i64>(0),
        )? > 0;
        if has_tables && version != SCHEMA_VERSION {
            return Err(StoreError::SchemaVersion { found: version });
        }
        conn.execute_batch(SCHEMA)?;
        conn.pragma_update(None, "user_version", SCHEMA_VERSION)?;
        Ok(Self { conn })
    }

    /// The open connection, for the tables other modules keep beside the grid (`refined.rs`).
    pub(crate) fn conn(&self) -> &Connection {
        &self.conn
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
        let mut stmt = self.conn.prepare(
            "SELECT s.id, s.definition, s.created, (SELECT count(*) FROM points p WHERE p.sweep_id = s.id)
             FROM sweeps s ORDER BY s.id",
        )?;
        let rows = stmt.query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, String>(2)?,
                r.get::<_, i64>(3)?,
            ))
        })?;
        let mut out = Vec::new();
        for row in rows {
            let (id, json, created, finished) = row?;
            out.push(SweepInfo {
                id,
                def: serde_json::from_str(&json)?,
                created,
                finished: finished as usize,
            });
        }
        Ok(out)
    }

    /// One sweep by id.
    pub fn sweep(&self, id: i64) -> Result<SweepInfo, StoreError> {
        self.sweeps()?
            .into_iter()
            .find(|s| s.id == id)
            .ok_or(StoreError::NoSuchSweep(id))
    }

    /// Grid indices of the finished points of a sweep.
    pub fn finished_indices(&self, sweep: i64) -> Result<BTreeSet<usize>, StoreError> {
        self.indices("SELECT grid_index FROM points WHERE sweep_id = ?1", sweep)
    }

    /// Grid indices that have a stored seed.
    pub fn seed_indices(&self, sweep: i64) -> Result<BTreeSet<usize>, StoreError> {
        self.indices("SELECT grid_index FROM seeds WHERE sweep_id = ?1", sweep)
    }

    fn indices(&self, sql: &str, sweep: i64) -> Result<BTreeSet<usize>, StoreError> {
        let mut stmt = self.conn.prepare(sql)?;
        let rows = stmt.query_map([sweep], |r| r.get::<_, i64>(0))?;
        rows.map(|r| Ok(r? as usize)).collect()
    }

    /// Stores the cold-stage result of a point (committed at once). A seed already there is
    /// kept: seeds are deterministic, so a second copy would be identical.
    pub fn put_seed(&self, sweep: i64, index: usize, data: &str) -> Result<(), StoreError> {
        self.conn.execute(
            "INSERT INTO seeds (sweep_id, grid_index, data) VALUES (?1, ?2, ?3)
             ON CONFLICT (sweep_id, grid_index) DO NOTHING",
            params![sweep, index as i64, data],
        )?;
        Ok(())
    }

    /// The cold-stage result of a point, if stored.
    pub fn seed(&self, sweep: i64, index: usize) -> Result<Option<String>, StoreError> {
        Ok(self
            .conn
            .query_row(
                "SELECT data FROM seeds WHERE sweep_id = ?1 AND grid_index = ?2",
                params![sweep, index as i64],
                |r| r.get(0),
            )
            .optional()?)
    }

    /// Drops the seeds of a sweep (once every point is finished they are no longer needed).
    pub fn clear_seeds(&self, sweep: i64) -> Result<usize, StoreError> {
        Ok(self
            .conn
            .execute("DELETE FROM seeds WHERE sweep_id = ?1", [sweep])?)
    }

    /// Stores a finished point in its own transaction. A point already there is kept (results
    /// are deterministic, so another process's copy is the same).
    pub fn put_point(&mut self, sweep: i64, p: &PointRecord) -> Result<(), StoreError> {
        let params_json =
            serde_json::to_string(&p.values.iter().map(|(n, v)| (*n, *v)).collect::<BTreeMap<_, _>>())?;
        let mut columns: Vec<Column<'_>> = vec![
            ("sweep_id", Box::new(sweep)),
            ("grid_index", Box::new(p.index as i64)),
            ("params", Box::new(params_json)),
            ("value0", Box::new(p.values.first().map(|v| v.1))),
            ("value1", Box::new(p.values.get(1).map(|v| v.1))),
            ("utility_percent", Box::new(p.utility_percent)),
            ("neighbour_index", Box::new(p.neighbour.map(|n| n as i64))),
            ("disagree", Box::new(p.disagree())),
        ];
        columns.extend(ModelColumns::ASLIP.values(&p.aslip));
        columns.extend(ModelColumns::AASLIP.values(&p.aaslip));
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
        let tx = self.conn.transaction()?;
        tx.execute(&sql, named.as_slice())?;
        tx.commit()?;
        Ok(())
    }

    /// The finished points of a sweep, in grid-index order. With `with_solutions == false` the
    /// (large) solution JSON is not read.
    pub fn points(&self, sweep: i64, with_solutions: bool) -> Result<Vec<PointRecord>, StoreError> {
        self.query_points(sweep, None, with_solutions)
    }

    /// One finished point, if stored.
    pub fn point(&self, sweep: i64, index: usize) -> Result<Option<PointRecord>, StoreError> {
        Ok(self.query_points(sweep, Some(index), true)?.pop())
    }

    fn query_points(
        &self,
        sweep: i64,
        index: Option<usize>,
        with_solutions: bool,
    ) -> Result<Vec<PointRecord>, StoreError> {
        let sql = format!(
            "SELECT grid_index, params, utility_percent, neighbour_index, {}, {}
             FROM points WHERE sweep_id = :sweep AND (:index IS NULL OR grid_index = :index)
             ORDER BY grid_index",
            ModelColumns::ASLIP.select(with_solutions),
            ModelColumns::AASLIP.select(with_solutions),
        );
        let def = self.sweep(sweep)?.def;
        let mut stmt = self.conn.prepare(&sql)?;
        let rows = stmt.query_map(
            named_params! { ":sweep": sweep, ":index": index.map(|i| i as i64) },
            |r| {
                Ok((
                    r.get::<_, i64>("grid_index")? as usize,
                    r.get::<_, String>("params")?,
                    r.get::<_, Option<f64>>("utility_percent")?,
                    r.get::<_, Option<i64>>("neighbour_index")?.map(|n| n as usize),
                    ModelColumns::ASLIP.read(r)?,
                    ModelColumns::AASLIP.read(r)?,
                ))
            },
        )?;
        let mut out = Vec::new();
        for row in rows {
            let (index, params_json, utility_percent, neighbour, aslip, aaslip) = row?;
            let stored: BTreeMap<ParamName, f64> = serde_json::from_str(&params_json)?;
            // Axis order comes from the definition; the JSON map is only sorted by name.
            let values = def
                .grid
                .axes
                .iter()
                .filter_map(|a| stored.get(&a.name).map(|v| (a.name, *v)))
                .collect();
            out.push(PointRecord {
                index,
                values,
                aslip,
                aaslip,
                utility_percent,
                neighbour,
            });
        }
        Ok(out)
    }
}

/// A column of `points` and the value written to it.
type Column<'a> = (&'static str, Box<dyn ToSql + 'a>);

/// The columns of one model's outcome in `points` (the schema above has the same names).
struct ModelColumns {
    status: &'static str,
    cot: &'static str,
    iterations: &'static str,
    seconds: &'static str,
    start: &'static str,
    cot_cold: &'static str,
    cot_neighbour: &'static str,
    disagree: &'static str,
    trajectory: &'static str,
}

impl ModelColumns {
    const ASLIP: Self = Self {
        status: "status_aslip",
        cot: "cot_aslip",
        iterations: "iterations_aslip",
        seconds: "seconds_aslip",
        start: "start_aslip",
        cot_cold: "cot_aslip_cold",
        cot_neighbour: "cot_aslip_neighbour",
        disagree: "disagree_aslip",
        trajectory: "trajectory_aslip",
    };

    const AASLIP: Self = Self {
        status: "status_aaslip",
        cot: "cot_aaslip",
        iterations: "iterations_aaslip",
        seconds: "seconds_aaslip",
        start: "start_aaslip",
        cot_cold: "cot_aaslip_cold",
        cot_neighbour: "cot_aaslip_neighbour",
        disagree: "disagree_aaslip",
        trajectory: "trajectory_aaslip",
    };

    /// The columns of `m` with the values written for it.
    fn values<'a>(&self, m: &'a ModelOutcome) -> [Column<'a>; 9] {
        [
            (self.status, Box::new(m.status.as_str())),
            (self.cot, Box::new(m.cot)),
            (self.iterations, Box::new(m.iterations as i64)),
            (self.seconds, Box::new(m.seconds)),
            (self.start, Box::new(start_word(m.start))),
            (self.cot_cold, Box::new(m.cot_cold)),
            (self.cot_neighbour, Box::new(m.cot_neighbour)),
            (self.disagree, Box::new(m.disagree)),
            (self.trajectory, Box::new(m.solution_json.as_deref())),
        ]
    }

    /// The select list of these columns; the (large) trajectory reads as NULL unless
    /// `with_solution`.
    fn select(&self, with_solution: bool) -> String {
        let trajectory = if with_solution {
            self.trajectory.to_string()
        } else {
            format!("NULL AS {}", self.trajectory)
        };
        [
            self.status,
            self.cot,
            self.iterations,
            self.seconds,
            self.start,
            self.cot_cold,
            self.cot_neighbour,
            self.disagree,
            &trajectory,
        ]
        .join(", ")
    }

    /// The outcome in a row selected with [`Self::select`].
    fn read(&self, r: &rusqlite::Row<'_>) -> rusqlite::Result<ModelOutcome> {
        Ok(ModelOutcome {
            status: r.get::<_, StatusWord>(self.status)?.0,
            cot: r.get(self.cot)?,
            iterations: r.get::<_, i64>(self.iterations)? as u64,
            seconds: r.get(self.seconds)?,
            start: r.get::<_, StartWord>(self.start)?.0,
            cot_cold: r.get(self.cot_cold)?,
            cot_neighbour: r.get(self.cot_neighbour)?,
            disagree: r.get(self.disagree)?,
            solution_json: r.get(self.trajectory)?,
        })
    }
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

/// A kept start as stored: [`start_word`].
struct StartWord(Option<KeptStart>);

impl FromSql for StartWord {
    fn column_result(value: ValueRef<'_>) -> FromSqlResult<Self> {
        let word = value.as_str()?;
        if word == NO_START {
            return Ok(StartWord(None));
        }
        KeptStart::ALL
            .into_iter()
            .find(|s| s.as_str() == word)
            .map(|s| StartWord(Some(s)))
            .ok_or_else(|| unknown("start", word))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Axis;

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
            strategy: "cold+neighbour".into(),
        }
    }

    fn outcome(cot: f64, seed: u64) -> ModelOutcome {
        ModelOutcome {
            status: nlp::Status::Optimal,
            cot: Some(cot),
            iterations: 17 + seed,
            seconds: 0.25,
            start: Some(KeptStart::Neighbour),
            cot_cold: Some(cot * (1.0 + 1e-3)),
            cot_neighbour: Some(cot),
            disagree: true,
            solution_json: Some(format!("{{\"x\":[{cot},0.1,{}]}}", 1.0 / 3.0)),
        }
    }

    fn record(index: usize, value: f64) -> PointRecord {
        let a = outcome(0.05 + value / 7.0, index as u64);
        let mut b = outcome(0.049 + value / 7.0, 2);
        b.start = Some(KeptStart::Cold);
        b.disagree = false;
        b.cot_neighbour = None;
        b.solution_json = None;
        let utility = 100.0 * (a.cot.unwrap() - b.cot.unwrap()) / a.cot.unwrap();
        PointRecord {
            index,
            values: vec![(ParamName::ApexHeight, value)],
            aslip: a,
            aaslip: b,
            utility_percent: Some(utility),
            neighbour: index.checked_sub(1),
        }
    }

    /// A point whose AASLIP did not converge: no kept start, no utility.
    fn failed(index: usize, value: f64) -> PointRecord {
        let mut r = record(index, value);
        r.aaslip.status = nlp::Status::IterationLimit;
        r.aaslip.start = None;
        r.aaslip.cot_cold = None;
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
        let light = s.points(id, false).unwrap();
        assert!(light.iter().all(|p| p.aslip.solution_json.is_none()));
        let info = s.sweep(id).unwrap();
        assert_eq!((info.def, info.finished), (d, 4));
    }

    /// Statuses and kept starts are stored as the words the file has always held, and a word
    /// the tool does not know is an error naming it, not a guess.
    #[test]
    fn statuses_and_starts_are_stored_as_words() {
        let mut s = Store::in_memory().unwrap();
        let id = s.sweep_id(&def("a", "apex-height=0.9:1:0.05")).unwrap();
        s.put_point(id, &record(0, 0.9)).unwrap();
        s.put_point(id, &failed(1, 0.95)).unwrap();
        let words = |index: i64| -> [String; 4] {
            s.conn
                .query_row(
                    "SELECT status_aslip, start_aslip, status_aaslip, start_aaslip FROM points
                     WHERE sweep_id = ?1 AND grid_index = ?2",
                    params![id, index],
                    |r| Ok([r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?]),
                )
                .unwrap()
        };
        assert_eq!(words(0), ["optimal", "neighbour", "optimal", "cold"]);
        assert_eq!(words(1), ["optimal", "neighbour", "iteration_limit", "none"]);
        for start in KeptStart::ALL {
            assert_eq!(start_word(Some(start)), start.as_str());
        }
        for (column, word, what) in [
            ("status_aaslip", "error", "unknown status \"error\""),
            ("start_aslip", "warm", "unknown start \"warm\""),
        ] {
            s.conn
                .execute(
                    &format!("UPDATE points SET {column} = ?1 WHERE grid_index = 0"),
                    [word],
                )
                .unwrap();
            let err = s.points(id, false).unwrap_err().to_string();
            assert!(err.contains(what), "{err}");
            s.conn
                .execute(
                    &format!("UPDATE points SET {column} = ?1 WHERE grid_index = 0"),
                    [if column == "start_aslip" {
                        "neighbour"
                    } else {
                        "optimal"
                    }],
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
    fn seeds_are_kept_until_cleared() {
        let s = Store::in_memory().unwrap();
        let id = s.sweep_id(&def("a", "alpha=0:1:0.5")).unwrap();
        s.put_seed(id, 2, "{\"a\":1}").unwrap();
        s.put_seed(id, 2, "{\"a\":2}").unwrap();
        assert_eq!(s.seed(id, 2).unwrap().as_deref(), Some("{\"a\":1}"));
        assert_eq!(s.seed(id, 1).unwrap(), None);
        assert_eq!(s.seed_indices(id).unwrap(), [2].into_iter().collect());
        assert_eq!(s.clear_seeds(id).unwrap(), 1);
        assert_eq!(s.seed(id, 2).unwrap(), None);
    }

    #[test]
    fn file_is_in_wal_mode_and_refuses_other_schema_versions() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.sqlite");
        {
            let s = Store::open(&path).unwrap();
            let mode: String = s
                .conn
                .pragma_query_value(None, "journal_mode", |r| r.get(0))
                .unwrap();
            assert_eq!(mode, "wal");
            s.conn.pragma_update(None, "user_version", 99).unwrap();
        }
        assert!(matches!(
            Store::open(&path),
            Err(StoreError::SchemaVersion { found: 99 })
        ));
    }
}
