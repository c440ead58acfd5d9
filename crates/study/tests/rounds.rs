//! Small sweeps at the default 30 knots: every point's kept optimum is never worse than what
//! round 0 (the utility solver's cold starts) finds there, it is the lowest of the distinct
//! optima seen, its family is its solution's, and the complete store stays under 8 KB per point.
//! The optima issue 10 names, which the earlier two-stage search missed, are found.

use gait::UtilitySolver;
use study::grid::{Axis, Grid};
use study::progress::Silent;
use study::store::{Store, DISTINCT_OPTIMA};
use study::sweep::{self, SweepSpec};

/// Bytes of the pages in use.
fn used(store: &Store) -> u64 {
    store.used_bytes().unwrap()
}

#[test]
fn a_small_sweep_keeps_the_best_optimum_and_a_small_store() {
    let axis: Axis = "apex-height=0.9:1.0:0.01".parse().unwrap();
    let mut spec = SweepSpec::new("rounds", Grid::new(vec![axis]).unwrap());
    spec.targets.alpha = 0.0;
    assert_eq!(spec.transcription.knots, 30);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.sqlite");
    let mut store = Store::open(&path).unwrap();
    // What the file holds before any point: the layout and the sweep's definition.
    store.sweep_id(&spec.definition().unwrap()).unwrap();
    let empty = used(&store);
    let summary = sweep::run(&mut store, &spec, 2, &Silent).unwrap();
    assert_eq!((summary.total, summary.failed), (11, 0));
    assert!(summary.rounds >= 1 && !summary.round_cap_hit, "{summary:?}");

    let mut solver = UtilitySolver::new(&spec.transcription, spec.solver.clone()).unwrap();
    for p in store.points(summary.sweep_id, true).unwrap() {
        let point = spec.grid.point(p.index).unwrap();
        let (params, targets) = spec.at(&point);
        let cold = solver.compute(&params, &targets, None).unwrap();
        for (kept, round0) in [(&p.aslip, &cold.aslip), (&p.aaslip, &cold.aaslip)] {
            let best = kept.converged_cot().unwrap();
            if let Some(c) = round0.converged_cot() {
                assert!(
                    best <= c,
                    "point {}: kept {best} worse than round 0's {c}",
                    p.index
                );
            }
            // The kept optimum is the lowest seen, the others distinct from it and from each other.
            assert_eq!(kept.optima[0].cot, best);
            assert!(kept
                .optima
                .windows(2)
                .all(|w| w[1].cot - w[0].cot > DISTINCT_OPTIMA * w[0].cot));
            assert_eq!(kept.runner_up(), kept.optima.get(1).map(|o| o.cot));
            let g = kept.solution.as_ref().unwrap();
            assert_eq!(g.cot, best);
            assert_eq!(kept.family, Some(g.family()));
            assert_eq!(kept.optima[0].family, kept.family);
            assert!(kept.round.unwrap() <= summary.rounds);
            assert!(g.raw.x.is_empty(), "no optimizer point kept in a finished store");
        }
        assert_eq!(
            p.utility_percent,
            gait::utility_percent(p.aslip.converged_cot(), p.aaslip.converged_cot())
        );
    }

    // Issue 10: at h = 0.95, α = 0 a grounded ASLIP gait of CoT at most 0.031567 exists.
    let at = store.point(summary.sweep_id, 5).unwrap().unwrap();
    assert_eq!(at.values[0].1, 0.95);
    assert!(at.aslip.cot.unwrap() <= 0.031567, "{:?}", at.aslip.optima);

    // Seeds dropped and their pages returned: the store holds its points only.
    assert_eq!(store.seed_count(summary.sweep_id).unwrap(), 0);
    let per_point = (used(&store) - empty) as f64 / summary.total as f64;
    assert!(per_point <= 8192.0, "{per_point} bytes per point");
    drop(store);
    let file = std::fs::metadata(&path).unwrap().len();
    assert!(
        file <= empty + 8192 * summary.total as u64,
        "file of {file} bytes"
    );
}

/// Issue 10: at h = 0.95, v = 1.5, α = 0.5, c = 0.4 an ASLIP optimum of CoT at most 0.036614
/// exists (the two-stage search kept 0.046591 there, and a utility of 28 %).
#[test]
fn a_sweep_around_the_band_finds_the_missed_aslip_optimum() {
    let axis: Axis = "apex-height=0.93:0.97:0.01".parse().unwrap();
    let mut spec = SweepSpec::new("issue 10", Grid::new(vec![axis]).unwrap());
    spec.targets.apex_velocity = 1.5;
    spec.targets.alpha = 0.5;
    spec.params.damping = 0.4;
    let mut store = Store::in_memory().unwrap();
    let summary = sweep::run(&mut store, &spec, 2, &Silent).unwrap();
    let at = store.point(summary.sweep_id, 2).unwrap().unwrap();
    assert_eq!(at.values[0].1, 0.95);
    let cot = at.aslip.converged_cot().unwrap();
    assert!(cot <= 0.036614, "ASLIP {cot}, optima {:?}", at.aslip.optima);
}
