//! Sharded sweeps through the binary: shards and merges by hand equal `aaslip sweep` (export
//! byte for byte); `aaslip slurm submit` with a stand-in `sbatch` that runs each job at once
//! (the array's tasks in turn, a task killed on its first run) ends with the same export; a
//! damaged shard is exit 3. The test against a real Slurm is `.ci/slurm`.

mod common;

use common::aaslip;
use std::path::Path;

const FLAGS: [&str; 8] = [
    "--vary",
    "apex-height=0.9:1.0:0.05",
    "--vary",
    "alpha=0:1:0.5",
    "--knots",
    "10",
    "--jobs",
    "1",
];

fn ok(c: &mut std::process::Command) -> String {
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{:?}: {}{}",
        c,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn export(db: &Path) -> String {
    ok(aaslip().arg("export").arg("--db").arg(db).args(["--csv", "-"]))
}

fn local(dir: &Path) -> String {
    let db = dir.join("local.sqlite");
    ok(aaslip().arg("sweep").args(FLAGS).arg("--db").arg(&db));
    export(&db)
}

#[test]
fn shards_and_merges_by_hand_equal_a_local_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let expected = local(tmp.path());
    let d = tmp.path().join("d");
    let mut round = 0;
    loop {
        for k in 0..3 {
            ok(aaslip()
                .arg("sweep")
                .args(FLAGS)
                .args([
                    "--shard",
                    &format!("{k}/3"),
                    "--round",
                    &round.to_string(),
                    "--dir",
                ])
                .arg(&d));
        }
        let text = ok(aaslip()
            .args(["merge", "--round", &round.to_string(), "--dir"])
            .arg(&d));
        if text.contains("no further round is needed") {
            break;
        }
        assert!(text.contains("another round is needed"), "{text}");
        round += 1;
        assert!(round <= 10);
    }
    assert_eq!(export(&d.join("results.sqlite")), expected);
    // A damaged shard is exit 3; a missing one is listed (exit 0).
    let bad = d.join("round-9");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(bad.join("shard-0-of-2.sqlite"), b"garbage").unwrap();
    let out = aaslip()
        .args(["merge", "--round", "9", "--dir"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e = tmp.path().join("e");
    ok(aaslip()
        .arg("sweep")
        .args(FLAGS)
        .args(["--shard", "1/2", "--round", "0", "--dir"])
        .arg(&e));
    let text = ok(aaslip().args(["merge", "--round", "0", "--dir"]).arg(&e));
    assert!(text.contains("missing shards (of 2): 0"), "{text}");
    // --dir replaces --db.
    let out = aaslip()
        .arg("sweep")
        .args(FLAGS)
        .args(["--shard", "0/2", "--round", "0", "--db", "x.sqlite", "--dir"])
        .arg(&e)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// A stand-in for `sbatch --parsable [--array=LIST] [--dependency=…] SCRIPT ROUND`: runs the job
/// at once (each array task in turn) and prints a job id. Task 1 of the first array is killed.
const FAKE_SBATCH: &str = r#"#!/bin/bash
set -euo pipefail
state="$FAKE_SLURM_STATE"
n=$(( $(cat "$state/next" 2>/dev/null || echo 100) + 1 )); echo "$n" > "$state/next"
array=""; args=()
for a in "$@"; do
  case "$a" in
    --parsable|--dependency=*) ;;
    --array=*) array="${a#--array=}" ;;
    *) args+=("$a") ;;
  esac
done
echo "$n"
echo "$n ${array:-job} ${args[*]}" >> "$state/log"
run() { SLURM_ARRAY_TASK_ID="$1" bash "${args[@]}" >> "$state/out" 2>&1 || true; }
if [ -z "$array" ]; then run ""; exit 0; fi
for part in ${array//,/ }; do
  lo="${part%-*}"; hi="${part#*-}"
  for ((k = lo; k <= hi; k++)); do
    if [ "$k" = 1 ] && [ ! -e "$state/killed" ]; then touch "$state/killed"; continue; fi
    run "$k"
  done
done >&2
"#;

#[test]
fn slurm_submit_with_a_stand_in_sbatch_ends_like_a_local_sweep() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let expected = local(tmp.path());
    let bin = tmp.path().join("bin");
    let state = tmp.path().join("state");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(&state).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(&sbatch, FAKE_SBATCH).unwrap();
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let d = tmp.path().join("d");
    let text = ok(aaslip()
        .args(["slurm", "submit"])
        .args(FLAGS)
        .args([
            "--shards",
            "3",
            "--partition",
            "debug",
            "--sbatch-arg=--qos=normal",
            "--dir",
        ])
        .arg(&d)
        .env("PATH", &path)
        .env("FAKE_SLURM_STATE", &state));
    assert!(text.contains("round 0: submitted shards 0-2"), "{text}");
    let log = std::fs::read_to_string(state.join("log")).unwrap();
    let out = std::fs::read_to_string(state.join("out")).unwrap_or_default();
    // Task 1 was killed, so round 0's merge resubmitted it alone.
    assert!(
        log.lines().any(|l| l.contains(" 1 ") && l.contains("shard.sh 0")),
        "{log}\n{out}"
    );
    assert!(out.contains("no further round is needed"), "{log}\n{out}");
    assert_eq!(export(&d.join("results.sqlite")), expected, "{log}\n{out}");
    let script = std::fs::read_to_string(d.join("slurm/shard.sh")).unwrap();
    for line in [
        "#SBATCH --requeue",
        "#SBATCH --partition=debug",
        "#SBATCH --qos=normal",
        "--shard \"$SLURM_ARRAY_TASK_ID/3\"",
    ] {
        assert!(script.contains(line), "{line}\n{script}");
    }
    let status = ok(aaslip()
        .args(["slurm", "status", "--dir"])
        .arg(&d)
        .env("PATH", &path));
    assert!(status.contains("complete: 9 points"), "{status}");
    // A second submit into the same directory is refused.
    let again = aaslip()
        .args(["slurm", "submit"])
        .args(FLAGS)
        .args(["--shards", "3", "--no-submit", "--dir"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
}

/// Stand-ins that only record: `sbatch` prints a job id and logs its arguments, `squeue`
/// lists nothing, `sacct` reports task 1 of job 101 preempted and task 0 failed.
const RECORDING_SBATCH: &str = r#"#!/bin/bash
set -euo pipefail
state="$FAKE_SLURM_STATE"
n=$(( $(cat "$state/next" 2>/dev/null || echo 100) + 1 )); echo "$n" > "$state/next"
if [[ -e "$state/fail-merge" && "$*" == *merge.sh* ]]; then echo "sbatch: error: refused" >&2; exit 1; fi
echo "$n"
echo "$n $*" >> "$state/log"
"#;
const LOGGING_SCANCEL: &str = "#!/bin/bash\necho \"scancel $*\" >> \"$FAKE_SLURM_STATE/log\"\n";
const EMPTY_SQUEUE: &str = "#!/bin/bash\nexit 0\n";
const FAKE_SACCT: &str = "#!/bin/bash\nprintf '101_0|FAILED|1:0\\n101_0.batch|FAILED|1:0\\n101_1|PREEMPTED|0:0\\n101_2|COMPLETED|0:0\\n'\n";

const SMALL: [&str; 6] = [
    "--vary",
    "apex-height=0.9:0.95:0.05",
    "--knots",
    "10",
    "--jobs",
    "1",
];

#[test]
fn slurm_next_twice_submits_once_status_reads_sacct_and_bad_values_are_refused() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let bin = tmp.path().join("bin");
    let state = tmp.path().join("state");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(&state).unwrap();
    for (name, text) in [
        ("sbatch", RECORDING_SBATCH),
        ("squeue", EMPTY_SQUEUE),
        ("sacct", FAKE_SACCT),
        ("scancel", LOGGING_SCANCEL),
    ] {
        std::fs::write(bin.join(name), text).unwrap();
        std::fs::set_permissions(bin.join(name), std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let slurm = |args: &[&str]| {
        let mut c = aaslip();
        c.arg("slurm")
            .args(args)
            .env("PATH", &path)
            .env("FAKE_SLURM_STATE", &state);
        c
    };
    let d = tmp.path().join("d");
    // Values that would break the #SBATCH lines are refused before anything is written.
    for bad in [
        ["--partition", "debug\n#SBATCH --x"],
        ["--time", "1:00 0"],
        ["--account", ""],
        ["--sbatch-arg", "qos=x"],
        ["--sbatch-arg", "--qos=x\nrm -rf /"],
    ] {
        let out = slurm(&["submit"])
            .args(SMALL)
            .args(["--shards", "2", "--no-submit"])
            .args(bad)
            .arg("--dir")
            .arg(&d)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(bad[0]), "{bad:?}");
        assert!(!d.exists(), "{bad:?}");
    }
    // A shard refuses --keep-seeds (the merge keeps seeds), saying where it goes.
    let out = aaslip()
        .arg("sweep")
        .args(SMALL)
        .args(["--keep-seeds", "--shard", "0/2", "--round", "0", "--dir"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("aaslip merge"));
    ok(slurm(&["submit"])
        .args(SMALL)
        .args(["--shards", "2", "--no-submit", "--keep-seeds", "--dir"])
        .arg(&d));
    for k in 0..2 {
        ok(aaslip()
            .arg("sweep")
            .args(SMALL)
            .args(["--shard", &format!("{k}/2"), "--round", "0", "--dir"])
            .arg(&d));
    }
    // A shard's export says, in its first line and on stderr, that its rows are not final.
    let out = aaslip()
        .args(["export", "--csv", "-", "--db"])
        .arg(d.join("round-0/shard-0-of-2.sqlite"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let (csv, err) = (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    );
    assert!(
        csv.starts_with("# sweep 1 `sweep` is not finished") && csv.contains("\nsweep_id,"),
        "{csv}"
    );
    assert!(
        err.contains("note: sweep 1 `sweep` is not finished") && err.contains("not final"),
        "{err}"
    );
    // `next` holds the directory's lock: while another process holds it, it waits.
    let held = std::fs::OpenOptions::new()
        .write(true)
        .open(d.join("slurm/lock"))
        .unwrap();
    held.lock().unwrap();
    let mut waiting = slurm(&["next", "--round", "0", "--dir"])
        .arg(&d)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(
        waiting.try_wait().unwrap().is_none(),
        "next did not wait for the lock"
    );
    drop(held);
    let first = waiting.wait_with_output().unwrap();
    assert!(first.status.success());
    let first = String::from_utf8(first.stdout).unwrap();
    assert!(first.contains("round 1: submitted shards 0-1"), "{first}");
    // A second `next` of the same round (a requeued merge job) submits nothing.
    let second = ok(slurm(&["next", "--round", "0", "--dir"]).arg(&d));
    assert!(second.contains("round 1 was already submitted"), "{second}");
    // The stand-in sbatch's log: how many times round 1's shards were submitted.
    let round_1_submissions = || {
        let log = std::fs::read_to_string(state.join("log")).unwrap();
        (log.lines().filter(|l| l.contains("shard.sh 1")).count(), log)
    };
    let (n, log) = round_1_submissions();
    assert_eq!(n, 1, "{log}");
    // A submission recorded but never answered by sbatch (its process killed in between) stops
    // another while it is recent, and not once it is stale.
    let config_path = d.join("slurm/config.json");
    let original = std::fs::read_to_string(&config_path).unwrap();
    let reserve = |stamp: u64| {
        let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
        let jobs = v["jobs"].as_array_mut().unwrap();
        jobs.retain(|j| !(j[0] == 1 && j[1] == "merge"));
        for j in jobs.iter_mut().filter(|j| j[0] == 1 && j[1] == "shards") {
            j[2] = serde_json::json!(format!("pending@{stamp}"));
        }
        std::fs::write(&config_path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    };
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs();
    reserve(now);
    let recent = ok(slurm(&["next", "--round", "0", "--dir"]).arg(&d));
    assert!(recent.contains("round 1 was already submitted"), "{recent}");
    reserve(now - 3600);
    let stale = ok(slurm(&["next", "--round", "0", "--dir"]).arg(&d));
    assert!(stale.contains("round 1: submitted shards 0-1"), "{stale}");
    let (n, log) = round_1_submissions();
    assert_eq!(n, 2, "{log}");
    let config = std::fs::read_to_string(d.join("slurm/config.json")).unwrap();
    assert!(
        config.contains("\"keep_seeds\": true") && !config.contains("pending"),
        "{config}"
    );
    // Status shows what sacct says failed or was preempted.
    let status = ok(slurm(&["status", "--dir"]).arg(&d));
    assert!(
        status.contains("101_0 FAILED (exit 1:0), 101_1 PREEMPTED (exit 0:0)") && !status.contains("101_2"),
        "{status}"
    );
    // Shards whose merge sbatch refuses are cancelled and forgotten, so a later attempt does
    // not run beside them.
    std::fs::write(state.join("fail-merge"), "").unwrap();
    let original = std::fs::read_to_string(&config_path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    let jobs = v["jobs"].as_array_mut().unwrap();
    jobs.retain(|j| j[0] != 1);
    std::fs::write(&config_path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let out = slurm(&["next", "--round", "0", "--dir"])
        .arg(&d)
        .output()
        .unwrap();
    assert!(!out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
    let next_id = std::fs::read_to_string(state.join("next")).unwrap();
    let shard_job: u64 = next_id.trim().parse::<u64>().unwrap() - 1;
    let log = std::fs::read_to_string(state.join("log")).unwrap();
    assert!(log.contains(&format!("scancel {shard_job}")), "{log}");
    let config = std::fs::read_to_string(&config_path).unwrap();
    assert!(
        !config.contains("pending") && !config.contains(&format!("\"{shard_job}\"")),
        "{config}"
    );
}
