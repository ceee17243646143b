"""
Circles of the a = 0 convoy and the stable branch
=================================================

With the car's centre of mass on its axle (a = 0) the yaw rate is conserved, and the convoy has 2^n
branches of circular motion, one for each choice of sign of every cos alpha_k (spec §7, [3.31]-[3.33]).
Their stability, which the source leaves open, is one of our findings: exactly one branch is
asymptotically stable within its energy level — every trailer moving forward along its own axis.
"""

# %%
# The circles of one speed and yaw rate
# -------------------------------------
# :func:`ntrailer.analysis.circles` lists every branch for B0's speed ``u0`` and yaw rate
# ``omega0``: its shape, the radius of B0's axle circle and what its transverse eigenvalues say.
import matplotlib.pyplot as plt
import numpy as np

from ntrailer import Vehicle, simulate
from ntrailer.analysis.circles import circles
from ntrailer.plot.circles import plot_circle_families
from ntrailer.state import from_energy_and_yaw_rate

v = Vehicle(n=3, M=2.0, J0=0.6, a=0.0, m=1.0, J=0.2, ell=1.0)
res = circles(v, 2.0, 0.5)
for c in res.circles:
    signs = "".join("+" if s > 0 else "−" for s in c.cos_sign)
    print(f"cos signs {signs}  alpha = {np.round(c.alpha, 4)}  radius {c.radius:.4f}  {c.stability}")

# %%
# Every branch, over a range of speeds
# ------------------------------------
# :func:`ntrailer.plot.circles.plot_circle_families` follows each branch as the speed grows, for one, two
# and three trailers: the shape angles above, the largest real part of the transverse eigenvalues below.
# Solid lines are the stable branch; it is the physical one (every ``cos alpha_k > 0``) at every speed.
fig = plot_circle_families(v, omega0=1.0, samples=80)

# %%
# The stable circle attracts
# --------------------------
# Start the convoy on the stable circle's energy level and yaw rate (with ``a = 0`` the yaw rate is
# conserved), its trailers out of place by 0.3 rad each (:func:`ntrailer.state.from_energy_and_yaw_rate`
# finds the speed): the shape settles onto the circle's angles (dashed), and the last axle onto its circle.
stable = next(c for c in res.circles if all(s > 0 for s in c.cos_sign))
start = from_energy_and_yaw_rate(v, stable.energy, 0.5, list(np.asarray(stable.alpha) + 0.3))
traj = simulate(v, start, 60.0, dt=0.05)
print(f"after 60: alpha = {np.round(traj.alpha[-1].values, 6)}, the circle's {np.round(stable.alpha, 6)}")
fig, left = plt.subplots(figsize=(7, 3.5), layout="constrained")
for k in range(v.n):
    left.plot(traj.time, traj.alpha[:, k], color=f"C{k}", label=f"α{k + 1}")
    left.axhline(stable.alpha[k], color=f"C{k}", ls="--", lw=0.8)
left.set_xlabel("t (time units)")
left.set_ylabel("shape angle (rad)")
left.legend()
left.set_title("the shape settles onto the stable circle's angles (dashed)")

# %%
# Seen from above, the last axle spirals onto its circle.
fig, right = plt.subplots(figsize=(5, 5), layout="constrained")
right.plot(traj.axle_x[:, -1], traj.axle_y[:, -1], lw=1, color="C3")
right.set_aspect("equal", adjustable="datalim")
right.set_xlabel("x (length units)")
right.set_ylabel("y (length units)")
right.set_title("the last axle's path")

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 3
