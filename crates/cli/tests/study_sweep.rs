//! The sweep command as a user runs it: bad grids, and a sweep killed with SIGKILL mid-way (in
//! round 0 and in round 1) and resumed equals an uninterrupted one, row for row.

mod common;

use common::aaslip;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const GRID: [&str; 4] = ["--vary", "apex-height=0.9:1.0:0.01", "--vary", "alpha=0:1:0.5"];

fn sweep(db: &Path, jobs: &str) -> Command {
    let mut c = aaslip();
    c.arg("sweep")
        .args(GRID)
        .arg("--db")
        .arg(db)
        .args(["--jobs", jobs, "--label", "kill-test"]);
    c.stdout(Stdio::null()).stderr(Stdio::null());
    c
}

fn export(db: &Path) -> String {
    let out = aaslip()
        .arg("export")
        .arg("--db")
        .arg(db)
        .args(["--csv", "-"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// Rows in `table` of the store, read while another process may be writing it.
fn count(db: &Path, table: &str) -> i64 {
    let Ok(conn) = rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
    else {
        return 0;
    };
    let _ = conn.busy_timeout(Duration::from_secs(5));
    conn.query_row(&format!("SELECT count(*) FROM {table}"), [], |r| r.get(0))
        .unwrap_or(0)
}

/// Starts a sweep and kills it (SIGKILL) once `table` has at least `rows` rows. Returns whether
/// it was killed (rather than finishing first).
fn run_and_kill(db: &Path, table: &str, rows: i64) -> bool {
    let mut child = sweep(db, "2").spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(1200);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success());
            return false;
        }
        if count(db, table) >= rows {
            child.kill().unwrap();
            let status = child.wait().unwrap();
            assert!(!status.success());
            return true;
        }
        assert!(Instant::now() < deadline, "sweep made no progress");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn killed_and_resumed_sweep_equals_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole.sqlite");
    let broken = dir.path().join("broken.sqlite");
    assert!(sweep(&whole, "1").status().unwrap().success());
    let expected = export(&whole);
    let total = 11 * 3;
    assert_eq!(expected.lines().count(), total + 1, "{expected}");

    // Killed in round 0, then in round 1 (whose rows join round 0's until it is complete), then
    // finished.
    assert!(
        run_and_kill(&broken, "seeds", 6),
        "the sweep finished before it could be killed"
    );
    let seeds_after_kill = count(&broken, "seeds");
    assert!(seeds_after_kill >= 6 && seeds_after_kill < total as i64);
    assert!(
        run_and_kill(&broken, "seeds", total as i64 + 6),
        "the sweep finished before it could be killed"
    );
    let seeds_after_kill = count(&broken, "seeds");
    assert!(seeds_after_kill >= total as i64 + 6 && seeds_after_kill < 2 * total as i64);
    assert_eq!(
        count(&broken, "points"),
        0,
        "points are written when the rounds end"
    );
    assert!(sweep(&broken, "2").status().unwrap().success());
    let resumed = export(&broken);
    for (i, (a, b)) in expected.lines().zip(resumed.lines()).enumerate() {
        assert_eq!(a, b, "row {i} differs");
    }
    assert_eq!(expected, resumed);
    // Finished sweeps drop their seeds; a rerun computes nothing.
    assert_eq!(count(&broken, "seeds"), 0);
    let again = sweep(&broken, "2").stdout(Stdio::piped()).output().unwrap();
    assert!(String::from_utf8_lossy(&again.stdout).contains("(0 computed now, 33 reused)"));
}

#[test]
fn another_sweep_in_the_same_file_is_kept_apart() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("two.sqlite");
    let run = |spec: &str| {
        let out = aaslip()
            .arg("sweep")
            .args(["--vary", spec, "--apex-height", "0.95", "--jobs", "2", "--db"])
            .arg(&db)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    run("alpha=0:1:0.5");
    run("alpha=0:1:0.25");
    let csv = export(&db);
    let ids: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(ids.iter().filter(|i| **i == "1").count(), 3);
    assert_eq!(ids.iter().filter(|i| **i == "2").count(), 5);

    // Each sweep gets its own figure.
    let figs = dir.path().join("figs");
    let out = aaslip()
        .arg("plot")
        .arg("--db")
        .arg(&db)
        .arg("--out")
        .arg(&figs)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for stem in ["sweep1-sweep-utility", "sweep2-sweep-utility"] {
        let png = std::fs::read(figs.join(format!("{stem}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{stem}.png");
        let svg = std::fs::read_to_string(figs.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.contains("<polyline") || svg.contains("<path"),
            "{stem}.svg has lines"
        );
    }
}

#[test]
fn bad_grids_are_usage_errors() {
    for bad in [
        vec!["--vary", "height=0:1:0.1"],
        vec!["--vary", "alpha=1:0:0.1"],
        vec!["--vary", "alpha=0.5:0.5:0.1"],
        vec!["--vary", "alpha=0:1:0"],
        vec!["--vary", "alpha=0:1:x"],
        vec!["--vary", "alpha=0:1:0.5", "--vary", "alpha=0:1:0.5"],
        // Six axes: at most five vary at once.
        vec![
            "--vary",
            "alpha=0:1:0.5",
            "--vary",
            "damping=0:1:0.5",
            "--vary",
            "mass=1:2:1",
            "--vary",
            "gravity=1:2:1",
            "--vary",
            "stiffness=10:20:10",
            "--vary",
            "r-leg=0.01:0.02:0.01",
        ],
        vec!["--vary", "alpha=0:1.5:0.5"],
        vec!["--vary", "alpha=0:1:0.5", "--damping", "-1"],
        vec![],
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = aaslip()
            .arg("sweep")
            .args(&bad)
            .arg("--db")
            .arg(dir.path().join("x.sqlite"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("error"), "{bad:?}: {err}");
        assert!(
            !dir.path().join("x.sqlite").exists() || bad.is_empty(),
            "{bad:?} created the store"
        );
    }
}
