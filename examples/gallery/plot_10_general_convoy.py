"""
A general convoy with forces
============================

A truck with a dolly and two different trailers (``examples/truck.toml``): every body its own mass,
inertia and centre of mass, off-axle hitches of both signs, a traction/steering schedule and drag
on every axle (spec §11). The energy balance E - E(0) = work holds to the integrator's precision.
"""

from pathlib import Path

from ntrailer.plot import plot_trajectory
from ntrailer.scenario import build_scenario, load_scenario
from ntrailer.simulation import simulate, summary

here = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
s = build_scenario(load_scenario(here.parent / "truck.toml"))
traj = simulate(s.vehicle, s.state, s.t_final, dt=s.dt, inputs=s.inputs)
print(f"max |E - E(0) - work| / max E = {summary(traj).max_rel_energy_balance_error:.1e}")
fig = plot_trajectory(traj)
