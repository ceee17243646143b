"""The built-in maneuvers (``ntrailer plan --maneuver``), each ``C^inf`` and straight at both ends, so they serve
every ``n``: ``lane_change`` (a :class:`~ntrailer.plan.paths.Curve`), ``u_turn`` and
``reverse_into_bay`` (:class:`~ntrailer.plan.paths.Tangent` turns whose direction of motion rises as the
:func:`~ntrailer.plan.maneuvers.smooth_step` of the arc length, so the curvature starts and ends at 0).
"""

from __future__ import annotations

import inspect
import os
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import registry
from ..errors import NTrailerError, field_error
from ..parsing import moderate
from .timing import PLAN_SCALE
from .paths import Cumulative, Curve, Path, Tangent, Waypoints, from_waypoints_csv, jax_x64

__all__ = ["smooth_step", "lane_change", "u_turn", "reverse_into_bay", "MANEUVERS", "maneuver", "path_from", "from_description"]


def smooth_step(x: Any) -> Any:
    """``0`` for ``x <= 0``, ``1`` for ``x >= 1``, ``C^inf`` between: ``psi(x) / (psi(x) + psi(1 - x))``,
    ``psi(x) = exp(-1/x)``, with every derivative zero at both ends (in ``jax.numpy``, for Taylor mode).

    Parameters
    ----------
    x : array_like

    Returns
    -------
    jax.Array

    Examples
    --------
    >>> [float(smooth_step(x)) for x in (-1.0, 0.5, 2.0)]
    [0.0, 0.5, 1.0]
    """
    jax_x64()
    import jax.numpy as jnp

    def psi(z):
        safe = jnp.where(z > 0, z, 1.0)
        return jnp.where(z > 0, jnp.exp(-1.0 / safe), 0.0)

    a, b = psi(x), psi(1.0 - x)
    return a / (a + b)


def _positive(name: str, value: Any) -> float:
    v = moderate(name, value, scale=PLAN_SCALE)
    if v <= 0:
        raise field_error(name, v, "> 0")
    return v


STEEPEST_LANE = 1e6  # the largest |width| / length of a lane change


def lane_change(width: float = 3.0, length: float = 30.0) -> Curve:
    """The last axle moves ``length`` along x while shifting ``width`` sideways: ``(length s, width S(s))``,
    with ``S`` the :func:`~ntrailer.plan.maneuvers.smooth_step` (straight at both ends, ``C^inf``).

    Parameters
    ----------
    width : float
        The sideways shift (either sign; default 3).
    length : float
        The distance along the road (> 0; default 30).

    Returns
    -------
    Curve

    Raises
    ------
    NTrailerError
        A width beyond ``STEEPEST_LANE`` (1e6) times the length, or a length that is not > 0.

    Examples
    --------
    >>> lane_change(3.0, 30.0).derivatives(np.array([0.0, 1.0]), 0)[0].tolist()
    [[0.0, 0.0], [30.0, 3.0]]
    """
    w = moderate("width", width, lower=False, scale=PLAN_SCALE)
    L = _positive("length", length)
    if abs(w) > STEEPEST_LANE * L:  # its straight ends would be below the precision of the coordinates
        raise NTrailerError(f"a lane change {w:.6g} wide over a length of {L:.6g} is more than {STEEPEST_LANE:g} times "
                            "as wide as it is long: its ends fall below the precision of its own coordinates; use "
                            "waypoints or a u-turn", field="width", value=w,
                            allowed=f"|width| <= {STEEPEST_LANE:g} * length")
    return Curve(_Lane(w, L), name="lane-change", params={"width": w, "length": L})


@dataclass(frozen=True)
class _Lane:
    """``s -> (length s, width S(s))``; equal lanes hash alike, so JAX compiles each shape once."""

    width: float
    length: float

    def __call__(self, s):
        import jax.numpy as jnp

        return jnp.stack([self.length * s, self.width * smooth_step(s)])


@dataclass(frozen=True)
class _Turn:
    """Direction of motion ``start + turn S((s - a) / (b - a))``: straight, a smooth turn, straight."""

    start: float
    turn: float
    a: float
    b: float

    def __call__(self, s):
        return self.start + self.turn * smooth_step((s - self.a) / (self.b - self.a))


def _turn_length(turn: float, extent: Callable[[np.ndarray], np.ndarray]) -> float:
    """``int_0^1 extent(turn S(x)) dx`` by Gauss–Legendre (how far a smooth turn of unit length reaches)."""
    return Cumulative(lambda x: extent(turn * np.asarray(smooth_step(x))), panels=64).total


def u_turn(radius: float = 6.0, lead: float | None = None) -> Tangent:
    """Turn back onto the parallel lane ``2 radius`` to the left: straight ``lead`` (default ``radius``), a turn
    whose direction of motion goes from 0 to pi as the :func:`~ntrailer.plan.maneuvers.smooth_step` of the arc
    length (the curvature starts and ends at 0), straight ``lead`` back.

    Parameters
    ----------
    radius : float
        Half the sideways shift (> 0; default 6).
    lead : float, optional
        The straight runs before and after the turn (default ``radius``).

    Returns
    -------
    Tangent

    Examples
    --------
    >>> p = u_turn(5.0).derivatives(np.array([0.0, 1.0]), 1)
    >>> (p[0].round(9) + 0.0).tolist(), (p[1].round(9) / 15.0 + 0.0).round(3).tolist()[0][0] > 0
    ([[0.0, 0.0], [0.0, 10.0]], True)
    """
    R = _positive("radius", radius)
    lead = R if lead is None else _positive("lead", lead)
    L = 2 * R / _turn_length(np.pi, np.sin)  # the turn's length makes its sideways extent 2 R
    total = 2 * lead + L
    return Tangent(_Turn(0.0, float(np.pi), lead / total, (lead + L) / total), total, name="u-turn",
                   params={"radius": R, "lead": lead})


def reverse_into_bay(radius: float = 6.0, lead: float | None = None, depth: float | None = None) -> Tangent:
    """Back the last trailer into a bay at right angles to the road: the convoy faces +x; its last axle
    reverses ``lead`` (default ``radius``) along the road, turns a quarter (direction of motion from pi to
    3 pi / 2 as the :func:`~ntrailer.plan.maneuvers.smooth_step` of the arc length, over ``pi radius / 2``) and
    backs ``depth`` (default ``radius``) straight into the bay. Driven in reverse.

    Parameters
    ----------
    radius : float
        The quarter turn's mean radius (> 0; default 6).
    lead, depth : float, optional
        The straight runs before the turn and into the bay (default ``radius``).

    Returns
    -------
    Tangent
        With ``direction = -1``.

    Examples
    --------
    >>> bay = reverse_into_bay(4.0)
    >>> d = bay.derivatives(np.array([0.0, 1.0]), 1)[1]        # the last axle moves -x, then -y (into the bay)
    >>> bay.direction, ((d / np.hypot(*d.T)[:, None]).round(12) + 0.0).tolist()
    (-1, [[-1.0, 0.0], [0.0, -1.0]])
    """
    R = _positive("radius", radius)
    lead = R if lead is None else _positive("lead", lead)
    depth = R if depth is None else _positive("depth", depth)
    L = 0.5 * np.pi * R
    total = lead + L + depth
    return Tangent(_Turn(float(np.pi), 0.5 * float(np.pi), lead / total, (lead + L) / total), total, direction=-1,
                   name="reverse-into-bay", params={"radius": R, "lead": lead, "depth": depth})


#: the built-in maneuvers by name (:mod:`ntrailer.registry`) and the parameters each takes (its keywords)
MANEUVERS: dict[str, tuple[Callable[..., Path], tuple[str, ...]]] = {
    name: (f, tuple(p for p in inspect.signature(f).parameters)) for name, f in
    registry.own("maneuver", __name__, globals()).items()}


def maneuver(name: str, **params: Any) -> Path:
    """A built-in maneuver by name (:data:`~ntrailer.plan.maneuvers.MANEUVERS`); parameters left ``None`` take
    their defaults.

    Parameters
    ----------
    name : {"lane-change", "u-turn", "reverse-into-bay"}
    **params
        That maneuver's parameters.

    Returns
    -------
    Path

    Raises
    ------
    NTrailerError
        An unknown name, or a parameter the maneuver does not take.

    Examples
    --------
    >>> maneuver("u-turn", radius=5.0, width=None).describe()
    {'maneuver': 'u-turn', 'radius': 5.0, 'lead': 5.0}
    """
    if name not in MANEUVERS:
        raise field_error("maneuver", name, f"one of {', '.join(MANEUVERS)}")
    fn, allowed = MANEUVERS[name]
    extra = [k for k, v in params.items() if v is not None and k not in allowed]
    if extra:
        raise NTrailerError(f"`{extra[0]}` does not apply to the {name} maneuver, which takes {', '.join(allowed)}",
                            field=extra[0], value=params[extra[0]], allowed=", ".join(allowed))
    return fn(**{k: v for k, v in params.items() if v is not None})


def path_from(*, waypoints: Any = None, maneuver: Any = None, **shape: Any) -> Path:
    """The path a request names: ``waypoints`` (a CSV file or an ``(m, 2)`` array) or a built-in ``maneuver``
    with its shape (``width``, ``length``, ``radius``, ...), not both; neither: a lane change. The rules every
    front-end (the command line, the explorer) shares.

    Parameters
    ----------
    waypoints : str, os.PathLike or array_like, optional
        Points the last axle passes through.
    maneuver : str, optional
        A name of :data:`MANEUVERS` (default ``"lane-change"`` when no waypoints are given).
    **shape
        The maneuver's parameters; ``None`` takes the default.

    Returns
    -------
    Path

    Raises
    ------
    NTrailerError
        Both a waypoint list and a maneuver, a shape with waypoints, an unknown maneuver, or a parameter the
        maneuver does not take.

    Examples
    --------
    >>> path_from(maneuver="u-turn", radius=4.0).describe()["radius"]
    4.0
    >>> path_from(waypoints=[[0, 0], [5, 0]], maneuver="u-turn")
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: give waypoints or a maneuver, not both
    """
    if waypoints is not None:
        if maneuver is not None:
            raise NTrailerError("give waypoints or a maneuver, not both", field="maneuver", value=maneuver)
        given = [k for k, v in shape.items() if v is not None]
        if given:
            raise NTrailerError(f"`{given[0]}` shapes a maneuver; waypoints fix the path themselves", field=given[0],
                                value=shape[given[0]])
        if isinstance(waypoints, (str, os.PathLike)):
            return from_waypoints_csv(waypoints)
        return Waypoints(waypoints)
    if maneuver is None:
        maneuver = "lane-change"
    if not isinstance(maneuver, str) or maneuver not in MANEUVERS:
        raise field_error("maneuver", maneuver, f"one of {', '.join(MANEUVERS)}")
    return globals()["maneuver"](maneuver, **shape)


def from_description(desc: dict[str, Any]) -> Path:
    """Rebuild a path from :meth:`~ntrailer.plan.paths.Path.describe` (a Python curve cannot be: pass it again).

    Parameters
    ----------
    desc : dict
        ``{"maneuver": name, ...}`` or ``{"waypoints": [[x, y], ...]}``.

    Returns
    -------
    Path

    Raises
    ------
    NTrailerError
        The description is of a Python curve.

    Examples
    --------
    >>> from_description({"waypoints": [[0, 0], [3, 4]]}).points.tolist()
    [[0.0, 0.0], [3.0, 4.0]]
    """
    desc = dict(desc)
    if "maneuver" in desc:
        return maneuver(desc.pop("maneuver"), **desc)
    if "waypoints" in desc:
        return Waypoints(desc["waypoints"])
    raise NTrailerError(f"the plan's path is a Python function ({desc.get('curve')}), which a file cannot hold: "
                        "pass it again as `path=`", field="path", value=desc.get("curve"), allowed="a Path")
