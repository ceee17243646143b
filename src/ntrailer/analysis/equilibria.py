"""Equilibria on an energy level and their stability (spec §6, [3.28]–[3.30]).

On the level ``E > 0`` the torus field [3.26]–[3.27] vanishes exactly at ``omega = 0``,
``sin alpha_k = 0``, ``u = sigma_0 sqrt(2E/(M + n m))``: 2^{n+1} points labelled by
``sigma_0 = sign u`` and ``sigma_k = cos alpha_k = +-1`` [3.30]. The Jacobian there is lower
triangular with eigenvalues

    lambda_0 = -(M a/(J0 + M a^2)) V sigma_0,   lambda_k = -(V/ell) prod_{j=0}^{k} sigma_j,
    V = sqrt(2E/(M + n m)).

Every eigenvalue is also computed from a complex-step Jacobian of the implemented torus field;
the two must agree.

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

from ..dynamics import torus_field
from ..errors import NTrailerError, field_error
from ..vehicle import Vehicle
from .linear import classify, complex_step_jacobian

__all__ = ["Equilibrium", "equilibria", "iter_equilibria", "MAX_LISTED_N", "closed_form_eigenvalues"]

#: Up to this n all 2^{n+1} equilibria are listed by default; beyond, ask for physical ones or stream.
MAX_LISTED_N = 12


@dataclass(frozen=True)
class Equilibrium:
    """One equilibrium [3.28] with its labels [3.30] and linear stability."""

    sigma: tuple[int, ...]  #: (sigma_0, sigma_1..sigma_n)
    u: float
    omega: float
    alpha: tuple[float, ...]
    beta: float  #: torus angle: 0 (sigma_0 = +1) or pi
    eigenvalues: tuple[float, ...]  #: closed form, order lambda_0..lambda_n
    eigenvalues_numerical: tuple[float, ...]  #: diagonal of the complex-step Jacobian
    kind: str

    @property
    def physical(self) -> bool:
        """No body folded onto the previous one (sigma_1 = ... = sigma_n = +1)."""
        return all(s == 1 for s in self.sigma[1:])

    def to_dict(self) -> dict:
        return {"sigma": list(self.sigma), "u": self.u, "omega": self.omega, "alpha": list(self.alpha),
                "eigenvalues": list(self.eigenvalues), "eigenvalues_numerical": list(self.eigenvalues_numerical),
                "kind": self.kind}


def closed_form_eigenvalues(vehicle: Vehicle, energy: float, sigma: tuple[int, ...]) -> np.ndarray:
    """``lambda_0..lambda_n`` of spec §6 for the equilibrium labelled ``sigma``."""
    V = math.sqrt(2 * energy / (vehicle.M + vehicle.n * vehicle.m))
    lam0 = -(vehicle.M * vehicle.a / vehicle.I0) * V * sigma[0]
    prods = np.cumprod(sigma)
    return np.concatenate([[lam0], -(V / vehicle.ell) * prods[1:]])


def _check(vehicle: Vehicle, energy: float) -> float:
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a ntrailer.Vehicle")
    if isinstance(energy, bool) or not isinstance(energy, (int, float)) or not math.isfinite(energy):
        raise field_error("energy", energy, "a finite real number")
    if energy <= 0:
        raise field_error("energy", energy, "> 0 (an energy level; E = 0 is the convoy at rest)")
    return float(energy)


def _one(vehicle: Vehicle, E: float, sigma: tuple[int, ...]) -> Equilibrium:
    n = vehicle.n
    p = vehicle.params
    V = math.sqrt(2 * E / (vehicle.M + n * vehicle.m))
    beta = 0.0 if sigma[0] == 1 else math.pi
    alpha = tuple(0.0 if s == 1 else math.pi for s in sigma[1:])

    def f(X):
        b, adot = torus_field(X[:, 0], X[:, 1:], E, p)
        return np.concatenate([b[:, None], adot], axis=1)

    Jac = complex_step_jacobian(f, np.array([beta, *alpha]))
    num = np.linalg.eigvals(Jac)
    diag = np.diag(Jac)
    closed = closed_form_eigenvalues(vehicle, E, sigma)
    scale = max(1.0, float(np.abs(closed).max()))
    if np.max(np.abs(np.tril(Jac) - Jac)) > 1e-9 * scale or np.max(np.abs(diag - closed)) > 1e-9 * scale:
        raise RuntimeError(f"closed-form and numerical eigenvalues disagree at sigma = {sigma}: {closed} vs {num}")
    kind = classify(closed)
    return Equilibrium(sigma=sigma, u=sigma[0] * V, omega=0.0, alpha=alpha, beta=beta,
                       eigenvalues=tuple(float(v) for v in closed), eigenvalues_numerical=tuple(float(v) for v in diag),
                       kind=kind)


def iter_equilibria(vehicle: Vehicle, energy: float, *, physical_only: bool = False) -> Iterator[Equilibrium]:
    """All equilibria on the level ``energy``, one at a time (memory O(n) for any n)."""
    E = _check(vehicle, energy)
    trailer_signs = [(1,) * vehicle.n] if physical_only else itertools.product((1, -1), repeat=vehicle.n)
    for rest in trailer_signs:
        for s0 in (1, -1):
            yield _one(vehicle, E, (s0, *rest))


def equilibria(vehicle: Vehicle, energy: float, *, physical_only: bool = False) -> list[Equilibrium]:
    """The 2^{n+1} equilibria [3.28] on the level ``energy`` (or the two physical ones).

    Above ``n = 12`` (8,192 equilibria) pass ``physical_only=True`` or use :func:`iter_equilibria`.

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
