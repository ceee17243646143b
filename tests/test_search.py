"""The search before the optimisation (spec §15): its primitives against an independent integration, its paths against
an independent Reeds-Shepp implementation (OMPL), exact clearance along every path, its bounds, and the pipeline on a
scene the straight-line start cannot plan."""

import json
import math
import re

import numpy as np
import pytest
import shapely

from ntrailer import State, Vehicle, presets
from ntrailer.engines.arc_batch import ArcBatch
from ntrailer.errors import NTrailerError
from ntrailer.kinematic_simulation import simulate_kinematic
from ntrailer.plan.limits import Limits
from ntrailer.plan.pipeline import blocked, plan_scene
from ntrailer.plan.scenes import Scene, scene
from ntrailer.plan.search import World, body_poses, search
from ntrailer.bodies import footprint_corners

CAR = Vehicle(mass=[1500.0], inertia=[2500.0], wheelbase=2.7, steer_max=0.6, steer_rate_max=1.0)


def box(x0, x1, y0, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def test_the_batch_integrator_of_arcs_matches_the_kinematic_runs():
    # every lane an arc of B0 (curvature kappa, forward or reverse) from an off-axle two-trailer's bent shape, against
    # simulate_kinematic (scipy's DOP853 on the time-parameterised field) at unit speed and the same steering
    v = presets.preset("general-2trailer")
    kappa = np.array([-0.1, 0.0, 0.12, 0.05])
    d = np.array([1.0, -1.0, 1.0, -1.0])
    z0 = np.array([1.0, -2.0, 0.3, 0.2, -0.15])
    sigma = np.linspace(0.0, 6.0, 7)
    Z = ArcBatch(v, 4, tol=1e-12).run(np.repeat(z0[None], 4, 0), d, kappa, sigma)
    for j in range(4):
        start = State(s=0.0, steer=0.0, alpha=list(z0[3:]), x=z0[0], y=z0[1], theta=z0[2])
        steer = math.atan(kappa[j] * v.wheelbase)
        run = simulate_kinematic(v, start, 6.0, speed=float(d[j]), steer=steer, dt=1.0, tol=1e-12)
        ref = np.column_stack([run.x.values, run.y.values, run.theta.values, run.alpha.values])
        assert np.max(np.abs(Z[j] - ref)) < 1e-8


@pytest.mark.parametrize("goal", [(10.0, 0.0, 0.0), (-6.0, 3.0, 1.0), (4.0, -5.0, -2.5), (0.5, 2.0, math.pi)])
def test_a_car_alone_in_the_open_takes_the_reeds_shepp_path_of_an_independent_implementation(goal):
    from ompl import base as ob  # OMPL's C++ Reeds-Shepp distance: the peer, independent of rsplan and of us

    path = search(CAR, Scene(start=State(s=0.0, steer=0.0), goal=goal))
    assert path.analytic and path.expansions == 1
    space = ob.ReedsSheppStateSpace(path.radius)
    a, b = space.allocState(), space.allocState()
    a.setX(0.0), a.setY(0.0), a.setYaw(0.0)
    b.setX(goal[0]), b.setY(goal[1]), b.setYaw(goal[2])
    assert path.length == pytest.approx(space.distance(a, b), rel=1e-9)
    assert np.hypot(path.states[-1, 0] - goal[0], path.states[-1, 1] - goal[1]) < 1e-6


def exact_clearance(vehicle, path, obstacles, dt=0.02):
    """The path driven again, independently (its curvature at each sample held over B0's arc length to it, at unit
    speed, by simulate_kinematic; a 1e-9 ramp at each change), every body's exact rectangle at every fine sample: the
    least distance to any obstacle (negative: the depth of an overlap)."""
    from ntrailer import Schedule

    start = path.states[0]
    st = State(s=0.0, steer=0.0, alpha=list(start[3:]), x=start[0], y=start[1], theta=start[2])
    knots = path.sigma
    change = np.flatnonzero((np.diff(path.kappa[1:]) != 0) | (np.diff(path.direction[1:]) != 0)) + 1
    t = np.concatenate([[0.0], np.sort(np.concatenate([knots[change], knots[change] + 1e-9]))])
    rows = np.concatenate([[1], np.ravel(np.column_stack([change, change + 1]))])  # kappa[i]: on the way to sample i
    speed = Schedule(tuple(t), tuple(path.direction[np.minimum(rows, len(knots) - 1)]))
    steer = Schedule(tuple(t), tuple(np.arctan(path.kappa[np.minimum(rows, len(knots) - 1)] * vehicle.wheelbase)))
    run = simulate_kinematic(vehicle, st, float(knots[-1]), speed=speed, steer=steer, dt=dt, tol=1e-11)
    z = np.column_stack([run.x.values, run.y.values, run.theta.values, run.alpha.values.reshape(len(run.time), -1)])
    ax, ay, h = body_poses(vehicle, z)
    corners = footprint_corners(vehicle.footprints, ax, ay, h).reshape(-1, 4, 2)
    rects = shapely.polygons(corners)
    walls = shapely.union_all([shapely.Polygon(p) for p in obstacles])
    dist = shapely.distance(rects, walls)
    depth = np.array([-shapely.intersection(r, walls).area for r in rects[dist == 0]])
    return float(np.min(dist)) if not len(depth) else float(np.min(depth)), z


MAZE = (box(-3.0, 31.0, 6.0, 7.0), box(-3.0, 31.0, -7.0, -6.0), box(-3.0, -2.0, -6.0, 6.0), box(30.0, 31.0, -6.0, 6.0),
        box(9.0, 10.0, -6.0, 2.0), box(18.0, 19.0, -2.0, 6.0))  # a closed corridor and its two baffles


def test_a_car_finds_its_way_through_a_maze_clear_of_every_wall_at_every_instant():
    # a corridor with two baffles: the way weaves above the first and below the second
    sc = Scene(start=State(s=0.0, steer=0.0, x=2.0, y=-3.0), goal=(26.0, 3.0, 0.0), obstacles=MAZE)
    path = search(CAR, sc, time_limit=60)
    clearance, z = exact_clearance(CAR, path, MAZE)
    assert clearance > 0.0
    assert np.hypot(z[-1, 0] - 26.0, z[-1, 1] - 3.0) < 1e-3  # the path driven again ends on the goal
    xs = path.states[:, 0]
    above = path.states[np.abs(xs - 9.5) < 0.5, 1]
    below = path.states[np.abs(xs - 18.5) < 0.5, 1]
    assert np.all(above > 2.0) and np.all(below < -2.0)  # the only way: over the first baffle, under the second


def test_a_wall_across_the_way_means_no_path_and_the_bounds_are_named():
    closed = MAZE + (box(12.0, 13.0, -6.0, 6.0),)
    sc = Scene(start=State(s=0.0, steer=0.0, x=2.0, y=-3.0), goal=(26.0, 3.0, 0.0), obstacles=closed)
    with pytest.raises(NTrailerError, match="no path: the search closed every cell") as e:
        search(CAR, sc, resolution=1.5, heading_bins=16, time_limit=120)
    assert e.value.field == "scene"
    with pytest.raises(NTrailerError, match="max_expansions = 5") as e:
        search(CAR, sc, max_expansions=5, expand_every=1000)
    assert e.value.field == "max_expansions"


def test_a_sweep_catches_a_wall_between_its_samples():
    # a unit box moved 3 along x in one step: neither end touches the thin wall at x = 1.5, the motion does
    w = World([np.array(box(1.45, 1.55, -1.0, 1.0))], np.array([[0.5, 0.5, 1.0]]), (-5, -5, 5, 5), 0.5)
    ax, ay, h = np.array([[[0.0], [3.0]]]), np.zeros((1, 2, 1)), np.zeros((1, 2, 1))
    corners = footprint_corners(w.footprints, ax, ay, h)
    assert not w.hits(corners.reshape(1, -1, 4, 2), 0.0)[0]
    assert w.sweep(ax, ay, h)[0]


def test_the_search_is_refused_a_start_in_collision_and_a_bad_mode():
    sc = Scene(start=State(s=0.0, steer=0.0), goal=(20.0, 0.0, 0.0), obstacles=(box(-1.0, 1.0, -1.0, 1.0),))
    with pytest.raises(NTrailerError, match="the start is in collision"):
        plan_scene(CAR, sc, search_mode="on")
    with pytest.raises(NTrailerError) as e:
        plan_scene(CAR, sc, search_mode="maybe")
    assert e.value.field == "search"


@pytest.fixture(scope="module")
def yard():
    car = presets.preset("car-caravan")
    return car, scene("yard", car)


def test_the_yard_plans_far_better_with_the_search_than_without_it(yard):
    # a building between start and bay: from the straight line, IPOPT's plan is a long detour (the first meshes cut
    # through the building; the safety rounds push it out); from the search's path the plan goes round it directly.
    # auto plans both and keeps the better
    car, sc = yard
    assert blocked(car, sc)
    ds = plan_scene(car, sc, search_mode="auto", search_options={"time_limit": 600.0})  # bounded by expansions alone
    stages = json.loads(ds.attrs["stages"])
    assert [s["stage"] for s in stages] == ["straight", "search", "inertial"]
    straight, searched = stages[0], stages[2]
    assert searched["objective"] < 0.85 * straight["objective"] and searched["duration"] < straight["duration"]
    assert "search" in ds.attrs and json.loads(ds.attrs["optimal"])["objective"] == searched["objective"]
    feas = json.loads(ds.attrs["feasibility"])
    assert feas["feasible"]
    # exact rectangles on the saved samples, by shapely, against every obstacle: the plan's own check, done again
    h = ds.heading.values
    corners = footprint_corners(car.footprints, ds.axle_x.values, ds.axle_y.values, h).reshape(-1, 4, 2)
    walls = shapely.union_all([shapely.Polygon(p) for p in sc.obstacles])
    assert float(np.min(shapely.distance(shapely.polygons(corners), walls))) > 0
    info = json.loads(ds.attrs["optimal"])
    assert info["refinement"][-1]["relative_accuracy"] < 1e-3  # the intervals integrated agree with the nodes
    assert abs(float(ds.axle_x[-1, -1]) - sc.goal[0]) < 1e-6 and abs(float(ds.axle_y[-1, -1]) - sc.goal[1]) < 1e-6


def test_without_refinement_the_straight_start_cuts_through_the_building(yard):
    # the same plan held to its first measured mesh (no safety rounds: max_intervals = intervals, one round is the
    # measured mesh): the walls hold only at its nodes, and it is refused, naming the building and the search
    car, sc = yard
    from ntrailer.plan import optimal

    with pytest.raises(NTrailerError, match=r"B\d's footprint overlaps obstacle 3 .* --search on") as e:
        optimal.optimal_plan(car, sc, max_intervals=40, safety_rounds=0)
    assert e.value.field == "clearance"


def test_a_scene_the_straight_start_plans_does_not_search_by_default():
    sc = Scene(start=State(s=0.0, steer=0.0), goal=(6.0, 0.0, 0.0), limits=Limits(max_force=1500.0))
    assert not blocked(CAR, sc)
    ds = plan_scene(CAR, sc)
    assert [s["stage"] for s in json.loads(ds.attrs["stages"])] == ["inertial"]
