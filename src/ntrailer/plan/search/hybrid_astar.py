"""Hybrid A* over the kinematic model's primitives (spec §15): a path for any convoy among obstacles.

The search's nodes are continuous states ``(x, y, theta_0, alpha_1..alpha_n)`` of the kinematic model; a node
closes the cell of its B0 pose and shape (``resolution`` in space, ``heading_bins`` in B0's heading,
``shape_bin`` in each ``alpha_k``), and a cheaper path into a closed cell replaces nothing. Each expansion tries
every primitive (:mod:`ntrailer.plan.search.primitives`), keeps those free of every obstacle at every instant and
within the jack-knife limit, and costs each by B0's arc length (times ``reverse_cost`` in reverse), a
``switch_cost`` per direction change and ``articulation_weight`` times the integral of ``sum alpha_k^2`` over B0's
arc length.

**Heuristic.** The larger of the grid distance (:class:`ntrailer.plan.search.world.World`), the straight-line
distance to B0's goal axle and ``R |Delta theta_0|`` (B0 turns at most ``1 / R`` per unit of its path), all lower
bounds on B0's remaining path (Reeds-Shepp's length, the exact bound without obstacles, costs rsplan about a
millisecond a call, too slow for every node: it is used for the analytic expansion instead).

**Analytic expansion.** From a node near the goal (and every ``expand_every`` expansions further away), B0's
Reeds-Shepp path to its goal pose (rsplan) is followed with the trailers integrated along it; if it stays free and
ends with the shape within ``shape_tolerance`` of the goal's, the search ends with it. For a car alone the path then
ends on the goal exactly; with trailers, the goal is reached within the tolerances (``goal_tolerance``), and the
optimiser (:mod:`ntrailer.plan.pipeline`) closes the rest.

**Approach.** With trailers, a node whose last axle stands near the line through its goal, nearly along it, on a
side from which the scene's direction may reach the goal (every popped node, and the nearest such child of each
expansion), also tries the last axle's approach down that line (:mod:`ntrailer.plan.search.approach`: B0 steered
by a linear-quadratic feedback, integrated exactly); where it ends at the goal free of every wall, the search ends
with it. It is what lands a reversed trailer in a bay or at a dock, which the cells are too coarse to do.

**Bounds.** ``max_expansions`` and ``time_limit``; the error says which ended a search, or that every reachable cell
was closed (no path at this resolution)."""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass

import numpy as np

from ...errors import NTrailerError, field_error
from ...parsing import integer, moderate
from ...records import Record
from ...vehicle import Vehicle
from .primitives import Expander, body_poses, primitives, turning_radius
from .approach import Approach
from .world import World

__all__ = ["SearchPath", "search", "goal_pose_of_b0", "MAX_EXPANSIONS", "TIME_LIMIT"]

#: The search's default bounds: expansions, and seconds.
MAX_EXPANSIONS, TIME_LIMIT = 100_000, 60.0


@dataclass(frozen=True, eq=False)
class SearchPath(Record):
    """A search's path and what it took.

    Parameters
    ----------
    states : array, shape (S, n + 3)
        The kinematic state ``(x, y, theta_0, alpha...)`` along the path.
    sigma : array, shape (S,)
        B0's arc length travelled to each sample (both directions count).
    direction, kappa : array, shape (S,)
        B0's direction and curvature on the way to each sample (the first sample repeats the second's).
    length : float
        B0's path length.
    cusps : int
        Direction changes.
    cost : float
        The path's cost.
    expansions, nodes : int
        Nodes expanded, nodes created.
    seconds : float
    analytic : bool
        Whether the path ends with an analytic tail (a Reeds-Shepp expansion or the approach down the goal's line).
    radius : float
        The turning radius the search used.
    ending : {"primitive", "reeds-shepp", "approach"}
        How the path ends: a primitive that lands within the goal's tolerances, B0's Reeds-Shepp path, or the last
        axle's approach down the goal's line (:mod:`ntrailer.plan.search.approach`).
    tail_from : int
        The sample where that tail starts (the last sample for ``"primitive"``).

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.scenes import Scene
    >>> p = search(Vehicle(mass=[1.0], inertia=[1.0], wheelbase=1.0), Scene(start=State(s=0.0, steer=0.0),
    ...                                                                    goal=(3.0, 0.0, 0.0)))
    >>> round(p.length, 9), p.cusps
    (3.0, 0)
    """

    states: np.ndarray
    sigma: np.ndarray
    direction: np.ndarray
    kappa: np.ndarray
    length: float
    cusps: int
    cost: float
    expansions: int
    nodes: int
    seconds: float
    analytic: bool
    radius: float
    ending: str = "primitive"
    tail_from: int = -1

    def summary(self) -> dict:
        """The scalars (what a report prints)."""
        return {k: getattr(self, k) for k in ("length", "cusps", "cost", "expansions", "nodes", "seconds", "analytic",
                                              "radius", "ending")}


def goal_pose_of_b0(vehicle: Vehicle, goal, goal_alpha=None) -> tuple[float, float, float]:
    """B0's axle and heading when the last axle is at ``goal = (x, y, heading)`` with the shape ``goal_alpha``
    (default straight): spec §11's geometry read backwards.

    Parameters
    ----------
    vehicle : Vehicle
    goal : (float, float, float)
    goal_alpha : sequence of float, optional

    Returns
    -------
    (float, float, float)

    Examples
    --------
    >>> from ntrailer import convoy
    >>> [round(v, 12) for v in goal_pose_of_b0(convoy(2), (0.0, 0.0, 0.0))]
    [2.0, 0.0, 0.0]
    """
    n = vehicle.n
    alpha = np.zeros(n) if goal_alpha is None else np.asarray(goal_alpha, float)
    theta0 = float(goal[2] + np.sum(alpha))
    ax, ay, _ = body_poses(vehicle, np.concatenate([[0.0, 0.0, theta0], alpha]))
    return float(goal[0] - ax[-1]), float(goal[1] - ay[-1]), theta0


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def search(vehicle: Vehicle, sc, *, footprints=None, resolution: float | None = None, heading_bins: int = 36,
           shape_bin: float = 0.2, curvatures: int = 5, step: float | None = None, lock_share: float = 0.9,
           reverse_cost: float = 1.0, switch_cost: float | None = None, articulation_weight: float = 0.0,
           goal_tolerance: tuple[float, float] = (0.5, 0.1), shape_tolerance: float = 0.1,
           expand_every: int = 10, greed: float = 1.5, max_expansions: int = MAX_EXPANSIONS,
           time_limit: float = TIME_LIMIT, approach: bool = True) -> SearchPath:
    """Search a path for ``sc`` (a :class:`~ntrailer.plan.scenes.Scene`) by hybrid A* (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    sc : Scene
        Its start pose and shape, goal, obstacles, jack-knife margin, steering reserve and direction are used.
    footprints : array (n + 1, 3), optional
        Default: the vehicle's.
    resolution : float, optional
        The cell in space (default: half B0's width).
    heading_bins : int
        Cells in B0's heading.
    shape_bin : float
        The cell in each shape angle (rad).
    curvatures : int
        Arcs per direction.
    step : float, optional
        B0's arc length per primitive (default: 1.5 cell diagonals).
    lock_share : float
        The share of the steering lock the arcs use.
    reverse_cost, switch_cost, articulation_weight : float
        Cost factors (``switch_cost`` defaults to B0's turning radius).
    goal_tolerance : (float, float)
        How near the last axle must end (length, rad) when the path ends by a primitive.
    shape_tolerance : float
        How near the goal's shape a path must end (rad).
    expand_every : int
        Expansions between analytic expansions far from the goal (every one within a turning radius).
    greed : float
        The heuristic's weight (1: A*, whose path is the cheapest at this resolution; more: weighted A*, faster,
        whose path costs at most ``greed`` times the cheapest).
    max_expansions : int
    time_limit : float
        Seconds.
    approach : bool
        With trailers, end by the last axle's approach down the goal's line where a node stands near it
        (:mod:`ntrailer.plan.search.approach`); False: by primitives and Reeds-Shepp tails alone.

    Returns
    -------
    SearchPath

    Raises
    ------
    NTrailerError
        No path: the bound that ended the search (``max_expansions``, ``time_limit``), or every reachable cell
        closed.

    Examples
    --------
    A car alone in an empty scene: the analytic expansion from the start is Reeds and Shepp's shortest path.

    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.scenes import Scene
    >>> car = Vehicle(mass=[1500.0], inertia=[2500.0], wheelbase=2.7)
    >>> p = search(car, Scene(start=State(s=0.0, steer=0.0), goal=(10.0, 0.0, 0.0)))
    >>> round(p.length, 9), p.expansions
    (10.0, 1)
    """
    import rsplan.planner

    began = time.perf_counter()
    integer("max_expansions", max_expansions, 1)
    limit = moderate("time_limit", time_limit)
    if not limit > 0:
        raise field_error("time_limit", time_limit, "> 0 seconds")
    n = vehicle.n
    fp = vehicle.footprints if footprints is None else np.asarray(footprints, float)
    res = float(resolution) if resolution is not None else 0.5 * float(fp[0, 2])
    if not res > 0:
        raise field_error("resolution", resolution, "> 0")
    R = turning_radius(vehicle, lock_share, sc.limits.steer_reserve)
    step = float(step) if step is not None else 1.5 * math.sqrt(2) * res
    switch = R if switch_cost is None else float(switch_cost)
    alpha_max = 0.5 * math.pi - sc.limits.jackknife
    z0 = sc.start.vector(vehicle)
    start = np.concatenate([[z0[n + 2], z0[n + 3], z0[n + 4]], z0[2 : 2 + n]])
    goal_alpha = sc.target_alpha(n)  # (a free shape: the search aims at the straight one)
    gb = goal_pose_of_b0(vehicle, sc.goal, goal_alpha)
    reach = float(np.sum(fp[:, :2]) + np.sum(vehicle.drawbar) + np.sum(np.abs(vehicle.hitch_offset)))
    pts = [start[:2], np.array(gb[:2])] + [np.asarray(p) for p in sc.obstacles]
    allpts = np.vstack(pts)
    lo, hi = allpts.min(axis=0) - reach - 2 * R, allpts.max(axis=0) + reach + 2 * R
    world = World(sc.obstacles, fp, (lo[0], lo[1], hi[0], hi[1]), res)
    c0 = float(min(fp[0, 0], fp[0, 1], fp[0, 2] / 2))
    world.grid_distance(gb[:2], c0)
    prims = primitives(R, step, min(res / 2, step / 2), curvatures=curvatures, direction=sc.direction)
    ex = Expander(vehicle, prims, world, alpha_max, 1.0 / turning_radius(vehicle, 1.0, sc.limits.steer_reserve))
    spacing = prims.sigma[1] - prims.sigma[0]

    def h(Z):
        Z = np.atleast_2d(Z)
        d = np.hypot(Z[:, 0] - gb[0], Z[:, 1] - gb[1])
        turn = R * np.abs(_wrap(Z[:, 2] - gb[2]))
        bounds = [d, turn, world.lower_bound(Z[:, 0], Z[:, 1])]
        if n:  # the last axle's distance to its goal (an on-axle trailer's axle never moves faster than B0's)
            ax, ay, _ = body_poses(vehicle, Z)
            bounds.append(np.hypot(ax[:, -1] - sc.goal[0], ay[:, -1] - sc.goal[1]))
        return np.maximum.reduce(bounds)

    def key(z):
        return (int(math.floor(z[0] / res)), int(math.floor(z[1] / res)),
                int(math.floor((z[2] % (2 * math.pi)) / (2 * math.pi) * heading_bins)) % heading_bins,
                *(int(math.floor(a / shape_bin)) for a in z[3:]))

    def near_goal(Z):
        ax, ay, hd = body_poses(vehicle, Z)
        pos = np.hypot(ax[..., -1] - sc.goal[0], ay[..., -1] - sc.goal[1]) <= goal_tolerance[0]
        head = np.abs(_wrap(hd[..., -1] - sc.goal[2])) <= goal_tolerance[1]
        shape = np.all(np.abs(Z[..., 3:] - goal_alpha) <= shape_tolerance, axis=-1) if n else True
        return pos & head & shape

    # nodes: state, cost, parent, the samples of the primitive that led to it, its direction
    states, costs, parents, runs, dirs, kappas = [start], [0.0], [-1], [None], [0.0], [0.0]
    best = {key(start): 0.0}
    tie = itertools.count()
    heap = [(greed * float(h(start)[0]), next(tie), 0)]
    expansions = 0
    analytic_tail = None

    def rs_tail(z):
        """B0's Reeds-Shepp path to its goal pose from ``z``, with the trailers: samples if free and ending in the
        goal's shape, else None."""
        p = rsplan.planner.path(tuple(float(v) for v in z[:3]), gb, R, 0.0, spacing)
        pieces = []
        for s in p.segments:
            k = {"left": 1.0 / R, "right": -1.0 / R}.get(s.type, 0.0)
            pieces.append((float(s.direction), k, abs(float(s.length))))
        if sc.direction in ("forward", "reverse"):
            want = 1.0 if sc.direction == "forward" else -1.0
            if any(d != want for d, _, L in pieces if L > 0):
                return None
        Z = ex.follow(z, pieces, spacing)
        if n and np.max(np.abs(Z[-1, 3:] - goal_alpha)) > shape_tolerance:  # the cheap test first
            return None
        if not ex.valid(Z[None])[0]:
            return None
        dd, kk, ds = [], [], []
        for d, k, L in pieces:
            if L > 0:
                m = max(2, int(math.ceil(L / spacing)))
                dd += [d] * m
                kk += [k] * m
                ds += [L / m] * m
        return Z[1:], np.array(dd), np.array(kk), np.array(ds), "reeds-shepp"

    down = Approach(vehicle, sc, ex, R, spacing, goal_tolerance[0], near_goal) if n and approach else None

    found = None
    while heap:
        f, _, i = heapq.heappop(heap)
        z = states[i]
        if costs[i] > best.get(key(z), math.inf) + 1e-12:
            continue
        expansions += 1
        if expansions > max_expansions:
            raise NTrailerError(f"no path found within max_expansions = {max_expansions} (the search created "
                                f"{len(states)} nodes in {time.perf_counter() - began:.1f} s); allow more expansions "
                                "or a coarser resolution", field="max_expansions", value=max_expansions)
        if time.perf_counter() - began > limit:
            raise NTrailerError(f"no path found within time_limit = {limit:g} s ({expansions} expansions, "
                                f"{len(states)} nodes); allow more time or a coarser resolution", field="time_limit",
                                value=limit)
        hz = float(h(z)[0])
        every = 1 if hz < R else max(1, int(expand_every * min(1.0, hz / (4 * R + reach))))  # more often nearer
        if expansions == 1 or expansions % every == 0:
            tail = rs_tail(z)
            if tail is None and down is not None:
                tail = down.tail(z)
            if tail is not None:
                found, analytic_tail = i, tail
                break
        Z, ok = ex.expand(z)
        if not ok.any():
            continue
        ends = Z[:, -1]
        hs = h(ends)
        close = near_goal(ends)
        tail_at = None
        if down is not None and not close[ok].any():  # the children on the goal's line: the nearest tries it
            cand = np.flatnonzero(ok & down.stands(ends))
            if len(cand):
                j = int(cand[np.argmin(hs[cand])])
                analytic_tail = down.tail(ends[j])
                if analytic_tail is not None:
                    tail_at, close = j, np.zeros_like(close)
                    close[j] = True
        for j in np.flatnonzero(ok):
            d, k = prims.direction[j], prims.kappa[j]
            c = prims.step * (1.0 if d > 0 else reverse_cost)
            if i and dirs[i] != d:
                c += switch
            if articulation_weight and n:
                c += articulation_weight * float(np.mean(np.sum(Z[j, :, 3:] ** 2, axis=-1))) * prims.step
            g = costs[i] + c
            kj = key(ends[j])
            if g >= best.get(kj, math.inf) and j != tail_at:
                continue
            best[kj] = g
            states.append(ends[j])
            costs.append(g)
            parents.append(i)
            runs.append(Z[j, 1:])
            dirs.append(d)
            kappas.append(k)
            if close[j]:
                found = len(states) - 1
                break
            heapq.heappush(heap, (g + greed * float(hs[j]), next(tie), len(states) - 1))
        if found is not None:
            break
    if found is None:
        raise NTrailerError(f"no path: the search closed every cell it could reach ({expansions} expansions, "
                            f"{len(states)} nodes) without reaching the goal; the obstacles close the way at this "
                            "resolution", field="scene", value=sc.name, allowed="a goal reachable from the start")
    chain = []
    i = found
    while i > 0:
        chain.append(i)
        i = parents[i]
    chain.reverse()
    m = len(prims.sigma) - 1
    pieces_z = [start[None]] + [runs[i] for i in chain]
    d_all = [np.array([dirs[chain[0]] if chain else 0.0])] + [np.full(m, dirs[i]) for i in chain]
    k_all = [np.array([kappas[chain[0]] if chain else 0.0])] + [np.full(m, kappas[i]) for i in chain]
    s_all = [np.zeros(1)] + [np.full(m, prims.step / m) for _ in chain]  # B0's arc length per sample, exactly
    tail_length, tail_from = 0.0, sum(len(z) for z in pieces_z) - 1
    if analytic_tail is not None:
        pieces_z.append(analytic_tail[0])
        d_all.append(analytic_tail[1])
        k_all.append(analytic_tail[2])
        s_all.append(analytic_tail[3])
        tail_length = float(np.sum(analytic_tail[3]))
    Zp, dp, kp = np.concatenate(pieces_z), np.concatenate(d_all), np.concatenate(k_all)
    if len(dp) > 1 and not chain:
        dp[0], kp[0] = dp[1], kp[1]
    sigma = np.cumsum(np.concatenate(s_all))
    cusps = int(np.sum(dp[1:] * dp[:-1] < 0))
    cost = costs[found] + tail_length
    return SearchPath(states=Zp, sigma=sigma, direction=dp, kappa=kp, length=float(sigma[-1]), cusps=cusps, cost=cost,
                      expansions=expansions, nodes=len(states), seconds=time.perf_counter() - began,
                      analytic=analytic_tail is not None, radius=R,
                      ending=analytic_tail[4] if analytic_tail is not None else "primitive", tail_from=tail_from)
