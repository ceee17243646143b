"""Path following by nonlinear model-predictive control (NMPC): a steered tractor's steering chosen, at every
sample, by optimising its next stretch of path on the kinematic model (spec §15), with the steering's lock and rate
as constraints.

:class:`PredictiveFollower` keeps :class:`~ntrailer.plan.following.LateralFollower`'s nearest point, segments and
speed loop, and replaces its LQR steering by the first move of an optimal control problem solved at each sample:

* the prediction runs in **B0's rear-axle travel** ``sigma`` (a horizon in metres of path, ``steps`` intervals),
  in the direction of the plan's current segment, so that it does not depend on how fast the truck goes:
  ``dz/dsigma = f(z) / |u|`` with ``f`` the kinematic field at unit speed (:func:`ntrailer.kinematic.chain_rates`
  at the kinematic car's yaw rate), and ``d delta / d sigma = v`` the control;
* the reference is the plan's state at the same travel from the nearest point, up to the segment's end (where the
  prediction stops);
* the cost weighs the last axle's offset across its reference's heading (per drawbar squared; along the path the
  steering cannot act), the last body's heading error
  (``2 (1 - cos)``), every joint angle's error (the last node's five times) and the steering's change per metre
  apart from the plan's: on the plan, the plan's own steering is the optimum;
* the constraints: the steering within its lock, its change per metre within ``steer_rate_max / |u|`` (the rate
  at the speed the truck goes now);
* one classical Runge–Kutta step per interval (CasADi's fixed-step integrator; multiple shooting), the NLP built
  once (CasADi, ``expand``, its variables and constraints stage by stage) and solved by IPOPT or FATROP,
  warm-started from the last solution and its multipliers.

The steering rate applied is the first interval's ``v`` times B0's speed. Every solve's wall time is kept
(``solve_times``, :meth:`PredictiveFollower.timing`); a solve that fails falls back to the LQR's rate for that
sample and is counted (``fallbacks``); at a segment's end, where nothing is left to predict, the LQR's servo holds
the angle without a solve.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..bodies import chain
from ..errors import field_error
from ..kinematic import chain_rates, yaw_rate
from ..parsing import integer, moderate
from .following import LateralFollower

__all__ = ["PredictiveFollower", "SOLVERS"]

#: The NLP solvers the NMPC may use.
SOLVERS = ("ipopt", "fatrop")


class PredictiveFollower(LateralFollower):
    """A steered tractor's path following by NMPC on the kinematic model (see the module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        The plan (flat or optimal).
    vehicle : Vehicle, optional
        The model the controller knows (default: the plan's).
    horizon : float, optional
        The prediction's length of B0's travel (length; m for SI vehicles; default the convoy's length, its
        wheelbase, drawbars and hitch offsets: on the truck's bay 10-15 m tracked best, 37 m drifted off).
    steps : int
        Its intervals (default 20).
    q_position, q_heading, q_shape, r_steer : float
        The cost's weights: the last axle's lateral offset (per mean drawbar squared), its heading, each joint
        angle, the steering's change per mean drawbar apart from the plan's.
    max_iter : int
        The solver's iterations per solve (default 50).
    solver : {'ipopt', 'fatrop'}
        The NLP solver (CasADi's plugins): IPOPT (default), or FATROP, which exploits the stages of the
        multiple shooting (its structure detected from the stage-by-stage layout of variables and constraints).
    **lateral
        :class:`~ntrailer.plan.following.LateralFollower`'s keywords (the speed loop's, the gains' knots of the
        fallback).

    Raises
    ------
    NTrailerError
        A vehicle without a wheelbase, a horizon or weight that is not positive, fewer than 2 steps.

    Examples
    --------
    On the plan, the predicted steering is the plan's: the car's rate is the plan's own.

    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> from ntrailer.plan.following import plan_states
    >>> car = Vehicle(mass=[1.0], inertia=[0.5], wheelbase=1.0, steer_max=0.6, steer_rate_max=1.0)
    >>> p = plan(car, Waypoints([[0.0, 0.0], [6.0, 0.0], [10.0, 1.0]]), speed=1.0, dt=0.1)
    >>> Y, W = plan_states(p)
    >>> k = PredictiveFollower(p, knots=8, steps=10)
    >>> bool(abs(k(2.0, Y[20])[1] - W[20, 1]) < 0.05 * np.abs(W[:, 1]).max())
    True
    """

    def __init__(self, ds, vehicle=None, *, horizon: float | None = None, steps: int = 20,
                 q_position: float = 100.0, q_heading: float = 3.0, q_shape: float = 3.0, r_steer: float = 0.1,
                 max_iter: int = 50, solver: str = "ipopt", **lateral) -> None:
        if solver not in SOLVERS:
            raise field_error("solver", solver, ", ".join(SOLVERS))
        self.solver_name = solver
        super().__init__(ds, vehicle, **lateral)
        v, n = self.vehicle, self.vehicle.n
        length = v.wheelbase + float(np.sum(v.drawbar) + np.sum(np.abs(v.hitch_offset)))
        self.horizon = length if horizon is None else moderate("horizon", horizon)
        if not self.horizon > 0:
            raise field_error("horizon", horizon, "> 0 (length of B0's travel)")
        self.steps = integer("steps", steps, 2)
        weights = {"q_position": q_position, "q_heading": q_heading, "q_shape": q_shape, "r_steer": r_steer}
        for name, value in weights.items():
            if not moderate(name, value) > 0:
                raise field_error(name, value, "> 0 (a weight)")
        self.ell = float(np.mean(v.drawbar)) if n else v.wheelbase
        u = self.Y[:, 0] * np.cos(self.Y[:, 1])  # B0's rear-axle speed along the plan (spec §13: u = s cos delta)
        self.travel = np.concatenate([[0.0], np.cumsum(0.5 * (np.abs(u[1:]) + np.abs(u[:-1])) * np.diff(self.t))])
        self.solver, self.nz = self.build(weights, int(max_iter))
        self.guess = None  # the last solution and its multipliers
        self.solve_times: list[float] = []
        self.fallbacks = 0

    def build(self, weights: dict, max_iter: int):
        """The NLP over the horizon's states ``(x, y, theta, alpha, delta)`` and controls, as one CasADi solver."""
        import casadi as ca

        v, n, N = self.vehicle, self.vehicle.n, self.steps
        nz = n + 4
        z, c, ds, way = ca.SX.sym("z", nz), ca.SX.sym("c"), ca.SX.sym("ds"), ca.SX.sym("way")
        rates = chain_rates(way, yaw_rate(v, way, z[n + 3], ca), [z[3 + k] for k in range(n)], z[2], v, ca)
        # one classical Runge-Kutta step (CasADi's fixed-step integrator) over an interval of ds of travel
        flow = ca.integrator("flow", "rk", {"x": z, "p": ca.vertcat(c, ds, way), "ode": ds * ca.vertcat(*rates, c)},
                             0.0, 1.0, {"number_of_finite_elements": 1, "simplify": True})
        step = lambda zk, ck, dk, wk: flow(x0=zk, p=ca.vertcat(ck, dk, wk))["xf"]  # noqa: E731
        X, Y, H = chain(z[0], z[1], z[2], [z[3 + k] for k in range(n)], v.drawbar, v.hitch_offset, ca)
        last = ca.Function("last", [z], [ca.vertcat(X[-1], Y[-1], H[-1])])

        Z = ca.SX.sym("Z", nz, N + 1)
        C = ca.SX.sym("C", N)
        z0, dsig, w = ca.SX.sym("z0", nz), ca.SX.sym("dsig", N), ca.SX.sym("way")
        R = ca.SX.sym("R", n + 4, N)  # per node: the last axle's (x, y, heading), the shape, the steering
        Cr = ca.SX.sym("Cr", N)  # the plan's steering change per unit of travel
        # stage by stage (FATROP's structure): each interval's continuity (the gap) before the start's condition
        g = []
        J = 0
        for k in range(N):
            g.append(Z[:, k + 1] - step(Z[:, k], C[k], dsig[k], w))
            if k == 0:
                g.append(Z[:, 0] - z0)
            e = last(Z[:, k + 1])
            scale = 5.0 if k == N - 1 else 1.0
            lateral = -(e[0] - R[0, k]) * ca.sin(R[2, k]) + (e[1] - R[1, k]) * ca.cos(R[2, k])
            J += scale * (weights["q_position"] * lateral ** 2 / self.ell ** 2
                          + weights["q_heading"] * 2 * (1 - ca.cos(e[2] - R[2, k]))
                          + weights["q_shape"] * ca.sumsqr(Z[3 : 3 + n, k + 1] - R[3 : 3 + n, k]))
            J += weights["r_steer"] * ((C[k] - Cr[k]) * self.ell) ** 2 * dsig[k] / max(self.horizon / N, 1e-300)
        x = ca.vertcat(*[ca.vertcat(Z[:, k], C[k]) for k in range(N)], Z[:, N])  # (z_0, c_0, z_1, ..., z_N)
        gs = ca.vertcat(*g)
        nlp = {"x": x, "p": ca.vertcat(z0, dsig, w, ca.vec(R), Cr), "f": J, "g": gs}
        if self.solver_name == "fatrop":
            opts = {"expand": True, "print_time": False, "structure_detection": "auto",
                    "equality": [True] * gs.numel(), "fatrop": {"print_level": 0, "max_iter": max_iter, "tol": 1e-6}}
        else:
            opts = {"expand": True, "print_time": False,
                    "ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": 1e-6,
                              "warm_start_init_point": "yes", "mu_init": 1e-3}}
        return ca.nlpsol("nmpc", self.solver_name, nlp, opts), nz

    def pack(self, Z: np.ndarray, C: np.ndarray) -> np.ndarray:
        """The decision vector ``(z_0, c_0, z_1, c_1, ..., z_N)`` of nodes ``Z`` (N + 1, nz) and controls ``C``."""
        N = self.steps
        return np.concatenate([np.column_stack([Z[:N], C]).ravel(), Z[N]])

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`pack` undone: the nodes (N + 1, nz) and the controls (N,)."""
        N, nz = self.steps, self.nz
        body = np.asarray(x[: N * (nz + 1)]).reshape(N, nz + 1)
        return np.vstack([body[:, :nz], np.asarray(x[N * (nz + 1) :])[None, :]]), body[:, nz].copy()

    def steer(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray) -> float:
        """The steering rate: the NMPC's first move times B0's speed (the LQR's where a solve fails)."""
        v, n, N, nz = self.vehicle, self.vehicle.n, self.steps, self.nz
        lo, hi = self.segments[self.segment], self.segments[min(self.segment + 1, len(self.segments) - 1)]
        way = 1.0 if self.Y[(lo + hi) // 2, 0] >= 0 else -1.0
        start = float(np.interp(where, np.arange(len(self.t)), self.travel))
        end = float(self.travel[hi])
        nodes = np.minimum(start + self.horizon * np.arange(1, N + 1) / N, end)
        dsig = np.diff(np.concatenate([[start], nodes]))
        if dsig[0] <= 1e-9:  # at the segment's end: nothing left to predict; the LQR's servo holds the angle
            return super().steer(y, where, ref, w)
        idx = np.interp(nodes, self.travel[lo : hi + 1], np.arange(lo, hi + 1)) if end > start else np.full(N, hi)
        refs = np.empty((n + 4, N))
        for k, j in enumerate(idx):
            i = min(int(j), len(self.t) - 2)
            r = (1 - (j - i)) * self.Y[i] + (j - i) * self.Y[i + 1]
            p, th = self.last_axle(r)
            refs[:, k] = np.concatenate([p, [th], r[2 : 2 + n], [r[1]]])
        refs[2] = np.unwrap(refs[2])
        before = np.concatenate([[ref[1]], refs[n + 3, :-1]])
        c_ref = np.where(dsig > 1e-9, (refs[n + 3] - before) / np.maximum(dsig, 1e-9), 0.0)
        _, th_now = self.last_axle(y)
        refs[2] += 2 * math.pi * round((th_now - refs[2, 0]) / (2 * math.pi))  # the same turn as the state's
        z0 = np.concatenate([y[n + 2 : n + 5], y[2 : 2 + n], [y[1]]])
        speed = abs(float(y[0] * math.cos(y[1])))
        crawl = max(speed, self.creep)
        lock = (1 - 1e-3) * v.steer_max
        vmax = self.max_w2 / crawl
        lo = np.tile(np.r_[[-np.inf] * (nz - 1), -lock], (N + 1, 1))
        lo[0, -1] = min(z0[-1], -lock)  # the state now, even at the lock
        hi = -lo
        hi[0, -1] = max(z0[-1], lock)
        lbx, ubx = self.pack(lo, np.full(N, -vmax)), self.pack(hi, np.full(N, vmax))
        if self.guess is None:
            x0 = self.pack(np.tile(z0, (N + 1, 1)), np.zeros(N))
            lam_x, lam_g = np.zeros(x0.size), np.zeros(nz * (N + 1))
        else:  # the last solution, moved on by one interval
            x0, lam_x, lam_g = self.guess
            Zp, Cp = self.unpack(x0)
            x0 = self.pack(np.vstack([z0, Zp[2:], Zp[-1:]]), np.r_[Cp[1:], 0.0])
        tic = time.perf_counter()
        sol = self.solver(x0=x0, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0, lam_x0=lam_x, lam_g0=lam_g,
                          p=np.concatenate([z0, dsig, [way], refs.ravel(order="F"), c_ref]))
        self.solve_times.append(time.perf_counter() - tic)
        if not self.solver.stats()["success"]:
            self.fallbacks += 1
            self.guess = None
            return super().steer(y, where, ref, w)
        x = np.asarray(sol["x"]).ravel()
        self.guess = (x, np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
        return float(x[nz]) * crawl  # the first interval's control, (z_0, c_0, ...)

    def aim(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray) -> float:
        """The steering angle to ask a servo for: the NMPC solved from the commanded angle, its first moves
        integrated (:meth:`~ntrailer.plan.following.LateralFollower.integrated`)."""
        def rate(delta):
            z = np.array(y, dtype=float)
            z[1] = delta
            return self.steer(z, where, ref, w)
        return self.integrated(y, rate)

    def timing(self) -> dict:
        """The solves' median and worst wall time (s), their count and the fallbacks.

        Returns
        -------
        dict
        """
        t = np.asarray(self.solve_times)
        return {"solves": int(t.size), "median_s": float(np.median(t)) if t.size else float("nan"),
                "worst_s": float(t.max()) if t.size else float("nan"), "fallbacks": int(self.fallbacks)}
