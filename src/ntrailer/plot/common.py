"""What every figure shares: the headless backend and saving through :mod:`ntrailer.io`."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")  # headless unless the user chose a backend (imported pyplot first, or MPLBACKEND)

from ..bodies import footprint_polygons  # noqa: E402
from ..io import atomic_path, write_figure  # noqa: E402

__all__ = ["save_figure", "show", "write_figure", "drawing_scale", "snapshot_indices", "label_point", "label_snapshots",
           "rods"]

#: Two snapshots of the convoy may share at most this share of the later one's area (else it is left out).
SNAPSHOT_OVERLAP = 0.1


def save_figure(fig, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Save ``fig`` to ``path`` (format from its suffix) through a temporary file.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or os.PathLike
        ``.png``, ``.pdf`` or ``.svg``.
    overwrite : bool
        Replace an existing file (default: refuse).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import matplotlib.pyplot as plt
    >>> save_figure(plt.figure(), pathlib.Path(tempfile.mkdtemp()) / "empty.png").suffix
    '.png'
    """
    path = Path(path)
    with atomic_path(path, overwrite=overwrite) as tmp:
        write_figure(fig, tmp, path.suffix)
    return path


def show(script: str | os.PathLike[str] | None = None, *, folder: str | os.PathLike[str] = ".") -> list[Path]:
    """Show every open figure, or, where nothing can show them (a headless, non-interactive backend), save each as
    ``<script>_<k>.png`` in ``folder`` (default the current one) and print where: what a gallery example ends with, so that run on
    its own it shows (or saves) its figures. Inside a documentation build (sphinx-gallery) it does nothing: the
    build captures the figures.

    Parameters
    ----------
    script : str or os.PathLike, optional
        Names the saved files (default: the script being run, ``sys.argv[0]``, else ``figure``).
    folder : str or os.PathLike
        Where saved files go.

    Returns
    -------
    list of pathlib.Path
        The files saved (none where the figures were shown).

    Examples
    --------
    >>> import tempfile
    >>> import matplotlib.pyplot as plt
    >>> plt.close("all"); _ = plt.figure()
    >>> [p.name for p in show("demo.py", folder=tempfile.mkdtemp())]  # doctest: +ELLIPSIS
    figure: .../demo_1.png
    ['demo_1.png']
    """
    import matplotlib.pyplot as plt

    if "sphinx_gallery" in sys.modules:
        return []
    interactive = matplotlib.get_backend().lower() not in ("agg", "pdf", "ps", "svg", "cairo", "template")
    if interactive:
        plt.show()
        return []
    script = script or (sys.argv[0] if sys.argv and sys.argv[0] not in ("", "-c") else None)
    stem = Path(script).stem if script else "figure"
    saved = []
    for number in plt.get_fignums():
        target = Path(folder) / f"{stem}_{number}.png"
        save_figure(plt.figure(number), target, overwrite=True)
        saved.append(target)
        print(f"figure: {target}")
    plt.close("all")
    return saved


def drawing_scale(vehicle) -> float:
    """A length that sizes a drawing of the convoy.

    Parameters
    ----------
    vehicle : Vehicle
        The convoy.

    Returns
    -------
    float
        The mean drawbar (1 with no trailer).

    Examples
    --------
    >>> from ntrailer import Vehicle, convoy
    >>> drawing_scale(convoy(0)), drawing_scale(convoy(2, ell=1.5))
    (1.0, 1.5)
    """
    import numpy as np

    return float(np.mean(vehicle.drawbar)) if vehicle.n else 1.0


def snapshot_indices(ds, footprints, count: int) -> list[int]:
    """Which samples of a run to draw the convoy at: spaced by the distance B0 travels (not by time), and only where
    the convoy does not cover an earlier snapshot (more than ``SNAPSHOT_OVERLAP`` of its area): a convoy that
    circles, or stops and turns on the spot, is drawn once where it stays. The first and the last sample are
    always drawn (an earlier one that the last covers is left out instead).

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory (``axle_x``, ``axle_y``, ``heading``).
    footprints : array, shape (n + 1, 3)
        Each body's rectangle (front, rear, width).
    count : int
        The most snapshots.

    Returns
    -------
    list of int
        Sample indices, in time order.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> t = np.linspace(0, 1, 101)
    >>> ds = xr.Dataset({"axle_x": (("time", "body"), 10 * t[:, None]), "axle_y": (("time", "body"), 0 * t[:, None]),
    ...                  "heading": (("time", "body"), 0 * t[:, None])})
    >>> snapshot_indices(ds, np.array([[0.5, 0.5, 0.5]]), 6)
    [0, 20, 40, 60, 80, 100]
    """
    import numpy as np
    import shapely

    X, Y, H = ds.axle_x.values, ds.axle_y.values, ds.heading.values
    T = X.shape[0]
    if T == 0 or count < 1:
        return []
    step = np.hypot(np.diff(X[:, 0]), np.diff(Y[:, 0])) + 1e-12 * (1 + np.abs(np.diff(H[:, 0])))
    s = np.concatenate([[0.0], np.cumsum(step)])
    spacing = s[-1] / max(count - 1, 1)

    def shape(i):
        return shapely.union_all([shapely.Polygon(p) for p in footprint_polygons(footprints, X[i], Y[i], H[i])])

    def covers(a, b):  # b covers more than the allowed share of a
        return a.intersection(b).area > SNAPSHOT_OVERLAP * a.area

    chosen, shapes, last = [0], [shape(0)], shape(T - 1)
    for i in range(1, T - 1):
        if len(chosen) >= count - 1:
            break
        if s[i] - s[chosen[-1]] < 0.999 * spacing:
            continue
        here = shape(i)
        if not any(covers(here, other) for other in shapes) and not covers(here, last):
            chosen.append(i)
            shapes.append(here)
    if T > 1 and count > 1:
        while len(chosen) > 1 and covers(shapes[-1], last):  # the last snapshot wins over one it covers
            chosen.pop()
            shapes.pop()
        chosen.append(T - 1)
    return chosen


def label_point(polygons, avoid=()) -> tuple[tuple[float, float], str]:
    """Where a snapshot's time label goes, off the bodies: just above its bodies' bounding box, centred on it, or
    just below where that point is inside a body of ``avoid`` (the other snapshots').

    Parameters
    ----------
    polygons : list of numpy.ndarray
        The snapshot's bodies (closed corner arrays).
    avoid : sequence of numpy.ndarray, optional
        Every other body drawn.

    Returns
    -------
    ((float, float), str)
        The point and the text's vertical alignment there (``"bottom"`` above the box, ``"top"`` below it).

    Examples
    --------
    >>> import numpy as np
    >>> box = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    >>> label_point([box]), label_point([box], avoid=[box + [0.0, 0.5]])
    (((1.0, 1.0), 'bottom'), ((1.0, 0.0), 'top'))
    """
    import numpy as np
    import shapely

    pts = np.concatenate(polygons)
    x = float((pts[:, 0].min() + pts[:, 0].max()) / 2)
    others = [shapely.Polygon(p) for p in avoid]
    for y, va in ((float(pts[:, 1].max()), "bottom"), (float(pts[:, 1].min()), "top")):
        if not any(o.contains(shapely.Point(x, y)) for o in others):
            return (x, y), va
    return (x, float(pts[:, 1].max())), "bottom"


def label_snapshots(ax, snapshots) -> None:
    """Write each snapshot's label off every body drawn (:func:`label_point`).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    snapshots : list of (str, list of numpy.ndarray)
        Each snapshot's label and its bodies.

    Examples
    --------
    >>> import numpy as np
    >>> import matplotlib.pyplot as plt
    >>> box = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    >>> fig, ax = plt.subplots()
    >>> label_snapshots(ax, [("t = 0", [box])])
    >>> ax.texts[0].xy, ax.texts[0].get_va()
    ((1.0, 1.0), 'bottom')
    """
    for k, (text, polygons) in enumerate(snapshots):
        others = [p for j, (_, ps) in enumerate(snapshots) if j != k for p in ps]
        point, va = label_point(polygons, avoid=others)
        ax.annotate(text, point, xytext=(0, 3 if va == "bottom" else -3), textcoords="offset points", fontsize=7,
                    ha="center", va=va, color="0.25", zorder=5)


def rods(vehicle, xs, ys, headings) -> list:
    """The convoy's rods at one instant: each trailer's drawbar from its axle forward to its hitch, and the hitch arm
    back from the front body's axle to it where the hitch is off the axle ([2.1], spec §11).

    Parameters
    ----------
    vehicle : Vehicle
    xs, ys, headings : array, shape (n + 1,)
        Axle midpoints and headings.

    Returns
    -------
    list of numpy.ndarray
        ``(2, 2)`` segments.

    Examples
    --------
    >>> import numpy as np
    >>> from ntrailer import Vehicle
    >>> v = Vehicle(mass=[1.0, 1.0], inertia=[1.0, 1.0], drawbar=[1.0], hitch_offset=[0.5])
    >>> [r.tolist() for r in rods(v, np.array([0.0, -1.5]), np.zeros(2), np.zeros(2))]
    [[[-1.5, 0.0], [-0.5, 0.0]], [[-0.5, 0.0], [0.0, 0.0]]]
    """
    import numpy as np

    out = []
    for k in range(1, vehicle.n + 1):
        b = vehicle.hitch_offset[k - 1]
        hx, hy = xs[k - 1] - b * np.cos(headings[k - 1]), ys[k - 1] - b * np.sin(headings[k - 1])
        out.append(np.array([[xs[k], ys[k]], [hx, hy]]))
        if b != 0:
            out.append(np.array([[hx, hy], [xs[k - 1], ys[k - 1]]]))
    return out
