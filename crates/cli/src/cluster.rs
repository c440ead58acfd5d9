//! Sweeps past one machine: `aaslip sweep --shard`, `aaslip merge` and `aaslip slurm`.
//!
//! `slurm submit` writes readable job scripts into `DIR/slurm/` and submits, per round, an array
//! job of the shards and a merge job (`--dependency=afterany`) that runs `aaslip slurm next`:
//! it merges the round, then resubmits the missing shards (at most [`MAX_ATTEMPTS`] times per
//! round) or submits the next round, or ends. Everything is read back from the files in `DIR`,
//! so any step can be rerun by hand.

use clap::{Args, Subcommand};
use serde::{Deserialize, Serialize};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;
use study::merge::{MergeError, MergeOptions, MergeReport, Next};
use study::shard::{round_dir, ShardError, ShardId, ShardOutcome, RESULTS_FILE};

use crate::error::{CliError, EXIT_OK};
use crate::gait_args::{jobs_count, GaitArgs};
use crate::output::{eprint_line, print};
use crate::study_cmds::{store_error, sweep_error, sweep_spec, SweepArgs};

/// Submissions of one round's shards before `slurm next` gives up and says how to resubmit.
pub const MAX_ATTEMPTS: u32 = 3;

/// Parses `K/N` for clap.
pub fn parse_shard(text: &str) -> Result<ShardId, String> {
    text.parse()
}

fn shard_error(dir: &Path, e: ShardError) -> CliError {
    match e {
        ShardError::Sweep(e) => sweep_error(&dir.join(RESULTS_FILE), e),
        ShardError::NotReady(m) | ShardError::OtherSweep(m) => CliError::bad_input(m),
        ShardError::Io { .. } => CliError::io(e.to_string()),
    }
}

/// `aaslip sweep … --shard K/N --round R --dir D`.
pub fn run_shard(
    spec: &study::sweep::SweepSpec,
    shard: ShardId,
    round: u32,
    dir: &Path,
    jobs: usize,
) -> Result<u8, CliError> {
    let progress = study::progress::auto();
    let options = study::sweep::RunOptions::default();
    let outcome = study::shard::run_shard(dir, spec, shard, round, jobs, progress.as_ref(), &options)
        .map_err(|e| shard_error(dir, e))?;
    let text = match outcome {
        ShardOutcome::Done {
            path,
            points,
            computed,
        } => format!(
            "shard {shard}, round {round}: {points} points in {} ({computed} computed now)\n",
            path.display()
        ),
        ShardOutcome::AlreadyMerged => {
            format!("shard {shard}, round {round}: the round is already merged; nothing to do\n")
        }
        ShardOutcome::Complete { rounds } => {
            format!(
                "shard {shard}, round {round}: the sweep is complete after {rounds} rounds; nothing to do\n"
            )
        }
    };
    print(&text)?;
    Ok(EXIT_OK)
}

/// `aaslip merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The sharded sweep's directory.
    #[arg(long, value_name = "DIR")]
    pub dir: PathBuf,
    /// The round to merge.
    #[arg(long, value_name = "R")]
    pub round: u32,
    /// The number of shards the round must have (default: as the shard files say).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=study::shard::MAX_SHARDS as u64))]
    pub shards: Option<u64>,
    /// When this round ends the sweep, keep its seeds in the results (as `sweep --keep-seeds`).
    #[arg(long)]
    pub keep_seeds: bool,
}

fn merge_error(e: MergeError) -> CliError {
    match e {
        MergeError::NotReady(_) => CliError::bad_input(e.to_string()),
        MergeError::Results { path, source } => sweep_error(&path, source),
        _ => CliError::io(e.to_string()),
    }
}

fn list(v: &[usize]) -> String {
    v.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(",")
}

/// The report of a merge, for people; the last line says what comes next.
fn describe(dir: &Path, r: &MergeReport) -> String {
    let mut t = String::new();
    let n = r.shards.map_or("?".to_string(), |n| n.to_string());
    if r.merged {
        t.push_str(&format!(
            "round {}: {n} shards, each of the {} grid points present once; merged into {}\n",
            r.round,
            r.total,
            r.results.display()
        ));
    } else if r.already_merged {
        t.push_str(&format!(
            "round {}: already merged into {}\n",
            r.round,
            r.results.display()
        ));
    }
    if let Some(i) = r.improved {
        t.push_str(&format!(
            "round {}: {i} of {} points improved\n",
            r.round, r.total
        ));
    }
    if !r.missing.is_empty() {
        t.push_str(&format!("missing shards (of {n}): {}\n", list(&r.missing)));
    }
    for (k, have, want) in &r.incomplete {
        t.push_str(&format!("incomplete shard {k}: {have} of {want} points\n"));
    }
    t.push_str(&match r.next {
        Next::Round(next) => format!(
            "another round is needed: run round {next} of every shard (--round {next}), then `aaslip merge --dir {} --round {next}`\n",
            dir.display()
        ),
        Next::Done { rounds, cap_hit } => format!(
            "no further round is needed: the sweep is complete after {rounds} rounds{}; {} reads like any store\n",
            if cap_hit { " (stopped at the round cap, still improving)" } else { "" },
            r.results.display()
        ),
        Next::Shards if r.shards.is_none() => format!(
            "no shard files of round {} in {}: run the shards first\n",
            r.round,
            round_dir(dir, r.round).display()
        ),
        Next::Shards => format!(
            "round {} is not merged: rerun the missing and incomplete shards (--round {}), then merge again\n",
            r.round, r.round
        ),
    });
    t
}

/// `aaslip merge`: exit 0 whether or not another round is needed (or shards are missing).
pub fn merge(a: MergeArgs) -> Result<u8, CliError> {
    let options = MergeOptions {
        shards: a.shards.map(|n| n as usize),
        keep_seeds: a.keep_seeds,
        ..MergeOptions::default()
    };
    let r = study::merge::merge(&a.dir, a.round, &options).map_err(merge_error)?;
    print(&describe(&a.dir, &r))?;
    Ok(EXIT_OK)
}

/// `aaslip slurm`.
#[derive(Debug, Subcommand)]
pub enum SlurmCommand {
    /// Write the job scripts of a sharded sweep into DIR/slurm and submit its first round.
    Submit(Box<SubmitArgs>),
    /// Show a sharded sweep's rounds, shards done, failed tasks and how to resubmit them.
    Status(StatusArgs),
    /// What the merge job runs: merge round R, then resubmit missing shards or submit the next
    /// round (run it by hand to resume a sweep).
    Next(NextArgs),
}

/// `aaslip slurm submit`.
#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// A varied parameter, as for `aaslip sweep` (one to five).
    #[arg(long = "vary", value_name = "NAME=START:STOP:STEP", value_parser = |s: &str| s.parse::<study::grid::Axis>().map_err(|e| e.to_string()), required = true)]
    pub vary: Vec<study::grid::Axis>,
    /// A name for the sweep.
    #[arg(long, default_value = "sweep", allow_hyphen_values = true)]
    pub label: String,
    /// Worker threads per shard (default: --cpus-per-task).
    #[arg(long, value_name = "J", value_parser = jobs_count, allow_hyphen_values = true)]
    pub jobs: Option<usize>,
    /// The fixed settings, as for `aaslip sweep`.
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Shards per round: the array tasks.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=study::shard::MAX_SHARDS as u64))]
    pub shards: u64,
    /// The sweep's directory (on a file system every node sees).
    #[arg(long, value_name = "DIR")]
    pub dir: PathBuf,
    /// Slurm partition.
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,
    /// Time limit of each task (Slurm's --time).
    #[arg(long, value_name = "T")]
    pub time: Option<String>,
    /// Slurm account.
    #[arg(long, value_name = "A")]
    pub account: Option<String>,
    /// CPUs of each task.
    #[arg(long, value_name = "C", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub cpus_per_task: u32,
    /// Another sbatch option for every job, e.g. --sbatch-arg=--qos=long (repeatable).
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// Write the scripts but submit nothing.
    #[arg(long)]
    pub no_submit: bool,
    /// Keep the last round's seeds in the results (as `sweep --keep-seeds`), for `refine`.
    #[arg(long)]
    pub keep_seeds: bool,
}

/// `aaslip slurm status`.
#[derive(Debug, Args)]
pub struct StatusArgs {
    /// The sweep's directory.
    #[arg(long, value_name = "DIR")]
    pub dir: PathBuf,
}

/// `aaslip slurm next`.
#[derive(Debug, Args)]
pub struct NextArgs {
    /// The sweep's directory.
    #[arg(long, value_name = "DIR")]
    pub dir: PathBuf,
    /// The round to merge.
    #[arg(long, value_name = "R")]
    pub round: u32,
    /// Run by the merge job: give up resubmitting after the attempts' limit.
    #[arg(long, hide = true)]
    pub from_job: bool,
}

/// What `submit` leaves in `DIR/slurm/config.json`, read by `next` and `status`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Config {
    shards: usize,
    /// The sweep flags the shards run with.
    sweep_args: Vec<String>,
    /// Submissions per round so far.
    attempts: std::collections::BTreeMap<u32, u32>,
    /// Every job submitted: (round, what, job id, array).
    jobs: Vec<(u32, String, String, String)>,
    /// The last merge keeps the last round's seeds.
    #[serde(default)]
    keep_seeds: bool,
}

fn slurm_dir(dir: &Path) -> PathBuf {
    dir.join("slurm")
}

fn config_path(dir: &Path) -> PathBuf {
    slurm_dir(dir).join("config.json")
}

fn read_config(dir: &Path) -> Result<Config, CliError> {
    let path = config_path(dir);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        CliError::io(format!(
            "{}: {e} (is {} a directory written by `aaslip slurm submit`?)",
            path.display(),
            dir.display()
        ))
    })?;
    serde_json::from_str(&text).map_err(|e| CliError::io(format!("{}: {e}", path.display())))
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    study::atomic::write_atomic(path, &[], |w| w.write_all(text.as_bytes()))
        .map_err(|e| CliError::io(format!("cannot write {}: {e}", path.display())))
}

fn write_config(dir: &Path, c: &Config) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(c).map_err(|e| CliError::io(e.to_string()))?;
    write_file(&config_path(dir), &(text + "\n"))
}

/// `text` quoted for a POSIX shell.
fn quote(text: &str) -> String {
    if !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_=./:,+@%".contains(c))
    {
        return text.to_string();
    }
    format!("'{}'", text.replace('\'', "'\\''"))
}

/// Refuses `--partition/--time/--account/--sbatch-arg` values that would break the `#SBATCH`
/// lines they are written into: a newline or other control character would end the line
/// (and could start a shell command), and values other than options are not options.
fn check_sbatch_values(a: &SubmitArgs) -> Result<(), CliError> {
    let named = [
        ("--partition", &a.partition),
        ("--time", &a.time),
        ("--account", &a.account),
    ];
    for (flag, v) in named {
        if let Some(v) = v {
            // Slurm's names and times: letters, digits and a few separators.
            if v.is_empty()
                || !v
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.:,+@".contains(c))
            {
                return Err(CliError::bad_input(format!(
                    "invalid value {v:?} for '{flag}': only ASCII letters, digits and - _ . : , + @ are allowed"
                )));
            }
        }
    }
    for v in &a.sbatch_args {
        if !v.starts_with('-') || v.chars().any(|c| c.is_control()) || v.trim() != v {
            return Err(CliError::bad_input(format!(
                "invalid value {v:?} for '--sbatch-arg': an sbatch option (starting with -) on one line, \
                 without control characters or surrounding spaces"
            )));
        }
    }
    Ok(())
}

/// The sweep flags of `submit`'s command line: every argument after `submit` but the Slurm ones.
fn sweep_flags(raw: &[OsString]) -> Result<Vec<String>, CliError> {
    const OWN: [&str; 9] = [
        "--shards",
        "--dir",
        "--partition",
        "--time",
        "--account",
        "--cpus-per-task",
        "--sbatch-arg",
        "--no-submit",
        "--keep-seeds",
    ];
    const SWITCHES: [&str; 2] = ["--no-submit", "--keep-seeds"];
    let start = raw
        .iter()
        .position(|a| a == "submit")
        .ok_or_else(|| CliError::bad_input("slurm submit: cannot find its arguments"))?;
    let mut out = Vec::new();
    let mut it = raw[start + 1..].iter();
    while let Some(a) = it.next() {
        let a = a
            .to_str()
            .ok_or_else(|| CliError::bad_input("slurm submit: arguments must be UTF-8"))?;
        let name = a.split_once('=').map_or(a, |(n, _)| n);
        if OWN.contains(&name) {
            if !SWITCHES.contains(&name) && !a.contains('=') {
                it.next();
            }
            continue;
        }
        out.push(a.to_string());
    }
    Ok(out)
}

fn absolute(dir: &Path) -> Result<PathBuf, CliError> {
    std::fs::create_dir_all(slurm_dir(dir).join("logs"))
        .map_err(|e| CliError::io(format!("cannot create {}: {e}", slurm_dir(dir).display())))?;
    dir.canonicalize()
        .map_err(|e| CliError::io(format!("{}: {e}", dir.display())))
}

/// The job scripts: a shard task (`shard.sh R`, array index K) and the merge (`merge.sh R`).
fn scripts(a: &SubmitArgs, dir: &Path, flags: &[String]) -> Result<(String, String), CliError> {
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| CliError::io(format!("cannot find the aaslip binary: {e}")))?;
    let exe = quote(&exe.to_string_lossy());
    let d = quote(&dir.to_string_lossy());
    let logs = dir.join("slurm").join("logs");
    let mut common = String::new();
    for (flag, v) in [
        ("--partition", &a.partition),
        ("--time", &a.time),
        ("--account", &a.account),
    ] {
        if let Some(v) = v {
            common.push_str(&format!("#SBATCH {flag}={v}\n"));
        }
    }
    for x in &a.sbatch_args {
        common.push_str(&format!("#SBATCH {x}\n"));
    }
    let mut sweep: Vec<String> = flags.iter().map(|f| quote(f)).collect();
    if a.jobs.is_none() {
        sweep.push(format!("--jobs {}", a.cpus_per_task));
    }
    let shard = format!(
        "#!/bin/bash\n\
         # One shard of one round of the sweep in {dir}: written by `aaslip slurm submit`.\n\
         # Submitted as: sbatch --array=0-{last} {dir}/slurm/shard.sh ROUND\n\
         # A requeued or resubmitted task resumes its shard file and gives the same results.\n\
         #SBATCH --job-name=aaslip-shard\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --requeue\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --output={logs}/shard-%A_%a.out\n\
         {common}\
         set -euo pipefail\n\
         exec {exe} sweep {sweep} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --round \"$1\" --dir {d}\n",
        dir = dir.display(),
        last = a.shards - 1,
        cpus = a.cpus_per_task,
        logs = logs.display(),
        sweep = sweep.join(" "),
        n = a.shards,
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Merges one round of the sweep in {dir} once its shards ended (--dependency=afterany),\n\
         # then resubmits missing shards or submits the next round: written by `aaslip slurm submit`.\n\
         #SBATCH --job-name=aaslip-merge\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --requeue\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --output={logs}/merge-%j.out\n\
         {common}\
         set -euo pipefail\n\
         exec {exe} slurm next --from-job --dir {d} --round \"$1\"\n",
        dir = dir.display(),
        logs = logs.display(),
    );
    Ok((shard, merge))
}

/// Runs `sbatch --parsable ARGS`, returning the job id.
fn sbatch(args: &[String]) -> Result<String, CliError> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| CliError::io(format!("cannot run sbatch: {e} (is Slurm installed here?)")))?;
    if !out.status.success() {
        return Err(CliError::io(format!(
            "sbatch {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    // `--parsable` prints `id` or `id;cluster`.
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(CliError::io(format!(
            "sbatch printed no job id: `{}`",
            text.trim()
        )));
    }
    Ok(id)
}

/// The job id of a submission recorded before `sbatch` returned it: `pending@SECONDS`, the Unix
/// time it was recorded.
const PENDING: &str = "pending";

/// How long a recorded submission may wait for `sbatch`; an older one was left by a process
/// that died in between (a killed merge job), and no longer stops another submission.
const PENDING_STALE_SECONDS: u64 = 600;

fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

fn is_pending(id: &str) -> bool {
    id.starts_with(PENDING)
}

/// Whether `id` is a recorded submission that `sbatch` can no longer be answering.
fn is_stale_pending(id: &str, now: u64) -> bool {
    is_pending(id)
        && id
            .strip_prefix("pending@")
            .and_then(|t| t.parse::<u64>().ok())
            .is_none_or(|t| now.saturating_sub(t) > PENDING_STALE_SECONDS)
}

/// Holds `DIR/slurm/lock` (an advisory lock, released when dropped): every change of
/// `config.json` reads, changes and writes it under the lock, so two writers in one
/// directory (a merge job and a user's `slurm next`) never lose each other's updates.
fn lock(dir: &Path) -> Result<std::fs::File, CliError> {
    let path = slurm_dir(dir).join("lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| CliError::io(format!("cannot open {}: {e}", path.display())))?;
    file.lock()
        .map_err(|e| CliError::io(format!("cannot lock {}: {e}", path.display())))?;
    Ok(file)
}

/// Reads the configuration, changes it with `f` and writes it back, under the lock.
fn update_config<T>(dir: &Path, f: impl FnOnce(&mut Config) -> T) -> Result<T, CliError> {
    let _lock = lock(dir)?;
    let mut c = read_config(dir)?;
    let out = f(&mut c);
    write_config(dir, &c)?;
    Ok(out)
}

/// Submits the shards `array` of `round` and the merge after them and records both jobs,
/// unless `skip` finds a reason in the recorded state (then it returns that reason). The
/// submission is recorded, under the lock, before `sbatch` runs (and removed if it fails), so
/// a second `slurm next` of the same round (a requeued merge job) sees it and submits nothing.
fn submit_round(
    dir: &Path,
    round: u32,
    array: &str,
    skip: impl FnOnce(&Config) -> Option<String>,
) -> Result<String, CliError> {
    let now = unix_now();
    let pending = format!("{PENDING}@{now}");
    let reserved = update_config(dir, |c| {
        c.jobs.retain(|j| !is_stale_pending(&j.2, now));
        if let Some(why) = skip(c) {
            return Some(why);
        }
        *c.attempts.entry(round).or_insert(0) += 1;
        c.jobs
            .push((round, "shards".into(), pending.clone(), array.to_string()));
        None
    })?;
    if let Some(why) = reserved {
        return Ok(why);
    }
    let is_ours =
        |j: &(u32, String, String, String)| j.0 == round && j.1 == "shards" && j.2 == pending && j.3 == array;
    let s = slurm_dir(dir);
    let submitted = sbatch(&[
        format!("--array={array}"),
        s.join("shard.sh").display().to_string(),
        round.to_string(),
    ])
    .and_then(|shard_job| {
        let merge_job = sbatch(&[
            format!("--dependency=afterany:{shard_job}"),
            s.join("merge.sh").display().to_string(),
            round.to_string(),
        ])
        .inspect_err(|_| {
            // Shards without their merge would run unrecorded beside the next attempt's.
            let _ = Command::new("scancel").arg(&shard_job).status();
        })?;
        Ok((shard_job, merge_job))
    });
    let (shard_job, merge_job) = match submitted {
        Ok(jobs) => jobs,
        Err(e) => {
            // Nothing was submitted (or shards, cancelled, without their merge): forget it, so
            // that the next attempt submits again.
            update_config(dir, |c| {
                if let Some(i) = c.jobs.iter().rposition(is_ours) {
                    c.jobs.remove(i);
                }
            })?;
            return Err(e);
        }
    };
    update_config(dir, |c| {
        match c.jobs.iter_mut().rev().find(|j| is_ours(j)) {
            Some(j) => j.2 = shard_job.clone(),
            None => c
                .jobs
                .push((round, "shards".into(), shard_job.clone(), array.to_string())),
        }
        c.jobs
            .push((round, "merge".into(), merge_job.clone(), String::new()));
    })?;
    Ok(format!(
        "round {round}: submitted shards {array} as job {shard_job}, merge as job {merge_job}\n"
    ))
}

/// `aaslip slurm …`.
pub fn slurm(c: SlurmCommand) -> Result<u8, CliError> {
    match c {
        SlurmCommand::Submit(a) => submit(*a),
        SlurmCommand::Status(a) => status(a),
        SlurmCommand::Next(a) => next(a),
    }
}

fn submit(a: SubmitArgs) -> Result<u8, CliError> {
    let raw: Vec<OsString> = std::env::args_os().collect();
    let flags = sweep_flags(&raw)?;
    // The sweep the shards will run, checked here before anything is written or submitted.
    let sweep_args = SweepArgs {
        vary: a.vary.clone(),
        db: PathBuf::from("sweep.sqlite"),
        jobs: a.jobs,
        label: a.label.clone(),
        keep_seeds: false,
        shard: None,
        round: None,
        dir: None,
        gait: a.gait.clone(),
    };
    let spec = sweep_spec(&sweep_args)?;
    check_sbatch_values(&a)?;
    let dir = absolute(&a.dir)?;
    let held = lock(&dir)?;
    if config_path(&dir).exists() {
        return Err(CliError::bad_input(format!(
            "invalid value '{}' for '--dir': it already holds a submitted sweep (`aaslip slurm status --dir {}`); \
             use a new directory",
            a.dir.display(),
            a.dir.display()
        )));
    }
    let (shard, merge) = scripts(&a, &dir, &flags)?;
    write_file(&slurm_dir(&dir).join("shard.sh"), &shard)?;
    write_file(&slurm_dir(&dir).join("merge.sh"), &merge)?;
    let config = Config {
        shards: a.shards as usize,
        sweep_args: flags,
        attempts: Default::default(),
        jobs: Vec::new(),
        keep_seeds: a.keep_seeds,
    };
    write_config(&dir, &config)?;
    drop(held);
    let mut text = format!(
        "sweep `{}`: {} points in {} shards; job scripts in {}\n",
        spec.label,
        spec.grid.len(),
        a.shards,
        slurm_dir(&dir).display()
    );
    if a.no_submit {
        text.push_str(&format!(
            "not submitted; to submit round 0: sbatch --array=0-{} {}/shard.sh 0, then \
             sbatch --dependency=afterany:JOBID {}/merge.sh 0\n",
            a.shards - 1,
            slurm_dir(&dir).display(),
            slurm_dir(&dir).display()
        ));
    } else {
        text.push_str(&submit_round(&dir, 0, &format!("0-{}", a.shards - 1), |_| None)?);
    }
    print(&text)?;
    Ok(EXIT_OK)
}

fn next(a: NextArgs) -> Result<u8, CliError> {
    let c = read_config(&a.dir)?;
    let options = MergeOptions {
        shards: Some(c.shards),
        keep_seeds: c.keep_seeds,
        ..MergeOptions::default()
    };
    let r = study::merge::merge(&a.dir, a.round, &options).map_err(merge_error)?;
    let mut text = describe(&a.dir, &r);
    // The merge job's own id: a requeued merge job whose round has a later merge job leaves
    // the submitting to that one.
    let me = std::env::var("SLURM_JOB_ID").ok().filter(|_| a.from_job);
    let superseded = move |c: &Config| -> Option<String> {
        let me = me.as_deref()?;
        let mine = c.jobs.iter().position(|j| j.1 == "merge" && j.2 == me)?;
        let later = c.jobs[mine + 1..]
            .iter()
            .find(|j| j.1 == "merge" && j.0 >= a.round)?;
        Some(format!(
            "nothing submitted: merge job {} (round {}) came after this one ({me}) and submits what follows\n",
            later.2, later.0
        ))
    };
    match r.next {
        Next::Done { .. } => {}
        Next::Round(round) => {
            let all = format!("0-{}", c.shards - 1);
            text.push_str(&submit_round(&a.dir, round, &all, |c| {
                if let Some(why) = superseded(c) {
                    return Some(why);
                }
                c.jobs.iter().find(|j| j.0 == round && j.1 == "shards").map(|j| {
                    format!(
                        "round {round} was already submitted (job {}): nothing submitted\n",
                        j.2
                    )
                })
            })?);
        }
        Next::Shards => {
            let mut redo: Vec<usize> = r.missing.clone();
            redo.extend(r.incomplete.iter().map(|x| x.0));
            redo.sort_unstable();
            if redo.is_empty() {
                redo = (0..c.shards).collect();
            }
            let tried = c.attempts.get(&a.round).copied().unwrap_or(0);
            if a.from_job && tried >= MAX_ATTEMPTS {
                print(&text)?;
                return Err(CliError::failed(format!(
                    "round {}: shards {} still missing after {tried} submissions; see {}/slurm/logs, \
                     then resubmit with `aaslip slurm next --dir {} --round {}`",
                    a.round,
                    list(&redo),
                    a.dir.display(),
                    a.dir.display(),
                    a.round
                )));
            }
            // Shards of this round still queued or running will finish what is missing.
            let live = live_shard_jobs(&c, a.round);
            if !live.is_empty() {
                text.push_str(&format!(
                    "shards of round {} are still queued or running (job {}): nothing submitted\n",
                    a.round,
                    live.join(", ")
                ));
            } else {
                text.push_str(&submit_round(&a.dir, a.round, &list(&redo), superseded)?);
            }
        }
    }
    print(&text)?;
    Ok(EXIT_OK)
}

/// The recorded shard jobs of `round` that `squeue` still lists (empty without `squeue`).
fn live_shard_jobs(c: &Config, round: u32) -> Vec<String> {
    let ours: Vec<&str> = c
        .jobs
        .iter()
        .filter(|j| j.0 == round && j.1 == "shards" && !is_pending(&j.2))
        .map(|j| j.2.as_str())
        .collect();
    let live = queued(c);
    ours.into_iter()
        .filter(|id| {
            live.iter().any(|l| {
                let job = l.split_whitespace().next().unwrap_or("");
                job == *id || job.strip_prefix(*id).is_some_and(|rest| rest.starts_with('_'))
            })
        })
        .map(str::to_string)
        .collect()
}

/// Ids of the sweep's jobs that `sbatch` accepted (not those still being submitted).
fn submitted_ids(c: &Config) -> Vec<&str> {
    c.jobs
        .iter()
        .map(|j| j.2.as_str())
        .filter(|id| !is_pending(id))
        .collect()
}

/// Job ids of the sweep still queued or running (empty if `squeue` is not there).
fn queued(c: &Config) -> Vec<String> {
    let ids = submitted_ids(c);
    if ids.is_empty() {
        return Vec::new();
    }
    let Ok(out) = Command::new("squeue")
        .args(["--noheader", "--format=%i %T", "--jobs", &ids.join(",")])
        .output()
    else {
        return Vec::new();
    };
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.trim().to_string())
        .filter(|l| !l.is_empty())
        .collect()
}

/// Slurm's states of a task that ended without finishing its work.
const FAILED_STATES: [&str; 8] = [
    "FAILED",
    "PREEMPTED",
    "NODE_FAIL",
    "TIMEOUT",
    "OUT_OF_MEMORY",
    "CANCELLED",
    "BOOT_FAIL",
    "DEADLINE",
];

/// The sweep's tasks that `sacct` reports failed, preempted, timed out or cancelled, as
/// `JOBID_TASK STATE (exit CODE)`; `None` if `sacct` is not there or fails (no accounting).
fn sacct_failures(c: &Config) -> Option<Vec<String>> {
    let ids = submitted_ids(c);
    if ids.is_empty() {
        return Some(Vec::new());
    }
    let out = Command::new("sacct")
        .args([
            "--noheader",
            "--parsable2",
            "--format=JobID,State,ExitCode",
            "--jobs",
            &ids.join(","),
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    Some(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| {
                let mut f = l.split('|');
                let (id, state, code) = (f.next()?.trim(), f.next()?.trim(), f.next().unwrap_or("").trim());
                // A job's steps (`.batch`, `.extern`) repeat its state.
                let word = state.split_whitespace().next().unwrap_or("");
                (!id.contains('.') && FAILED_STATES.contains(&word))
                    .then(|| format!("{id} {state} (exit {code})"))
            })
            .collect(),
    )
}

fn status(a: StatusArgs) -> Result<u8, CliError> {
    let c = read_config(&a.dir)?;
    let results = a.dir.join(RESULTS_FILE);
    let mut text = format!("{}: {} shards per round\n", a.dir.display(), c.shards);
    // The state of the merged results: complete, or the last merged round.
    let mut round = 0;
    if results.exists() {
        let store = study::store::Store::open_read_only(&results).map_err(|e| store_error(&results, e))?;
        let sweeps = store.sweeps().map_err(|e| store_error(&results, e))?;
        if let Some(s) = sweeps.first() {
            if let Some(rounds) = s.rounds {
                text.push_str(&format!(
                    "complete: {} points after {rounds} rounds{} in {}\n",
                    s.finished,
                    if s.round_cap_hit { " (round cap)" } else { "" },
                    results.display()
                ));
                print(&text)?;
                return Ok(EXIT_OK);
            }
            let merged = store.seed_rounds(s.id).map_err(|e| store_error(&results, e))?;
            if let Some(m) = merged.iter().rfind(|m| m.points >= s.def.grid.len()) {
                text.push_str(&format!(
                    "merged: round {} ({} of {} points improved)\n",
                    m.round,
                    m.improved,
                    s.def.grid.len()
                ));
                round = m.round + 1;
            }
        }
    } else {
        text.push_str("merged: nothing yet\n");
    }
    let options = MergeOptions {
        shards: Some(c.shards),
        dry_run: true,
        ..MergeOptions::default()
    };
    let r = study::merge::merge(&a.dir, round, &options).map_err(merge_error)?;
    let mut redo: Vec<usize> = r.missing.clone();
    redo.extend(r.incomplete.iter().map(|x| x.0));
    redo.sort_unstable();
    text.push_str(&format!(
        "round {round}: {} of {} shards done\n",
        c.shards - redo.len(),
        c.shards
    ));
    for (k, have, want) in &r.incomplete {
        text.push_str(&format!("  shard {k}: {have} of {want} points\n"));
    }
    if !r.missing.is_empty() {
        text.push_str(&format!("  not started: {}\n", list(&r.missing)));
    }
    let live = queued(&c);
    if !live.is_empty() {
        text.push_str(&format!("jobs queued or running: {}\n", live.join(", ")));
    }
    if let Some((_, _, id, array)) = c.jobs.iter().rev().find(|j| j.0 == round && j.1 == "shards") {
        text.push_str(&format!(
            "last submission of round {round}: job {id} (tasks {array})\n"
        ));
    }
    match sacct_failures(&c) {
        Some(failed) if !failed.is_empty() => text.push_str(&format!(
            "sacct: tasks that failed, were preempted or were cancelled (requeued ones rerun with the same results): {}\n",
            failed.join(", ")
        )),
        Some(_) => {}
        None => text.push_str("sacct: not available (no job accounting here); failed tasks are found from the shard files\n"),
    }
    if live.is_empty() && !redo.is_empty() {
        text.push_str(&format!(
            "failed tasks: {} (logs in {}/slurm/logs)\nto resubmit them: aaslip slurm next --dir {} --round {round}\n",
            list(&redo),
            a.dir.display(),
            a.dir.display()
        ));
    } else if live.is_empty() && redo.is_empty() {
        text.push_str(&format!(
            "every shard of round {round} is done; to merge and continue: aaslip slurm next --dir {} --round {round}\n",
            a.dir.display()
        ));
    }
    print(&text)?;
    if !c.sweep_args.is_empty() {
        eprint_line(&format!("sweep flags: {}", c.sweep_args.join(" ")));
    }
    Ok(EXIT_OK)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_is_shell_safe() {
        assert_eq!(quote("apex-height=0.9:1:0.05"), "apex-height=0.9:1:0.05");
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), "'it'\\''s'");
        assert_eq!(quote(""), "''");
    }

    #[test]
    fn the_slurm_flags_are_taken_out_of_the_sweep_flags() {
        let raw: Vec<OsString> = [
            "aaslip",
            "slurm",
            "submit",
            "--vary",
            "alpha=0:1:0.5",
            "--shards",
            "4",
            "--dir=d",
            "--sbatch-arg",
            "--qos=x",
            "--no-submit",
            "--keep-seeds",
            "--knots",
            "10",
            "--time",
            "1:00",
        ]
        .map(OsString::from)
        .to_vec();
        assert_eq!(
            sweep_flags(&raw).unwrap(),
            ["--vary", "alpha=0:1:0.5", "--knots", "10"]
        );
    }
}
