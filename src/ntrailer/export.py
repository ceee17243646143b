"""A Trajectory as a table: one row per sample, one column per variable and body (or trailer), each column's unit in
its name -- what :func:`ntrailer.io.export_trajectory` writes as CSV, JSON or Parquet (``ntrailer export``)."""

from __future__ import annotations

import numpy as np

from .errors import field_error
from .units import shown

__all__ = ["table", "FORMATS"]

#: The table formats written (Parquet with pyarrow: ``pip install "ntrailer[parquet]"``).
FORMATS = ("csv", "json", "parquet")


def table(ds) -> tuple[list[str], dict[str, str], np.ndarray]:
    """The Trajectory ``ds`` as ``(columns, units, rows)``: ``time`` first, then every variable over time, those over
    ``body`` as ``name_0..name_n`` and those over ``trailer`` as ``name_1..name_n``.

    Parameters
    ----------
    ds : xarray.Dataset

    Returns
    -------
    columns : list of str
    units : dict
        Column to unit (the variables' ``units`` attribute; "" where none).
    rows : numpy.ndarray, shape (samples, columns)

    Raises
    ------
    NTrailerError
        A dataset without a ``time`` coordinate.

    Examples
    --------
    >>> from ntrailer import State, convoy, simulate
    >>> cols, units, rows = table(simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5))
    >>> cols[:4], units["axle_x_1"], rows.shape
    (['time', 'u', 'omega', 'alpha_1'], 'length', (3, 18))
    """
    if "time" not in ds.coords:
        raise field_error("run", "no time coordinate", "a Trajectory (ntrailer simulate --out)")
    columns, units, data = ["time"], {"time": shown(ds.time.attrs) or "time"}, [ds.time.values.astype(float)]
    for name, var in ds.data_vars.items():
        if "time" not in var.dims or var.ndim > 2:
            continue
        unit = shown(var.attrs)
        if var.ndim == 1:
            columns.append(name)
            units[name] = unit
            data.append(np.asarray(var.values, dtype=float))
            continue
        other = next(d for d in var.dims if d != "time")
        labels = ds[other].values if other in ds.coords else np.arange(var.sizes[other])
        values = var.transpose("time", other).values
        for j, label in enumerate(labels):
            col = f"{name}_{int(label)}"
            columns.append(col)
            units[col] = unit
            data.append(np.asarray(values[:, j], dtype=float))
    return columns, units, np.column_stack(data)
