"""The picture of a Monte-Carlo of a followed plan: where the runs ended against the success criterion, and how far
they strayed from the path."""

from __future__ import annotations

import json

import numpy as np

from . import common  # noqa: F401  (the headless backend)
from ..units import axis, system_of

__all__ = ["plot_montecarlo"]


def plot_montecarlo(mc):
    """Two panels: each run's final distance and heading error with the success box, and the distribution of the
    runs' largest deviation from the path.

    Parameters
    ----------
    mc : xarray.Dataset
        :func:`ntrailer.plan.montecarlo.montecarlo`'s result.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import xarray as xr
    >>> mc = xr.Dataset({"final_position_error": ("run", [0.01, 0.2]), "final_heading_error": ("run", [0.01, 0.02]),
    ...                  "max_path_deviation": ("run", [0.05, 0.3]), "success": ("run", [True, False])},
    ...                 attrs={"tolerance": "[0.15, 0.1]", "runs": 2, "success_rate": 0.5})
    >>> len(plot_montecarlo(mc).axes)
    2
    """
    import matplotlib.pyplot as plt

    d, h = json.loads(mc.attrs["tolerance"])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
    ok = mc.success.values.astype(bool)
    x, y = mc.final_position_error.values, mc.final_heading_error.values
    a1.scatter(x[ok], y[ok], s=10, color="C2", label="succeeded")
    a1.scatter(x[~ok], y[~ok], s=14, color="C3", marker="x", label="failed")
    a1.add_patch(plt.Rectangle((0, 0), d, h, fill=False, ls="--", color="0.3"))
    system = system_of(mc)
    a1.set_xlabel(axis("the last axle's final distance from the goal", "length", system))
    a1.set_ylabel("its final heading error (rad)")
    a1.set_title(f"{mc.attrs['runs']} runs: {mc.attrs['success_rate']:.1%} within {d:g} and {h:g} rad", fontsize=10)
    a1.legend(fontsize=8)
    dev = mc.max_path_deviation.values
    dev = dev[np.isfinite(dev)]
    a2.hist(dev, bins=max(5, min(40, len(dev) // 3 or 1)), color="C0")
    a2.set_xlabel(axis("the last axle's largest distance from the plan's path", "length", system))
    a2.set_ylabel("runs")
    return fig
