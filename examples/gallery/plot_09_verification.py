"""
Verification against first principles
=====================================

The reduced model [3.1] (and the general field of spec §11) is checked against a solver written from
nothing but the geometry: every body's position and heading as coordinates (maximal coordinates), the
knife edges as constraints with Lagrange multipliers (Lagrange–d'Alembert), the kinetic energy summed
body by body. The two share no formula beyond the vehicle's description.
"""

# %%
# Two models of one run
# ---------------------
# A two-trailer convoy started turning and folded. :func:`ntrailer.verify.maximal_coordinates` places
# every body; :func:`ntrailer.verify.maximal.integrate_maximal` integrates the constrained system (DOP853
# at 1e-13), :func:`ntrailer.verify.reduced_from_maximal` reads the reduced state back from it.
import matplotlib.pyplot as plt
import numpy as np

from ntrailer import State, convoy, simulate
from ntrailer.verify import maximal_coordinates, reduced_from_maximal, verify_suite
from ntrailer.verify.maximal import integrate_maximal

v = convoy(2)
start = State(u=1.0, omega=0.4, alpha=[0.3, -0.2])
traj = simulate(v, start, 10.0, dt=0.05)
q0, qd0 = maximal_coordinates(v, start)
Z, _ = integrate_maximal(v, q0, qd0, traj.time.values)
R = reduced_from_maximal(v, Z[:, : 2 * (v.n + 3)])
print(f"reduced model: {traj.attrs['engine']}; first principles: DOP853 on {Z.shape[1]} coordinates")

# %%
# How far apart they are
# ----------------------
# The difference over the run, per variable: at the first-principles integrator's tolerance (1e-13),
# growing slowly as integration errors do.
fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
for j, name in enumerate(["u", "omega", "alpha_1", "alpha_2", "x", "y", "theta"]):
    mine = traj[name.split("_")[0]].values if "_" not in name else traj.alpha[:, int(name[-1]) - 1].values
    ax.semilogy(traj.time, np.maximum(np.abs(R[:, j] - mine), 1e-17), lw=1, label=name)
ax.set_xlabel("t (time units)")
ax.set_ylabel("|reduced − first principles|")
ax.set_title("one run, two models")
fig.legend(loc="outside right upper", fontsize=8)

# %%
# Every n, random vehicles
# ------------------------
# :func:`ntrailer.verify.verify_suite` repeats this for every n up to ``n_max``: three random vehicles of
# the source's form (a > 0, a = 0, a < 0) and one random general convoy with forces, each from a random
# state. Every one agrees within the threshold.
report = verify_suite(n_max=3, t_final=5.0)
print("all within the threshold:", report.ok)
fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
for case, marker in (("a>0", "o"), ("a=0", "s"), ("a<0", "^"), ("general", "x")):
    rows = [r for r in report.rows if r["case"] == case]
    ax.semilogy([r["n"] for r in rows], [max(r["max"], 1e-17) for r in rows], marker, label=case)
ax.axhline(report.threshold, color="0.6", ls="--", label="threshold")
ax.set_xticks(range(0, 4))
ax.set_xlabel("n (trailers)")
ax.set_ylabel("max |reduced − first principles|")
ax.legend(fontsize=8)

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 1
