"""Independent verification: the reduced model [3.1] against first-principles dynamics.

:func:`verify` integrates the convoy twice — in maximal coordinates with Lagrange multipliers
(:mod:`ntrailer.verify.maximal`, nothing from spec §3–§4) and with the reduced equations — and
returns the largest discrepancy of u, omega, alpha, x, y, theta over the run; :func:`verify_suite`
runs it over random convoys. :mod:`ntrailer.verify.brackets` is the other oracle: brute-force Lie
brackets on exact jets, against which the nonholonomy recursion is tested. A new independent
check of the model goes here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..records import Record
from ..simulation import simulate
from ..state import State
from ..vehicle import Vehicle
from .maximal import accelerations_and_multipliers, integrate_maximal, velocities_from_reduced
from ..applied import Inputs, Sine
from ..errors import field_error
from ..parsing import integer, real

__all__ = ["verify", "verify_suite", "VerifyReport", "random_case", "maximal_coordinates", "reduced_from_maximal", "random_general_case",
           "random_steered_case",
           "accelerations_and_multipliers", "integrate_maximal", "velocities_from_reduced"]


def maximal_coordinates(vehicle: Vehicle, state: State, inputs=None) -> tuple[np.ndarray, np.ndarray]:
    """``(q, qdot)`` of a reduced state: headings by subtracting shape angles, velocities body by body.

    Parameters
    ----------
    vehicle : Vehicle
    state : State

    Returns
    -------
    q : numpy.ndarray, shape (n + 3,)
        ``(x, y, theta_0..theta_n)``.
    qdot : numpy.ndarray, shape (n + 3,)

    Examples
    --------
    >>> from ntrailer import State, convoy
    >>> [a.tolist() for a in maximal_coordinates(convoy(1), State(1.0, 0.0, [0.0]))]
    [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
    """
    state.check(vehicle)
    th = np.concatenate([[state.theta], state.theta - np.cumsum(state.alpha)])
    q = np.concatenate([[state.x, state.y], th])
    if vehicle.steered:  # the front wheels roll along theta_0 + delta: u = s cos(delta), L omega = s sin(delta)
        s0, d0 = state.steered_start(vehicle, inputs)
        return q, velocities_from_reduced(vehicle, q, s0 * np.cos(d0), s0 * np.sin(d0) / vehicle.wheelbase)
    return q, velocities_from_reduced(vehicle, q, state.u, state.omega)


def reduced_from_maximal(vehicle: Vehicle, Z: np.ndarray) -> np.ndarray:
    """``(u, omega, alpha, x, y, theta)`` from maximal states ``(q, qdot)``; shape ``(..., n + 5)``.

    Parameters
    ----------
    vehicle : Vehicle
    Z : array, shape (..., 2 (n + 3))
        Maximal states ``(q, qdot)``.

    Returns
    -------
    numpy.ndarray, shape (..., n + 5)

    Examples
    --------
    >>> from ntrailer import State, convoy
    >>> q, qd = maximal_coordinates(convoy(1), State(1.0, 0.0, [0.0]))
    >>> reduced_from_maximal(convoy(1), np.concatenate([q, qd])).tolist()
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    N = vehicle.n + 3
    q, qd = Z[..., :N], Z[..., N:]
    th = q[..., 2:]
    u = qd[..., 0] * np.cos(th[..., 0]) + qd[..., 1] * np.sin(th[..., 0])
    alpha = th[..., :-1] - th[..., 1:]
    return np.concatenate([u[..., None], qd[..., 2:3], alpha, q[..., :3]], axis=-1)


def verify(vehicle: Vehicle, state: State, t_final: float = 10.0, *, samples: int = 101,
           tol: float = 1e-13, inputs=None) -> dict:
    """Largest discrepancy between the reduced model and first-principles dynamics over a run.

    Returns ``{"u": ..., "omega": ..., "alpha": ..., "x": ..., "y": ..., "theta": ..., "max": ...}``
    (absolute differences, sampled at ``samples`` instants). The reduced run uses heyoka at
    machine precision, the first-principles run DOP853 at ``rtol = atol = tol``; both with the applied
    forces ``inputs`` (:class:`ntrailer.applied.Inputs`) when given.

    Parameters
    ----------
    vehicle : Vehicle
    state : State
    t_final : float
        Length of the run.
    samples : int
        Instants compared.
    tol : float
        The first-principles integrator's tolerance.
    inputs : Inputs, optional
        Applied forces, in both models.

    Returns
    -------
    dict
        The largest absolute differences of ``u, omega, alpha, x, y, theta`` and their ``max``.

    Examples
    --------
    >>> from ntrailer import State, convoy
    >>> d = verify(convoy(2), State(1.0, 0.4, [0.3, -0.2]), 2.0)
    >>> sorted(d), d["max"] < 1e-9
    (['alpha', 'max', 'omega', 'theta', 'u', 'x', 'y'], True)
    """
    q0, qd0 = maximal_coordinates(vehicle, state, inputs)
    traj = simulate(vehicle, state, t_final, dt=t_final / (samples - 1), inputs=inputs)
    steer0 = state.steered_start(vehicle, inputs)[1] if vehicle.steered else 0.0
    Z, _ = integrate_maximal(vehicle, q0, qd0, traj.time.values, tol=tol, inputs=inputs, steer0=steer0)
    Z = Z[:, : 2 * (vehicle.n + 3)]
    R = reduced_from_maximal(vehicle, Z)
    n = vehicle.n
    out = {
        "u": np.abs(R[:, 0] - traj.u.values).max(),
        "omega": np.abs(R[:, 1] - traj.omega.values).max(),
        "alpha": np.abs(R[:, 2 : 2 + n] - traj.alpha.values).max() if n else 0.0,
        "x": np.abs(R[:, -3] - traj.x.values).max(),
        "y": np.abs(R[:, -2] - traj.y.values).max(),
        "theta": np.abs(R[:, -1] - traj.theta.values).max(),
    }
    out = {k: float(v) for k, v in out.items()}
    out["max"] = max(out.values())
    return out


def random_case(rng: np.random.Generator, n: int, a_sign: int) -> tuple[Vehicle, State]:
    """A random vehicle with ``sign(a) = a_sign`` and a random state, parameters of order one.

    Parameters
    ----------
    rng : numpy.random.Generator
    n : int
    a_sign : {1, 0, -1}

    Returns
    -------
    vehicle : Vehicle
    state : State

    Examples
    --------
    >>> v, s = random_case(np.random.default_rng(0), 2, 1)
    >>> v.n, v.a > 0, len(s.alpha)
    (2, True, 2)
    """
    a = {1: rng.uniform(0.1, 0.8), 0: 0.0, -1: -rng.uniform(0.1, 0.8)}[a_sign]
    v = Vehicle(n=n, M=rng.uniform(0.5, 3), J0=rng.uniform(0.1, 1), a=a, m=rng.uniform(0.3, 2),
                J=rng.uniform(0.01, 0.5), ell=rng.uniform(0.5, 2))
    s = State(u=rng.uniform(-1.5, 1.5), omega=rng.uniform(-1, 1), alpha=rng.uniform(-1.2, 1.2, n),
              x=rng.normal(), y=rng.normal(), theta=rng.uniform(-np.pi, np.pi))
    return v, s


def random_general_case(rng: np.random.Generator, n: int):
    """A random general convoy (spec §11: every body its own mass, inertia, centre of mass, drawbar;
    hitches of both signs), a random state and random applied forces of every kind: a sine traction,
    a constant torque, drag and forces on every axle. Returns ``(vehicle, state, inputs)``.

    Parameters
    ----------
    rng : numpy.random.Generator
    n : int

    Returns
    -------
    vehicle : Vehicle
    state : State
    inputs : Inputs

    Examples
    --------
    >>> v, s, i = random_general_case(np.random.default_rng(0), 2)
    >>> v.n, v.is_source, type(i).__name__
    (2, False, 'Inputs')
    """
    v = Vehicle(mass=rng.uniform(0.5, 3, n + 1), inertia=rng.uniform(0.05, 1, n + 1), com=rng.uniform(-0.6, 0.6, n + 1),
                drawbar=rng.uniform(0.5, 2, n), hitch_offset=rng.uniform(-0.5, 0.5, n))
    s = State(u=rng.uniform(-1.5, 1.5), omega=rng.uniform(-1, 1), alpha=rng.uniform(-1.0, 1.0, n),
              x=rng.normal(), y=rng.normal(), theta=rng.uniform(-np.pi, np.pi))
    inputs = Inputs(force=Sine(rng.uniform(-0.5, 0.5), rng.uniform(0, 1), rng.uniform(1, 5), rng.uniform(0, 6)),
                    torque=rng.uniform(-0.3, 0.3), axle_drag=rng.uniform(0, 0.3, n + 1),
                    axle_force=rng.uniform(-0.2, 0.2, n + 1))
    return v, s, inputs


def random_steered_case(rng: np.random.Generator, n: int, *, rate: bool = False):
    """A random general convoy with a steered tractor (spec §13): every parameter random, hitches of both
    signs, a random wheelbase, a sine steering angle (or, with ``rate``, a sine steering rate from a random
    initial angle), sine traction, drag and forces on every axle. Returns ``(vehicle, state, inputs)``.

    Parameters
    ----------
    rng : numpy.random.Generator
    n : int
    rate : bool
        Steer by the rate (the angle integrated) instead of the angle.

    Returns
    -------
    vehicle : Vehicle
    state : State
    inputs : Inputs

    Examples
    --------
    >>> v, s, i = random_steered_case(np.random.default_rng(0), 1)
    >>> v.steered, s.omega is None, i.steer.kind
    (True, True, 'sine')
    """
    v, s, general = random_general_case(rng, n)  # its traction, drag and axle forces; the torque has no place here
    v = v.replace(wheelbase=rng.uniform(0.8, 3.0), steer_max=1.2, steer_rate_max=2.0)
    amp, period, phase = rng.uniform(0.1, 0.5), rng.uniform(2, 6), rng.uniform(0, 6)
    force, drag, axle = general.force, general.axle_drag, general.axle_force
    start = dict(alpha=s.alpha, x=s.x, y=s.y, theta=s.theta)
    if rate:
        inputs = Inputs(force=force, axle_drag=drag, axle_force=axle,
                        steer_rate=Sine(rng.uniform(-0.05, 0.05), amp, period, phase))
        state = State(s=rng.uniform(-1.5, 1.5), steer=rng.uniform(-0.4, 0.4), **start)
    else:
        inputs = Inputs(force=force, axle_drag=drag, axle_force=axle,
                        steer=Sine(rng.uniform(-0.2, 0.2), amp, period, phase))
        state = State(u=rng.uniform(-1.5, 1.5), **start)
    return v, state, inputs


#: The suite's cases per n: the sign of a and its label (the source's vehicle), a general convoy, a steered one.
CASES = ((1, "a>0"), (0, "a=0"), (-1, "a<0"), (None, "general"), ("steered", "steered"))


@dataclass(frozen=True, eq=False)
class VerifyReport(Record):
    """What :func:`verify_suite` found: one row per case, and whether every one is within ``threshold``.

    Parameters
    ----------
    seed, t_final, threshold
        As given to :func:`verify_suite`.
    rows : tuple of dict
        One per case: n, case, the discrepancies of :func:`verify`, ok.

    Examples
    --------
    >>> r = verify_suite(0, t_final=1.0)
    >>> [row["case"] for row in r.rows], r.ok
    (['a>0', 'a=0', 'a<0', 'general', 'steered'], True)
    """

    seed: int
    t_final: float
    threshold: float
    rows: tuple  #: dicts: n, case, the discrepancies of :func:`verify`, ok

    @property
    def ok(self) -> bool:
        return all(r["ok"] for r in self.rows)

    @property
    def per_n(self) -> dict[str, float]:
        """The largest discrepancy for each n."""
        out: dict[str, float] = {}
        for r in self.rows:
            out[str(r["n"])] = max(out.get(str(r["n"]), 0.0), r["max"])
        return out

    def to_dict(self) -> dict:  # with the derived fields, as `ntrailer verify --json` prints it
        return {"seed": self.seed, "t_final": self.t_final, "threshold": self.threshold, "per_n": self.per_n,
                "cases": list(self.rows), "ok": self.ok}


def verify_suite(n_max: int = 6, *, seed: int = 0, t_final: float = 10.0, threshold: float = 1e-8,
                 progress: Callable[[int, int], None] | None = None) -> VerifyReport:
    """For every n = 0..n_max, three random vehicles of the source's form (a > 0, a = 0, a < 0), one
    random general convoy with applied forces (:func:`random_general_case`) and one with a steered tractor
    (:func:`random_steered_case`), with random states, each checked by :func:`verify`; what
    ``ntrailer verify`` prints.

    Parameters
    ----------
    n_max : int
        The largest n.
    seed : int
        Of the random cases.
    t_final : float
        Length of each run.
    threshold : float
        The largest discrepancy a case may have.
    progress : callable, optional
        Called with ``(done, total)``.

    Returns
    -------
    VerifyReport

    Raises
    ------
    NTrailerError
        When ``n_max`` or ``seed`` is not an integer >= 0, or ``t_final`` or ``threshold`` is not > 0.

    Examples
    --------
    >>> r = verify_suite(1, t_final=1.0)
    >>> len(r.rows), r.ok
    (10, True)
    """
    integer("n_max", n_max, 0)
    integer("seed", seed, 0)
    if not real("t_final", t_final) > 0:
        raise field_error("t_final", t_final, "> 0 (length of each run)")
    if not real("threshold", threshold) > 0:
        raise field_error("threshold", threshold, "> 0 (largest discrepancy allowed)")
    rng = np.random.default_rng(seed)
    rows, total = [], (n_max + 1) * len(CASES)
    for n in range(n_max + 1):
        for sign, label in CASES:
            if sign is None:
                v, s, inputs = random_general_case(rng, n)
            elif sign == "steered":
                v, s, inputs = random_steered_case(rng, n)
            else:
                (v, s), inputs = random_case(rng, n, sign), None
            d = verify(v, s, t_final, inputs=inputs)
            rows.append({"n": n, "case": label, **d, "ok": d["max"] <= threshold})
            if progress is not None:
                progress(len(rows), total)
    return VerifyReport(seed=seed, t_final=float(t_final), threshold=float(threshold), rows=tuple(rows))
