"""Ensembles: many (vehicle, state) pairs of one n at once, returning observables, not trajectories.

Two heyoka paths (the field is :func:`ntrailer.dynamics.field_expressions`, parameters at run time):

* **batch (SIMD) x threads** for ``final_state``, ``time_average`` and ``energy_error``: a
  ``taylor_adaptive_batch`` of the field augmented with quadratures of ``u``, ``omega`` and ``alpha``
  (their time averages), ``batch_size`` = heyoka's recommended SIMD width, batches shared out over
  threads;
* **events x threads** for ``settle_time`` (first time ``omega^2 + sum alpha_k^2 <= eps^2``: settled
  near the stable node), ``period`` (first time alpha_1 has advanced by 2 pi: the first return of
  the shape) and ``rotation_number`` (``(theta(period) - theta(0)) / 2 pi``; for n = 1, a = 0 this is
  the one-trailer rotation number of spec §8), each NaN where the event does not happen before
  ``t_final``; scalar integrators with terminal events, shared out over threads.

With ``engine="jax"`` the batch observables come instead from the jax engine's vmapped solve
(:mod:`ntrailer.engines.jax_engine`, the same augmented state): the path for an accelerator; on a
CPU heyoka's is much the faster. The event observables are heyoka's only.

This is heyoka's ensemble pattern (copies of one integrator propagated in parallel threads) with
one copy per thread rather than heyoka's ``ensemble_propagate_*``, which deep-copies the
integrator for every item: about 1.1 ms a copy here, 25 times the cost of integrating one n = 3
trajectory for 100 time units.
"""

from __future__ import annotations

import copy
import math
import os
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from typing import Sequence

import numpy as np
import xarray as xr

from . import dynamics
from .engines import check_tol, get_engine
from .engines.heyoka_engine import COMPACT_MODE_N, system
from .errors import NTrailerError, field_error
from .vehicle import Vehicle

__all__ = ["ensemble", "OBSERVABLES", "BATCH_OBSERVABLES", "EVENT_OBSERVABLES", "ENSEMBLE_ENGINES",
           "observable_variables"]

BATCH_OBSERVABLES = ("final_state", "time_average", "energy_error")
EVENT_OBSERVABLES = ("settle_time", "period", "rotation_number")
OBSERVABLES = BATCH_OBSERVABLES + EVENT_OBSERVABLES
#: Engines an ensemble runs on (the event observables: heyoka only).
ENSEMBLE_ENGINES = ("heyoka", "jax")


def observable_variables(observables: Sequence[str]) -> list[tuple[str, bool]]:
    """``[(variable name, has a trailer dimension), ...]`` that :func:`ensemble` returns for ``observables``."""
    table = {
        "final_state": [("u_final", False), ("omega_final", False), ("alpha_final", True), ("x_final", False),
                        ("y_final", False), ("theta_final", False)],
        "time_average": [("u_mean", False), ("omega_mean", False), ("alpha_mean", True)],
        "energy_error": [("energy_error", False)],
        "settle_time": [("settle_time", False)],
        "period": [("period", False)],
        "rotation_number": [("rotation_number", False)],
    }
    return [v for o in observables for v in table[o]]


@lru_cache(maxsize=None)
def _batch_integrator(n: int, tol: float, batch: int):
    import heyoka as hy

    sys = system(n)
    vs = [v for v, _ in sys]
    quad = hy.make_vars(*[f"q{i}" for i in range(n + 2)])
    quad = list(quad) if isinstance(quad, (list, tuple)) else [quad]
    sys = sys + list(zip(quad, [vs[0], vs[1], *vs[2 : 2 + n]]))
    N = len(sys)
    npars = 6 if n else 3  # with no trailer only M, J0, a enter the field
    return hy.taylor_adaptive_batch(sys, np.zeros((N, batch)), pars=np.ones((npars, batch)), tol=tol,
                                    compact_mode=n > COMPACT_MODE_N)


@lru_cache(maxsize=None)
def event_integrator(n: int, tol: float, kind: str):
    """A scalar heyoka integrator with one terminal event, ``par[6]`` its threshold: ``settle_time``
    (omega^2 + sum alpha_k^2 falls to par[6]^2) or ``period`` (alpha_1 reaches par[6]).
    Cached; copy it (``copy.deepcopy``) before use."""
    import heyoka as hy

    sys = system(n)
    vs = [v for v, _ in sys]
    if kind == "settle_time":
        g = vs[1] ** 2 + sum((a**2 for a in vs[2 : 2 + n]), start=0.0) - hy.par[6] ** 2
        ev = hy.t_event(g, direction=hy.event_direction.negative)
    else:  # period / rotation_number: alpha_1 reaches par[6] = alpha_1(0) +- 2 pi
        ev = hy.t_event(vs[2] - hy.par[6])
    return hy.taylor_adaptive(sys, np.zeros(n + 5), pars=np.zeros(7), tol=tol, t_events=[ev], compact_mode=n > COMPACT_MODE_N)


def _as_inputs(vehicles, states) -> tuple[list[Vehicle], np.ndarray]:
    states = np.atleast_2d(np.asarray(states, dtype=float))
    vs = [vehicles] * len(states) if isinstance(vehicles, Vehicle) else list(vehicles)
    if not vs or len(vs) != len(states):
        raise NTrailerError(f"`vehicles` must be one Vehicle or one per state; got {len(vs)} for {len(states)} states")
    n = vs[0].n
    if any(v.n != n for v in vs):
        raise NTrailerError("`vehicles` must all have the same n in one ensemble")
    if states.shape[1] != n + 5:
        raise field_error("states", states.shape, f"an array of shape (N, n + 5) = (N, {n + 5})")
    if not np.all(np.isfinite(states)):
        raise field_error("states", "non-finite values", "finite numbers")
    return vs, states


def ensemble(vehicles: Vehicle | Sequence[Vehicle], states, t_final: float, *,
             observables: Sequence[str] = ("final_state", "energy_error"), tol: float | None = None,
             settle_eps: float = 1e-3, max_workers: int | None = None, engine: str = "heyoka") -> xr.Dataset:
    """Integrate every (vehicle, state) pair to ``t_final`` and return per-trajectory observables.

    Parameters
    ----------
    vehicles : Vehicle or sequence of Vehicle
        One vehicle for all states, or one per state (all with the same n).
    states : array (N, n + 5)
        Initial states ``(u, omega, alpha, x, y, theta)``.
    observables : sequence of str
        Any of :data:`OBSERVABLES`.
    settle_eps : float
        Radius of the ``settle_time`` neighbourhood (in ``(omega, alpha)``).
    engine : {"heyoka", "jax"}
        Who integrates the batch observables; ``tol`` defaults to that engine's default.

    Returns
    -------
    xarray.Dataset
        Dimension ``trajectory`` (and ``trailer``); variables per observable.

    Examples
    --------
    >>> import numpy as np
    >>> from ntrailer import convoy
    >>> ds = ensemble(convoy(1), np.array([[1.0, 0.2, 0.1, 0, 0, 0]] * 5), 10.0)
    >>> ds.sizes["trajectory"], bool((ds.energy_error < 1e-13).all())
    (5, True)
    """
    vs, Y0 = _as_inputs(vehicles, states)
    unknown = [o for o in observables if o not in OBSERVABLES]
    if unknown:
        raise field_error("observables", unknown, f"a list drawn from {list(OBSERVABLES)}")
    if isinstance(t_final, bool) or not isinstance(t_final, (int, float)) or not t_final > 0 or not math.isfinite(t_final):
        raise field_error("t_final", t_final, "a finite number > 0")
    if engine not in ENSEMBLE_ENGINES:
        raise field_error("engine", engine, f"one of {list(ENSEMBLE_ENGINES)}")
    events = [o for o in observables if o in EVENT_OBSERVABLES]
    if engine != "heyoka" and events:
        raise field_error("engine", engine, f"'heyoka' for the event observables {events}")
    tol = check_tol(get_engine(engine), tol)
    n, N = vs[0].n, len(Y0)
    P = np.stack([v.params for v in vs])
    out = xr.Dataset(coords={"trajectory": np.arange(N), "trailer": np.arange(1, n + 1)})

    if any(o in BATCH_OBSERVABLES for o in observables):
        if engine == "jax":
            from .engines.jax_engine import integrate_batch

            Z = integrate_batch(vs, Y0, np.array([0.0, float(t_final)]), tol, quadratures=True)[0][:, -1]
        else:
            Z = _heyoka_final(n, tol, Y0, P, float(t_final), max_workers)
        Yf, Q = Z[:, : n + 5], Z[:, n + 5 :] / t_final
        if "final_state" in observables:
            out["u_final"] = ("trajectory", Yf[:, 0])
            out["omega_final"] = ("trajectory", Yf[:, 1])
            out["alpha_final"] = (("trajectory", "trailer"), Yf[:, 2 : 2 + n])
            for k, name in ((-3, "x_final"), (-2, "y_final"), (-1, "theta_final")):
                out[name] = ("trajectory", Yf[:, k])
        if "time_average" in observables:
            out["u_mean"] = ("trajectory", Q[:, 0])
            out["omega_mean"] = ("trajectory", Q[:, 1])
            out["alpha_mean"] = (("trajectory", "trailer"), Q[:, 2:])
        if "energy_error" in observables:
            E0 = dynamics.energy(Y0[:, 0], Y0[:, 1], Y0[:, 2 : 2 + n], P.T)
            E1 = dynamics.energy(Yf[:, 0], Yf[:, 1], Yf[:, 2 : 2 + n], P.T)
            out["energy_error"] = ("trajectory", np.abs(E1 - E0) / np.where(E0 != 0, np.abs(E0), 1.0))

    if "settle_time" in observables:
        T, _ = _event_times(n, tol, "settle_time", Y0, P, float(t_final), settle_eps, max_workers)
        out["settle_time"] = ("trajectory", T)
    if "period" in observables or "rotation_number" in observables:
        if n == 0:
            raise NTrailerError("`period` and `rotation_number` need n >= 1 (they watch alpha_1)")
        T, theta = _event_times(n, tol, "period", Y0, P, float(t_final), settle_eps, max_workers)
        if "period" in observables:
            out["period"] = ("trajectory", T)
        if "rotation_number" in observables:
            out["rotation_number"] = ("trajectory", (theta - Y0[:, -1]) / (2 * math.pi))
    out.attrs.update({"n": n, "t_final": float(t_final), "tol": tol, "observables": list(observables)})
    return out


def _heyoka_final(n: int, tol: float, Y0: np.ndarray, P: np.ndarray, t_final: float,
                  max_workers: int | None) -> np.ndarray:
    """Final augmented states (state, then the integrals of u, omega, alpha) by heyoka batches."""
    import heyoka as hy

    N, B = len(Y0), hy.recommended_simd_size()
    ta = _batch_integrator(n, tol, B)
    nb = -(-N // B)
    idx = np.minimum(np.arange(nb * B), N - 1).reshape(nb, B)
    Z0 = np.concatenate([Y0, np.zeros((N, n + 2))], axis=1)
    Z = np.empty((nb * B, Z0.shape[1]))

    def work(t, i):
        t.set_time(np.zeros(B))
        t.state[:] = Z0[idx[i]].T
        t.pars[:] = P[idx[i]].T[: t.pars.shape[0]]
        t.propagate_until(t_final)
        Z[i * B : (i + 1) * B] = np.asarray(t.state).T

    _threaded(ta, nb, work, max_workers)
    return Z[:N]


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


def _event_times(n, tol, kind, Y0, P, t_final, eps, max_workers):
    """Terminal-event times (NaN when not reached) and theta at the event, for every trajectory."""
    ta = event_integrator(n, tol, kind)
    N = len(Y0)
    if kind == "period":
        f0 = np.array([dynamics.vector_field(y, p)[2] for y, p in zip(Y0, P)])
        target = Y0[:, 2] + np.where(f0 >= 0, 2 * math.pi, -2 * math.pi)
    else:
        target = np.full(N, eps)

    T = np.full(N, np.nan)
    theta = np.full(N, np.nan)

    def work(t, i):
        t.time = 0.0
        t.state[:] = Y0[i]
        t.pars[:6] = P[i]
        t.pars[6] = target[i]
        outcome = t.propagate_until(t_final)[0]
        if "time_limit" not in str(outcome) and "err" not in str(outcome):
            T[i] = t.time
            theta[i] = t.state[-1]

    _threaded(ta, N, work, max_workers)
    if kind == "settle_time":  # already inside the neighbourhood at t = 0
        inside = Y0[:, 1] ** 2 + np.sum(Y0[:, 2 : 2 + n] ** 2, axis=1) <= eps**2
        T[inside] = 0.0
    return T, theta
