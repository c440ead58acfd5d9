//! A page's request, checked by the CLI's own flag parsers: each parameter becomes its flag and
//! value, parsed by the same `clap` definitions `aaslip utility` uses, so an invalid value gets
//! the CLI's message word for word.

use clap::{CommandFactory, Parser};
use serde_json::{json, Map, Value};

use crate::error::clap_one_line;
use crate::gait_args::{GaitArgs, MethodArg};

/// Most knots the page may ask for: a solve of more would hold a solver thread for long.
pub const MAX_EXPLORE_KNOTS: usize = 200;

/// Longest page id.
const MAX_PAGE_ID: usize = 64;

/// The gait flags alone, to parse a request's parameters with the CLI's definitions.
#[derive(Debug, Parser)]
#[command(
    name = "aaslip explore",
    no_binary_name = true,
    disable_help_flag = true,
    disable_version_flag = true
)]
struct GaitOnly {
    #[command(flatten)]
    gait: GaitArgs,
}

/// A checked request: which page, its sequence number, and the gait.
#[derive(Debug, Clone)]
pub struct GaitRequest {
    /// The page that asked (its solves are coalesced and warm-started together).
    pub page: String,
    /// The page's sequence number of this request: a later one supersedes it.
    pub seq: u64,
    /// The gait, model and transcription flags, validated.
    pub gait: GaitArgs,
}

/// Parses and checks a request body `{"page": ID, "seq": N, "params": {"apex_height": 0.95, …}}`;
/// the error is the one-line message the CLI would print (without its `error: `).
pub fn parse(body: &[u8]) -> Result<GaitRequest, String> {
    let v: Value = serde_json::from_slice(body).map_err(|e| format!("the request is not valid JSON: {e}"))?;
    let Value::Object(mut obj) = v else {
        return Err("the request must be a JSON object".into());
    };
    let page = match obj.remove("page") {
        Some(Value::String(s))
            if (1..=MAX_PAGE_ID).contains(&s.len())
                && s.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_') =>
        {
            s
        }
        _ => {
            return Err(format!(
                "'page' must be 1 to {MAX_PAGE_ID} letters, digits, '-' or '_'"
            ))
        }
    };
    let seq = match obj.remove("seq") {
        Some(Value::Number(n)) => n.as_u64().ok_or("'seq' must be an integer >= 0")?,
        None => 0,
        Some(_) => return Err("'seq' must be an integer >= 0".into()),
    };
    let params = match obj.remove("params") {
        Some(Value::Object(p)) => p,
        None => Map::new(),
        Some(_) => return Err("'params' must be a JSON object".into()),
    };
    if let Some(key) = obj.keys().next() {
        return Err(format!("unexpected field '{key}' (allowed: page, seq, params)"));
    }
    let gait = gait_args(&params)?;
    Ok(GaitRequest { page, seq, gait })
}

/// The gait flags of `params`, each `name: value` read as `--name value` by the CLI's parsers and
/// validated as the CLI validates them.
pub fn gait_args(params: &Map<String, Value>) -> Result<GaitArgs, String> {
    let mut argv = Vec::with_capacity(2 * params.len());
    for (name, value) in params {
        // Only plain names, so a key cannot smuggle `=value` or a second flag into the line.
        if name.is_empty() || name.len() > 32 || !name.bytes().all(|b| b.is_ascii_lowercase() || b == b'_') {
            return Err(format!("unexpected parameter '{name}'"));
        }
        let text = match value {
            Value::Number(n) => n.to_string(),
            Value::String(s) if s.len() <= 64 => s.clone(),
            _ => {
                return Err(format!(
                    "invalid value for '--{}': a number or a short string is expected",
                    name.replace('_', "-")
                ))
            }
        };
        argv.push(format!("--{}", name.replace('_', "-")));
        argv.push(text);
    }
    let gait = GaitOnly::try_parse_from(argv)
        .map_err(|e| clap_one_line(&e))?
        .gait;
    if gait.knots > MAX_EXPLORE_KNOTS {
        return Err(format!(
            "invalid value '{}' for '--knots <N>': out of range, allowed: an integer in [3, {MAX_EXPLORE_KNOTS}] in explore",
            gait.knots
        ));
    }
    gait.validate().map_err(|e| e.message)?;
    Ok(gait)
}

/// The page's parameters: name, flag, the CLI's default and help, and the slider's range (the
/// number box beside it takes any value the CLI takes).
pub fn parameters() -> Value {
    // (name, slider min, max, step): display ranges around the nominal gait.
    const SLIDERS: [(&str, f64, f64, f64); 9] = [
        ("apex_height", 0.6, 1.3, 0.005),
        ("apex_velocity", 0.2, 2.0, 0.01),
        ("alpha", 0.0, 1.0, 0.01),
        ("damping", 0.0, 2.0, 0.01),
        ("stiffness", 5.0, 60.0, 0.5),
        ("foot_length", 0.0, 0.4, 0.005),
        ("r_leg", 0.0, 0.2, 0.001),
        ("r_ankle", 0.0, 2.0, 0.01),
        ("knots", 3.0, MAX_EXPLORE_KNOTS as f64, 1.0),
    ];
    let cmd = GaitOnly::command();
    let arg = |name: &str| cmd.get_arguments().find(|a| a.get_id().as_str() == name);
    let default = |name: &str| {
        arg(name)
            .and_then(|a| {
                a.get_default_values()
                    .first()
                    .and_then(|d| d.to_str())
                    .map(String::from)
            })
            .unwrap_or_default()
    };
    let help = |name: &str| {
        arg(name)
            .and_then(|a| a.get_help().map(|h| h.to_string()))
            .unwrap_or_default()
    };
    let sliders: Vec<Value> = SLIDERS
        .iter()
        .map(|&(name, min, max, step)| {
            json!({
                "name": name,
                "flag": format!("--{}", name.replace('_', "-")),
                "default": default(name).parse::<f64>().ok(),
                "help": help(name),
                "min": min, "max": max, "step": step,
            })
        })
        .collect();
    let methods: Vec<String> = [MethodArg::Trapezoid, MethodArg::HermiteSimpson]
        .iter()
        .filter_map(|m| clap::ValueEnum::to_possible_value(m).map(|p| p.get_name().to_string()))
        .collect();
    json!({
        "sliders": sliders,
        "method": { "flag": "--method", "default": default("method"), "values": methods, "help": help("method") },
        "max_knots": MAX_EXPLORE_KNOTS,
    })
}

/// The `aaslip` command line that computes the same gait (only the flags off their default).
pub fn command_line(command: &str, gait: &GaitArgs) -> String {
    let nominal = GaitOnly::try_parse_from(Vec::<String>::new()).map(|g| g.gait);
    let mut line = format!("aaslip {command}");
    let mut flag = |name: &str, value: String, default: Option<String>| {
        if default.as_deref() != Some(value.as_str()) {
            line.push_str(&format!(" --{} {value}", name.replace('_', "-")));
        }
    };
    let n = nominal.as_ref().ok();
    let num = crate::output::num;
    macro_rules! f {
        ($field:ident) => {
            flag(
                stringify!($field),
                num(gait.$field),
                n.map(|d| num(d.$field)),
            )
        };
    }
    f!(apex_height);
    f!(apex_velocity);
    f!(alpha);
    f!(damping);
    f!(stiffness);
    f!(mass);
    f!(gravity);
    f!(leg_length);
    f!(foot_length);
    f!(r_leg);
    f!(r_ankle);
    flag("knots", gait.knots.to_string(), n.map(|d| d.knots.to_string()));
    let value_name = |v: &dyn Fn() -> Option<clap::builder::PossibleValue>| {
        v().map(|p| p.get_name().to_string()).unwrap_or_default()
    };
    flag(
        "method",
        value_name(&|| clap::ValueEnum::to_possible_value(&gait.method)),
        n.map(|d| value_name(&|| clap::ValueEnum::to_possible_value(&d.method))),
    );
    flag(
        "objective",
        value_name(&|| clap::ValueEnum::to_possible_value(&gait.objective)),
        n.map(|d| value_name(&|| clap::ValueEnum::to_possible_value(&d.objective))),
    );
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(v: Value) -> Map<String, Value> {
        v.as_object().cloned().unwrap_or_default()
    }

    #[test]
    fn values_are_read_as_the_cli_reads_them() {
        let g = gait_args(&params(
            json!({"apex_height": 0.95, "knots": "40", "method": "hermite-simpson"}),
        ))
        .unwrap();
        assert_eq!(
            (g.apex_height, g.knots, g.method),
            (0.95, 40, MethodArg::HermiteSimpson)
        );
        let e = gait_args(&params(json!({"apex_height": -1}))).unwrap_err();
        assert!(
            e.contains("'--apex-height <H>'") && e.contains("allowed: a finite number > 0"),
            "{e}"
        );
        let e = gait_args(&params(json!({"help": 1}))).unwrap_err();
        assert!(e.contains("--help"), "{e}");
        assert!(gait_args(&params(json!({"apex_height=2": 1}))).is_err());
        assert!(gait_args(&params(json!({"knots": 201})))
            .unwrap_err()
            .contains("[3, 200]"));
        assert!(gait_args(&params(json!({"alpha": [1]}))).is_err());
    }

    #[test]
    fn requests_name_their_page() {
        assert!(parse(br#"{"page":"a b","params":{}}"#).is_err());
        assert!(parse(br#"{"page":"p1","seq":-1}"#).is_err());
        assert!(parse(br#"{"page":"p1","extra":1}"#).is_err());
        let r = parse(br#"{"page":"p1","seq":7,"params":{"alpha":0}}"#).unwrap();
        assert_eq!((r.page.as_str(), r.seq, r.gait.alpha), ("p1", 7, 0.0));
    }

    #[test]
    fn the_command_line_names_changed_flags_only() {
        let g = gait_args(&params(json!({"apex_height": 0.95, "method": "hermite-simpson"}))).unwrap();
        assert_eq!(
            command_line("utility", &g),
            "aaslip utility --apex-height 0.95 --method hermite-simpson"
        );
        let p = parameters();
        assert_eq!(p["sliders"][0]["default"], json!(1.0));
        assert_eq!(p["method"]["default"], json!("trapezoid"));
    }
}
