"""Sweeps and the store: the export's columns, interruption and resumption, progress."""

import io
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

import aaslip

GRID = {"apex_height": (0.9, 1.0, 0.025)}
FIXED = dict(alpha=0.0, knots=12)


def test_the_dataframe_has_the_exports_columns_and_values(tmp_path, cli):
    db = tmp_path / "h.sqlite"
    df = aaslip.sweep(GRID, db=db, jobs=2, progress=False, **FIXED)
    _, csv, _ = cli("export", "--db", db, "--csv", "-", "--sweep", "1")
    header = csv.splitlines()[0].split(",")
    assert list(df.columns) == header
    assert list(df.columns) == aaslip._native.export_header()
    assert len(df) == 5
    ref = pd.read_csv(io.StringIO(csv))
    pd.testing.assert_frame_equal(df.fillna(np.nan).infer_objects(), ref, check_dtype=False)
    assert (df["cot_aslip"].to_numpy() == ref["cot_aslip"].to_numpy()).all()  # exact numbers
    # The same sweep from the CLI's flags is the same sweep in the store (resumed, not new).
    cli("sweep", "--db", db, "--vary", "apex-height=0.9:1.0:0.025", "--alpha", "0", "--knots", "12",
        "--jobs", "1")
    st = aaslip.Store(db)
    sweeps = st.sweeps()
    assert list(sweeps["id"]) == [1] and sweeps["finished"][0] == 5 and sweeps["varied"][0] == ["apex_height"]
    times = st.points(1, times=True)
    assert list(times.columns) == aaslip._native.export_header(times=True)
    g = st.gait(1, 2, "aaslip")
    assert g is not None and g.apex_height == df["apex_height"][2] and g.cot == df["cot_aaslip"][2]


def test_without_pandas_the_points_are_numpy_arrays(tmp_path, monkeypatch):
    db = tmp_path / "h.sqlite"
    aaslip.sweep({"apex_height": [0.95, 1.0]}, db=db, progress=False, **FIXED)
    monkeypatch.setattr(aaslip, "_pandas", lambda: None)
    d = aaslip.Store(db).points(1)
    assert isinstance(d, dict) and list(d) == aaslip._native.export_header()
    assert d["apex_height"].dtype == np.float64 and list(d["apex_height"]) == [0.95, 1.0]
    assert d["grid_index"].dtype == np.int64
    assert isinstance(aaslip.Store(db).sweeps(), list)


def test_progress_callback(tmp_path):
    calls = []
    aaslip.sweep(GRID, db=tmp_path / "p.sqlite", progress=lambda d, t, s: calls.append((d, t, s)), **FIXED)
    assert calls and all(0 <= d <= t for d, t, _ in calls)
    assert any(s.startswith("round 0") for _, _, s in calls)
    assert calls[-1][0] == calls[-1][1]


def test_an_interrupted_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    # 41 points: progress is polled every 50 ms, and a 5-point grid at 12 knots can be done by
    # the first poll, before the interrupt has anything left to stop.
    grid = {"apex_height": (0.9, 1.0, 0.0025)}
    full = aaslip.sweep(grid, db=tmp_path / "full.sqlite", jobs=2, progress=False, **FIXED)
    assert len(full) == 41
    db = tmp_path / "cut.sqlite"

    def interrupt(done, total, stage):
        # A real SIGINT (Ctrl-C), delivered once the first point is stored.
        if done >= 1:
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        aaslip.sweep(grid, db=db, jobs=2, progress=interrupt, **FIXED)
    assert aaslip.Store(db).sweeps()["finished"][0] < 41, "stopped before the sweep was complete"
    resumed = aaslip.sweep(grid, db=db, jobs=1, progress=False, **FIXED)
    pd.testing.assert_frame_equal(resumed, full)


def test_ctrl_c_in_a_script_stops_the_sweep_and_leaves_it_resumable(tmp_path):
    """A separate interpreter, interrupted by SIGINT from outside while it sweeps."""
    db = tmp_path / "s.sqlite"
    script = textwrap.dedent(
        f"""
        import sys, aaslip
        def started(done, total, stage):
            if done >= 1:
                print("started", flush=True)
        try:
            aaslip.sweep({GRID!r}, db={str(db)!r}, jobs=1, progress=started, alpha=0.0, knots=40)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(130)
        print("finished", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    p.send_signal(signal.SIGINT)
    rest = p.stdout.read()
    assert p.wait(timeout=600) == 130, rest
    assert "interrupted" in rest
    assert aaslip.Store(db).sweeps()["finished"][0] < 5
    resumed = aaslip.sweep(GRID, db=db, jobs=2, progress=False, alpha=0.0, knots=40)
    full = aaslip.sweep(GRID, db=tmp_path / "full.sqlite", jobs=2, progress=False, alpha=0.0, knots=40)
    pd.testing.assert_frame_equal(resumed, full)


def test_default_progress_without_tqdm_prints_lines(tmp_path, monkeypatch, capsys):
    import builtins

    real_import = builtins.__import__

    def no_tqdm(name, *args, **kwargs):
        if name.startswith("tqdm"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    aaslip.sweep({"apex_height": [0.95]}, db=tmp_path / "l.sqlite", progress=True, **FIXED)
    # Stages shorter than the 50 ms poll may pass unseen; the last state is always reported.
    lines = capsys.readouterr().err.splitlines()
    assert lines, "no progress line"
    stage, _, count = lines[-1].rpartition(": ")
    done, _, total = count.partition("/")
    assert stage and done == total and int(total) >= 1, lines


def test_quick_reproduction(tmp_path):
    calls = []
    r = aaslip.reproduce(out=tmp_path / "rep", quick=True, jobs=2, progress=lambda d, t, s: calls.append(s))
    assert r["report"] == tmp_path / "rep" / "REPORT.md" and r["report"].exists()
    assert r["figures"] and all(f.exists() for f in r["figures"])
    assert r["runs"] and all(run["total"] >= 1 for run in r["runs"])
    assert calls
    st = aaslip.Store(tmp_path / "rep" / "results.sqlite")
    assert len(st.sweeps()) == len(r["runs"])


def test_ctrl_c_during_the_reproduction_s_refinement_stops_it(tmp_path):
    out = tmp_path / "r"
    stages = []

    def interrupt(done, total, stage):
        stages.append(stage)
        if stage.startswith("refine"):
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        aaslip.reproduce(out=out, quick=True, jobs=1, progress=interrupt)
    assert any(s.startswith("refine") for s in stages)
    assert not (out / "REPORT.md").exists()
