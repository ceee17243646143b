"""
Planning a maneuver and replaying it
====================================

Planning by flat outputs (spec §12): the last axle's path fixes the whole motion of an on-axle
convoy, and inverse dynamics gives the traction and torque. A forward lane change replays to ~1e-12;
backing into a bay drifts without feedback and is held on its plan by scheduled LQR gains.
"""

from ntrailer import Inputs, Vehicle
from ntrailer.plan import lane_change, plan, replay, reverse_into_bay
from ntrailer.plot.plan import plot_plan

v = Vehicle(mass=[2.0, 1.0, 0.8, 1.2], inertia=[0.6, 0.2, 0.3, 0.25], com=[0.4, 0.0, 0.1, -0.1],
            drawbar=[1.0, 1.3, 0.9], hitch_offset=[0.0, 0.0, 0.0])
lane = plan(v, lane_change(3.0, 30.0), duration=60.0, inputs=Inputs(axle_drag=0.03))
r = replay(lane)
print(f"lane change: replay strays {r.attrs['max_deviation']:.1e} from the path")
fig = plot_plan(lane, r)

bay = plan(v, reverse_into_bay(6.0), speed=1.0)
free = replay(bay, offset=0.05)
held = replay(bay, offset=0.05, feedback="lqr")
print(f"reversing from 0.05 to the side: open loop {free.attrs['final_deviation']:.3f} at the end, "
      f"with feedback {held.attrs['final_deviation']:.1e}")
fig = plot_plan(bay, held)
