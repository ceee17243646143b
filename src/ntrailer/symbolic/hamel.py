"""Hamel's equations for Lagrangian systems with linear nonholonomic constraints (SymPy).

Spec §10, [1.13], [1.25], [1.30], [1.34]. Given a Lagrangian ``L(q, qdot)``, constraint one-forms
``beta^a(qdot) = 0`` and a frame ``Z_1..Z_m`` of the constraint distribution D (or none: then the
frame is the null space of the constraints), write ``qdot = sum_alpha v^alpha Z_alpha``; the
constrained Lagrangian is ``L_c(q, v) = L(q, sum v^alpha Z_alpha)``. The brackets of the frame are
projected orthogonally onto D for the kinetic-energy metric ``g = d^2 L / d qdot^2`` [1.30]:

    [Z_alpha, Z_beta] = C^gamma_{alpha beta} Z_gamma + (a vector g-orthogonal to D),

and the equations of motion are [1.34], written with this index convention as

    d/dt dL_c/dv^alpha = rho^k_alpha dL_c/dq^k - C^gamma_{alpha beta} v^beta dL_c/dv^gamma

(``rho^k_alpha`` the components of ``Z_alpha``). The orthogonal projection is what makes the
dropped part vanish: ``dL/dqdot`` at an admissible velocity annihilates every g-orthogonal vector.
The sign is fixed by the free planar rigid body in a body frame (``m(vdot_1 - v_3 v_2) = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import sympy as sp
from sympy.matrices.utilities import dotprodsimp

__all__ = ["lie_bracket", "HamelSystem", "hamel_equations"]


def lie_bracket(X: Sequence[sp.Expr], Y: Sequence[sp.Expr], q: Sequence[sp.Symbol]) -> list[sp.Expr]:
    """``[X, Y]^k = X^l d_l Y^k - Y^l d_l X^k`` for vector fields given by components in ``q``.

    Parameters
    ----------
    X, Y : sequence of sympy.Expr
        The fields' components.
    q : sequence of sympy.Symbol
        The coordinates.

    Returns
    -------
    list of sympy.Expr

    Examples
    --------
    >>> import sympy as sp
    >>> x, y, th = sp.symbols("x y theta")
    >>> lie_bracket([sp.cos(th), sp.sin(th), 0], [0, 0, 1], [x, y, th])
    [sin(theta), -cos(theta), 0]
    """
    X, Y = list(X), list(Y)
    return [sp.expand(sum(X[l] * sp.diff(Y[k], q[l]) - Y[l] * sp.diff(X[k], q[l]) for l in range(len(q))))
            for k in range(len(q))]


def _vanishes(expr: sp.Expr, points: int = 5) -> bool:
    """Whether ``expr`` is identically zero: expanded to 0, or below 1e-12 at random points."""
    expr = sp.expand(expr)
    if expr == 0:
        return True
    import random

    rnd = random.Random(0)
    syms = sorted(expr.free_symbols, key=str)
    for _ in range(points):
        val = complex(expr.evalf(subs={s: rnd.uniform(-2, 2) for s in syms}))
        if abs(val) > 1e-12:
            return False
    return True


@dataclass
class HamelSystem:
    """Result of :func:`hamel_equations`: Hamel's equations [1.34] and the structure functions of [1.30].

    Attributes
    ----------
    v : list of Symbol
        Quasi-velocities.
    vdot : sympy.Matrix
        ``dv/dt`` as expressions in ``q`` and ``v``.
    qdot : sympy.Matrix
        The reconstruction ``qdot = sum v^alpha Z_alpha``.
    C : list
        Structure functions, ``C[gamma][alpha][beta]`` = ``C^gamma_{alpha beta}`` (orthogonally projected).
    Lc : sympy.Expr
        The constrained Lagrangian ``L_c(q, v)``.
    frame : list
        The frame used.

    Examples
    --------
    >>> from ntrailer.symbolic import pendulum
    >>> system, _ = pendulum()
    >>> system.v, system.qdot          # one quasi-velocity, the angular speed itself
    ([omega], Matrix([[omega]]))
    """

    v: list
    vdot: sp.Matrix
    qdot: sp.Matrix
    C: list
    Lc: sp.Expr
    frame: list


def hamel_equations(L: sp.Expr, q: Sequence[sp.Symbol], qdot: Sequence[sp.Symbol], *,
                    constraints: Sequence[Sequence[sp.Expr]] = (), frame: Sequence[Sequence[sp.Expr]] | None = None,
                    v: Sequence[sp.Symbol] | None = None, simplify: bool = False) -> HamelSystem:
    """Hamel's equations of motion in the quasi-velocities of a frame of D.

    Parameters
    ----------
    L : Expr
        Lagrangian in ``q`` and ``qdot`` (kinetic part quadratic in ``qdot``).
    q, qdot : sequences of Symbol
        Coordinates and the symbols standing for their velocities.
    constraints : sequence of one-forms
        Each a list of coefficients ``beta_k(q)``: the constraint ``sum_k beta_k qdot^k = 0``.
    frame : sequence of vector fields, optional
        A frame of D (each a list of components). Checked to annihilate every constraint.
        Default: the null space of the constraint matrix (the coordinate frame when none).
    v : sequence of Symbol, optional
        Names of the quasi-velocities (default ``v1, v2, ...``).
    simplify : bool
        Simplify the results (slow for large systems).

    Returns
    -------
    HamelSystem
        The quasi-velocities, their equations, the reconstruction, the structure functions, the
        constrained Lagrangian and the frame.

    Raises
    ------
    ValueError
        A frame that does not annihilate the constraints, or of the wrong size.

    Examples
    --------
    The Chaplygin sleigh with its centre of mass on the blade [1.9]–[1.12]: u and omega are constant.

    >>> import sympy as sp
    >>> x, y, th, xd, yd, thd, M, J = sp.symbols("x y theta xdot ydot thetadot M J", positive=True)
    >>> L = M * (xd**2 + yd**2) / 2 + J * thd**2 / 2
    >>> sys = hamel_equations(L, [x, y, th], [xd, yd, thd], constraints=[[sp.sin(th), -sp.cos(th), 0]],
    ...                       frame=[[sp.cos(th), sp.sin(th), 0], [0, 0, 1]], simplify=True)
    >>> list(sys.vdot)
    [0, 0]
    """
    q, qdot = list(q), list(qdot)
    N = len(q)
    if len(qdot) != N:
        raise ValueError(f"`qdot` must have {N} entries, one per coordinate; got {len(qdot)}")
    B = sp.Matrix([list(c) for c in constraints]) if constraints else sp.zeros(0, N)
    if frame is None:
        frame = [list(col) for col in (B.nullspace() if B.rows else sp.eye(N).columnspace())]
    frame = [[sp.sympify(c) for c in Z] for Z in frame]
    m = len(frame)
    for i, Z in enumerate(frame):
        if len(Z) != N:
            raise ValueError(f"frame vector {i} must have {N} components; got {len(Z)}")
        for a in range(B.rows):
            if not _vanishes(sum(B[a, k] * Z[k] for k in range(N))):
                raise ValueError(f"frame vector {i} violates constraint {a}: it is not in D")
    v = list(v) if v is not None else list(sp.symbols(f"v1:{m + 1}"))
    rho = sp.Matrix(frame).T  # N x m
    qd_of_v = rho * sp.Matrix(v)
    sub = dict(zip(qdot, qd_of_v))
    Lc = sp.expand(L.subs(sub, simultaneous=True))

    # kinetic-energy metric and the orthogonal projection onto D
    g = sp.hessian(L, qdot)
    if any(s in g.free_symbols for s in qdot):
        raise ValueError("the kinetic energy must be quadratic in the velocities")
    G = (rho.T * g * rho).applyfunc(sp.expand)
    with dotprodsimp(False):  # no simplification inside (SymPy's default simplifies every product of the
        Ginv = G.adjugate() / G.det(method="berkowitz")  # determinant: most of a two-trailer derivation's time)
    C = [[[sp.S.Zero] * m for _ in range(m)] for _ in range(m)]
    for a in range(m):
        for b in range(a + 1, m):
            br = sp.Matrix(lie_bracket(frame[a], frame[b], q))
            with dotprodsimp(False):
                coeff = Ginv * (rho.T * g * br)
            for c in range(m):
                val = sp.simplify(coeff[c]) if simplify else coeff[c]
                C[c][a][b] = val
                C[c][b][a] = -val

    p = [sp.diff(Lc, va) for va in v]
    vdot_syms = sp.symbols(f"_vdot0:{m}")
    eqs = []
    for a in range(m):
        lhs = sum(sp.diff(p[a], q[k]) * qd_of_v[k] for k in range(N)) + sum(
            sp.diff(p[a], v[b]) * vdot_syms[b] for b in range(m))
        rhs = sum(rho[k, a] * sp.diff(Lc, q[k]) for k in range(N)) - sum(
            C[c][a][b] * v[b] * p[c] for b in range(m) for c in range(m))
        eqs.append(lhs - rhs)
    A, rhs_vec = sp.linear_eq_to_matrix(eqs, vdot_syms)
    with dotprodsimp(False):
        vdot = A.LUsolve(rhs_vec)
    if simplify:
        vdot = vdot.applyfunc(sp.simplify)
    return HamelSystem(v=v, vdot=vdot, qdot=qd_of_v, C=C, Lc=Lc, frame=frame)
