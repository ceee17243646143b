"""The sweep's Zarr store: created whole under a temporary name, recognised by its mark, read back.

Where a new output layout of sweep results goes.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from ..ensemble import observable_variables
from ..errors import NTrailerError
from ..io import TRAJECTORY_MEMORY_FRACTION, write_zarr
from ..parsing import physical_memory, read_bytes
from .schema import SweepSpec, from_source, parse_sweep
from ..version import __version__

#: The attribute that marks a store as written by ntrailer's sweep (``--overwrite`` removes only those).
STORE_MARK = "ntrailer_store"

__all__ = ["extra_entries", "STORE_MARK", "create_store", "store_kind", "done_blocks", "open_results"]


def create_store(spec: SweepSpec, store: Path, n: int) -> None:
    """Create the sweep's Zarr store: every variable filled with NaN, its coordinates, the sweep's source and
    the package version in its attributes, and no block marked done.

    Parameters
    ----------
    spec : SweepSpec
    store : pathlib.Path
    n : int
        Trailers (the size of per-trailer observables).

    Examples
    --------
    >>> from ntrailer.sweep import parse_sweep
    >>> spec = parse_sweep({"base": {"vehicle": {"n": 1}, "run": {"t_final": 10.0}},
    ...                     "vary": {"initial.omega": {"start": 0.2, "stop": 0.8, "num": 4}},
    ...                     "sweep": {"observables": ["energy_error"]}})
    >>> import pathlib, tempfile
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "r.zarr"
    >>> create_store(spec, store, 1)
    >>> store_kind(store, spec), done_blocks(store)
    ('same', set())
    """
    import dask.array as da
    import xarray as xr


    r = spec.rows_per_block
    coords = {d: v for _, d, v in spec.fields}
    coords["trailer"] = np.arange(1, n + 1)
    data = {}
    for name, trailer in observable_variables(spec.observables):
        shape = spec.shape + ((n,) if trailer else ())
        chunks = (r, *spec.shape[1:]) + ((n,) if trailer else ())
        data[name] = (spec.dims + (("trailer",) if trailer else ()), da.full(shape, np.nan, chunks=chunks))
    nb = len(spec.blocks)
    data["block_done"] = ("block", da.zeros(nb, dtype=np.int8, chunks=1))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({STORE_MARK: "sweep", "sweep": spec.source, "ntrailer_version": __version__, "observables": list(spec.observables),
                     "base_scenario": json.dumps(spec.base, sort_keys=True)})
    write_zarr(ds, store, compute=False, mode="w")
    write_zarr(xr.Dataset({"block_done": ("block", np.zeros(nb, dtype=np.int8))}), store,
               region={"block": slice(0, nb)})


#: What a Zarr store holds at its top level, besides one folder per variable.
_ZARR_FILES = {".zgroup", ".zattrs", ".zmetadata", "zarr.json"}


def extra_entries(store: str | os.PathLike[str]) -> list[str]:
    """The names in ``store`` that are not part of a Zarr store (a user's notes, another program's files):
    what replacing the store would delete along with it.

    Parameters
    ----------
    store : str or os.PathLike
        A folder.

    Returns
    -------
    list of str

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "zarr.json").write_text("{}"); (d / "u").mkdir(); _ = (d / "u" / "zarr.json").write_text("{}")
    >>> _ = (d / "NOTES.txt").write_text("mine")
    >>> extra_entries(d)
    ['NOTES.txt']
    """
    out = []
    for entry in sorted(Path(store).iterdir(), key=lambda p: p.name):
        if entry.is_dir() and not entry.is_symlink():
            if not any((entry / f).exists() for f in (".zarray", ".zgroup", "zarr.json")):
                out.append(entry.name + "/")
        elif entry.name not in _ZARR_FILES:
            out.append(entry.name)
    return out


def store_kind(store: str | os.PathLike[str], spec: SweepSpec | None = None) -> str:
    """What ``store`` is: ``"same"`` (this sweep, complete), ``"other"`` (another ntrailer sweep),
    ``"unfinished"`` (an ntrailer store with variables missing) or ``"foreign"`` (anything else:
    a file, a folder of other things, another program's Zarr store).

    Parameters
    ----------
    store : str or os.PathLike
    spec : SweepSpec, optional
        The sweep to compare with (``same`` or ``other``).

    Returns
    -------
    str

    Examples
    --------
    >>> import tempfile
    >>> store_kind(tempfile.mkdtemp())          # an empty folder is nobody's sweep
    'foreign'
    """
    ds = _open(store)
    if ds is None:
        return "foreign"
    with ds:
        return _classify(ds, spec)


def check_declared_size(store: Path) -> None:
    """Refuse a store whose arrays' metadata declare more than a quarter of this machine's memory, read from the
    metadata files alone (xarray loads index coordinates when it opens a store, and a store may declare any shape).

    Raises
    ------
    NTrailerError
        Naming the store, the array and its declared size.

    Examples
    --------
    >>> import tempfile
    >>> check_declared_size(Path(tempfile.mkdtemp()))      # no arrays: nothing to refuse
    """
    limit = int(TRAJECTORY_MEMORY_FRACTION * physical_memory())
    for meta in sorted(store.glob("*/zarr.json")) + sorted(store.glob("*/.zarray")):
        try:
            info = json.loads(read_bytes(meta, "store", 1 << 20, "a Zarr metadata file"))
            shape = [int(x) for x in info["shape"]]
            item = np.dtype(info.get("data_type") or info.get("dtype") or "float64").itemsize
        except NTrailerError:
            raise
        except Exception:  # not an array's metadata we can read: xarray will say what is wrong with it
            continue
        size = math.prod(max(x, 0) for x in shape) * item
        if size > limit:
            raise NTrailerError(f"{str(store)!r} declares an array `{meta.parent.name}` of shape {shape} "
                                f"({size / 2**20:.4g} MB); the limit is {limit / 2**20:.4g} MB "
                                f"({TRAJECTORY_MEMORY_FRACTION:.0%} of this machine's memory)", field="store",
                                value=str(store), allowed=f"arrays of at most {limit / 2**20:.4g} MB")


def _open(store: str | os.PathLike[str]):
    """The store as a lazy Dataset, or None when it is not a Zarr store (a file, a folder of other things)."""
    import xarray as xr

    p = Path(store)
    if not p.is_dir() or p.is_symlink() or not ((p / "zarr.json").is_file() or (p / ".zgroup").is_file()):
        return None
    check_declared_size(p)
    try:
        return xr.open_zarr(p, consolidated=False)
    except Exception:
        return None


def _classify(ds, spec: SweepSpec | None) -> str:
    """:func:`store_kind` of an open store."""
    attrs = ds.attrs
    if not (attrs.get(STORE_MARK) == "sweep" or ("sweep" in attrs and "ntrailer_version" in attrs)):
        return "foreign"
    if spec is None or attrs.get("sweep") != spec.source:
        return "other"
    need = {"block_done", *(name for name, _ in observable_variables(spec.observables))}
    return "same" if need <= set(ds.variables) else "unfinished"


def done_blocks(store: str | os.PathLike[str]) -> set[int]:
    """Indices of the blocks marked done in a sweep store.

    Parameters
    ----------
    store : str or os.PathLike

    Returns
    -------
    set of int

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ntrailer.sweep import parse_sweep, run_sweep
    >>> spec = parse_sweep({"base": {"vehicle": {"n": 1}, "run": {"t_final": 10.0}},
    ...                     "vary": {"initial.omega": {"start": 0.2, "stop": 0.8, "num": 4}},
    ...                     "sweep": {"observables": ["energy_error"]}})
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "r.zarr"
    >>> _ = run_sweep(spec, store, scheduler="synchronous")
    >>> done_blocks(store)
    {0}
    """
    import xarray as xr

    try:
        with xr.open_zarr(store, consolidated=False) as ds:
            return {int(i) for i in np.flatnonzero(ds["block_done"].values)}
    except (KeyError, FileNotFoundError, ValueError):  # a store still being created holds none
        return set()


def open_results(store: str | os.PathLike[str]):
    """The sweep's results as an xarray Dataset (lazily, from the Zarr store).

    Parameters
    ----------
    store : str or os.PathLike

    Returns
    -------
    xarray.Dataset
        One variable per observable, one dimension per swept field; ``attrs["blocks_missing"]`` counts the
        blocks not computed yet (their points are NaN).

    Raises
    ------
    NTrailerError
        Not a sweep store of ours, or one whose metadata declare a variable larger than a quarter of this
        machine's memory (checked before anything is read).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ntrailer.sweep import parse_sweep, run_sweep
    >>> spec = parse_sweep({"base": {"vehicle": {"n": 1}, "run": {"t_final": 10.0}},
    ...                     "vary": {"initial.omega": {"start": 0.2, "stop": 0.8, "num": 4}},
    ...                     "sweep": {"observables": ["energy_error"]}})
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "r.zarr"
    >>> _ = run_sweep(spec, store, scheduler="synchronous")
    >>> open_results(store).energy_error.dims
    ('omega',)
    """
    if not Path(store).exists():
        raise NTrailerError(f"results store {str(store)!r} does not exist", field="store", value=str(store))
    ds = _open(store)  # opened once: its metadata answer every check below
    if ds is None or _classify(ds, None) == "foreign":
        if ds is not None:
            ds.close()
        raise NTrailerError(f"{str(store)!r} is not a sweep store written by `ntrailer sweep`", field="store",
                            value=str(store))
    spec = parse_sweep(from_source(ds.attrs["sweep"]))
    if _classify(ds, spec) != "same":
        ds.close()
        raise NTrailerError(f"{str(store)!r} is an unfinished sweep store (its creation was interrupted); "
                            "run the same `ntrailer sweep` again to rebuild it", field="store", value=str(store))
    ds.attrs["blocks_missing"] = len(spec.blocks) - int(np.count_nonzero(ds["block_done"].values))
    return ds
