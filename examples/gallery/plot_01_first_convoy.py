"""
A first convoy
==============

The source's vehicle with three trailers, started with a zig-zag of shape angles, coasting for 40
time units: how to build it, run it, check that it keeps its energy, and look at what it did.
"""

# %%
# The vehicle and its start
# -------------------------
# :func:`ntrailer.convoy` builds the source's vehicle (spec §2): a car ``B0`` of mass ``M`` and inertia
# ``J0`` whose centre of mass lies ``a`` ahead of its axle, and ``n`` equal trailers on rods of length
# ``ell``. A :class:`~ntrailer.State` gives ``B0``'s speed ``u`` and yaw rate ``omega`` and the shape
# angles ``alpha`` [2.9] between neighbouring bodies (radians).
import matplotlib.pyplot as plt

from ntrailer import State, convoy, simulate, summary
from ntrailer.plot import plot_trajectory

vehicle = convoy(3)
start = State(u=1.0, omega=0.6, alpha=[0.3, -0.2, 0.3])
print(vehicle.to_dict())

# %%
# Run it
# ------
# :func:`ntrailer.simulate` integrates the reduced equations (spec §4) with heyoka's Taylor method and
# returns an :class:`xarray.Dataset`: the state, every axle's position and the energy against ``time``.
traj = simulate(vehicle, start, 40.0)
info = summary(traj)
print(f"{info.steps} Taylor steps; max relative energy error {info.max_rel_energy_error:.1e}")

# %%
# Where it went
# -------------
# Each body's axle midpoint traces its own curve; the trailers cut the car's corners.
fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
for k in range(vehicle.n + 1):
    ax.plot(traj.axle_x[:, k], traj.axle_y[:, k], label="car B0" if k == 0 else f"trailer B{k}")
ax.set_aspect("equal")
ax.set_xlabel("x (length)")
ax.set_ylabel("y (length)")
ax.legend(loc="upper left")
ax.set_title("The axle midpoints' paths")

# %%
# The shape straightens
# ---------------------
# With ``a > 0`` the straight forward convoy is the stable equilibrium (spec §6): the zig-zag dies out.
fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
for k in range(vehicle.n):
    ax.plot(traj.time, traj.alpha[:, k], label=f"alpha_{k + 1}")
ax.axhline(0.0, color="0.6", lw=0.8)
ax.set_xlabel("time")
ax.set_ylabel("shape angle (rad)")
ax.legend()

# %%
# The energy is kept
# ------------------
# Nothing pushes or brakes the convoy, so its kinetic energy [3.17] is constant; the Taylor integrator
# keeps it to a few units of machine precision over the whole run.
fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
ax.plot(traj.time, traj.energy / traj.energy[0] - 1)
ax.set_xlabel("time")
ax.set_ylabel("E / E(0) - 1")

# %%
# Everything at once
# ------------------
# :func:`ntrailer.plot.plot_trajectory` (or ``traj.ntrailer.plot()``) draws the path with snapshots of
# the bodies and the time series together: the figure ``ntrailer simulate --plot`` writes.
fig = plot_trajectory(traj)

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 1
