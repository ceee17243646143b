"""The joint angles from what a real truck measures: an extended Kalman filter on the kinematic model (spec §15).

Most trucks have no encoder at their hitches. What they have is B0's pose (GNSS and a heading: σ in m and rad), its
speeds (wheel odometry, the steering angle) and, on some, a rear-looking lidar or camera that sees the last body's
heading relative to B0 (Ljungqvist et al., J. Field Robotics 2019). :class:`ShapeEstimator` estimates the state
``z = (x, y, theta_0, alpha_1..alpha_n)`` of the kinematic model from these, at each sample:

* **predict** over the sample period by the kinematic field from B0's rear-axle speed and yaw rate
  (:func:`ntrailer.kinematic.chain_rates`; both read at the sample's two ends and taken linear between them;
  classical Runge–Kutta in ``substeps`` steps, CasADi's fixed-step integrator), its Jacobian by the integrator's
  sensitivities, the process noise ``Q = diag(q_pos^2, q_pos^2, q_ang^2, ...) h``;
* **update** with the readings, which are linear in ``z``: ``x``, ``y``, ``theta_0`` and, where measured, the last
  body's heading relative to B0, ``theta_0 - theta_n = alpha_1 + ... + alpha_n`` (angles compared modulo 2π).

The filter's equations are filterpy's (``filterpy.kalman.ExtendedKalmanFilter``, the Joseph form of the
covariance update); this module supplies the model.

What the readings can determine (a property of the model, not of the filter): B0's motion in the kinematic model
does not depend on its trailers, so **B0's pose alone carries no information on the shape**. The filter then runs
open loop on the shape, and its error obeys the shape's own dynamics: driven forward, trailers line up behind
their tractor whatever their start, so the error and the reported deviation decay together; reversing, the shape is
unstable, and both grow (the reported deviation up to ``CAP``). A measurement of the last body's heading makes
the shape observable in reverse too (for ``n = 1`` directly; for the dolly of a truck with dolly and semitrailer through the semitrailer's motion).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import field_error
from ..kinematic import chain_rates
from ..parsing import integer, moderate
from ..vehicle import Vehicle

__all__ = ["ShapeEstimator"]


def _deviation(name: str, value: Any) -> float:
    v = moderate(name, value, lower=False)
    if not v >= 0:
        raise field_error(name, value, ">= 0 (a standard deviation)")
    return v


#: The largest standard deviation (rad) the filter keeps for a joint angle: reversing blind, the linearised
#: covariance grows without bound, while an angle that is unknown to pi is simply unknown.
CAP = math.pi

#: The smallest measurement deviation the filter uses: exact readings would make its innovation singular.
FLOOR = 1e-6


class ShapeEstimator:
    """An extended Kalman filter of B0's pose and the shape (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        The convoy as the controller knows it (its drawbars and hitch offsets; no masses are used).
    period : float
        The time between samples.
    position, heading : float
        The standard deviations of B0's position (each coordinate; length, m for SI vehicles) and heading (rad)
        readings.
    last : float, optional
        The standard deviation (rad) of a reading of the last body's heading relative to B0; none: not measured.
    encoders : float, optional
        The standard deviation (rad) of every joint angle's reading (encoders at the hitches); none: not measured.
        Measured, the filter smooths the readings of the pose and the shape alike.
    shape : array_like, optional
        The first guess of ``alpha_1..alpha_n`` (rad; default straight).
    spread : float
        Its standard deviation (rad; default 0.2).
    process : tuple of float
        The process noise's intensities ``(q_pos, q_ang)``, per square root of time: what the kinematic model and
        the held speeds leave out (default ``(0.01, 0.01)``).
    substeps : int
        Runge–Kutta steps per period (default 4).

    Raises
    ------
    NTrailerError
        A vehicle that is not one, a period that is not positive, a negative deviation, a first guess of the wrong
        length.

    Examples
    --------
    One trailer driven straight ahead from a 0.5 rad guess of a straight convoy: the guess decays as the trailer
    lines up, at the rate u / l.

    >>> from ntrailer import Vehicle
    >>> v = Vehicle(mass=[1.0, 1.0], inertia=[1.0, 1.0], drawbar=[2.0], hitch_offset=[0.0])
    >>> f = ShapeEstimator(v, 0.1, position=0.01, heading=0.01, shape=[0.5])
    >>> for k in range(21):
    ...     shape = f.step([0.1 * k, 0.0, 0.0], 1.0, 0.0)
    >>> bool(abs(shape[0] - 2 * math.atan(math.tan(0.25) * math.exp(-2.0 / 2.0))) < 1e-6)
    True
    """

    def __init__(self, vehicle: Vehicle, period: float, *, position: float, heading: float,
                 last: float | None = None, encoders: float | None = None, shape: Any = None, spread: float = 0.2,
                 process: tuple[float, float] = (0.01, 0.01), substeps: int = 4) -> None:
        from filterpy.kalman import ExtendedKalmanFilter

        if not isinstance(vehicle, Vehicle):
            raise field_error("vehicle", vehicle, "a Vehicle")
        self.vehicle, n = vehicle, vehicle.n
        self.period = moderate("period", period)
        if not self.period > 0:
            raise field_error("period", period, "> 0 (time)")
        sigma = [max(_deviation(f"estimator.{k}", x), FLOOR) for k, x in (("position", position),
                                                                        ("heading", heading))]
        self.last = None if last is None else max(_deviation("estimator.last", last), FLOOR)
        self.encoders = None if encoders is None else max(_deviation("estimator.encoders", encoders), FLOOR)
        if self.last is not None and self.encoders is not None:
            raise field_error("estimator.last", last, "none where the encoders read every joint angle")
        guess = np.zeros(n) if shape is None else np.asarray(shape, dtype=float).reshape(-1)
        if guess.shape != (n,) or not np.all(np.isfinite(guess)):
            raise field_error("estimator.shape", shape, f"{n} finite angles (rad)")
        self.guess, self.spread = guess, _deviation("estimator.spread", spread)
        q = [_deviation(f"estimator.process[{i}]", x) for i, x in enumerate(process)]
        if len(q) != 2:
            raise field_error("estimator.process", process, "two intensities (q_pos, q_ang)")
        self.substeps = integer("estimator.substeps", substeps, 1)
        self.step_function = self.build()
        if self.encoders is not None:  # every coordinate read
            self.H = np.eye(n + 3)
            extra = [self.encoders ** 2] * n
        else:
            self.H = np.zeros((3 + (self.last is not None), n + 3))
            self.H[:3, :3] = np.eye(3)
            if self.last is not None:
                self.H[3, 3:] = 1.0
            extra = [self.last ** 2] if self.last else []
        self.ekf = ExtendedKalmanFilter(dim_x=n + 3, dim_z=self.H.shape[0])
        self.ekf.R = np.diag([sigma[0] ** 2, sigma[0] ** 2, sigma[1] ** 2] + extra)
        self.ekf.Q = np.diag([q[0] ** 2] * 2 + [q[1] ** 2] * (n + 1)) * self.period
        self.previous: tuple[float, float] | None = None
        self.angles = [2] + ([3] if self.last is not None else [])  # the readings compared modulo 2 pi
        if self.encoders is not None:
            self.angles = [2] + list(range(3, n + 3))

    def build(self):
        """The kinematic model's state one period on and its Jacobian, ``(z, (u0, w0, u1, w1)) -> (z1, dz1/dz)``:
        B0's speed and yaw rate linear from ``(u0, w0)`` to ``(u1, w1)`` over the period, classical Runge–Kutta in
        ``substeps`` steps (CasADi's fixed-step integrator), the Jacobian by its sensitivities."""
        import casadi as ca

        v, n = self.vehicle, self.vehicle.n
        z, p, t = ca.SX.sym("z", n + 3), ca.SX.sym("p", 4), ca.SX.sym("t")
        u, w = p[0] + t * (p[2] - p[0]), p[1] + t * (p[3] - p[1])
        ode = self.period * ca.vertcat(*chain_rates(u, w, [z[3 + k] for k in range(n)], z[2], v, ca))
        flow = ca.integrator("flow", "rk", {"x": z, "p": p, "t": t, "ode": ode}, 0.0, 1.0,
                             {"number_of_finite_elements": self.substeps, "simplify": True})
        Z, P = ca.MX.sym("Z", n + 3), ca.MX.sym("P", 4)
        end = flow(x0=Z, p=P)["xf"]
        return ca.Function("step", [Z, P], [end, ca.jacobian(end, Z)]).expand()

    def predict(self, speeds: tuple[float, float], ends: tuple[float, float]) -> None:
        """The prior at the next sample (state and Jacobian by :meth:`build`'s step)."""
        end, F = self.step_function(self.ekf.x.reshape(-1), [*speeds, *ends])
        self.ekf.F = np.array(F)
        self.ekf.predict_x = lambda u=0: setattr(self.ekf, "x", np.array(end).reshape(-1, 1))
        self.ekf.predict()
        sd = np.sqrt(np.diag(self.ekf.P))  # an angle unknown beyond pi is unknown: the bound keeps P finite
        scale = np.minimum(1.0, CAP / np.maximum(sd, 1e-300))
        scale[:3] = 1.0
        self.ekf.P = self.ekf.P * np.outer(scale, scale)

    def residual(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Reading minus prediction, angles modulo 2π into (-π, π]."""
        r = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
        r[self.angles] = (r[self.angles] + math.pi) % (2 * math.pi) - math.pi
        return r

    def step(self, pose: Any, u: float, omega: float, last: Any = None) -> np.ndarray:
        """One sample: B0's pose reading ``(x, y, theta_0)``, its rear-axle speed and yaw rate now, and the last
        body's relative heading (or every joint angle) where it is measured. Returns the shape's estimate
        ``alpha_1..alpha_n`` (rad).

        Parameters
        ----------
        pose : array_like, shape (3,)
        u, omega : float
        last : float or array_like, optional
            Required when the estimator was built with ``last`` (the relative heading) or ``encoders`` (the ``n``
            joint angles' readings).

        Returns
        -------
        numpy.ndarray, shape (n,)

        Raises
        ------
        NTrailerError
            ``last`` missing where it is measured, or given where it is not.
        """
        pose = np.asarray(pose, dtype=float).reshape(3)
        if (last is not None) != (self.last is not None or self.encoders is not None):
            raise field_error("last", last, "a reading (rad) exactly when the estimator measures it")
        extra = [] if last is None else np.asarray(last, dtype=float).reshape(-1)
        if self.encoders is not None and len(extra) != self.vehicle.n:
            raise field_error("last", last, f"{self.vehicle.n} joint angles' readings (rad)")
        reading = np.concatenate([pose, extra])
        now = (float(u), float(omega))
        if self.previous is None:  # the first sample: the pose as read, the shape as guessed (or read)
            self.ekf.x = np.concatenate([pose, self.guess if self.encoders is None else extra]).reshape(-1, 1)
            self.ekf.P = np.diag(np.concatenate([np.diag(self.ekf.R)[:3], np.full(self.vehicle.n, self.spread ** 2)]))
        else:
            self.predict(self.previous, now)
        self.previous = now
        self.ekf.update(reading.reshape(-1, 1), lambda x: self.H, lambda x: self.H @ x,
                        residual=lambda a, b: self.residual(a.reshape(-1), b.reshape(-1)).reshape(-1, 1))
        return self.shape

    @property
    def shape(self) -> np.ndarray:
        """The shape's estimate ``alpha_1..alpha_n`` (rad)."""
        return self.ekf.x.reshape(-1)[3:].copy()

    @property
    def pose(self) -> np.ndarray:
        """B0's pose's estimate ``(x, y, theta_0)``."""
        return self.ekf.x.reshape(-1)[:3].copy()

    @property
    def deviation(self) -> np.ndarray:
        """The filter's standard deviation of each ``alpha_k`` (rad)."""
        return np.sqrt(np.diag(self.ekf.P)[3:])
