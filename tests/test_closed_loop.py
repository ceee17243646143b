"""The loop between a controller and the truck (ntrailer.plan.closed_loop): sensor noise of the stated deviation,
delays of exactly the stated samples, an actuator lag on its closed form, and a path follower that still holds a plan
through them."""

import json
import math

import numpy as np
import pytest

from ntrailer import State, Vehicle
from ntrailer.errors import NTrailerError
from ntrailer.plan import Waypoints, plan
from ntrailer.plan.closed_loop import Actuator, Loop, Sensors
from ntrailer.plan.following import follow
from ntrailer.plan.sampled import sampled_run


def test_sensor_noise_has_the_stated_deviation_and_the_delay_is_exact():
    n, period = 2, 0.1
    rng = np.random.default_rng(7)
    states = rng.normal(size=(4000, n + 5))
    loop = Loop(lambda t, y: (0.0, 0.0), n, period, sensors=Sensors(position=0.05, heading=0.01,
                                                                    articulation=0.002, seed=3))
    seen = np.array([loop.read(y) for y in states])
    err = seen - states
    # the sample deviation of 4000 (8000) normal draws is within 5 % of sigma (its standard error: 1.1 %, 0.8 %)
    assert np.std(err[:, n + 2 : n + 4]) == pytest.approx(0.05, rel=0.05)
    assert np.std(err[:, n + 4]) == pytest.approx(0.01, rel=0.05)
    assert np.std(err[:, 2 : 2 + n]) == pytest.approx(0.002, rel=0.05)
    assert np.all(err[:, :2] == 0) and abs(np.mean(err[:, n + 2])) < 3 * 0.05 / math.sqrt(4000)
    late = Loop(lambda t, y: (0.0, 0.0), n, period, sensors=Sensors(delay=3))
    seen = np.array([late.read(y) for y in states[:50]])
    assert np.array_equal(seen[3:], states[:47]) and np.array_equal(seen[:3], states[[0, 0, 0]])


def test_a_steering_lag_follows_its_closed_form_and_its_limit_on_the_plant():
    # a constant steering-rate command of 0.2 rad/s through a lag of 0.4 s and a delay of 2 samples, on the plant:
    # the delivered rate at sample k is 0.2 (1 - exp(-(k - 1) h / tau)) from the third sample (0 before), the angle
    # its integral, and a limit of 0.15 rad/s caps it
    car = Vehicle(mass=[1500.0], inertia=[2500.0], wheelbase=2.7, steer_max=0.6, steer_rate_max=1.0)
    h, tau = 0.05, 0.4
    times = np.arange(0.0, 2.0 + h / 2, h)
    for limit in (None, 0.15):
        loop = Loop(lambda t, y: (0.0, 0.2), 0, h, second=Actuator(tau=tau, delay=2, limit=limit))
        run = sampled_run(car, State(s=1.0, steer=0.0), loop, times)
        k = np.arange(len(times) - 1)
        want = np.where(k >= 2, 0.2 * (1 - np.exp(-(k - 1) * h / tau)), 0.0)
        if limit is not None:
            want = np.minimum(want, limit)
        assert np.allclose(run.steer_rate.values[:-1], want, rtol=0, atol=1e-12)
        assert float(run.steer.values[-1]) == pytest.approx(float(np.sum(want) * h), abs=1e-9)


def test_a_path_follower_holds_a_plan_through_noise_delay_and_lag():
    sled = Vehicle(mass=[1.0, 0.5], inertia=[0.5, 0.2], com=[0.3, 0.0], drawbar=[1.0], hitch_offset=[0.0],
                   wheelbase=0.8, steer_max=0.6, steer_rate_max=1.5)
    p = plan(sled, Waypoints([[0.0, 0.0], [6.0, 0.0], [12.0, 1.5]]), speed=0.5, dt=0.1)
    exact = follow(p)
    noisy = follow(p, sensors=Sensors(position=0.02, heading=0.01, articulation=0.01, delay=1, seed=1),
                   steering=Actuator(tau=0.2, delay=1), traction=Actuator(tau=0.3))
    assert "seen_x" not in exact and "commanded_force" in noisy
    assert json.loads(noisy.attrs["loop"])["steering"] == {"tau": 0.2, "delay": 1, "limit": None}
    seen_err = noisy.seen_x.values[1:-1] - noisy.axle_x.values[:-2, 0]  # one sample late, then noise of 0.02
    assert np.std(seen_err) == pytest.approx(0.02, rel=0.3)
    assert noisy.attrs["max_path_deviation"] < 0.2 and noisy.attrs["final_position_error"] < 0.3
    assert exact.attrs["max_path_deviation"] <= noisy.attrs["max_path_deviation"]


def test_bad_loop_settings_are_named():
    for build, field in ((lambda: Sensors(position=-1.0), "sensors.position"), (lambda: Sensors(delay=10**6),
                         "sensors.delay"), (lambda: Actuator(tau=float("nan")), "actuator.tau"),
                         (lambda: Actuator(limit=0.0), "actuator.limit")):
        with pytest.raises(NTrailerError) as e:
            build()
        assert e.value.field == field


def test_a_plant_whose_geometry_is_off_by_a_share_is_drawn_within_it_and_still_followed():
    sled = Vehicle(mass=[1.0, 0.5], inertia=[0.5, 0.2], com=[0.3, 0.0], drawbar=[1.0], hitch_offset=[0.0],
                   wheelbase=0.8, steer_max=0.6, steer_rate_max=1.5)
    p = plan(sled, Waypoints([[0.0, 0.0], [6.0, 0.0], [12.0, 1.5]]), speed=0.5, dt=0.1)
    run = follow(p, geometry_error=0.2, seed=4)
    plant = json.loads(run.attrs["plant"])
    assert abs(plant["drawbar"][0] - 1.0) <= 0.2 and plant["drawbar"][0] != 1.0
    assert abs(plant["com"][0] - 0.3) <= 0.2 * 0.3 and plant["com"][1] == 0.0 and plant["hitch_offset"] == [0.0]
    assert run.attrs["max_path_deviation"] < 0.2
    assert follow(p, geometry_error=0.2, seed=4).attrs["plant"] == run.attrs["plant"]  # seeded: the same draw
    with pytest.raises(NTrailerError) as e:
        follow(p, geometry_error=1.5)
    assert e.value.field == "geometry_error"
