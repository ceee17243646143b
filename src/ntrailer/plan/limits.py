"""Plans a vehicle can drive: every plan checked against limits, by default (spec §13's feasibility).

A plan that some truck cannot follow (a jack-knife, the steering beyond its lock or faster than its
rate limit, more traction or speed than asked for) is refused, naming the binding limit, when, where
and which body; ``allow_infeasible`` keeps it, marked. Each limit's worst value and margin travel with
the plan (``attrs["feasibility"]``) and in ``ntrailer plan --json``.

The defaults: ``|alpha_k| <= pi/2 - JACKKNIFE_MARGIN`` (0.2 rad: 78.5 degrees between two bodies), a
steered tractor's own ``steer_max`` and ``steer_rate_max``; no traction or speed limit unless given.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bodies import footprint_corners
from ..errors import NTrailerError, field_error
from ..parsing import moderate
from ..records import Record
from ..units import unit
from ..vehicle import MAX_N

__all__ = ["Limits", "Feasibility", "JACKKNIFE_MARGIN", "check_limits", "refuse", "UNITS", "clearances",
           "CLEARANCE_REFINE"]

#: Radians from pi/2 that every ``|alpha_k|`` keeps by default: the jack-knife limit.
JACKKNIFE_MARGIN = 0.2

#: The quantity of each limit (a key of :data:`ntrailer.units.QUANTITIES`: its unit follows the vehicle's system).
UNITS = {"jackknife": "angle", "steer": "angle", "steer_rate": "angular_rate", "force": "force",
         "speed": "speed", "clearance": "length", "grip": "dimensionless"}
#: Between two saved samples of a plan, footprints are checked at this many instants (poses interpolated linearly):
#: walls are kept at every instant, not only at the samples.
CLEARANCE_REFINE = 4


@dataclass(frozen=True)
class Limits:
    """What a plan must respect.

    Parameters
    ----------
    jackknife : float
        Every ``|alpha_k| <= pi/2 - jackknife`` (rad, in [0, pi/2)). Default ``JACKKNIFE_MARGIN``.
    max_force : float, optional
        ``|F| <=`` this (the traction; default: no limit).
    max_speed : float or sequence of float, optional
        Every axle's ``|u_i| <=`` this (default: no limit); one number, or one per body (``n + 1``: a tractor's
        limit need not be its trailers').
    steer_reserve : float
        The fraction of a steered tractor's lock and rate limit an optimal plan leaves unused, for the feedback
        that follows it (in [0, 1); default 0). Path following while reversing needs some: the reversing
        literature plans within about 80 % of the lock.
    clearance : float
        The least distance an optimal plan keeps every footprint from every obstacle (length; default 0).
    friction : float, optional
        The tyre-road friction coefficient ``mu`` within which every axle's side force stays: ``|F_i| <= mu`` times
        the axle's static load (:func:`ntrailer.analysis.grip.axle_loads`; a steered tractor's front axle too), at
        the optimal plan's nodes and, by the fine check, between them (default: no bound; 0.8 is dry asphalt).

    A steered tractor's steering lock and rate limit are the vehicle's own (``steer_max``,
    ``steer_rate_max``).

    Raises
    ------
    NTrailerError
        A value out of range, naming it.

    Examples
    --------
    >>> Limits().jackknife, Limits(max_force=5.0).max_force
    (0.2, 5.0)
    """

    jackknife: float = JACKKNIFE_MARGIN
    max_force: float | None = None
    max_speed: Any = None
    steer_reserve: float = 0.0
    clearance: float = 0.0
    friction: float | None = None

    def __post_init__(self) -> None:
        if self.friction is not None:
            mu = moderate("friction", self.friction)
            if not mu > 0:
                raise field_error("friction", mu, "> 0 (the tyre-road friction coefficient; 0.8 is dry asphalt)")
            object.__setattr__(self, "friction", mu)
        r = moderate("steer_reserve", self.steer_reserve, lower=False)
        if not 0 <= r < 1:
            raise field_error("steer_reserve", r, "in [0, 1) (the fraction of the lock and rate a plan leaves unused)")
        object.__setattr__(self, "steer_reserve", r)
        j = moderate("margin", self.jackknife, lower=False)
        if not 0 <= j < 0.5 * math.pi:
            raise field_error("margin", j, "in [0, pi/2) (radians from pi/2: the jack-knife limit)")
        object.__setattr__(self, "jackknife", j)
        c = moderate("clearance", self.clearance, lower=False)
        if not c >= 0:
            raise field_error("clearance", c, ">= 0 (the least distance kept from every obstacle)")
        object.__setattr__(self, "clearance", c)
        if isinstance(self.max_speed, (list, tuple)):  # one limit per body
            if not 1 <= len(self.max_speed) <= MAX_N + 1:
                raise field_error("max_speed", f"{len(self.max_speed)} values", "one number, or one per body")
            speeds = tuple(moderate(f"max_speed[{k}]", v) for k, v in enumerate(self.max_speed))
            for k, v in enumerate(speeds):
                if not v > 0:
                    raise field_error(f"max_speed[{k}]", v, "> 0")
            object.__setattr__(self, "max_speed", speeds)
        for name in ("max_force",) + (() if isinstance(self.max_speed, tuple) else ("max_speed",)):
            value = getattr(self, name)
            if value is not None:
                value = moderate(name, value)
                if not value > 0:
                    raise field_error(name, value, "> 0")
                object.__setattr__(self, name, value)

    def speed_limits(self, n: int) -> np.ndarray | None:
        """Every axle's speed limit, ``(n + 1,)`` (None: no limit).

        Parameters
        ----------
        n : int
            Trailers.

        Returns
        -------
        numpy.ndarray or None

        Raises
        ------
        NTrailerError
            Per-body limits that are not ``n + 1``.

        Examples
        --------
        >>> Limits(max_speed=[3.0, 2.0]).speed_limits(1).tolist(), Limits(max_speed=2.0).speed_limits(2).tolist()
        ([3.0, 2.0], [2.0, 2.0, 2.0])
        """
        if self.max_speed is None:
            return None
        if isinstance(self.max_speed, tuple):
            if len(self.max_speed) != n + 1:
                raise field_error("max_speed", list(self.max_speed), f"one number, or one per body: n + 1 = {n + 1}")
            return np.array(self.max_speed, dtype=float)
        return np.full(n + 1, float(self.max_speed))


@dataclass(frozen=True, eq=False)
class Feasibility(Record):
    """Each limit's worst value along a plan, and whether all hold.

    Parameters
    ----------
    feasible : bool
    limits : dict
        Per limit (``jackknife``, ``steer``, ``steer_rate``, ``force``, ``speed``, ``grip``): ``worst`` (the largest
        magnitude), ``limit``, ``margin`` (limit - worst; < 0 where broken), ``time``, ``x``, ``y`` and
        ``body`` where the worst is reached, and ``units``.
    binding : str or None
        The limit with the smallest margin.

    Examples
    --------
    >>> f = Feasibility(True, {"jackknife": {"margin": 0.5}}, "jackknife")
    >>> f.to_dict()["binding"]
    'jackknife'
    """

    feasible: bool
    limits: dict
    binding: str | None

    def message(self) -> str:
        """The binding limit in words: which, how far beyond, when, where and which body."""
        b = self.limits[self.binding]
        what = {"jackknife": f"|alpha_{b['body']}| = {b['worst']:.4g} rad beyond the jack-knife limit pi/2 - margin = "
                             f"{b['limit']:.4g}",
                "steer": f"the steering angle |delta| = {b['worst']:.4g} rad beyond the lock steer_max = {b['limit']:.4g}",
                "steer_rate": f"the steering rate |deltadot| = {b['worst']:.4g} rad/time beyond steer_rate_max = "
                              f"{b['limit']:.4g}",
                "force": f"the traction |F| = {b['worst']:.4g} beyond max_force = {b['limit']:.4g}",
                "speed": f"axle {b['body']}'s speed |u| = {b['worst']:.4g} beyond max_speed = {b['limit']:.4g}",
                "grip": f"axle {b['body']}'s side force at {b['worst']:.4g} times mu = {b.get('mu', 0):g} times its load "
                        f"(it skids beyond 1)",
                "clearance": (f"B{b['body']}'s footprint overlaps obstacle {b.get('obstacle')} by {-b['worst']:.4g}"
                              if b["worst"] < 0 else f"B{b['body']}'s footprint comes {b['worst']:.4g} from obstacle "
                              f"{b.get('obstacle')}, within the clearance {b['limit']:.4g}"),
                }[self.binding]
        return (f"the plan is infeasible: {what} at t = {b['time']:.6g}, B{b['body']} near ({b['x']:.4g}, "
                f"{b['y']:.4g})")

    def to_json(self) -> str:
        return json.dumps(self.to_dict())


def check_limits(vehicle, out: dict[str, np.ndarray], limits: Limits | None = None) -> Feasibility:
    """Every limit's worst value along a sampled plan (:meth:`ntrailer.plan.Motion.at`'s arrays).

    Parameters
    ----------
    vehicle : Vehicle
    out : dict
        ``time``, ``alpha`` (T, n), ``points`` (T, n + 1, 2), ``force``, and for a steered tractor ``steer``
        and ``steer_rate``; ``axle_speed`` (T, n + 1) for a speed limit; ``utilisation`` (T, axles: every axle's
        side force over ``friction`` times its load, :func:`ntrailer.analysis.grip.grip`) for the grip;
        ``obstacles``, ``footprints`` and ``headings`` (T, n + 1) for the walls (:func:`clearances`, at least ``clearance`` from each, default 0;
        ``fine``: a dict of ``time``, ``points`` and ``headings`` of a finer run to check them on instead).
    limits : Limits, optional
        Default :class:`Limits` ().

    Returns
    -------
    Feasibility

    Examples
    --------
    >>> from ntrailer import convoy
    >>> out = {"time": np.array([0.0, 1.0]), "alpha": np.array([[0.1], [1.5]]), "force": np.zeros(2),
    ...        "points": np.zeros((2, 2, 2))}
    >>> f = check_limits(convoy(1), out)
    >>> f.feasible, f.binding, round(f.limits["jackknife"]["margin"], 4)
    (False, 'jackknife', -0.1292)
    """
    limits = limits or Limits()
    t, P = out["time"], out["points"]
    rows: dict[str, dict] = {}

    def add(name, values, limit, body_of=None):  # limit: one number, or one per column (body)
        values = np.abs(np.asarray(values, dtype=float))
        if values.ndim == 1:
            values = values[:, None]
        lim = np.broadcast_to(np.asarray(limit, dtype=float), values.shape[1:])
        j, k = np.unravel_index(int(np.argmax(values / lim)), values.shape)
        body = int(body_of(k) if body_of else 0)
        rows[name] = {"worst": float(values[j, k]), "limit": float(lim[k]), "margin": float(lim[k] - values[j, k]),
                      "time": float(t[j]), "x": float(P[j, body, 0]), "y": float(P[j, body, 1]), "body": body,
                      "units": unit(UNITS[name], vehicle.units)}

    if vehicle.n:
        add("jackknife", out["alpha"], 0.5 * math.pi - limits.jackknife, lambda k: k + 1)
    if vehicle.steered:
        add("steer", out["steer"], vehicle.steer_max)
        add("steer_rate", out["steer_rate"], vehicle.steer_rate_max)
    if limits.max_force is not None and out.get("force") is not None:  # (a kinematic plan has no traction)
        add("force", out["force"], limits.max_force)
    if limits.max_speed is not None:
        add("speed", out["axle_speed"], limits.speed_limits(vehicle.n), lambda k: k)
    if limits.friction is not None and out.get("utilisation") is not None:  # each axle's side force over mu load
        add("grip", out["utilisation"], 1.0, lambda k: k if k <= vehicle.n else 0)  # (the front axle: B0's)
        rows["grip"]["mu"] = limits.friction
    if out.get("obstacles") is not None and len(out["obstacles"]):
        fine = out.get("fine", out)  # a finer run's time, points and headings, where the caller has one
        c = clearances(out["footprints"], fine["time"], fine["points"], fine["headings"], out["obstacles"])
        keep = float(out.get("clearance", limits.clearance))
        rows["clearance"] = {"worst": c["clearance"], "limit": keep, "margin": c["clearance"] - keep, "time": c["time"],
                             "x": c["x"], "y": c["y"], "body": c["body"], "obstacle": c["obstacle"],
                             "units": unit(UNITS["clearance"], vehicle.units)}
    if not rows:
        return Feasibility(True, {}, None)
    binding = min(rows, key=lambda k: rows[k]["margin"] / max(abs(rows[k]["limit"]), 1e-300))
    return Feasibility(all(r["margin"] >= 0 for r in rows.values()), rows, binding)


def _depth(a: np.ndarray, b: np.ndarray) -> float:
    """How deep two convex polygons (corner arrays) overlap: the least overlap of their projections over the
    edge normals of both (the separating-axis theorem; 0 where they only touch)."""
    best = math.inf
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for nx, ny in np.column_stack([-edges[:, 1], edges[:, 0]]):
            norm = math.hypot(nx, ny)
            if norm == 0:
                continue
            pa, pb = (a @ (nx, ny)) / norm, (b @ (nx, ny)) / norm
            best = min(best, min(pa.max() - pb.min(), pb.max() - pa.min()))
    return max(best, 0.0)


def clearances(footprints, t: np.ndarray, points: np.ndarray, headings: np.ndarray, obstacles,
               refine: int = CLEARANCE_REFINE) -> dict | None:
    """The least signed distance between any body's footprint rectangle and any obstacle along a plan: the exact
    distance where they are apart, minus the overlap's depth where they touch (shapely's STRtree for the nearest
    obstacle, the separating-axis theorem for the depth), at every sample and ``refine`` instants per interval.

    Parameters
    ----------
    footprints : array, shape (n + 1, 3)
        Each body's ``(front, rear, width)`` about its axle midpoint (spec §14).
    t : array, shape (T,)
    points : array, shape (T, n + 1, 2)
        The axle midpoints.
    headings : array, shape (T, n + 1)
    obstacles : sequence of (m, 2) arrays
        Convex polygons.
    refine : int
        Instants per interval between samples (poses interpolated linearly, headings unwrapped).

    Returns
    -------
    dict or None
        ``clearance`` (length; < 0: an overlap this deep), ``time``, ``x``, ``y`` (the body's axle there),
        ``body`` and ``obstacle`` (indices); None without obstacles.

    Examples
    --------
    >>> box = np.array([[2.0, -1.0], [3.0, -1.0], [3.0, 1.0], [2.0, 1.0]])
    >>> P = np.array([[[0.0, 0.0]], [[1.0, 0.0]]])          # one body moving 1 along x, facing +x
    >>> c = clearances(np.array([[0.5, 0.5, 1.0]]), np.array([0.0, 1.0]), P, np.zeros((2, 1)), [box])
    >>> round(c["clearance"], 12), c["time"]                  # its front at x = 1.5, the box from x = 2
    (0.5, 1.0)
    """
    if not len(obstacles):
        return None
    import shapely

    fp = np.asarray(footprints, dtype=float)
    t, points, headings = (np.asarray(a, dtype=float) for a in (t, points, headings))
    k = max(int(refine), 1)
    tt = np.concatenate([np.linspace(t[i], t[i + 1], k, endpoint=False) for i in range(len(t) - 1)] + [t[-1:]])
    h = np.unwrap(headings, axis=0)
    H = np.stack([np.interp(tt, t, h[:, b]) for b in range(h.shape[1])], axis=1)
    X = np.stack([np.interp(tt, t, points[:, b, 0]) for b in range(h.shape[1])], axis=1)
    Y = np.stack([np.interp(tt, t, points[:, b, 1]) for b in range(h.shape[1])], axis=1)
    flat = footprint_corners(fp, X, Y, H).reshape(-1, 4, 2)
    rects = shapely.polygons(flat)
    polys = [np.asarray(o, dtype=float) for o in obstacles]
    tree = shapely.STRtree([shapely.Polygon(o) for o in polys])
    (which, nearest), dist = tree.query_nearest(rects, return_distance=True, all_matches=False)
    least = np.full(len(flat), np.inf)
    obstacle = np.zeros(len(flat), dtype=int)
    least[which], obstacle[which] = dist, nearest
    hit_rect, hit_obstacle = tree.query(rects, predicate="intersects")
    for i, j in zip(hit_rect, hit_obstacle):  # overlaps: their depth, negative
        d = -_depth(flat[i], polys[j])
        if d < least[i]:
            least[i], obstacle[i] = d, j
    at = int(np.argmin(least))
    sample, body = divmod(at, fp.shape[0])
    return {"clearance": float(least[at]), "time": float(tt[sample]), "x": float(X[sample, body]),
            "y": float(Y[sample, body]), "body": int(body), "obstacle": int(obstacle[at])}


#: What a flat plan's user can change when one is refused (``refuse``'s default advice).
FLAT_ADVICE = "relax the maneuver (a larger radius, a longer run, a lower speed)"


def refuse(feasibility: Feasibility, advice: str = FLAT_ADVICE) -> None:
    """Raise the binding limit of an infeasible plan as an :class:`~ntrailer.errors.NTrailerError`.

    Parameters
    ----------
    feasibility : Feasibility
    advice : str
        What the planner that made the plan reads and the user may change (default: a flat plan's).

    Raises
    ------
    NTrailerError
        When the plan is infeasible: the binding limit, when, where and which body.

    Examples
    --------
    >>> refuse(Feasibility(True, {}, None))
    """
    if feasibility.feasible:
        return
    b = feasibility.limits[feasibility.binding]
    raise NTrailerError(feasibility.message() + f"; {advice} or pass allow_infeasible (--allow-infeasible) to keep it, "
                        "marked", field=feasibility.binding,
                        value=b["worst"], allowed=f"<= {b['limit']:.6g}")
