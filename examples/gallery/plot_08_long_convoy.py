"""
Long convoys
============

A convoy of 200 trailers. The ``auto`` engine hands convoys beyond n = 100 to the jax engine (diffrax,
O(n) per evaluation, GPU-ready); its energy error stays at the tolerance.
"""

import matplotlib.pyplot as plt

from ntrailer import State, convoy, simulate, summary

n = 200
vehicle = convoy(n)
traj = simulate(vehicle, State(u=1.0, omega=0.8, alpha=[0.05] * n), 20.0, dt=0.1)
info = summary(traj)
print(f"engine {info.engine}: {info.steps} steps, max relative energy error {info.max_rel_energy_error:.1e}")
fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
for i in range(0, traj.sizes["time"], 50):
    ax.plot(traj.axle_x[i], traj.axle_y[i], lw=1, label=f"t = {float(traj.time[i]):g}")
ax.set_aspect("equal", adjustable="datalim")
ax.legend(fontsize=8)
ax.set_title(f"n = {n}: every axle midpoint at four instants")
