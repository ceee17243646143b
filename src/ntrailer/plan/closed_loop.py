"""What sits between a controller and the truck: sensors with noise and delay, actuators with lag, delay and limits.

A controller ``law(t, y) -> (force, second)`` (:mod:`ntrailer.plan.following`) is sampled at its own period by
:func:`ntrailer.plan.sampled.sampled_run`. :class:`Loop` wraps it so that

* it **sees** the plant's state as a real truck's sensors report it (:class:`Sensors`): B0's position and heading
  with Gaussian noise of a stated standard deviation (GNSS-like), every articulation angle with its own (an
  encoder) or estimated from B0's pose (:mod:`ntrailer.plan.estimation`), each the reading of ``delay`` samples
  ago; speeds and the steering angle as the plant has them;
* its **commands** reach the plant through actuators (:class:`Actuator`, one for the traction and one for the
  steering rate or yaw torque): ``delay`` samples late, then a first-order lag of time constant ``tau`` (exact at
  the samples: ``a_k = a_(k-1) + (1 - exp(-h / tau)) (c_k - a_(k-1))``), then clipped to ``limit``.

Every reading and every command is recorded (:meth:`Loop.record`), so that a closed-loop run reports what the
controller saw and what it asked for beside what the plant did. Noise is seeded: a run is reproducible."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import field_error
from ..model import model
from ..parsing import integer, moderate
from .estimation import ShapeEstimator

__all__ = ["Sensors", "Actuator", "Loop", "MAX_DELAY", "JOINTS"]

#: The longest delay (samples) a sensor or an actuator may have.
MAX_DELAY = 1000

#: Where the joint angles come from (:class:`Sensors`' ``joints``).
JOINTS = ("encoders", "pose", "last")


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

    Raises
    ------
    NTrailerError
        A negative or non-finite deviation, a delay outside ``[0, MAX_DELAY]``, an unknown ``joints``.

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

    def __post_init__(self) -> None:
        if self.joints not in JOINTS:
            raise field_error("sensors.joints", self.joints, ", ".join(JOINTS))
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
    traction, second : Actuator, optional
        The traction's and the steering rate's (or yaw torque's) actuators.
    lock : float, optional
        A steered tractor's steering lock (rad): the steering stops at it, as its mechanical stop does (the
        delivered rate is cut where it would carry the plant's angle past it within the sample).
    vehicle : Vehicle, optional
        The controller's vehicle: required where the sensors estimate the joint angles (``joints`` other than
        ``'encoders'``); the estimator predicts with it.

    Raises
    ------
    NTrailerError
        An estimating sensor without ``vehicle``, or with one of another ``n``.

    Examples
    --------
    A constant command of 1 through a lag of 0.5 s, sampled every 0.1 s: ``1 - exp(-t / 0.5)`` at the samples.

    >>> loop = Loop(lambda t, y: (1.0, 0.0), 0, 0.1, traction=Actuator(tau=0.5))
    >>> out = [loop(0.1 * k, np.zeros(5))[0] for k in range(4)]
    >>> np.allclose(out, 1 - np.exp(-0.1 * np.arange(1, 5) / 0.5))
    True
    """

    def __init__(self, law, n: int, period: float, *, sensors: Sensors | None = None,
                 traction: Actuator | None = None, second: Actuator | None = None, lock: float | None = None,
                 vehicle=None) -> None:
        self.law, self.n, self.lock = law, int(n), lock
        self.period = moderate("period", period)
        self.sensors = sensors or Sensors()
        self.estimator = self.form = None
        self.deviations: list[np.ndarray] = []
        if self.sensors.joints != "encoders":
            if vehicle is None or getattr(vehicle, "n", None) != self.n:
                raise field_error("vehicle", vehicle, f"the controller's vehicle with {self.n} trailers (the "
                                  f"sensors estimate the joint angles: joints = {self.sensors.joints!r})")
            s = self.sensors
            self.form = model(vehicle)
            self.estimator = ShapeEstimator(vehicle, self.period, position=s.position, heading=s.heading,
                                            last=s.articulation if s.joints == "last" else None)
        self.actuators = (traction or Actuator(), second or Actuator())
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
        z[n + 2 : n + 4] += s.position * self.rng.standard_normal(2)
        z[n + 4] += s.heading * self.rng.standard_normal()
        if self.estimator is None:
            z[2 : 2 + n] += encoders
        else:  # the joints from the pose (and the last body's relative heading) by the filter
            last = None
            if s.joints == "last":
                last = float(np.sum(z[2 : 2 + n])) + s.articulation * self.rng.standard_normal()
            u, omega = self.form.b0_speeds(z[0], z[1])
            z[2 : 2 + n] = self.estimator.step(z[n + 2 : n + 5], u, omega, last)
            self.deviations.append(self.estimator.deviation)
        self.seen.append(z)
        return z

    def act(self, command) -> np.ndarray:
        """What the actuators deliver at this sample for the controller's ``command`` (recorded with it)."""
        c = np.asarray(command, dtype=float)[:2]
        self.asked.append(c.copy())
        out = np.empty(2)
        for j, a in enumerate(self.actuators):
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
        return self.act(self.law(t, self.read(y)))

    def record(self) -> dict[str, np.ndarray]:
        """Every sample's true state, reading, command and delivered input, as arrays (samples, ...).

        Returns
        -------
        dict
            ``true`` and ``seen`` (samples, state size), ``asked`` and ``given`` (samples, 2); where the joints are
            estimated, ``deviation`` (samples, n): the filter's standard deviation of each angle.
        """
        out = {k: np.array(getattr(self, k)) for k in ("true", "seen", "asked", "given")}
        if self.estimator is not None:
            out["deviation"] = np.array(self.deviations).reshape(-1, self.n)
        return out
