"""Feedback that holds a convoy on its plan: LQR gains on the general field linearised along the plan.

Reversing is unstable without feedback (spec §12). Along the planned motion ``(y*(t), F*(t), tau*(t))``
(a steered tractor, spec §13: the state ``(s, delta, alpha, x, y, theta)`` and the inputs ``(F, deltadot)``, so
the feedback acts on the traction and the steering rate)
the general field (spec §11) linearises to ``e' = A(t) e + B(t) (dF, dtau)`` for the error
``e = y - y*(t)`` of the integrated state ``y = (u, omega, alpha, x, y, theta)``. At ``knots`` times the
:class:`Tracker` takes ``A`` and ``B`` by complex steps of the expression form of the field (exact to
rounding) and the LQR gain ``K`` of the frozen pair (:func:`control.lqr`, python-control), and applies
``(F, tau) = (F*, tau*)(t) - K(t) e`` with ``K(t)`` interpolated linearly between knots (gain
scheduling). Where the convoy is slow (``|u| < min_speed * max |u|``: starting and stopping) the frozen
pair is not stabilisable (a convoy at rest cannot move sideways), and the gain of the nearest knot
where it is holds.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import field_error
from ..model import model
from .. import mechanics
from ..analysis.linear import complex_step_jacobian
from .samples import Interpolant, state_columns

__all__ = ["Tracker", "linearisation"]


def linearisation(vehicle, y: np.ndarray, force: float, torque: float, drag=None, axle_force=None):
    """``(A, B)``: the Jacobians of the general field (spec §11) with respect to the state and to ``(F, tau)``
    at ``y``, by complex steps of :func:`ntrailer.mechanics.field_expressions` (exact to rounding).

    Parameters
    ----------
    vehicle : Vehicle
    y : array, shape (n + 5,)
        The state ``(u, omega, alpha, x, y, theta)`` (a steered tractor's ``(s, delta, alpha, x, y, theta)``).
    force, torque : float
        The inputs on B0 there (a steered tractor's: traction and the steering rate, spec §13).
    drag, axle_force : array, optional
        The passive forces (``n + 1`` each).

    Returns
    -------
    A : array, shape (n + 5, n + 5)
    B : array, shape (n + 5, 2)

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> sleigh = Vehicle(mass=[2.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> A, B = linearisation(sleigh, np.array([1.0, 0.0, 0.0, 0.0, 0.0]), 0.0, 0.0)
    >>> B[:2].tolist()          # udot = F / m, omegadot = tau / J
    [[0.5, 0.0], [0.0, 2.0]]
    """
    n = vehicle.n
    p = list(mechanics.parameters(vehicle))
    form = model(vehicle)

    def field(Z):
        z = [Z[:, j] for j in range(n + 7)]
        cols = mechanics.field_expressions(z[0], z[1], z[2 : 2 + n], z[n + 4], p, np, force=z[n + 5],
                                           **form.field_keywords(z[n + 6]),
                                           drag=None if drag is None else list(drag),
                                           axle_force=None if axle_force is None else list(axle_force))
        return np.stack(np.broadcast_arrays(*cols, z[0]), axis=1)[:, : n + 5]

    J = complex_step_jacobian(field, np.concatenate([y, [force, torque]]))
    return J[:, : n + 5], J[:, n + 5 :]


class Tracker:
    """``(F, tau)(t, y)``: the plan's inputs corrected by scheduled LQR gains (see the module docstring).

    Parameters
    ----------
    mo : Motion
        The plan (:func:`ntrailer.plan.motion_of` of a plan Trajectory).
    inputs : Interpolant, optional
        The plan's inputs (built when not given).
    q, r : array, optional
        LQR weights on the state error (``n + 5``; default 1 on the speeds, 10 on the shape angles, the
        position and the heading) and on the inputs (2; default 0.1).
    knots : int
        Times at which the gains are computed (default 128).
    min_speed : float
        Fraction of the largest ``|u|`` below which the gains are held (default 0.2).

    Raises
    ------
    NTrailerError
        When the weights are not ``n + 5`` values >= 0 on the state and 2 values > 0 on the inputs, or
        ``min_speed`` leaves no knot to linearise at.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, motion
    >>> sleigh = Vehicle(mass=[1.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> k = Tracker(motion(sleigh, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=1.0), knots=8)
    >>> k.gains.shape[1:], k(2.0, k.state(2.0)).round(9).tolist() == k.inputs(2.0).round(9).tolist()
    ((2, 5), True)
    """

    def __init__(self, mo, *, inputs=None, q: Any = None, r: Any = None, knots: int = 128, min_speed: float = 0.2):
        import control


        v, n = mo.vehicle, mo.vehicle.n
        Q = np.diag([1.0, 1.0] + [10.0] * n + [10.0, 10.0, 10.0]) if q is None else np.diag(np.asarray(q, float))
        R = 0.1 * np.eye(2) if r is None else np.diag(np.asarray(r, float))
        if Q.shape != (n + 5, n + 5) or R.shape != (2, 2) or np.any(np.diag(Q) < 0) or np.any(np.diag(R) <= 0):
            raise field_error("q, r", (np.diag(Q).tolist(), np.diag(R).tolist()),
                              f"{n + 5} weights >= 0 on the state error and 2 weights > 0 on the inputs")
        self.inputs = inputs if inputs is not None else Interpolant(mo)
        self.state = Interpolant(mo, state_columns)
        T = mo.law.duration
        t = np.linspace(0.0, T, knots)
        o = mo.at(t)
        y = state_columns(o)
        fast = np.abs(o["u"]) >= min_speed * max(float(np.max(np.abs(o["u"]))), 1e-300)
        if not np.any(fast):
            raise field_error("min_speed", min_speed, "a fraction of the largest speed that some knot reaches")
        second = o[model(v).inputs[1]]  # a steered tractor's second input: deltadot
        t, y, F, tau = t[fast], y[fast], o["force"][fast], second[fast]
        self.times = t
        self.gains = np.array([control.lqr(*linearisation(v, y[j], F[j], tau[j], mo.drag, mo.axle_force), Q, R)[0]
                               for j in range(len(t))])  # (knots, 2, n + 5)

    def gain(self, t: float) -> np.ndarray:
        """``K(t)``, ``(2, n + 5)``: linear between knots, held before the first and after the last."""
        if len(self.times) == 1:
            return self.gains[0]
        j = int(np.clip(np.searchsorted(self.times, t) - 1, 0, len(self.times) - 2))
        w = float(np.clip((t - self.times[j]) / (self.times[j + 1] - self.times[j]), 0.0, 1.0))
        return (1 - w) * self.gains[j] + w * self.gains[j + 1]

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        e = np.asarray(y, dtype=float) - self.state(t)
        e[-1] = (e[-1] + np.pi) % (2 * np.pi) - np.pi  # heading error in (-pi, pi]
        return self.inputs(t) - self.gain(t) @ e
