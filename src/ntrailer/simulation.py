"""``simulate(vehicle, state, t_final, ...) -> Trajectory``: the one entry point for trajectories.

A Trajectory is an :class:`xarray.Dataset` laid out by :mod:`ntrailer.schema` (its variables,
dimensions, units and attributes); this module integrates (through :mod:`ntrailer.engines`), labels
the result there, and summarises it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from .applied import Inputs
from .engines import choose
from .engines.base import Progress
from .errors import NTrailerError, field_error
from .parsing import physical_memory, real
from .io import save_trajectory
from .records import Record
from .schema import describe, trajectory
from .state import State
from .units import system_of, unit
from .vehicle import Vehicle

__all__ = ["simulate", "check_steer_limit", "save", "summary", "RunSummary", "time_grid", "sample_count", "MEMORY_FRACTION"]

#: A run may keep at most this fraction of the machine's memory in saved samples.
MEMORY_FRACTION = 0.25


def sample_count(n: int, t_final: float, dt: float | None) -> int:
    """How many samples ``0, dt, ..., t_final`` a run saves, checked before anything is allocated.

    Parameters
    ----------
    n : int
        Trailers (the size of a sample).
    t_final : float
        Length of the run (> 0).
    dt : float or None
        Time between samples (default ``t_final / 1000``).

    Returns
    -------
    int

    Raises
    ------
    NTrailerError
        ``t_final`` or ``dt`` out of range, or more samples than fit in :data:`MEMORY_FRACTION` of the
        machine's memory.

    Examples
    --------
    >>> sample_count(1, 1.0, 0.25), sample_count(3, 40.0, None)
    (5, 1001)
    """
    for name, v in (("t_final", t_final), ("dt", dt)):
        if v is None and name == "dt":
            continue
        real(name, v)
    if t_final <= 0:
        raise field_error("t_final", t_final, "> 0 (length of the run)")
    dt = t_final / 1000 if dt is None else float(dt)
    if not 0 < dt <= t_final:
        raise field_error("dt", dt, f"in (0, t_final] = (0, {t_final:.6g}] (time between saved samples)")
    ratio = t_final / dt  # may be inf for a subnormal dt
    # per sample: u, omega, x, y, theta, energy, time + alpha (n) + heading, axle_x, axle_y, axle_speed,
    # yaw_rate (5(n+1)), with forces force, torque, power, work (4), and the engine's own copy of the
    # state (n + 6)
    per_sample = (7 + n + 5 * (n + 1) + 4 + n + 6) * 8
    have = physical_memory()
    limit = int(MEMORY_FRACTION * have // per_sample)
    if not ratio < limit:
        shown = f"about {ratio + 1:.3g}" if math.isfinite(ratio) else "infinitely many"
        raise NTrailerError(
            f"`dt` = {dt:.6g} with `t_final` = {t_final:.6g} asks for {shown} samples, more than the "
            f"{limit:,} that fit in {MEMORY_FRACTION:.0%} of this machine's {have / 2**30:.1f} GiB "
            f"({per_sample} bytes each for n = {n}); choose a larger dt or a shorter run",
            field="dt", value=dt, allowed=f"at least t_final / {limit:,}")
    return int(math.floor(ratio * (1 + 1e-12))) + 1


def time_grid(n: int, t_final: float, dt: float | None) -> np.ndarray:
    """The sample times ``0, dt, 2 dt, ..., t_final`` (``dt`` defaults to ``t_final / 1000``).

    Parameters
    ----------
    n, t_final, dt
        As for :func:`sample_count`.

    Returns
    -------
    numpy.ndarray
        Ending exactly at ``t_final`` (a last, shorter interval when ``dt`` does not divide it).

    Raises
    ------
    NTrailerError
        As :func:`sample_count`.

    Examples
    --------
    >>> time_grid(1, 1.0, 0.3).round(12).tolist()
    [0.0, 0.3, 0.6, 0.9, 1.0]
    """
    samples = sample_count(n, t_final, dt)
    dt = t_final / 1000 if dt is None else float(dt)
    times = np.arange(samples) * dt
    if t_final - times[-1] > 1e-9 * t_final:
        times = np.append(times, t_final)
    else:
        times[-1] = t_final
    return times


def simulate(vehicle: Vehicle, state: State, t_final: float, *, dt: float | None = None,
             engine="auto", tol: float | None = None,
             progress: Progress | None = None, lateral_forces: bool = False, inputs=None) -> xr.Dataset:
    """Integrate the convoy from ``state`` for ``t_final`` time units.

    Parameters
    ----------
    vehicle : Vehicle
    state : State
        Initial state; ``len(state.alpha)`` must equal ``vehicle.n``.
    t_final : float
        Length of the run, ``> 0``.
    dt : float, optional
        Time between saved samples (default ``t_final / 1000``). The integrator's own steps
        are adaptive and independent of ``dt``.
    engine : {"auto", "heyoka", "jax", "scipy"} or an engine object
        ``auto`` (default): by the work -- heyoka up to 100 trailers, jax above, scipy for Python
        callables, and heyoka's compact or unrolled code (the choice and its reason are the attributes
        ``engine_choice`` and ``engine_mode``; see :mod:`ntrailer.engines`);
        ``heyoka`` (Taylor), ``jax`` (diffrax, long convoys), ``scipy`` (DOP853, the reference);
        or ``Heyoka(tol=...)``, ``Jax(...)``, ``Scipy(...)`` from :mod:`ntrailer.engines`.
    tol : float, optional
        Tolerance (heyoka: machine epsilon by default; jax and scipy: ``rtol = atol = 1e-12``).
    progress : callable, optional
        Called with the time reached, a few dozen times during the run.
    lateral_forces : bool
        Also store ``lateral_force(time, body)``: the side force on every axle, positive towards
        the left of the body's heading (:func:`ntrailer.lateral.lateral_forces`).
    inputs : Inputs, optional
        Applied forces (:class:`ntrailer.applied.Inputs`): traction and yaw torque on B0, axle drag
        and axle forces. Default: none (the source's coasting convoy).

    Returns
    -------
    xarray.Dataset
        The trajectory (:mod:`ntrailer.schema`): coordinates ``time``, ``trailer`` (1..n) and ``body``
        (0..n), and the variables

        {variables}

        (``force`` to ``work`` with applied forces, ``lateral_force`` when asked); ``attrs`` hold the
        vehicle, the inputs, the engine (``engine_choice``, ``engine_mode``), tolerance, step count and
        timings.

    Raises
    ------
    NTrailerError
        When ``vehicle``, ``state`` or ``inputs`` is not of its type, or a time, tolerance or engine
        option is out of range (the error names the field); when an engine cannot take the inputs,
        naming the engine that can.
    IntegrationError
        When the state becomes non-finite or the engine spends its step budget (the time, the worst
        component and a hint in the message).

    Examples
    --------
    >>> from ntrailer import convoy, State, simulate
    >>> start = State(u=1.0, omega=0.1, alpha=[0.2, -0.1])
    >>> traj = simulate(convoy(2), start, 5.0, dt=0.5)
    >>> traj.sizes["time"], traj.sizes["body"]
    (11, 3)
    >>> bool(abs(traj.energy[-1] / traj.energy[0] - 1) < 1e-13)
    True
    """
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a ntrailer.Vehicle")
    if not isinstance(state, State):
        raise field_error("state", state, "a ntrailer.State")
    state.check(vehicle)
    if inputs is not None:
        if not isinstance(inputs, Inputs):
            raise field_error("inputs", inputs, "a ntrailer.applied.Inputs")
        inputs = inputs.for_vehicle(vehicle.n)
    eng, tol = choose(engine, vehicle.n, tol, vehicle=vehicle, inputs=inputs, duration=float(t_final))
    times = time_grid(vehicle.n, t_final, dt)
    if vehicle.steered:
        inputs = inputs or Inputs().for_vehicle(vehicle.n)
        inputs.check_vehicle(vehicle)
        check_steer_limit(vehicle, inputs, times)
    res = eng.integrate(vehicle, state.vector(vehicle, inputs), times, tol, progress, inputs=inputs)
    if vehicle.steered:
        check_steer_limit(vehicle, None, times, res.states[:, 1])
    return trajectory(vehicle, times, res.states, attrs={
        "engine": eng.name, "engine_choice": eng.choice, "engine_mode": res.mode, "tol": tol, "steps": res.steps,
        "compile_s": res.compile_s, "wall_s": res.wall_s,
    }, lateral_forces=lateral_forces, inputs=inputs)



def check_steer_limit(vehicle: Vehicle, inputs, times: np.ndarray, delta: np.ndarray | None = None) -> None:
    """Refuse a steering angle beyond the vehicle's lock ``steer_max`` (spec §13), naming the first time.

    Parameters
    ----------
    vehicle : Vehicle
        A steered tractor.
    inputs : Inputs or None
        With a prescribed ``steer``: checked at the sample times and the schedule's knots, before a run.
    times : numpy.ndarray
        The run's sample times.
    delta : numpy.ndarray, optional
        The integrated steering angle at ``times`` (a ``steer_rate`` run), checked after it.

    Raises
    ------
    NTrailerError
        Naming the time, the angle and the lock.

    Examples
    --------
    >>> from ntrailer import Inputs, Sine, convoy
    >>> car = convoy(0).replace(wheelbase=2.5)
    >>> check_steer_limit(car, Inputs(steer=Sine(amplitude=0.9, period=8.0)), np.linspace(0, 8, 81))
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: the steering angle 0.767 rad at t = 1.3 is beyond the lock steer_max = 0.73 rad (field `steer`)
    """
    if delta is None:
        if inputs is None or inputs.steer is None:
            return
        t = np.union1d(times, [k for k in inputs.steer.knots() if times[0] <= k <= times[-1]])
        delta = np.broadcast_to(inputs.steer(t), t.shape)
    else:
        t = times
    bad = np.flatnonzero(np.abs(delta) > vehicle.steer_max * (1 + 1e-12))
    if bad.size:
        k = bad[0]
        raise NTrailerError(f"the steering angle {delta[k]:.3g} rad at t = {t[k]:.6g} is beyond the lock steer_max = "
                            f"{vehicle.steer_max:.6g} rad (field `steer`)", field="steer", value=float(delta[k]),
                            allowed=f"|steer| <= {vehicle.steer_max:.6g}")


simulate.__doc__ = simulate.__doc__.replace("{variables}", "\n\n        ".join(
    f"* {line}" for line in describe().splitlines()))

@dataclass(frozen=True, eq=False)
class RunSummary(Record):
    """Energy bookkeeping and run statistics of a Trajectory (:func:`summary`).

    A frozen record that also reads as a mapping (``info["steps"]``, ``dict(info)``, ``{**info}``),
    so that it is JSON-ready with ``to_dict()``.

    Parameters
    ----------
    n, t_final, samples : int, float, int
        Trailers, the run's length and its saved samples.
    energy_initial, energy_final, max_rel_energy_error : float
        The energy [3.17] at both ends and its largest relative drift.
    steps, engine, tol, compile_s, wall_s
        The integrator's steps, name, tolerance and timings.
    max_rel_energy_balance_error : float, optional
        With applied forces: the energy balance's largest error (spec §11).
    units : dict, optional
        The unit of ``t_final`` and the energies in the run's unit system (:mod:`ntrailer.units`).

    Examples
    --------
    >>> from ntrailer import State, convoy, simulate
    >>> info = summary(simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0, dt=0.5))
    >>> info.samples, info["engine"], info.max_rel_energy_balance_error is None
    (3, 'heyoka', True)
    """

    n: int
    t_final: float
    samples: int
    energy_initial: float
    energy_final: float
    max_rel_energy_error: float  #: ``max |E(t) - E(0)| / |E(0)|`` [3.17]
    steps: int
    engine: str
    tol: float
    compile_s: float
    wall_s: float
    #: with applied forces: ``max |E(t) - E(0) - work(t)| / max E`` (spec §11's energy balance); else None
    max_rel_energy_balance_error: float | None = None
    units: dict | None = None


def summary(ds: xr.Dataset) -> RunSummary:
    """Energy bookkeeping and run statistics of a Trajectory.

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory (:func:`simulate`, or loaded with :func:`ntrailer.io.load_trajectory`).

    Returns
    -------
    RunSummary
        Energies, the largest relative energy error [3.17] (and, with forces, of the energy balance,
        spec §11), step count, engine, tolerance and timings.

    Examples
    --------
    >>> from ntrailer import State, convoy, simulate
    >>> info = summary(simulate(convoy(1), State(1.0, 0.2, [0.1]), 1.0))
    >>> info.samples, info["n"], sorted(info.to_dict())[:2]
    (1001, 1, ['compile_s', 'energy_final'])
    """
    E = ds.energy.values
    scale = abs(E[0]) if E[0] != 0 else 1.0
    return RunSummary(
        n=int(ds.attrs["n"]),
        t_final=float(ds.time[-1]),
        samples=int(ds.sizes["time"]),
        energy_initial=float(E[0]),
        energy_final=float(E[-1]),
        max_rel_energy_error=float(np.max(np.abs(E - E[0])) / scale),
        steps=int(ds.attrs["steps"]),
        engine=str(ds.attrs["engine"]),
        tol=float(ds.attrs["tol"]),
        compile_s=float(ds.attrs["compile_s"]),
        wall_s=float(ds.attrs["wall_s"]),
        max_rel_energy_balance_error=(float(np.max(np.abs(E - E[0] - ds.work.values)) / max(np.max(np.abs(E)), 1e-300))
                                      if "work" in ds else None),
        units={"t_final": unit("time", system_of(ds)), "energy_initial": unit("energy", system_of(ds)),
               "energy_final": unit("energy", system_of(ds)), "unit_system": system_of(ds)},
    )


def save(ds: xr.Dataset, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Write a Trajectory to NetCDF, all or nothing (:func:`ntrailer.io.save_trajectory`).

    Parameters
    ----------
    ds : xarray.Dataset
        The Trajectory.
    path : str or os.PathLike
        The ``.nc`` file; written to a temporary name first, then renamed.
    overwrite : bool
        Replace an existing file (default: refuse).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    NTrailerError
        The file exists and ``overwrite`` is false, or its folder cannot be written.

    Examples
    --------
    >>> import tempfile, os
    >>> from ntrailer import State, convoy, simulate
    >>> folder = tempfile.mkdtemp()
    >>> save(simulate(convoy(1), State(1.0, 0.1, [0.0]), 1.0, dt=0.5), os.path.join(folder, "run.nc")).name
    'run.nc'
    """
    return save_trajectory(ds, path, overwrite=overwrite)
