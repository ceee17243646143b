"""Drive the convoy live: traction and yaw torque (or, for a steered tractor, the steering rate) set chunk by
chunk, the motion integrated in between.

A :class:`Drive` holds the convoy's current state and time. Each :meth:`Drive.step` integrates one
short chunk with constant traction ``F`` and torque ``tau`` (and the drive's passive forces: axle drag
and axle forces) through :func:`ntrailer.simulate`, returns the chunk's samples and moves on from its
last one. A steered tractor (spec §13) is driven as a car: traction and a steering rate, the wheel turned
at most at ``steer_rate_max`` and stopped at the lock ``steer_max`` (the chunk's rate is cut so that the
angle reaches the lock and no further). The explorer's drive mode is this class behind the page's arrow keys; the same sequence of
inputs gives the same states in Python (the integrators are deterministic).

Examples
--------
>>> from ntrailer import convoy
>>> d = Drive(convoy(2), axle_drag=0.1)
>>> chunk = d.step(force=1.0, torque=0.0)          # 0.1 time units of traction from rest
>>> d.time, chunk.sizes["time"], bool(d.state.u > 0)
(0.1, 6, True)
>>> [round(h["force"], 3) for h in d.history]
[1.0]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .applied import Inputs
from .errors import field_error
from .model import model
from .parsing import integer, real
from .simulation import simulate
from .state import State

__all__ = ["Drive", "hold_steering"]


def hold_steering(vehicle, delta, rate, dt: float):
    """The steering rate a step of ``dt`` can hold: within ``|rate| <= steer_rate_max`` and cut so that the angle
    reaches the lock ``steer_max`` and goes no further (what every :meth:`Drive.step` holds).

    Parameters
    ----------
    vehicle : Vehicle
        A steered tractor.
    delta, rate : float or array
        The steering angle now (rad) and the rate asked for (rad/s).
    dt : float
        The step (s, or the model's time unit).

    Returns
    -------
    float or numpy.ndarray
        The rate held over the step.

    Examples
    --------
    >>> from ntrailer import presets
    >>> truck = presets.preset("tractor-semitrailer")
    >>> round(float(hold_steering(truck, truck.steer_max - 0.01, 1.0, 0.1)), 12)   # 0.01 rad left to the lock
    0.1
    """
    r = np.clip(rate, -vehicle.steer_rate_max, vehicle.steer_rate_max)
    return np.clip(r, (-vehicle.steer_max - delta) / dt, (vehicle.steer_max - delta) / dt)


class Drive:
    """A convoy driven in chunks of ``chunk`` time units, ``frames`` samples each (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    state : State, optional
        Where to start (default: at rest, straight, at the origin facing +x).
    axle_drag, axle_force : optional
        Passive forces on every axle (as in :class:`ntrailer.Inputs`).
    chunk : float
        Simulated time per :meth:`step` (default 0.1).
    frames : int
        Samples per chunk after its first (default 5: 50 per unit of simulated time).
    engine, tol
        As for :func:`ntrailer.simulate`.

    Raises
    ------
    NTrailerError
        When ``chunk`` is not > 0 or ``frames`` is not an integer >= 1.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> d = Drive(convoy(1))
    >>> d.time, d.state.u, d.chunk
    (0.0, 0.0, 0.1)
    """

    def __init__(self, vehicle, state=None, *, axle_drag: Any = None, axle_force: Any = None, chunk: float = 0.1,
                 frames: int = 5, engine: Any = "auto", tol: float | None = None):
        self.vehicle = vehicle
        if state is None:
            state = model(vehicle).state(np.zeros(vehicle.n + 5))  # at rest, straight, at the origin
        self.state = state
        self.state.check(vehicle)
        self.passive = Inputs(axle_drag=axle_drag, axle_force=axle_force).for_vehicle(vehicle.n)
        self.chunk = real("chunk", chunk)
        if not self.chunk > 0:
            raise field_error("chunk", self.chunk, "> 0 (simulated time per step)")
        self.frames = integer("frames", frames, 1, "an integer >= 1 (samples per chunk)")
        self.engine, self.tol = engine, tol
        self.time = 0.0
        #: every chunk driven so far: ``{"t": start, "duration", "force", "torque"}`` (a steered tractor's
        #: ``"steer_rate"`` instead of ``"torque"``)
        self.history: list[dict[str, float]] = []

    def step(self, force: float = 0.0, torque: float = 0.0, duration: float | None = None, *,
             steer_rate: float | None = None):
        """Integrate one chunk with constant ``force`` and ``torque`` (a steered tractor: ``steer_rate``, held to
        the vehicle's rate limit and stopped at its lock); return its Trajectory (times from ``time``), and move
        ``state`` and ``time`` to its end.

        Raises
        ------
        NTrailerError
            A value that is not a finite number; a torque for a steered tractor, a steering rate for a
            torque-steered one.
        """
        F, T = real("force", force), real("torque", torque)
        dt = self.chunk if duration is None else real("duration", duration)
        if not dt > 0:
            raise field_error("duration", dt, "> 0 (simulated time of the chunk)")
        v, passive = self.vehicle, dict(axle_drag=self.passive.axle_drag, axle_force=self.passive.axle_force)
        if v.steered:
            if T != 0:
                raise field_error("torque", T, "0 for a steered tractor (steer it with steer_rate)")
            r = float(hold_steering(v, self.state.steer or 0.0, real("steer_rate", 0.0 if steer_rate is None
                                                                    else steer_rate), dt))  # to the lock, not beyond
            inputs = Inputs(force=F, steer_rate=r, **passive)
        else:
            if steer_rate is not None and real("steer_rate", steer_rate) != 0:
                raise field_error("steer_rate", steer_rate, "0 for a torque-steered B0 (no wheelbase: use torque)")
            inputs = Inputs(force=F, torque=T, **passive)
        traj = simulate(v, self.state, dt, dt=dt / self.frames, engine=self.engine, tol=self.tol, inputs=inputs)
        last = traj.isel(time=-1)
        pose = dict(alpha=[float(a) for a in np.atleast_1d(last.alpha.values)], x=float(last.x), y=float(last.y),
                    theta=float(last.theta))
        if v.steered:
            delta = float(np.clip(last.steer, -v.steer_max, v.steer_max))  # rounding at the lock stays on it
            self.state = State(s=float(last.front_speed), steer=delta, **pose)
            self.history.append({"t": self.time, "duration": dt, "force": F, "steer_rate": r})
        else:
            self.state = State(u=float(last.u), omega=float(last.omega), **pose)
            self.history.append({"t": self.time, "duration": dt, "force": F, "torque": T})
        traj = traj.assign_coords(time=traj.time.values + self.time)
        self.time = self.time + dt
        return traj
