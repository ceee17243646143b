"""CommonRoad: a scenario written here with commonroad-io's own writer becomes a planning scene (obstacles, the road's
edges as walls, start and goal), a plan goes through it clear of every obstacle (exact rectangles, shapely), and the
plan written back as CommonRoad trajectories is read back by commonroad-io body by body."""

import json
import math

import numpy as np
import pytest

pytest.importorskip("commonroad")

import shapely  # noqa: E402

from ntrailer import presets  # noqa: E402
from ntrailer.errors import NTrailerError  # noqa: E402
from ntrailer.plan.commonroad import read_scenario, scenario_summary, write_plan  # noqa: E402
from ntrailer.plan.optimal import footprint_polygons, optimal_plan  # noqa: E402

ROAD = (-12.0, 56.0, -4.0, 4.0)  # the road's x range and edges (m)
PARKED = (15.0, 2.2, 4.4, 1.8)  # a parked car: centre x, y, length, width (m)
GOAL = (44.0, 1.8)  # the last axle's goal (m), heading 0: a lane change past the parked car


def write_scenario(path, *, goal_orientation=True):
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.common.util import AngleInterval, FileFormat, Interval
    from commonroad.geometry.obstacle_shapes.rect_obstacle_shape import RectObstacleShape
    from commonroad.geometry.occupancy.rect_occupancy import RectOccupancy
    from commonroad.planning.goal import GoalRegion
    from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
    from commonroad.scenario.lanelet import Lanelet
    from commonroad.scenario.obstacle import ObstacleType, StaticObstacle
    from commonroad.scenario.scenario import Scenario, Tag
    from commonroad.scenario.state import CustomState, InitialState

    x0, x1, y0, y1 = ROAD
    sc = Scenario(dt=0.1)
    x = np.linspace(x0, x1, 7)
    for k, (lo, hi) in enumerate([(y0, 0.0), (0.0, y1)]):  # two lanes side by side: their shared edge is no wall
        left, right = np.column_stack([x, np.full_like(x, hi)]), np.column_stack([x, np.full_like(x, lo)])
        sc.add_objects(Lanelet(left, 0.5 * (left + right), right, 100 + k))
    cx, cy, length, width = PARKED
    rest = dict(velocity=0.0, yaw_rate=0.0, slip_angle=0.0, acceleration=0.0)
    sc.add_objects(StaticObstacle(sc.generate_object_id(), ObstacleType.PARKED_VEHICLE,
                                  RectObstacleShape(width=width, length=length),
                                  InitialState(time_step=0, position=np.array([cx, cy]), orientation=0.0, **rest)))
    start = InitialState(time_step=0, position=np.array([0.0, -1.8]), orientation=0.0, **rest)
    goal = CustomState(time_step=Interval(0, 600), position=RectOccupancy(shapely.Point(*GOAL), 2.0, 1.0, 0.0),
                       **({"orientation": AngleInterval(-0.1, 0.1)} if goal_orientation else {}))
    problems = PlanningProblemSet([PlanningProblem(sc.generate_object_id(), start, GoalRegion([goal]))])
    CommonRoadFileWriter(sc, problems, author="ntrailer tests", affiliation="-", source="-", tags={Tag.URBAN},
                         file_format=FileFormat.XML).write_to_file(str(path), OverwriteExistingFile.ALWAYS)
    return path


@pytest.fixture(scope="module")
def car():
    return presets.preset("car-caravan")


@pytest.fixture(scope="module")
def planned(tmp_path_factory, car):
    path = write_scenario(tmp_path_factory.mktemp("cr") / "road.xml")
    scene = read_scenario(path, car)
    return path, scene, optimal_plan(car, scene)


def test_the_scene_has_the_obstacle_the_road_s_outer_edges_and_the_problem_s_poses(tmp_path, car):
    path = write_scenario(tmp_path / "road.xml")
    scene = read_scenario(path, car)
    assert scenario_summary(path)["static_obstacles"] == 1
    cx, cy, length, width = PARKED
    parked = shapely.Polygon(scene.obstacles[0])
    assert parked.symmetric_difference(shapely.box(cx - length / 2, cy - width / 2, cx + length / 2, cy + width / 2)).area < 1e-9
    walls = shapely.union_all([shapely.Polygon(w) for w in scene.obstacles[1:]])
    x0, x1, y0, y1 = ROAD
    road = shapely.box(x0, y0, x1, y1)
    assert walls.intersection(road.buffer(-1e-3)).area < 1e-9  # no wall inside the road (none between the lanes)
    # a band 0.25 m wide outside every edge is walled; only its four corner squares are not (no body reaches
    # them: from the road they open at a single point)
    ring = road.buffer(0.25, join_style="mitre").difference(road)
    assert ring.difference(walls).area == pytest.approx(4 * 0.25**2, abs=1e-3)  # (lanelets merged at 1e-6 m)
    assert scene.start.x == 0.0 and scene.start.y == -1.8 and scene.start.theta == 0.0
    assert scene.goal == pytest.approx((*GOAL, 0.0))


def test_the_centre_reference_moves_start_and_goal_to_the_axles(tmp_path, car):
    scene = read_scenario(write_scenario(tmp_path / "road.xml"), car, reference="centre")
    f, r, _ = car.footprints[0]
    assert scene.start.x == pytest.approx(-(f - r) / 2)  # B0's footprint centre at x = 0
    f, r, _ = car.footprints[-1]
    assert scene.goal[0] == pytest.approx(GOAL[0] - (f - r) / 2)


def test_a_plan_through_the_scenario_is_clear_of_every_obstacle_and_ends_in_the_goal(planned, car):
    path, scene, ds = planned
    assert json.loads(ds.attrs["feasibility"])["feasible"]
    n = car.n
    end = (float(ds.axle_x[-1, n]), float(ds.axle_y[-1, n]), float(ds.heading[-1, n]))
    assert math.hypot(end[0] - GOAL[0], end[1] - GOAL[1]) < 1e-3 and abs(end[2]) < 1e-3
    # every body's exact rectangle on a resampling 10 times finer than the saved samples, against every obstacle
    t = ds.time.values
    fine = np.linspace(t[0], t[-1], 10 * len(t))
    world = shapely.union_all([shapely.Polygon(o) for o in scene.obstacles])
    heading = np.unwrap(ds.heading.values, axis=0)
    for tk in fine:
        ax = [np.interp(tk, t, ds.axle_x.values[:, k]) for k in range(n + 1)]
        ay = [np.interp(tk, t, ds.axle_y.values[:, k]) for k in range(n + 1)]
        hh = [np.interp(tk, t, heading[:, k]) for k in range(n + 1)]
        for corners in footprint_polygons(car.footprints, np.array(ax), np.array(ay), np.array(hh)):
            assert not shapely.Polygon(corners).intersects(world), f"a body touches an obstacle at t = {tk:.3f}"


def test_the_plan_written_as_commonroad_trajectories_reads_back_body_by_body(planned, tmp_path):
    from commonroad.common.file_reader import CommonRoadFileReader

    path, scene, ds = planned
    out = write_plan(ds, tmp_path / "plan.xml", scenario=path)
    sc, problems = CommonRoadFileReader(str(out)).open()
    assert len(sc.static_obstacles) == 1 and len(problems.planning_problem_dict) == 1  # the scenario is kept
    bodies = sorted(sc.dynamic_obstacles, key=lambda o: o.obstacle_id)
    assert len(bodies) == ds.sizes["body"]
    t = ds.time.values
    for k, body in enumerate(bodies):
        states = [body.initial_state] + list(body.prediction.trajectory.state_list)
        times = np.array([s.time_step for s in states]) * sc.dt
        assert times[-1] == pytest.approx(t[-1], abs=sc.dt)
        xy = np.array([s.position for s in states])
        assert np.allclose(xy[:, 0], np.interp(times, t, ds.axle_x.values[:, k]), atol=1e-3)  # 4 decimals written
        assert np.allclose(xy[:, 1], np.interp(times, t, ds.axle_y.values[:, k]), atol=1e-3)
        # the occupancy commonroad-io computes from the shape is the body's footprint rectangle
        f, r, w = ds.footprint.values[k] if "footprint" in ds else presets.preset("car-caravan").footprints[k]
        occ = body.occupancy_at_time(0).shapely_object
        assert occ.area == pytest.approx((f + r) * w, rel=1e-3)


def test_bad_scenarios_are_refused_naming_the_reason(tmp_path, car):
    with pytest.raises(NTrailerError, match="orientation"):
        read_scenario(write_scenario(tmp_path / "no-heading.xml", goal_orientation=False), car)
    junk = tmp_path / "junk.xml"
    junk.write_text("<notcommonroad/>")
    with pytest.raises(NTrailerError, match="CommonRoad"):
        read_scenario(junk, car)
    with pytest.raises(NTrailerError, match="planning_problem"):
        read_scenario(write_scenario(tmp_path / "road.xml"), car, planning_problem=999)
    with pytest.raises(NTrailerError, match="reference"):
        read_scenario(tmp_path / "road.xml", car, reference="front")


def test_the_command_line_plans_in_a_commonroad_file_and_writes_one(planned, tmp_path):
    import subprocess
    import sys

    path, _, _ = planned
    out = tmp_path / "plan.xml"
    res = subprocess.run([sys.executable, "-m", "ntrailer.cli", "plan", "--method", "optimal", "--preset", "car-caravan",
                          "--scene-file", str(path), "--out", str(out), "--json", "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    report = json.loads(res.stdout)  # stdout is the JSON alone
    assert report["scene"].startswith("commonroad:") and report["feasible"] and report["out"] == str(out)
    from commonroad.common.file_reader import CommonRoadFileReader

    sc, _ = CommonRoadFileReader(str(out)).open()
    assert len(sc.dynamic_obstacles) == 2 and len(sc.static_obstacles) == 1
    res = subprocess.run([sys.executable, "-m", "ntrailer.cli", "plan", "--method", "optimal", "--preset", "car-caravan",
                          "--scene-file", str(tmp_path / "missing.xml"), "--out", str(tmp_path / "x.xml"), "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and res.stderr.strip().startswith("error:") and "missing.xml" in res.stderr
    assert not (tmp_path / "x.xml").exists()


def test_dynamic_obstacles_left_out_are_said_not_dropped_in_silence(tmp_path, car):
    from commonroad.common.file_reader import CommonRoadFileReader

    from ntrailer import State, simulate

    # a scenario holding one moving body: a run written by write_plan is one
    run = simulate(car, State(s=1.0, steer=0.0, alpha=[0.0], x=0.0, y=-1.8), 2.0, dt=0.1)
    path = write_plan(run, tmp_path / "moving.xml", scenario=write_scenario(tmp_path / "road.xml"))
    assert len(CommonRoadFileReader(str(path)).open()[0].dynamic_obstacles) == 2
    with pytest.warns(UserWarning, match="2 dynamic obstacle"):
        read_scenario(path, car)
