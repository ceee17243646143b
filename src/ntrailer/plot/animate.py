"""Animations of a Trajectory: every body to scale, with axles, wheels, rods and fading traces."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from . import common  # noqa: F401
from ..errors import field_error
from ..parsing import integer
from ..io import atomic_path, check_output, write_video
from ..schema import vehicle_of
from ..units import axis, system_of

__all__ = ["animate", "body_outlines", "MAX_FRAMES", "MAX_GIF_PIXELS", "SIZE"]

MAX_FRAMES = 1000  # the most frames one animation draws


def _rect(cx, cy, heading, back, front, half_width):
    """Corners (5 x 2, closed) of a box along ``heading`` from ``back`` behind to ``front`` ahead of (cx, cy)."""
    e = np.array([np.cos(heading), np.sin(heading)])
    l = np.array([-e[1], e[0]])
    c = np.array([cx, cy])
    pts = [c - back * e - half_width * l, c + front * e - half_width * l, c + front * e + half_width * l,
           c - back * e + half_width * l]
    return np.array(pts + pts[:1])


def _footprints(ds, vehicle) -> np.ndarray:
    """The bodies' footprints a run is drawn with: an optimal plan's own (its scene's), else the vehicle's."""
    return np.asarray(json.loads(ds.attrs["scene"])["footprints"]) if "scene" in ds.attrs else vehicle.footprints


def body_outlines(ds: xr.Dataset, i: int, *, vehicle=None, footprints=None) -> dict:
    """What an animation frame draws at sample ``i``, placed by the hitch geometry [2.1] and [2.3].

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory.
    i : int
        The sample.
    vehicle, footprints : optional
        The run's vehicle and its bodies' footprints, where the caller has them already (an animation reads them
        once, not at every frame); default read from ``ds``.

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
    v = vehicle_of(ds) if vehicle is None else vehicle
    ell, n = common.drawing_scale(v), v.n
    X, Y, H = ds.axle_x.values[i], ds.axle_y.values[i], ds.heading.values[i]
    boxes, wheels, coms, front_wheels = [], [], [], []
    fp = footprints if footprints is not None else _footprints(ds, v)

    def wheel(centre, heading, width):  # a tyre sized by its body's width (a real one: 1 m by 0.3 m on 2.5 m)
        return _rect(*centre, heading, 0.2 * width, 0.2 * width, 0.06 * width)

    if v.steered:
        d = float(ds.steer.values[i])
        e0, l0 = np.array([np.cos(H[0]), np.sin(H[0])]), np.array([-np.sin(H[0]), np.cos(H[0])])
        for side in (-1, 1):
            front_wheels.append(wheel(np.array([X[0], Y[0]]) + v.wheelbase * e0 + side * 0.38 * fp[0][2] * l0,
                                      H[0] + d, fp[0][2]))
    for k in range(n + 1):
        a = v.com[k]
        front, back, width = fp[k]
        boxes.append(_rect(X[k], Y[k], H[k], back, front, width / 2))
        e, l = np.array([np.cos(H[k]), np.sin(H[k])]), np.array([-np.sin(H[k]), np.cos(H[k])])
        for side in (-1, 1):
            wheels.append(wheel(np.array([X[k], Y[k]]) + side * 0.38 * width * l, H[k], width))
        coms.append((X[k] + a * e[0], Y[k] + a * e[1]))  # [2.3]
    rods = common.rods(v, X, Y, H)  # each drawbar to its hitch, and a hitch arm where it is off the axle [2.1]
    return {"boxes": boxes, "wheels": wheels, "rods": rods, "com": coms[0], "coms": coms, "front_wheels": front_wheels}


#: The default frame size in pixels (width, height).
SIZE = (1280, 720)
#: A GIF's frames are held in memory until it is written: at most this many pixels over all frames (0.3 GB).
MAX_GIF_PIXELS = 300_000_000


class _Frames:
    """The frames of one animation, drawn by blitting: the axes, walls, paths and the panel's curves are drawn
    once into a background; each frame restores it and draws only what moves (bodies, wheels, rods, traces, the
    title, the panel's cursor). A following camera jumps: it re-centres (and redraws the background) only when
    the convoy leaves the middle of the view, so that most frames are blitted."""

    def __init__(self, ds, *, follow: bool, frames: int, trail: float, size: tuple[int, int], panel: bool):
        import matplotlib.pyplot as plt
        from matplotlib.collections import LineCollection, PolyCollection
        from matplotlib.patches import Patch

        self.ds, self.follow = ds, follow
        T = ds.sizes["time"]
        self.idx = np.unique(np.linspace(0, T - 1, min(frames, T)).astype(int))
        self.vehicle = v = vehicle_of(ds)
        self.footprints = _footprints(ds, v)  # read once: every frame draws with them
        self.system = system_of(ds)
        ell, n = common.drawing_scale(v), v.n
        self.AX, self.AY, self.t = ds.axle_x.values, ds.axle_y.values, ds.time.values
        self.trail_len = max(2, int(trail * T))
        width, height = size
        self.fig = fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
        if panel:
            grid = fig.add_gridspec(3, 2, width_ratios=(1.7, 1.0), left=0.06, right=0.98, top=0.92, bottom=0.09,
                                    wspace=0.18, hspace=0.12)
            self.ax = ax = fig.add_subplot(grid[:, 0])
        else:
            self.ax = ax = fig.add_axes((0.07, 0.09, 0.9, 0.83))
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(axis("x", "length", self.system))
        ax.set_ylabel(axis("y", "length", self.system))
        self.colors = colors = plt.get_cmap("tab10")
        if "plan" in ds.attrs or "optimal" in ds.attrs:  # a plan: the last axle's path, dashed
            ax.plot(self.AX[:, -1], self.AY[:, -1], color="0.35", ls="--", lw=1.2, label=f"planned path of B{n}")
        if "scene" in ds.attrs:  # an optimal plan's obstacles
            obstacles = [np.asarray(p) for p in json.loads(ds.attrs["scene"])["obstacles"]]
            if obstacles:
                ax.add_collection(PolyCollection(obstacles, facecolors="0.6", edgecolors="0.2"))
        self.boxes = PolyCollection([], facecolors=[colors(k % 10) for k in range(n + 1)], edgecolors="k",
                                    alpha=0.6, linewidths=1.2, animated=True)
        self.wheels = PolyCollection([], facecolors="k", edgecolors="k", animated=True)
        self.rods = LineCollection([], colors="k", linewidths=2.5, animated=True)
        self.traces = LineCollection([], linewidths=1.5, animated=True)
        for art in (self.traces, self.rods, self.boxes, self.wheels):
            ax.add_collection(art)
        self.axles = ax.plot([], [], "ko", ms=4, animated=True)[0]
        self.coms = ax.plot([], [], "o", color="C3", ms=6, mec="k", animated=True)[0]
        handles = [Patch(fc=colors(k % 10), ec="k", alpha=0.6, label="B0 (tractor)" if k == 0 else f"B{k}")
                   for k in range(n + 1)][:10]
        ax.legend(handles=ax.get_legend_handles_labels()[0] + handles, loc="upper right", fontsize=8, ncol=2,
                  framealpha=0.85)
        self.title = fig.text(0.5, 0.965, "", ha="center", va="center", fontsize=12, animated=True)
        self.cursors = []
        if panel:
            self._panel(grid)
        lo = np.array([self.AX.min(), self.AY.min()]) - 1.5 * ell
        hi = np.array([self.AX.max(), self.AY.max()]) + 1.5 * ell
        self.whole = (lo, hi)
        self.half = max((n + 1) * ell, 3 * ell)  # a following camera's half height
        self.centre = None
        self.background = None
        self.redraws = 0  # how often the background was drawn (a test reads it)

    def _panel(self, grid) -> None:
        """Time series beside the plane: B0's speed, its steering (or yaw rate), every shape angle; a cursor."""
        ds, t, s = self.ds, self.t, self.system
        rows = [(ds.u, axis("u", "speed", s)),
                (ds.steer, "steering δ (rad)") if self.vehicle.steered else (ds.omega, axis("ω", "angular_rate", s)),
                (ds.alpha, "α (rad)")]
        for r, (da, label) in enumerate(rows):
            a = self.fig.add_subplot(grid[r, 1])
            values = np.asarray(da.values, dtype=float).reshape(len(t), -1)
            for k in range(values.shape[1]):
                a.plot(t, values[:, k], lw=1.2, color=self.colors((k + 1) % 10) if da.name == "alpha" else "C0",
                       label=f"α{k + 1}" if da.name == "alpha" else None)
            if da.name == "alpha" and values.shape[1]:
                a.legend(fontsize=7, ncol=min(values.shape[1], 5), loc="upper left")
            a.set_ylabel(label, fontsize=9)
            a.tick_params(labelsize=8, labelbottom=r == len(rows) - 1)
            if r == len(rows) - 1:
                a.set_xlabel(axis("time", "time", s), fontsize=9)
            self.cursors.append(a.axvline(t[0], color="C3", lw=1.2, animated=True))

    def __len__(self) -> int:
        return len(self.idx)

    def _frame_on(self, centre, hx: float, hy: float) -> None:
        """Limits centred on ``centre`` covering half-sizes ``hx``, ``hy``, widened to the axes' own proportions
        (equal scales on both axes, the axes' box unchanged)."""
        box = self.ax.get_position()
        ratio = (box.width * self.fig.get_figwidth()) / (box.height * self.fig.get_figheight())
        hx, hy = max(hx, hy * ratio), max(hy, hx / ratio)
        self.ax.set_xlim(centre[0] - hx, centre[0] + hx)
        self.ax.set_ylim(centre[1] - hy, centre[1] + hy)

    def _view(self, i: int) -> bool:
        """Set the plane's limits for sample ``i``; True where they changed (the background must be redrawn)."""
        if not self.follow:
            if self.centre is not None:
                return False
            lo, hi = self.whole
            self.centre = (lo + hi) / 2
            self._frame_on(self.centre, *((hi - lo) / 2))
            return True
        if self.centre is not None:
            (x0, x1), (y0, y1) = self.ax.get_xlim(), self.ax.get_ylim()
            cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
            if (np.abs(self.AX[i] - cx) < 0.75 * hx).all() and (np.abs(self.AY[i] - cy) < 0.75 * hy).all():
                return False
        self.centre = np.array([self.AX[i].mean(), self.AY[i].mean()])
        self._frame_on(self.centre, self.half, self.half)
        return True

    def _update(self, j: int) -> None:
        """Move the animated artists to frame ``j``."""
        i = int(self.idx[j])
        o = body_outlines(self.ds, i, vehicle=self.vehicle, footprints=self.footprints)
        self.boxes.set_verts(o["boxes"])
        self.wheels.set_verts(o["wheels"] + o["front_wheels"])
        self.rods.set_segments(o["rods"])
        self.axles.set_data(self.AX[i], self.AY[i])
        self.coms.set_data([c[0] for c in o["coms"]], [c[1] for c in o["coms"]])
        lo = max(0, i - self.trail_len)
        segs, cols = [], []
        for k in range(self.vehicle.n + 1):
            pts = np.column_stack([self.AX[lo : i + 1, k], self.AY[lo : i + 1, k]])
            if len(pts) > 1:
                segs.extend(np.stack([pts[:-1], pts[1:]], axis=1))
                base = self.colors(k % 10)
                cols.extend((*base[:3], a) for a in np.linspace(0.05, 1.0, len(pts) - 1))
        self.traces.set_segments(segs)
        self.traces.set_color(cols if cols else "k")
        steer = (f", steering {np.degrees(self.ds.steer.values[i]):+.1f}°" if self.vehicle.steered else "")
        unit_t = "" if self.system == "unit-free" else " s"
        self.title.set_text(f"n = {self.vehicle.n}, t = {self.t[i]:.2f}{unit_t}{steer}")
        for c in self.cursors:
            c.set_xdata([self.t[i], self.t[i]])

    def render(self, j: int) -> np.ndarray:
        """Frame ``j`` as an RGB image, ``(height, width, 3)`` uint8."""
        canvas = self.fig.canvas
        if self._view(int(self.idx[j])) or self.background is None:
            canvas.draw()  # the animated artists are left out of a full draw
            self.background = canvas.copy_from_bbox(self.fig.bbox)
            self.redraws += 1
        self._update(j)
        canvas.restore_region(self.background)
        for art in (self.traces, self.rods, self.boxes, self.wheels, self.axles, self.coms):
            self.ax.draw_artist(art)
        for c in self.cursors:
            c.axes.draw_artist(c)
        self.fig.draw_artist(self.title)
        canvas.blit(self.fig.bbox)
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def animation(self):
        """A matplotlib animation of the same frames (full draws): what a notebook displays (``to_jshtml``)."""
        from matplotlib import animation

        for art in (self.traces, self.rods, self.boxes, self.wheels, self.axles, self.coms, self.title, *self.cursors):
            art.set_animated(False)
        me = self

        class ConvoyAnimation(animation.FuncAnimation):
            """A FuncAnimation that a notebook shows as an interactive player (``to_jshtml``) by default."""

            def _repr_html_(self):
                import matplotlib as mpl

                return super()._repr_html_() if mpl.rcParams["animation.html"] != "none" else self.to_jshtml()

        def draw(j):
            me._view(int(me.idx[j]))
            me._update(j)
            return []

        return ConvoyAnimation(self.fig, draw, frames=len(self.idx), blit=False, interval=40)

    def close(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.fig)


def _size(size) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in size)
    except (TypeError, ValueError):
        raise field_error("size", size, "(width, height) in pixels, e.g. (1280, 720)") from None
    if not (64 <= w <= 3840 and 64 <= h <= 2160) or (w, h) != tuple(size):
        raise field_error("size", size, "whole pixels, 64 to 3840 wide and 64 to 2160 high")
    return w, h


def animate(ds: xr.Dataset, path: str | os.PathLike[str] | None = None, *, follow: bool = True, fps: int = 25,
            frames: int = 200, trail: float = 0.25, size: tuple[int, int] = SIZE, panel: bool = False,
            overwrite: bool = False, progress: Callable[[int, int], None] | None = None):
    """Write an animation of a Trajectory to ``path`` (``.gif`` or ``.mp4``), or return one to display.

    Frames are blitted (only what moves is drawn again), so that they render at interactive speed
    (``benchmarks/bench_animate.py``); MP4 is encoded by the ffmpeg that the imageio-ffmpeg wheel carries.

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory (a run or a plan: a plan's path, dashed, and an optimal plan's obstacles are drawn too).
    path : str or os.PathLike, optional
        The file. Absent: a matplotlib animation is returned, which a notebook displays as a player.
    follow : bool
        The camera follows the convoy (default), re-centring when it leaves the middle of the view; False: fixed,
        framing the whole run.
    fps, frames : int
        Frame rate and number of frames (samples are picked evenly from the trajectory; at most ``MAX_FRAMES``).
    trail : float
        Length of the fading axle traces, as a fraction of the run.
    size : (int, int)
        The frame's width and height in pixels (default 1280 x 720).
    panel : bool
        A time-series panel beside the plane: B0's speed, its steering (or yaw rate) and the shape angles, with a
        cursor at the frame's time.
    overwrite : bool
        Replace an existing file (default: refuse).
    progress : callable, optional
        Called as ``progress(frame, total)`` while frames are rendered.

    Returns
    -------
    pathlib.Path or matplotlib.animation.FuncAnimation
        The file written (all or nothing: rendered to a temporary file, then renamed); without ``path``, the
        animation (its ``to_jshtml()``, ``to_html5_video()`` and ``save`` are matplotlib's).

    Raises
    ------
    NTrailerError
        When ``path`` exists and ``overwrite`` is false, its suffix is not ``.gif``/``.mp4``, a GIF would hold
        more than ``MAX_GIF_PIXELS`` in memory, or a setting is out of range.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from ntrailer import State, convoy, simulate
    >>> traj = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.25)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     out = animate(traj, pathlib.Path(d) / "run.gif", frames=3, size=(320, 240))
    ...     out.name, out.stat().st_size > 0
    ('run.gif', True)
    >>> "<script" in animate(traj, frames=2, size=(160, 120))._repr_html_()  # a notebook's player
    True
    """
    integer("fps", fps, 1)
    if integer("frames", frames, 1) > MAX_FRAMES:
        raise field_error("frames", frames, f"at most {MAX_FRAMES} (at 25 fps that is 40 s of animation)")
    width, height = _size(size)
    if not (isinstance(trail, (int, float)) and 0 <= trail <= 1):
        raise field_error("trail", trail, "a share of the run in [0, 1]")
    if path is None:
        return _Frames(ds, follow=follow, frames=frames, trail=trail, size=(width, height), panel=panel).animation()
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise field_error("out", str(path), "a file name ending in .gif or .mp4")
    count = min(frames, ds.sizes["time"])
    if suffix == ".gif" and count * width * height > MAX_GIF_PIXELS:
        raise field_error("frames", frames, f"a GIF is held in memory until written: at most {MAX_GIF_PIXELS:.3g} "
                          f"pixels over its frames ({MAX_GIF_PIXELS // (width * height)} frames of {width} x "
                          f"{height}); write .mp4, or fewer frames or a smaller --size")
    check_output(path, overwrite=overwrite, suffixes=(".gif", ".mp4"))
    movie = _Frames(ds, follow=follow, frames=frames, trail=trail, size=(width, height), panel=panel)
    try:
        def images():
            for j in range(len(movie)):
                yield movie.render(j)
                if progress is not None:
                    progress(j + 1, len(movie))

        with atomic_path(path, overwrite=overwrite) as tmp:
            write_video(images(), tmp, fps=fps, size=(width, height), kind=suffix[1:])
    finally:
        movie.close()
    return path
