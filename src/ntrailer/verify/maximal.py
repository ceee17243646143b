"""First-principles dynamics of the convoy in maximal coordinates, with nothing from spec §3–§4.

Coordinates ``q = (x, y, theta_0, ..., theta_n)``: B0's axle midpoint and every body's heading.
Every position comes from the hitch geometry alone: B0's centre of mass
``r_c = (x, y) + a e_0`` [2.3] and the axle midpoints ``r_i = (x, y) - ell sum_{j<=i} e_j`` [2.1],
[2.4], with ``e_i = (cos theta_i, sin theta_i)`` and the left normal ``l_i = (-sin theta_i, cos theta_i)``.
The kinetic energy is summed body by body (spec §2); the n+1 knife edges [2.2] read
``l_i . rdot_i = 0``. Lagrange–d'Alembert [1.3] gives, at every instant, the linear system

    [ Mq   -C^T ] [ qddot  ]   [ -sum_b m_b G_b^T (Gdot_b qdot) ]
    [ C     0   ] [ lambda ] = [ (-l_i . Gdot_i qdot + thetadot_i e_i . rdot_i)_i ]

for the accelerations and the multipliers. ``lambda_i`` is the side force on axle i along l_i
(newtons when the inputs are SI): positive towards the left of the body's heading.
"""

from __future__ import annotations

import numpy as np

from ..engines.scipy_engine import ScipyEngine
from ..vehicle import Vehicle

__all__ = ["velocities_from_reduced", "accelerations_and_multipliers", "integrate_maximal"]


def _geometry(vehicle: Vehicle, q: np.ndarray, qd: np.ndarray):
    """Jacobians G_b (2 x (n+3)) and centripetal terms Gdot_b qdot of every point mass."""
    n, ell, a = vehicle.n, vehicle.ell, vehicle.a
    th, thd = q[2:], qd[2:]
    N = n + 3
    c, s = np.cos(th), np.sin(th)
    # B0's centre of mass
    Gc = np.zeros((2, N))
    Gc[0, 0] = Gc[1, 1] = 1.0
    Gc[0, 2], Gc[1, 2] = -a * s[0], a * c[0]
    hc = np.array([-a * c[0] * thd[0] ** 2, -a * s[0] * thd[0] ** 2])
    # axle midpoints i = 0..n
    G = np.zeros((n + 1, 2, N))
    h = np.zeros((n + 1, 2))
    G[:, 0, 0] = G[:, 1, 1] = 1.0
    for i in range(1, n + 1):
        G[i] = G[i - 1]
        G[i, 0, 2 + i] = ell * s[i]
        G[i, 1, 2 + i] = -ell * c[i]
        h[i] = h[i - 1] + ell * thd[i] ** 2 * np.array([c[i], s[i]])
    return Gc, hc, G, h, c, s


def accelerations_and_multipliers(vehicle: Vehicle, q: np.ndarray, qd: np.ndarray):
    """``(qddot, lambda)`` from the Lagrange–d'Alembert system at ``(q, qdot)``."""
    n = vehicle.n
    N = n + 3
    Gc, hc, G, h, c, s = _geometry(vehicle, q, qd)
    Mq = vehicle.M * Gc.T @ Gc
    rhs_q = -vehicle.M * Gc.T @ hc
    Mq[2, 2] += vehicle.J0
    for i in range(1, n + 1):
        Mq += vehicle.m * G[i].T @ G[i]
        rhs_q -= vehicle.m * G[i].T @ h[i]
        Mq[2 + i, 2 + i] += vehicle.J
    left = np.stack([-s, c], axis=1)  # (n+1, 2)
    fwd = np.stack([c, s], axis=1)
    C = np.einsum("ik,ikj->ij", left, G)  # rows l_i^T G_i
    rdot = G @ qd  # (n+1, 2)
    rhs_c = -np.einsum("ik,ik->i", left, h) + qd[2:] * np.einsum("ik,ik->i", fwd, rdot)
    K = np.zeros((N + n + 1, N + n + 1))
    K[:N, :N] = Mq
    K[:N, N:] = -C.T
    K[N:, :N] = C
    sol = np.linalg.solve(K, np.concatenate([rhs_q, rhs_c]))
    return sol[:N], sol[N:]


def velocities_from_reduced(vehicle: Vehicle, q: np.ndarray, u: float, omega: float) -> np.ndarray:
    """``qdot`` satisfying every knife edge, built body by body from B0's ``u`` and ``omega``.

    Trailer i's hitch moves with axle i-1; its own axle may not slip sideways, which fixes
    ``thetadot_i = l_i . rdot_{i-1} / ell``.
    """
    th = q[2:]
    qd = np.zeros(vehicle.n + 3)
    qd[0], qd[1], qd[2] = u * np.cos(th[0]), u * np.sin(th[0]), omega
    v = qd[:2].copy()
    for i in range(1, vehicle.n + 1):
        left = np.array([-np.sin(th[i]), np.cos(th[i])])
        qd[2 + i] = left @ v / vehicle.ell
        v = v + vehicle.ell * qd[2 + i] * np.array([np.sin(th[i]), -np.cos(th[i])])
    return qd


def integrate_maximal(vehicle: Vehicle, q0: np.ndarray, qd0: np.ndarray, times: np.ndarray,
                      tol: float = 1e-13):
    """Integrate the first-principles system (DOP853, ``rtol = atol = tol``).

    Returns the states ``(len(times), 2 (n + 3))`` = ``(q, qdot)`` and the multipliers on the grid.
    """
    N = vehicle.n + 3

    def rhs(_t, z):
        qdd, _ = accelerations_and_multipliers(vehicle, z[:N], z[N:])
        return np.concatenate([z[N:], qdd])

    Z = ScipyEngine.integrate_rhs(rhs, np.concatenate([q0, qd0]), times, tol)
    lam = np.array([accelerations_and_multipliers(vehicle, z[:N], z[N:])[1] for z in Z])
    return Z, lam
