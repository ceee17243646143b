"""Planning scenes (spec §14): what a plan starts from, where it must end, what it must miss and respect.

The :class:`~ntrailer.plan.scenes.Scene` and its checks, the built-in scenes sized from the vehicle, and the scene
file (``ntrailer plan --method optimal --scene-file``). :mod:`ntrailer.plan.optimal` solves them; the CommonRoad
reader (:mod:`ntrailer.plan.commonroad`) and the environments (:mod:`ntrailer.gym`) make and read them too."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bodies import axles, footprint_polygons
from ..errors import NTrailerError, field_error
from .. import registry
from ..model import model
from ..parsing import check_keys, moderate, read_toml, real
from ..state import State
from ..vehicle import Vehicle
from .limits import JACKKNIFE_MARGIN, Limits

__all__ = ["Scene", "SCENES", "scene", "load_scene", "SCENE_KEYS", "check_scene", "nearest_goal_heading",
           "reverse_into_bay_scene", "parallel_park_scene", "three_point_turn_scene", "loading_dock_scene", "yard_scene",
           "MAX_COORDINATE", "MAX_HEADING", "MIN_WEIGHT", "MAX_NAME", "MAX_OBSTACLES", "MAX_VERTICES"]

#: A scene's bounds: coordinates (m), the goal heading (rad, taken modulo 2 pi), an objective weight's smallest
#: non-zero value (smaller ones leave the objective flat, and IPOPT wanders for minutes), the name's length.
MAX_COORDINATE, MAX_HEADING, MIN_WEIGHT, MAX_NAME = 1e9, 1e6, 1e-6, 200
#: The most obstacles, and vertices over all of them, a scene may have: each (body, obstacle) pair is a separating
#: line in the program (the work grows with their product; 100 boxes take a car and caravan about 30 s).
MAX_OBSTACLES, MAX_VERTICES = 500, 5000


@dataclass(frozen=True)
class Scene:
    """A planning problem: where the convoy starts, where its last axle must end, what it must miss and respect.

    Parameters
    ----------
    start : State
        The initial state (at rest by default: speeds 0); a steered tractor's takes ``s`` (or ``u``) and ``steer``.
    goal : (float, float, float)
        The last axle midpoint's ``(x, y, heading)`` at the end.
    goal_alpha : sequence of float or "free", optional
        The shape at the end (default: straight, every ``alpha_k = 0``; ``"free"``: any shape within the limits).
    obstacles : sequence of (m, 2) arrays
        Convex polygons (walls, parked vehicles) that no footprint may touch.
    limits : Limits
        Jack-knife margin, ``max_force`` (default: 0.5 times the total mass: half a unit of acceleration),
        ``max_speed``.
    max_torque : float, optional
        A torque-steered B0's ``|tau|`` bound (default: none).
    duration : float, optional
        A fixed final time (default: free).
    direction : {None, "forward", "reverse"}
        The sign of B0's speed throughout (default: free; the solver may change direction).
    articulation_weight : float
        The objective's weight on the articulation, ``integral of sum_k alpha_k^2 dt`` (rad^2 time; default 0).
    model : {"inertial", "kinematic"}
        The model a plan of this scene is made on by default (:func:`~ntrailer.plan.optimal.optimal_plan`'s
        ``model``).
    time_weight, effort_weight, smoothness : float
        The objective's weights on the final time, on the control effort ``integral of (F / F_ref)^2 + (w_2 /
        w_ref)^2 dt`` and on the controls' rates ``integral of (Fdot / F_ref)^2 + (w_2dot / w_ref)^2 dt`` (which
        keeps a plan from chattering where the problem leaves it free, e.g. steering at rest).
    guess : object, optional
        A warm start: a plan Trajectory (e.g. a flat plan, or an earlier plan of a similar scene) whose states and
        inputs are interpolated; the first mesh is then the given one (no coarse continuation) and is solved as warm.
    name : str
        What the scene is called (recorded).

    Raises
    ------
    NTrailerError
        A goal that is not three finite numbers, weights that are negative or both zero, a bad direction.

    Examples
    --------
    >>> from ntrailer import State
    >>> Scene(start=State(u=0.0, omega=0.0, alpha=[0.0]), goal=(10.0, 0.0, 0.0)).direction is None
    True
    """

    start: State
    goal: tuple[float, float, float]
    goal_alpha: Any = None
    obstacles: tuple = ()
    limits: Limits = field(default_factory=Limits)
    max_torque: float | None = None
    duration: float | None = None
    direction: str | None = None
    time_weight: float = 1.0
    effort_weight: float = 0.1
    smoothness: float = 0.1
    articulation_weight: float = 0.0
    model: str = "inertial"
    guess: Any = None
    name: str = "scene"

    def target_alpha(self, n: int) -> np.ndarray:
        """The shape the goal asks for, ``(n,)``: ``goal_alpha``, or straight where it is unset or ``"free"`` (what a
        search and a first guess aim at)."""
        return np.zeros(n) if self.goal_alpha is None or self.goal_alpha == "free" else np.asarray(self.goal_alpha,
                                                                                                  dtype=float)

    def __post_init__(self) -> None:
        if not isinstance(self.start, State):
            raise field_error("start", self.start, "a ntrailer.State")
        if isinstance(self.goal, (str, bytes)) or not hasattr(self.goal, "__len__") or len(self.goal) != 3:
            raise field_error("goal", self.goal, "(x, y, heading) of the last axle")
        x, y, h = (real(f"goal.{k}", g) for k, g in zip(("x", "y", "heading"), self.goal))
        for k, v in (("x", x), ("y", y)):
            if abs(v) > MAX_COORDINATE:
                raise field_error(f"goal.{k}", v, f"a coordinate of magnitude at most {MAX_COORDINATE:g}")
        if abs(h) > MAX_HEADING:
            raise field_error("goal.heading", h, f"an angle of magnitude at most {MAX_HEADING:g} rad (it is taken "
                              "modulo 2 pi, nearest the start's last-axle heading)")
        object.__setattr__(self, "goal", (x, y, h))
        if self.model not in ("inertial", "kinematic"):
            raise field_error("model", self.model, "'inertial' or 'kinematic' (the model planned on)")
        if self.goal_alpha is not None and not (isinstance(self.goal_alpha, str) and self.goal_alpha == "free"):
            if isinstance(self.goal_alpha, (str, bytes)) or not hasattr(self.goal_alpha, "__len__"):
                raise field_error("goal.alpha", self.goal_alpha, "a list of n shape angles (rad), or 'free'")
            object.__setattr__(self, "goal_alpha", tuple(real(f"goal.alpha[{k + 1}]", a)
                                                         for k, a in enumerate(self.goal_alpha)))
        polys = []
        for i, p in enumerate(self.obstacles):
            try:
                p = np.asarray(p, dtype=float)
            except (TypeError, ValueError):
                raise field_error(f"obstacles[{i}]", str(p)[:60], "a convex polygon: 3 or more [x, y] vertices "
                                  "(numbers)") from None
            if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3 or not np.all(np.isfinite(p)):
                raise field_error(f"obstacles[{i}]", p.tolist() if p.size < 20 else p.shape,
                                  "a convex polygon: 3 or more (x, y) vertices")
            if np.max(np.abs(p)) > MAX_COORDINATE:
                raise field_error(f"obstacles[{i}]", float(np.max(np.abs(p))),
                                  f"vertices of magnitude at most {MAX_COORDINATE:g}")
            polys.append(p)
        object.__setattr__(self, "obstacles", tuple(polys))
        if len(polys) > MAX_OBSTACLES or sum(len(p) for p in polys) > MAX_VERTICES:
            raise field_error("obstacles", f"{len(polys)} polygons, {sum(len(p) for p in polys)} vertices",
                              f"at most {MAX_OBSTACLES} polygons and {MAX_VERTICES} vertices in all (leave out those no "
                              "body can reach, or simplify them)")
        if self.max_torque is not None:
            t = real("max_torque", self.max_torque)
            if not t > 0:
                raise field_error("max_torque", t, "> 0 (a torque-steered B0's |tau| bound), or none")
            object.__setattr__(self, "max_torque", t)
        if not isinstance(self.name, str) or len(self.name) > MAX_NAME:
            raise field_error("name", f"{len(str(self.name))} characters", f"a string of at most {MAX_NAME}")
        if self.direction not in (None, "forward", "reverse"):
            raise field_error("direction", self.direction, "None (free), 'forward' or 'reverse'")
        for name in ("time_weight", "effort_weight", "smoothness", "articulation_weight"):
            w = moderate(name, getattr(self, name), lower=False)
            if not (w == 0 or MIN_WEIGHT <= w <= 1 / MIN_WEIGHT):
                raise field_error(name, getattr(self, name), f"0 or in [{MIN_WEIGHT:g}, {1 / MIN_WEIGHT:g}]")
        if self.time_weight == 0 and self.effort_weight == 0:
            raise field_error("time_weight", 0, "> 0, or effort_weight > 0 (an objective)")
        if self.duration is None and self.time_weight == 0:
            raise field_error("duration", None, "a fixed duration when the objective has no time weight")
        if self.duration is not None and not moderate("duration", self.duration) > 0:
            raise field_error("duration", self.duration, "> 0")


def check_scene(vehicle: Vehicle, sc: Scene, footprints: np.ndarray) -> None:
    """Refuse shapes of the wrong length or beyond the jack-knife limit, a torque bound for a steered tractor, a start
    already touching an obstacle or a goal inside one (exact polygons, shapely).

    Parameters
    ----------
    vehicle : Vehicle
    sc : Scene
    footprints : array, shape (n + 1, 3)

    Raises
    ------
    NTrailerError
        Naming the field (``start.alpha``, ``goal.alpha[k]``, ``max_torque``, ``obstacles[i]``, ``goal``, ``start``).

    Examples
    --------
    >>> from ntrailer import presets
    >>> car = presets.preset("car-caravan")
    >>> check_scene(car, Scene(start=State(s=0.0, steer=0.0, alpha=[0.0]), goal=(10.0, 0.0, 0.0)), car.footprints)
    """
    from shapely.geometry import Point, Polygon

    n, limit = vehicle.n, 0.5 * math.pi - sc.limits.jackknife
    for where, shape in (("start.alpha", sc.start.alpha), ("goal.alpha", sc.goal_alpha)):
        if shape is None or shape == "free":
            continue
        if len(shape) != n:
            raise field_error(where, list(shape), f"{n} shape angle(s), one per trailer")
        for k, a in enumerate(shape):
            if not abs(a) <= limit:
                raise field_error(f"{where}[{k + 1}]", a, f"within the jack-knife limit: |alpha| <= pi/2 - margin = "
                                  f"{limit:.4g} rad")
    if vehicle.steered and sc.max_torque is not None:
        raise field_error("max_torque", sc.max_torque, "none for a steered tractor (it has no yaw torque: the front "
                          "axle steers it)")

    polys = [Polygon(p) for p in sc.obstacles]
    for i, p in enumerate(polys):
        if not p.is_valid or p.area <= 0:
            raise field_error(f"obstacles[{i}]", sc.obstacles[i].tolist(), "a simple polygon of positive area")
        if Point(sc.goal[0], sc.goal[1]).within(p) or Point(sc.goal[0], sc.goal[1]).touches(p):
            raise NTrailerError(f"the goal ({sc.goal[0]:.4g}, {sc.goal[1]:.4g}) is inside obstacles[{i}]: no plan can "
                                "end there", field="goal", value=list(sc.goal), allowed="a point outside every obstacle")
    z0 = sc.start.vector(vehicle)
    n = vehicle.n
    H = np.concatenate([[z0[n + 4]], z0[n + 4] - np.cumsum(z0[2 : 2 + n])])
    ax, ay = axles(np.array(z0[n + 2]), np.array(z0[n + 3]), H, np.asarray(vehicle.drawbar),
                   hitch_offset=np.asarray(vehicle.hitch_offset))
    for k, body in enumerate(footprint_polygons(footprints, np.ravel(ax), np.ravel(ay), H)):
        for i, p in enumerate(polys):
            if Polygon(body).intersects(p):
                raise NTrailerError(f"the start is in collision: B{k}'s footprint touches obstacles[{i}]",
                                    field="start", value=f"B{k}", allowed="a start clear of every obstacle")


def nearest_goal_heading(vehicle: Vehicle, sc: Scene) -> Scene:
    """The scene with its goal heading taken modulo whole turns nearest the start's last-axle heading: a goal of 2 pi
    straight ahead is the goal of 0, not a loop (a half turn keeps the side it was given).

    Parameters
    ----------
    vehicle : Vehicle
    sc : Scene

    Returns
    -------
    Scene

    Examples
    --------
    >>> from ntrailer import presets
    >>> start = State(s=0.0, steer=0.0, alpha=[0.0])
    >>> nearest_goal_heading(presets.preset("car-caravan"), Scene(start=start, goal=(10.0, 0.0, 2 * math.pi))).goal
    (10.0, 0.0, 0.0)
    """
    last = float(sc.start.theta) - float(np.sum(sc.start.alpha))
    gx, gy, gh = sc.goal
    turns = round((gh - last) / (2 * math.pi))  # whole turns only: a half turn (a u-turn's pi) keeps its side
    return sc if turns == 0 else dataclasses.replace(sc, goal=(gx, gy, gh - 2 * math.pi * turns))


# -- built-in scenes, sized from the vehicle ---------------------------------------------------------------------
def _size(vehicle: Vehicle, footprints: Any) -> tuple[np.ndarray, float, float, float]:
    """``(footprints, length, width, turning radius)`` of the convoy: its footprints (given, or the default), their
    span, the widest body, and the tractor's tightest turn (``L / tan(steer_max)``, or two drawbars for a
    torque-steered B0): what every built-in scene is sized from."""
    footprints = vehicle.footprints if footprints is None else np.asarray(footprints, float)
    length = float(footprints[0, 0] + sum(vehicle.drawbar) + sum(vehicle.hitch_offset) + footprints[-1, 1])
    width = float(np.max(footprints[:, 2]))
    radius = model(vehicle).turning_radius()
    return footprints, length, width, radius


def _rest(vehicle: Vehicle, x: float, y: float, theta: float) -> State:
    return model(vehicle).state([0.0, 0.0, *[0.0] * vehicle.n, x, y, theta])


def _box(x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def _bay(fp: np.ndarray, length: float, width: float, side: float) -> tuple[tuple, tuple]:
    """A bay at right angles to the road, two widths wide and a convoy length deep, opening upwards from ``y = 0``:
    the goal deep in it (the last axle facing out, +y) and its sides (``side`` thick) and back (half a width)."""
    bay_w, depth, back = 2.0 * width, max(length, 2 * width), 0.5 * width
    goal = (0.0, -depth + fp[-1, 1] + 0.5 * width, math.pi / 2)
    return goal, (_box(-bay_w / 2 - side, -bay_w / 2, -depth - back, 0.0), _box(bay_w / 2, bay_w / 2 + side, -depth - back, 0.0),
                  _box(-bay_w / 2, bay_w / 2, -depth - back, -depth))


def reverse_into_bay_scene(vehicle: Vehicle, footprints: Any = None, **limits: Any) -> Scene:
    """Back the last body into a bay at right angles to the road, between two walls.

    The convoy starts straight on the road (along +x), its last axle two turning radii past the bay's mouth;
    the bay, two widths wide and a convoy length deep, opens downwards from the road's edge; its side walls
    and the back wall are obstacles. Sized from the vehicle (length, width, turning radius). The direction is
    left free: the solver may pull forward to line up before backing in.

    Parameters
    ----------
    vehicle : Vehicle
    footprints : array, optional
    **limits
        ``margin``, ``max_force``, ``max_speed`` for :class:`~ntrailer.plan.limits.Limits`.

    Returns
    -------
    Scene

    Examples
    --------
    >>> from ntrailer import presets
    >>> sc = reverse_into_bay_scene(presets.preset("general-2trailer"))
    >>> len(sc.obstacles), sc.goal[2]
    (3, 1.5707963267948966)
    """
    fp, length, width, radius = _size(vehicle, footprints)
    reach = sum(vehicle.drawbar) + sum(vehicle.hitch_offset)
    lane = width  # the road's half width beside the bay's mouth
    # B0's axle on the road, the last axle radius + width past the bay's centre line
    start = _rest(vehicle, 2 * radius + width + reach, lane, 0.0)
    goal, obstacles = _bay(fp, length, width, 0.5 * width)  # its side walls and back wall
    return Scene(start=start, goal=goal, obstacles=obstacles, limits=Limits(**_limits(vehicle, limits)),
                 name="reverse-into-bay")  # the direction is free: the solver may pull forward to line up


def parallel_park_scene(vehicle: Vehicle, footprints: Any = None, **limits: Any) -> Scene:
    """Park alongside the kerb between two parked vehicles, backing in (a direction change allowed).

    Parameters
    ----------
    vehicle : Vehicle
    footprints : array, optional
    **limits
        As for :func:`reverse_into_bay_scene`.

    Returns
    -------
    Scene

    Examples
    --------
    >>> from ntrailer import presets
    >>> len(parallel_park_scene(presets.preset("car-caravan")).obstacles)
    2
    """
    fp, length, width, radius = _size(vehicle, footprints)
    gap = 1.6 * length
    reach = sum(vehicle.drawbar) + sum(vehicle.hitch_offset)
    # the slot: y in [0, width], x in [0, gap]; parked vehicles before and after it
    goal_last = fp[-1, 1] + 0.1 * length
    goal = (goal_last, 0.5 * width + 0.1 * width, 0.0)
    start = _rest(vehicle, gap + reach + 0.5 * length, 2.2 * width, 0.0)
    obstacles = (_box(-length, 0.0, 0.05 * width, 1.05 * width), _box(gap, gap + length, 0.05 * width, 1.05 * width))
    return Scene(start=start, goal=goal, obstacles=obstacles, limits=Limits(**_limits(vehicle, limits)),
                 name="parallel-park")


def three_point_turn_scene(vehicle: Vehicle, footprints: Any = None, **limits: Any) -> Scene:
    """Turn round on a road too narrow to turn in one sweep (its edges are walls): forward, back, forward.

    Parameters
    ----------
    vehicle : Vehicle
    footprints : array, optional
    **limits
        As for :func:`reverse_into_bay_scene`.

    Returns
    -------
    Scene

    Examples
    --------
    >>> from ntrailer import presets
    >>> three_point_turn_scene(presets.preset("car-caravan")).goal[2] == np.pi
    True
    """
    fp, length, width, radius = _size(vehicle, footprints)
    road = 1.6 * radius + width  # narrower than a U-turn needs (2 radius + width)
    reach = sum(vehicle.drawbar) + sum(vehicle.hitch_offset)
    start = _rest(vehicle, reach, -road / 2 + 0.75 * width, 0.0)
    goal = (reach, road / 2 - 0.75 * width, math.pi)
    span = 4 * length
    obstacles = (_box(-span, span, -road / 2 - width, -road / 2), _box(-span, span, road / 2, road / 2 + width))
    return Scene(start=start, goal=goal, obstacles=obstacles, limits=Limits(**_limits(vehicle, limits)),
                 name="three-point-turn")


def loading_dock_scene(vehicle: Vehicle, footprints: Any = None, **limits: Any) -> Scene:
    """Back straight-on to a loading dock: the dock a wall across the yard, the last body's rear at it.

    Parameters
    ----------
    vehicle : Vehicle
    footprints : array, optional
    **limits
        As for :func:`reverse_into_bay_scene`.

    Returns
    -------
    Scene

    Examples
    --------
    >>> from ntrailer import presets
    >>> loading_dock_scene(presets.preset("tractor-semitrailer")).direction
    'reverse'
    """
    fp, length, width, radius = _size(vehicle, footprints)
    reach = sum(vehicle.drawbar) + sum(vehicle.hitch_offset)
    start = _rest(vehicle, 1.5 * length + reach, 1.5 * width, 0.0)
    goal = (fp[-1, 1] + 0.6 * width, 0.0, 0.0)  # the discs covering a footprint reach about half a width past it
    obstacles = (_box(-width, 0.0, -3 * width, 3 * width),)
    return Scene(start=start, goal=goal, obstacles=obstacles, limits=Limits(**_limits(vehicle, limits)),
                 direction="reverse", name="loading-dock")


def yard_scene(vehicle: Vehicle, footprints: Any = None, **limits: Any) -> Scene:
    """Cross a yard round a building, then back the last body into a dock bay between two parked trailers.

    The convoy starts straight on the far side of a building (a box a convoy length either side of the bay's centre
    line) that stands between it and the bay: no straight way leads from start to goal, so the optimal plan needs the
    search's path (:mod:`ntrailer.plan.pipeline`). The bay is as :func:`reverse_into_bay_scene`'s, its sides two
    parked trailers (boxes a width wide and a convoy length long) and its back a fence.

    Parameters
    ----------
    vehicle : Vehicle
    footprints : array, optional
    **limits
        As for :func:`reverse_into_bay_scene`.

    Returns
    -------
    Scene

    Examples
    --------
    >>> from ntrailer import presets
    >>> sc = yard_scene(presets.preset("car-caravan"))
    >>> len(sc.obstacles), sc.goal[2]
    (4, 1.5707963267948966)
    """
    fp, length, width, radius = _size(vehicle, footprints)
    reach = sum(vehicle.drawbar) + sum(vehicle.hitch_offset)
    goal, bay = _bay(fp, length, width, width)  # its sides two parked trailers, a width wide; its back a fence
    y0 = 2 * radius + 2 * width  # the building's near side: room to turn in front of the bay
    y1 = y0 + 2 * width
    start = _rest(vehicle, reach, y1 + radius + width, 0.0)  # on the far side, heading along +x
    obstacles = bay + (_box(-length, length, y0, y1),)  # the building
    return Scene(start=start, goal=goal, obstacles=obstacles, limits=Limits(**_limits(vehicle, limits)), name="yard")


def _limits(vehicle: Vehicle, given: dict) -> dict:
    unknown = set(given) - {"margin", "max_force", "max_speed", "steer_reserve", "friction"}
    if unknown:
        raise field_error(sorted(unknown)[0], given[sorted(unknown)[0]],
                          "margin, max_force, max_speed, steer_reserve or friction")
    margin = given.get("margin")
    out = {"jackknife": JACKKNIFE_MARGIN if margin is None else margin}  # an explicit 0 stays 0
    for k in ("max_force", "max_speed", "steer_reserve", "friction"):
        if given.get(k) is not None:
            out[k] = given[k]
    return out


#: The built-in scenes by name, each sized from the vehicle.
SCENES = registry.own("scene", __name__, globals())


def scene(name: str, vehicle: Vehicle, **kwargs: Any) -> Scene:
    """The built-in scene ``name`` (:data:`SCENES`) for ``vehicle``.

    Parameters
    ----------
    name : str
    vehicle : Vehicle
    **kwargs
        ``footprints`` and the limits (``margin``, ``max_force``, ``max_speed``, ``steer_reserve``, ``friction``).

    Returns
    -------
    Scene

    Raises
    ------
    NTrailerError
        An unknown name.

    Examples
    --------
    >>> from ntrailer import presets
    >>> scene("loading-dock", presets.preset("car-caravan")).name
    'loading-dock'
    """
    if name not in SCENES:
        raise field_error("scene", name, f"one of {sorted(SCENES)}")
    return SCENES[name](vehicle, **kwargs)


#: A scene file's tables and keys (``ntrailer plan --method optimal --scene-file``).
SCENE_KEYS = {"start": ("x", "y", "theta", "alpha", "s", "u", "steer"), "goal": ("x", "y", "heading", "alpha"),
              "limits": ("margin", "max_force", "max_speed", "max_torque", "steer_reserve", "clearance", "friction"),
              "objective": ("time_weight", "effort_weight", "smoothness", "articulation_weight", "duration",
                            "direction", "model"),
              "obstacles": None, "name": None}


def load_scene(path: Any, vehicle: Vehicle) -> Scene:
    """A :class:`~ntrailer.plan.scenes.Scene` from a TOML file: ``[start]`` (B0's pose and the shape, at rest unless a speed is given),
    ``[goal]`` (the last axle's ``x``, ``y``, ``heading``, and the shape), ``[[obstacles]]`` (each ``vertices =
    [[x, y], ...]``, a convex polygon), ``[limits]`` and ``[objective]``; ``examples/scene-dock.toml`` is one.

    Parameters
    ----------
    path : str or os.PathLike
    vehicle : Vehicle
        The convoy the scene is for (its ``n`` sizes the shapes).

    Returns
    -------
    Scene

    Raises
    ------
    NTrailerError
        An unreadable file, an unknown table or key, a missing goal, or a value out of range (named).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ntrailer import Vehicle
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = f.write_text('[goal]\\nx = 5.0\\ny = 0.0\\nheading = 0.0\\n[[obstacles]]\\nvertices = [[2, 1], [3, 1], [3, 2]]\\n')
    >>> sc = load_scene(f, Vehicle(mass=[1.0], inertia=[0.5]))
    >>> sc.goal, len(sc.obstacles)
    ((5.0, 0.0, 0.0), 1)
    """
    data = read_toml(path, "scene")
    unknown = [k for k in data if k not in SCENE_KEYS]
    if unknown:
        raise NTrailerError(f"unknown table(s) {unknown} in the scene {str(path)!r}; allowed: {list(SCENE_KEYS)}",
                            field=str(unknown[0]), value=unknown[0], allowed=", ".join(SCENE_KEYS))
    tables = {k: check_keys(k, data.get(k, {}) or {}, keys) for k, keys in SCENE_KEYS.items() if keys}
    if not {"x", "y", "heading"} <= set(tables["goal"]):
        raise NTrailerError("the scene's [goal] needs x, y and heading (the last axle's pose at the end)",
                            field="goal", value=sorted(tables["goal"]), allowed="x, y, heading")
    st = dict(tables["start"])
    alpha = st.pop("alpha", [0.0] * vehicle.n)
    pose = {k: st.pop(k, 0.0) for k in ("x", "y", "theta")}
    if "u" in st and "s" in st:
        raise NTrailerError("the scene's [start] gives both s and u; give one (a steered tractor's front-wheel speed s, "
                            "or its rear-axle speed u)", field="start.u", value=st["u"], allowed="s or u, not both")
    if vehicle.steered:
        speed = {"u": st["u"]} if "u" in st else {"s": st.get("s", 0.0)}
        start = State(**speed, steer=st.get("steer", 0.0), alpha=alpha, **pose)
    else:
        start = State(u=st.get("u", 0.0), omega=0.0, alpha=alpha, **pose)
    obstacles = []
    for i, o in enumerate(data.get("obstacles", []) or []):
        if not isinstance(o, dict) or set(o) != {"vertices"}:
            raise field_error(f"obstacles[{i}]", o, "a table with `vertices = [[x, y], ...]`")
        obstacles.append(o["vertices"])
    lim = tables["limits"]
    limits = Limits(jackknife=lim.get("margin", JACKKNIFE_MARGIN), max_force=lim.get("max_force"),
                    max_speed=lim.get("max_speed"), steer_reserve=lim.get("steer_reserve", 0.0),
                    clearance=lim.get("clearance", 0.0), friction=lim.get("friction"))
    g = tables["goal"]
    return Scene(start=start, goal=(g["x"], g["y"], g["heading"]), goal_alpha=g.get("alpha"),
                 obstacles=tuple(obstacles), limits=limits, max_torque=lim.get("max_torque"),
                 name=str(data.get("name", "scene")), **tables["objective"])
