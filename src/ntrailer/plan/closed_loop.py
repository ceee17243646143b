"""What sits between a controller and the truck: sensors with noise and delay, actuators with lag, delay and limits.

A controller ``law(t, y) -> (force, second)`` (:mod:`ntrailer.plan.following`) is sampled at its own period by
:func:`ntrailer.plan.sampled.sampled_run`. :class:`Loop` wraps it so that

* it **sees** the plant's state as a real truck's sensors report it (:class:`Sensors`): B0's position and heading
  with Gaussian noise of a stated standard deviation (GNSS-like), every articulation angle with its own (an
  encoder) or estimated from B0's pose (:mod:`ntrailer.plan.estimation`), each the reading of ``delay`` samples
  ago; speeds and the steering angle as the plant has them;
* its **commands** reach the plant through actuators (:class:`Actuator`, one for the traction and one for the
  steering rate or yaw torque): ``delay`` samples late, then a first-order lag of time constant ``tau`` (exact at
  the samples: ``a_k = a_(k-1) + (1 - exp(-h / tau)) (c_k - a_(k-1))``), then clipped to ``limit``;
* or, a steered tractor's, through its **steering servo** (:class:`Steering`), as a truck's power steering takes
  an angle: the controller asks for a steering angle, ``delay`` samples late the servo turns the wheels towards it
  as a first-order lag of time constant ``tau`` at most ``rate`` fast, within the lock (exact at the samples: over
  a period ``h`` the angle moves from ``delta`` to ``c + (delta - c) exp(-h / tau)``, the rate held over the period
  that reaches it, clipped to ``rate``). The servo's own loop closes on the wheels' angle, not on the controller's
  delayed readings.

The position sensor (GNSS) rides on B0 or, ``Sensors(antenna="last")``, on the last body: then it reads the last
axle's position and the last body's heading, and the controller's B0 pose follows from them and the joint angles it
reads through its own geometry (:func:`ntrailer.bodies.tractor_pose`): an error in the geometry then moves B0's
estimate, not the last axle's, which the bay's tolerance is stated on.

Every reading and every command is recorded (:meth:`Loop.record`), so that a closed-loop run reports what the
controller saw and what it asked for beside what the plant did. Noise is seeded: a run is reproducible."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..bodies import chain, tractor_pose
from ..errors import field_error
from ..kinematic import chain_rates
from ..model import model
from ..parsing import integer, moderate
from .estimation import ShapeEstimator

__all__ = ["Sensors", "Actuator", "Steering", "Loop", "MAX_DELAY", "JOINTS", "ANTENNAS"]

#: The longest delay (samples) a sensor or an actuator may have.
MAX_DELAY = 1000

#: Where the joint angles come from (:class:`Sensors`' ``joints``).
JOINTS = ("encoders", "pose", "last")

#: Where the position sensor rides (:class:`Sensors`' ``antenna``).
ANTENNAS = ("tractor", "last")


def _sigma(name: str, value: float) -> float:
    v = moderate(name, value, lower=False)
    if not v >= 0:
        raise field_error(name, value, ">= 0 (a standard deviation)")
    return v


@dataclass(frozen=True)
class Sensors:
    """What the controller reads: standard deviations of the noise and the delay.

    Parameters
    ----------
    position : float
        B0's position's noise in each coordinate (length; m for SI vehicles).
    heading : float
        B0's heading's noise (rad).
    articulation : float
        Each articulation angle's noise (rad).
    delay : int
        Samples between a reading and its use.
    seed : int
        The noise's seed.
    joints : {'encoders', 'pose', 'last'}
        Where the controller's joint angles come from: ``'encoders'`` (default) reads each with the noise
        ``articulation``; ``'pose'`` estimates them from B0's pose alone, ``'last'`` from B0's pose and the last
        body's heading relative to B0 (a rear-looking lidar, noise ``articulation``), both by the extended Kalman
        filter :class:`ntrailer.plan.estimation.ShapeEstimator` on the controller's vehicle.
    filtered : bool
        The controller reads the extended Kalman filter's estimate of B0's pose and of the shape, fed by every
        reading (:class:`ntrailer.plan.estimation.ShapeEstimator`; with encoders it reads them too), rather than
        the readings themselves: the noise smoothed by the kinematic model's prediction. Estimated joints
        (``joints`` other than ``'encoders'``) come from the filter in any case; ``filtered`` adds its pose.
    antenna : {'tractor', 'last'}
        Where the position sensor rides: on B0 (default; ``position`` and ``heading`` are B0's) or on the last
        body (its axle's position and its heading; B0's pose then follows through the controller's geometry). The
        estimators read B0's pose: ``'last'`` takes the joint angles from encoders.

    Raises
    ------
    NTrailerError
        A negative or non-finite deviation, a delay outside ``[0, MAX_DELAY]``, an unknown ``joints`` or
        ``antenna``, an antenna on the last body with estimated joints.

    Examples
    --------
    >>> Sensors(position=0.05, delay=2).heading
    0.0
    """

    position: float = 0.0
    heading: float = 0.0
    articulation: float = 0.0
    delay: int = 0
    seed: int = 0
    joints: str = "encoders"
    filtered: bool = False
    antenna: str = "tractor"

    def __post_init__(self) -> None:
        if self.joints not in JOINTS:
            raise field_error("sensors.joints", self.joints, ", ".join(JOINTS))
        if self.antenna not in ANTENNAS:
            raise field_error("sensors.antenna", self.antenna, ", ".join(ANTENNAS))
        if self.antenna == "last" and self.joints != "encoders":
            raise field_error("sensors.antenna", self.antenna, "'tractor' where the joints are estimated (the "
                              f"estimator reads B0's pose; joints = {self.joints!r})")
        for name in ("position", "heading", "articulation"):
            object.__setattr__(self, name, _sigma(f"sensors.{name}", getattr(self, name)))
        integer("sensors.delay", self.delay, 0)
        if self.delay > MAX_DELAY:
            raise field_error("sensors.delay", self.delay, f"at most {MAX_DELAY} samples")


@dataclass(frozen=True)
class Actuator:
    """How a command reaches the plant: a delay, a first-order lag, a limit.

    Parameters
    ----------
    tau : float
        The lag's time constant (0: none).
    delay : int
        Samples between a command and its start.
    limit : float, optional
        The largest magnitude it delivers (default: none beyond the controller's own).

    Raises
    ------
    NTrailerError
        A negative time constant, a delay outside ``[0, MAX_DELAY]``, a limit that is not positive.

    Examples
    --------
    >>> Actuator(tau=0.3).delay
    0
    """

    tau: float = 0.0
    delay: int = 0
    limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau", _sigma("actuator.tau", self.tau))
        integer("actuator.delay", self.delay, 0)
        if self.delay > MAX_DELAY:
            raise field_error("actuator.delay", self.delay, f"at most {MAX_DELAY} samples")
        if self.limit is not None and not moderate("actuator.limit", self.limit) > 0:
            raise field_error("actuator.limit", self.limit, "> 0, or none")


@dataclass(frozen=True)
class Steering:
    """A steered tractor's steering servo: it takes an angle and turns the wheels towards it (module docstring).

    Parameters
    ----------
    tau : float
        The servo's time constant (time; 0: the angle reached within a period, as far as ``rate`` allows).
    delay : int
        Samples between a command and the servo's taking it up.
    rate : float, optional
        The fastest the wheels turn (rad per unit time; default the vehicle's ``steer_rate_max``).

    Raises
    ------
    NTrailerError
        A negative or non-finite time constant, a delay outside ``[0, MAX_DELAY]``, a rate that is not positive.

    Examples
    --------
    >>> Steering(tau=0.2, delay=2).rate is None
    True
    """

    tau: float = 0.0
    delay: int = 0
    rate: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau", _sigma("steering.tau", self.tau))
        integer("steering.delay", self.delay, 0)
        if self.delay > MAX_DELAY:
            raise field_error("steering.delay", self.delay, f"at most {MAX_DELAY} samples")
        if self.rate is not None and not moderate("steering.rate", self.rate) > 0:
            raise field_error("steering.rate", self.rate, "> 0 (rad per unit time), or none")

    def rate_over(self, period: float, delta: float, command: float, limit: float | None) -> float:
        """The steering rate held over a ``period`` that carries the wheels from ``delta`` as the servo would
        towards ``command`` (exact at the period's end), within ``rate`` (or ``limit``, the vehicle's).

        Examples
        --------
        >>> round(Steering(tau=0.5).rate_over(0.1, 0.0, 1.0, None), 12) == round((1 - math.exp(-0.2)) / 0.1, 12)
        True
        """
        end = command if self.tau == 0 else command + (delta - command) * math.exp(-period / self.tau)
        r = (end - delta) / period
        top = self.rate if self.rate is not None else limit
        return r if top is None else float(np.clip(r, -top, top))


class Loop:
    """``law`` behind :class:`Sensors` and two :class:`Actuator` s, sampled every ``period`` (see the module docstring).

    Parameters
    ----------
    law : callable
        ``law(t, y) -> (force, second)`` on the integrated state ``y`` (spec §11; a steered tractor's, spec §13).
    n : int
        Trailers (the state's layout: ``(u or s, omega or delta, alpha_1..alpha_n, x, y, theta, ...)``).
    period : float
        The controller's sample period.
    sensors : Sensors, optional
    traction : Actuator, optional
        The traction's actuator.
    second : Actuator or Steering, optional
        The steering rate's (or yaw torque's) actuator, or a steered tractor's steering servo: then the law
        commands the angle, ``law.command(t, y) -> (force, angle)``
        (:meth:`ntrailer.plan.following.LateralFollower.command`).
    lock : float, optional
        A steered tractor's steering lock (rad): the steering stops at it, as its mechanical stop does (the
        delivered rate is cut where it would carry the plant's angle past it within the sample).
    vehicle : Vehicle, optional
        The controller's vehicle: required where the sensors estimate the joint angles (``joints`` other than
        ``'encoders'``; the estimator predicts with it) or ride on the last body (B0's pose through its geometry).
    plant : Vehicle, optional
        The simulated vehicle (default ``vehicle``): where the antenna rides on the last body, its geometry places
        the last axle that the sensor reads; its ``steer_rate_max`` bounds a servo without a ``rate`` of its own.
    predict : bool
        Carry each reading forward through the delays before the law sees it (:meth:`ahead`); needs a steering
        servo and ``vehicle``.

    Raises
    ------
    NTrailerError
        An estimating sensor or an antenna on the last body without ``vehicle``, or with one of another ``n``; a
        steering servo on a B0 without a lock, or with a law that does not command an angle.

    Examples
    --------
    A constant command of 1 through a lag of 0.5 s, sampled every 0.1 s: ``1 - exp(-t / 0.5)`` at the samples.

    >>> loop = Loop(lambda t, y: (1.0, 0.0), 0, 0.1, traction=Actuator(tau=0.5))
    >>> out = [loop(0.1 * k, np.zeros(5))[0] for k in range(4)]
    >>> np.allclose(out, 1 - np.exp(-0.1 * np.arange(1, 5) / 0.5))
    True
    """

    def __init__(self, law, n: int, period: float, *, sensors: Sensors | None = None,
                 traction: Actuator | None = None, second: Actuator | Steering | None = None,
                 lock: float | None = None, vehicle=None, plant=None, predict: bool = False) -> None:
        self.law, self.n, self.lock = law, int(n), lock
        self.predict = bool(predict)
        self.flow = None  # the prediction's one-period flow (period_flow), built at its first use
        self.period = moderate("period", period)
        self.sensors = sensors or Sensors()
        self.estimator = self.form = None
        self.deviations: list[np.ndarray] = []
        self.vehicle, self.plant = vehicle, (plant if plant is not None else vehicle)
        s = self.sensors
        why = [reason for needed, reason in (
            (s.joints != "encoders", f"the sensors estimate the joint angles: joints = {s.joints!r}"),
            (s.antenna != "tractor", "the antenna rides on the last body"), (s.filtered, "the readings are filtered"),
            (self.predict, "the reading is carried forward by its kinematic model")) if needed]
        if why and (vehicle is None or getattr(vehicle, "n", None) != self.n):
            raise field_error("vehicle", vehicle, f"the controller's vehicle with {self.n} trailers ({why[0]})")
        if s.joints != "encoders" or s.filtered:
            self.form = model(vehicle)
            self.estimator = ShapeEstimator(vehicle, self.period, position=s.position, heading=s.heading,
                                            last=s.articulation if s.joints == "last" else None,
                                            encoders=s.articulation if s.joints == "encoders" else None)
        self.actuators = (traction or Actuator(), second or Actuator())
        self.servo = isinstance(second, Steering)
        if self.servo and lock is None:
            raise field_error("steering", second, "an Actuator of the yaw torque (a steering servo turns a steered "
                              "tractor's wheels: this B0 has none)")
        if self.predict and not self.servo:
            raise field_error("predict", predict, "False without a steering servo (the prediction turns the wheels as "
                              "the servo does)")
        if self.servo and not callable(getattr(law, "command", None)):
            raise field_error("steering", second, "an Actuator of the steering rate, or a law with command(t, y) -> "
                              "(force, angle) (the servo takes an angle)")
        self.rng = np.random.default_rng(self.sensors.seed)
        self.true: list[np.ndarray] = []
        self.seen: list[np.ndarray] = []
        self.asked: list[np.ndarray] = []
        self.given: list[np.ndarray] = []
        self.applied = np.zeros(2)

    def read(self, y: np.ndarray) -> np.ndarray:
        """The sensors' reading of the plant's state ``y`` now (recorded with it)."""
        y = np.asarray(y, dtype=float)
        self.true.append(y.copy())
        s, n = self.sensors, self.n
        z = self.true[max(len(self.true) - 1 - s.delay, 0)].copy()
        encoders = s.articulation * self.rng.standard_normal(n)  # drawn in every mode: one seed, one pose noise
        if s.antenna == "last":  # the plant's last axle read, B0's pose through the controller's geometry
            p = self.plant
            X, Y, H = chain(z[n + 2], z[n + 3], z[n + 4], z[2 : 2 + n], p.drawbar, p.hitch_offset, np)
            last = np.array([X[-1], Y[-1], H[-1]], dtype=float)
            last[:2] += s.position * self.rng.standard_normal(2)
            last[2] += s.heading * self.rng.standard_normal()
            z[2 : 2 + n] += encoders
            v = self.vehicle
            z[n + 2 : n + 5] = tractor_pose(*last, z[2 : 2 + n], v.drawbar, v.hitch_offset)
        else:
            z[n + 2 : n + 4] += s.position * self.rng.standard_normal(2)
            z[n + 4] += s.heading * self.rng.standard_normal()
            if s.joints == "encoders":
                z[2 : 2 + n] += encoders
        if self.estimator is not None:  # the joints (and, filtered, the pose) by the filter
            last = z[2 : 2 + n].copy() if s.joints == "encoders" else None
            if s.joints == "last":
                last = float(np.sum(z[2 : 2 + n])) + s.articulation * self.rng.standard_normal()
            u, omega = self.form.b0_speeds(z[0], z[1])
            z[2 : 2 + n] = self.estimator.step(z[n + 2 : n + 5], u, omega, last)
            if s.filtered:
                z[n + 2 : n + 5] = self.estimator.pose
            self.deviations.append(self.estimator.deviation)
        self.seen.append(z)
        if self.predict:
            return self.ahead(z)
        return z

    def ahead(self, z: np.ndarray) -> np.ndarray:
        """The reading ``z`` (of ``sensors.delay`` samples ago) carried forward to the sample at which the command
        asked now takes effect (``steering.delay`` samples on), by the kinematic model at the read speed, the
        steering as the commands in flight turn it (through the servo's lag): a Smith predictor."""
        n, h, v = self.n, self.period, self.vehicle
        a = self.actuators[1]
        k = len(self.true) - 1
        start = k - min(self.sensors.delay, k)
        y = np.array(z, dtype=float)
        delta, speed = float(y[1]), float(y[0])
        q = np.concatenate([y[n + 2 : n + 5], y[2 : 2 + n]])
        if self.flow is None:
            self.flow = self.period_flow()
        for j in range(start, k + a.delay):
            i = j - a.delay
            target = self.asked[i][1] if 0 <= i < len(self.asked) else delta
            end = delta + h * a.rate_over(h, delta, target, v.steer_rate_max)
            if self.lock is not None:
                end = float(np.clip(end, -(1 - 1e-3) * self.lock, (1 - 1e-3) * self.lock))
            q = np.asarray(self.flow(q, [speed, delta, end])).ravel()
            delta = end
        y[1] = delta
        y[n + 2 : n + 5], y[2 : 2 + n] = q[:3], q[3:]
        return y

    def period_flow(self):
        """The kinematic model (spec §15) over one period, ``(q, (s, delta_0, delta_1)) -> q``: the state ``(x, y,
        theta, alpha)`` carried at the front wheels' speed ``s``, the steering linear from ``delta_0`` to
        ``delta_1`` (the servo's held rate), by CasADi's fixed-step Runge–Kutta integrator (four steps), built
        once."""
        import casadi as ca

        v, n = self.vehicle, self.n
        q, p, t = ca.SX.sym("q", n + 3), ca.SX.sym("p", 3), ca.SX.sym("t")
        d = p[1] + t * (p[2] - p[1])
        u = p[0] * ca.cos(d)
        ode = self.period * ca.vertcat(*chain_rates(u, u * ca.tan(d) / v.wheelbase, [q[3 + i] for i in range(n)],
                                                    q[2], v, ca))
        flow = ca.integrator("ahead", "rk", {"x": q, "p": p, "t": t, "ode": ode}, 0.0, 1.0,
                             {"number_of_finite_elements": 4, "simplify": True})
        Q, P = ca.MX.sym("Q", n + 3), ca.MX.sym("P", 3)
        return ca.Function("ahead", [Q, P], [flow(x0=Q, p=P)["xf"]]).expand()

    def act(self, command) -> np.ndarray:
        """What the actuators deliver at this sample for the controller's ``command`` (recorded with it)."""
        c = np.asarray(command, dtype=float)[:2]
        self.asked.append(c.copy())
        out = np.empty(2)
        for j, a in enumerate(self.actuators):
            if j == 1 and self.servo:  # the servo turns the wheels towards the angle asked for delay samples ago
                delta = float(self.true[-1][1]) if self.true else 0.0
                want = self.asked[len(self.asked) - 1 - a.delay][1] if len(self.asked) > a.delay else delta
                out[1] = a.rate_over(self.period, delta, float(want), getattr(self.plant, "steer_rate_max", None))
                continue
            want = self.asked[max(len(self.asked) - 1 - a.delay, 0)][j] if len(self.asked) > a.delay else 0.0
            share = 1.0 if a.tau == 0 else 1.0 - math.exp(-self.period / a.tau)
            value = self.applied[j] + share * (want - self.applied[j])
            out[j] = value if a.limit is None else float(np.clip(value, -a.limit, a.limit))
        if self.lock is not None and self.true:  # the stop: the plant's angle stays within the lock
            delta, stop = float(self.true[-1][1]), (1 - 1e-3) * self.lock
            out[1] = float(np.clip(out[1], (-stop - delta) / self.period, (stop - delta) / self.period))
        self.applied = out
        self.given.append(out.copy())
        return out

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        z = self.read(y)
        return self.act(self.law.command(t, z) if self.servo else self.law(t, z))

    def record(self) -> dict[str, np.ndarray]:
        """Every sample's true state, reading, command and delivered input, as arrays (samples, ...).

        Returns
        -------
        dict
            ``true`` and ``seen`` (samples, state size), ``asked`` (samples, 2: the traction and the steering
            rate, yaw torque or, to a servo, angle) and ``given`` (samples, 2: as delivered); where the joints are
            estimated, ``deviation`` (samples, n): the filter's standard deviation of each angle.
        """
        out = {k: np.array(getattr(self, k)) for k in ("true", "seen", "asked", "given")}
        if self.estimator is not None:
            out["deviation"] = np.array(self.deviations).reshape(-1, self.n)
        return out
