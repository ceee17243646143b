"""Scenarios: a vehicle, an initial state and run settings, read from TOML and overridden by flags.

A scenario file has up to four tables, every key optional (the built-in default fills the rest)::

    [vehicle]            # n, M, J0, a, m, J, ell  (spec §1), or per body (spec §11):
    n = 3                # mass, inertia, com (n + 1 each), drawbar, hitch_offset (n each); a steered
                         # tractor (spec §13): wheelbase, steer_max, steer_rate_max; or preset = "name"
    [initial]            # u, omega, alpha, x, y, theta — or energy with beta or omega, alpha, x, y, theta
                         # (a steered tractor: s or u, steer, alpha, x, y, theta; no omega)
    u = 1.0
    omega = 0.4
    alpha = [0.3, -0.2, 0.1]
    [run]                # t_final, dt, engine, tol
    t_final = 60.0
    [inputs]             # applied forces (spec §11): force, torque (a number or a sine table
    force = 0.5          # {offset, amplitude, period, phase}), axle_drag, axle_force (n + 1 each,
    axle_drag = 0.1      # or one number), schedule (a CSV t,force,torque, relative to this file);
                         # a steered tractor: steer or steer_rate instead of torque (the CSV: t,force,steer)

Unknown tables or keys, wrong types and mixed state descriptions are errors that name the key.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Mapping

from .parsing import check_keys, read_toml, real
from .errors import NTrailerError, field_error
from .state import State, from_energy_and_yaw_rate, from_torus
from .vehicle import BODY_FIELDS, PARAMETERS, STEERING_FIELDS, Vehicle, built_in
from .applied import Inputs, Schedule, from_schedule_csv
from .parsing import read_csv_columns
from .presets import preset as real_preset
from .simulation import sample_count

__all__ = ["Scenario", "DEFAULTS", "TABLES", "scenario_tables", "load_scenario", "build_scenario",
           "build_vehicle", "build_inputs", "default_alpha"]

VEHICLE_KEYS = ("n", *PARAMETERS, *BODY_FIELDS, *STEERING_FIELDS, "footprint", "units", "preset")
INPUT_KEYS = ("force", "torque", "axle_drag", "axle_force", "schedule", "steer", "steer_rate")
VELOCITY_KEYS = ("u", "omega")
TORUS_KEYS = ("energy", "beta")
POSE_KEYS = ("x", "y", "theta")
STEERED_KEYS = ("s", "steer")
INITIAL_KEYS = (*VELOCITY_KEYS, *TORUS_KEYS, "alpha", *POSE_KEYS, *STEERED_KEYS)
RUN_KEYS = ("t_final", "dt", "engine", "tol")

#: The built-in scenario: three trailers, a > 0, turning as it starts (what ``make demo`` runs).
DEFAULTS: dict[str, dict[str, Any]] = {
    "vehicle": built_in("demo").to_dict(),
    "initial": {"u": 1.0, "omega": 0.6, "x": 0.0, "y": 0.0, "theta": 0.0},
    "run": {"t_final": 40.0, "dt": None, "engine": "auto", "tol": None},
}


def default_alpha(n: int) -> list[float]:
    """Shape angles used when none are given: a gentle zig-zag, ``0.3, -0.2, 0.3, -0.2, ...``.

    Parameters
    ----------
    n : int

    Returns
    -------
    list of float

    Examples
    --------
    >>> default_alpha(3)
    [0.3, -0.2, 0.3]
    """
    return [0.3 if k % 2 == 0 else -0.2 for k in range(n)]


@dataclass(frozen=True)
class Scenario:
    """A vehicle, its initial state and the run settings.

    Parameters
    ----------
    vehicle : Vehicle
    state : State
    t_final : float
    dt : float or None
    engine : str
    tol : float or None
    inputs : Inputs, optional

    Examples
    --------
    >>> s = build_scenario()
    >>> s.vehicle.n, s.t_final, s.dt, s.engine          # the built-in scenario (examples/demo.toml's convoy)
    (3, 40.0, None, 'auto')
    """

    vehicle: Vehicle
    state: State
    t_final: float
    dt: float | None
    engine: str
    tol: float | None
    inputs: Any = None  #: :class:`ntrailer.applied.Inputs`, or None: coasting


TABLES = {"vehicle": VEHICLE_KEYS, "initial": INITIAL_KEYS, "run": RUN_KEYS, "inputs": INPUT_KEYS}


def scenario_tables(data: Any, *, prefix: str = "", where: str = "the scenario") -> dict[str, dict[str, Any]]:
    """The tables of a scenario (a file, a sweep's ``base``, an explorer request), keys checked.

    ``prefix`` names the tables in messages (``"base."`` in a sweep).

    Parameters
    ----------
    data : mapping
        The tables.
    prefix : str
        How messages name the tables.
    where : str
        How messages name the source.

    Returns
    -------
    dict of dict
        Every table (empty where absent).

    Raises
    ------
    NTrailerError
        An unknown table or key.

    Examples
    --------
    >>> scenario_tables({"run": {"t_final": 5}})
    {'vehicle': {}, 'initial': {}, 'run': {'t_final': 5}, 'inputs': {}}
    """
    allowed = tuple(TABLES)
    if not isinstance(data, Mapping):
        raise field_error(prefix.rstrip(".") or "scenario", data, f"a table with tables {list(allowed)}")
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise NTrailerError(f"unknown table(s) {unknown} in {where}; allowed: {[prefix + k for k in allowed]}",
                            field=prefix + str(unknown[0]), value=unknown[0])
    return {k: check_keys(prefix + k, data.get(k, {}), TABLES[k]) for k in allowed}


def load_scenario(path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """Read a scenario file into ``{"vehicle": {...}, "initial": {...}, "run": {...}, "inputs": {...}}``
    (checked keys); a relative ``[inputs] schedule`` is taken relative to the file's folder.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.

    Returns
    -------
    dict of dict

    Raises
    ------
    NTrailerError
        An unreadable file, bad TOML, unknown tables or keys.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = f.write_text("[vehicle]\\nn = 2\\n")
    >>> load_scenario(f)["vehicle"]
    {'n': 2}
    """
    tables = scenario_tables(read_toml(path, "`config`"), where=repr(str(path)))
    sched = tables["inputs"].get("schedule")
    if isinstance(sched, str) and not os.path.isabs(sched):
        tables["inputs"]["schedule"] = os.path.join(os.path.dirname(os.path.abspath(path)), sched)
    return tables


def _steering_schedule(path: Any) -> dict[str, Schedule]:
    """``force`` and ``steer`` (or ``steer_rate``) schedules from a CSV with columns t,force,steer (or
    t,force,steer_rate): a steered tractor's schedule (spec §13)."""
    try:
        cols = read_csv_columns(path, ("t", "force", "steer"), field="schedule")
        name = "steer"
    except NTrailerError as exc:
        if "steer" not in str(exc):
            raise
        try:
            cols = read_csv_columns(path, ("t", "force", "steer_rate"), field="schedule")
        except NTrailerError as exc2:
            if "steer_rate" not in str(exc2):
                raise
            raise NTrailerError("a steered tractor's schedule has columns t,force,steer (or t,force,steer_rate); "
                                f"{path} has neither steer nor steer_rate", field="schedule", value=str(path),
                                allowed="columns t,force,steer") from None
        name = "steer_rate"
    t = tuple(cols["t"])
    return {"force": Schedule(t, tuple(cols["force"])), name: Schedule(t, tuple(cols[name]))}


def build_inputs(table: Mapping[str, Any] | None, n: int, *, steered: bool = False, passive: bool = False):
    """The applied forces of an ``[inputs]`` table (``None`` values skipped); ``None`` when there are none.

    Parameters
    ----------
    table : mapping, optional
        The ``[inputs]`` table.
    n : int
        Trailers.
    steered : bool
        A steered tractor's inputs: its schedule's CSV has columns t,force,steer (or steer_rate).
    passive : bool
        Only the passive forces (``axle_drag``, ``axle_force``), as a planner reads them: a traction, torque,
        steering or schedule is refused (the planner finds those), naming the key.

    Returns
    -------
    Inputs or None

    Raises
    ------
    NTrailerError
        When a value of ``[inputs]`` is out of range (naming the key), or ``schedule`` is given with
        ``force`` or ``torque`` (``steer``), or is not the path of a CSV with columns t,force,torque
        (a steered tractor: t,force,steer or t,force,steer_rate).

    Examples
    --------
    >>> build_inputs({"axle_drag": 0.1}, 1).axle_drag, build_inputs({}, 1)
    ((0.1, 0.1), None)
    """
    table = {k: v for k, v in (table or {}).items() if v is not None}
    if not table:
        return None
    active = [k for k in table if k not in ("axle_drag", "axle_force")]
    if passive and active:
        raise NTrailerError(f"`inputs.{active[0]}` sets what a plan finds itself (the traction and the torque or "
                            "steering that make the motion); [inputs] gives a plan only axle_drag and axle_force",
                            field=f"inputs.{active[0]}", value=str(table[active[0]])[:80],
                            allowed="axle_drag, axle_force")
    kw = {k: table[k] for k in ("force", "torque", "axle_drag", "axle_force", "steer", "steer_rate") if k in table}
    if "schedule" in table:
        sets = ("force", "steer", "steer_rate") if steered else ("force", "torque")
        both = [k for k in sets if k in table]
        if both:
            raise NTrailerError(f"[inputs] gives `schedule` with {both}; the schedule's CSV sets "
                                f"{' and '.join(sets[:2])}", field="schedule", value=table["schedule"],
                                allowed=f"schedule or {'/'.join(sets[:2])}")
        if not isinstance(table["schedule"], (str, os.PathLike)):
            raise field_error("schedule", table["schedule"], "the path of a CSV file with columns t,force,"
                              + ("steer" if steered else "torque"))
        if steered:
            kw.update(_steering_schedule(table["schedule"]))
        else:
            kw["force"], kw["torque"] = from_schedule_csv(table["schedule"])
    return Inputs(**kw).for_vehicle(n)


def build_vehicle(file: Mapping[str, Mapping[str, Any]] | None = None,
                  overrides: Mapping[str, Any] | None = None, *, defaults: Mapping[str, Any] | None = None) -> Vehicle:
    """The vehicle of a loaded scenario file with flag overrides (``None`` values skipped).

    The built-in defaults are the source's form; a file or flags that describe the vehicle per body
    (``mass``, ``inertia``, ...) replace them instead of merging with them.

    Parameters
    ----------
    file : mapping, optional
        The tables of a scenario file.
    overrides : mapping, optional
        ``[vehicle]`` values that win over the file.
    defaults : mapping, optional
        Replaces the built-in defaults.

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> per_body = {"vehicle": {"mass": [2, 1], "inertia": [1, 1], "com": [0, 0.2], "drawbar": [1]}}
    >>> build_vehicle(overrides={"n": 1, "a": 0.0}).a, build_vehicle(per_body).com   # the file replaces the defaults
    (0.0, (0.0, 0.2))
    """
    given = {k: v for k, v in (file or {}).get("vehicle", {}).items() if v is not None}
    flags = {k: v for k, v in (overrides or {}).items() if v is not None}
    name = flags.pop("preset", given.pop("preset", None))
    if name is not None:  # a real vehicle (ntrailer.presets) under the file's and the flags' changes
        base = real_preset(name)
        changes = {k: v for k, v in {**given, **flags}.items() if k not in ("n",)}
        return Vehicle.from_dict({**base.to_dict(), **changes}).labelled(preset=None if changes else base.preset)
    source = {"n", *PARAMETERS}
    if any(k in BODY_FIELDS for k in flags) and not any(k in source - {"n"} for k in flags):
        given = {k: v for k, v in given.items() if k not in source}  # per-body flags replace a source-form file
    elif any(k in source - {"n"} for k in flags) and not any(k in BODY_FIELDS for k in flags):
        given = {k: v for k, v in given.items() if k not in BODY_FIELDS}  # and source-form flags a per-body file
    given.update(flags)
    per_body = any(k in given for k in BODY_FIELDS)
    vehicle = {} if per_body else dict(DEFAULTS["vehicle"] if defaults is None else defaults)
    vehicle.update(given)
    return Vehicle.from_dict(vehicle)


def build_scenario(file: Mapping[str, Mapping[str, Any]] | None = None,
                   overrides: Mapping[str, Mapping[str, Any]] | None = None) -> Scenario:
    """Merge the defaults, a loaded file and flag overrides (``None`` values are skipped).

    Parameters
    ----------
    file : mapping, optional
        The tables of a scenario file (:func:`load_scenario`).
    overrides : mapping, optional
        Tables of values given on the command line (or by a front-end); they win over the file.

    Returns
    -------
    Scenario
        The vehicle, the initial state, the inputs and the run's settings, each validated.

    Raises
    ------
    NTrailerError
        Unknown keys, wrong types, out-of-range values; the message names the field.

    Examples
    --------
    >>> s = build_scenario(overrides={"vehicle": {"n": 1}, "run": {"t_final": 5.0}})
    >>> s.vehicle.n, s.state.alpha, s.t_final, s.engine
    (1, (0.3,), 5.0, 'auto')
    """
    layers = [file or {}, overrides or {}]
    veh = build_vehicle(file, (overrides or {}).get("vehicle", {}))
    initial: dict[str, Any] = {}
    run = dict(DEFAULTS["run"])
    for layer in layers:
        initial.update({k: v for k, v in layer.get("initial", {}).items() if v is not None})
        run.update({k: v for k, v in layer.get("run", {}).items() if v is not None})

    has_velocity = [k for k in VELOCITY_KEYS if k in initial]
    has_torus = [k for k in TORUS_KEYS if k in initial]
    alpha = initial.get("alpha", default_alpha(veh.n))
    pose = {k: initial.get(k, DEFAULTS["initial"][k]) for k in POSE_KEYS}
    if has_torus and ("u" in initial or ("beta" in initial and "omega" in initial)):
        raise NTrailerError(
            f"[initial] gives {has_velocity} with {has_torus}; describe the state by (u, omega, alpha), "
            "(energy, beta, alpha) or (energy, omega, alpha)"
        )
    if has_torus:
        if "energy" not in initial:
            raise NTrailerError("[initial] gives `beta` without `energy`; the torus angles need an energy level")
        if "omega" in initial:  # energy and yaw rate: the forward (u >= 0) state of that energy
            state = from_energy_and_yaw_rate(veh, initial["energy"], initial["omega"], alpha, **pose)
        else:
            state = from_torus(veh, initial["energy"], initial.get("beta", 0.0), alpha, **pose)
    elif veh.steered:  # spec §13: one speed (s or u) and the steering angle; omega follows from it
        speed = {"s": initial["s"]} if "s" in initial else {"u": initial.get("u", DEFAULTS["initial"]["u"])}
        state = State(**speed, omega=initial.get("omega"), steer=initial.get("steer"), alpha=alpha, **pose)
    else:
        state = State(u=initial.get("u", DEFAULTS["initial"]["u"]),
                      omega=initial.get("omega", DEFAULTS["initial"]["omega"]), s=initial.get("s"),
                      steer=initial.get("steer"), alpha=alpha, **pose)
    state.check(veh)

    engine = run["engine"]
    if not isinstance(engine, str):
        raise field_error("engine", engine, "a string naming an engine")
    for key in ("t_final", "dt", "tol"):
        if run[key] is not None:
            real(key, run[key])

    sample_count(veh.n, run["t_final"], run["dt"])  # t_final, dt and the memory they need, before any work
    inputs: dict[str, Any] = {}
    for layer in layers:
        inputs.update({k: v for k, v in layer.get("inputs", {}).items() if v is not None})
    return Scenario(vehicle=veh, state=state, t_final=float(run["t_final"]),
                    dt=None if run["dt"] is None else float(run["dt"]), engine=engine,
                    tol=None if run["tol"] is None else float(run["tol"]),
                    inputs=build_inputs(inputs, veh.n, steered=veh.steered))
