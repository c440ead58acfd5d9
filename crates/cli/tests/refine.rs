//! `aaslip refine` as a user runs it: a table with four-decimal apex heights, JSON, and errors.

mod common;

use common::{run, stderr};

/// A sweep over apex height 0.94–0.96 at 12 knots into `db`, with `extra` flags.
fn small_sweep(db: &str, extra: &[&str]) {
    let mut args = vec![
        "sweep",
        "--vary",
        "apex-height=0.94:0.96:0.01",
        "--knots",
        "12",
        "--db",
        db,
        "--jobs",
        "1",
    ];
    args.extend_from_slice(extra);
    let out = run(&args);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn refine_prints_located_heights_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("r.sqlite");
    let db = db.to_str().unwrap();
    small_sweep(db, &["--alpha", "0"]);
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

/// `refine --at` of a sweep with more axes gives the lines that refining a sweep of the slice's
/// axes gives; a value off the grid is exit 2 naming the axis and its values.
#[test]
fn refine_at_a_slice_locates_what_the_sweep_of_its_axes_does() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = small_sweep;
    let refine = |db: &str, at: &[&str]| -> serde_json::Value {
        let mut args = vec!["refine", "--db", db, "--jobs", "1", "--json"];
        for a in at {
            args.extend_from_slice(&["--at", a]);
        }
        let out = run(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    // Apex height × α × damping, α and damping at one value each (so that no neighbour along
    // them changes a point), against apex height × damping at that α.
    let three = dir.path().join("three.sqlite");
    let three = three.to_str().unwrap();
    sweep(three, &["--vary", "alpha=0", "--vary", "damping=0.4"]);
    let two = dir.path().join("two.sqlite");
    let two = two.to_str().unwrap();
    sweep(two, &["--alpha", "0", "--vary", "damping=0.4"]);
    // Without --at a three-axis sweep is refused, and says what to do.
    let out = run(&["refine", "--db", three, "--jobs", "1"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stderr(&out).contains("--at"), "{}", stderr(&out));
    let sliced = refine(three, &["alpha=0"]);
    let whole = refine(two, &[]);
    let located = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|l| {
                let mut l = l.clone();
                l.as_object_mut().unwrap().remove("sweep_id");
                l.as_object_mut().unwrap().remove("slice");
                l
            })
            .collect()
    };
    assert_eq!(located(&sliced), located(&whole));
    assert!(sliced[0]["peak"]["h"].as_f64().is_some(), "{sliced}");
    // A line of the slice names what the slice fixed; the 2-D sweep's line has nothing more.
    assert_eq!(sliced[0]["slice"], serde_json::json!([["alpha", 0.0]]));
    assert!(whole[0].get("slice").is_none(), "{whole}");
    // The 1-D slice is the same line (its stored points reused): the same located values,
    // named by both fixed values.
    let line = refine(three, &["alpha=0", "damping=0.4"]);
    assert_eq!(line[0]["peak"], whole[0]["peak"]);
    assert_eq!(line[0]["crossings"], whole[0]["crossings"]);
    assert_eq!(
        line[0]["slice"],
        serde_json::json!([["alpha", 0.0], ["damping", 0.4]])
    );
    let out = run(&[
        "refine",
        "--db",
        three,
        "--jobs",
        "1",
        "--at",
        "alpha=0",
        "--at",
        "damping=0.4",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("alpha = 0, damping = 0.4"), "{text}");
    // `plot --at` draws the slice (a sweep of three axes is drawn only through one).
    let figs = dir.path().join("figs");
    let figs_arg = figs.to_str().unwrap();
    let out = run(&["plot", "--db", three, "--out", figs_arg]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("--at"), "{}", stderr(&out));
    let out = run(&["plot", "--db", three, "--out", figs_arg, "--at", "alpha=0"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let listed = String::from_utf8(out.stdout).unwrap();
    assert!(listed.contains("-at-alpha0-map.png"), "{listed}");
    let out = run(&["plot", "--db", three, "--out", figs_arg, "--at", "alpha=0.5"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("its values: 0"), "{}", stderr(&out));
    for (at, says) in [
        ("alpha=0.5", "its values: 0"),
        ("mass=1", "does not vary mass"),
        ("apex-height=0.95", "lines run along apex height"),
        ("alpha", "alpha"),
    ] {
        let out = run(&["refine", "--db", three, "--at", at]);
        assert_eq!(out.status.code(), Some(2), "{at}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(says) && stderr(&out).contains("--at"),
            "{at}: {}",
            stderr(&out)
        );
    }
}
