"""
Backing a truck into a dock: plan, follow, watch
================================================

The tractor-semitrailer preset reverses its trailer into a loading dock. :func:`ntrailer.plan.pipeline.plan_scene`
finds the time-optimal maneuver on the exact inertial model among the dock's walls, within the steering lock and
rate and the jack-knife limit (spec §14), safe at every instant, not only at its nodes. Then the plan is followed
as a truck would follow it: from 0.3 m off, its sensors noisy, by the path-coordinate LQR
(:func:`ntrailer.plan.following.follow`). Last, the plan as an animation.
"""

# %%
# The optimal plan among the walls
# --------------------------------
import matplotlib.pyplot as plt

from ntrailer.plan.closed_loop import Sensors
from ntrailer.plan.following import follow
from ntrailer.plan.pipeline import plan_scene
from ntrailer.plan.scenes import scene
from ntrailer.plot import show
from ntrailer.plot.plan import plot_scene
from ntrailer.presets import preset

truck = preset("tractor-semitrailer")
plan = plan_scene(truck, scene("loading-dock", truck))
print(f"the plan takes {float(plan.time[-1]):.2f} s; it is feasible: {bool(int(plan.attrs['feasible']))}")
fig = plot_scene(plan)

# %%
# Followed from an offset, with noisy sensors
# -------------------------------------------
# The pose read with 5 cm and 0.01 rad of noise, the trailer's angle with 0.005 rad; the LQR steers the tractor
# back towards the plan's path. Thirteen seconds of reversing take out only part of the offset: the numbers above
# the figure say how much.
run = follow(plan, offset=0.3, sensors=Sensors(position=0.05, heading=0.01, articulation=0.005), seed=1)
print(f"followed: the trailer's axle strays at most {run.attrs['max_path_deviation']:.3f} m and ends "
      f"{run.attrs['final_position_error']:.3f} m from the goal")
fig, ax = plt.subplots(figsize=(9, 3), layout="constrained")
ax.plot(run.time, run.path_deviation)
ax.set_xlabel("time (s)")
ax.set_ylabel("the trailer's axle\nfrom the path (m)")

# %%
# The plan as an animation
# ------------------------
# Without a file, ``ntrailer.plot.animate.animate`` returns a matplotlib animation, which a notebook (and this
# page) shows as a player; ``plan.ntrailer.animate("dock.mp4")`` writes it to a file.
from ntrailer.plot.animate import animate  # noqa: E402

anim = animate(plan, follow=False, frames=40, size=(640, 360))

show()
