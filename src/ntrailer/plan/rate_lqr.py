"""Path following with the steering angle as a state: an LQR whose input is the steering's rate per unit of travel,
so that its commands respect a steering that turns no faster than its rate limit.

:class:`~ntrailer.plan.following.LateralFollower` designs its gains with the steering **angle** as the input and
reaches the angle through a servo: whatever the error, it asks for an angle at once, and a real steering, which
turns at most ``steer_rate_max`` fast, lags it. Reversing a truck with a dolly, a lagging steering feeds the
shape's unstable motion; with the delays of real sensors and actuators the loop rides the rate limit from lock to
lock and jack-knifes. :class:`RateFollower` puts the angle into the design: the error of
:class:`~ntrailer.plan.following.LateralFollower` (every joint angle's, the last axle's lateral offset, the last
body's heading) grows by the steering angle's error ``epsilon = delta - delta_ref``, and the input is ``mu``, the
rate per unit of the front wheels' travel apart from the plan's:

``d(e, epsilon)/dsigma = [[A, B], [0, 0]] (e, epsilon) + (0, 1) mu``,

``A, B`` the path-coordinate Jacobians of :meth:`~ntrailer.plan.following.LateralFollower.jacobians`. Weights:
``Q`` as :class:`~ntrailer.plan.following.LateralFollower`'s (its lateral weight a hundred times larger: the rate
weighting keeps the steering gentle), ``q_delta`` on ``epsilon`` and ``r_rate`` on ``mu`` (per mean drawbar
squared): the larger ``r_rate``, the gentler the steering. The rate asked for is the
plan's plus ``|s| mu`` (``s`` the front wheels' speed, at least the creep speed), within the rate limit. Asked
directly (the law's second input), it is the rate; to a steering servo
(:meth:`~ntrailer.plan.following.LateralFollower.command`) the follower integrates its rates into the angle it
asks for, clipped to the lock, and leads it by the servo's time ``1 / k_servo``.
"""

from __future__ import annotations

import math

import numpy as np

from ..parsing import moderate
from ..errors import field_error
from .following import LateralFollower

__all__ = ["RateFollower"]


class RateFollower(LateralFollower):
    """A steered tractor's path following by the LQR of the error and the steering angle (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        The plan (flat or optimal) of a steered tractor.
    vehicle : Vehicle, optional
        The model the controller knows (default: the plan's).
    q_delta : float
        The weight of the steering angle's error (rad^-2 per unit of travel; default 1).
    r_rate : float
        The weight of its rate per unit of travel, per mean drawbar squared (default 0.1).
    q_lateral : float
        The last axle's lateral offset's weight, per mean drawbar squared (default 30: a hundred times
        :class:`~ntrailer.plan.following.LateralFollower`'s, which the rate weighting makes safe; on the truck's bay
        it holds the path where the plant's geometry is off the model's, which a shape-weighted gain does not).
    **lateral
        :class:`~ntrailer.plan.following.LateralFollower`'s other keywords (the heading's and the shape's weights,
        the speed loop, the knots).

    Raises
    ------
    NTrailerError
        A vehicle without a wheelbase, a weight that is not positive.

    Examples
    --------
    On the plan, the plan's own inputs:

    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> from ntrailer.plan.following import plan_states
    >>> car = Vehicle(mass=[1.0], inertia=[0.5], wheelbase=1.0, steer_max=0.6, steer_rate_max=1.0)
    >>> p = plan(car, Waypoints([[0.0, 0.0], [6.0, 0.0]]), speed=1.0, dt=0.1)
    >>> Y, W = plan_states(p)
    >>> bool(np.allclose(RateFollower(p, knots=8)(3.0, Y[30]), W[30], atol=1e-9))
    True
    """

    def __init__(self, ds, vehicle=None, *, q_delta: float = 1.0, r_rate: float = 0.1, q_lateral: float = 30.0,
                 **lateral) -> None:
        for name, value in (("q_delta", q_delta), ("r_rate", r_rate)):
            if not moderate(name, value) > 0:
                raise field_error(name, value, "> 0 (a weight)")
        self.q_delta, self.r_rate = float(q_delta), float(r_rate)
        super().__init__(ds, vehicle, q_lateral=q_lateral, **lateral)

    def gain(self, j: int) -> np.ndarray:
        """The LQR gain of the error and the steering angle at the plan's sample ``j`` (module docstring)."""
        import control

        A, B = self.jacobians(j)
        m = A.shape[0]
        Aa = np.zeros((m + 1, m + 1))
        Aa[:m, :m], Aa[:m, m:] = A, B
        Ba = np.zeros((m + 1, 1))
        Ba[m, 0] = 1.0
        Q = np.zeros((m + 1, m + 1))
        Q[:m, :m], Q[m, m] = self.Q, self.q_delta
        return control.lqr(Aa, Ba, Q, np.array([[self.r_rate * self.ell ** 2]]))[0][0]

    def rate(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray, delta: float) -> float:
        """The steering rate at state ``y`` with the steering at ``delta``: the plan's, plus ``|s| mu``, within the
        rate limit."""
        n = self.vehicle.n
        p, th = self.last_axle(y)
        kj = np.interp(where, self.knots, np.arange(len(self.knots)))
        j = min(int(kj), len(self.knots) - 2)
        K = (1 - (kj - j)) * self.gains[j] + (kj - j) * self.gains[j + 1]
        p_ref, th_ref = self.last_axle(ref)
        nu = np.array([-math.sin(th_ref), math.cos(th_ref)])
        e = np.concatenate([y[2 : 2 + n] - ref[2 : 2 + n],
                            [(p - p_ref) @ nu, (th - th_ref + math.pi) % (2 * math.pi) - math.pi, delta - ref[1]]])
        speed = max(abs(float(y[0])), self.creep)
        top = self.max_w2
        return float(np.clip(float(w[1]) - speed * float(K @ e), -top, top))

    def steer(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray) -> float:
        """The steering rate, the angle read from the state."""
        return self.rate(y, where, ref, w, float(y[1]))

    def aim(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray) -> float:
        """The angle asked of a servo: the rates integrated from the commanded angle
        (:meth:`~ntrailer.plan.following.LateralFollower.integrated`)."""
        return self.integrated(y, lambda delta: self.rate(y, where, ref, w, delta))
