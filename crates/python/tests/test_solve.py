"""Solves and utilities: equal to the CLI's JSON, warm starts, statuses, threads."""

import inspect
import json
import threading

import numpy as np
import pytest

import aaslip

# Fields of a gait that are timings, which differ from run to run.
TIMES = {"solve_seconds", "solver_stats"}


def without_times(d):
    return {k: v for k, v in d.items() if k not in TIMES}


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        (dict(model="aaslip", apex_height=0.95, alpha=0.0, knots=30),
         ["--model", "aaslip", "--apex-height", "0.95", "--alpha", "0", "--knots", "30"]),
        (dict(model="aslip", apex_height=1.05, apex_velocity=1.3, alpha=0.7, damping=0.2),
         ["--model", "aslip", "--apex-height", "1.05", "--apex-velocity", "1.3", "--alpha", "0.7",
          "--damping", "0.2"]),
        (dict(model="aaslip", knots=20, method="hermite-simpson", objective="smooth"),
         ["--knots", "20", "--method", "hermite-simpson", "--objective", "smooth"]),
        (dict(model="aaslip", apex_height=0.9, all_guesses=True), ["--apex-height", "0.9", "--all-guesses"]),
        (dict(model="aslip", knots=120), ["--model", "aslip", "--knots", "120"]),
    ],
)
def test_solve_equals_the_cli_json_bit_for_bit(cli_json, kwargs, flags):
    ref = cli_json("solve", *flags)
    g = aaslip.solve(**kwargs)
    assert g.status == ref["status"]
    assert g.cot == ref["cot"]  # exact, not approximate
    for f in ("energy", "distance", "stance_time", "iterations", "max_constraint_violation"):
        assert getattr(g, f) == ref[f], f
    for f in aaslip.KNOT_FIELDS:
        want = np.array([k[f] for k in ref["knots"]], dtype=np.float64)
        assert np.array_equal(g.knots[f], want), f
        assert g.knots[f].dtype == np.float64
    assert g.family == ref["family"] and g.guess == ref["guess"]
    cli_gait = {k: v for k, v in ref.items() if k not in {"tool", "version", "settings", "sensitivities",
                                                           "elasticities", "guesses"}}
    assert without_times(g.to_dict()) == without_times(cli_gait)
    assert without_times(json.loads(g.to_json())) == without_times(cli_gait)


def test_defaults_are_the_cli_defaults(cli_json):
    ref = cli_json("solve")
    settings = ref["settings"]
    assert aaslip.DEFAULTS == {**settings["params"], **settings["targets"]}
    for fn in (aaslip.solve, aaslip.utility):
        sig = inspect.signature(fn)
        for name, value in aaslip.DEFAULTS.items():
            assert sig.parameters[name].default == value, (fn.__name__, name)
        assert sig.parameters["knots"].default == settings["transcription"]["knots"]
        assert sig.parameters["method"].default == settings["transcription"]["method"]
        assert sig.parameters["objective"].default == settings["transcription"]["objective"]
    assert inspect.signature(aaslip.solve).parameters["model"].default == settings["model"]
    g = aaslip.solve()
    assert g.cot == ref["cot"]


def test_utility_equals_the_cli_json(cli_json):
    ref = cli_json("utility", "--apex-height", "0.95", "--alpha", "0")
    u = aaslip.utility(apex_height=0.95, alpha=0.0)
    assert u.utility_percent == ref["utility_percent"]
    assert u.aslip.cot == ref["aslip"]["cot"] and u.aaslip.cot == ref["aaslip"]["cot"]
    for model in ("aslip", "aaslip"):
        for f in aaslip.KNOT_FIELDS:
            want = np.array([k[f] for k in ref[model]["knots"]])
            assert np.array_equal(getattr(u, model).knots[f], want)
    d = u.to_dict()
    assert d["all_attempts"] == ref["all_attempts"] or [
        {k: v for k, v in a.items() if k != "solve_seconds"} for a in d["all_attempts"]
    ] == [{k: v for k, v in a.items() if k != "solve_seconds"} for a in ref["all_attempts"]]
    assert len(u.attempts) == len(ref["all_attempts"])
    assert u.converged
    assert "U = " in repr(u) and "ASLIP CoT" in repr(u)


def test_warm_starts():
    s = aaslip.GaitSolver(model="aslip", knots=60)
    assert (s.model, s.knots, s.method, s.objective) == ("aslip", 60, "trapezoid", "slack")
    # Away from the h = 0.95 band, where neighbouring optima change family.
    g = s.solve(apex_height=1.05)
    cold = s.solve(apex_height=1.06)
    warm = s.solve(apex_height=1.06, warm=g)
    assert g.converged and cold.converged and warm.converged
    assert warm.iterations < cold.iterations
    assert warm.guess is None and cold.guess == "standard"
    assert abs(warm.cot - cold.cot) <= 1e-6 * cold.cot
    # From another model and another mesh: an ASLIP gait of 30 knots starts an AASLIP solve.
    other = aaslip.solve(model="aslip", apex_height=1.06, knots=30)
    a = aaslip.GaitSolver(model="aaslip", knots=60).solve(apex_height=1.06, warm=other)
    assert a.converged and a.model == "aaslip"
    # The solver is reusable: the same cold solve gives the same gait.
    assert s.solve(apex_height=1.06).cot == cold.cot


def test_a_warm_start_of_another_method_names_warm():
    hs = aaslip.solve(knots=10, method="hermite-simpson")
    with pytest.raises(ValueError, match="'warm'"):
        aaslip.GaitSolver(knots=10).solve(warm=hs)
    with pytest.raises(TypeError, match="warm"):
        aaslip.GaitSolver(knots=10).solve(warm="not a gait")


def test_a_non_converged_solve_returns_its_gait_with_its_status():
    # Three knots cannot meet the tolerances within the iteration budget of an extreme gait.
    found = None
    for kwargs in (dict(apex_height=0.55, apex_velocity=3.0, knots=3), dict(apex_height=3.0, apex_velocity=0.05),
                   dict(apex_height=0.51, apex_velocity=5.0, stiffness=2.0)):
        try:
            g = aaslip.solve(**kwargs)
        except ValueError:
            continue
        if not g.converged:
            found = g
            break
    assert found is not None, "expected one of the extreme gaits not to converge"
    assert found.status != "optimal" and isinstance(found.cot, float)
    assert found.status in repr(found)


def test_repr_dict_json_and_plot():
    import matplotlib

    matplotlib.use("Agg")
    g = aaslip.solve(apex_height=0.95, alpha=0.0)
    r = repr(g)
    assert r.startswith("<aaslip.Gait AASLIP h=0.95") and "optimal" in r and "30 knots" in r
    assert set(g.verification) >= {"apex_height_error", "apex_velocity_error", "max_state_deviation"}
    assert json.loads(g.to_json(indent=2)) == g.to_dict()
    fig = g.plot()
    assert len(fig.axes) == 3
    u = aaslip.utility(apex_height=0.95, alpha=0.0, knots=20)
    assert len(u.plot().axes) == 3
    with pytest.raises(ValueError):
        g.knots["tau"][0] = 1.0  # read-only views of the result


def test_two_threads_solve_at_the_same_time():
    """The GIL is released during a solve: the two threads' solves overlap in time (intervals
    measured inside the call, with the GIL released)."""
    intervals = {0: [], 1: []}
    errors = []

    def work(i):
        try:
            s = aaslip.GaitSolver(model="aaslip", knots=150)
            for h in (0.95, 0.97, 0.99):
                g = s.solve(apex_height=h)
                intervals[i].append(g.solve_interval)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    overlaps = [
        (a, b) for a in intervals[0] for b in intervals[1] if max(a[0], b[0]) < min(a[1], b[1])
    ]
    assert overlaps, intervals
