"""Circular motions of the a = 0 convoy (relative equilibria) and their stability (spec §7).

With ``a = 0`` the yaw rate is a first integral. For ``omega = omega_0 != 0`` the whole convoy
turns rigidly with B0's axle on a circle of radius ``u_0/omega_0`` iff ``n ell^2 omega_0^2 <= u_0^2``
[3.31], with [3.32]–[3.33]:

    sin alpha_1 = ell omega_0/u_0,   (prod_{j<k} cos alpha_j) sin alpha_k = ell omega_0/u_0,
    cos^2 alpha_k = (u_0^2 - k ell^2 omega_0^2) / (u_0^2 - (k-1) ell^2 omega_0^2),

the sign of each ``cos alpha_k`` being free (2^n branches; at the boundary ``cos alpha_n = 0`` and
pairs of branches coincide; there a transverse eigenvalue vanishes, and such circles are reported
non-hyperbolic). Axle i moves at speed ``u_0 prod_{k<=i} cos alpha_k`` [3.15] while every
body turns at ``omega_0``, so it traces a circle of radius ``sqrt(u_0^2 - i ell^2 omega_0^2)/|omega_0|``.

**Stability** (left open by the source). Energy and omega are conserved, so on the level set
``(E, omega_0)`` — the torus field [3.26]–[3.27] at fixed ``(E, beta)`` — the circle is an
equilibrium of the n shape angles alone. The eigenvalues of that n x n Jacobian (complex step on
the implemented field) are the ones transverse to the family of circles; the family's own
direction (changing u_0, hence E) is neutral. See ``docs/findings/circles.md`` for the finding.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics import torus_field
from ..errors import NTrailerError, field_error
from ..parsing import moderate
from ..state import State, to_torus
from ..vehicle import Vehicle
from .linear import complex_step_jacobian

__all__ = ["Circle", "CircleSet", "circles", "circle_alpha", "transverse_eigenvalues"]

STABLE = "asymptotically stable within its energy level"
UNSTABLE = "unstable"
NEUTRAL = "non-hyperbolic (neutral to first order)"


@dataclass(frozen=True)
class Circle:
    """One branch of circular motion.

    Parameters
    ----------
    cos_sign : tuple of int
        The branch: the sign of each ``cos alpha_k`` [3.32].
    alpha : tuple of float
        Its shape angles.
    radius : float
        B0's axle circle.
    axle_radii : tuple of float
        Every body's axle circle.
    energy : float
        Its energy [3.17].
    eigenvalues : tuple of complex
        Transverse eigenvalues within the level set ``(E, omega_0)``.
    stability : str
        What the eigenvalues say.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> v = convoy(2, a=0.0)
    >>> c = circles(v, 2.0, 0.5).circles[0]
    >>> c.cos_sign, c.radius, c.stability
    ((1, 1), 4.0, 'asymptotically stable within its energy level')
    """

    cos_sign: tuple[int, ...]  #: sign of each cos alpha_k (0 where cos alpha_k = 0)
    alpha: tuple[float, ...]
    radius: float  #: B0's axle circle, ``|u_0 / omega_0|``
    axle_radii: tuple[float, ...]  #: every body's axle circle, i = 0..n
    energy: float
    eigenvalues: tuple[complex, ...]  #: transverse, within the level set (E, omega_0)
    stability: str

    def to_dict(self) -> dict:
        eig = [float(e.real) if abs(e.imag) < 1e-14 else [float(e.real), float(e.imag)] for e in self.eigenvalues]
        return {"cos_sign": list(self.cos_sign), "alpha": list(self.alpha), "radius": self.radius,
                "axle_radii": list(self.axle_radii), "energy": self.energy, "eigenvalues": eig,
                "stability": self.stability}


@dataclass(frozen=True)
class CircleSet:
    """Answer of :func:`circles`: whether circles exist, the least speed, and the branches.

    Parameters
    ----------
    u0, omega0 : float
        B0's speed and yaw rate.
    exists : bool
        Whether ``n ell^2 omega_0^2 <= u_0^2`` [3.31].
    min_speed : float
        The least speed with circles.
    circles : list of Circle
        The branches.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> v = convoy(2, a=0.0)
    >>> s = circles(v, 2.0, 0.5)
    >>> s.exists, round(s.min_speed, 12), len(s.circles)
    (True, 0.707106781187, 4)
    """

    u0: float
    omega0: float
    exists: bool
    min_speed: float  #: ``sqrt(n) ell |omega_0|`` [3.31]
    circles: list[Circle] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"u0": self.u0, "omega0": self.omega0, "exists": self.exists, "min_speed": self.min_speed,
                "circles": [c.to_dict() for c in self.circles]}


def circle_alpha(vehicle: Vehicle, u0: float, omega0: float, cos_sign) -> tuple[float, ...]:
    """Shape angles of the branch ``cos_sign`` from [3.32]–[3.33].

    Parameters
    ----------
    vehicle : Vehicle
        The ``a = 0`` convoy.
    u0, omega0 : float
        B0's speed and yaw rate.
    cos_sign : sequence of int
        The branch.

    Returns
    -------
    tuple of float

    Examples
    --------
    >>> from ntrailer import convoy
    >>> v = convoy(2, a=0.0)
    >>> [round(a, 6) for a in circle_alpha(v, 2.0, 0.5, (1, 1))]
    [0.25268, 0.261157]
    """
    r2 = (vehicle.ell * omega0) ** 2
    alpha, prod_c = [], 1.0
    for k, sgn in enumerate(cos_sign, start=1):
        c2 = max(0.0, (u0**2 - k * r2) / (u0**2 - (k - 1) * r2))
        c = sgn * math.sqrt(c2)
        s = vehicle.ell * omega0 / (u0 * prod_c)
        alpha.append(math.atan2(s, c))
        prod_c *= c
    return tuple(alpha)


def transverse_eigenvalues(vehicle: Vehicle, energy: float, beta: float, alpha) -> np.ndarray:
    """Eigenvalues of d(alphadot)/d(alpha) of [3.27] at fixed (E, beta): the shape dynamics on a level set.

    Parameters
    ----------
    vehicle : Vehicle
    energy, beta : float
        The level set.
    alpha : sequence of float
        The shape where the Jacobian is taken (complex steps, exact to rounding).

    Returns
    -------
    numpy.ndarray of complex, shape (n,)

    Examples
    --------
    >>> from ntrailer import convoy
    >>> v = convoy(2, a=0.0)
    >>> c = circles(v, 2.0, 0.5).circles[0]
    >>> from ntrailer import State, to_torus
    >>> t = to_torus(v, State(2.0, 0.5, list(c.alpha)))
    >>> bool(np.all(transverse_eigenvalues(v, t.energy, t.beta, c.alpha).real < 0))   # the stable branch
    True
    """
    p = vehicle.source_params

    def f(X):
        return torus_field(beta, X, energy, p)[1]

    return np.linalg.eigvals(complex_step_jacobian(f, np.asarray(alpha, dtype=float)))


def _stability(eig: np.ndarray, scale: float) -> str:
    re = np.real(eig)
    if np.any(re > 1e-9 * scale):
        return UNSTABLE
    if np.all(re < -1e-9 * scale):
        return STABLE
    return NEUTRAL


def circles(vehicle: Vehicle, u0: float, omega0: float, *, physical_only: bool = False) -> CircleSet:
    """Circular motions [3.31]–[3.33] of the ``a = 0`` convoy with B0's speed ``u0`` and yaw rate ``omega0``.

    Parameters
    ----------
    vehicle : Vehicle
        The source's vehicle with ``a = 0``.
    u0, omega0 : float
        B0's speed and yaw rate.
    physical_only : bool
        Only the branch with every ``cos alpha_k > 0``.

    Returns
    -------
    CircleSet

    Raises
    ------
    NTrailerError
        ``a != 0`` or a vehicle not of the source's form.

    Examples
    --------
    >>> from ntrailer import one_trailer
    >>> cs = circles(one_trailer(), 2.0, 1.0)
    >>> cs.exists, [c.stability for c in cs.circles]
    (True, ['asymptotically stable within its energy level', 'unstable'])
    >>> circles(one_trailer(), 0.5, 1.0).min_speed
    1.0
    """
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a ntrailer.Vehicle")
    u0, omega0 = moderate("u0", u0), moderate("omega0", omega0)
    vehicle.require_source("circles (spec §7: a = 0 and identical trailers hitched on the axle)")
    if vehicle.a != 0:
        raise field_error("a", vehicle.a, "0 for circular motions (with a != 0 the yaw rate is not conserved "
                          "and every motion tends to an equilibrium of spec §6)")
    if omega0 == 0:
        raise field_error("omega0", omega0, "!= 0 (omega_0 = 0 gives straight-line motions: see `ntrailer equilibria`)")
    if u0 == 0:
        raise field_error("u0", u0, "!= 0 (B0 must move to turn on a circle)")
    n = vehicle.n
    if n > 12 and not physical_only:
        raise NTrailerError(f"`n` = {n} has 2^{n} = {2 ** n:,} branches of circles; pass `physical_only=True` "
                            "beyond n = 12")
    min_speed = math.sqrt(n) * vehicle.ell * abs(omega0)
    r2 = (vehicle.ell * omega0) ** 2
    exists = n * r2 <= u0**2
    out = CircleSet(u0=float(u0), omega0=float(omega0), exists=exists, min_speed=min_speed)
    if not exists:
        return out
    boundary = n >= 1 and n * r2 == u0**2
    signs = [(1,) * n] if physical_only else list(itertools.product((1, -1), repeat=n))
    if boundary:
        signs = sorted({s[:-1] + (0,) for s in signs}, reverse=True)
    radii = tuple(math.sqrt(max(0.0, u0**2 - i * r2)) / abs(omega0) for i in range(n + 1))
    for sgn in signs:
        alpha = circle_alpha(vehicle, u0, omega0, [s if s else 1 for s in sgn])
        torus = to_torus(vehicle, State(u0, omega0, alpha))  # E [3.17] and beta [3.25]
        E, beta = torus.energy, torus.beta
        eig = transverse_eigenvalues(vehicle, E, beta, alpha) if n else np.array([])
        scale = abs(u0) / vehicle.ell
        eig = eig[np.argsort(-np.real(eig))] if n else eig
        out.circles.append(Circle(cos_sign=tuple(sgn), alpha=alpha, radius=abs(u0 / omega0), axle_radii=radii,
                                  energy=E, eigenvalues=tuple(complex(e) for e in eig),
                                  stability=NEUTRAL if boundary or not n else _stability(eig, scale)))
    return out
