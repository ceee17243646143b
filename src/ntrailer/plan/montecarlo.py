"""Monte-Carlo of a followed plan: many seeded closed-loop runs under drawn noise, delays, lags and model errors, and
how many of them succeed.

Each run is :func:`ntrailer.plan.following.follow` of the same plan with its own draws (:class:`Spread`): the
sensors' noise seeded by the run's seed, the plant's masses and inertias off by a share drawn uniformly within
``mass_error``, its centres of mass, drawbars and hitch offsets each within ``geometry_error``, the start moved
sideways by a normal draw of deviation ``offset``. Run ``i`` has seed ``seed + i``: any run can be replayed alone.
A run **succeeds** when its last axle ends within ``tolerance = (0.15, 0.1)`` of the plan's end (15 cm and 0.1 rad:
the criterion of the truck-backing benchmarks, gym-truck-backerupper) without a jack-knife (an ``|alpha_k|`` beyond
the plan's jack-knife limit) and without a skid (:func:`ntrailer.analysis.grip.grip`). The runs go to a Dask
cluster (a local one by default, or a running scheduler's address), as sweeps do, or run in this process
(``scheduler="synchronous"``).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from typing import Any, Callable

import numpy as np

from ..errors import NTrailerError, field_error
from ..parsing import integer, moderate
from ..records import Record
from ..registry import names
from ..sweep.runner import check_scheduler, dask_client
from ..units import netcdf_attrs, system_of
from .closed_loop import ANTENNAS, JOINTS, MAX_DELAY, Actuator, Sensors, Steering
from .following import follow
from .limits import JACKKNIFE_MARGIN
from .predictive import SOLVERS

__all__ = ["Spread", "montecarlo", "run_one", "SUCCESS", "MAX_RUNS"]

#: The success criterion: the last axle within 15 cm (length units) and 0.1 rad of the plan's end.
SUCCESS = (0.15, 0.1)
#: The most runs one call may ask for.
MAX_RUNS = 100_000


@dataclass(frozen=True)
class Spread(Record):
    """What each run of a Monte-Carlo draws.

    Parameters
    ----------
    position, heading, articulation : float
        Standard deviations of the sensors' noise: B0's position (length), its heading and every articulation angle
        (rad).
    sensor_delay : int
        Samples between a reading and its use.
    steer_lag : float
        The steering actuator's first-order time constant (time; 0: none).
    actuator_delay : int
        Samples between a command and its start (traction and steering).
    mass_error : float
        The plant's masses and inertias are ``1 + e`` times the plan's, ``e`` uniform in ``[-mass_error,
        mass_error]`` (in [0, 1)).
    geometry_error : float
        The plant's centres of mass, drawbars and hitch offsets each within this share of the plan's (in [0, 1)).
    offset : float
        The start moved sideways by a normal draw of this deviation (length).
    joints : {'encoders', 'pose', 'last'}
        Where the controller's joint angles come from (:class:`~ntrailer.plan.closed_loop.Sensors`): encoders
        with the noise ``articulation`` (default), or the estimator from B0's pose, or from B0's pose and the last
        body's relative heading.
    servo : bool
        A steered tractor's steering is a servo that the follower asks for an angle
        (:class:`~ntrailer.plan.closed_loop.Steering`; ``steer_lag`` its time constant, its rate the vehicle's
        ``steer_rate_max``), rather than an actuator of the commanded rate (default).
    antenna, filtered : str, bool
        Where the position sensor rides, and whether the controller reads the filter's estimate
        (:class:`~ntrailer.plan.closed_loop.Sensors`).
    predict : bool
        The controller carries each reading forward through the delays (:meth:`~ntrailer.plan.closed_loop.Loop.ahead`;
        needs ``servo``).
    period : float, optional
        The controller's sample period (time; default :func:`~ntrailer.plan.following.follow`'s: 20 Hz for an SI
        vehicle, else the plan's sample spacing).
    follower : str
        The path follower (:func:`~ntrailer.plan.following.follow`'s ``follower``; default ``'lqr'``).
    solver : {'ipopt', 'fatrop'}
        The NMPC's NLP solver (``follower='nmpc'``).

    Raises
    ------
    NTrailerError
        A negative deviation, lag or delay, a share outside [0, 1), an unknown ``joints``, ``antenna`` or
        ``follower`` or ``solver``, a period that is not positive, ``predict`` without ``servo``.

    Examples
    --------
    >>> Spread(position=0.05, heading=0.01, mass_error=0.2).mass_error
    0.2
    """

    position: float = 0.0
    heading: float = 0.0
    articulation: float = 0.0
    sensor_delay: int = 0
    steer_lag: float = 0.0
    actuator_delay: int = 0
    mass_error: float = 0.0
    geometry_error: float = 0.0
    offset: float = 0.0
    joints: str = "encoders"
    servo: bool = False
    antenna: str = "tractor"
    filtered: bool = False
    predict: bool = False
    period: float | None = None
    follower: str = "lqr"
    solver: str = "ipopt"

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise field_error("spread.solver", self.solver, ", ".join(SOLVERS))
        if self.joints not in JOINTS:
            raise field_error("spread.joints", self.joints, ", ".join(JOINTS))
        if self.antenna not in ANTENNAS:
            raise field_error("spread.antenna", self.antenna, ", ".join(ANTENNAS))
        if self.follower not in names("follower"):
            raise field_error("spread.follower", self.follower, ", ".join(names("follower")))
        for name in ("servo", "filtered", "predict"):
            if not isinstance(getattr(self, name), bool):
                raise field_error(f"spread.{name}", getattr(self, name), "true or false")
        if self.predict and not self.servo:
            raise field_error("spread.predict", self.predict, "false without servo (the prediction turns the "
                              "wheels as the servo does)")
        if self.period is not None:
            object.__setattr__(self, "period", moderate("spread.period", self.period))
            if not self.period > 0:
                raise field_error("spread.period", self.period, "> 0 (time), or none: the plan's sample spacing")
        for name in ("position", "heading", "articulation", "steer_lag", "offset"):
            v = moderate(name, getattr(self, name), lower=False)
            if not v >= 0:
                raise field_error(name, v, ">= 0")
            object.__setattr__(self, name, float(v))
        for name in ("mass_error", "geometry_error"):
            v = moderate(name, getattr(self, name), lower=False)
            if not 0 <= v < 1:
                raise field_error(name, v, "in [0, 1) (the share a value may be off by)")
            object.__setattr__(self, name, float(v))
        for name in ("sensor_delay", "actuator_delay"):
            integer(name, getattr(self, name), 0, f"a number of samples in [0, {MAX_DELAY}]")
            if getattr(self, name) > MAX_DELAY:
                raise field_error(name, getattr(self, name), f"a number of samples in [0, {MAX_DELAY}]")


def _limit(ds) -> float:
    """The plan's jack-knife limit on ``|alpha_k|`` (rad)."""
    feas = json.loads(ds.attrs.get("feasibility", "{}"))
    row = feas.get("limits", {}).get("jackknife") if isinstance(feas, dict) else None
    return float(row["limit"]) if row else 0.5 * math.pi - JACKKNIFE_MARGIN


def run_one(ds, spread: Spread, seed: int, mu: float | None = 0.8) -> dict[str, Any]:
    """One run of a Monte-Carlo: ``follow`` of the plan ``ds`` with the draws of ``seed``.

    Parameters
    ----------
    ds : xarray.Dataset
        The plan.
    spread : Spread
    seed : int
    mu : float or None
        The grip check's friction coefficient (None: none).

    Returns
    -------
    dict
        ``seed``, the draws (``mass_error``, ``offset``), ``final_position_error``, ``final_heading_error``,
        ``max_path_deviation``, ``max_abs_alpha``, ``jackknife``, ``skid``, ``max_utilisation`` and ``failed`` (the
        error of a run that could not finish; NaN figures then).

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> p = plan(sled, Waypoints([[0.0, 0.0], [6.0, 0.0]]), speed=1.0, dt=0.1)
    >>> r = run_one(p, Spread(position=0.01, mass_error=0.2), seed=3)
    >>> r["seed"], bool(r["final_position_error"] < 0.15), r["failed"]
    (3, True, '')
    """
    rng = np.random.default_rng(seed)
    share = rng.uniform(-spread.mass_error, spread.mass_error) if spread.mass_error else 0.0
    offset = float(rng.normal(0.0, spread.offset)) if spread.offset else 0.0
    noisy = (spread.position or spread.heading or spread.articulation or spread.sensor_delay
             or spread.joints != "encoders" or spread.antenna != "tractor" or spread.filtered)
    sensors = (Sensors(position=spread.position, heading=spread.heading, articulation=spread.articulation,
                       delay=spread.sensor_delay, seed=seed, joints=spread.joints, antenna=spread.antenna,
                       filtered=spread.filtered) if noisy else None)
    if spread.servo:
        steering = Steering(tau=spread.steer_lag, delay=spread.actuator_delay)
    else:
        steering = Actuator(tau=spread.steer_lag, delay=spread.actuator_delay) if (
            spread.steer_lag or spread.actuator_delay) else None
    traction = Actuator(delay=spread.actuator_delay) if spread.actuator_delay else None
    out: dict[str, Any] = {"seed": int(seed), "mass_error": float(share), "offset": offset, "failed": ""}
    nan = float("nan")
    try:
        run = follow(ds, offset=offset, model_error=float(share), sensors=sensors, steering=steering,
                     traction=traction, geometry_error=spread.geometry_error, seed=int(seed), mu=mu,
                     dt=spread.period, follower=spread.follower, predict=spread.predict, solver=spread.solver)
    except NTrailerError as e:  # a run that blew up or broke a limit of the simulation (the lock): a failure
        return out | {"final_position_error": nan, "final_heading_error": nan, "max_path_deviation": nan,
                      "max_abs_alpha": nan, "jackknife": False, "skid": False, "max_utilisation": nan,
                      "failed": str(e)[:300]}
    alpha = float(np.max(np.abs(run.alpha.values))) if run.sizes["trailer"] else 0.0
    return out | {"final_position_error": float(run.attrs["final_position_error"]),
                  "final_heading_error": float(run.attrs["final_heading_error"]),
                  "max_path_deviation": float(run.attrs["max_path_deviation"]), "max_abs_alpha": alpha,
                  "jackknife": bool(alpha > _limit(ds)),
                  "skid": mu is not None and json.loads(run.attrs["first_skid"]) is not None,
                  "max_utilisation": float(run.attrs.get("max_utilisation", nan))}


def montecarlo(ds, runs: int = 100, *, spread: Spread | None = None, seed: int = 0, mu: float | None = 0.8,
               tolerance: tuple[float, float] = SUCCESS, scheduler: str | None = None, workers: int = 2,
               progress: Callable[[int, int], None] | None = None):
    """``runs`` seeded closed-loop runs of the plan ``ds`` (see the module docstring) and their summary.

    Parameters
    ----------
    ds : xarray.Dataset
        A plan (flat or optimal, on the inertial model).
    runs : int
        How many (at most :data:`MAX_RUNS`).
    spread : Spread, optional
        What each run draws (default: nothing; every run then is the plan followed exactly).
    seed : int
        Run ``i``'s seed is ``seed + i``.
    mu : float or None
        The grip check's friction coefficient (default 0.8; None: no check).
    tolerance : (float, float)
        The success criterion: the last axle's distance (length) and heading error (rad) at the end.
    scheduler : str, optional
        None: a local Dask cluster of ``workers`` processes; ``"synchronous"``: in this process; or the address of
        a running Dask scheduler.
    workers : int
        The local cluster's processes.
    progress : callable, optional
        ``progress(done, runs)`` after each run.

    Returns
    -------
    xarray.Dataset
        One row per ``run``: ``seed``, ``success`` and :func:`run_one`'s figures; ``attrs``: ``runs``,
        ``success_rate``, ``successes``, ``jackknives``, ``skids``, ``failures``, ``worst_path_deviation``,
        ``tolerance`` and the ``spread`` (JSON).

    Raises
    ------
    NTrailerError
        A bad count, tolerance, scheduler or spread, or a plan without traction to follow (a kinematic plan).

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> from ntrailer.plan import Waypoints, plan
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> p = plan(sled, Waypoints([[0.0, 0.0], [6.0, 0.0]]), speed=1.0, dt=0.1)
    >>> mc = montecarlo(p, 3, spread=Spread(position=0.01), scheduler="synchronous")
    >>> mc.sizes["run"], mc.attrs["success_rate"]
    (3, 1.0)
    """
    import xarray as xr

    integer("runs", runs, 1, f"a number of runs in [1, {MAX_RUNS}]")
    if runs > MAX_RUNS:
        raise field_error("runs", runs, f"a number of runs in [1, {MAX_RUNS}]")
    integer("seed", seed, 0, "a seed >= 0")
    integer("workers", workers, 1, "a number of worker processes >= 1")
    spread = Spread() if spread is None else spread
    if not isinstance(spread, Spread):
        raise field_error("spread", spread, "a ntrailer.plan.montecarlo.Spread")
    if not (isinstance(tolerance, (tuple, list)) and len(tolerance) == 2):
        raise field_error("tolerance", tolerance, "(distance, heading) of the success criterion")
    tol = tuple(moderate(f"tolerance[{k}]", t) for k, t in enumerate(tolerance))
    if not all(t > 0 for t in tol):
        raise field_error("tolerance", list(tol), "two numbers > 0")
    if ds.attrs.get("model") == "kinematic":
        raise field_error("plan", "kinematic", "a plan on the inertial model (a kinematic plan has no traction)")
    check_scheduler(scheduler)
    seeds = [seed + i for i in range(runs)]
    rows: list[dict] = []
    if scheduler == "synchronous":
        for s in seeds:
            rows.append(run_one(ds, spread, s, mu))
            if progress:
                progress(len(rows), runs)
    else:
        from dask.distributed import as_completed

        with dask_client(scheduler, workers) as client:
            futures = client.map(run_one, [ds] * runs, [spread] * runs, seeds, [mu] * runs, pure=False)
            for _ in as_completed(futures):
                if progress:
                    progress(sum(f.done() for f in futures), runs)
            rows = client.gather(futures)
    table = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    ok = ((table["final_position_error"] <= tol[0]) & (table["final_heading_error"] <= tol[1])
          & ~table["jackknife"] & ~table["skid"] & (table["failed"] == ""))
    out = xr.Dataset({k: ("run", v) for k, v in table.items() if k != "seed"} | {"success": ("run", ok)},
                     coords={"run": np.arange(runs), "seed": ("run", table["seed"])})
    dev = table["max_path_deviation"]
    out.attrs.update(runs=runs, successes=int(ok.sum()), success_rate=float(ok.mean()),
                     jackknives=int(table["jackknife"].sum()), skids=int(table["skid"].sum()),
                     failures=int((table["failed"] != "").sum()),
                     worst_path_deviation=float(np.nanmax(dev)) if np.isfinite(dev).any() else float("nan"),
                     tolerance=json.dumps(list(tol)), spread=json.dumps(asdict(spread)), seed=seed,
                     mu=-1.0 if mu is None else float(mu), unit_system=system_of(ds))
    for name, quantity in (("final_position_error", "length"), ("max_path_deviation", "length"),
                           ("final_heading_error", "angle"), ("max_abs_alpha", "angle")):
        if name in out:
            out[name].attrs.update(netcdf_attrs(quantity, system_of(ds)))
    return out
