"""The small interface every integration engine implements."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from ..errors import field_error
from ..vehicle import Vehicle

__all__ = ["Engine", "EngineOptions", "EngineResult", "Progress", "PROGRESS_INTERVAL", "check_tol", "pieces", "uses_source_field"]

#: Called with the time reached, at most every PROGRESS_INTERVAL seconds and once at the end.
Progress = Callable[[float], None]

#: Seconds between progress reports from the engines.
PROGRESS_INTERVAL = 0.1


@dataclass
class EngineResult:
    """What an engine returns: the states on the time grid and its bookkeeping.

    Parameters
    ----------
    states : numpy.ndarray
        ``(len(times), n + 5)``; with applied forces ``n + 6``, the work last.
    steps : int
        Accepted integration steps.
    compile_s, wall_s : float
        Seconds spent building the integrator and integrating.

    Examples
    --------
    >>> from ntrailer import State, convoy
    >>> from ntrailer.engines import get_engine
    >>> r = get_engine("scipy").integrate(convoy(1), State(1.0, 0.0, [0.0]).vector(), np.array([0.0, 1.0]), 1e-12)
    >>> r.states.shape, round(float(r.states[-1, 3]), 9)      # x after one unit of straight motion
    ((2, 6), 1.0)
    """

    states: np.ndarray  #: shape (len(times), n + 5); with applied forces (n + 6), the work last
    steps: int  #: accepted integration steps
    compile_s: float  #: seconds spent building / compiling the integrator (0 when cached)
    wall_s: float  #: seconds spent integrating


class Engine(Protocol):
    """``integrate(vehicle, y0, times, tol, progress) -> EngineResult``, and what else it can do.

    Capabilities (class attributes, read by :func:`ntrailer.engines.engines_that`):

    * ``batch``: ``final_states(vehicles, Y0, t_final, tol, max_workers=...)`` -- many states of
      one n to ``t_final``, each with the integrals of u, omega, alpha appended (ensembles, sweeps);
    * ``events``: ``event_times(vehicles, Y0, kind, threshold, t_final, tol, max_workers=...)`` and
      ``until_event(vehicle, y0, kind, threshold, t_max)`` -- terminal events (``kind`` as in
      :data:`ntrailer.engines.heyoka_batch.EVENT_KINDS`).

    Examples
    --------
    >>> from ntrailer.engines import ENGINES
    >>> sorted((e.name, e.batch, e.events) for e in ENGINES.values())
    [('heyoka', True, True), ('jax', True, False), ('scipy', False, False)]
    """

    name: str
    default_tol: float
    min_tol: float
    batch: bool
    events: bool

    def integrate(self, vehicle: Vehicle, y0: np.ndarray, times: np.ndarray, tol: float,
                  progress: Progress | None = None) -> EngineResult: ...


class EngineOptions:
    """What every engine object holds: its options (``Heyoka(tol=1e-12)``).

    Parameters
    ----------
    tol : float, optional
        This engine's tolerance (``None``: its ``default_tol``); checked when a run starts.

    Examples
    --------
    >>> EngineOptions(tol=1e-9)
    EngineOptions(tol=1e-09)
    """

    def __init__(self, tol: float | None = None) -> None:
        self.tol = tol

    def __repr__(self) -> str:
        return f"{type(self).__name__}(tol={self.tol!r})"


def uses_source_field(vehicle: Vehicle, inputs) -> bool:
    """Whether a run integrates the source's field [3.1] (spec §4): a coasting vehicle of the source's
    form, for which it is 1.3-1.5x cheaper per Taylor step than the general field at the same parameters
    (``benchmarks/bench_general.py``); every other run integrates the general field (spec §11).

    Parameters
    ----------
    vehicle : Vehicle
    inputs : Inputs or None

    Returns
    -------
    bool

    Examples
    --------
    >>> from ntrailer import Inputs, convoy
    >>> uses_source_field(convoy(2), None), uses_source_field(convoy(2), Inputs(force=1.0))
    (True, False)
    """
    return vehicle.is_source and (inputs is None or inputs.coasting)


def pieces(times: np.ndarray, knots) -> list[tuple[float, float]]:
    """``[(t_a, t_b), ...]``: the run ``times[0]..times[-1]`` cut at the ``knots`` inside it (schedules
    change slope there; engines stop and restart so that each piece is smooth).

    Parameters
    ----------
    times : numpy.ndarray
        The run's sample times.
    knots : iterable of float
        Times where an input changes slope.

    Returns
    -------
    list of (float, float)

    Examples
    --------
    >>> pieces(np.array([0.0, 10.0]), [5.0, 2.0, 12.0])
    [(0.0, 2.0), (2.0, 5.0), (5.0, 10.0)]
    """
    t0, t1 = float(times[0]), float(times[-1])
    cuts = [t0, *sorted(k for k in set(knots) if t0 < k < t1), t1]
    return list(zip(cuts[:-1], cuts[1:]))


def check_tol(engine: Engine, tol: float | None) -> float:
    """The tolerance to use: ``engine.default_tol`` for ``None``, else a validated value.

    Parameters
    ----------
    engine : Engine
    tol : float or None

    Returns
    -------
    float

    Raises
    ------
    NTrailerError
        Not a finite number, or outside ``[engine.min_tol, 1)``.

    Examples
    --------
    >>> from ntrailer.engines import get_engine
    >>> check_tol(get_engine("scipy"), None), check_tol(get_engine("scipy"), 1e-10)
    (1e-12, 1e-10)
    """
    if tol is None:
        return engine.default_tol
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or not np.isfinite(tol):
        raise field_error("tol", tol, "a finite real number")
    if not (engine.min_tol <= tol < 1):
        raise field_error("tol", tol, f"in [{engine.min_tol:.3g}, 1) for engine {engine.name!r}")
    return float(tol)
