"""What every figure shares: the headless backend and saving through :mod:`ntrailer.io`."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from ..io import atomic_path, write_figure  # noqa: E402

__all__ = ["save_figure", "write_figure", "drawing_scale"]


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
