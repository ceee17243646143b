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


# -- the steering servo, the antenna on the last body, the filtered readings, the prediction through the delays --

CAR = Vehicle(mass=[1500.0], inertia=[2500.0], wheelbase=2.7, steer_max=0.6, steer_rate_max=1.0)
RIG = Vehicle(mass=[1.0, 0.5, 0.4], inertia=[0.5, 0.2, 0.15], com=[0.3, 0.0, 0.0], drawbar=[1.0, 1.4],
              hitch_offset=[0.4, 0.0], wheelbase=0.8, steer_max=0.6, steer_rate_max=1.5)


class Angles:
    """A law that asks a servo for the angles ``c(k)`` at the samples (and a rate of zero otherwise)."""

    def __init__(self, c):
        self.c, self.k = c, 0

    def __call__(self, t, y):
        return np.zeros(2)

    def command(self, t, y):
        self.k += 1
        return np.array([0.0, self.c(self.k - 1)])


@pytest.mark.parametrize("tau, rate", [(0.4, None), (0.0, 0.1), (0.3, 0.08)])
def test_a_steering_servo_turns_the_wheels_by_its_closed_form_within_its_rate(tau, rate):
    # a step of 0.3 rad asked at every sample, two samples of delay, on the plant: the angle at sample k is the
    # first-order lag's 0.3 (1 - exp(-(k - 2) h / tau)) from the second sample on; a rate limit r caps each
    # sample's move at r h (closed form: min(0.3, r h (k - 2)) without a lag); the run's own angle, not the loop's
    from ntrailer.plan.closed_loop import Steering

    h = 0.05
    times = np.arange(0.0, 3.0 + h / 2, h)
    loop = Loop(Angles(lambda k: 0.3), 0, h, second=Steering(tau=tau, delay=2, rate=rate), lock=CAR.steer_max,
                vehicle=CAR)
    run = sampled_run(CAR, State(s=1.0, steer=0.0), loop, times)
    k = np.arange(len(times))
    lag = np.where(k >= 2, 0.3 * (1 - np.exp(-(k - 2) * h / max(tau, 1e-300))), 0.0) if tau else np.where(
        k >= 3, 0.3, 0.0)
    if rate is not None:  # the rate-limited lag, sample by sample (each move the lag's, at most r h)
        want = [0.0]
        for j in range(1, len(times)):
            target = 0.3 if j - 1 >= 2 else want[-1]
            end = target + (want[-1] - target) * math.exp(-h / tau) if tau else target
            want.append(want[-1] + float(np.clip(end - want[-1], -rate * h, rate * h)))
        lag = np.array(want)
        if not tau:
            assert np.allclose(lag, np.minimum(0.3, rate * h * np.maximum(k - 2, 0)), atol=1e-12)
        assert np.max(np.abs(np.diff(run.steer.values))) <= rate * h * (1 + 1e-9)
    assert np.allclose(run.steer.values, lag, rtol=0, atol=1e-9)


def test_a_servo_stops_at_the_lock_and_is_refused_without_one():
    from ntrailer.plan.closed_loop import Steering

    h = 0.05
    loop = Loop(Angles(lambda k: 5.0), 0, h, second=Steering(), lock=CAR.steer_max, vehicle=CAR)
    run = sampled_run(CAR, State(s=1.0, steer=0.0), loop, np.arange(0.0, 2.0, h))
    assert float(run.steer.max()) <= CAR.steer_max and float(run.steer.values[-1]) > 0.99 * CAR.steer_max
    for build, field in ((lambda: Loop(Angles(lambda k: 0.0), 0, h, second=Steering()), "steering"),
                         (lambda: Loop(lambda t, y: (0.0, 0.0), 0, h, second=Steering(), lock=0.6), "steering"),
                         (lambda: Steering(tau=-1.0), "steering.tau"), (lambda: Steering(rate=0.0), "steering.rate"),
                         (lambda: Loop(lambda t, y: (0.0, 0.0), 0, h, predict=True, vehicle=CAR), "predict")):
        with pytest.raises(NTrailerError) as e:
            build()
        assert e.value.field == field


def test_an_antenna_on_the_last_body_reads_the_plants_last_axle_whatever_the_geometry():
    # the plant's drawbars and hitch offset 10 % off the controller's: the last axle the controller places from its
    # reading (its own geometry) is the plant's own, with the noise of the stated deviation and no bias, while its
    # B0 is off by the geometry's error; the chain is computed here from the states (independent of the loop)
    from ntrailer.bodies import chain

    n = RIG.n
    plant = RIG.replace(drawbar=[1.1, 1.54], hitch_offset=[0.44, 0.0])
    rng = np.random.default_rng(5)
    states = rng.normal(scale=[1.0, 0.1, 0.3, 0.3, 3.0, 3.0, 3.0][: n + 5], size=(3000, n + 5))
    loop = Loop(lambda t, y: (0.0, 0.0), n, 0.1, vehicle=RIG, plant=plant,
                sensors=Sensors(position=0.02, heading=0.01, antenna="last", seed=2))
    seen = np.array([loop.read(y) for y in states])

    def last(y, v):
        X, Y, H = chain(y[n + 2], y[n + 3], y[n + 4], y[2 : 2 + n], v.drawbar, v.hitch_offset, math)
        return np.array([X[-1], Y[-1], (H[-1] + math.pi) % (2 * math.pi) - math.pi])
    err = np.array([last(z, RIG) - last(y, plant) for z, y in zip(seen, states)])
    err[:, 2] = (err[:, 2] + math.pi) % (2 * math.pi) - math.pi
    assert np.std(err[:, :2]) == pytest.approx(0.02, rel=0.05) and np.std(err[:, 2]) == pytest.approx(0.01, rel=0.05)
    assert np.all(np.abs(np.mean(err, axis=0)) < 3 * np.array([0.02, 0.02, 0.01]) / math.sqrt(3000))
    b0 = np.hypot(*(seen[:, n + 2 : n + 4] - states[:, n + 2 : n + 4]).T)
    assert np.median(b0) > 0.1  # B0 placed through the controller's (wrong) geometry
    with pytest.raises(NTrailerError) as e:
        Sensors(antenna="last", joints="pose")
    assert e.value.field == "sensors.antenna"


def test_filtered_readings_are_closer_to_the_truth_than_the_readings():
    # a convoy following a flat plan at 20 Hz, read with 5 cm, 0.02 rad and 0.01 rad of noise: the filter's pose and
    # shape err by less than half the readings' deviation (the truth: the plant's state at each sample)
    rig = RIG.replace(hitch_offset=[0.0, 0.0])  # on the axles: a flat plan
    p = plan(rig, Waypoints([[0.0, 0.0], [6.0, 0.0], [12.0, 1.5]]), speed=0.5, dt=0.05)
    run = follow(p, sensors=Sensors(position=0.05, heading=0.02, articulation=0.01, filtered=True, seed=4))
    n = rig.n
    rows = slice(40, -1)  # after the filter has settled
    ex = run.seen_x.values[rows] - run.axle_x.values[rows, 0]
    eth = (run.seen_theta.values[rows] - run.theta.values[rows] + math.pi) % (2 * math.pi) - math.pi
    ea = run.seen_alpha.values[rows] - run.alpha.values[rows]
    assert np.sqrt(np.mean(ex ** 2)) < 0.5 * 0.05 and np.sqrt(np.mean(eth ** 2)) < 0.5 * 0.02
    assert np.sqrt(np.mean(ea ** 2)) < 0.5 * 0.01 and ea.shape[1] == n
    assert run.attrs["max_path_deviation"] < 0.1


def test_the_prediction_carries_a_late_reading_to_the_state_the_command_meets():
    # the truth: the kinematic model (spec §15) integrated here by DOP853 at a constant front-wheel speed, the
    # steering moved by the servo's closed form towards the angles asked two samples before; the loop reads it
    # three samples late and predicts it forward: its prediction at sample k is the truth at sample k + 2
    from scipy.integrate import solve_ivp

    from ntrailer.kinematic import kinematic_field
    from ntrailer.plan.closed_loop import Steering

    n, h, tau, s = RIG.n, 0.05, 0.2, 0.8
    asked = lambda k: 0.25 * math.sin(0.15 * k)  # noqa: E731
    K = 60
    delta, q = [0.0], [np.array([0.0, 0.0, 0.1, 0.05, -0.03])]
    for k in range(K + 3):
        target = asked(k - 2) if k >= 2 else delta[-1]
        end = target + (delta[-1] - target) * math.exp(-h / tau)
        r = (end - delta[-1]) / h
        d0 = delta[-1]
        sol = solve_ivp(lambda t, z: kinematic_field(z, s * math.cos(d0 + r * t), d0 + r * t, RIG), (0.0, h), q[-1],
                        method="DOP853", rtol=1e-12, atol=1e-12)
        q.append(sol.y[:, -1])
        delta.append(end)
    states = [np.concatenate([[s, delta[k]], q[k][3:], q[k][:3]]) for k in range(K + 3)]
    loop = Loop(Angles(asked), n, h, vehicle=RIG, sensors=Sensors(delay=3), second=Steering(tau=tau, delay=2),
                lock=RIG.steer_max, predict=True)
    for k in range(K):
        z = loop.read(states[k])
        loop.act(loop.law.command(h * k, z))
        if k >= 3:
            assert np.allclose(z, states[k + 2], rtol=0, atol=1e-6), k
