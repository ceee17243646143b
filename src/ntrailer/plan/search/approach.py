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

import math

import numpy as np

from ...bodies import speed_chain
from ...vehicle import Vehicle
from .primitives import body_poses

__all__ = ["Approach", "line_gain", "line_lane", "line_curvature", "APPROACH_HEADING"]

#: How far (rad) the last body's heading may be from its goal's for the approach down the goal's line to be tried.
APPROACH_HEADING = 1.0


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


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


class Approach:
    """The search's approach to ``sc``'s goal (see the module docstring): which states stand on the goal's line,
    and the tail from one of them.

    Parameters
    ----------
    vehicle : Vehicle
        With trailers.
    sc : Scene
        Its goal and direction.
    expander : Expander
        The search's (its integrator, its lock, its checks of the shape, the region and the walls).
    radius : float
        B0's turning radius: the farthest the last axle may stand off the line.
    spacing : float
        B0's arc length between samples.
    slack : float
        How far past the goal's projection the run may go (the goal's tolerance in length).
    near_goal : callable
        ``near_goal(Z)``: whether states ``Z`` (..., n + 3) are within the goal's tolerances.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> from ntrailer.plan.scenes import Scene
    >>> from ntrailer.plan.search.primitives import Expander, primitives
    >>> from ntrailer.plan.search.world import World
    >>> from ntrailer import State
    >>> v = convoy(1)
    >>> sc = Scene(start=State(u=0.0, omega=0.0, alpha=[0.0]), goal=(-10.0, 0.0, 0.0))
    >>> ex = Expander(v, primitives(2.0, 0.5, 0.25), World([], v.footprints, (-20, -9, 9, 9), 0.25), 1.3, 0.5)
    >>> down = Approach(v, sc, ex, 2.0, 0.25, 0.5, lambda Z: np.ones(np.shape(Z)[:-1], bool))
    >>> bool(down.stands(np.zeros((1, 4)))[0]), down.tail(np.zeros(4))[4]   # straight back onto the goal
    (True, 'approach')
    """

    def __init__(self, vehicle: Vehicle, sc, expander, radius: float, spacing: float, slack: float,
                 near_goal) -> None:
        self.vehicle, self.sc, self.ex, self.radius = vehicle, sc, expander, float(radius)
        self.spacing, self.slack, self.near_goal = float(spacing), float(slack), near_goal
        self.lanes = {d: line_lane(vehicle, sc.goal, d) for d in (-1.0, 1.0)
                      if sc.direction in (None, "forward" if d > 0 else "reverse")}

    def frame(self, Z: np.ndarray):
        """The last axle at states ``Z`` (..., n + 3) in the goal's frame: along the goal's heading, its offset to
        the left, its heading's error."""
        ax, ay, hd = body_poses(self.vehicle, Z)
        gx, gy, gh = self.sc.goal
        c, s = math.cos(gh), math.sin(gh)
        dx, dy = ax[..., -1] - gx, ay[..., -1] - gy
        return c * dx + s * dy, c * dy - s * dx, _wrap(hd[..., -1] - gh)

    def stands(self, Z: np.ndarray) -> np.ndarray:
        """Whether the last axle at each state ``Z`` stands nearly along the goal's line (within the turning radius
        of it, heading within :data:`APPROACH_HEADING`), on a side from which the scene's direction may back or pull
        it to the goal."""
        along, off, err = self.frame(Z)
        side = np.zeros(np.shape(along), bool)
        for d in self.lanes:
            side |= d * along < 0
        return side & (np.abs(err) <= APPROACH_HEADING) & (np.abs(off) <= self.radius)

    def tail(self, z: np.ndarray):
        """The last axle down the goal's line from ``z``, where it stands on it (:meth:`stands`): the samples after
        ``z``, B0's direction, curvature and arc length to each, and ``"approach"``, where they end within the goal's
        tolerances free of every wall; else None."""
        if not self.stands(z[None])[0]:
            return None
        along, off, _ = (float(v[0]) for v in self.frame(z[None]))
        d = -1.0 if along > 0 else 1.0
        gain, line = self.lanes[d]
        Z, sig = self.ex.steer(z, d, 1.2 * (abs(along) + abs(off)) + self.slack, self.spacing, gain, line)
        at = np.flatnonzero(d * self.frame(Z)[0] >= 0)  # the first sample at or past the goal
        if not len(at):
            return None
        Z = Z[: at[0] + 1]
        if not self.near_goal(Z[-1:])[0] or not self.ex.valid(Z[None])[0]:
            return None
        kappa = line_curvature(self.vehicle, Z, gain, line, self.ex.kappa_max)
        m = len(Z) - 1
        return Z[1:], np.full(m, d), kappa[1:], np.diff(sig[: m + 1]), "approach"
