"""Runs of the kinematic model (spec §15).

:func:`~ntrailer.kinematic_simulation.simulate_kinematic` is the kinematic counterpart of :func:`ntrailer.simulate`,
giving the same Trajectory layout without the dynamic variables (no energy, no forces): poses, axles, headings, the
shape, every axle's speed and yaw rate, and B0's speed ``u`` and steering ``steer``."""

from __future__ import annotations

import time as clock
from typing import Any

import numpy as np

from .applied import signal
from .engines.kinematic_engine import integrate_kinematic
from .errors import field_error
from .kinematic import yaw_rate
from .mechanics import steered_speeds
from .parsing import moderate
from .schema import trajectory
from .state import State
from .vehicle import Vehicle

__all__ = ["simulate_kinematic"]


def _knots(s) -> tuple[float, ...]:
    return tuple(float(t) for t in getattr(s, "times", ()))


def simulate_kinematic(vehicle: Vehicle, start: State, t_final: float, *, speed: Any = None, front_speed: Any = None,
                       steer: Any = None, yaw: Any = None, dt: float | None = None, tol: float = 1e-10):
    """Drive the kinematic model (spec §15) from ``start`` for ``t_final`` with B0's speed and steering prescribed.

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy; its masses are not used.
    start : State
        B0's pose and the shape (its speeds are not used).
    t_final : float
        > 0.
    speed, front_speed : signal
        B0's rear-axle speed ``u`` (the kinematic car's ``v``), or its front wheels' speed ``s`` (spec §13, a
        steered tractor: ``u = s cos(delta)``): a number, a :class:`~ntrailer.Sine`, a
        :class:`~ntrailer.Schedule` or a callable ``(t, z)``. Exactly one.
    steer : signal
        A steered tractor's steering angle (rad; within its lock).
    yaw : signal
        A torque-steered B0's yaw rate, instead.
    dt : float, optional
        Sample spacing (default ``t_final / 1000``).
    tol : float
        DOP853's ``rtol = atol`` (default 1e-10).

    Returns
    -------
    xarray.Dataset
        A Trajectory with ``attrs["model"] = "kinematic"``: ``u``, ``omega``, ``alpha``, ``x``, ``y``, ``theta``,
        ``heading``, ``axle_x``, ``axle_y``, ``axle_speed``, ``yaw_rate`` (and ``steer``, ``front_speed`` for a
        steered tractor).

    Raises
    ------
    NTrailerError
        Both or neither speed, a steering input of the wrong kind for the tractor, a steering angle beyond the lock,
        a bad ``t_final`` or ``dt``.

    Examples
    --------
    >>> from ntrailer import presets
    >>> car = presets.preset("car-caravan")
    >>> run = simulate_kinematic(car, State(s=0.0, steer=0.0, alpha=[0.0]), 5.0, speed=2.0, steer=0.0)
    >>> float(run.axle_x[-1, 0]), run.attrs["model"]        # 10 m straight ahead
    (10.0, 'kinematic')
    """
    T = moderate("t_final", t_final)
    if not T > 0:
        raise field_error("t_final", t_final, "> 0")
    step = T / 1000 if dt is None else moderate("dt", dt)
    if not 0 < step <= T:
        raise field_error("dt", dt, f"in (0, t_final = {T:g}]")
    if (speed is None) == (front_speed is None):
        raise field_error("speed", "both" if speed is not None else "neither",
                          "one of speed (B0's rear axle) and front_speed (its front wheels)")
    if vehicle.steered:
        if yaw is not None or steer is None:
            raise field_error("steer", steer, "a steering angle signal for a steered tractor (not yaw)")
        second = signal("steer", steer)
    else:
        if steer is not None or yaw is None or front_speed is not None:
            raise field_error("yaw", yaw, "a yaw-rate signal (and speed) for a torque-steered B0")
        second = signal("yaw", yaw)
    if vehicle.steered and second.kind != "function":  # the lock, at every sample and knot (functions: at samples)
        probe = np.concatenate([np.arange(0.0, T, step), [T], [t for t in _knots(second) if t <= T]])
        worst = float(np.max(np.abs(np.broadcast_to(second(probe), probe.shape))))
        if worst > vehicle.steer_max:
            raise field_error("steer", worst, f"within the lock steer_max = {vehicle.steer_max:g} rad")
    if front_speed is not None:
        front = signal("front_speed", front_speed)

        def u_of(t, z):
            return float(steered_speeds(float(front(t, z)), float(second(t, z)), vehicle.wheelbase)[0])
        knots = _knots(front) + _knots(second)
    else:
        rear = signal("speed", speed)

        def u_of(t, z):
            return float(rear(t, z))
        knots = _knots(rear) + _knots(second)
    times = np.concatenate([np.arange(0.0, T - 0.5 * step, step), [T]])
    n = vehicle.n
    alpha = list(start.alpha)
    if len(alpha) != n:
        raise field_error("start.alpha", alpha, f"{n} shape angle(s)")
    z0 = np.array([start.x, start.y, start.theta, *alpha], dtype=float)
    began = clock.perf_counter()
    Z, evaluations = integrate_kinematic(vehicle, z0, times, u_of, lambda t, z: float(second(t, z)), tol=tol,
                                         knots=knots)
    wall = clock.perf_counter() - began
    u = np.array([u_of(t, z) for t, z in zip(times, Z)])
    d = np.array([float(second(t, z)) for t, z in zip(times, Z)])
    if vehicle.steered:  # the dynamic layout (s, delta, alpha, x, y, theta): s = u / cos(delta)
        first = np.column_stack([u / np.cos(d), d])
    else:
        first = np.column_stack([u, yaw_rate(vehicle, u, d)])
    states = np.column_stack([first, Z[:, 3:], Z[:, :3]])
    ds = trajectory(vehicle, times, states, {"model": "kinematic", "engine": "scipy DOP853 (kinematic model)",
                                             "tol": tol, "steps": evaluations, "wall_s": wall})
    return ds.drop_vars(["energy", "steer_rate"], errors="ignore")
