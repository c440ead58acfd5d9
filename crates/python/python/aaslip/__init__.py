"""Minimum cost-of-transport gaits of the ankle-actuated SLIP and the ankle utility.

The same solver as the ``aaslip`` command line tool, as a native extension: every result
equals the CLI's for the same inputs, bit for bit. Keyword arguments are the CLI's flags with
underscores, with the same defaults and the same validation.

>>> import aaslip
>>> g = aaslip.solve(model="aaslip", apex_height=0.95, alpha=0.0, knots=30)
>>> g.status, round(g.cot, 4)                                    # doctest: +SKIP
('optimal', 0.0397)
>>> g.knots["tau"].shape
(30,)
>>> u = aaslip.utility(apex_height=0.95, alpha=0.0)
>>> u.utility_percent                                            # doctest: +SKIP
6.1...

The GIL is released during solves and sweeps, so Python threads solve in parallel. A solve
that does not converge returns its gait with its ``status`` (check ``g.converged``) instead of
raising. Invalid input raises ``ValueError`` naming the argument and its allowed range; store
and file errors raise :class:`StoreError`, an ``OSError``.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import StoreError

__all__ = [
    "Gait",
    "GaitSolver",
    "Store",
    "StoreError",
    "Utility",
    "DEFAULTS",
    "KNOT_FIELDS",
    "__version__",
    "reproduce",
    "solve",
    "sweep",
    "utility",
]

__version__: str = _native.VERSION

#: The knot fields of :attr:`Gait.knots`, in the order of the CLI's CSV columns.
KNOT_FIELDS: Tuple[str, ...] = (
    "t", "x", "y", "vx", "vy", "r0", "r0_dot", "r0_ddot", "tau", "leg_force", "cop",
)

#: The nominal model parameters and gait targets (the CLI's flag defaults), by keyword name.
DEFAULTS: Dict[str, float] = {
    **_native.defaults()["params"],
    **_native.defaults()["targets"],
}

_PARAMS = tuple(DEFAULTS)

Progress = Union[bool, None, Callable[[int, int, str], Any]]


def _settings(kwargs: Mapping[str, Any]) -> Dict[str, Any]:
    """The given parameters and targets (``None`` means the default)."""
    out = {}
    for k, v in kwargs.items():
        if k not in DEFAULTS:
            raise TypeError(f"unexpected keyword argument '{k}' (parameters: {', '.join(_PARAMS)})")
        if v is not None:
            out[k] = v
    return out


class Gait:
    """One solved gait: the optimum of one model for one apex, or the point where the solver
    stopped (``status`` says which; ``converged`` is ``status == "optimal"``).

    >>> g = aaslip.solve(apex_height=0.95)
    >>> g.cot, g.energy, g.distance, g.stance_time, g.iterations     # doctest: +SKIP
    >>> g.knots["leg_force"].max()                                   # doctest: +SKIP
    >>> g.plot()                                                     # doctest: +SKIP
    """

    __slots__ = ("_g", "_knots")

    def __init__(self, native: "_native.Gait") -> None:
        self._g = native
        self._knots: Optional[Dict[str, np.ndarray]] = None

    # Scalars, straight from the native record.
    model = property(lambda self: self._g.model, doc='"aaslip" or "aslip".')
    status = property(lambda self: self._g.status, doc='How the solve ended ("optimal", "max-iter", ...).')
    converged = property(lambda self: self._g.converged, doc="Whether the requested tolerances were met.")
    cot = property(lambda self: self._g.cot, doc="Cost of transport.")
    energy = property(lambda self: self._g.energy, doc="Energy of one step.")
    distance = property(lambda self: self._g.distance, doc="Distance of one step.")
    stance_time = property(lambda self: self._g.stance_time, doc="Stance time.")
    flight_time = property(lambda self: self._g.flight_time, doc="Flight time (both flight phases).")
    family = property(lambda self: self._g.family, doc='"grounded" (no flight), "liftoff-at-apex", "touchdown-at-apex" or "aerial" (flight on both sides).')
    iterations = property(lambda self: self._g.iterations, doc="Interior-point iterations.")
    solve_seconds = property(lambda self: self._g.solve_seconds, doc="Wall-clock seconds of the solve.")
    max_constraint_violation = property(lambda self: self._g.max_constraint_violation,
                                        doc="Largest constraint violation.")
    apex_height = property(lambda self: self._g.apex_height, doc="Apex height target.")
    apex_velocity = property(lambda self: self._g.apex_velocity, doc="Apex velocity target.")
    alpha = property(lambda self: self._g.alpha, doc="Cost weight alpha.")
    guess = property(lambda self: self._g.guess, doc="The cold guess that started the solve, if any.")
    solve_interval = property(lambda self: self._g.solve_interval,
                              doc="(start, end) of the solve call in Unix seconds, timed with the GIL released.")
    verification = property(lambda self: self._g.verification,
                            doc="The simulation check (apex errors, max state deviation), or None.")

    @property
    def knots(self) -> Dict[str, np.ndarray]:
        """Every knot field as a NumPy array (``t, x, y, vx, vy, r0, r0_dot, r0_ddot, tau,
        leg_force, cop``)."""
        if self._knots is None:
            cols = self._g.knot_columns()
            self._knots = {k: np.asarray(cols[k], dtype=np.float64) for k in KNOT_FIELDS}
            for a in self._knots.values():
                a.flags.writeable = False
        return self._knots

    def to_dict(self) -> Dict[str, Any]:
        """The gait as a dict: the CLI's ``solve --json`` object without its settings block."""
        return self._g.to_dict()

    def to_json(self, indent: Optional[int] = None) -> str:
        """The same as JSON text (exact numbers)."""
        return self._g.to_json(indent)

    def plot(self, ax: Any = None) -> Any:
        """Draw the stance (height over horizontal position, and the leg force and ankle torque
        over time) with matplotlib; returns the figure. Needs matplotlib."""
        return _plot.gait(self, ax)

    def __repr__(self) -> str:
        return (
            f"<aaslip.Gait {self.model.upper()} h={self.apex_height:g} v={self.apex_velocity:g} "
            f"alpha={self.alpha:g}: {self.status}, CoT {self.cot:.6f}, {self.family}, "
            f"{self._g.knot_count} knots, {self.iterations} iterations, "
            f"{self.solve_seconds * 1e3:.2f} ms>"
        )


class Utility:
    """The ASLIP and AASLIP optima of one gait and the ankle utility, the percent decrease of
    the CoT when the ankle is present.

    >>> u = aaslip.utility(apex_height=0.95, alpha=0.0)
    >>> u.utility_percent, u.aslip.cot, u.aaslip.cot                 # doctest: +SKIP
    """

    __slots__ = ("_u", "aslip", "aaslip")

    def __init__(self, native: "_native.Utility") -> None:
        self._u = native
        self.aslip = Gait(native.aslip)
        self.aaslip = Gait(native.aaslip)

    utility_percent = property(lambda self: self._u.utility_percent,
                               doc="Ankle utility in percent (None unless both models converged).")
    converged = property(lambda self: self._u.converged, doc="Whether both models converged.")
    attempts = property(lambda self: self._u.attempts,
                        doc="Every solve of both models (model, start, guess, family, status, cot, ...).")

    def to_dict(self) -> Dict[str, Any]:
        """The CLI's ``utility --json`` object without its settings block."""
        return self._u.to_dict()

    def to_json(self) -> str:
        """The same as JSON text."""
        return self._u.to_json()

    def plot(self, ax: Any = None) -> Any:
        """Draw both models' stances over each other with matplotlib; returns the figure."""
        return _plot.utility(self, ax)

    def __repr__(self) -> str:
        u = self.utility_percent
        return (
            f"<aaslip.Utility h={self.aaslip.apex_height:g} v={self.aaslip.apex_velocity:g} "
            f"alpha={self.aaslip.alpha:g}: U = {'-' if u is None else f'{u:.3f}'} %, "
            f"ASLIP CoT {self.aslip.cot:.6f} ({self.aslip.status}), "
            f"AASLIP CoT {self.aaslip.cot:.6f} ({self.aaslip.status}), {len(self.attempts)} solves>"
        )


class GaitSolver:
    """Solves gaits of one model and mesh, keeping the problem's structure (sparsity, symbolic
    factorization) between solves. ``solve`` takes the parameters and targets; ``warm`` starts
    from any earlier gait (of either model, on any mesh of the same method).

    >>> s = aaslip.GaitSolver(model="aslip", knots=60)
    >>> g = s.solve(apex_height=0.95)
    >>> g2 = s.solve(apex_height=0.96, warm=g)                       # a few iterations
    """

    __slots__ = ("_s",)

    def __init__(
        self,
        model: str = "aaslip",
        knots: int = 30,
        method: str = "trapezoid",
        objective: str = "slack",
        coarse_knots: Optional[int] = None,
        no_continuation: bool = False,
        solver_log: bool = False,
    ) -> None:
        self._s = _native.Solver(model, knots, method, objective, coarse_knots, no_continuation, solver_log)

    model = property(lambda self: self._s.model, doc='"aaslip" or "aslip".')
    knots = property(lambda self: self._s.knots, doc="Number of knots.")
    method = property(lambda self: self._s.method, doc="Collocation method.")
    objective = property(lambda self: self._s.objective, doc="Treatment of max(0, .) in the cost.")
    coarse_knots = property(lambda self: self._s.coarse_knots, doc="The mesh continuation's coarse mesh, or None.")

    def solve(
        self,
        apex_height: Optional[float] = None,
        apex_velocity: Optional[float] = None,
        alpha: Optional[float] = None,
        damping: Optional[float] = None,
        stiffness: Optional[float] = None,
        mass: Optional[float] = None,
        gravity: Optional[float] = None,
        leg_length: Optional[float] = None,
        foot_length: Optional[float] = None,
        r_leg: Optional[float] = None,
        r_ankle: Optional[float] = None,
        *,
        warm: Optional[Gait] = None,
        all_guesses: bool = False,
    ) -> Gait:
        """Solve one gait; unset parameters are the nominal ones (:data:`DEFAULTS`). The GIL is
        released during the solve."""
        settings = _settings(dict(
            apex_height=apex_height, apex_velocity=apex_velocity, alpha=alpha, damping=damping,
            stiffness=stiffness, mass=mass, gravity=gravity, leg_length=leg_length,
            foot_length=foot_length, r_leg=r_leg, r_ankle=r_ankle,
        ))
        if warm is not None and not isinstance(warm, Gait):
            raise TypeError("'warm' must be an aaslip.Gait")
        if warm is not None and all_guesses:
            raise ValueError("'warm' and 'all_guesses=True' cannot be given together")
        return Gait(self._s.solve(settings, None if warm is None else warm._g, all_guesses))

    def __repr__(self) -> str:
        return f"<aaslip.GaitSolver {self.model.upper()}, {self.knots} knots, {self.method}, {self.objective}>"


def solve(
    model: str = "aaslip",
    apex_height: float = 1.0,
    apex_velocity: float = 1.0,
    alpha: float = 0.5,
    damping: float = 0.4,
    stiffness: float = 20.0,
    mass: float = 1.0,
    gravity: float = 1.0,
    leg_length: float = 1.0,
    foot_length: float = 0.15,
    r_leg: float = 0.028,
    r_ankle: float = 0.5,
    knots: int = 30,
    method: str = "trapezoid",
    objective: str = "slack",
    coarse_knots: Optional[int] = None,
    no_continuation: bool = False,
    all_guesses: bool = False,
    solver_log: bool = False,
) -> Gait:
    """The minimum cost-of-transport gait, as ``aaslip solve`` (same flags, same defaults, the
    same result bit for bit).

    >>> g = aaslip.solve(model="aslip", apex_height=0.95, alpha=0.0)
    >>> g.converged, g.family                                        # doctest: +SKIP
    (True, 'grounded')
    """
    s = GaitSolver(model, knots, method, objective, coarse_knots, no_continuation, solver_log)
    return s.solve(
        apex_height, apex_velocity, alpha, damping, stiffness, mass, gravity, leg_length,
        foot_length, r_leg, r_ankle, all_guesses=all_guesses,
    )


def utility(
    apex_height: float = 1.0,
    apex_velocity: float = 1.0,
    alpha: float = 0.5,
    damping: float = 0.4,
    stiffness: float = 20.0,
    mass: float = 1.0,
    gravity: float = 1.0,
    leg_length: float = 1.0,
    foot_length: float = 0.15,
    r_leg: float = 0.028,
    r_ankle: float = 0.5,
    knots: int = 30,
    method: str = "trapezoid",
    objective: str = "slack",
    coarse_knots: Optional[int] = None,
    no_continuation: bool = False,
    solver_log: bool = False,
) -> Utility:
    """The ankle utility, as ``aaslip utility``: both models from every start, the best kept.

    >>> u = aaslip.utility(apex_height=0.95, alpha=0.0)
    >>> u.utility_percent                                            # doctest: +SKIP
    """
    settings = _settings(dict(
        apex_height=apex_height, apex_velocity=apex_velocity, alpha=alpha, damping=damping,
        stiffness=stiffness, mass=mass, gravity=gravity, leg_length=leg_length,
        foot_length=foot_length, r_leg=r_leg, r_ankle=r_ankle,
    ))
    return Utility(_native.utility(settings, knots, method, objective, coarse_knots, no_continuation, solver_log))


def _progress_callback(progress: Progress) -> Optional[Callable[..., None]]:
    """The native callback ``(done, total, stage, notes)`` for ``progress=``."""
    if progress is False or progress is None:
        return None
    if callable(progress):
        user = progress

        def call(done: int, total: int, stage: str, notes: List[str]) -> None:
            user(done, total, stage)

        return call
    return _DefaultProgress()


class _DefaultProgress:
    """A tqdm bar (``tqdm.auto``: a widget in Jupyter, text in a terminal) when tqdm is
    installed, else a line on stderr every 5 s."""

    def __init__(self) -> None:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            tqdm = None
        self._tqdm = tqdm
        self._bar: Any = None
        self._stage: Optional[str] = None
        self._last = 0.0

    def __call__(self, done: int, total: int, stage: str, notes: List[str]) -> None:
        if self._tqdm is not None:
            if stage != self._stage:
                if self._bar is not None:
                    self._bar.close()
                self._bar = self._tqdm(total=total, desc=stage, leave=False) if stage else None
                self._stage = stage
            if self._bar is not None:
                self._bar.total = total
                self._bar.n = done
                self._bar.refresh()
                if done >= total > 0:
                    self._bar.close()
                    self._bar = None
            return
        now = time.monotonic()
        if stage and (stage != self._stage or now - self._last >= 5.0 or done >= total):
            print(f"{stage}: {done}/{total}", file=sys.stderr, flush=True)
            self._stage, self._last = stage, now


AxisSpec = Union[str, Tuple[float, float, float], Sequence[float]]


def sweep(
    vary: Mapping[str, AxisSpec],
    db: str = "sweep.sqlite",
    *,
    jobs: Optional[int] = None,
    label: str = "sweep",
    keep_seeds: bool = False,
    progress: Progress = True,
    times: bool = False,
    apex_height: Optional[float] = None,
    apex_velocity: Optional[float] = None,
    alpha: Optional[float] = None,
    damping: Optional[float] = None,
    stiffness: Optional[float] = None,
    mass: Optional[float] = None,
    gravity: Optional[float] = None,
    leg_length: Optional[float] = None,
    foot_length: Optional[float] = None,
    r_leg: Optional[float] = None,
    r_ankle: Optional[float] = None,
    knots: int = 30,
    method: str = "trapezoid",
    objective: str = "slack",
) -> Any:
    """Run (or resume) a sweep of the ankle utility into the store ``db``, as ``aaslip sweep``,
    and return its points as a pandas DataFrame with the columns of ``aaslip export`` (a dict of
    NumPy arrays without pandas).

    ``vary`` maps a parameter to ``(start, stop, step)`` (stop included), a list of values, or
    the CLI's text ``"START:STOP:STEP[,...]"``; one or two parameters. The other settings are
    fixed. Ctrl-C stops the sweep between point solves with every finished point stored
    (``KeyboardInterrupt``); calling ``sweep`` again resumes it. ``progress``: ``True`` for a
    tqdm bar if tqdm is installed (else a line on stderr every 5 s), ``False`` for none, or a
    callable ``progress(done, total, stage)``.

    >>> df = aaslip.sweep({"apex_height": (0.6, 1.2, 0.02)}, alpha=0.0, db="h.sqlite", jobs=2)
    >>> df[["apex_height", "utility_percent"]].plot(x="apex_height")  # doctest: +SKIP
    """
    settings = _settings(dict(
        apex_height=apex_height, apex_velocity=apex_velocity, alpha=alpha, damping=damping,
        stiffness=stiffness, mass=mass, gravity=gravity, leg_length=leg_length,
        foot_length=foot_length, r_leg=r_leg, r_ankle=r_ankle,
    ))
    if not isinstance(vary, Mapping):
        raise TypeError("'vary' must be a dict {parameter: (start, stop, step) | [values] | 'START:STOP:STEP'}")
    axes = {k: (tuple(v) if isinstance(v, tuple) else (v if isinstance(v, str) else list(v))) for k, v in vary.items()}
    summary = _native.sweep(
        axes, str(db), settings, knots, method, objective, label, jobs, keep_seeds,
        _progress_callback(progress),
    )
    return Store(db).points(summary["sweep_id"], times=times)


def reproduce(out: str = "reproduction", quick: bool = False, jobs: Optional[int] = None,
              progress: Progress = True) -> Dict[str, Any]:
    """Every sweep and figure of the paper and ``REPORT.md`` into ``out``, as ``aaslip
    reproduce``; returns ``{"report": path, "figures": [paths], "runs": [summaries]}``. A
    second run reuses the store. Ctrl-C stops it before the next solve of its sweeps or
    refinement, or before its sensitivities (every finished solve is stored), and raises
    ``KeyboardInterrupt``; calling it again resumes.

    >>> r = aaslip.reproduce(out="reproduction", quick=True)          # doctest: +SKIP
    """
    return _native.reproduce(str(out), quick, jobs, _progress_callback(progress))


def _typed(name: str, values: List[str]) -> np.ndarray:
    """An export column as pandas' ``read_csv`` would type it: integers, else floats (NaN for
    empty fields), else text."""
    filled = [v for v in values if v != ""]
    if len(filled) == len(values):
        try:
            return np.array([int(v) for v in values], dtype=np.int64)
        except ValueError:
            pass
    try:
        return np.array([float(v) if v != "" else math.nan for v in values], dtype=np.float64)
    except ValueError:
        return np.array([v if v != "" else None for v in values], dtype=object)


class Store:
    """A results file, opened for reading only (it is never written).

    >>> st = aaslip.Store("h.sqlite")
    >>> st.sweeps()                   # one row per sweep          # doctest: +SKIP
    >>> df = st.points(1)             # the export's columns       # doctest: +SKIP
    >>> g = st.gait(1, 0, "aaslip")   # a stored optimum           # doctest: +SKIP
    """

    __slots__ = ("_s",)

    def __init__(self, path: str) -> None:
        self._s = _native.Store(str(path))

    path = property(lambda self: self._s.path, doc="The file's path.")

    def sweeps(self) -> Any:
        """Every sweep (id, label, points, finished, rounds, round_cap_hit, created, varied,
        fixed): a DataFrame with pandas, else a list of dicts."""
        rows = self._s.sweeps()
        pd = _pandas()
        if pd is None:
            return rows
        cols = ["id", "label", "points", "finished", "rounds", "round_cap_hit", "created", "varied", "fixed"]
        return pd.DataFrame(rows, columns=cols)

    def points(self, sweep_id: int, times: bool = False) -> Any:
        """The finished points of a sweep with the columns of ``aaslip export`` (``times``: the
        solve times too): a DataFrame with pandas, else a dict of NumPy arrays."""
        header, cols = self._s.export_columns(sweep_id, times)
        data = {h: _typed(h, c) for h, c in zip(header, cols)}
        pd = _pandas()
        return data if pd is None else pd.DataFrame(data, columns=header)

    def gait(self, sweep_id: int, index: int, model: str = "aaslip") -> Optional[Gait]:
        """The stored optimum of ``model`` at grid point ``index``, or None."""
        g = self._s.gait(sweep_id, index, model)
        return None if g is None else Gait(g)

    def __repr__(self) -> str:
        return f"<aaslip.Store {self.path!r}>"


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        return None
    return pandas


from . import _plot  # noqa: E402  (uses the classes above)
