"""The explorer's answers, one function per endpoint: a request's JSON in, the page's JSON out.

Each is a call of the public API within :data:`LIMITS`; the server (:mod:`ntrailer.explorer`) routes to
them and the live drive and the planner's page are :mod:`ntrailer.explorer.sessions`. A new endpoint is one
function here and one entry in the server's ``ROUTES``.
"""

from __future__ import annotations

import re
import time
from typing import Any, Callable

import numpy as np

from ..analysis.circles import circles
from ..analysis.equilibria import equilibria
from ..bodies import axles
from ..errors import NTrailerError
from ..parsing import check_keys, parse_floats, real
from ..scenario import VEHICLE_KEYS, build_scenario, build_vehicle, scenario_tables
from ..simulation import sample_count, simulate, summary

__all__ = ["simulate_payload", "vehicle_payload", "equilibria_payload", "circles_payload", "frames", "check_limits",
           "limits_text", "field_of", "MAX_FRAMES", "FRAME_FLOATS", "frame_count", "LIMITS", "Cancelled", "Busy"]

#: Samples sent to the page per run: every one up to about FRAME_FLOATS numbers in all, at least MAX_FRAMES
#: (a long run of a long convoy is decimated evenly, and the page says so).
MAX_FRAMES = 600
FRAME_FLOATS = 600_000


def frame_count(n: int, samples: int) -> int:
    """How many of a run's ``samples`` the page gets for ``n`` trailers (all where they fit).

    Parameters
    ----------
    n, samples : int

    Returns
    -------
    int

    Examples
    --------
    >>> frame_count(3, 1001), frame_count(100, 20000)
    (1001, 1466)
    """
    per = 3 * (n + 1) + n + 6  # axle_x, axle_y, heading per body; alpha; u, omega, time and a few series
    return int(min(samples, max(MAX_FRAMES, FRAME_FLOATS // per)))
#: What one simulation request may ask for (answered 400 beyond, naming the limit).
LIMITS = {"n": 100, "samples": 20_000, "wall_s": 30.0, "plan_n": 10}


class Cancelled(Exception):
    """A simulation stopped because its client went away, a newer run replaced it, or it ran too long."""


class Busy(Exception):
    """Every slot of a costly kind of request is taken: answered 503 at once, to be tried again."""


def field_of(exc: NTrailerError) -> str | None:
    """The page's name for the field an error names: ``alpha[1]`` -> ``alpha``, ``vehicle.ell`` -> ``ell``."""
    if not exc.field:
        m = re.search(r"`([A-Za-z_][A-Za-z_0-9]*)", str(exc))
        return m.group(1) if m else None
    m = re.match(r"[A-Za-z_][A-Za-z_0-9]*", exc.field.split(".")[-1])
    return m.group(0) if m else None


def _scenario(payload: dict[str, Any]):
    if not isinstance(payload, dict):
        raise NTrailerError("the request must be a JSON object with tables vehicle, initial, run, inputs")
    n = payload.get("vehicle", {}).get("n") if isinstance(payload.get("vehicle"), dict) else None
    if isinstance(n, (int, float)) and not isinstance(n, bool) and n > LIMITS["n"]:  # before any array is built
        raise NTrailerError(f"`n` = {n!r} is more than the explorer's limit of {LIMITS['n']} trailers (use `ntrailer "
                            "simulate` for longer convoys)", field="n", value=n, allowed=f"<= {LIMITS['n']}")
    tables = scenario_tables(payload, where="the request")
    if "schedule" in tables["inputs"]:
        raise NTrailerError("the explorer takes no `schedule` (a file on the server); give force and torque as "
                            "numbers, or use `ntrailer simulate --schedule`", field="schedule",
                            value=tables["inputs"]["schedule"], allowed="force, torque, axle_drag, axle_force")
    alpha = tables["initial"].get("alpha")
    if isinstance(alpha, str):
        tables["initial"]["alpha"] = parse_floats("alpha", alpha)
    return build_scenario(tables)


#: The most bad fields a request's answer names at once (each found by validating again without the ones before).
MAX_ERRORS = 8


def every_error(payload: Any, first: NTrailerError) -> list[dict[str, Any]]:
    """Every bad field of a simulation request, ``[{"error", "field"}, ...]``, the first error first: each further one
    is found by validating the request again with the fields already found bad left out (their defaults take their
    place), while the bad field is a plain value of one table; an error in a list's entry (``mass[1]``) ends the
    search, since leaving the list out would change the vehicle's form and bring errors the page did not make.

    Parameters
    ----------
    payload : dict
        The request.
    first : NTrailerError
        Its first error.

    Returns
    -------
    list of dict

    Examples
    --------
    >>> bad = {"vehicle": {"n": 1, "M": -1.0, "ell": 0.0}, "initial": {"u": "fast", "omega": 0.5, "alpha": [0.1]},
    ...        "run": {"t_final": 5.0}, "inputs": {}}
    >>> try:
    ...     _scenario(bad)
    ... except NTrailerError as e:
    ...     [x["field"] for x in every_error(bad, e)]
    ['M', 'ell', 'u']
    """
    import copy

    found = [{"error": str(first), "field": field_of(first)}]
    trial, exc = copy.deepcopy(payload), first
    for _ in range(MAX_ERRORS - 1):
        key = field_of(exc)
        table = next((t for t in ("vehicle", "initial", "run", "inputs") if isinstance(trial.get(t), dict)
                      and key in trial[t] and not isinstance(trial[t][key], (list, dict))), None)
        if table is None or (exc.field and "[" in exc.field):
            break
        del trial[table][key]
        try:
            checked_scenario(trial)
            break
        except NTrailerError as again:
            if field_of(again) in {f["field"] for f in found}:
                break
            found.append({"error": str(again), "field": field_of(again)})
            exc = again
        except Exception:  # noqa: BLE001  (anything else: the errors found so far are the answer)
            break
    return found


def limits_text() -> str:
    """:data:`LIMITS` in words, as the page and ``ntrailer explore --help`` state them."""
    return (f"n <= {LIMITS['n']} trailers (plans: n <= {LIMITS['plan_n']}), at most {LIMITS['samples']:,} saved "
            f"samples (t_final / dt), {LIMITS['wall_s']:g} s of computing")


def check_limits(s) -> None:
    """Refuse, before any work, a scenario beyond :data:`LIMITS` (the page states them too)."""
    if s.vehicle.n > LIMITS["n"]:
        raise NTrailerError(f"`n` = {s.vehicle.n} is more than the explorer's limit of {LIMITS['n']} trailers "
                            "(use `ntrailer simulate` for longer convoys)", field="n", value=s.vehicle.n,
                            allowed=f"<= {LIMITS['n']}")
    samples = sample_count(s.vehicle.n, s.t_final, s.dt)
    if samples > LIMITS["samples"]:
        raise NTrailerError(f"`dt` = {s.dt!r} with `t_final` = {s.t_final:g} asks for {samples:,} samples, more than "
                            f"the explorer's limit of {LIMITS['samples']:,}; choose a larger dt", field="dt",
                            value=s.dt, allowed=f"samples <= {LIMITS['samples']}")


def checked_scenario(payload: dict[str, Any]):
    """A simulation request's scenario, validated and within :data:`LIMITS` (what :func:`simulate_payload` runs and
    :func:`every_error` validates again)."""
    s = _scenario(payload)
    check_limits(s)
    return s


def simulate_payload(payload: dict[str, Any], *, cancelled: Callable[[], bool] | None = None,
                     started: Callable[[], None] | None = None) -> dict[str, Any]:
    """Run a simulation for the page: summary plus evenly picked samples (the public API only).

    ``cancelled`` is polled during the run (a few times a second); when it returns true, or the
    run passes ``LIMITS["wall_s"]``, the run stops with :class:`Cancelled`. ``started`` is called at
    each of those polls (the run is integrating).
    """
    s = checked_scenario(payload)
    deadline = time.monotonic() + LIMITS["wall_s"]

    def progress(t: float) -> None:
        if started is not None:
            started()
        if cancelled is not None and cancelled():
            raise Cancelled("the run was cancelled")
        if time.monotonic() > deadline:
            raise Cancelled(f"the run took longer than the explorer's limit of {LIMITS['wall_s']:g} s; "
                            "shorten t_final")

    traj = simulate(s.vehicle, s.state, s.t_final, dt=s.dt, engine=s.engine, tol=s.tol, progress=progress,
                    inputs=s.inputs)
    idx = np.unique(np.linspace(0, traj.sizes["time"] - 1, frame_count(s.vehicle.n, traj.sizes["time"])).astype(int))
    t = traj.isel(time=idx)
    E = traj.energy.values
    if "work" in traj:  # forced: the energy balance E - E(0) - work, relative to max E
        rel = (t.energy.values - E[0] - t.work.values) / max(float(np.max(np.abs(E))), 1e-300)
    else:
        rel = (t.energy.values - E[0]) / (abs(E[0]) if E[0] else 1.0)

    return {
        "summary": summary(traj).to_dict(),
        "vehicle": s.vehicle.to_dict(),
        "bodies": bodies(s.vehicle),
        "forced": "work" in traj,
        "samples_total": int(traj.sizes["time"]),
        **{k: v for k, v in frames(t).items() if k not in ("force", "torque")},
        "energy_error": rel.tolist(),
    }


def vehicle_payload(payload: dict[str, Any]):
    """The vehicle of a request's ``vehicle`` table (keys checked), within :data:`LIMITS`' ``n``."""
    if not isinstance(payload, dict):
        raise NTrailerError("the request must be a JSON object")
    vehicle = build_vehicle({"vehicle": check_keys("vehicle", payload.get("vehicle", {}), VEHICLE_KEYS)})
    if vehicle.n > LIMITS["n"]:
        raise NTrailerError(f"`n` = {vehicle.n} is more than the explorer's limit of {LIMITS['n']} trailers",
                            field="n", value=vehicle.n, allowed=f"<= {LIMITS['n']}")
    return vehicle


def _number(payload: dict[str, Any], key: str) -> float:
    return real(key, payload.get(key))


def vehicle_bodies_payload(payload: dict[str, Any]) -> dict[str, Any]:
    """The form's vehicle, validated, what the page draws it from (:func:`bodies`) and its axles and headings at
    rest, straight, B0's axle at the origin (:func:`ntrailer.bodies.axles`): the page draws the convoy before
    anything is run."""
    check_keys("the request", payload, ("vehicle",))
    v = vehicle_payload(payload)
    heading = np.zeros(v.n + 1)
    ax, ay = axles(0.0, 0.0, heading, np.asarray(v.drawbar, float), hitch_offset=np.asarray(v.hitch_offset, float))
    return {"vehicle": v.to_dict(), "bodies": bodies(v),
            "rest": {"axle_x": ax.tolist(), "axle_y": ay.tolist(), "heading": heading.tolist()}}


def equilibria_payload(payload: dict[str, Any]) -> dict[str, Any]:
    check_keys("the request", payload, ("vehicle", "energy"))
    v = vehicle_payload(payload)
    E = _number(payload, "energy")
    return {"energy": E, "equilibria": [e.to_dict() for e in equilibria(v, E, physical_only=v.n > 6)]}


def circles_payload(payload: dict[str, Any]) -> dict[str, Any]:
    check_keys("the request", payload, ("vehicle", "u0", "omega0"))
    v = vehicle_payload(payload)
    return circles(v, _number(payload, "u0"), _number(payload, "omega0"), physical_only=v.n > 6).to_dict()


def bodies(vehicle) -> dict[str, Any]:
    """What the page draws the bodies from: the per-body lists, a steered tractor's wheelbase, and every body's
    footprint (:attr:`ntrailer.Vehicle.footprints`, the rectangles the planner and the figures use)."""
    return {**vehicle.to_body_dict(), "footprints": vehicle.footprints.tolist()}


def frames(traj, idx=None) -> dict[str, Any]:
    """The samples the page draws, as lists (all of them, or those at ``idx``)."""
    t = traj if idx is None else traj.isel(time=idx)
    out = {k: t[k].values.tolist() for k in ("u", "omega", "alpha", "heading", "axle_x", "axle_y")}
    out["time"] = t.time.values.tolist()
    for k in ("force", "torque", "steer", "steer_rate"):
        if k in t:
            out[k] = t[k].values.tolist()
    return out
