"""The time law ``s(t)``: how far along its path (arc length) the last axle is at time ``t``.

The speed ``sdot`` rises from rest to the cruise speed ``V`` over the first ``ramp`` fraction of the
duration, cruises, and falls back to rest over the last ``ramp`` fraction. Each ramp is the degree-7
smooth step ``R(x) = 35 x^4 - 84 x^5 + 70 x^6 - 20 x^7`` (``R(0) = 0``, ``R(1) = 1``, its first three
derivatives zero at both ends), so ``sdot`` is ``C^3`` and the forces, which need ``sddot``, are
smooth. ``R(x) + R(1 - x) = 1`` makes each ramp cover ``V t_ramp / 2``: the length is
``L = V (T - t_ramp)``. With ``ramp = 0`` the speed is ``V`` throughout (the motion starts moving).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import field_error
from ..parsing import moderate, real

#: A maneuver's sizes, speeds and durations are within [1/PLAN_SCALE, PLAN_SCALE]: its forces grow as
#: speed^2 / radius and their power as speed^3 / radius, which must fit in a float.
PLAN_SCALE = 1e30

__all__ = ["TimeLaw", "time_law"]


def _R(x):
    return x**4 * (35 + x * (-84 + x * (70 - 20 * x)))


def _dR(x):
    return 140 * x**3 * (1 - x) ** 3


def _intR(x):  # int_0^x R
    return x**5 * (7 + x * (-14 + x * (10 - 2.5 * x)))


@dataclass(frozen=True)
class TimeLaw:
    """Arc length ``s(t)`` over ``[0, duration]``: ``length`` in all, ramps of ``ramp * duration`` at each end.

    Parameters
    ----------
    length : float
        The arc length covered.
    duration : float
        How long it takes.
    ramp : float
        Fraction of the duration spent speeding up from rest, and again slowing to rest (0: constant speed).

    Examples
    --------
    >>> law = TimeLaw(length=30.0, duration=40.0, ramp=0.25)
    >>> law.speed, [float(v) for v in law(np.array([0.0, 20.0, 40.0]))[1]]
    (1.0, [0.0, 1.0, 0.0])
    """

    length: float
    duration: float
    ramp: float = 0.25

    @property
    def speed(self) -> float:
        """The cruise speed ``V = L / (T (1 - ramp))``."""
        return self.length / (self.duration * (1 - self.ramp))

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(s, sdot, sddot)`` at the times ``t`` (clipped to ``[0, duration]``)."""
        T, V = self.duration, self.speed
        t = np.clip(np.asarray(t, dtype=float), 0.0, T)
        if self.ramp == 0:
            return V * t, np.full_like(t, V), np.zeros_like(t)
        ta = self.ramp * T
        up, down = np.clip(t / ta, 0, 1), np.clip((T - t) / ta, 0, 1)
        s = np.where(t <= ta, V * ta * _intR(up), V * (0.5 * ta + (t - ta)))
        s = np.where(t >= T - ta, self.length - V * ta * _intR(down), s)
        sdot = V * np.minimum(_R(up), _R(down))
        sddot = V * np.where(t < ta, _dR(up) / ta, np.where(t > T - ta, -_dR(down) / ta, 0.0))
        return s, sdot, sddot

    def breaks(self) -> tuple[float, ...]:
        """Times inside the run where the law's speed is not smooth: the ramps' ends."""
        ta, T = self.ramp * self.duration, self.duration
        return tuple(sorted({ta, T - ta} - {0.0, T})) if self.ramp else ()

    def inverse(self, s: np.ndarray) -> np.ndarray:
        """The times at which the arc length is ``s`` (bisection; ``s(t)`` increases strictly inside the run)."""
        s = np.asarray(s, dtype=float)
        lo, hi = np.zeros_like(s), np.full_like(s, self.duration)
        for _ in range(64):
            mid = 0.5 * (lo + hi)
            below = self(mid)[0] < s
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return 0.5 * (lo + hi)


def time_law(length: float, *, speed: float | None = None, duration: float | None = None,
             ramp: float = 0.25) -> TimeLaw:
    """The time law over ``length`` at a cruise ``speed`` or over a ``duration`` (one of the two; default speed 1).

    Parameters
    ----------
    length : float
        The path's arc length.
    speed, duration : float, optional
        The cruise speed (> 0) or the duration (> 0); not both.
    ramp : float
        Fraction of the duration spent speeding up, and again slowing down (0 to 0.5).

    Returns
    -------
    TimeLaw

    Raises
    ------
    NTrailerError
        Both of speed and duration, a non-positive one, or a ramp outside [0, 0.5].

    Examples
    --------
    >>> time_law(30.0, speed=2.0, ramp=0.25).duration      # 30 / (2 (1 - 0.25))
    20.0
    """
    ramp = real("ramp", ramp)
    if not 0 <= ramp <= 0.5:
        raise field_error("ramp", ramp, "in [0, 0.5] (the fraction of the duration spent speeding up, and again "
                          "slowing down)")
    if speed is not None and duration is not None:
        raise field_error("duration", duration, "not given together with `speed` (one fixes the other)")
    if duration is None:
        v = 1.0 if speed is None else moderate("speed", speed, scale=PLAN_SCALE)
        if v <= 0:
            raise field_error("speed", v, "> 0 (the cruise speed; the direction is set by `direction`)")
        duration = length / (v * (1 - ramp))
    else:
        duration = moderate("duration", duration, scale=PLAN_SCALE)
        if duration <= 0:
            raise field_error("duration", duration, "> 0")
    return TimeLaw(float(length), float(duration), ramp)
