"""Search, then optimise (spec §15): a path among obstacles by hybrid A*, timed, then the optimal plan from it.

The collocation of :mod:`ntrailer.plan.optimal` is a local method: from a straight line between start and goal it
cannot find its way round an obstacle that stands between them. :func:`plan_scene` runs, when the scene asks for it,

1. **the search** (:func:`ntrailer.plan.search.search`): the kinematic model's path, free of every obstacle at every
   instant, ending near the goal;
2. **its timing** (:func:`path_guess`): each stretch between direction changes driven from rest to rest with a
   trapezoidal speed (half the traction limit's acceleration, 60 % of the speed limit), the traction ``M a`` and
   the steering's rate read off the path: a whole guess of the states and controls;
3. **the inertial plan** (:func:`ntrailer.plan.optimal.optimal_plan`) warm-started from that guess.

``search="auto"`` (the default) plans from §14's straight-line start first; it searches where that plan fails or
breaks a limit or a wall between its nodes, and also, within ``AUTO_EXPANSIONS``, where an obstacle stands between
the start and the goal (:func:`blocked`), keeping whichever feasible plan has the lower objective (a way round a
building can be much shorter than the straight start's detour). ``"on"`` always searches first, ``"off"`` never.
Each stage's time and result are in the plan's ``attrs["stages"]`` (``straight``: the straight-line start's
plan, ``search``, ``inertial`` (or ``kinematic``, the model planned on): the plan from the search's path)."""

from __future__ import annotations

import dataclasses
import json
import math
import time
from typing import Any

import numpy as np

from ..errors import NTrailerError, field_error
from ..vehicle import Vehicle
from .optimal import optimal_plan
from .scenes import check_scene
from .search import goal_pose_of_b0, search

__all__ = ["plan_scene", "path_guess", "blocked", "SEARCH_CHOICES"]

#: ``search=`` values.
SEARCH_CHOICES = ("auto", "on", "off")
#: The failures of the straight start's plan that ``auto`` answers with a search: IPOPT's (``scene``) and a limit or
#: a wall broken between the nodes.
SEARCHABLE = frozenset({"scene", "clearance", "jackknife", "steer", "steer_rate", "speed", "force"})
#: The search's bound in ``auto`` when the straight-line start has already given a feasible plan: expansions (not
#: seconds, so that what ``auto`` returns does not depend on the machine's load; the yard takes about 2,200).
AUTO_EXPANSIONS = 5_000


def blocked(vehicle: Vehicle, sc) -> bool:
    """Whether an obstacle stands between the start and the goal: the straight band, the widest body wide, from B0's
    axle at the start to where it is at the goal (:func:`ntrailer.plan.search.goal_pose_of_b0`), less a disc of B0's
    length and the width about each end, touches one (exact, shapely). Walls beside the start or the goal (a bay's
    sides, a kerb) do not count.

    Parameters
    ----------
    vehicle : Vehicle
    sc : Scene

    Returns
    -------
    bool

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.scenes import Scene
    >>> car = Vehicle(mass=[1.0], inertia=[1.0], wheelbase=1.0)
    >>> wall = [[4.0, -1.0], [5.0, -1.0], [5.0, 1.0], [4.0, 1.0]]
    >>> blocked(car, Scene(start=State(s=0.0, steer=0.0), goal=(10.0, 0.0, 0.0), obstacles=[wall]))
    True
    """
    import shapely

    if not sc.obstacles:
        return False
    z0 = sc.start.vector(vehicle)
    n = vehicle.n
    gx, gy, _ = goal_pose_of_b0(vehicle, sc.goal, sc.target_alpha(n))
    fp = vehicle.footprints
    a, b = (float(z0[n + 2]), float(z0[n + 3])), (gx, gy)
    band = shapely.LineString([a, b]).buffer(0.5 * float(np.max(fp[:, 2])))
    ends = float(fp[0, 0] + fp[0, 1] + np.max(fp[:, 2]))
    band = band.difference(shapely.Point(a).buffer(ends)).difference(shapely.Point(b).buffer(ends))
    return any(band.intersects(shapely.Polygon(p)) for p in sc.obstacles)


def path_guess(vehicle: Vehicle, path, sc, *, samples: int = 60):
    """The search's path driven in time: a Trajectory-like guess for the optimal plan (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    path : SearchPath
    sc : Scene
        Its limits (traction, speed) set the pace.
    samples : int
        Samples per stretch between direction changes.

    Returns
    -------
    xarray.Dataset
        ``time`` and the states and inputs :func:`ntrailer.plan.optimal.optimal_plan` reads from a guess.

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.scenes import Scene
    >>> from ntrailer.plan.limits import Limits
    >>> from ntrailer.plan.search import search
    >>> car = Vehicle(mass=[1.0], inertia=[1.0], wheelbase=1.0)
    >>> sc = Scene(start=State(s=0.0, steer=0.0), goal=(4.0, 0.0, 0.0), limits=Limits(max_force=2.0))
    >>> g = path_guess(car, search(car, sc), sc)     # 4 from rest to rest at a = 1: 2 s up, 2 s down
    >>> round(float(g.time[-1]), 9), round(float(g.x[-1]), 9)
    (4.0, 4.0)
    """
    import xarray as xr

    n, M = vehicle.n, float(np.sum(vehicle.mass))
    Fmax = sc.limits.max_force if sc.limits.max_force is not None else 0.5 * M
    a = 0.5 * Fmax / M
    vcap = 0.6 * float(np.min(sc.limits.speed_limits(n))) if sc.limits.max_speed is not None else math.inf
    Z, sigma, d, kappa = path.states, path.sigma, path.direction, path.kappa
    Z = Z.copy()
    Z[:, 2] = np.unwrap(Z[:, 2])
    cuts = [0] + [i for i in range(1, len(d)) if d[i] != d[i - 1]] + [len(d)]
    # a stretch runs from the sample before its first one (the cusp) to its last
    times, rows, speeds, accels, kap = [], [], [], [], []
    t0 = 0.0
    for i0, i1 in zip(cuts[:-1], cuts[1:]):
        lo = max(i0 - 1, 0)
        s0, s1 = sigma[lo], sigma[i1 - 1]
        L = float(s1 - s0)
        if L <= 0:
            continue
        v = min(vcap, math.sqrt(a * L))  # a triangle where the stretch is too short to reach the cap
        T = L / v + v / a
        t = np.linspace(0.0, T, samples + 1)
        ta = v / a
        s = np.where(t < ta, 0.5 * a * t**2, np.where(t <= T - ta, 0.5 * a * ta**2 + v * (t - ta),
                                                      L - 0.5 * a * (T - t) ** 2))
        vel = np.where(t < ta, a * t, np.where(t <= T - ta, v, a * (T - t)))
        acc = np.where(t < ta, a, np.where(t <= T - ta, 0.0, -a))
        seg = slice(lo, i1)
        rows.append(np.array([np.interp(s0 + s, sigma[seg], col) for col in Z[seg].T]).T)
        idx = np.clip(np.searchsorted(sigma[seg], s0 + s, side="right"), 1, i1 - lo - 1) + lo
        kap.append(kappa[idx])
        sign = float(d[i0])
        speeds.append(sign * vel)
        accels.append(sign * acc)
        keep = slice(None) if not times else slice(1, None)
        times.append(t0 + t)
        t0 += T
        for lst in (rows, kap, speeds, accels, times):
            lst[-1] = lst[-1][keep]
    t = np.concatenate(times)
    S, u, acc, k = np.concatenate(rows), np.concatenate(speeds), np.concatenate(accels), np.concatenate(kap)
    data = {"x": ("time", S[:, 0]), "y": ("time", S[:, 1]), "theta": ("time", S[:, 2]),
            "force": ("time", np.clip(M * acc, -Fmax, Fmax))}
    if n:
        data["alpha"] = (("time", "trailer"), S[:, 3:])
    if vehicle.steered:
        steer = np.arctan(k * vehicle.wheelbase)
        data |= {"steer": ("time", steer), "front_speed": ("time", u / np.cos(steer)),
                 "steer_rate": ("time", np.clip(np.gradient(steer, t), -vehicle.steer_rate_max, vehicle.steer_rate_max))}
    else:
        data |= {"u": ("time", u), "omega": ("time", u * k), "torque": ("time", np.zeros_like(t))}
    return xr.Dataset(data, coords={"time": t})


def plan_scene(vehicle: Vehicle, sc, *, search_mode: str = "auto", search_options: dict | None = None,
               intervals: int | None = None, **optimal: Any):
    """Plan ``sc``: the optimal plan, from the search's path where ``search_mode`` asks for it (see the module
    docstring).

    Parameters
    ----------
    vehicle : Vehicle
    sc : Scene
    search_mode : {"auto", "on", "off"}
        ``"off"``: the straight-line start only; ``"on"``: the search's path first; ``"auto"``: see the module
        docstring.
    search_options : dict, optional
        Keywords for :func:`ntrailer.plan.search.search`.
    intervals : int, optional
        The optimal plan's first measured mesh (default 40, or 16 per stretch of the searched path if more).
    **optimal
        Keywords for :func:`ntrailer.plan.optimal.optimal_plan`.

    Returns
    -------
    xarray.Dataset
        The optimal plan, with ``attrs["stages"]`` (JSON: each stage's name, seconds and result) and, where it ran,
        ``attrs["search"]`` (the path's length, direction changes, expansions).

    Raises
    ------
    NTrailerError
        A bad ``search_mode``; a bad scene (a start in collision, a goal inside an obstacle: before any search); the
        search's or the optimal plan's failure (naming its bound or reason).

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.scenes import Scene
    >>> from ntrailer.plan.limits import Limits
    >>> car = Vehicle(mass=[1.0], inertia=[1.0], wheelbase=1.0)
    >>> sc = Scene(start=State(s=0.0, steer=0.0), goal=(4.0, 0.0, 0.0), limits=Limits(max_force=2.0))
    >>> [s["stage"] for s in json.loads(plan_scene(car, sc, search_mode="on").attrs["stages"])]
    ['search', 'inertial']
    """
    if search_mode not in SEARCH_CHOICES:
        raise field_error("search", search_mode, f"one of {', '.join(SEARCH_CHOICES)}")
    footprints = optimal.get("footprints")
    check_scene(vehicle, sc, vehicle.footprints if footprints is None else np.asarray(footprints, float))
    stages: list[dict] = []
    say = optimal.get("progress") or (lambda line: None)  # one line per stage, as it starts
    kept = None  # the straight-line attempt's plan, where it was kept although infeasible
    if search_mode == "off" or sc.guess is not None:
        say("optimal plan: " + ("from the scene's guess" if sc.guess is not None else "from the straight-line start"))
        return _optimal(vehicle, sc, intervals, optimal, stages)
    straight = None  # auto: the straight-line start's plan, feasible, where an obstacle stands in the way
    options = dict(search_options or {})
    if search_mode == "auto":
        say("optimal plan from the straight-line start")
        t0 = time.perf_counter()
        try:
            ds = _optimal(vehicle, sc, intervals, optimal, stages)
        except NTrailerError as e:
            if e.field not in SEARCHABLE:  # bad input or the time limit: a search would not help
                raise
            stages.append({"stage": "straight", "seconds": time.perf_counter() - t0, "failed": str(e)})
        else:
            stages[-1]["stage"] = "straight"
            if int(ds.attrs["feasible"]):
                if not blocked(vehicle, sc):
                    stages[-1]["stage"] = (optimal.get("model") or sc.model)
                    ds.attrs["stages"] = json.dumps(stages)
                    return ds
                straight = ds  # a way round an obstacle may be much better: search it, briefly, and keep the better
                options.setdefault("max_expansions", AUTO_EXPANSIONS)
            else:
                kept, stages[-1]["failed"] = ds, "infeasible (kept)"
    say("search: hybrid A* over the scene's walls" + (" (a brief one: the straight start's plan stands)"
                                                       if straight is not None else ""))
    try:
        found = search(vehicle, sc, footprints=footprints, **options)
    except NTrailerError as e:
        fallback = straight if straight is not None else kept
        if fallback is None:
            raise
        stages.append({"stage": "search", "failed": str(e)})
        fallback.attrs["stages"] = json.dumps(stages)  # the straight start's plan stands
        return fallback
    stages.append({"stage": "search", "seconds": found.seconds, "length": found.length, "cusps": found.cusps,
                   "expansions": found.expansions, "nodes": found.nodes, "cost": found.cost})
    guess = path_guess(vehicle, found, sc)
    say(f"search: a path of {found.length:.4g} with {found.cusps} direction change(s) in {found.seconds:.2g} s; "
        "optimal plan from it")
    try:
        ds = _optimal(vehicle, dataclasses.replace(sc, guess=guess),
                      max(40, 16 * (found.cusps + 1)) if intervals is None else intervals, optimal, stages)
    except NTrailerError as e:
        fallback = straight if straight is not None else kept
        if fallback is None or e.field == "time_limit":
            raise
        stages.append({"stage": (optimal.get("model") or sc.model), "failed": str(e)})
        fallback.attrs["stages"] = json.dumps(stages)  # the straight start's plan stands
        return fallback
    ds.attrs["search"] = json.dumps(found.summary())
    if straight is not None:
        a, b = (json.loads(x.attrs["optimal"])["objective"] for x in (straight, ds))
        if not (int(ds.attrs["feasible"]) and b < a):
            straight.attrs["stages"] = ds.attrs["stages"]  # the straight start's plan was the better
            return straight
    return ds


def _optimal(vehicle: Vehicle, sc, intervals, optimal: dict, stages: list):
    """The optimal plan of ``sc`` (its stage appended to ``stages`` and written into its attributes)."""
    kw = dict(optimal)
    if intervals is not None:
        kw["intervals"] = intervals
        kw["max_intervals"] = max(kw.get("max_intervals", 160), intervals)
    t0 = time.perf_counter()
    ds = optimal_plan(vehicle, sc, **kw)
    info = json.loads(ds.attrs["optimal"])
    stages.append({"stage": (optimal.get("model") or sc.model), "seconds": time.perf_counter() - t0, "objective": info["objective"],
                   "duration": info["duration"], "iterations": info["iterations"], "feasible": int(ds.attrs["feasible"])})
    ds.attrs["stages"] = json.dumps(stages)
    return ds
