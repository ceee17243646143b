"""The picture of a plan (spec §12): the path with snapshots of the convoy, and F(t), tau(t) below."""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from . import common  # noqa: F401  (selects the headless backend)
from ..bodies import footprint_polygons
from ..schema import vehicle_of
from ..units import axis, spoken, system_of
from .common import label_snapshots, rods, snapshot_indices

__all__ = ["plot_plan", "plot_scene"]



def plot_plan(ds: xr.Dataset, replayed: xr.Dataset | None = None, *, snapshots: int = 7):
    """Figure of a plan made by :func:`ntrailer.plan.plan`: the plane (the last axle's path, B0's path, the
    convoy at ``snapshots`` instants, every body an outline with its axle), and below the traction
    ``F(t)`` and torque ``tau(t)`` found by inverse dynamics; with ``replayed`` (:func:`ntrailer.plan.replay`)
    also the replay's deviation from the path, on a log scale.

    Returns the matplotlib Figure.

    Parameters
    ----------
    ds : xarray.Dataset
        A plan.
    replayed : xarray.Dataset, optional
        Its replay (adds the replayed path and the deviation panel).
    snapshots : int
        Instants of the convoy drawn (default 7).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> v = Vehicle(mass=[2.0, 1.0], inertia=[0.6, 0.2], com=[0.4, 0.0], drawbar=[1.0], hitch_offset=[0.0])
    >>> fig = plot_plan(plan(v, Waypoints([[0, 0], [6, 1], [12, 1]]), speed=1.0, dt=0.5))
    >>> len(fig.axes)                   # the plane, F(t), tau(t)
    3
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as Patch

    info = json.loads(ds.attrs["plan"])
    v, n = vehicle_of(ds), int(ds.attrs["n"])
    t = ds.time.values
    rows = 3 if replayed is not None else 2
    fig = plt.figure(figsize=(11, 4.2 + 1.9 * rows), layout="constrained")
    grid = fig.add_gridspec(2 + rows, 1, height_ratios=[2.2, 2.2] + [1] * rows)
    ax = fig.add_subplot(grid[:2, 0])
    fp = v.footprints
    P = np.column_stack([ds.axle_x.values[:, n], ds.axle_y.values[:, n]])
    every = np.column_stack([ds.axle_x.values.ravel(), ds.axle_y.values.ravel()])
    _road(ax, info["path"], P, every, fp)
    colors = plt.get_cmap("tab10")
    idx = snapshot_indices(ds, fp, snapshots)  # spaced by distance, none covering another
    labels = []  # each snapshot's time, written off every body once all are drawn
    for j, i in enumerate(idx):  # every body its own colour, later snapshots stronger
        shade = 0.25 + 0.75 * j / max(len(idx) - 1, 1)
        polygons = footprint_polygons(fp, ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i])
        for k, b in enumerate(polygons):
            ax.add_patch(Patch(b, closed=True, fc=colors(k % 10), alpha=0.15 + 0.3 * shade, ec=colors(k % 10),
                               lw=1.0, zorder=2, label=("B0 (the car)" if k == 0 else f"B{k}") if j == len(idx) - 1
                               else None))
        for r in rods(v, ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i]):
            ax.plot(r[:, 0], r[:, 1], "-", color="k", lw=1.8, zorder=3, solid_capstyle="round")
        labels.append((f"t = {t[i]:.3g}", polygons))
    label_snapshots(ax, labels)
    ax.plot(P[:, 0], P[:, 1], color="k", lw=1.3, zorder=3, label=f"B{n}'s axle: the planned path")
    if n:
        ax.plot(ds.axle_x[:, 0], ds.axle_y[:, 0], color="0.45", lw=0.9, ls="--", zorder=3, label="B0's axle")
    if replayed is not None:
        ax.plot(replayed.axle_x[:, n], replayed.axle_y[:, n], color="C3", lw=0.9, ls=":", zorder=3,
                label=f"B{n}'s axle, replayed")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    system = system_of(ds)
    ax.set_xlabel(axis("x", "length", system))
    ax.set_ylabel(axis("y", "length", system))
    desc = info["path"].get("maneuver") or ("waypoints" if "waypoints" in info["path"] else "curve")
    ax.set_title(f"n = {n}: {desc}, {info['direction']}: the last axle travels {info['length']:.4g} "
                 f"{spoken('length', system)} in {info['duration']:.4g} {spoken('time', system)}")
    ax.legend(fontsize=7, loc="best", ncol=2)

    a1 = fig.add_subplot(grid[2, 0])
    a1.plot(t, ds.force, lw=1.2, color="C0")
    a1.axhline(0, color="0.7", lw=0.6)
    a1.set_ylabel(axis("traction F\n", "force", system), fontsize=8)
    a1.tick_params(labelbottom=False)
    a2 = fig.add_subplot(grid[3, 0], sharex=a1)
    if "steer_rate" in ds and v.steered:
        a2.plot(t, ds.steer_rate, lw=1.2, color="C1")
        a2.set_ylabel(axis("steering rate\n", "angular_rate", system), fontsize=8)
    else:
        a2.plot(t, ds.torque, lw=1.2, color="C1")
        a2.set_ylabel(axis("yaw torque τ\n", "torque", system), fontsize=8)
    a2.axhline(0, color="0.7", lw=0.6)
    if replayed is not None:
        a2.tick_params(labelbottom=False)
        a3 = fig.add_subplot(grid[4, 0], sharex=a1)
        dev = np.maximum(replayed.deviation.values, 1e-17)
        a3.semilogy(replayed.time, dev, lw=1.1, color="C3")
        a3.set_ylabel(axis("replayed last axle\nfrom its plan", "length", system), fontsize=8)
        a3.set_xlabel(axis("t", "time", system))
    else:
        a2.set_xlabel(axis("t", "time", system))
    return fig


def _road(ax, path: dict, P: np.ndarray, every: np.ndarray, footprints: np.ndarray) -> None:
    """Draw a built-in maneuver's road under a plan: a lane change's two lanes (edges solid, the centre line
    dashed, each lane as wide as the shift), a u-turn's lane out and lane back (three times the widest body) with
    the turning area at their end, a reverse-into-bay's road and its bay (1.6 times the widest body, as deep as
    the last straight run plus the last body's rear overhang).

    ``path`` is the plan's record of its path (``attrs["plan"]["path"]``), ``P`` the last axle's samples,
    ``every`` every axle's (the road's extent), ``footprints`` the bodies' ``(front, rear, width)``.
    Waypoints and curves have no road: nothing is drawn."""
    from matplotlib.patches import Polygon as Patch

    m = path.get("maneuver")
    edge = dict(color="0.35", lw=1.4, zorder=1, solid_capstyle="butt")
    centre = dict(color="0.55", lw=1.0, ls=(0, (6, 5)), zorder=1)
    body_width = float(np.max(footprints[:, 2]))
    x0, x1 = float(every[:, 0].min()), float(every[:, 0].max())
    pad = 0.06 * max(x1 - x0, 1e-12)
    xs = [x0 - pad, x1 + pad]
    if m == "lane-change":  # two lanes, each as wide as the shift between their centres
        shift = float(path["width"])
        y0 = float(P[0, 1])
        lo, hi = sorted((y0, y0 + shift))
        half = 0.5 * abs(shift) if shift else body_width
        ax.fill_between(xs, lo - half, hi + half, color="0.93", zorder=0, lw=0)
        for y in (lo - half, hi + half):
            ax.plot(xs, [y, y], **edge)
        ax.plot(xs, [0.5 * (lo + hi)] * 2, **centre)
        ax.plot([], [], color="0.35", lw=1.4, label="road edges, lane centre line (dashed)")
    elif m == "u-turn":  # a lane out and a lane back, 2 radius apart, with room to turn at the end
        y0, R = float(P[0, 1]), float(path["radius"])
        half = 1.5 * body_width
        turn = float(P[0, 0]) + float(path.get("lead") or R)  # where the turn starts
        ax.fill_between(xs, y0 - half, y0 + 2 * R + half, color="0.93", zorder=0, lw=0)
        for y in (y0 - half, y0 + 2 * R + half):
            ax.plot(xs, [y, y], **edge)
        if 2 * R > 2 * half:  # the space between the lanes, up to the turning area
            ax.fill_between([xs[0], turn], y0 + half, y0 + 2 * R - half, color="white", zorder=0, lw=0)
            for y in (y0 + half, y0 + 2 * R - half):
                ax.plot([xs[0], turn], [y, y], **edge)
        ax.plot([], [], color="0.35", lw=1.4, label="the lanes and the turning area")
    elif m == "reverse-into-bay":
        depth = float(path.get("depth") or path.get("radius"))
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
        tail = P[np.searchsorted(arc, arc[-1] - 0.5 * depth)]
        d = P[-1] - tail
        d = d / max(float(np.hypot(*d)), 1e-300)  # into the bay
        r = np.array([-d[1], d[0]])
        mouth = P[-1] - depth * d
        w = 0.8 * body_width
        back = P[-1] + (float(footprints[-1, 1]) + 0.1 * depth) * d
        h = float((P[0] - mouth) @ -d)  # the start's distance out from the bay's mouth: the road's near lane
        reach = float(np.max(np.abs((every - mouth) @ r))) + pad
        bay = np.array([mouth + w * r, back + w * r, back - w * r, mouth - w * r])
        lane = 1.5 * body_width
        far = mouth - (h + lane) * d
        ax.add_patch(Patch(np.array([mouth - reach * r, mouth + reach * r, far + reach * r, far - reach * r]),
                           closed=True, fc="0.93", ec="none", zorder=0))
        ax.add_patch(Patch(bay, closed=True, fc="0.93", ec="none", zorder=0))
        ax.plot(*bay.T, **edge)
        for sgn in (1, -1):  # the road's near edge, broken by the bay's mouth, and its far edge
            ax.plot(*np.array([mouth + sgn * w * r, mouth + sgn * reach * r]).T, **edge)
        ax.plot(*np.array([far - reach * r, far + reach * r]).T, **edge)
        if h > 3 * lane:  # room for a second lane between the bay and the start's
            ax.plot(*np.array([mouth - (h - lane) * d - reach * r, mouth - (h - lane) * d + reach * r]).T, **centre)
        ax.plot([], [], color="0.35", lw=1.4, label="road edges and the bay")


def plot_scene(ds: xr.Dataset, *, snapshots: int = 8):
    """Figure of an optimal plan (:func:`ntrailer.plan.optimal.optimal_plan`): the scene (its obstacles, every
    body's footprint at ``snapshots`` instants, each body its own colour, the last axle's path and its goal), and
    beside it the traction, the steering angle (or the torque) and the shape angles over time against their limits.

    Parameters
    ----------
    ds : xarray.Dataset
        An optimal plan (``attrs["scene"]`` holds its obstacles, footprints and limits).
    snapshots : int
        Instants of the convoy drawn (default 8).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.optimal import Scene, optimal_plan
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> fig = plot_scene(optimal_plan(sled, Scene(start=State(u=0.0, omega=0.0), goal=(3.0, 0.0, 0.0)), intervals=10))
    >>> len(fig.axes)
    4
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as Patch

    scene = json.loads(ds.attrs["scene"])
    info = json.loads(ds.attrs["optimal"])
    v = vehicle_of(ds)
    fig = plt.figure(figsize=(13, 6.5), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=[1.4, 1])
    ax = fig.add_subplot(grid[:, 0])
    for p in scene["obstacles"]:
        ax.add_patch(Patch(np.asarray(p), closed=True, fc="0.55", ec="0.2", lw=1, zorder=1))
    colors = plt.get_cmap("tab10")
    fp = np.asarray(scene["footprints"])
    idx = snapshot_indices(ds, fp, snapshots)  # spaced by distance, none covering another
    labels = []  # each snapshot's time, written off every body once all are drawn
    for j, i in enumerate(idx):
        shade = 0.25 + 0.75 * j / max(len(idx) - 1, 1)
        polygons = footprint_polygons(fp, ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i])
        for k, b in enumerate(polygons):
            ax.add_patch(Patch(b, closed=True, fc=colors(k % 10), alpha=0.18 + 0.3 * shade, ec=colors(k % 10), lw=1,
                               zorder=2, label=("B0 (the car)" if k == 0 else f"B{k}") if j == len(idx) - 1
                               else None))
        for r in rods(v, ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i]):
            ax.plot(r[:, 0], r[:, 1], "-", color="k", lw=1.8, zorder=3, solid_capstyle="round")
        labels.append((f"t = {ds.time.values[i]:.3g}", polygons))
    label_snapshots(ax, labels)
    ax.plot(ds.axle_x[:, -1], ds.axle_y[:, -1], "k-", lw=1.2, label=f"B{v.n} axle (the last)")
    ax.plot(ds.axle_x[:, 0], ds.axle_y[:, 0], color="0.4", ls="--", lw=1, label="B0 rear axle")
    gx, gy, gh = scene["goal"]
    ax.annotate("", (gx + 0.8 * np.cos(gh), gy + 0.8 * np.sin(gh)), (gx, gy),
                arrowprops={"arrowstyle": "->", "color": "C3", "lw": 2})
    ax.plot([gx], [gy], "o", color="C3", label="goal (last axle)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    system = system_of(ds)
    ax.set_xlabel(axis("x", "length", system))
    ax.set_ylabel(axis("y", "length", system))
    ax.set_title(f"{scene['name']}: {info['duration']:.3g} {spoken('time', system)}, {len(idx)} snapshots (lighter: earlier)")
    ax.legend(fontsize=8, loc="best")
    t = ds.time.values
    a = fig.add_subplot(grid[0, 1])
    if "force" in ds:
        a.plot(t, ds.force, color="C0")
        Fmax = scene["limits"]["max_force"]
        if Fmax is not None:
            a.axhline(Fmax, color="C3", ls=":", lw=1)
            a.axhline(-Fmax, color="C3", ls=":", lw=1)
        a.set_ylabel(axis("traction F", "force", system))
    else:  # a kinematic plan (spec §15): its control is B0's acceleration; it has no traction
        a.plot(t, ds.acceleration, color="C0")
        a.set_ylabel(axis("acceleration", "acceleration", system))
    a.tick_params(labelbottom=False)
    a = fig.add_subplot(grid[1, 1])
    if "steer" in ds:
        a.plot(t, ds.steer, color="C1")
        for s in (v.steer_max, -v.steer_max):
            a.axhline(s, color="C3", ls=":", lw=1)
        a.set_ylabel("steering δ (rad)")
    elif "torque" in ds:
        a.plot(t, ds.torque, color="C1")
        a.set_ylabel(axis("torque τ", "torque", system))
    else:  # a torque-steered B0's kinematic plan: its yaw acceleration
        a.plot(t, ds.yaw_acceleration, color="C1")
        a.set_ylabel(axis("yaw acceleration", "angular_acceleration", system))
    a.tick_params(labelbottom=False)
    a = fig.add_subplot(grid[2, 1])
    for k in range(v.n):
        a.plot(t, ds.alpha[:, k], lw=1, color=colors((k + 1) % 10), label=f"α{k + 1}")
    limit = 0.5 * np.pi - scene["limits"]["margin"]
    if v.n:
        a.axhline(limit, color="C3", ls=":", lw=1, label="jack-knife limit")
        a.axhline(-limit, color="C3", ls=":", lw=1)
        a.legend(fontsize=7)
    a.set_ylabel("α (rad)")
    a.set_xlabel(axis("time", "time", system))
    fig.suptitle(f"optimal plan: {info['intervals']} intervals, {info['iterations']} IPOPT iterations in "
                 f"{info['solve_s']:.2g} s, collocation error {info['accuracy']:.2g}", fontsize=9)
    return fig
