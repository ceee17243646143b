"""The reduced dynamics of the source's n-trailer, written once per representation (spec §3–§5).

The general convoy's field (spec §11) is :mod:`ntrailer.mechanics`; it contains this one as its
special case. This one stays for coasting vehicles of the source's form because it costs 1.3–1.5x
less per Taylor step (``benchmarks/bench_general.py``); ``tests/test_general.py`` shows the two
agree to rounding. The source's theory (R [3.2], A_k [3.6], energy [3.17], the torus field
[3.26]–[3.27]) lives here too.

The integrated state vector is ``y = (u, omega, alpha_1..alpha_n, x, y, theta)``:
B0's forward speed, its yaw rate, the shape angles [2.9] and B0's planar pose. The vehicle
parameters travel as one vector ``p = (M, J0, a, m, J, ell)`` (:data:`ntrailer.vehicle.PARAMETERS`).

Two definitions, and no third anywhere (DESIGN.md rule 8):

* :func:`field_expressions` builds the field from any scalar algebra that has ``+ - * /`` and the
  functions ``cos`` and ``sin`` of a ``lib`` namespace: heyoka expressions (Taylor engine),
  SymPy symbols (symbolic checks) or plain floats. It evaluates [3.1] in O(n) in one forward pass:
  the cumulative products of the cosines (whose squares are spec §4's prefix products ``P_k``) and
  their time derivatives, in place of §4's suffix sums and products.
* :func:`vector_field` and the other array functions work on NumPy arrays (or any namespace
  ``xp`` with NumPy's names, e.g. ``jax.numpy``), vectorised over leading axes and over the
  trailers. The derivative ``dR/dt = sum_k dR/dalpha_k * alphadot_k`` is taken by a complex step
  [Squire & Trapp, SIAM Rev. 40 (1998)]: ``R(alpha + i h alphadot) = R + i h dR/dt + O(h^2)``,
  which has no subtractive cancellation and so is exact to rounding for tiny ``h``; it is applied
  to the cosines inside the cumulative product ``prod_{j<=k} cos alpha_j`` (R's prefix products are
  its squares), so no complex cosine is needed. Neither
  definition divides by any ``cos alpha_k``: both are exact at singular configurations.

Both rely on the identity ``udot = (M a omega^2 - u dR/dt / 2) / R`` with
``dR/dt = sum_k dR/dalpha_k alphadot_k``, which is [3.1] regrouped: the ``u omega`` term of [3.1]
is the ``alphadot_1 = omega + ...`` part of ``dR/dt`` because ``dR/dalpha_1 = -2Q/ell^2`` [3.18].
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = [
    "field_expressions",
    "rod_coefficients",
    "inertia_R",
    "vector_field",
    "energy",
    "torus_field",
]


# ---------------------------------------------------------------------------------------------
# Expression-building definition (heyoka, SymPy, floats)
# ---------------------------------------------------------------------------------------------
def field_expressions(u: Any, omega: Any, alpha: Sequence[Any], theta: Any, p: Sequence[Any],
                      lib: Any) -> list[Any]:
    """Right-hand side of [3.1] and [3.12] as a list of expressions, O(n) in size.

    One forward pass over the trailers, with ``c_k, s_k = cos, sin alpha_k``:
    ``G_k = prod_{j<=k} c_j`` (so R's prefix products [3.2] are ``G_k^2``; G, not to be confused
    with the Q of [3.18]), ``W_k = G_(k-1) s_k`` and
    ``A_k = (W_(k-1) - W_k) / ell`` ([3.6] telescoped, ``W_0 = 0``), and the rate
    ``D_k = -dG_k/dt = c_k D_(k-1) + W_k alphadot_k`` (``D_1 = W_1 alphadot_1``), so that
    ``-dR/dt / 2 = m sum_k G_k D_k - (J / ell^2) G_n D_n``. This is spec §4's prefix/suffix form
    with the suffix sums replaced by forward-mode differentiation along the flow, which needs fewer
    operations (and so cheaper Taylor steps).

    Parameters
    ----------
    u, omega, alpha, theta
        B0's speed, yaw rate, the ``n`` shape angles and B0's heading (symbols or numbers).
    p
        ``(M, J0, a, m, J, ell)`` (symbols, heyoka ``par[i]`` or numbers).
    lib
        A namespace with ``cos`` and ``sin`` (``heyoka``, ``sympy`` or ``math``).

    Returns
    -------
    list
        ``[udot, omegadot, alphadot_1..alphadot_n, xdot, ydot, thetadot]``.

    Examples
    --------
    >>> import math
    >>> f = field_expressions(1.0, 0.0, [0.0], 0.0, (1.0, 1.0, 0.0, 1.0, 0.1, 1.0), math)
    >>> [round(v, 12) for v in f]
    [0.0, -0.0, 0.0, 1.0, 0.0, 0.0]
    """
    M, J0, a, m, J, ell = p
    n = len(alpha)
    alphadot: list[Any] = []
    P: list[Any] = []  # G_k^2
    GD: list[Any] = []  # G_k D_k
    G = D = W_prev = None
    for k in range(n):
        c, s = lib.cos(alpha[k]), lib.sin(alpha[k])
        W = s if k == 0 else G * s
        ad = u * (-W / ell if k == 0 else (W_prev - W) / ell)
        if k == 0:
            ad = omega + ad
        alphadot.append(ad)
        D = W * ad if k == 0 else c * D + W * ad
        G = c if k == 0 else G * c
        P.append(G * G)
        GD.append(G * D)
        W_prev = W
    omegadot = -(M * a * u * omega) / (J0 + M * a * a)
    pose = [u * lib.cos(theta), u * lib.sin(theta), omega]
    if n == 0:
        return [a * omega * omega, omegadot, *pose]
    Jl = J / (ell * ell)
    R = M + m * _chain_sum(P) + Jl * (1 - P[-1])
    minus_half_Rdot = m * _chain_sum(GD) - Jl * GD[-1]
    udot = (M * a * omega * omega + u * minus_half_Rdot) / R
    return [udot, omegadot, *alphadot, *pose]


def _chain_sum(terms: Sequence[Any]) -> Any:
    """``terms[0] + terms[1] + ...`` without a leading integer zero (so heyoka and SymPy see no 0)."""
    total = terms[0]
    for t in terms[1:]:
        total = total + t
    return total


# ---------------------------------------------------------------------------------------------
# Array definition (NumPy or a namespace with NumPy's names)
# ---------------------------------------------------------------------------------------------
def _shift(xp: Any, v: Any, fill: float, k: int = 1) -> Any:
    """``v`` moved ``k`` places right along the last axis, ``fill`` entering on the left."""
    pad = xp.full(v.shape[:-1] + (k,), fill, dtype=v.dtype)
    return xp.concatenate([pad, v[..., : v.shape[-1] - k]], axis=-1)


def _rod_from_cs(c: Any, s: Any, ell: float, xp: Any, G: Any = None) -> Any:
    """``A_k`` of [3.6] from ``c_k = cos alpha_k``, ``s_k = sin alpha_k`` (``alpha_0 := 0``).

    Telescoped: with ``W_k = s_k prod_{j<k} c_j`` (``W_0 = 0``),
    ``prod_{j<=k-2} c_j (s_(k-1) - c_(k-1) s_k) = W_(k-1) - W_k``, so ``A_k = (W_(k-1) - W_k) / ell``:
    one cumulative product ``G_k = prod_{j<=k} c_j`` (passed in when the caller has it) and one shift.
    """
    G = xp.cumprod(c, axis=-1) if G is None else G
    W = _shift(xp, G, 1.0) * s
    return (_shift(xp, W, 0.0) - W) / ell


def _R_from_P(P: Any, p: Any, xp: Any) -> Any:
    """``R`` of [3.2] from the prefix products ``P_k = prod_{j<=k} cos^2 alpha_j``."""
    M, m, J, ell = p[0], p[3], p[4], p[5]
    return M + m * xp.sum(P, axis=-1) + (J / ell**2) * (1.0 - P[..., -1])


def rod_coefficients(alpha: Any, ell: float, xp: Any = np) -> Any:
    """``A_k(alpha)`` of [3.6] for k = 1..n, along the last axis (``alpha_0 := 0``).

    Parameters
    ----------
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    ell : float
        Rod length.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    array, shape (..., n)
        ``A_k``, so that ``alphadot_1 = omega + u A_1`` and ``alphadot_k = u A_k`` for k >= 2 [3.12].

    Examples
    --------
    >>> rod_coefficients(np.array([0.0, 0.0]), 1.0).tolist()   # a straight convoy: no shape change
    [0.0, 0.0]
    """
    alpha = xp.asarray(alpha)
    if alpha.shape[-1] == 0:
        return alpha
    return _rod_from_cs(xp.cos(alpha), xp.sin(alpha), ell, xp)


def inertia_R(alpha: Any, p: Any, xp: Any = np) -> Any:
    """``R(alpha)`` of [3.2] along the last axis: the convoy's effective mass seen by ``u``.

    Parameters
    ----------
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    p : array_like
        The source's parameters ``(M, J0, a, m, J, ell)`` (:attr:`ntrailer.Vehicle.source_params`).
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    array, shape (...)
        ``R(alpha) = M + m sum_k P_k + (J / ell^2)(1 - P_n)`` [3.2], with the prefix products
        ``P_k = prod_{j<=k} cos^2 alpha_j``; at least ``M`` for every shape.

    Examples
    --------
    >>> float(inertia_R(np.array([0.0]), np.array([2.0, 0.6, 0.4, 1.0, 0.2, 1.0])))   # straight: M + m
    3.0
    """
    alpha = xp.asarray(alpha)
    if alpha.shape[-1] == 0:
        return p[0] + 0.0 * xp.sum(alpha, axis=-1)
    return _R_from_P(xp.cumprod(xp.cos(alpha) ** 2, axis=-1), p, xp)


def vector_field(y: Any, p: Any, xp: Any = np) -> Any:
    """``dy/dt`` of [3.1] and [3.12] for states ``y`` of shape ``(..., n + 5)``.

    With ``G_k = prod_{j<=k} cos alpha_j``, R's prefix products are ``P_k = G_k^2`` and
    ``dR/dt = m sum_k dP_k/dt - (J / ell^2) dP_n/dt`` with ``dP_k/dt = 2 G_k dG_k/dt``. ``dG/dt`` is a
    complex step taken on the cosines directly: ``cos(alpha + i h alphadot) = c - i h s alphadot +
    O(h^2)``, so the cumulative product of ``c - i h s alphadot`` carries ``h dG/dt`` in its imaginary
    part, exact to rounding for tiny h, with one cosine and one sine per trailer and no division.

    Parameters
    ----------
    y : array_like, shape (..., n + 5)
        States ``(u, omega, alpha_1..alpha_n, x, y, theta)``.
    p : array_like
        The source's parameters ``(M, J0, a, m, J, ell)`` (:attr:`ntrailer.Vehicle.source_params`).
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    array, shape (..., n + 5)
        ``dy/dt``: ``(udot, omegadot)`` of [3.1], the shape rates and B0's pose rates [3.12].

    Examples
    --------
    >>> import numpy as np
    >>> p = np.array([1.0, 1.0, 0.5, 1.0, 0.1, 1.0])   # M, J0, a, m, J, ell
    >>> vector_field(np.array([0.0, 1.0, 0.0, 0.0, 0.0]), p).tolist()  # n = 0: udot = a omega^2
    [0.5, -0.0, 0.0, 0.0, 1.0]
    """
    y = xp.asarray(y)
    n = y.shape[-1] - 5
    M, J0, a, m, J, ell = (p[i] for i in range(6))
    u, omega, theta = y[..., 0], y[..., 1], y[..., -1]
    alpha = y[..., 2 : 2 + n]
    omegadot = -(M * a * u * omega) / (J0 + M * a * a)
    pose = [u * xp.cos(theta), u * xp.sin(theta), omega]
    if n == 0:
        udot = a * omega * omega
        return xp.stack([udot, omegadot, *pose], axis=-1)
    c, s = xp.cos(alpha), xp.sin(alpha)
    G = xp.cumprod(c, axis=-1)
    A = _rod_from_cs(c, s, ell, xp, G)
    adot = xp.concatenate([(omega + u * A[..., 0])[..., None], u[..., None] * A[..., 1:]], axis=-1)
    cdot = -s * adot  # d(cos alpha_k)/dt
    scale = xp.max(xp.abs(cdot), axis=-1, keepdims=True)
    h = 1e-20 / xp.where(scale > 0, scale, 1.0)
    Gdot = xp.imag(xp.cumprod(c + 1j * h * cdot, axis=-1)) / h
    P, Pdot = G * G, 2.0 * G * Gdot
    R = _R_from_P(P, p, xp)
    Rdot = m * xp.sum(Pdot, axis=-1) - (J / ell**2) * Pdot[..., -1]
    udot = (M * a * omega * omega - u * Rdot / 2) / R
    return xp.concatenate([xp.stack([udot, omegadot], axis=-1), adot, xp.stack(pose, axis=-1)], axis=-1)


def energy(u: Any, omega: Any, alpha: Any, p: Any, xp: Any = np) -> Any:
    """Energy ``E = (R(alpha) u^2 + (J0 + M a^2) omega^2) / 2`` [3.17], [3.24].

    Parameters
    ----------
    u, omega : array_like
        B0's speed and yaw rate.
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    p : array_like
        The source's parameters ``(M, J0, a, m, J, ell)`` (:attr:`ntrailer.Vehicle.source_params`).
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    array
        The kinetic energy, a first integral of the coasting convoy.

    Examples
    --------
    >>> float(energy(1.0, 0.0, np.array([0.0]), np.array([2.0, 0.6, 0.4, 1.0, 0.2, 1.0])))   # (M + m) u^2 / 2
    1.5
    """
    M, J0, a = p[0], p[1], p[2]
    return 0.5 * (inertia_R(alpha, p, xp) * u**2 + (J0 + M * a * a) * omega**2)


def torus_field(beta: Any, alpha: Any, E: float, p: Any, xp: Any = np) -> tuple[Any, Any]:
    """``(betadot, alphadot)`` on the energy torus, [3.26]–[3.27], along the last axis of alpha.

    Parameters
    ----------
    beta : array_like
        The torus angle [3.25].
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    E : float
        The energy level (> 0).
    p : array_like
        The source's parameters ``(M, J0, a, m, J, ell)`` (:attr:`ntrailer.Vehicle.source_params`).
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    betadot, alphadot : array
        The field on the (n+1)-torus of energy ``E``.

    Examples
    --------
    >>> bd, ad = torus_field(0.0, np.array([0.0]), 1.0, np.array([2.0, 0.6, 0.4, 1.0, 0.2, 1.0]))
    >>> float(bd), ad.tolist()           # beta = 0, straight: an equilibrium [3.28]
    (-0.0, [0.0])
    """
    M, J0, a, ell = p[0], p[1], p[2], p[5]
    alpha = xp.asarray(alpha)
    I = J0 + M * a * a
    vu = xp.sqrt(2 * E / inertia_R(alpha, p, xp))
    vw = xp.sqrt(2 * E / I)
    betadot = -(M * a / I) * vu * xp.sin(beta)
    u = vu * xp.cos(beta)
    A = rod_coefficients(alpha, ell, xp)
    if alpha.shape[-1] == 0:
        return betadot, A
    adot = xp.concatenate([(vw * xp.sin(beta) + u * A[..., 0])[..., None], u[..., None] * A[..., 1:]], axis=-1)
    return betadot, adot

