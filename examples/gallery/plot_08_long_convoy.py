"""
Long convoys
============

A convoy of 200 trailers, coasting out of a curl. The field costs O(n) per evaluation (spec
§5's recursions), so long convoys are cheap; the ``auto`` engine hands convoys beyond n = 100 to the jax
engine (diffrax, compiled once, GPU-ready).
"""

# %%
# The run, and the engine that made it
# ------------------------------------
# :func:`ntrailer.convoy` builds n equal trailers; every joint starts at 0.05 rad, so the convoy lies
# curled almost into a circle (200 x 0.05 = 10 rad of turning). The trajectory's attributes say which
# engine ``auto`` chose and why.
import matplotlib.pyplot as plt
import numpy as np

from ntrailer import State, convoy, simulate, summary

n = 200
vehicle = convoy(n)
traj = simulate(vehicle, State(u=1.0, omega=0.8, alpha=[0.05] * n), 20.0, dt=0.1)
info = summary(traj)
print(f"engine {info.engine} ({traj.attrs['engine_choice']}): {info.steps} steps")

# %%
# The convoy from above
# ---------------------
# Every axle midpoint at four instants: the car pulls out of the curl along a straightening path, and
# each trailer follows its own path behind it (knife edges slide no wheel sideways), so the rest of the
# convoy still lies on the circle it started on.
fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
for i in range(0, traj.sizes["time"], 66):
    ax.plot(traj.axle_x[i], traj.axle_y[i], lw=1, label=f"t = {float(traj.time[i]):g}")
    ax.plot(traj.axle_x[i, 0], traj.axle_y[i, 0], "k>", ms=5)
ax.set_aspect("equal", adjustable="datalim")
ax.set_xlabel("x (length units)")
ax.set_ylabel("y (length units)")
ax.legend(fontsize=8)
ax.set_title(f"n = {n}: every axle midpoint at four instants (▶ the car)")

# %%
# The shape along the convoy
# --------------------------
# Each joint's angle at three instants: the front joints straighten as they leave the curl, and the bend
# between the straight front and the curled rest travels back along the convoy.
fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
for i in (0, traj.sizes["time"] // 2, -1):
    ax.plot(np.arange(1, n + 1), traj.alpha[i], lw=1, label=f"t = {float(traj.time[i]):g}")
ax.set_xlabel("joint k")
ax.set_ylabel("α_k (rad)")
ax.legend(fontsize=8)

# %%
# The energy stays put
# --------------------
# Coasting conserves the energy; the relative error is the integrator's tolerance, not the convoy's length.
E = traj.energy.values
fig, ax = plt.subplots(figsize=(7, 3), layout="constrained")
ax.semilogy(traj.time, np.maximum(np.abs(E - E[0]) / E[0], 1e-17), lw=1)
ax.set_xlabel("t (time units)")
ax.set_ylabel("|E(t) − E(0)| / E(0)")
print(f"max relative energy error {info.max_rel_energy_error:.1e}")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 1
