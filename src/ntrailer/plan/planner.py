"""The flat planner (spec §12): a path and a time law in, the whole motion and the forces that make it out.

:func:`plan` builds a :class:`Motion` (the flat chain, :mod:`ntrailer.plan.flat`), samples it and labels it
as a Trajectory (:mod:`ntrailer.schema`); :func:`motion_of` rebuilds the motion of a saved plan, and
:func:`summarize` reports on it. The replay is :mod:`ntrailer.plan.playback`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import NTrailerError, field_error
from ..parsing import real
from ..records import Record
from . import flat
from .maneuvers import from_description
from .paths import Curve, Path, Waypoints
from .limits import JACKKNIFE_MARGIN, Limits, check_limits, refuse
from .timing import TimeLaw, time_law
from .. import mechanics
from ..applied import Constant, Inputs, drag_force_arrays
from ..schema import inputs_of, trajectory, vehicle_of
from ..simulation import time_grid
from ..units import system_of, unit
from ..model import model
from ..vehicle import Vehicle

__all__ = ["plan", "motion", "motion_of", "Motion", "PlanSummary", "summarize", "DIRECTIONS", "MAX_PLAN_N",
           "plan_cost", "steering"]

DIRECTIONS = {"forward": 1, "reverse": -1}


def _direction(direction: Any, path: Path) -> int:
    if direction is None:
        return path.direction
    if direction not in DIRECTIONS:
        raise field_error("direction", direction, "forward or reverse")
    return DIRECTIONS[direction]


def _passive(inputs, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Drag and axle forces ``(n + 1,)`` from ``inputs`` (the traction and torque are what a plan finds)."""
    if inputs is None:
        return None, None
    if not isinstance(inputs, Inputs):
        raise field_error("inputs", inputs, "a ntrailer.Inputs (its axle_drag and axle_force)")
    for name in ("force", "torque"):
        s = getattr(inputs, name)
        if not (isinstance(s, Constant) and s.value == 0):
            raise NTrailerError(f"`inputs.{name}` is what a plan finds (inverse dynamics); give only axle_drag "
                                "and axle_force", field=f"inputs.{name}", value=inputs.to_dict()[name],
                                allowed="0 (not given)")
    inputs = inputs.for_vehicle(n)
    c, f = drag_force_arrays(inputs, n)
    return (None if inputs.axle_drag is None else c), (None if inputs.axle_force is None else f)


@dataclass(frozen=True, eq=False)
class Motion:
    """The planned motion of ``vehicle`` along ``path`` with ``law``; evaluates at any times.

    Built by :func:`plan`; :meth:`at` gives every quantity of the motion at given times exactly (no
    interpolation between samples): the plan's samples, and the nodes of the interpolants through which
    :func:`~ntrailer.plan.playback.replay` hands the inputs to an integrator.

    Parameters
    ----------
    vehicle : Vehicle
        An on-axle convoy.
    path : Path
        The last axle's path (prepared for ``vehicle.n``).
    law : TimeLaw
        The arc length over time.
    direction : int
        ``+1`` forward, ``-1`` reversing.
    arc : ArcLength
        The path's arc length and its inverse.
    drag, axle_force : array, optional
        Passive forces (``n + 1`` each).

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> sleigh = Vehicle(mass=[1.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> mo = motion(sleigh, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=1.0, ramp=0.0)
    >>> o = mo.at(np.array([1.0]))
    >>> o["points"][0, 0].round(12).tolist(), o["u"].round(12).tolist()     # at constant speed 1
    ([1.0, 0.0], [1.0])
    """

    vehicle: Any
    path: Path
    law: TimeLaw
    direction: int
    arc: flat.ArcLength
    drag: Any = None
    axle_force: Any = None

    def at(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """Every quantity of the motion at ``times``: ``sigma``, ``s``, the chain's arrays (:func:`~ntrailer.plan.flat.chain`),
        ``u, omega, udot, omegadot`` and the inputs ``force, torque``."""
        v, n = self.vehicle, self.vehicle.n
        t = np.atleast_1d(np.asarray(times, dtype=float))
        s, sd, sdd = self.law(t)
        sigma = self.arc.inverse(s)
        D = self.path.derivatives(sigma, n + 3)
        out = flat.chain(D, v.drawbar, self.direction)
        rho = np.hypot(D[1, :, 0], D[1, :, 1])
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a cusp (rho = 0): check() names it
            drho = np.sum(D[1] * D[2], -1) / rho
            sig_d = sd / rho
            sig_dd = (sdd - drho * sig_d**2) / rho
            out.update(sigma=sigma, s=s, time=t)
            out["u"], out["omega"] = out["g"] * sig_d, out["kappa"] * sig_d
            out["udot"] = out["dg"] * sig_d**2 + out["g"] * sig_dd
            out["omegadot"] = out["dkappa"] * sig_d**2 + out["kappa"] * sig_dd
            out["force"], out["torque"] = flat.inverse_dynamics(v, out["alpha"], out["u"], out["omega"], out["udot"],
                                                                out["omegadot"], self.drag, self.axle_force)
            if v.steered:
                out.update(steering(v, out, sig_d))
        return out

    def check(self, out: dict[str, np.ndarray], margin: float | None) -> None:
        """Raise where the plan is impossible: a cusp, a jack-knife, a non-finite value (naming time and body)."""
        n, t = self.vehicle.n, out["time"]
        rates = out["rates"]
        scale = self.arc.length
        bad = ~np.isfinite(out["force"]) | ~np.isfinite(out["torque"]) | ~np.all(np.isfinite(out["alpha"]), -1)
        cusp = rates < 1e-9 * scale
        if np.any(cusp):
            j, k = np.argwhere(cusp)[0]
            raise NTrailerError(f"the plan is impossible: B{k}'s path has a cusp (its speed along the path "
                                f"vanishes) at t = {t[j]:.6g}, {out['s'][j]:.6g} of {scale:.6g} along the path",
                                field="path", value=float(t[j]), allowed="a regular path (no cusp)")
        # a cusp between samples: the last axle's heading turns by more than 3 pi / 4 from one sample to the next
        # (a path that reverses, e.g. waypoints (0,0), (10,0), (5,0): its speed along the path vanishes in between).
        # Only the given path can have one: each body ahead moves at |p_{k-1}'|^2 = |p_k'|^2 + d_k^2 theta_k'^2 >= |p_k'|^2,
        # so a body ahead that swings fast between two samples is motion, not a cusp
        heads = out["theta"] - np.sum(out["alpha"], -1)
        turn = np.abs(np.angle(np.exp(1j * np.diff(heads)))) if len(t) > 1 else np.zeros(0)
        flip = turn > 0.75 * math.pi
        if np.any(flip):
            j, k = int(np.argmax(flip)), n
            x, y = out["points"][j, k]
            raise NTrailerError(f"the plan is impossible: B{k}'s path reverses (a cusp) between t = {t[j]:.6g} and "
                                f"t = {t[j + 1]:.6g}, near ({x:.6g}, {y:.6g}), {out['s'][j]:.6g} of {scale:.6g} along "
                                "the path; a direction change is two plans (one forward, one reversing)",
                                field="path", value=float(t[j]), allowed="a path that does not reverse")
        limit = 0.5 * math.pi - (margin or 0.0)
        over = (np.abs(out["alpha"]) >= limit) if n else np.zeros((len(t), 0), bool)
        if np.any(over) or np.any(bad):
            j = int(np.argmax(np.any(over, -1) | bad))
            k = int(np.argmax(over[j])) + 1 if n and np.any(over[j]) else 0
            what = (f"|alpha_{k}| = {abs(out['alpha'][j, k - 1]):.6g} reaches pi/2 - margin = {limit:.6g}" if k else
                    "the motion is singular there (a non-finite value)")
            raise NTrailerError(f"the plan is impossible: the convoy jack-knifes at t = {t[j]:.6g} ({out['s'][j]:.6g} "
                                f"of {scale:.6g} along the path), body B{k}: {what}; the path turns too tightly "
                                "for the drawbars", field="path", value=float(t[j]),
                                allowed=f"|alpha_k| < {limit:.6g}")

    def state(self, t: float = 0.0):
        """The convoy's :class:`~ntrailer.State` at time ``t`` (a steered tractor's: ``s`` and ``steer``)."""
        o = self.at(np.array([t]))
        x, y = o["points"][0, 0]
        form = model(self.vehicle)
        return form.state([*(o[k][0] for k in form.speeds), *o["alpha"][0], x, y, o["theta"][0]])

    def describe(self) -> dict[str, Any]:
        return {"path": self.path.describe(), "direction": "forward" if self.direction > 0 else "reverse",
                "length": self.arc.length, "duration": self.law.duration, "ramp": self.law.ramp,
                "speed": self.law.speed}


def steering(vehicle, out: dict[str, np.ndarray], sig_d: np.ndarray) -> dict[str, np.ndarray]:
    """A steered tractor's inputs along a flat plan (spec §13): ``delta = arctan(L kappa_0)``, its rate, the front
    wheels' speed ``s = u / cos(delta)`` and the one traction ``F = w^T (MM vdot + h - Q_passive) / cos(delta)``.

    ``kappa_0`` is B0's path's curvature from the geometry (``dtheta_0 / dsigma`` over ``|dp_0 / dsigma|``,
    signed), defined at rest too; ``(F, tau)`` in ``out`` are the torque-steered B0's generalized forces
    ``MM vdot + h - Q_passive``, so the steered traction is ``F + tau tan(delta) / L`` (the rest is the front
    axle's side force).

    Parameters
    ----------
    vehicle : Vehicle
        A steered tractor.
    out : dict
        :meth:`Motion.at`'s arrays: ``g, dg, kappa, dkappa`` (the chain's ``du/dsigma``-like factors), ``u``,
        ``force``, ``torque``.
    sig_d : numpy.ndarray
        ``dsigma / dt``.

    Returns
    -------
    dict
        ``steer``, ``steer_rate``, ``front_speed`` and ``force`` (the steered traction), with ``torque`` 0.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> car = Vehicle(mass=[1.0], inertia=[0.5], wheelbase=2.0)
    >>> o = {"g": np.array([1.0]), "dg": np.array([0.0]), "kappa": np.array([0.5]), "dkappa": np.array([0.0]),
    ...      "u": np.array([1.0]), "force": np.array([0.0]), "torque": np.array([0.0])}
    >>> round(float(steering(car, o, np.array([1.0]))["steer"][0]), 12) == round(np.pi / 4, 12)   # L kappa = 1
    True
    """
    L, g, dg, k, dk = vehicle.wheelbase, out["g"], out["dg"], out["kappa"], out["dkappa"]
    delta = np.arctan2(L * k * np.sign(g), np.abs(g))  # arctan(L kappa / g): tan(delta) = L omega / u
    rate = L * (dk * g - k * dg) * sig_d / (g * g + (L * k) ** 2)
    return {"steer": delta, "steer_rate": rate, "front_speed": out["u"] / np.cos(delta),
            "force": out["force"] + out["torque"] * np.tan(delta) / L, "torque": np.zeros_like(out["force"])}


#: The longest convoy the flat planner takes: its compiled chain grows as n^3 (n + 3 derivatives of the path
#: through n steps): n = 12 plans in about 7 s and 0.7 GB, n = 16 in 12 s and 1.0 GB on a 2-core machine.
MAX_PLAN_N = 24


def plan_cost(n: int) -> tuple[float, float]:
    """A prediction of a flat plan's cost for ``n`` trailers, ``(seconds, GiB)`` on a 2-core machine, fitted to
    measurements at n = 4..16 (the chain's compile dominates: about n^2.5 in time, n^2 in memory).

    Parameters
    ----------
    n : int

    Returns
    -------
    seconds, gib : float

    Examples
    --------
    >>> [round(x, 1) for x in plan_cost(16)]
    [12.0, 1.0]
    """
    return 3.0 + 9.0 * (n / 16) ** 2.5, 0.45 + 0.55 * (n / 16) ** 2


def _on_axle(vehicle) -> None:
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a ntrailer.Vehicle")
    if vehicle.n > MAX_PLAN_N:
        s, g = plan_cost(vehicle.n)
        raise NTrailerError(f"planning n = {vehicle.n} by flat outputs would take about {s:.0f} s and {g:.1f} GiB "
                            f"(the chain needs n + 3 = {vehicle.n + 3} derivatives of the path, and its cost grows as "
                            f"n^3); the limit is n = {MAX_PLAN_N}", field="n", value=vehicle.n,
                            allowed=f"<= {MAX_PLAN_N}")
    for k, b in enumerate(vehicle.hitch_offset, start=1):
        if b != 0:
            raise NTrailerError(f"planning by flat outputs (spec §12) needs an on-axle convoy: hitch_offset[{k}] = "
                                f"{b!r}; with off-axle hitches the last axle is not a flat output",
                                field=f"hitch_offset[{k}]", value=b, allowed="0 (every hitch on the axle in front)")


def motion(vehicle, path: Path, *, direction: str | None = None, speed: float | None = None,
           duration: float | None = None, ramp: float = 0.25, inputs=None) -> Motion:
    """The :class:`Motion` that :func:`plan` samples.

    Parameters
    ----------
    vehicle, path, direction, speed, duration, ramp, inputs
        As for :func:`plan`.

    Returns
    -------
    Motion

    Raises
    ------
    NTrailerError
        As :func:`plan` (off-axle hitches, bad arguments).

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> sleigh = Vehicle(mass=[1.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> round(motion(sleigh, Waypoints([[0.0, 0.0], [3.0, 4.0]]), duration=10.0).arc.length, 12)
    5.0
    """
    _on_axle(vehicle)
    if isinstance(path, (str, bytes)):
        raise field_error("path", path, "a Path: a maneuver (ntrailer.plan.maneuver(name, ...)), Waypoints, a Curve, a "
                          "callable or an (m, 2) array")
    if not isinstance(path, Path):
        if callable(path):
            path = Curve(path)
        else:
            path = Waypoints(path)
    d = _direction(direction, path)
    path = path.prepared(vehicle.n)
    c, f = _passive(inputs, vehicle.n)
    arc = flat.ArcLength(path)
    if not arc.length > 0 or not math.isfinite(arc.length):
        raise field_error("path", arc.length, "a path of positive, finite length")
    law = time_law(arc.length, speed=speed, duration=duration, ramp=ramp)
    return Motion(vehicle, path, law, d, arc, c, f)


def plan(vehicle, path, *, direction: str | None = None, speed: float | None = None, duration: float | None = None,
         ramp: float = 0.25, dt: float | None = None, inputs=None, margin: float | None = None,
         max_force: float | None = None, max_speed: float | None = None, allow_infeasible: bool = False):
    """Plan the motion of an on-axle convoy whose last axle follows ``path`` (spec §12).

    Parameters
    ----------
    vehicle : Vehicle
        Any masses, inertias, centres of mass and drawbars; every ``hitch_offset`` 0.
    path : Path, callable or array
        The last axle midpoint's path: a :class:`~ntrailer.plan.paths.Path` (a maneuver,
        :class:`~ntrailer.plan.paths.Waypoints`, :class:`~ntrailer.plan.paths.Curve`), a JAX-traceable callable ``sigma -> (x, y)`` on ``[0, 1]``, or
        an ``(m, 2)`` array of waypoints.
    direction : {"forward", "reverse"}, optional
        The sign of the speeds (default: the path's own; maneuvers know theirs).
    speed, duration : float, optional
        Cruise speed of the last axle, or the maneuver's duration (one of them; default speed 1).
    ramp : float
        Fraction of the duration spent speeding up from rest, and again slowing to rest (0 to 0.5; 0:
        constant speed throughout). Default 0.25.
    dt : float, optional
        Time between samples (default ``duration / 1000``).
    inputs : Inputs, optional
        Passive forces (``axle_drag``, ``axle_force``) the traction and torque must overcome.
    margin : float, optional
        The jack-knife limit: every ``|alpha_k|`` stays ``margin`` away from ``pi/2`` (default
        :data:`~ntrailer.plan.limits.JACKKNIFE_MARGIN`, 0.2 rad).
    max_force, max_speed : float, optional
        Limits on the traction ``|F|`` and on every axle's speed (default: none). A steered tractor's plan
        also keeps its ``steer_max`` and ``steer_rate_max``.
    allow_infeasible : bool
        Keep a plan that breaks a limit (marked ``attrs["feasible"] = 0``) instead of refusing it.

    Returns
    -------
    xarray.Dataset
        A Trajectory (:func:`ntrailer.simulate`'s variables, with ``force``, ``torque``, ``power``,
        ``work``; a steered tractor's with ``steer``, ``steer_rate`` and ``front_speed``, spec §13) plus
        ``arc_length(time)``; ``attrs["plan"]`` describes the path and time law, ``attrs["feasible"]`` (1 or 0)
        and ``attrs["feasibility"]`` (JSON: each limit's worst value, margin, when, where and units).

    Raises
    ------
    NTrailerError
        Off-axle hitches; a cusp or a singular jack-knife along the path (the message says when, where and
        which body); a limit broken (the binding one named) unless ``allow_infeasible``; bad arguments.

    Examples
    --------
    >>> from ntrailer import Inputs, Vehicle
    >>> v = Vehicle(mass=[2.0, 1.0], inertia=[0.6, 0.2], com=[0.4, 0.0], drawbar=[1.0], hitch_offset=[0.0])
    >>> p = plan(v, Waypoints([[0.0, 0.0], [10.0, 0.0]]), speed=1.0, ramp=0.0, dt=1.0, inputs=Inputs(axle_drag=0.1))
    >>> p.force.values.round(12).tolist()[:3]   # straight at constant speed: the drag of both axles, 0.1 + 0.1
    [0.2, 0.2, 0.2]
    """
    mo = motion(vehicle, path, direction=direction, speed=speed, duration=duration, ramp=ramp, inputs=inputs)
    if margin is not None:
        margin = real("margin", margin)
        if not 0 <= margin < 0.5 * math.pi:
            raise field_error("margin", margin, "in [0, pi/2) (radians from pi/2)")
    lim = Limits(jackknife=JACKKNIFE_MARGIN if margin is None else margin, max_force=max_force, max_speed=max_speed)
    times = time_grid(vehicle.n, mo.law.duration, dt)
    out = mo.at(times)
    mo.check(out, margin)
    out["axle_speed"] = mechanics.body_speeds(out["u"], out["omega"], out["alpha"], mechanics.parameters(vehicle))[0]
    feasibility = check_limits(vehicle, out, lim)
    if not allow_infeasible:
        refuse(feasibility)
    ds = _dataset(mo, out, {"dt": mo.law.duration / 1000 if dt is None else float(dt)})
    ds.attrs["feasible"] = int(feasibility.feasible)
    ds.attrs["feasibility"] = feasibility.to_json()
    return ds


def _dataset(mo: Motion, out: dict, extra: dict):
    from scipy.integrate import cumulative_simpson


    v, n = mo.vehicle, mo.vehicle.n
    t = out["time"]
    theta = np.unwrap(out["theta"])
    x, y = out["points"][:, 0, 0], out["points"][:, 0, 1]
    first = [out[k] for k in model(v).speeds]  # the integrated states ahead of the shape (spec §13: s, delta)
    states = np.concatenate([first[0][:, None], first[1][:, None], out["alpha"], x[:, None], y[:, None],
                             theta[:, None]], axis=1)
    p = mechanics.parameters(v)
    c = np.zeros(n + 1) if mo.drag is None else mo.drag
    f = np.zeros(n + 1) if mo.axle_force is None else mo.axle_force
    pw = mechanics.power(out["u"], out["omega"], out["alpha"], out["force"], out["torque"], c, f, p)
    work = cumulative_simpson(pw, x=t, initial=0.0) if len(t) > 2 else np.zeros_like(t)
    passive = Inputs(axle_drag=None if mo.drag is None else tuple(mo.drag),
                     axle_force=None if mo.axle_force is None else tuple(mo.axle_force))
    ds = trajectory(v, t, np.concatenate([states, work[:, None]], axis=1),
                    attrs={"engine": "plan", "tol": 0.0, "steps": 0, "compile_s": 0.0, "wall_s": 0.0},
                    inputs=passive, applied=(out["force"], out["torque"]), steer_rate=out.get("steer_rate"))
    ds["work"].attrs["long_name"] = "work of the applied forces since t = 0 (Simpson's rule on the samples)"
    ds["arc_length"] = (("time",), out["s"], {"long_name": "arc length of the last axle's path covered"})
    ds.attrs["plan"] = json.dumps({**mo.describe(), **extra})
    return ds


# -- summaries and replay --------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class PlanSummary(Record):
    """What ``ntrailer plan --json`` reports of a plan (and its replay); built by :func:`summarize`.

    Parameters
    ----------
    n : int
        Trailers.
    path_length, duration : float
        The last axle's path length and the maneuver's duration.
    direction : str
        ``forward`` or ``reverse``.
    max_abs_force, max_abs_torque : float or None
        None for a kinematic plan (no forces); its ``max_abs_acceleration`` instead.
        The largest traction and torque the plan needs.
    max_abs_alpha : list of float
        Every shape angle's largest magnitude.
    max_deviation, max_rel_deviation, final_deviation, feedback, input_interpolation_error : optional
        The replay's figures, when there is one.

    Examples
    --------
    >>> PlanSummary(1, 30.0, 40.0, "forward", 0.5, 0.1, [0.2]).to_dict()["path_length"]
    30.0
    """

    n: int
    path_length: float
    duration: float
    direction: str
    max_abs_force: float | None
    max_abs_torque: float | None
    max_abs_alpha: list
    max_deviation: float | None = None  #: replay: ``max |p_n(t) - p_n^plan(t)|``
    max_rel_deviation: float | None = None  #: the same over the path length
    final_deviation: float | None = None  #: replay: ``|p_n - p_n^plan|`` at the end
    feedback: str | None = None  #: replay: "none" or "lqr"
    input_interpolation_error: float | None = None  #: replay: the inputs' interpolants' measured relative error
    feasible: bool | None = None  #: every limit held (:mod:`ntrailer.plan.limits`)
    limits: dict | None = None  #: each limit's worst value, margin, when, where, units
    binding: str | None = None  #: the limit with the least margin
    steered: bool = False  #: a steered tractor's plan (spec §13): max_abs_steer, max_abs_steer_rate
    max_abs_steer: float | None = None
    max_abs_steer_rate: float | None = None
    units: dict | None = None  #: of the figures above
    model: str = "inertial"  #: the model planned on ("kinematic": spec §15)
    max_abs_acceleration: float | None = None  #: a kinematic plan's largest acceleration of B0's rear axle


def summarize(ds, replayed=None) -> PlanSummary:
    """The figures of a plan (and of its replay): length, duration, ``max |F|``, ``max |tau|``, every ``max |alpha_k|``.

    Parameters
    ----------
    ds : xarray.Dataset
        A plan (:func:`plan`).
    replayed : xarray.Dataset, optional
        Its replay (:func:`~ntrailer.plan.playback.replay`).

    Returns
    -------
    PlanSummary

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> sleigh = Vehicle(mass=[1.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> s = summarize(plan(sleigh, Waypoints([[0.0, 0.0], [3.0, 4.0]]), duration=10.0, dt=0.5))
    >>> round(s.path_length, 12), s.duration, s.direction, s.max_abs_alpha
    (5.0, 10.0, 'forward', [])
    """
    info = json.loads(ds.attrs["plan"])
    dev = None if replayed is None else float(replayed.attrs["max_deviation"])
    feas = json.loads(ds.attrs["feasibility"]) if "feasibility" in ds.attrs else {}
    steered = "steer" in ds
    return PlanSummary(
        n=int(ds.attrs["n"]), path_length=float(info["length"]), duration=float(info["duration"]),
        direction=info["direction"], max_abs_force=_largest(ds, "force"), max_abs_torque=_largest(ds, "torque"),
        model=str(ds.attrs.get("model", "inertial")), max_abs_acceleration=_largest(ds, "acceleration"),
        max_abs_alpha=[float(a) for a in np.max(np.abs(ds.alpha.values), axis=0)] if ds.sizes["trailer"] else [],
        max_deviation=dev, max_rel_deviation=None if dev is None else dev / float(info["length"]),
        final_deviation=None if replayed is None else float(replayed.attrs["final_deviation"]),
        feedback=None if replayed is None else str(replayed.attrs["feedback"]),
        input_interpolation_error=None if replayed is None else float(replayed.attrs["input_interpolation_error"]),
        feasible=bool(feas["feasible"]) if feas else None, limits=feas.get("limits"), binding=feas.get("binding"),
        steered=steered, max_abs_steer=float(np.max(np.abs(ds.steer))) if steered else None,
        max_abs_steer_rate=float(np.max(np.abs(ds.steer_rate))) if steered else None,
        units={k: unit(q, system_of(ds)) for k, q in (
            ("path_length", "length"), ("duration", "time"), ("max_abs_force", "force"), ("max_abs_torque", "torque"),
            ("max_abs_alpha", "angle"), ("max_deviation", "length"), ("max_abs_steer", "angle"),
            ("max_abs_steer_rate", "angular_rate"), ("max_abs_acceleration", "acceleration"))})


def _largest(ds, name: str) -> float | None:
    """The largest magnitude of a run's variable ``name``, or None where the run has none (a kinematic plan's
    forces)."""
    return float(np.max(np.abs(ds[name]))) if name in ds else None


def motion_of(ds, path: Path | None = None) -> Motion:
    """Rebuild the :class:`Motion` a plan Trajectory was sampled from (``path``: for a Python curve).

    Parameters
    ----------
    ds : xarray.Dataset
        A plan, in memory or loaded from its file.
    path : Path, optional
        The path again, when the plan's is a Python function.

    Returns
    -------
    Motion

    Raises
    ------
    NTrailerError
        ``ds`` is not a plan, or its path is a Python function and ``path`` is not given.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> sleigh = Vehicle(mass=[1.0], inertia=[0.5], com=[0.0], drawbar=[], hitch_offset=[])
    >>> p = plan(sleigh, Waypoints([[0.0, 0.0], [3.0, 4.0]]), duration=10.0, dt=0.5)
    >>> motion_of(p).law.duration
    10.0
    """
    if "plan" not in ds.attrs:
        raise field_error("plan", "a trajectory without attrs['plan']", "a plan made by ntrailer.plan.plan")
    info = json.loads(ds.attrs["plan"])
    inp = inputs_of(ds)
    passive = Inputs(axle_drag=inp.get("axle_drag"), axle_force=inp.get("axle_force"))
    return motion(vehicle_of(ds), path if path is not None else from_description(info["path"]),
                  direction=info["direction"], duration=info["duration"], ramp=info["ramp"], inputs=passive)

