"""Every error type: ValueError naming the argument and its range, TypeError, StoreError."""

import pytest

import aaslip


@pytest.mark.parametrize(
    "kwargs, name, allowed",
    [
        (dict(apex_height=-1.0), "apex_height", "a finite number > 0"),
        (dict(apex_height=float("nan")), "apex_height", "a finite number > 0"),
        (dict(apex_velocity=0.0), "apex_velocity", "a finite number > 0"),
        (dict(alpha=1.5), "alpha", "a number in [0, 1]"),
        (dict(damping=-0.1), "damping", "a finite number >= 0"),
        (dict(stiffness=float("inf")), "stiffness", "a finite number > 0"),
        (dict(mass=0), "mass", "a finite number > 0"),
        (dict(gravity=-9.81), "gravity", "a finite number > 0"),
        (dict(leg_length=0.0), "leg_length", "a finite number > 0"),
        (dict(foot_length=-1.0), "foot_length", "a finite number >= 0"),
        (dict(r_leg=-1.0), "r_leg", "a finite number >= 0"),
        (dict(r_ankle=-1.0), "r_ankle", "a finite number >= 0"),
        (dict(knots=2), "knots", "an integer in [3, 2000]"),
        (dict(knots=2001), "knots", "an integer in [3, 2000]"),
        (dict(knots=-5), "knots", "an integer in [3, 2000]"),
        (dict(knots=10**30), "knots", "an integer in [3, 2000]"),
        (dict(model="slip"), "model", "aaslip, aslip"),
        (dict(method="euler"), "method", "trapezoid, hermite-simpson"),
        (dict(objective="exact"), "objective", "slack, smooth"),
        (dict(coarse_knots=1), "coarse_knots", "an integer in [3, 2000]"),
    ],
)
def test_invalid_input_is_a_value_error_naming_the_argument_and_range(kwargs, name, allowed):
    for fn in (aaslip.solve, aaslip.utility):
        if "model" in kwargs and fn is aaslip.utility:
            continue
        with pytest.raises(ValueError) as e:
            fn(**kwargs)
        text = str(e.value)
        assert f"'{name}'" in text and f"allowed: {allowed}" in text, text


def test_too_large_integers_say_so():
    with pytest.raises(ValueError, match="too large"):
        aaslip.solve(knots=10**30)


def test_wrong_types_are_type_errors():
    with pytest.raises(TypeError, match="knots"):
        aaslip.solve(knots=30.0)
    with pytest.raises(TypeError, match="knots"):
        aaslip.solve(knots=True)
    with pytest.raises(TypeError, match="apex_height"):
        aaslip.solve(apex_height="high")
    with pytest.raises(TypeError):
        aaslip.solve(apex_hieght=1.0)
    with pytest.raises(ValueError, match="cannot be given together"):
        aaslip.solve(coarse_knots=30, no_continuation=True)


def test_negative_zero_is_zero():
    a = aaslip.solve(damping=-0.0, knots=10)
    b = aaslip.solve(damping=0.0, knots=10)
    assert a.cot == b.cot and a.to_dict()["params"]["damping"] == 0.0


def test_sweep_arguments(tmp_path):
    db = tmp_path / "s.sqlite"
    cases = [
        (dict(vary={"apex_height": (0.9, 1.0, 0.05)}, jobs=0), "'jobs'", "an integer in [1, 1024]"),
        (dict(vary={"apex_height": (0.9, 1.0, 0.05)}, jobs=1025), "'jobs'", "an integer in [1, 1024]"),
        (dict(vary={"height": (0.9, 1.0, 0.05)}), "'vary'", "unknown parameter"),
        (dict(vary={"apex_height": (0.9, 1.0)}), "'vary'", "(start, stop, step)"),
        (dict(vary={"apex_height": (0.9, 1.0, -0.05)}), "'vary'", ""),
        (dict(vary={"apex_height": "0.9:x:0.05"}), "'vary'", ""),
        (dict(vary={"apex_height": [-1.0, 1.0]}), "'vary'", "apex_height"),
        (dict(vary={"alpha": (0.0, 1.0, 0.5)}, alpha=2.0), "'alpha'", "[0, 1]"),
        (dict(vary={"apex_height": (0.9, 1.0, 0.05)}, knots=1), "'knots'", "[3, 2000]"),
    ]
    for kwargs, name, part in cases:
        with pytest.raises(ValueError) as e:
            aaslip.sweep(db=db, progress=False, **kwargs)
        assert name in str(e.value) and part in str(e.value), str(e.value)
    assert not db.exists(), "a refused sweep creates no store"
    with pytest.raises(TypeError):
        aaslip.sweep([("apex_height", (0.9, 1.0, 0.05))], db=db)


def test_store_and_file_errors_are_store_errors(tmp_path):
    assert issubclass(aaslip.StoreError, OSError)
    with pytest.raises(aaslip.StoreError, match="no such results file"):
        aaslip.Store(tmp_path / "missing.sqlite")
    text = tmp_path / "notes.txt"
    text.write_text("not a store\n" * 100)
    with pytest.raises(OSError):
        aaslip.Store(text).sweeps()
    assert text.read_text() == "not a store\n" * 100
    with pytest.raises(aaslip.StoreError):
        aaslip.sweep({"apex_height": (0.9, 1.0, 0.05)}, db=tmp_path / "no" / "such" / "dir.sqlite",
                     knots=10, progress=False)
    with pytest.raises(aaslip.StoreError):
        aaslip.sweep({"apex_height": (0.9, 1.0, 0.05)}, db=text, knots=10, progress=False)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(aaslip.StoreError):
        aaslip.reproduce(out=blocker / "sub", quick=True, progress=False)


def test_an_unknown_sweep_id_names_sweep_id(tmp_path):
    db = tmp_path / "s.sqlite"
    aaslip.sweep({"apex_height": [0.95]}, db=db, knots=10, progress=False)
    with pytest.raises(ValueError, match="'sweep_id'"):
        aaslip.Store(db).points(99)
    with pytest.raises(ValueError, match="'sweep_id'"):
        aaslip.Store(db).gait(99, 0)
