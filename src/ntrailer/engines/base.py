"""The engines' one skeleton: the base class owns the run loop, an engine adds only its integrator.

What every run does is written here once: the capability check (which input kinds the engine takes,
naming the engines that take the rest), the appended work component, cutting the run into pieces at
the schedules' knots, progress reports, the step budget and the translation of every failure into
:class:`~ntrailer.errors.IntegrationError`. An engine implements :meth:`~ntrailer.engines.base.Engine.start`, returning a
:class:`~ntrailer.engines.base.Run` whose :meth:`~ntrailer.engines.base.Run.advance` integrates one smooth piece; batches and events are the
engines' own (``final_states``, ``event_times``, ``until_event``), declared by ``batch`` and ``events``.
A new engine is one module: a subclass of :class:`~ntrailer.engines.base.Engine` with its
:class:`~ntrailer.engines.base.Run`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import IntegrationError, NTrailerError, field_error
from ..parsing import integer, real
from ..vehicle import Vehicle

__all__ = ["Engine", "REGISTRY", "EngineResult", "Run", "Stop", "Progress", "PROGRESS_INTERVAL", "SIGNAL_KINDS",
           "check_tol", "pieces", "state_names", "uses_source_field"]

#: Called with the time reached, at most every PROGRESS_INTERVAL seconds and once at the end.
Progress = Callable[[float], None]

#: Seconds between progress reports from the engines.
PROGRESS_INTERVAL = 0.1
#: A run's default budget of wall-clock seconds for integrating (compiles not counted): an engine's
#: ``default_max_seconds``, or this. A hopeless run ends in an IntegrationError naming ``max_seconds``.
MAX_SECONDS = 600.0

#: The kinds of input signal (:mod:`ntrailer.applied`); an engine declares those it integrates.
SIGNAL_KINDS = ("constant", "sine", "schedule", "function")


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
    mode : str
        How the engine ran, in words (e.g. heyoka's ``"compact"`` or ``"unrolled"`` code).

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
    mode: str = ""  #: how the engine ran (heyoka: "compact" or "unrolled")


class Stop(Exception):
    """Raised by :meth:`~ntrailer.engines.base.Run.advance` when its integrator cannot go on;
    :meth:`~ntrailer.engines.base.Engine.integrate` turns it
    into an :class:`~ntrailer.errors.IntegrationError` that names the time, the worst component and why.

    Parameters
    ----------
    t : float
        The time reached.
    y : numpy.ndarray
        The state there (may be non-finite).
    why : {"nonfinite", "budget", "time", "failed"}
        The state became non-finite, the step budget or the time budget was spent, or the integrator gave up.
    detail : str
        The integrator's own words, for ``"failed"``.

    Examples
    --------
    >>> Stop(0.5, np.array([np.nan]), "nonfinite").why
    'nonfinite'
    """

    def __init__(self, t: float, y, why: str, detail: str = "") -> None:
        super().__init__(why)
        self.t, self.y, self.why, self.detail = float(t), np.array(y, dtype=float), why, detail


class Run:
    """One run's integrator, built by :meth:`~ntrailer.engines.base.Engine.start`: what differs between engines.

    Attributes
    ----------
    work : bool
        Whether the state carries one more component, the work of the applied forces (spec §11).
    compile_s : float
        Seconds spent building or loading the integrator.
    mode : str
        How it runs, in words (recorded in the trajectory's attributes).
    origin : numpy.ndarray
        The start's ``(x, y)``, set by :meth:`~ntrailer.engines.base.Engine.integrate`: the state :meth:`advance` sees has its position
        relative to it (a Python input must be given the absolute state).

    Examples
    --------
    >>> Run().work, Run().compile_s
    (False, 0.0)
    """

    work: bool = False
    compile_s: float = 0.0
    mode: str = ""
    origin = np.zeros(2)  #: the start's (x, y): the run integrates the position relative to it

    def advance(self, y: np.ndarray, a: float, b: float, samples: np.ndarray, budget: int,
                tick: Callable[[float], None]) -> tuple[np.ndarray, np.ndarray, int]:
        """Integrate one smooth piece from ``(a, y)`` to ``b``.

        Parameters
        ----------
        y : numpy.ndarray
            The state at ``a``.
        a, b : float
            The piece (no schedule knot inside).
        samples : numpy.ndarray
            The run's sample times in ``(a, b]``.
        budget : int
            Steps left in the run's budget; raise :class:`~ntrailer.engines.base.Stop` (``"budget"``) beyond it.
        tick : callable or None
            Call with the time reached now and then (progress); None when nobody listens (the integrator
            still returns to Python between steps where it can, a point where Ctrl-C lands).

        Returns
        -------
        states : numpy.ndarray
            ``(len(samples), len(y))``.
        y_b : numpy.ndarray
            The state at ``b``.
        steps : int
            Accepted steps.

        Raises
        ------
        Stop
            When the integrator cannot go on.
        """
        raise NotImplementedError


def state_names(n: int, work: bool = False, steered: bool = False) -> list[str]:
    """The integrated state's components by name: ``u, omega, alpha_1..alpha_n, x, y, theta`` (and ``work``);
    a steered tractor's (spec §13) starts with ``s, delta`` (the front wheels' speed, the steering angle).

    Parameters
    ----------
    n : int
        Trailers.
    work : bool
        Whether the work of the applied forces is appended.
    steered : bool
        A steered tractor's state.

    Returns
    -------
    list of str

    Examples
    --------
    >>> state_names(2, work=True)
    ['u', 'omega', 'alpha_1', 'alpha_2', 'x', 'y', 'theta', 'work']
    """
    return ["s" if steered else "u", "delta" if steered else "omega", *[f"alpha_{k}" for k in range(1, n + 1)], "x",
            "y", "theta", *(["work"] if work else [])]


HINT = ("the inputs or the initial speeds are too large for this convoy, or a parameter is too small (a short "
        "drawbar, a tiny mass or inertia): check their scales")


def integration_error(engine: str, stop: Stop, names: list[str], budget: int) -> IntegrationError:
    """The :class:`~ntrailer.errors.IntegrationError` for a :class:`~ntrailer.engines.base.Stop`: when, which component, why.

    Parameters
    ----------
    engine : str
        The engine's name.
    stop : Stop
        Where and why the integrator stopped.
    names : list of str
        The state's components (:func:`~ntrailer.engines.base.state_names`).
    budget : int
        The run's step budget.

    Returns
    -------
    IntegrationError

    Examples
    --------
    >>> e = integration_error("scipy", Stop(0.31, np.array([np.inf, 0.0]), "nonfinite"), ["u", "omega"], 10)
    >>> str(e).split(":")[0], e.component
    ('the state became non-finite at t = 0.31 (first `u`)', 'u')
    """
    if stop.why == "time":
        return IntegrationError(f"engine '{engine}' ran past its time budget of {stop.detail} by t = {stop.t:.6g}: "
                                f"{HINT}; or give the run more time ({engine.capitalize()}(max_seconds=...))",
                                time=stop.t, field="max_seconds", value=None)
    y = stop.y[: len(names)]
    bad = ~np.isfinite(y)
    k = int(np.argmax(bad)) if bad.any() else int(np.argmax(np.abs(y))) if y.size else 0
    comp = names[k] if names else None
    hint = HINT
    if stop.why == "nonfinite" or bad.any():
        msg = f"the state became non-finite at t = {stop.t:.6g} (first `{comp}`)"
    elif stop.why == "budget":
        msg = (f"engine '{engine}' needed more than {stop.detail or f'its budget of {budget:,}'} steps by "
               f"t = {stop.t:.6g} (largest component: `{comp}` = {y[k]:.3g})")
        hint += ("; or save samples closer together (a smaller dt: one compiled solve takes at most that many)"
                 if stop.detail else f"; or give the run more steps ({engine.capitalize()}(max_steps=...))")
    else:
        msg = f"engine '{engine}' stopped at t = {stop.t:.6g}: {stop.detail} (largest component: `{comp}`)"
    return IntegrationError(f"{msg}: {hint}", time=stop.t, component=comp, field=comp,
                            value=None if comp is None else float(y[k]))


#: Every engine class by name (filled as the engines' modules define them).
REGISTRY: dict[str, type] = {}


class _Clock:
    """Progress reports at most every PROGRESS_INTERVAL seconds of wall time, and the run's time budget: a step
    after ``deadline`` stops the run (a :class:`Stop` with ``why = "time"``)."""

    def __init__(self, progress: Progress | None, seconds: float = math.inf) -> None:
        now = time.perf_counter()
        self.progress, self.next, self.seconds, self.deadline = progress, now + PROGRESS_INTERVAL, seconds, now + seconds

    def tick(self, t: float) -> None:
        now = time.perf_counter()
        if now > self.deadline:
            raise Stop(t, np.full(1, np.nan), "time", f"{self.seconds:g} s")
        if self.progress is not None and now > self.next:
            self.progress(float(t))
            self.next = time.perf_counter() + PROGRESS_INTERVAL


class Engine:
    """The run loop every engine shares (the module docstring), and each engine's options.

    Subclasses set the class attributes and implement :meth:`start`; batches and events are their own
    methods (``final_states(vehicles, Y0, t_final, tol, max_workers=..., inputs=...)``,
    ``event_times(...)`` and ``until_event(...)``), declared by ``batch`` and ``events`` and read by
    :func:`ntrailer.engines.engines_that`.

    Parameters
    ----------
    tol : float, optional
        This engine's tolerance (``None``: its ``default_tol``); checked when a run starts.
    max_steps : int, optional
        The run's step budget (``None``: the engine's ``default_max_steps``); a run that needs more
        stops with an :class:`~ntrailer.errors.IntegrationError`.
    max_seconds : float, optional
        The run's budget of wall-clock seconds for integrating (``None``: the engine's ``default_max_seconds``,
        else ``MAX_SECONDS``, 600); a run not done by then stops with an :class:`~ntrailer.errors.IntegrationError`
        naming ``max_seconds``.

    Attributes
    ----------
    name : str
    default_tol, min_tol : float
    default_max_steps : int
    batch, events : bool
        Whether it integrates batches (ensembles, sweeps) and terminal events.
    signals : tuple of str
        The input signal kinds it integrates (of ``SIGNAL_KINDS``).

    Raises
    ------
    NTrailerError
        When ``max_steps`` is not a positive integer.

    Examples
    --------
    >>> from ntrailer.engines import ENGINES
    >>> sorted((e.name, e.batch, e.events, "function" in e.signals) for e in ENGINES.values())
    [('heyoka', True, True, False), ('jax', True, False, False), ('scipy', False, False, True)]
    """

    name = "engine"
    default_tol = 1e-12
    min_tol = 1e-15
    default_max_steps = 1_000_000
    default_max_seconds = MAX_SECONDS
    batch = False
    events = False
    signals: tuple[str, ...] = ("constant", "sine", "schedule")
    choice = ""  #: how this engine was chosen for the run (set by ntrailer.engines.choose)

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        REGISTRY[cls.name] = cls  # every engine class is known by its name, in the order defined

    def __init__(self, tol: float | None = None, *, max_steps: int | None = None,
                 max_seconds: float | None = None) -> None:
        if max_steps is not None:
            integer("max_steps", max_steps, 1, "a positive integer (the run's step budget)")
        if max_seconds is not None and not (isinstance(max_seconds, (int, float)) and not isinstance(max_seconds, bool)
                                            and max_seconds > 0):
            raise NTrailerError(f"`max_seconds` must be a number of seconds > 0; got {max_seconds!r}",
                                field="max_seconds", value=max_seconds, allowed="> 0")
        self.tol = tol
        self.max_steps = None if max_steps is None else int(max_steps)
        self.max_seconds = None if max_seconds is None else float(max_seconds)

    def _options(self) -> str:
        return ("" if self.max_steps is None else f", max_steps={self.max_steps!r}") + (
            "" if self.max_seconds is None else f", max_seconds={self.max_seconds!r}")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(tol={self.tol!r}{self._options()})"

    def takes(self, inputs) -> str | None:
        """The first signal kind of ``inputs`` this engine cannot integrate, or None.

        Parameters
        ----------
        inputs : Inputs or None

        Returns
        -------
        str or None
        """
        if inputs is None:
            return None
        for s in (inputs.force, inputs.torque, *([inputs.rate] if inputs.steering else [])):
            if s.kind not in self.signals:
                return s.kind
        return None

    def check(self, inputs) -> None:
        """Refuse inputs this engine cannot integrate, naming the engines that can.

        Parameters
        ----------
        inputs : Inputs or None

        Raises
        ------
        NTrailerError
            Naming the signal kind and the engines that take it.
        """
        kind = self.takes(inputs)
        if kind is None:
            return
        can = [e for e, cls in REGISTRY.items() if kind in cls.signals]
        what = "a Python callable" if kind == "function" else f"a {kind}"
        raise NTrailerError(f"engine '{self.name}' takes {', '.join(self.signals)} inputs, not {what}; use "
                            f"{' or '.join(f'engine={c!r}' for c in can)} (engine='auto' chooses it)", field="engine",
                            value=self.name, allowed=", ".join(can))

    def start(self, vehicle: Vehicle, inputs, tol: float, times: np.ndarray) -> Run:
        """Build (or load) this engine's integrator for a run of ``vehicle`` under ``inputs``.

        Parameters
        ----------
        vehicle : Vehicle
        inputs : Inputs or None
            Already checked by :meth:`~ntrailer.engines.base.Engine.check`.
        tol : float
        times : numpy.ndarray
            The run's sample times.

        Returns
        -------
        Run
        """
        raise NotImplementedError

    def integrate(self, vehicle: Vehicle, y0: np.ndarray, times: np.ndarray, tol: float,
                  progress: Progress | None = None, inputs=None) -> EngineResult:
        """Integrate from ``y0`` at ``times[0]``, sampled at ``times``: the one run loop.

        Parameters
        ----------
        vehicle : Vehicle
        y0 : numpy.ndarray
            ``(u, omega, alpha_1..alpha_n, x, y, theta)``; a steered tractor's ``(s, delta, alpha, x, y, theta)``
            (spec §13).
        times : numpy.ndarray
            Increasing sample times.
        tol : float
        progress : callable, optional
            Called with the time reached, at most every ``PROGRESS_INTERVAL`` seconds and at the end.
        inputs : Inputs, optional
            Applied forces, expanded to the vehicle (``inputs.for_vehicle(n)``).

        Returns
        -------
        EngineResult
            With applied forces the states carry the work as their last component.

        Raises
        ------
        NTrailerError
            When this engine cannot take the inputs (naming the engines that can).
        IntegrationError
            When the state becomes non-finite, the step budget is spent or the integrator gives up.
        """
        self.check(inputs)
        if inputs is not None:
            inputs.check_vehicle(vehicle)
        times = np.asarray(times, dtype=float)
        run = self.start(vehicle, inputs, tol, times)
        y = np.array(y0, dtype=float)
        # the dynamics do not depend on where the convoy is: integrate the position relative to the start, so that
        # a start at map coordinates (UTM, 1e6-1e7) keeps the shape and speeds at machine precision
        xy = slice(vehicle.n + 2, vehicle.n + 4)
        origin, y[xy] = y[xy].copy(), 0.0
        run.origin = origin  # a Python input is called with the absolute state (its feedback reads positions)
        if run.work:
            y = np.append(y, 0.0)  # the work done since times[0], integrated beside the state
        out = np.empty((len(times), len(y)))
        out[0] = y
        if len(times) == 1:
            out[:, xy] += origin
            return EngineResult(out, 0, run.compile_s, 0.0, run.mode)
        names, budget = state_names(vehicle.n, run.work, vehicle.steered), self.max_steps or self.default_max_steps
        clock = _Clock(progress, self.max_seconds or self.default_max_seconds)
        steps, i, w0 = 0, 1, time.perf_counter()
        try:
            # schedules: one piece at a time, each smooth, stopping and restarting at each knot
            for a, b in pieces(times, () if inputs is None else inputs.knots()):
                j = int(np.searchsorted(times, b, side="right"))
                clock.tick(a)  # an engine that calls tick only now and then: the budget holds between pieces too
                ys, y, k = run.advance(y, a, b, times[i:j], budget - steps, clock.tick)
                steps += k
                if not (np.isfinite(ys).all() and np.isfinite(y).all()):
                    bad = ys if not np.isfinite(ys).all() else y[None, :]
                    r = int(np.argmax(~np.isfinite(bad).all(axis=1)))
                    raise Stop(times[i + r] if bad is ys else b, bad[r], "nonfinite")
                out[i:j] = ys
                i = j
        except Stop as stop:
            if stop.why != "time":  # (a time stop carries no state: the clock sees only the time)
                stop.y[xy] += origin
            raise integration_error(self.name, stop, names, budget) from None
        out[:, xy] += origin
        if progress is not None:
            progress(float(times[-1]))
        return EngineResult(out, steps, run.compile_s, time.perf_counter() - w0, run.mode)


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
    tol = real("tol", tol)
    if not (engine.min_tol <= tol < 1):
        raise field_error("tol", tol, f"in [{engine.min_tol:.3g}, 1) for engine {engine.name!r}")
    return float(tol)
