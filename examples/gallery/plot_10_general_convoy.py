"""
A general convoy with forces
============================

A truck with a dolly and two different trailers (``examples/truck.toml``): every body its own mass,
inertia and centre of mass, off-axle hitches of both signs, a traction and steering schedule and drag
on every axle (spec §11). Forces do work, so the energy is no longer constant: the energy balance
E - E(0) = work is what holds.
"""

# %%
# The scenario file
# -----------------
# A scenario TOML holds the vehicle per body, the initial state, the run and the inputs; the same file
# runs from the command line (``ntrailer simulate --config examples/truck.toml``).
from pathlib import Path

import matplotlib.pyplot as plt

from ntrailer.scenario import build_scenario, load_scenario
from ntrailer.simulation import simulate, summary

here = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
s = build_scenario(load_scenario(here.parent / "truck.toml"))
print(s.vehicle.to_dict())

# %%
# The run
# -------
traj = simulate(s.vehicle, s.state, s.t_final, dt=s.dt, inputs=s.inputs)
print(f"max |E - E(0) - work| / max E = {summary(traj).max_rel_energy_balance_error:.1e}")

# %%
# The inputs
# ----------
# Traction on the truck and a yaw torque, from the file's schedule (linear between its knots), and drag
# on every axle.
fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
ax.plot(traj.time, traj.force, label="traction F (force)")
ax.plot(traj.time, traj.torque, label="yaw torque tau (torque)")
ax.set_xlabel("time")
ax.legend()

# %%
# Where it went
# -------------
# The paths at their true aspect: the trailers follow inside the truck's turn.
fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
for k in range(s.vehicle.n + 1):
    ax.plot(traj.axle_x[:, k], traj.axle_y[:, k], label="truck B0" if k == 0 else f"B{k}")
ax.set_aspect("equal", adjustable="datalim")
ax.set_xlabel("x (length)")
ax.set_ylabel("y (length)")
ax.legend()

# %%
# The energy balance
# ------------------
# The work the forces did, against the change of kinetic energy: the two curves lie on each other, and
# their difference is at the integrator's precision.
fig, axes = plt.subplots(2, 1, figsize=(8, 4.8), layout="constrained", sharex=True)
axes[0].plot(traj.time, traj.energy - traj.energy[0], label="E - E(0)")
axes[0].plot(traj.time, traj.work, "--", label="work of the forces")
axes[0].set_ylabel("energy")
axes[0].legend()
axes[1].plot(traj.time, (traj.energy - traj.energy[0] - traj.work) / float(abs(traj.energy).max()))
axes[1].set_ylabel("(E - E(0) - work) / max E")
axes[1].set_xlabel("time")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 2
