"""Equilibria on an energy level and their stability (spec §6, [3.28]–[3.30]).

On the level ``E > 0`` the torus field [3.26]–[3.27] vanishes exactly at ``omega = 0``,
``sin alpha_k = 0``, ``u = sigma_0 sqrt(2E/(M + n m))``: 2^{n+1} points labelled by
``sigma_0 = sign u`` and ``sigma_k = cos alpha_k = +-1`` [3.30]. The Jacobian there is lower
triangular with eigenvalues

    lambda_0 = -(M a/(J0 + M a^2)) V sigma_0,   lambda_k = -(V/ell) prod_{j=0}^{k} sigma_j,
    V = sqrt(2E/(M + n m)).

Every eigenvalue is also computed from a complex-step Jacobian of the implemented torus field (the
source's vehicle) or of the general field (every other convoy); the two must agree.

**General convoys** (spec §11): straight-line motions (``omega = 0``, ``alpha_k`` in ``{0, pi}``) are
equilibria of every convoy; on the level ``E`` their speed is ``V = sqrt(2E / MM_11(alpha))`` and the
eigenvalues on the level are those of the ``(omega, alpha)`` block of the general field's Jacobian
(the speed's column vanishes: every speed is an equilibrium). The closed form extends to on-axle
convoys whose trailers have their centres of mass on their axles (any masses, inertias and
drawbars): ``MM`` is then diagonal, the Jacobian stays lower triangular, and

    lambda_0 = -(m_0 a_0 / (J_0 + m_0 a_0^2)) V sigma_0,   lambda_k = -(V / l_k) prod_{j=0}^{k} sigma_j,
    V = sqrt(2E / (m_0 + m_1 + ... + m_n)),

(the trailers' inertias do not enter). With off-axle hitches or trailers' centres of mass off their
axles ``omega`` couples to the shape and only the numerical eigenvalues are reported.

**Sign of a** (the source takes a > 0; the formulas above hold for any a):

* ``a > 0``: one stable node, ``sigma = (+1, +1, ..., +1)`` (moving forward, unfolded), one unstable
  node ``(-1, +1, ..., +1)`` (reversing); every other equilibrium is a saddle.
* ``a < 0``: ``lambda_0`` changes sign, so both physical equilibria (``sigma_k = +1``) are saddles;
  the nodes move to the folded, non-physical configurations ``(-1, -1, +1, ..., +1)`` (stable) and
  ``(+1, -1, +1, ..., +1)`` (unstable).
* ``a = 0``: ``lambda_0 = 0`` (omega is conserved): no equilibrium is hyperbolic. They are not
  isolated on the level either: they are the ``omega_0 = 0`` members of the families of relative
  equilibria (circles, :mod:`ntrailer.analysis.circles`). They are reported as ``non-hyperbolic``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from .. import mechanics
from ..dynamics import torus_field
from ..errors import NTrailerError, field_error
from ..parsing import moderate
from ..vehicle import Vehicle
from .linear import classify, complex_step_jacobian

#: The widest spread of a vehicle's nonzero lengths (drawbars, centres of mass, hitch offsets) over which the
#: field's Jacobian keeps the digits the closed-form check needs (``equilibria --ell 1e-20`` beside a = 0.4 loses
#: them: the closed form's 7e19 against 5e26).
LENGTH_SPREAD = 1e6

__all__ = ["Equilibrium", "equilibria", "iter_equilibria", "MAX_LISTED_N", "closed_form_eigenvalues", "closed_form_applies"]

#: Up to this n all 2^{n+1} equilibria are listed by default; beyond, ask for physical ones or stream.
MAX_LISTED_N = 12


@dataclass(frozen=True)
class Equilibrium:
    """One equilibrium [3.28] with its labels [3.30] and linear stability.

    Parameters
    ----------
    sigma : tuple of int
        The labels ``(sigma_0, sigma_1..sigma_n)`` [3.30]: the sign of ``u`` and of every ``cos alpha_k``.
    u, omega : float
        B0's speed (``±sqrt(2E/R)``) and yaw rate (0).
    alpha : tuple of float
        Every shape angle (0 or pi).
    beta : float
        The torus angle (0 or pi).
    eigenvalues, eigenvalues_numerical : tuple of float
        In closed form (spec §6) and of the complex-step Jacobian of the torus field.
    kind : str
        ``stable node``, ``unstable node``, ``saddle`` or ``non-hyperbolic``.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> e = equilibria(convoy(1), 1.0)[0]
    >>> e.sigma, e.alpha, e.physical, e.kind         # forward, unfolded: the stable node when a > 0
    ((1, 1), (0.0,), True, 'stable node')
    """

    sigma: tuple[int, ...]  #: (sigma_0, sigma_1..sigma_n)
    u: float
    omega: float
    alpha: tuple[float, ...]
    beta: float  #: torus angle: 0 (sigma_0 = +1) or pi
    eigenvalues: tuple[float, ...]  #: closed form, order lambda_0..lambda_n (or the numerical ones' real parts)
    eigenvalues_numerical: tuple[float, ...]  #: of the complex-step Jacobian (its diagonal where triangular)
    kind: str

    @property
    def physical(self) -> bool:
        """No body folded onto the previous one (sigma_1 = ... = sigma_n = +1)."""
        return all(s == 1 for s in self.sigma[1:])

    def to_dict(self) -> dict:
        return {"sigma": list(self.sigma), "u": self.u, "omega": self.omega, "alpha": list(self.alpha),
                "eigenvalues": list(self.eigenvalues),
                "eigenvalues_numerical": [[v.real, v.imag] if isinstance(v, complex) else v
                                          for v in self.eigenvalues_numerical],
                "kind": self.kind}


def closed_form_applies(vehicle: Vehicle) -> bool:
    """On-axle hitches and trailers' centres of mass on their axles: the closed form of spec §6 holds.

    Parameters
    ----------
    vehicle : Vehicle

    Returns
    -------
    bool

    Examples
    --------
    >>> from ntrailer import Vehicle, convoy
    >>> closed_form_applies(convoy(2)), closed_form_applies(Vehicle(mass=[1, 1], inertia=[1, 1], com=[0, 0],
    ...                                                                drawbar=[1], hitch_offset=[0.3]))
    (True, False)
    """
    return vehicle.on_axle and not any(vehicle.com[1:])


def closed_form_eigenvalues(vehicle: Vehicle, energy: float, sigma: tuple[int, ...]) -> np.ndarray:
    """``lambda_0..lambda_n`` of spec §6 (extended to heterogeneous on-axle trailers, see the module
    docstring) for the equilibrium labelled ``sigma``.

    Parameters
    ----------
    vehicle : Vehicle
        A vehicle for which :func:`closed_form_applies`.
    energy : float
        The level (> 0).
    sigma : tuple of int
        The labels [3.30].

    Returns
    -------
    numpy.ndarray, shape (n + 1,)

    Raises
    ------
    NTrailerError
        When the vehicle is not one the closed form covers (on-axle hitches, the trailers' centres of
        mass on their axles), saying which assumption fails.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> closed_form_eigenvalues(convoy(1), 1.0, (1, 1)).round(6).tolist()   # both negative: a stable node
    [-0.709997, -0.816497]
    """
    if not closed_form_applies(vehicle):
        raise NTrailerError("the closed-form eigenvalues need on-axle hitches and trailers' centres of mass on their "
                            f"axles; {vehicle.source_failure()}", field="vehicle", value=vehicle.source_failure())
    V = math.sqrt(2 * energy / sum(vehicle.mass))
    lam0 = -(vehicle.M * vehicle.a / vehicle.I0) * V * sigma[0]
    prods = np.cumprod(sigma)
    return np.concatenate([[lam0], -(V / np.asarray(vehicle.drawbar)) * prods[1:]])


def _check(vehicle: Vehicle, energy: float) -> float:
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a ntrailer.Vehicle")
    energy = moderate("energy", energy)
    if energy <= 0:
        raise field_error("energy", energy, "> 0 (an energy level; E = 0 is the convoy at rest)")
    lengths = [abs(float(x)) for x in (*vehicle.drawbar, *vehicle.com, *vehicle.hitch_offset) if x]
    if lengths and max(lengths) > LENGTH_SPREAD * min(lengths):  # the eigenvalues' digits would be lost
        raise NTrailerError(
            f"the equilibria's eigenvalues cannot be computed to double precision for this vehicle: its lengths "
            f"(drawbars, centres of mass, hitch offsets) span {min(lengths):.3g} to {max(lengths):.3g}, more than "
            f"{LENGTH_SPREAD:g} times: rescale them", field="vehicle", value=lengths,
            allowed=f"nonzero lengths within {LENGTH_SPREAD:g} times of each other")
    return float(energy)


def _one(vehicle: Vehicle, E: float, sigma: tuple[int, ...]) -> Equilibrium:
    n = vehicle.n
    p = mechanics.parameters(vehicle)
    alpha = tuple(0.0 if s == 1 else math.pi for s in sigma[1:])
    m11 = float(mechanics.mass_matrix(np.array(alpha), p)[0])
    V = math.sqrt(2 * E / m11)
    u = sigma[0] * V
    beta = 0.0 if sigma[0] == 1 else math.pi

    if vehicle.is_source:  # the torus field [3.26]-[3.27] in (beta, alpha): vectorised, fast for 2^(n+1) points
        p6 = vehicle.source_params

        def f(X):
            bd, adot = torus_field(X[:, 0], X[:, 1:], E, p6)
            return np.concatenate([bd[:, None], adot], axis=1)

        x0 = np.array([beta, *alpha])
    else:
        def f(X):  # (omegadot, alphadot) at speed u, as functions of (omega, alpha); the expression form of the
            # field, which is analytic (the array form takes a complex step of its own, which a complex-step
            # Jacobian must not nest)
            cols = mechanics.field_expressions(u + 0 * X[:, 0], X[:, 0], [X[:, 1 + k] for k in range(n)],
                                               0 * X[:, 0], list(p), np)
            return np.stack(np.broadcast_arrays(*cols[1 : n + 2], X[:, 0]), axis=1)[:, : n + 1]

        x0 = np.array([0.0, *alpha])
    Jac = complex_step_jacobian(f, x0)
    if closed_form_applies(vehicle):
        diag = np.diag(Jac)
        closed = closed_form_eigenvalues(vehicle, E, sigma)
        scale = max(1.0, float(np.abs(closed).max()))
        if np.max(np.abs(np.tril(Jac) - Jac)) > 1e-9 * scale or np.max(np.abs(diag - closed)) > 1e-9 * scale:
            raise RuntimeError(f"closed-form and numerical eigenvalues disagree at sigma = {sigma}: {closed} vs {diag}")
        eig, num = closed, diag
    else:
        num = np.linalg.eigvals(Jac)
        num = num[np.lexsort((num.imag, num.real))]
        eig = num.real
    return Equilibrium(sigma=sigma, u=u, omega=0.0, alpha=alpha, beta=beta,
                       eigenvalues=tuple(float(v) for v in eig),
                       eigenvalues_numerical=tuple(float(complex(v).real) if abs(complex(v).imag) < 1e-12 * max(1.0, abs(v)) else
                                                   complex(v) for v in num),
                       kind=classify(num))


def iter_equilibria(vehicle: Vehicle, energy: float, *, physical_only: bool = False) -> Iterator[Equilibrium]:
    """All equilibria [3.28]–[3.30] on the level ``energy``, one at a time (memory O(n) for any n).

    Parameters
    ----------
    vehicle : Vehicle
    energy : float
        The level (> 0).
    physical_only : bool
        Only the two with every trailer unfolded (``alpha = 0``), forward and backward.

    Yields
    ------
    Equilibrium

    Examples
    --------
    >>> from ntrailer import convoy
    >>> [e.sigma for e in iter_equilibria(convoy(1), 1.0, physical_only=True)]
    [(1, 1), (-1, 1)]
    """
    E = _check(vehicle, energy)
    trailer_signs = [(1,) * vehicle.n] if physical_only else itertools.product((1, -1), repeat=vehicle.n)
    for rest in trailer_signs:
        for s0 in (1, -1):
            yield _one(vehicle, E, (s0, *rest))


def equilibria(vehicle: Vehicle, energy: float, *, physical_only: bool = False) -> list[Equilibrium]:
    """The 2^{n+1} equilibria [3.28] on the level ``energy`` (or the two physical ones).

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy (the torus route for the source's form, the general field's Jacobian otherwise).
    energy : float
        The level (> 0).
    physical_only : bool
        Only the two unfolded ones.

    Returns
    -------
    list of Equilibrium

    Raises
    ------
    NTrailerError
        ``energy <= 0``, or more than 8,192 equilibria asked for as a list.

    Above ``n = 12`` (8,192 equilibria) pass ``physical_only=True`` or use :func:`~ntrailer.analysis.iter_equilibria`.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> [e.kind for e in equilibria(convoy(1), 1.0)]
    ['stable node', 'unstable node', 'saddle', 'saddle']
    """
    if vehicle.n > MAX_LISTED_N and not physical_only:
        raise NTrailerError(
            f"`n` = {vehicle.n} has 2^{vehicle.n + 1} = {2 ** (vehicle.n + 1):,} equilibria; listing all is "
            f"allowed up to n = {MAX_LISTED_N}. Pass `physical_only=True`, or stream them "
            "with iter_equilibria (`stream=True`)"
        )
    return list(iter_equilibria(vehicle, energy, physical_only=physical_only))
