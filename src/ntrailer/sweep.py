"""Parameter sweeps: a TOML file -> a Zarr store, computed in chunks on Dask (local or remote).

A sweep file names a base scenario, the fields to vary and the observables::

    [base.vehicle]                 # any scenario tables: [base.vehicle], [base.initial], [base.run]
    n = 1
    a = 0.0
    [base.run]
    t_final = 400.0
    # engine = "jax"               # "auto"/"heyoka" (default), or "jax" for the batch observables

    [vary]                         # one dimension per field, in this order
    "initial.energy" = { start = 0.45, stop = 1.6, num = 48 }      # a grid
    "initial.omega" = [0.8, 1.0, 1.2]                               # a list
    # "initial.alpha[1]" = { random = 50, low = -1.0, high = 1.0, seed = 7 }   # random samples

    [sweep]
    observables = ["rotation_number"]   # see ntrailer.ensemble.OBSERVABLES
    chunk = 64                          # trajectories per task (rounded to whole rows of dim 0)

Each task integrates one block of rows of the first dimension with :func:`ntrailer.ensemble.ensemble`,
writes its own region of the store (its own Zarr chunks: no two tasks share one) and then sets its
entry of ``block_done`` (one chunk per entry). Re-running computes only blocks not marked done; a
task that dies before its mark is simply run again, rewriting the same region, so nothing is lost
or duplicated.
"""

from __future__ import annotations

import itertools
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .inputs import read_toml
from .ensemble import ENSEMBLE_ENGINES, EVENT_ENGINES, EVENT_OBSERVABLES, OBSERVABLES, ensemble, observable_variables
from .errors import NTrailerError, field_error
from .inputs import check_keys, real
from .io import atomic_dir, check_output, discard_folder, remove_stale, write_zarr
from .scenario import INITIAL_KEYS, VEHICLE_KEYS, build_scenario, scenario_tables

#: Points per sweep (and per field) at most: a guard against a typo costing the machine's memory.
MAX_POINTS = 10_000_000
#: The attribute that marks a store as written by ntrailer's sweep (``--overwrite`` removes only those).
STORE_MARK = "ntrailer_store"

__all__ = ["SweepSpec", "load_sweep", "parse_sweep", "run_sweep", "open_results", "done_blocks"]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep: base tables, swept fields ``(path, dim, values)``, observables, chunk size."""

    base: dict
    fields: tuple
    observables: tuple
    chunk: int
    settle_eps: float
    source: str  #: the sweep as JSON (stored in the results' attributes)
    engine: str = "heyoka"  #: who integrates: base.run.engine, "auto" meaning heyoka

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for _, _, v in self.fields)

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(d for _, d, _ in self.fields)

    @property
    def rows_per_block(self) -> int:
        rest = int(np.prod(self.shape[1:])) if len(self.shape) > 1 else 1
        return max(1, self.chunk // rest)

    @property
    def blocks(self) -> list[tuple[int, int]]:
        r, n0 = self.rows_per_block, self.shape[0]
        return [(i, min(i + r, n0)) for i in range(0, n0, r)]


def _values(path: str, spec: Any) -> np.ndarray:
    where = f"vary.{path}"
    if isinstance(spec, list):
        if not spec:
            raise field_error(where, spec, "a non-empty list of numbers")
        return np.asarray([real(f"{where}[{i}]", v) for i, v in enumerate(spec)], dtype=float)
    if isinstance(spec, dict):
        keys = set(spec)
        if keys == {"start", "stop", "num"}:
            num = spec["num"]
            if isinstance(num, bool) or not isinstance(num, int) or num < 1:
                raise field_error(f"{where}.num", num, "an integer >= 1")
            if num > MAX_POINTS:
                raise field_error(f"{where}.num", num, f"at most {MAX_POINTS:,} points per field")
            return np.linspace(real(f"{where}.start", spec["start"]), real(f"{where}.stop", spec["stop"]), num)
        if keys in ({"random", "low", "high"}, {"random", "low", "high", "seed"}):
            k = spec["random"]
            if isinstance(k, bool) or not isinstance(k, int) or k < 1:
                raise field_error(f"{where}.random", k, "an integer >= 1 (number of samples)")
            if k > MAX_POINTS:
                raise field_error(f"{where}.random", k, f"at most {MAX_POINTS:,} samples per field")
            seed = spec.get("seed", 0)
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise field_error(f"{where}.seed", seed, "an integer >= 0")
            low, high = real(f"{where}.low", spec["low"]), real(f"{where}.high", spec["high"])
            return np.sort(np.random.default_rng(seed).uniform(low, high, k))
    raise field_error(where, spec, "a list of numbers, {start, stop, num} or {random, low, high, seed}")


def _dim_of(path: str) -> str:
    table, _, key = path.partition(".")
    if table not in ("vehicle", "initial") or not key:
        raise field_error("vary", path, "a field `vehicle.<key>` or `initial.<key>` (or `initial.alpha[k]`)")
    if key.startswith("alpha[") and key.endswith("]") and table == "initial":
        k = key[6:-1]
        if not k.isdigit() or int(k) < 1:
            raise field_error("vary", path, "initial.alpha[k] with k = 1..n")
        return f"alpha_{int(k)}"
    allowed = VEHICLE_KEYS if table == "vehicle" else INITIAL_KEYS
    if key not in allowed or key == "alpha":
        raise field_error("vary", path, f"a key of [{table}] among {[k for k in allowed if k != 'alpha']}")
    if key == "n":
        raise field_error("vary", path, "not vehicle.n: one ensemble integrates one n (run one sweep per n)")
    return key


def parse_sweep(data: dict) -> SweepSpec:
    """Validate a sweep given as the dict of its TOML file: every value, before any work."""
    if not isinstance(data, dict):
        raise field_error("sweep", data, "a table with tables base, vary, sweep")
    unknown = [k for k in data if k not in ("base", "vary", "sweep")]
    if unknown:
        raise NTrailerError(f"unknown table(s) {unknown} in the sweep; allowed: ['base', 'vary', 'sweep']")
    base = scenario_tables(data.get("base", {}), prefix="base.", where="[base]")
    vary = data.get("vary", {})
    if not isinstance(vary, dict):
        raise field_error("vary", vary, "a table naming the fields to vary")
    if not vary:
        raise NTrailerError("the sweep needs a [vary] table naming at least one field")
    fields = []
    for path, spec in vary.items():
        fields.append((path, _dim_of(path), _values(path, spec)))
    total = int(np.prod([len(v) for _, _, v in fields], dtype=float))
    if total > MAX_POINTS:
        raise NTrailerError(f"the sweep has {total:,} points; at most {MAX_POINTS:,} are allowed (split it)",
                            field="vary", value=total)
    dims = [d for _, d, _ in fields]
    if len(set(dims)) != len(dims):
        raise NTrailerError(f"a field is varied twice: {dims}")
    sw = check_keys("sweep", data.get("sweep", {}), ("observables", "chunk", "settle_eps"))
    obs = sw.get("observables", ["final_state"])
    if not isinstance(obs, list) or not obs or any(o not in OBSERVABLES for o in obs):
        raise field_error("sweep.observables", obs, f"a non-empty list drawn from {list(OBSERVABLES)}")
    chunk = sw.get("chunk", 64)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise field_error("sweep.chunk", chunk, "an integer >= 1 (trajectories per task)")
    eps = real("sweep.settle_eps", sw.get("settle_eps", 1e-3))
    if not eps > 0:
        raise field_error("sweep.settle_eps", eps, "> 0 (distance to the equilibrium that counts as settled)")
    engine = base["run"].get("engine", "auto")
    if engine not in ("auto", *ENSEMBLE_ENGINES):
        raise field_error("base.run.engine", engine, f"one of {['auto', *ENSEMBLE_ENGINES]} (a sweep runs on heyoka, "
                          "or on jax for the observables final_state, time_average and energy_error)")
    engine = "heyoka" if engine == "auto" else engine
    if engine not in EVENT_ENGINES and any(o in EVENT_OBSERVABLES for o in obs):
        raise field_error("base.run.engine", engine, f"one of {['auto', *EVENT_ENGINES]} for the event observables "
                          f"{[o for o in obs if o in EVENT_OBSERVABLES]}")
    spec = SweepSpec(base=base, fields=tuple(fields), observables=tuple(obs), chunk=chunk, settle_eps=eps, source="")
    _point_tables(spec, tuple(0 for _ in fields))  # fail early on a bad alpha index
    build_scenario(_point_tables(spec, tuple(len(v) - 1 for _, _, v in fields)))  # and on a bad base scenario
    source = json.dumps({"base": base, "vary": {p: v.tolist() for p, _, v in fields},
                         "sweep": {"observables": list(obs), "chunk": chunk, "settle_eps": eps}}, sort_keys=True)
    return SweepSpec(base=base, fields=tuple(fields), observables=tuple(obs), chunk=chunk, settle_eps=eps, source=source,
                     engine=engine)


def load_sweep(path: str | os.PathLike[str]) -> SweepSpec:
    """Read and validate a sweep TOML file."""
    return parse_sweep(read_toml(path, "sweep"))


def _point_tables(spec: SweepSpec, index: tuple[int, ...]) -> dict:
    tables = {k: dict(v) for k, v in spec.base.items()}
    for (path, dim, values), i in zip(spec.fields, index):
        table, _, key = path.partition(".")
        if dim.startswith("alpha_") and key.startswith("alpha["):
            k = int(dim[6:])
            alpha = list(tables["initial"].get("alpha", []))
            if len(alpha) < k:
                raise field_error("vary", path, f"an index within base.initial.alpha (length {len(alpha)})")
            alpha[k - 1] = float(values[i])
            tables["initial"]["alpha"] = alpha
        else:
            tables[table][key] = float(values[i])
    return tables


def _compute_block(spec: SweepSpec, block: tuple[int, int]):
    """Observables for rows ``block`` of dimension 0 (all of the other dimensions).

    Points whose scenario is impossible (say an energy below J0 omega^2 / 2) get NaN; any other bad
    input fails the sweep when it is parsed, before any work."""
    i0, i1 = block
    grids = [range(i0, i1)] + [range(s) for s in spec.shape[1:]]
    scen = []
    for idx in itertools.product(*grids):
        try:
            scen.append(build_scenario(_point_tables(spec, idx)))
        except NTrailerError:
            scen.append(None)
    ok = [s for s in scen if s is not None]
    shape = (i1 - i0, *spec.shape[1:])
    n = build_scenario(_point_tables(spec, tuple(0 for _ in spec.fields))).vehicle.n if not ok else ok[0].vehicle.n
    out = {}
    if ok:
        t_final = ok[0].t_final
        ds = ensemble([s.vehicle for s in ok], np.stack([s.state.vector() for s in ok]), t_final,
                      observables=spec.observables, tol=ok[0].tol, settle_eps=spec.settle_eps, max_workers=1,
                      engine=spec.engine)
    mask = np.array([s is not None for s in scen])
    for name, trailer in observable_variables(spec.observables):
        full = np.full((len(scen),) + ((n,) if trailer else ()), np.nan)
        if ok:
            full[mask] = ds[name].values
        out[name] = full.reshape(shape + ((n,) if trailer else ()))
    return out, n


def run_block(store: str, source: str, block: tuple[int, int], index: int) -> int:
    """One Dask task: compute a block, write its region, then mark it done. Idempotent."""
    import xarray as xr

    spec = parse_sweep(_from_source(source))
    values, _ = _compute_block(spec, block)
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


def _from_source(source: str) -> dict:
    d = json.loads(source)
    return {"base": d["base"], "vary": d["vary"], "sweep": d["sweep"]}


def _create_store(spec: SweepSpec, store: Path, n: int) -> None:
    import dask.array as da
    import xarray as xr

    from . import __version__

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


def store_kind(store: str | os.PathLike[str], spec: SweepSpec | None = None) -> str:
    """What ``store`` is: ``"same"`` (this sweep, complete), ``"other"`` (another ntrailer sweep),
    ``"unfinished"`` (an ntrailer store with variables missing) or ``"foreign"`` (anything else:
    a file, a folder of other things, another program's Zarr store)."""
    import xarray as xr

    p = Path(store)
    if not p.is_dir() or p.is_symlink() or not ((p / "zarr.json").is_file() or (p / ".zgroup").is_file()):
        return "foreign"
    try:
        with xr.open_zarr(p, consolidated=False) as ds:
            attrs, names = dict(ds.attrs), set(ds.variables)
    except Exception:
        return "foreign"
    if not (attrs.get(STORE_MARK) == "sweep" or ("sweep" in attrs and "ntrailer_version" in attrs)):
        return "foreign"
    if spec is None or attrs.get("sweep") != spec.source:
        return "other"
    need = {"block_done", *(name for name, _ in observable_variables(spec.observables))}
    return "same" if need <= names else "unfinished"


def done_blocks(store: str | os.PathLike[str]) -> set[int]:
    """Indices of the blocks marked done in a sweep store."""
    import xarray as xr

    try:
        with xr.open_zarr(store, consolidated=False) as ds:
            return {int(i) for i in np.flatnonzero(ds["block_done"].values)}
    except (KeyError, FileNotFoundError, ValueError):  # a store still being created holds none
        return set()


def run_sweep(spec: SweepSpec, store: str | os.PathLike[str], *, scheduler: str | None = None, workers: int = 2,
              client=None, overwrite: bool = False, progress: Callable[[int, int], None] | None = None,
              limit: int | None = None) -> dict:
    """Compute every block not yet marked done; return ``{"blocks", "computed", "skipped", "store"}``.

    ``scheduler``: ``None`` (a new ``LocalCluster`` of ``workers`` processes), an address of a running
    Dask scheduler, or ``"synchronous"`` (in this process, no Dask). ``client``: an existing
    ``dask.distributed.Client`` to use instead. ``limit``: compute at most this many blocks (then stop).
    """
    store = Path(store)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise field_error("workers", workers, "an integer >= 1")
    n = build_scenario(_point_tables(spec, tuple(0 for _ in spec.fields))).vehicle.n
    check_output(store, overwrite=True, field="out", folder=True)  # the folder it goes in is writable
    if store.exists():
        kind = store_kind(store, spec)
        if kind == "foreign":
            raise NTrailerError(f"{str(store)!r} exists and is not a sweep store written by ntrailer; refusing to "
                                "touch it (--overwrite replaces only ntrailer's own stores): choose another --out",
                                field="out", value=str(store))
        if kind in ("other", "unfinished"):
            if kind == "other" and not overwrite:
                raise NTrailerError(f"{str(store)!r} holds a different sweep; pass --overwrite to start it afresh",
                                    field="out", value=str(store))
            discard_folder(store)
    if not store.exists():
        with atomic_dir(store) as tmp:
            _create_store(spec, tmp, n)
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
        from dask.distributed import Client, LocalCluster, as_completed

        own = client is None
        cluster = None
        if own:
            if scheduler:
                client = Client(scheduler)
            else:
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
                client = Client(cluster)
        try:
            futures = client.map(run_block, [str(store)] * len(todo), [spec.source] * len(todo),
                                 [blocks[i] for i in todo], todo, pure=False)
            for _ in as_completed(futures):
                finished += 1
                if progress:
                    progress(finished, total)
            client.gather(futures)
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    return {"blocks": total, "computed": len(todo), "skipped": len(done), "store": str(store)}


def open_results(store: str | os.PathLike[str]):
    """The sweep's results as an xarray Dataset (lazily, from the Zarr store)."""
    import xarray as xr

    if not Path(store).exists():
        raise NTrailerError(f"results store {str(store)!r} does not exist", field="store", value=str(store))
    if store_kind(store) == "foreign":
        raise NTrailerError(f"{str(store)!r} is not a sweep store written by `ntrailer sweep`", field="store",
                            value=str(store))
    ds = xr.open_zarr(store, consolidated=False)
    spec = parse_sweep(_from_source(ds.attrs["sweep"]))
    if store_kind(store, spec) != "same":
        raise NTrailerError(f"{str(store)!r} is an unfinished sweep store (its creation was interrupted); "
                            "run the same `ntrailer sweep` again to rebuild it", field="store", value=str(store))
    missing = set(range(len(spec.blocks))) - done_blocks(store)
    ds.attrs["blocks_missing"] = len(missing)
    return ds
