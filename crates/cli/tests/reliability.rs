//! Issue 11, one test per item: nothing a user types destroys a store, exhausts the machine or
//! crashes the tool. Each test runs the command, checks its exit code and message, and the files
//! afterwards (byte for byte where nothing may change).

mod common;

use common::{aaslip, stderr};
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A small finished store: 3 points over α at 10 knots (a fraction of a second).
fn small_store(dir: &Path, name: &str, label: &str) -> PathBuf {
    let db = dir.join(name);
    let o = aaslip()
        .args([
            "sweep",
            "--vary",
            "alpha=0:1:0.5",
            "--knots",
            "10",
            "--label",
            label,
            "--db",
        ])
        .arg(&db)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    db
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    aaslip().current_dir(dir).args(args).output().unwrap()
}

/// The one `error:` line of a failed command.
fn error_line(o: &Output) -> String {
    let err = stderr(o);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(lines.len(), 1, "one error line expected: {err}");
    assert!(!err.contains("panicked"), "{err}");
    lines[0].to_string()
}

/// Files in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `true` when this process runs as root, for whom permission bits do not apply.
fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// The binary, run so that permission bits apply: as `nobody` through `setpriv` when the tests
/// run as root.
fn unprivileged() -> Command {
    if is_root() {
        let mut c = Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups"])
            .arg(env!("CARGO_BIN_EXE_aaslip"));
        c
    } else {
        aaslip()
    }
}

fn chmod(path: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    fs::set_permissions(path, fs::Permissions::from_mode(mode)).unwrap();
}

/// Item 1: an output never replaces an input, by name, `./` path, hard link, symbolic link or
/// redirected standard output; a failed export leaves an existing CSV as it was; no temporary
/// file is left behind.
#[test]
fn item1_outputs_never_replace_the_store() {
    let dir = tempfile::tempdir().unwrap();
    let db = small_store(dir.path(), "r.sqlite", "sweep");
    let before = fs::read(&db).unwrap();
    fs::hard_link(&db, dir.path().join("hard.csv")).unwrap();
    std::os::unix::fs::symlink(&db, dir.path().join("soft.csv")).unwrap();
    for out in ["r.sqlite", "./r.sqlite", "hard.csv", "soft.csv", "r.sqlite-wal"] {
        let o = run_in(dir.path(), &["export", "--db", "r.sqlite", "--csv", out]);
        assert_eq!(o.status.code(), Some(2), "{out}: {}", stderr(&o));
        let e = error_line(&o);
        assert!(e.contains("--csv") && e.contains(out), "{e}");
        assert_eq!(fs::read(&db).unwrap(), before, "{out}");
    }
    // `export --csv - >> r.sqlite`.
    let append = fs::OpenOptions::new().append(true).open(&db).unwrap();
    let o = aaslip()
        .current_dir(dir.path())
        .args(["export", "--db", "r.sqlite", "--csv", "-"])
        .stdout(append)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(error_line(&o).contains("standard output"));
    assert_eq!(fs::read(&db).unwrap(), before);

    // A good CSV is replaced whole or not at all.
    let o = run_in(dir.path(), &["export", "--db", "r.sqlite", "--csv", "good.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let good = fs::read(dir.path().join("good.csv")).unwrap();
    assert_eq!(String::from_utf8_lossy(&good).lines().count(), 4);
    let o = run_in(
        dir.path(),
        &["export", "--db", "r.sqlite", "--csv", "good.csv", "--sweep", "7"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(fs::read(dir.path().join("good.csv")).unwrap(), good);
    // Figures drawn twice: the second run replaces them, and nothing else is left.
    for _ in 0..2 {
        let o = run_in(dir.path(), &["plot", "--db", "r.sqlite", "--out", "figs"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    assert_eq!(
        listing(&dir.path().join("figs")),
        ["sweep1-sweep-utility.png", "sweep1-sweep-utility.svg"]
    );
    assert!(
        listing(dir.path()).iter().all(|f| !f.contains(".tmp-")),
        "{:?}",
        listing(dir.path())
    );
    assert_eq!(fs::read(&db).unwrap(), before);
}

/// Item 2: a grid of more than 10⁷ points is refused at once, before anything is allocated or
/// any file is created.
#[test]
fn item2_grid_total_is_capped() {
    let dir = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let o = run_in(
        dir.path(),
        &[
            "sweep",
            "--vary",
            "apex-height=0.6:1.2:0.00001",
            "--vary",
            "alpha=0:1:0.0000100001",
            "--db",
            "big.sqlite",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = error_line(&o);
    assert!(e.contains("--vary") && e.contains("10000000"), "{e}");
    assert!(started.elapsed() < Duration::from_secs(20));
    assert!(listing(dir.path()).is_empty());
}

/// Item 3: reading commands work on a read-only store in a read-only folder and change nothing;
/// an empty or foreign file is never given a schema; a pending write-ahead log that cannot be
/// read without write access says so.
#[test]
fn item3_reading_commands_open_the_store_read_only() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    fs::create_dir(&data).unwrap();
    let db = small_store(&data, "r.sqlite", "sweep");
    let before = fs::read(&db).unwrap();
    let figs = dir.path().join("figs");
    fs::create_dir(&figs).unwrap();
    chmod(dir.path(), 0o755);
    chmod(&figs, 0o777);
    chmod(&db, 0o444);
    chmod(&data, 0o555);
    let listing_before = listing(&data);
    for args in [
        vec!["export", "--csv", "-"],
        vec!["sweeps"],
        vec!["plot", "--out", figs.to_str().unwrap()],
    ] {
        let o = unprivileged().args(&args).arg("--db").arg(&db).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(!o.stdout.is_empty(), "{args:?}");
        assert_eq!(fs::read(&db).unwrap(), before, "{args:?}");
        assert_eq!(listing(&data), listing_before, "{args:?}");
    }
    // A sweep needs to write, and says so.
    let o = unprivileged()
        .args(["sweep", "--vary", "alpha=0:1:0.5", "--knots", "10", "--db"])
        .arg(&db)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(error_line(&o).contains("write access"), "{}", stderr(&o));
    assert_eq!(fs::read(&db).unwrap(), before);
    chmod(&data, 0o755);

    // Empty and foreign files: refused, exit 3, left byte for byte as they were.
    let empty = data.join("empty.sqlite");
    fs::write(&empty, b"").unwrap();
    let text = data.join("notes.txt");
    fs::write(&text, b"not a store\n").unwrap();
    for (file, contents) in [(&empty, &b""[..]), (&text, &b"not a store\n"[..])] {
        for args in [
            vec!["export", "--csv", "-"],
            vec!["sweeps"],
            vec!["plot", "--out", "figs"],
        ] {
            let o = aaslip()
                .current_dir(dir.path())
                .args(&args)
                .arg("--db")
                .arg(file)
                .output()
                .unwrap();
            assert_eq!(o.status.code(), Some(3), "{args:?}: {}", stderr(&o));
            assert!(error_line(&o).contains(&file.display().to_string()));
            assert_eq!(fs::read(file).unwrap(), contents, "{args:?}");
        }
    }

    // A store with a pending write-ahead log (a killed writer), copied while a writer holds
    // it, into a read-only folder: reading it needs the folder, and the error says so.
    let src = small_store(dir.path(), "live.sqlite", "live");
    let pending = dir.path().join("pending");
    fs::create_dir(&pending).unwrap();
    {
        let conn = rusqlite::Connection::open(&src).unwrap();
        conn.pragma_update(None, "wal_autocheckpoint", 0).unwrap();
        let changed = conn
            .execute(
                r#"UPDATE sweeps SET definition = replace(definition, '"label":"live"', '"label":"changed"')"#,
                [],
            )
            .unwrap();
        assert_eq!(changed, 1);
        for suffix in ["", "-wal"] {
            fs::copy(
                format!("{}{suffix}", src.display()),
                pending.join(format!("r.sqlite{suffix}")),
            )
            .unwrap();
        }
    }
    let pdb = pending.join("r.sqlite");
    assert!(fs::metadata(pending.join("r.sqlite-wal")).unwrap().len() > 0);
    let wal_before = fs::read(pending.join("r.sqlite-wal")).unwrap();
    chmod(&pending, 0o555);
    let o = unprivileged()
        .arg("sweeps")
        .arg("--db")
        .arg(&pdb)
        .output()
        .unwrap();
    chmod(&pending, 0o755);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(error_line(&o).contains("write access"), "{}", stderr(&o));
    assert_eq!(fs::read(pending.join("r.sqlite-wal")).unwrap(), wal_before);
    // With the folder writable (for this user) the pending change is read (the log is not
    // skipped).
    let o = aaslip().arg("sweeps").arg("--db").arg(&pdb).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("changed"));
}

/// Item 4: a closed pipe ends quietly with exit 0; a full disk is one line and exit 3; never a
/// panic.
#[test]
fn item4_stdout_errors_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let db = small_store(dir.path(), "r.sqlite", "sweep");
    let db = db.to_str().unwrap();
    let closed: &[&[&str]] = &[
        &["solve", "--json", "--knots", "60"],
        &["solve", "--knots", "10"],
        &["utility", "--knots", "10"],
        &["export", "--db", db, "--csv", "-"],
        &["sweeps", "--db", db],
        &["--help"],
    ];
    for args in closed {
        let mut child = aaslip()
            .args(*args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end before the command writes anything.
        drop(child.stdout.take());
        let mut err = String::new();
        child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(0), "{args:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("error"),
            "{args:?}: {err}"
        );
    }
    let full: &[&[&str]] = &[
        &["solve", "--json", "--knots", "10"],
        &["export", "--db", db, "--csv", "-"],
        &["sweeps", "--db", db],
        &["sweep", "--vary", "alpha=0:1:0.5", "--knots", "10", "--db", db],
    ];
    for args in full {
        let o = aaslip()
            .args(*args)
            .stdout(fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(3), "{args:?}: {}", stderr(&o));
        assert!(
            error_line(&o).contains("No space left"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
}

/// Item 5: `--jobs` above 1024 (or 0) is refused at once.
#[test]
fn item5_jobs_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    for jobs in ["100000", "1025", "0", "99999999999999999999999"] {
        let started = Instant::now();
        let o = run_in(
            dir.path(),
            &[
                "sweep",
                "--vary",
                "alpha=0:1:1",
                "--jobs",
                jobs,
                "--db",
                "j.sqlite",
            ],
        );
        assert_eq!(o.status.code(), Some(2), "{jobs}: {}", stderr(&o));
        let e = error_line(&o);
        assert!(e.contains("--jobs") && e.contains("1024"), "{e}");
        assert!(started.elapsed() < Duration::from_secs(10));
        let o = run_in(dir.path(), &["reproduce", "--quick", "--jobs", jobs]);
        assert_eq!(o.status.code(), Some(2), "{jobs}: {}", stderr(&o));
    }
    assert!(listing(dir.path()).is_empty());
}

/// Item 6: a 400-character label, or one with slashes, gives a short file name inside the
/// output folder, and the other sweeps are drawn too.
#[test]
fn item6_labels_make_safe_file_names() {
    let dir = tempfile::tempdir().unwrap();
    let long = "x".repeat(400);
    let db = small_store(dir.path(), "r.sqlite", &long);
    for label in ["../../escape", "ok"] {
        let o = aaslip()
            .args([
                "sweep",
                "--vary",
                "alpha=0:1:0.5",
                "--knots",
                "10",
                "--label",
                label,
                "--db",
            ])
            .arg(&db)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let o = run_in(dir.path(), &["plot", "--db", "r.sqlite", "--out", "figs"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let files = listing(&dir.path().join("figs"));
    assert_eq!(files.len(), 6, "{files:?}");
    assert!(files.iter().all(|f| f.len() < 100), "{files:?}");
    assert!(
        files.contains(&"sweep2-escape-utility.png".to_string()),
        "{files:?}"
    );
    assert!(files.contains(&"sweep3-ok-utility.svg".to_string()), "{files:?}");
    // (A reader may leave SQLite's side files, `-wal` and `-shm`, beside the store.)
    let top: Vec<String> = listing(dir.path())
        .into_iter()
        .filter(|f| !f.ends_with("-wal") && !f.ends_with("-shm"))
        .collect();
    assert_eq!(top, ["figs", "r.sqlite"]);
}

/// Item 7: a missing sweep names a command that exists, and that command lists the sweeps.
#[test]
fn item7_missing_sweep_points_to_the_listing() {
    let dir = tempfile::tempdir().unwrap();
    small_store(dir.path(), "r.sqlite", "first");
    let o = run_in(
        dir.path(),
        &["export", "--db", "r.sqlite", "--csv", "-", "--sweep", "99"],
    );
    assert_eq!(o.status.code(), Some(2));
    let e = error_line(&o);
    assert!(e.contains("--sweep") && e.contains("99"), "{e}");
    assert!(e.contains("`aaslip sweeps --db r.sqlite`"), "{e}");
    assert!(o.stdout.is_empty());
    let o = run_in(dir.path(), &["sweeps", "--db", "r.sqlite"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines,
        [
            "id\tpoints\tlabel\tvaried",
            "1\t3/3\tfirst\talpha 0..1 (3 values)"
        ]
    );
}

/// Item 8: `-0` and `0` are the same setting, so the second run resumes the first sweep.
#[test]
fn item8_negative_zero_is_zero() {
    let dir = tempfile::tempdir().unwrap();
    for (damping, vary, computed) in [
        ("-0", "alpha=0:1:1", "2 computed now, 0 reused"),
        ("0", "alpha=0:1:1", "0 computed now, 2 reused"),
        ("0", "alpha=-0:1:1", "0 computed now, 2 reused"),
    ] {
        let o = run_in(
            dir.path(),
            &[
                "sweep",
                "--vary",
                vary,
                "--damping",
                damping,
                "--knots",
                "10",
                "--db",
                "z.sqlite",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(
            String::from_utf8_lossy(&o.stdout).contains(computed),
            "{damping} {vary}"
        );
    }
    let o = run_in(dir.path(), &["sweeps", "--db", "z.sqlite"]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 2);
    // The settings line prints 0, not -0.
    let o = run_in(dir.path(), &["solve", "--damping", "-0", "--knots", "10"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("c = 0,"));
}

/// Item 10: store, file and resource errors exit 3, invalid input 2, a failed solve 1; the table
/// is in `--help`.
#[test]
fn item10_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let db = small_store(dir.path(), "r.sqlite", "sweep");
    let newer = dir.path().join("newer.sqlite");
    fs::copy(&db, &newer).unwrap();
    rusqlite::Connection::open(&newer)
        .unwrap()
        .pragma_update(None, "user_version", 999)
        .unwrap();
    let newer_bytes = fs::read(&newer).unwrap();
    for args in [
        vec!["export", "--csv", "-"],
        vec!["plot", "--out", "f"],
        vec!["sweeps"],
        vec!["sweep", "--vary", "alpha=0:1:0.5", "--knots", "10"],
    ] {
        let o = aaslip()
            .current_dir(dir.path())
            .args(&args)
            .arg("--db")
            .arg(&newer)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(3), "{args:?}: {}", stderr(&o));
        assert!(error_line(&o).contains("999"), "{args:?}: {}", stderr(&o));
        assert_eq!(fs::read(&newer).unwrap(), newer_bytes, "{args:?}");
    }
    let o = run_in(dir.path(), &["export", "--db", "missing.sqlite", "--csv", "-"]);
    assert_eq!(o.status.code(), Some(3));
    assert!(error_line(&o).contains("missing.sqlite"));
    let o = run_in(
        dir.path(),
        &["sweep", "--vary", "alpha=0:1:0.5", "--db", "no/such/dir/x.sqlite"],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let o = run_in(
        dir.path(),
        &["solve", "--knots", "10", "--out", "no/such/dir/g.json"],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let o = run_in(dir.path(), &["solve", "--mass", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run_in(dir.path(), &["solve", "--apex-velocity", "10", "--knots", "10"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = run_in(dir.path(), &["--help"]);
    let help = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(help.contains("Exit codes:"), "{help}");
    for code in [
        "0  success",
        "1  the solver did not converge",
        "2  invalid input",
        "3  a store",
    ] {
        assert!(help.contains(code), "{code}: {help}");
    }
}

/// Item 11: too-large integers, long numbers, an empty store, `--out` checked before solving,
/// and a warning when the simulation check misses the apex.
#[test]
fn item11_smaller_items() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["solve", "--knots", "99999999999999999999"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(error_line(&o).contains("--knots") && error_line(&o).contains("too large"));

    let o = run_in(dir.path(), &["solve", "--damping", "1e-300", "--knots", "5"]);
    let first = String::from_utf8_lossy(&o.stdout)
        .lines()
        .next()
        .unwrap_or("")
        .to_string();
    assert!(first.contains("c = 1e-300,"), "{first}");
    assert!(first.len() < 300, "{first}");

    let empty = dir.path().join("empty.sqlite");
    drop(study::store::Store::open(&empty).unwrap());
    let empty_bytes = fs::read(&empty).unwrap();
    let o = run_in(dir.path(), &["plot", "--db", "empty.sqlite", "--out", "figs"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(error_line(&o).contains("nothing to plot"), "{}", stderr(&o));
    assert_eq!(fs::read(&empty).unwrap(), empty_bytes);
    assert!(!dir.path().join("figs").exists());

    // `--out` is checked before solving: no solver log line precedes the error.
    let o = run_in(
        dir.path(),
        &[
            "solve",
            "--knots",
            "10",
            "--solver-log",
            "--out",
            "no/such/dir/g.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(3));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(error_line(&o).contains("--out"));
    assert!(o.stdout.is_empty());

    let o = run_in(dir.path(), &["solve", "--knots", "3"]);
    let err = stderr(&o);
    assert!(
        err.contains("warning:") && err.contains("simulation check") && err.contains("1e-2"),
        "{err}"
    );
    let o = run_in(dir.path(), &["solve"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}
