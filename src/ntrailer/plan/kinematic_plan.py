"""An optimal plan on the kinematic model (spec §15): its intervals integrated, and its controls replayed.

The optimal planner (:mod:`ntrailer.plan.optimal`) transcribes every form of the convoy the same way; with
``model="kinematic"`` its states are B0's rear-axle speed ``u`` and steering angle ``delta`` (a torque-steered B0:
its yaw rate) ahead of the shape and pose, and its controls their rates, linear on each interval
(:class:`ntrailer.model.Kinematic`). Between two nodes ``u`` and ``delta`` are then the quadratics those controls
integrate to, exactly, and the pose and shape follow by the kinematic model itself
(:func:`ntrailer.engines.kinematic_engine.integrate_kinematic`, DOP853 at ``1e-10``). This module does that and
labels the result as a Trajectory (spec §15's variables, with ``acceleration`` and ``steer_rate`` the controls).
"""

from __future__ import annotations

import numpy as np

from ..engines.kinematic_engine import integrate_kinematic
from ..model import Kinematic
from ..schema import trajectory, variable
from ..state import State
from ..vehicle import Vehicle

__all__ = ["stitch", "replay", "plan_trajectory"]

#: The kinematic integration's tolerance (rtol = atol of DOP853).
TOL = 1e-10


def _pieces(U: np.ndarray, h: float, k: int, first: float, second: float):
    """B0's speed and second input on interval ``k`` at local time ``tau``: the quadratics of linear controls."""
    a0, a1 = float(U[0, k]), float(U[0, k + 1])
    r0, r1 = float(U[1, k]), float(U[1, k + 1])

    def speed(tau, z=None):
        return first + a0 * tau + (a1 - a0) * tau * tau / (2 * h)

    def other(tau, z=None):
        return second + r0 * tau + (r1 - r0) * tau * tau / (2 * h)
    return speed, other


def _integrate(vehicle: Vehicle, Z: np.ndarray, U: np.ndarray, h: float, grid: np.ndarray, k: int, z: np.ndarray):
    """Interval ``k`` from the planner's state ``z`` (``(u, second, alpha, x, y, theta)``): the planner's rows at
    ``grid`` (local times) and the number of evaluations."""
    n = vehicle.n
    speed, other = _pieces(U, h, k, float(z[0]), float(z[1]))
    pose = np.array([z[n + 2], z[n + 3], z[n + 4], *z[2 : 2 + n]], dtype=float)
    P, evals = integrate_kinematic(vehicle, pose, grid, speed, other, tol=TOL)
    rows = np.column_stack([speed(grid), other(grid), P[:, 3:], P[:, :3]])
    return rows, evals


def plan_trajectory(vehicle: Vehicle, times: np.ndarray, rows: np.ndarray, controls: np.ndarray, attrs: dict):
    """The Trajectory of a kinematic plan from the planner's rows ``(u, second, alpha, x, y, theta)`` and controls.

    Parameters
    ----------
    vehicle : Vehicle
    times : array, shape (T,)
    rows : array, shape (T, n + 5)
    controls : array, shape (T, 2)
        B0's acceleration and the second input's rate.
    attrs : dict

    Returns
    -------
    xarray.Dataset
        The Trajectory layout (a steered tractor's ``front_speed = u / cos(delta)``, ``steer``, ``steer_rate``; a
        torque-steered B0's ``u``, ``omega``), with ``acceleration`` (and ``yaw_acceleration``).

    Examples
    --------
    >>> from ntrailer import presets
    >>> car = presets.preset("car-caravan")
    >>> rows = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
    >>> ds = plan_trajectory(car, np.array([0.0, 1.0]), rows, np.zeros((2, 2)), {})
    >>> float(ds.front_speed[0]), float(ds.axle_x[1, 0]), "acceleration" in ds
    (1.0, 1.0, True)
    """
    states = np.array(rows, dtype=float)
    if vehicle.steered:  # the dynamic layout (s, delta, ...): s = u / cos(delta) (spec §13)
        states[:, 0] = rows[:, 0] / np.cos(rows[:, 1])
        ds = trajectory(vehicle, times, states, attrs, steer_rate=controls[:, 1])
    else:
        ds = trajectory(vehicle, times, states, attrs)
        ds["yaw_acceleration"] = variable("yaw_acceleration", controls[:, 1], vehicle.units)
    ds["acceleration"] = variable("acceleration", controls[:, 0], vehicle.units)
    return ds


def _controls_at(U: np.ndarray, T: float, t: np.ndarray) -> np.ndarray:
    nodes = np.linspace(0.0, T, U.shape[1])
    return np.column_stack([np.interp(t, nodes, U[0]), np.interp(t, nodes, U[1])])


def stitch(vehicle: Vehicle, sol: dict, tr, m: int, passive=None):
    """The kinematic plan between its nodes: each interval integrated from its node with its controls (``m``
    samples each), joined; and each interval's local error (the last axle's distance from the next node).

    Parameters
    ----------
    vehicle : Vehicle
    sol : dict
        The planner's solution (``Z``, ``U``, ``T``).
    tr
        Its transcription (for the poses of the nodes).
    m : int
        Samples per interval.
    passive : Inputs, optional
        Not used: passive forces do not enter the kinematic model.

    Returns
    -------
    ds : xarray.Dataset
    local : numpy.ndarray
        Each interval's local error (length).

    Examples
    --------
    A sled's time-optimal run of 4 from rest to rest at ``|a| <= 1`` (:func:`ntrailer.plan.optimal.optimal_plan`
    stitches its intervals with this):

    >>> from ntrailer import State, Vehicle
    >>> from ntrailer.plan.limits import Limits
    >>> from ntrailer.plan.optimal import Scene, optimal_plan
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> sc = Scene(start=State(u=0.0, omega=0.0), goal=(4.0, 0.0, 0.0), limits=Limits(max_force=1.0), effort_weight=0.0)
    >>> ds = optimal_plan(sled, sc, model="kinematic", intervals=16)
    >>> round(float(ds.axle_x[-1, 0]), 6), bool(4.0 <= float(ds.time[-1]) < 4.0 * (1 + 1 / 16))
    (4.0, True)
    """
    U, Z, T = sol["U"], sol["Z"], sol["T"]
    N = U.shape[1] - 1
    h = T / N
    grid = np.linspace(0.0, h, m + 1)
    rows, times, ends, evals = [], [], [], 0
    for k in range(N):
        st, e = _integrate(vehicle, Z, U, h, grid, k, Z[:, k])
        evals += e
        ends.append(st[-1])
        keep = slice(None) if k == N - 1 else slice(0, -1)
        rows.append(st[keep])
        times.append(k * h + grid[keep])
    X, Y = (np.asarray(a) for a in tr.poses.map(N + 1)(Z)[:2])
    Xe, Ye = (np.asarray(a) for a in tr.poses.map(N)(np.array(ends).T)[:2])
    local = np.hypot(Xe[-1] - X[-1, 1:], Ye[-1] - Y[-1, 1:])
    t = np.concatenate(times)
    ds = plan_trajectory(vehicle, t, np.concatenate(rows), _controls_at(U, T, t), {
        "engine": "optimal", "tol": TOL, "steps": evals, "compile_s": 0.0, "wall_s": 0.0})
    return ds, local


def replay(vehicle: Vehicle, sol: dict, start: State, *, dt: float, inputs=None, engine: str = "auto",
           tol: float | None = None):
    """The kinematic plan's controls integrated from ``start`` without feedback (its open-loop drift).

    Parameters
    ----------
    vehicle : Vehicle
    sol : dict
    start : State
    dt : float
        Sample spacing (about; each interval gets a whole number of samples).
    inputs, engine, tol
        Not used (the kinematic model has no forces; it is integrated by DOP853 at ``TOL``).

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    >>> from ntrailer import State, Vehicle
    >>> sled = Vehicle(mass=[1.0], inertia=[0.5])
    >>> run = replay(sled, {"U": np.array([[1.0, 1.0], [0.0, 0.0]]), "T": 2.0}, State(u=0.0, omega=0.0), dt=0.5)
    >>> round(float(run.axle_x[-1, 0]), 9)     # a = 1 for 2: x = t^2 / 2
    2.0
    """
    U, T = sol["U"], sol["T"]
    N = U.shape[1] - 1
    h = T / N
    m = max(1, round(h / dt))
    grid = np.linspace(0.0, h, m + 1)
    z = Kinematic(vehicle).planning_vector(start)
    rows, times = [], []
    for k in range(N):
        st, _ = _integrate(vehicle, None, U, h, grid, k, z)
        z = st[-1]
        keep = slice(None) if k == N - 1 else slice(0, -1)
        rows.append(st[keep])
        times.append(k * h + grid[keep])
    t = np.concatenate(times)
    return plan_trajectory(vehicle, t, np.concatenate(rows), _controls_at(U, T, t), {"engine": "kinematic replay"})
