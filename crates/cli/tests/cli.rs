//! The `aaslip` binary run as a user would.

mod common;

use common::{run, stderr};
use std::process::Output;

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).expect("stdout is one JSON object")
}

/// Every invalid value: exit code 2, one line on stderr naming the flag and the allowed range,
/// nothing on stdout.
#[test]
fn bad_input_is_one_line_naming_flag_and_range() {
    // The gait, transcription and solver flags, which both solving commands take.
    let shared: &[(&[&str], &str, &str)] = &[
        (&["--mass", "abc"], "--mass", "> 0"),
        (&["--mass", "inf"], "--mass", "> 0"),
        (&["--mass", "-1"], "--mass", "> 0"),
        (&["--mass", "0"], "--mass", "> 0"),
        (&["--stiffness", "-20"], "--stiffness", "> 0"),
        (&["--damping", "-0.1"], "--damping", ">= 0"),
        (&["--damping", "-1"], "--damping", ">= 0"),
        (&["--damping", "NaN"], "--damping", ">= 0"),
        (&["--foot-length", "-0.15"], "--foot-length", ">= 0"),
        (&["--gravity", "-inf"], "--gravity", "> 0"),
        (&["--leg-length", "0"], "--leg-length", "> 0"),
        (&["--r-leg", "-1"], "--r-leg", ">= 0"),
        (&["--r-ankle", "x"], "--r-ankle", ">= 0"),
        (&["--alpha", "1.5"], "--alpha", "[0, 1]"),
        (&["--alpha", "2"], "--alpha", "[0, 1]"),
        (&["--alpha", "-0.5"], "--alpha", "[0, 1]"),
        (&["--apex-height", "0"], "--apex-height", "> 0"),
        (&["--apex-height", "-1"], "--apex-height", "> 0"),
        (&["--apex-velocity", "0"], "--apex-velocity", "> 0"),
        (&["--apex-velocity", "fast"], "--apex-velocity", "> 0"),
        (&["--knots", "1"], "--knots", "[3, 2000]"),
        (&["--knots", "2"], "--knots", "[3, 2000]"),
        (&["--knots", "many"], "--knots", "[3, 2000]"),
        (&["--knots", "-5"], "--knots", "[3, 2000]"),
        (&["--coarse-knots", "2"], "--coarse-knots", "3 or more"),
        (
            &["--coarse-knots", "30"],
            "--coarse-knots",
            "fewer than the mesh's knots",
        ),
        (
            &["--knots", "40", "--coarse-knots", "40"],
            "--coarse-knots",
            "fewer than",
        ),
        (&["--method", "euler"], "--method", "trapezoid, hermite-simpson"),
        (&["--method", "rk4"], "--method", "trapezoid, hermite-simpson"),
        (&["--objective", "max"], "--objective", "slack, smooth"),
    ];
    let solve_only: &[(&[&str], &str, &str)] = &[
        (&["--model", "slip"], "--model", "aaslip, aslip"),
        (&["--out", "gait.txt"], "--out", ".json or .csv"),
    ];
    let cases = ["solve", "utility"]
        .into_iter()
        .flat_map(|command| shared.iter().map(move |case| (command, case)))
        .chain(solve_only.iter().map(|case| ("solve", case)));
    for (command, (flags, flag, range)) in cases {
        let args: Vec<&str> = std::iter::once(command).chain(flags.iter().copied()).collect();
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?} should name {flag}: {err}");
        assert!(
            err.contains(range),
            "{args:?} should give the range {range}: {err}"
        );
        assert!(o.stdout.is_empty(), "{args:?}: nothing on stdout");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn unknown_flag_and_subcommand_exit_2() {
    for args in [
        &["solve", "--bogus"][..],
        &["frobnicate"][..],
        &["solve", "--mass"][..],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert_eq!(stderr(&o).lines().count(), 1, "{args:?}: {}", stderr(&o));
    }
}

/// A study command whose store cannot be used: exit code 3, one line on stderr naming the file.
#[test]
fn study_commands_without_a_usable_store_exit_3() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.sqlite");
    let missing = missing.to_str().unwrap();
    let unopenable = dir.path().join("no-such-dir").join("x.sqlite");
    let unopenable = unopenable.to_str().unwrap();
    for (args, says) in [
        (
            vec!["export", "--db", missing, "--csv", "-"],
            "no such results file",
        ),
        (
            vec!["plot", "--db", missing, "--out", "figures"],
            "no such results file",
        ),
        (
            vec!["sweep", "--vary", "alpha=0:1:0.5", "--db", unopenable],
            "results store",
        ),
    ] {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        let db = args[args.iter().position(|a| *a == "--db").unwrap() + 1];
        assert!(err.contains(db) && err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn help_and_version() {
    let o = run(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("solve") && text.contains("utility"));
    let o = run(&["solve", "--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--model",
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
        "--knots",
        "--method",
        "--objective",
        "--json",
        "--out",
    ] {
        assert!(text.contains(flag), "solve --help lists {flag}");
    }
    let o = run(&["--version"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains(env!("CARGO_PKG_VERSION")));
}

const KNOT_FIELDS: [&str; 11] = [
    "t",
    "x",
    "y",
    "vx",
    "vy",
    "r0",
    "r0_dot",
    "r0_ddot",
    "tau",
    "leg_force",
    "cop",
];

#[test]
fn solve_json_has_every_field() {
    let o = run(&["solve", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&o);
    for key in [
        "model",
        "status",
        "cot",
        "energy",
        "distance",
        "stance_time",
        "apex_height",
        "apex_velocity",
        "alpha",
        "params",
        "iterations",
        "solve_seconds",
        "max_constraint_violation",
        "verification",
        "knots",
        "version",
        "settings",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["model"], "aaslip");
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["version"], env!("CARGO_PKG_VERSION"));
    for p in [
        "mass",
        "gravity",
        "stiffness",
        "damping",
        "leg_length",
        "foot_length",
        "r_leg",
        "r_ankle",
    ] {
        assert!(v["params"][p].is_number(), "params.{p}");
    }
    for key in ["apex_height_error", "apex_velocity_error", "max_state_deviation"] {
        assert!(v["verification"][key].is_number(), "verification.{key}");
    }
    let knots = v["knots"].as_array().expect("knots array");
    assert_eq!(knots.len(), 30);
    for k in knots {
        for f in KNOT_FIELDS {
            assert!(k[f].is_number(), "knot field {f}");
        }
    }
    assert_eq!(v["settings"]["transcription"]["knots"], 30);
    assert!(v["cot"].as_f64().unwrap() > 0.0);
    // dCoT/dp and (p / CoT) dCoT/dp for every parameter and target.
    for name in gait::Sensitivities::NAMES {
        let (d, e) = (&v["sensitivities"][name], &v["elasticities"][name]);
        assert!(
            d.is_number() && e.is_number(),
            "sensitivities.{name}, elasticities.{name}"
        );
    }
    let e_h = v["elasticities"]["apex_height"].as_f64().unwrap();
    let d_h = v["sensitivities"]["apex_height"].as_f64().unwrap();
    let relative = (e_h - d_h * v["apex_height"].as_f64().unwrap() / v["cot"].as_f64().unwrap()) / e_h;
    assert!(relative.abs() < 1e-12, "{e_h} {d_h}");
}

#[test]
fn solve_summary_and_csv() {
    let dir = std::env::temp_dir().join(format!("aaslip-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("gait.csv");
    let json_path = dir.join("gait.json");
    let o = run(&[
        "solve",
        "--model",
        "aslip",
        "--knots",
        "20",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for word in [
        "status",
        "cost of transport",
        "distance",
        "stance time",
        "iterations",
        "solve time",
        "elasticities",
    ] {
        assert!(text.contains(word), "summary has {word}: {text}");
    }
    let content = std::fs::read_to_string(&csv).unwrap();
    let mut rows = content.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(rows.next().unwrap(), KNOT_FIELDS.join(","));
    let rows: Vec<&str> = rows.collect();
    assert_eq!(rows.len(), 20);
    for r in rows {
        assert_eq!(
            r.split(',').filter(|c| c.parse::<f64>().is_ok()).count(),
            11,
            "{r}"
        );
    }
    assert!(content.starts_with(&format!("# aaslip {}", env!("CARGO_PKG_VERSION"))));
    assert!(content.contains("\"knots\":20"), "the settings are recorded");

    let o = run(&[
        "solve",
        "--model",
        "aslip",
        "--knots",
        "20",
        "--json",
        "--out",
        json_path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(file, json(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unwritable_output_is_a_file_error() {
    let o = run(&[
        "solve",
        "--model",
        "aslip",
        "--knots",
        "5",
        "--out",
        "/nonexistent-dir/x/gait.json",
    ]);
    assert_eq!(o.status.code(), Some(3));
    let err = stderr(&o);
    assert!(err.contains("--out") && err.lines().count() == 1, "{err}");
}

/// Targets no gait reaches within the force bound: the status is printed, the JSON written with
/// it, exit code 1.
#[test]
fn unreachable_gait_exits_1_with_status() {
    let o = run(&[
        "solve",
        "--model",
        "aslip",
        "--apex-velocity",
        "10",
        "--knots",
        "10",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let v = json(&o);
    assert_ne!(v["status"], "optimal");
    assert!(v["status"].is_string());
    assert!(stderr(&o).contains(v["status"].as_str().unwrap()));
    assert!(v["sensitivities"].is_null() && v["elasticities"].is_null());
}

#[test]
fn utility_json() {
    let o = run(&["utility", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(v["aslip"]["model"], "aslip");
    assert_eq!(v["aaslip"]["model"], "aaslip");
    let u = v["utility_percent"].as_f64().unwrap();
    let (a, b) = (
        v["aslip"]["cot"].as_f64().unwrap(),
        v["aaslip"]["cot"].as_f64().unwrap(),
    );
    assert!((u - 100.0 * (a - b) / a).abs() < 1e-9);
    assert!(u >= -1e-6);
    assert_eq!(v["version"], env!("CARGO_PKG_VERSION"));
    assert!(v["settings"]["params"].is_object());
    assert!(v["aaslip_start"].is_string());
}

/// `solve` starts from the standard guess; `--all-guesses` tries every distinct guess and keeps
/// the best: at h = 0.95, α = 0 the grounded guess's grounded ASLIP optimum, below the standard
/// guess's. Every gait object names its family; the utility records every solve of both models.
#[test]
fn solve_all_guesses_keeps_the_best_and_names_it() {
    let base = [
        "solve",
        "--model",
        "aslip",
        "--apex-height",
        "0.95",
        "--alpha",
        "0",
        "--json",
    ];
    let o = run(&base);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let one = json(&o);
    assert_eq!(one["guess"], "standard");
    assert!(one["family"].is_string());
    assert!(one.get("guesses").is_none());
    let o = run(&[&base[..], &["--all-guesses"]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let all = json(&o);
    let tried = all["guesses"].as_array().unwrap();
    let words: Vec<&str> = tried.iter().map(|t| t["guess"].as_str().unwrap()).collect();
    assert_eq!(words, ["standard", "grounded", "aerial"]);
    let least = tried
        .iter()
        .filter(|t| t["family"].is_string())
        .map(|t| t["cot"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(all["cot"].as_f64().unwrap(), least);
    assert!(all["cot"].as_f64().unwrap() < one["cot"].as_f64().unwrap());
    assert_eq!(all["guess"], "grounded");
    assert_eq!(all["family"], "grounded");
    let o = run(&[
        "solve",
        "--model",
        "aslip",
        "--apex-height",
        "0.95",
        "--alpha",
        "0",
        "--all-guesses",
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("kept the grounded guess's optimum, a grounded gait"));

    let o = run(&["utility", "--apex-height", "0.95", "--alpha", "0", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let u = json(&o);
    assert_eq!(u["aslip_guess"], "grounded");
    assert_eq!(u["aslip"]["guess"], "grounded");
    assert_eq!(u["aslip"]["family"], "grounded");
    assert!(u["aaslip"]["family"].is_string());
    let solves = u["all_attempts"].as_array().unwrap();
    for model in ["aslip", "aaslip"] {
        assert!(
            solves.iter().filter(|a| a["model"] == model).count() >= 4,
            "{model}"
        );
    }
}

/// Fine meshes are solved by continuation from a coarse one unless told otherwise, and the
/// record says so.
#[test]
fn fine_meshes_continue_from_a_coarse_one() {
    let solve_with = |extra: &[&str]| {
        let mut args = vec!["solve", "--model", "aslip", "--knots", "160", "--json"];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        json(&o)
    };
    let default = solve_with(&[]);
    assert_eq!(default["continued_from"], 32);
    assert_eq!(default["settings"]["coarse_knots"], 32);
    let chosen = solve_with(&["--coarse-knots", "40"]);
    assert_eq!(chosen["continued_from"], 40);
    let direct = solve_with(&["--no-continuation"]);
    assert!(direct["continued_from"].is_null());
    assert!(direct["settings"]["coarse_knots"].is_null());
    let cot = |v: &serde_json::Value| v["cot"].as_f64().unwrap();
    for v in [&default, &chosen] {
        assert!((cot(v) - cot(&direct)).abs() < 1e-7 * cot(&direct));
    }
    let o = run(&["solve", "--knots", "160", "--model", "aslip"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("with the 32-knot solve that started it"));
}
