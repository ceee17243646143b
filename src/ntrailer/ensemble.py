"""Ensembles: many (vehicle, state) pairs of one n at once, returning observables, not trajectories.

The observables are defined here; the integration is an engine's (:mod:`ntrailer.engines`):

* ``final_state``, ``time_average`` and ``energy_error`` need an engine with ``batch`` (heyoka's
  SIMD batches over threads, the default; jax's vmapped solve, the path for an accelerator -- on a
  CPU heyoka's is much the faster): the states at ``t_final`` with the integrals of u, omega, alpha;
* ``settle_time`` (first time ``omega^2 + sum alpha_k^2 <= eps^2``: settled near the stable node),
  ``period`` (first time alpha_1 has advanced by 2 pi: the first return of the shape) and
  ``rotation_number`` (``(theta(period) - theta(0)) / 2 pi``; for n = 1, a = 0 the one-trailer
  rotation number of spec §8) need an engine with ``events`` (heyoka); each is NaN where the event
  does not happen before ``t_final``.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import xarray as xr

from . import mechanics
from .engines import choose, engines_that
from .applied import Inputs
from .errors import NTrailerError, field_error
from .parsing import real
from .state import State
from .vehicle import Vehicle

__all__ = ["ensemble", "OBSERVABLES", "BATCH_OBSERVABLES", "EVENT_OBSERVABLES", "ENSEMBLE_ENGINES",
           "observable_variables"]

BATCH_OBSERVABLES = ("final_state", "time_average", "energy_error")
EVENT_OBSERVABLES = ("settle_time", "period", "rotation_number")
#: Every observable an ensemble computes (those of a batch, then those that need events).
OBSERVABLES = BATCH_OBSERVABLES + EVENT_OBSERVABLES
#: Engines an ensemble runs on (those with ``batch``), and those that also give the event observables.
ENSEMBLE_ENGINES = tuple(engines_that("batch"))
EVENT_ENGINES = tuple(engines_that("events"))


def observable_variables(observables: Sequence[str]) -> list[tuple[str, bool]]:
    """``[(variable name, has a trailer dimension), ...]`` that :func:`ensemble` returns for ``observables``.

    Parameters
    ----------
    observables : sequence of str
        Names in :data:`~ntrailer.ensemble.OBSERVABLES`.

    Returns
    -------
    list of (str, bool)

    Examples
    --------
    >>> observable_variables(["energy_error", "period"])
    [('energy_error', False), ('period', False)]
    """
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


def _as_inputs(vehicles, states, inputs=None) -> tuple[list[Vehicle], np.ndarray]:
    if isinstance(states, State) or (isinstance(states, (list, tuple)) and states and
                                     all(isinstance(s, State) for s in states)):
        states = [states] if isinstance(states, State) else list(states)  # State objects too
        vs_ = [vehicles] * len(states) if isinstance(vehicles, Vehicle) else list(vehicles)
        per = list(inputs) if isinstance(inputs, (list, tuple)) else [inputs] * len(states)
        if len(vs_) == len(states) == len(per) and all(isinstance(v, Vehicle) for v in vs_):
            states = [s.check(v).vector(v, i) for s, v, i in zip(states, vs_, per)]  # a steered one's (s, delta)
        else:
            states = [s.vector() for s in states]
    try:
        states = np.atleast_2d(np.asarray(states, dtype=float))
    except (TypeError, ValueError):
        raise field_error("states", type(states).__name__, "an array (N, n + 5) of numbers or a list of "
                          "ntrailer.State") from None
    if states.ndim != 2:
        raise field_error("states", states.shape, "an array of shape (N, n + 5)")
    if not (isinstance(vehicles, Vehicle) or (isinstance(vehicles, (list, tuple)) and
                                              all(isinstance(v, Vehicle) for v in vehicles))):
        raise field_error("vehicles", type(vehicles).__name__, "a ntrailer.Vehicle or a list of them")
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
             settle_eps: float = 1e-3, max_workers: int | None = None, engine: str = "auto",
             inputs=None) -> xr.Dataset:
    """Integrate every (vehicle, state) pair to ``t_final`` and return per-trajectory observables.

    Parameters
    ----------
    vehicles : Vehicle or sequence of Vehicle
        One vehicle for all states, or one per state (all with the same n).
    states : array (N, n + 5) or list of State
        Initial states ``(u, omega, alpha, x, y, theta)`` (steered tractors, spec §13: ``(s, delta, alpha, x, y,
        theta)``, or :class:`~ntrailer.State` objects with ``s`` or ``u`` and ``steer``); a steered ensemble
        also reports ``front_speed_final`` and ``steer_final``.
    observables : sequence of str
        Any of :data:`~ntrailer.ensemble.OBSERVABLES`.
    settle_eps : float
        Radius of the ``settle_time`` neighbourhood (in ``(omega, alpha)``).
    engine : {"auto", "heyoka", "jax"}
        Who integrates the batch observables; ``auto`` (default): an engine that integrates batches (and
        events, for the event observables) and takes the inputs, heyoka up to 100 trailers; ``tol``
        defaults to that engine's default.
    inputs : Inputs or sequence of Inputs, optional
        Applied forces (:class:`ntrailer.applied.Inputs`), one for all or one per state: constants and
        sines (heyoka). Then ``energy_error`` is the energy balance's,
        ``|E(t_final) - E(0) - work| / max(|E(0)|, |E(t_final)|)`` (spec §11).

    Returns
    -------
    xarray.Dataset
        Dimension ``trajectory`` (one per state) and, for the shape's variables, ``trailer`` (1..n); the
        variables of each observable asked (:func:`observable_variables`):

        - ``final_state``: ``u_final``, ``omega_final``, ``alpha_final(trajectory, trailer)``, ``x_final``,
          ``y_final``, ``theta_final``, the state at ``t_final`` (a steered ensemble: ``front_speed_final``,
          ``steer_final`` too);
        - ``time_average``: ``u_mean``, ``omega_mean``, ``alpha_mean(trajectory, trailer)``, the means over
          ``[0, t_final]``;
        - ``energy_error``: the relative energy error (the energy balance's, with inputs);
        - ``settle_time``, ``period`` (time) and ``rotation_number`` (turns per period): NaN where the event
          does not happen before ``t_final``.

    Raises
    ------
    NTrailerError
        When an observable is unknown, ``t_final`` is not > 0, the engine cannot integrate batches (or
        events, for the event observables), the inputs are neither one nor one per state, or
        ``period``/``rotation_number`` is asked with n = 0.

    Examples
    --------
    >>> import numpy as np
    >>> from ntrailer import convoy
    >>> ds = ensemble(convoy(1), np.array([[1.0, 0.2, 0.1, 0, 0, 0]] * 5), 10.0)
    >>> ds.sizes["trajectory"], bool((ds.energy_error < 1e-13).all())
    (5, True)
    """
    vs, Y0 = _as_inputs(vehicles, states, inputs)
    unknown = [o for o in observables if o not in OBSERVABLES]
    if unknown:
        raise field_error("observables", unknown, f"a list drawn from {list(OBSERVABLES)}")
    if not real("t_final", t_final, "a finite number > 0") > 0:
        raise field_error("t_final", t_final, "a finite number > 0")
    events = [o for o in observables if o in EVENT_OBSERVABLES]
    needs = ("batch", "events") if events else ("batch",)
    eng, tol = choose(engine, vs[0].n, tol, needs=needs)
    if not eng.batch:
        raise field_error("engine", engine, f"one of {list(ENSEMBLE_ENGINES)} (the engines that integrate batches)")
    if events and not eng.events:
        raise field_error("engine", engine, f"one of {list(EVENT_ENGINES)} for the event observables {events}")
    n, N = vs[0].n, len(Y0)
    if inputs is not None:
        per = list(inputs) if isinstance(inputs, (list, tuple)) else [inputs] * N
        if len(per) != N or not all(isinstance(i, Inputs) for i in per):
            raise field_error("inputs", type(inputs).__name__, f"one ntrailer.applied.Inputs or {N} of them")
        inputs = [i.for_vehicle(n) for i in per]
        if all(i.coasting for i in inputs):
            inputs = None
    P = np.stack([mechanics.parameters(v) for v in vs])  # one row per trajectory (spec §11's layout)
    out = xr.Dataset(coords={"trajectory": np.arange(N), "trailer": np.arange(1, n + 1)})
    steered = vs[0].steered
    if any(v.steered != steered for v in vs):
        raise NTrailerError("one ensemble mixes steered tractors (with a wheelbase) and torque-steered ones; run them "
                            "as separate ensembles", field="wheelbase", value="mixed")
    L = np.array([v.wheelbase for v in vs], dtype=float) if steered else None

    def speeds(Y):  # B0's (u, omega) of integrated states: a steered tractor's from (s, delta), spec §13
        return mechanics.steered_speeds(Y[:, 0], Y[:, 1], L) if steered else (Y[:, 0], Y[:, 1])

    if any(o in BATCH_OBSERVABLES for o in observables):
        Z = eng.final_states(vs, Y0, float(t_final), tol, max_workers=max_workers, inputs=inputs)
        Yf, Q = Z[:, : n + 5], Z[:, n + 5 : 2 * n + 7] / t_final
        W = Z[:, 2 * n + 7] if inputs is not None else 0.0
        if "final_state" in observables:
            u_f, w_f = speeds(Yf)
            out["u_final"] = ("trajectory", u_f)
            out["omega_final"] = ("trajectory", w_f)
            if steered:
                out["front_speed_final"] = ("trajectory", Yf[:, 0])
                out["steer_final"] = ("trajectory", Yf[:, 1])
            out["alpha_final"] = (("trajectory", "trailer"), Yf[:, 2 : 2 + n])
            for k, name in ((-3, "x_final"), (-2, "y_final"), (-1, "theta_final")):
                out[name] = ("trajectory", Yf[:, k])
        if "time_average" in observables:
            out["u_mean"] = ("trajectory", Q[:, 0])
            out["omega_mean"] = ("trajectory", Q[:, 1])
            out["alpha_mean"] = (("trajectory", "trailer"), Q[:, 2:])
        if "energy_error" in observables:
            E0, E1 = (mechanics.energy(*speeds(Y), Y[:, 2 : 2 + n], P) for Y in (Y0, Yf))
            scale = np.maximum(np.abs(E0), np.abs(E1)) if inputs is not None else np.abs(E0)
            out["energy_error"] = ("trajectory", np.abs(E1 - E0 - W) / np.where(scale != 0, scale, 1.0))

    if "settle_time" in observables:
        T, _ = eng.event_times(vs, Y0, "settle", np.full(N, settle_eps), float(t_final), tol, max_workers=max_workers,
                               inputs=inputs)
        inside = speeds(Y0)[1] ** 2 + np.sum(Y0[:, 2 : 2 + n] ** 2, axis=1) <= settle_eps**2
        T[inside] = 0.0  # already settled at t = 0
        out["settle_time"] = ("trajectory", T)
    if "period" in observables or "rotation_number" in observables:
        if n == 0:
            raise NTrailerError("`period` and `rotation_number` need n >= 1 (they watch alpha_1)")
        u0, w0 = speeds(Y0)
        ws = mechanics.body_speeds(u0, w0, Y0[:, 2 : 2 + n], P)[1]  # one parameter row per trajectory
        f0 = ws[:, 0] - ws[:, 1]  # alpha_1 turns this way: alphadot_1 = omega_0 - omega_1 (forces act on speeds only)
        target = Y0[:, 2] + np.where(f0 >= 0, 2 * math.pi, -2 * math.pi)
        T, Yev = eng.event_times(vs, Y0, "alpha_1", target, float(t_final), tol, max_workers=max_workers,
                                 inputs=inputs)
        theta = Yev[:, -1]
        if "period" in observables:
            out["period"] = ("trajectory", T)
        if "rotation_number" in observables:
            out["rotation_number"] = ("trajectory", (theta - Y0[:, -1]) / (2 * math.pi))
    out.attrs.update({"n": n, "t_final": float(t_final), "tol": tol, "observables": list(observables)})
    return out
