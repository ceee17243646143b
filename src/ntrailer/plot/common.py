"""What every figure shares: the headless backend and saving through :mod:`ntrailer.io`."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from ..io import atomic_path  # noqa: E402

__all__ = ["save_figure", "write_figure"]


def write_figure(fig, tmp: str | os.PathLike[str], suffix: str) -> None:
    """Write ``fig`` to the (temporary) path ``tmp`` in the format of ``suffix``, and close it."""
    import matplotlib.pyplot as plt

    fmt = suffix.lstrip(".").lower() or "png"
    fig.savefig(tmp, format=fmt, dpi=120, bbox_inches="tight")
    plt.close(fig)


def save_figure(fig, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Save ``fig`` to ``path`` (format from its suffix) through a temporary file."""
    path = Path(path)
    with atomic_path(path, overwrite=overwrite) as tmp:
        write_figure(fig, tmp, path.suffix)
    return path
