"""Worked examples of Hamel's method: the planar pendulum, the Chaplygin sleigh, the n-trailer.

Each builds its Lagrangian from first principles (positions of the bodies, kinetic energy summed
body by body) and hands it to :func:`ntrailer.symbolic.hamel.hamel_equations`.
"""

from __future__ import annotations

import sympy as sp

from .hamel import HamelSystem, hamel_equations

__all__ = ["pendulum", "chaplygin_sleigh", "n_trailer", "n_trailer_lagrangian", "general_convoy", "general_convoy_lagrangian"]


def pendulum() -> tuple[HamelSystem, dict]:
    """Planar pendulum [1.7]–[1.8]: ``m r^2 thetaddot + m g r sin theta = 0`` (holonomic: no constraint).

    Returns
    -------
    system : HamelSystem
    symbols : dict
        The symbols used, by name.

    Examples
    --------
    >>> system, symbols = pendulum()
    >>> system.vdot[0]
    -g*sin(theta)/r
    """
    th, thd, m, r, g = sp.symbols("theta thetadot m r g", positive=True)
    x, y = r * sp.sin(th), -r * sp.cos(th)
    xd, yd = sp.diff(x, th) * thd, sp.diff(y, th) * thd
    L = m * (xd**2 + yd**2) / 2 - m * g * y
    return hamel_equations(L, [th], [thd], v=[sp.Symbol("omega")], simplify=True), {"m": m, "r": r, "g": g, "theta": th}


def chaplygin_sleigh() -> tuple[HamelSystem, dict]:
    """The sleigh with its centre of mass on the blade's contact point [1.9]–[1.12] (J/2 thetadot^2).

    Returns
    -------
    system : HamelSystem
    symbols : dict
        The symbols used, by name.

    Examples
    --------
    >>> system, symbols = chaplygin_sleigh()
    >>> list(system.vdot)        # its centre of mass on the blade: uniform motion
    [0, 0]
    """
    x, y, th = sp.symbols("x y theta")
    xd, yd, thd = sp.symbols("xdot ydot thetadot")
    M, J = sp.symbols("M J", positive=True)
    L = M * (xd**2 + yd**2) / 2 + J * thd**2 / 2
    sys = hamel_equations(L, [x, y, th], [xd, yd, thd], constraints=[[sp.sin(th), -sp.cos(th), 0]],
                          frame=[[sp.cos(th), sp.sin(th), 0], [0, 0, 1]], v=sp.symbols("u omega"), simplify=True)
    return sys, {"M": M, "J": J}


def n_trailer_lagrangian(n: int):
    """Coordinates, velocities, parameters, Lagrangian and knife-edge one-forms of the n-trailer.

    Coordinates ``(x, y, theta, alpha_1..alpha_n)``; headings ``theta_k = theta - sum_{j<=k} alpha_j``;
    positions from the hitch [2.1], [2.3]; kinetic energy body by body (spec §2); knife edges [2.2].

    Parameters
    ----------
    n : int
        Trailers.

    Returns
    -------
    q, qdot : list of sympy.Symbol
    params : dict
    L : sympy.Expr
    constraints : list
        The ``n + 1`` knife-edge one-forms.

    Examples
    --------
    >>> q, qdot, params, L, constraints = n_trailer_lagrangian(1)
    >>> [str(s) for s in q], len(constraints)
    (['x', 'y', 'theta', 'alpha1'], 2)
    """
    x, y, th = sp.symbols("x y theta")
    al = list(sp.symbols(f"alpha1:{n + 1}")) if n else []
    xd, yd, thd = sp.symbols("xdot ydot thetadot")
    ald = list(sp.symbols(f"alphadot1:{n + 1}")) if n else []
    M, J0, a, m, J, ell = sp.symbols("M J0 a m J ell", real=True)
    q, qd = [x, y, th, *al], [xd, yd, thd, *ald]

    def d(expr):  # time derivative along qdot
        return sum(sp.diff(expr, qi) * qdi for qi, qdi in zip(q, qd))

    heading = [th]
    for k in range(n):
        heading.append(heading[-1] - al[k])
    axle = [(x, y)]
    for k in range(1, n + 1):
        axle.append((axle[-1][0] - ell * sp.cos(heading[k]), axle[-1][1] - ell * sp.sin(heading[k])))
    xc, yc = x + a * sp.cos(th), y + a * sp.sin(th)
    T = (J0 * d(th) ** 2 + M * (d(xc) ** 2 + d(yc) ** 2)) / 2
    for k in range(1, n + 1):
        T += (J * d(heading[k]) ** 2 + m * (d(axle[k][0]) ** 2 + d(axle[k][1]) ** 2)) / 2
    constraints = []
    for k in range(n + 1):
        form = sp.sin(heading[k]) * d(axle[k][0]) - sp.cos(heading[k]) * d(axle[k][1])
        constraints.append([sp.expand(sp.diff(form, v)) for v in qd])
    params = {"M": M, "J0": J0, "a": a, "m": m, "J": J, "ell": ell}
    return q, qd, params, sp.expand(T), constraints


def n_trailer_frame(n: int, q, ell):
    """``Z1, Z2`` of [3.4] with ``A_k`` of [3.6] (``alpha_0 := 0``), transcribed for SymPy."""
    th, al = q[2], q[3:]
    A = []
    for k in range(1, n + 1):
        s_prev = 0 if k == 1 else sp.sin(al[k - 2])
        c_prev = 1 if k == 1 else sp.cos(al[k - 2])
        A.append(sp.Mul(*[sp.cos(al[j]) for j in range(k - 2)]) * (s_prev - c_prev * sp.sin(al[k - 1])) / ell)
    Z1 = [sp.cos(th), sp.sin(th), 0, *A]
    Z2 = [0, 0, 1, *([1] + [0] * (n - 1) if n else [])]
    return [Z1, Z2]


def n_trailer(n: int) -> tuple[HamelSystem, dict]:
    """Hamel's equations of the n-trailer in the quasi-velocities ``(u, omega)`` of [3.4].

    Parameters
    ----------
    n : int
        Trailers.

    Returns
    -------
    system : HamelSystem
    symbols : dict
        The symbols used, by name.

    Examples
    --------
    >>> system, symbols = n_trailer(1)
    >>> system.v, sorted(symbols)
    ([u, omega], ['J', 'J0', 'M', 'a', 'ell', 'm', 'q'])
    """
    q, qd, params, L, constraints = n_trailer_lagrangian(n)
    frame = n_trailer_frame(n, q, params["ell"])
    sys = hamel_equations(L, q, qd, constraints=constraints, frame=frame, v=list(sp.symbols("u omega")))
    return sys, {**params, "q": q}


def general_convoy_lagrangian(n: int):
    """Coordinates, velocities, parameters, Lagrangian and knife-edge forms of the general convoy (spec §11).

    Every body has its own ``m_i, J_i`` (about its centre of mass) and ``a_i``; hitch i lies ``b_i``
    behind B_(i-1)'s axle and B_i's axle ``l_i`` behind it: ``p_i = p_(i-1) - b_i e_(i-1) - l_i e_i``,
    centres of mass ``p_i + a_i e_i``. Coordinates ``(x, y, theta, alpha_1..alpha_n)`` as for the source.
    Positions are written in B0's frame (headings ``phi_k = -sum_{j<=k} alpha_j`` relative to B0), so
    that every velocity reads ``v_0' + rdot' + thetadot J r'`` with B0's axle velocity in its own frame
    ``v_0' = (xdot cos theta + ydot sin theta, -xdot sin theta + ydot cos theta)``: the speeds are the
    inertial ones (a rotation keeps lengths), and theta enters only through ``v_0'``.

    Parameters
    ----------
    n : int
        Trailers.

    Returns
    -------
    q, qdot : list of sympy.Symbol
    params : dict
        The symbols ``mass``, ``inertia``, ``com`` (``n + 1`` each), ``drawbar``, ``hitch_offset`` (``n`` each).
    L : sympy.Expr
    constraints : list
        The ``n + 1`` knife-edge one-forms.

    Examples
    --------
    >>> q, qdot, params, L, constraints = general_convoy_lagrangian(1)
    >>> [str(s) for s in q], sorted(params), len(constraints)
    (['x', 'y', 'theta', 'alpha1'], ['com', 'drawbar', 'hitch_offset', 'inertia', 'mass'], 2)
    """
    x, y, th = sp.symbols("x y theta")
    al = list(sp.symbols(f"alpha1:{n + 1}")) if n else []
    xd, yd, thd = sp.symbols("xdot ydot thetadot")
    ald = list(sp.symbols(f"alphadot1:{n + 1}")) if n else []
    m = list(sp.symbols(f"m0:{n + 1}", positive=True))
    J = list(sp.symbols(f"J0:{n + 1}", nonnegative=True))
    a = list(sp.symbols(f"a0:{n + 1}", real=True))
    ell = list(sp.symbols(f"l1:{n + 1}", positive=True)) if n else []
    b = list(sp.symbols(f"b1:{n + 1}", real=True)) if n else []
    q, qd = [x, y, th, *al], [xd, yd, thd, *ald]

    def d(expr):  # time derivative of a function of the shape along alphadot
        return sum(sp.diff(expr, qi) * qdi for qi, qdi in zip(al, ald))

    phi = [sp.S.Zero]
    for k in range(n):
        phi.append(phi[-1] - al[k])
    cs = [(sp.expand_trig(sp.cos(f)), sp.expand_trig(sp.sin(f))) for f in phi]
    axle = [(sp.S.Zero, sp.S.Zero)]
    for k in range(1, n + 1):
        px, py = axle[-1]
        axle.append((px - b[k - 1] * cs[k - 1][0] - ell[k - 1] * cs[k][0],
                     py - b[k - 1] * cs[k - 1][1] - ell[k - 1] * cs[k][1]))
    v0 = (xd * sp.cos(th) + yd * sp.sin(th), -xd * sp.sin(th) + yd * sp.cos(th))

    def velocity(point):  # inertial velocity of a point fixed in the shape, in B0's frame
        return (v0[0] + d(point[0]) - thd * point[1], v0[1] + d(point[1]) + thd * point[0])

    T = 0
    constraints = []
    for k in range(n + 1):
        c = (axle[k][0] + a[k] * cs[k][0], axle[k][1] + a[k] * cs[k][1])
        vc = velocity(c)
        rate = thd + d(phi[k])
        T += (J[k] * rate**2 + m[k] * (vc[0] ** 2 + vc[1] ** 2)) / 2
        vp = velocity(axle[k])
        form = -cs[k][1] * vp[0] + cs[k][0] * vp[1]  # e_k^perp . pdot_k = 0 (knife edge)
        constraints.append([sp.expand(sp.diff(form, v)) for v in qd])
    params = {"mass": m, "inertia": J, "com": a, "drawbar": ell, "hitch_offset": b}
    return q, qd, params, sp.expand(T), constraints


def general_convoy(n: int) -> tuple[HamelSystem, dict]:
    """Hamel's equations [1.34] of the general convoy (spec §11) in B0's ``(u, omega)``.

    The frame ``Z1, Z2`` of D is ``xdot = u cos theta, ydot = u sin theta, thetadot = omega``
    completed by the trailers' knife edges, solved for the shape rates (a linear solve; nothing from
    spec §11's recursion).

    Parameters
    ----------
    n : int
        Trailers.

    Returns
    -------
    system : HamelSystem
        The equations (``vdot``, ``qdot``, the structure functions ``C``).
    params : dict
        The parameter symbols (as :func:`general_convoy_lagrangian`) and the coordinates ``q``.

    Examples
    --------
    The sleigh (n = 0) with its centre of mass ``a0`` ahead of the axle: ``udot = a0 omega^2``, as [3.1] with n = 0:

    >>> import sympy as sp
    >>> system, params = general_convoy(0)
    >>> u, omega = sp.symbols("u omega")
    >>> a0 = params["com"][0]
    >>> sp.simplify(system.vdot[0] - a0 * omega**2)
    0
    """
    q, qd, params, L, constraints = general_convoy_lagrangian(n)
    th = q[2]
    frame = []
    for base in ([sp.cos(th), sp.sin(th), 0], [0, 0, 1]):
        if n:
            rates = sp.symbols(f"_r1:{n + 1}")
            eqs = [sp.trigsimp(sum(c * v for c, v in zip(row, [*base, *rates]))) for row in constraints[1:]]
            sol = sp.solve(eqs, rates, dict=True)[0]
            frame.append([*base, *[sp.factor(sp.trigsimp(sol[r])) for r in rates]])
        else:
            frame.append(list(base))
    sys = hamel_equations(L, q, qd, constraints=constraints, frame=frame, v=list(sp.symbols("u omega")))
    return sys, {**params, "q": q}
