"""The default engine: heyoka's adaptive Taylor method [Biscani & Izzo, MNRAS 504 (2021)].

The field is :func:`ntrailer.dynamics.field_expressions` with the vehicle parameters as runtime
parameters ``par[0..5]``, so every vehicle with the same ``n`` shares one compiled integrator.
Integrators are cached per ``(n, tol)`` in memory and, pickled with their compiled code, on disk
(``$NTRAILER_CACHE`` or ``~/.cache/ntrailer``; signed and owner-only, :mod:`.cache`), so a new
process does not compile again.
"""

from __future__ import annotations

import copy
import hashlib
import time

import numpy as np

from .. import dynamics
from ..vehicle import Vehicle
from . import base
from .base import EngineOptions, EngineResult, Progress
from .cache import cache_dir, load as load_cached, store as store_cached

__all__ = ["HeyokaEngine", "build_integrator", "cache_dir", "system", "parameter_count"]

#: Above this many trailers heyoka's compact mode is used: compile time grows slowly with n.
COMPACT_MODE_N = 3

_MEMORY: dict[tuple[int, float], object] = {}
#: Where this process's integrators came from: counts of "memory", "disk" and "compiled".
SOURCES = {"memory": 0, "disk": 0, "compiled": 0}


def parameter_count(n: int) -> int:
    """How many of the parameters enter the field: all six, or with no trailer only M, J0, a."""
    return 6 if n else 3


def system(n: int) -> list:
    """``[(variable, rhs), ...]``: heyoka's form of :func:`ntrailer.dynamics.field_expressions`,
    state ``(u, omega, alpha_1..alpha_n, x, y, theta)``, parameters ``par[0..5]``. Every heyoka
    integrator of the project (engine, ensembles, events) is built from this one system."""
    import heyoka as hy

    names = ["u", "omega", *[f"alpha_{k}" for k in range(1, n + 1)], "x", "y", "theta"]
    vs = hy.make_vars(*names)
    vs = list(vs) if isinstance(vs, (list, tuple)) else [vs]
    u, omega, alpha, theta = vs[0], vs[1], vs[2 : 2 + n], vs[-1]
    p = [hy.par[i] for i in range(6)]
    rhs = dynamics.field_expressions(u, omega, alpha, theta, p, hy)
    return list(zip(vs, rhs))


def build_integrator(n: int, tol: float):
    """A heyoka ``taylor_adaptive`` for ``n`` trailers at tolerance ``tol``, and its build time.

    Looked up in memory, then on disk, and compiled only when neither has it.
    """
    import heyoka as hy

    key = (n, float(tol))
    t0 = time.perf_counter()
    if key in _MEMORY:
        SOURCES["memory"] += 1
        return copy.deepcopy(_MEMORY[key]), time.perf_counter() - t0
    sys_ = system(n)
    # the file name carries a digest of the equations, so a changed field never loads a stale integrator
    digest = hashlib.sha256(repr(sys_).encode()).hexdigest()[:16]
    name = f"heyoka-{hy.__version__}-n{n}-tol{tol:.6e}-{digest}.pkl"
    ta = load_cached(name)
    if ta is not None and not hasattr(ta, "propagate_grid"):  # signed by us, but not an integrator
        ta = None
    if ta is not None:
        SOURCES["disk"] += 1
    if ta is None:
        SOURCES["compiled"] += 1
        ta = hy.taylor_adaptive(sys_, np.zeros(n + 5), pars=np.ones(parameter_count(n)), tol=tol,
                                compact_mode=n > COMPACT_MODE_N)
        store_cached(name, ta)  # the cache is an optimisation; a read-only or unsafe one is skipped
    _MEMORY[key] = ta
    return copy.deepcopy(ta), time.perf_counter() - t0


class HeyokaEngine(EngineOptions):
    """Taylor integration with heyoka; tolerance defaults to machine precision. Batches and
    terminal events: :mod:`.heyoka_batch`."""

    name = "heyoka"
    default_tol = float(np.finfo(float).eps)
    min_tol = float(np.finfo(float).eps)
    batch = True
    events = True

    def final_states(self, vehicles: list[Vehicle], Y0: np.ndarray, t_final: float, tol: float, *,
                     max_workers: int | None = None) -> np.ndarray:
        from .heyoka_batch import final_states

        return final_states(vehicles[0].n, np.stack([v.params for v in vehicles]), Y0, t_final, tol, max_workers)

    def event_times(self, vehicles: list[Vehicle], Y0: np.ndarray, kind: str, threshold: np.ndarray,
                    t_final: float, tol: float, *, max_workers: int | None = None):
        from .heyoka_batch import event_times

        return event_times(vehicles[0].n, kind, np.stack([v.params for v in vehicles]), Y0, threshold, t_final,
                           tol, max_workers)

    def until_event(self, vehicle: Vehicle, y0: np.ndarray, kind: str, threshold: float, t_max: float,
                    tol: float | None = None) -> tuple[float, np.ndarray]:
        from .heyoka_batch import until_event

        return until_event(vehicle.n, kind, vehicle.params, y0, threshold, t_max, tol or self.default_tol)

    def integrate(self, vehicle: Vehicle, y0: np.ndarray, times: np.ndarray, tol: float,
                  progress: Progress | None = None) -> EngineResult:
        ta, compile_s = build_integrator(vehicle.n, tol)
        ta.pars[:] = vehicle.params[: len(ta.pars)]
        ta.state[:] = y0
        ta.time = float(times[0])
        t0 = time.perf_counter()
        if len(times) == 1:
            return EngineResult(np.asarray(y0, dtype=float)[None, :], 0, compile_s, 0.0)
        clock = {"next": time.perf_counter() + base.PROGRESS_INTERVAL}

        def step_callback(t) -> bool:
            # runs after every step: a progress report now and then, and a point where Ctrl-C lands
            if progress is not None and time.perf_counter() > clock["next"]:
                progress(float(t.time))
                clock["next"] = time.perf_counter() + base.PROGRESS_INTERVAL
            return True

        res = ta.propagate_grid(times, callback=step_callback)
        outcome, steps, states = res[0], int(res[3]), np.asarray(res[-1])
        if "time_limit" not in str(outcome):
            raise RuntimeError(f"heyoka stopped at t = {ta.time} with outcome {outcome}")
        if progress is not None:
            progress(float(times[-1]))
        return EngineResult(states, steps, compile_s, time.perf_counter() - t0)
