//! Gaits and utility results as the JSON objects that `aaslip solve --json` and
//! `aaslip utility --json` print, shared by the CLI, the live page and the Python package so
//! that all three give the same object.

use gait::{Guess, SolvedGait, UtilityResult};
use serde_json::{json, Value};

/// A gait as JSON: without the raw optimizer point, with its `family` and, if a cold guess
/// started it, that `guess`.
pub fn gait_json(g: &SolvedGait, guess: Option<Guess>) -> Value {
    let mut v = serde_json::to_value(g).unwrap_or(Value::Null);
    if let Value::Object(map) = &mut v {
        map.remove("raw");
        map.insert("family".into(), json!(g.family()));
        if let Some(guess) = guess {
            map.insert("guess".into(), json!(guess));
        }
    }
    v
}

/// A utility result as JSON (its gaits as [`gait_json`] gives them).
pub fn utility_json(u: &UtilityResult) -> Value {
    json!({
        "aslip": gait_json(&u.aslip, u.aslip_guess),
        "aaslip": gait_json(&u.aaslip, u.aaslip_guess),
        "utility_percent": u.utility_percent,
        "aaslip_start": u.aaslip_start,
        "aaslip_cold_cot": u.aaslip_cold_cot,
        "aaslip_warm_cot": u.aaslip_warm_cot,
        "aaslip_neighbour_cot": u.aaslip_neighbour_cot,
        "attempts": u.attempts,
        "aslip_start": u.aslip_start,
        "aslip_guess": u.aslip_guess,
        "aaslip_guess": u.aaslip_guess,
        "all_attempts": u.all_attempts,
        "polish_tol": u.polish_tol,
    })
}
