"""Paths for the last axle's midpoint (the flat output, spec §12), parameterised by their geometry.

A path is a plane curve ``p(sigma)``, ``sigma`` in ``[0, 1]``; its speed along the way is a separate
time law (:mod:`ntrailer.plan.timing`), so starting and stopping at rest is not a singularity: the
headings come from the path's shape, ``p'(sigma) / |p'(sigma)|``, never from a velocity that vanishes.
The planner needs the derivatives ``p, p', ..., p^(N)`` up to ``N = n + 3`` (spec §12); every path
answers :meth:`Path.derivatives` with them.

* :class:`Curve`: any callable ``sigma -> (x, y)`` that JAX can trace; the derivatives come from JAX's
  Taylor mode (``jax.experimental.jet``: one pass propagating a truncated Taylor series, exact to
  rounding at every order, instead of nested finite differences or nested ``jvp``).
* :class:`Waypoints`: points ``(x, y)`` the path passes through, joined by an interpolating B-spline
  (:func:`scipy.interpolate.make_interp_spline`) over the chord-length parameter. Its degree is the
  smallest odd ``k >= max(n + 4, 2 n + 1)``: ``n + 4`` makes the curve ``C^(n+3)``, as the forces need;
  the ``(k - 1) / 2`` end conditions ``p'' = ... = p^((k+1)/2) = 0`` at both ends (``k >= 2 n + 1``
  gives at least ``n`` of them) make the convoy start and end straight, every ``alpha_k = 0``. Why a
  B-spline: it is local, smooth to the order asked, passes through the points, and scipy evaluates it
  and its derivatives stably (de Boor), with no Runge oscillation of one global polynomial.
* :class:`Tangent`: a path by its direction of motion as a function of arc length (the points by
  quadrature), for turns whose curvature rises and falls smoothly.
* The built-in maneuvers are in :mod:`ntrailer.plan.maneuvers`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable

import numpy as np

from ..errors import NTrailerError, field_error
from ..interrupts import held
from ..parsing import read_csv_columns

__all__ = ["jax_x64", "CHUNK", "chunked", "Cumulative", "Path", "Curve", "Tangent", "Waypoints", "from_waypoints_csv", "spline_degree"]


class Cumulative:
    """``F(sigma) = int_0^sigma f`` on ``[0, 1]`` by 16-point Gauss–Legendre quadrature on ``panels`` equal panels:
    a table at the panel edges, and one more panel's quadrature to ``sigma`` (to rounding for smooth ``f``).

    Parameters
    ----------
    f : callable
        A vectorised integrand, ``(m,) -> (m,)`` or ``(m, k)``.
    panels : int
        Panels over ``[0, 1]`` (default 256).

    Examples
    --------
    >>> F = Cumulative(lambda s: 3 * s**2, panels=4)
    >>> round(F.total, 12), F(np.array([0.5])).round(12).tolist()
    (1.0, [0.125])
    """

    def __init__(self, f: Callable[[np.ndarray], np.ndarray], panels: int = 256):
        self.f = f
        self.edges = np.linspace(0.0, 1.0, panels + 1)
        self._x, self._w = np.polynomial.legendre.leggauss(16)
        a, h = self.edges[:-1], np.diff(self.edges)
        steps = self._panel(a, h)
        self.table = np.concatenate([np.zeros((1,) + steps.shape[1:]), np.cumsum(steps, axis=0)])
        self.total = self.table[-1] if self.table.ndim > 1 else float(self.table[-1])

    def _panel(self, a: np.ndarray, h: np.ndarray) -> np.ndarray:
        """``int_a^(a+h) f`` for every pair."""
        nodes = (a[:, None] + 0.5 * h[:, None] * (self._x + 1)).ravel()
        v = np.asarray(self.f(nodes))
        v = v.reshape((len(a), len(self._x)) + v.shape[1:])
        return 0.5 * h.reshape((-1,) + (1,) * (v.ndim - 2)) * np.einsum("pj...,j->p...", v, self._w)

    def __call__(self, sigma: np.ndarray) -> np.ndarray:
        sigma = np.clip(np.asarray(sigma, dtype=float), 0.0, 1.0)
        j = np.clip(np.searchsorted(self.edges, sigma, side="right") - 1, 0, len(self.edges) - 2)
        a = self.edges[j]
        return self.table[j] + self._panel(a, sigma - a)


class Path:
    """A plane curve ``p(sigma)``, ``sigma`` in ``[0, 1]``, and its derivatives with respect to ``sigma``.

    The kinds: :class:`Curve`, :class:`Tangent`, :class:`Waypoints`.

    Examples
    --------
    >>> w = Waypoints([[0.0, 0.0], [2.0, 0.0]])
    >>> isinstance(w, Path), w.direction, w.derivatives(np.array([0.5]), 1)[:, 0].round(12).tolist()
    (True, 1, [[1.0, 0.0], [2.0, 0.0]])
    """

    #: the direction a maneuver is meant to be driven in (``+1`` forward, ``-1`` reverse)
    direction: int = 1

    def derivatives(self, sigma: np.ndarray, order: int) -> np.ndarray:
        """``(order + 1, len(sigma), 2)``: ``p, p', ..., p^(order)`` at every ``sigma``."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description from which :func:`~ntrailer.plan.maneuvers.from_description` rebuilds the path."""
        raise NotImplementedError

    def prepared(self, n: int) -> "Path":
        """The path as the planner of an ``n``-trailer convoy uses it (``n + 3`` derivatives)."""
        return self

    def breaks(self) -> tuple[float, ...]:
        """Values of ``sigma`` inside ``(0, 1)`` where a derivative beyond those the planner uses jumps."""
        return ()


def jax_x64():
    """JAX with 64-bit floats enabled (the planner's Taylor series need double precision).

    Returns
    -------
    module
        ``jax``.

    Examples
    --------
    >>> bool(jax_x64().config.jax_enable_x64)
    True
    """
    with held():  # a signal during jaxlib's import crashes it: hold it until the import is done
        import jax

    jax.config.update("jax_enable_x64", True)
    return jax


#: Samples per block of a jitted evaluation (one compile whatever the number of samples).
CHUNK = 512


def chunked(fn: Callable, x: np.ndarray, axis: int = 0) -> np.ndarray:
    """``fn`` (a jitted function of a 1-d array) applied in blocks of :data:`~ntrailer.plan.paths.CHUNK` samples,
    the last one padded, so that JAX compiles it once, whatever the number of samples.

    Parameters
    ----------
    fn : callable
        A function of a 1-d array of samples, returning arrays with the samples along ``axis``.
    x : array_like
        The samples (flattened).
    axis : int
        Where the samples are in ``fn``'s result; the blocks are joined along it.

    Returns
    -------
    numpy.ndarray

    Examples
    --------
    >>> chunked(lambda s: 2 * s, np.arange(3.0)).tolist()
    [0.0, 2.0, 4.0]
    """
    x = np.ravel(x)
    if x.size == 0:
        return np.asarray(fn(np.zeros(1)))[(slice(None),) * axis + (slice(0, 0),)]
    parts = []
    size = CHUNK if x.size > 8 else 8  # single points (an integrator's calls) get a small block of their own
    for i in range(0, x.size, size):
        block = x[i : i + size]
        pad = np.concatenate([block, np.full(size - block.size, block[-1])])
        parts.append(np.asarray(fn(pad))[(slice(None),) * axis + (slice(0, block.size),)])
    return np.concatenate(parts, axis=axis)


@lru_cache(maxsize=None)
def _taylor(fn: Callable, order: int) -> Callable:
    """A jitted, vectorised ``sigma -> (order + 1, len(sigma), 2)`` of the derivatives of ``fn`` by Taylor mode."""
    jax = jax_x64()
    import jax.numpy as jnp
    from jax.experimental.jet import jet

    def one(s):
        if order == 0:
            return jnp.asarray(fn(s), dtype=float)[None]
        p, series = jet(lambda x: jnp.asarray(fn(x), dtype=float), (s,), ([1.0] + [0.0] * (order - 1),))
        return jnp.stack([p, *series])

    return jax.jit(jax.vmap(one, out_axes=1))


@dataclass(frozen=True, eq=False)
class Curve(Path):
    """A path given as a function ``fn(sigma) -> (x, y)`` of ``jax.numpy`` operations, ``sigma`` in ``[0, 1]``.

    Parameters
    ----------
    fn : callable
        ``sigma -> (x, y)``, traceable by JAX (its derivatives come from Taylor mode).
    name, params : optional
        A maneuver's name and parameters (what :meth:`describe` records).
    direction : int
        ``+1`` (forward, default) or ``-1``: how the path is meant to be driven.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> c = Curve(lambda s: jnp.array([10.0 * s, 2.0 * s * s]))
    >>> c.derivatives(np.array([0.5]), 2)[:, 0].round(12).tolist()
    [[5.0, 0.5], [10.0, 2.0], [0.0, 4.0]]
    """

    fn: Callable[[Any], Any]
    name: str = ""
    params: dict = field(default_factory=dict)
    direction: int = 1

    def derivatives(self, sigma: np.ndarray, order: int) -> np.ndarray:
        return chunked(_taylor(self.fn, order), np.asarray(sigma, dtype=float), axis=1)

    def describe(self) -> dict[str, Any]:
        if self.name:
            return {"maneuver": self.name, **self.params}
        return {"curve": f"python:{getattr(self.fn, '__name__', 'callable')}"}


def spline_degree(order: int) -> int:
    """Smallest odd degree ``k >= max(order + 1, 2 (order - 3) + 1)``: ``C^order`` and straight ends (``n = order - 3``).

    Parameters
    ----------
    order : int
        The derivatives the planner needs (``n + 3``).

    Returns
    -------
    int

    Examples
    --------
    >>> spline_degree(6), spline_degree(13)      # n = 3 and n = 10
    (7, 21)
    """
    k = max(order + 1, 2 * (order - 3) + 1, 3)
    return k if k % 2 else k + 1


@dataclass(frozen=True, eq=False)
class Waypoints(Path):
    """The B-spline through ``points`` (``(m, 2)``, at least two, consecutive points distinct), in chord length.

    Parameters
    ----------
    points : array_like, shape (m, 2)
        The waypoints, in order.
    direction : int
        ``+1`` (forward, default) or ``-1``.
    name, params : optional
        A maneuver's name and parameters.
    smoothness : int, optional
        Continuous derivatives of the spline (:meth:`prepared` sets ``n + 3``; default 3).

    Raises
    ------
    NTrailerError
        Fewer than two points, non-finite values, or two consecutive points alike.

    Examples
    --------
    >>> w = Waypoints([[0, 0], [10, 0], [20, 3], [30, 3]])
    >>> d = w.derivatives(np.array([0.0, 1.0]), 3)    # straight at both ends: p'' = 0 there
    >>> (d[0].round(12) + 0.0).tolist(), bool(abs(d[2]).max() < 1e-9)
    ([[0.0, 0.0], [30.0, 3.0]], True)
    """

    points: Any
    direction: int = 1
    name: str = ""
    params: dict = field(default_factory=dict)
    #: continuous derivatives of the spline (its degree follows, :func:`~ntrailer.plan.paths.spline_degree`); ``None``: 3
    smoothness: int | None = None

    def __post_init__(self) -> None:
        try:
            pts = np.asarray(self.points, dtype=float)
        except (TypeError, ValueError):
            raise field_error("waypoints", self.points, "an (m, 2) array of points (x, y), m >= 2") from None
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise field_error("waypoints", np.shape(pts), "an (m, 2) array of points (x, y), m >= 2")
        if not np.all(np.isfinite(pts)):
            raise field_error("waypoints", "a non-finite value", "finite numbers")
        gaps = np.hypot(*np.diff(pts, axis=0).T)
        if np.any(gaps <= 1e-12 * max(1.0, float(np.abs(pts).max()))):
            j = int(np.argmax(gaps <= 1e-12 * max(1.0, float(np.abs(pts).max()))))
            raise NTrailerError(f"`waypoints` rows {j} and {j + 1} are the same point {pts[j].tolist()}: "
                                "consecutive points must differ", field="waypoints", value=pts[j].tolist(),
                                allowed="distinct consecutive points")
        object.__setattr__(self, "points", pts)

    def prepared(self, n: int) -> "Waypoints":
        return Waypoints(self.points, self.direction, self.name, self.params, smoothness=n + 3)

    @property
    def spline(self):
        """The interpolating spline with :attr:`smoothness` continuous derivatives (the module docstring)."""
        if "_spline" not in self.__dict__:
            from scipy.interpolate import make_interp_spline

            pts = self.points
            chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
            k = spline_degree(self.smoothness or 3)
            ends = [(j, np.zeros(2)) for j in range(2, (k + 1) // 2 + 1)]
            self.__dict__["_spline"] = make_interp_spline(chord / chord[-1], pts, k=k, bc_type=(ends, ends))
        return self.__dict__["_spline"]

    def breaks(self) -> tuple[float, ...]:
        t = self.spline.t
        return tuple(float(x) for x in np.unique(t) if 0 < x < 1)

    def derivatives(self, sigma: np.ndarray, order: int) -> np.ndarray:
        s = self.spline
        if order > s.k - 1:
            raise NTrailerError(f"the waypoints' spline has {s.k - 1} continuous derivatives, not {order}: "
                                f"use `.prepared(n)`", field="waypoints", value=order, allowed=f"<= {s.k - 1}")
        x = np.clip(np.asarray(sigma, dtype=float), 0.0, 1.0)
        return np.stack([s(x, nu=j) for j in range(order + 1)])

    def describe(self) -> dict[str, Any]:
        if self.name:
            return {"maneuver": self.name, **self.params}
        return {"waypoints": self.points.tolist()}


def from_waypoints_csv(path: Any, *, field: str = "waypoints") -> Waypoints:
    """:class:`Waypoints` from a CSV file with a header row naming columns ``x`` and ``y``.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    field : str
        The name errors call it by.

    Returns
    -------
    Waypoints

    Raises
    ------
    NTrailerError
        The file cannot be read, lacks a column, has a row that is not two numbers, or fewer than two rows.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "path.csv"
    >>> _ = f.write_text("x,y\\n0,0\\n5,1\\n")
    >>> from_waypoints_csv(f).points.tolist()
    [[0.0, 0.0], [5.0, 1.0]]
    """
    cols = read_csv_columns(path, ("x", "y"), field=field)
    pts = list(zip(cols["x"], cols["y"]))
    if len(pts) < 2:
        raise NTrailerError(f"`{field}` file {str(path)!r} has {len(pts)} point(s); a path needs at least 2",
                            field=field, value=len(pts), allowed=">= 2 rows")
    return Waypoints(pts)


@dataclass(frozen=True)
class _Velocity:
    """``p'(s) = length (cos phi(s), sin phi(s))`` of a :class:`Tangent` path (hashable: one compile per shape)."""

    angle: Callable
    length: float

    def __call__(self, s):
        import jax.numpy as jnp

        phi = self.angle(s)
        return jnp.stack([self.length * jnp.cos(phi), self.length * jnp.sin(phi)])


@dataclass(frozen=True, eq=False)
class Tangent(Path):
    """A path of given ``length`` from ``(0, 0)`` by its direction of motion ``angle(sigma)`` (``jax.numpy``),
    ``sigma`` the arc length over ``length``. Derivatives from the first on come from Taylor mode on
    ``p' = length (cos, sin)(angle)``; the points by 16-point Gauss–Legendre quadrature of ``p'`` on 256 panels
    (to rounding for smooth angles).

    Parameters
    ----------
    angle : callable
        ``sigma -> phi``, the direction of motion (``jax.numpy``; hashable, so that JAX compiles it once).
    length : float
        The path's length.
    direction : int
        ``+1`` (forward, default) or ``-1``.
    name, params : optional
        A maneuver's name and parameters.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> quarter = Tangent(jnp.sin, 2.0)            # any smooth direction of motion
    >>> d = quarter.derivatives(np.array([0.0, 1.0]), 1)
    >>> (d[0, 0] + 0.0).tolist(), bool(np.allclose(np.hypot(*d[1].T), 2.0))   # |p'| = length throughout
    ([0.0, 0.0], True)
    """

    angle: Callable
    length: float
    direction: int = 1
    name: str = ""
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.__dict__["_velocity"] = velocity = _Velocity(self.angle, float(self.length))
        self.__dict__["_points"] = Cumulative(lambda s: chunked(_taylor(velocity, 0), s, axis=1)[0])

    def points(self, sigma: np.ndarray) -> np.ndarray:
        """``p(sigma)``, ``(len(sigma), 2)``, by quadrature of ``p'``."""
        return self.__dict__["_points"](sigma)

    def derivatives(self, sigma: np.ndarray, order: int) -> np.ndarray:
        sigma = np.asarray(sigma, dtype=float)
        out = [self.points(sigma)[None]]
        if order:
            out.append(chunked(_taylor(self.__dict__["_velocity"], order - 1), sigma, axis=1))
        return np.concatenate(out)

    def describe(self) -> dict[str, Any]:
        return {"maneuver": self.name, **self.params} if self.name else {"curve": "python:tangent"}
