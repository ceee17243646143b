"""
Planning a maneuver and replaying it
====================================

Planning by flat outputs (spec §12): the last axle's path fixes the whole motion of an on-axle
convoy, and inverse dynamics gives the traction and torque that make it. A forward lane change replays
to ~1e-10; backing into a bay keeps any offset without feedback and is brought onto its plan by scheduled
LQR gains.
"""

# %%
# A lane change
# -------------
# :func:`ntrailer.plan.plan` takes a vehicle and a path for its last axle (here a 3 wide, 30 long lane
# change) and returns a Trajectory with the inputs that make the motion.
import matplotlib.pyplot as plt

from ntrailer import Inputs, Vehicle
from ntrailer.plan import lane_change, plan, replay, reverse_into_bay

v = Vehicle(mass=[2.0, 1.0, 0.8, 1.2], inertia=[0.6, 0.2, 0.3, 0.25], com=[0.4, 0.0, 0.1, -0.1],
            drawbar=[1.0, 1.3, 0.9], hitch_offset=[0.0, 0.0, 0.0])
lane = plan(v, lane_change(3.0, 30.0), duration=60.0, inputs=Inputs(axle_drag=0.03))

fig, ax = plt.subplots(figsize=(9, 3.2), layout="constrained")
for k in range(v.n + 1):
    ax.plot(lane.axle_x[:, k], lane.axle_y[:, k], label="car B0" if k == 0 else f"trailer B{k}")
ax.axhline(0.0, color="0.7", lw=0.8, ls=":")
ax.axhline(3.0, color="0.7", lw=0.8, ls=":")
ax.set_xlabel("x (length)")
ax.set_ylabel("y (length)")
ax.legend(ncol=4, fontsize=8)
ax.set_title("The planned lane change: the last axle follows the given path")

# %%
# The inputs that make it
# -----------------------
# Inverse dynamics on the exact field: the car's traction (overcoming the axles' drag) and its yaw torque.
fig, axes = plt.subplots(2, 1, figsize=(9, 4), layout="constrained", sharex=True)
axes[0].plot(lane.time, lane.force)
axes[0].set_ylabel("traction F (force)")
axes[1].plot(lane.time, lane.torque, color="C1")
axes[1].set_ylabel("yaw torque tau (torque)")
axes[1].set_xlabel("time")

# %%
# Replayed by the simulator
# -------------------------
# Those inputs, handed to :func:`ntrailer.simulate`, reproduce the plan: forward motion is stable.
r = replay(lane)
print(f"lane change: replay strays {r.attrs['max_deviation']:.1e} from the path")

# %%
# Reversing into a bay, with and without feedback
# -----------------------------------------------
# Backing up has nothing that pulls a convoy back onto its path: started 0.05 to the side, the open-loop
# replay ends as far off as it began, while the plan's scheduled LQR gains bring the convoy onto the plan.
bay = plan(v, reverse_into_bay(6.0), speed=1.0)
free = replay(bay, offset=0.05)
held = replay(bay, offset=0.05, feedback="lqr")
print(f"reversing from 0.05 to the side: open loop {free.attrs['final_deviation']:.3f} at the end, "
      f"with feedback {held.attrs['final_deviation']:.1e}")
fig, ax = plt.subplots(figsize=(9, 3.2), layout="constrained")
ax.semilogy(free.time, free.deviation, label="open loop")
ax.semilogy(held.time, held.deviation, label="with LQR feedback")
ax.set_xlabel("time")
ax.set_ylabel("distance from the plan (length)")
ax.legend()

# %%
# Run on its own, the script shows its figures (or saves them, where there is no display).
from ntrailer.plot import show  # noqa: E402

show()

# sphinx_gallery_thumbnail_number = 1
