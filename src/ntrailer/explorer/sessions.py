"""The explorer's drive and plan modes: the payloads of ``/api/drive/start``, ``/api/drive/step`` and ``/api/plan``.

* ``POST /api/drive/start`` — ``{"vehicle": {...}, "inputs": {"axle_drag": ..., "axle_force": ...}}``:
  a :class:`ntrailer.drive.Drive` for this page (one per page; starting again replaces it), the convoy
  at rest; answers the first frame.
* ``POST /api/drive/step`` — ``{"force": F, "torque": tau}`` (a steered tractor: ``{"force": F,
  "steer_rate": r}``, the wheel stopped at its lock): one chunk (0.1 time units, 5 frames) with those
  inputs; answers its frames (time, u, omega, alpha, heading, axles, force, torque, and ``steer``).
* ``POST /api/plan`` — ``{"vehicle": {...}, "inputs": {...}, "maneuver": name, "width"/"length"/
  "radius": ..., "speed": V}``: :func:`ntrailer.plan.plan`; answers its samples like a simulation,
  with ``force`` and ``torque``.
"""

from __future__ import annotations

import dataclasses
import json
import threading
from typing import Any

import numpy as np

from ..applied import Inputs
from ..bodies import axles, headings
from ..drive import Drive
from ..errors import NTrailerError
from ..parsing import check_keys, integer, moderate, real
from ..plan import plan, summarize
from ..plan.closed_loop import Actuator, Sensors, Steering
from ..plan.following import follow
from ..plan.maneuvers import path_from
from ..plan.optimal import SCENES, optimal_plan, scene
from .api import LIMITS, Busy, bodies, frame_count, frames, vehicle_payload

__all__ = ["DriveSessions", "plan_payload"]

#: drive chunks: simulated time per request and frames in it (50 per unit of simulated time)
CHUNK, FRAMES = 0.1, 5
#: The chunk lengths a page may ask one drive step for (time units): it lengthens its chunks (fewer requests, fewer
#: frames a second) when the server cannot keep real time, and shortens them again when it can.
CHUNK_RANGE = (0.05, 1.0)


def _tables(payload: Any, allowed: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(payload, dict):
        raise NTrailerError("the request must be a JSON object")
    return check_keys("the request", payload, allowed)


def _vehicle_and_passive(payload: dict[str, Any]):
    inputs = check_keys("inputs", payload.get("inputs", {}) or {}, ("axle_drag", "axle_force"))
    return vehicle_payload(payload), {k: v for k, v in inputs.items() if v is not None}


class DriveSessions:
    """One :class:`ntrailer.drive.Drive` per page (by its client id), each used by one request at a time."""

    def __init__(self, limit: int = 8):
        self._drives: dict[str, Any] = {}
        self._locks: dict[str, threading.Lock] = {}
        self._lock = threading.Lock()
        self.limit = limit

    def get(self, client: str):
        with self._lock:
            return self._drives.get(client), self._locks.get(client)

    def start(self, client: str, payload: Any) -> dict[str, Any]:
        p = _tables(payload, ("vehicle", "inputs"))
        vehicle, passive = _vehicle_and_passive(p)
        drive = Drive(vehicle, chunk=CHUNK, frames=FRAMES, **passive)
        with self._lock:
            if client not in self._drives and len(self._drives) >= self.limit:
                self._drives.pop(next(iter(self._drives)))  # the oldest page's drive makes room
            self._drives[client], self._locks[client] = drive, threading.Lock()

        st = drive.state
        h = headings(np.array(st.theta), np.array(st.alpha))
        ax, ay = axles(np.array(st.x), np.array(st.y), h, np.asarray(vehicle.drawbar),
                       hitch_offset=np.asarray(vehicle.hitch_offset))
        frame = {"time": 0.0, "u": st.u if st.u is not None else st.s, "omega": st.omega or 0.0, "alpha": list(st.alpha),
                 "heading": np.ravel(h).tolist(), "axle_x": np.ravel(ax).tolist(), "axle_y": np.ravel(ay).tolist()}
        if vehicle.steered:
            frame["steer"] = st.steer or 0.0
        return {"vehicle": vehicle.to_dict(), "bodies": bodies(vehicle), "chunk": CHUNK, "frames": FRAMES,
                "frame": frame}

    def step(self, client: str, payload: Any) -> dict[str, Any]:
        p = _tables(payload, ("force", "torque", "steer_rate", "duration"))
        drive, lock = self.get(client)
        if drive is None:
            raise NTrailerError("no drive for this page: start one first (/api/drive/start)", field="drive")
        F, T = real("force", p.get("force", 0.0)), real("torque", p.get("torque", 0.0))
        r = None if p.get("steer_rate") is None else real("steer_rate", p["steer_rate"])
        dt = None if p.get("duration") is None else real("duration", p["duration"])
        if dt is not None and not CHUNK_RANGE[0] <= dt <= CHUNK_RANGE[1]:  # the page lengthens its chunks to keep up
            raise NTrailerError(f"`duration` = {dt!r}: a chunk of {CHUNK_RANGE[0]:g} to {CHUNK_RANGE[1]:g} time units",
                                field="duration", value=dt, allowed=f"{CHUNK_RANGE[0]:g} to {CHUNK_RANGE[1]:g}")
        with lock:
            traj = drive.step(F, T, dt, steer_rate=r)
        return frames(traj)


def plan_payload(payload: Any) -> dict[str, Any]:
    """A plan for the page (:func:`ntrailer.plan.plan`), its samples picked evenly like a simulation's."""
    shape = ("width", "length", "radius")
    p = _tables(payload, ("vehicle", "inputs", "maneuver", "speed", *shape))
    vehicle, passive = _vehicle_and_passive(p)
    if vehicle.n > LIMITS["plan_n"]:
        raise NTrailerError(f"`n` = {vehicle.n} is more than the explorer's limit of {LIMITS['plan_n']} trailers for "
                            "a plan (use `ntrailer plan` for longer convoys)", field="n", value=vehicle.n,
                            allowed=f"<= {LIMITS['plan_n']}")
    path = path_from(maneuver=p.get("maneuver"), **{k: p.get(k) for k in shape})
    ds = plan(vehicle, path, speed=p.get("speed"), inputs=Inputs(**passive) if passive else None)
    idx = np.unique(np.linspace(0, ds.sizes["time"] - 1, frame_count(vehicle.n, ds.sizes["time"])).astype(int))
    return {"vehicle": vehicle.to_dict(), "bodies": bodies(vehicle), "summary": summarize(ds).to_dict(),
            "samples_total": int(ds.sizes["time"]),
            "path": {"x": ds.axle_x[:, -1].values.tolist(), "y": ds.axle_y[:, -1].values.tolist()},
            **frames(ds, idx)}


OPTIMAL_INTERVALS = 40  # the explorer solves one mesh, within its time limit (the CLI refines further)
#: The longest plan (time) the explorer drives through a loop: a closed-loop second costs tens of milliseconds.
LOOP_MAX_DURATION = 120.0
#: Optimal plans solved at once: each holds IPOPT's and CasADi's memory, which does not survive a failed
#: allocation (twenty at once took the server down); one more is answered 503 at once.
MAX_SOLVES = 1
_SOLVES = threading.BoundedSemaphore(MAX_SOLVES)


#: A closed loop's settings the page may give (``loop``), each with its bound: GNSS-like noise (length, rad), the
#: joint encoders' noise (rad), the delay each way (samples of the controller's period), the steering's lag (time).
LOOP_KEYS = {"position": 1.0, "heading": 0.2, "articulation": 0.2, "delay": 20, "steer_lag": 2.0, "seed": 10**6}


def loop_settings(loop: Any, vehicle) -> dict[str, Any]:
    """:func:`ntrailer.plan.following.follow`'s keywords for the page's ``loop``: the plan driven as a truck is,
    through its sensors (noise, ``delay`` samples late, smoothed by the filter) and its actuators (``delay`` samples
    late; a steered tractor's steering a servo of lag ``steer_lag``, the rate LQR carrying each reading through the
    delays; a torque-steered B0's torque lagged), the controller at 20 Hz for an SI vehicle."""
    loop = check_keys("loop", loop, tuple(LOOP_KEYS))
    got = {}
    for key, top in LOOP_KEYS.items():
        value = loop.get(key, 0)
        if key in ("delay", "seed"):
            value = integer(f"loop.{key}", value, 0)
        else:
            value = moderate(f"loop.{key}", value, lower=False)
        if not 0 <= value <= top:
            raise NTrailerError(f"`loop.{key}` = {value!r}: 0 to {top:g}", field=f"loop.{key}", value=value,
                                allowed=f"0 to {top:g}")
        got[key] = value
    sensors = Sensors(position=got["position"], heading=got["heading"], articulation=got["articulation"],
                      delay=got["delay"], seed=got["seed"], filtered=True)
    if vehicle.steered:
        return {"sensors": sensors, "steering": Steering(tau=got["steer_lag"], delay=got["delay"]),
                "traction": Actuator(delay=got["delay"]), "follower": "rate-lqr", "predict": True}
    return {"sensors": sensors, "steering": Actuator(tau=got["steer_lag"], delay=got["delay"]),
            "traction": Actuator(delay=got["delay"])}


def optimal_payload(payload: Any) -> dict[str, Any]:
    """An optimal plan for the page (:func:`ntrailer.plan.optimal.optimal_plan`): a built-in ``scene`` sized from
    the vehicle, its ``goal`` (the last axle's ``[x, y, heading]``) moved where the page dragged it, solved on one
    mesh within the explorer's time limit; the obstacles, the goal and every body's footprint come back with it.
    With ``loop`` (:func:`loop_settings`) the plan is also driven through a truck's sensors and actuators, and the
    run comes back as ``followed``: its frames and how far it strayed."""
    p = _tables(payload, ("vehicle", "inputs", "scene", "goal", "loop"))
    vehicle, passive = _vehicle_and_passive(p)
    if vehicle.n > LIMITS["plan_n"]:
        raise NTrailerError(f"`n` = {vehicle.n} is more than the explorer's limit of {LIMITS['plan_n']} trailers for "
                            "a plan (use `ntrailer plan` for longer convoys)", field="n", value=vehicle.n,
                            allowed=f"<= {LIMITS['plan_n']}")
    name = p.get("scene", "reverse-into-bay")
    if not isinstance(name, str) or name not in SCENES:
        raise NTrailerError(f"`scene` = {str(name)[:40]!r}: one of {', '.join(SCENES)}", field="scene",
                            value=str(name)[:40], allowed=", ".join(SCENES))
    sc = scene(name, vehicle)
    if p.get("goal") is not None:
        goal = p["goal"]
        if not isinstance(goal, list) or len(goal) != 3:
            raise NTrailerError("`goal` must be [x, y, heading]: the last axle's position and heading (rad)",
                                field="goal", value=str(goal)[:80], allowed="[x, y, heading]")
        sc = dataclasses.replace(sc, goal=tuple(moderate(f"goal[{i}]", g, lower=False) for i, g in enumerate(goal)))
    looped = None if p.get("loop") is None else loop_settings(p["loop"], vehicle)
    if not _SOLVES.acquire(blocking=False):
        raise Busy(f"an optimal plan is being solved ({MAX_SOLVES} at a time): try again when it is done")
    try:
        ds = optimal_plan(vehicle, sc, inputs=Inputs(**passive) if passive else None, max_intervals=OPTIMAL_INTERVALS,
                          max_cpu_s=LIMITS["wall_s"], time_limit=LIMITS["wall_s"])
        followed = None
        if looped is not None and float(ds.time[-1]) <= LOOP_MAX_DURATION:
            followed = follow(ds, **looped)
        elif looped is not None:
            raise NTrailerError(f"the plan lasts {float(ds.time[-1]):.4g}: the explorer drives plans of at most "
                                f"{LOOP_MAX_DURATION:g} through a loop (use `ntrailer plan --replay`)", field="loop",
                                value="too long", allowed=f"plans of at most {LOOP_MAX_DURATION:g}")
    finally:
        _SOLVES.release()
    info = json.loads(ds.attrs["optimal"])
    idx = np.unique(np.linspace(0, ds.sizes["time"] - 1, frame_count(vehicle.n, ds.sizes["time"])).astype(int))
    summary = {k: info[k] for k in ("duration", "intervals", "iterations", "solve_s", "accuracy")}
    out = {"vehicle": vehicle.to_dict(), "bodies": bodies(vehicle), "scene": name, "summary": summary,
           "feasible": bool(ds.attrs["feasible"]), "samples_total": int(ds.sizes["time"]),
           "goal": list(sc.goal), "obstacles": [np.asarray(o, float).tolist() for o in sc.obstacles],
           "path": {"x": ds.axle_x[:, -1].values.tolist(), "y": ds.axle_y[:, -1].values.tolist()},
           **frames(ds, idx)}
    if followed is not None:
        fidx = np.unique(np.linspace(0, followed.sizes["time"] - 1,
                                     frame_count(vehicle.n, followed.sizes["time"])).astype(int))
        a = followed.attrs
        out["followed"] = {**frames(followed, fidx), "samples_total": int(followed.sizes["time"]), "summary": {
            k: float(a[k]) for k in ("max_path_deviation", "final_position_error", "final_heading_error")},
            "follower": a["follower"], "loop": json.loads(a["loop"])}
    return out

