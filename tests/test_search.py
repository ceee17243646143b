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


@pytest.mark.parametrize("direction", [-1.0, 1.0])
def test_the_feedback_lane_down_a_line_matches_a_kinematic_run_steered_by_the_same_law(direction):
    # the batch integrator's line feedback (the last axle's offset and heading from the chain, written in heyoka's
    # expressions, the shape's gain, the lock's tanh) against simulate_kinematic (DOP853) steered by the same law
    # evaluated in NumPy from each state (approach.line_curvature), from a bent, offset start: the two agree, and the
    # last axle ends on the line, straight, with the steering within its lock throughout
    from ntrailer.plan.search.approach import line_curvature, line_lane

    v = presets.preset("general-2trailer")
    goal = (0.0, 0.0, math.pi / 2)  # the line x = 0, the last axle to face +y
    gain, line = line_lane(v, goal, direction)
    lock = math.tan(v.steer_max) / v.wheelbase
    from ntrailer.plan.search.hybrid_astar import goal_pose_of_b0

    b0 = goal_pose_of_b0(v, (0.5, -direction * 45.0, math.pi / 2 + 0.05), [0.05, -0.05])
    z0 = np.array([*b0, 0.05, -0.05])
    sigma = np.linspace(0.0, 40.0, 41)
    Z = ArcBatch(v, 1, tol=1e-12, feedback=True).run(z0[None], np.array([direction]), np.zeros(1), sigma,
                                                     gain[None], line[None], lock)[0]

    def steer(t, z):
        return math.atan(v.wheelbase * float(line_curvature(v, np.asarray(z, float), gain, line, lock)))

    start = State(s=0.0, steer=0.0, alpha=list(z0[3:]), x=z0[0], y=z0[1], theta=z0[2])
    run = simulate_kinematic(v, start, 40.0, speed=direction, steer=steer, dt=1.0, tol=1e-12)
    ref = np.column_stack([run.x.values, run.y.values, run.theta.values, run.alpha.values])
    assert np.max(np.abs(Z - ref)) < 1e-7
    ax, _, h = body_poses(v, Z)
    assert abs(ax[0, -1]) == pytest.approx(0.5) and abs(ax[-1, -1]) < 0.02 and abs(h[-1, -1] - math.pi / 2) < 0.01
    assert np.max(np.abs(Z[-1, 3:])) < 0.02
    assert np.max(np.abs(line_curvature(v, Z, gain, line, lock))) < lock


def test_the_line_gain_is_the_double_integrators_for_a_car_and_stabilises_every_presets_convoy():
    # B0 alone: e_y' = -e_theta, e_theta' = -kappa reversing, a double integrator, whose LQR gain for unit weights is
    # (1, sqrt 3); every preset's linearisation (built here by finite differences of kinematic_field along the line,
    # independently of the gain's complex steps) closed by its gain has every eigenvalue in the left half-plane
    from ntrailer.kinematic import kinematic_field
    from ntrailer.plan.search.approach import line_gain

    K = line_gain(Vehicle(mass=[1.0], inertia=[1.0]), -1.0, weight=1.0, offset_scale=1.0)
    assert K == pytest.approx([1.0, -math.sqrt(3.0)], rel=1e-9)
    for name in presets.PRESETS:
        v = presets.preset(name)
        n = v.n
        for d in (-1.0, 1.0):
            K = line_gain(v, d)

            def closed(e):  # e = (e_y, e_theta, alpha): the convoy's last axle on the x axis, heading 0
                alpha = e[2:]
                theta0 = e[1] + np.sum(alpha)
                ax, ay, _ = body_poses(v, np.concatenate([[0.0, 0.0, theta0], alpha]))
                z = np.concatenate([[-ax[-1], e[0] - ay[-1], theta0], alpha])
                kappa = -(K[0] * e[0] + K[1] * math.sin(e[1]) + K[2:] @ alpha)
                dz = kinematic_field(z, d, math.atan(kappa * v.wheelbase), v)
                h = 1e-7
                ax2, ay2, hd2 = body_poses(v, z + h * dz)
                return np.concatenate([[(ay2[-1] - e[0]) / h, (hd2[-1] - e[1]) / h], dz[3:]])

            A = np.column_stack([(closed(1e-6 * np.eye(n + 2)[j]) - closed(-1e-6 * np.eye(n + 2)[j])) / 2e-6
                                 for j in range(n + 2)])
            assert np.max(np.linalg.eigvals(A).real) < 0, (name, d)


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


def redriven_clearance(vehicle, path, sc, spacing=0.05):
    """Each piece of ``path`` driven again from its own first sample (so that reversing's instability cannot carry
    one piece's rounding into the next), independently: its arcs at their curvature and its approach down the goal's
    line by the feedback law evaluated in NumPy, each by simulate_kinematic (DOP853) at unit speed. Returns the
    largest gap between a piece's end and the path's sample there, and the least distance of every body's exact
    rectangle at every fine sample to the walls (negative: the depth of an overlap)."""
    from ntrailer.plan.search.approach import line_curvature, line_lane

    from ntrailer.plan.search.primitives import turning_radius

    lock = 1.0 / turning_radius(vehicle, 1.0, sc.limits.steer_reserve)  # the search's: its lock less the reserve
    Z, k, d, sig = path.states, path.kappa, path.direction, path.sigma
    end = path.tail_from if path.ending == "approach" else len(Z) - 1
    cuts = [0] + [i for i in range(1, end) if k[i + 1] != k[i] or d[i + 1] != d[i]] + [end]
    pieces = [(a, b, float(d[a + 1]), float(k[a + 1])) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
    gap, fine = 0.0, []
    walls = shapely.union_all([shapely.Polygon(p) for p in sc.obstacles])
    law = None
    if path.ending == "approach":
        pieces.append((end, len(Z) - 1, float(d[-1]), None))
        law = line_lane(vehicle, sc.goal, float(d[-1]))
    for a, b, direction, kappa in pieces:
        z0 = Z[a]
        start = State(s=0.0, steer=0.0, alpha=list(z0[3:]), x=z0[0], y=z0[1], theta=z0[2])
        if kappa is None:
            def steer(t, z):
                return math.atan(vehicle.wheelbase * float(line_curvature(vehicle, np.asarray(z, float), *law, lock)))
        else:
            steer = math.atan(kappa * vehicle.wheelbase)
        span = float(sig[b] - sig[a])
        run = simulate_kinematic(vehicle, start, span, speed=direction, steer=steer,
                                 dt=span / max(2, int(span / spacing)), tol=1e-11)
        z = np.column_stack([run.x.values, run.y.values, run.theta.values,
                             run.alpha.values.reshape(len(run.time), -1)])
        gap = max(gap, float(np.max(np.abs(z[-1] - Z[b]))))
        fine.append(z)
    z = np.concatenate(fine)
    ax, ay, h = body_poses(vehicle, z)
    rects = shapely.polygons(footprint_corners(vehicle.footprints, ax, ay, h).reshape(-1, 4, 2))
    dist = shapely.distance(rects, walls)
    depth = np.array([-shapely.intersection(r, walls).area for r in rects[dist == 0]])
    return gap, float(np.min(dist)) if not len(depth) else float(np.min(depth))


@pytest.mark.parametrize("name, where", [("tractor-semitrailer", "reverse-into-bay"),
                                         ("general-2trailer", "loading-dock")])
def test_with_trailers_the_search_ends_by_backing_the_last_axle_down_the_goals_line(name, where):
    # the last body cannot land on a bay's or a dock's goal from the search's cells; the approach down the goal's
    # line takes it there (the first two-trailer path of a built-in scene): every piece driven again independently
    # ends on the path, every body's exact rectangle stays off every wall, the last axle ends within the tolerances
    v = presets.preset(name)
    sc = scene(where, v)
    path = search(v, sc, time_limit=60)
    assert path.ending == "approach" and 0 < path.tail_from < len(path.states) - 1
    assert np.all(path.direction[path.tail_from + 1:] == -1.0)  # backed in
    gap, clearance = redriven_clearance(v, path, sc)
    assert gap < 1e-6 and clearance > 0.0
    ax, ay, h = body_poses(v, path.states[-1:])
    assert math.hypot(ax[0, -1] - sc.goal[0], ay[0, -1] - sc.goal[1]) <= 0.5
    assert abs((h[0, -1] - sc.goal[2] + math.pi) % (2 * math.pi) - math.pi) <= 0.1
    assert np.max(np.abs(path.states[-1, 3:])) <= 0.1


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
