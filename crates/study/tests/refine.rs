//! The refinement on a small real sweep: the located peak against the grid, and the same result
//! for any number of jobs, on a second run and after losing some stored points.

use study::grid::{Axis, Grid, ParamName};
use study::progress::Silent;
use study::refine::{refine, RefinedLine, TOLERANCE};
use study::refined::{refined_lines, refined_points};
use study::store::Store;
use study::sweep::{self, SweepSpec};

/// Apex height 0.93–0.97 in steps of 0.01 at α = 0 (30 knots, the defaults).
fn spec() -> SweepSpec {
    let h: Axis = "apex-height=0.93:0.97:0.01".parse().unwrap();
    let mut spec = SweepSpec::new("refine-test", Grid::new(vec![h]).unwrap());
    spec.targets.alpha = 0.0;
    spec
}

fn swept(path: &std::path::Path, spec: &SweepSpec, jobs: usize) -> (Store, i64) {
    let mut store = Store::open(path).unwrap();
    let summary = sweep::run(&mut store, spec, jobs, &Silent).unwrap();
    (store, summary.sweep_id)
}

#[test]
fn refining_locates_the_peak_inside_its_grid_bracket_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let (mut one, id) = swept(&dir.path().join("one.sqlite"), &spec(), 1);
    let lines = refine(&mut one, id, 1, &Silent).unwrap();
    assert_eq!(lines.len(), 1);
    let grid = &spec().grid.axes[0].values;
    for (j, line) in lines.iter().enumerate() {
        assert_eq!((line.line, line.fixed), (0, None));
        assert_eq!(&line.grid, grid);
        let (grid_h, grid_u) = line.grid_peak.unwrap();
        let peak = line.peak.as_ref().unwrap();
        assert!(
            peak.utility >= grid_u,
            "line {j}: peak {peak:?} below the grid's {grid_u}"
        );
        if peak.interior {
            let i = grid.iter().position(|&h| h == grid_h).unwrap();
            let (lo, hi) = (grid[i.saturating_sub(1)], grid[(i + 1).min(grid.len() - 1)]);
            assert!(
                lo <= peak.h && peak.h <= hi,
                "line {j}: {peak:?} outside [{lo}, {hi}]"
            );
            assert!(
                peak.lo <= peak.h && peak.h <= peak.hi && peak.hi - peak.lo <= TOLERANCE,
                "{peak:?}"
            );
        }
        for c in &line.crossings {
            assert!(c.hi - c.lo <= TOLERANCE, "{c:?}");
        }
        for f in &line.family_changes {
            assert!(f.hi - f.lo <= TOLERANCE, "{f:?}");
        }
    }
    // At α = 0 the peak lies between grid points and above every grid value.
    let peak = lines[0].peak.as_ref().unwrap();
    assert!(peak.interior && !grid.contains(&peak.h));
    assert_eq!(refined_lines(&one, id).unwrap(), lines);
    let stored = refined_points(&one, id, true).unwrap();
    assert_eq!(stored.len(), lines.iter().map(|l| l.probes).sum::<usize>());
    assert!(stored
        .iter()
        .all(|p| !p.aaslip.raw.x.is_empty() && !p.aaslip.knots.is_empty()));

    // Again: every point is reused, the lines are the same.
    let again = refine(&mut one, id, 1, &Silent).unwrap();
    assert_eq!(again, lines);
    assert_eq!(refined_points(&one, id, false).unwrap().len(), stored.len());

    // A run killed part way keeps some points: whichever are kept, the rerun gives the same lines.
    drop(one);
    let conn = rusqlite::Connection::open(dir.path().join("one.sqlite")).unwrap();
    let heights: Vec<f64> = {
        let mut stmt = conn
            .prepare("SELECT apex_height FROM refined ORDER BY line, apex_height")
            .unwrap();
        stmt.query_map([], |r| r.get(0))
            .unwrap()
            .map(Result::unwrap)
            .collect()
    };
    for (k, h) in heights.iter().enumerate() {
        if k % 2 == 1 {
            conn.execute("DELETE FROM refined WHERE apex_height = ?1", [h])
                .unwrap();
        }
    }
    conn.execute("DELETE FROM refined_lines", []).unwrap();
    drop(conn);
    let mut one = Store::open(dir.path().join("one.sqlite")).unwrap();
    assert_eq!(refine(&mut one, id, 2, &Silent).unwrap(), lines);
}

/// Lines of a 2-D sweep (apex height and α, on a coarse mesh to keep the test short) refined
/// with one job and with two are the same.
#[test]
fn lines_refined_in_parallel_are_those_refined_one_by_one() {
    let dir = tempfile::tempdir().unwrap();
    let h: Axis = "apex-height=0.93:0.97:0.02".parse().unwrap();
    let alpha: Axis = "alpha=0,0.5".parse().unwrap();
    let mut spec = SweepSpec::new("refine-2d", Grid::new(vec![alpha, h]).unwrap());
    spec.transcription.knots = 12;
    let (mut one, id) = swept(&dir.path().join("one.sqlite"), &spec, 1);
    let serial = refine(&mut one, id, 1, &Silent).unwrap();
    let (mut two, id2) = swept(&dir.path().join("two.sqlite"), &spec, 2);
    let parallel = refine(&mut two, id2, 2, &Silent).unwrap();
    assert_eq!(serial.len(), 2);
    for (j, line) in serial.iter().enumerate() {
        assert_eq!(
            (line.line, line.fixed),
            (j, Some((ParamName::Alpha, [0.0, 0.5][j])))
        );
        assert!(line.probes > line.grid.len(), "line {j} was searched");
    }
    assert_eq!(strip_id(parallel), strip_id(serial));
}

fn strip_id(mut lines: Vec<RefinedLine>) -> Vec<RefinedLine> {
    for l in &mut lines {
        l.sweep_id = 0;
    }
    lines
}

#[test]
fn a_sweep_without_apex_height_is_refused() {
    let mut store = Store::in_memory().unwrap();
    let alpha: Axis = "alpha=0:1:0.5".parse().unwrap();
    let mut spec = SweepSpec::new("no-h", Grid::new(vec![alpha]).unwrap());
    spec.transcription.knots = 10;
    let id = sweep::run(&mut store, &spec, 1, &Silent).unwrap().sweep_id;
    let err = refine(&mut store, id, 1, &Silent).unwrap_err().to_string();
    assert!(err.contains("does not vary apex height"), "{err}");
    assert!(refine(&mut store, id + 1, 1, &Silent).is_err());
}

#[test]
fn an_unfinished_sweep_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(dir.path().join("u.sqlite")).unwrap();
    let options = sweep::RunOptions {
        stop_after: Some(2),
        ..Default::default()
    };
    let stopped = sweep::run_with(&mut store, &spec(), 1, &Silent, &options);
    assert!(matches!(stopped, Err(sweep::SweepError::Interrupted)));
    let id = store.sweeps().unwrap()[0].id;
    match refine(&mut store, id, 1, &Silent) {
        Err(e @ study::refine::RefineError::Unfinished { .. }) => {
            assert!(e.to_string().contains("not finished"), "{e}")
        }
        other => panic!("refined an unfinished sweep: {other:?}"),
    }
    assert!(refined_points(&store, id, false).unwrap().is_empty());
}

/// With the sweep's seeds kept, the grid points are the sweep's own (no solve, start `grid`,
/// the stored utility), the points between them start from their neighbours, and every start
/// word is one of the sweep's.
#[test]
fn kept_seeds_give_the_grid_points_as_stored_and_the_sweep_start_words() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(dir.path().join("k.sqlite")).unwrap();
    let options = sweep::RunOptions {
        keep_seeds: true,
        ..Default::default()
    };
    let id = sweep::run_with(&mut store, &spec(), 1, &Silent, &options)
        .unwrap()
        .sweep_id;
    let lines = refine(&mut store, id, 1, &Silent).unwrap();
    assert_eq!(lines[0].start_errors, 0, "{:?}", lines[0].first_start_error);
    let grid = store.points(id, false).unwrap();
    let points = refined_points(&store, id, false).unwrap();
    for g in &grid {
        let h = g.values[0].1;
        let p = points.iter().find(|p| p.apex_height == h).unwrap();
        assert_eq!(
            (p.aslip_start.as_str(), p.aaslip_start.as_str()),
            ("grid", "grid")
        );
        assert_eq!(p.utility_percent, g.utility_percent);
    }
    assert!(points.len() > grid.len(), "nothing evaluated between grid points");
    let sweep_word = |w: &str| {
        w == "grid"
            || w.starts_with("cold:")
            || [
                "from-aslip",
                "from-aaslip",
                "neighbour:apex_height-",
                "neighbour:apex_height+",
            ]
            .contains(&w)
    };
    for p in &points {
        assert!(sweep_word(&p.aslip_start), "{}", p.aslip_start);
        assert!(sweep_word(&p.aaslip_start), "{}", p.aaslip_start);
    }
    // The located peak is at least the grid's.
    let (_, grid_u) = lines[0].grid_peak.unwrap();
    assert!(lines[0].peak.as_ref().unwrap().utility >= grid_u);
}

/// A refinement whose cancel flag is set stops before its first solve, stores no line, and a
/// refinement run afterwards gives the lines of one never cancelled.
#[test]
fn a_cancelled_refinement_solves_nothing_and_a_rerun_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut spec = spec();
    spec.transcription.knots = 12;
    let (mut store, id) = swept(&dir.path().join("c.sqlite"), &spec, 1);
    let cancel = study::sweep::CancelFlag::new();
    cancel.cancel();
    let err = study::refine::refine_at_with(&mut store, id, &[], 1, &Silent, Some(&cancel)).unwrap_err();
    assert!(matches!(err, study::refine::RefineError::Cancelled), "{err}");
    assert!(refined_points(&store, id, false).unwrap().is_empty());
    assert!(refined_lines(&store, id).unwrap().is_empty());
    let resumed = refine(&mut store, id, 1, &Silent).unwrap();
    let (mut fresh, id2) = swept(&dir.path().join("f.sqlite"), &spec, 1);
    assert_eq!(
        strip_id(resumed),
        strip_id(refine(&mut fresh, id2, 1, &Silent).unwrap())
    );
}
