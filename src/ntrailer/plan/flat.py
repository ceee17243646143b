"""The flat chain of an on-axle convoy and its inverse dynamics (spec §12), along a path and a time law.

For ``b_i = 0`` the last axle's midpoint ``p_n`` is a flat output. Along the path parameter ``sigma``
(a prime ``'`` below is ``d/dsigma``), with the direction ``d = +1`` (forward) or ``-1`` (reversing):

* ``e_k = d p_k' / |p_k'|`` (B_k's heading), then ``p_(k-1) = p_k + l_k e_k``, for ``k = n .. 1``, and
  ``e_0`` from ``p_0`` the same way. Each step takes one derivative, so ``p_0`` needs ``n`` of ``p_n``,
  B0's yaw acceleration ``n + 3``. The series are propagated by JAX's Taylor mode
  (``jax.experimental.jet``): the derivatives of ``p_k`` are the shifted series of ``p_k``, and one jet
  of ``v -> v / |v|`` gives all the derivatives of ``e_k`` at once.
* ``p_(k-1)' . e_k = |p_k'|`` (``e_k' ⟂ e_k``), so ``cos alpha_k = |p_k'| / |p_(k-1)'| > 0``: along a
  regular path the sign ``d`` is the same for every body, ``|alpha_k| < pi/2`` holds, and
  ``tan alpha_k = l_k kappa_k`` (``kappa_k``: the curvature of B_k's path) — a jack-knife is a rear
  body's curvature growing without bound.
* B0's speeds per unit ``sigma``: ``g = p_0' . e_0`` and ``k = e_0 x e_0'`` (``dtheta_0 / dsigma``); in
  time, with ``sigmadot`` from the time law, ``u = g sigmadot``, ``omega = k sigmadot``,
  ``udot = g' sigmadot^2 + g sigmaddot``, ``omegadot = k' sigmadot^2 + k sigmaddot``
  (``k' = e_0 x e_0''``).
* Inverse dynamics: ``(F, tau) = MM(alpha) vdot + h - Q_passive = MM (vdot - vdot_free)``, where
  ``vdot_free = MM^-1 (Q_passive - h)`` is the general field (spec §11,
  :func:`ntrailer.mechanics.vector_field`) with no traction and no torque.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from .paths import jax_x64
from .paths import chunked
from .paths import Cumulative
from .. import mechanics

__all__ = ["chain", "ArcLength", "inverse_dynamics", "unit_series"]


def unit_series(V: list, xp=np) -> list:
    """The derivatives of ``e = v / |v|`` from those of ``v``: ``[v, v', ..., v^(K)] -> [e, e', ..., e^(K)]``.

    By the power rule for Taylor series (``k g_0 r_k = sum_j ((alpha + 1) j - k) g_j r_(k-j)`` for
    ``r = g^alpha``, ``g = v . v``, ``alpha = -1/2``): O(K^2) operations. (JAX's ``jet`` rule for the square
    root goes through Faa di Bruno's partitions, whose number grows exponentially with K: the chain of an
    n = 12 convoy took 1.2 GB and 16 s with it, 0.7 GB and 5 s with this; n = 16 ran out of memory.)

    Parameters
    ----------
    V : list of arrays ``(..., 2)``
        ``v`` and its first K derivatives.
    xp : module
        The array namespace (NumPy or ``jax.numpy``).

    Returns
    -------
    list of arrays ``(..., 2)``

    Examples
    --------
    >>> V = [np.array([3.0, 4.0]), np.array([1.0, 0.0]), np.zeros(2)]   # v(s) = (3 + s, 4)
    >>> [e.round(6).tolist() for e in unit_series(V)]                  # e = v / |v| at s = 0 and its derivatives
    [[0.6, 0.8], [0.128, -0.096], [-0.04608, 0.00256]]
    """
    K = len(V) - 1
    fact = [float(math.factorial(k)) for k in range(K + 1)]
    c = [V[k] / fact[k] for k in range(K + 1)]  # Taylor coefficients of v
    g = [sum(xp.sum(c[j] * c[k - j], axis=-1) for j in range(k + 1)) for k in range(K + 1)]  # of v . v
    r = [g[0] ** -0.5]  # of (v . v)^(-1/2)
    for k in range(1, K + 1):
        r.append(sum((0.5 * j - k) * g[j] * r[k - j] for j in range(1, k + 1)) / (k * g[0]))
    return [fact[k] * sum(c[j] * r[k - j][..., None] for j in range(k + 1)) for k in range(K + 1)]


@lru_cache(maxsize=None)
def _chain(n: int):
    jax = jax_x64()
    import jax.numpy as jnp

    def unit(v):
        return v / jnp.sqrt(jnp.sum(v * v, axis=-1, keepdims=True))

    def cross(a, b):
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    def run(D, ell, d):
        P = [D[j] for j in range(n + 4)]  # p_n, p_n', ..., p_n^(n+3)
        points, heads, rates = [], [], []
        for k in range(n, -1, -1):
            E = [d * s for s in unit_series(P[1:], jnp)] if len(P) > 2 else [d * unit(P[1])]
            points.append(P[0])
            heads.append(E[0])
            rates.append(jnp.sqrt(jnp.sum(P[1] * P[1], axis=-1)))  # |p_k'|
            if k:
                P = [P[j] + ell[k - 1] * E[j] for j in range(len(E))]
        # P: p_0 .. p_0''' and E: e_0 .. e_0''
        g = jnp.sum(P[1] * E[0], -1)
        dg = jnp.sum(P[2] * E[0], -1) + jnp.sum(P[1] * E[1], -1)
        kappa, dkappa = cross(E[0], E[1]), cross(E[0], E[2])
        points, heads, rates = points[::-1], heads[::-1], rates[::-1]  # body order 0..n
        alpha = jnp.stack([jnp.arctan2(cross(heads[k], heads[k - 1]), jnp.sum(heads[k] * heads[k - 1], -1))
                           for k in range(1, n + 1)], -1) if n else jnp.zeros(g.shape + (0,))
        return {"points": jnp.stack(points, 1), "theta": jnp.arctan2(heads[0][..., 1], heads[0][..., 0]),
                "alpha": alpha, "rates": jnp.stack(rates, -1), "g": g, "dg": dg, "kappa": kappa, "dkappa": dkappa}

    return jax.jit(run)


def chain(derivs: np.ndarray, drawbar, direction: int) -> dict[str, np.ndarray]:
    """The flat chain at the samples of ``derivs``: every body's pose from the last axle's path (spec §12).

    Parameters
    ----------
    derivs : array, shape (n + 4, T, 2)
        ``p_n`` and its derivatives up to ``p_n^(n+3)`` with respect to ``sigma``, at T samples.
    drawbar : sequence of float
        ``l_1..l_n``.
    direction : int
        ``+1`` forward, ``-1`` reversing.

    Returns
    -------
    dict of arrays
        ``points`` (T, n + 1, 2) every axle midpoint, ``theta`` (T,) B0's heading in ``(-pi, pi]``,
        ``alpha`` (T, n), ``rates`` (T, n + 1) every ``|p_k'|``, and B0's ``g, dg, kappa, dkappa`` (T,) as in
        the module docstring.

    Examples
    --------
    >>> d = np.zeros((5, 1, 2)); d[1, 0] = [2.0, 0.0]    # n = 1, the straight line x = 2 sigma
    >>> out = chain(d, [1.5], +1)
    >>> out["points"][0].tolist(), out["alpha"].tolist(), float(out["g"][0])
    ([[1.5, 0.0], [0.0, 0.0]], [[0.0]], 2.0)
    """
    derivs = np.asarray(derivs, dtype=float)
    n, T = derivs.shape[0] - 4, derivs.shape[1]
    fn, ell = _chain(n), np.asarray(drawbar, dtype=float)
    keys = ("points", "theta", "alpha", "rates", "g", "dg", "kappa", "dkappa")

    def packed(idx):  # one block of sample indices -> every output, flattened side by side
        o = fn(derivs[:, idx.astype(int)], ell, float(direction))
        return np.concatenate([np.asarray(o[k]).reshape(len(idx), -1) for k in keys], axis=1)

    flat_out = chunked(packed, np.arange(T, dtype=float))
    sizes = {"points": 2 * (n + 1), "theta": 1, "alpha": n, "rates": n + 1, "g": 1, "dg": 1, "kappa": 1, "dkappa": 1}
    out, j = {}, 0
    for k in keys:
        out[k] = flat_out[:, j : j + sizes[k]]
        j += sizes[k]
    out["points"] = out["points"].reshape(T, n + 1, 2)
    for k in ("theta", "g", "dg", "kappa", "dkappa"):
        out[k] = out[k][:, 0]
    return out


class ArcLength:
    """Arc length ``S(sigma) = int_0^sigma |p'|`` of a path (:class:`~ntrailer.plan.paths.Cumulative`) and its
    inverse by Newton's method.

    Parameters
    ----------
    path : Path
    panels : int
        Quadrature panels over ``[0, 1]`` (default 256).

    Examples
    --------
    >>> from ntrailer.plan.paths import Waypoints
    >>> arc = ArcLength(Waypoints([[0, 0], [3, 4]]))
    >>> round(arc.length, 12), round(float(arc.inverse(np.array([2.5]))[0]), 12)
    (5.0, 0.5)
    """

    def __init__(self, path, panels: int = 256):
        self.path = path
        self._S = Cumulative(self.speed, panels)
        self.length = self._S.total

    def speed(self, sigma: np.ndarray) -> np.ndarray:
        """``|p'(sigma)|``."""
        d = self.path.derivatives(np.asarray(sigma, dtype=float), 1)[1]
        return np.hypot(d[..., 0], d[..., 1])

    def __call__(self, sigma: np.ndarray) -> np.ndarray:
        return self._S(np.atleast_1d(sigma))

    def inverse(self, s: np.ndarray, iterations: int = 8) -> np.ndarray:
        """``sigma`` with ``S(sigma) = s`` (Newton's method from the table's linear interpolation)."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        sigma = np.interp(s, self._S.table, self._S.edges)
        for _ in range(iterations):
            step = (self(sigma) - s) / np.maximum(self.speed(sigma), 1e-300)
            sigma = np.clip(sigma - step, 0.0, 1.0)
            if np.all(np.abs(step) < 1e-15):
                break
        return sigma


def inverse_dynamics(vehicle, alpha: np.ndarray, u: np.ndarray, omega: np.ndarray, udot: np.ndarray,
                     omegadot: np.ndarray, drag=None, axle_force=None) -> tuple[np.ndarray, np.ndarray]:
    """``(F, tau) = MM (vdot - vdot_free)`` along a motion (spec §12), arrays over time.

    ``vdot_free`` is the general field (spec §11) with the passive forces ``drag``, ``axle_force``
    (``(n + 1,)`` or ``None``) and no traction or torque.

    Parameters
    ----------
    vehicle : Vehicle
    alpha : array, shape (T, n)
        Shape angles along the motion.
    u, omega, udot, omegadot : array, shape (T,)
        B0's speeds and their rates.
    drag, axle_force : array, shape (n + 1,), optional
        Passive forces.

    Returns
    -------
    F, tau : array, shape (T,)
        The traction and yaw torque on B0 that make the motion.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> v = Vehicle(mass=[2.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> F, tau = inverse_dynamics(v, np.zeros((1, 0)), np.array([1.0]), np.array([0.0]), np.array([3.0]),
    ...                           np.array([1.0]), drag=np.array([0.5]))
    >>> float(F[0]), float(tau[0])      # m udot + c u, and J omegadot
    (6.5, 0.5)
    """
    p = mechanics.parameters(vehicle)
    n = vehicle.n
    y = np.concatenate([u[:, None], omega[:, None], alpha, np.zeros((len(u), 3))], axis=1)
    free = mechanics.vector_field(y, p, drag=drag, axle_force=axle_force)
    m11, m12, m22 = mechanics.mass_matrix(alpha.reshape(len(u), n), p)
    a1, a2 = udot - free[:, 0], omegadot - free[:, 1]
    return m11 * a1 + m12 * a2, m12 * a1 + m22 * a2
