"""Optimal plans on the kinematic model (spec §15; optimal_plan(model="kinematic"), plan --model kinematic): its
planning field against the array form of the kinematic model, a time-optimal straight run against its closed form,
a plan re-integrated by the kinematic simulator from its start, the articulation weight, the limits at every
sample, and the command line."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import NTrailerError, State, Vehicle, presets, simulate_kinematic
from ntrailer.applied import Function
from ntrailer.cli import app
from ntrailer.kinematic import kinematic_field
from ntrailer.model import model
from ntrailer.plan.limits import Limits
from ntrailer.plan.optimal import optimal_plan
from ntrailer.plan.scenes import Scene, scene

CAR = presets.preset("car-caravan")
TRUCK = presets.preset("general-2trailer")  # off-axle hitch, two trailers


@pytest.mark.parametrize("vehicle", [TRUCK, Vehicle(mass=[2.0, 1.0, 1.0], inertia=[1.0, 0.5, 0.5], com=[0.1, 0.0, 0.2],
                                                    drawbar=[1.5, 2.0], hitch_offset=[0.5, -0.3])],
                         ids=["steered", "torque-steered"])
def test_the_planning_field_is_the_kinematic_model(vehicle):
    # the planner's scalar field (speed_chain) against kinematic_field (body_speeds along an array axis), reordered:
    # (u, second, alpha, x, y, theta) with the controls as the first two rates
    m = model(vehicle, "kinematic")
    rng = np.random.default_rng(7)
    for _ in range(10):
        u, second = rng.normal(), rng.uniform(-0.5, 0.5)
        alpha, pose, w = rng.uniform(-1.2, 1.2, 2), rng.normal(size=3), rng.normal(size=2)
        z = [u, second, *alpha, *pose]
        got = np.array(m.planning_field(z, w, np), dtype=float)
        want = kinematic_field(np.array([*pose, *alpha]), u, second, vehicle)
        np.testing.assert_allclose(got[:2], w, rtol=0, atol=0)
        np.testing.assert_allclose(got[2:4], want[3:], rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(got[4:], want[:3], rtol=1e-13, atol=1e-14)


def test_a_straight_run_from_rest_to_rest_takes_the_bang_bang_time():
    # time-optimal with |a| <= max_force / M (the traction's acceleration of the whole convoy): T = 2 sqrt(d / a)
    sc = Scene(start=State(s=0.0, steer=0.0), goal=(10.0, 0.0, 0.0), limits=Limits(max_force=1500.0),
               effort_weight=0.0, smoothness=0.0)
    car = presets.preset("car-caravan").replace(mass=[1500.0], inertia=[2000.0], com=[1.2], drawbar=[],
                                                hitch_offset=[], footprint=None)
    ds = optimal_plan(car, sc, model="kinematic", intervals=32)
    a = 1500.0 / 1500.0
    T = float(ds.time[-1])
    assert 2 * math.sqrt((10.0 - float(ds.axle_x[0, 0])) / a) <= T * (1 + 1e-6)
    assert T < 2 * math.sqrt((10.0 - float(ds.axle_x[0, 0])) / a) * (1 + 1 / 32)
    assert float(np.max(np.abs(ds.acceleration))) <= a * (1 + 1e-9)
    assert ds.attrs["model"] == "kinematic" and "force" not in ds


@pytest.fixture(scope="module")
def bay():
    sc = scene("reverse-into-bay", CAR)
    return sc, optimal_plan(CAR, sc, model="kinematic")


def test_a_kinematic_plan_ends_in_the_bay_within_its_limits(bay):
    sc, ds = bay
    feas = json.loads(ds.attrs["feasibility"])
    assert int(ds.attrs["feasible"]) and feas["feasible"]
    assert abs(float(ds.axle_x[-1, -1]) - sc.goal[0]) < 1e-6 and abs(float(ds.axle_y[-1, -1]) - sc.goal[1]) < 1e-6
    assert float(np.max(np.abs(ds.steer))) <= CAR.steer_max
    assert float(np.max(np.abs(ds.steer_rate))) <= CAR.steer_rate_max * (1 + 1e-9)
    assert float(np.max(np.abs(ds.alpha))) <= math.pi / 2 - sc.limits.jackknife
    assert feas["limits"]["clearance"]["worst"] > 0  # every footprint off every wall, between the samples too
    info = json.loads(ds.attrs["optimal"])
    assert info["refinement"][-1]["relative_accuracy"] < 1e-3


def test_the_plan_is_what_the_kinematic_simulator_integrates_from_its_start(bay):
    # its rear-axle speed and steering angle (samples, linear between them) handed to simulate_kinematic from the
    # plan's start: the motion the planner stitched interval by interval (reversing drifts a little: 1 cm)
    sc, ds = bay
    t = ds.time.values
    u = ds.front_speed.values * np.cos(ds.steer.values)
    run = simulate_kinematic(CAR, sc.start, float(t[-1]), dt=float(t[1] - t[0]),
                             speed=Function(lambda s, z: float(np.interp(s, t, u))),
                             steer=Function(lambda s, z: float(np.interp(s, t, ds.steer.values))))
    gap = np.hypot(run.axle_x.values[:, -1] - ds.axle_x.values[: len(run.time), -1],
                   run.axle_y.values[:, -1] - ds.axle_y.values[: len(run.time), -1])
    assert float(np.max(gap)) < 0.01


def test_the_articulation_weight_straightens_the_plan(bay):
    sc, plain = bay
    import dataclasses

    bent = optimal_plan(CAR, dataclasses.replace(sc, articulation_weight=20.0), model="kinematic")

    def articulation(ds):
        return float(np.trapezoid(np.sum(ds.alpha.values ** 2, axis=1), ds.time.values))
    assert articulation(bent) < 0.9 * articulation(plain)
    assert float(bent.time[-1]) >= float(plain.time[-1]) - 1e-6  # straighter costs time


def test_a_bad_model_is_refused_by_name():
    with pytest.raises(NTrailerError, match="one of inertial, kinematic") as e:
        optimal_plan(CAR, scene("reverse-into-bay", CAR), model="bicycle")
    assert e.value.field == "model"


def test_the_command_line_plans_on_the_kinematic_model(tmp_path):
    runner = CliRunner(env={"COLUMNS": "250"})
    res = runner.invoke(app, ["plan", "--method", "optimal", "--model", "kinematic", "--preset", "car-caravan",
                              "--scene", "reverse-into-bay", "--search", "off", "--json", "--quiet",
                              "--out", str(tmp_path / "k.nc")])
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    assert info["model"] == "kinematic" and info["feasible"] and info["stages"][-1]["stage"] == "kinematic"
    import xarray as xr

    with xr.open_dataset(tmp_path / "k.nc") as ds:
        assert ds.attrs["model"] == "kinematic" and "acceleration" in ds and "force" not in ds
    res = runner.invoke(app, ["plan", "--method", "optimal", "--model", "kinematic", "--preset", "car-caravan",
                              "--replay"])
    assert res.exit_code == 2 and "kinematic plan" in res.output


def test_the_scene_figure_of_a_kinematic_plan_draws_its_acceleration(bay):
    """A kinematic plan has no traction (its control is B0's acceleration): its figure draws that instead."""
    import matplotlib.pyplot as plt

    from ntrailer.plot.plan import plot_scene

    _, ds = bay
    assert "force" not in ds
    fig = plot_scene(ds)
    labels = [a.get_ylabel() for a in fig.axes]
    assert any(label.startswith("acceleration (m/s^2)") for label in labels), labels
    line = next(a for a in fig.axes if a.get_ylabel().startswith("acceleration")).lines[0]
    assert np.array_equal(line.get_ydata(), ds.acceleration.values)
    plt.close(fig)
