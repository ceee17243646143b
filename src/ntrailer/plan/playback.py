"""Playing a plan back (replay): its own ``F(t)``, ``tau(t)`` integrated forward with the simulate engines (spec §12).

The integrator asks for the inputs at times of its own choosing, so the plan's inputs (and, for
feedback, its state) reach it as :class:`~ntrailer.plan.samples.Interpolant` s: piecewise Chebyshev interpolants of degree 24
between the motion's breaks (the time law's ramp ends, a spline's knots), from exact evaluations of
the motion at the Chebyshev points, with their measured error. Open loop, forward maneuvers replay
to the integrator's tolerance and reversing ones drift; with ``feedback="lqr"``
(:mod:`ntrailer.plan.feedback`) the replay is held on the plan.

Examples
--------
>>> from ntrailer import Vehicle
>>> from ntrailer.plan import Waypoints, plan, replay
>>> sleigh = Vehicle(mass=[1.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
>>> r = replay(plan(sleigh, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=1.0, dt=0.5))
>>> bool(r.attrs["max_deviation"] < 1e-9), r.attrs["feedback"]
(True, 'none')
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any, Callable

import numpy as np

from ..errors import field_error
from ..parsing import real
from ..applied import Function, Inputs
from ..model import model
from ..simulation import simulate, time_grid
from .feedback import Tracker
from .planner import motion_of
from .samples import Interpolant
from .sampled import sampled_run

__all__ = ["replay"]


class _Memo:
    """The latest value of ``fn(t, y)``: force and torque ask for the same ``(t, y)`` one after the other."""

    def __init__(self, fn: Callable[[float, np.ndarray], np.ndarray]):
        self.fn, self.key, self.value = fn, None, None

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        key = (t, None if y is None else np.asarray(y).tobytes())
        if key != self.key:
            self.key, self.value = key, self.fn(t, y)
        return self.value


def replay(ds, *, path=None, engine: Any = "auto", tol: float | None = None, dt: float | None = None,
           progress=None, feedback: Any = None, offset: float = 0.0):
    """Integrate a plan's own ``F(t)``, ``tau(t)`` forward from its initial state (spec §12).

    Parameters
    ----------
    ds : xarray.Dataset
        A plan made by :func:`ntrailer.plan.plan` (or loaded from its file).
    path : Path, optional
        The path again when the plan's is a Python function (a file cannot hold one).
    engine, tol, dt, progress
        As for :func:`ntrailer.simulate`. Open loop, the plan's inputs are Python functions (``auto`` takes scipy);
        with ``feedback`` the controller is digital: read at each sample (``dt``), its inputs held until the next
        (:func:`ntrailer.plan.sampled.sampled_run`), so any engine integrates between samples.
    feedback : {None, "lqr"} or Tracker
        ``None``: open loop, the plan's inputs only. ``"lqr"``: hold the convoy on the plan with LQR
        gains on the linearised field (:class:`ntrailer.plan.feedback.Tracker`, its defaults), or a
        ``Tracker`` of your own.
    offset : float
        Start the replay this far to the left of the plan's initial position (the whole convoy moved
        sideways, perpendicular to B0's heading; negative: to the right).

    Returns
    -------
    xarray.Dataset
        The simulated Trajectory with ``deviation(time)``, ``|p_n(t) - p_n^plan(t)|`` of the last axle
        midpoint; ``attrs``: ``max_deviation``, ``final_deviation``, ``input_interpolation_error``,
        ``feedback``, ``offset``. Forward motion is stable and replays to the integrator's tolerance;
        reversing is not stable without feedback, and the deviation grows (reported, not corrected).

    Raises
    ------
    NTrailerError
        When ``feedback`` is not None, ``"lqr"`` or a :class:`~ntrailer.plan.feedback.Tracker`.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> sleigh = Vehicle(mass=[1.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> r = replay(plan(sleigh, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=1.0, dt=0.5), offset=0.01)
    >>> round(r.attrs["final_deviation"], 9)       # open loop, a sideways offset stays where it started
    0.01
    """
    mo = motion_of(ds, path)
    offset = real("offset", offset)
    f = Interpolant(mo)
    if feedback is None:
        law, kind = _Memo(lambda t, _y: f(t)), "none"
    else:
        if feedback == "lqr":
            feedback = Tracker(mo, inputs=f)
        elif not isinstance(feedback, Tracker):
            raise field_error("feedback", feedback, "None, 'lqr' or a ntrailer.plan.feedback.Tracker")
        law, kind = _Memo(feedback), "lqr"

    if dt is None:
        dt = json.loads(ds.attrs["plan"]).get("dt")
    s = mo.state(0.0)
    if offset:
        s = dataclasses.replace(s, x=s.x - offset * np.sin(s.theta), y=s.y + offset * np.cos(s.theta))
    passive = {"axle_drag": None if mo.drag is None else tuple(mo.drag),
               "axle_force": None if mo.axle_force is None else tuple(mo.axle_force)}
    if feedback is not None:  # a digital controller: the law read at each sample, held until the next
        times = time_grid(mo.vehicle.n, mo.law.duration, dt)  # simulate's own samples, and its bound on them
        run = sampled_run(mo.vehicle, s, law, times, feedforward=feedback.inputs, passive=passive, engine=engine,
                          tol=tol, progress=progress, name="LQR tracker")
    else:
        def planned_force(t, y):
            return float(law(t, y)[0])

        def planned_torque(t, y):
            return float(law(t, y)[1])

        name = model(mo.vehicle).inputs[1]  # a steered tractor: traction and deltadot
        second = {name: Function(planned_torque, f.breaks, name=name)}
        inputs = Inputs(force=Function(planned_force, f.breaks), **second, **passive)
        run = simulate(mo.vehicle, s, mo.law.duration, dt=dt, engine=engine, tol=tol, inputs=inputs,
                       progress=progress)
    want = mo.at(run.time.values)["points"][:, -1]
    dev = np.hypot(run.axle_x[:, -1].values - want[:, 0], run.axle_y[:, -1].values - want[:, 1])
    run["deviation"] = (("time",), dev, {"long_name": "distance of the last axle midpoint from its planned position"})
    run.attrs.update(max_deviation=float(np.max(dev)), final_deviation=float(dev[-1]),
                     input_interpolation_error=f.error, feedback=kind, offset=offset, plan=ds.attrs["plan"])
    return run
