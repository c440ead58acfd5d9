//! The whole command line on generated argument lists: every command with its real flags and
//! random values (numbers, junk, extremes). Never a panic or a signal, always exit 0, 1, 2 or 3;
//! invalid input is one line on stderr naming a flag. Meshes and grids stay small so the cases
//! run in seconds.

mod common;

use common::{aaslip, stderr};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The real-valued gait and model flags.
const NUMBER_FLAGS: [&str; 11] = [
    "--apex-height",
    "--apex-velocity",
    "--alpha",
    "--damping",
    "--stiffness",
    "--mass",
    "--gravity",
    "--leg-length",
    "--foot-length",
    "--r-leg",
    "--r-ankle",
];

/// A value for a number flag: mostly plausible, often extreme or junk.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (0.05f64..2.0).prop_map(|v| format!("{v:.3}")),
        1 => any::<f64>().prop_map(|v| v.to_string()),
        1 => (-2.0f64..0.0).prop_map(|v| format!("{v}")),
        2 => prop::sample::select(vec![
            "-0", "0", "1", "nan", "NaN", "inf", "-inf", "1e-300", "1e309", "", " ", "abc",
            "0x10", "1,5", "--", "99999999999999999999", "5e-324",
        ])
        .prop_map(String::from),
        1 => "[ -~]{0,6}",
    ]
}

/// A value for an integer flag: small valid counts, or something that is not.
fn integer(valid: &'static [&'static str]) -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(valid.to_vec()).prop_map(String::from),
        1 => prop::sample::select(vec![
            "0", "-1", "2", "2001", "99999999999999999999", "1e3", "x", "", "4.5", "+5",
        ])
        .prop_map(String::from),
        1 => any::<i64>().prop_map(|v| v.to_string()),
    ]
}

/// Flags of the gait, model and transcription, each with a generated value.
fn gait_flags() -> impl Strategy<Value = Vec<String>> {
    let number_flag =
        (prop::sample::select(NUMBER_FLAGS.to_vec()), number()).prop_map(|(f, v)| vec![f.to_string(), v]);
    let choice = prop_oneof![
        Just(vec!["--method".to_string(), "trapezoid".into()]),
        Just(vec!["--method".to_string(), "hermite-simpson".into()]),
        Just(vec!["--method".to_string(), "euler".into()]),
        Just(vec!["--objective".to_string(), "smooth".into()]),
        Just(vec!["--objective".to_string(), "slack".into()]),
        Just(vec!["--objective".to_string(), "max".into()]),
    ];
    let knots = integer(&["3", "4", "5", "6", "8"]).prop_map(|v| vec!["--knots".to_string(), v]);
    let flag = prop_oneof![4 => number_flag, 1 => choice, 1 => knots];
    prop::collection::vec(flag, 0..4).prop_map(|v| v.concat())
}

/// `--knots` small unless the generated flags set it (a later flag wins in clap... or is an
/// error: both are fine here, the run stays short).
fn with_small_mesh(mut args: Vec<String>) -> Vec<String> {
    if !args.iter().any(|a| a == "--knots") {
        args.extend(["--knots".to_string(), "5".to_string()]);
    }
    args
}

fn solve_args() -> impl Strategy<Value = Vec<String>> {
    let extra = prop_oneof![
        Just(vec![]),
        Just(vec!["--json".to_string()]),
        Just(vec!["--model".to_string(), "aslip".into()]),
        Just(vec!["--model".to_string(), "slip".into()]),
        Just(vec!["--no-continuation".to_string()]),
        integer(&["3", "4"]).prop_map(|v| vec!["--coarse-knots".to_string(), v]),
        prop::sample::select(vec!["g.json", "g.csv", "g.txt", "no/dir/g.json", "."])
            .prop_map(|f| vec!["--out".to_string(), f.to_string()]),
    ];
    (
        prop::sample::select(vec!["solve", "utility"]),
        gait_flags(),
        prop::collection::vec(extra, 0..3),
    )
        .prop_map(|(cmd, gait, extra)| {
            let mut args = vec![cmd.to_string()];
            args.extend(gait);
            args.extend(extra.concat());
            with_small_mesh(args)
        })
}

fn vary() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "alpha=0:1:1",
        "apex-height=0.9:1:0.1",
        "damping=-0,0.4",
        "stiffness=15:20:5",
        "alpha=0:2:1",
        "alpha=0:1:0",
        "alpha=1:0:0.5",
        "height=1",
        "alpha",
        "alpha=0:1:1e-9",
        "alpha=0:0.6:0.00001,0.7:1.3:0.00001",
        "BIG",
        "mass=-1",
        "",
    ])
    .prop_map(String::from)
}

fn sweep_args() -> impl Strategy<Value = Vec<String>> {
    let extra = prop_oneof![
        integer(&["1", "2"]).prop_map(|v| vec!["--jobs".to_string(), v]),
        "[ -~]{0,20}".prop_map(|l| vec!["--label".to_string(), l]),
        Just(vec!["--label".to_string(), "y".repeat(400)]),
        Just(vec!["--db".to_string(), "no/dir/s.sqlite".into()]),
    ];
    (
        prop::collection::vec(vary(), 1..3),
        gait_flags(),
        prop::collection::vec(extra, 0..3),
    )
        .prop_map(|(vary, gait, extra)| {
            let mut args = vec!["sweep".to_string()];
            for v in vary {
                args.extend(["--vary".to_string(), v]);
            }
            // Both axes allowed alone, too many points together (alone each would run for hours).
            if args.len() == 3 && args[2] == "BIG" {
                args.truncate(1);
                args.extend(
                    [
                        "--vary",
                        "apex-height=0.6:1.2:0.00001",
                        "--vary",
                        "alpha=0:1:0.0000100001",
                    ]
                    .map(String::from),
                );
            }
            args.extend(gait);
            args.extend(extra.concat());
            if !args.iter().any(|a| a == "--db") {
                args.extend(["--db".to_string(), "s.sqlite".into()]);
            }
            with_small_mesh(args)
        })
}

fn reading_args() -> impl Strategy<Value = Vec<String>> {
    let db = prop::sample::select(vec!["r.sqlite", "missing.sqlite", "junk.txt", "."]);
    let export = (
        prop::sample::select(vec![
            "-",
            "out.csv",
            "r.sqlite",
            "./r.sqlite",
            ".",
            "no/dir/o.csv",
        ]),
        prop::option::of(integer(&["1", "2"])),
        any::<bool>(),
    )
        .prop_map(|(csv, sweep, times)| {
            let mut a = vec!["export".to_string(), "--csv".into(), csv.to_string()];
            if let Some(s) = sweep {
                a.extend(["--sweep".to_string(), s]);
            }
            if times {
                a.push("--times".into());
            }
            a
        });
    let plot = prop::sample::select(vec!["figs", "r.sqlite", "no/dir"])
        .prop_map(|d| vec!["plot".to_string(), "--out".into(), d.to_string()]);
    let list = Just(vec!["sweeps".to_string()]);
    (prop_oneof![export, plot, list], db).prop_map(|(mut a, db)| {
        a.extend(["--db".to_string(), db.to_string()]);
        a
    })
}

fn any_args() -> impl Strategy<Value = Vec<String>> {
    let args = prop_oneof![3 => solve_args(), 3 => sweep_args(), 3 => reading_args()];
    // Now and then a flag no command has, or a missing value.
    (
        args,
        prop::option::weighted(0.1, prop::sample::select(vec!["--bogus", "--db"])),
    )
        .prop_map(|(mut a, junk)| {
            if let Some(j) = junk {
                a.push(j.to_string());
            }
            a
        })
}

/// A small finished store, made once.
fn store() -> &'static Path {
    static STORE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, db) = STORE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("r.sqlite");
        let o = aaslip()
            .args(["sweep", "--vary", "alpha=0:1:1", "--knots", "5", "--db"])
            .arg(&db)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        (dir, db)
    });
    db
}

fn check(args: &[String]) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(store(), dir.path().join("r.sqlite")).unwrap();
    std::fs::write(dir.path().join("junk.txt"), b"junk\n").unwrap();
    let store_before = std::fs::read(dir.path().join("r.sqlite")).unwrap();
    // Output into files and a deadline, so that a case that hangs fails instead of stalling.
    let (out_file, err_file) = (dir.path().join(".stdout"), dir.path().join(".stderr"));
    let mut child = aaslip()
        .current_dir(dir.path())
        .args(args)
        .stdout(std::fs::File::create(&out_file).unwrap())
        .stderr(std::fs::File::create(&err_file).unwrap())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Err(TestCaseError::fail(format!("{args:?}: still running after 60 s")));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let err = String::from_utf8_lossy(&std::fs::read(&err_file).unwrap()).into_owned();
    let code = status.code();
    if std::env::var_os("PROPTEST_CLI_TRACE").is_some() {
        eprintln!("{code:?} {args:?}");
    }
    prop_assert!(
        matches!(code, Some(0..=3)),
        "{args:?}: exit {code:?} (a signal if None): {err}"
    );
    prop_assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{args:?}: {err}"
    );
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    match code {
        Some(0) => prop_assert!(errors.is_empty(), "{args:?}: {err}"),
        Some(2) => {
            prop_assert_eq!(err.lines().count(), 1, "{:?}: {}", args, err);
            prop_assert_eq!(errors.len(), 1, "{:?}: {}", args, err);
            prop_assert!(errors[0].contains("'--"), "{args:?} names no flag: {err}");
        }
        _ => prop_assert!(!errors.is_empty(), "{args:?}: {err}"),
    }
    // Reading commands never change the store; a sweep into it is a different file name.
    if !args.iter().any(|a| a == "sweep") {
        prop_assert_eq!(
            std::fs::read(dir.path().join("r.sqlite")).unwrap(),
            store_before,
            "{:?}",
            args
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        failure_persistence: None,
        max_shrink_iters: 64,
        ..ProptestConfig::default()
    })]

    #[test]
    fn any_command_line_ends_with_a_known_exit_code(args in any_args()) {
        check(&args)?;
    }
}
