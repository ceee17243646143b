"""All-or-nothing writes: temporary names beside their targets, overwrite checks before any work, deferred
interrupts, stale temporaries removed (the rules of :mod:`ntrailer.io`).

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
import os
import re
import secrets
import shutil
import signal
import threading
from pathlib import Path
from typing import Iterator, Sequence

from ..interrupts import Terminated, report, seen  # SIGTERM, raised like KeyboardInterrupt; the line it prints
from ..errors import NTrailerError, field_error

__all__ = ["TMP_TAG", "check_output", "atomic_outputs", "atomic_path", "atomic_dir", "remove_stale",
           "deferred_interrupts", "temp_name"]

#: Every temporary file or folder of ours has this in its name: ``.{name}.ntrailer-tmp-{pid}-{token}``.
TMP_TAG = ".ntrailer-tmp-"
_STALE = re.compile(r"^\..*" + re.escape(TMP_TAG) + r"(\d+)-([0-9a-f]{12})(\.[A-Za-z0-9]+)?$")
#: The longest file name (bytes) the temporary names are kept within; targets longer than the folder's own limit
#: are refused before any work.
NAME_MAX = 255
_PENDING: set[str] = set()  # temporary paths of this process, removed by a second signal


# -- temporary names --------------------------------------------------------------------------------
def temp_name(path: Path) -> Path:
    """A temporary name beside ``path`` that nothing else matches: ``.{name}{TMP_TAG}{pid}-{token}{suffix}``, the
    name cut short to fit the file system's 255 bytes.

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> t = temp_name(Path("/tmp/run.nc"))
    >>> t.parent == Path("/tmp") and t.name.startswith(".run.nc" + TMP_TAG) and t.suffix == ".nc"
    True
    """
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

    Only names of our own pattern (``TMP_TAG``), owned by this user, are touched. Returns what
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
            tmp = temp_name(t)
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
                backup = temp_name(target)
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
    tmp = temp_name(target)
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
