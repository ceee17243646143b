"""Every body's heading, axle midpoint and footprint, from B0's pose and the shape angles.

Headings ``theta_k = theta - sum_{j<=k} alpha_j`` [3.3]; axle midpoints
``x_i = x - ell sum_{j<=i} cos theta_j``, ``y_i = y - ell sum_{j<=i} sin theta_j`` [2.4] (spec §11's hitch
recursion with offsets); each body's footprint rectangle ``[-r_i, f_i] x [-w_i/2, w_i/2]`` in its own frame
(spec §14). All functions work along the last axis and broadcast over leading (e.g. time) axes; the planner,
the follower, the environments, the feasibility check and the figures take their geometry from here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["headings", "axles", "chain", "tractor_pose", "speed_chain", "centres_of_mass", "footprint_corners",
           "footprint_polygons"]


def headings(theta: Any, alpha: Any, xp: Any = np) -> Any:
    """Headings ``(theta_0, ..., theta_n)`` of all bodies [3.3]; shape ``(..., n + 1)``.

    Parameters
    ----------
    theta : array_like, shape (...)
        B0's heading.
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    array, shape (..., n + 1)

    Examples
    --------
    >>> headings(0.5, np.array([0.2, -0.1])).round(12).tolist()
    [0.5, 0.3, 0.4]
    """
    theta = xp.asarray(theta)[..., None]
    alpha = xp.asarray(alpha)
    return xp.concatenate([theta, theta - xp.cumsum(alpha, axis=-1)], axis=-1)


def axles(x: Any, y: Any, heading: Any, ell: Any, xp: Any = np, hitch_offset: Any = None) -> tuple[Any, Any]:
    """Axle midpoints ``(x_i, y_i)``, i = 0..n, from the headings of all bodies [2.4].

    ``ell`` is the rod length, or the drawbars ``l_1..l_n``; with ``hitch_offset`` ``b_1..b_n`` the
    general geometry of spec §11: ``p_i = p_(i-1) - b_i e_(i-1) - l_i e_i``.

    Parameters
    ----------
    x, y : array_like, shape (...)
        B0's axle midpoint.
    heading : array_like, shape (..., n + 1)
        Every body's heading (:func:`headings`).
    ell : float or array_like, shape (n,)
        The rod length, or every drawbar.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).
    hitch_offset : array_like, shape (n,), optional
        Each hitch this far behind the axle in front (default: on the axle).

    Returns
    -------
    x_i, y_i : array, shape (..., n + 1)

    Examples
    --------
    >>> import numpy as np
    >>> xs, ys = axles(0.0, 0.0, np.array([0.0, np.pi / 2]), 2.0)
    >>> np.round(xs, 12).tolist(), np.round(ys, 12).tolist()   # B1 hangs 2 below B0
    ([0.0, -0.0], [0.0, -2.0])
    """
    heading = xp.asarray(heading)
    zero = xp.zeros(heading.shape[:-1] + (1,))
    ell = xp.asarray(ell)
    cx, cy = ell * xp.cos(heading[..., 1:]), ell * xp.sin(heading[..., 1:])
    if hitch_offset is not None:
        b = xp.asarray(hitch_offset)
        cx, cy = cx + b * xp.cos(heading[..., :-1]), cy + b * xp.sin(heading[..., :-1])
    dx = xp.concatenate([zero, xp.cumsum(cx, axis=-1)], axis=-1)
    dy = xp.concatenate([zero, xp.cumsum(cy, axis=-1)], axis=-1)
    return xp.asarray(x)[..., None] - dx, xp.asarray(y)[..., None] - dy


def chain(x: Any, y: Any, theta: Any, alpha: Any, drawbar: Any, hitch_offset: Any, lib: Any = np
          ) -> tuple[list, list, list]:
    """Every body's axle midpoint and heading by spec §11's hitch recursion, one body at a time, for scalar
    expressions (CasADi, heyoka, SymPy or floats; ``lib`` gives ``cos`` and ``sin``):
    ``theta_i = theta_(i-1) - alpha_i``, ``p_i = p_(i-1) - b_i e_(i-1) - l_i e_i``. :func:`headings` and
    :func:`axles` are the same geometry along an array axis.

    Parameters
    ----------
    x, y, theta : scalar
        B0's axle midpoint and heading.
    alpha : sequence of scalars, length n
        Shape angles [2.9].
    drawbar, hitch_offset : sequence of float, length n
        ``l_1..l_n`` and ``b_1..b_n``.
    lib : module, optional
        The namespace of ``cos`` and ``sin``.

    Returns
    -------
    xs, ys, headings : list, length n + 1

    Examples
    --------
    >>> import math
    >>> xs, ys, hs = chain(0.0, 0.0, math.pi / 2, [math.pi / 2], [2.0], [0.5], math)
    >>> [round(v, 12) for v in (xs[1], ys[1], hs[1])]   # the hitch 0.5 behind B0, the drawbar 2 along +x
    [-2.0, -0.5, 0.0]
    """
    X, Y, H = [x], [y], [theta]
    for i, a in enumerate(alpha):
        H.append(H[-1] - a)
        b, ell = hitch_offset[i], drawbar[i]
        X.append(X[-1] - b * lib.cos(H[-2]) - ell * lib.cos(H[-1]))
        Y.append(Y[-1] - b * lib.sin(H[-2]) - ell * lib.sin(H[-1]))
    return X, Y, H


def tractor_pose(x_n: float, y_n: float, theta_n: float, alpha: Any, drawbar: Any, hitch_offset: Any
                 ) -> tuple[float, float, float]:
    """B0's axle midpoint and heading from the last body's and the shape: :func:`chain` run backwards
    (``theta = theta_n + sum alpha_k``; B0's axle where the hitch recursion from it puts the last axle, moved onto
    ``(x_n, y_n)``), as a controller needs it whose position sensor rides on the last body.

    Parameters
    ----------
    x_n, y_n, theta_n : float
        The last axle's midpoint and the last body's heading.
    alpha : sequence of float, length n
        Shape angles [2.9].
    drawbar, hitch_offset : sequence of float, length n
        ``l_1..l_n`` and ``b_1..b_n``.

    Returns
    -------
    x, y, theta : float

    Examples
    --------
    >>> import math
    >>> xs, ys, hs = chain(1.0, 2.0, 0.3, [0.2, -0.4], [2.0, 3.0], [0.5, 0.0], math)
    >>> [round(v, 12) for v in tractor_pose(xs[-1], ys[-1], hs[-1], [0.2, -0.4], [2.0, 3.0], [0.5, 0.0])]
    [1.0, 2.0, 0.3]
    """
    theta = float(theta_n) + float(np.sum(alpha))
    X, Y, _ = chain(0.0, 0.0, theta, [float(a) for a in alpha], drawbar, hitch_offset, np)
    return float(x_n) - float(X[-1]), float(y_n) - float(Y[-1]), theta


def speed_chain(u: Any, omega: Any, alpha: Any, drawbar: Any, hitch_offset: Any, lib: Any = np
                ) -> tuple[list, list]:
    """Every axle's speed and yaw rate by spec §11's velocity recursion ``(u_i, omega_i) = K_i(alpha_i)
    (u_(i-1), omega_(i-1))``, ``u_i = c u + b s omega``, ``omega_i = (s u - b c omega) / l_i``, for scalar
    expressions (as :func:`chain`; :func:`ntrailer.mechanics.body_speeds` is the same along an array axis).

    Parameters
    ----------
    u, omega : scalar
        B0's axle speed and yaw rate.
    alpha : sequence of scalars, length n
    drawbar, hitch_offset : sequence of float, length n
    lib : module, optional

    Returns
    -------
    speeds, yaw_rates : list, length n + 1

    Examples
    --------
    >>> import math
    >>> us, ws = speed_chain(1.0, 0.0, [math.pi / 2], [2.0], [0.0], math)
    >>> [round(v, 12) for v in (us[1], ws[1])]   # a trailer across B0's path: it turns, its axle stands
    [0.0, 0.5]
    """
    U, W = [u], [omega]
    for i, a in enumerate(alpha):
        c, s = lib.cos(a), lib.sin(a)
        b, ell = hitch_offset[i], drawbar[i]
        U, W = U + [c * U[-1] + b * s * W[-1]], W + [(s * U[-1] - b * c * W[-1]) / ell]
    return U, W


def centres_of_mass(ax: Any, ay: Any, heading: Any, com: Any, xp: Any = np) -> tuple[Any, Any]:
    """Every body's centre of mass ``p_i + a_i e_i`` ([2.3]; spec §11).

    Parameters
    ----------
    ax, ay : array_like, shape (..., n + 1)
        Axle midpoints (:func:`axles`).
    heading : array_like, shape (..., n + 1)
        Headings.
    com : array_like, shape (n + 1,)
        Each centre of mass's distance ahead of its axle.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    x_c, y_c : array, shape (..., n + 1)

    Examples
    --------
    >>> cx, cy = centres_of_mass(np.array([0.0]), np.array([0.0]), np.array([np.pi / 2]), np.array([0.5]))
    >>> cx.round(12).tolist(), cy.tolist()
    ([0.0], [0.5])
    """
    com = xp.asarray(com)
    return ax + com * xp.cos(heading), ay + com * xp.sin(heading)


def footprint_corners(footprints: Any, ax: Any, ay: Any, heading: Any, xp: Any = np) -> Any:
    """Every body's footprint rectangle (spec §14) as its four corners, counter-clockwise from the rear right.

    Parameters
    ----------
    footprints : array_like, shape (n + 1, 3)
        Each body's ``(front, rear, width)`` about its axle midpoint (:attr:`ntrailer.Vehicle.footprints`).
    ax, ay, heading : array_like, shape (..., n + 1)
        Axle midpoints and headings.
    xp : module, optional
        The array namespace.

    Returns
    -------
    array, shape (..., n + 1, 4, 2)

    Examples
    --------
    >>> footprint_corners(np.array([[1.0, 0.5, 1.0]]), np.zeros(1), np.zeros(1), np.zeros(1))[0].tolist()
    [[-0.5, -0.5], [1.0, -0.5], [1.0, 0.5], [-0.5, 0.5]]
    """
    fp = xp.asarray(footprints)
    heading = xp.asarray(heading)
    c, s = xp.cos(heading)[..., None], xp.sin(heading)[..., None]
    f, r, w = fp[:, 0:1], fp[:, 1:2], fp[:, 2:3]
    along = xp.concatenate([-r, f, f, -r], axis=-1)
    across = xp.concatenate([-w, -w, w, w], axis=-1) / 2
    ax, ay = xp.asarray(ax)[..., None], xp.asarray(ay)[..., None]
    return xp.stack([ax + along * c - across * s, ay + along * s + across * c], axis=-1)


def footprint_polygons(footprints: Any, ax: Any, ay: Any, heading: Any) -> list:
    """Every body's footprint as a closed ``(5, 2)`` corner array at one instant (:func:`footprint_corners`).

    Parameters
    ----------
    footprints : array, shape (n + 1, 3)
    ax, ay, heading : array, shape (n + 1,)
        Axle midpoints and headings.

    Returns
    -------
    list of numpy.ndarray

    Examples
    --------
    >>> footprint_polygons(np.array([[1.0, 0.5, 1.0]]), np.zeros(1), np.zeros(1), np.zeros(1))[0][:2].tolist()
    [[-0.5, -0.5], [1.0, -0.5]]
    """
    corners = footprint_corners(footprints, np.ravel(ax), np.ravel(ay), np.ravel(heading))
    return [np.concatenate([c, c[:1]]) for c in corners]
