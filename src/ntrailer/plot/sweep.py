"""Pictures of sweep results: a map of one observable over the two swept fields."""

from __future__ import annotations

import json

import numpy as np

from . import common  # noqa: F401
from ..ensemble import observable_variables
from ..analysis.one_trailer import critical_energy
from ..scenario import build_vehicle

__all__ = ["plot_sweep"]


def plot_sweep(ds, var: str | None = None):
    """Map of one observable over a sweep's dimensions (1-D: a curve).

    For the one-trailer rotation-number sweep (dimensions ``energy`` and ``omega``, a = 0, n = 1) the
    horizontal axis is E / E_c with E_c = (J0 + J + M ell^2) omega^2 / 2, as in spec §8.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep's results (:func:`ntrailer.sweep.run_sweep`, or the store opened again).
    var : str, optional
        The observable (default: the first).

    Returns
    -------
    matplotlib.figure.Figure
        The map.

    Raises
    ------
    ValueError
        When ``var`` is not one of the sweep's observables.

    Examples
    --------
    >>> import xarray as xr
    >>> ds = xr.Dataset({"mean_u": ("speed", [0.5, 1.0, 1.5])}, coords={"speed": [0.5, 1.0, 1.5]})
    >>> plot_sweep(ds).axes[0].get_xlabel()
    'speed'
    """
    import matplotlib.pyplot as plt


    order = [name for name, trailer in observable_variables(list(ds.attrs.get("observables", []))) if not trailer]
    names = order or [v for v in ds.data_vars if v != "block_done" and "trailer" not in ds[v].dims]
    var = var or names[0]
    if var not in ds.data_vars or var == "block_done":
        raise ValueError(f"`var` must be one of {names}; got {var!r}")
    da = ds[var].load()
    dims = [d for d in da.dims if d != "trailer"]
    fig, ax = plt.subplots(figsize=(8, 6), layout="constrained")
    if len(dims) == 1:
        ax.plot(da[dims[0]], da, "o-", ms=3)
        ax.set_xlabel(dims[0])
        ax.set_ylabel(var)
        return fig
    d0, d1 = dims[:2]
    base = json.loads(ds.attrs.get("base_scenario", "{}")).get("vehicle", {})
    if {d0, d1} == {"energy", "omega"} and base.get("a", None) == 0.0 and base.get("n") == 1:
        E = da["energy"].values[:, None] if da.dims[0] == "energy" else da["energy"].values[None, :]
        W = da["omega"].values[None, :] if da.dims[0] == "energy" else da["omega"].values[:, None]

        Ec = critical_energy(build_vehicle({"vehicle": base}), W)  # the vehicle exactly as the sweep built it
        X = np.broadcast_to(E / Ec, da.shape)
        Y = np.broadcast_to(W, da.shape)
        from matplotlib.colors import LogNorm

        vals = da.values
        ok = np.isfinite(vals)
        norm = LogNorm(vmin=max(np.nanmin(vals), 1e-3), vmax=np.nanmax(vals)) if var == "rotation_number" and ok.any() else None
        m = ax.scatter(X[ok], Y[ok], c=vals[ok], marker="s", s=30, cmap="viridis", norm=norm)
        ax.scatter(X[~ok], Y[~ok], marker="s", s=30, color="0.85", label="NaN (not periodic, or no such state)")
        ax.legend(loc="lower right", fontsize=8)
        ax.axvline(1.0, color="k", ls="--", lw=1)
        ax.set_xlim(0.2, 1.6)
        ax.text(1.02, float(np.nanmax(Y)), "E = E_c", color="k", va="top")
        ax.set_xlabel("E / E_c")
        ax.set_ylabel("ω0 (rad/time)")
        ax.set_title("rotation number Δθ/2π of the one-trailer convoy (NaN: not periodic)" if var == "rotation_number" else var)
    else:
        m = ax.pcolormesh(da[d1], da[d0], da.values, shading="nearest", cmap="viridis")
        ax.set_xlabel(d1)
        ax.set_ylabel(d0)
        ax.set_title(f"{var} over ({d0}, {d1})")
    fig.colorbar(m, ax=ax, label=var)
    return fig
