#!/usr/bin/env python3
"""Wall time of two builds of the `repeat` example, run alternately (development aid).

This machine's speed drifts by 1.5x from one hour to the next, so two builds (two commits, or
two sets of compiler flags) are compared by turns: round after round, each build's
`WARM=1 REPS=R target/release/examples/repeat [aaslip]` (by default) runs once, in an order
that flips each round, and the ratio of the two within a round is kept. The medians over the
rounds are printed: each build's time per solve and the ratio B / A, then each build's
fastest run (the least disturbed by the rest of the machine).

    python3 bench/alternate.py A/target/release/examples/repeat B/target/release/examples/repeat
    python3 bench/alternate.py A B --rounds 30 --reps 400 --cold

Any environment variable of `repeat` (KNOTS, ...) passes through.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys


def run(binary, model, reps, warm):
    env = dict(os.environ, REPS=str(reps), WARM="1" if warm else "0")
    args = [binary] + (["aaslip"] if model == "aaslip" else [])
    try:
        out = subprocess.run(args, env=env, capture_output=True, text=True, check=False, timeout=600)
    except subprocess.TimeoutExpired:
        sys.exit(f"{binary} {model}: no answer within 600 s")
    m = re.search(r"([0-9.]+) ms per", out.stdout)
    ms = float(m.group(1)) if m else 0.0
    if out.returncode != 0 or ms <= 0.0:
        sys.exit(f"{binary} {model}: no positive time in its output (exit {out.returncode}): {out.stderr.strip()}")
    return ms


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a", help="the first build's repeat binary")
    ap.add_argument("b", help="the second build's repeat binary")
    ap.add_argument("--rounds", type=int, default=20)
    ap.add_argument("--reps", type=int, default=500, help="solves per run")
    ap.add_argument("--cold", action="store_true", help="cold solves of the default gait")
    opts = ap.parse_args()
    for path in (opts.a, opts.b):
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            sys.exit(f"{path}: not an executable")
    if opts.rounds < 1 or opts.reps < 1:
        sys.exit("--rounds and --reps must be positive")
    print(f"{'model':8} {'A ms':>8} {'B ms':>8} {'B / A':>7}  (medians of {opts.rounds} rounds; fastest runs)")
    for model in ("aslip", "aaslip"):
        ta, tb, ratio = [], [], []
        for r in range(opts.rounds):
            order = [(opts.a, ta), (opts.b, tb)]
            for binary, times in order if r % 2 == 0 else reversed(order):
                times.append(run(binary, model, opts.reps, not opts.cold))
            ratio.append(tb[-1] / ta[-1])
        med = statistics.median
        lo, hi = min(ratio), max(ratio)
        print(
            f"{model:8} {med(ta):8.3f} {med(tb):8.3f} {med(ratio):7.3f}  "
            f"(ratios {lo:.3f}-{hi:.3f}; fastest A {min(ta):.3f}, B {min(tb):.3f}, B / A {min(tb) / min(ta):.3f})"
        )


if __name__ == "__main__":
    main()
