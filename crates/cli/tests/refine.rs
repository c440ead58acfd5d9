//! `aaslip refine` as a user runs it: a table with four-decimal apex heights, JSON, and errors.

mod common;

use common::{run, stderr};

#[test]
fn refine_prints_located_heights_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("r.sqlite");
    let db = db.to_str().unwrap();
    let out = run(&[
        "sweep",
        "--vary",
        "apex-height=0.94:0.96:0.01",
        "--alpha",
        "0",
        "--knots",
        "12",
        "--db",
        db,
        "--jobs",
        "1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(&["refine", "--db", db, "--jobs", "1"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("peak U = "))
        .unwrap_or_else(|| panic!("{text}"));
    // "peak U = X.XX % at h = 0.XXXX"
    let at = line.split(" at h = ").nth(1).unwrap();
    let h: String = at
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    assert_eq!(h.split('.').nth(1).map(str::len), Some(4), "{line}");
    let out = run(&["refine", "--db", db, "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let lines: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(lines.as_array().map(Vec::len), Some(1));
    assert!(lines[0]["peak"]["h"].as_f64().is_some());
}

#[test]
fn refine_errors_are_one_line_with_the_documented_codes() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.sqlite");
    let out = run(&["refine", "--db", missing.to_str().unwrap()]);
    // A file error, and no store is created.
    assert_eq!(out.status.code(), Some(3));
    assert!(!missing.exists());
    assert!(stderr(&out).contains("no such results file"), "{}", stderr(&out));
    let db = dir.path().join("a.sqlite");
    let db = db.to_str().unwrap();
    let out = run(&[
        "sweep",
        "--vary",
        "alpha=0:1:1",
        "--knots",
        "10",
        "--db",
        db,
        "--jobs",
        "1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(&["refine", "--db", db]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("no sweep varies apex height"),
        "{}",
        stderr(&out)
    );
    // A sweep the store does not have, and one without apex height, are bad input.
    for id in ["7", "1"] {
        let out = run(&["refine", "--db", db, "--sweep", id]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert_eq!(stderr(&out).lines().count(), 1, "{}", stderr(&out));
        assert!(stderr(&out).contains("'--sweep'"), "{}", stderr(&out));
    }
}

#[test]
fn refine_flags_use_the_shared_parsers() {
    for (flag, value) in [
        ("--jobs", "0"),
        ("--jobs", "2000"),
        ("--sweep", "x"),
        ("--sweep", "99999999999999999999"),
    ] {
        let out = run(&["refine", "--db", "none.sqlite", flag, value]);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}: {}", stderr(&out));
        assert!(stderr(&out).contains(flag), "{}", stderr(&out));
    }
}

/// A version 1 store: a reading command says what to run, `aaslip migrate` upgrades it, then it
/// reads.
#[test]
fn a_reading_command_on_an_old_store_says_to_migrate_and_migrate_does() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("old.sqlite");
    let fixture =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../study/tests/fixtures/store-v1.sqlite");
    std::fs::copy(fixture, &db).unwrap();
    let db = db.to_str().unwrap();
    let out = run(&["export", "--db", db, "--csv", "-"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stderr(&out).contains("aaslip migrate --db"), "{}", stderr(&out));
    let out = run(&["migrate", "--db", db]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(&["export", "--db", db, "--csv", "-"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let missing = dir.path().join("none.sqlite");
    let out = run(&["migrate", "--db", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(3));
    assert!(!missing.exists());
}
