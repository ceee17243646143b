"""Path following by NMPC (ntrailer.plan.predictive): on the plan it steers as the plan does, it brings a convoy
from an offset back onto the plan forward and reversing, within the steering's lock and rate, and it reports its
solve times; bad settings are named."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import Vehicle
from ntrailer.cli import app
from ntrailer.errors import NTrailerError
from ntrailer.plan import Waypoints, plan
from ntrailer.plan.following import follow, plan_states
from ntrailer.plan.predictive import PredictiveFollower

RIG = Vehicle(mass=[1.0, 0.5], inertia=[0.5, 0.2], com=[0.3, 0.0], drawbar=[1.0], hitch_offset=[0.0],
              wheelbase=0.8, steer_max=0.6, steer_rate_max=1.5)


@pytest.fixture(scope="module")
def plans():
    forward = plan(RIG, Waypoints([[0.0, 0.0], [5.0, 0.0], [9.0, 1.0]]), speed=0.5, dt=0.1)
    reverse = plan(RIG, Waypoints([[0.0, 0.0], [-5.0, 0.0], [-9.0, 1.0]]), direction="reverse", speed=0.5, dt=0.1)
    return {"forward": forward, "reverse": reverse}


def test_on_the_plan_it_steers_as_the_plan_does(plans):
    p = plans["forward"]
    Y, W = plan_states(p)
    scale = np.abs(W[:, 1]).max()
    for j in (15, 20):  # a fresh follower at the plan's own state: its first move is the plan's steering rate
        k = PredictiveFollower(p, knots=8, steps=20, horizon=2.0)
        assert k(float(p.time[j]), Y[j])[1] == pytest.approx(W[j, 1], abs=0.05 * scale)


@pytest.mark.parametrize("way, solver", [("forward", "ipopt"), ("reverse", "ipopt"), ("reverse", "fatrop")])
def test_from_an_offset_it_returns_to_the_plan_within_the_steerings_limits(plans, way, solver):
    # (FATROP solves the same stage-by-stage program by its Riccati recursion: the same requirements hold)
    p = plans[way]
    lqr = follow(p, offset=0.2)
    nmpc = follow(p, offset=0.2, follower="nmpc", solver=solver)
    t = json.loads(nmpc.attrs["nmpc"])
    assert 0.5 * nmpc.sizes["time"] < t["solves"] <= nmpc.sizes["time"] - 1 and t["fallbacks"] == 0 and t["worst_s"] >= t["median_s"] > 0
    assert nmpc.attrs["follower"] == "nmpc" and lqr.attrs["follower"] == "lqr"
    assert nmpc.attrs["max_path_deviation"] <= 0.2 + 1e-3  # it never strays further than it started
    assert nmpc.attrs["final_position_error"] < 0.02 and nmpc.attrs["final_heading_error"] < 0.02
    assert np.abs(nmpc.steer.values).max() <= RIG.steer_max
    assert np.abs(nmpc.steer_rate.values).max() <= RIG.steer_rate_max * (1 + 1e-9)


@pytest.mark.parametrize("kw, field", [({"horizon": -1.0}, "horizon"), ({"steps": 1}, "steps"),
                                       ({"r_steer": 0.0}, "r_steer"), ({"solver": "snopt"}, "solver")])
def test_bad_settings_are_named(plans, kw, field):
    with pytest.raises(NTrailerError) as e:
        PredictiveFollower(plans["forward"], knots=4, **kw)
    assert e.value.field == field


def test_the_follower_is_named_and_a_torque_steered_b0_keeps_the_lqr(plans):
    with pytest.raises(NTrailerError) as e:
        follow(plans["forward"], follower="pid")
    assert e.value.field == "follower"
    sled = Vehicle(mass=[1.0], inertia=[0.5])
    with pytest.raises(NTrailerError) as e:
        follow(plan(sled, Waypoints([[0.0, 0.0], [4.0, 0.0]]), speed=1.0, dt=0.1), follower="nmpc")
    assert e.value.field == "vehicle" and "a steered tractor" in str(e.value)


def test_the_command_line_follows_by_nmpc_and_prints_its_solve_times(tmp_path):
    (tmp_path / "rig.toml").write_text("[vehicle]\nmass = [1.0, 0.5]\ninertia = [0.5, 0.2]\ncom = [0.3, 0.0]\n"
                                       "drawbar = [1.0]\nwheelbase = 0.8\nsteer_max = 0.6\nsteer_rate_max = 1.5\n")
    runner = CliRunner(env={"COLUMNS": "250"})
    base = ["plan", "--config", str(tmp_path / "rig.toml"), "--maneuver", "reverse-into-bay", "--quiet"]
    res = runner.invoke(app, [*base, "--replay", "--feedback", "path", "--follower", "nmpc", "--offset", "0.1"])
    assert res.exit_code == 0, res.output
    assert "NMPC over" in res.output and "median" in res.output
    res = runner.invoke(app, [*base, "--follower", "nmpc"])
    assert res.exit_code == 2 and "--follower nmpc" in res.output and "Traceback" not in res.output
