"""Plan a maneuver by flat outputs, find the forces that make it, and replay them (spec §12).

This package's public API; what each module owns: ``paths`` (the last axle's path), ``maneuvers`` (built-in
paths), ``timing`` (time laws), ``flat`` (the flat chain and inverse dynamics), ``planner`` (``plan``),
``samples`` (a plan's columns and their interpolant), ``feedback`` (LQR tracking) and ``playback``
(``replay``). A new planning method is one module here, re-exported below.

``plan(vehicle, path, ...)`` takes a path for the last axle's midpoint (:mod:`ntrailer.plan.paths`)
and a time law (:mod:`ntrailer.plan.timing`) and returns the whole motion of an on-axle convoy —
every body's pose, ``alpha``, ``u``, ``omega`` — with the traction ``F(t)`` and torque ``tau(t)`` on
B0 that make it (inverse dynamics, :mod:`ntrailer.plan.flat`), as a Trajectory with the variables of
:func:`ntrailer.simulate` plus ``arc_length(time)``. ``replay(plan)`` integrates those inputs forward
with the simulate engines and reports how far the last axle strays from the path.

Examples
--------
>>> from ntrailer import Vehicle
>>> from ntrailer.plan import plan, lane_change
>>> v = Vehicle(mass=[2.0, 1.0], inertia=[0.6, 0.2], com=[0.4, 0.0], drawbar=[1.0], hitch_offset=[0.0])
>>> p = plan(v, lane_change(3.0, 30.0), duration=40.0, dt=0.5)
>>> float(p.axle_x[-1, -1]), round(float(p.axle_y[-1, -1]), 12), float(p.u[0]), float(p.u[-1])
(30.0, 3.0, 0.0, 0.0)
"""

from __future__ import annotations

from .maneuvers import MANEUVERS, lane_change, maneuver, reverse_into_bay, u_turn
from .paths import Curve, Path, Tangent, Waypoints
from .planner import Motion, PlanSummary, motion, motion_of, plan, summarize
from .playback import replay
from .samples import Interpolant
from .timing import TimeLaw

__all__ = ["plan", "replay", "motion", "motion_of", "Motion", "PlanSummary", "summarize", "Path", "Curve", "Tangent",
           "Waypoints", "Interpolant", "lane_change", "u_turn", "reverse_into_bay", "maneuver", "MANEUVERS", "TimeLaw"]
