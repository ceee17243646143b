"""CommonRoad scenarios as planning scenes, and plans as CommonRoad trajectories (the extra ``[commonroad]``).

CommonRoad (commonroad-io) is where planning researchers keep their benchmark scenarios. :func:`read_scenario`
turns a scenario file (2020a XML) and one of its planning problems into a :class:`~ntrailer.plan.scenes.Scene`:

* **obstacles**: every static obstacle's occupancy as a polygon (a non-convex one as its convex hull, which covers
  it; a circle as the regular 16-gon around it);
* **walls**: the boundary of the drivable area -- the union of every lanelet -- as thin convex walls just outside
  it, one per edge of the simplified boundary (its ends included: the map ends there);
* **start**: the planning problem's initial state -- its position is B0's rear-axle midpoint (``reference=
  "rear-axle"``, ntrailer's pose) or the centre of B0's footprint (``"centre"``), its orientation B0's heading,
  its velocity B0's speed; the trailers straight behind;
* **goal**: the first goal state's position region (its centre) and orientation interval (its middle), for the
  last body (ntrailer's goal: the last axle, or with ``"centre"`` the last footprint's centre). Goal times are
  not used (the plan's duration is its own). Dynamic obstacles are not part of a static scene: they are left out,
  with a warning that counts them (:func:`scenario_summary` counts them too).

:func:`write_plan` writes a plan (any ntrailer Trajectory with axles and headings) as one CommonRoad dynamic
obstacle per body -- its footprint rectangle, whose origin is the body's axle midpoint, and its trajectory sampled
at the scenario's time step -- into a copy of the scenario it was planned in, or into a new one.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import NTrailerError, field_error
from ..io import atomic_path
from ..model import model
from ..parsing import read_bytes
from ..schema import vehicle_of
from ..vehicle import Vehicle
from .limits import Limits
from .scenes import MAX_OBSTACLES, Scene

__all__ = ["read_scenario", "write_plan", "scenario_summary", "MAX_FILE_BYTES", "WALL_THICKNESS", "REFERENCES"]

#: The largest scenario file read (bytes).
MAX_FILE_BYTES = 64 << 20
#: How thick the walls along the drivable area's boundary are (m), and how far that boundary is simplified (m).
WALL_THICKNESS, BOUNDARY_TOLERANCE = 0.5, 0.05
#: What a planning problem's positions locate.
REFERENCES = ("rear-axle", "centre")


def _open(path):
    read_bytes(path, "scene_file", MAX_FILE_BYTES, "a CommonRoad scenario (XML)")  # exists, regular, bounded
    from commonroad.common.file_reader import CommonRoadFileReader

    try:
        return CommonRoadFileReader(str(path)).open()
    except Exception as exc:  # commonroad-io raises many kinds for a malformed file
        raise NTrailerError(f"`scene_file` {str(path)!r} is not a CommonRoad 2020a scenario that commonroad-io reads "
                            f"({type(exc).__name__}: {exc})"[:400], field="scene_file", value=str(path)) from None


def _polygon(occupancy) -> np.ndarray:
    """Corners ``(m, 2)`` of a convex polygon that covers an occupancy."""
    import shapely
    from commonroad.geometry.occupancy.circle_occupancy import CircleOccupancy

    if isinstance(occupancy, CircleOccupancy):
        c, r = occupancy.circle_center, occupancy.radius / math.cos(math.pi / 16)
        a = np.arange(16) * (2 * math.pi / 16)
        return np.column_stack([c.x + r * np.cos(a), c.y + r * np.sin(a)])
    hull = shapely.convex_hull(occupancy.shapely_object)
    return np.asarray(hull.exterior.coords)[:-1]


def _walls(lanelets, thickness: float) -> list[np.ndarray]:
    """Thin convex walls just outside the union of the lanelets, one per edge of its simplified boundary: each
    ring oriented with the drivable area on its left, a wall is the edge pushed ``thickness`` to its right."""
    import shapely

    if not lanelets:
        return []
    area = shapely.union_all([ln.polygon.shapely_object.buffer(1e-6) for ln in lanelets])
    out = []
    for part in getattr(area, "geoms", [area]):
        part = shapely.geometry.polygon.orient(part.simplify(BOUNDARY_TOLERANCE), 1.0)
        for ring in (part.exterior, *part.interiors):
            pts = np.asarray(ring.coords)
            for p, q in zip(pts[:-1], pts[1:]):
                d = q - p
                length = float(np.hypot(*d))
                if length < 1e-9:
                    continue
                right = np.array([d[1], -d[0]]) / length * thickness
                out.append(np.array([p, q, q + right, p + right]))
    return out


def _problem(problems, planning_problem):
    pps = problems.planning_problem_dict
    if not pps:
        raise NTrailerError("the scenario has no planning problem (no start and goal)", field="planning_problem")
    if planning_problem is None:
        return pps[min(pps)]
    if planning_problem not in pps:
        raise field_error("planning_problem", planning_problem, f"one of the scenario's ids {sorted(pps)}")
    return pps[planning_problem]


def scenario_summary(path: str | os.PathLike[str]) -> dict[str, Any]:
    """What a scenario file holds: its id, time step, lanelets, static and dynamic obstacles, planning problems.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict

    Raises
    ------
    NTrailerError
        A file that cannot be read as a CommonRoad scenario.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ntrailer import State, presets, simulate
    >>> car = presets.preset("car-caravan")
    >>> run = simulate(car, State(s=1.0, steer=0.1, alpha=[0.0]), 2.0, dt=0.1)
    >>> out = write_plan(run, pathlib.Path(tempfile.mkdtemp()) / "run.xml")
    >>> scenario_summary(out)["dynamic_obstacles"]    # the car and the caravan
    2
    """
    scenario, problems = _open(path)
    return {"id": str(scenario.scenario_id), "dt": float(scenario.dt), "lanelets": len(scenario.lanelet_network.lanelets),
            "static_obstacles": len(scenario.static_obstacles), "dynamic_obstacles": len(scenario.dynamic_obstacles),
            "planning_problems": sorted(problems.planning_problem_dict)}


def read_scenario(path: str | os.PathLike[str], vehicle: Vehicle, *, planning_problem: int | None = None,
                  walls: bool = True, reference: str = "rear-axle", limits: Limits | None = None,
                  **objective: Any) -> Scene:
    """A planning :class:`~ntrailer.plan.scenes.Scene` from a CommonRoad scenario file (see the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        A CommonRoad 2020a XML file (at most :data:`MAX_FILE_BYTES`).
    vehicle : Vehicle
        The convoy that plans in it (its ``n`` and footprints).
    planning_problem : int, optional
        Which planning problem (default: the lowest id).
    walls : bool
        The drivable area's boundary as walls (default True).
    reference : {"rear-axle", "centre"}
        What the planning problem's positions locate (:data:`REFERENCES`).
    limits : Limits, optional
        The plan's limits (default :class:`~ntrailer.plan.limits.Limits`).
    **objective
        ``time_weight``, ``effort_weight``, ``smoothness``, ``duration``, ``direction`` for the Scene.

    Returns
    -------
    Scene

    Raises
    ------
    NTrailerError
        An unreadable file, no or an unknown planning problem, a goal without a position region or an orientation,
        a bad ``reference``, more than :data:`ntrailer.plan.scenes.MAX_OBSTACLES` obstacles and walls.

    Examples
    --------
    A road 8 m wide and a planning problem, written by commonroad-io itself:

    >>> import pathlib, tempfile, numpy as np, shapely
    >>> from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    >>> from commonroad.common.util import AngleInterval, FileFormat, Interval
    >>> from commonroad.geometry.occupancy.rect_occupancy import RectOccupancy
    >>> from commonroad.planning.goal import GoalRegion
    >>> from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
    >>> from commonroad.scenario.lanelet import Lanelet
    >>> from commonroad.scenario.scenario import Scenario, Tag
    >>> from commonroad.scenario.state import CustomState, InitialState
    >>> sc = Scenario(dt=0.1)
    >>> left, right = np.array([[-10.0, 4.0], [50.0, 4.0]]), np.array([[-10.0, -4.0], [50.0, -4.0]])
    >>> sc.add_objects(Lanelet(left, (left + right) / 2, right, 1))
    >>> start = InitialState(time_step=0, position=np.array([0.0, 0.0]), orientation=0.0, velocity=0.0,
    ...                      yaw_rate=0.0, slip_angle=0.0, acceleration=0.0)
    >>> goal = CustomState(time_step=Interval(0, 500), position=RectOccupancy(shapely.Point(30.0, 0.0), 2.0, 1.0, 0.0),
    ...                    orientation=AngleInterval(-0.1, 0.1))
    >>> problems = PlanningProblemSet([PlanningProblem(2, start, GoalRegion([goal]))])
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "road.xml"
    >>> CommonRoadFileWriter(sc, problems, author="-", affiliation="-", source="-", tags={Tag.URBAN},
    ...                      file_format=FileFormat.XML).write_to_file(str(path), OverwriteExistingFile.ALWAYS)
    >>> from ntrailer import presets
    >>> scene = read_scenario(path, presets.preset("car-caravan"))
    >>> len(scene.obstacles), scene.goal      # the road's four edges as walls; the caravan's axle at the goal
    (4, (30.0, 0.0, 0.0))
    """
    if reference not in REFERENCES:
        raise field_error("reference", reference, f"one of {list(REFERENCES)}")
    scenario, problems = _open(path)
    pp = _problem(problems, planning_problem)
    if scenario.dynamic_obstacles:  # said, not dropped in silence (the command line shows it as a warning line)
        warnings.warn(f"{len(scenario.dynamic_obstacles)} dynamic obstacle(s) of the scenario are not part of the "
                      "(static) scene", UserWarning, stacklevel=2)
    obstacles = [_polygon(o.occupancy_at_time(o.initial_state.time_step)) for o in scenario.static_obstacles]
    if walls:
        obstacles += _walls(scenario.lanelet_network.lanelets, WALL_THICKNESS)
    if len(obstacles) > MAX_OBSTACLES:
        raise NTrailerError(f"the scenario gives {len(obstacles)} obstacles and walls; the limit is {MAX_OBSTACLES} "
                            "(crop the map, or read it with walls=False)", field="scene_file", value=len(obstacles),
                            allowed=f"at most {MAX_OBSTACLES}")
    fp = np.asarray(vehicle.footprints, dtype=float)
    init = pp.initial_state
    if init.position is None or init.orientation is None:
        raise NTrailerError("the planning problem's initial state needs a position and an orientation",
                            field="planning_problem.initial_state", value=None)
    theta = float(init.orientation)
    x, y = (float(v) for v in np.asarray(init.position, dtype=float)[:2])
    if reference == "centre":  # the footprint's centre lies (front - rear) / 2 ahead of the axle
        shift = 0.5 * (fp[0, 0] - fp[0, 1])
        x, y = x - shift * math.cos(theta), y - shift * math.sin(theta)
    speed = float(init.velocity or 0.0)
    pose = dict(alpha=[0.0] * vehicle.n, x=x, y=y, theta=theta)
    start = model(vehicle).state([speed, 0.0, *pose["alpha"], x, y, theta])  # straight ahead: s = u
    goal_state = pp.goal.state_list[0]
    where, heading = getattr(goal_state, "position", None), getattr(goal_state, "orientation", None)
    if where is None or heading is None:
        raise NTrailerError("the goal state needs a position region and an orientation interval (the last body's "
                            "pose at the end)", field="planning_problem.goal", value=None)
    c = where.center if hasattr(where, "center") else where
    gx, gy = (float(c.x), float(c.y)) if hasattr(c, "x") else (float(c[0]), float(c[1]))
    gh = float(0.5 * (heading.start + heading.end)) if hasattr(heading, "start") else float(heading)
    if reference == "centre":
        shift = 0.5 * (fp[-1, 0] - fp[-1, 1])
        gx, gy = gx - shift * math.cos(gh), gy - shift * math.sin(gh)
    return Scene(start=start, goal=(gx, gy, gh), obstacles=tuple(obstacles), limits=limits or Limits(),
                 name=f"commonroad:{scenario.scenario_id}", **objective)


def write_plan(ds, path: str | os.PathLike[str], *, scenario: str | os.PathLike[str] | None = None,
               dt: float | None = None, overwrite: bool = False) -> Path:
    """Write a plan as CommonRoad dynamic obstacles, one per body (see the module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        A plan or any Trajectory with ``axle_x``, ``axle_y`` and ``heading`` per body.
    path : str or os.PathLike
        The ``.xml`` file to write (through a temporary file, then renamed).
    scenario : str or os.PathLike, optional
        The scenario it was planned in: the bodies are added to a copy of it (its planning problems kept).
        Default: a new scenario holding only the bodies.
    dt : float, optional
        The time step (s) of the trajectories (default: the scenario's, else 0.1).
    overwrite : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    NTrailerError
        A Trajectory without axles and headings, a ``dt`` that is not > 0, an unreadable scenario, an existing
        file without ``overwrite``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from commonroad.common.file_reader import CommonRoadFileReader
    >>> from ntrailer import State, presets, simulate
    >>> run = simulate(presets.preset("car-caravan"), State(s=1.0, steer=0.1, alpha=[0.0]), 2.0, dt=0.1)
    >>> out = write_plan(run, pathlib.Path(tempfile.mkdtemp()) / "run.xml")
    >>> scenario, _ = CommonRoadFileReader(str(out)).open()
    >>> [len(o.prediction.trajectory.state_list) for o in scenario.dynamic_obstacles]   # 0.1 s steps after t = 0
    [20, 20]
    """
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.common.util import FileFormat
    from commonroad.geometry.obstacle_shapes.rect_obstacle_shape import RectObstacleShape
    from commonroad.planning.planning_problem import PlanningProblemSet
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType
    from commonroad.scenario.scenario import Scenario, Tag
    from commonroad.scenario.state import CustomState, InitialState
    from commonroad.scenario.trajectory import Trajectory

    for name in ("axle_x", "axle_y", "heading"):
        if name not in ds:
            raise field_error("ds", f"no {name}", "a Trajectory with axle_x, axle_y and heading per body")
    path = Path(path)
    if scenario is not None:
        sc, problems = _open(scenario)
    else:
        sc, problems = Scenario(dt=0.1 if dt is None else float(dt)), PlanningProblemSet()
    step = float(sc.dt if dt is None else dt)
    if not (math.isfinite(step) and step > 0):
        raise field_error("dt", dt, "> 0 (s)")
    vehicle = vehicle_of(ds)
    fp = np.asarray(vehicle.footprints, dtype=float)
    t = np.asarray(ds.time.values, dtype=float)
    grid = t[0] + step * np.arange(int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1)
    kind = ObstacleType.TRUCK if sum(vehicle.mass) > 3500.0 else ObstacleType.CAR  # the EU's 3.5 t line
    for k in range(vehicle.n + 1):
        x = np.interp(grid, t, ds.axle_x.values[:, k])
        y = np.interp(grid, t, ds.axle_y.values[:, k])
        h = np.interp(grid, t, np.unwrap(ds.heading.values[:, k]))
        # the axle's signed speed along its heading (negative while reversing)
        v = (np.gradient(x, step) * np.cos(h) + np.gradient(y, step) * np.sin(h)) if len(grid) > 1 else np.zeros(1)
        f, r, w = fp[k]
        shape = RectObstacleShape(width=float(w), length=float(f + r), origin_x_shift=float(0.5 * (r - f)))
        states = [CustomState(time_step=i, position=np.array([x[i], y[i]]), orientation=float(h[i]),
                              velocity=float(v[i])) for i in range(len(grid))]
        first = InitialState(time_step=0, position=states[0].position, orientation=states[0].orientation,
                             velocity=states[0].velocity, yaw_rate=0.0, slip_angle=0.0, acceleration=0.0)
        prediction = TrajectoryPrediction(Trajectory(1, states[1:]), shape) if len(states) > 1 else None
        sc.add_objects(DynamicObstacle(sc.generate_object_id(), kind, shape, first, prediction))
    writer = CommonRoadFileWriter(sc, problems, author="ntrailer", affiliation="ntrailer",
                                  source=f"ntrailer plan: {vehicle.n} trailer(s), body 0 first",
                                  tags=sc.tags or {Tag.SIMULATED}, file_format=FileFormat.XML)
    with atomic_path(path, overwrite=overwrite, field="out") as tmp, contextlib.redirect_stdout(io.StringIO()):
        writer.write_to_file(str(tmp), OverwriteExistingFile.ALWAYS)  # (it prints "Replace file" over the temporary)
    return path
