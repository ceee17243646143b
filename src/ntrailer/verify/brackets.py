"""Growth vector of the n-trailer distribution by brute-force Lie brackets (exact, small n).

The verification route for the nonholonomy analysis (spec §9). Everything is SE(2)-invariant, so
a vector field is written in the left-invariant frame ``E_par = cos(theta) d_x + sin(theta) d_y``,
``E_perp = -sin(theta) d_x + cos(theta) d_y``, ``d_theta`` and the ``d_alpha_k``, with coefficients
that are functions of alpha alone:  Z1 = E_par + sum_k A_k d_alpha_k [3.4], [3.6] (ell = 1: the rod
length only rescales Z1 after x, y -> x/ell, y/ell), Z2 = d_theta + d_alpha_1. With
``[d_theta, E_par] = E_perp``, ``[d_theta, E_perp] = -E_par``, ``[E_par, E_perp] = 0`` the bracket of
two such fields is again one, computed on truncated Taylor jets in ``h = alpha - alpha*``.

Arithmetic is exact: jets have coefficients in Q(sqrt 2, sqrt 3) (angles that are multiples of
pi/4, angles with rational cosine and sine, or with cosine and sine built from sqrt 2 and sqrt 3),
reduced modulo the prime p = 2147483497 = 1 mod 24, in which 2 and 3 have square roots; ranks over
F_p equal ranks over that field unless p divides a minor, which a second prime would expose. The Lyndon brackets of each length span all brackets of that length, so the
growth vector is the rank sequence of their values at alpha*. The cost grows like 2^length: this
is for n <= 3 (degree <= 8) and checks; it is not the algorithm for long convoys.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import NTrailerError

__all__ = ["growth_vector_bruteforce", "Angle", "lyndon_words", "P"]

P = 2147483497  # prime, = 1 mod 24: 2 and 3 are squares; P**2 < 2**63 keeps products in int64


def _inv(a: int) -> int:
    return pow(int(a) % P, P - 2, P)


def _sqrt_mod(a: int) -> int:
    from sympy.ntheory import sqrt_mod

    r = sqrt_mod(a % P, P)
    if r is None:
        raise ValueError(f"{a} has no square root mod p")
    return int(r)


SQRT2, SQRT3 = _sqrt_mod(2), _sqrt_mod(3)


class Angle:
    """An angle with exactly known cosine and sine in Q(sqrt 2), as residues mod p.

    ``Angle.quarter_pi(k)`` is k pi / 4; ``Angle.rational(c, s)`` has cos = c, sin = s (c^2 + s^2 = 1).

    Parameters
    ----------
    c, s : int
        Cosine and sine as residues.
    label : str
        How it prints.

    Examples
    --------
    >>> Angle.quarter_pi(2)
    Angle(2*pi/4)
    """

    def __init__(self, c: int, s: int, label: str):
        self.c, self.s, self.label = c % P, s % P, label

    @classmethod
    def quarter_pi(cls, k: int) -> "Angle":
        k %= 8
        h = SQRT2 * _inv(2) % P  # sqrt(2)/2
        table = [(1, 0), (h, h), (0, 1), (-h, h), (-1, 0), (-h, -h), (0, -1), (h, -h)]
        c, s = table[k]
        return cls(c, s, f"{k}*pi/4")

    @classmethod
    def rational(cls, c: Fraction, s: Fraction) -> "Angle":
        c, s = Fraction(c), Fraction(s)
        if c * c + s * s != 1:
            raise NTrailerError(f"cos^2 + sin^2 must be 1; got cos = {c}, sin = {s}")
        return cls(c.numerator * _inv(c.denominator), s.numerator * _inv(s.denominator), f"atan2({s}, {c})")

    @classmethod
    def residues(cls, c: int, s: int, label: str) -> "Angle":
        """An angle given by residues of its cosine and sine (checked: c^2 + s^2 = 1 mod p)."""
        if (c * c + s * s - 1) % P:
            raise NTrailerError(f"cos^2 + sin^2 must be 1 for {label}")
        return cls(c, s, label)

    def __repr__(self) -> str:
        return f"Angle({self.label})"


class _Jets:
    """Truncated Taylor jets in n variables as dense int64 arrays mod p: a jet of total degree <= c has shape
    ``(c + 1,) * n``. A bracket of length L is differentiated at most S - L more times on the way to a bracket
    of length S, so its jet is kept to degree S - L (``c`` in ``mul``): the long brackets, most of them, are
    short jets."""

    def __init__(self, n: int, K: int):
        self.n, self.K = n, K
        self.shape = (K + 1,) * n
        self._masks: dict[int, np.ndarray] = {}

    def mask(self, c: int):
        if c not in self._masks:
            self._masks[c] = (np.indices((c + 1,) * self.n).sum(axis=0) <= c) if self.n else np.ones((), bool)
        return self._masks[c]

    def zero(self, c: int | None = None):
        return np.zeros(self.shape if c is None else (c + 1,) * self.n, dtype=np.int64)

    def const(self, v: int):
        z = self.zero()
        z[(0,) * self.n] = v % P
        return z

    def trunc(self, a, c: int):
        """``a`` to total degree ``c``."""
        return a[(slice(0, c + 1),) * self.n] * self.mask(c) if self.n else a

    def mul(self, a, b, c: int | None = None):
        """The product to total degree ``c`` (default: the jets' own degree)."""
        if not self.n:
            return a * b % P
        c = self.K if c is None else c
        a, b = self.trunc(a, c), self.trunc(b, c)
        out = self.zero(c)
        for idx in np.argwhere(a != 0):
            src = tuple(slice(0, c + 1 - i) for i in idx)
            dst = tuple(slice(i, c + 1) for i in idx)
            out[dst] = (out[dst] + int(a[tuple(idx)]) * b[src]) % P
        out[~self.mask(c)] = 0
        return out

    def diff(self, a, k: int):
        """d/dh_k: a jet of degree c becomes one of degree c - 1."""
        c = a.shape[0] - 1
        if c == 0:
            return self.zero(0)
        src = [slice(0, c)] * self.n
        src[k] = slice(1, c + 1)
        w = np.arange(1, c + 1, dtype=np.int64).reshape([-1 if i == k else 1 for i in range(self.n)])
        return a[tuple(src)] * w % P * self.mask(c - 1)

    def trig(self, angle: Angle, k: int):
        """Jets of cos(alpha*_k + h_k) and sin(alpha*_k + h_k)."""
        ch, sh = self.zero(), self.zero()
        fact = 1
        for m in range(self.K + 1):
            if m:
                fact = fact * m % P
            coef = _inv(fact)
            idx = [0] * self.n
            idx[k] = m
            sign = (-1) ** (m // 2)
            if m % 2 == 0:
                ch[tuple(idx)] = sign * coef % P
            else:
                sh[tuple(idx)] = sign * coef % P
        cos = (angle.c * ch - angle.s * sh) % P
        sin = (angle.s * ch + angle.c * sh) % P
        return cos, sin


def lyndon_words(max_len: int) -> list[str]:
    """Lyndon words on the letters '1' < '2' up to ``max_len`` (Duval's algorithm).

    Parameters
    ----------
    max_len : int

    Returns
    -------
    list of str

    Examples
    --------
    >>> lyndon_words(3)          # the Hall basis of brackets of two fields up to length 3
    ['1', '112', '12', '122', '2']
    """
    words, w = [], [-1]
    while w:
        w[-1] += 1
        m = len(w)
        words.append("".join("12"[i] for i in w))
        while len(w) < max_len:
            w.append(w[len(w) - m])
        while w and w[-1] == 1:
            w.pop()
    return words


def _standard_factor(w: str) -> tuple[str, str]:
    """w = uv with v the longest proper suffix that is a Lyndon word."""
    for i in range(1, len(w)):
        v = w[i:]
        if all(v < v[j:] for j in range(1, len(v))):  # a Lyndon word is smaller than its proper suffixes
            return w[:i], v
    raise ValueError(w)


def growth_vector_bruteforce(n: int, alpha: list[Angle], max_length: int | None = None) -> list[int]:
    """Growth vector (dim D_1, dim D_2, ...) at shape ``alpha`` by Lyndon brackets on exact jets.

    Bracket lengths are tried up to n + 2 first, then doubled up to ``max_length`` (default
    F_{n+3}, the largest degree there is), since jets must be set up for the longest length.

    Parameters
    ----------
    n : int
        Trailers.
    alpha : list of Angle
        The shape, exactly.
    max_length : int, optional
        The longest bracket tried.

    Returns
    -------
    list of int

    Raises
    ------
    NTrailerError
        When ``alpha`` does not give ``n`` angles, or the brackets up to the longest length tried do not
        span.

    Examples
    --------
    >>> growth_vector_bruteforce(1, [Angle.quarter_pi(0)])     # one trailer, straight: (2, 3, 4)
    [2, 3, 4]
    """
    if len(alpha) != n:
        raise NTrailerError(f"`alpha` must have n = {n} angles; got {len(alpha)}")
    fib = [1, 1]
    while len(fib) < n + 3:
        fib.append(fib[-1] + fib[-2])
    top = max_length or fib[n + 2]
    S = min(n + 2, top)
    while True:
        growth = _growth(n, alpha, S)
        if growth[-1] == n + 3 or S >= top:
            break
        S = min(2 * S, top)
    if growth[-1] != n + 3:
        raise NTrailerError(f"the brackets up to length {S} do not span: growth {growth}")
    return growth


def _growth(n: int, alpha: list[Angle], S: int) -> list[int]:
    N = n + 3
    J = _Jets(n, S - 1)
    cs = [J.trig(a, k) for k, a in enumerate(alpha)]
    one, zero = J.const(1), J.zero()
    # Z1: E_par + sum A_k d_alpha_k (ell = 1); A_k = (prod_{j<=k-2} c_j)(s_{k-1} - c_{k-1} s_k), alpha_0 := 0
    A, pc = [], one
    for k in range(n):
        s_prev, c_prev = (zero, one) if k == 0 else cs[k - 1][::-1]
        if k >= 2:
            pc = J.mul(pc, cs[k - 2][0])
        A.append(J.mul(pc, (s_prev - J.mul(c_prev, cs[k][1])) % P))
    Z1 = [one, zero, zero, *A]
    Z2 = [zero, zero, one] + ([one] + [zero] * (n - 1) if n else [])

    def apply(b, g, c):  # X(g) = sum_k b_k dg/dh_k, to degree c
        out = J.zero(c)
        for k in range(n):
            if b[3 + k].any():
                out = (out + J.mul(b[3 + k], J.diff(g, k), c)) % P
        return out

    def bracket(X, Y, c):  # to degree c
        par = (apply(X, Y[0], c) - apply(Y, X[0], c) - J.mul(X[2], Y[1], c) + J.mul(X[1], Y[2], c)) % P
        perp = (apply(X, Y[1], c) - apply(Y, X[1], c) + J.mul(X[2], Y[0], c) - J.mul(X[0], Y[2], c)) % P
        th = (apply(X, Y[2], c) - apply(Y, X[2], c)) % P
        al = [(apply(X, Y[3 + k], c) - apply(Y, X[3 + k], c)) % P for k in range(n)]
        return [par, perp, th, *al]

    memo = {"1": Z1, "2": Z2}

    def field(w):
        if w not in memo:
            u, v = _standard_factor(w)
            memo[w] = bracket(field(u), field(v), S - len(w))
        return memo[w]

    vectors, growth = [], []
    words = lyndon_words(S)
    for length in range(1, S + 1):
        for w in (w for w in words if len(w) == length):
            vectors.append([int(c[(0,) * n]) for c in field(w)])
        r = _rank_mod_p(vectors)
        growth.append(r)
        if r == N:
            break
    return growth


def _rank_mod_p(M) -> int:
    M = [[int(x) % P for x in row] for row in M]
    rank, cols = 0, len(M[0]) if M else 0
    rows = len(M)
    for c in range(cols):
        piv = next((r for r in range(rank, rows) if M[r][c]), None)
        if piv is None:
            continue
        M[rank], M[piv] = M[piv], M[rank]
        inv = _inv(M[rank][c])
        M[rank] = [x * inv % P for x in M[rank]]
        for r in range(rows):
            if r != rank and M[r][c]:
                f = M[r][c]
                M[r] = [(x - f * y) % P for x, y in zip(M[r], M[rank])]
        rank += 1
    return rank
