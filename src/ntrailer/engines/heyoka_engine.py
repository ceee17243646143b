"""The default engine: heyoka's adaptive Taylor method [Biscani & Izzo, MNRAS 504 (2021)].

The field is :func:`ntrailer.dynamics.field_expressions` (the source's vehicle) or
:func:`ntrailer.mechanics.field_expressions` (any convoy), with the vehicle parameters as runtime
parameters, so every vehicle of one structure shares one compiled integrator
(:mod:`ntrailer.engines.heyoka_system`, cached in memory and on disk). Single runs are the
:class:`~ntrailer.engines.base.Engine` run loop over this module's run (``_HeyokaRun``); batches and terminal events are
:mod:`ntrailer.engines.heyoka_batch`.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import NTrailerError
from ..vehicle import Vehicle
from . import base
from .base import Engine, uses_source_field
from .heyoka_batch import event_times, final_states, until_event
from .heyoka_system import (CODES, COMPACT_MODE_N, GENERAL_COMPACT_MODE_N, GENERAL_QUICK_N, QUICK_N, QUICK_RUN,
                            SOURCES, GeneralSystem, auto_mode, build_general, build_integrator, cache_dir, code_for,
                            default_code, general_system, system)

__all__ = ["HeyokaEngine", "build_integrator", "build_general", "general_system", "GeneralSystem", "cache_dir",
           "system", "auto_mode", "default_code", "code_for", "CODES", "COMPACT_MODE_N", "GENERAL_COMPACT_MODE_N",
           "QUICK_N", "GENERAL_QUICK_N", "QUICK_RUN", "SOURCES"]


class HeyokaEngine(Engine):
    """Taylor integration with heyoka; tolerance defaults to machine precision. Batches and
    terminal events: :mod:`ntrailer.engines.heyoka_batch`.

    Parameters
    ----------
    tol : float, optional
        The Taylor method's tolerance (default machine epsilon).
    compact_mode : bool, optional
        heyoka's compact mode (True) or unrolled code optimised by LLVM (False), for single runs, ensembles and
        events alike. By default (None) a single run takes :func:`default_code`'s code (under ``engine="auto"``,
        :func:`auto_mode`'s: the run's length and the caches count too): unrolled code for a few trailers, unrolled
        code without LLVM's optimisation passes up to ``QUICK_N`` trailers (``GENERAL_QUICK_N`` for the general
        field), compact code above; ensembles and events take compact code above ``COMPACT_MODE_N``
        (``GENERAL_COMPACT_MODE_N``). Optimised unrolled code steps 2-5x faster at n = 10, for a first compile
        of 36 s instead of 1.2 s (a general convoy with forces); the disk caches keep it. For long runs
        (``benchmarks/bench_general.py``).
    max_steps : int, optional
        The run's step budget (default 2,000,000).
    max_seconds : float, optional
        The run's budget of wall-clock seconds (default 600).

    Raises
    ------
    NTrailerError
        When ``compact_mode`` is not None, True or False.

    Examples
    --------
    >>> from ntrailer import Heyoka, State, convoy, simulate
    >>> simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, engine=Heyoka(tol=1e-12)).attrs["tol"]
    1e-12
    >>> Heyoka(compact_mode=False)
    HeyokaEngine(tol=None, compact_mode=False)
    """

    def __init__(self, tol: float | None = None, *, compact_mode: bool | None = None,
                 max_steps: int | None = None, max_seconds: float | None = None) -> None:
        super().__init__(tol, max_steps=max_steps, max_seconds=max_seconds)
        if compact_mode is not None and not isinstance(compact_mode, bool):
            raise NTrailerError(f"`compact_mode` must be None, True or False; got {compact_mode!r}",
                                field="compact_mode", value=compact_mode, allowed="None, True, False")
        self.compact_mode = compact_mode
        self.code: str | None = None  #: heyoka's code (CODES) that ``engine="auto"`` chose; None: compact_mode decides

    def __repr__(self) -> str:
        extra = "" if self.compact_mode is None else f", compact_mode={self.compact_mode!r}"
        return f"{type(self).__name__}(tol={self.tol!r}{extra}{self._options()})"

    name = "heyoka"
    default_tol = float(np.finfo(float).eps)
    min_tol = float(np.finfo(float).eps)
    default_max_steps = 2_000_000
    batch = True
    events = True

    def final_states(self, vehicles: list[Vehicle], Y0: np.ndarray, t_final: float, tol: float, *,
                     max_workers: int | None = None, inputs=None) -> np.ndarray:
        return final_states(vehicles, Y0, t_final, tol, max_workers, inputs=inputs, compact=self.compact_mode)

    def event_times(self, vehicles: list[Vehicle], Y0: np.ndarray, kind: str, threshold: np.ndarray,
                    t_final: float, tol: float, *, max_workers: int | None = None, inputs=None):
        return event_times(vehicles, kind, Y0, threshold, t_final, tol, max_workers, inputs=inputs,
                           compact=self.compact_mode)

    def until_event(self, vehicle: Vehicle, y0: np.ndarray, kind: str, threshold: float, t_max: float,
                    tol: float | None = None) -> tuple[float, np.ndarray]:
        return until_event(vehicle, kind, y0, threshold, t_max, tol or self.default_tol, compact=self.compact_mode)

    def start(self, vehicle: Vehicle, inputs, tol: float, times: np.ndarray) -> base.Run:
        return _HeyokaRun(vehicle, inputs, tol, float(times[0]), self.compact_mode, self.code)


class _HeyokaRun(base.Run):
    """A copy of the cached integrator; schedules load each piece's line into its parameters."""

    def __init__(self, vehicle: Vehicle, inputs, tol: float, t0: float, compact: bool | None,
                 code: str | None = None) -> None:
        self.vehicle, self.inputs, self.gs, self.full = vehicle, inputs, None, None
        if uses_source_field(vehicle, inputs):
            self.ta, self.compile_s = build_integrator(vehicle.n, tol, compact=compact, code=code)
            self.ta.pars[:] = vehicle.source_params[: len(self.ta.pars)]
        else:
            self.ta, self.gs, self.compile_s = build_general(vehicle, inputs, tol, compact=compact, code=code)
            self.work = self.gs.work
        self.mode = code_for(vehicle.n, self.gs is not None, compact, code)
        self.ta.time = t0

    def advance(self, y, a, b, samples, budget, tick):
        ta = self.ta
        if self.gs is not None:
            if self.full is None:
                self.full = self.gs.pars(self.vehicle, self.inputs, a)
            else:
                self.gs.reload(self.full, self.inputs, a)
            ta.pars[:] = self.full[: len(ta.pars)]
        ta.state[:] = y
        ta.time = a

        def callback(t) -> bool:  # after every step: progress now and then, and a point where Ctrl-C lands
            if tick is not None:
                tick(t.time)
            return True

        grid = np.concatenate([[a], samples, [b]]) if not samples.size or samples[-1] < b else np.concatenate([[a], samples])
        res = ta.propagate_grid(grid, max_steps=max(int(budget), 1), callback=callback)
        outcome, states = str(res[0]), np.asarray(res[-1])
        if "time_limit" not in outcome:
            why = "nonfinite" if "err_nf_state" in outcome else "budget" if "step_limit" in outcome else "failed"
            t_stop = ta.time if math.isfinite(ta.time) else a  # a non-finite state can take the time with it
            raise base.Stop(t_stop, ta.state, why, f"heyoka's outcome {outcome}" if why == "failed" else "")
        return states[1 : 1 + samples.size], np.array(ta.state), int(res[3])
