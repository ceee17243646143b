"""Degree of nonholonomy over the (alpha_1, alpha_2) torus, for n = 2 and n = 3."""

from __future__ import annotations

import math

import numpy as np

from . import common  # noqa: F401
from ..analysis.nonholonomy import nonholonomy

__all__ = ["degree_map", "plot_degree_map", "plot_degree_maps"]


def degree_map(n: int, samples: int = 64, rest: float | list[float] = 0.3):
    """Degrees on the grid alpha_1, alpha_2 = k 2 pi / samples (exact multiples of pi/4 included when
    ``samples`` is a multiple of 8); the other angles alpha_3..alpha_n are ``rest`` (one value for all,
    or a list of n - 2). Returns (grid, degrees) with ``degrees[j, i]`` at (alpha_1, alpha_2) = (g[i], g[j])."""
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
    """The degree over the (alpha_1, alpha_2) torus for ``n >= 2`` trailers, the other angles fixed at
    ``alpha[2:]``, with the configuration ``alpha`` marked. Returns the figure and
    ``{"grid", "degree", "rest", "point"}``."""
    import matplotlib.pyplot as plt

    from ..errors import NTrailerError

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
    return fig, {"grid": g, "degree": D, "rest": alpha[2:], "point": tuple(alpha[:2])}


def plot_degree_maps(samples: int = 64):
    """Side-by-side maps for n = 2 and n = 3 (alpha_3 = 0.3); singular lines show as bands."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
    data = {}
    for ax, n in zip(axes, (2, 3)):
        g, D = degree_map(n, samples)
        levels = sorted(set(D.ravel()))
        m = ax.pcolormesh(g, g, D, shading="nearest", cmap="viridis", vmin=min(levels), vmax=max(levels))
        ax.set_xlabel("α₁ (rad)")
        ax.set_ylabel("α₂ (rad)")
        ax.set_title(f"n = {n}: degree of nonholonomy" + (" (α₃ = 0.3)" if n == 3 else ""))
        cb = fig.colorbar(m, ax=ax, ticks=levels)
        cb.set_label("degree")
        data[n] = D
    return fig, data
