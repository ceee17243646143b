"""Running a sweep: blocks of rows as Dask tasks (or in this process), each writing its own region.

Where a new way of scheduling the blocks goes.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import os
from pathlib import Path
from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from ..applied import COASTING
from ..ensemble import ensemble, observable_variables
from ..errors import NTrailerError
from ..parsing import integer
from ..records import Record
from ..io import atomic_dir, check_output, discard_folder, remove_stale, write_zarr
from ..scenario import build_scenario
from .schema import SweepSpec, from_source, parse_sweep, point_tables
from .store import create_store, done_blocks, extra_entries, store_kind

__all__ = ["compute_block", "run_block", "run_sweep", "SweepResult", "dask_client", "check_scheduler"]


@dataclass(frozen=True, eq=False)
class SweepResult(Record):
    """What :func:`run_sweep` did: blocks in all, computed now, already done before, and the store.

    Parameters
    ----------
    blocks, computed, skipped : int
        Blocks in all, computed now, and already done before.
    store : str

    Examples
    --------
    >>> SweepResult(blocks=4, computed=1, skipped=3, store="r.zarr")["skipped"]
    3
    """

    blocks: int
    computed: int
    skipped: int
    store: str


def compute_block(spec: SweepSpec, block: tuple[int, int]):
    """Observables for rows ``block`` of dimension 0 (all of the other dimensions).

    Points whose scenario is impossible (say an energy below J0 omega^2 / 2) get NaN; any other bad
    input fails the sweep when it is parsed, before any work.

    Parameters
    ----------
    spec : SweepSpec
    block : (int, int)
        Rows ``[i0, i1)`` of dimension 0.

    Returns
    -------
    observables : dict of numpy.ndarray
    n : int
        Trailers.

    Examples
    --------
    >>> from ntrailer.sweep import parse_sweep
    >>> spec = parse_sweep({"base": {"vehicle": {"n": 1}, "run": {"t_final": 10.0}},
    ...                    "vary": {"initial.omega": {"start": 0.2, "stop": 0.8, "num": 4}},
    ...                    "sweep": {"observables": ["energy_error"]}})
    >>> out, n = compute_block(spec, (0, 4))       # the observables, and the number of trailers
    >>> out["energy_error"].shape, n, bool(abs(out["energy_error"]).max() < 1e-12)
    ((4,), 1, True)
    """
    i0, i1 = block
    grids = [range(i0, i1)] + [range(s) for s in spec.shape[1:]]
    scen = []
    for idx in itertools.product(*grids):
        try:
            scen.append(build_scenario(point_tables(spec, idx)))
        except NTrailerError:
            scen.append(None)
    ok = [s for s in scen if s is not None]
    shape = (i1 - i0, *spec.shape[1:])
    n = build_scenario(point_tables(spec, tuple(0 for _ in spec.fields))).vehicle.n if not ok else ok[0].vehicle.n
    out = {}
    if ok:
        t_final = ok[0].t_final
        forced = any(s.inputs is not None for s in ok)
        ds = ensemble([s.vehicle for s in ok], np.stack([s.state.vector(s.vehicle, s.inputs) for s in ok]), t_final,
                      observables=spec.observables, tol=ok[0].tol, settle_eps=spec.settle_eps, max_workers=1,
                      engine=spec.engine, inputs=[s.inputs or COASTING for s in ok] if forced else None)
    mask = np.array([s is not None for s in scen])
    for name, trailer in observable_variables(spec.observables):
        full = np.full((len(scen),) + ((n,) if trailer else ()), np.nan)
        if ok:
            full[mask] = ds[name].values
        out[name] = full.reshape(shape + ((n,) if trailer else ()))
    return out, n


def run_block(store: str, source: str, block: tuple[int, int], index: int) -> int:
    """One Dask task: compute a block, write its region, then mark it done. Idempotent.

    Parameters
    ----------
    store : str
        The Zarr store.
    source : str
        The sweep's source text (a task carries text, not objects).
    block : (int, int)
        Rows of dimension 0.
    index : int
        The block's number (what is marked done).

    Returns
    -------
    int
        ``index``.

    Examples
    --------
    >>> from ntrailer.sweep import parse_sweep
    >>> spec = parse_sweep({"base": {"vehicle": {"n": 1}, "run": {"t_final": 10.0}},
    ...                     "vary": {"initial.omega": {"start": 0.2, "stop": 0.8, "num": 4}},
    ...                     "sweep": {"observables": ["energy_error"]}})
    >>> import pathlib, tempfile
    >>> from ntrailer.sweep.store import create_store, done_blocks
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "r.zarr"
    >>> create_store(spec, store, 1)
    >>> run_block(str(store), spec.source, (0, 4), 0), done_blocks(store)
    (0, {0})
    """
    import xarray as xr

    spec = parse_sweep(from_source(source))
    values, _ = compute_block(spec, block)
    dims = spec.dims
    data = {}
    for name, trailer in observable_variables(spec.observables):
        data[name] = (dims + (("trailer",) if trailer else ()), values[name])
    region = {dims[0]: slice(*block), **{d: slice(0, s) for d, s in zip(dims[1:], spec.shape[1:])}}
    if any(t for _, t in observable_variables(spec.observables)):
        region["trailer"] = slice(0, next(values[n].shape[-1] for n, t in observable_variables(spec.observables) if t))
    write_zarr(xr.Dataset(data), store, region=region)
    # only after the data: the mark (its own chunk of block_done)
    write_zarr(xr.Dataset({"block_done": ("block", np.ones(1, dtype=np.int8))}), store,
               region={"block": slice(index, index + 1)})
    return index


CONNECT_TIMEOUT_S = 10.0  # how long a sweep or a Monte-Carlo waits for a running Dask scheduler to answer
#: The loggers an interrupted sweep quiets while its local cluster shuts down (restored after).
SHUTDOWN_LOGGERS = ("distributed", "tornado", "asyncio")


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int, *, client=None, after: str = "") -> Iterator:
    """The Dask client a run of many tasks uses: ``client`` itself where given, else one connected to the scheduler
    at ``scheduler`` (within ``CONNECT_TIMEOUT_S``), else a local cluster of ``workers`` processes, one thread
    each, its workers logging only what is critical; what it opened is closed after the block. Interrupted
    (SIGINT, or SIGTERM), the cluster's shutdown chatter is silenced so that the one line said after stands alone.

    Parameters
    ----------
    scheduler : str or None
        A scheduler's address, or None for a local cluster.
    workers : int
        The local cluster's processes.
    client : dask.distributed.Client, optional
        A client of the caller's (used as it is, and left open).
    after : str
        What the error of an unanswered address adds (what the caller keeps).

    Yields
    ------
    dask.distributed.Client

    Raises
    ------
    NTrailerError
        No scheduler answered at ``scheduler``.

    Examples
    --------
    A client of the caller's is used as it is: nothing is opened or closed.

    >>> with dask_client(None, 2, client="the caller's") as c:
    ...     c
    "the caller's"
    """
    from dask.distributed import Client, LocalCluster

    own = client is None
    cluster = None
    if own:
        if scheduler:
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as exc:
                raise NTrailerError(f"no Dask scheduler answered at {scheduler!r} within {CONNECT_TIMEOUT_S:g} s "
                                    f"({type(exc).__name__}); start one (`dask scheduler`) or leave `scheduler` "
                                    f"out for a local cluster{after}", field="scheduler", value=scheduler) from None
        else:
            # the workers log only what is critical: a failed task reaches the client as its exception; their
            # warnings and errors while a cluster shuts down (a cancelled task, a lost heartbeat) say nothing
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.CRITICAL)
            client = Client(cluster)
    quiet: dict[str, int] = {}
    try:
        yield client
    except KeyboardInterrupt:  # (SIGTERM too) the cluster's shutdown chatter would bury the one line said after
        quiet = {name: logging.getLogger(name).level for name in SHUTDOWN_LOGGERS}
        for name in quiet:
            logging.getLogger(name).setLevel(logging.CRITICAL)
        raise
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
        for name, level in quiet.items():  # as they were, for whoever uses them next in this process
            logging.getLogger(name).setLevel(level)


def check_scheduler(scheduler: str | None) -> None:
    """Refuse a ``scheduler`` that is not ``None``, ``"synchronous"`` or a Dask address (``tcp://host:port``).

    Parameters
    ----------
    scheduler : str or None

    Raises
    ------
    NTrailerError
        Naming ``scheduler``, what it got and what is allowed.

    Examples
    --------
    >>> check_scheduler("tcp://127.0.0.1:8786"), check_scheduler("synchronous"), check_scheduler(None)
    (None, None, None)
    """
    if scheduler is None or scheduler == "synchronous":
        return
    allowed = "synchronous, or the address of a running Dask scheduler (tcp://host:port)"
    if not isinstance(scheduler, str) or not scheduler.strip() or len(scheduler) > 1000:
        raise NTrailerError(f"`scheduler` = {str(scheduler)[:80]!r} is not an address", field="scheduler",
                            value=str(scheduler)[:80], allowed=allowed)
    from distributed.comm import parse_address, parse_host_port  # deferred: distributed is heavy

    try:
        protocol, location = parse_address(scheduler)
        if protocol in ("tcp", "tls"):
            port = parse_host_port(location)[1]
            if not 0 < int(port) <= 65535:
                raise ValueError(f"port {port} is not in 1..65535")
    except (ValueError, TypeError) as exc:
        raise NTrailerError(f"`scheduler` = {scheduler!r} is not a Dask address: {exc}", field="scheduler",
                            value=scheduler, allowed=allowed) from None


def run_sweep(spec: SweepSpec, store: str | os.PathLike[str], *, scheduler: str | None = None, workers: int = 2,
              client=None, overwrite: bool = False, progress: Callable[[int, int], None] | None = None,
              limit: int | None = None) -> SweepResult:
    """Compute every block not yet marked done; return a :class:`SweepResult`.

    ``scheduler``: ``None`` (a new ``LocalCluster`` of ``workers`` processes), an address of a running
    Dask scheduler, or ``"synchronous"`` (in this process, no Dask). ``client``: an existing
    ``dask.distributed.Client`` to use instead. ``limit``: compute at most this many blocks (then stop).

    Parameters
    ----------
    spec : SweepSpec
    store : str or os.PathLike
        The Zarr store (created, or resumed when it holds this sweep).
    scheduler : str, optional
        As above.
    workers : int
        Processes of the local cluster.
    client : dask.distributed.Client, optional
        A client to use.
    overwrite : bool
        Discard a store that holds another sweep.
    progress : callable, optional
        Called with ``(done, total)`` blocks.
    limit : int, optional
        Compute at most this many blocks, then stop.

    Returns
    -------
    SweepResult

    Raises
    ------
    NTrailerError
        The store holds another sweep (without ``overwrite``) or something else.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ntrailer.sweep import parse_sweep
    >>> spec = parse_sweep({"base": {"vehicle": {"n": 1}, "run": {"t_final": 10.0}},
    ...                     "vary": {"initial.omega": {"start": 0.2, "stop": 0.8, "num": 4}},
    ...                     "sweep": {"observables": ["energy_error"]}})
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "r.zarr"
    >>> run_sweep(spec, store, scheduler="synchronous").computed, run_sweep(spec, store, scheduler="synchronous").skipped
    (1, 1)
    """
    store = Path(store)
    integer("workers", workers, 1)
    check_scheduler(scheduler)
    n = build_scenario(point_tables(spec, tuple(0 for _ in spec.fields))).vehicle.n
    check_output(store, overwrite=True, field="out", folder=True)  # the folder it goes in is writable
    if store.exists():
        kind = store_kind(store, spec)
        if kind == "foreign":
            raise NTrailerError(f"{str(store)!r} exists and is not a sweep store written by ntrailer; refusing to "
                                "touch it (`overwrite=True` replaces only ntrailer's own stores): choose another output path",
                                field="out", value=str(store))
        if kind in ("other", "unfinished"):
            if kind == "other" and not overwrite:
                raise NTrailerError(f"{str(store)!r} holds a different sweep; pass `overwrite=True` to start it afresh",
                                    field="out", value=str(store))
            extra = extra_entries(store)
            if extra:  # replacing the store would delete them too
                raise NTrailerError(f"{str(store)!r} also holds {', '.join(extra[:5])}{' ...' if len(extra) > 5 else ''}, "
                                    "which is not part of the sweep; move it out, or choose another output path",
                                    field="out", value=str(store))
            discard_folder(store)
    if not store.exists():
        with atomic_dir(store) as tmp:
            create_store(spec, tmp, n)
    else:
        remove_stale(store.parent)
    blocks = spec.blocks
    done = done_blocks(store)
    todo = [i for i in range(len(blocks)) if i not in done]
    if limit is not None:
        todo = todo[:limit]
    total, finished = len(blocks), len(done)
    if progress:
        progress(finished, total)
    if scheduler == "synchronous":
        for i in todo:
            run_block(str(store), spec.source, blocks[i], i)
            finished += 1
            if progress:
                progress(finished, total)
    elif todo:
        from dask.distributed import as_completed

        with dask_client(scheduler, workers, client=client,
                         after=" (the store is kept: the same command resumes)") as client:
            futures = client.map(run_block, [str(store)] * len(todo), [spec.source] * len(todo),
                                 [blocks[i] for i in todo], todo, pure=False)
            for _ in as_completed(futures):
                finished += 1
                if progress:
                    progress(finished, total)
            client.gather(futures)
    return SweepResult(blocks=total, computed=len(todo), skipped=len(done), store=str(store))
