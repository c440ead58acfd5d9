//! The refinement's results, stored beside the grid and never mixed with it:
//!
//! - `refined`: one row per point a refinement evaluated (sweep, method, line, apex height), with
//!   both models' best solutions in full: the trajectory record as JSON and the optimizer's raw
//!   point and multipliers as little-endian `f64` arrays, so that a later refinement warm-starts
//!   from exactly the same point.
//! - `refined_lines`: one row per refined line, its [`RefinedLine`] as JSON.
//!
//! Both tables are keyed by [`METHOD`], so a changed refinement never reuses another's points.
//! Each row is written in its own (autocommit) transaction, like the grid's points. The tables
//! are part of the versioned schema from version 3 ([`crate::store::MIGRATIONS`]).

use crate::refine::{Probe, RefinedLine, METHOD};
use crate::store::{Store, StoreError};
use gait::{Family, RawPoint, SolvedGait};
use rusqlite::{params, OptionalExtension};
use serde::{Deserialize, Serialize};

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS refined (
    sweep_id        INTEGER NOT NULL REFERENCES sweeps(id),
    method          TEXT NOT NULL,
    line            INTEGER NOT NULL,
    apex_height     REAL NOT NULL,
    utility_percent REAL,
    cot_aslip       REAL,
    cot_aaslip      REAL,
    family_aslip    TEXT,
    family_aaslip   TEXT,
    flight_aslip    REAL,
    flight_aaslip   REAL,
    start_aslip     TEXT NOT NULL,
    start_aaslip    TEXT NOT NULL,
    solution_aslip  TEXT NOT NULL,
    solution_aaslip TEXT NOT NULL,
    raw_aslip       BLOB NOT NULL,
    raw_aaslip      BLOB NOT NULL,
    PRIMARY KEY (sweep_id, method, line, apex_height)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS refined_lines (
    sweep_id    INTEGER NOT NULL REFERENCES sweeps(id),
    method      TEXT NOT NULL,
    line        INTEGER NOT NULL,
    data        TEXT NOT NULL,
    PRIMARY KEY (sweep_id, method, line)
) WITHOUT ROWID;
";

/// One point a refinement evaluated: the best optimum of each model at an apex height of a line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefinedPoint {
    /// The line (index along the sweep's other axis; 0 for a 1-D sweep).
    pub line: usize,
    /// Apex height.
    pub apex_height: f64,
    /// Ankle utility in percent from the two best CoTs (`None` unless both converged).
    pub utility_percent: Option<f64>,
    /// The ASLIP's best solve (with its raw point unless read without solutions).
    pub aslip: SolvedGait,
    /// The AASLIP's best solve.
    pub aaslip: SolvedGait,
    /// Which start found the ASLIP's best (`grid`, `cold`, `below`, `above`, `from-aaslip`).
    pub aslip_start: String,
    /// Which start found the AASLIP's best (`grid`, `cold:<utility start>`, `below`, `above`,
    /// `from-aslip`).
    pub aaslip_start: String,
}

impl RefinedPoint {
    /// What the locator sees of this point.
    pub fn probe(&self) -> Probe {
        let family = |g: &SolvedGait| g.converged_cot().map(|_| g.family());
        let flight = |g: &SolvedGait| g.converged_cot().map(|_| g.flight_time());
        Probe {
            h: self.apex_height,
            utility: self.utility_percent,
            cot_aslip: self.aslip.converged_cot(),
            cot_aaslip: self.aaslip.converged_cot(),
            aslip: family(&self.aslip),
            aaslip: family(&self.aaslip),
            flight_aslip: flight(&self.aslip),
            flight_aaslip: flight(&self.aaslip),
        }
    }
}

/// Schema version 3's step ([`crate::store::MIGRATIONS`]): the refinement's tables (a store a
/// version 2 tool refined already has them, made on demand then).
pub(crate) fn create_tables(tx: &rusqlite::Transaction<'_>) -> Result<(), StoreError> {
    tx.execute_batch(SCHEMA)?;
    Ok(())
}

/// Whether the file has the refinement's tables (reading never creates them).
fn has_tables(store: &Store) -> Result<bool, StoreError> {
    let n: i64 = store.conn().query_row(
        "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN ('refined', 'refined_lines')",
        [],
        |r| r.get(0),
    )?;
    Ok(n == 2)
}

/// The raw point as one blob: for each of `x`, `lambda`, `z_lower`, `z_upper` its length
/// (`u64`) and its values (`f64`), little-endian.
fn encode_raw(raw: &RawPoint) -> Vec<u8> {
    let parts = [&raw.x, &raw.lambda, &raw.z_lower, &raw.z_upper];
    let mut out = Vec::with_capacity(8 * (4 + parts.iter().map(|p| p.len()).sum::<usize>()));
    for part in parts {
        out.extend_from_slice(&(part.len() as u64).to_le_bytes());
        for v in part.iter() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// The raw point of [`encode_raw`]; `None` if the blob is not one.
fn decode_raw(bytes: &[u8]) -> Option<RawPoint> {
    let mut words = bytes.chunks_exact(8).map(|c| {
        let mut b = [0u8; 8];
        b.copy_from_slice(c);
        b
    });
    if !bytes.len().is_multiple_of(8) {
        return None;
    }
    let mut part = || -> Option<Vec<f64>> {
        let n = usize::try_from(u64::from_le_bytes(words.next()?)).ok()?;
        (0..n).map(|_| words.next().map(f64::from_le_bytes)).collect()
    };
    let raw = RawPoint {
        x: part()?,
        lambda: part()?,
        z_lower: part()?,
        z_upper: part()?,
    };
    words.next().is_none().then_some(raw)
}

/// A solve's record without its raw point, as JSON.
fn solution_text(g: &SolvedGait) -> Result<String, serde_json::Error> {
    let mut light = g.clone();
    light.raw = RawPoint::default();
    serde_json::to_string(&light)
}

fn family_word(f: Option<Family>) -> Option<&'static str> {
    f.map(Family::as_str)
}

/// Stores a refined point, unless it would not read back exactly (a failed solve's record may
/// hold a NaN, which JSON cannot): then `Ok(false)`, and a later refinement recomputes it
/// (identically: it is deterministic). A point already stored is kept.
pub(crate) fn put_point(store: &Store, sweep: i64, point: &RefinedPoint) -> Result<bool, StoreError> {
    let (sa, sb) = (solution_text(&point.aslip)?, solution_text(&point.aaslip)?);
    let (ra, rb) = (encode_raw(&point.aslip.raw), encode_raw(&point.aaslip.raw));
    if decode(point, &sa, &sb, &ra, &rb).as_ref() != Some(point) {
        return Ok(false);
    }
    let probe = point.probe();
    store.conn().execute(
        "INSERT INTO refined (sweep_id, method, line, apex_height, utility_percent, cot_aslip, cot_aaslip,
             family_aslip, family_aaslip, flight_aslip, flight_aaslip, start_aslip, start_aaslip,
             solution_aslip, solution_aaslip, raw_aslip, raw_aaslip)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17)
         ON CONFLICT (sweep_id, method, line, apex_height) DO NOTHING",
        params![
            sweep,
            METHOD,
            point.line as i64,
            point.apex_height,
            point.utility_percent,
            probe.cot_aslip,
            probe.cot_aaslip,
            family_word(probe.aslip),
            family_word(probe.aaslip),
            probe.flight_aslip,
            probe.flight_aaslip,
            point.aslip_start,
            point.aaslip_start,
            sa,
            sb,
            ra,
            rb
        ],
    )?;
    Ok(true)
}

/// The point the stored columns describe (`None` if they do not parse).
fn decode(like: &RefinedPoint, sa: &str, sb: &str, ra: &[u8], rb: &[u8]) -> Option<RefinedPoint> {
    let mut aslip: SolvedGait = serde_json::from_str(sa).ok()?;
    let mut aaslip: SolvedGait = serde_json::from_str(sb).ok()?;
    aslip.raw = decode_raw(ra)?;
    aaslip.raw = decode_raw(rb)?;
    Some(RefinedPoint {
        aslip,
        aaslip,
        ..like.clone()
    })
}

/// The stored refined point of `line` at exactly `apex_height`, if any.
pub(crate) fn point(
    store: &Store,
    sweep: i64,
    line: usize,
    apex_height: f64,
) -> Result<Option<RefinedPoint>, StoreError> {
    if !has_tables(store)? {
        return Ok(None);
    }
    let row = store
        .conn()
        .query_row(
            "SELECT utility_percent, start_aslip, start_aaslip, solution_aslip, solution_aaslip,
                    raw_aslip, raw_aaslip
             FROM refined WHERE sweep_id = ?1 AND method = ?2 AND line = ?3 AND apex_height = ?4",
            params![sweep, METHOD, line as i64, apex_height],
            |r| {
                Ok((
                    r.get::<_, Option<f64>>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                    r.get::<_, String>(4)?,
                    r.get::<_, Vec<u8>>(5)?,
                    r.get::<_, Vec<u8>>(6)?,
                ))
            },
        )
        .optional()?;
    let Some((utility_percent, aslip_start, aaslip_start, sa, sb, ra, rb)) = row else {
        return Ok(None);
    };
    let mut aslip: SolvedGait = serde_json::from_str(&sa)?;
    let mut aaslip: SolvedGait = serde_json::from_str(&sb)?;
    let bad = |what: &str| {
        StoreError::Sqlite(rusqlite::Error::InvalidColumnType(
            0,
            format!("refined.{what}: not a raw point"),
            rusqlite::types::Type::Blob,
        ))
    };
    aslip.raw = decode_raw(&ra).ok_or_else(|| bad("raw_aslip"))?;
    aaslip.raw = decode_raw(&rb).ok_or_else(|| bad("raw_aaslip"))?;
    Ok(Some(RefinedPoint {
        line,
        apex_height,
        utility_percent,
        aslip,
        aaslip,
        aslip_start,
        aaslip_start,
    }))
}

/// Every refined point of a sweep (of the current [`METHOD`]), by line then apex height. With
/// `with_solutions` false the solves' records are read without knots and raw points (their
/// CoT, status and the rest are there; the family needs the knots, so use
/// [`refined_probes`] for it).
pub fn refined_points(
    store: &Store,
    sweep: i64,
    with_solutions: bool,
) -> Result<Vec<RefinedPoint>, StoreError> {
    if !has_tables(store)? {
        return Ok(Vec::new());
    }
    let mut stmt = store.conn().prepare(
        "SELECT line, apex_height, utility_percent, start_aslip, start_aaslip, solution_aslip,
                solution_aaslip, raw_aslip, raw_aaslip
         FROM refined WHERE sweep_id = ?1 AND method = ?2 ORDER BY line, apex_height",
    )?;
    let rows = stmt.query_map(params![sweep, METHOD], |r| {
        Ok((
            r.get::<_, i64>(0)? as usize,
            r.get::<_, f64>(1)?,
            r.get::<_, Option<f64>>(2)?,
            r.get::<_, String>(3)?,
            r.get::<_, String>(4)?,
            r.get::<_, String>(5)?,
            r.get::<_, String>(6)?,
            r.get::<_, Vec<u8>>(7)?,
            r.get::<_, Vec<u8>>(8)?,
        ))
    })?;
    let mut out = Vec::new();
    for row in rows {
        let (line, apex_height, utility_percent, aslip_start, aaslip_start, sa, sb, ra, rb) = row?;
        let mut aslip: SolvedGait = serde_json::from_str(&sa)?;
        let mut aaslip: SolvedGait = serde_json::from_str(&sb)?;
        if with_solutions {
            aslip.raw = decode_raw(&ra).unwrap_or_default();
            aaslip.raw = decode_raw(&rb).unwrap_or_default();
        } else {
            aslip.knots.clear();
            aaslip.knots.clear();
        }
        out.push(RefinedPoint {
            line,
            apex_height,
            utility_percent,
            aslip,
            aaslip,
            aslip_start,
            aaslip_start,
        });
    }
    Ok(out)
}

/// Every refined point of a sweep as the locator saw it (utility, CoTs, families), with its
/// line, by line then apex height: light to read (no solutions are parsed).
pub fn refined_probes(store: &Store, sweep: i64) -> Result<Vec<(usize, Probe)>, StoreError> {
    if !has_tables(store)? {
        return Ok(Vec::new());
    }
    let mut stmt = store.conn().prepare(
        "SELECT line, apex_height, utility_percent, cot_aslip, cot_aaslip, family_aslip, family_aaslip,
                flight_aslip, flight_aaslip
         FROM refined WHERE sweep_id = ?1 AND method = ?2 ORDER BY line, apex_height",
    )?;
    let family = |w: Option<String>| w.and_then(|w| w.parse::<Family>().ok());
    let rows = stmt.query_map(params![sweep, METHOD], |r| {
        Ok((
            r.get::<_, i64>(0)? as usize,
            Probe {
                h: r.get(1)?,
                utility: r.get(2)?,
                cot_aslip: r.get(3)?,
                cot_aaslip: r.get(4)?,
                aslip: family(r.get(5)?),
                aaslip: family(r.get(6)?),
                flight_aslip: r.get(7)?,
                flight_aaslip: r.get(8)?,
            },
        ))
    })?;
    Ok(rows.collect::<Result<_, _>>()?)
}

/// Stores (or replaces) a refined line.
pub(crate) fn put_line(store: &Store, line: &RefinedLine) -> Result<(), StoreError> {
    store.conn().execute(
        "INSERT INTO refined_lines (sweep_id, method, line, data) VALUES (?1, ?2, ?3, ?4)
         ON CONFLICT (sweep_id, method, line) DO UPDATE SET data = excluded.data",
        params![
            line.sweep_id,
            METHOD,
            line.line as i64,
            serde_json::to_string(line)?
        ],
    )?;
    Ok(())
}

/// The refined lines of a sweep (of the current [`METHOD`]), by line; empty if it was never
/// refined. This is what the figures and the report read.
pub fn refined_lines(store: &Store, sweep: i64) -> Result<Vec<RefinedLine>, StoreError> {
    if !has_tables(store)? {
        return Ok(Vec::new());
    }
    let mut stmt = store
        .conn()
        .prepare("SELECT data FROM refined_lines WHERE sweep_id = ?1 AND method = ?2 ORDER BY line")?;
    let rows = stmt.query_map(params![sweep, METHOD], |r| r.get::<_, String>(0))?;
    let mut out = Vec::new();
    for row in rows {
        out.push(serde_json::from_str(&row?)?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_points_round_trip_bit_for_bit_and_bad_blobs_are_refused() {
        let raw = RawPoint {
            x: vec![1.0 / 3.0, -0.0, f64::MIN_POSITIVE, 1e300],
            lambda: vec![],
            z_lower: vec![2.5],
            z_upper: vec![f64::EPSILON, 7.0],
        };
        let blob = encode_raw(&raw);
        assert_eq!(decode_raw(&blob), Some(raw));
        assert_eq!(decode_raw(&blob[..blob.len() - 8]), None);
        assert_eq!(decode_raw(&blob[..blob.len() - 1]), None);
        let mut longer = blob.clone();
        longer.extend_from_slice(&0f64.to_le_bytes());
        assert_eq!(decode_raw(&longer), None);
        assert_eq!(decode_raw(&[]), None);
    }

    #[test]
    fn a_new_store_has_the_tables_from_its_schema_and_reads_empty() {
        let s = Store::in_memory().unwrap();
        assert!(has_tables(&s).unwrap());
        assert!(refined_lines(&s, 1).unwrap().is_empty());
        assert!(refined_points(&s, 1, true).unwrap().is_empty());
        assert!(point(&s, 1, 0, 0.95).unwrap().is_none());
    }
}
