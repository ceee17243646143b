"""
Energy tori and the torus field
===============================

A coasting convoy keeps its energy, and every energy level E > 0 is an (n+1)-torus with angles
(beta, alpha) [3.25]. On it the motion is a field of its own [3.26]-[3.27]. For one trailer with the
car's centre of mass ahead of its axle (a > 0, the source's Fig. 3.2) that field has four equilibria,
and every trajectory ends at one of them: the forward, unfolded convoy.
"""

# %%
# A state and its place on the torus
# -----------------------------------
# One trailer, ``a = 0.5``, starting at speed ``u = 1`` and yaw rate ``omega = 1.2`` with the trailer at
# ``alpha_1 = 0.8`` rad. :func:`ntrailer.state.to_torus` gives its energy [3.17] and its torus angles:
# ``u = sqrt(2E/R(alpha)) cos beta`` and ``omega = sqrt(2E/(J0 + M a^2)) sin beta``.
import matplotlib.pyplot as plt
import numpy as np

from ntrailer import State, simulate
from ntrailer.plot.thesis import fig_3_2a, fig_3_2b
from ntrailer.state import to_torus
from ntrailer.vehicle import one_trailer

v = one_trailer(a=0.5)
start = State(u=1.0, omega=1.2, alpha=[0.8])
point = to_torus(v, start)
print(f"E = {point.energy:.6f}, beta = {point.beta:.6f} rad, alpha_1 = {point.alpha[0]:.6f} rad")

# %%
# The energy stays on its level
# -----------------------------
# Nothing pushes or brakes the convoy, and the knife edges do no work, so the energy is a constant of the
# motion; the default engine (heyoka's Taylor integrator at machine precision) keeps it to rounding.
traj = simulate(v, start, 40.0, dt=0.02)
E = traj.energy.values
fig, ax = plt.subplots(figsize=(7, 3), layout="constrained")
ax.plot(traj.time, (E - E[0]) / E[0], lw=1)
ax.set_xlabel("t (time units)")
ax.set_ylabel("(E(t) − E(0)) / E(0)")
ax.set_title("the energy of a coasting convoy is conserved (to rounding)")

# %%
# The field on the torus and the run drawn on it
# ----------------------------------------------
# :func:`ntrailer.plot.thesis.fig_3_2a` draws the torus field of this energy with its four equilibria
# (their eigenvalues in closed form, spec §6). The run, mapped onto the torus sample by sample, spirals
# into the stable node: the convoy ends driving straight ahead, its trailer in line.
fig, portrait = fig_3_2a(v, energy=point.energy)
for e in portrait.equilibria:
    print(f"equilibrium at alpha_1 = {e.alpha:+.4f}, beta = {e.beta:+.4f}: {e.kind}")
angles = np.array([(p.alpha[0], p.beta) for p in (to_torus(v, State.from_vector(y)) for y in
                                                   np.column_stack([traj.u, traj.omega, traj.alpha[:, 0],
                                                                    traj.x, traj.y, traj.theta]))])
wrapped = (angles + np.pi / 2) % (2 * np.pi) - np.pi / 2  # into the drawing's window [-pi/2, 3pi/2)
jump = np.flatnonzero(np.any(np.abs(np.diff(wrapped, axis=0)) > np.pi, axis=1)) + 1
for piece in np.split(wrapped, jump):  # no line across the torus' seams
    fig.axes[0].plot(piece[:, 0], piece[:, 1], color="C1", lw=1.6)
fig.axes[0].plot(*wrapped[0], "o", color="C1", ms=7, mec="k")

# %%
# In the plane
# ------------
# The same run seen from above (:func:`ntrailer.plot.thesis.fig_3_2b`): the car's path curves, then
# straightens, as the yaw rate decays to zero.
fig, limit = fig_3_2b(v)
print(f"at t = 40: omega = {limit.final_omega:.3e}, alpha_1 = {limit.final_alpha:.3e}")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 2
