"""Degree of nonholonomy over the (alpha_1, alpha_2) torus, for n = 2 and n = 3."""

from __future__ import annotations

import math

import numpy as np

from . import common  # noqa: F401
from ..analysis.nonholonomy import nonholonomy
from .figure_data import DegreeMap
from ..errors import NTrailerError

__all__ = ["degree_map", "plot_degree_map", "plot_degree_maps"]


def degree_map(n: int, samples: int = 64, rest: float | list[float] = 0.3):
    """The degree of nonholonomy (spec §9) on a grid of the (alpha_1, alpha_2) torus.

    Parameters
    ----------
    n : int
        The number of trailers, ``n >= 2``.
    samples : int, optional
        Grid points per angle: ``alpha = -pi + k 2 pi / samples`` (exact multiples of pi/4 included
        when ``samples`` is a multiple of 8).
    rest : float or list of float, optional
        The other angles alpha_3..alpha_n: one value for all, or a list of ``n - 2``.

    Returns
    -------
    grid : numpy.ndarray
        ``(samples,)``, the angles.
    degrees : numpy.ndarray
        ``(samples, samples)`` of int, ``degrees[j, i]`` at (alpha_1, alpha_2) = (grid[i], grid[j]).

    Raises
    ------
    ValueError
        When ``rest`` does not give ``n - 2`` angles.

    Examples
    --------
    n = 2: degree 4 (= n + 2) off the singular lines, 5 where cos alpha_1 = 0:

    >>> g, D = degree_map(2, samples=8)
    >>> sorted(set(D.ravel().tolist())), int(D[4, 2]), round(float(g[2]), 6)
    ([4, 5], 5, -1.570796)
    """
    others = [float(rest)] * (n - 2) if np.isscalar(rest) else [float(r) for r in rest]
    if len(others) != n - 2:
        raise ValueError(f"`rest` must give the n - 2 = {n - 2} angles alpha_3..alpha_n; got {len(others)}")
    g = np.arange(samples) * 2 * math.pi / samples - math.pi
    D = np.zeros((samples, samples), dtype=int)
    for i, a1 in enumerate(g):
        for j, a2 in enumerate(g):
            D[j, i] = nonholonomy(n, [a1, a2] + others).degree
    return g, D


def plot_degree_map(n: int, alpha, samples: int = 64):
    """The degree of nonholonomy (spec §9) over the (alpha_1, alpha_2) torus, a configuration marked.

    Parameters
    ----------
    n : int
        The number of trailers, ``n >= 2``.
    alpha : sequence of float
        A configuration (``n`` angles): it is marked, and ``alpha[2:]`` fixes the other angles.
    samples : int, optional
        Grid points per angle (:func:`degree_map`).

    Returns
    -------
    fig : matplotlib.figure.Figure
        The map.
    data : ~ntrailer.plot.figure_data.DegreeMap
        What is drawn.

    Raises
    ------
    NTrailerError
        When ``n < 2`` or ``alpha`` does not give ``n`` angles.

    Examples
    --------
    >>> fig, data = plot_degree_map(3, [0.0, 0.5, 0.3], samples=8)
    >>> data.rest, data.point, data.degree.shape
    ([0.3], (0.0, 0.5), (8, 8))
    """
    import matplotlib.pyplot as plt


    alpha = [float(a) for a in alpha]
    if n < 2:
        raise NTrailerError(f"`n` = {n}: the degree map is drawn over (alpha_1, alpha_2) and needs n >= 2",
                            field="n", value=n)
    if len(alpha) != n:
        raise NTrailerError(f"`alpha` must give n = {n} angles for the map; got {len(alpha)}", field="alpha",
                            value=alpha)
    g, D = degree_map(n, samples, rest=alpha[2:])
    fig, ax = plt.subplots(figsize=(6, 5), layout="constrained")
    levels = sorted(set(D.ravel()))
    m = ax.pcolormesh(g, g, D, shading="nearest", cmap="viridis", vmin=min(levels), vmax=max(levels))
    wrap = [(a + math.pi) % (2 * math.pi) - math.pi for a in alpha[:2]]
    ax.plot(*wrap, "r*", ms=12, mec="w", label="the given configuration")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("α₁ (rad)")
    ax.set_ylabel("α₂ (rad)")
    rest = ", ".join(f"α{k + 3} = {a:.3g}" for k, a in enumerate(alpha[2:]))
    ax.set_title(f"n = {n}: degree of nonholonomy" + (f" ({rest})" if rest else ""))
    fig.colorbar(m, ax=ax, ticks=levels).set_label("degree")
    return fig, DegreeMap(g, D, alpha[2:], tuple(alpha[:2]))


def plot_degree_maps(samples: int = 64):
    """Side-by-side maps of the degree of nonholonomy (spec §9) for n = 2 and n = 3 (alpha_3 = 0.3).

    Singular lines show as bands.

    Parameters
    ----------
    samples : int, optional
        Grid points per angle (:func:`degree_map`).

    Returns
    -------
    fig : matplotlib.figure.Figure
        The two maps.
    data : dict of int to ~ntrailer.plot.figure_data.DegreeMap
        The two maps by n.

    Examples
    --------
    >>> fig, data = plot_degree_maps(samples=8)
    >>> sorted(data), int(data[3].degree.max())
    ([2, 3], 8)
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
    data = {}
    for ax, n in zip(axes, (2, 3)):
        rest = [0.3] * (n - 2)
        g, D = degree_map(n, samples, rest)
        levels = sorted(set(D.ravel()))
        m = ax.pcolormesh(g, g, D, shading="nearest", cmap="viridis", vmin=min(levels), vmax=max(levels))
        ax.set_xlabel("α₁ (rad)")
        ax.set_ylabel("α₂ (rad)")
        ax.set_title(f"n = {n}: degree of nonholonomy" + (" (α₃ = 0.3)" if n == 3 else ""))
        cb = fig.colorbar(m, ax=ax, ticks=levels)
        cb.set_label("degree")
        data[n] = DegreeMap(g, D, rest)
    return fig, data
