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

The package: :mod:`.schema` (the file, checked), :mod:`.store` (the Zarr store) and :mod:`.runner`
(the tasks). A new observable goes in :mod:`ntrailer.ensemble` (what a trajectory yields) and is sweepable at
once; a new sweepable field in :mod:`.schema`.
"""

from .runner import SweepResult, compute_block, run_block, run_sweep
from .schema import MAX_POINTS, SweepSpec, load_sweep, parse_sweep
from .store import STORE_MARK, done_blocks, open_results, store_kind

__all__ = ["SweepSpec", "load_sweep", "parse_sweep", "run_sweep", "open_results", "done_blocks", "store_kind",
           "run_block", "compute_block", "SweepResult", "MAX_POINTS", "STORE_MARK"]
