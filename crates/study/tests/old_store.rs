//! A store written by an earlier version of the tool (`fixtures/store-v1.sqlite`, see
//! `fixtures/README.md`) reads, rewrites and resumes exactly as that version left it.

use rusqlite::types::Value;
use rusqlite::Connection;
use std::path::{Path, PathBuf};
use study::export::{write_csv, Columns};
use study::grid::{Axis, Grid};
use study::progress::Silent;
use study::store::Store;
use study::sweep::{self, SweepSpec};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// A copy of the fixture store to work on (opening a store writes to it).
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

/// Every column of `points` but the time it was finished.
const POINTS: &str = "SELECT sweep_id, grid_index, params, value0, value1, utility_percent, neighbour_index,
    disagree, status_aslip, cot_aslip, iterations_aslip, seconds_aslip, start_aslip, cot_aslip_cold,
    cot_aslip_neighbour, disagree_aslip, trajectory_aslip, status_aaslip, cot_aaslip, iterations_aaslip,
    seconds_aaslip, start_aaslip, cot_aaslip_cold, cot_aaslip_neighbour, disagree_aaslip, trajectory_aaslip
    FROM points ORDER BY sweep_id, grid_index";

#[test]
fn an_old_store_reads_and_rewrites_identically() {
    let dir = tempfile::tempdir().unwrap();
    let old = copy_of_fixture(&dir);
    let store = Store::open(&old).unwrap();
    assert_eq!(
        export(&store),
        std::fs::read_to_string(fixture("store-v1.csv")).unwrap()
    );

    // Every point read back and written into a new file gives the very rows of the old one.
    let new = dir.path().join("new.sqlite");
    let mut fresh = Store::open(&new).unwrap();
    for info in store.sweeps().unwrap() {
        assert_eq!(fresh.sweep_id(&info.def).unwrap(), info.id);
        for p in store.points(info.id, true).unwrap() {
            assert_eq!(store.point(info.id, p.index).unwrap().as_ref(), Some(&p));
            fresh.put_point(info.id, &p).unwrap();
        }
        for i in store.seed_indices(info.id).unwrap() {
            fresh
                .put_seed(info.id, i, &store.seed(info.id, i).unwrap().unwrap())
                .unwrap();
        }
    }
    drop((store, fresh));
    let old_points = rows(&old, POINTS);
    assert_eq!(old_points.len(), 8);
    assert_eq!(rows(&new, POINTS), old_points);
    for sql in [
        "SELECT id, definition, label FROM sweeps ORDER BY id",
        "SELECT sweep_id, grid_index, data FROM seeds ORDER BY sweep_id, grid_index",
        "SELECT type, name, tbl_name, sql FROM sqlite_master ORDER BY name",
    ] {
        assert_eq!(rows(&new, sql), rows(&old, sql), "{sql}");
    }
    assert_eq!(
        rows(&new, "PRAGMA user_version"),
        rows(&old, "PRAGMA user_version")
    );
}

#[test]
fn an_old_store_killed_mid_sweep_resumes_to_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_of_fixture(&dir);
    let mut store = Store::open(&path).unwrap();
    let axis: Axis = "apex-velocity=1:9:4".parse().unwrap();
    let mut spec = SweepSpec::new("fixture: failures", Grid::new(vec![axis]).unwrap());
    spec.transcription.knots = 10;
    assert_eq!(
        store.find_sweep(&spec.definition().unwrap()).unwrap(),
        Some(2),
        "the fixture's sweep definition no longer matches this tool's: old stores would not resume"
    );
    let summary = sweep::run(&mut store, &spec, 1, &Silent).unwrap();
    assert_eq!(
        (
            summary.total,
            summary.already_done,
            summary.computed,
            summary.failed
        ),
        (3, 2, 1, 2)
    );
    assert!(store.seed_indices(2).unwrap().is_empty());
    assert_eq!(
        export(&store),
        std::fs::read_to_string(fixture("store-v1-resumed.csv")).unwrap()
    );
}
