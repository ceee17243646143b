"""
A sweep of rotation numbers
===========================

One trailer with a = 0, below the critical energy: the trailer turns round relative to the car
periodically, and the car's heading advances by a fixed angle per period of the shape. Their ratio, the
rotation number, decides whether the path closes (rational) or fills an annulus (spec §8). Here it is
computed over a grid of energies and yaw rates as one ensemble (heyoka's batch integrators with event
detection), and checked against the theory's quadrature.
"""

# %%
# A grid of initial states
# ------------------------
# For each yaw rate ``omega_0`` the energies run from just above the least one that yaw rate allows,
# ``(J0 + M a^2) omega_0^2 / 2``, to just below E_c [3.39]. :func:`ntrailer.state.from_energy_and_yaw_rate`
# turns each (E, omega_0) into a state with the trailer in line.
import matplotlib.pyplot as plt
import numpy as np

from ntrailer import Vehicle
from ntrailer.analysis.one_trailer import critical_energy, one_trailer_analysis
from ntrailer.ensemble import ensemble
from ntrailer.state import from_energy_and_yaw_rate

v = Vehicle(n=1, M=1.0, J0=0.5, a=0.0, m=1.0, J=0.2, ell=1.0)  # examples/sweeps/one_trailer_rotation.toml
omegas = np.linspace(0.6, 1.4, 9)
fractions = np.linspace(0.05, 0.95, 12)  # of the way from the least energy of the yaw rate to E_c
states, ratio, rate = [], [], []
for w in omegas:
    Ec, Emin = critical_energy(v, w), 0.5 * v.I0 * w**2
    for f in fractions:
        E = Emin + f * (Ec - Emin)
        states.append(from_energy_and_yaw_rate(v, E, w, [0.0]).vector())
        ratio.append(E / Ec)
        rate.append(w)
print(f"{len(states)} initial states")

# %%
# One ensemble
# ------------
# :func:`ntrailer.ensemble.ensemble` integrates them all together and measures each one's rotation number
# from the shape's periods (events where the trailer passes straight behind the car).
runs = ensemble(v, np.array(states), 400.0, observables=["rotation_number"])
rho = runs.rotation_number.values

# %%
# Against the theory
# ------------------
# Along one yaw rate, the theory's rotation number (a quadrature over one period of the shape,
# :func:`ntrailer.analysis.one_trailer.one_trailer_analysis`) against the ensemble's measurement.
row = 4  # omega_0 = 1
theory = [one_trailer_analysis(v, ratio[row * len(fractions) + j] * critical_energy(v, omegas[row]),
                               omegas[row]).rotation_number for j in range(len(fractions))]
measured = rho[row * len(fractions): (row + 1) * len(fractions)]
print(f"largest difference at omega_0 = {omegas[row]:g}: {np.max(np.abs(measured - theory)):.1e}")
fig, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
ax.plot(ratio[: len(fractions)], theory, "-", color="0.4", label="theory (quadrature)")
ax.plot(ratio[: len(fractions)], measured, "o", color="C1", label="ensemble (events)")
ax.set_xlabel("E / E_c")
ax.set_ylabel("rotation number")
ax.legend()
ax.set_title(f"ω0 = {omegas[row]:g}")

# %%
# The map
# -------
# The whole grid: the rotation number depends on the energy's share of the way to E_c and only a little on
# the yaw rate. The same map is what ``ntrailer sweep examples/sweeps/one_trailer_rotation.toml`` writes to
# Zarr, computed on Dask workers.
fig, ax = plt.subplots(figsize=(6.5, 4.5), layout="constrained")
m = ax.scatter(ratio, rate, c=rho, s=70, marker="s", cmap="viridis")
fig.colorbar(m, label="rotation number")
ax.set_xlabel("E / E_c")
ax.set_ylabel("ω0 (rad / time unit)")
ax.set_title(f"{len(states)} trajectories, one ensemble")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 2
