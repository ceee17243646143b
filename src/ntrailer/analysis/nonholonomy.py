"""Degree of nonholonomy and growth vector of the n-trailer distribution, for any n (spec §9).

The configuration space is the Goursat "monster tower" over the plane: the last trailer's
contact element, then one new heading per body towards the car. At each joint a configuration is

* ``V`` (vertical, singular): ``cos alpha_k = 0`` for ``1 <= k <= n - 1`` (B_{k-1} perpendicular to
  B_k). The last joint ``alpha_n`` never matters, nor do x, y, theta.
* ``T`` (tangency): a joint in front of a ``V`` or ``T`` joint with ``tan alpha_k = sin alpha_{k+1}``:
  moving B_{k-1} along its own axis leaves alpha_{k+1} stationary, so a chain of T's keeps the
  perpendicular joint behind them perpendicular to higher and higher order.
* ``R`` otherwise.

Weights (the orders at which new directions appear; ``dim D_s`` = number of weights <= s) are
computed from the car backwards: ``1, 1, 2, 3`` and then ``W_{k+1} = W_k + d_k`` for k = 1..n-1 with
``d_{-1} = d_0 = 1`` and, by the letter of joint k, ``R: d_k = d_{k-1}``; ``T: d_k = d_{k-1}``;
``V: d_k = d_{k-1} + d_{k-2} + ... + d_{k-m-2}`` where m is the number of T joints directly in front
of joint k (m = 0: the Fibonacci step). This recursion reproduces every growth vector computed by
brute-force brackets (:mod:`ntrailer.verify.brackets`: all patterns of generic, perpendicular and
tangent joints for n <= 3; for n = 4, letters car first, RRV, RVR, RTV and the chain TTV in the
test suite, and VRR, RVV, VRV, TVR checked once), and the literature's degrees: n + 2 with no perpendicular consecutive bodies, F_{n+3} when every
body is perpendicular to the previous one (F. Jean, ESAIM COCV 1, 1996). It was reconstructed and
checked here, not transcribed from Jean's paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from ..errors import NTrailerError, field_error
from ..parsing import element, integer, real
from ..vehicle import MAX_N

__all__ = ["Nonholonomy", "nonholonomy", "joint_code", "TOLERANCE"]

#: ``|cos alpha_k| <= TOLERANCE`` counts as perpendicular; likewise for the tangency condition.
TOLERANCE = 1e-9


@dataclass(frozen=True)
class Nonholonomy:
    """What :func:`nonholonomy` finds at one shape (Appendix A, spec §9).

    Parameters
    ----------
    growth_vector : tuple of int
        The dimensions of the distributions spanned by brackets of length 1, 2, ... up to ``n + 3``.
    degree : int
        How many bracket lengths it takes to span the tangent space.
    singular : bool
        Whether the shape is singular: some joint is V (some ``cos alpha_k = 0``, k < n).
    code : str
        The joints' letters (:func:`joint_code`).
    weights : tuple of int
        The length of bracket each new direction needs.

    Examples
    --------
    >>> nonholonomy(2, [0.0, 0.0]).growth_vector
    (2, 3, 4, 5)
    """

    growth_vector: tuple[int, ...]
    degree: int
    singular: bool
    code: str  #: letters R/V/T of joints alpha_1 .. alpha_{n-1} (car first)
    weights: tuple[int, ...]

    def to_dict(self) -> dict:
        return {"growth_vector": list(self.growth_vector), "degree": self.degree, "singular": self.singular,
                "code": self.code, "weights": list(self.weights)}


def joint_code(alpha: Sequence[float], tol: float = TOLERANCE) -> str:
    """Letters R, V, T of the joints alpha_1 .. alpha_{n-1}, car first (see the module docstring).

    A joint in front of a V or T joint is T when ``|sin alpha_k - cos alpha_k sin alpha_{k+1}| <= tol``:
    moving B_{k-1} along its axis leaves alpha_{k+1} stationary (``alphadot_{k+1} = 0`` in [3.12]).

    Parameters
    ----------
    alpha : sequence of float
        The shape angles.
    tol : float
        Below this, a cosine counts as zero (perpendicular) and a tangency as met.

    Returns
    -------
    str
        One letter per joint alpha_1 .. alpha_{n-1}.

    Examples
    --------
    >>> joint_code([0.3, math.pi / 2, 0.2])      # the second joint at right angles
    'RV'
    """
    n = len(alpha)
    letters = ["V" if abs(math.cos(a)) <= tol else "R" for a in alpha[: max(n - 1, 0)]]
    for k in range(len(letters) - 2, -1, -1):  # from the back: a T may sit in front of a T
        if letters[k] == "R" and letters[k + 1] in "VT":
            if abs(math.sin(alpha[k]) - math.cos(alpha[k]) * math.sin(alpha[k + 1])) <= tol:
                letters[k] = "T"
    return "".join(letters)


def _weights(code: str) -> list[int]:
    """1, 1, 2, 3, then one weight per joint by the increments of the module docstring."""
    W, d = [1, 1, 2, 3], [1, 1]  # d_{-1}, d_0
    for k, L in enumerate(code):
        step = d[-1]
        if L == "V":
            m = len(code[:k]) - len(code[:k].rstrip("T"))  # tangencies directly in front
            step = sum(d[-(m + 2):])
        d.append(step)
        W.append(W[-1] + step)
    return W


def nonholonomy(n: int, alpha: Sequence[float], *, tol: float = TOLERANCE) -> Nonholonomy:
    """Growth vector, degree of nonholonomy and regularity (spec §9) of the n-trailer at shape ``alpha``.

    Parameters
    ----------
    n : int
        Trailers.
    alpha : sequence of float
        The shape angles (n of them).
    tol : float
        Tolerance of the perpendicularity and tangency tests.

    Returns
    -------
    Nonholonomy

    Raises
    ------
    NTrailerError
        When ``n`` is not an integer >= 0, or ``alpha`` does not give ``n`` finite angles.

    Examples
    --------
    >>> import math
    >>> nonholonomy(2, [0.3, 0.1]).degree, nonholonomy(2, [math.pi / 2, 0.1]).degree
    (4, 5)
    >>> nonholonomy(10, [math.pi / 2] * 10).degree   # F_13
    233
    """
    integer("n", n, 0, "an integer >= 0 (number of trailers)")
    if n > MAX_N:
        raise field_error("n", n, f"at most {MAX_N:,} (number of trailers)")
    if len(alpha) != n:
        raise NTrailerError(f"`alpha` must have n = {n} entries; got {len(alpha)}")
    for i, a in enumerate(alpha):
        real(element("alpha", i), a)
    if n == 0:  # the sleigh: (x, y, theta), Z1 = E_par, Z2 = d_theta, [Z1, Z2] = -E_perp
        return Nonholonomy((2, 3), 2, False, "", (1, 1, 2))
    code = joint_code(alpha, tol)
    W = _weights(code)[: n + 3]
    growth = tuple(sum(1 for w in W if w <= s) for s in range(1, max(W) + 1))
    return Nonholonomy(growth, max(W), "V" in code, code, tuple(W))
