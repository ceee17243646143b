"""The Trajectory's layout: its variables, dimensions, units and attributes, written once and read once.

A Trajectory is an :class:`xarray.Dataset` with coordinates ``time``, ``trailer`` (1..n) and ``body``
(0..n) and the variables of :data:`VARIABLES`; its attributes hold the vehicle (the source's keys
``n, M, J0, a, m, J, ell`` or the per-body lists of spec §11), the inputs (JSON), the engine, its
tolerance, step count and timings, and the package version. :func:`trajectory` is the one writer
(``simulate``, ``plan`` and the explorer go through it); :func:`vehicle_of` and :func:`inputs_of` are the
readers (``io``, the plots, the planner's replay), NetCDF's quirks (a one-element list stored as a scalar)
handled here. A new variable is one row of :data:`VARIABLES` and one line of :func:`trajectory`.
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

from . import bodies, mechanics
from .applied import drag_force_arrays
from .lateral import lateral_forces as side_forces
from .units import SI, UNIT_FREE, netcdf_attrs, system_of, unit
from .vehicle import BODY_FIELDS, PARAMETERS, STEERING_FIELDS, Vehicle
from .version import __version__

__all__ = ["VARIABLES", "REQUIRED", "trajectory", "variable", "vehicle_of", "inputs_of", "describe"]

#: Every variable a Trajectory may hold: ``name: (dimensions, meaning, quantity)``; the quantity is a key of
#: :data:`ntrailer.units.QUANTITIES`, whose unit follows the vehicle's system (words when unit-free, SI units).
VARIABLES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "u": (("time",), "speed of B0's axle midpoint along its axis", "speed"),
    "omega": (("time",), "yaw rate of B0", "angular_rate"),
    "alpha": (("time", "trailer"), "shape angles [2.9]", "angle"),
    "x": (("time",), "x of B0's axle midpoint", "length"),
    "y": (("time",), "y of B0's axle midpoint", "length"),
    "theta": (("time",), "heading of B0", "angle"),
    "heading": (("time", "body"), "heading of each body [3.3]", "angle"),
    "axle_x": (("time", "body"), "x of each body's axle midpoint [2.4]", "length"),
    "axle_y": (("time", "body"), "y of each body's axle midpoint [2.4]", "length"),
    "energy": (("time",), "kinetic energy ([3.17]; spec §11)", "energy"),
    "axle_speed": (("time", "body"), "signed speed of each axle midpoint along its body's axis", "speed"),
    "yaw_rate": (("time", "body"), "yaw rate of each body", "angular_rate"),
    "force": (("time",), "traction (> 0) or braking (< 0) force along B0's axis", "force"),
    "torque": (("time",), "yaw torque on B0", "torque"),
    "power": (("time",), "power of the applied forces (spec §11)", "power"),
    "work": (("time",), "work of the applied forces since t = 0 (integral of power)", "energy"),
    "lateral_force": (("time", "body"), "side force on each axle, positive towards the left of its heading",
                      "force"),
    "steer": (("time",), "steering angle of B0's front wheels, from B0's axis (spec §13)", "angle"),
    "steer_rate": (("time",), "rate of the steering angle (spec §13)", "angular_rate"),
    "front_speed": (("time",), "speed s of B0's front axle midpoint along its wheels (spec §13)", "speed"),
    "front_lateral_force": (("time",), "side force on B0's steered front axle, positive towards the left of the "
                            "wheels (spec §13)", "force"),
    "acceleration": (("time",), "rate of B0's rear-axle speed u (a kinematic plan's control, spec §15)",
                     "acceleration"),
    "yaw_acceleration": (("time",), "rate of B0's yaw rate (a torque-steered B0's kinematic plan, spec §15)",
                         "angular_acceleration"),
}

#: The variables every Trajectory has (what :func:`ntrailer.io.load_trajectory` checks).
REQUIRED = ("u", "omega", "alpha", "x", "y", "theta", "heading", "axle_x", "axle_y", "energy")


def variable(name: str, data, system: str = UNIT_FREE) -> tuple:
    """``(dims, data, attrs)`` for variable ``name`` of :data:`VARIABLES`, ready for a Dataset, its units in the
    unit system ``system`` (:func:`ntrailer.units.netcdf_attrs`: UDUNITS-2 strings, CF conventions).

    Parameters
    ----------
    name : str
    data : array_like
    system : {"unit-free", "SI"}

    Returns
    -------
    tuple

    Examples
    --------
    >>> variable("theta", [0.0])[2], variable("u", [1.0], "SI")[2]["units"], variable("u", [1.0])[2]["quantity"]
    ({'long_name': 'heading of B0', 'units': 'rad'}, 'm/s', 'length / time')
    """
    dims, meaning, quantity = VARIABLES[name]
    return dims, data, {"long_name": meaning, **netcdf_attrs(quantity, system)}


def describe() -> str:
    """The variables as a numpydoc-ready list (the API page of :func:`ntrailer.simulate` shows it).

    Returns
    -------
    str

    Examples
    --------
    >>> print(describe().splitlines()[2])
    ``alpha(time, trailer)``: shape angles [2.9] [rad; SI: rad]
    """
    return "\n".join(f"``{k}({', '.join(d)})``: {m} [{unit(q)}; SI: {unit(q, SI)}]" for k, (d, m, q) in VARIABLES.items())


def trajectory(vehicle: Vehicle, times: np.ndarray, states: np.ndarray, attrs: dict, *,
               lateral_forces: bool = False, inputs=None, applied: tuple[np.ndarray, np.ndarray] | None = None,
               steer_rate: np.ndarray | None = None) -> xr.Dataset:
    """Label integrated states ``(T, n + 5)`` (with applied forces ``(T, n + 6)``, the work last) as a
    Trajectory dataset: the one writer of the layout in :data:`VARIABLES` and the attributes.

    Parameters
    ----------
    vehicle : Vehicle
    times : numpy.ndarray
        ``(T,)`` sample times.
    states : numpy.ndarray
        ``(T, n + 5)``, or ``(T, n + 6)`` with the work last.
    attrs : dict
        The engine's attributes (``engine``, ``tol``, ``steps``, ``compile_s``, ``wall_s``, ...).
    lateral_forces : bool
        Also store ``lateral_force(time, body)``.
    inputs : Inputs, optional
        The applied forces (recorded, and sampled into ``force`` and ``torque``).
    applied : (numpy.ndarray, numpy.ndarray), optional
        The traction and torque samples when they are not ``inputs``' signals (a plan's, found by
        inverse dynamics).
    steer_rate : numpy.ndarray, optional
        A steered tractor's steering rate samples when they are not ``inputs``' (a plan's).

    Returns
    -------
    xarray.Dataset
        Coordinates ``time``, ``trailer`` (1..n), ``body`` (0..n); the variables of :data:`VARIABLES` the states
        give (``force`` to ``work`` with applied forces); ``attrs`` the vehicle, the inputs and ``attrs``.

    Examples
    --------
    >>> from ntrailer import convoy
    >>> ds = trajectory(convoy(1), np.array([0.0, 1.0]), np.array([[1.0, 0, 0, 0, 0, 0], [1.0, 0, 0, 1, 0, 0]]), {})
    >>> sorted(ds.sizes.items()), ds.u.attrs["units"], ds.u.attrs["quantity"], ds.attrs["unit_system"]
    ([('body', 2), ('time', 2), ('trailer', 1)], '1', 'length / time', 'unit-free')
    """
    n = vehicle.n
    steered = {}
    if vehicle.steered:  # spec §13: the engines integrate (s, delta); u and omega follow
        s_front, delta = states[:, 0], states[:, 1]
        rate = np.asarray(steer_rate, dtype=float) if steer_rate is not None else np.zeros_like(times, dtype=float) \
            if inputs is None else (
            np.array([float(inputs.rate(t_, y_)) for t_, y_ in zip(times, states[:, : n + 5])])
            if inputs.rate.kind == "function" else np.broadcast_to(inputs.rate(times), times.shape).astype(float))
        steered = {"steer": delta, "steer_rate": rate, "front_speed": s_front}
        u_, w_ = mechanics.steered_speeds(s_front, delta, vehicle.wheelbase)
        raw = states  # what a Python input is called with: the integrated state (s, delta, ...)
        states = np.array(states, dtype=float)
        states[:, 0], states[:, 1] = u_, w_
    else:
        raw = states
    u, omega, alpha = states[:, 0], states[:, 1], states[:, 2 : 2 + n]
    x, y, theta = states[:, n + 2], states[:, n + 3], states[:, n + 4]
    heading = bodies.headings(theta, alpha)
    ax, ay = bodies.axles(x, y, heading, np.asarray(vehicle.drawbar), hitch_offset=np.asarray(vehicle.hitch_offset))
    pg = mechanics.parameters(vehicle)
    E = mechanics.energy(u, omega, alpha, pg)
    us, ws = mechanics.body_speeds(u, omega, alpha, pg)
    values = {"u": u, "omega": omega, "alpha": alpha, "x": x, "y": y, "theta": theta, "heading": heading,
              "axle_x": ax, "axle_y": ay, "energy": E, "axle_speed": us, "yaw_rate": ws, **steered}
    ds = xr.Dataset(
        {name: variable(name, data, vehicle.units) for name, data in values.items()},
        coords={"time": times, "trailer": np.arange(1, n + 1), "body": np.arange(0, n + 1)},
    )
    if inputs is not None and (applied is not None or not inputs.coasting):
        F, T = applied if applied is not None else (
            np.array([float(s(t_, y_)) for t_, y_ in zip(times, raw[:, : n + 5])]) if s.kind == "function"
            else np.broadcast_to(s(times), times.shape).astype(float) for s in (inputs.force, inputs.torque))
        c, f = drag_force_arrays(inputs, n)
        ds["force"] = variable("force", F, vehicle.units)
        ds["torque"] = variable("torque", T, vehicle.units)
        ds["power"] = variable("power", mechanics.power(u, omega, alpha, F, T, c, f, pg), vehicle.units)
        ds["work"] = variable("work", states[:, n + 5], vehicle.units)
    if lateral_forces:
        if vehicle.steered:
            rear, front = side_forces(vehicle, states, inputs=inputs, times=times, steer=steered["steer"],
                                      steer_rate=steered["steer_rate"])
            ds["front_lateral_force"] = variable("front_lateral_force", front, vehicle.units)
        else:
            rear = side_forces(vehicle, states, inputs=inputs, times=times)
        ds["lateral_force"] = variable("lateral_force", rear, vehicle.units)
    if vehicle.is_source:
        ds.attrs.update({"n": n, **{k: getattr(vehicle, k) for k in PARAMETERS}})
    else:
        ds.attrs.update({"n": n, **{k: v for k, v in vehicle.to_body_dict().items() if k not in ("footprint", "units")}})
    if vehicle.footprint is not None:  # rows of three: NetCDF keeps only flat lists, so a flat one (front, rear, width)*
        ds.attrs["footprint"] = [x for row in vehicle.footprint for x in row]
    ds.time.attrs.update({"long_name": "time", **netcdf_attrs("time", vehicle.units)})
    ds.attrs["unit_system"] = vehicle.units
    if vehicle.preset is not None:
        ds.attrs["preset"] = vehicle.preset
    if inputs is not None:
        ds.attrs["inputs"] = json.dumps(inputs.to_dict())
    ds.attrs.update(attrs)
    ds.attrs["ntrailer_version"] = __version__
    return ds


def vehicle_of(ds) -> Vehicle:
    """The vehicle recorded in a Trajectory's attributes.

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory (or a plan).

    Returns
    -------
    Vehicle

    Raises
    ------
    KeyError
        When an attribute of the vehicle is missing (a Dataset that no ntrailer function wrote).
    ValueError
        When ``n`` is not finite.
    NTrailerError
        When the recorded values are not a valid vehicle.

    Examples
    --------
    >>> from ntrailer import State, convoy, simulate
    >>> run = simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5)
    >>> vehicle_of(run) == convoy(1)
    True
    """
    n = ds.attrs["n"]
    if isinstance(n, float) and not math.isfinite(n):
        raise ValueError(f"n = {n}")
    footprint = (np.asarray(ds.attrs["footprint"], dtype=float).reshape(-1, 3).tolist() if "footprint" in ds.attrs
                 else None)
    labels = {"units": system_of(ds)}
    if "mass" in ds.attrs:  # a general convoy: per-body lists (NetCDF stores a one-element list as a scalar)
        lists = {k: np.atleast_1d(np.asarray(ds.attrs.get(k, []), dtype=float)).tolist() for k in BODY_FIELDS}
        steering = {k: float(ds.attrs[k]) for k in STEERING_FIELDS if k in ds.attrs}
        vehicle = Vehicle(**{k: (v if int(n) or k in ("mass", "inertia", "com") else []) for k, v in lists.items()},
                          **steering, footprint=footprint, **labels)
    else:
        vehicle = Vehicle(n=int(n), **{k: float(ds.attrs[k]) for k in PARAMETERS}, footprint=footprint, **labels)
    preset = ds.attrs.get("preset")
    return vehicle.labelled(preset=preset) if isinstance(preset, str) else vehicle


def inputs_of(ds) -> dict:
    """The applied inputs recorded in a Trajectory's attributes, as :meth:`ntrailer.applied.Inputs.to_dict`
    wrote them (``{}`` for a coasting run).

    Parameters
    ----------
    ds : xarray.Dataset

    Returns
    -------
    dict

    Examples
    --------
    >>> from ntrailer import Inputs, State, convoy, simulate
    >>> inputs_of(simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5, inputs=Inputs(force=0.5)))["force"]
    0.5
    """
    return json.loads(ds.attrs.get("inputs", "{}"))
