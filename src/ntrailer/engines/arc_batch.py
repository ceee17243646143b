"""The kinematic model (spec §15) along B0's path: heyoka's batch Taylor integrator in arc length.

A search (:mod:`ntrailer.plan.search`) moves B0 along arcs of constant curvature ``kappa`` (a steered tractor's
``tan(delta) / L``), forward or in reverse, and needs the trailers' response from many starting shapes. Written in
B0's arc length ``sigma`` (``u = d``, the direction ``+-1``, and ``omega = d kappa``), the kinematic model is
autonomous in the shape, and one compiled batch integrator runs every primitive of a node at once, one per lane:
the state ``(x, y, theta_0, alpha_1..alpha_n)``, the lane's parameters ``(d, kappa)``, the geometry
(``b_k``, ``1 / l_k``) as further parameters, so that one compile serves every convoy with ``n`` trailers.

An integrator compiled with ``feedback`` steers its lanes instead: B0's curvature ``kappa - sum_k K_k alpha_k - K_y
e_y - K_theta sin(e_theta)``, with ``e_y`` the last axle's offset from a line and ``e_theta`` its heading's error,
held within B0's lock as ``lock tanh(kappa / lock)``. That is how a search backs (or pulls) the last body down its
goal's line, where no fixed arc would hold a reversing trailer (:mod:`ntrailer.plan.search.approach`); the plain
arcs of every expansion do not pay for it. Integrators are compiled once per (``n``, batch size, tolerance, kind)
and process, then copied."""

from __future__ import annotations

import copy
import functools

import numpy as np

from ..vehicle import Vehicle

__all__ = ["ArcBatch", "arc_batch"]


def _system(n: int, feedback: bool = False) -> list:
    """``d z / d sigma`` of the kinematic model in B0's arc length (spec §15's recursion, written with heyoka's
    expressions): ``par[0] = d``, ``par[1] = kappa``, ``par[2 + k] = b_(k+1)``, ``par[2 + n + k] = 1 / l_(k+1)``;
    with ``feedback``, also ``par[2 + 2n + k] = K_(k+1)`` (the shape's feedback), ``par[2 + 3n ...] = (K_y, K_theta,
    x_g, y_g, theta_g)`` (the last axle's feedback to the line through ``(x_g, y_g)`` at heading ``theta_g``: its
    offset from the line and the sine of its heading's error) and ``par[7 + 3n]``, B0's lock (a curvature) that the
    curvature is held within."""
    import heyoka as hy

    names = ["x", "y", "theta", *[f"alpha_{k}" for k in range(1, n + 1)]]
    vs = hy.make_vars(*names)
    vs = list(vs) if isinstance(vs, (list, tuple)) else [vs]
    d, kappa = hy.par[0], hy.par[1]
    if feedback:
        for k in range(n):
            kappa = kappa - hy.par[2 + 2 * n + k] * vs[3 + k]
        # the last axle (spec §11: p_k = p_(k-1) - b_k e_(k-1) - l_k e_k) and its offset from the line
        xl, yl, th = vs[0], vs[1], vs[2]
        for k in range(n):
            b, ell, nxt = hy.par[2 + k], 1.0 / hy.par[2 + n + k], th - vs[3 + k]
            xl, yl, th = xl - b * hy.cos(th) - ell * hy.cos(nxt), yl - b * hy.sin(th) - ell * hy.sin(nxt), nxt
        ky, kt, xg, yg, tg = (hy.par[2 + 3 * n + i] for i in range(5))
        kappa = kappa - ky * (hy.cos(tg) * (yl - yg) - hy.sin(tg) * (xl - xg)) - kt * hy.sin(th - tg)
        top = hy.par[7 + 3 * n]  # B0's curvature held within its lock, smoothly
        kappa = top * hy.tanh(kappa / top)
    u, w = d, d * kappa  # B0's speed and yaw rate per unit of its arc length
    rhs = [u * hy.cos(vs[2]), u * hy.sin(vs[2]), w]
    for k in range(n):
        a, b, il = vs[3 + k], hy.par[2 + k], hy.par[2 + n + k]
        ca, sa = hy.cos(a), hy.sin(a)
        u_next, w_next = ca * u + b * sa * w, il * (sa * u - b * ca * w)  # spec §11: (u_k, w_k) = K_k (u, w)
        rhs.append(w - w_next)  # alphadot_k = omega_(k-1) - omega_k
        u, w = u_next, w_next
    return list(zip(vs, rhs))


@functools.lru_cache(maxsize=16)
def _compiled(n: int, batch: int, tol: float, feedback: bool = False):
    import heyoka as hy

    pars = 2 + 2 * n + (n + 6 if feedback else 0)
    return hy.taylor_adaptive_batch(_system(n, feedback), np.zeros((n + 3, batch)), pars=np.ones((pars, batch)),
                                    tol=tol, compact_mode=n > 4)


class ArcBatch:
    """Integrate ``batch`` arcs of B0 at once from one or several starting states (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        Its drawbars and hitch offsets (no masses are used).
    batch : int
        Lanes: the arcs integrated together.
    tol : float
        heyoka's tolerance.
    feedback : bool
        Lanes steered by feedback (see the module docstring): :meth:`run` then takes ``gain``, ``line`` and
        ``lock``, and ``kappa`` is the feedback's offset.

    Examples
    --------
    A car alone on a quarter of a circle of radius 2 (``kappa = 1/2``, arc length ``pi``):

    >>> from ntrailer import Vehicle
    >>> arcs = ArcBatch(Vehicle(mass=[1.0], inertia=[1.0]), 1)
    >>> z = arcs.run(np.zeros((1, 3)), np.array([1.0]), np.array([0.5]), np.array([0.0, np.pi]))
    >>> z[0, -1].round(9).tolist()
    [2.0, 2.0, 1.570796327]
    """

    def __init__(self, vehicle: Vehicle, batch: int, tol: float = 1e-9, feedback: bool = False) -> None:
        n = vehicle.n
        self.n, self.batch, self.feedback = n, int(batch), bool(feedback)
        self.ta = copy.deepcopy(_compiled(n, self.batch, float(tol), self.feedback))
        geometry = np.concatenate([np.asarray(vehicle.hitch_offset, float), 1.0 / np.asarray(vehicle.drawbar, float)])
        self.ta.pars[2 : 2 + 2 * n, :] = geometry[:, None]

    def run(self, z0: np.ndarray, direction: np.ndarray, kappa: np.ndarray, sigma: np.ndarray,
            gain: np.ndarray | None = None, line: np.ndarray | None = None,
            lock: float | None = None) -> np.ndarray:
        """Every lane's state at B0's arc lengths ``sigma`` (from 0, increasing).

        Parameters
        ----------
        z0 : array, shape (batch, n + 3)
            Each lane's start ``(x, y, theta_0, alpha_1..alpha_n)``.
        direction, kappa : array, shape (batch,)
            Each lane's direction (``+1`` forward, ``-1`` reverse) and B0's curvature.
        sigma : array, shape (samples,)
            B0's arc lengths.
        gain : array, shape (batch, n)
            With ``feedback``: each lane's shape feedback ``K`` (1 / length per rad).
        line : array, shape (batch, 5)
            With ``feedback``: each lane's feedback to a line ``(K_y, K_theta, x_g, y_g, theta_g)``.
        lock : float
            With ``feedback``: B0's tightest curvature, which the feedback's curvature is held within as
            ``lock tanh(kappa / lock)`` (the same to first order).

        Returns
        -------
        numpy.ndarray, shape (batch, samples, n + 3)
        """
        ta = self.ta
        ta.set_time(0.0)
        ta.state[:] = np.asarray(z0, float).T
        ta.pars[0, :] = direction
        ta.pars[1, :] = kappa
        n = self.n
        if self.feedback != (gain is not None and line is not None and lock is not None):
            raise ValueError("gain, line and lock go with an integrator compiled with feedback, and only with one")
        if self.feedback:
            ta.pars[2 + 2 * n : 2 + 3 * n, :] = np.asarray(gain, float).T
            ta.pars[2 + 3 * n : 7 + 3 * n, :] = np.asarray(line, float).T
            ta.pars[7 + 3 * n, :] = float(lock)
        grid = np.repeat(np.asarray(sigma, float)[:, None], self.batch, axis=1)
        out = ta.propagate_grid(grid)[-1]  # (samples, n + 3, batch)
        return np.transpose(out, (2, 0, 1))


def arc_batch(vehicle: Vehicle, batch: int, tol: float = 1e-9, feedback: bool = False) -> ArcBatch:
    """An :class:`ArcBatch` for ``vehicle`` (its integrator compiled once per process for ``n``, ``batch`` and its
    kind).

    Parameters
    ----------
    vehicle : Vehicle
    batch : int
    tol : float
    feedback : bool

    Returns
    -------
    ArcBatch

    Examples
    --------
    >>> from ntrailer import convoy
    >>> arc_batch(convoy(2), 4).batch
    4
    """
    return ArcBatch(vehicle, batch, tol, feedback)
