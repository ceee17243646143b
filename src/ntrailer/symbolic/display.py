"""Readable forms of the derived n-trailer equations, for ``ntrailer derive``.

The equations do not depend on x, y, theta (SE(2) symmetry); they are shown at ``x = y = theta = 0``
in the shorthand ``c_k = cos alpha_k``, ``s_k = sin alpha_k``. Form ``reduced`` divides out
``s_k^2 + c_k^2 = 1`` (a Groebner-basis normal form of numerator and denominator; seconds for
n <= 2, slow beyond); form ``cse`` lists common subexpressions and is fast for any n.
"""

from __future__ import annotations

import sympy as sp

from ..errors import field_error
from .examples import general_convoy, n_trailer

__all__ = ["FORMS", "check_form", "derived_equations", "trig_normal_form", "derive_seconds", "MAX_DERIVE_N", "MAX_GENERAL_N"]

#: ``ntrailer derive`` refuses larger n: the derivation's cost grows quickly with n.
MAX_DERIVE_N = 8
#: ... and for the general convoy (spec §11), whose every body has its own symbols: n = 2 takes ~50 s.
MAX_GENERAL_N = 2
#: Seconds measured for ``ntrailer derive --n N`` on the 2-core reference machine (whole command).
_MEASURED = {("reduced", 0): 1.5, ("reduced", 1): 1.7, ("reduced", 2): 26.0, ("cse", 3): 3.5, ("cse", 4): 6.7,
             ("cse", 5): 12.8, ("cse", 6): 31.0, ("cse", 7): 45.0}


#: The forms the equations can be shown in.
FORMS = ("reduced", "cse", "auto")


def check_form(form: str) -> str:
    """``form`` when it is one of :data:`FORMS`, else an error naming the field.

    Parameters
    ----------
    form : str

    Returns
    -------
    str

    Raises
    ------
    NTrailerError
        Not one of :data:`FORMS`.

    Examples
    --------
    >>> check_form("cse")
    'cse'
    """
    if form not in FORMS:
        raise field_error("form", form, f"one of {list(FORMS)}")
    return form


def derive_seconds(n: int, form: str = "auto") -> float:
    """A rough duration of ``ntrailer derive`` for ``n`` trailers (measured up to 7, doubling beyond).

    Parameters
    ----------
    n : int
        The number of trailers.
    form : {"auto", "reduced", "cse"}, optional
        As for :func:`derived_equations`.

    Returns
    -------
    float
        Seconds on the 2-core reference machine.

    Raises
    ------
    NTrailerError
        When ``form`` is not one of :data:`FORMS`.

    Examples
    --------
    >>> derive_seconds(2), derive_seconds(3), derive_seconds(9)
    (26.0, 3.5, 180.0)
    """
    if check_form(form) == "auto":
        form = "reduced" if n <= 2 else "cse"
    if (form, n) in _MEASURED:
        return _MEASURED[(form, n)]
    if form == "reduced":  # the Groebner normal form beyond n = 2: far slower than cse
        return 10 * 2.0 ** n
    return _MEASURED[("cse", 7)] * 2.0 ** (n - 7) if n > 7 else 1.0 + n


def trig_normal_form(expr: sp.Expr, alphas) -> sp.Expr:
    """``expr`` as a rational function of ``c_k, s_k`` reduced modulo ``s_k^2 + c_k^2 - 1``.

    Parameters
    ----------
    expr : sympy.Expr
        A trigonometric expression in the angles.
    alphas : sequence of sympy.Symbol
        The angles ``alpha_1..alpha_n``.

    Returns
    -------
    sympy.Expr
        Numerator and denominator each reduced (a Groebner normal form) and factored.

    Examples
    --------
    >>> import sympy as sp
    >>> a = sp.Symbol("alpha1")
    >>> trig_normal_form(sp.sin(a)**2 / (1 - sp.cos(a)**2) + sp.sin(2 * a), [a])
    2*c1*s1 + 1
    """
    n = len(alphas)
    s = sp.symbols(f"s1:{n + 1}")
    c = sp.symbols(f"c1:{n + 1}")
    e = sp.expand_trig(expr)
    e = e.subs({**{sp.sin(a): si for a, si in zip(alphas, s)}, **{sp.cos(a): ci for a, ci in zip(alphas, c)}})
    num, den = sp.fraction(sp.cancel(sp.together(e)))
    rel = [si**2 + ci**2 - 1 for si, ci in zip(s, c)]
    gens = [*s, *c]

    def red(p):
        return sp.reduced(sp.expand(p), rel, *gens)[1] if p.free_symbols & set(gens) else p

    return sp.factor(red(num)) / sp.factor(red(den))


def derived_equations(n: int, form: str = "auto", *, general: bool = False
                      ) -> tuple[list[tuple[str, sp.Expr]], list[tuple[sp.Symbol, sp.Expr]]]:
    """The n-trailer's equations [3.1] derived by Hamel's method [1.34], in a readable form.

    Parameters
    ----------
    n : int
        The number of trailers.
    form : {"auto", "reduced", "cse"}, optional
        ``reduced``: a trigonometric normal form (:func:`trig_normal_form`; slow beyond n = 2);
        ``cse``: common subexpressions (fast for any n); ``auto``: reduced for n <= 2.
    general : bool, optional
        The general convoy of spec §11 (:func:`ntrailer.symbolic.examples.general_convoy`), in the
        ``cse`` form.

    Returns
    -------
    rows : list of (str, sympy.Expr)
        ``udot``, ``omegadot``, ``alphadot_k``, then the structure functions ``C^1_12``, ``C^2_12``,
        at ``x = y = theta = 0``.
    substitutions : list of (sympy.Symbol, sympy.Expr)
        The common subexpressions (empty in the reduced form).

    Raises
    ------
    NTrailerError
        When ``form`` is not one of the three (:data:`FORMS`).

    Examples
    --------
    The Chaplygin sleigh (n = 0): ``udot = a omega^2``, [3.1] with no trailer:

    >>> rows, subs = derived_equations(0)
    >>> rows[0], rows[1]
    (('udot', a*omega**2), ('omegadot', -M*a*omega*u/(J0 + M*a**2)))
    """
    form = check_form(form)
    if form == "auto":
        form = "reduced" if n <= 2 and not general else "cse"
    sys, p = general_convoy(n) if general else n_trailer(n)
    q = p["q"]
    at0 = {q[0]: 0, q[1]: 0, q[2]: 0}
    rows = [("udot", sys.vdot[0]), ("omegadot", sys.vdot[1])]
    rows += [(f"alphadot_{k}", sys.qdot[3 + k - 1]) for k in range(1, n + 1)]
    rows += [("C^1_12", sys.C[0][0][1]), ("C^2_12", sys.C[1][0][1])]
    rows = [(name, sp.sympify(e).subs(at0)) for name, e in rows]
    if form == "reduced":
        return [(name, trig_normal_form(e, q[3:])) for name, e in rows], []
    subs, exprs = sp.cse([e for _, e in rows])
    return [(name, e) for (name, _), e in zip(rows, exprs)], subs
