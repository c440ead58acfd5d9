"""Stubs of the native module (use the wrappers in ``aaslip``)."""

from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

VERSION: str
MAX_KNOTS: int
MAX_JOBS: int

class StoreError(OSError): ...

class Gait:
    model: str
    status: str
    converged: bool
    cot: float
    energy: float
    distance: float
    stance_time: float
    flight_time: float
    family: str
    iterations: int
    solve_seconds: float
    max_constraint_violation: float
    apex_height: float
    apex_velocity: float
    alpha: float
    knot_count: int
    guess: Optional[str]
    solve_interval: Optional[Tuple[float, float]]
    verification: Optional[Dict[str, Any]]
    def knot_columns(self) -> Dict[str, List[float]]: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self, indent: Optional[int] = None) -> str: ...

class Solver:
    model: str
    knots: int
    method: str
    objective: str
    coarse_knots: Optional[int]
    def __init__(self, model: str, knots: int, method: str, objective: str,
                 coarse_knots: Optional[int] = None, no_continuation: bool = False,
                 solver_log: bool = False) -> None: ...
    def solve(self, settings: Optional[Mapping[str, float]] = None, warm: Optional[Gait] = None,
              all_guesses: bool = False) -> Gait: ...

class Utility:
    utility_percent: Optional[float]
    aslip: Gait
    aaslip: Gait
    converged: bool
    attempts: List[Dict[str, Any]]
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self) -> str: ...

class Store:
    path: str
    def __init__(self, path: str) -> None: ...
    def sweeps(self) -> List[Dict[str, Any]]: ...
    def export_columns(self, sweep_id: int, times: bool = False) -> Tuple[List[str], List[List[str]]]: ...
    def gait(self, sweep_id: int, index: int, model: str) -> Optional[Gait]: ...

def defaults() -> Dict[str, Dict[str, Any]]: ...
def utility(settings: Optional[Mapping[str, float]], knots: int, method: str, objective: str,
            coarse_knots: Optional[int] = None, no_continuation: bool = False,
            solver_log: bool = False) -> Utility: ...
def time_rust_solves(solver: Solver, repeats: int, settings: Optional[Mapping[str, float]] = None) -> List[float]: ...
def sweep(vary: Mapping[str, Union[str, Tuple[float, float, float], Sequence[float]]], db: str,
          settings: Optional[Mapping[str, float]] = None, knots: Optional[int] = None,
          method: str = "trapezoid", objective: str = "slack", label: str = "sweep",
          jobs: Optional[int] = None, keep_seeds: bool = False,
          progress: Optional[Callable[[int, int, str, List[str]], Any]] = None) -> Dict[str, Any]: ...
def reproduce(out: str, quick: bool = False, jobs: Optional[int] = None,
              progress: Optional[Callable[[int, int, str, List[str]], Any]] = None) -> Dict[str, Any]: ...
def export_header(times: bool = False) -> List[str]: ...
