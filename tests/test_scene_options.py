"""The scene's options beyond the limits of spec §14 (spec §15's planning): a speed limit per body, a clearance
kept from every obstacle, a goal that leaves the shape free, and the scene file's keys for them and for the model.
Each plan is checked on its saved samples by an independent computation (the schema's axle speeds, shapely's
distances) and against the plan it relaxes (a relaxation can only cost less)."""

import dataclasses
import json
import math

import numpy as np
import pytest
import shapely

from ntrailer import NTrailerError, presets
from ntrailer.bodies import footprint_corners
from ntrailer.plan.limits import Limits
from ntrailer.plan.optimal import optimal_plan
from ntrailer.plan.scenes import load_scene, scene

CAR = presets.preset("car-caravan")


@pytest.fixture(scope="module")
def bay():
    sc = scene("reverse-into-bay", CAR)
    return sc, optimal_plan(CAR, sc)


def _objective(ds):
    return json.loads(ds.attrs["optimal"])["objective"]


def _with(sc, **limits):
    return dataclasses.replace(sc, limits=dataclasses.replace(sc.limits, **limits))


def test_each_body_keeps_its_own_speed_limit(bay):
    sc, _ = bay
    own = optimal_plan(CAR, _with(sc, max_speed=[3.0, 1.5]))  # the caravan slower than the car
    slow = optimal_plan(CAR, _with(sc, max_speed=1.5))        # every body at the caravan's
    speeds = np.abs(own.axle_speed.values)                    # the schema's recursion, not the planner's
    assert speeds[:, 0].max() <= 3.0 and speeds[:, 1].max() <= 1.5
    assert speeds[:, 0].max() > 1.5  # the car uses its own room
    assert _objective(own) <= _objective(slow) + 1e-6 and float(own.time[-1]) < float(slow.time[-1])
    row = json.loads(own.attrs["feasibility"])["limits"]["speed"]
    assert row["body"] == 1 and row["limit"] == 1.5 and row["margin"] >= 0
    with pytest.raises(NTrailerError, match=r"one per body: n \+ 1 = 2") as e:
        optimal_plan(CAR, _with(sc, max_speed=[3.0, 2.0, 1.0]))
    assert e.value.field == "max_speed"
    with pytest.raises(NTrailerError) as e:
        Limits(max_speed=[3.0, -1.0])
    assert e.value.field == "max_speed[1]"


def test_a_clearance_is_kept_from_every_obstacle(bay):
    sc, plain = bay
    keep = 0.5
    ds = optimal_plan(CAR, _with(sc, clearance=keep))
    corners = footprint_corners(CAR.footprints, ds.axle_x.values, ds.axle_y.values, ds.heading.values)
    walls = shapely.union_all([shapely.Polygon(p) for p in sc.obstacles])
    least = float(np.min(shapely.distance(shapely.polygons(corners.reshape(-1, 4, 2)), walls)))
    assert least >= keep - 1e-6
    plain_corners = footprint_corners(CAR.footprints, plain.axle_x.values, plain.axle_y.values, plain.heading.values)
    assert float(np.min(shapely.distance(shapely.polygons(plain_corners.reshape(-1, 4, 2)), walls))) < keep
    assert json.loads(ds.attrs["feasibility"])["limits"]["clearance"]["limit"] == keep
    with pytest.raises(NTrailerError) as e:
        Limits(clearance=-0.1)
    assert e.value.field == "clearance"


def test_a_free_shape_at_the_goal_costs_no_more_than_a_straight_one(bay):
    sc, straight = bay
    free = optimal_plan(CAR, dataclasses.replace(sc, goal_alpha="free"))
    assert _objective(free) <= _objective(straight) + 1e-6
    assert abs(float(free.axle_x[-1, -1]) - sc.goal[0]) < 1e-6 and abs(float(free.axle_y[-1, -1]) - sc.goal[1]) < 1e-6
    assert abs(float(free.alpha[-1, 0])) <= math.pi / 2 - sc.limits.jackknife
    assert json.loads(free.attrs["scene"])["goal_alpha"] == "free"


def test_the_scene_file_takes_the_new_keys(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[goal]\nx = 20.0\ny = 0.0\nheading = 0.0\nalpha = "free"\n'
                 '[limits]\nmax_speed = [3.0, 1.5]\nclearance = 0.3\n'
                 '[objective]\nmodel = "kinematic"\narticulation_weight = 2.0\n')
    sc = load_scene(f, CAR)
    assert sc.goal_alpha == "free" and sc.limits.max_speed == (3.0, 1.5) and sc.limits.clearance == 0.3
    assert sc.model == "kinematic" and sc.articulation_weight == 2.0
    ds = optimal_plan(CAR, sc)  # the scene's model by default
    assert ds.attrs["model"] == "kinematic" and "acceleration" in ds
    f.write_text('[goal]\nx = 20.0\ny = 0.0\nheading = 0.0\n[objective]\nmodel = "bicycle"\n')
    with pytest.raises(NTrailerError) as e:
        load_scene(f, CAR)
    assert e.value.field == "model"
    f.write_text('[goal]\nx = 20.0\ny = 0.0\nheading = 0.0\nalpha = "loose"\n')
    with pytest.raises(NTrailerError, match="or 'free'"):
        load_scene(f, CAR)
