"""
A sweep of rotation numbers
===========================

One trailer, a = 0: the rotation number of the shape oscillation over a grid of energies below E_c
and yaw rates, computed as an ensemble (heyoka batch integrators with event detection). The same
observable is what ``ntrailer sweep examples/sweeps/one_trailer_rotation.toml`` writes to Zarr, on
Dask workers.
"""

import matplotlib.pyplot as plt
import numpy as np

from ntrailer import Vehicle
from ntrailer.analysis.one_trailer import critical_energy
from ntrailer.ensemble import ensemble
from ntrailer.state import from_energy_and_yaw_rate

v = Vehicle(n=1, M=1.0, J0=0.5, a=0.0, m=1.0, J=0.2, ell=1.0)  # examples/sweeps/one_trailer_rotation.toml
omegas = np.linspace(0.6, 1.4, 9)
fractions = np.linspace(0.05, 0.95, 12)  # of the way from the least energy of the yaw rate to E_c
states, x, y = [], [], []
for w in omegas:
    Ec, Emin = critical_energy(v, w), 0.5 * v.I0 * w**2
    for f in fractions:
        E = Emin + f * (Ec - Emin)
        states.append(from_energy_and_yaw_rate(v, E, w, [0.0]).vector())
        x.append(E / Ec)
        y.append(w)
ds = ensemble(v, np.array(states), 400.0, observables=["rotation_number"])
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
m = ax.scatter(x, y, c=ds.rotation_number.values, s=60, marker="s")
fig.colorbar(m, label="rotation number")
ax.set_xlabel("E / E_c")
ax.set_ylabel("ω0")
ax.set_title(f"{len(states)} trajectories, one ensemble")
