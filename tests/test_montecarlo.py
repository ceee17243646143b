"""Monte-Carlo of a followed plan (ntrailer.plan.montecarlo, ntrailer montecarlo): each run is follow() with its
seed's draws (checked run by run against follow itself), the summary counts what the runs did, the seeds make it
reproducible, a Dask cluster gives the same runs as this process, and bad input is named."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import NTrailerError, Vehicle
from ntrailer.cli import app
from ntrailer.plan import Waypoints, plan
from ntrailer.plan.closed_loop import Sensors
from ntrailer.plan.following import follow
from ntrailer.plan.montecarlo import Spread, montecarlo

# a car-like tractor with an on-axle trailer along a bend (a flat plan: quick to follow)
RIG = Vehicle(mass=[1.0, 0.5], inertia=[0.5, 0.2], com=[0.3, 0.0], drawbar=[1.0], hitch_offset=[0.0],
              wheelbase=0.8, steer_max=0.6, steer_rate_max=1.5)


@pytest.fixture(scope="module")
def bend():
    return plan(RIG, Waypoints([[0.0, 0.0], [5.0, 0.0], [9.0, 1.0]]), speed=0.5, dt=0.1)


def test_each_run_is_the_plan_followed_with_its_seeds_draws(bend):
    spread = Spread(position=0.02, heading=0.01, mass_error=0.2, offset=0.05)
    mc = montecarlo(bend, 2, spread=spread, seed=10, scheduler="synchronous")
    assert mc.seed.values.tolist() == [10, 11]
    for i, seed in enumerate(mc.seed.values.tolist()):
        rng = np.random.default_rng(seed)  # the draws, in the documented order
        share, off = rng.uniform(-0.2, 0.2), rng.normal(0.0, 0.05)
        assert mc.mass_error.values[i] == share and mc.offset.values[i] == off
        alone = follow(bend, offset=off, model_error=share, seed=seed,
                       sensors=Sensors(position=0.02, heading=0.01, delay=0, seed=seed))
        assert mc.final_position_error.values[i] == alone.attrs["final_position_error"]
        assert mc.max_path_deviation.values[i] == alone.attrs["max_path_deviation"]
    ok = (mc.final_position_error <= 0.15) & (mc.final_heading_error <= 0.1) & ~mc.jackknife & ~mc.skid
    assert mc.success.values.tolist() == ok.values.tolist()
    assert mc.attrs["successes"] == int(ok.sum()) and mc.attrs["success_rate"] == float(ok.mean())
    assert mc.final_position_error.values[0] != mc.final_position_error.values[1]  # two seeds, two runs


def test_a_run_of_a_real_trucks_loop_is_follow_with_that_loop(bend):
    # the servo, the antenna, the filter, the prediction, the controller's period and the follower reach follow()
    from ntrailer.plan.closed_loop import Actuator, Steering

    spread = Spread(position=0.02, heading=0.01, articulation=0.005, sensor_delay=2, actuator_delay=2, steer_lag=0.2,
                    servo=True, antenna="last", filtered=True, predict=True, period=0.05, follower="rate-lqr")
    mc = montecarlo(bend, 1, spread=spread, seed=4, scheduler="synchronous")
    alone = follow(bend, seed=4, dt=0.05, follower="rate-lqr", predict=True,
                   sensors=Sensors(position=0.02, heading=0.01, articulation=0.005, delay=2, seed=4, antenna="last",
                                   filtered=True),
                   steering=Steering(tau=0.2, delay=2), traction=Actuator(delay=2))
    assert mc.final_position_error.values[0] == alone.attrs["final_position_error"]
    assert json.loads(alone.attrs["loop"])["period"] == 0.05 and mc.success.values[0]
    assert json.loads(mc.attrs["spread"])["follower"] == "rate-lqr"


def test_the_success_criterion_is_the_tolerance(bend):
    strict = montecarlo(bend, 1, tolerance=(1e-9, 1e-9), scheduler="synchronous")
    loose = montecarlo(bend, 1, tolerance=(10.0, 3.0), scheduler="synchronous")
    assert strict.attrs["success_rate"] == 0.0 and loose.attrs["success_rate"] == 1.0
    assert strict.attrs["jackknives"] == 0 and strict.attrs["skids"] == 0 and strict.attrs["failures"] == 0


def test_a_dask_cluster_runs_the_same_runs(bend):
    spread = Spread(position=0.02, steer_lag=0.1)
    here = montecarlo(bend, 2, spread=spread, seed=5, scheduler="synchronous")
    there = montecarlo(bend, 2, spread=spread, seed=5, workers=2)
    for k in ("final_position_error", "final_heading_error", "max_path_deviation", "success"):
        assert there[k].values.tolist() == here[k].values.tolist(), k


@pytest.mark.parametrize("kw, field", [({"runs": 0}, "runs"), ({"spread": "noisy"}, "spread"),
                                       ({"tolerance": (0.1,)}, "tolerance"), ({"tolerance": (0.1, -1)}, "tolerance"),
                                       ({"scheduler": "nowhere"}, "scheduler"), ({"workers": 0}, "workers")])
def test_bad_input_is_named(bend, kw, field):
    with pytest.raises(NTrailerError) as e:
        montecarlo(bend, **({"runs": 2} | kw))
    assert e.value.field == field


@pytest.mark.parametrize("kw, field", [({"position": -0.1}, "position"), ({"mass_error": 1.0}, "mass_error"),
                                       ({"sensor_delay": -1}, "sensor_delay"), ({"steer_lag": float("nan")},
                                                                                "steer_lag"),
                                       ({"predict": True}, "spread.predict"), ({"antenna": "roof"}, "spread.antenna"),
                                       ({"period": 0.0}, "spread.period"), ({"follower": "pid"}, "spread.follower"),
                                       ({"servo": "yes"}, "spread.servo"), ({"solver": "snopt"}, "spread.solver")])
def test_a_bad_spread_is_named(kw, field):
    with pytest.raises(NTrailerError) as e:
        Spread(**kw)
    assert e.value.field == field


def test_the_command_line_runs_a_saved_plan_and_writes_its_table_and_figure(tmp_path, bend):
    from ntrailer.io import save_trajectory

    save_trajectory(bend, tmp_path / "p.nc")
    runner = CliRunner(env={"COLUMNS": "250"})
    args = ["montecarlo", str(tmp_path / "p.nc"), "--runs", "2", "--sensor-noise", "0.02,0.01,0", "--mass-error", "0.1",
            "--joints", "last", "--scheduler", "synchronous", "--out", str(tmp_path / "mc.nc"), "--plot", str(tmp_path / "mc.png")]
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["runs"] == 2 and 0 <= out["success_rate"] <= 1 and out["spread"]["mass_error"] == 0.1
    assert out["spread"]["joints"] == "last"
    assert (tmp_path / "mc.nc").exists() and (tmp_path / "mc.png").stat().st_size > 0
    res = runner.invoke(app, [*args, "--overwrite"])
    assert res.exit_code == 0 and "2 runs:" in res.output and "figure:" in res.output
    res = runner.invoke(app, ["montecarlo", str(tmp_path / "p.nc"), "--runs", "1", "--scheduler", "synchronous",
                              "--steering", "servo", "--steer-lag", "0.1", "--predict", "--filter", "--antenna", "last",
                              "--control-period", "0.05", "--follower", "rate-lqr", "--json"])
    assert res.exit_code == 0, res.output
    sp = json.loads(res.stdout)["spread"]
    assert (sp["servo"], sp["predict"], sp["filtered"], sp["antenna"], sp["period"], sp["follower"]) == (
        True, True, True, "last", 0.05, "rate-lqr")
    for bad, needle in ((["--runs", "0"], "`runs`"), (["--sensor-noise", "0.1"], "three standard deviations"),
                        (["--tolerance", "0.1"], "DISTANCE,HEADING"), (["--mu", "0"], "--mu"),
                        (["--joints", "gps"], "'gps' is not one of"), (["--predict"], "spread.predict"),
                        (["--control-period", "-1"], "spread.period")):
        res = runner.invoke(app, ["montecarlo", str(tmp_path / "p.nc"), "--scheduler", "synchronous", *bad,
                                  "--out", str(tmp_path / "no.nc")])
        assert res.exit_code == 2 and needle in res.output and "Traceback" not in res.output, res.output
        assert not (tmp_path / "no.nc").exists()


def test_a_scheduler_that_does_not_answer_is_named(bend, monkeypatch):
    """The Monte-Carlo opens its cluster as the sweep does (ntrailer.sweep.runner.dask_client): an address where no
    scheduler listens ends in one error naming it, within the connect timeout (shortened here)."""
    from ntrailer.sweep import runner

    monkeypatch.setattr(runner, "CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(NTrailerError) as e:
        montecarlo(bend, 1, scheduler="tcp://127.0.0.1:9")
    assert e.value.field == "scheduler" and "no Dask scheduler answered at 'tcp://127.0.0.1:9'" in str(e.value)
