"""``traj.ntrailer``: a Trajectory's own methods (an xarray accessor, registered on import of
:mod:`ntrailer.simulation`), in the manner of python-control's response objects.

>>> from ntrailer import State, convoy, simulate
>>> traj = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
>>> traj.ntrailer.vehicle.n, traj.ntrailer.summary()["samples"]
(1, 3)
"""

from __future__ import annotations

import os
from pathlib import Path

import xarray as xr

__all__ = ["TrajectoryAccessor"]


@xr.register_dataset_accessor("ntrailer")
class TrajectoryAccessor:
    """Methods of a Trajectory: ``vehicle``, ``summary()``, ``plot()``, ``save(path)``, ``animate(path)``."""

    def __init__(self, ds: xr.Dataset) -> None:
        self._ds = ds

    @property
    def vehicle(self):
        """The :class:`~ntrailer.Vehicle` recorded in the attributes."""
        from .io import vehicle_of

        return vehicle_of(self._ds)

    def summary(self) -> dict:
        """Energy bookkeeping and run statistics (:func:`ntrailer.summary`)."""
        from .simulation import summary

        return summary(self._ds)

    def plot(self, path: str | os.PathLike[str] | None = None, *, overwrite: bool = False):
        """The run's figure (:func:`ntrailer.plot.plot_trajectory`); saved to ``path`` when given."""
        from .plot import plot_trajectory, save_figure

        fig = plot_trajectory(self._ds)
        if path is not None:
            save_figure(fig, path, overwrite=overwrite)
        return fig

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write NetCDF, all or nothing (:func:`ntrailer.io.save_trajectory`)."""
        from .io import save_trajectory

        return save_trajectory(self._ds, path, overwrite=overwrite)

    def animate(self, path: str | os.PathLike[str], **options) -> Path:
        """An animation (.gif, or .mp4 with ffmpeg); options as :func:`ntrailer.plot.animate.animate`."""
        from .plot.animate import animate

        return animate(self._ds, path, **options)
