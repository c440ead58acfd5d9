#!/usr/bin/env python3
"""How precise is each solver's CoT at one gait? Our solver and IPOPT (our settings) at tol 1e-9,
against the optimum IPOPT reaches at 1e-12 from our initial point and from our solution.

    python3 bench/peers/precision.py                       # AASLIP (0.8, 0.6, 0.0, 0.1), N = 300
    python3 bench/peers/precision.py --model aslip --knots 30 --gait 0.8 0.6 0.0 0.1

It tells one local optimum reached to two precisions from two optima: see the README's *Against
the peers*. Same venv as run.py (target/peers-venv).
"""

import argparse
import copy
import json
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import run  # noqa: E402  (the benchmark's NLP, options and venv)

TIGHT = 1e-12


def our_point(ca, point, record):
    """Our solution (the `--out` record) in the program's layout; the slacks at their least,
    max(0, gap), and T, E, d as ours ended."""
    spec = point["spec"]
    nvp = run.check_point(point)
    ankle = spec["model"] == "aaslip"
    x = []
    for kn in record["knots"]:
        z = [kn["x"], kn["y"], kn["vx"], kn["vy"], kn["r0"], kn["r0_dot"], kn["r0_ddot"]]
        z += ([kn["tau"]] if ankle else []) + [0.0] + ([0.0] if ankle else [])
        f = run.point_functions(ca, spec, z)
        z[8 if ankle else 7] = max(0.0, -float(f["gap_leg"]))
        if ankle:
            z[9] = max(0.0, -float(f["gap_ankle"]))
        x += z
    return x + [record["stance_time"], record["energy"], record["distance"]], nvp


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="aaslip", choices=["aslip", "aaslip"])
    ap.add_argument("--gait", type=float, nargs=4, default=[0.8, 0.6, 0.0, 0.1],
                    metavar=("H", "V", "ALPHA", "C"))
    ap.add_argument("--knots", type=int, default=300)
    args = ap.parse_args()
    run.ensure_venv()
    import casadi as ca
    import numpy as np

    run.build_binary()
    flags = run.gait_flags(args.model, tuple(args.gait), args.knots)
    with tempfile.TemporaryDirectory() as tmp:
        guess = Path(tmp) / "guess.json"
        run.run_ours(flags + ["--guess-out", str(guess)])
        point = json.loads(guess.read_text())
        out = Path(tmp) / "ours.json"
        run.run_ours(flags + ["--initial-point", str(guess), "--out", str(out)])
        ours = json.loads(out.read_text())
        x_ours, nvp = our_point(ca, point, ours)
        nlp, data, cot = run.full_nlp(ca, point)
        g_of = ca.Function("g", [nlp["x"]], [nlp["g"]])
        lbg, ubg = np.array(data["lbg"]), np.array(data["ubg"])
        settings = ours["settings"]["solver"]

        def ipopt(x0, tol):
            opts = run.ipopt_options(settings, True)
            if tol < opts["tol"]:
                opts.update(tol=tol, constr_viol_tol=tol, compl_inf_tol=tol,
                            mu_min=min(opts["mu_min"], tol / 10))
            solver = ca.nlpsol("s", "ipopt", nlp, {"expand": True, "print_time": False, "ipopt": opts})
            res = solver(x0=x0, lbx=data["lbx"], ubx=data["ubx"], lbg=data["lbg"], ubg=data["ubg"])
            st = solver.stats()
            return res["x"].full().ravel().tolist(), st["return_status"], st["iter_count"]

        rows = [("ours, tol 1e-9, from our initial point", x_ours, ours["status"], ours["iterations"])]
        x_ip, st, it = ipopt(data["x0"], settings["tol"])
        rows.append(("IPOPT (our settings), tol 1e-9, from our initial point", x_ip, st, it))
        x_tight, st, it = ipopt(data["x0"], TIGHT)
        rows.append((f"IPOPT (our settings), tol {TIGHT:g}, from our initial point", x_tight, st, it))
        x_t2, st, it = ipopt(x_ours, TIGHT)
        rows.append((f"IPOPT (our settings), tol {TIGHT:g}, from our solution", x_t2, st, it))
        started = copy.deepcopy(point)
        started["x"] = x_ip
        ip_file = Path(tmp) / "ipopt-point.json"
        ip_file.write_text(json.dumps(started))
        rec, _ = run.run_ours(flags + ["--initial-point", str(ip_file)])
        rows.append(("ours, tol 1e-9, from IPOPT's 1e-9 point", None, rec["status"], rec["iterations"],
                     rec["cot"]))

    ref = cot(x_tight)
    print(f"{args.model.upper()} {tuple(args.gait)}, N = {args.knots}: CoT relative to IPOPT's "
          f"at tol {TIGHT:g} ({ref:.12g})")
    for row in rows:
        name, x, status, iters = row[:4]
        c = row[4] if x is None else cot(x)
        line = f"  {name}: {status}, {iters} iterations, CoT {c:.12g} ({(c - ref) / ref:+.2e})"
        if x is not None:
            gv = g_of(x).full().ravel()
            viol = np.maximum(0.0, np.maximum(lbg - gv, gv - ubg))
            line += f"; rows violated {int((viol > TIGHT).sum())}, by at most {viol.max():.1e}"
        print(line)
    diff = np.abs(np.array(x_ours) - np.array(x_tight))[: args.knots * nvp].reshape(args.knots, nvp)
    print("  our solution against the tight optimum, largest state differences "
          "(x, y, vx, vy, r0, r0_dot): " + ", ".join(f"{d:.1e}" for d in diff[:, :6].max(axis=0)))
    # Our energy variable against the energy our trajectory implies (the slacks at their least):
    # the slacks' margin above their gaps when the barrier stopped.
    n, ankle = args.knots, args.model == "aaslip"
    rho = [x_ours[k * nvp + 8] + x_ours[k * nvp + 9] if ankle else x_ours[k * nvp + 7] for k in range(n)]
    weights = [(0.5 if k in (0, n - 1) else 1.0) / (n - 1) for k in range(n)]
    energy = x_ours[-3] * sum(w * r for w, r in zip(weights, rho))
    print(f"  our E is {(ours['energy'] - energy) / ours['energy']:+.2e} relative from the energy of "
          "our trajectory with the slacks at their least")
    stats = ours["solver_stats"]
    print(f"  ours ended at mu {stats['final_mu']:g}, complementarity {stats['complementarity']:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
