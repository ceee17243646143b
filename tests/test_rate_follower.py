"""The rate-weighted LQR (ntrailer.plan.rate_lqr.RateFollower): the steering angle a state of the design and its rate
the input; on the plan it applies the plan's inputs, it brings a convoy back from an offset within its rate limit, and
it backs the truck with dolly and semitrailer into its bay through the closed loop of a real truck (noise, delays, a
lagging servo, a plant 17 % lighter than the controller's model)."""

import json
import math

import numpy as np
import pytest

from ntrailer import NTrailerError, Vehicle
from ntrailer.plan import Waypoints, plan
from ntrailer.plan.closed_loop import Actuator, Sensors, Steering
from ntrailer.plan.following import follow, plan_states
from ntrailer.plan.rate_lqr import RateFollower

RIG = Vehicle(mass=[1.0, 0.5], inertia=[0.5, 0.2], com=[0.3, 0.0], drawbar=[1.0], hitch_offset=[0.0],
              wheelbase=0.8, steer_max=0.6, steer_rate_max=0.5)


@pytest.fixture(scope="module")
def bend():
    return plan(RIG, Waypoints([[0.0, 0.0], [5.0, 0.0], [9.0, 1.0]]), speed=0.5, dt=0.05)


def test_on_the_plan_it_steers_as_the_plan_does(bend):
    # on the plan the error is zero: the plan's own steering rate; the traction is the speed loop of the LQR follower
    # it shares (at the same state, the same force)
    from ntrailer.plan.following import LateralFollower

    k, lqr = RateFollower(bend, knots=12), LateralFollower(bend, knots=12)
    Y, W = plan_states(bend)
    for j in (30, 45, 60, 75, 90, 105):  # (forward, within the nearest-point search window)
        out = k(float(bend.time[j]), Y[j])
        assert out[1] == pytest.approx(W[j, 1], abs=1e-9)
        assert out[0] == pytest.approx(lqr(float(bend.time[j]), Y[j])[0], abs=1e-12)


def test_it_brings_a_convoy_back_from_an_offset(bend):
    # from 0.2 to the side: back within 2 cm of the path at the end, never further off than it started (the rate
    # within its limit is the law's own clip, so not asserted here)
    run = follow(bend, offset=0.2, follower="rate-lqr")
    assert run.attrs["final_position_error"] < 0.05 and float(run.path_deviation[-20:].max()) < 0.02
    assert run.attrs["max_path_deviation"] <= 0.2 + 1e-3
    assert run.attrs["follower"] == "rate-lqr"


def test_bad_weights_are_named(bend):
    for kw, field in (({"q_delta": 0.0}, "q_delta"), ({"r_rate": -1.0}, "r_rate"), ({"r_rate": math.nan}, "r_rate")):
        with pytest.raises(NTrailerError) as e:
            RateFollower(bend, knots=4, **kw)
        assert e.value.field == field
    torque = Vehicle(mass=[1.0, 0.5], inertia=[0.5, 0.2], com=[0.3, 0.0], drawbar=[1.0], hitch_offset=[0.0])
    p = plan(torque, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=0.5, dt=0.1)
    with pytest.raises(NTrailerError) as e:
        follow(p, follower="rate-lqr")
    assert e.value.field == "vehicle"


@pytest.fixture(scope="module")
def truck_bay():
    from ntrailer import presets
    from ntrailer.plan.optimal import optimal_plan, scene

    truck = presets.preset("truck-dolly-semitrailer")
    return truck, optimal_plan(truck, scene("reverse-into-bay", truck, steer_reserve=0.2, max_speed=1.5))


@pytest.mark.slow
@pytest.mark.parametrize("follower", ["rate-lqr", "nmpc"])
def test_the_truck_backs_into_its_bay_through_a_real_trucks_loop(truck_bay, follower):
    # the loop: 20 Hz, GNSS 5 cm / 0.01 rad, encoders 0.005 rad, 100 ms of delay each way, a 0.2 s
    # steering servo, the plant 16.6 % lighter than the model (seed 3's draw in the Monte-Carlo); the rate LQR (and
    # the NMPC, both asking the servo for the angle their rates integrate to) on the filter's readings carried
    # forward through the delays ends within the docking criterion (15 cm, 0.1 rad) and never folds the convoy
    # beyond the plan's own articulation by more than 0.1 rad
    truck, ds = truck_bay
    run = follow(ds, model_error=-0.166, dt=0.05, follower=follower, predict=True,
                 sensors=Sensors(position=0.05, heading=0.01, articulation=0.005, delay=2, filtered=True, seed=3),
                 steering=Steering(tau=0.2, delay=2), traction=Actuator(delay=2))
    assert run.attrs["final_position_error"] < 0.15 and run.attrs["final_heading_error"] < 0.1
    assert float(np.max(np.abs(run.alpha))) < float(np.max(np.abs(ds.alpha))) + 0.1
    assert "commanded_steer" in run and float(np.max(np.abs(run.steer))) <= truck.steer_max


def test_the_command_line_drives_the_loop_it_is_told(tmp_path):
    # every flag of the loop applies and is named in the replay's record
    from typer.testing import CliRunner

    from ntrailer.cli import app

    res = CliRunner().invoke(app, [
        "plan", "--method", "optimal", "--preset", "car-caravan", "--scene", "loading-dock", "--replay", "--feedback",
        "path", "--sensor-noise", "0.05,0.01,0.005", "--sensor-delay", "2", "--actuator-delay", "2", "--steering",
        "servo", "--steer-lag", "0.2", "--antenna", "last", "--filter", "--predict", "--control-period", "0.05",
        "--follower", "rate-lqr", "--json", "--quiet"])
    assert res.exit_code == 0, res.output
    rep = json.loads(res.stdout)["replay"]
    loop = rep["loop"]
    assert loop["servo"] is True and loop["predict"] is True and loop["period"] == 0.05
    assert loop["sensors"]["antenna"] == "last" and loop["sensors"]["filtered"] is True
    assert loop["steering"] == {"tau": 0.2, "delay": 2, "rate": None} and loop["sensors"]["delay"] == 2
    assert rep["final_position_error"] < 0.15
