"""``traj.ntrailer``: a Trajectory's own methods (an xarray accessor, registered by the package as soon
as xarray loads), in the manner of python-control's response objects.

The top of the presentation layer: nothing imports this module but the package, and its methods import
what they call when called (the plots defer matplotlib).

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
    """Methods of a Trajectory: ``vehicle``, ``summary()``, ``plot()``, ``save(path)``, ``animate(path)``.

    Reached as ``traj.ntrailer`` on any Trajectory (xarray builds it; it is not constructed by hand).

    Parameters
    ----------
    ds : xarray.Dataset
        The Trajectory (:func:`ntrailer.simulate`, :func:`ntrailer.plan.plan` or
        :func:`ntrailer.io.load_trajectory`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from ntrailer import State, convoy, simulate
    >>> traj = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> traj.ntrailer.vehicle == convoy(1)
    True
    >>> with tempfile.TemporaryDirectory() as d:
    ...     traj.ntrailer.save(pathlib.Path(d) / "run.nc").name
    'run.nc'
    >>> len(traj.ntrailer.plot().axes) > 0
    True
    """

    def __init__(self, ds: xr.Dataset) -> None:
        self._ds = ds

    @property
    def vehicle(self):
        """The :class:`~ntrailer.Vehicle` recorded in the attributes (:func:`ntrailer.schema.vehicle_of`)."""
        # imported here, not above: this module is imported the moment xarray has loaded, which may be in the
        # middle of ntrailer.schema's own import of xarray (a top-level import would find schema half-made)
        from .schema import vehicle_of

        return vehicle_of(self._ds)

    def summary(self) -> dict:
        """Energy bookkeeping and run statistics (:func:`ntrailer.summary`).

        Returns
        -------
        dict
            As :func:`ntrailer.summary` returns it.
        """
        from .simulation import summary

        return summary(self._ds)

    def plot(self, path: str | os.PathLike[str] | None = None, *, overwrite: bool = False):
        """The run's figure (:func:`ntrailer.plot.plot_trajectory`), saved to ``path`` when given.

        Parameters
        ----------
        path : str or os.PathLike, optional
            Where to save it (suffix .png, .pdf or .svg; all or nothing).
        overwrite : bool, optional
            Replace an existing file (default: refuse).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from .plot import plot_trajectory, save_figure

        fig = plot_trajectory(self._ds)
        if path is not None:
            save_figure(fig, path, overwrite=overwrite)
        return fig

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write NetCDF, all or nothing (:func:`ntrailer.io.save_trajectory`).

        Parameters
        ----------
        path : str or os.PathLike
            The ``.nc`` file.
        overwrite : bool, optional
            Replace an existing file (default: refuse).

        Returns
        -------
        pathlib.Path
            The file written.
        """
        from .io import save_trajectory

        return save_trajectory(self._ds, path, overwrite=overwrite)

    def export(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write the run as a table, one row per sample, each column's unit in its name: ``.csv``, ``.json`` or
        ``.parquet`` (:func:`ntrailer.io.export_trajectory`).

        Parameters
        ----------
        path : str or os.PathLike
        overwrite : bool, optional

        Returns
        -------
        pathlib.Path
        """
        from .io import export_trajectory

        return export_trajectory(self._ds, path, overwrite=overwrite)

    def animate(self, path: str | os.PathLike[str] | None = None, **options):
        """An animation: written to ``path`` (.gif or .mp4), or, without a path, returned to display (a notebook
        shows it as a player).

        Parameters
        ----------
        path : str or os.PathLike, optional
            The file.
        **options
            As for :func:`ntrailer.plot.animate.animate` (``frames``, ``size``, ``panel``, ``follow``, ...).

        Returns
        -------
        pathlib.Path or matplotlib.animation.FuncAnimation
            The file written, or the animation.
        """
        from .plot.animate import animate

        return animate(self._ds, path, **options)
