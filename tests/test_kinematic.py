"""The kinematic model (spec §15) against the inertial model's own motion and a closed form."""

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from ntrailer import Inputs, Sine, State, Vehicle, presets, simulate
from ntrailer.errors import NTrailerError
from ntrailer.kinematic_simulation import simulate_kinematic


def test_a_steered_run_s_speed_and_steering_reproduce_its_headings():
    # spec §15's check: a steered, off-axle, forced n = 3 convoy of spec §13, driven by a sine steering angle and
    # traction; its rear-axle speed u(t) (sampled, splined) and the same steering angle drive the kinematic model
    v = Vehicle(mass=[3.0, 1.0, 1.5, 0.8], inertia=[1.2, 0.3, 0.9, 0.2], com=[0.4, 0.1, -0.2, 0.3],
                drawbar=[0.5, 2.2, 1.3], hitch_offset=[-0.3, 0.4, 0.0], wheelbase=1.4, steer_max=0.7,
                steer_rate_max=10.0)
    steer = Sine(offset=0.05, amplitude=0.3, period=7.0)
    start = State(s=1.0, steer=float(steer(0.0)), alpha=[0.1, -0.2, 0.15])
    run = simulate(v, start, 12.0, dt=0.005, engine="heyoka", inputs=Inputs(force=Sine(offset=0.4, amplitude=0.6,
                                                                                          period=5.0), steer=steer))
    u = CubicSpline(run.time.values, run.u.values)
    kin = simulate_kinematic(v, start, 12.0, speed=lambda t, z: float(u(t)), steer=steer, dt=0.005, tol=1e-12)
    assert kin.attrs["model"] == "kinematic" and "energy" not in kin
    assert np.max(np.abs(kin.heading.values - run.heading.values)) < 2e-8
    assert np.max(np.hypot(kin.axle_x.values - run.axle_x.values, kin.axle_y.values - run.axle_y.values)) < 1e-7


def test_one_off_axle_trailer_settles_on_its_closed_form_circle():
    # B0's rear axle on a circle of R0 = L / tan(delta); the hitch b behind it turns on sqrt(R0^2 + b^2); the
    # trailer's axle, l behind the hitch and moving along its own axis, on R1 = sqrt(R0^2 + b^2 - l^2) about the
    # same centre, at the shape angle alpha = atan(b / R0) + atan(l / R1) (the hitch seen from both axles)
    truck = presets.preset("tractor-semitrailer")
    L, b, ell = truck.wheelbase, truck.hitch_offset[0], truck.drawbar[0]
    delta = 0.3
    R0 = L / math.tan(delta)
    R1 = math.sqrt(R0**2 + b**2 - ell**2)
    run = simulate_kinematic(truck, State(s=0.0, steer=delta, alpha=[0.0]), 200.0, speed=2.0, steer=delta, dt=0.5)
    x, y, th = (float(run[k][-1]) for k in ("x", "y", "theta"))
    cx, cy = x - R0 * math.sin(th), y + R0 * math.cos(th)  # the centre, to B0's left
    r1 = math.hypot(float(run.axle_x[-1, 1]) - cx, float(run.axle_y[-1, 1]) - cy)
    assert r1 == pytest.approx(R1, rel=1e-8)
    assert float(run.alpha[-1, 0]) == pytest.approx(math.atan(b / R0) + math.atan(ell / R1), abs=1e-8)
    assert float(run.axle_speed[-1, 1]) == pytest.approx(2.0 * R1 / R0, rel=1e-8)  # the same yaw rate u / R0


def test_a_front_wheel_speed_is_its_rear_axle_image():
    car = presets.preset("car-caravan")
    start = State(s=0.0, steer=0.2, alpha=[0.0])
    a = simulate_kinematic(car, start, 5.0, front_speed=1.5, steer=0.2, dt=0.1)
    b = simulate_kinematic(car, start, 5.0, speed=1.5 * math.cos(0.2), steer=0.2, dt=0.1)
    assert np.allclose(a.heading.values, b.heading.values, atol=1e-12)
    assert np.allclose(a.front_speed.values, 1.5)


def test_bad_inputs_are_named():
    car = presets.preset("car-caravan")
    start = State(s=0.0, steer=0.0, alpha=[0.0])
    with pytest.raises(NTrailerError, match="speed"):
        simulate_kinematic(car, start, 5.0, speed=1.0, front_speed=1.0, steer=0.0)
    with pytest.raises(NTrailerError, match="lock"):
        simulate_kinematic(car, start, 5.0, speed=1.0, steer=Sine(offset=0.0, amplitude=0.9, period=4.0))
    with pytest.raises(NTrailerError, match="yaw"):
        simulate_kinematic(Vehicle(mass=[1.0, 1.0], inertia=[1.0, 1.0], drawbar=[1.0]), State(0.0, 0.0, [0.0]), 1.0,
                           speed=1.0, steer=0.1)
