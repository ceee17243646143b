"""The convoy's inertial parameters and drag from a logged run: the exact model fitted to the log (spec §11, §13).

A log is what a truck records: B0's pose (``x``, ``y``, ``theta``, GNSS-like), the joint angles (``alpha``,
encoders), a steered tractor's steering angle (``steer``, optional), and the commands (``force`` and the second
input, ``steer_rate`` or ``torque``), all noisy and sampled. :func:`identify` fits every body's mass, inertia and
centre of mass and every axle's drag coefficient (spec §11's ``m_i``, ``J_i``, ``a_i``, ``c_i``; the geometry,
drawbars, hitch offsets and wheelbase, is the nominal vehicle's, measured with a tape) by weighted least squares
on the exact field, transcribed as the optimal planner transcribes it (Hermite-Simpson between samples, every
sample's state a variable, CasADi and IPOPT: multiple shooting, stable whatever the log's direction), with a weak
prior at the nominal vehicle.

What a log can determine
------------------------
A steered tractor's convoy (spec §13) has one degree of freedom, and the constraints do no work, so the energy
equation ``dT/dt = power`` alone gives ``sdot``: the field depends on the parameters only through the kinetic
energy on the admissible motions, which has fewer coefficients than there are parameters. With ``v_0`` B0's axle
speed and ``omega_k`` body k's yaw rate, each axle moves along its body's heading, so body k's kinetic energy is
``m_k v_k^2 + (J_k + m_k a_k^2) omega_k^2`` (over 2), and the hitch's speed
``v_{k-1}^2 + b_k^2 omega_{k-1}^2 = v_k^2 + l_k^2 omega_k^2`` chains the bodies, giving

    2 T = M v_0^2 + sum_k K_k omega_k^2,   M = sum_i m_i,
    K_k = J_k + m_k a_k^2 + b_{k+1}^2 sum_{i > k} m_i - l_k^2 sum_{i >= k} m_i    (l_0 = 0, b_{n+1} = 0):

``n + 2`` combinations of the ``3 (n + 1)`` inertial parameters (:func:`combinations`). The other ``2 n + 1``
directions -- each centre of mass against its inertia, and each share of mass moved between neighbours -- are
zero directions of the log's Fisher information, whatever the maneuver (the tests check the fit's against these).
A torque-steered B0 has two degrees of freedom, and its dynamics sees more (the Chaplygin sleigh's ``m a``): fewer
directions are zero, and :attr:`Identification.null_directions` lists those the fit finds. The drag coefficients
are determined where the bodies' speeds differ (turns).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..applied import Inputs, Schedule
from ..errors import NTrailerError, field_error
from ..model import model as make_model
from ..plan.collocation import hermite_simpson
from ..records import Record
from ..vehicle import Vehicle

__all__ = ["identify", "Identification", "combinations", "excitation", "SIGMA_KEYS", "SIGMA_FLOOR", "MAX_SAMPLES"]

#: The measured channels' noise keys: B0's position (m), heading (rad), each joint angle (rad), the steering (rad).
SIGMA_KEYS = ("position", "heading", "articulation", "steer")
#: The most samples a log may have (a 60 s log at 20 Hz has 1,200).
MAX_SAMPLES = 20_000
#: A step between samples more than this many times the median is a gap in the log.
GAP = 1.5
#: A direction of the Fisher information below this share of its largest eigenvalue is a zero direction.
NULL_SHARE = 1e-9


@dataclass(frozen=True, eq=False)
class Identification(Record):
    """The fitted parameters (SI where the vehicle is: kg, kg m^2, m, N s/m).

    Attributes
    ----------
    names : tuple of str
        ``mass[i]``, ``inertia[i]``, ``com[i]`` (i = 0..n), ``drag[i]`` (the axles').
    estimate, nominal, std : numpy.ndarray
        The fit, the nominal vehicle's values (the prior's centre), and the standard deviations (the fit's
        linearisation: the inverse of the log's Fisher information plus the prior's).
    low, high : numpy.ndarray
        95 % intervals ``estimate -+ 1.96 std``.
    determined : numpy.ndarray of bool
        Whether the log alone (without the prior) pins the parameter to within ``share`` of its scale.
    null_directions : tuple of dict
        The Fisher information's zero directions, each ``{name: weight}`` (in units of each parameter's scale).
    combinations : dict
        ``{name: (estimate, std)}`` of what the log determines (:func:`combinations`).
    fisher, scale : numpy.ndarray
        The log's Fisher information on the parameters in units of their scales (``estimate = nominal + scale z``),
        and those scales (the nominal values; 1 where a nominal value is 0).
    sigma : dict
        The noise the residuals were weighted by (given, or estimated from the fit's residuals).
    residual_rms : dict
        The fit's root-mean-square residual per channel.
    iterations : int
    status : str
        IPOPT's return status.
    wall_s : float

    Examples
    --------
    :func:`identify` returns one; ``fit.table()`` prints it, ``fit.to_json()`` writes it, ``fit.value("mass[0]")``
    reads one estimate.
    """

    names: tuple
    estimate: np.ndarray
    nominal: np.ndarray
    std: np.ndarray
    low: np.ndarray
    high: np.ndarray
    determined: np.ndarray
    null_directions: tuple
    combinations: dict
    fisher: np.ndarray
    scale: np.ndarray
    sigma: dict
    residual_rms: dict
    iterations: int
    status: str
    wall_s: float

    def value(self, name: str) -> float:
        """The estimate of one parameter by name (``"mass[1]"``)."""
        return float(self.estimate[self.names.index(name)])

    def to_json(self) -> dict:
        """The fit as JSON-ready values, with the units of each parameter."""
        units = {"mass": "kg", "inertia": "kg m^2", "com": "m", "drag": "N s/m"}
        return {"parameters": {name: {"estimate": float(self.estimate[k]), "std": float(self.std[k]),
                                      "interval": [float(self.low[k]), float(self.high[k])],
                                      "nominal": float(self.nominal[k]), "determined": bool(self.determined[k]),
                                      "units": units[name.split("[")[0]]} for k, name in enumerate(self.names)},
                "combinations": {k: {"estimate": v, "std": s} for k, (v, s) in self.combinations.items()},
                "null_directions": list(self.null_directions), "sigma": self.sigma,
                "residual_rms": self.residual_rms, "iterations": self.iterations, "status": self.status,
                "wall_s": self.wall_s}

    def table(self) -> str:
        """A plain-text table of the estimates, their 95 % intervals and whether the log determines each."""
        rows = [f"{'parameter':12s} {'estimate':>12s} {'95 % interval':>27s} {'nominal':>12s}  log"]
        for k, name in enumerate(self.names):
            rows.append(f"{name:12s} {self.estimate[k]:12.5g} [{self.low[k]:12.5g}, {self.high[k]:12.5g}] "
                        f"{self.nominal[k]:12.5g}  {'determines' if self.determined[k] else 'does not determine'}")
        rows.append("determined combinations (2 T = M v0^2 + sum K_k omega_k^2):")
        rows += [f"  {k:10s} {v:12.6g} +- {s:.3g}" for k, (v, s) in self.combinations.items()]
        return "\n".join(rows)



#: An estimated noise is at least this share of the default guesses (a noise-free log is fitted as one this clean).
SIGMA_FLOOR = 1e-3

def combinations(vehicle: Vehicle, theta: np.ndarray | None = None) -> tuple[dict[str, float], np.ndarray]:
    """The ``n + 2`` combinations of the inertial parameters a log determines (module docstring): ``M`` and
    ``K_0..K_n``, and their gradient with respect to :class:`Identification`'s parameters.

    Parameters
    ----------
    vehicle : Vehicle
        The geometry (drawbars ``l_k``, hitch offsets ``b_k``) and, by default, the parameters.
    theta : numpy.ndarray, optional
        ``(m_0..m_n, J_0..J_n, a_0..a_n, ...)`` (:attr:`Identification.estimate`); drag entries are ignored.

    Returns
    -------
    dict, numpy.ndarray
        ``{"M": ..., "K_0": ..., ...}`` and the gradient ``(n + 2, len(theta))``.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> v = Vehicle(mass=[2, 1], inertia=[0.5, 0.2], com=[0.3, 0.1], drawbar=[1], hitch_offset=[0.5])
    >>> c, _ = combinations(v)
    >>> c["M"], round(c["K_0"], 6), round(c["K_1"], 6)   # 0.5 + 2 (0.09) + 0.25 (1); 0.2 + 0.01 - 1 (1)
    (3.0, 0.93, -0.79)
    """
    n, nb = vehicle.n, vehicle.n + 1
    if theta is None:
        theta = np.array([*vehicle.mass, *vehicle.inertia, *vehicle.com], dtype=float)
    m, J, a = theta[:nb], theta[nb:2 * nb], theta[2 * nb:3 * nb]
    l = np.array([0.0, *vehicle.drawbar])
    b = np.array([*vehicle.hitch_offset, 0.0])  # b[k]: the hitch behind body k (b_{k+1})
    out = {"M": float(m.sum())}
    grad = np.zeros((n + 2, len(theta)))
    grad[0, :nb] = 1.0
    for k in range(nb):
        out[f"K_{k}"] = float(J[k] + m[k] * a[k] ** 2 + b[k] ** 2 * m[k + 1:].sum() - l[k] ** 2 * m[k:].sum())
        g = grad[k + 1]
        g[nb + k] = 1.0
        g[2 * nb + k] = 2 * m[k] * a[k]
        g[k] += a[k] ** 2
        g[k + 1:nb] += b[k] ** 2
        g[k:nb] -= l[k] ** 2
    return out, grad


def excitation(vehicle: Vehicle, seconds: float = 60.0, *, speed: float = 2.0, drag: Any = None,
               seed: int = 0) -> Inputs:
    """Commands for a log that determines what a log can (:func:`identify`): forward at about ``speed`` with the
    traction swelling and easing, weaving at two periods within half the steering lock (a steered tractor) or by
    yaw-torque pulses (a torque-steered B0). Sampled every 0.5 s as schedules.

    Parameters
    ----------
    vehicle : Vehicle
    seconds : float
        The log's length (s).
    speed : float
        B0's mean speed (m/s); the run starts at it.
    drag : sequence of float, optional
        The axles' nominal drag coefficients (N s/m): the traction balances them at ``speed``, and they are the
        returned inputs' ``axle_drag`` (so that simulating the commands gives a log of that vehicle).
    seed : int
        The periods and phases are drawn from it.

    Returns
    -------
    Inputs

    Raises
    ------
    NTrailerError
        ``vehicle`` is not a Vehicle, or ``seconds`` is outside 1 to 3600.

    Examples
    --------
    >>> from ntrailer import presets
    >>> i = excitation(presets.preset("car-caravan"), 10.0)
    >>> i.force.kind, i.steer_rate.kind, len(i.force.times)
    ('schedule', 'schedule', 21)
    """
    if not isinstance(vehicle, Vehicle):
        raise field_error("vehicle", vehicle, "a Vehicle")
    if not (np.isfinite(seconds) and 1.0 <= seconds <= 3600.0):
        raise field_error("seconds", seconds, "a log's length in s, 1 to 3600")
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds + 1e-9, 0.5)
    M = float(sum(vehicle.mass))
    c = float(np.sum(drag)) if drag is not None else 0.0
    wf = 2 * np.pi / rng.uniform(6.0, 12.0)
    force = c * speed + 0.3 * M * speed * wf * np.cos(wf * t + rng.uniform(0, 2 * np.pi))
    w1, w2 = 2 * np.pi / rng.uniform(6.0, 10.0), 2 * np.pi / rng.uniform(2.5, 4.0)
    p1, p2 = rng.uniform(0, 2 * np.pi, 2)
    if vehicle.steered:
        lock = 0.5 * float(vehicle.steer_max)
        rate = lock * (0.7 * w1 * np.cos(w1 * t + p1) + 0.3 * w2 * np.cos(w2 * t + p2))
        rate -= rate.mean()
        return Inputs(force=Schedule(tuple(t), tuple(force)), steer_rate=Schedule(tuple(t), tuple(rate)),
                      axle_drag=drag)
    I0 = float(vehicle.inertia[0] + vehicle.mass[0] * vehicle.com[0] ** 2)
    torque = 0.3 * I0 * speed * (0.7 * w1 * np.cos(w1 * t + p1) + 0.3 * w2 * np.cos(w2 * t + p2))
    return Inputs(force=Schedule(tuple(t), tuple(force)), torque=Schedule(tuple(t), tuple(torque)), axle_drag=drag)


def _log_rows(log: Any, m: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], np.ndarray | None]:
    """The log's times, measured channels ``(T, k)`` with their noise keys, inputs ``(T, 2)``; checked."""
    import xarray as xr

    if not isinstance(log, xr.Dataset):
        raise field_error("log", type(log).__name__, "an xarray.Dataset (a Trajectory, or a NetCDF log read by "
                          "ntrailer.io.load_trajectory)")
    if "time" not in log.coords and "time" not in log:
        raise NTrailerError("the log has no `time`: every sample needs its time stamp (s)", field="time", value=None,
                            allowed="a time coordinate, increasing")
    t = np.asarray(log["time"].values, dtype=float)
    if t.ndim != 1 or not 10 <= t.size <= MAX_SAMPLES:
        raise field_error("time", f"{t.size} samples", f"10 to {MAX_SAMPLES} samples")
    if not np.all(np.isfinite(t)):
        raise field_error("time", "a non-finite time stamp", "finite time stamps")
    h = np.diff(t)
    if np.any(h <= 0):
        k = int(np.argmax(h <= 0)) + 1
        raise NTrailerError(f"the log's `time` must increase; sample {k} has t = {t[k]!r} after {t[k - 1]!r}",
                            field="time", value=float(t[k]), allowed="increasing time stamps")
    med = float(np.median(h))
    if np.any(h > GAP * med):
        k = int(np.argmax(h > GAP * med))
        raise NTrailerError(f"the log has a gap: {h[k]:.4g} s between t = {t[k]:.6g} and {t[k + 1]:.6g}, against "
                            f"{med:.4g} s between most samples; fit the pieces on either side separately",
                            field="time", value=float(t[k]), allowed=f"steps within {GAP} x the median")
    n = m.n
    need = ["x", "y", "theta", *(["alpha"] if n else []), *m.inputs]
    missing = [k for k in need if k not in log]
    if missing:
        raise NTrailerError(f"the log lacks {', '.join(missing)}: a log holds B0's pose (x, y, theta), the joint "
                            f"angles (alpha) and the commands ({', '.join(m.inputs)})", field=missing[0], value=None,
                            allowed=", ".join(need))
    cols, keys = [log.x.values, log.y.values, np.unwrap(log.theta.values)], ["position", "position", "heading"]
    index = [n + 2, n + 3, n + 4]
    if n:
        A = np.asarray(log.alpha.values, dtype=float).reshape(t.size, -1)
        if A.shape[1] != n:
            raise field_error("alpha", f"{A.shape[1]} joint angles", f"{n}, the vehicle's trailers")
        cols += list(A.T)
        keys += ["articulation"] * n
        index += list(range(2, 2 + n))
    if m.form == "steered" and "steer" in log:
        cols.append(log.steer.values)
        keys.append("steer")
        index.append(1)
    Y = np.column_stack(cols).astype(float)
    W = np.column_stack([np.asarray(log[k].values, dtype=float).reshape(t.size) for k in m.inputs])
    for name, arr in (("the measurements", Y), ("the commands", W)):
        if not np.all(np.isfinite(arr)):
            raise field_error("log", f"a non-finite value in {name}", "finite values")
    return t, Y, W, keys, np.array(index)


def _guess(t: np.ndarray, Y: np.ndarray, keys: list[str], index: np.ndarray, m: Any) -> np.ndarray:
    """The states at the samples from the measurements alone: the pose and shape as measured, B0's speeds from
    the smoothed positions and heading."""
    from scipy.signal import savgol_filter

    n, nx = m.n, m.n + 5
    X = np.zeros((t.size, nx))
    X[:, index] = Y
    h = float(np.median(np.diff(t)))
    win = max(5, min(t.size - (1 - t.size % 2), 2 * int(0.5 / h) + 1))
    win -= 1 - win % 2
    dx, dy, dth = (savgol_filter(X[:, i], win, 2, deriv=1, delta=h) for i in (n + 2, n + 3, n + 4))
    th = savgol_filter(X[:, n + 4], win, 2)
    u = dx * np.cos(th) + dy * np.sin(th)
    if m.form == "steered":
        L = float(m.vehicle.wheelbase)
        if "steer" not in keys:
            X[:, 1] = np.arctan2(L * dth * np.sign(u), np.abs(u) + 1e-9)
        X[:, 0] = u / np.cos(X[:, 1])
    else:
        X[:, 0], X[:, 1] = u, dth
    return X


def _sigma(sigma: Mapping[str, float] | None, keys: list[str]) -> dict[str, float] | None:
    if sigma is None:
        return None
    if not isinstance(sigma, Mapping):
        raise field_error("sigma", sigma, f"a mapping of {', '.join(SIGMA_KEYS)} to standard deviations")
    out = {}
    for k in dict.fromkeys(keys):
        if k not in sigma:
            raise field_error(f"sigma.{k}", None, "the standard deviation of a channel the log has (> 0)")
        v = sigma[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (np.isfinite(v) and v > 0):
            raise field_error(f"sigma.{k}", v, "a standard deviation > 0")
        out[k] = float(v)
    unknown = set(sigma) - set(SIGMA_KEYS)
    if unknown:
        raise field_error("sigma", sorted(unknown)[0], f"keys among {', '.join(SIGMA_KEYS)}")
    return out


def identify(log: Any, vehicle: Vehicle, *, drag: Any = None, sigma: Mapping[str, float] | None = None,
             prior: float = 0.5, share: float = 0.1, max_iter: int = 200, time_limit: float = 300.0,
             progress: Any = None) -> Identification:
    """Fit the convoy's masses, inertias, centres of mass and axle drag to a logged run (module docstring).

    The commands are taken as linear between the log's samples (as :func:`ntrailer.simulate` records a schedule);
    every sample's state is a variable of the fit, tied to the next by the exact field (Hermite-Simpson, the
    optimal planner's transcription), so an unstable run (reversing) fits as well as a stable one.

    Parameters
    ----------
    log : xarray.Dataset
        ``time`` (s, evenly sampled: a gap is refused), ``x``, ``y``, ``theta``, ``alpha(time, trailer)``, optionally
        ``steer``; the commands ``force`` and ``steer_rate`` (a steered tractor) or ``torque``.
    vehicle : Vehicle
        The nominal vehicle: its geometry is used as it is, its masses, inertias and centres of mass are the fit's
        start and the prior's centre.
    drag : sequence of float, optional
        The axles' nominal drag coefficients ``c_0..c_n`` (N s/m; default 0: the fit starts from none).
    sigma : mapping, optional
        Standard deviations of the channels: ``position`` (m), ``heading`` (rad), ``articulation`` (rad),
        ``steer`` (rad). Default: estimated from the residuals of a first fit.
    prior : float
        The prior's standard deviation, a share of each parameter's scale (its nominal value; 1 m for a centre
        of mass at the axle, 1 N s/m for a drag of 0): it only keeps the zero directions at the nominal values.
    share : float
        A parameter is ``determined`` where the log alone gives it a standard deviation within this share of its
        scale.
    max_iter, time_limit : int, float
        IPOPT's iteration bound and wall-clock bound (s); reaching either is an error that names it.
    progress : callable, optional
        Called with one line after each round of the fit (its IPOPT iterations and seconds); where it has a
        ``tick`` method, that is called at each IPOPT iteration (what a terminal's spinner shows).

    Returns
    -------
    Identification

    Raises
    ------
    NTrailerError
        A log that is not one (no time stamps, a gap, fewer than 10 or more than :data:`MAX_SAMPLES` samples, a
        channel missing, a non-finite value), a noise that is not > 0, a fit that does not converge (naming the
        bound it reached).

    Examples
    --------
    >>> from ntrailer import presets, simulate, State
    >>> v = presets.preset("car-caravan")
    >>> log = simulate(v, State(s=2.0, steer=0.0, alpha=[0.0]), 20.0, dt=0.1, inputs=excitation(v, 20.0))
    >>> fit = identify(log, v.replace(mass=(1400.0, 1200.0)), sigma=dict(position=0.05, heading=0.01,
    ...                articulation=0.005, steer=0.002))
    >>> M, std = fit.combinations["M"]      # the total mass, 1600 + 1300 kg, from a nominal 2600 kg
    >>> bool(abs(M - 2900.0) < 1e-3 * 2900), len(fit.null_directions)   # a log without noise: 3 = 2 n + 1
    (True, 3)
    """
    import casadi as ca
    import scipy.sparse as sp
    import scipy.sparse.linalg as spl

    start = _time.perf_counter()
    m = make_model(vehicle)
    n, nb, nx = vehicle.n, vehicle.n + 1, vehicle.n + 5
    for name, value, lo in (("prior", prior, 0.0), ("share", share, 0.0), ("time_limit", time_limit, 0.0)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and value > lo):
            raise field_error(name, value, "a number > 0")
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or not 1 <= max_iter <= 10_000:
        raise field_error("max_iter", max_iter, "an integer, 1 to 10000")
    c0 = np.zeros(nb) if drag is None else np.asarray(drag, dtype=float).reshape(-1)
    if c0.size != nb or not np.all(np.isfinite(c0)) or np.any(c0 < 0):
        raise field_error("drag", drag, f"{nb} coefficients >= 0 (N s/m), one per axle")
    t, Y, W, keys, index = _log_rows(log, m)
    sig = _sigma(sigma, keys)

    names = [f"{k}[{i}]" for k in ("mass", "inertia", "com", "drag") for i in range(nb)]
    nominal = np.array([*vehicle.mass, *vehicle.inertia, *vehicle.com, *c0], dtype=float)
    scale = np.where(nominal != 0, np.abs(nominal), 1.0)
    npar = nominal.size

    # the field with the parameters as unknowns z (theta = nominal + scale z)
    z = ca.SX.sym("z", npar)
    th = [nominal[i] + scale[i] * z[i] for i in range(npar)]
    p = [*th[:3 * nb], *(float(x) for x in vehicle.drawbar), *(float(x) for x in vehicle.hitch_offset)]
    x, w = ca.SX.sym("x", nx), ca.SX.sym("w", 2)
    rhs = m.planning_field([x[i] for i in range(nx)], [w[0], w[1]], ca, drag=th[3 * nb:], p=p)
    f = ca.Function("f", [x, w, z], [ca.vertcat(*rhs)])
    N = t.size
    H = ca.repmat(ca.DM(np.diff(t)[None, :]), nx, 1)

    opti = ca.Opti()
    X, Xm, Z = opti.variable(nx, N), opti.variable(nx, N - 1), opti.variable(npar)
    Fk = f.map(N)(X, W.T, ca.repmat(Z, 1, N))
    Fm = f.map(N - 1)(Xm, (0.5 * (W[:-1] + W[1:])).T, ca.repmat(Z, 1, N - 1))
    midpoint, defect = hermite_simpson(X, Xm, Fk, Fm, H)  # spec §14's transcription
    opti.subject_to(defect == 0)
    opti.subject_to(midpoint == 0)
    opti.subject_to(opti.bounded(-0.99, Z[:nb], 10.0))  # masses stay > 0
    opti.subject_to(opti.bounded(-0.99, Z[nb:2 * nb], 10.0))  # inertias too
    weights = opti.parameter(len(keys))
    R = (X[index.tolist(), :] - ca.DM(Y.T)) * ca.repmat(weights, 1, N)
    opti.minimize(0.5 * ca.sumsqr(R) + 0.5 * ca.sumsqr(Z) / prior ** 2)
    X0 = _guess(t, Y, keys, index, m)
    opti.set_initial(X, X0.T)
    opti.set_initial(Xm, (0.5 * (X0[:-1] + X0[1:])).T)
    opti.set_initial(Z, 0.0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": max_iter, "tol": 1e-9,
                                                 "max_wall_time": float(time_limit), "sb": "yes"})
    guess = {"position": 0.05, "heading": 0.01, "articulation": 0.005, "steer": 0.005}
    used = dict(sig) if sig is not None else {k: guess[k] for k in set(keys)}
    iterations = 0
    rounds = 1 if sig is not None else 2
    tick = getattr(progress, "tick", None)
    for round_ in range(rounds):
        opti.set_value(weights, [1.0 / used[k] for k in keys])
        if tick is not None:
            opti.callback(lambda i, r=round_: tick(f"round {r + 1} of {rounds}, IPOPT iteration {i}"))
        began = _time.perf_counter()
        try:
            sol = opti.solve()
        except RuntimeError as exc:
            status = opti.stats().get("return_status", str(exc))
            bound = {"Maximum_Iterations_Exceeded": f"max_iter = {max_iter}",
                     "Maximum_WallTime_Exceeded": f"time_limit = {time_limit:g} s"}.get(status)
            raise NTrailerError(f"the fit did not converge (IPOPT: {status})" + (f"; it reached {bound}" if bound else
                                "; is the log from this vehicle, and the commands' units N and rad/s (or N m)?"),
                                field="max_iter" if bound and "iter" in bound else "time_limit" if bound else "log",
                                value=status, allowed="a log the model can fit") from None
        iterations += int(sol.stats()["iter_count"])
        if progress is not None:
            progress(f"round {round_ + 1} of {rounds}" + (" (the noise then estimated from its residuals)" if
                     sig is None and round_ == 0 else "") + f": {int(sol.stats()['iter_count'])} IPOPT iterations in "
                     f"{_time.perf_counter() - began:.2g} s")
        resid = sol.value(X)[index.tolist(), :].T - Y
        if sig is None:  # the noise of each channel from the residuals, then the fit again with those weights (a
            # noise-free log, a simulated one, would weigh its channels without bound: floored at SIGMA_FLOOR of
            # the guesses, 50 um and 10 urad, cleaner than any sensor)
            used = {k: max(float(np.sqrt(np.mean(resid[:, [j for j, kk in enumerate(keys) if kk == k]] ** 2))),
                           SIGMA_FLOOR * guess[k]) for k in set(keys)}
            opti.set_initial(sol.value_variables())
    zhat = np.atleast_1d(sol.value(Z))

    # the fit's linearisation: the Gauss-Newton matrix on every variable, reduced by the transcription's
    # equalities (a KKT solve per parameter), gives the parameters' covariance
    v, g = opti.x, opti.g
    eq = ca.Function("fit_jacobians", [v, weights], [ca.jacobian(ca.vec(R), v), ca.jacobian(g, v)])
    wvals = [1.0 / used[k] for k in keys]
    Jr, G = (sp.csc_matrix(M_.sparse()) for M_ in eq(sol.value(v), wvals))
    neq = 2 * nx * (N - 1)
    G = G[:neq]  # the transcription's equalities (the bounds on z come after them and are inactive at a fit)
    zpos = np.array(ca.Function("where", [v], [Z])(ca.DM(np.arange(v.shape[0])))).ravel().astype(int)
    prec = np.zeros(v.shape[0])
    prec[zpos] = 1.0 / prior ** 2
    K = sp.bmat([[(Jr.T @ Jr + sp.diags(prec)).tocsc(), G.T], [G, None]]).tocsc()
    E = np.zeros((K.shape[0], npar))
    E[zpos, np.arange(npar)] = 1.0
    S = spl.splu(K).solve(E)[zpos]
    cov = 0.5 * (S + S.T)  # scaled units
    fisher = np.linalg.inv(cov) - np.eye(npar) / prior ** 2
    fisher = 0.5 * (fisher + fisher.T)
    lam, V = np.linalg.eigh(fisher)
    null = tuple({names[i]: round(float(V[i, j]), 6) for i in range(npar) if abs(V[i, j]) > 1e-3}
                 for j in range(npar) if lam[j] <= NULL_SHARE * lam[-1])
    lam_c = np.clip(lam, NULL_SHARE * lam[-1], None)
    data_var = (V / lam_c) @ V.T
    determined = np.sqrt(np.diag(data_var)) <= share

    est = nominal + scale * zhat
    std = np.sqrt(np.diag(cov)) * scale
    covp = cov * np.outer(scale, scale)
    comb, grad = combinations(vehicle, est)
    comb_std = np.sqrt(np.einsum("ij,jk,ik->i", grad, covp, grad))
    rms = {k: float(np.sqrt(np.mean(resid[:, [j for j, kk in enumerate(keys) if kk == k]] ** 2))) for k in set(keys)}
    return Identification(names=tuple(names), estimate=est, nominal=nominal, std=std, low=est - 1.96 * std,
                          high=est + 1.96 * std, determined=determined, null_directions=null,
                          combinations={k: (val, float(s)) for (k, val), s in zip(comb.items(), comb_std)},
                          fisher=fisher, scale=scale,
                          sigma=used, residual_rms=rms, iterations=iterations,
                          status=str(sol.stats()["return_status"]), wall_s=_time.perf_counter() - start)
