"""Every file ntrailer writes, and the trajectories it reads back: one place for all of them.

Where a new output format goes: a ``save_*``/``load_*`` pair here, written through
:func:`atomic_outputs` (or :func:`atomic_dir` for a folder store).

The rules, tested in ``tests/test_reliability.py``:

* Every output is written to a temporary name beside its target and renamed onto it only when all
  outputs of the command are complete: all or nothing (:func:`atomic_outputs`).
* An existing target is replaced only with ``overwrite``; without it the final step is a hard link,
  which fails if the file appeared meanwhile (two runs racing for one name: one wins, one errors).
* Temporary names carry :data:`TMP_TAG`, the writer's process id and a random token, so that
  nothing else matches; a later run that writes into the same folder removes the ones whose
  process is gone (a run killed by SIGKILL cannot clean up after itself).
* Ctrl-C or SIGTERM while a file is being written is deferred to the end of the write (the netCDF
  library holds a lock that an interrupt inside it would never release), then the temporary file
  is removed; a second signal during the write removes the temporary files and exits at once.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import secrets
import shutil
import signal
import threading
from pathlib import Path
from typing import Iterator, Sequence

from .schema import REQUIRED, vehicle_of
from .interrupts import Terminated, report, seen  # SIGTERM, raised like KeyboardInterrupt; the line it prints
from .errors import NTrailerError, field_error
from .export import FORMATS, table
from .parsing import physical_memory

__all__ = ["TMP_TAG", "Terminated", "check_output", "atomic_outputs", "atomic_path", "atomic_dir", "export_trajectory",
           "remove_stale", "deferred_interrupts", "save_trajectory", "load_trajectory", "vehicle_of",
           "write_netcdf", "write_figure", "write_animation", "write_zarr", "discard_folder", "save_vehicle"]

#: Every temporary file or folder of ours has this in its name: ``.{name}.ntrailer-tmp-{pid}-{token}``.
TMP_TAG = ".ntrailer-tmp-"
_STALE = re.compile(r"^\..*" + re.escape(TMP_TAG) + r"(\d+)-([0-9a-f]{12})(\.[A-Za-z0-9]+)?$")
#: The longest file name (bytes) the temporary names are kept within; targets longer than the folder's own limit
#: are refused before any work.
NAME_MAX = 255
_PENDING: set[str] = set()  # temporary paths of this process, removed by a second signal


# -- temporary names --------------------------------------------------------------------------------
def _temp_name(path: Path) -> Path:
    tail = f"{TMP_TAG}{os.getpid()}-{secrets.token_hex(6)}{path.suffix}"
    room = NAME_MAX - 1 - len(os.fsencode(tail))  # a long target name is cut short in its temporary name
    head = os.fsencode(path.name)[: max(room, 1)].decode(errors="ignore")
    return path.with_name(f".{head}{tail}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove our temporary files and folders in ``folder`` whose writing process is gone.

    Only names of our own pattern (:data:`TMP_TAG`), owned by this user, are touched. Returns what
    was removed.

    Parameters
    ----------
    folder : str or os.PathLike

    Returns
    -------
    list of pathlib.Path

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> remove_stale(folder)          # nothing of ours there
    []
    """
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for e in entries:
        m = _STALE.match(e.name)
        if not m or int(m.group(1)) == os.getpid() or _alive(int(m.group(1))):
            continue
        try:
            if e.stat(follow_symlinks=False).st_uid != os.geteuid():
                continue
            if e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path)
            else:
                os.unlink(e.path)
            removed.append(Path(e.path))
        except OSError:
            pass
    return removed


# -- checks before any work -------------------------------------------------------------------------
def check_output(path: str | os.PathLike[str] | None, *, overwrite: bool, suffixes: tuple[str, ...] = (),
                 field: str = "out", folder: bool = False) -> None:
    """Fail early, before any work, on an output target that could not be written.

    Checks the suffix, an existing file (``overwrite``), an existing folder in the way, and that
    the parent folder exists and is writable.

    Parameters
    ----------
    path : str or os.PathLike or None
        The target (``None``: nothing to check).
    overwrite : bool
        Whether an existing file may be replaced.
    suffixes : tuple of str
        The suffixes allowed (empty: any).
    field : str
        The name errors call the target by.
    folder : bool
        The target is a folder (a store).

    Raises
    ------
    NTrailerError
        A name too long for the file system (with the temporary name it is first written under), a dangling
        link, a wrong suffix, an existing target without ``overwrite``, a folder in the way, or a parent that
        does not exist or cannot be written.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> check_output(folder / "run.nc", overwrite=False, suffixes=(".nc",))      # fine: nothing raised
    >>> check_output(folder / "run.txt", overwrite=False, suffixes=(".nc",))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `out` must be a file name ending in .nc; got ...
    """
    if path is None:
        return
    p = Path(path)
    # before any work: a name the file system cannot hold (its temporary name is cut to fit NAME_MAX)
    try:
        name_max = min(NAME_MAX, os.pathconf(p.parent if p.parent.is_dir() else ".", "PC_NAME_MAX"))
    except (OSError, ValueError):
        name_max = NAME_MAX
    if len(os.fsencode(p.name)) > name_max:
        raise NTrailerError(f"output name {p.name[:40]!r}... is {len(os.fsencode(p.name))} bytes; file names here "
                            f"hold at most {name_max}", field=field, value=str(p),
                            allowed=f"a file name of at most {name_max} bytes")
    try:
        p.exists()
    except OSError as exc:  # a path too long for the system, or a loop of links
        raise NTrailerError(f"output {str(p)[:60]!r}... cannot be used: {exc.strerror}", field=field,
                            value=str(p)) from None
    if p.is_symlink() and not p.exists():
        raise NTrailerError(f"output {str(p)!r} is a link to nothing (a dangling symbolic link); remove it or name "
                            "another file", field=field, value=str(p))
    if p.is_dir() and not folder:
        raise field_error(field, str(p), "a file name, not an existing folder")
    if suffixes and p.suffix.lower() not in suffixes:
        raise field_error(field, str(p), f"a file name ending in {' or '.join(suffixes)}")
    if p.exists() and not overwrite:
        raise NTrailerError(f"output {'store' if folder else 'file'} {str(p)!r} exists; pass `overwrite=True` to "
                            "replace it", field=field, value=str(p))
    parent = p.parent
    if not parent.is_dir():
        raise NTrailerError(f"output folder {str(parent)!r} does not exist", field=field, value=str(p))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise NTrailerError(f"output folder {str(parent)!r} is not writable", field=field, value=str(p))


# -- deferred interrupts ----------------------------------------------------------------------------
@contextlib.contextmanager
def deferred_interrupts() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, then raise them (KeyboardInterrupt, Terminated).

    A second signal inside the block removes this process's temporary files and exits at once
    (130 for SIGINT, 143 for SIGTERM). Outside the main thread signals cannot be caught and the
    block runs as it is.

    Yields
    ------
    None

    Raises
    ------
    KeyboardInterrupt
        On leaving the block, when Ctrl-C arrived inside it.
    ntrailer.interrupts.Terminated
        On leaving the block, when SIGTERM arrived inside it.

    Examples
    --------
    >>> with deferred_interrupts():
    ...     done = True               # a signal arriving here would be raised after the block
    >>> done
    True
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    seen: list[int] = []

    def hold(signum, frame):
        if seen:
            for p in list(_PENDING):
                _remove(Path(p))
            os._exit(report(signum, raw=True))
        seen.append(signum)

    old = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if seen:
        raise Terminated() if seen[0] == signal.SIGTERM else KeyboardInterrupt()


def _remove(p: Path) -> None:
    try:
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink(missing_ok=True)
    except OSError:
        pass


# -- atomic writes ----------------------------------------------------------------------------------
@contextlib.contextmanager
def atomic_outputs(paths: Sequence[str | os.PathLike[str] | None], *, overwrite: bool = False,
                   field: Sequence[str] | str = "out") -> Iterator[list[Path | None]]:
    """Yield temporary paths for ``paths`` (``None`` stays ``None``); publish them all, or none.

    On success every temporary file is moved onto its target; if one cannot be (say the file
    appeared meanwhile and ``overwrite`` is false), the ones already moved are undone and the
    previous files restored. Whatever interrupts the block leaves no file behind.

    Parameters
    ----------
    paths : sequence of (str or os.PathLike or None)
        The targets.
    overwrite : bool
        Replace existing targets.
    field : str or sequence of str
        The names errors call them by.

    Yields
    ------
    list of (pathlib.Path or None)
        Temporary paths, one per target.

    Raises
    ------
    KeyboardInterrupt
        (or :class:`~ntrailer.interrupts.Terminated`) When this run received SIGINT or SIGTERM, even one a
        library swallowed: then nothing is published.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_outputs([folder / "a.txt", None, folder / "b.txt"]) as (a, none, b):
    ...     _ = a.write_text("1"), b.write_text("2")
    >>> sorted(p.name for p in folder.iterdir()), none
    (['a.txt', 'b.txt'], None)
    """
    fields = [field] * len(paths) if isinstance(field, str) else list(field)
    targets = [None if p is None else Path(p) for p in paths]
    for t, f in zip(targets, fields):
        check_output(t, overwrite=overwrite, field=f)
    temps: list[Path | None] = []
    try:
        for t in targets:
            if t is None:
                temps.append(None)
                continue
            remove_stale(t.parent)
            tmp = _temp_name(t)
            fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)  # the umask applies
            os.close(fd)
            _PENDING.add(str(tmp))
            temps.append(tmp)
        yield list(temps)
        if seen():  # a signal this run received, even one a library swallowed (a gc callback inside JAX's import)
            raise Terminated() if seen()[0] == signal.SIGTERM else KeyboardInterrupt()
        _publish([(tmp, t, f) for tmp, t, f in zip(temps, targets, fields) if t is not None], overwrite)
    finally:
        for tmp in temps:
            if tmp is not None:
                _remove(tmp)
                _PENDING.discard(str(tmp))


def _publish(items: list[tuple[Path, Path, str]], overwrite: bool) -> None:
    done: list[tuple[Path, Path | None]] = []  # (target, backup of what it replaced)
    try:
        for tmp, target, f in items:
            backup = None
            if overwrite and target.exists():
                backup = _temp_name(target)
                try:
                    os.link(target, backup)  # kept until every output is in place, to undo with
                    _PENDING.add(str(backup))
                except OSError:  # a file system without hard links: replaced without a way back
                    backup = None
                os.replace(tmp, target)
            else:
                _create_new(tmp, target, f)
            done.append((target, backup))
    except BaseException:
        for target, backup in reversed(done):
            if backup is not None:
                os.replace(backup, target)
            else:
                target.unlink(missing_ok=True)
        raise
    finally:
        for _, backup in done:
            if backup is not None:
                _remove(backup)
                _PENDING.discard(str(backup))


def _create_new(tmp: Path, target: Path, field: str) -> None:
    """Move ``tmp`` onto ``target``, failing if ``target`` exists (it may have appeared since the check)."""
    try:
        try:
            os.link(tmp, target)
        except FileExistsError:
            raise
        except OSError:  # no hard links here: reserve the name exclusively, then rename onto it
            os.close(os.open(target, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
            os.replace(tmp, target)
    except FileExistsError:
        raise NTrailerError(f"output file {str(target)!r} exists (it appeared while this run was working); pass "
                            "`overwrite=True` to replace it", field=field, value=str(target)) from None


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, overwrite: bool = False, field: str = "out") -> Iterator[Path]:
    """:func:`atomic_outputs` for one file.

    Parameters
    ----------
    path : str or os.PathLike
        The target.
    overwrite : bool
        Replace an existing target (default: refuse).
    field : str
        The name an error calls the target by.

    Yields
    ------
    pathlib.Path
        A temporary name beside ``path``; renamed onto it when the block succeeds, removed otherwise.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "notes.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text(), [p.name for p in target.parent.iterdir()]
    ('done', ['notes.txt'])
    """
    with atomic_outputs([path], overwrite=overwrite, field=field) as (tmp,):
        yield tmp


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike[str], *, field: str = "out") -> Iterator[Path]:
    """Yield a new temporary folder beside ``path``; rename it onto ``path`` when the block succeeds.

    ``path`` must not exist when the block ends (remove a store being replaced first): a folder is
    either complete under its name or absent, and a killed run leaves only a stale temporary
    folder, which :func:`remove_stale` clears.

    Parameters
    ----------
    path : str or os.PathLike
        The folder to create (it must not exist when the block ends).
    field : str
        The name errors call it by.

    Yields
    ------
    pathlib.Path
        The temporary folder.

    Raises
    ------
    NTrailerError
        When ``path`` appears while the work is being done (nothing is replaced).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_dir(folder / "store") as tmp:
    ...     _ = (tmp / "part").write_text("done")
    >>> [p.name for p in (folder / "store").iterdir()]
    ['part']
    """
    target = Path(path)
    remove_stale(target.parent)
    tmp = _temp_name(target)
    os.mkdir(tmp)
    _PENDING.add(str(tmp))
    try:
        yield tmp
        if target.exists():
            raise NTrailerError(f"output store {str(target)!r} exists (it appeared while this run was working)",
                                field=field, value=str(target))
        os.rename(tmp, target)
    finally:
        _remove(tmp)
        _PENDING.discard(str(tmp))


# -- trajectories -----------------------------------------------------------------------------------
def save_trajectory(ds, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Write a Trajectory to NetCDF, through a temporary file renamed on success.

    Parameters
    ----------
    ds : xarray.Dataset
        The Trajectory.
    path : str or os.PathLike
        The ``.nc`` file.
    overwrite : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> save_trajectory(run, folder / "run.nc").name
    'run.nc'
    """
    with atomic_path(path, overwrite=overwrite) as tmp:
        write_netcdf(ds, tmp)
    return Path(path)


def export_trajectory(ds, path: str | os.PathLike[str], *, fmt: str | None = None, overwrite: bool = False) -> Path:
    """Write a Trajectory as a table (:func:`ntrailer.export.table`): CSV with a header row of ``column [unit]``, or
    JSON ``{"columns", "units", "rows"}``; through a temporary file renamed on success.

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or os.PathLike
        ``.csv`` or ``.json``.
    fmt : {"csv", "json"}, optional
        Default: from the suffix.
    overwrite : bool

    Returns
    -------
    pathlib.Path

    Raises
    ------
    NTrailerError
        An unknown format.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> out = export_trajectory(run, pathlib.Path(tempfile.mkdtemp()) / "run.csv")
    >>> out.read_text().splitlines()[0].split(",")[:3]
    ['time [time]', 'u [length / time]', 'omega [rad / time]']
    """
    path = Path(path)
    kind = fmt or path.suffix.lstrip(".").lower()
    if kind not in FORMATS:
        raise NTrailerError(f"`to` = {kind!r}: one of {', '.join(FORMATS)} (parquet needs pyarrow, which ntrailer "
                            "does not install)", field="to", value=kind, allowed=", ".join(FORMATS))
    columns, units, rows = table(ds)
    with atomic_path(path, overwrite=overwrite) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            if kind == "csv":
                w = csv.writer(fh)
                w.writerow([f"{c} [{units[c]}]" if units[c] else c for c in columns])
                w.writerows(rows.tolist())
            else:
                json.dump({"columns": columns, "units": units, "rows": rows.tolist()}, fh)
    return path


def write_netcdf(ds, tmp: Path) -> None:
    """``ds.to_netcdf(tmp)`` with Ctrl-C and SIGTERM held until the library has closed the file.

    Parameters
    ----------
    ds : xarray.Dataset
    tmp : pathlib.Path
        A temporary path (from :func:`atomic_outputs`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> with atomic_path(folder / "run.nc") as tmp:
    ...     write_netcdf(run, tmp)
    >>> (folder / "run.nc").exists()
    True
    """
    with deferred_interrupts():
        ds.to_netcdf(tmp, engine="netcdf4")


def write_figure(fig, tmp: str | os.PathLike[str], suffix: str, *, close: bool = True) -> None:
    """Write a matplotlib figure to the (temporary) path ``tmp`` in the format of ``suffix``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    tmp : str or os.PathLike
        A temporary path.
    suffix : str
        ``.png``, ``.pdf`` or ``.svg``: the format.
    close : bool
        Close the figure afterwards.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> import matplotlib.pyplot as plt
    >>> with atomic_path(folder / "f.png") as tmp:
    ...     write_figure(plt.figure(), tmp, ".png")
    >>> (folder / "f.png").read_bytes()[:4]
    b'\\x89PNG'
    """
    fmt = suffix.lstrip(".").lower() or "png"
    fig.savefig(tmp, format=fmt, dpi=120, bbox_inches="tight")
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)


def write_animation(anim, tmp: str | os.PathLike[str], writer) -> None:
    """Write a matplotlib animation to the (temporary) path ``tmp`` with ``writer``.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
    tmp : str or os.PathLike
        A temporary path.
    writer : matplotlib.animation.AbstractMovieWriter
        The writer (pillow for GIF, ffmpeg for MP4).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import matplotlib.pyplot as plt
    >>> from matplotlib.animation import FuncAnimation, PillowWriter
    >>> fig = plt.figure()
    >>> anim = FuncAnimation(fig, lambda i: [], frames=2)
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "a.gif"
    >>> with atomic_path(target) as tmp:
    ...     write_animation(anim, tmp, PillowWriter(fps=2))
    >>> target.read_bytes()[:3]
    b'GIF'
    """
    anim.save(tmp, writer=writer)


def write_zarr(ds, store: str | os.PathLike[str], **options) -> None:
    """``ds.to_zarr(store, consolidated=False, **options)``: a sweep store's creation or one region of it.

    Parameters
    ----------
    ds : xarray.Dataset
    store : str or os.PathLike
        The Zarr store.
    **options
        Passed to :meth:`xarray.Dataset.to_zarr` (``mode``, ``region``, ...).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import xarray as xr
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "r.zarr"
    >>> write_zarr(xr.Dataset({"x": ("i", [1.0, 2.0])}), store, mode="w")
    >>> xr.open_zarr(store, consolidated=False).x.values.tolist()
    [1.0, 2.0]
    """
    ds.to_zarr(store, consolidated=False, **options)


def discard_folder(path: str | os.PathLike[str]) -> None:
    """Remove a folder of ours: renamed aside first to a temporary name (which a later run clears if
    this one is killed), then deleted.

    Parameters
    ----------
    path : str or os.PathLike

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> (folder / "old").mkdir()
    >>> discard_folder(folder / "old"); (folder / "old").exists()
    False
    """
    p = Path(path)
    aside = _temp_name(p)
    os.rename(p, aside)
    shutil.rmtree(aside, ignore_errors=True)


def save_vehicle(vehicle, path: str | os.PathLike[str], *, overwrite: bool = True) -> Path:
    """Write a ``[vehicle]`` table (TOML), through a temporary file renamed on success.

    Parameters
    ----------
    vehicle : Vehicle
    path : str or os.PathLike
        The TOML file.
    overwrite : bool
        Replace an existing file (default: yes).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import convoy
    >>> print(save_vehicle(convoy(1), folder / "v.toml").read_text().splitlines()[0])
    [vehicle]
    """
    import tomli_w

    with atomic_path(path, overwrite=overwrite, field="path") as tmp:
        with open(tmp, "wb") as fh:
            tomli_w.dump({"vehicle": vehicle.to_dict()}, fh)
    return Path(path)


#: What a file must hold to be read back as a Trajectory.
TRAJECTORY_VARIABLES = REQUIRED
#: A trajectory read back may take at most this fraction of the machine's memory.
TRAJECTORY_MEMORY_FRACTION = 0.25


def load_trajectory(path: str | os.PathLike[str], *, field: str = "run"):
    """Read a Trajectory written by :func:`save_trajectory`, checking that it is one.

    A missing file, a file that is not NetCDF (or is truncated), missing variables or vehicle
    attributes, or non-finite samples are :class:`~ntrailer.errors.NTrailerError` naming the file.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    field : str
        The name errors call it by.

    Returns
    -------
    xarray.Dataset
        The Trajectory as it was saved: :func:`ntrailer.simulate`'s variables and attributes
        (:mod:`ntrailer.schema`; a plan's too), with the ``ntrailer`` accessor.

    Raises
    ------
    NTrailerError
        As above.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> back = load_trajectory(save_trajectory(run, folder / "run.nc"))
    >>> back.sizes["time"], float(back.energy[0]) == float(run.energy[0])
    (3, True)
    """
    import numpy as np
    import xarray as xr

    p = Path(path)
    if not p.exists():
        raise NTrailerError(f"`{field}` file {str(p)!r} does not exist", field=field, value=str(p))
    if p.is_dir():
        raise field_error(field, str(p), "a NetCDF file written by `ntrailer simulate --out`, not a folder")
    if not p.is_file():
        raise field_error(field, str(p), "a NetCDF file written by `ntrailer simulate --out`, not a device or a pipe")
    limit = int(TRAJECTORY_MEMORY_FRACTION * physical_memory())
    if p.stat().st_size > limit:
        raise NTrailerError(f"`{field}` file {str(p)!r} is {p.stat().st_size / 2**20:.3g} MB; the limit is "
                            f"{limit / 2**20:.3g} MB ({TRAJECTORY_MEMORY_FRACTION:.0%} of this machine's memory)",
                            field=field, value=str(p), allowed=f"at most {limit / 2**20:.3g} MB")
    try:
        with xr.open_dataset(p, engine="netcdf4") as ds:
            ds = ds.load()
    except Exception as exc:  # netCDF4 raises OSError, ValueError or RuntimeError on bad files
        raise NTrailerError(f"`{field}` file {str(p)!r} is not a readable NetCDF trajectory "
                            f"({type(exc).__name__}: {str(exc)[:120]})", field=field, value=str(p)) from None
    missing = [v for v in TRAJECTORY_VARIABLES if v not in ds.variables]
    if missing:
        raise NTrailerError(f"`{field}` file {str(p)!r} is not an ntrailer trajectory: variables {missing} are "
                            "missing", field=field, value=str(p))
    try:
        vehicle_of(ds)
    except (KeyError, TypeError, ValueError) as exc:
        raise NTrailerError(f"`{field}` file {str(p)!r} does not record a valid vehicle in its attributes ({exc})",
                            field=field, value=str(p)) from None
    if ds.sizes.get("time", 0) < 1:
        raise NTrailerError(f"`{field}` file {str(p)!r} holds no samples", field=field, value=str(p))
    for v in ("axle_x", "axle_y", "heading", "time"):
        if not np.all(np.isfinite(ds[v].values)):
            raise NTrailerError(f"`{field}` file {str(p)!r} has non-finite values in `{v}`", field=field, value=str(p))
    return ds
