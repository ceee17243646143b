"""Path following: hold a convoy on a plan's path, not its clock (spec §14), as reversing needs.

A :class:`PathFollower` drives a vehicle along a plan (flat or optimal) with feedback indexed by the plan's own
progress: at every instant it finds the point of the plan whose last axle is nearest the convoy's (searching
forward from the last one, so progress never runs backwards, and within one segment between direction changes,
where the path doubles back), takes the plan's state and inputs there as the
reference, and corrects the inputs by LQR gains of the field linearised along the plan
(:func:`ntrailer.plan.feedback.linearisation`, :func:`control.lqr`) at that point. The error has no along-path
part at the nearest point, so a convoy that falls behind (a heavier load, a slower start) is not pushed to catch
up with a clock; it follows the path, with the lateral offset, the heading and the joint angles corrected. With
a steered tractor the inputs are the traction and the steering rate (the angle eased off before the lock), with
a torque-steered B0 the traction and the yaw torque; both are clipped to the plan's limits.

:func:`follow` replays a plan in closed loop from an offset and with a model error (the simulated vehicle
heavier or lighter than the one the controller knows) and reports how far it strays and where it ends.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from .. import mechanics
from ..bodies import axles, headings, tractor_pose
from ..applied import Inputs, Schedule
from ..analysis.grip import MU_DRY_ASPHALT, grip, skid_speed_factor
from ..errors import field_error
from ..model import model
from ..parsing import moderate
from ..registry import load
from ..schema import inputs_of, vehicle_of
from ..simulation import simulate, time_grid
from ..units import netcdf_attrs, system_of
from .closed_loop import Loop
from .feedback import linearisation
from .sampled import sampled_run

__all__ = ["PathFollower", "LateralFollower", "follow", "plan_states", "CONTROL_PERIOD"]


def plan_states(ds) -> tuple[np.ndarray, np.ndarray]:
    """A plan's integrated states ``(T, n + 5)`` and inputs ``(T, 2)`` (a steered tractor's ``(s, delta, ...)`` and
    ``(F, deltadot)``), from its Trajectory.

    Parameters
    ----------
    ds : xarray.Dataset
        A plan (flat or optimal).

    Returns
    -------
    states, inputs : numpy.ndarray

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> [a.shape for a in plan_states(plan(sled, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=1.0, dt=0.5))]
    [(12, 5), (12, 2)]
    """
    return model(vehicle_of(ds)).rows(ds)


def scheduled_gains(gain, knots: int, speed: np.ndarray, way: np.ndarray, min_speed: float):
    """Gains at ``knots`` samples spread along a plan: ``gain(j)`` where the plan moves faster than ``min_speed``
    times its top speed; a slow knot takes the gain of the nearest fast one moving the same way (a forward gain
    held into a reversing stretch would destabilise it).

    Returns
    -------
    knots, gains : numpy.ndarray
        The samples and their gains (stacked along the first axis).

    Raises
    ------
    NTrailerError
        When ``min_speed`` leaves no sample to compute a gain at.
    """
    idx = np.unique(np.linspace(0, len(speed) - 1, knots).astype(int))
    fast = speed[idx] >= min_speed * max(float(speed.max()), 1e-300)
    if not np.any(fast):
        raise field_error("min_speed", min_speed, "a fraction of the plan's largest speed that some point reaches")
    gains = {int(j): gain(int(j)) for j in idx[fast]}
    good = np.array(sorted(gains))

    def held(j):
        same = good[way[good] == way[j]] if way[j] != 0 and np.any(way[good] == way[j]) else good
        return gains[int(same[np.argmin(np.abs(same - j))])]
    return idx, np.array([gains[int(j)] if int(j) in gains else held(j) for j in idx])


class PathFollower:
    """``(F, w_2)(t, y)``: a plan's inputs at the nearest point of its path, corrected by path-indexed LQR gains.

    Parameters
    ----------
    ds : xarray.Dataset
        The plan (flat or optimal).
    vehicle : Vehicle, optional
        The model the controller knows (default: the plan's).
    knots : int
        Points along the plan where the gains are computed (default 96).
    max_force, max_w2 : float, optional
        Clip the inputs (default: 1.5 times the plan's largest; a steered tractor's rate: its ``steer_rate_max``).
    min_speed : float
        Fraction of the plan's largest speed below which a knot's gain is replaced by the nearest faster one's
        (a convoy at rest cannot be steered sideways; default 0.2).
    lead : float
        The speed and traction references are taken this fraction of the plan ahead of the nearest point
        (default 0.03), so that a convoy at rest or behind is drawn along.
    q_shape : float
        The LQR weight on each joint angle's error (rad^-2; the lateral offset's is 10 per drawbar^2, the
        heading's 10).

    Raises
    ------
    NTrailerError
        When ``min_speed`` leaves no point of the plan to linearise at.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> p = plan(sled, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=1.0, dt=0.1)
    >>> k = PathFollower(p, knots=8)
    >>> Y, W = plan_states(p)
    >>> bool(np.allclose(k(2.0, Y[20]), W[20], atol=1e-9))      # on the plan: the plan's own inputs
    True
    """

    def __init__(self, ds, vehicle=None, *, knots: int = 96, max_force: float | None = None,
                 max_w2: float | None = None, min_speed: float = 0.2, lead: float = 0.03, q_shape: float = 10.0):
        import control

        self.vehicle = v = vehicle_of(ds) if vehicle is None else vehicle
        self.model = model(v)
        n = v.n
        self.Y, self.W = self.model.rows(ds)
        self.t = ds.time.values
        self.P = np.column_stack([ds.axle_x.values[:, -1], ds.axle_y.values[:, -1]])  # the last axle's path
        inp = inputs_of(ds)
        self.drag, self.axle_force = inp.get("axle_drag"), inp.get("axle_force")
        ell = float(np.mean(v.drawbar)) if n else 1.0
        Fref = max(float(np.max(np.abs(self.W[:, 0]))), 1e-3 * sum(v.mass))
        rate = self.model.rate_limit()  # a steering rate's bound is the vehicle's; a torque's, the plan's scale
        wref = rate or max(float(np.max(np.abs(self.W[:, 1]))), 0.1 * Fref * ell)
        self.max_force = 1.5 * Fref if max_force is None else float(max_force)
        self.max_w2 = (rate or 1.5 * wref) if max_w2 is None else float(max_w2)
        speed = np.abs(ds.u.values)
        Q = np.diag([1.0 / (ell * ell), 1.0] + [q_shape] * n + [10.0 / (ell * ell)] * 2 + [10.0])
        R = np.diag([0.1 / Fref**2, 0.1 / wref**2])

        def gain(j):  # LQR of the whole field linearised at the plan's sample j
            A, B = linearisation(v, self.Y[j], float(self.W[j, 0]), float(self.W[j, 1]), self.drag, self.axle_force)
            return control.lqr(A, B, Q, R)[0]
        self.knots, self.gains = scheduled_gains(gain, knots, speed, np.sign(ds.u.values), min_speed)
        self.index = 0  # progress along the plan (never runs backwards)
        # direction changes split the path into segments (it doubles back at a cusp): one is followed at a time,
        # the next taken up when the convoy reaches the end of the current one
        sign = np.sign(ds.axle_speed.values[:, -1])
        moving = np.flatnonzero(np.abs(ds.axle_speed.values[:, -1]) > 1e-3 * max(float(speed.max()), 1e-300))
        cuts = [0]
        if moving.size:
            s_m = sign[moving]
            flips = moving[1:][s_m[1:] != s_m[:-1]]
            cuts += [int(f) for f in flips]
        cuts.append(len(self.t) - 1)
        # a flip of sign that moves the last axle less than 2 % of the path (a speed that dithers about 0 at rest)
        # is not a direction change: its stretch joins the segment before it
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(self.P, axis=0).T))])
        kept = [0]
        for c in sorted(set(cuts))[1:]:
            if arc[c] - arc[kept[-1]] >= 0.02 * max(arc[-1], 1e-300) or c == len(self.t) - 1:
                kept.append(c)
        if len(kept) > 2 and arc[kept[-1]] - arc[kept[-2]] < 0.02 * max(arc[-1], 1e-300):
            kept.pop(-2)  # the last stretch too
        self.segments = kept
        self.segment = 0
        self.top_speed = max(float(np.max(np.abs(self.Y[:, 0]))), 1e-300)
        self.lead = max(1.0, lead * (len(self.t) - 1))  # samples ahead for the speed reference

    def nearest(self, p: np.ndarray, speed: float = math.inf) -> float:
        """The plan's sample index (fractional) whose last axle is nearest ``p``, searching forward from the last;
        the next segment is taken up near the current one's end, or where the convoy has come to rest past its
        middle (``speed``: B0's)."""
        seg_lo = self.segments[self.segment]
        seg_hi = self.segments[min(self.segment + 1, len(self.segments) - 1)]
        at_rest = abs(speed) < 0.02 * self.top_speed and self.index > (seg_lo + seg_hi) / 2
        if (self.index + self.lead >= seg_hi or at_rest) and self.segment + 2 < len(self.segments):  # the next
            self.segment += 1
            seg_hi = self.segments[self.segment + 1]
        lo = max(self.index - 2, self.segments[self.segment])
        hi = min(seg_hi, lo + max(20, len(self.P) // 10))
        seg = self.P[lo : hi + 1]
        d = seg[1:] - seg[:-1]
        L2 = np.maximum(np.sum(d * d, axis=1), 1e-300)
        s = np.clip(np.sum((p - seg[:-1]) * d, axis=1) / L2, 0.0, 1.0)
        foot = seg[:-1] + s[:, None] * d
        k = int(np.argmin(np.sum((foot - p) ** 2, axis=1))) if len(d) else 0
        where = lo + k + (float(s[k]) if len(d) else 0.0)
        self.index = max(self.index, int(where))
        return where

    def last_axle(self, y: np.ndarray) -> tuple[np.ndarray, float]:
        """The last axle's midpoint and heading for an engine state ``y`` (:func:`ntrailer.bodies.axles`)."""
        v, n = self.vehicle, self.vehicle.n
        H = headings(y[n + 4], np.asarray(y[2 : 2 + n], dtype=float))
        ax, ay = axles(y[n + 2], y[n + 3], H, np.asarray(v.drawbar), hitch_offset=np.asarray(v.hitch_offset))
        return np.array([ax[-1], ay[-1]], dtype=float), float(H[-1])

    def reference(self, where: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The plan's state, inputs and gain at a fractional sample index."""
        i = min(int(where), len(self.t) - 2)
        w = where - i
        y = (1 - w) * self.Y[i] + w * self.Y[i + 1]
        u = (1 - w) * self.W[i] + w * self.W[i + 1]
        kj = np.interp(where, self.knots, np.arange(len(self.knots)))
        j = min(int(kj), len(self.knots) - 2) if len(self.knots) > 1 else 0
        g = self.gains[j] if len(self.knots) == 1 else (1 - (kj - j)) * self.gains[j] + (kj - j) * self.gains[j + 1]
        return y, u, g

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        n = self.vehicle.n
        y = np.asarray(y, dtype=float)[: n + 5]
        p, _ = self.last_axle(y)
        where = self.nearest(p, y[0])
        ref, w, K = self.reference(where)
        # progress: the speed and the traction are the plan's a little ahead of the nearest point, so that a
        # convoy at rest (or behind) is drawn along the path rather than waiting for its reference to move
        end = float(self.segments[min(self.segment + 1, len(self.segments) - 1)])
        ahead, w_ahead, _ = self.reference(min(where + self.lead, end))  # never past a direction change
        ref[0], w = ahead[0], np.array([w_ahead[0], w[1]])
        e = y - ref
        e[-1] = (e[-1] + math.pi) % (2 * math.pi) - math.pi
        out = w - K @ e
        out[0] = float(np.clip(out[0], -self.max_force, self.max_force))
        out[1] = float(np.clip(out[1], -self.max_w2, self.max_w2))
        lock = self.model.lock()
        if lock is not None:  # ease the steering off before the lock: it reaches the lock and stays there, never past it
            room = (1 - 1e-3) * lock - abs(y[1])  # aim a hair inside: the integrator rounds
            if out[1] * y[1] > 0 and room < 0.05:
                out[1] *= max(room, 0.0) / 0.05
        return out


class LateralFollower(PathFollower):
    """A steered tractor's path following in the path's own coordinates (spec §13, §14), as the reversing
    literature does it (Ljungqvist et al., J. Field Robotics 2019): the lateral part and the speed apart.

    Given the front wheels' speed ``s`` and the steering angle, the shape's motion is kinematic (spec §13): per unit
    of distance the front wheels roll, ``d(alpha, x, y, theta)/dsigma = g(q, delta)`` whatever the forces. The
    error is taken at the plan's point nearest the last axle, in that point's frame: every joint angle's error, the
    last axle's lateral offset along the path's normal, and the last body's heading error, ``e`` (``n + 2``
    values). Along the path, holding the reference at the nearest point,

    ``de/dsigma = (g_alpha - r_alpha v, g_p . nu, g_theta_n - kappa v)``, ``v = g_p . tau / (1 - kappa e_lat)``,

    with ``tau, nu`` the plan's last body's heading and normal and ``r_alpha, kappa`` the plan's own rates per unit
    of the last axle's travel (``g`` at the plan's state over its ``g_p . tau``). Its Jacobians at ``e = 0``
    (central differences of the exact kinematic field, :func:`ntrailer.mechanics.vector_field`) give LQR gains per
    knot, for the direction the plan moves there (reversing: the unstable one); they are speed independent. The
    steering angle commanded is the plan's minus ``K e``; the rate that reaches it is a servo, ``k_servo`` times
    the difference plus the plan's rate, within the rate limit and eased off before the lock. Traction regulates
    the speed alone: the plan's force (scaled by the share of the plan's speed the convoy has) plus ``k_speed`` times
    the total mass times the speed error.

    Parameters
    ----------
    ds : xarray.Dataset
        The plan (flat or optimal) of a steered tractor.
    vehicle : Vehicle, optional
        The model the controller knows (default: the plan's).
    knots : int
        Points along the plan where the gains are computed (default 96).
    q_lateral, q_heading, q_shape, r_steer : float
        The LQR weights, per unit of distance travelled: the last axle's lateral offset (per drawbar^2; default
        0.3), its heading and each joint angle (rad^-2; 3 each), and the steering angle (rad^-2; 1): chosen so
        that neither the car and trailer nor the truck with dolly overshoots the offset it starts from.
    k_servo, k_speed : float
        The steering servo's and the speed loop's rates (per unit time).
    creep, k_end : float
        The speed asked for is the plan's at the nearest point, at least ``creep`` times the plan's top speed and
        at most ``k_end`` times the distance left to the segment's end (negative past it): the convoy starts from
        rest and stops at each segment's end (the goal, a direction change) whatever its mass, instead of
        following a clock.
    min_speed, lead : float
        As for :class:`PathFollower`.

    Raises
    ------
    NTrailerError
        A vehicle without a wheelbase (:class:`PathFollower` follows those), or a ``min_speed`` that leaves no
        point of the plan to linearise at.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> car = Vehicle(mass=[1.0], inertia=[0.5], wheelbase=1.0)
    >>> p = plan(car, Waypoints([[0.0, 0.0], [6.0, 0.0]]), speed=1.0, dt=0.1)
    >>> k = LateralFollower(p, knots=8)
    >>> Y, W = plan_states(p)
    >>> bool(np.allclose(k(3.0, Y[30]), W[30], atol=1e-9))      # on the plan: the plan's own inputs
    True
    """

    def __init__(self, ds, vehicle=None, *, knots: int = 96, q_lateral: float = 0.3, q_heading: float = 3.0,
                 q_shape: float = 3.0, r_steer: float = 1.0, k_servo: float = 5.0, k_speed: float = 1.0,
                 creep: float = 0.1, k_end: float = 1.0, min_speed: float = 0.2, lead: float = 0.03) -> None:
        super().__init__(ds, vehicle, knots=3, min_speed=min_speed, lead=lead)  # the segments, nearest point, limits
        v, n = self.vehicle, self.vehicle.n
        if self.model.form != "steered":
            raise field_error("vehicle", v, "a steered tractor (a wheelbase): LateralFollower steers its front axle")
        self.p = mechanics.parameters(v)
        self.k_servo, self.k_speed, self.mass = float(k_servo), float(k_speed), float(sum(v.mass))
        self.ell = float(np.mean(v.drawbar)) if n else v.wheelbase
        self.Q = np.diag([q_shape] * n + [q_lateral / (self.ell * self.ell), q_heading])
        self.R = np.array([[r_steer]])
        self.knots, self.gains = scheduled_gains(self.gain, knots, np.abs(self.Y[:, 0]), np.sign(self.Y[:, 0]),
                                                 min_speed)
        self.arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(self.P, axis=0).T))])  # the last axle's travel
        self.creep = creep * self.top_speed
        self.k_end = float(k_end)
        self.clock: float | None = None  # the last command's time, and the time since the one before (a servo's)
        self.step = 0.0
        self.commanded: float | None = None  # the angle asked of a servo, integrated from a rate law's rates

    def gain(self, j: int) -> np.ndarray:
        """The LQR gain of the path-coordinate error dynamics at the plan's sample ``j`` (weights ``Q``, ``R``)."""
        import control

        A, B = self.jacobians(j)
        return control.lqr(A, B, self.Q, self.R)[0][0]

    # -- the geometry (ntrailer.bodies): a state from the last axle's pose and the shape --
    def state_at(self, p_n: np.ndarray, theta_n: float, alpha: np.ndarray) -> np.ndarray:
        """``(alpha, x, y, theta)`` of the convoy whose last axle is at ``p_n`` with heading ``theta_n``: B0's axle
        lies where the hitch recursion from B0's own axle puts the last one, moved onto ``p_n``."""
        v = self.vehicle
        pose = tractor_pose(p_n[0], p_n[1], theta_n, alpha, v.drawbar, v.hitch_offset)
        return np.concatenate([alpha, pose])

    def kinematics(self, q: np.ndarray, delta: float, way: float) -> np.ndarray:
        """``d(alpha, x, y, theta)/dsigma`` per unit of the front wheels' travel in direction ``way`` (spec §13)."""
        n = self.vehicle.n
        y = np.concatenate([[way, delta], q])
        return mechanics.vector_field(y, self.p, wheelbase=self.vehicle.wheelbase, steer_rate=0.0)[2 : n + 5]

    def error_rate(self, j: int, e: np.ndarray, delta: float) -> np.ndarray:
        """``de/dsigma`` at the plan's sample ``j`` (its reference held there) for the error ``e`` and angle."""
        n, ref = self.vehicle.n, self.Y[j]
        way = 1.0 if ref[0] >= 0 else -1.0
        p_ref, th_ref = self.last_axle(ref)
        tau, nu = np.array([math.cos(th_ref), math.sin(th_ref)]), np.array([-math.sin(th_ref), math.cos(th_ref)])
        g0 = self.kinematics(ref[2:], float(ref[1]), way)
        rates0 = self.rates(g0, ref)
        q = self.state_at(p_ref + e[n] * nu, th_ref + e[n + 1], ref[2 : 2 + n] + e[:n])
        g = self.kinematics(q, delta, way)
        dp, dth = self.rates(g, np.concatenate([[0.0, 0.0], q]))
        kappa = rates0[1] / (rates0[0] @ tau)
        along = (dp @ tau) / (1.0 - kappa * e[n])
        r_alpha = g0[:n] / (rates0[0] @ tau)
        return np.concatenate([g[:n] - r_alpha * along, [dp @ nu, dth - kappa * along]])

    def rates(self, g: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
        """The last axle's velocity and heading rate from the field's ``g`` at state ``y`` (the chain's motion)."""
        n, h = self.vehicle.n, 1e-7
        y1 = np.array(y, dtype=float)
        y1[2 : n + 5] = y1[2 : n + 5] + h * g
        (p0, t0), (p1, t1) = self.last_axle(y), self.last_axle(y1)
        return (p1 - p0) / h, (t1 - t0) / h

    def jacobians(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        n, h = self.vehicle.n, 1e-6
        d0 = float(self.Y[j, 1])
        A = np.zeros((n + 2, n + 2))
        for k in range(n + 2):
            e = np.zeros(n + 2)
            e[k] = h
            A[:, k] = (self.error_rate(j, e, d0) - self.error_rate(j, -e, d0)) / (2 * h)
        B = ((self.error_rate(j, np.zeros(n + 2), d0 + h) - self.error_rate(j, np.zeros(n + 2), d0 - h)) / (2 * h))
        return A, B[:, None]

    def steer(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray) -> float:
        """The steering rate at state ``y``, the plan's nearest point ``where`` (its state ``ref``, inputs ``w``):
        the plan's rate and a servo to the LQR's angle ``ref_delta - K e`` (within the lock), that is ``k_servo``
        times the way left to :meth:`lqr_angle`."""
        return self.k_servo * (self.lqr_angle(y, where, ref, w) - float(y[1]))

    def aim(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray) -> float:
        """The steering angle to ask a steering servo for (:meth:`command`): :meth:`lqr_angle`."""
        return self.lqr_angle(y, where, ref, w)

    def lqr_angle(self, y: np.ndarray, where: float, ref: np.ndarray, w: np.ndarray) -> float:
        """The angle the LQR servos towards: ``ref_delta - K e`` within the lock, plus the plan's rate times the
        servo's time ``1 / k_servo`` (so that a servo of that time follows the plan's turning without lagging)."""
        n = self.vehicle.n
        p, th = self.last_axle(y)
        kj = np.interp(where, self.knots, np.arange(len(self.knots)))
        j = min(int(kj), len(self.knots) - 2)
        K = (1 - (kj - j)) * self.gains[j] + (kj - j) * self.gains[j + 1]
        p_ref, th_ref = self.last_axle(ref)
        nu = np.array([-math.sin(th_ref), math.cos(th_ref)])
        e = np.concatenate([y[2 : 2 + n] - ref[2 : 2 + n], [(p - p_ref) @ nu,
                                                              (th - th_ref + math.pi) % (2 * math.pi) - math.pi]])
        lock = (1 - 1e-3) * self.vehicle.steer_max
        target = float(np.clip(ref[1] - K @ e, -lock, lock))
        return target + float(w[1]) / self.k_servo

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        return self.inputs(y, angle=False)

    def command(self, t: float, y: np.ndarray) -> np.ndarray:
        """The traction and the steering **angle** to ask a steering servo for
        (:class:`ntrailer.plan.closed_loop.Steering`), in place of the rate: the angle this law's own servo turns
        towards (:meth:`aim`), within the lock. The servo's loop then closes on the wheels, not on the readings.

        Examples
        --------
        >>> from ntrailer import Vehicle
        >>> from ntrailer.plan import Waypoints, plan
        >>> car = Vehicle(mass=[1.0], inertia=[0.5], wheelbase=1.0)
        >>> p = plan(car, Waypoints([[0.0, 0.0], [6.0, 0.0]]), speed=1.0, dt=0.1)
        >>> Y, W = plan_states(p)
        >>> bool(np.allclose(LateralFollower(p, knots=8).command(3.0, Y[30]), [W[30, 0], Y[30, 1]], atol=1e-9))
        True
        """
        self.step = 0.0 if self.clock is None else max(float(t) - self.clock, 0.0)
        self.clock = float(t)
        return self.inputs(y, angle=True)

    def integrated(self, y: np.ndarray, rate) -> float:
        """The angle a law of the steering **rate** asks a servo for: its commanded angle (from the state's at the
        first command) moved on by the rate ``rate(delta)`` over the time since the last command, within the lock,
        led by the servo's time ``1 / k_servo``. The rate is taken at the commanded angle, not the read one: the
        servo's lag and the readings' delay stay out of the law's loop."""
        lock = (1 - 1e-3) * self.vehicle.steer_max
        if self.commanded is None:
            self.commanded = float(y[1])
        r = float(rate(self.commanded))
        self.commanded = float(np.clip(self.commanded + r * self.step, -lock, lock))
        return self.commanded + r / self.k_servo

    def inputs(self, y: np.ndarray, angle: bool) -> np.ndarray:
        """The traction and the steering rate (``angle``: the steering angle) at the state ``y``."""
        v, n = self.vehicle, self.vehicle.n
        y = np.asarray(y, dtype=float)[: n + 5]
        p, th = self.last_axle(y)
        where = self.nearest(p, y[0])
        ref, w, _ = self.reference(where)
        lock = (1 - 1e-3) * v.steer_max
        if angle:
            second = float(np.clip(self.aim(y, where, ref, w), -lock, lock))
        else:
            second = float(np.clip(self.steer(y, where, ref, w), -self.max_w2, self.max_w2))
            room = lock - abs(y[1])
            if second * y[1] > 0 and room < 0.05:  # ease off before the lock: reach it, never pass it
                second *= max(room, 0.0) / 0.05
        lo, hi = self.segments[self.segment], self.segments[min(self.segment + 1, len(self.segments) - 1)]
        way = 1.0 if self.Y[(lo + hi) // 2, 0] >= 0 else -1.0  # the segment's direction
        left = float(self.arc[hi] - np.interp(where, np.arange(len(self.arc)), self.arc))
        if where >= hi - 1e-6 and hi > lo:  # at the segment's end or past it: the signed distance back to it
            d = self.P[hi] - self.P[max(hi - 1, lo)]
            left = float((self.P[hi] - p) @ d / max(float(np.hypot(*d)), 1e-300))
        want = way * min(max(abs(float(ref[0])), self.creep), self.k_end * left)
        # the plan's force as far as the convoy moves as the plan does there (none once it is at rest: the plan's
        # last braking would push a stopped convoy on), and the speed loop
        share = float(np.clip(y[0] * ref[0] / max(ref[0] ** 2, (0.05 * self.top_speed) ** 2), 0.0, 1.0))  # continuous
        force = share * w[0] + self.k_speed * self.mass * (want - y[0])
        return np.array([float(np.clip(force, -self.max_force, self.max_force)), second])


def _add_loop(run, loop: Loop, n: int) -> None:
    """The controller's readings and commands into the run (the last sample repeats the one before: the law is not
    called at the run's end)."""
    rec = loop.record()
    seen, asked = (np.concatenate([a, a[-1:]]) if len(a) else a for a in (rec["seen"], rec["asked"]))
    system = system_of(run)
    quantity = {"x": "length", "y": "length", "theta": "angle"}
    for name, col in (("x", n + 2), ("y", n + 3), ("theta", n + 4)):
        run[f"seen_{name}"] = (("time",), seen[:, col], {"long_name": f"B0's {name} as the sensors report it",
                                                          **netcdf_attrs(quantity[name], system)})
    if n:
        run["seen_alpha"] = (("time", "trailer"), seen[:, 2 : 2 + n], {"long_name": "the articulation angles as the "
                                                                     "sensors report them", "units": "rad"})
    if "deviation" in rec:  # the joints were estimated: the filter's own standard deviation of each
        dev = rec["deviation"]
        run["alpha_deviation"] = (("time", "trailer"), np.concatenate([dev, dev[-1:]]) if len(dev) else dev, {
            "long_name": "the estimator's standard deviation of each articulation angle", "units": "rad"})
    run["commanded_force"] = (("time",), asked[:, 0], {"long_name": "the traction the controller asked for",
                                                       **netcdf_attrs("force", system)})
    if loop.servo:  # a steering servo: the controller asks for an angle
        run["commanded_steer"] = (("time",), asked[:, 1], {"long_name": "the steering angle the controller asked "
                                                           "the servo for", "units": "rad"})
    else:
        run["commanded_second"] = (("time",), asked[:, 1], {
            "long_name": "the steering rate (or yaw torque) the controller asked for",
            **netcdf_attrs("angular_rate" if "wheelbase" in run.attrs else "torque", system)})
    s, (a, b) = loop.sensors, loop.actuators
    run.attrs["loop"] = json.dumps({"period": loop.period, "sensors": dataclasses.asdict(s),
                                    "traction": dataclasses.asdict(a), "steering": dataclasses.asdict(b),
                                    "servo": loop.servo, "predict": loop.predict})


#: A real truck's controller period (s): 20 Hz, the default of a closed loop through sensors or actuators.
CONTROL_PERIOD = 0.05

#: The path follower of each dynamic form: a steered tractor's lateral part in path coordinates, a torque-steered
#: B0's both inputs by LQR.
FOLLOWERS = {"steered": LateralFollower, "torque-steered": PathFollower}


def follow(ds, *, offset: float = 0.0, model_error: float = 0.0, duration: float | None = None,
           dt: float | None = None, feedback: bool = True, knots: int = 96, sensors=None, traction=None,
           steering=None, geometry_error: float = 0.0, seed: int = 0, mu: float | None = MU_DRY_ASPHALT,
           follower: str = "lqr", horizon: float | None = None, predict: bool = False, solver: str = "ipopt"):
    """Replay a plan with path following: from ``offset`` to the left of its start, the simulated vehicle's masses
    and inertias ``1 + model_error`` times the plan's (the controller knows the plan's).

    Parameters
    ----------
    ds : xarray.Dataset
        A plan (flat or optimal).
    offset : float
        The whole convoy moved this far to the left of the plan's start (negative: right).
    model_error : float
        Relative error of every body's mass and inertia in the simulated vehicle (0.2: 20 % heavier).
    duration : float, optional
        How long to run (default: the plan's duration times 1.25, room to finish when behind).
    dt : float, optional
        Sample spacing, and the controller's period: it reads the state at each sample and holds its traction and
        steering (or torque) until the next, as a digital controller does (:func:`ntrailer.plan.sampled.sampled_run`).
        Default: through sensors or actuators, an SI vehicle's controller runs at 20 Hz (:data:`CONTROL_PERIOD`);
        otherwise the plan's sample spacing.
    feedback : bool
        Path following (default); False replays the plan's inputs open loop for comparison.
    knots : int
        As for :class:`PathFollower`.
    follower : {'lqr', 'nmpc', 'rate-lqr'}
        The path follower: the LQR of the plan's linearisation (default), or (a steered tractor) the NMPC on the
        kinematic model, :class:`ntrailer.plan.predictive.PredictiveFollower` (its solve times in
        ``attrs["nmpc"]``), or the LQR with the steering angle as a state and its rate as the input,
        :class:`ntrailer.plan.rate_lqr.RateFollower`.
    horizon : float, optional
        The NMPC's horizon (length of B0's travel; default the convoy's length).
    solver : {'ipopt', 'fatrop'}
        The NMPC's NLP solver (:class:`ntrailer.plan.predictive.PredictiveFollower`).
    sensors : ntrailer.plan.closed_loop.Sensors, optional
        What the controller reads: noise and delay (default: the exact state, at once).
    traction : ntrailer.plan.closed_loop.Actuator, optional
        The traction's delay, lag and limit (default: delivered at once, as commanded).
    steering : ntrailer.plan.closed_loop.Actuator or ntrailer.plan.closed_loop.Steering, optional
        The steering rate's (a torque-steered B0: the yaw torque's) delay, lag and limit, or a steered tractor's
        steering servo, which the follower asks for an angle (default: the rate delivered at once, as commanded).
    predict : bool
        The controller carries each reading forward through the sensors' and the servo's delays by the kinematic
        model and the commands in flight (a Smith predictor, :meth:`ntrailer.plan.closed_loop.Loop.ahead`);
        needs a steering servo.
    geometry_error : float
        The simulated vehicle's centres of mass, drawbars and hitch offsets each drawn uniformly within this share
        of the plan's (0.2: +-20 %; a zero stays zero), seeded by ``seed``; the controller knows the plan's.
    seed : int
        The geometry's draw.
    mu : float or None
        The tyre-road friction coefficient of the grip check (default 0.8, dry asphalt; None: no check): every
        axle's side force against ``mu`` times its static load at every sample (:func:`ntrailer.analysis.grip.grip`).

    Returns
    -------
    xarray.Dataset
        The simulated Trajectory with ``path_deviation(time)``, the last axle's distance from the plan's path;
        ``attrs``: ``max_path_deviation``, ``final_position_error`` and ``final_heading_error`` (the last axle's,
        against the plan's end), ``feedback``, ``offset``, ``model_error``. With sensors or actuators also what the
        controller saw (``seen_x``, ``seen_y``, ``seen_theta``, ``seen_alpha``) and commanded
        (``commanded_force``, ``commanded_second``) at each sample, and ``attrs["loop"]`` naming every setting.
        With ``mu``: ``lateral_force``, ``utilisation(time, body)`` (1: the grip's limit; ``front_utilisation`` for
        a steered tractor's front axle), ``attrs["mu"]``, ``attrs["max_utilisation"]`` and ``attrs["first_skid"]``
        (JSON: when, which axle, how far over; null when no axle skids), ``attrs["skid_speed_factor"]`` (how many
        times faster the same maneuver would first skid: :func:`ntrailer.analysis.grip.skid_speed_factor`).

    Raises
    ------
    NTrailerError
        A non-finite offset, a model error at or below -1, a geometry error outside [0, 1), sensors or actuators
        without feedback, ``predict`` without a steering servo.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> r = follow(plan(sled, Waypoints([[0.0, 0.0], [8.0, 0.0]]), speed=1.0, dt=0.1), offset=0.1, model_error=0.2)
    >>> bool(r.attrs["final_position_error"] < 0.15), bool(r.attrs["max_path_deviation"] <= 0.1 + 1e-9)
    (True, True)
    """
    offset = moderate("offset", offset, lower=False)
    model_error = moderate("model_error", model_error, lower=False)
    if not model_error > -1:
        raise field_error("model_error", model_error, "> -1 (the relative error of the masses and inertias)")
    v = vehicle_of(ds)
    Y, W = plan_states(ds)
    n = v.n
    true = v.replace(mass=[m * (1 + model_error) for m in v.mass], inertia=[J * (1 + model_error) for J in v.inertia])
    share = moderate("geometry_error", geometry_error, lower=False)
    if not 0 <= share < 1:
        raise field_error("geometry_error", geometry_error, "in [0, 1) (the share each length may be off by)")
    if share:
        rng = np.random.default_rng(seed)
        drawn = {k: [float(x) * (1 + share * rng.uniform(-1.0, 1.0)) for x in getattr(v, k)]
                 for k in ("com", "drawbar", "hitch_offset")}
        true = true.replace(**drawn)
    T = float(ds.time.values[-1])
    duration = 1.25 * T if duration is None else moderate("duration", duration)
    looped = sensors is not None or traction is not None or steering is not None
    if dt is None:  # a real truck's controller runs at its own rate (20 Hz); an exact replay at the plan's samples
        dt = CONTROL_PERIOD if looped and system_of(ds) == "SI" else float(ds.time.values[1] - ds.time.values[0])
    inp = inputs_of(ds)
    form = model(v)
    second = form.inputs[1]
    z0 = np.array(Y[0], dtype=float)
    z0[n + 2] -= offset * math.sin(z0[n + 4])
    z0[n + 3] += offset * math.cos(z0[n + 4])
    start = form.state(z0)
    times = time_grid(n, duration, dt)  # simulate's own samples, and its bound on them
    passive = {"axle_drag": inp.get("axle_drag"), "axle_force": inp.get("axle_force")}
    loop = None
    if feedback:  # a steered tractor: the lateral part in path coordinates; a torque-steered B0: both inputs by LQR
        kind = load("follower", follower)  # (the registry: the NMPC's module builds on this one)
        if follower == "nmpc":  # (a steered tractor's, as the rate LQR's: they refuse any other)
            law = predictive = kind(ds, v, knots=knots, horizon=horizon, solver=solver)
        elif follower == "lqr":
            law, predictive = FOLLOWERS[form.form](ds, v, knots=knots), None
        else:
            law, predictive = kind(ds, v, knots=knots), None
        if predict and steering is None:
            raise field_error("predict", predict, "False without a steering servo (steering=Steering(...)): the "
                              "prediction turns the wheels as the servo does")
        if looped:
            loop = law = Loop(law, n, dt, sensors=sensors, traction=traction, second=steering, lock=form.lock(),
                              vehicle=v, plant=true, predict=predict)
        run = sampled_run(true, start, law, times, passive=passive, tol=1e-10, name="path follower",
                          lateral_forces=mu is not None)
        if loop is not None:
            _add_loop(run, loop, n)
        if predictive is not None:
            run.attrs["nmpc"] = json.dumps(predictive.timing() | {"horizon": predictive.horizon,
                                                                  "steps": predictive.steps})
    elif looped:
        raise field_error("sensors", sensors, "none without feedback (the open-loop replay reads no sensor)")
    else:  # the plan's inputs as the schedules they are (linear between samples), ramped to none after its end
        t = np.append(ds.time.values, ds.time.values[-1] + dt)
        inputs = Inputs(force=Schedule(tuple(t), tuple(np.append(W[:, 0], 0.0))),
                        **{second: Schedule(tuple(t), tuple(np.append(W[:, 1], 0.0)))}, **passive)
        run = simulate(true, start, duration, dt=dt, engine="auto", tol=1e-10, inputs=inputs,
                       lateral_forces=mu is not None)
    P = np.column_stack([ds.axle_x.values[:, -1], ds.axle_y.values[:, -1]])
    Q = np.column_stack([run.axle_x.values[:, -1], run.axle_y.values[:, -1]])
    d = P[1:] - P[:-1]
    L2 = np.maximum(np.sum(d * d, axis=1), 1e-300)

    def distance(q):
        s = np.clip(np.sum((q - P[:-1]) * d, axis=1) / L2, 0.0, 1.0)
        return float(np.sqrt(np.min(np.sum((P[:-1] + s[:, None] * d - q) ** 2, axis=1))))
    dev = np.array([distance(q) for q in Q])
    run["path_deviation"] = (("time",), dev, {"long_name": "distance of the last axle from the plan's path",
                                              **netcdf_attrs("length", system_of(run))})
    end = float(ds.heading.values[-1, -1])
    run.attrs.update(max_path_deviation=float(dev.max()), final_position_error=float(np.hypot(*(Q[-1] - P[-1]))),
                     final_heading_error=float(abs((run.heading.values[-1, -1] - end + math.pi) % (2 * math.pi)
                                                   - math.pi)),
                     feedback="path" if feedback else "none", follower=follower if feedback else "none",
                     offset=offset, model_error=model_error,
                     geometry_error=share, plant=json.dumps({k: list(getattr(true, k)) for k in (
                         "mass", "inertia", "com", "drawbar", "hitch_offset")}),
                     plan=json.dumps({"duration": T}))
    if mu is not None:  # how much of each axle's grip the run uses, and where it would skid
        g = grip(run, mu)
        for name in ("utilisation", "front_utilisation"):
            if name in g:
                run[name] = g[name]
        run.attrs.update(mu=float(mu), max_utilisation=float(g.attrs["max_utilisation"]),
                         first_skid=g.attrs["first_skid"])
        if math.isfinite(skid_speed_factor(g)):  # (nothing pressing sideways: no factor)
            run.attrs["skid_speed_factor"] = skid_speed_factor(g)
    return run
