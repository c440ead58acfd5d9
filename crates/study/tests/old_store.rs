//! A store written by an earlier version of the tool (`fixtures/store-v1.sqlite`, schema version
//! 1, see `fixtures/README.md`) is migrated to this version's layout and reads as that version
//! left it: the same points, statuses, CoTs, utilities, iterations and kept starts, its two
//! stages' optima as distinct optima, its trajectories bit for bit. Its killed sweep is kept
//! apart, not resumed under the new strategy.

use gait::SolvedGait;
use rusqlite::types::Value;
use rusqlite::Connection;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use study::export::{write_csv, Columns};
use study::grid::{Axis, Grid};
use study::progress::Silent;
use study::store::{Store, SCHEMA_VERSION};
use study::sweep::{self, SweepSpec};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// A copy of the fixture store to work on (opening a store migrates it).
fn copy_of_fixture(dir: &tempfile::TempDir) -> PathBuf {
    let path = dir.path().join("store-v1.sqlite");
    std::fs::copy(fixture("store-v1.sqlite"), &path).unwrap();
    path
}

fn export(store: &Store) -> String {
    let mut out = Vec::new();
    write_csv(store, None, Columns::default(), &mut out).unwrap();
    String::from_utf8(out).unwrap()
}

/// The rows of a CSV (no quoted fields in these files), each a map from column to field.
fn table(csv: &str) -> Vec<BTreeMap<String, String>> {
    // Past the comment lines that mark unfinished sweeps.
    let mut lines = csv.lines().skip_while(|l| l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

/// Every row of `sql`, every column as SQLite holds it (type and value).
fn rows(path: &Path, sql: &str) -> Vec<Vec<Value>> {
    let conn = Connection::open(path).unwrap();
    let mut stmt = conn.prepare(sql).unwrap();
    let n = stmt.column_count();
    stmt.query_map([], |r| (0..n).map(|i| r.get::<_, Value>(i)).collect())
        .unwrap()
        .map(Result::unwrap)
        .collect()
}

/// Columns the version 1 export had and this one keeps, with the same meaning.
const KEPT: [&str; 23] = [
    "sweep_id",
    "sweep_label",
    "grid_index",
    "apex_height",
    "apex_velocity",
    "alpha",
    "damping",
    "stiffness",
    "mass",
    "gravity",
    "leg_length",
    "foot_length",
    "r_leg",
    "r_ankle",
    "cot_aslip",
    "cot_aaslip",
    "status_aslip",
    "status_aaslip",
    "utility_percent",
    "iterations_aslip",
    "iterations_aaslip",
    "start_aslip",
    "start_aaslip",
];

#[test]
fn a_version_1_store_is_migrated_and_reads_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let old = copy_of_fixture(&dir);
    // The version 1 trajectories, read straight from the untouched fixture.
    let v1_trajectories = rows(
        &fixture("store-v1.sqlite"),
        "SELECT trajectory_aslip, trajectory_aaslip FROM points ORDER BY sweep_id, grid_index",
    );
    let v1_sweeps = rows(
        &fixture("store-v1.sqlite"),
        "SELECT id, definition, label, created FROM sweeps ORDER BY id",
    );
    let store = Store::open(&old).unwrap();
    assert_eq!(
        rows(&old, "PRAGMA user_version"),
        [[Value::Integer(SCHEMA_VERSION)]]
    );
    assert_eq!(
        rows(
            &old,
            "SELECT id, definition, label, created FROM sweeps ORDER BY id"
        ),
        v1_sweeps
    );

    let before = table(&std::fs::read_to_string(fixture("store-v1.csv")).unwrap());
    let exported = export(&store);
    // Sweep 2 of the fixture has 2 of its 3 points: the export says so first.
    assert!(
        exported.starts_with("# sweep 2 `fixture: failures` is not finished: only 2 of its 3 points"),
        "{exported}"
    );
    let now = table(&exported);
    assert_eq!(before.len(), 8);
    assert_eq!(now.len(), before.len());
    for (b, n) in before.iter().zip(&now) {
        for column in KEPT {
            assert_eq!(b[column], n[column], "{column} of {b:?}");
        }
        for model in ["aslip", "aaslip"] {
            let col = |name: &str| format!("{name}_{model}");
            let optimal = b[&col("status")] == "optimal";
            // The cold stage was round 0, the neighbour stage round 1.
            let round = match b[&col("start")].as_str() {
                "cold" | "aslip" => "0",
                "neighbour" | "neighbour_aslip" => "1",
                _ => "",
            };
            assert_eq!(n[&col("round")], round);
            assert_eq!(n[&col("family")].is_empty(), !optimal);
            // The two stages' optima are the distinct optima.
            let stages: Vec<f64> = [format!("cot_{model}_cold"), format!("cot_{model}_neighbour")]
                .iter()
                .filter_map(|c| b[c].parse().ok())
                .collect();
            let distinct = match stages.as_slice() {
                [a, c] if (a - c).abs() > 1e-6 * a.min(*c) => 2,
                [] => 0,
                _ => 1,
            };
            assert_eq!(n[&col("optima")], distinct.to_string(), "{b:?}");
            let runner_up = (distinct == 2).then(|| stages.iter().copied().fold(f64::MIN, f64::max));
            assert_eq!(n[&col("runner_up")].parse::<f64>().ok(), runner_up);
        }
    }
    assert!(
        now.iter().any(|r| r["optima_aaslip"] == "2"),
        "the fixture has a disagreement"
    );

    // Trajectories bit for bit.
    let mut k = 0;
    for info in store.sweeps().unwrap() {
        for p in store.points(info.id, true).unwrap() {
            for (m, stored) in [&p.aslip, &p.aaslip].into_iter().zip(&v1_trajectories[k]) {
                let expected = match stored {
                    Value::Text(json) => Some(serde_json::from_str::<SolvedGait>(json).unwrap()),
                    _ => None,
                };
                assert_eq!(m.solution, expected);
                if let (Some(a), Some(b)) = (&m.solution, &expected) {
                    for (x, y) in a.knots.iter().zip(&b.knots) {
                        assert_eq!(x.tau.to_bits(), y.tau.to_bits());
                        assert_eq!(x.cop.to_bits(), y.cop.to_bits());
                    }
                }
            }
            k += 1;
        }
    }
    assert_eq!(k, 8);

    // Every point read back and written into a new file gives the very rows of the migrated one.
    let new = dir.path().join("new.sqlite");
    let mut fresh = Store::open(&new).unwrap();
    for info in store.sweeps().unwrap() {
        assert_eq!(fresh.sweep_id(&info.def).unwrap(), info.id);
        for p in store.points(info.id, true).unwrap() {
            assert_eq!(store.point(info.id, p.index).unwrap().as_ref(), Some(&p));
            fresh.put_point(info.id, &p).unwrap();
        }
    }
    drop((store, fresh));
    let points = "SELECT * FROM points ORDER BY sweep_id, grid_index";
    let strip_finished = |rows: Vec<Vec<Value>>| -> Vec<Vec<Value>> {
        rows.into_iter()
            .map(|mut r| {
                r.pop(); // the time it was finished
                r
            })
            .collect()
    };
    assert_eq!(
        strip_finished(rows(&new, points)),
        strip_finished(rows(&old, points))
    );
    for sql in [
        "SELECT * FROM trajectories ORDER BY sweep_id, grid_index",
        "SELECT type, name, tbl_name, sql FROM sqlite_master ORDER BY name",
        "PRAGMA user_version",
    ] {
        assert_eq!(rows(&new, sql), rows(&old, sql), "{sql}");
    }
    // Opening it again changes nothing.
    let again = Store::open(&old).unwrap();
    assert_eq!(table(&export(&again)), now);
}

#[test]
fn a_killed_version_1_sweep_is_kept_apart_not_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_of_fixture(&dir);
    let mut store = Store::open(&path).unwrap();
    let before = export(&store);
    let axis: Axis = "apex-velocity=1:9:4".parse().unwrap();
    let mut spec = SweepSpec::new("fixture: failures", Grid::new(vec![axis]).unwrap());
    spec.transcription.knots = 10;
    // The version 1 sweep was computed by another strategy: this tool does not resume it.
    assert_eq!(store.find_sweep(&spec.definition().unwrap()).unwrap(), None);
    let summary = sweep::run(&mut store, &spec, 1, &Silent).unwrap();
    assert_eq!(summary.sweep_id, 3);
    assert_eq!((summary.total, summary.already_done, summary.computed), (3, 0, 3));
    assert_eq!(store.seed_count(3).unwrap(), 0);
    assert_eq!(store.seed_count(2).unwrap(), 0, "version 1 seeds are dropped");
    // The old sweeps' rows are as they were.
    let after = export(&store);
    let old_rows: Vec<&str> = after.lines().filter(|l| !l.starts_with("3,")).collect();
    assert_eq!(old_rows, before.lines().collect::<Vec<_>>());
    assert_eq!(after.lines().filter(|l| l.starts_with("3,")).count(), 3);
}

/// This version's own fixture (`fixtures/store-v2.sqlite`) reads as it was written: the file a
/// later migration must keep reading.
#[test]
fn the_version_2_fixture_reads_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("store-v2.sqlite");
    std::fs::copy(fixture("store-v2.sqlite"), &path).unwrap();
    let store = Store::open(&path).unwrap();
    assert_eq!(
        export(&store),
        std::fs::read_to_string(fixture("store-v2.csv")).unwrap()
    );
    // Opening migrates it to this version: the refinement's tables are part of the schema.
    assert_eq!(
        rows(&path, "PRAGMA user_version"),
        [[Value::Integer(SCHEMA_VERSION)]]
    );
    assert_eq!(
        rows(
            &path,
            "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN ('refined', 'refined_lines')"
        ),
        [[Value::Integer(2)]]
    );
    let info = store.sweep(1).unwrap();
    assert_eq!((info.rounds, info.round_cap_hit), (Some(2), false));
    for info in store.sweeps().unwrap() {
        for p in store.points(info.id, true).unwrap() {
            for m in [&p.aslip, &p.aaslip] {
                assert!(m.solution.is_some() || !m.is_optimal());
                if let Some(g) = m.solution.as_ref().filter(|_| m.is_optimal()) {
                    // Written before the aerial family was split: its words are the coarse ones.
                    assert_eq!(
                        (g.cot, Some(g.family().coarse())),
                        (m.cot.unwrap(), m.family.map(gait::Family::coarse))
                    );
                }
            }
        }
    }
}
