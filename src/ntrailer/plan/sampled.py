"""A feedback law run as a digital controller: evaluated at each sample, its inputs held until the next.

A controller that reads the state on every call of the right-hand side makes the closed loop only piecewise
smooth (its reference, gains and clipping have kinks wherever it crosses one of the plan's samples, and a
path follower's progress along the path is state of its own), and an adaptive integrator crawls through every
kink: a 29 s bay replayed this way took 16,600 steps. A real controller samples: here the law is evaluated once
per sample ``t_k`` on the integrated state there, and its traction and second input are held constant (zero-order
hold) until ``t_{k+1}``. Between samples the field is smooth with constant inputs (spec §11, §13), so each
interval is integrated by the engine that :func:`ntrailer.engines.choose` picks for constant inputs, to its
tolerance.
"""

from __future__ import annotations

import time as _time
from typing import Callable

import numpy as np

from ..applied import Function, Inputs, Schedule
from ..engines import choose
from ..model import model
from ..engines.base import PROGRESS_INTERVAL
from ..schema import trajectory
from ..simulation import check_steer_limit
from ..state import State
from ..vehicle import Vehicle

__all__ = ["sampled_run"]


def sampled_run(vehicle: Vehicle, start: State, law: Callable[[float, np.ndarray], np.ndarray], times: np.ndarray,
                *, feedforward: Callable[[float], np.ndarray] | None = None, passive: dict | None = None,
                engine="auto", tol: float | None = None, progress=None,
                name: str = "feedback", lateral_forces: bool = False):
    """Integrate ``vehicle`` from ``start`` over ``times`` under ``law`` sampled at every time, held between.

    Parameters
    ----------
    vehicle : Vehicle
    start : State
        The state at ``times[0]``.
    law : callable
        ``law(t, y) -> (force, second)`` with ``y`` the integrated state ``(n + 5,)`` (spec §11; a steered
        tractor's, spec §13): traction and torque, or traction and steering rate.
    times : numpy.ndarray
        Increasing sample times: the controller's clock and the trajectory's samples.
    feedforward : callable, optional
        ``feedforward(t) -> (force, second)``, the part of ``law`` that depends on time alone (a plan's own inputs).
        Given, only the correction ``law - feedforward`` is held; the feedforward goes on linearly between its
        values at the samples (a first-order hold), so that a controller on its plan applies the plan's inputs to
        second order in the period rather than first.
    passive : dict, optional
        ``axle_drag`` and ``axle_force`` (as :class:`~ntrailer.Inputs` takes them).
    engine, tol
        As for :func:`ntrailer.simulate` (each interval's inputs are constants: every engine takes them).
    progress : callable, optional
        Called with the time reached, at most every ``PROGRESS_INTERVAL`` seconds and at the end.
    name : str
        The law's name in the trajectory's record of its inputs.
    lateral_forces : bool
        Also every axle's side force at the samples (as :func:`ntrailer.simulate`), from the held inputs.

    Returns
    -------
    xarray.Dataset
        The Trajectory, its ``force`` and ``torque`` (or ``steer_rate``) the held values; ``attrs["engine"]`` names
        the engine and ``attrs["sampled"]`` the controller's period.

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> sled = Vehicle(mass=[2.0], inertia=[1.0])
    >>> run = sampled_run(sled, State(u=0.0, omega=0.0), lambda t, y: (1.0, 0.0), np.linspace(0.0, 2.0, 5))
    >>> round(float(run.u[-1]), 12)                     # u = F t / M: a constant force held throughout
    1.0
    """
    times = np.asarray(times, dtype=float)
    second = model(vehicle).inputs[1]
    extra = {k: v for k, v in (passive or {}).items() if v is not None}
    held = np.zeros((len(times), 2))
    wall = shown = _time.perf_counter()

    def piece(h: float, first: np.ndarray, last: np.ndarray) -> Inputs:  # one interval's inputs: lines in time
        return Inputs(force=Schedule((0.0, h), (float(first[0]), float(last[0]))),
                      **{second: Schedule((0.0, h), (float(first[1]), float(last[1])))}, **extra).for_vehicle(vehicle.n)

    eng, tol_ = choose(engine, vehicle.n, tol, vehicle=vehicle, inputs=piece(1.0, np.zeros(2), np.zeros(2)),
                       duration=float(times[-1] - times[0]))
    y = start.vector(vehicle)
    rows, steps, work = [np.concatenate([y, [0.0]])], 0, 0.0
    ff = (lambda _t: np.zeros(2)) if feedforward is None else (lambda t: np.asarray(feedforward(t), float)[:2])
    ahead = ff(float(times[0]))
    for k in range(len(times) - 1):
        h = float(times[k + 1] - times[k])
        now, ahead = ahead, ff(float(times[k + 1]))
        held[k] = np.asarray(law(float(times[k]), y), dtype=float)[:2]
        fix = held[k] - now  # the correction, held; the feedforward from its value now to its next
        res = eng.integrate(vehicle, y, np.array([0.0, h]), tol_, None, inputs=piece(h, now + fix, ahead + fix))
        end = np.array(res.states[-1], dtype=float)
        steps += int(res.steps)
        work += float(end[-1])
        y = end[:-1]
        rows.append(np.concatenate([y, [work]]))
        if progress is not None and (_time.perf_counter() - shown > PROGRESS_INTERVAL or k == len(times) - 2):
            progress(float(times[k + 1]))
            shown = _time.perf_counter()
    held[-1] = held[-2] if len(times) > 1 else held[-1]
    states = np.array(rows)
    if vehicle.steered:  # as simulate does: a steering angle beyond the lock is refused, naming its time
        check_steer_limit(vehicle, None, times, states[:, 1])

    def recorded(j: int) -> Function:
        return Function(lambda t, _y: float(held[min(max(int(np.searchsorted(times, t, side="right")) - 1, 0),
                                                    len(times) - 1), j]), name=f"{name} (sampled, held)")
    inputs = Inputs(force=recorded(0), **{second: recorded(1)}, **extra)
    period = float(times[1] - times[0]) if len(times) > 1 else 0.0
    ds = trajectory(vehicle, times, states, attrs={
        "engine": eng.name, "engine_choice": eng.choice, "engine_mode": res.mode if len(times) > 1 else "",
        "tol": tol_, "steps": steps, "compile_s": 0.0, "wall_s": _time.perf_counter() - wall}, inputs=inputs,
        lateral_forces=lateral_forces)
    ds.attrs["sampled"] = period
    return ds
