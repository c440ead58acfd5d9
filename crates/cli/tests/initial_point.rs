//! `solve --guess-out` and `solve --initial-point`: the exported start, the solve from it, and
//! the refusal of points that do not belong to the solve.

mod common;

use std::process::Output;

use common::{run, stderr};

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

/// The written point is the direct cold start: solving from it takes the cold solve's
/// iterations to the same optimum, and records the file in its settings.
#[test]
fn the_exported_guess_starts_the_same_solve() {
    let dir = tempfile::tempdir().unwrap();
    let guess = dir.path().join("guess.json");
    let g = guess.to_str().unwrap();
    for model in ["aslip", "aaslip"] {
        let cold = run(&["solve", "--model", model, "--json", "--guess-out", g]);
        assert!(cold.status.success(), "{}", stderr(&cold));
        let point: serde_json::Value = serde_json::from_slice(&std::fs::read(&guess).unwrap()).unwrap();
        assert_eq!(point["format"], "aaslip-initial-point");
        assert_eq!(point["spec"]["model"], model);
        let per_point = point["layout"]["per_point"].as_array().unwrap().len();
        assert_eq!(point["x"].as_array().unwrap().len(), 30 * per_point + 3);
        // No temporary file is left beside it.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let from = run(&["solve", "--model", model, "--json", "--initial-point", g]);
        assert!(from.status.success(), "{}", stderr(&from));
        let (a, b) = (json(&cold), json(&from));
        assert_eq!(a["iterations"], b["iterations"]);
        assert_eq!(a["cot"], b["cot"]);
        assert_eq!(b["settings"]["initial_point"], g);
        assert!(
            b.get("guess").is_none(),
            "a given point is no guess of the family"
        );
    }
}

/// A fine mesh's point is solved directly (no continuation), to the continued solve's optimum.
#[test]
fn a_fine_point_is_solved_directly() {
    let dir = tempfile::tempdir().unwrap();
    let guess = dir.path().join("guess.json");
    let g = guess.to_str().unwrap();
    let base = ["solve", "--model", "aslip", "--knots", "120", "--json"];
    let continued = run(&[&base[..], &["--guess-out", g]].concat());
    assert!(continued.status.success(), "{}", stderr(&continued));
    let direct = run(&[&base[..], &["--initial-point", g]].concat());
    assert!(direct.status.success(), "{}", stderr(&direct));
    let plain = run(&[&base[..], &["--no-continuation"]].concat());
    let (c, d, p) = (json(&continued), json(&direct), json(&plain));
    assert_eq!(c["continued_from"], 30);
    assert!(d["continued_from"].is_null());
    assert_eq!(d["iterations"], p["iterations"]);
    let rel = (c["cot"].as_f64().unwrap() - d["cot"].as_f64().unwrap()).abs() / c["cot"].as_f64().unwrap();
    assert!(rel < 1e-7, "{rel}");
}

/// A point of another model, mesh or gait, a damaged file or a missing one: one line naming
/// the problem; exit 2 for what is in the file, 3 for a file that cannot be read.
#[test]
fn points_that_do_not_fit_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let guess = dir.path().join("guess.json");
    let g = guess.to_str().unwrap();
    let made = run(&["solve", "--model", "aaslip", "--guess-out", g]);
    assert!(made.status.success(), "{}", stderr(&made));
    let cases: [(&[&str], &str); 4] = [
        (&["--model", "aslip"], "aaslip model"),
        (&["--knots", "31"], "30 knots"),
        (&["--apex-height", "0.9"], "another gait"),
        (&["--damping", "0.3"], "another gait"),
    ];
    for (flags, says) in cases {
        let o = run(&[&["solve", "--initial-point", g][..], flags].concat());
        assert_eq!(o.status.code(), Some(2), "{flags:?}");
        let e = stderr(&o);
        assert!(e.contains(says) && e.lines().count() == 1, "{flags:?}: {e}");
    }
    let mut point: serde_json::Value = serde_json::from_slice(&std::fs::read(&guess).unwrap()).unwrap();
    point["x"].as_array_mut().unwrap().pop();
    let short = dir.path().join("short.json");
    std::fs::write(&short, point.to_string()).unwrap();
    let o = run(&["solve", "--initial-point", short.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("variables"), "{}", stderr(&o));
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"x\": [1, 2]}").unwrap();
    let o = run(&["solve", "--initial-point", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not an initial point"), "{}", stderr(&o));
    let missing = dir.path().join("missing.json");
    let o = run(&["solve", "--initial-point", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    // The output may not replace the point it starts from, nor the start file the output.
    let o = run(&["solve", "--initial-point", g, "--out", g]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = run(&["solve", "--guess-out", g, "--out", g]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // Flags that would not start from the point conflict with it.
    for flags in [&["--all-guesses"][..], &["--coarse-knots", "10"]] {
        let o = run(&[&["solve", "--initial-point", g][..], flags].concat());
        assert_eq!(o.status.code(), Some(2), "{flags:?}");
    }
}
