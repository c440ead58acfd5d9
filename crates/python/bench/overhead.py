"""Overhead of a Python call over the same Rust solve, N = 30.

    python crates/python/bench/overhead.py [aaslip|aslip] [ROUNDS]

Alternates blocks of `GaitSolver.solve()` timed in Python (argument handling, the native call,
the result object) with blocks of the same solves timed in Rust around the library call
(`aaslip._native.time_rust_solves`, same solver, same process), so both see the same machine
load; prints the medians and the overhead in percent.
"""

import statistics
import sys
import time

import aaslip
from aaslip import _native

model = sys.argv[1] if len(sys.argv) > 1 else "aaslip"
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 20
BLOCK = 25

s = aaslip.GaitSolver(model=model, knots=30)
for _ in range(BLOCK):  # warm up caches and the allocator
    s.solve()
python_times, rust_times, solve_seconds = [], [], []
for _ in range(rounds):
    for _ in range(BLOCK):
        t0 = time.perf_counter()
        g = s.solve()
        python_times.append(time.perf_counter() - t0)
        solve_seconds.append(g.solve_seconds)
    rust_times.extend(_native.time_rust_solves(s._s, BLOCK))

py, rs = statistics.median(python_times), statistics.median(rust_times)
print(f"{model.upper()} nominal gait, N = 30, {len(python_times)} solves each")
print(f"  Python call  median {py * 1e3:.3f} ms")
print(f"  Rust call    median {rs * 1e3:.3f} ms   (solve_seconds median {statistics.median(solve_seconds) * 1e3:.3f} ms)")
print(f"  overhead     {100 * (py - rs) / rs:+.2f} %  ({(py - rs) * 1e6:+.1f} us per call)")
