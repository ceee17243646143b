"""The picture of one run: B0's path with snapshots of the convoy, and its time series."""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import common  # noqa: F401  (selects the headless backend)
from ..schema import vehicle_of
from ..units import axis, system_of
from ..bodies import footprint_polygons
from .common import label_snapshots, rods, snapshot_indices

__all__ = ["plot_trajectory"]


def plot_trajectory(ds: xr.Dataset, *, snapshots: int = 6):
    """Figure of a Trajectory: the plane (B0's path, the whole convoy at ``snapshots`` instants)
    beside time series of u, omega, the shape angles and the relative energy error (with forces: the
    energy balance).

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory.
    snapshots : int
        How many instants of the convoy to draw (default 6).

    Returns
    -------
    matplotlib.figure.Figure
        Save it with :func:`ntrailer.plot.save_figure`.

    Examples
    --------
    >>> from ntrailer import State, convoy, simulate
    >>> fig = plot_trajectory(simulate(convoy(2), State(1.0, 0.3, [0.2, 0.1]), 5.0, dt=0.1))
    >>> len(fig.axes)              # the plane and four time series
    5
    """
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 6.5), layout="constrained")
    grid = fig.add_gridspec(4, 2, width_ratios=[1.3, 1])
    ax = fig.add_subplot(grid[:, 0])
    t = ds.time.values
    ax.plot(ds.axle_x[:, 0], ds.axle_y[:, 0], color="k", lw=1.2, label="B0 axle midpoint")
    n = int(ds.attrs["n"])
    if n:
        ax.plot(ds.axle_x[:, -1], ds.axle_y[:, -1], color="0.6", lw=0.8, ls="--", label=f"B{n} axle midpoint")
    colors = plt.get_cmap("tab10")

    from matplotlib.patches import Polygon as Patch

    v = vehicle_of(ds)
    fp = v.footprints  # the bodies as the planner and the animation see them
    idx = snapshot_indices(ds, fp, snapshots)  # spaced by distance, none covering another
    labels = []  # each snapshot's time, written off every body once all are drawn
    for j, i in enumerate(idx):  # every body its own colour (the legend's), later snapshots stronger
        shade = 0.35 + 0.65 * j / max(len(idx) - 1, 1)
        xs, ys = ds.axle_x[i].values, ds.axle_y[i].values
        polygons = footprint_polygons(fp, xs, ys, ds.heading.values[i])
        for k, body in enumerate(polygons):
            ax.add_patch(Patch(body, closed=True, fc=colors(k % 10), alpha=0.2 + 0.4 * shade, ec=colors(k % 10),
                               lw=1.2, zorder=2, label=(("B0 (the car)" if k == 0 else f"B{k}") if j == len(idx) - 1
                                                        else None)))
        for r in rods(v, xs, ys, ds.heading.values[i]):  # each drawbar and hitch arm, thick enough to see
            ax.plot(r[:, 0], r[:, 1], "-", color="k", lw=2.0, zorder=3, solid_capstyle="round")
        ax.plot(xs, ys, "o", color="k", ms=3, zorder=4)  # the axles
        labels.append((f"t = {t[i]:.3g}", polygons))
    label_snapshots(ax, labels)
    ax.set_aspect("equal", adjustable="datalim")
    system = system_of(ds)
    ax.set_xlabel(axis("x", "length", system))
    ax.set_ylabel(axis("y", "length", system))
    ax.set_title(f"n = {n}: path of B0 and snapshots of the convoy")
    ax.legend(fontsize=8, loc="best", ncol=2)

    series = [
        ("u", ds.u, axis("u", "speed", system)),
        ("steer", ds.steer, "steering δ (rad)") if v.steered else ("omega", ds.omega, axis("ω", "angular_rate", system)),
    ]
    for row, (_, da, label) in enumerate(series):
        a_ = fig.add_subplot(grid[row, 1])
        a_.plot(t, da, lw=1)
        a_.set_ylabel(label)
        a_.tick_params(labelbottom=False)
    a_ = fig.add_subplot(grid[2, 1])
    for k in range(n):
        a_.plot(t, ds.alpha[:, k], lw=1, label=f"α{k + 1}")
    if n:
        a_.legend(fontsize=7, ncol=min(n, 5))
    a_.set_ylabel("α (rad)")
    a_.tick_params(labelbottom=False)
    a_ = fig.add_subplot(grid[3, 1])
    E = ds.energy.values
    if "work" in ds:  # forced: energy and work, and the balance's error (spec §11)
        a_.plot(t, E - E[0], lw=1, color="C3", label="E − E(0)")
        a_.plot(t, ds.work.values, lw=1, ls="--", color="k", label="work")
        err = np.max(np.abs(E - E[0] - ds.work.values)) / max(np.max(np.abs(E)), 1e-300)
        a_.legend(fontsize=7, title=f"max |E − E(0) − work| / max E = {err:.1e}", title_fontsize=7)
        a_.set_ylabel(axis("energy", "energy", system))
    else:
        a_.plot(t, E / E[0] - 1 if E[0] else E - E[0], lw=1, color="C3")
        a_.set_ylabel("E/E(0) − 1")
    a_.set_xlabel(axis("time", "time", system))
    how = {"heyoka": "heyoka's Taylor method", "scipy": "scipy's DOP853", "jax": "diffrax's Dopri8 (JAX)"}.get(
        str(ds.attrs.get("engine")), str(ds.attrs.get("engine")))
    fig.suptitle(f"integrated by {how}, tolerance {float(ds.attrs['tol']):.2g} per step", fontsize=9)
    return fig
