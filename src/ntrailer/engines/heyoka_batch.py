"""heyoka's many-trajectory paths: SIMD batches to a final time, and terminal events.

Both are built from the engine's systems (:func:`batch_system`: the source's field for vehicles of the
source's form, the general field otherwise), with the vehicle parameters at run time:

* :func:`final_states`: a ``taylor_adaptive_batch`` of the field augmented with the quadratures of
  ``u``, ``omega`` and ``alpha`` (for time averages), ``batch_size`` = heyoka's recommended SIMD
  width, batches shared out over threads;
* :func:`event_times`: scalar integrators with one terminal event (the last parameter its threshold),
  shared out over threads: ``"settle"`` -- ``omega^2 + sum alpha_k^2`` falls to ``par[6]^2`` --
  and ``"alpha_1"`` -- ``alpha_1`` reaches ``par[6]``.

This is heyoka's ensemble pattern (copies of one integrator propagated in parallel threads) with
one copy per thread rather than heyoka's ``ensemble_propagate_*``, which deep-copies the
integrator for every item: about 1.1 ms a copy here, 25 times the cost of integrating one n = 3
trajectory for 100 time units.
"""

from __future__ import annotations

import copy
import os
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import numpy as np

from ..errors import NTrailerError
from .heyoka_system import COMPACT_MODE_N, GENERAL_COMPACT_MODE_N, general_system, system

__all__ = ["final_states", "event_times", "until_event", "EVENT_KINDS", "batch_system"]

#: What a terminal event may watch (see the module docstring).
EVENT_KINDS = ("settle", "alpha_1")

#: The systems of the batch paths by key (the source's field per n, or a general structure).
_SYSTEMS: dict[tuple, tuple] = {}


def batch_system(vehicles, inputs=None) -> tuple[tuple, np.ndarray, bool]:
    """The heyoka system that serves all these vehicles, and their parameter rows.

    Coasting vehicles of the source's form share the source's field [3.1]; otherwise the general
    field (spec §11), with structural zeros only where every vehicle has a zero.

    Parameters
    ----------
    vehicles : sequence of Vehicle
        All of one ``n``.
    inputs : Inputs, sequence of Inputs or None, optional
        Applied forces: None (coasting), one :class:`~ntrailer.applied.Inputs` for all, or one per
        vehicle; constants and sines.

    Returns
    -------
    key : tuple
        The system's key (``("source", n)`` or ``("general", structure)``).
    P : numpy.ndarray
        One row of runtime parameters per vehicle.
    work : bool
        Whether the state carries the work of the applied forces.

    Raises
    ------
    NTrailerError
        When an input is a schedule or a Python callable (those run one trajectory at a time).

    Examples
    --------
    >>> from ntrailer import convoy
    >>> key, P, work = batch_system([convoy(2), convoy(2, a=0.0)])
    >>> key, P.shape, work
    (('source', 2), (2, 6), False)
    """
    n = vehicles[0].n
    per = list(inputs) if isinstance(inputs, (list, tuple)) else [inputs] * len(vehicles)
    if all(v.is_source for v in vehicles) and all(i is None or i.coasting for i in per):
        key = ("source", n)
        _SYSTEMS.setdefault(key, (n, lambda: system(n), COMPACT_MODE_N, _speeds(None)))
        return key, np.stack([v.source_params for v in vehicles]), False
    for i in per:
        if i is not None and (i.calls_python or i.knots()):
            raise NTrailerError("ensembles take constant and sine forces; a schedule or a Python callable runs "
                                "one trajectory at a time (`simulate`)", field="inputs", value=i.to_dict())
    gs = general_system(vehicles[0], per[0], others=vehicles[1:], other_inputs=per[1:])
    key = ("general", gs.key)
    _SYSTEMS.setdefault(key, (n, gs.system, GENERAL_COMPACT_MODE_N, _speeds(gs)))
    return key, np.stack([gs.pars(v, i, 0.0) for v, i in zip(vehicles, per)]), gs.work


def _speeds(gs):
    """``vs -> (u, omega)``: B0's speeds as expressions of the state's variables; for a steered tractor (spec §13)
    ``u = s cos(delta)``, ``omega = s sin(delta) / L`` with ``1/L`` the system's parameter."""
    if gs is None or not gs.steered:
        return lambda vs: (vs[0], vs[1])
    inv = gs.slot("wheelbase") + 1

    def speeds(vs):
        import heyoka as hy

        return vs[0] * hy.cos(vs[1]), vs[0] * hy.sin(vs[1]) * hy.par[inv]
    return speeds


@lru_cache(maxsize=None)
def _batch_integrator(key: tuple, tol: float, batch: int, compact: bool | None = None):
    import heyoka as hy

    n, build, compact_n, speeds = _SYSTEMS[key]
    sys = build()
    vs = [v for v, _ in sys]
    quad = hy.make_vars(*[f"q{i}" for i in range(n + 2)])
    quad = list(quad) if isinstance(quad, (list, tuple)) else [quad]
    sys = sys + list(zip(quad, [*speeds(vs), *vs[2 : 2 + n]]))  # the integrals of u, omega, alpha
    compact = n > compact_n if compact is None else compact
    return hy.taylor_adaptive_batch(sys, np.zeros((len(sys), batch)), tol=tol, compact_mode=compact)


@lru_cache(maxsize=None)
def _event_integrator(key: tuple, tol: float, kind: str, npar: int, extra: int = 0, compact: bool | None = None):
    """A scalar integrator with one terminal event of ``kind``, threshold ``par[npar]``. Cached: copy it."""
    import heyoka as hy

    if kind not in EVENT_KINDS:
        raise ValueError(f"`kind` must be one of {EVENT_KINDS}; got {kind!r}")
    n, build, compact_n, speeds = _SYSTEMS[key]
    sys = build()
    vs = [v for v, _ in sys]
    if kind == "settle":
        g = speeds(vs)[1] ** 2 + sum((a**2 for a in vs[2 : 2 + n]), start=0.0) - hy.par[npar] ** 2
        ev = hy.t_event(g, direction=hy.event_direction.negative)
    else:
        ev = hy.t_event(vs[2] - hy.par[npar])
    return hy.taylor_adaptive(sys, np.zeros(n + 5 + extra), pars=np.zeros(npar + 1), tol=tol, t_events=[ev],
                              compact_mode=n > compact_n if compact is None else compact)


def _threaded(ta, count: int, work, max_workers: int | None) -> None:
    """Run ``work(copy_of_ta, i)`` for i < count, sharing the items out over threads, one copy each."""
    k = max(1, min(count, max_workers or os.cpu_count() or 1))
    shares = [range(j, count, k) for j in range(k)]

    def run(share):
        local = copy.deepcopy(ta)
        for i in share:
            work(local, i)

    if k == 1:
        run(shares[0])
        return
    with ThreadPoolExecutor(max_workers=k) as pool:
        list(pool.map(run, shares))


def final_states(vehicles, Y0: np.ndarray, t_final: float, tol: float,
                 max_workers: int | None = None, inputs=None, *, compact: bool | None = None) -> np.ndarray:
    """States at ``t_final`` of many trajectories, by SIMD batches shared out over threads.

    Parameters
    ----------
    vehicles : sequence of Vehicle
        One per state, all of one ``n`` (:func:`batch_system`).
    Y0 : numpy.ndarray
        Initial states ``(N, n + 5)`` at ``t = 0``.
    t_final : float
        The final time.
    tol : float
        The Taylor method's tolerance.
    max_workers : int, optional
        Threads (default: the machine's cores).
    inputs : Inputs, sequence of Inputs or None, optional
        As for :func:`batch_system`.
    compact : bool, optional
        heyoka's compact mode (default: above a few trailers; :class:`~ntrailer.Heyoka`'s ``compact_mode``).

    Returns
    -------
    numpy.ndarray
        ``(N, n + 5 + n + 2)``: the state at ``t_final``, then the integrals of ``u``, ``omega`` and
        ``alpha`` from 0; with applied forces the work done follows last.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> out = final_states([convoy(1)] * 2, np.array([[1.0, 0.0, 0.0, 0, 0, 0], [0.5, 0.0, 0.0, 0, 0, 0]]), 2.0, 1e-12)
    >>> out.shape, out[:, 3].round(12).tolist()      # straight runs: x = u t
    ((2, 9), [2.0, 1.0])
    """
    import heyoka as hy

    key, P, work = batch_system(vehicles, inputs)
    n = vehicles[0].n
    N, B = len(Y0), hy.recommended_simd_size()
    ta = _batch_integrator(key, tol, B, compact)
    nb = -(-N // B)
    idx = np.minimum(np.arange(nb * B), N - 1).reshape(nb, B)
    Z0 = np.concatenate([Y0, np.zeros((N, int(work) + n + 2))], axis=1)
    Z = np.empty((nb * B, Z0.shape[1]))

    def step(t, i):
        t.set_time(np.zeros(B))
        t.state[:] = Z0[idx[i]].T
        t.pars[:] = P[idx[i]].T[: t.pars.shape[0]]
        t.propagate_until(t_final)
        Z[i * B : (i + 1) * B] = np.asarray(t.state).T

    _threaded(ta, nb, step, max_workers)
    Z = Z[:N]
    if work:  # (state, work, quadratures) -> (state, quadratures, work)
        Z = np.concatenate([Z[:, : n + 5], Z[:, n + 6 :], Z[:, n + 5 : n + 6]], axis=1)
    return Z


def event_times(vehicles, kind: str, Y0: np.ndarray, threshold: np.ndarray, t_final: float,
                tol: float, max_workers: int | None = None, inputs=None, *,
                compact: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The first time each trajectory meets a terminal event, and its state then.

    Parameters
    ----------
    vehicles : sequence of Vehicle
        One per state, all of one ``n``.
    kind : {"settle", "alpha_1"}
        The event (see the module docstring).
    Y0 : numpy.ndarray
        Initial states ``(N, n + 5)`` at ``t = 0``.
    threshold : numpy.ndarray
        The event's threshold, one per state.
    t_final : float
        How long to look.
    tol : float
        The Taylor method's tolerance.
    max_workers : int, optional
        Threads (default: the machine's cores).
    inputs : Inputs, sequence of Inputs or None, optional
        As for :func:`batch_system`.
    compact : bool, optional
        heyoka's compact mode (default: above a few trailers; :class:`~ntrailer.Heyoka`'s ``compact_mode``).

    Returns
    -------
    times : numpy.ndarray
        ``(N,)``, NaN where the event does not happen before ``t_final``.
    states : numpy.ndarray
        ``(N, n + 5)``, the state at the event (NaN where none).

    Examples
    --------
    >>> from ntrailer import convoy
    >>> Y0 = np.array([[1.0, 0.0, 0.5, 0, 0, 0], [1.0, 0.0, -0.5, 0, 0, 0]])
    >>> T, Y = event_times([convoy(1, a=0.3)] * 2, "alpha_1", Y0, np.array([0.25, 2.0]), 50.0, 1e-12)
    >>> bool(np.isfinite(T[0])), bool(np.isnan(T[1])), round(float(Y[0, 2]), 12)
    (True, True, 0.25)
    """
    key, P, with_work = batch_system(vehicles, inputs)
    npar = P.shape[1]
    ta = _event_integrator(key, tol, kind, npar, int(with_work), compact)
    N = len(Y0)
    T = np.full(N, np.nan)
    Yev = np.full(Y0.shape, np.nan)

    k = Y0.shape[1]

    def step(t, i):
        t.time = 0.0
        t.state[:] = np.concatenate([Y0[i], np.zeros(int(with_work))])  # with forces, the work from 0
        t.pars[:npar] = P[i]
        t.pars[npar] = threshold[i]
        outcome = t.propagate_until(t_final)[0]
        if "time_limit" not in str(outcome) and "err" not in str(outcome):
            T[i] = t.time
            Yev[i] = t.state[:k]

    _threaded(ta, N, step, max_workers)
    return T, Yev


def until_event(vehicle, kind: str, y0: np.ndarray, threshold: float, t_max: float,
                tol: float, *, compact: bool | None = None) -> tuple[float, np.ndarray]:
    """One trajectory up to its terminal event.

    Parameters
    ----------
    vehicle : Vehicle
        The convoy.
    kind : {"settle", "alpha_1"}
        The event (see the module docstring).
    y0 : numpy.ndarray
        The initial state at ``t = 0``.
    threshold : float
        The event's threshold.
    t_max : float
        How long to look.
    tol : float
        The Taylor method's tolerance.
    compact : bool, optional
        heyoka's compact mode (default: above a few trailers; :class:`~ntrailer.Heyoka`'s ``compact_mode``).

    Returns
    -------
    time : float
        When the event happens.
    state : numpy.ndarray
        The state then.

    Raises
    ------
    RuntimeError
        When the event does not happen by ``t_max``.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> t, y = until_event(convoy(1, a=0.3), "alpha_1", np.array([1.0, 0.0, 0.5, 0, 0, 0]), 0.25, 50.0, 1e-12)
    >>> round(float(y[2]), 12)
    0.25
    """
    T, Y = event_times([vehicle], kind, np.asarray(y0, dtype=float)[None, :], np.array([threshold]), t_max, tol,
                       max_workers=1, compact=compact)
    if np.isnan(T[0]):
        raise RuntimeError(f"the {kind} event did not happen before t = {t_max}")
    return float(T[0]), Y[0]
