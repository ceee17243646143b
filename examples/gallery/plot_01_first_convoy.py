"""
A first convoy
==============

The source's vehicle with three trailers, started with a zig-zag of shape angles, coasting for 40
time units. The default engine (heyoka's Taylor method) keeps the energy [3.17] to machine precision.
"""

from ntrailer import State, convoy, simulate, summary
from ntrailer.plot import plot_trajectory

vehicle = convoy(3)
traj = simulate(vehicle, State(u=1.0, omega=0.6, alpha=[0.3, -0.2, 0.3]), 40.0)
info = summary(traj)
print(f"{info.steps} Taylor steps; max relative energy error {info.max_rel_energy_error:.1e}")
fig = plot_trajectory(traj)
