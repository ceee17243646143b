"""The general convoy's mechanics (spec §11), written once per representation.

Every body B_i has mass ``m_i``, inertia ``J_i`` about its own centre of mass and centre of mass
``a_i`` ahead of its axle midpoint; hitch i lies ``b_i`` behind B_(i-1)'s axle and B_i's axle
``l_i`` behind the hitch. With B0's speeds ``v = (u, omega)``:

* velocity recursion ``(u_i, omega_i) = K_i(alpha_i) (u_(i-1), omega_(i-1))``,
  ``K_i = [[cos a_i, b_i sin a_i], [sin a_i / l_i, -b_i cos a_i / l_i]]``, ``alphadot_i = omega_(i-1) - omega_i``;
  ``Phi_i = K_i ... K_1`` so ``(u_i, omega_i) = Phi_i v``;
* mass matrix ``MM(alpha) = sum_i Phi_i^T diag(m_i, J_i + m_i a_i^2) Phi_i`` (never singular);
* velocity-product terms ``h = sum_i Phi_i^T (m_i (c_i1 - a_i omega_i^2), m_i a_i u_i omega_i + (J_i + m_i a_i^2) c_i2)``
  with ``c_i = Phidot_i v``, by the forward recursion ``c_i = K_i'(alpha_i) alphadot_i v_(i-1) + K_i c_(i-1)``;
  ``K_i' v_(i-1) = (-l_i omega_i, u_i / l_i)``, which the code uses;
* generalized forces ``Q = (F, tau) + sum_i (f_i - c_i u_i) Phi_i[row 0]`` (traction F and yaw torque
  tau on B0, force f_i along each axle, viscous axle drag c_i);
* ``MM vdot = Q - h``, a 2x2 solve; no division by any ``cos alpha_k``;
* a steered tractor (spec §13, ``wheelbase`` L given): ``v = w(delta) s`` with ``w = (cos delta, sin delta / L)``
  and ``(w^T MM w) sdot = w^T (Q - h - MM w_delta deltadot s)``, ``w_delta = (-sin delta, cos delta / L)``: the
  same ``MM``, ``h`` and ``Q``, the state starting with ``(s, delta)`` and ``deltadot`` the steering rate.

The integrated state is the source's: ``y = (u, omega, alpha_1..alpha_n, x, y, theta)``. The
vehicle's parameters travel as one vector (:func:`parameters`):
``(m_0..m_n, J_0..J_n, a_0..a_n, l_1..l_n, b_1..b_n)``.

Two definitions, and no third anywhere (DESIGN.md rule 8):

* :func:`field_expressions` builds the field from any scalar algebra with ``+ - * /`` and a ``lib``
  namespace holding ``cos`` and ``sin`` (heyoka expressions, SymPy symbols, floats), in one forward
  pass. A parameter given as the Python number 0 is a *structural* zero: the terms it multiplies
  are not built at all, so the source's vehicle (``b_i = 0``, trailers' ``a_i = 0``) gets a short
  expression (``MM`` diagonal, ``Phi_i``'s second column zero).
* :func:`vector_field` works on arrays (NumPy, or ``jax.numpy``), vectorised over leading axes. The
  products ``Phi_i`` are a prefix scan of 2x2 matrices in ``log2 n`` vectorised rounds
  (Hillis & Steele, CACM 29 (1986)); ``c_i = Phidot_i v`` is a complex step
  [Squire & Trapp, SIAM Rev. 40 (1998)] through the same scan at ``alpha + i h alphadot``, exact to
  rounding for tiny ``h``. (So the array form is not itself analytic: a complex-step Jacobian takes
  the expression form with ``lib = numpy``, as :mod:`ntrailer.analysis.equilibria` does.)
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = [
    "parameters",
    "parameter_count",
    "unpack",
    "field_expressions",
    "vector_field",
    "steered_speeds",
    "body_speeds",
    "mass_matrix",
    "energy",
    "power",
]


def parameter_count(n: int) -> int:
    """Length of :func:`parameters` for ``n`` trailers: ``5 n + 3`` (spec §11's per-body fields).

    Parameters
    ----------
    n : int
        The number of trailers.

    Returns
    -------
    int

    Examples
    --------
    >>> parameter_count(1)
    8
    """
    return 5 * n + 3


def parameters(vehicle: Any) -> np.ndarray:
    """``(m_0..m_n, J_0..J_n, a_0..a_n, l_1..l_n, b_1..b_n)`` of a :class:`~ntrailer.Vehicle`.

    Parameters
    ----------
    vehicle : Vehicle
        Any convoy (the source's form is the special case of spec §11).

    Returns
    -------
    numpy.ndarray, shape (5 n + 3,)

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> p = parameters(Vehicle(mass=[2, 1], inertia=[0.5, 0.2], com=[0.3, 0], drawbar=[1], hitch_offset=[0]))
    >>> p.tolist()
    [2.0, 1.0, 0.5, 0.2, 0.3, 0.0, 1.0, 0.0]
    """
    return np.array([*vehicle.mass, *vehicle.inertia, *vehicle.com, *vehicle.drawbar, *vehicle.hitch_offset],
                    dtype=float)


def unpack(p: Sequence[Any], n: int) -> tuple[list, list, list, list, list]:
    """Split a parameter vector into ``mass, inertia, com`` (n + 1 each) and ``drawbar, hitch`` (n each).

    Parameters
    ----------
    p : sequence
        The :func:`parameters` layout (numbers, symbols or expressions).
    n : int
        The number of trailers.

    Returns
    -------
    mass, inertia, com, drawbar, hitch : list

    Examples
    --------
    >>> unpack([2.0, 1.0, 0.5, 0.2, 0.3, 0.0, 1.0, 0.0], 1)
    ([2.0, 1.0], [0.5, 0.2], [0.3, 0.0], [1.0], [0.0])
    """
    k = n + 1
    return (list(p[0:k]), list(p[k : 2 * k]), list(p[2 * k : 3 * k]), list(p[3 * k : 3 * k + n]),
            list(p[3 * k + n : 3 * k + 2 * n]))


# ---------------------------------------------------------------------------------------------
# Expression-building definition (heyoka, SymPy, floats), with structural zeros
# ---------------------------------------------------------------------------------------------
def _zero(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and x == 0


def _one(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and x == 1


def _mul(*xs: Any) -> Any:
    if any(_zero(x) for x in xs):
        return 0
    out = None
    for x in xs:
        if _one(x):
            continue
        out = x if out is None else out * x
    return 1 if out is None else out


def _add(*xs: Any) -> Any:
    out = None
    for x in xs:
        if _zero(x):
            continue
        out = x if out is None else out + x
    return 0 if out is None else out


def _sub(x: Any, y: Any) -> Any:
    if _zero(y):
        return x
    if _zero(x):
        return -y
    return x - y


def field_expressions(u: Any, omega: Any, alpha: Sequence[Any], theta: Any, p: Sequence[Any], lib: Any, *,
                      force: Any = 0, torque: Any = 0, drag: Sequence[Any] | None = None,
                      axle_force: Sequence[Any] | None = None, inv_drawbar: Sequence[Any] | None = None,
                      with_power: bool = False, derived: dict | None = None, wheelbase: Any = None,
                      steer_rate: Any = 0, inv_wheelbase: Any = None) -> list[Any]:
    """Right-hand side of the general convoy (spec §11) and the kinematics [3.12], O(n) in size.

    Parameters
    ----------
    u, omega, alpha, theta
        B0's speed, yaw rate, the ``n`` shape angles [2.9] and B0's heading.
    p
        The parameter vector (:func:`parameters` layout): symbols, heyoka ``par[i]``, numbers, or
        the number 0 where a value is structurally zero.
    lib
        A namespace with ``cos`` and ``sin`` (``heyoka``, ``sympy`` or ``math``).
    force, torque
        Traction along B0's axis at its axle and yaw torque on B0 (expressions; 0 for none).
    drag, axle_force
        Viscous drag coefficients ``c_0..c_n`` and forces ``f_0..f_n`` along each axle (``None``: none).
    inv_drawbar
        ``1/l_i`` when the caller has them as parameters (heyoka: multiplying is cheaper than dividing).
    derived
        Parameter combinations the caller holds as parameters of their own (heyoka: each saves
        operations in every Taylor step): ``axis`` (``J_i + m_i a_i^2``), ``ma`` (``m_i a_i``), ``ilb``
        (``b_i / l_i``).
    with_power
        Append the applied forces' power ``F u + tau omega + sum_i (f_i - c_i u_i) u_i``, the rate of
        the work integrated beside the state.
    wheelbase, steer_rate, inv_wheelbase
        A steered tractor (spec §13): with ``wheelbase`` ``L`` given, the first two arguments are the
        front wheels' speed ``s`` and the steering angle ``delta`` instead of ``(u, omega)``;
        ``v = w(delta) s`` with ``w = (cos delta, sin delta / L)``, and the first two rates returned are
        ``sdot`` from ``(w^T MM w) sdot = w^T (Q - h - MM w_delta deltadot s)`` and ``deltadot`` =
        ``steer_rate``. ``torque`` must then be 0 (the front axle takes it); ``1/L`` may be given as
        ``inv_wheelbase``.

    Returns
    -------
    list
        ``[udot, omegadot, alphadot_1..alphadot_n, xdot, ydot, thetadot]`` (and the power).

    Examples
    --------
    >>> import math
    >>> f = field_expressions(1.0, 0.0, [0.0], 0.0, (1.0, 1.0, 1.0, 0.1, 0.0, 0.0, 1.0, 0.0), math)
    >>> [round(float(v), 12) for v in f]   # a parameter 0.0 is a structural zero: its terms are not built
    [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
    """
    n = len(alpha)
    mass, inertia, com, drawbar, hitch = unpack(p, n)
    steered = wheelbase is not None
    if steered:  # spec §13: (u, omega) = w(delta) s
        s_front, delta = u, omega
        cd, sd = lib.cos(delta), lib.sin(delta)
        iL = (1 / wheelbase) if inv_wheelbase is None else inv_wheelbase
        u, omega = _mul(s_front, cd), _mul(s_front, sd, iL)
    drag = [0] * (n + 1) if drag is None else list(drag)
    axle_force = [0] * (n + 1) if axle_force is None else list(axle_force)

    derived = derived or {}
    axis = derived.get("axis") or [_add(inertia[i], _mul(mass[i], com[i], com[i])) for i in range(n + 1)]
    ma = derived.get("ma") or [_mul(mass[i], com[i]) for i in range(n + 1)]
    ilb = derived.get("ilb")

    # forward: every body's speeds (u_i, omega_i), shape rates and c_i = Phidot_i v; its own terms
    # y_i = g_i - (f_i - c_i u_i, 0) (and -(F, tau) at B0), and the entries of K_i
    U, W, C1, C2 = u, omega, 0, 0
    load = _sub(axle_force[0], _mul(drag[0], U))  # f_i - c_i u_i
    pw = _add(_mul(force, u), _mul(torque, omega), _mul(load, U))
    y = [(_sub(_sub(_mul(-1, ma[0], W, W), load), force), _sub(_mul(ma[0], U, W), torque))]
    Ks, alphadot = [], []
    for i in range(1, n + 1):
        c, s = lib.cos(alpha[i - 1]), lib.sin(alpha[i - 1])
        b, ell = hitch[i - 1], drawbar[i - 1]
        il = (1 / ell) if inv_drawbar is None else inv_drawbar[i - 1]
        bs, bc = _mul(b, s), _mul(b, c)
        ils, ilbc = _mul(il, s), (_mul(il, bc) if ilb is None else _mul(ilb[i - 1], c))
        Ui = _add(_mul(c, U), _mul(bs, W))
        LW = _sub(_mul(s, U), _mul(bc, W))  # l_i omega_i
        Wi = _mul(il, LW)
        ad = _sub(W, Wi)
        alphadot.append(ad)
        # c_i = alphadot_i (-l_i omega_i, u_i / l_i) + K_i c_(i-1), with 1/l_i factored out of row 2
        C1, C2 = (_sub(_add(_mul(c, C1), _mul(bs, C2)), _mul(ad, LW)),
                  _mul(il, _add(_mul(ad, Ui), _sub(_mul(s, C1), _mul(bc, C2)))))
        U, W = Ui, Wi
        load = _sub(axle_force[i], _mul(drag[i], U))
        pw = _add(pw, _mul(load, U))
        y.append((_sub(_sub(_mul(mass[i], C1), _mul(ma[i], W, W)), load), _add(_mul(ma[i], U, W), _mul(axis[i], C2))))
        Ks.append((c, bs, ils, ilbc))  # K_i = [[c, bs], [ils, -ilbc]]
    # backward: MM = D_0 + K_1^T (D_1 + K_2^T (...) K_2) K_1 and h - Q = y_0 + K_1^T (y_1 + K_2^T (...))
    x11, x12, x22 = mass[n], 0, axis[n]
    Y1, Y2 = y[n]
    for i in range(n, 0, -1):
        c, bs, ils, ilbc = Ks[i - 1]
        A1, A2 = _add(_mul(c, x11), _mul(ils, x12)), _add(_mul(c, x12), _mul(ils, x22))  # X K_i[:, 0]
        B1, B2 = _sub(_mul(bs, x11), _mul(ilbc, x12)), _sub(_mul(bs, x12), _mul(ilbc, x22))  # X K_i[:, 1]
        x11 = _add(mass[i - 1], _mul(c, A1), _mul(ils, A2))
        x12 = _add(_mul(c, B1), _mul(ils, B2))
        x22 = _add(axis[i - 1], _sub(_mul(bs, B1), _mul(ilbc, B2)))
        Y1, Y2 = (_add(y[i - 1][0], _mul(c, Y1), _mul(ils, Y2)), _add(y[i - 1][1], _sub(_mul(bs, Y1), _mul(ilbc, Y2))))
    M11, M12, M22 = x11, x12, x22
    r1, r2 = _mul(-1, Y1), _mul(-1, Y2)
    if steered:
        # Kane with the one partial velocity w = (cd, sd / L); MM vdot = MM (w sdot + w_delta deltadot s)
        w1, w2, z1, z2 = cd, _mul(sd, iL), _mul(-1, sd), _mul(cd, iL)
        Mw1, Mw2 = _add(_mul(M11, w1), _mul(M12, w2)), _add(_mul(M12, w1), _mul(M22, w2))  # MM w
        den = _add(_mul(w1, Mw1), _mul(w2, Mw2))
        num = _sub(_add(_mul(w1, r1), _mul(w2, r2)), _mul(_add(_mul(z1, Mw1), _mul(z2, Mw2)), steer_rate, s_front))
        pose = [_mul(u, lib.cos(theta)), _mul(u, lib.sin(theta)), omega]
        return [num / den, steer_rate, *alphadot, *pose, *([pw] if with_power else [])]
    if _zero(M12):
        udot = r1 / M11 if not _one(M11) else r1
        omegadot = r2 / M22 if not _one(M22) else r2
    else:
        det = M11 * M22 - M12 * M12
        udot = _sub(_mul(M22, r1), _mul(M12, r2)) / det
        omegadot = _sub(_mul(M11, r2), _mul(M12, r1)) / det
    pose = [_mul(u, lib.cos(theta)), _mul(u, lib.sin(theta)), omega]
    return [udot, omegadot, *alphadot, *pose, *([pw] if with_power else [])]


# ---------------------------------------------------------------------------------------------
# Array definition (NumPy or a namespace with NumPy's names)
# ---------------------------------------------------------------------------------------------
def _shift(xp: Any, v: Any, fill: Any, k: int) -> Any:
    """``v`` moved ``k`` places right along the last axis, ``fill`` entering on the left."""
    pad = xp.full(v.shape[:-1] + (k,), fill, dtype=v.dtype)
    return xp.concatenate([pad, v[..., : v.shape[-1] - k]], axis=-1)


def _scan(xp: Any, K: list) -> list:
    """Prefix products ``Phi_i = K_i ... K_1`` of 2x2 matrices given entry-wise ``K = [[k00, k01], [k10, k11]]``
    (arrays ``(..., n)``), in ``ceil(log2 n)`` vectorised rounds (Hillis-Steele)."""
    (a, b), (c, d) = K
    n, k = a.shape[-1], 1
    while k < n:
        a_, b_, c_, d_ = (_shift(xp, a, 1, k), _shift(xp, b, 0, k), _shift(xp, c, 0, k), _shift(xp, d, 1, k))
        a, b, c, d = a * a_ + b * c_, a * b_ + b * d_, c * a_ + d * c_, c * b_ + d * d_
        k *= 2
    return [[a, b], [c, d]]


def _K(xp: Any, cos: Any, sin: Any, b: Any, il: Any) -> list:
    return [[cos, b * sin], [il * sin, -b * il * cos]]


def _split(p: Any, n: int) -> tuple:
    k = n + 1
    return p[..., 0:k], p[..., k : 2 * k], p[..., 2 * k : 3 * k], p[..., 3 * k : 3 * k + n], p[..., 3 * k + n :]


def body_speeds(u: Any, omega: Any, alpha: Any, p: Any, xp: Any = np) -> tuple[Any, Any]:
    """Every body's axle speed ``u_i`` and yaw rate ``omega_i``, i = 0..n, shape ``(..., n + 1)`` (spec §11).

    Parameters
    ----------
    u, omega : array_like, shape (...)
        B0's speed and yaw rate.
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    p : array_like, shape (5 n + 3,)
        The :func:`parameters` vector.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    u_i, omega_i : array, shape (..., n + 1)
        By the velocity recursion ``(u_i, omega_i) = K_i(alpha_i) (u_(i-1), omega_(i-1))``.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> p = parameters(Vehicle(mass=[2, 1], inertia=[0.5, 0.2], com=[0.3, 0], drawbar=[1], hitch_offset=[0]))
    >>> [x.tolist() for x in body_speeds(1.0, 0.0, np.array([0.0]), p)]   # straight: every axle at u
    [[1.0, 1.0], [0.0, 0.0]]
    """
    alpha = xp.asarray(alpha)
    n = alpha.shape[-1]
    u, omega = xp.asarray(u)[..., None], xp.asarray(omega)[..., None]
    if n == 0:
        return u, omega
    _, _, _, ell, b = _split(xp.asarray(p), n)
    (a, bb), (c, d) = _scan(xp, _K(xp, xp.cos(alpha), xp.sin(alpha), b, 1.0 / ell))
    return (xp.concatenate([u, a * u + bb * omega], axis=-1), xp.concatenate([omega, c * u + d * omega], axis=-1))


def mass_matrix(alpha: Any, p: Any, xp: Any = np) -> tuple[Any, Any, Any]:
    """``(MM_11, MM_12, MM_22)`` of the convoy's mass matrix (spec §11) along the last axis of ``alpha``.

    Parameters
    ----------
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    p : array_like, shape (5 n + 3,)
        The :func:`parameters` vector.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    m11, m12, m22 : array, shape (...)
        ``MM = sum_i Phi_i^T diag(m_i, J_i + m_i a_i^2) Phi_i``, symmetric and positive definite.

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> p = parameters(Vehicle(mass=[2, 1], inertia=[0.5, 0.2], com=[0.3, 0], drawbar=[1], hitch_offset=[0]))
    >>> [round(float(x), 12) for x in mass_matrix(np.array([0.0]), p)]   # straight: sum m_i; J_0 + m_0 a_0^2
    [3.0, 0.0, 0.68]
    """
    alpha = xp.asarray(alpha)
    n = alpha.shape[-1]
    mass, inertia, com, ell, b = _split(xp.asarray(p), n)
    I = inertia + mass * com * com
    ones = xp.ones(alpha.shape[:-1] + (1,))
    if n == 0:
        P = [[ones, 0 * ones], [0 * ones, ones]]
    else:
        S = _scan(xp, _K(xp, xp.cos(alpha), xp.sin(alpha), b, 1.0 / ell))
        P = [[xp.concatenate([ones, S[0][0]], -1), xp.concatenate([0 * ones, S[0][1]], -1)],
             [xp.concatenate([0 * ones, S[1][0]], -1), xp.concatenate([ones, S[1][1]], -1)]]
    m11 = xp.sum(mass * P[0][0] ** 2 + I * P[1][0] ** 2, axis=-1)
    m12 = xp.sum(mass * P[0][0] * P[0][1] + I * P[1][0] * P[1][1], axis=-1)
    m22 = xp.sum(mass * P[0][1] ** 2 + I * P[1][1] ** 2, axis=-1)
    return m11, m12, m22


def energy(u: Any, omega: Any, alpha: Any, p: Any, xp: Any = np) -> Any:
    """Kinetic energy ``E = v^T MM v / 2 = sum_i (m_i |rdot_ci|^2 + J_i omega_i^2) / 2`` (spec §11).

    Parameters
    ----------
    u, omega : array_like, shape (...)
        B0's speed and yaw rate.
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    p : array_like, shape (5 n + 3,)
        The :func:`parameters` vector.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    array, shape (...)

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> p = parameters(Vehicle(mass=[2, 1], inertia=[0.5, 0.2], com=[0.3, 0], drawbar=[1], hitch_offset=[0]))
    >>> float(energy(1.0, 0.0, np.array([0.0]), p))
    1.5
    """
    mass, inertia, com, _, _ = _split(xp.asarray(p), xp.asarray(alpha).shape[-1])
    ui, wi = body_speeds(u, omega, alpha, p, xp)
    return 0.5 * xp.sum(mass * (ui**2 + (com * wi) ** 2) + inertia * wi**2, axis=-1)


def power(u: Any, omega: Any, alpha: Any, force: Any, torque: Any, drag: Any, axle_force: Any, p: Any,
          xp: Any = np) -> Any:
    """Power of the applied forces, ``F u + tau omega + sum_i (f_i - c_i u_i) u_i`` (spec §11).

    Parameters
    ----------
    u, omega : array_like, shape (...)
        B0's speed and yaw rate.
    alpha : array_like, shape (..., n)
        Shape angles [2.9].
    force, torque : array_like, shape (...)
        Traction and yaw torque on B0.
    drag, axle_force : array_like, shape (n + 1,)
        Viscous drag coefficients and forces along each axle.
    p : array_like, shape (5 n + 3,)
        The :func:`parameters` vector.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).

    Returns
    -------
    array, shape (...)
        ``dE/dt`` along the motion (the energy balance).

    Examples
    --------
    >>> from ntrailer import Vehicle
    >>> p = parameters(Vehicle(mass=[2, 1], inertia=[0.5, 0.2], com=[0.3, 0], drawbar=[1], hitch_offset=[0]))
    >>> round(float(power(1.0, 0.5, np.array([0.0]), 2.0, 1.0, np.array([0.1, 0.1]), np.zeros(2), p)), 12)
    2.3
    """
    ui, _ = body_speeds(u, omega, alpha, p, xp)
    return force * u + torque * omega + xp.sum((axle_force - drag * ui) * ui, axis=-1)


def steered_speeds(s: Any, delta: Any, wheelbase: Any, xp: Any = np) -> tuple[Any, Any]:
    """B0's ``(u, omega) = w(delta) s = (s cos delta, s sin delta / L)`` for a steered tractor (spec §13).

    Parameters
    ----------
    s : array_like
        The front wheels' speed along their direction.
    delta : array_like
        The steering angle.
    wheelbase : float
        ``L > 0``, from B0's rear axle to its front axle.
    xp : module, optional
        The array namespace.

    Returns
    -------
    u, omega : array
        The rear axle's speed and B0's yaw rate (the kinematic car: ``omega = u tan(delta) / L``).

    Examples
    --------
    >>> [round(float(x), 12) for x in steered_speeds(2.0, np.pi / 4, 2.0)]
    [1.414213562373, 0.707106781187]
    """
    return s * xp.cos(delta), s * xp.sin(delta) / wheelbase


def vector_field(y: Any, p: Any, xp: Any = np, *, force: Any = 0.0, torque: Any = 0.0, drag: Any = None,
                 axle_force: Any = None, with_power: bool = False, wheelbase: Any = None,
                 steer_rate: Any = 0.0, inv_wheelbase: Any = None) -> Any:
    """``dy/dt`` of the general convoy (spec §11) and [3.12] for states ``y`` of shape ``(..., n + 5)``.

    ``p`` is the :func:`parameters` vector; ``force`` and ``torque`` broadcast against ``y[..., 0]``;
    ``drag`` and ``axle_force`` are ``(n + 1,)`` arrays (``None``: zero). With ``with_power`` the state
    carries one more component, the work, and its rate (the power) is appended.

    Parameters
    ----------
    y : array_like, shape (..., n + 5) or (..., n + 6)
        States ``(u, omega, alpha_1..alpha_n, x, y, theta)`` (and the work).
    p : array_like, shape (5 n + 3,)
        The :func:`parameters` vector.
    xp : module, optional
        The array namespace (``numpy``, default, or ``jax.numpy``).
    force, torque : array_like
        Traction and yaw torque on B0.
    drag, axle_force : array_like, shape (n + 1,), optional
        Viscous drag and axle forces.
    with_power : bool
        The state carries the work; its rate is appended.
    wheelbase, steer_rate : optional
        A steered tractor (spec §13): the state starts with ``(s, delta)`` instead of ``(u, omega)``, and
        ``steer_rate`` (broadcast like ``force``) is ``deltadot``; ``torque`` must be 0.
    inv_wheelbase : optional
        ``1 / wheelbase`` where the caller carries it (the engines' input parameters,
        :func:`ntrailer.engines.packing.input_layout`); computed otherwise.

    Returns
    -------
    array, shape like ``y``
        ``dy/dt``.

    Examples
    --------
    >>> import numpy as np
    >>> p = np.array([1.0, 1.0, 0.5])   # n = 0: m_0, J_0, a_0; udot = a omega^2
    >>> vector_field(np.array([0.0, 1.0, 0.0, 0.0, 0.0]), p).tolist()
    [0.5, 0.0, 0.0, 0.0, 1.0]
    """
    y = xp.asarray(y)
    if with_power:
        y = y[..., :-1]
    n = y.shape[-1] - 5
    mass, inertia, com, ell, b = _split(xp.asarray(p), n)
    I = inertia + mass * com * com
    u, omega, theta = y[..., 0], y[..., 1], y[..., -1]
    steered = wheelbase is not None
    if steered:
        s_front, delta = u, omega
        u, omega = steered_speeds(s_front, delta, wheelbase, xp)
    alpha = y[..., 2 : 2 + n]
    U, W = u[..., None], omega[..., None]
    ones = xp.ones_like(U)
    if n:
        c, s = xp.cos(alpha), xp.sin(alpha)
        il = 1.0 / ell
        (a, bb), (cc, d) = _scan(xp, _K(xp, c, s, b, il))
        Ui, Wi = a * U + bb * W, cc * U + d * W
        Wprev = xp.concatenate([W, Wi[..., :-1]], axis=-1)
        adot = Wprev - Wi
        scale = xp.max(xp.abs(adot), axis=-1, keepdims=True)
        h = 1e-20 / xp.where(scale > 0, scale, 1.0)
        cz, sz = c - 1j * h * adot * s, s + 1j * h * adot * c
        (az, bz), (cz_, dz) = _scan(xp, _K(xp, cz, sz, b, il))
        C1, C2 = xp.imag(az * U + bz * W) / h, xp.imag(cz_ * U + dz * W) / h
        P = [[xp.concatenate([ones, a], -1), xp.concatenate([0 * ones, bb], -1)],
             [xp.concatenate([0 * ones, cc], -1), xp.concatenate([ones, d], -1)]]
        us, ws = xp.concatenate([U, Ui], -1), xp.concatenate([W, Wi], -1)
        C1, C2 = xp.concatenate([0 * ones, C1], -1), xp.concatenate([0 * ones, C2], -1)
    else:
        adot = alpha
        P = [[ones, 0 * ones], [0 * ones, ones]]
        us, ws, C1, C2 = U, W, 0 * ones, 0 * ones
    g1 = mass * (C1 - com * ws * ws)
    g2 = mass * com * us * ws + I * C2
    h1 = xp.sum(P[0][0] * g1 + P[1][0] * g2, axis=-1)
    h2 = xp.sum(P[0][1] * g1 + P[1][1] * g2, axis=-1)
    m11 = xp.sum(mass * P[0][0] ** 2 + I * P[1][0] ** 2, axis=-1)
    m12 = xp.sum(mass * P[0][0] * P[0][1] + I * P[1][0] * P[1][1], axis=-1)
    m22 = xp.sum(mass * P[0][1] ** 2 + I * P[1][1] ** 2, axis=-1)
    r1, r2 = force - h1, torque - h2
    pw = force * u + torque * omega
    if drag is not None or axle_force is not None:
        load = (0.0 if axle_force is None else axle_force) - (0.0 if drag is None else drag) * us
        r1 = r1 + xp.sum(load * P[0][0], axis=-1)
        r2 = r2 + xp.sum(load * P[0][1], axis=-1)
        pw = pw + xp.sum(load * us, axis=-1)
    if steered:  # spec §13: (w^T MM w) sdot = w^T (Q - h - MM w_delta deltadot s)
        cd, sd = xp.cos(delta), xp.sin(delta)
        iL = 1.0 / wheelbase if inv_wheelbase is None else inv_wheelbase
        w1, w2, z1, z2 = cd, sd * iL, -sd, cd * iL
        Mw1, Mw2 = m11 * w1 + m12 * w2, m12 * w1 + m22 * w2
        udot = (w1 * r1 + w2 * r2 - (z1 * Mw1 + z2 * Mw2) * steer_rate * s_front) / (w1 * Mw1 + w2 * Mw2)
        omegadot = steer_rate + 0.0 * udot
    else:
        det = m11 * m22 - m12 * m12
        udot = (m22 * r1 - m12 * r2) / det
        omegadot = (m11 * r2 - m12 * r1) / det
    pose = [u * xp.cos(theta), u * xp.sin(theta), omega] + ([pw + 0.0 * u] if with_power else [])
    return xp.concatenate([xp.stack([udot, omegadot], axis=-1), adot, xp.stack(pose, axis=-1)], axis=-1)
