"""The kinematic model of any convoy (spec §15): the no-slip constraints alone, B0's speed and steering as inputs.

Most planners and controllers in the field use it (the general n-trailer: Altafini 2001; Ljungqvist et al. 2019).
Its state is B0's pose and the shape, ``z = (x, y, theta_0, alpha_1..alpha_n)``; its inputs are B0's rear-axle
speed ``u`` and, for a steered tractor, the steering angle ``delta`` (``omega = u tan(delta) / L``), or B0's yaw
rate ``omega`` for a torque-steered one. The bodies' speeds follow by spec §11's recursion
(:func:`ntrailer.mechanics.body_speeds`: ``(u_i, omega_i) = K_i(alpha_i) (u_(i-1), omega_(i-1))``), the shape by
``alphadot_k = omega_(k-1) - omega_k`` and B0's axle by ``xdot = u cos theta_0``, ``ydot = u sin theta_0``. It is
the same motion as the inertial model's, with the speeds prescribed instead of integrated: no masses, no forces.

A front-wheel speed ``s`` (spec §13) is given as ``u = s cos(delta)`` (:func:`ntrailer.mechanics.steered_speeds`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .bodies import speed_chain
from .mechanics import body_speeds, parameters
from .vehicle import Vehicle

__all__ = ["kinematic_field", "chain_rates", "yaw_rate", "state_size"]


def state_size(n: int) -> int:
    """``n + 3``: B0's pose and the shape.

    Parameters
    ----------
    n : int
        Trailers.

    Returns
    -------
    int

    Examples
    --------
    >>> state_size(2)
    5
    """
    return n + 3


def yaw_rate(vehicle: Vehicle, u: Any, second: Any, xp: Any = np) -> Any:
    """B0's yaw rate from the inputs: ``u tan(delta) / L`` for a steered tractor (``second`` the steering angle, the
    kinematic car), ``second`` itself (the yaw rate) for a torque-steered B0.

    Parameters
    ----------
    vehicle : Vehicle
    u : array_like
        B0's rear-axle speed.
    second : array_like
        The steering angle (rad), or the yaw rate.
    xp : module, optional
        The array namespace.

    Returns
    -------
    array

    Examples
    --------
    >>> from ntrailer import presets
    >>> truck = presets.preset("tractor-semitrailer")
    >>> round(float(yaw_rate(truck, 2.0, np.arctan(3.7 / 10.0))), 12)   # a 10 m circle at 2 m/s
    0.2
    """
    return u * xp.tan(second) / vehicle.wheelbase if vehicle.steered else second + 0.0 * u


def kinematic_field(z: Any, u: Any, second: Any, vehicle: Vehicle, xp: Any = np) -> Any:
    """``dz/dt`` of the kinematic model (spec §15) for states ``z = (x, y, theta_0, alpha_1..alpha_n)``.

    Parameters
    ----------
    z : array_like, shape (..., n + 3)
    u : array_like, shape (...)
        B0's rear-axle speed.
    second : array_like, shape (...)
        The steering angle (steered tractor) or B0's yaw rate.
    vehicle : Vehicle
        Its drawbars, hitch offsets and wheelbase (no masses are used).
    xp : module, optional
        The array namespace (``numpy`` or ``jax.numpy``).

    Returns
    -------
    array, shape (..., n + 3)

    Examples
    --------
    One trailer on the axle (``b = 0``), at right angles to the tractor: it turns at ``u / l`` and does not move
    along its own axis.

    >>> from ntrailer import Vehicle
    >>> v = Vehicle(mass=[1.0, 1.0], inertia=[1.0, 1.0], drawbar=[2.0], hitch_offset=[0.0])
    >>> kinematic_field(np.array([0.0, 0.0, 0.0, np.pi / 2]), 1.0, 0.0, v).round(12).tolist()
    [1.0, 0.0, 0.0, -0.5]
    """
    z = xp.asarray(z)
    n = vehicle.n
    theta, alpha = z[..., 2], z[..., 3 : 3 + n]
    omega = yaw_rate(vehicle, u, second, xp)
    _, w = body_speeds(u, omega, alpha, parameters(vehicle), xp)
    alpha_dot = w[..., :-1] - w[..., 1:]
    pose = xp.stack([u * xp.cos(theta), u * xp.sin(theta), omega + 0.0 * theta], axis=-1)
    return xp.concatenate([pose, alpha_dot], axis=-1)


def chain_rates(u: Any, omega: Any, alpha: Any, theta: Any, vehicle: Vehicle, lib: Any = np) -> list:
    """:func:`kinematic_field` for scalar expressions (CasADi, SymPy or floats; ``lib`` gives ``cos``, ``sin``),
    from B0's rear-axle speed and yaw rate whatever steers it: ``(xdot, ydot, thetadot, alphadot_1..alphadot_n)``
    by spec §11's velocity recursion (:func:`ntrailer.bodies.speed_chain`).

    Parameters
    ----------
    u, omega : scalar
        B0's rear-axle speed and yaw rate.
    alpha : sequence of scalars, length n
        The shape angles.
    theta : scalar
        B0's heading.
    vehicle : Vehicle
        Its drawbars and hitch offsets.
    lib : module, optional
        The namespace of ``cos`` and ``sin``.

    Returns
    -------
    list, length n + 3

    Examples
    --------
    The same rates as the array form:

    >>> import math
    >>> from ntrailer import Vehicle
    >>> v = Vehicle(mass=[1.0, 1.0], inertia=[1.0, 1.0], drawbar=[2.0], hitch_offset=[0.5])
    >>> r = chain_rates(1.0, 0.3, [0.4], 0.2, v, math)
    >>> bool(np.allclose(r, kinematic_field(np.array([0.0, 0.0, 0.2, 0.4]), 1.0, 0.3, v)))
    True
    """
    _, W = speed_chain(u, omega, list(alpha), list(vehicle.drawbar), list(vehicle.hitch_offset), lib)
    return [u * lib.cos(theta), u * lib.sin(theta), omega, *[W[i] - W[i + 1] for i in range(vehicle.n)]]
