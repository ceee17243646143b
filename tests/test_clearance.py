"""Walls at every instant: a plan's footprints against its obstacles between samples, not only at them (issue: a
written plan went through a wall and nothing said so). Expected values from shapely's own rectangles and a
brute-force overlap depth over every direction, never from the checker's separating-axis code."""

import json
import math

import numpy as np
import pytest
import shapely
from shapely import affinity

from ntrailer import convoy, presets
from ntrailer.plan.limits import Limits, check_limits, clearances


def rectangle(f, r, w, x, y, h):
    box = shapely.box(-r, -w / 2, f, w / 2)
    return affinity.translate(affinity.rotate(box, h, origin=(0, 0), use_radians=True), x, y)


def depth_brute_force(a: shapely.Polygon, b: shapely.Polygon, directions: int = 20000) -> float:
    """The overlap depth of two convex polygons: the least overlap of their projections over many directions."""
    A, B = np.asarray(a.exterior.coords), np.asarray(b.exterior.coords)
    th = np.linspace(0.0, math.pi, directions, endpoint=False)
    d = np.stack([np.cos(th), np.sin(th)])
    pa, pb = A @ d, B @ d
    return float(np.min(np.minimum(pa.max(0) - pb.min(0), pb.max(0) - pa.min(0))))


def test_the_least_clearance_is_shapely_s_distance_or_the_overlap_s_depth():
    rng = np.random.default_rng(2)
    obstacles = [np.array([[0.0, 0.0], [3.0, 0.5], [2.5, 2.0], [0.2, 1.5]]), np.array([[5.0, -1.0], [6.0, -1.0],
                                                                                        [6.0, 4.0], [5.0, 4.0]])]
    polys = [shapely.Polygon(o) for o in obstacles]
    fp = np.array([[1.2, 0.4, 0.8]])
    apart = overlapping = 0
    for _ in range(300):
        x, y, h = rng.uniform(-2, 8), rng.uniform(-2, 4), rng.uniform(-math.pi, math.pi)
        c = clearances(fp, np.array([0.0, 1.0]), np.array([[[x, y]], [[x, y]]]), np.array([[h], [h]]), obstacles,
                       refine=1)
        rect = rectangle(*fp[0], x, y, h)
        expected = min(rect.distance(p) for p in polys)
        if expected == 0:
            expected = -max(depth_brute_force(rect, p) for p in polys if rect.intersects(p))
            overlapping += 1
        else:
            apart += 1
        assert c["clearance"] == pytest.approx(expected, abs=2e-4)
    assert apart > 50 and overlapping > 50


def test_a_wall_between_two_samples_is_found():
    # one body, 1 long, jumps 10 along x between its two samples; a wall 0.2 thick stands at x = 5
    wall = np.array([[5.0, -3.0], [5.2, -3.0], [5.2, 3.0], [5.0, 3.0]])
    out = {"time": np.array([0.0, 1.0]), "alpha": np.zeros((2, 0)), "force": np.zeros(2),
           "points": np.array([[[0.0, 0.0]], [[10.0, 0.0]]]), "headings": np.zeros((2, 1)),
           "obstacles": [wall], "footprints": np.array([[0.5, 0.5, 1.0]])}
    at_samples_only = clearances(out["footprints"], out["time"], out["points"], out["headings"], [wall], refine=1)
    assert at_samples_only["clearance"] > 4  # the samples alone see nothing
    feas = check_limits(convoy(0), out, Limits())
    assert not feas.feasible and feas.binding == "clearance"
    row = feas.limits["clearance"]
    assert row["worst"] < 0 and 0 < row["time"] < 1 and row["obstacle"] == 0
    assert "overlaps obstacle 0" in feas.message()


@pytest.fixture(scope="module")
def dock_plan():
    from pathlib import Path

    from ntrailer.plan.optimal import load_scene, optimal_plan

    truck = presets.preset("general-2trailer")
    sc = load_scene(Path(__file__).resolve().parents[1] / "examples" / "scene-dock.toml", truck)
    return truck, sc, optimal_plan(truck, sc)


def test_a_written_plan_carries_its_least_clearance_checked_between_samples(dock_plan):
    truck, sc, ds = dock_plan
    feas = json.loads(ds.attrs["feasibility"])
    row = feas["limits"]["clearance"]
    assert feas["feasible"] and row["worst"] >= 0 and row["units"] == "m"  # an SI preset's
    # independently, at the saved samples only (the checker looks between them too, so it finds no more room)
    walls = [shapely.Polygon(o) for o in sc.obstacles]
    least = math.inf
    for i in range(ds.sizes["time"]):
        for k, (f, r, w) in enumerate(truck.footprints):
            rect = rectangle(f, r, w, float(ds.axle_x[i, k]), float(ds.axle_y[i, k]), float(ds.heading[i, k]))
            least = min(least, min(rect.distance(p) for p in walls))
    assert row["worst"] <= least + 1e-9
    assert row["worst"] >= least - 0.05  # between two samples 10 ms apart a body moves centimetres


def test_a_plan_is_refused_when_a_wall_it_was_not_given_stands_in_its_way(dock_plan):
    # the same plan checked against one more wall across its path: the check refuses it, naming the wall
    truck, sc, ds = dock_plan
    across = np.array([[20.0, -10.0], [20.5, -10.0], [20.5, 10.0], [20.0, 10.0]])
    out = {"time": ds.time.values, "alpha": ds.alpha.values, "force": ds.force.values,
           "points": np.stack([ds.axle_x.values, ds.axle_y.values], -1), "headings": ds.heading.values,
           "obstacles": [*sc.obstacles, across], "footprints": truck.footprints, "steer": ds.steer.values,
           "steer_rate": ds.steer_rate.values, "axle_speed": ds.axle_speed.values}
    feas = check_limits(truck, out, sc.limits)
    assert not feas.feasible and feas.binding == "clearance"
    assert feas.limits["clearance"]["obstacle"] == len(sc.obstacles)
