"""What every figure shares: the headless backend and saving through :mod:`ntrailer.io`."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from ..io import atomic_path, write_figure  # noqa: E402

__all__ = ["save_figure", "write_figure"]


def save_figure(fig, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Save ``fig`` to ``path`` (format from its suffix) through a temporary file."""
    path = Path(path)
    with atomic_path(path, overwrite=overwrite) as tmp:
        write_figure(fig, tmp, path.suffix)
    return path
