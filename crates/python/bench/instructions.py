"""Instruction-count form of the overhead benchmark (load-independent).

    valgrind --tool=callgrind --callgrind-out-file=/dev/null python crates/python/bench/instructions.py MODE K [aaslip|aslip]

MODE `python` makes K solves through `GaitSolver.solve()`, MODE `rust` the same K solves timed
in Rust (`_native.time_rust_solves`), after one warm-up solve either way. The per-call overhead
is ((I_python(2K) - I_python(K)) - (I_rust(2K) - I_rust(K))) / K, over the per-solve count
(I_rust(2K) - I_rust(K)) / K: start-up and warm-up cancel out.
"""

import sys

import aaslip
from aaslip import _native

mode, k = sys.argv[1], int(sys.argv[2])
model = sys.argv[3] if len(sys.argv) > 3 else "aaslip"
s = aaslip.GaitSolver(model=model, knots=30)
s.solve()
if mode == "python":
    for _ in range(k):
        s.solve()
else:
    _native.time_rust_solves(s._s, k)
