"""``render_mode="rgb_array"``: the scene drawn as the plan figures draw it (grey obstacles, each body in its own
colour in its real footprint, the goal's pose), one figure kept and redrawn per frame."""

from __future__ import annotations

import numpy as np

from ..plot import common  # noqa: F401  (selects the headless backend)
from .task import BayTask

__all__ = ["Renderer", "FRAME_SIZE"]

#: Width and height of a frame in pixels.
FRAME_SIZE = (640, 480)


class Renderer:
    """Frames of one task's scene with the convoy at a state.

    Parameters
    ----------
    task : BayTask

    Examples
    --------
    >>> from ntrailer import presets
    >>> task = BayTask(presets.preset("car-caravan"))
    >>> frame = Renderer(task).draw(task.start, 0.0)
    >>> frame.shape, frame.dtype.name
    ((480, 640, 3), 'uint8')
    """

    def __init__(self, task: BayTask) -> None:
        from matplotlib.figure import Figure
        from matplotlib.patches import FancyArrow, Polygon

        self.task = task
        w, h = FRAME_SIZE
        self.fig = Figure(figsize=(w / 100, h / 100), dpi=100)
        ax = self.fig.add_axes((0.1, 0.11, 0.88, 0.82))
        for o in task.obstacles:
            ax.add_patch(Polygon(o, closed=True, facecolor="0.55", edgecolor="0.3", lw=0.8, zorder=1))
        gx, gy, gh = task.goal
        scale = float(np.max(task.footprints[:, :2]))
        ax.add_patch(FancyArrow(gx, gy, 0.6 * scale * np.cos(gh), 0.6 * scale * np.sin(gh), width=0.08 * scale,
                                color="0.15", alpha=0.7, zorder=2, label="goal of the last axle"))
        self.bodies = [ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, facecolor=f"C{i % 10}", alpha=0.55,
                                            edgecolor="k", lw=0.8, zorder=3, label=f"B{i}"))
                       for i in range(task.n + 1)]
        (self.axles,) = ax.plot([], [], "o-", color="k", ms=3, lw=1.2, zorder=4)
        x0, x1, y0, y1 = task.yard
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.5", lw=0.8, ls="--", zorder=0,
                label="yard (leaving it ends the episode)")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=7, loc="upper left", ncol=3)
        self.title = ax.set_title("")
        self.ax = ax

    def draw(self, state: np.ndarray, time: float) -> np.ndarray:
        """The frame of ``state`` at ``time`` (s): an ``(height, width, 3)`` uint8 array."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        corners = self.task.corners(np.asarray(state, dtype=float)[None])[0]
        for patch, c in zip(self.bodies, corners):
            patch.set_xy(c)
        ax_, ay_, _ = self.task.poses(np.asarray(state, dtype=float)[None])
        self.axles.set_data(ax_[0], ay_[0])
        self.title.set_text(f"t = {time:.1f} s")
        canvas = FigureCanvasAgg(self.fig) if self.fig.canvas is None or not isinstance(
            self.fig.canvas, FigureCanvasAgg) else self.fig.canvas
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        self.bodies = []
