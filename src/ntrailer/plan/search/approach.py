"""The last axle backed (or pulled) down its goal's line: the search's approach to a goal with trailers (spec §15).

A search over open-loop arcs reaches the neighbourhood of a goal, but with trailers it cannot end on it: its cells
(about a width in space, ten degrees in heading) are coarser than a bay is forgiving, and reversing, the shape runs
away on any fixed arc. So from a node whose last axle stands near the line through its goal, nearly along it, the
search tries this approach: B0 steered by a linear-quadratic feedback of the last axle's offset from the line, its
heading's error and the shape (:func:`line_gain`, the path-following law of Ljungqvist et al., J. Field Robotics
2019, on a straight path), integrated exactly in B0's arc length by :mod:`ntrailer.engines.arc_batch` with B0's
curvature held within its lock (``lock tanh(kappa / lock)``), and kept where it ends at the goal free of every
wall (:func:`ntrailer.plan.search.hybrid_astar.search`)."""

from __future__ import annotations

import numpy as np

from ...bodies import speed_chain
from ...vehicle import Vehicle
from .primitives import body_poses

__all__ = ["line_gain", "line_lane", "line_curvature"]


def line_gain(vehicle: Vehicle, direction: float = -1.0, weight: float | None = None,
              offset_scale: float | None = None) -> np.ndarray:
    """The linear-quadratic gain that keeps the last axle on a straight line, B0 steered by the last axle's offset
    ``e_y``, its heading's error ``e_theta`` and the shape: ``kappa_0 = -(K_y e_y + K_theta sin(e_theta) + K_alpha .
    alpha)``, from the linearisation about the straight convoy on the line in B0's arc length (``d e_y / d sigma =
    u_n sin(e_theta)``, ``d e_theta / d sigma = omega_n``, the shape's rates; spec §11's velocity recursion).

    Parameters
    ----------
    vehicle : Vehicle
    direction : float
        ``-1``: the last axle backs down the line; ``+1``: it is pulled along it.
    weight : float, optional
        The length that weighs B0's curvature against the errors (default: 0.3 times the sum of the drawbars: the
        last axle is brought onto the line within about a convoy's length from half a metre off, within the lock).
    offset_scale : float, optional
        The offset that weighs as one radian (default: a tenth of the sum of the drawbars).

    Returns
    -------
    numpy.ndarray, shape (n + 2,)
        ``(K_y, K_theta, K_alpha_1..K_alpha_n)``.

    Examples
    --------
    B0 alone, reversing onto a line: ``e_y' = -e_theta``, ``e_theta' = -kappa_0``, a double integrator in
    ``(e_y, -e_theta)``, whose gain for unit weights is Riccati's closed form ``(1, sqrt(3))``:

    >>> from ntrailer import Vehicle
    >>> K = line_gain(Vehicle(mass=[1.0], inertia=[1.0]), weight=1.0, offset_scale=1.0)
    >>> [round(float(k), 9) for k in K]
    [1.0, -1.732050808]
    """
    from scipy.linalg import solve_continuous_are

    n = vehicle.n
    total = float(np.sum(vehicle.drawbar)) if n else 1.0
    w = 0.3 * total if weight is None else float(weight)
    ly = 0.1 * total if offset_scale is None else float(offset_scale)

    def f(e, k):
        U, W = speed_chain(direction, direction * k, list(e[2:]), list(vehicle.drawbar), list(vehicle.hitch_offset),
                           np)
        return np.array([U[-1] * np.sin(e[1]), W[-1], *[W[i] - W[i + 1] for i in range(n)]])

    h, e0 = 1e-30, np.zeros(n + 2, complex)
    A = np.column_stack([f(e0 + 1j * h * np.eye(n + 2)[j], 0.0).imag / h for j in range(n + 2)])
    B = (f(e0, 1j * h).imag / h)[:, None]
    Q = np.diag([1.0 / ly**2] + [1.0] * (n + 1))
    P = solve_continuous_are(A, B, Q, np.array([[w * w]]))
    return (B.T @ P / (w * w))[0]


def line_lane(vehicle: Vehicle, goal, direction: float) -> tuple[np.ndarray, np.ndarray]:
    """A lane of :class:`ntrailer.engines.arc_batch.ArcBatch` that takes the last axle down the line through
    ``goal = (x, y, heading)`` (straight convoy, :func:`line_gain`): its shape gain and its line parameters.

    Parameters
    ----------
    vehicle : Vehicle
    goal : (float, float, float)
    direction : float

    Returns
    -------
    gain : numpy.ndarray, shape (n,)
    line : numpy.ndarray, shape (5,)

    Examples
    --------
    >>> from ntrailer import convoy
    >>> g, line = line_lane(convoy(1), (0.0, 0.0, 0.0), -1.0)
    >>> g.shape, line[2:].tolist()
    ((1,), [0.0, 0.0, 0.0])
    """
    K = line_gain(vehicle, direction)
    return K[2:], np.array([K[0], K[1], float(goal[0]), float(goal[1]), float(goal[2])])


def line_curvature(vehicle: Vehicle, Z: np.ndarray, gain: np.ndarray, line: np.ndarray,
                   lock: float | None = None) -> np.ndarray:
    """B0's curvature along samples ``Z`` (..., n + 3) of a lane made by :func:`line_lane` (its feedback law, held
    within ``lock`` as ``lock tanh(kappa / lock)`` where given, as the batch integrator holds it).

    Parameters
    ----------
    vehicle : Vehicle
    Z : array, shape (..., n + 3)
    gain : array, shape (n,)
    line : array, shape (5,)
    lock : float, optional

    Returns
    -------
    numpy.ndarray, shape (...)

    Examples
    --------
    >>> from ntrailer import convoy
    >>> float(line_curvature(convoy(1), np.zeros(4), *line_lane(convoy(1), (-5.0, 0.0, 0.0), -1.0)))  # on the line
    0.0
    """
    ax, ay, h = body_poses(vehicle, Z)
    ky, kt, xg, yg, tg = line
    ey = np.cos(tg) * (ay[..., -1] - yg) - np.sin(tg) * (ax[..., -1] - xg)
    kappa = -(Z[..., 3:] @ np.asarray(gain)) - ky * ey - kt * np.sin(h[..., -1] - tg)
    return kappa if lock is None else lock * np.tanh(kappa / lock)
