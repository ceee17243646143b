"""The one-trailer convoy with a = 0 (spec §8): regimes, period, rotation and planar motion.

With n = 1 and a = 0 the yaw rate ``omega_0`` is conserved and, for fixed energy ``E``, the
motion lies on the invariant circle ``u = sqrt((2E - J0 omega_0^2)/R(alpha))`` [3.37] (u > 0:
the convoy moving forward), along which ``alphadot = omega_0 - u sin(alpha)/ell`` [3.38].
The critical energy is ``E_c = (J0 + J + M ell^2) omega_0^2 / 2``:

* ``J0 omega_0^2/2 <= E < E_c``: ``periodic`` — alpha turns round with period [3.40];
  after each period B0 is rotated by ``delta_theta = omega_0 T`` and translated by
  ``delta_xy = int_0^T u e^{i omega_0 t} dt`` (starting at alpha = 0, theta = 0, at the origin);
* ``E = E_c`` (to a relative tolerance :data:`HOMOCLINIC_RTOL`): ``homoclinic`` — one equilibrium
  ``alpha = pi/2``, ``u = ell omega_0``;
* ``E > E_c``: ``asymptotic`` — equilibria ``alpha^(1) < pi/2 < alpha^(2)`` of [3.41] with speeds
  [3.42]; alpha tends to ``alpha^(1)`` forward in time and to ``alpha^(2)`` backward, and B0 to a
  circle of radius ``ell / sin alpha^(1)``.

Negative ``omega_0`` is the mirror image (x, y, theta, alpha, omega) -> (x, -y, -theta, -alpha, -omega):
the same regimes, ``alpha`` and ``delta_theta`` change sign, ``delta_xy`` is conjugated.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Callable, ClassVar

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from ..dynamics import inertia_R
from ..engines import get_engine
from ..errors import NTrailerError, field_error
from ..parsing import moderate
from ..records import Record
from ..vehicle import Vehicle

__all__ = ["OneTrailer", "Periodic", "Converging", "Homoclinic", "Asymptotic", "KEYS", "one_trailer_analysis",
           "critical_energy", "period_quadrature", "period_event", "energy_for_rotation_number", "one_period", "f_level",
           "HOMOCLINIC_RTOL", "PhysicalAssumptionWarning"]

#: ``|E - E_c| <= HOMOCLINIC_RTOL * E_c`` counts as the homoclinic level.
HOMOCLINIC_RTOL = 1e-12
#: A rotation number within this of p/q (q <= MAX_Q) is called rational.
RATIONAL_TOL = 1e-9
MAX_Q = 64


class PhysicalAssumptionWarning(UserWarning):
    """[3.35] J < m ell^2 fails for this vehicle.

    Examples
    --------
    >>> import warnings
    >>> from ntrailer import one_trailer
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     r = one_trailer_analysis(one_trailer(J=2.0), 0.5, 1.0)
    >>> [w.category.__name__ for w in caught], r.warning[:24]
    (['PhysicalAssumptionWarning'], '[3.35] J < m ell^2 fails')
    """


@dataclass(frozen=True, eq=False, kw_only=True)
class OneTrailer(Record):
    """What :func:`one_trailer_analysis` returns: one frozen type per regime of spec §8.

    A :class:`Periodic`, :class:`Homoclinic` or :class:`Asymptotic`, each with only the fields its
    regime has. As a mapping (and in :meth:`to_dict`, the CLI's JSON) every regime lists the same
    keys, :data:`KEYS`, ``None`` where a field does not apply, so a reader of the JSON finds the same
    schema whatever the regime.

    Parameters
    ----------
    E, omega0, E_c : float
        The energy, the yaw rate and the critical energy (spec §8).
    warning : str, optional
        Set when [3.35] fails for the vehicle.

    Attributes
    ----------
    regime : str
        ``periodic`` (E < E_c), ``homoclinic`` (E = E_c) or ``asymptotic`` (E > E_c).

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> v = one_trailer()                      # M = 1, J0 = 0.5, a = 0, m = 1, J = 0.2, ell = 1
    >>> r = one_trailer_analysis(v, 0.6, 1.0)
    >>> type(r).__name__, r.regime, round(r.E_c, 12), round(r.period, 6)
    ('Periodic', 'periodic', 0.85, 9.215338)
    >>> r["alpha_eq"] is None, hasattr(r, "alpha_eq")    # the key is there; the attribute is not
    (True, False)
    """

    E: float
    omega0: float
    E_c: float
    warning: str | None = None
    regime: ClassVar[str] = ""

    @classmethod
    def _keys(cls) -> tuple[str, ...]:
        return KEYS

    def __getitem__(self, key: str):
        if key not in KEYS:
            raise KeyError(key)
        return getattr(self, key, None)

    def to_dict(self) -> dict:
        d = {k: self[k] for k in KEYS}
        for k in ("delta_xy", "annulus", "rotation_center"):
            if d[k] is not None:
                d[k] = list(d[k])
        return d


@dataclass(frozen=True, eq=False, kw_only=True)
class Periodic(OneTrailer):
    """The periodic regime, ``J0 omega_0^2/2 <= E < E_c``: alpha turns round with period [3.40].

    Parameters
    ----------
    E, omega0, E_c, warning
        As for :class:`OneTrailer`.
    period, period_event : float
        The period by quadrature of [3.40] and by heyoka's event detection.
    rotation_number, delta_theta : float
        B0's turn over one period, ``delta_theta = omega_0 T``, in turns and in radians.
    delta_xy : tuple of float
        B0's displacement over one period (from alpha = 0, theta = 0, at the origin).
    motion : str
        The planar motion: ``periodic``, ``quasi-periodic`` (in an annulus) or ``unbounded drift``.
    periods_to_close : int, optional
        Periods until the planar motion closes (None: it does not close).
    rotation_center, annulus : tuple of float, optional
        The centre of the per-period rotation and the radii between which B0 stays (None when the
        rotation number is an integer).

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> r = one_trailer_analysis(one_trailer(), 0.6, 1.0)
    >>> r.motion, r.periods_to_close, round(r.rotation_number, 6)     # 22/15 turns a period
    ('periodic', 15, 1.466667)
    """

    regime: ClassVar[str] = "periodic"
    period: float
    period_event: float
    rotation_number: float
    delta_theta: float
    delta_xy: tuple[float, float]
    motion: str
    periods_to_close: int | None = None
    rotation_center: tuple[float, float] | None = None
    annulus: tuple[float, float] | None = None


@dataclass(frozen=True, eq=False, kw_only=True)
class Converging(OneTrailer):
    """The regimes with equilibria on the level, ``E >= E_c``: :class:`Homoclinic` and :class:`Asymptotic`.

    Parameters
    ----------
    E, omega0, E_c, warning
        As for :class:`OneTrailer`.
    alpha_eq : list of float
        The equilibria on the invariant circle [3.41].
    u_eq : list of float
        Their speeds [3.42].
    stability : list of str
        Each one's stability.
    limit_radius : float
        The radius of the circle B0 tends to.

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> isinstance(one_trailer_analysis(one_trailer(), 2.0, 1.0), Converging)
    True
    """

    alpha_eq: list[float]
    u_eq: list[float]
    stability: list[str]
    limit_radius: float


@dataclass(frozen=True, eq=False, kw_only=True)
class Homoclinic(Converging):
    """The homoclinic level ``E = E_c``: one equilibrium ``alpha = pi/2``, ``u = ell omega_0``.

    Parameters
    ----------
    E, omega0, E_c, warning, alpha_eq, u_eq, stability, limit_radius
        As for :class:`Converging`.

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> r = one_trailer_analysis(one_trailer(), 0.85, 1.0)
    >>> r.regime, round(r.alpha_eq[0], 12), r.limit_radius
    ('homoclinic', 1.570796326795, 1.0)
    """

    regime: ClassVar[str] = "homoclinic"


@dataclass(frozen=True, eq=False, kw_only=True)
class Asymptotic(Converging):
    """The asymptotic regime ``E > E_c``: alpha tends to ``alpha^(1)`` forward in time, to ``alpha^(2)`` backward.

    Parameters
    ----------
    E, omega0, E_c, warning, alpha_eq, u_eq, stability, limit_radius
        As for :class:`Converging`; ``alpha_eq = [alpha^(1), alpha^(2)]`` of [3.41] with speeds
        [3.42], and B0 tends to a circle of radius ``ell / sin alpha^(1)``.

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> r = one_trailer_analysis(one_trailer(), 2.0, 1.0)
    >>> r.regime, r.stability
    ('asymptotic', ['asymptotically stable', 'unstable'])
    """

    regime: ClassVar[str] = "asymptotic"


#: The keys every regime lists as a mapping and in its JSON form, in this order.
KEYS = ("E", "omega0", "E_c", "regime", "period", "period_event", "rotation_number", "delta_theta", "delta_xy",
        "motion", "periods_to_close", "rotation_center", "annulus", "alpha_eq", "u_eq", "stability", "limit_radius",
        "warning")


def _check(vehicle: Vehicle, E: float, omega0: float) -> None:
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a ntrailer.Vehicle")
    if vehicle.n != 1:
        raise field_error("n", vehicle.n, "1 for the one-trailer analysis (spec §8)")
    vehicle.require_source("the one-trailer analysis (spec §8: a = 0, the trailer hitched on the axle)")
    if vehicle.a != 0:
        raise field_error("a", vehicle.a, "0 for the one-trailer analysis (spec §8: omega is conserved only when a = 0)")
    E, omega0 = moderate("energy", E), moderate("omega0", omega0)
    if omega0 == 0:
        raise field_error("omega0", omega0, "!= 0 (with omega_0 = 0 the convoy tends to a straight line)")
    Emin = 0.5 * vehicle.J0 * omega0**2
    if E < Emin:
        raise field_error("energy", E, f">= J0 omega0^2 / 2 = {Emin!r} (the rotational energy alone)")


def critical_energy(vehicle: Vehicle, omega0: float) -> float:
    """``E_c = (J0 + J + M ell^2) omega_0^2 / 2`` [3.39]: below it the periodic regime, above it the asymptotic.

    Parameters
    ----------
    vehicle : Vehicle
    omega0 : float

    Returns
    -------
    float

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> v = one_trailer()                      # M = 1, J0 = 0.5, a = 0, m = 1, J = 0.2, ell = 1
    >>> critical_energy(v, 1.0)               # (0.5 + 0.2 + 1) / 2
    0.85
    """
    return 0.5 * (vehicle.J0 + vehicle.J + vehicle.M * vehicle.ell**2) * omega0**2


def _R(vehicle: Vehicle, alpha):
    return inertia_R(np.asarray(alpha, dtype=float)[..., None], vehicle.source_params)


def circle_speed(vehicle: Vehicle, E: float, omega0: float, alpha):
    """``u = sqrt((2E - J0 omega_0^2) / R(alpha))`` on the invariant circle [3.37] (u > 0 branch);
    ``alpha`` a number or an array."""
    return np.sqrt((2 * E - vehicle.J0 * omega0**2) / _R(vehicle, alpha))


def f_level(vehicle: Vehicle, E: float, omega0: float) -> tuple[Callable[[Any], Any], float]:
    """``f(alpha) = sin^2 alpha / R(alpha)`` and the level ``ell^2 omega_0^2 / (2E - J0 omega_0^2)`` of [3.41].

    Parameters
    ----------
    vehicle : Vehicle
        One trailer, ``a = 0``.
    E : float
        The energy (below ``E_c``: the periodic regime).
    omega0 : float
        B0's yaw rate (a first integral when ``a = 0``).

    Returns
    -------
    f : callable
    level : float
        Where ``f`` meets the level are the asymptotic regime's equilibria.

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> v = one_trailer()                      # M = 1, J0 = 0.5, a = 0, m = 1, J = 0.2, ell = 1
    >>> f, level = f_level(v, 0.9, 1.0)
    >>> round(level, 6), float(f(0.0))
    (0.769231, 0.0)
    """
    def f(alpha):
        return np.sin(alpha) ** 2 / _R(vehicle, alpha)

    return f, vehicle.ell**2 * omega0**2 / (2 * E - vehicle.J0 * omega0**2)


def period_quadrature(vehicle: Vehicle, E: float, omega0: float) -> float:
    """``T(E)`` of [3.40] by adaptive quadrature (any sign of omega_0: ``int dalpha / |alphadot|``).

    The denominator ``ell w sqrt(R) - K sin(alpha)`` (``w = |omega_0|``, ``K^2 = 2E - J0 w^2``) nearly
    cancels at alpha = pi/2 when E is close to E_c; it is evaluated as
    ``D / (ell w sqrt(R) + K sin(alpha))`` with, from R = M + m cos^2 + (J/ell^2) sin^2 (spec §8),
    ``D = ell^2 w^2 R - K^2 sin^2 = 2 (E_c - E) + cos^2(alpha) (w^2 (m ell^2 - J) + K^2)``, which has
    no cancellation.

    Parameters
    ----------
    vehicle : Vehicle
        One trailer, ``a = 0``.
    E : float
        The energy (below ``E_c``: the periodic regime).
    omega0 : float
        B0's yaw rate (a first integral when ``a = 0``).

    Returns
    -------
    float

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> round(period_quadrature(one_trailer(), 0.6, 1.0), 6)
    9.215338
    """
    w, ell = abs(omega0), vehicle.ell
    K2 = 2 * E - vehicle.J0 * omega0**2
    K = math.sqrt(K2)
    gap = 2 * (critical_energy(vehicle, omega0) - E)
    coef = w**2 * (vehicle.m * ell**2 - vehicle.J) + K2

    def integrand(a):
        sR = math.sqrt(float(_R(vehicle, a)))
        D = gap + math.cos(a) ** 2 * coef
        return ell * sR * (ell * w * sR + K * math.sin(a)) / D

    # the integrand peaks at pi/2, with width ~ sqrt(1 - E/E_c): split there on a geometric ladder
    h = math.pi / 2
    ladder = [h - d for d in (0.5, 0.1, 1e-2, 1e-3, 1e-4)] + [h] + [h + d for d in (1e-4, 1e-3, 1e-2, 0.1, 0.5)]
    edges = [0.0, *ladder, math.pi, 2 * math.pi]
    val = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        v, _ = quad(integrand, lo, hi, epsabs=0, epsrel=1e-13, limit=500)
        val += v
    return val


def _start(vehicle: Vehicle, E: float, omega0: float) -> np.ndarray:
    u0 = float(circle_speed(vehicle, E, omega0, 0.0))
    return np.array([u0, omega0, 0.0, 0.0, 0.0, 0.0])


def period_event(vehicle: Vehicle, E: float, omega0: float, t_max: float = 1e6):
    """Integrate [3.34] from alpha = 0 until alpha = +-2 pi (heyoka event); return (T, state at T): the period [3.40].

    Parameters
    ----------
    vehicle : Vehicle
        One trailer, ``a = 0``.
    E : float
        The energy (below ``E_c``: the periodic regime).
    omega0 : float
        B0's yaw rate (a first integral when ``a = 0``).
    t_max : float
        Give up after this long.

    Returns
    -------
    T : float
    state : numpy.ndarray, shape (6,)

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> v = one_trailer()                      # M = 1, J0 = 0.5, a = 0, m = 1, J = 0.2, ell = 1
    >>> T, state = period_event(v, 0.6, 1.0)
    >>> round(T, 6) == round(period_quadrature(v, 0.6, 1.0), 6)    # the event agrees with the quadrature
    True
    """
    return get_engine("heyoka").until_event(vehicle, _start(vehicle, E, omega0), "alpha_1",
                                            math.copysign(2 * math.pi, omega0), t_max)


def one_period(vehicle: Vehicle, E: float, omega0: float, T: float, periods: int = 1, samples: int = 2000):
    """Times and states ``(samples, 6)`` of [3.34] over ``periods`` periods [3.40] from alpha = 0 at the origin (heyoka).

    Parameters
    ----------
    vehicle : Vehicle
        One trailer, ``a = 0``.
    E : float
        The energy (below ``E_c``: the periodic regime).
    omega0 : float
        B0's yaw rate (a first integral when ``a = 0``).
    T : float
        The period.
    periods, samples : int
        How many periods, and samples over them.

    Returns
    -------
    times : numpy.ndarray, shape (samples,)
    states : numpy.ndarray, shape (samples, 6)

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> v = one_trailer()                      # M = 1, J0 = 0.5, a = 0, m = 1, J = 0.2, ell = 1
    >>> t, Y = one_period(v, 0.6, 1.0, period_quadrature(v, 0.6, 1.0), samples=5)
    >>> Y.shape, round(float(abs(Y[-1, 2])), 6)   # alpha has turned once round
    ((5, 6), 6.283185)
    """
    eng = get_engine("heyoka")
    grid = np.linspace(0.0, periods * T, samples)
    return grid, eng.integrate(vehicle, _start(vehicle, E, omega0), grid, eng.default_tol).states


def _rational(rho: float) -> Fraction | None:
    fr = Fraction(rho).limit_denominator(MAX_Q)
    return fr if abs(float(fr) - rho) < RATIONAL_TOL else None


def one_trailer_analysis(vehicle: Vehicle, energy: float, omega0: float, *, annulus_samples: int = 4000) -> OneTrailer:
    """The regime and its quantities for a one-trailer convoy with a = 0 (spec §8).

    Parameters
    ----------
    vehicle : Vehicle
        One trailer, ``a = 0``.
    energy, omega0 : float
        The energy and B0's yaw rate.
    annulus_samples : int
        Samples of the planar motion used to measure its annulus.

    Returns
    -------
    Periodic, Homoclinic or Asymptotic
        The regime's :class:`OneTrailer`.

    Raises
    ------
    NTrailerError
        Not one trailer, ``a != 0``, or an energy the yaw rate does not allow.

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> v = one_trailer()
    >>> r = one_trailer_analysis(v, 0.9 * 0.85, 1.0)   # E_c = 0.85 for these parameters
    >>> r.regime, round(r.E_c, 12)
    ('periodic', 0.85)
    >>> one_trailer_analysis(v, 2.0, 1.0).regime
    'asymptotic'
    """
    _check(vehicle, energy, omega0)
    E, w, ell = float(energy), float(omega0), vehicle.ell
    level = {"E": E, "omega0": w, "E_c": critical_energy(vehicle, w), "warning": None}
    Ec = level["E_c"]
    if not vehicle.J < vehicle.m * ell**2:
        level["warning"] = (
            f"[3.35] J < m ell^2 fails (J = {vehicle.J}, m ell^2 = {vehicle.m * ell**2}): the regimes, periods "
            "and equilibria computed here do not use it, but the source's picture of the speed along the "
            "invariant circles no longer follows (R(alpha) = M + m + (J/ell^2 - m) sin^2 alpha then grows "
            "towards alpha = pi/2, so u is smallest, not largest, when the trailer is perpendicular)")
        warnings.warn(level["warning"], PhysicalAssumptionWarning, stacklevel=2)
    sgn = 1.0 if w > 0 else -1.0
    if abs(E - Ec) <= HOMOCLINIC_RTOL * Ec:
        return Homoclinic(**level, alpha_eq=[sgn * math.pi / 2], u_eq=[ell * abs(w)],
                          stability=["non-hyperbolic (homoclinic)"], limit_radius=ell)
    if E > Ec:
        f, lev = f_level(vehicle, E, w)
        g = lambda a: float(f(a)) - lev  # noqa: E731
        if not (g(0.0) * g(math.pi / 2) < 0 and g(math.pi / 2) * g(math.pi) < 0):
            raise NTrailerError(f"the two equilibria of E = {E:.6g}, omega0 = {w:.6g} lie closer to alpha = 0 and pi "
                                f"than a float resolves (E / E_c = {E / Ec:.3g}): the yaw rate is too small next to "
                                "the energy for their angles to be computed; give a larger omega0 or a smaller energy",
                                field="omega0", value=w, allowed=f"an omega0 whose equilibria a float resolves (here E_c = {Ec:.3g})")
        a1 = brentq(g, 0.0, math.pi / 2, xtol=1e-15, rtol=1e-15)
        a2 = brentq(g, math.pi / 2, math.pi, xtol=1e-15, rtol=1e-15)
        return Asymptotic(**level, alpha_eq=[sgn * a1, sgn * a2],
                          u_eq=[abs(w) * ell / math.sin(a1), abs(w) * ell / math.sin(a2)],  # [3.42]
                          stability=["asymptotically stable", "unstable"], limit_radius=ell / math.sin(a1))
    T = period_quadrature(vehicle, E, w)
    T_ev, end = period_event(vehicle, E, w)
    dtheta = w * T
    dz = complex(end[3], end[4])
    turn = {"period": T, "period_event": T_ev, "delta_theta": dtheta, "rotation_number": dtheta / (2 * math.pi),
            "delta_xy": (dz.real, dz.imag)}
    fr = _rational(abs(turn["rotation_number"]))
    if fr is not None and fr.denominator == 1:
        closes = abs(dz) <= 1e-9 * ell
        return Periodic(**level, **turn, motion="periodic" if closes else "unbounded drift",
                        periods_to_close=1 if closes else None)
    rot = complex(math.cos(dtheta), math.sin(dtheta))
    c = dz / (1 - rot)
    _, states = one_period(vehicle, E, w, T, samples=annulus_samples)
    r = np.abs(states[:, 3] + 1j * states[:, 4] - c)
    return Periodic(**level, **turn, motion="quasi-periodic" if fr is None else "periodic",
                    periods_to_close=None if fr is None else fr.denominator, rotation_center=(c.real, c.imag),
                    annulus=(float(r.min()), float(r.max())))


def energy_for_rotation_number(vehicle: Vehicle, omega0: float, rho: float) -> float:
    """The energy in the periodic regime (spec §8) whose rotation number ``|delta_theta| / 2 pi`` equals ``rho`` (> 1).

    Parameters
    ----------
    vehicle : Vehicle
    omega0 : float
    rho : float
        The rotation number wanted.

    Returns
    -------
    float

    Raises
    ------
    NTrailerError
        When ``rho`` is not > 1, or is too large to be reached below E_c in floating point.

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> v = one_trailer()                      # M = 1, J0 = 0.5, a = 0, m = 1, J = 0.2, ell = 1
    >>> round(energy_for_rotation_number(v, 1.0, 1.5), 6)
    0.61246
    """
    if not rho > 1:
        raise field_error("rho", rho, "> 1 (the rotation number is 1 at E = J0 omega0^2/2 and grows to infinity at E_c)")
    Emin, Ec = 0.5 * vehicle.J0 * omega0**2, critical_energy(vehicle, omega0)
    g = lambda E: abs(omega0) * period_quadrature(vehicle, E, omega0) / (2 * math.pi) - rho  # noqa: E731
    hi = Ec * (1 - 1e-3)
    while g(hi) < 0:
        hi = Ec - (Ec - hi) / 10
        if Ec - hi < 1e-14 * Ec:
            raise NTrailerError(f"rotation number {rho} is too large to reach below E_c")
    return brentq(g, Emin, hi, xtol=1e-15, rtol=1e-15)
