"""Lateral axle forces from the reduced state, by Newton–Euler from the last body forward (spec §11).

Body B_i (mass ``m_i``, inertia ``J_i`` about its centre of mass ``r_i = p_i + a_i e_i``) carries the
side force ``F_i l_i`` of its axle and the applied force ``g_i e_i`` (``g_i = f_i - c_i u_i``, plus the
traction on B0) at its axle midpoint ``p_i``, the hitch force ``H_i`` from the body in front at its
hitch ``p_i + l_i e_i``, and ``-H_(i+1)`` at the hitch of the body behind, ``b_(i+1)`` behind ``p_i``:

    m_i rddot_i = F_i l_i + g_i e_i + H_i - H_(i+1),
    J_i omegadot_i = -a_i F_i + (l_i - a_i) H_i . l_i + (b_(i+1) + a_i) H_(i+1) . l_i,

with ``H_(n+1) = 0``; so, from the last body forward,
``H_i . l_i = (J_i omegadot_i + a_i m_i rddot_i . l_i - b_(i+1) H_(i+1) . l_i) / l_i``,
``H_i . e_i = m_i rddot_i . e_i - g_i + H_(i+1) . e_i``, ``F_i = m_i rddot_i . l_i - H_i . l_i + H_(i+1) . l_i``,
and for B0 ``F_0 = m_0 rddot_0 . l_0 + H_1 . l_0``. The centre of mass accelerates as
``rddot_i = (udot_i - a_i omega_i^2) e_i + (u_i omega_i + a_i omegadot_i) l_i``; every body's
``(udot_i, omegadot_i)`` is the time derivative of :func:`ntrailer.mechanics.body_speeds` along the
field, taken by a complex step. Tested against the multipliers of the first-principles solver
(:mod:`ntrailer.verify`).
"""

from __future__ import annotations

import numpy as np

from . import mechanics
from .vehicle import Vehicle
from .applied import COASTING, drag_force_arrays

__all__ = ["lateral_forces", "newton_euler"]


def lateral_forces(vehicle: Vehicle, states: np.ndarray, *, inputs=None, times=None, steer=None,
                   steer_rate=None):
    """Side force on every axle, ``(..., n + 1)``, positive towards the left of each heading.

    ``states`` has shape ``(..., n + 5)``: ``(u, omega, alpha, x, y, theta)``; with applied forces
    ``inputs`` (:class:`ntrailer.applied.Inputs`) give the sample ``times`` too. Units are those of
    mass x length / time^2 (newtons for SI inputs). The result does not depend on the pose.

    Parameters
    ----------
    vehicle : Vehicle
    states : array_like, shape (..., n + 5)
        Integrated states.
    inputs : Inputs, optional
        Applied forces (default: none).
    times : array_like, optional
        The states' times (needed with time-dependent inputs).

    steer, steer_rate : array_like, shape (...), optional
        A steered tractor's (spec §13) steering angle and rate at the states (which hold ``(u, omega)``).

    Returns
    -------
    array, shape (..., n + 1)
        The side force on every axle; for a steered tractor ``(rear, front)``: the rear axles' and, shape
        ``(...)``, the front axle's, positive towards the left of the front wheels. B0's two side forces
        follow from its lateral and moment equations, ``F_f cos(delta) = (J_0 omegadot + a_0 m_0 rddot_0 . l_0
        - b_1 H_1 . l_0) / L`` and ``F_f sin(delta) = g_0 - H_1 . e_0 - m_0 rddot_0 . e_0``.

    Examples
    --------
    >>> from ntrailer import chaplygin_sleigh
    >>> # a sleigh with its centre of mass on the axle, turning steadily: the centripetal force m u omega
    >>> lateral_forces(chaplygin_sleigh(M=2.0, J0=0.5, a=0.0), np.array([1.0, 0.5, 0.0, 0.0, 0.0])).tolist()
    [1.0]
    """
    n = vehicle.n
    states = np.asarray(states, dtype=float)[..., : n + 5]
    inputs = (inputs or COASTING).for_vehicle(n)
    p = mechanics.parameters(vehicle)
    called = states  # what a Python input is called with: the integrated state (a steered tractor's (s, delta, ...))
    if vehicle.steered:
        L0, d0 = vehicle.wheelbase, np.asarray(steer, dtype=float)
        sf0 = states[..., 0] * np.cos(d0) + states[..., 1] * L0 * np.sin(d0)
        called = np.concatenate([sf0[..., None], d0[..., None], states[..., 2:]], axis=-1)
    if inputs.coasting:
        F = T = np.zeros(states.shape[:-1])
    else:
        flat_t, flat_y = np.ravel(times), called.reshape(-1, n + 5)
        F, T = ((np.array([float(s(t, y)) for t, y in zip(flat_t, flat_y)]) if s.kind == "function" else
                 np.broadcast_to(s(flat_t), flat_t.shape).astype(float)).reshape(states.shape[:-1])
                for s in (inputs.force, inputs.torque))
    c, f = drag_force_arrays(inputs, n)
    turned = None  # a steered tractor's (cos delta, sin delta)
    if vehicle.steered:  # (u, omega) -> (s, delta), the steered field, and back: udot, omegadot
        L, d = vehicle.wheelbase, np.asarray(steer, dtype=float)
        dd = np.zeros_like(d) if steer_rate is None else np.asarray(steer_rate, dtype=float)
        cd, sd = np.cos(d), np.sin(d)
        turned = (cd, sd)
        sf = states[..., 0] * cd + states[..., 1] * L * sd  # s = u cos + L omega sin (u = s cos, L omega = s sin)
        ys = np.concatenate([sf[..., None], d[..., None], states[..., 2:]], axis=-1)
        rate = mechanics.vector_field(ys, p, force=F, drag=c, axle_force=f, wheelbase=L, steer_rate=dd)
        sdot = rate[..., 0]
        rate = rate.copy()
        rate[..., 0], rate[..., 1] = sdot * cd - sf * sd * dd, (sdot * sd + sf * cd * dd) / L
    else:
        rate = mechanics.vector_field(states, p, force=F, torque=T, drag=c, axle_force=f)
    u, w, al = states[..., 0], states[..., 1], states[..., 2 : 2 + n]
    # every body's speeds and, by a complex step along the flow, their rates
    scale = np.maximum(1.0, np.max(np.abs(rate[..., : n + 2]), axis=-1))
    h = 1e-20 / scale
    us, ws = mechanics.body_speeds(u + 1j * h * rate[..., 0], w + 1j * h * rate[..., 1],
                                   al + 1j * h[..., None] * rate[..., 2 : 2 + n], p)
    U, W, Ud, Wd = us.real, ws.real, us.imag / h[..., None], ws.imag / h[..., None]
    g = f - c * U
    cols = lambda A: [A[..., i] for i in range(n + 1)]  # noqa: E731
    rear, front = newton_euler(vehicle, cols(U), cols(W), cols(Ud), cols(Wd), [al[..., k] for k in range(n)],
                               cols(g), np, force=F, steer=turned)
    out = np.stack([np.broadcast_to(r, states.shape[:-1]) for r in rear], axis=-1)
    return out if front is None else (out, front)


def newton_euler(vehicle: Vehicle, U, W, Ud, Wd, alpha, g, lib=np, *, force=None, steer=None) -> tuple[list, object]:
    """Every axle's side force from every body's speeds and their rates (the module docstring's recursion), for
    arrays or scalar expressions (CasADi: ``lib`` gives ``cos`` and ``sin``).

    Parameters
    ----------
    vehicle : Vehicle
    U, W, Ud, Wd : sequence, length n + 1
        Every body's axle speed and yaw rate (:func:`ntrailer.mechanics.body_speeds`) and their time derivatives.
    alpha : sequence, length n
        The shape angles.
    g : sequence, length n + 1
        The applied force along each body's heading at its axle (``f_i - c_i u_i``; B0's without the traction).
    lib : module
        The namespace of ``cos`` and ``sin``.
    force : optional
        The traction (a steered tractor's front axle needs it).
    steer : (cos delta, sin delta), optional
        A steered tractor's: then B0's rear and front side forces split by its two equations.

    Returns
    -------
    rear : list, length n + 1
        Every axle's side force, positive towards the left of its heading.
    front : object or None
        A steered tractor's front axle's, positive towards the left of the front wheels.

    Examples
    --------
    A sleigh with its centre of mass on the axle turning steadily at u = 1, omega = 0.5: m u omega.

    >>> from ntrailer import chaplygin_sleigh
    >>> newton_euler(chaplygin_sleigh(M=2.0, J0=0.5, a=0.0), [1.0], [0.5], [0.0], [0.0], [], [0.0])[0]
    [1.0]
    """
    n = vehicle.n
    m, J, a = vehicle.mass, vehicle.inertia, vehicle.com
    acc_e = [Ud[i] - a[i] * W[i] ** 2 for i in range(n + 1)]
    acc_l = [U[i] * W[i] + a[i] * Wd[i] for i in range(n + 1)]
    out: list = [None] * (n + 1)
    He = Hl = 0.0  # H_(i+1) in body i's frame
    for i in range(n, 0, -1):
        b_next = vehicle.hitch_offset[i] if i < n else 0.0
        ell = vehicle.drawbar[i - 1]
        hl = (J[i] * Wd[i] + a[i] * m[i] * acc_l[i] - b_next * Hl) / ell
        he = m[i] * acc_e[i] - g[i] + He
        out[i] = m[i] * acc_l[i] - hl + Hl
        # H_i seen from body i-1's frame: e_i = cos(alpha_i) e_(i-1) - sin(alpha_i) l_(i-1)
        ca, sa = lib.cos(alpha[i - 1]), lib.sin(alpha[i - 1])
        He, Hl = he * ca + hl * sa, -he * sa + hl * ca
    if steer is None:
        out[0] = m[0] * acc_l[0] + Hl
        return out, None
    cd, sd = steer
    b1 = vehicle.hitch_offset[0] if n else 0.0
    Fc = (J[0] * Wd[0] + a[0] * m[0] * acc_l[0] - b1 * Hl) / vehicle.wheelbase  # F_f cos(delta)
    Fs = (g[0] + force) - He - m[0] * acc_e[0]  # F_f sin(delta): traction acts along e_0
    front = Fc * cd + Fs * sd
    out[0] = m[0] * acc_l[0] + Hl - front * cd
    return out, front
