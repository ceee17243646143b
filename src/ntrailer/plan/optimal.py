"""Optimal-control planning for any convoy (spec §14): direct collocation on the exact field, CasADi and IPOPT.

Flat outputs (:mod:`ntrailer.plan.planner`) need every hitch on the axle in front. This module plans any
convoy -- off-axle hitches, a steered tractor (spec §13), obstacles, direction changes -- as one nonlinear
program:

* **the field** is :func:`ntrailer.mechanics.field_expressions` built from CasADi symbols: the same one
  definition that builds heyoka's and SymPy's (DESIGN rule 8), no new copy of the equations;
* **states** ``z = (u, omega, alpha, x, y, theta)`` or, for a steered tractor, ``(s, delta, alpha, x, y,
  theta)``; **controls** ``(F, tau)`` or ``(F, deltadot)``, continuous and linear on each interval (what the
  replay hands the vehicle: never beyond a bound the nodes keep);
* **transcription**: Hermite-Simpson collocation (separated form, fourth order) on ``N`` intervals of a
  free (or fixed) final time ``T``;
* **constraints**: the start state, the goal (the last axle's pose and the shape, at rest), ``|F| <=
  max_force``, ``|tau| <= max_torque`` or the steering lock and rate, ``|u| <= max_speed``, ``|alpha_k| <=
  pi/2 - margin`` (:mod:`ntrailer.plan.limits`), the direction of motion when fixed, and every body's
  footprint outside every obstacle: each footprint covered by discs, each disc kept off each convex
  polygon by a separating line ``n . p - c >= r``, ``n . v - c <= 0`` at the polygon's vertices,
  ``|n| <= 1`` (the line's normal and offset are decision variables at every node);
* **objective**: ``time_weight T + effort_weight * integral of (F / F_ref)^2 + (w_2 / w_ref)^2 dt`` plus
  ``smoothness`` times the same integral of the controls' rates;
* **continuation**: the first solve is on a coarse mesh (``COARSEST`` or more intervals), each mesh
  warm-starts the next -- its states, controls and separating lines interpolated in time, and its multipliers
  too (each constraint block's, those of path constraints scaled by the ratio of the intervals), with IPOPT's
  barrier started low (``WARM_MU``) and its warm-start pushes small (``WARM_PUSH``) -- and on a warm mesh only the
  (disc, obstacle) pairs near each other in the guess get separating lines (``NEAR``; the solution is
  checked against every pair at every node, and a pair that came close is added and the mesh solved again);
* **accuracy**: each interval is integrated by the engine :func:`ntrailer.simulate` chooses (its integration only,
  without a dataset per interval) from its node's state with its controls (as schedules, so heyoka integrates them
  exactly); the last axle's distance from the next node is
  the interval's local error, their sum the mesh's error, and the mesh is doubled (warm-started) until that
  is below ``accuracy`` times the path length or ``max_intervals`` is reached (``attrs["optimal"]``'s
  ``refinement`` lists each mesh). A mesh whose integrated plan breaks a limit or touches a wall between its
  nodes (the check below) is solved again (at most ``SAFETY_ROUNDS`` times; its round is marked ``"safety"`` with
  what it broke): on a doubled mesh while ``max_intervals`` allows, with the broken bound held inside the limit by
  twice the excess, or the discs kept off the touched obstacle by twice the depth; a plan is refused for a
  between-node violation only where those rounds could not remove it. The plan's Trajectory is those integrated
  intervals joined. The controls integrated from the start without feedback are reported too (``open_loop_deviation``): forward motion
  stays on the plan, reversing is unstable and drifts;
* **safety**: every body's exact rectangle is checked against every obstacle on the integrated plan and between
  its samples (:func:`ntrailer.plan.limits.clearances`), with the limits; a plan that breaks one is refused unless
  ``allow_infeasible``.

A :class:`~ntrailer.plan.scenes.Scene` holds the start, the goal, the obstacles and the limits;
:func:`~ntrailer.plan.scenes.scene` builds the built-in ones sized from the vehicle (:mod:`ntrailer.plan.scenes`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import mechanics
from ..analysis.grip import axle_loads, grip
from ..applied import Inputs, Schedule, drag_force_arrays
from ..bodies import chain, footprint_polygons, speed_chain  # noqa: F401  (footprint_polygons: its old home)
from ..engines import choose
from ..errors import NTrailerError, field_error
from ..lateral import newton_euler
from ..model import model as form_of
from ..parsing import integer, moderate
from ..records import Record
from ..schema import trajectory
from ..simulation import simulate
from ..state import State
from ..vehicle import Vehicle
from . import kinematic_plan
from .collocation import hermite_simpson
from .limits import check_limits, refuse
# the scenes moved to ntrailer.plan.scenes: importable from here as before
from .scenes import SCENE_KEYS, SCENES, Scene, check_scene, load_scene, nearest_goal_heading, scene  # noqa: F401

__all__ = ["OptimalPlan", "optimal_plan", "default_footprints", "replay_controls", "state_of", "TIME_LIMIT",
           "SAFETY_ROUNDS"]


#: The models a plan may be made on (:func:`optimal_plan`'s ``model``).
MODELS = ("inertial", "kinematic")

#: The most safety rounds of a plan: each refines the mesh (while ``max_intervals`` allows) and keeps the limit or
#: the wall that its plan broke between nodes a little further off.
SAFETY_ROUNDS = 4

#: What an optimal plan's user can change when one is refused between its nodes (and, from the straight-line start,
#: the search first).
OPTIMAL_ADVICE = "give the obstacles more room, relax the scene's [limits], or plan on a finer mesh (max_intervals)"
SEARCH_ADVICE = "start from a path searched among the obstacles (search on, --search on), "

#: The fraction of a state limit (the steering lock, the jack-knife limit) the collocation keeps free: its bounds
#: hold at the collocation points, and this keeps the motion between them within the limit.
STATE_SLACK = 5e-3
#: ... and of a control limit (IPOPT meets bounds to its own tolerance; the plan must meet them exactly).
CONTROL_SLACK = 1e-6
#: Coarse meshes solved first, each warm-starting the next (halving down to this many intervals at the least):
#: a cold solve is cheapest on a coarse mesh, and the fine one then needs few iterations.
COARSEST = 8
#: IPOPT's first barrier parameter on a warm-started mesh (its default, 0.1, would push the guess off its
#: active constraints and undo most of the warm start).
WARM_MU = 1e-5
#: How far IPOPT may move a warm start's point and multipliers into its bounds (its defaults, 1e-3, would push a
#: converged solution's active constraints apart and undo the warm start).
WARM_PUSH = 1e-9
#: On a warm-started mesh a (disc, obstacle) pair gets its separating line only at the nodes where the guess
#: keeps the disc within this share of the convoy's length of the obstacle; the solution is then checked at
#: every node and pair, and a pair that came closer than a quarter of it is added and the mesh solved again
#: (so the plan is the same as with every pair constrained everywhere, at a fraction of the variables).
NEAR = 0.15


def default_footprints(vehicle: Vehicle) -> np.ndarray:
    """Each body's rectangle ``(front, rear, width)`` around its axle midpoint: :attr:`ntrailer.Vehicle.footprints`
    (the vehicle's ``footprint`` where given, as the presets do, else from the drawings' geometry).

    Parameters
    ----------
    vehicle : Vehicle

    Returns
    -------
    numpy.ndarray, shape (n + 1, 3)

    Examples
    --------
    >>> from ntrailer import convoy
    >>> default_footprints(convoy(1)).round(3).tolist()
    [[0.85, 0.25, 0.44], [0.3, 0.25, 0.44]]
    """
    return vehicle.footprints


MAX_DISCS = 32  # the most discs that cover one body's footprint (its length over its width, rounded up)


def _discs(footprints: np.ndarray) -> list[tuple[int, float, float]]:
    """``(body, offset along its axis, radius)``: discs whose union covers each footprint rectangle (so a plan keeps
    a little more room than the rectangle needs: up to about half a width at a body's ends)."""
    out = []
    for k, (f, r, w) in enumerate(footprints):
        length = f + r
        m = max(1, int(math.ceil(length / w)))
        radius = math.hypot(length / (2 * m), w / 2)
        out += [(k, -r + (j + 0.5) * length / m, radius) for j in range(m)]
    return out


#: Seconds a whole optimal plan may solve for by default (``optimal_plan(time_limit=...)``, ``--time-limit``).
TIME_LIMIT = 600.0


@dataclass(frozen=True, eq=False)
class OptimalPlan(Record):
    """What :func:`optimal_plan` found, beside its Trajectory (``attrs["optimal"]`` holds the same).

    Parameters
    ----------
    status : str
        IPOPT's return status.
    iterations : int
    solve_s : float
        Seconds in IPOPT (all meshes).
    intervals : int
        The final mesh.
    duration : float
    objective : float
    accuracy : float
        The collocation's error on the final mesh: the sum over its intervals of how far the last axle, integrated
        over the interval from the node's state with the interval's controls, ends from the next node (length
        units).
    refinement : list of dict
        Each mesh: intervals, iterations, seconds, solves, stage (``"continuation"`` for the coarse meshes that
        only start the next, ``"refinement"`` for those whose accuracy is measured) and accuracy.
    open_loop_deviation : float
        The controls integrated from the start without feedback: the last axle's largest distance from the plan
        (small forward; reversing is unstable and drifts).

    Examples
    --------
    >>> OptimalPlan("Solve_Succeeded", 10, 0.1, 20, 5.0, 5.1, 1e-4, []).intervals
    20
    """

    status: str
    iterations: int
    solve_s: float
    intervals: int
    duration: float
    objective: float
    accuracy: float
    refinement: list
    open_loop_deviation: float | None = None


class _Transcription:
    """The nonlinear program of one scene on one mesh (see the module docstring)."""

    def __init__(self, vehicle: Vehicle, sc: Scene, N: int, footprints: np.ndarray, drag=None, axle_force=None,
                 pad=None, tight=None, form=None, tick=None):
        import casadi as ca

        self.tick = tick  # called at every IPOPT iteration with a short text (a terminal's spinner), if given
        #: the safety rounds' tightening: room added to every disc's radius per obstacle, and each state limit's
        #: factor (``jackknife``, ``steer``, ``speed``), where the plan broke one between its nodes
        self.pad = np.zeros(len(sc.obstacles)) if pad is None else np.asarray(pad, float)
        self.tight = {"jackknife": 1.0, "steer": 1.0, "speed": 1.0, "grip": 1.0, **(tight or {})}

        self.ca, self.v, self.sc, self.N = ca, vehicle, sc, N
        n = vehicle.n
        self.nz = nz = n + 5
        z, w = ca.SX.sym("z", nz), ca.SX.sym("w", 2)
        self.model = form = form_of(vehicle) if form is None else form  # the form's field (spec §11, §13, §15)
        rhs = form.planning_field(z, w, ca, drag=None if drag is None else [float(c) for c in drag],
                                  axle_force=None if axle_force is None else [float(f) for f in axle_force])
        self.f = ca.Function("f", [z, w], [ca.vertcat(*[r if not isinstance(r, (int, float)) else ca.SX(r)
                                                        for r in rhs])])
        # every body's axle midpoint and heading from B0's pose and the shape, and every axle's speed (spec §11)
        u0, w0 = form.b0_speeds(z[0], z[1], ca)
        shape, bars, hitches = [z[2 + i] for i in range(n)], list(vehicle.drawbar), list(vehicle.hitch_offset)
        X, Y, H = chain(z[n + 2], z[n + 3], z[n + 4], shape, bars, hitches, ca)
        Us, _ = speed_chain(u0, w0, shape, bars, hitches, ca)
        self.poses = ca.Function("poses", [z], [ca.vertcat(*X), ca.vertcat(*Y), ca.vertcat(*H), u0, w0])
        self.speeds = ca.Function("speeds", [z], [ca.vertcat(*Us)])
        self.footprints, self.discs = footprints, _discs(footprints)
        self.grip = None if sc.limits.friction is None else self.grip_function(z, w, rhs, drag, axle_force)

    def grip_function(self, z, w, rhs, drag, axle_force):
        """Every loaded axle's side force over ``friction`` times its static load, ``(z, w) ->`` a column: the
        Newton-Euler recursion (:func:`ntrailer.lateral.newton_euler`) on every body's speeds and their rates along
        the field (CasADi's directional derivative), the loads :func:`ntrailer.analysis.grip.axle_loads`."""
        ca, v, n = self.ca, self.v, self.v.n
        if self.model.form == "kinematic":
            raise field_error("limits.friction", self.sc.limits.friction, "none on the kinematic model (it has no "
                              "forces: plan with model = inertial)")
        u0, w0 = self.model.b0_speeds(z[0], z[1], ca)
        shape = [z[2 + i] for i in range(n)]
        Us, Ws = speed_chain(u0, w0, shape, list(v.drawbar), list(v.hitch_offset), ca)
        speeds = ca.vertcat(*Us, *Ws)
        zdot = ca.vertcat(*[r if not isinstance(r, (int, float)) else ca.SX(r) for r in rhs])
        rates = ca.jtimes(speeds, z, zdot)
        Ud, Wd = [rates[i] for i in range(n + 1)], [rates[n + 1 + i] for i in range(n + 1)]
        c = [0.0] * (n + 1) if drag is None else [float(x) for x in drag]
        f = [0.0] * (n + 1) if axle_force is None else [float(x) for x in axle_force]
        g = [f[i] - c[i] * Us[i] for i in range(n + 1)]
        rear, front = newton_euler(v, Us, Ws, Ud, Wd, shape, g, ca, force=w[0], steer=self.model.steering(z, ca))
        loads, front_load = axle_loads(v)
        mu = self.sc.limits.friction
        out = [rear[i] / (mu * loads[i]) for i in range(n + 1) if loads[i] > 0]
        if front is not None and front_load is not None and front_load > 0:
            out.append(front / (mu * front_load))
        return ca.Function("grip", [z, w], [ca.vertcat(*out)])

    def centres(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every disc's centre at every node of ``Z``: two arrays (discs, nodes)."""
        X, Y, H = (np.asarray(a) for a in self.poses.map(Z.shape[1])(Z)[:3])
        k = [k for k, _, _ in self.discs]
        d = np.array([d for _, d, _ in self.discs])[:, None]
        return X[k] + d * np.cos(H[k]), Y[k] + d * np.sin(H[k])

    def clearance(self, Z: np.ndarray) -> np.ndarray:
        """Each (obstacle, disc) pair's clearance at every node of ``Z`` (the centre's distance from the polygon,
        exact by shapely, less the radius): an array (obstacles x discs, nodes)."""
        import shapely

        cx, cy = self.centres(Z)
        r = np.array([r for _, _, r in self.discs])[:, None]
        pts = shapely.points(cx, cy)
        return np.concatenate([shapely.distance(shapely.Polygon(p), pts) - r for p in self.sc.obstacles]) \
            if self.sc.obstacles else np.zeros((0, Z.shape[1]))

    def solve(self, warm: dict | None, max_iter: int, max_cpu_s: float, near: np.ndarray | None = None) -> dict:
        """Solve the program from ``warm`` (a guess, or a previous mesh's solution interpolated; see :func:`_guess`),
        with separating lines for the (obstacle, disc) pairs and nodes ``near`` marks (default every one).

        Every constraint block is named with where its columns lie in time (nodes, midpoints, a set of nodes), so
        that a solution's multipliers can start the next mesh's (:func:`_dual_guess`)."""
        ca, v, sc, N, nz = self.ca, self.v, self.sc, self.N, self.nz
        n = v.n
        opti = ca.Opti()
        nodes, mids = np.linspace(0.0, 1.0, N + 1), (np.arange(N) + 0.5) / N
        blocks: list[tuple[str, slice, np.ndarray | None, bool]] = []

        at = [0]

        def con(name: str, g, tau: np.ndarray | None = None, path: bool = True, bounded=None) -> None:
            """``g`` as constraint block ``name``; ``tau``: its columns' times (None: one time, the start or the
            goal); ``path``: a constraint at every node, whose multipliers scale with the interval (a defect of
            the collocation's nodes carries the costate and does not); ``bounded``: the expression of a two-sided
            bound (one multiplier per entry)."""
            opti.subject_to(g)
            count = (g if bounded is None else bounded).numel()
            blocks.append((name, slice(at[0], at[0] + count), tau, path))
            at[0] += count

        Z, U = opti.variable(nz, N + 1), opti.variable(2, N + 1)
        Zc = opti.variable(nz, N)
        Uc = (U[:, :-1] + U[:, 1:]) / 2  # controls linear on each interval: what the replay gives the vehicle
        T = opti.variable() if sc.duration is None else sc.duration
        h = T / N
        Fz, Fc = self.f.map(N + 1)(Z, U), self.f.map(N)(Zc, Uc)
        midpoint, defect = hermite_simpson(Z, Zc, Fz, Fc, h)
        con("midpoint", midpoint == 0, mids)
        con("defect", defect == 0, nodes[1:], path=False)
        # the start, and the goal at rest (the last axle's pose and the shape)
        z0 = self.model.planning_vector(sc.start)
        con("start", Z[:, 0] == z0)
        X, Y, H, u0, w0 = self.poses.map(N + 1)(Z)
        gx, gy, gh = sc.goal
        con("goal_x", X[n, -1] == gx)
        con("goal_y", Y[n, -1] == gy)
        con("goal_heading", H[n, -1] == gh)
        if n and sc.goal_alpha != "free":  # the shape at the goal (straight by default), or any within the limits
            con("goal_shape", Z[2 : 2 + n, -1] == sc.target_alpha(n))
        form = self.model
        for i in form.rest:  # at rest at the goal: the speed (and a torque-steered B0's yaw rate; an angle may stay)
            con(("goal_rest", "goal_yaw")[i], Z[i, -1] == 0)
        # limits
        lim = sc.limits
        Fmax = form.control_bound(lim.max_force if lim.max_force is not None else 0.5 * sum(v.mass))
        keep = 1 - CONTROL_SLACK  # IPOPT meets bounds to its tolerance: aim a hair inside them
        con(form.controls[0], opti.bounded(-keep * Fmax, U[0, :], keep * Fmax), nodes, bounded=U[0, :])
        use = 1 - lim.steer_reserve  # the share of the lock and rate the plan may use (the rest: the feedback's)
        rate, lock = form.rate_limit(), form.lock()  # the steering's own limits (a torque's: the scene's)
        w2max = keep * use * rate if rate is not None else None if sc.max_torque is None else keep * sc.max_torque
        if w2max is not None:
            con(form.controls[1], opti.bounded(-w2max, U[1, :], w2max), nodes, bounded=U[1, :])
        for S, tag, tau in ((Z, "nodes", nodes), (Zc, "mids", mids)):  # states are bounded at the collocation
            # points: keep STATE_SLACK inside the limits, so that the motion between them (and the replay's,
            # integrated from the controls) stays within them too
            if lock is not None:
                dmax = (1 - STATE_SLACK) * use * lock * self.tight["steer"]
                con(f"steer_{tag}", opti.bounded(-dmax, S[1, :], dmax), tau, bounded=S[1, :])
        if lock is not None:  # the angle is quadratic on each interval (its rate linear): bounded at eighths of it too
            for j in range(1, 8):
                tj = j / 8 * h
                d = Z[1, :-1] + U[1, :-1] * tj + (U[1, 1:] - U[1, :-1]) * tj**2 / (2 * h)
                con(f"steer_eighth_{j}", opti.bounded(-dmax, d, dmax), nodes[:-1] + j / (8 * N), bounded=d)
        if n:  # the jack-knife limit |alpha_k| <= pi/2 - margin (spec §14), for either kind of tractor
            amax = (1 - STATE_SLACK) * (0.5 * math.pi - lim.jackknife) * self.tight["jackknife"]
            for S, tag, tau in ((Z, "nodes", nodes), (Zc, "mids", mids)):
                con(f"jackknife_{tag}", opti.bounded(-amax, S[2 : 2 + n, :], amax), tau, bounded=S[2 : 2 + n, :])
        if self.grip is not None:  # every axle within its grip: |side force| <= friction x load (spec §11's forces)
            top = (1 - STATE_SLACK) * self.tight["grip"]
            for S, W_, tag, tau in ((Z, U, "nodes", nodes), (Zc, Uc, "mids", mids)):
                G = self.grip.map(S.shape[1])(S, W_)
                con(f"grip_{tag}", opti.bounded(-top, G, top), tau, bounded=G)
        uc = self.poses.map(N)(Zc)[3]  # B0's speed at the midpoints too: the motion between nodes
        if lim.max_speed is not None:  # every axle's speed (one limit, or one per body), at nodes and midpoints
            vmax = (1 - STATE_SLACK) * lim.speed_limits(n) * self.tight["speed"]
            for S, tag, tau in ((self.speeds.map(N + 1)(Z), "nodes", nodes), (self.speeds.map(N)(Zc), "mids", mids)):
                V = ca.repmat(ca.DM(vmax), 1, S.shape[1])
                con(f"speed_{tag}", opti.bounded(-V, S, V), tau, bounded=S)
        for speed, tag, tau in ((u0, "nodes", nodes), (uc, "mids", mids)):
            if sc.direction == "forward":
                con(f"direction_{tag}", speed >= 0, tau)
            elif sc.direction == "reverse":
                con(f"direction_{tag}", speed <= 0, tau)
        if sc.duration is None:
            con("duration", T >= 1e-3)
        # obstacles: a separating line per (node, disc, obstacle)
        seps = []
        for o, poly in enumerate(sc.obstacles):
            for j, (k, d, r) in enumerate(self.discs):
                cols = list(range(N + 1)) if near is None else [int(i) for i in
                                                                np.flatnonzero(near[o * len(self.discs) + j])]
                if not cols:
                    continue
                S = opti.variable(3, len(cols))  # normal (2) and offset
                cx = X[k, cols] + d * ca.cos(H[k, cols])
                cy = Y[k, cols] + d * ca.sin(H[k, cols])
                tau = nodes[cols]
                con(f"sep_{o}_{j}_normal", S[0, :] ** 2 + S[1, :] ** 2 <= 1, tau)
                con(f"sep_{o}_{j}_disc", S[0, :] * cx + S[1, :] * cy - S[2, :] >= r + self.pad[o] + lim.clearance, tau)
                for q, (vx, vy) in enumerate(poly):
                    con(f"sep_{o}_{j}_vertex_{q}", S[0, :] * vx + S[1, :] * vy - S[2, :] <= 0, tau)
                seps.append((S, poly, k, d, cols, f"sep_{o}_{j}"))
        # objective
        Fref = Fmax
        wref = rate or sc.max_torque or Fmax
        eff = lambda W: (W[0, :] / Fref) ** 2 + (W[1, :] / wref) ** 2  # noqa: E731
        E = h / 6 * (ca.sum2(eff(U)[:, :-1]) + 4 * ca.sum2(eff(Uc)) + ca.sum2(eff(U)[:, 1:]))
        dU = U[:, 1:] - U[:, :-1]  # the controls' rates: integral of (Fdot / F_ref)^2 + (w2dot / w_ref)^2 dt
        R = ca.sum2((dU[0, :] / Fref) ** 2 + (dU[1, :] / wref) ** 2) / h
        art = lambda S: ca.sum1(S[2 : 2 + n, :] ** 2) if n else ca.DM.zeros(1, S.shape[1])  # noqa: E731
        A = h / 6 * (ca.sum2(art(Z)[:, :-1]) + 4 * ca.sum2(art(Zc)) + ca.sum2(art(Z)[:, 1:]))  # integral sum alpha^2
        opti.minimize(sc.time_weight * T + sc.effort_weight * E + sc.smoothness * R + sc.articulation_weight * A)
        opti.set_linear_scale(U, ca.DM([[Fref] * (N + 1), [wref] * (N + 1)]))  # controls of order one to IPOPT
        # initial guess
        g = warm or {}
        if "Z" in g:
            opti.set_initial(Z, g["Z"])
            opti.set_initial(Zc, g["Zc"])
            opti.set_initial(U, g["U"])
            if sc.duration is None:
                opti.set_initial(T, g["T"])
        lines = g.get("lines", {})
        for S, poly, k, d, cols, name in seps:
            Zg = g.get("Z")
            if name in lines:  # the previous mesh's line, at these nodes' times
                old_tau, old = lines[name]
                opti.set_initial(S, np.array([np.interp(nodes[cols], old_tau, row) for row in old]))
                continue
            if Zg is None:
                continue
            Xg, Yg, Hg, _, _ = (np.asarray(a)[:, cols] for a in self.poses.map(N + 1)(Zg))
            cx, cy = Xg[k] + d * np.cos(Hg[k]), Yg[k] + d * np.sin(Hg[k])
            centre = poly.mean(axis=0)
            nx_, ny_ = cx - centre[0], cy - centre[1]
            norm = np.hypot(nx_, ny_) + 1e-12
            nx_, ny_ = nx_ / norm, ny_ / norm
            c = np.max(nx_[:, None] * poly[:, 0] + ny_[:, None] * poly[:, 1], axis=1)
            opti.set_initial(S, np.vstack([nx_, ny_, c]))
        options = {"print_level": 0, "max_iter": int(max_iter), "max_cpu_time": float(max_cpu_s), "tol": 1e-8,
                   "sb": "yes"}
        if g.get("warm"):
            options["mu_init"] = WARM_MU
        counted = at[0] == opti.ng  # the blocks cover the constraints exactly (else no multipliers are carried)
        if g.get("duals") and counted:  # the previous solution's multipliers, carried to this mesh: IPOPT starts
            # from both
            lam = np.zeros(at[0])
            for name, rows, tau, path in blocks:
                lam[rows] = _dual_guess(g["duals"].get(name), rows.stop - rows.start, tau, path, g.get("h_ratio", 1.0))
            opti.set_initial(opti.lam_g, lam)
            options |= {"warm_start_init_point": "yes", **{k_: WARM_PUSH for k_ in (
                "warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
                "warm_start_slack_bound_frac", "warm_start_mult_bound_push")}}
        opti.solver("ipopt", {"print_time": False, "expand": True}, options)
        if self.tick is not None:
            opti.callback(lambda i: self.tick(f"mesh of {N} intervals, IPOPT iteration {i}"))
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
            ok, val = True, sol.value
        except RuntimeError:
            ok, val = False, opti.debug.value
        stats = opti.stats()
        out = {"Z": np.atleast_2d(val(Z)), "Zc": np.atleast_2d(val(Zc)), "U": np.atleast_2d(val(U)),
               "T": float(val(T)) if sc.duration is None else float(sc.duration),
               "status": stats.get("return_status", "unknown"), "iterations": int(stats.get("iter_count", 0)),
               "seconds": time.perf_counter() - t0, "ok": ok, "objective": float(val(opti.f))}
        if out["Z"].shape[0] != nz:
            out["Z"], out["Zc"] = out["Z"].reshape(nz, -1), out["Zc"].reshape(nz, -1)
        if ok and counted:  # what starts the next mesh: every block's multipliers and every separating line
            lam = np.asarray(val(opti.lam_g)).ravel()
            out["duals"] = {name: (_columns(lam[rows], tau), tau, path) for name, rows, tau, path in blocks}
            out["lines"] = {name: (nodes[cols], np.atleast_2d(np.asarray(val(S))).reshape(3, -1, order="F"))
                            for S, _, _, _, cols, name in seps}
        return out


def _columns(values: np.ndarray, tau: np.ndarray | None) -> np.ndarray:
    """A block's entries (CasADi's column-major order) as (rows, columns in time)."""
    cols = 1 if tau is None else len(tau)
    return values.reshape(len(values) // cols, cols, order="F")


def _dual_guess(old, count: int, tau: np.ndarray | None, path: bool, h_ratio: float) -> np.ndarray:
    """A constraint block's ``count`` multipliers on a new mesh from the previous solution's ``old`` ``(values,
    times, path)``: interpolated in time row by row, and a path constraint's scaled by the ratio of the intervals
    (its multipliers are a density times the interval; the defects' carry the costate). Zeros where the block is
    new or changed its shape."""
    if old is None:
        return np.zeros(count)
    values, old_tau, _ = old
    if tau is None or old_tau is None:
        return values.ravel(order="F") if values.size == count else np.zeros(count)
    if values.shape[0] * len(tau) != count:
        return np.zeros(count)
    if len(old_tau) == 1:
        out = np.repeat(values, len(tau), axis=1)
    else:
        out = np.array([np.interp(tau, old_tau, row) for row in values])
    return (out * (h_ratio if path else 1.0)).ravel(order="F")


def _guess(vehicle: Vehicle, sc: Scene, N: int, prev: dict | None, form=None) -> dict:
    """A warm start on ``N`` intervals: the previous mesh's solution or the scene's guess interpolated, else a
    straight-line guess of B0's pose from the start towards the goal at rest."""
    form = form_of(vehicle) if form is None else form
    nz = vehicle.n + 5
    tau = np.linspace(0.0, 1.0, N + 1)
    tc = (tau[:-1] + tau[1:]) / 2
    if prev is not None:
        tp = np.linspace(0.0, 1.0, prev["Z"].shape[1])
        tpc = (tp[:-1] + tp[1:]) / 2
        ta = np.concatenate([tp, tpc])
        order = np.argsort(ta)
        Za, ta = np.concatenate([prev["Z"], prev["Zc"]], 1)[:, order], ta[order]
        interp = lambda A, t, x: np.array([np.interp(t, x, row) for row in A])  # noqa: E731
        return {"Z": interp(Za, tau, ta), "Zc": interp(Za, tc, ta), "U": interp(prev["U"], tau, tp), "T": prev["T"],
                "warm": True, "duals": prev.get("duals"), "lines": prev.get("lines", {}),
                "h_ratio": (prev["Z"].shape[1] - 1) / N}
    if sc.guess is not None:
        ds = sc.guess
        t = ds.time.values / ds.time.values[-1]
        S, W = (a.T for a in form.planning_rows(ds))
        interp = lambda A, tt: np.array([np.interp(tt, t, row) for row in A])  # noqa: E731
        return {"Z": interp(S, tau), "Zc": interp(S, tc), "U": interp(W, tau), "T": float(ds.time.values[-1]),
                "warm": True}
    z0 = form.planning_vector(sc.start)
    gx, gy, gh = sc.goal
    # B0's goal from the last axle's, the shape straight: back along the goal heading by the drawbars and hitches
    reach = sum(vehicle.drawbar) + sum(vehicle.hitch_offset)
    bx, by = gx + reach * math.cos(gh), gy + reach * math.sin(gh)
    Z = np.zeros((nz, N + 1))
    n = vehicle.n
    for row, (a, b) in ((n + 2, (z0[n + 2], bx)), (n + 3, (z0[n + 3], by)), (n + 4, (z0[n + 4], gh))):
        Z[row] = a + (b - a) * tau
    dist = math.hypot(bx - z0[n + 2], by - z0[n + 3])
    T = sc.duration or max(4.0 * math.sqrt(max(dist, 1e-3) * sum(vehicle.mass) /
                                             (sc.limits.max_force or 0.5 * sum(vehicle.mass))), 1.0)
    # B0's speed along the way: a half sine from rest to rest covering the distance, backwards where the scene
    # reverses (or where the goal lies behind B0)
    sign = {"forward": 1.0, "reverse": -1.0}.get(sc.direction or "", 0.0) or (
        1.0 if (bx - z0[n + 2]) * math.cos(z0[n + 4]) + (by - z0[n + 3]) * math.sin(z0[n + 4]) >= 0 else -1.0)
    Z[0] = sign * dist / T * (math.pi / 2) * np.sin(math.pi * tau)
    Zc = (Z[:, :-1] + Z[:, 1:]) / 2
    return {"Z": Z, "Zc": Zc, "U": np.zeros((2, N + 1)), "T": T}


def _controls(sol: dict) -> tuple[Schedule, Schedule]:
    """The controls as schedules: linear on each interval through the collocation's node values (what every
    engine integrates exactly, with the nodes as knots)."""
    U, T = sol["U"], sol["T"]
    t = tuple(np.linspace(0.0, T, U.shape[1]).tolist())
    return Schedule(t, tuple(U[0].tolist())), Schedule(t, tuple(U[1].tolist()))


def state_of(vehicle: Vehicle, z: np.ndarray) -> State:
    """The :class:`~ntrailer.State` of an integrated state vector (a steered tractor's ``(s, delta, ...)``).

    Parameters
    ----------
    vehicle : Vehicle
    z : array, shape (n + 5,)

    Returns
    -------
    State

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> state_of(Vehicle(mass=[1.0], inertia=[0.5], wheelbase=2.0), np.array([1.0, 0.1, 0, 0, 0])).steer
    0.1
    """
    return form_of(vehicle).state(z)


def _stitch(vehicle: Vehicle, sol: dict, tr, m: int, passive=None):
    """The plan's motion between its nodes: each interval integrated from its node's state with its controls
    (``m`` samples each), joined; and each interval's local error (the last axle's distance from the next node)."""
    U, Z, T = sol["U"], sol["Z"], sol["T"]
    N = U.shape[1] - 1
    h = T / N
    second = form_of(vehicle).inputs[1]
    extra = {} if passive is None else {"axle_drag": passive.axle_drag, "axle_force": passive.axle_force}
    X, Y = (np.asarray(a) for a in tr.poses.map(N + 1)(Z)[:2])
    rows, times, ends, work0 = [], [], [], 0.0
    grid = np.linspace(0.0, h, m + 1)
    eng = tol = None
    for k in range(N):  # the engine's own integration (what simulate runs), without a dataset per interval
        ins = Inputs(force=Schedule((0.0, h), (float(U[0, k]), float(U[0, k + 1]))),
                     **{second: Schedule((0.0, h), (float(U[1, k]), float(U[1, k + 1])))}, **extra
                     ).for_vehicle(vehicle.n)
        if eng is None:
            eng, tol = choose("auto", vehicle.n, vehicle=vehicle, inputs=ins, duration=N * h)
        st = np.array(eng.integrate(vehicle, state_of(vehicle, Z[:, k]).vector(vehicle, ins), grid, tol, None,
                                    inputs=ins).states)
        st[:, -1] += work0
        work0 = float(st[-1, -1])
        ends.append(st[-1, :-1])
        keep = slice(None) if k == N - 1 else slice(0, -1)
        rows.append(st[keep])
        times.append(k * h + grid[keep])
    Xe, Ye = (np.asarray(a) for a in tr.poses.map(N)(np.array(ends).T)[:2])  # each interval's end, last axle
    local = np.hypot(Xe[-1] - X[-1, 1:], Ye[-1] - Y[-1, 1:])
    force, other = _controls(sol)
    inputs = Inputs(force=force, **{second: other}, **extra)
    ds = trajectory(vehicle, np.concatenate(times), np.concatenate(rows), attrs={
        "engine": "optimal", "tol": 0.0, "steps": 0, "compile_s": 0.0, "wall_s": 0.0}, inputs=inputs,
        lateral_forces=tr.sc.limits.friction is not None)  # (the grip's fine check needs the side forces)
    return ds, local


def replay_controls(vehicle: Vehicle, sol: dict, start: State, *, dt: float, inputs=None, engine: str = "auto",
                    tol: float | None = None):
    """Integrate an optimal plan's controls forward from ``start`` with :func:`ntrailer.simulate`.

    Parameters
    ----------
    vehicle : Vehicle
    sol : dict
        The solution (``U`` the controls at the nodes, ``T``), as :func:`optimal_plan` keeps it in ``attrs["controls"]``.
    start : State
    dt : float
        Sample spacing.
    inputs : Inputs, optional
        Passive forces (axle drag, axle forces).
    engine, tol
        As for :func:`ntrailer.simulate` (the controls are schedules: every engine takes them).

    Returns
    -------
    xarray.Dataset
        The replayed Trajectory: :func:`ntrailer.simulate`'s variables (:mod:`ntrailer.schema`), the
        controls as ``force`` and ``torque`` (a steered tractor's ``steer_rate``).

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> sol = {"U": np.array([[1.0, 1.0], [0.0, 0.0]]), "T": 2.0}
    >>> float(replay_controls(sled, sol, State(u=0.0, omega=0.0), dt=1.0).u[-1])   # F = 1 for 2 s on m = 1
    2.0
    """
    force, other = _controls(sol)
    kw = dict(zip(form_of(vehicle).inputs, (force, other)))
    if inputs is not None:
        kw.update(axle_drag=inputs.axle_drag, axle_force=inputs.axle_force)
    return simulate(vehicle, start, sol["T"], dt=dt, engine=engine, tol=tol, inputs=Inputs(**kw))


def optimal_plan(vehicle: Vehicle, sc: Scene, *, intervals: int = 40, max_intervals: int = 160,
                 accuracy: float = 1e-3, footprints: Any = None, inputs=None, dt: float | None = None,
                 max_iter: int = 3000, max_cpu_s: float = 120.0, allow_infeasible: bool = False,
                 time_limit: float = TIME_LIMIT, safety_rounds: int = SAFETY_ROUNDS,
                 model: str | None = None, progress: Callable[[str], None] | None = None):
    """Plan ``sc`` for ``vehicle`` by direct collocation (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy: off-axle hitches, a steered tractor.
    sc : Scene
        Start, goal, obstacles, limits, objective.
    intervals, max_intervals : int
        The first mesh whose accuracy is measured (coarser meshes, halving down to ``COARSEST`` intervals,
        are solved first, each warm-starting the next) and the finest the refinement may reach.
    accuracy : float
        The replay's largest distance of the last axle from the plan, over the path length, that ends the
        refinement.
    footprints : array (n + 1, 3), optional
        Each body's ``(front, rear, width)`` (default :func:`default_footprints`).
    inputs : Inputs, optional
        Passive forces the plan must overcome (axle drag, axle forces).
    dt : float, optional
        The Trajectory's sample spacing (default ``T / 400``).
    max_iter, max_cpu_s : int, float
        IPOPT's bounds per mesh.
    allow_infeasible : bool
        Keep a plan that breaks a limit on the fine resampling (marked) instead of refusing it.
    time_limit : float
        Seconds of solving the whole plan may take (default :data:`TIME_LIMIT`): each mesh gets what is left as
        IPOPT's CPU limit, and a plan not done by then ends in an error naming ``time_limit``.
    safety_rounds : int
        The most solves again of a plan that breaks a limit or a wall between its nodes (default
        :data:`SAFETY_ROUNDS`; 0: none, the nodes' constraints alone).
    model : {"inertial", "kinematic"}, optional
        The convoy's model (default: the scene's ``model``, itself ``"inertial"`` by default): the exact inertial
        field (controls the traction and the steering rate or
        yaw torque), or the kinematic model of spec §15 (:mod:`ntrailer.plan.kinematic_plan`: states B0's
        rear-axle speed and steering angle, controls their rates; ``max_force`` bounds the acceleration by
        ``max_force / sum(mass)``, what the traction gives the whole convoy; passive forces do not enter).
    progress : callable, optional
        Called with one line of text after each mesh is solved (its intervals, IPOPT's iterations and seconds, and
        IPOPT's status where it failed): what a long wait shows (the command line prints it). Where it has a
        ``tick`` method, that is called with a short text at each IPOPT iteration (a terminal's spinner shows it).

    Returns
    -------
    xarray.Dataset
        A Trajectory with ``simulate``'s variables (``force``, ``torque`` or ``steer``, ``steer_rate``), its
        ``attrs["optimal"]`` (:class:`OptimalPlan` as JSON), ``attrs["scene"]`` (start, goal, obstacles,
        limits), ``attrs["controls"]`` (the collocation's controls, for :func:`replay_controls`) and
        ``attrs["feasibility"]``.

    Raises
    ------
    NTrailerError
        A bad scene (a goal inside an obstacle, a start in collision), or no plan within the limits (IPOPT's
        status in words, with the limit that binds in the last iterate).

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.limits import Limits
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> sc = Scene(start=State(u=0.0, omega=0.0), goal=(4.0, 0.0, 0.0), limits=Limits(max_force=1.0),
    ...            effort_weight=0.0)
    >>> T = float(optimal_plan(sled, sc, intervals=20).time[-1])   # bang-bang: 2 sqrt(d m / F) = 4, and one ramp
    >>> 4.0 <= T < 4.0 * (1 + 1 / 20)
    True
    """
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a ntrailer.Vehicle")
    if not isinstance(sc, Scene):
        raise field_error("scene", sc, "a ntrailer.plan.scenes.Scene")
    integer("intervals", intervals, 2)
    integer("max_intervals", max_intervals, intervals)
    integer("safety_rounds", safety_rounds, 0)
    model = sc.model if model is None else model
    if model not in MODELS:
        raise field_error("model", model, f"one of {', '.join(MODELS)}")
    form = form_of(vehicle, "kinematic" if model == "kinematic" else None)
    stitch, replay = (kinematic_plan.stitch, kinematic_plan.replay) if model == "kinematic" else (
        _stitch, replay_controls)
    sc.start.check(vehicle)
    fp = default_footprints(vehicle) if footprints is None else np.asarray(footprints, dtype=float)
    if fp.shape != (vehicle.n + 1, 3) or not np.all(fp > 0):
        raise field_error("footprints", np.shape(fp), f"(n + 1, 3) = ({vehicle.n + 1}, 3) positive lengths")
    for k, (f, r, w) in enumerate(fp):  # each body is covered by about length / width discs, each one constraint
        if (f + r) / w > MAX_DISCS:  # per node and obstacle: a needle of a footprint would be millions of them
            raise NTrailerError(f"B{k}'s footprint is {f + r:.4g} long and {w:.4g} wide, more than {MAX_DISCS} times "
                                "as long as wide: the planner covers it with discs as wide as the body, and that many "
                                "are beyond reason; check the vehicle's lengths (a centre of mass far ahead of its "
                                "axle lengthens its body) or give it a footprint", field=f"footprint[{k}]",
                                value=[float(f), float(r), float(w)], allowed=f"length <= {MAX_DISCS} x width")
    check_scene(vehicle, sc, fp)
    sc = nearest_goal_heading(vehicle, sc)
    drag = axle = None
    if inputs is not None:
        drag, axle = drag_force_arrays(inputs.for_vehicle(vehicle.n), vehicle.n)
    N, prev, rounds, total = int(intervals), None, [], 0.0
    pad, tight = np.zeros(len(sc.obstacles)), {"jackknife": 1.0, "steer": 1.0, "speed": 1.0}
    while sc.guess is None and N // 2 >= COARSEST:  # without a guess, the continuation's coarse meshes first:
        N //= 2  # intervals / 2, / 4, ... down to COARSEST
    limit = moderate("time_limit", time_limit)
    if not limit > 0:
        raise field_error("time_limit", time_limit, "> 0 seconds")
    began = time.perf_counter()
    while True:
        left = limit - (time.perf_counter() - began)
        if left <= 0:
            raise NTrailerError(f"no plan within time_limit = {limit:g} s (it was refining a mesh of {N} intervals); "
                                "allow more time, or simplify the scene", field="time_limit", value=limit)
        tr = _Transcription(vehicle, sc, N, fp, drag, axle, pad, tight, form,
                            tick=getattr(progress, "tick", None))  # a terminal's spinner: IPOPT's iteration
        sol, solves = _solve_mesh(tr, _guess(vehicle, sc, N, prev, form), max_iter, min(max_cpu_s, left),
                                  NEAR * float(np.sum(fp[:, :2])))
        total += sum(s_["seconds"] for s_ in solves)
        if progress is not None:
            progress(f"mesh of {N} intervals: {sum(s_['iterations'] for s_ in solves)} IPOPT iterations in "
                     f"{sum(s_['seconds'] for s_ in solves):.2g} s" + ("" if sol["ok"] else f" ({sol['status']})"))
        if not sol["ok"] and time.perf_counter() - began >= 0.98 * limit:
            raise NTrailerError(f"no plan within time_limit = {limit:g} s (IPOPT stopped: {sol['status']}); allow "
                                "more time, or simplify the scene", field="time_limit", value=limit)
        if not sol["ok"]:
            raise NTrailerError(_failure(vehicle, sc, sol, tr), field="scene", value=sol["status"],
                                allowed="a scene a plan can satisfy")
        T = sol["T"]
        prev = sol
        if N < intervals:  # a coarse mesh of the continuation: its solution only starts the next
            rounds.append({"intervals": N, "iterations": sum(s_["iterations"] for s_ in solves),
                           "seconds": sum(s_["seconds"] for s_ in solves), "solves": len(solves),
                           "stage": "continuation"})
            N *= 2
            continue
        m = max(1, math.ceil(400 / N))  # samples per interval
        run, local = stitch(vehicle, sol, tr, m, inputs)
        Xp, Yp = (np.asarray(a) for a in tr.poses.map(N + 1)(sol["Z"])[:2])
        length = float(np.sum(np.hypot(np.diff(Xp[-1]), np.diff(Yp[-1])))) or 1.0
        err = float(np.sum(local))  # the local errors' sum: the mesh's error before any instability amplifies it
        rounds.append({"intervals": N, "iterations": sum(s_["iterations"] for s_ in solves),
                       "seconds": sum(s_["seconds"] for s_ in solves), "solves": len(solves), "stage": "refinement",
                       "accuracy": err, "relative_accuracy": err / length, "max_local_error": float(np.max(local))})
        if err > accuracy * length and 2 * N <= max_intervals:
            N *= 2
            continue
        # safe at every instant: a limit or a wall broken between the nodes (on the fine run) refines the mesh where
        # it can, until the plan holds everywhere or max_intervals is reached
        safe = _check(vehicle, run, sc, fp)
        if safe.feasible or len([r for r in rounds if r["stage"] == "safety"]) >= safety_rounds:
            break
        if 2 * N > max_intervals and safe.binding not in tight and safe.binding != "clearance":
            break  # a control's limit on the finest mesh: solving it again would give the same plan
        rounds[-1]["stage"], rounds[-1]["broken"] = "safety", safe.binding
        worst = safe.limits[safe.binding]
        if safe.binding == "clearance":  # the discs kept further off the obstacle that was touched
            pad[worst["obstacle"]] += 2 * abs(worst["worst"]) + 1e-3 * float(np.max(fp[:, 2]))
        elif safe.binding in tight:  # the bound held a little inside the limit, by twice the excess
            tight[safe.binding] *= max(1 - 2 * abs(worst["margin"]) / max(abs(worst["limit"]), 1e-300), 0.5)
        if 2 * N <= max_intervals:
            N *= 2
    # the controls replayed open loop from the start: forward motion follows the plan, reversing drifts (reported)
    loop = replay(vehicle, sol, sc.start, dt=T / (N * m), inputs=inputs)
    drift = float(np.max(np.hypot(loop.axle_x.values[:, -1] - run.axle_x.values[:, -1],
                                  loop.axle_y.values[:, -1] - run.axle_y.values[:, -1])))
    # every body's exact rectangle against every wall on the fine run (its samples and instants between them),
    # before any coarser resampling for the file
    fine = {"headings": run.heading.values, "points": np.stack([run.axle_x.values, run.axle_y.values], -1),
            "time": run.time.values}
    if dt is not None:
        run = stitch(vehicle, sol, tr, max(1, round(T / N / dt)), inputs)[0]
    info = OptimalPlan(status=sol["status"], iterations=sum(r["iterations"] for r in rounds), solve_s=total,
                       intervals=N, duration=T, objective=sol["objective"], accuracy=err, refinement=rounds,
                       open_loop_deviation=drift)
    feas = safe if dt is None else _check(vehicle, run, sc, fp, fine)  # the fine run itself: checked already
    if not feas.feasible and not allow_infeasible:
        refuse(feas, (SEARCH_ADVICE if sc.guess is None else "") + OPTIMAL_ADVICE)
    start = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(sc.start).items() if v is not None}
    run.attrs.update({"engine": "optimal", "model": model, "optimal": json.dumps(info.to_dict()),
                      "feasible": int(feas.feasible),
                      "start": json.dumps(start),
                      "feasibility": feas.to_json(), "controls": json.dumps({"U": sol["U"].tolist(), "T": T}),
                      "scene": json.dumps({"name": sc.name, "goal": list(sc.goal),
                                           "obstacles": [p.tolist() for p in sc.obstacles],
                                           "footprints": fp.tolist(), "limits": {
                                               "margin": sc.limits.jackknife, "max_force": sc.limits.max_force,
                                               "max_speed": sc.limits.max_speed, "max_torque": sc.max_torque,
                                               "steer_reserve": sc.limits.steer_reserve,
                                               "clearance": sc.limits.clearance,
                                               "friction": sc.limits.friction},
                                           "goal_alpha": sc.goal_alpha if sc.goal_alpha == "free" else
                                           sc.target_alpha(vehicle.n).tolist()})})
    return run


def _check(vehicle: Vehicle, run, sc: Scene, fp: np.ndarray, fine: dict | None = None):
    """Every limit on an integrated plan ``run`` and every wall, on its samples and the instants between them (or on
    ``fine``'s: a finer run's ``time``, ``points`` and ``headings``)."""
    out = {"time": run.time.values, "alpha": run.alpha.values,
           "points": np.stack([run.axle_x.values, run.axle_y.values], -1),
           "force": run.force.values if "force" in run else None,  # the kinematic model has none
           "axle_speed": run.axle_speed.values, "obstacles": sc.obstacles, "footprints": fp,
           "headings": run.heading.values}
    if fine is not None:
        out["fine"] = fine
    out.update({k: run[k].values for k in ("steer", "steer_rate") if k in run})  # where B0 has a steering angle
    if sc.limits.friction is not None and "lateral_force" in run:  # every axle's share of its grip
        g = grip(run, sc.limits.friction)
        use = g.utilisation.values
        out["utilisation"] = use if "front_utilisation" not in g else np.column_stack([use, g.front_utilisation])
    return check_limits(vehicle, out, sc.limits)


def _solve_mesh(tr: _Transcription, guess: dict, max_iter: int, max_cpu_s: float, near: float) -> tuple[dict, list]:
    """Solve one mesh. Cold, with every separating line; warm, with those of the pairs and nodes the guess brings
    within ``near`` (a length), then again with any pair the solution brought within ``near / 4`` (and its
    neighbouring nodes) until none is left out (at most four times; then every line). Returns the solution and
    every solve's record."""
    if not guess.get("warm") or not tr.sc.obstacles:
        sol = tr.solve(guess, max_iter, max_cpu_s)
        return sol, [sol]
    mask = tr.clearance(guess["Z"]) < near
    solves = []
    for attempt in range(5):
        sol = tr.solve(guess, max_iter, max_cpu_s, near=None if attempt == 4 else mask)
        solves.append(sol)
        if not sol["ok"] or attempt == 4:
            break
        missed = (tr.clearance(sol["Z"]) < near / 4) & ~mask
        if not missed.any():
            break
        mask |= missed | np.roll(missed, 1, axis=1) | np.roll(missed, -1, axis=1)
        guess = {**sol, "warm": True}
    return sol, solves


def _failure(vehicle: Vehicle, sc: Scene, sol: dict, tr) -> str:
    """IPOPT's failure in words, with the limit the last iterate presses hardest."""
    status = sol["status"]
    what = {"Infeasible_Problem_Detected": "no plan within these limits",
            "Maximum_Iterations_Exceeded": "no plan found within the iteration limit",
            "Maximum_CpuTime_Exceeded": "no plan found within the time limit",
            "Restoration_Failed": "no plan within these limits (the solver could not restore feasibility)"
            }.get(status, f"no plan found (IPOPT: {status})")
    Z, U = sol["Z"], sol["U"]
    presses = []
    n = vehicle.n
    form = tr.model
    if form.lock() is not None:
        presses.append(("the steering lock", float(np.max(np.abs(Z[1]))) / form.lock()))
        presses.append(("the steering rate limit", float(np.max(np.abs(U[1]))) / form.rate_limit()))
    if n:
        presses.append(("the jack-knife limit", float(np.max(np.abs(Z[2 : 2 + n]))) / (0.5 * math.pi - sc.limits.jackknife)))
    Fmax = form.control_bound(sc.limits.max_force if sc.limits.max_force is not None else 0.5 * sum(vehicle.mass))
    presses.append(("the traction limit" if form.controls[0] == "force" else "the acceleration limit", float(np.max(np.abs(U[0]))) / Fmax))
    name, ratio = max(presses, key=lambda p: p[1])
    return (f"{what}: {name} binds in the solver's last iterate ({ratio:.0%} of it; IPOPT status {status} after "
            f"{sol['iterations']} iterations); relax the limits, move the goal or give the obstacles more room")
