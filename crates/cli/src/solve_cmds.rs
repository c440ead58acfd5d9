//! `aaslip solve` and `aaslip utility`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use gait::{GaitSolver, Guess, InitialPoint, Sensitivities, SolvedGait, UtilitySolver, UtilityStart};
use serde_json::{json, Value};

use crate::error::{CliError, EXIT_FAILED, EXIT_OK};
use crate::gait_args::{gait_error, GaitArgs, ModelArg};
use crate::output::{eprint_line, num, print};
use study::atomic::AtomicFile;

/// Solver flags shared by the solving commands.
#[derive(Debug, Clone, Args)]
pub struct SolverArgs {
    /// Print the interior-point solver's iteration log to stderr
    #[arg(long)]
    pub solver_log: bool,
    /// Start the solve from the optimum on a coarser mesh of this many knots (mesh
    /// continuation; default: a fifth of the knots, at least 30, from 100 knots on)
    #[arg(
        long,
        value_name = "N",
        conflicts_with = "no_continuation",
        allow_hyphen_values = true
    )]
    pub coarse_knots: Option<usize>,
    /// Solve directly from the guess, also on fine meshes
    #[arg(long)]
    pub no_continuation: bool,
}

impl SolverArgs {
    /// Solver settings.
    pub fn options(&self) -> nlp::Options {
        let mut o = gait::default_solver_options();
        o.print_log = self.solver_log;
        o
    }

    /// The coarse mesh of the mesh continuation for a mesh of `knots` (`None`: none).
    pub fn continuation(&self, knots: usize) -> Option<usize> {
        if self.no_continuation {
            None
        } else {
            self.coarse_knots.or_else(|| gait::default_coarse_knots(knots))
        }
    }
}

/// `aaslip solve`: one minimum cost-of-transport gait.
#[derive(Debug, Clone, Args)]
pub struct SolveArgs {
    /// Model: with ankle torque (aaslip) or without (aslip)
    #[arg(long, value_enum, default_value_t = ModelArg::Aaslip)]
    pub model: ModelArg,
    #[command(flatten)]
    pub gait: GaitArgs,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Print the result as one JSON object instead of a summary
    #[arg(long)]
    pub json: bool,
    /// Also write the result to FILE.json (the JSON object) or FILE.csv (one row per knot)
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Solve from every distinct cold guess (standard, grounded, aerial) and keep the best,
    /// instead of from the standard guess only
    #[arg(long, conflicts_with = "initial_point")]
    pub all_guesses: bool,
    /// Also write the point a direct cold solve starts from (the standard guess on this mesh)
    /// to FILE, as JSON: the program's variables with their layout, and the gait they belong to
    #[arg(long, value_name = "FILE", conflicts_with_all = ["initial_point", "all_guesses"])]
    pub guess_out: Option<PathBuf>,
    /// Solve directly (no mesh continuation) from the point in FILE (the form --guess-out
    /// writes), which must belong to the same model, gait and transcription
    #[arg(long, value_name = "FILE", conflicts_with = "coarse_knots")]
    pub initial_point: Option<PathBuf>,
}

/// `aaslip utility`: ASLIP and AASLIP optima and the ankle utility.
#[derive(Debug, Clone, Args)]
pub struct UtilityArgs {
    #[command(flatten)]
    pub gait: GaitArgs,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Print the result as one JSON object instead of a summary
    #[arg(long)]
    pub json: bool,
}

/// The settings block recorded in every output.
pub fn settings_json(
    command: &str,
    gait: &GaitArgs,
    model: Option<gait::Model>,
    options: &nlp::Options,
) -> Value {
    let mut s = json!({
        "command": command,
        "params": gait.params(),
        "targets": gait.targets(),
        "transcription": gait.transcription(),
        "solver": options,
    });
    if let Some(m) = model {
        s["model"] = json!(m);
    }
    s
}

pub use study::gait_json::{gait_json, utility_json};

fn tool_fields(v: &mut Value, settings: Value) {
    if let Value::Object(map) = v {
        map.insert("tool".into(), json!("aaslip"));
        map.insert("version".into(), json!(gait::VERSION));
        map.insert("settings".into(), settings);
    }
}

/// The knots of a gait as CSV, after `#` comment lines recording the tool, version and settings.
pub fn gait_csv(g: &SolvedGait, settings: &Value) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# aaslip {} solve", gait::VERSION);
    let _ = writeln!(s, "# settings: {}", settings);
    let _ = writeln!(
        s,
        "# status: {}, cot: {}, energy: {}, distance: {}, stance_time: {}",
        g.status, g.cot, g.energy, g.distance, g.stance_time
    );
    s.push_str("t,x,y,vx,vy,r0,r0_dot,r0_ddot,tau,leg_force,cop\n");
    for k in &g.knots {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{}",
            k.t, k.x, k.y, k.vx, k.vy, k.r0, k.r0_dot, k.r0_ddot, k.tau, k.leg_force, k.cop
        );
    }
    s
}

/// Starts the `--out` file before any solving, so an unwritable one is found at once (exit 3);
/// one that would replace an input (`inputs`) is bad input (exit 2).
fn start_out(path: &Path, inputs: &[PathBuf], flag: &str) -> Result<AtomicFile, CliError> {
    study::atomic::check_not_input(path, inputs)
        .map_err(|e| CliError::bad_input(format!("{flag} '{}': {e}", path.display())))?;
    AtomicFile::create(path, inputs).map_err(|e| out_error(path, e, flag))
}

/// Writes `contents` into the `--out` file and renames it into place.
fn finish_out(mut file: AtomicFile, contents: &str, flag: &str) -> Result<(), CliError> {
    use std::io::Write as _;
    let path = file.path().to_path_buf();
    file.write_all(contents.as_bytes())
        .and_then(|_| file.commit())
        .map_err(|e| out_error(&path, e, flag))
}

fn out_error(path: &Path, e: std::io::Error, flag: &str) -> CliError {
    CliError::io(format!("cannot write '{}' ({flag}): {e}", path.display()))
}

/// Largest apex error of the simulation check a solve is reported without a warning.
pub const APEX_ERROR_WARNING: f64 = 1e-2;

/// A warning when the simulation check of `g` misses the apex by more than
/// [`APEX_ERROR_WARNING`]: the mesh is too coarse for the optimum to be trusted.
pub fn warn_apex_error(g: &SolvedGait) {
    if let Some(v) = &g.verification {
        let worst = v.apex_height_error.abs().max(v.apex_velocity_error.abs());
        if worst.is_nan() || worst > APEX_ERROR_WARNING {
            crate::output::warn(&format!(
                "{} gait: the simulation check misses the apex (height error {:.1e}, velocity \
                 error {:.1e}, more than {APEX_ERROR_WARNING:e}); the mesh is too coarse to trust \
                 this optimum, use more --knots",
                g.model.as_str().to_uppercase(),
                v.apex_height_error,
                v.apex_velocity_error
            ));
        }
    }
}

enum OutKind {
    Json,
    Csv,
}

fn out_kind(path: &Path) -> Result<OutKind, CliError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
    {
        Some(e) if e == "json" => Ok(OutKind::Json),
        Some(e) if e == "csv" => Ok(OutKind::Csv),
        _ => Err(CliError::bad_input(format!(
            "invalid value '{}' for '--out <FILE>': allowed: a file name ending in .json or .csv",
            path.display()
        ))),
    }
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// The first line of every summary: the tool, its version and every setting.
pub fn settings_line(command: &str, gait: &GaitArgs) -> String {
    let (p, t, tr) = (gait.params(), gait.targets(), gait.transcription());
    format!(
        "aaslip {} {command}: m = {}, g = {}, k = {}, c = {}, l0 = {}, lf = {}, R_leg = {}, R_ankle = {}; \
         h = {}, v = {}, alpha = {}; {} knots, {}, {} objective (epsilon {})\n",
        gait::VERSION,
        num(p.mass),
        num(p.gravity),
        num(p.stiffness),
        num(p.damping),
        num(p.leg_length),
        num(p.foot_length),
        num(p.r_leg),
        num(p.r_ankle),
        num(t.apex_height),
        num(t.apex_velocity),
        num(t.alpha),
        tr.knots,
        tr.method.as_str(),
        tr.objective.as_str(),
        tr.smoothing_epsilon
    )
}

/// The human summary of one gait.
pub fn gait_summary(g: &SolvedGait) -> String {
    let mut s = String::new();
    let tr = &g.transcription;
    let _ = writeln!(
        s,
        "{} gait: apex height {}, apex velocity {}, alpha {} ({} knots, {}, {} objective)",
        g.model.as_str().to_uppercase(),
        num(g.apex_height),
        num(g.apex_velocity),
        num(g.alpha),
        tr.knots,
        tr.method.as_str(),
        tr.objective.as_str()
    );
    let _ = writeln!(s, "  status             {}", g.status);
    let _ = writeln!(s, "  family             {}", g.family());
    let _ = writeln!(s, "  cost of transport  {:.6}", g.cot);
    let _ = writeln!(s, "  energy             {:.6}", g.energy);
    let _ = writeln!(s, "  distance           {:.6}", g.distance);
    let _ = writeln!(s, "  stance time        {:.6}", g.stance_time);
    match g.continued_from {
        Some(c) => {
            let _ = writeln!(
                s,
                "  iterations         {} (with the {c}-knot solve that started it)",
                g.iterations
            );
        }
        None => {
            let _ = writeln!(s, "  iterations         {}", g.iterations);
        }
    }
    let _ = writeln!(s, "  solve time         {:.2} ms", g.solve_seconds * 1e3);
    let _ = writeln!(s, "  max violation      {:.1e}", g.max_constraint_violation);
    match &g.verification {
        Some(v) => {
            let _ = writeln!(
                s,
                "  simulation check   apex height error {:.1e}, apex velocity error {:.1e}, max state deviation {:.1e}",
                v.apex_height_error, v.apex_velocity_error, v.max_state_deviation
            );
        }
        None => {
            let _ = writeln!(s, "  simulation check   failed");
        }
    }
    s
}

/// How many elasticities the summary of `solve` lists.
const LISTED_ELASTICITIES: usize = 5;

/// The summary's line of the largest elasticities `(p / CoT) dCoT/dp` of a converged gait.
pub fn elasticities_summary(e: &Sensitivities) -> String {
    let largest: Vec<String> = e
        .largest()
        .into_iter()
        .take(LISTED_ELASTICITIES)
        .map(|(name, v)| format!("{name} {v:+.3}"))
        .collect();
    format!(
        "  elasticities       {} (largest of {}; (p / CoT) dCoT/dp)\n",
        largest.join(", "),
        Sensitivities::NAMES.len()
    )
}

/// Run `aaslip solve`; returns the exit code.
pub fn run_solve(args: &SolveArgs) -> Result<u8, CliError> {
    args.gait.validate()?;
    let kind = args.out.as_deref().map(out_kind).transpose()?;
    let model: gait::Model = args.model.into();
    let (params, targets) = (args.gait.params(), args.gait.targets());
    let transcription = args.gait.transcription();
    let point = args
        .initial_point
        .as_deref()
        .map(|path| read_initial_point(path, model, &params, &targets, &transcription))
        .transpose()?;
    let inputs: Vec<PathBuf> = args.initial_point.iter().cloned().collect();
    let out_file = args
        .out
        .as_deref()
        .map(|p| start_out(p, &inputs, "--out"))
        .transpose()?;
    if let (Some(guess_out), Some(out)) = (&args.guess_out, &args.out) {
        if guess_out == out || study::atomic::same_file(guess_out, out) {
            return Err(CliError::bad_input(format!(
                "--guess-out and --out name the same file '{}'",
                out.display()
            )));
        }
    }
    if let Some(path) = &args.guess_out {
        write_guess(path, model, &args.gait)?;
    }
    let options = args.solver.options();
    // A solve from a given point is direct: a coarse mesh would not start from it.
    let coarse = match point {
        Some(_) => None,
        None => args.solver.continuation(args.gait.knots),
    };
    let mut settings = settings_json("solve", &args.gait, Some(model), &options);
    settings["coarse_knots"] = json!(coarse);
    if let Some(path) = &args.initial_point {
        settings["initial_point"] = json!(path.display().to_string());
    }
    let mut solver = GaitSolver::new(model, &transcription, options).map_err(gait_error)?;
    if coarse != gait::default_coarse_knots(args.gait.knots) {
        solver.set_continuation(coarse).map_err(gait_error)?;
    }
    let guesses = if args.all_guesses {
        Guess::distinct(&params, &targets)
    } else {
        vec![Guess::Standard]
    };
    let mut tried = Vec::with_capacity(guesses.len());
    if let Some(point) = &point {
        let g = solver
            .solve_from_point(&params, &targets, &point.x)
            .map_err(gait_error)?;
        tried.push((Guess::Standard, g));
    } else {
        for &guess in &guesses {
            let g = solver
                .solve_from_guess(&params, &targets, guess)
                .map_err(gait_error)?;
            tried.push((guess, g));
        }
    }
    // (`guesses` is never empty.)
    let best = gait::best_converged(tried.iter().map(|(_, g)| g)).unwrap_or(0);
    let guess = tried.get(best).map_or(Guess::Standard, |(g, _)| *g);
    // A given point is no guess of the family.
    let guess = point.is_none().then_some(guess);
    let summary: Vec<Value> = tried
        .iter()
        .map(|(guess, g)| {
            json!({
                "guess": guess,
                "status": g.status,
                "cot": g.cot,
                "family": g.converged_cot().map(|_| g.family()),
                "iterations": g.iterations,
            })
        })
        .collect();
    let Some((_, g)) = (best < tried.len()).then(|| tried.swap_remove(best)) else {
        return Err(CliError::bad_input("no guess to solve from".to_string()));
    };
    let mut v = gait_json(&g, guess);
    let sens = gait::sensitivities(&g).map_err(gait_error)?;
    let elasticities = sens.map(|s| s.elasticities(&g));
    v["sensitivities"] = json!(sens);
    v["elasticities"] = json!(elasticities);
    if args.all_guesses {
        v["guesses"] = json!(summary);
    }
    tool_fields(&mut v, settings.clone());
    let text = serde_json::to_string_pretty(&v).unwrap_or_default();
    if let (Some(file), Some(kind)) = (out_file, kind) {
        match kind {
            OutKind::Json => finish_out(file, &(text.clone() + "\n"), "--out")?,
            OutKind::Csv => finish_out(file, &gait_csv(&g, &settings), "--out")?,
        }
    }
    if args.json {
        print(&(text + "\n"))?;
    } else {
        let mut text = settings_line("solve", &args.gait) + &gait_summary(&g);
        if args.all_guesses {
            let each: Vec<String> = summary
                .iter()
                .map(|t| {
                    let cot = t["cot"].as_f64().filter(|_| t["family"].is_string());
                    format!(
                        "{} {}",
                        t["guess"].as_str().unwrap_or_default(),
                        cot.map_or_else(
                            || t["status"].as_str().unwrap_or_default().to_string(),
                            |c| format!("{c:.6}")
                        )
                    )
                })
                .collect();
            let _ = writeln!(
                text,
                "kept the {} guess's optimum, a {} gait (CoT by guess: {})",
                guess.unwrap_or(Guess::Standard),
                g.family(),
                each.join(", ")
            );
        }
        if let Some(e) = &elasticities {
            text.push_str(&elasticities_summary(e));
        }
        print(&text)?;
    }
    warn_apex_error(&g);
    if g.is_optimal() {
        Ok(EXIT_OK)
    } else {
        if g.status == nlp::Status::Acceptable {
            eprint_line(
                "error: the solver stalled at a point that meets only its looser acceptable \
                 tolerances, not the requested ones (status acceptable)",
            );
        } else {
            eprint_line(&format!("error: the solver did not converge: {}", g.status));
        }
        Ok(EXIT_FAILED)
    }
}

/// The most bytes `--initial-point` reads: far more than the point of the finest mesh takes
/// (about 30 bytes per variable), few enough to hold in memory.
const MAX_INITIAL_POINT_BYTES: u64 = 64 << 20;

/// Reads and checks the `--initial-point` file: unreadable is exit 3, not a point of this
/// program is exit 2.
fn read_initial_point(
    path: &Path,
    model: gait::Model,
    params: &gait::ModelParams,
    targets: &gait::GaitTargets,
    transcription: &gait::Transcription,
) -> Result<InitialPoint, CliError> {
    use std::io::Read as _;
    let shown = path.display();
    let file = std::fs::File::open(path)
        .map_err(|e| CliError::io(format!("cannot read '{shown}' (--initial-point): {e}")))?;
    let mut text = String::new();
    file.take(MAX_INITIAL_POINT_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| CliError::io(format!("cannot read '{shown}' (--initial-point): {e}")))?;
    if text.len() as u64 > MAX_INITIAL_POINT_BYTES {
        return Err(CliError::bad_input(format!(
            "invalid --initial-point '{shown}': larger than {MAX_INITIAL_POINT_BYTES} bytes"
        )));
    }
    let point: InitialPoint = serde_json::from_str(&text).map_err(|e| {
        CliError::bad_input(format!(
            "invalid --initial-point '{shown}': not an initial point written by --guess-out: {e}"
        ))
    })?;
    point
        .check_for(model, params, targets, transcription)
        .map_err(|e| CliError::bad_input(format!("invalid --initial-point '{shown}': {e}")))?;
    Ok(point)
}

/// Writes the `--guess-out` file: the start of a direct cold solve of this gait.
fn write_guess(path: &Path, model: gait::Model, gait: &GaitArgs) -> Result<(), CliError> {
    let spec = gait::GaitSpec {
        model,
        params: gait.params(),
        targets: gait.targets(),
        transcription: gait.transcription(),
    };
    let point = InitialPoint::from_guess(&spec, Guess::Standard).map_err(gait_error)?;
    let text = serde_json::to_string_pretty(&point)
        .map_err(|e| CliError::io(format!("cannot write '{}' (--guess-out): {e}", path.display())))?;
    let file = start_out(path, &[], "--guess-out")?;
    finish_out(file, &(text + "\n"), "--guess-out")
}

/// Run `aaslip utility`; returns the exit code.
pub fn run_utility(args: &UtilityArgs) -> Result<u8, CliError> {
    args.gait.validate()?;
    let options = args.solver.options();
    let coarse = args.solver.continuation(args.gait.knots);
    let mut settings = settings_json("utility", &args.gait, None, &options);
    settings["coarse_knots"] = json!(coarse);
    let mut solver = UtilitySolver::new(&args.gait.transcription(), options).map_err(gait_error)?;
    if coarse != gait::default_coarse_knots(args.gait.knots) {
        solver.set_continuation(coarse).map_err(gait_error)?;
    }
    let u = solver
        .compute(&args.gait.params(), &args.gait.targets(), None)
        .map_err(gait_error)?;
    if args.json {
        let mut v = utility_json(&u);
        tool_fields(&mut v, settings);
        print(&(serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"))?;
    } else {
        let mut text = settings_line("utility", &args.gait);
        text.push_str(&gait_summary(&u.aslip));
        text.push_str(&gait_summary(&u.aaslip));
        let start = serde_json::to_value(u.aaslip_start)
            .ok()
            .and_then(|v| v.as_str().map(String::from));
        let from = |start: &str, guess: Option<Guess>| match guess {
            Some(g) => format!("the {g} guess"),
            None => format!("the {start} start"),
        };
        let _ = writeln!(
            text,
            "ankle utility: {} % (ASLIP kept from {}, AASLIP from {}; AASLIP cold CoT {}, warm-from-ASLIP CoT {})",
            fmt_opt(u.utility_percent, 3),
            from(u.aslip_start.map_or("unrecorded", UtilityStart::as_str), u.aslip_guess),
            from(&start.unwrap_or_default(), u.aaslip_guess),
            fmt_opt(u.aaslip_cold_cot, 6),
            fmt_opt(u.aaslip_warm_cot, 6)
        );
        let optima: Vec<String> = u
            .all_attempts
            .iter()
            .map(|a| {
                let what = match a.family {
                    Some(f) => format!("{:.6} {f}", a.cot),
                    None => a.status.to_string(),
                };
                let from = a.guess.map_or_else(|| a.start.to_string(), |g| g.to_string());
                format!("{} {from} {what}", a.model)
            })
            .collect();
        let _ = writeln!(text, "solves: {}", optima.join("; "));
        print(&text)?;
    }
    if let Some(util) = u.utility_percent {
        if util < -1e-6 {
            crate::output::warn(&format!(
                "negative ankle utility {util} % (the AASLIP optimum is worse than the ASLIP's)"
            ));
        }
    }
    warn_apex_error(&u.aslip);
    warn_apex_error(&u.aaslip);
    if u.is_optimal() {
        Ok(EXIT_OK)
    } else {
        eprint_line(&format!(
            "error: the solver did not converge: aslip {}, aaslip {}",
            u.aslip.status, u.aaslip.status
        ));
        Ok(EXIT_FAILED)
    }
}
