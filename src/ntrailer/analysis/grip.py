"""Grip: every axle's side force (spec §11's constraint forces) against what its tyres can hold, ``mu`` times its
load, and where and when a run would skid.

The loads are static, on level ground: each body's weight ``m_i g`` at its centre of mass (``a_i`` ahead of its
axle) is carried by its axle and its hitch (``l_i`` ahead of the axle); a trailer's hitch load rests on the body in
front ``b_i`` behind that body's axle, and so on forward to the tractor, whose weight and hitch load its rear axle and
(steered, spec §13) its front axle ``L`` ahead share. From the last body forward, by moments about each axle:

    V_i = (m_i g a_i - V_(i+1) b_(i+1)) / l_i        (the hitch load, V_(n+1) = 0),
    N_i = m_i g + V_(i+1) - V_i                       (the axle load),

and for a steered tractor ``N_f = (m_0 g a_0 - V_1 b_1) / L``, ``N_0 = m_0 g + V_1 - N_f``; a torque-steered B0 has
one axle, which takes ``m_0 g + V_1``. Load transfer by acceleration is not modelled (the model is planar).
A load that comes out negative lifts that axle: no grip is left there.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from ..errors import field_error
from ..parsing import moderate
from ..schema import vehicle_of
from ..vehicle import Vehicle

__all__ = ["axle_loads", "grip", "skid_speed_factor", "MU_DRY_ASPHALT", "G"]

#: The friction coefficient of a tyre on dry asphalt (the default ``mu``), and standard gravity (m/s^2).
MU_DRY_ASPHALT, G = 0.8, 9.80665


def axle_loads(vehicle: Vehicle, g: float = G) -> tuple[np.ndarray, float | None]:
    """Every axle's static load (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    g : float
        Gravity (default 9.80665 m/s^2: the presets are in SI).

    Returns
    -------
    rear : numpy.ndarray, shape (n + 1,)
        Each body's axle load (N for SI vehicles).
    front : float or None
        A steered tractor's front axle load; None for a torque-steered B0.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> car = Vehicle(mass=[1000.0], inertia=[1500.0], com=[1.0], wheelbase=2.5, steer_max=0.6, steer_rate_max=1.0)
    >>> rear, front = axle_loads(car, g=10.0)
    >>> rear.tolist(), front                     # 10 kN shared 1.5 : 1 by the lever arms
    ([6000.0], 4000.0)
    """
    g = moderate("g", g)
    m, a = np.asarray(vehicle.mass), np.asarray(vehicle.com)
    ell, b = np.asarray(vehicle.drawbar), np.asarray(vehicle.hitch_offset)
    n = vehicle.n
    V = np.zeros(n + 2)  # V[i]: the hitch load of body i (i = 1..n), V[n + 1] = 0
    N = np.zeros(n + 1)
    for i in range(n, 0, -1):
        behind = V[i + 1] * (b[i] if i < n else 0.0)
        V[i] = (m[i] * g * a[i] - behind) / ell[i - 1]
        N[i] = m[i] * g + V[i + 1] - V[i]
    front = None
    if vehicle.steered:
        front = float((m[0] * g * a[0] - V[1] * (b[0] if n else 0.0)) / vehicle.wheelbase)
        N[0] = m[0] * g + V[1] - front
    else:
        N[0] = m[0] * g + V[1]
    return N, front


def grip(ds, mu: float = MU_DRY_ASPHALT, g: float = G) -> xr.Dataset:
    """How much of each axle's grip a run uses: ``|side force| / (mu load)`` over time, and the first skid.

    Parameters
    ----------
    ds : xarray.Dataset
        A Trajectory with its side forces (``simulate(..., lateral_forces=True)``).
    mu : float
        The tyre-road friction coefficient (default 0.8, dry asphalt).
    g : float
        Gravity (default 9.80665 m/s^2).

    Returns
    -------
    xarray.Dataset
        ``utilisation(time, body)`` (and ``front_utilisation(time)`` for a steered tractor): 1 is the grip's limit;
        ``attrs``: ``mu``, ``g``, the loads, and ``first_skid`` (JSON: the time, the axle and its utilisation, or
        null when none skids).

    Raises
    ------
    NTrailerError
        A Trajectory without side forces, or ``mu`` not > 0.

    Examples
    --------
    >>> from ntrailer import State, presets, simulate
    >>> car = presets.preset("car-caravan")
    >>> run = simulate(car, State(s=2.0, steer=0.3, alpha=[0.0]), 5.0, lateral_forces=True)
    >>> bool(grip(run).utilisation.max() < 1)           # at walking pace nothing skids
    True
    """
    if "lateral_force" not in ds:
        raise field_error("ds", "no lateral_force", "a Trajectory run with lateral_forces=True")
    mu = moderate("mu", mu)
    if not mu > 0:
        raise field_error("mu", mu, "> 0 (the tyre-road friction coefficient)")
    vehicle = vehicle_of(ds)
    rear, front = axle_loads(vehicle, g)
    hold = mu * np.where(rear > 0, rear, 0.0)
    side = np.abs(ds.lateral_force.values)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(hold > 0, side / hold, np.where(side > 0, np.inf, 0.0))
    out = xr.Dataset({"utilisation": (("time", "body"), use, {"units": "1", "long_name": "side force / (mu load)"})},
                     coords={"time": ds.time.values, "body": ds.body.values})
    worst = [(float(ds.time[int(np.argmax(use[:, k] > 1))]), f"B{k}", float(np.max(use[:, k])))
             for k in range(use.shape[1]) if np.any(use[:, k] > 1)]
    if front is not None and "front_lateral_force" in ds:
        f_side = np.abs(ds.front_lateral_force.values)
        f_use = f_side / (mu * front) if front > 0 else np.where(f_side > 0, np.inf, 0.0)
        out["front_utilisation"] = ("time", f_use, {"units": "1", "long_name": "front side force / (mu load)"})
        if np.any(f_use > 1):
            worst.append((float(ds.time[int(np.argmax(f_use > 1))]), "B0 front", float(np.max(f_use))))
    first = min(worst) if worst else None
    peak = max(float(np.max(use)) if use.size else 0.0, float(np.max(out["front_utilisation"])) if
               "front_utilisation" in out else 0.0)
    out.attrs.update({"max_utilisation": peak, "mu": mu, "g": float(g), "axle_loads": json.dumps(rear.tolist()),
                      "front_axle_load": -1.0 if front is None else front,
                      "first_skid": json.dumps(None if first is None else
                                               {"time": first[0], "axle": first[1], "utilisation": first[2]})})
    return out


def skid_speed_factor(g: xr.Dataset) -> float:
    """How many times faster the same motion could run before an axle skids: ``1 / sqrt(max utilisation)``.

    A copy of a run on the same path with every speed ``k`` times larger (its time ``1 / k`` times shorter) has
    every acceleration ``k^2`` times larger; spec §11's field is quadratic in the speeds, so with the applied forces
    scaled by ``k^2`` it is the same motion and every constraint force, the side forces among them, scales by
    ``k^2`` too. The utilisation then reaches 1 at ``k = 1 / sqrt(max utilisation)``. (Passive drag, linear in the
    speeds, does not scale so: with drag the factor is an estimate.)

    Parameters
    ----------
    g : xarray.Dataset
        :func:`grip`'s result.

    Returns
    -------
    float
        ``inf`` where nothing presses sideways.

    Examples
    --------
    >>> from ntrailer import State, presets, simulate
    >>> car = presets.preset("car-caravan")
    >>> k = skid_speed_factor(grip(simulate(car, State(s=2.0, steer=0.3, alpha=[0.0]), 5.0, lateral_forces=True)))
    >>> bool(k > 1)                                     # walking pace: far from skidding
    True
    """
    peak = float(g.attrs["max_utilisation"])
    return float("inf") if peak <= 0 else 1.0 / float(np.sqrt(peak))

