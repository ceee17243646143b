"""The model object (ntrailer.model) and the scalar geometry (bodies.chain, bodies.speed_chain): each form's names
and conversions against the run's own variables and closed forms, the recursions against the array geometry and
against finite differences of the motion they describe."""

import math

import numpy as np
import pytest

from ntrailer import NTrailerError, State, Vehicle, convoy, presets, simulate
from ntrailer.applied import Inputs, Sine
from ntrailer.bodies import axles, chain, headings, speed_chain
from ntrailer.model import Kinematic, Steered, TorqueSteered, model

GENERAL = Vehicle(mass=[2.0, 1.0, 0.8], inertia=[0.5, 0.3, 0.2], com=[0.4, 0.1, -0.2], drawbar=[1.5, 2.0],
                  hitch_offset=[0.4, -0.3])


def test_each_vehicle_has_its_own_dynamic_form_and_a_kinematic_one():
    assert isinstance(model(convoy(2)), TorqueSteered)
    for name in presets.PRESETS:
        assert isinstance(model(presets.preset(name)), Steered)
        assert isinstance(model(presets.preset(name), "kinematic"), Kinematic)
    with pytest.raises(NTrailerError, match="'torque-steered'") as e:
        model(convoy(1), "steered")
    assert e.value.field == "form"
    with pytest.raises(NTrailerError, match="one of"):
        model(convoy(1), "bicycle")
    with pytest.raises(NTrailerError, match="a Vehicle"):
        model("car-caravan")


def test_the_names_are_the_trajectorys_variables_and_the_states_order():
    car = presets.preset("car-caravan")
    run = simulate(car, State(s=1.0, steer=0.1, alpha=[0.0]), 1.0, dt=0.5, inputs=Inputs(force=0.1, steer_rate=0.05))
    m = model(car)
    assert m.states == ("s", "steer", "alpha_1", "x", "y", "theta") and m.inputs == ("force", "steer_rate")
    for name in (*m.speeds, *m.inputs):
        assert name in run
    Y, W = m.rows(run)
    assert Y.shape == (3, 6) and W.shape == (3, 2)
    np.testing.assert_allclose(W[:, 1], 0.05)
    # B0's speeds from the form's states: the kinematic car, u = s cos(delta), omega = s sin(delta) / L (spec §13)
    u, w = m.b0_speeds(Y[:, 0], Y[:, 1])
    np.testing.assert_allclose(u, Y[:, 0] * np.cos(Y[:, 1]), rtol=1e-15)
    np.testing.assert_allclose(w, Y[:, 0] * np.sin(Y[:, 1]) / 2.7, rtol=1e-15)
    np.testing.assert_allclose(u, run.u.values, rtol=1e-12)
    np.testing.assert_allclose(w, run.omega.values, rtol=1e-12)
    assert m.lock() == car.steer_max and m.rate_limit() == car.steer_rate_max
    assert m.turning_radius() == pytest.approx(2.7 / math.tan(car.steer_max), rel=1e-15)
    sled = model(convoy(1))
    assert sled.lock() is None and sled.rate_limit() is None and sled.rest == (0, 1)


@pytest.mark.parametrize("vehicle", [convoy(2), presets.preset("general-2trailer")], ids=["sleigh", "steered"])
def test_a_state_survives_its_vector(vehicle):
    m = model(vehicle)
    first = dict(zip(m.keywords, (1.25, 0.3 if vehicle.steered else -0.2)))
    st = State(**first, alpha=[0.1, -0.2], x=3.0, y=-1.0, theta=0.4)
    z = st.vector(vehicle)
    assert len(z) == len(m.states)
    back = m.state(z)
    assert back == st and np.array_equal(back.vector(vehicle), z)


def test_the_kinematic_form_names_its_inputs_and_its_yaw_rate():
    car = model(presets.preset("car-caravan"), "kinematic")
    assert car.states == ("x", "y", "theta", "alpha_1") and car.inputs == ("u", "steer")
    assert car.b0_speeds(2.0, 0.3)[1] == pytest.approx(2.0 * math.tan(0.3) / 2.7, rel=1e-15)  # the kinematic car
    sled = model(convoy(1), "kinematic")
    assert sled.inputs == ("u", "omega") and sled.b0_speeds(2.0, 0.3)[1] == pytest.approx(0.3)
    with pytest.raises(NTrailerError, match="dynamic form"):
        car.state(np.zeros(4))


def test_the_scalar_chain_is_the_array_geometry():
    rng = np.random.default_rng(5)
    for _ in range(5):
        x, y, th = rng.normal(size=3)
        alpha = rng.uniform(-1.2, 1.2, 2)
        X, Y, H = chain(x, y, th, alpha, GENERAL.drawbar, GENERAL.hitch_offset, np)
        Hs = headings(th, alpha)
        ax, ay = axles(x, y, Hs, np.asarray(GENERAL.drawbar), hitch_offset=np.asarray(GENERAL.hitch_offset))
        np.testing.assert_allclose(H, Hs, atol=1e-15)
        np.testing.assert_allclose(X, ax, atol=1e-14)
        np.testing.assert_allclose(Y, ay, atol=1e-14)
    # closed form: B0 heading north, the trailer straight east of the hitch 0.5 behind B0's axle
    X, Y, H = chain(0.0, 0.0, math.pi / 2, [math.pi / 2], [2.0], [0.5], math)
    assert (X[1], Y[1], H[1]) == pytest.approx((-2.0, -0.5, 0.0), abs=1e-15)


def test_the_speed_chain_is_the_rate_of_the_chain_along_a_run():
    # a general convoy driven by a sine torque: every axle's speed along its heading, by central differences of the
    # axle positions that chain gives at the saved samples, against speed_chain at the same samples
    run = simulate(GENERAL, State(u=1.0, omega=0.2, alpha=[0.3, -0.2]), 4.0, dt=1e-3,
                   inputs=Inputs(torque=Sine(amplitude=0.5, period=2.0)))
    n, dt = 2, 1e-3
    z = np.column_stack([run.x, run.y, run.theta, run.alpha])
    P = np.array([np.column_stack(chain(*row[:3], row[3:], GENERAL.drawbar, GENERAL.hitch_offset, np)[:2])
                  for row in z])  # (T, n + 1, 2)
    dP = (P[2:] - P[:-2]) / (2 * dt)
    speeds = np.array([speed_chain(u, w, a, GENERAL.drawbar, GENERAL.hitch_offset, np)
                       for u, w, a in zip(run.u.values, run.omega.values, run.alpha.values)])  # (T, 2, n + 1)
    H = run.heading.values
    along = dP[..., 0] * np.cos(H[1:-1]) + dP[..., 1] * np.sin(H[1:-1])
    across = -dP[..., 0] * np.sin(H[1:-1]) + dP[..., 1] * np.cos(H[1:-1])
    np.testing.assert_allclose(along, speeds[1:-1, 0], atol=1e-5)  # central differences: O(dt^2)
    assert np.max(np.abs(across)) < 1e-5  # no axle slides sideways: the recursion is the constraint's
    dH = (np.unwrap(H[2:], axis=0) - np.unwrap(H[:-2], axis=0)) / (2 * dt)
    np.testing.assert_allclose(dH, speeds[1:-1, 1], atol=1e-5)
    assert n + 1 == speeds.shape[2]
