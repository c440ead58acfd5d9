#!/usr/bin/env python3
"""The peer benchmark: our gait NLP solved by our solver, by IPOPT and by FATROP (both through
CasADi), all from the same initial point, in one run, reported as a Markdown table.

    python3 bench/peers/run.py            # the full benchmark (9 gaits, both models, N = 30 and 300)
    python3 bench/peers/run.py --quick    # one gait, N = 30, one repetition (what .ci/peers runs)

The script creates its own virtual environment (target/peers-venv) with CasADi from PyPI on the
first run, builds the `aaslip` binary (cargo, release) and exits 1 when any solve fails or any
peer's CoT differs from ours by more than 1e-6 relative (the table is written anyway).

The NLP is written here anew from the formulation (../shared/FORMULATION.md, the README's
*Conventions*) and the program of crates/gait: the same variables in the same order, the same
constraint rows and bounds, the same objective scale. Our initial point comes from
`aaslip solve --guess-out`, which also records the layout this script checks.
"""

import argparse
import json
import math
import multiprocessing
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VENV = ROOT / "target" / "peers-venv"
CASADI = "casadi==3.8.2"
BINARY = ROOT / "target" / "release" / "aaslip"
COT_RTOL = 1e-6
MAX_ITER = 3000
# FATROP's iteration limit: where it fails it creeps on for ever (see the README), and at
# N = 300 each of its iterations costs about 0.2 s.
FATROP_MAX_ITER = 1000
# A CasADi solve taking longer than this many seconds is stopped (and flagged).
WALL_LIMIT = 120.0
# A solve taking longer than this many seconds is not repeated (its time is dominated by its
# iterations, and the benchmark has to end).
LONG_SOLVE = 2.0

# The 9 gaits of the criterion `range` benches (crates/gait/benches/common/mod.rs):
# apex height, apex velocity, alpha, damping.
RANGE_GAITS = [
    (0.6, 1.0, 0.5, 0.4),
    (0.8, 0.6, 0.0, 0.1),
    (0.9, 1.6, 1.0, 0.8),
    (0.95, 1.0, 0.0, 0.4),
    (0.97, 1.2, 0.5, 0.8),
    (1.0, 1.0, 0.5, 0.4),
    (1.05, 0.8, 1.0, 0.1),
    (1.1, 1.2, 0.0, 0.4),
    (1.2, 1.0, 0.5, 0.4),
]
# The gait of --quick: one of the range, where every solver converges quickly for both models
# (at the nominal gait FATROP needs about 2 700 of its 3 000 AASLIP iterations: a fragile check).
QUICK = (1.1, 1.2, 0.0, 0.4)

# One thread everywhere (BLAS, OpenMP, MUMPS, faer).
THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "RAYON_NUM_THREADS": "1",
}


def in_venv():
    return Path(sys.prefix).resolve() == VENV.resolve()


def ensure_venv():
    """Re-runs the running script (this one, or precision.py) inside the virtual environment,
    creating it first if need be."""
    if in_venv():
        return
    py = VENV / "bin" / "python"
    stamp = VENV / ".casadi-installed"
    if not stamp.exists() or stamp.read_text().strip() != CASADI:
        print(f"peers: creating {VENV} with {CASADI} from PyPI", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--upgrade", "pip"], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "--quiet", CASADI], check=True)
        stamp.write_text(CASADI + "\n")
    env = dict(os.environ, **THREAD_ENV)
    os.execve(str(py), [str(py), str(Path(sys.argv[0]).resolve())] + sys.argv[1:], env)


def build_binary():
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "aaslip"], cwd=ROOT, check=True
    )


def gait_flags(model, gait, knots):
    h, v, alpha, c = gait
    return [
        "--model", model, "--apex-height", repr(h), "--apex-velocity", repr(v),
        "--alpha", repr(alpha), "--damping", repr(c), "--knots", str(knots),
    ]


def run_ours(args):
    """One process of `aaslip solve ... --json`; returns the parsed JSON and the exit code."""
    p = subprocess.run(
        [str(BINARY), "solve", "--json"] + args,
        capture_output=True, text=True, env=dict(os.environ, **THREAD_ENV),
    )
    if p.returncode not in (0, 1):
        raise RuntimeError(f"aaslip solve {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")
    return json.loads(p.stdout), p.returncode


# ---------------------------------------------------------------------------------------------
# The NLP, written anew.

def point_functions(ca, spec, z):
    """The functions of one collocation point of variables `z` (the program's per-point layout)."""
    p, t = spec["params"], spec["targets"]
    m, g, k, c = p["mass"], p["gravity"], p["stiffness"], p["damping"]
    lf, r_leg, r_ankle = p["foot_length"], p["r_leg"], p["r_ankle"]
    alpha, h = t["alpha"], t["apex_height"]
    ankle = spec["model"] == "aaslip"
    x, y, vx, vy, r0, r0d, u = (z[i] for i in range(7))
    tau = z[7] if ankle else 0
    s_leg = z[8 if ankle else 7]
    s_ankle = z[9] if ankle else 0
    r = ca.sqrt(x * x + y * y)
    rdot = (x * vx + y * vy) / r
    force = k * (r0 - r) + c * (r0d - rdot)
    # m ẍ = F x/r + Fa y/r, m ÿ = F y/r − Fa x/r − m g, Fa = −τ/r.
    ax = (force * x / r - tau * y / (r * r)) / m
    ay = (force * y / r + tau * x / (r * r)) / m - g
    omega = (vx * y - x * vy) / (r * r)
    leg_term = (1 - alpha) * force * r0d + alpha * r_leg * force * force
    ankle_term = (1 - alpha) * (-tau * omega) + alpha * r_ankle * tau * tau
    reach = 0.5 * lf * force * y / r
    return {
        "f": [vx, vy, ax, ay, r0d, u],
        "r": r,
        "force": force,
        "tau": tau,
        "cop_lo": reach + tau,
        "cop_hi": reach - tau,
        "gap_leg": s_leg - leg_term,
        "gap_ankle": s_ankle - ankle_term,
        "rho": s_leg + s_ankle,
        "apex": vy * vy - 2 * g * (h - y),
        "unload": r0 - r,
    }


def point_rows(row, f, is_last, ankle, l0, mg):
    """One collocation point's path rows, in the program's order: leg length, leg force
    (zero at liftoff), the ankle's centre-of-pressure pair (zero torque at liftoff), the gaps of
    the slacks. `row(expr, lo, hi)` appends one."""
    inf = math.inf
    row(f["r"], 0.5 * l0, l0)
    row(f["force"], 0.0, 0.0 if is_last else 5.0 * mg)
    if ankle:
        if is_last:
            row(f["tau"], 0.0, 0.0)
        else:
            row(f["cop_lo"], 0.0, inf)
            row(f["cop_hi"], 0.0, inf)
    row(f["gap_leg"], 0.0, inf)
    if ankle:
        row(f["gap_ankle"], 0.0, inf)


def check_point(point):
    spec = point["spec"]
    tr = spec["transcription"]
    if tr["method"] != "trapezoid" or tr["objective"] != "slack":
        raise SystemExit("peers: only the default transcription (trapezoid, slack) is written here")
    ankle = spec["model"] == "aaslip"
    names = ["x", "y", "vx", "vy", "r0", "r0_dot", "u"] + (["tau"] if ankle else []) + ["s_leg"] + (
        ["s_ankle"] if ankle else [])
    lay = point["layout"]
    if lay["per_point"] != names or lay["globals"] != ["T", "E", "d"] or lay["points"] != tr["knots"]:
        raise SystemExit(f"peers: unexpected layout {lay}")
    if point["objective_scale"] != tr["knots"] - 1:
        raise SystemExit("peers: unexpected objective scale")
    return len(names)


def bounds_of(spec, nvp, n_points):
    """Variable bounds of the program, in its layout."""
    p = spec["params"]
    inf = math.inf
    n = n_points * nvp + 3
    lo, hi = [-inf] * n, [inf] * n
    ankle = spec["model"] == "aaslip"
    slacks = [8, 9] if ankle else [7]
    for pt in range(n_points):
        lo[pt * nvp + 6], hi[pt * nvp + 6] = -p["gravity"], p["gravity"]
        for s in slacks:
            lo[pt * nvp + s] = 0.0
    last = (n_points - 1) * nvp
    hi[0] = 0.0          # x at touchdown: the foot ahead of the body
    hi[3] = 0.0          # ẏ at touchdown ≤ 0
    lo[last] = 0.0       # x at liftoff
    lo[last + 3] = 0.0   # ẏ at liftoff ≥ 0
    unit = math.sqrt(p["leg_length"] / p["gravity"])
    it = n_points * nvp
    lo[it], hi[it] = 0.05 * unit, 10.0 * unit
    lo[it + 2] = 1e-3 * p["leg_length"]
    return lo, hi


def full_nlp(ca, point):
    """Our NLP exactly: variables, rows (in our order), bounds, objective."""
    spec = point["spec"]
    nvp = check_point(point)
    n_points = point["layout"]["points"]
    p, t = spec["params"], spec["targets"]
    ankle = spec["model"] == "aaslip"
    n = n_points * nvp + 3
    w = ca.SX.sym("w", n)
    z = [w[pt * nvp:(pt + 1) * nvp] for pt in range(n_points)]
    T, E, d = w[n - 3], w[n - 2], w[n - 1]
    fn = [point_functions(ca, spec, zp) for zp in z]
    l0, mg, g, v = p["leg_length"], p["mass"] * p["gravity"], p["gravity"], t["apex_velocity"]
    rows, lo, hi = [], [], []

    def row(expr, a, b):
        rows.append(expr)
        lo.append(a)
        hi.append(b)

    last = n_points - 1
    for pt, f in enumerate(fn):
        point_rows(row, f, pt == last, ankle, l0, mg)
    intervals = n_points - 1
    for k in range(intervals):
        for i in range(6):
            row(z[k + 1][i] - z[k][i] - 0.5 * T / intervals * (fn[k]["f"][i] + fn[k + 1]["f"][i]), 0.0, 0.0)
    row(z[0][2], v, v)
    row(fn[0]["apex"], 0.0, 0.0)
    row(fn[0]["unload"], 0.0, 0.0)
    row(z[last][2], v, v)
    row(fn[last]["apex"], 0.0, 0.0)
    weights = [(0.5 if pt in (0, last) else 1.0) / intervals for pt in range(n_points)]
    row(E - T * sum(wt * f["rho"] for wt, f in zip(weights, fn)), 0.0, 0.0)
    row(d + v / g * z[0][3] - z[last][0] + z[0][0] - v / g * z[last][3], 0.0, 0.0)
    objective = E / (d * (mg / point["objective_scale"]))
    lbx, ubx = bounds_of(spec, nvp, n_points)
    nlp = {"x": w, "f": objective, "g": ca.vertcat(*rows)}
    cot = lambda x: float(x[n - 2]) / (mg * float(x[n - 1]))
    return nlp, {"lbx": lbx, "ubx": ubx, "lbg": lo, "ubg": hi, "x0": point["x"]}, cot


def stagewise_nlp(ca, point):
    """The same problem, reformulated exactly stage by stage for FATROP.

    Stage k (knots 0..N−1) has the state S_k = (z_k, T_k, A_k, Q_k): knot k's variables z_k, the
    stance time, the energy accumulated up to knot k and the distance offset
    Q = −v ẏ_td/g − x_td; the control of stage k < N−1 carries the next knot's variables,
    W_k = z_{k+1}. The dynamics are the identity map S_{k+1} = (W_k, T_k, A_k + trapezoid
    share of knot k's and k+1's cost, Q_k) (FATROP's gap-closing constraints), the trapezoidal
    defect is a stage equality of (z_k, W_k, T_k), and the energy and distance rows become
    E = A_{N−1} and d = Q + x_lo + v ẏ_lo/g at the last stage, with A_0 = 0 and Q_0's definition at
    the first. The optimum is ours; the program is not (2 N − 1 copies of the knot variables,
    no global variables), so its iterations differ from IPOPT's on the original.
    """
    spec = point["spec"]
    nvp = check_point(point)
    n_points = point["layout"]["points"]
    p, t = spec["params"], spec["targets"]
    ankle = spec["model"] == "aaslip"
    inf = math.inf
    l0, mg, g, v = p["leg_length"], p["mass"] * p["gravity"], p["gravity"], t["apex_velocity"]
    x0 = point["x"]
    zb_lo, zb_hi = bounds_of(spec, nvp, n_points)
    it = n_points * nvp
    intervals = n_points - 1
    last = n_points - 1

    variables, lbx, ubx, start = [], [], [], []
    rows, lbg, ubg, eq = [], [], [], []

    def row(expr, a, b):
        rows.append(expr)
        lbg.append(a)
        ubg.append(b)
        eq.append(a == b)

    def var(name, size, lo, hi, init):
        s = ca.SX.sym(name, size)
        variables.append(s)
        lbx.extend(lo)
        ubx.extend(hi)
        start.extend(init)
        return s

    def knot(k):
        return x0[k * nvp:(k + 1) * nvp]

    def rho0(k):
        # ρ of the initial point at knot k (the slack objective: the slacks' sum).
        zk = knot(k)
        return zk[8] + zk[9] if ankle else zk[7]

    T0 = x0[it]
    q0 = -v * x0[3] / g - x0[0]
    acc = 0.0
    S, W = [], []
    for k in range(n_points):
        zlo = zb_lo[k * nvp:(k + 1) * nvp]
        zhi = zb_hi[k * nvp:(k + 1) * nvp]
        tlo, thi = ([zb_lo[it]], [zb_hi[it]]) if k == 0 else ([-inf], [inf])
        s = var(f"S{k}", nvp + 3, zlo + tlo + [-inf, -inf], zhi + thi + [inf, inf], knot(k) + [T0, acc, q0])
        S.append(s)
        if k < last:
            W.append(var(f"W{k}", nvp, [-inf] * nvp, [inf] * nvp, knot(k + 1)))
            acc += T0 / intervals * 0.5 * (rho0(k) + rho0(k + 1))
    for k in range(n_points):
        s = S[k]
        zk, Tk, Ak, Qk = s[:nvp], s[nvp], s[nvp + 1], s[nvp + 2]
        fk = point_functions(ca, spec, zk)
        if k < last:
            # The gap-closing constraint first, as FATROP's structure detection wants it.
            wk = W[k]
            fw = point_functions(ca, spec, wk)
            share = Tk / intervals * 0.5 * (fk["rho"] + fw["rho"])
            nxt = ca.vertcat(wk, Tk, Ak + share, Qk)
            for i in range(nvp + 3):
                row(S[k + 1][i] - nxt[i], 0.0, 0.0)
        if k == 0:
            row(Ak, 0.0, 0.0)
            row(Qk + v * zk[3] / g + zk[0], 0.0, 0.0)
            row(zk[2], v, v)
            row(fk["apex"], 0.0, 0.0)
            row(fk["unload"], 0.0, 0.0)
        point_rows(row, fk, k == last, ankle, l0, mg)
        if k < last:
            wk = W[k]
            fw = point_functions(ca, spec, wk)
            for i in range(6):
                row(wk[i] - zk[i] - 0.5 * Tk / intervals * (fk["f"][i] + fw["f"][i]), 0.0, 0.0)
        else:
            row(zk[2], v, v)
            row(fk["apex"], 0.0, 0.0)
            dist = Qk + zk[0] + v * zk[3] / g
            row(dist, 1e-3 * l0, inf)
    s = S[last]
    dist = s[nvp + 2] + s[0] + v * s[3] / g
    objective = s[nvp + 1] / (dist * (mg / point["objective_scale"]))
    w = ca.vertcat(*variables)
    nlp = {"x": w, "f": objective, "g": ca.vertcat(*rows)}
    offset = len(start) - (nvp + 3)

    def cot(x):
        e = float(x[offset + nvp + 1])
        dd = float(x[offset + nvp + 2]) + float(x[offset]) + v * float(x[offset + 3]) / g
        return e / (mg * dd)

    return nlp, {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "x0": start}, cot, eq


# ---------------------------------------------------------------------------------------------
# Solving.

IPOPT_NAMES = [
    "tol", "constr_viol_tol", "dual_inf_tol", "compl_inf_tol", "max_iter", "mu_init", "mu_min",
    "acceptable_tol", "acceptable_iter", "acceptable_constr_viol_tol", "acceptable_dual_inf_tol",
    "acceptable_compl_inf_tol", "barrier_tol_factor", "mu_linear_decrease_factor",
    "mu_superlinear_decrease_power", "bound_relax_factor", "nlp_scaling_max_gradient",
    "bound_push", "bound_frac", "constr_mult_init_max",
]


def ipopt_options(ours, tuned):
    """IPOPT's settings: its defaults with our termination tolerances (`tuned` False), or every
    setting of ours that IPOPT has (`tuned` True)."""
    opts = {"print_level": 0, "sb": "yes", "max_iter": MAX_ITER, "tol": ours["tol"],
            "constr_viol_tol": ours["constr_viol_tol"]}
    if tuned:
        for name in IPOPT_NAMES:
            opts[name] = ours[name]
        opts["mu_strategy"] = str(ours["mu_strategy"]).lower()
    return opts


# FATROP's return flags as CasADi 3.8.2 reports them (stats()["fatrop"]["return_flag"]): 0 converged,
# 1 the iteration limit, 2 stopped at its acceptable level (after `acceptable_iter` iterations
# there; its dual infeasibility on this problem stalls near 6e-9 > 1e-9, as its log shows).
FATROP_FLAGS = {0: "optimal", 1: "iteration_limit", 2: "acceptable"}


def solve_casadi(solver, data, cot, reps):
    times, result = [], None
    for _ in range(reps):
        if times and times[0] > LONG_SOLVE:
            break
        clock = time.perf_counter()
        res = solver(x0=data["x0"], lbx=data["lbx"], ubx=data["ubx"], lbg=data["lbg"], ubg=data["ubg"])
        elapsed = time.perf_counter() - clock
        st = solver.stats()
        times.append(st.get("t_wall_total", elapsed))
        result = (res, st)
    res, st = result
    if "fatrop" in st:
        status = FATROP_FLAGS.get(st["fatrop"].get("return_flag"), f"flag {st['fatrop'].get('return_flag')}")
        ok = status in ("optimal", "acceptable")
    else:
        status = st.get("return_status", "?")
        ok = status == "Solve_Succeeded"
    return {
        "status": status,
        "ok": ok,
        "iterations": int(st.get("iter_count", -1)),
        "ms": 1e3 * statistics.median(times),
        "cot": cot(res["x"].full().ravel()),
    }


def solve_limited(solver, data, cot, reps, wall_limit):
    """`solve_casadi` in a forked child that is killed after `wall_limit` seconds (neither
    CasADi nor FATROP has a time limit of its own), so that one stalled solve cannot hold up
    the run. A solve stopped so is reported as such, with the limit as its time."""
    if not wall_limit:
        return solve_casadi(solver, data, cot, reps)
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)

    def child():
        try:
            send.send(("ok", solve_casadi(solver, data, cot, reps)))
        except BaseException as err:  # reported by the parent
            send.send(("error", repr(err)))

    proc = ctx.Process(target=child)
    proc.start()
    send.close()
    kind, value = ("timeout", None)
    try:
        if receive.poll(wall_limit):
            kind, value = receive.recv()
    except EOFError:
        kind, value = ("error", f"the solving process ended with code {proc.exitcode}")
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        receive.close()
    if kind == "ok":
        return value
    if kind == "error":
        raise RuntimeError(value)
    return {"status": f"wall limit {wall_limit:g} s", "ok": False, "timeout": True,
            "iterations": -1, "ms": 1e3 * wall_limit, "cot": math.nan}


def jit_options():
    """CasADi's JIT through its `shell` compiler: the generated C built by the system's C
    compiler (gcc from Debian), loaded as a shared library."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise SystemExit("peers: --fatrop-jit needs a C compiler (apt-get install gcc)")
    return {"jit": True, "compiler": "shell",
            "jit_options": {"compiler": cc, "flags": ["-O1"], "verbose": False}}


def solve_one(ca, model, gait, knots, reps, tmp, solvers, args):
    flags = gait_flags(model, gait, knots)
    guess = Path(tmp) / f"guess-{model}-{knots}-{'-'.join(map(str, gait))}.json"
    _, _ = run_ours(flags + ["--guess-out", str(guess)])
    point = json.loads(guess.read_text())
    out = {}
    times, rec = [], None
    for _ in range(reps):
        rec, code = run_ours(flags + ["--initial-point", str(guess)])
        times.append(rec["solve_seconds"])
    ours_opts = rec["settings"]["solver"]
    out["ours"] = {
        "status": rec["status"],
        "ok": rec["status"] == "optimal",
        "iterations": rec["iterations"],
        "ms": 1e3 * statistics.median(times),
        "cot": rec["cot"],
    }
    nlp, data, cot = full_nlp(ca, point)
    for name, tuned in (("ipopt", False), ("ipopt-ours", True), ("ipopt-lam0", True)):
        if name not in solvers:
            continue
        ipopt = ipopt_options(ours_opts, tuned)
        if name == "ipopt-lam0":
            # Equality multipliers start at 0, as ours do when the sparse LDLᵀ refuses the
            # least-squares system (the diagnosis of the README's Peer benchmark).
            ipopt["constr_mult_init_max"] = 0.0
        opts = {"print_time": False, "record_time": True, "expand": True, "ipopt": ipopt}
        solver = ca.nlpsol("s", "ipopt", nlp, opts)
        out[name] = solve_limited(solver, data, cot, reps, args.wall_limit)
    if "fatrop" in solvers:
        snlp, sdata, scot, eq = stagewise_nlp(ca, point)
        opts = {
            "print_time": False, "record_time": True, "expand": True, "structure_detection": "auto",
            "equality": eq,
            "fatrop": {"print_level": 0, "tol": ours_opts["tol"], "max_iter": args.fatrop_max_iter},
        }
        if args.fatrop_jit:
            opts.update(jit_options())
        solver = ca.nlpsol("s", "fatrop", snlp, opts)
        out["fatrop"] = solve_limited(solver, sdata, scot, reps, args.wall_limit)
    for name, r in out.items():
        # Signed: the peer's CoT minus ours, relative to ours.
        r["rel"] = (r["cot"] - out["ours"]["cot"]) / abs(out["ours"]["cot"]) if name != "ours" else 0.0
        r["flag"] = (not r["ok"]) or not (abs(r["rel"]) <= COT_RTOL)
        r["ms_per_iter"] = r["ms"] / r["iterations"] if r["iterations"] > 0 else math.nan
    return out


# ---------------------------------------------------------------------------------------------
# Report.

LABELS = {"ours": "ours", "ipopt": "IPOPT (defaults)", "ipopt-ours": "IPOPT (our settings)",
          "ipopt-lam0": "IPOPT (our settings, λ0 = 0)", "fatrop": "FATROP (stage-wise)"}


def fmt_rel(rel):
    return "0" if rel == 0 else f"{rel:+.1e}"


def cell(r, peer):
    """iterations / ms per solve / ms per iteration, and for a peer its CoT relative to ours."""
    if r.get("timeout"):
        return f"> {r['ms'] / 1e3:g} s **FLAGGED: {r['status']}**"
    s = f"{r['iterations']} / {r['ms']:.2f} / {r['ms_per_iter']:.3f}"
    if peer:
        s += " / " + (fmt_rel(r["rel"]) if math.isfinite(r["rel"]) else "–")
    if r["ok"] and r["status"] == "acceptable":
        s += " (acc.)"
    if r["flag"]:
        why = r["status"] if not r["ok"] else f"CoT off {fmt_rel(r['rel'])}"
        s += f" **FLAGGED: {why}**"
    return s


def medians(rows, s):
    """Medians of iterations, ms per solve and ms per iteration of solver `s` over the gaits.
    A solve stopped at the wall limit counts as slower than every other in the ms per solve
    (its time is at least the limit) and is left out of the other two (they are unknown)."""
    done = [out[s] for _, out in rows if not out[s].get("timeout")]
    ms = sorted(out[s]["ms"] if not out[s].get("timeout") else math.inf for _, out in rows)
    it = statistics.median(r["iterations"] for r in done) if done else math.nan
    mpi = statistics.median(r["ms_per_iter"] for r in done) if done else math.nan
    return it, statistics.median(ms), mpi, len(done)


def machine():
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    return cpu, os.cpu_count(), rustc


def load_average():
    return os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3


def report(results, solvers, reps, started, load_start, args, finished=None):
    """The run's tables in the README's form (section *Against the peers*)."""
    import casadi as ca
    cpu, cores, rustc = machine()
    load_end = load_average()
    end = finished or time.time()
    fmt_load = lambda la: " / ".join(f"{x:.1f}" for x in la)
    state = (f"in {(end - started) / 60:.1f} min" if finished else
             f"interrupted or in progress after {(end - started) / 60:.1f} min")
    lines = [
        f"`python3 bench/peers/run.py{''.join(' ' + a for a in sys.argv[1:])}`, "
        f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime(started))}–{time.strftime('%H:%M UTC', time.gmtime(end))} "
        f"({state}): {cpu}, {cores} cores; load average (1 / 5 / 15 min) {fmt_load(load_start)} "
        f"at the start, {fmt_load(load_end)} at the end; {rustc}; CasADi {ca.__version__} "
        f"(IPOPT with MUMPS; FATROP {'with' if args.fatrop_jit else 'without'} JIT), one thread. "
        f"Time per solve: the median of {reps} (N = 30) / {max(1, reps // 3)} (N = 300) solves, one "
        f"where the first took over {LONG_SOLVE:g} s (ours: `solve_seconds` of a fresh process; "
        f"CasADi: `t_wall_total`). Iteration limit {MAX_ITER} (FATROP {args.fatrop_max_iter}); "
        + (f"a CasADi solve is stopped after {args.wall_limit:g} s. " if args.wall_limit else "")
        + "Every solver starts from our initial point (`aaslip solve --guess-out`), ours by "
        "`--initial-point` (a direct solve); tolerance 1e-9. Each cell: iterations / ms per solve "
        "/ ms per iteration / the peer's CoT relative to ours (signed). **FLAGGED**: not converged, "
        f"or CoT more than {COT_RTOL:g} relative from ours; (acc.): FATROP stopped at its "
        "acceptable level (flagged only when its CoT is off).",
        "",
    ]
    for (knots, model), rows in results.items():
        lines.append(f"**{model.upper()}, N = {knots}** (iterations / ms per solve / ms per "
                     "iteration / CoT relative to ours)")
        lines.append("")
        lines.append("| h, v, α, c | CoT (ours) | " + " | ".join(LABELS[s] for s in solvers) + " |")
        lines.append("|" + "---|" * (2 + len(solvers)))
        for gait, out in rows:
            lines.append(
                f"| {', '.join(str(x) for x in gait)} | {out['ours']['cot']:.9g} | "
                + " | ".join(cell(out[s], s != "ours") for s in solvers) + " |"
            )
        med = {s: medians(rows, s) for s in solvers}

        def med_cell(s):
            it, ms, mpi, n = med[s]
            num = lambda x, f: format(x, f) if math.isfinite(x) else "–"
            text = f"{num(it, 'g')} / {num(ms, '.2f')} / {num(mpi, '.3f')}"
            return f"**{text}**" + (f" ({n} of {len(rows)} finished)" if n < len(rows) else "")

        lines.append("| **median** | | " + " | ".join(med_cell(s) for s in solvers) + " |")

        def ratio(s, i):
            x = med[s][i] / med["ours"][i]
            return f"{x:.1f}×" if math.isfinite(x) else "–"

        lines.append("| **ratio to ours, per solve** | | " + " | ".join(ratio(s, 1) for s in solvers) + " |")
        lines.append("| **ratio to ours, per iteration** | | " + " | ".join(ratio(s, 2) for s in solvers) + " |")

        def worst(s):
            rels = [abs(out[s]["rel"]) for _, out in rows if out[s]["ok"]]
            return f"{max(rels):.1e}" if rels else "–"

        lines.append("| **largest \\|CoT − ours\\| / ours (converged)** | | – | "
                     + " | ".join(worst(s) for s in solvers if s != "ours") + " |")
        lines.append("")
    return "\n".join(lines) + "\n"


def write_atomic(path, text):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="one gait (h 1.1, v 1.2, alpha 0, c 0.4), N = 30, one repetition")
    ap.add_argument("--reps", type=int, default=None, help="solves per timing at N = 30 (default 5; N = 300 a third)")
    ap.add_argument("--knots", type=int, nargs="*", default=None, help="meshes (default 30 300)")
    ap.add_argument("--models", nargs="*", default=["aslip", "aaslip"])
    ap.add_argument("--solvers", nargs="*", default=["ours", "ipopt", "ipopt-ours", "fatrop"],
                    choices=list(LABELS), help="ipopt-lam0 (not run by default): IPOPT with our "
                    "settings and the equality multipliers started at 0")
    ap.add_argument("--fatrop-max-iter", type=int, default=FATROP_MAX_ITER,
                    help=f"FATROP's iteration limit (default {FATROP_MAX_ITER}; where it fails it "
                    "creeps, see the README)")
    ap.add_argument("--wall-limit", type=float, default=WALL_LIMIT,
                    help=f"seconds after which a CasADi solve (its repetitions together) is stopped "
                    f"and flagged (default {WALL_LIMIT:g}; 0: none)")
    ap.add_argument("--fatrop-jit", action="store_true",
                    help="compile FATROP's functions with CasADi's JIT (needs gcc)")
    ap.add_argument("--out", default=str(ROOT / "target" / "peers" / "peers.md"), help="the Markdown table")
    args = ap.parse_args()
    ensure_venv()
    import casadi as ca

    build_binary()
    # The run's clock and load start after the build (which may wait for cargo's lock).
    started = time.time()
    load_start = load_average()
    gaits = [QUICK] if args.quick else RANGE_GAITS
    knots_list = args.knots or ([30] if args.quick else [30, 300])
    reps = args.reps or (1 if args.quick else 5)
    solvers = ["ours"] + [s for s in args.solvers if s != "ours"]
    results = {}
    flagged = 0
    with tempfile.TemporaryDirectory() as tmp:
        for knots in knots_list:
            for model in args.models:
                rows = []
                for gait in gaits:
                    r = reps if knots <= 100 else max(1, reps // 3)
                    out = solve_one(ca, model, gait, knots, r, tmp, solvers, args)
                    rows.append((gait, out))
                    summary = ", ".join(
                        f"{s} {out[s]['iterations']} it {out[s]['ms']:.1f} ms{' FLAGGED' if out[s]['flag'] else ''}"
                        for s in solvers
                    )
                    print(f"peers: {model} N={knots} {gait}: {summary}", file=sys.stderr, flush=True)
                    flagged += sum(out[s]["flag"] for s in solvers)
                results[(knots, model)] = rows
                # The table so far, so that a long run interrupted keeps what it measured.
                write_atomic(args.out, report(results, solvers, reps, started, load_start, args))
    finished = time.time()
    text = report(results, solvers, reps, started, load_start, args, finished)
    write_atomic(args.out, text)
    sys.stdout.write(text)
    print(f"peers: the run took {(finished - started) / 60:.1f} min; the table is in {args.out}",
          file=sys.stderr)
    if flagged:
        print(f"peers: {flagged} solve(s) flagged (not converged, or CoT off by more than {COT_RTOL:g})",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
