"""Animations of a Trajectory: every body to scale, with axles, wheels, rods and fading traces."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from . import common  # noqa: F401
from ..errors import NTrailerError, field_error
from ..parsing import integer
from ..io import atomic_path, check_output, write_animation
from ..schema import vehicle_of

__all__ = ["animate", "body_outlines", "MAX_FRAMES"]

MAX_FRAMES = 1000  # the most frames one animation draws


def _rect(cx, cy, heading, back, front, half_width):
    """Corners (5 x 2, closed) of a box along ``heading`` from ``back`` behind to ``front`` ahead of (cx, cy)."""
    e = np.array([np.cos(heading), np.sin(heading)])
    l = np.array([-e[1], e[0]])
    c = np.array([cx, cy])
    pts = [c - back * e - half_width * l, c + front * e - half_width * l, c + front * e + half_width * l,
           c - back * e + half_width * l]
    return np.array(pts + pts[:1])


def body_outlines(ds: xr.Dataset, i: int) -> dict:
    """What an animation frame draws at sample ``i``, placed by the hitch geometry [2.1] and [2.3].

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory.
    i : int
        The sample.

    Returns
    -------
    dict
        ``boxes`` (one closed 5 x 2 outline per body), ``wheels`` (two per body), ``rods`` (segments:
        each trailer's drawbar from its axle to its hitch, and the hitch arm from the front body's axle
        back to it where the hitch is off the axle, spec §11), ``coms`` (every body's centre of mass)
        and ``com`` (B0's); a steered tractor (spec §13) adds ``front_wheels`` (two, turned by the
        steering angle, on its front axle ``wheelbase`` ahead of the rear one).

    Examples
    --------
    >>> from ntrailer import State, Vehicle, simulate
    >>> truck = Vehicle(mass=[2.0, 1.0], inertia=[1.0, 0.5], com=[0.3, 0.1], drawbar=[1.0], hitch_offset=[0.2])
    >>> out = body_outlines(simulate(truck, State(1.0, 0.0, [0.0]), 1.0, dt=0.5), 0)
    >>> len(out["boxes"]), len(out["wheels"]), [r.tolist() for r in out["rods"]]
    (2, 4, [[[-1.2, 0.0], [-0.2, 0.0]], [[-0.2, 0.0], [0.0, 0.0]]])
    """
    v = vehicle_of(ds)
    ell, n = common.drawing_scale(v), v.n
    X, Y, H = ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i]
    w = 0.22 * ell
    boxes, wheels, rods, coms, front_wheels = [], [], [], [], []
    if v.steered:
        d = float(ds.steer.values[i])
        e0, l0 = np.array([np.cos(H[0]), np.sin(H[0])]), np.array([-np.sin(H[0]), np.cos(H[0])])
        for side in (-1, 1):
            cx, cy = np.array([X[0], Y[0]]) + v.wheelbase * e0 + side * 1.15 * w * l0
            front_wheels.append(_rect(cx, cy, H[0] + d, 0.12 * ell, 0.12 * ell, 0.05 * ell))
    # the bodies' footprints: an optimal plan's own (its scene's), else the default the planner uses too
    fp = (np.asarray(json.loads(ds.attrs["scene"])["footprints"]) if "scene" in ds.attrs else v.footprints)
    for k in range(n + 1):
        a = v.com[k]
        front, back, width = fp[k]
        boxes.append(_rect(X[k], Y[k], H[k], back, front, width / 2))
        e, l = np.array([np.cos(H[k]), np.sin(H[k])]), np.array([-np.sin(H[k]), np.cos(H[k])])
        for side in (-1, 1):
            cx, cy = np.array([X[k], Y[k]]) + side * 1.15 * w * l
            wheels.append(_rect(cx, cy, H[k], 0.12 * ell, 0.12 * ell, 0.05 * ell))
        coms.append((X[k] + a * e[0], Y[k] + a * e[1]))  # [2.3]
        if k >= 1:  # drawbar from B_k's axle forward to hitch k, b_k behind B_(k-1)'s axle [2.1]
            b = v.hitch_offset[k - 1]
            hx, hy = X[k - 1] - b * np.cos(H[k - 1]), Y[k - 1] - b * np.sin(H[k - 1])
            rods.append(np.array([[X[k], Y[k]], [hx, hy]]))
            if b != 0:
                rods.append(np.array([[hx, hy], [X[k - 1], Y[k - 1]]]))
    return {"boxes": boxes, "wheels": wheels, "rods": rods, "com": coms[0], "coms": coms, "front_wheels": front_wheels}


def animate(ds: xr.Dataset, path: str | os.PathLike[str], *, follow: bool = True, fps: int = 25,
            frames: int = 200, trail: float = 0.25, overwrite: bool = False,
            progress: Callable[[int, int], None] | None = None) -> Path:
    """Write an animation of a Trajectory to ``path`` (``.gif``, or ``.mp4`` when ffmpeg is present).

    Parameters
    ----------
    follow : bool
        Camera follows the convoy (default), the bodies large enough to see; False: fixed, framing the whole run.
        A plan's animation draws its path (the last axle's, dashed) and an optimal plan's its obstacles.
    fps, frames : int
        Frame rate and number of frames (samples are picked evenly from the trajectory).
    trail : float
        Length of the fading axle traces, as a fraction of the run.
    progress : callable, optional
        Called as ``progress(frame, total)`` while frames are rendered.
    overwrite : bool
        Replace an existing file (default: refuse).

    Returns
    -------
    pathlib.Path
        The file written (all or nothing: rendered to a temporary file, then renamed).

    Raises
    ------
    NTrailerError
        When ``path`` exists and ``overwrite`` is false, or its suffix is not ``.gif``/``.mp4``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from ntrailer import State, convoy, simulate
    >>> traj = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.25)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     out = animate(traj, pathlib.Path(d) / "run.gif", frames=3)
    ...     out.name, out.stat().st_size > 0
    ('run.gif', True)
    """
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.collections import LineCollection

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise field_error("out", str(path), "a file name ending in .gif or .mp4")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise NTrailerError("writing .mp4 needs ffmpeg, which is not installed (apt-get install ffmpeg); "
                            "write a .gif instead")
    check_output(path, overwrite=overwrite, suffixes=(".gif", ".mp4"))
    integer("fps", fps, 1)
    if integer("frames", frames, 1) > MAX_FRAMES:  # each frame is drawn and encoded: about 0.1 s apiece
        raise field_error("frames", frames, f"at most {MAX_FRAMES} (each frame is drawn and encoded, about 0.1 s "
                          "apiece; at 25 fps that is 40 s of animation)")
    T = ds.sizes["time"]
    idx = np.unique(np.linspace(0, T - 1, min(frames, T)).astype(int))

    vehicle = vehicle_of(ds)
    ell, n = common.drawing_scale(vehicle), vehicle.n
    AX, AY = ds.axle_x.values, ds.axle_y.values
    pad = 1.5 * ell
    fig, ax = plt.subplots(figsize=(7, 6), dpi=80)
    ax.set_aspect("equal")
    ax.set_xlabel("x (length units)")
    ax.set_ylabel("y (length units)")
    span = max(np.ptp(AX), np.ptp(AY), 2 * ell) / 2 + pad
    cx0, cy0 = (AX.max() + AX.min()) / 2, (AY.max() + AY.min()) / 2
    view = max((n + 1) * ell, 3 * ell)
    colors = plt.get_cmap("tab10")
    if "plan" in ds.attrs or "optimal" in ds.attrs:  # a plan: the last axle's path, dashed
        ax.plot(AX[:, -1], AY[:, -1], color="0.35", ls="--", lw=1, label=f"planned path of B{n}")
    if "scene" in ds.attrs:  # an optimal plan's obstacles
        from matplotlib.patches import Polygon as Patch

        for p in json.loads(ds.attrs["scene"])["obstacles"]:
            ax.add_patch(Patch(np.asarray(p), closed=True, fc="0.6", ec="0.2"))
    traces = [LineCollection([], colors=[colors(k % 10)], linewidths=1.2) for k in range(n + 1)]
    for lc in traces:
        ax.add_collection(lc)
    boxes = [ax.fill([], [], fc=colors(k % 10), ec="k", alpha=0.55, lw=1)[0] for k in range(n + 1)]
    wheels = [ax.fill([], [], fc="k")[0] for _ in range(2 * (n + 1) + 2 * vehicle.steered)]
    rods = [ax.plot([], [], "k-", lw=2)[0] for _ in range(n + sum(b != 0 for b in vehicle.hitch_offset))]
    axles = ax.plot([], [], "ko", ms=3)[0]
    com = ax.plot([], [], "o", color="C3", ms=6, mec="k", label="B0 centre of mass")[0]
    coms = ax.plot([], [], "o", color="C3", ms=4, mec="k", alpha=0.8, label="trailers' centres of mass")[0]
    ax.legend(loc="upper right", fontsize=8)
    title = ax.set_title("")
    t = ds.time.values
    trail_len = max(2, int(trail * T))

    def draw(j):
        i = idx[j]
        o = body_outlines(ds, i)
        for k, b in enumerate(o["boxes"]):
            boxes[k].set_xy(b)
        for k, wpts in enumerate(o["wheels"] + o["front_wheels"]):
            wheels[k].set_xy(wpts)
        for k, r in enumerate(o["rods"]):
            rods[k].set_data(r[:, 0], r[:, 1])
        axles.set_data(AX[i], AY[i])
        com.set_data([o["com"][0]], [o["com"][1]])
        coms.set_data([c[0] for c in o["coms"][1:]], [c[1] for c in o["coms"][1:]])
        lo = max(0, i - trail_len)
        for k, lc in enumerate(traces):
            pts = np.column_stack([AX[lo : i + 1, k], AY[lo : i + 1, k]])
            segs = np.stack([pts[:-1], pts[1:]], axis=1) if len(pts) > 1 else np.zeros((0, 2, 2))
            lc.set_segments(segs)
            alpha = np.linspace(0.05, 1.0, len(segs)) if len(segs) else []
            base = np.array(colors(k % 10))
            lc.set_color([(*base[:3], al) for al in alpha])
        if follow:
            mx, my = AX[i].mean(), AY[i].mean()
            ax.set_xlim(mx - view, mx + view)
            ax.set_ylim(my - view, my + view)
        else:
            ax.set_xlim(cx0 - span, cx0 + span)
            ax.set_ylim(cy0 - span, cy0 + span)
        title.set_text(f"n = {n}, t = {t[i]:.2f}" + (f", steering {np.degrees(ds.steer.values[i]):+.1f}°"
                                                     if vehicle.steered else ""))
        if progress is not None:
            progress(j + 1, len(idx))
        return [*boxes, *wheels, *rods, axles, com, coms, *traces, title]

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), blit=False)
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)
    with atomic_path(path, overwrite=overwrite) as tmp:
        write_animation(anim, tmp, writer)
    plt.close(fig)
    return path
