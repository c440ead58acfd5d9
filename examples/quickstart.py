"""aaslip from Python in one page: a gait, a warm start, the ankle utility and a small sweep.

    pip install ./crates/python        # from a checkout of the repository
    python examples/quickstart.py

Writes quickstart.sqlite (the sweep's store; a second run reuses it) and quickstart.png in the
current folder.
"""

import aaslip

# One gait: the AASLIP's minimum cost of transport for one apex (the CLI's `aaslip solve`).
g = aaslip.solve(model="aaslip", apex_height=0.95, alpha=0.0, knots=30)
print(g)
print(f"status {g.status}, CoT {g.cot:.6f}, energy {g.energy:.6f}, stance time {g.stance_time:.4f}")
print("ankle torque at the knots:", g.knots["tau"].round(4))

# A solver keeps the problem's structure; a warm start from a neighbouring gait is quick.
s = aaslip.GaitSolver(model="aslip", knots=60)
cold = s.solve(apex_height=0.95)
warm = s.solve(apex_height=0.96, warm=cold)
print(f"ASLIP h=0.95 cold: {cold.iterations} iterations; h=0.96 warm: {warm.iterations} iterations")

# The ankle utility: how much the ankle lowers the CoT (the CLI's `aaslip utility`).
u = aaslip.utility(apex_height=0.95, alpha=0.0)
print(u)

# A small sweep over apex height into a store (resumable; Ctrl-C keeps what is done).
df = aaslip.sweep({"apex_height": (0.9, 1.0, 0.025)}, alpha=0.0, db="quickstart.sqlite", jobs=2,
                  progress=False)
print(df[["apex_height", "cot_aslip", "cot_aaslip", "utility_percent", "family_aaslip"]].to_string(index=False))

# A picture of the gait, if matplotlib is installed.
try:
    import matplotlib

    matplotlib.use("Agg")
    g.plot().savefig("quickstart.png", dpi=80)
    print("wrote quickstart.png")
except ImportError:
    print("matplotlib is not installed: no picture")
