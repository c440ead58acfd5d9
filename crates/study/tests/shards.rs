//! Sharded sweeps: the rounds of N shards, merged, equal one local run (CSV export byte for
//! byte, without times) for 1 and 2 axes and several N; a killed shard resumes; an interrupted
//! merge leaves the previous state and reruns; shards of different sweeps are refused.

use std::path::Path;
use study::export::{write_csv, Columns};
use study::grid::{Axis, Grid};
use study::merge::{merge, MergeError, MergeOptions, MergeReport, Next};
use study::progress::Silent;
use study::shard::{run_shard, ShardId, ShardOutcome, RESULTS_FILE};
use study::store::Store;
use study::sweep::{self, RunOptions, SweepError, SweepSpec};

fn spec(axes: &[&str]) -> SweepSpec {
    let axes: Vec<Axis> = axes.iter().map(|a| a.parse().unwrap()).collect();
    let mut spec = SweepSpec::new("shards", Grid::new(axes).unwrap());
    spec.transcription.knots = 10;
    spec
}

fn csv(path: &Path) -> String {
    let store = Store::open_read_only(path).unwrap();
    let mut out = Vec::new();
    write_csv(&store, None, Columns::default(), &mut out).unwrap();
    String::from_utf8(out).unwrap()
}

/// Everything a results file holds: its sweeps (with rounds), rounds and raw states, points.
fn state(path: &Path) -> String {
    let store = Store::open_read_only(path).unwrap();
    let mut out = format!("{:?}\n", store.sweeps().unwrap());
    for s in store.sweeps().unwrap() {
        for c in store.seed_rounds(s.id).unwrap() {
            out.push_str(&format!("{c:?}\n"));
            store
                .for_each_raw_seed(s.id, c.round, |r| {
                    out.push_str(&format!("{r:?}\n"));
                    Ok(())
                })
                .unwrap();
        }
    }
    out + &csv(path)
}

fn local(spec: &SweepSpec, dir: &Path) -> String {
    let path = dir.join("local.sqlite");
    let mut store = Store::open(&path).unwrap();
    sweep::run(&mut store, spec, 1, &Silent).unwrap();
    drop(store);
    csv(&path)
}

fn shard(dir: &Path, spec: &SweepSpec, k: usize, n: usize, round: u32) -> ShardOutcome {
    run_shard(
        dir,
        spec,
        ShardId { k, n },
        round,
        1,
        &Silent,
        &RunOptions::default(),
    )
    .unwrap()
}

/// Every round's shards, in reverse order (the order must not matter), then the merge, until done.
fn sharded(spec: &SweepSpec, dir: &Path, n: usize) -> (String, u32) {
    for round in 0..=spec.max_rounds {
        for k in (0..n).rev() {
            assert!(matches!(shard(dir, spec, k, n, round), ShardOutcome::Done { .. }));
        }
        let r = merge(dir, round, &MergeOptions::default()).unwrap();
        assert!(
            r.merged && r.missing.is_empty() && r.incomplete.is_empty(),
            "{r:?}"
        );
        match r.next {
            Next::Done { rounds, .. } => {
                assert_eq!(rounds, round);
                return (csv(&dir.join(RESULTS_FILE)), round);
            }
            Next::Round(next) => assert_eq!(next, round + 1),
            Next::Shards => panic!("{r:?}"),
        }
    }
    panic!("more rounds than the cap");
}

#[test]
fn merged_shards_equal_a_local_run_for_one_and_two_axes() {
    for (axes, ns) in [
        (&["apex-height=0.9:1.0:0.05"][..], &[1usize, 2, 4][..]),
        (&["apex-height=0.9:1.0:0.05", "alpha=0:1:0.5"][..], &[3, 5][..]),
    ] {
        let spec = spec(axes);
        let tmp = tempfile::tempdir().unwrap();
        let expected = local(&spec, tmp.path());
        assert_eq!(expected.lines().count(), spec.grid.len() + 1);
        for &n in ns {
            let dir = tmp.path().join(format!("d{n}"));
            let (got, rounds) = sharded(&spec, &dir, n);
            assert!(rounds >= 1);
            assert_eq!(got, expected, "{axes:?}, {n} shards");
            // A late requeue after the end does nothing.
            assert!(matches!(
                shard(&dir, &spec, 0, n, 1),
                ShardOutcome::Complete { .. }
            ));
            // Merging again changes nothing.
            let again = merge(&dir, rounds, &MergeOptions::default()).unwrap();
            assert!(again.already_merged && !again.merged, "{again:?}");
            assert_eq!(csv(&dir.join(RESULTS_FILE)), expected);
        }
    }
}

#[test]
fn a_killed_shard_resumes_and_a_missing_one_is_listed() {
    let spec = spec(&["apex-height=0.9:1.0:0.025"]);
    let tmp = tempfile::tempdir().unwrap();
    let expected = local(&spec, tmp.path());
    let dir = tmp.path().join("d");
    let n = 2;
    // Shard 1 stops after one point (a kill between two points' transactions).
    let stop = RunOptions {
        stop_after: Some(1),
        ..RunOptions::default()
    };
    let err = run_shard(&dir, &spec, ShardId { k: 1, n }, 0, 1, &Silent, &stop).unwrap_err();
    assert!(
        matches!(err, study::shard::ShardError::Sweep(SweepError::Interrupted)),
        "{err}"
    );
    // A shard file is made under a temporary name and linked into place once initialised,
    // so a task killed while making it leaves only a hidden temporary file (as here), which
    // the merge does not take for a (damaged) shard.
    let round0 = study::shard::round_dir(&dir, 0);
    let files = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(files(&round0), ["shard-1-of-2.sqlite"]);
    std::fs::write(round0.join(".shard-0-of-2.sqlite.tmp-999-0"), b"").unwrap();
    let r: MergeReport = merge(
        &dir,
        0,
        &MergeOptions {
            shards: Some(n),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        (r.merged, r.next, r.missing.clone()),
        (false, Next::Shards, vec![0])
    );
    std::fs::remove_file(round0.join(".shard-0-of-2.sqlite.tmp-999-0")).unwrap();
    assert_eq!(r.incomplete, vec![(1, 1, 2)]);
    assert!(!dir.join(RESULTS_FILE).exists(), "nothing merged");
    // The rest, and the rerun of shard 1 (it computes only the point it had not stored).
    shard(&dir, &spec, 0, n, 0);
    match shard(&dir, &spec, 1, n, 0) {
        ShardOutcome::Done { points, computed, .. } => assert_eq!((points, computed), (2, 1)),
        other => panic!("{other:?}"),
    }
    // Round 1 cannot start before round 0 is merged.
    let early = run_shard(
        &dir,
        &spec,
        ShardId { k: 0, n },
        1,
        1,
        &Silent,
        &RunOptions::default(),
    );
    assert!(matches!(early, Err(study::shard::ShardError::NotReady(_))));
    assert_eq!(
        merge(&dir, 0, &MergeOptions::default()).unwrap().next,
        Next::Round(1)
    );
    let mut round = 1;
    loop {
        for k in 0..n {
            shard(&dir, &spec, k, n, round);
        }
        match merge(&dir, round, &MergeOptions::default()).unwrap().next {
            Next::Round(r) => round = r,
            Next::Done { .. } => break,
            Next::Shards => panic!("shards missing"),
        }
    }
    assert_eq!(csv(&dir.join(RESULTS_FILE)), expected);
}

#[test]
fn an_interrupted_merge_leaves_the_previous_state_and_reruns() {
    let spec = spec(&["apex-height=0.9:1.0:0.05"]);
    let tmp = tempfile::tempdir().unwrap();
    let expected = local(&spec, tmp.path());
    let dir = tmp.path().join("d");
    let n = 3;
    for k in 0..n {
        shard(&dir, &spec, k, n, 0);
    }
    merge(&dir, 0, &MergeOptions::default()).unwrap();
    let before = state(&dir.join(RESULTS_FILE));
    for k in 0..n {
        shard(&dir, &spec, k, n, 1);
    }
    for stop in [0, 1, 2] {
        let err = merge(
            &dir,
            1,
            &MergeOptions {
                stop_after_shards: Some(stop),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(err, MergeError::Interrupted), "{err}");
        assert_eq!(state(&dir.join(RESULTS_FILE)), before, "stopped after {stop}");
        // The failed merge leaves the results as they were: no journal files beside them
        // (so not in WAL mode), and nothing of its own.
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            ["results.sqlite", "round-0", "round-1"],
            "stopped after {stop}"
        );
    }
    let mut round = 1;
    loop {
        match merge(&dir, round, &MergeOptions::default()).unwrap().next {
            Next::Round(r) => {
                round = r;
                for k in 0..n {
                    shard(&dir, &spec, k, n, round);
                }
            }
            Next::Done { .. } => break,
            Next::Shards => panic!("shards missing"),
        }
    }
    assert_eq!(csv(&dir.join(RESULTS_FILE)), expected);
}

#[test]
fn shards_of_different_sweeps_are_refused() {
    let a = spec(&["apex-height=0.9:1.0:0.05"]);
    let mut b = a.clone();
    b.targets.alpha = 0.25;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    shard(dir, &a, 0, 2, 0);
    // Another sweep into the same shard file is refused by the shard itself...
    let err = run_shard(
        dir,
        &b,
        ShardId { k: 0, n: 2 },
        0,
        1,
        &Silent,
        &RunOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, study::shard::ShardError::OtherSweep(_)), "{err}");
    // ... and shards of two sweeps by the merge, which changes nothing.
    shard(dir, &b, 1, 2, 0);
    let err = merge(dir, 0, &MergeOptions::default()).unwrap_err();
    assert!(matches!(err, MergeError::Mismatch(_)), "{err}");
    assert!(err.to_string().contains("another sweep"), "{err}");
    assert!(!dir.join(RESULTS_FILE).exists());
    // Shards of two shard counts are refused too.
    std::fs::remove_file(ShardId { k: 1, n: 2 }.path(dir, 0)).unwrap();
    shard(dir, &a, 2, 3, 0);
    assert!(matches!(
        merge(dir, 0, &MergeOptions::default()),
        Err(MergeError::Mismatch(_))
    ));
    // A damaged shard file is an error of its own.
    std::fs::remove_file(ShardId { k: 2, n: 3 }.path(dir, 0)).unwrap();
    std::fs::write(ShardId { k: 1, n: 2 }.path(dir, 0), b"not a store").unwrap();
    assert!(matches!(
        merge(dir, 0, &MergeOptions::default()),
        Err(MergeError::Damaged { .. })
    ));
}

#[test]
fn a_shard_file_exports_on_its_own() {
    let spec = spec(&["apex-height=0.9:1.0:0.05"]);
    let tmp = tempfile::tempdir().unwrap();
    let ShardOutcome::Done { path, points, .. } = shard(tmp.path(), &spec, 1, 2, 0) else {
        panic!("not done")
    };
    let text = csv(&path);
    // Its rows are a round's states, not final results, and the file says so first.
    let mut lines = text.lines();
    let note = lines.next().unwrap();
    assert!(
        note.starts_with("# sweep 1 `shards` is not finished") && note.contains("after round 0, not final"),
        "{note}"
    );
    assert!(lines.next().unwrap().starts_with("sweep_id,"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), points);
    assert!(rows[0].starts_with("1,shards,1,"), "{}", rows[0]);
}

/// `MergeOptions::keep_seeds` keeps the last round's seeds as `sweep --keep-seeds` does: the
/// same rows, byte for byte.
#[test]
fn a_merge_with_keep_seeds_keeps_what_a_local_run_keeps() {
    let spec = spec(&["apex-height=0.9:1.0:0.05"]);
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("local.sqlite");
    let mut store = Store::open(&path).unwrap();
    let keep = RunOptions {
        keep_seeds: true,
        ..RunOptions::default()
    };
    sweep::run_with(&mut store, &spec, 1, &Silent, &keep).unwrap();
    drop(store);
    let dir = tmp.path().join("d");
    let n = 2;
    let options = MergeOptions {
        keep_seeds: true,
        ..MergeOptions::default()
    };
    let mut round = 0;
    loop {
        for k in 0..n {
            shard(&dir, &spec, k, n, round);
        }
        match merge(&dir, round, &options).unwrap().next {
            Next::Round(r) => round = r,
            Next::Done { .. } => break,
            Next::Shards => panic!("shards missing"),
        }
    }
    // The same rounds and points kept, with the same best CoTs (their solve times differ
    // from run to run), and the same export.
    let kept = |p: &Path| {
        let store = Store::open_read_only(p).unwrap();
        let id = store.sweeps().unwrap()[0].id;
        let mut out = format!("{:?}\n", store.seed_rounds(id).unwrap());
        for c in store.seed_rounds(id).unwrap() {
            store
                .for_each_raw_seed(id, c.round, |r| {
                    let s = r.decode(c.round)?;
                    out.push_str(&format!(
                        "{} {:?} {:?} {} {:?}\n",
                        s.index, s.aslip.cot, s.aaslip.cot, s.improved, s.changed
                    ));
                    Ok(())
                })
                .unwrap();
        }
        out + &csv(p)
    };
    let merged = kept(&dir.join(RESULTS_FILE));
    assert_eq!(merged, kept(&path));
    assert!(merged.lines().count() > 2 + spec.grid.len(), "{merged}");
}
