"""The joint angles from a truck's sensors (ntrailer.plan.estimation): the filter against runs whose truth is known
(the kinematic model integrated by scipy's DOP853, readings drawn here), its error within its own 3-sigma bands, and
the closed loop that follows a reversing plan on the estimate."""

import math

import numpy as np
import pytest

from ntrailer import Sine, State, Vehicle
from ntrailer.errors import NTrailerError
from ntrailer.kinematic import kinematic_field, yaw_rate
from ntrailer.kinematic_simulation import simulate_kinematic
from ntrailer.plan import Waypoints, plan
from ntrailer.plan.closed_loop import Loop, Sensors
from ntrailer.plan.estimation import CAP, ShapeEstimator
from ntrailer.plan.following import follow
from ntrailer.presets import preset

TRUCK = preset("truck-dolly-semitrailer")
H = 0.1  # the sample period (s): 10 Hz


def truth(speed: float, t_final: float, shape, steer: Sine):
    """A run of the truck's kinematic model (B0's rear-axle speed constant, the steering a slow sine)."""
    start = State(x=0.0, y=0.0, theta=0.3, alpha=list(shape))
    return simulate_kinematic(TRUCK, start, t_final, speed=speed, steer=steer, dt=H, tol=1e-11)


def estimate(run, seed: int, *, last: float | None, sigma=(0.05, 0.01)):
    """Run the filter over ``run``'s samples with readings drawn here (pose noise sigma, the last body's relative
    heading with noise ``last``); returns the estimates and the filter's deviations (samples, n)."""
    rng = np.random.default_rng(seed)
    f = ShapeEstimator(TRUCK, H, position=sigma[0], heading=sigma[1], last=last, spread=0.3)
    u, w = run.axle_speed.values[:, 0], run.yaw_rate.values[:, 0]
    est, sd = [], []
    for k in range(run.sizes["time"]):
        pose = [run.x.values[k] + sigma[0] * rng.standard_normal(), run.y.values[k] + sigma[0] * rng.standard_normal(),
                run.theta.values[k] + sigma[1] * rng.standard_normal()]
        seen = None if last is None else float(run.alpha.values[k].sum()) + last * rng.standard_normal()
        est.append(f.step(pose, u[k], w[k], seen))
        sd.append(f.deviation)
    return np.array(est), np.array(sd)


def test_the_filters_step_is_the_kinematic_flow_and_its_jacobian_that_flows():
    """One period of the filter's prediction against DOP853 on the kinematic field (spec §15, its array form), and its
    Jacobian against central differences of that DOP853 flow."""
    from scipy.integrate import solve_ivp

    f = ShapeEstimator(TRUCK, 0.5, position=0.1, heading=0.1, substeps=8)
    z = np.array([1.0, -2.0, 0.4, 0.3, -0.2])
    delta = 0.15
    u, omega = -1.2, float(yaw_rate(TRUCK, -1.2, delta))

    def flow(z0):
        return solve_ivp(lambda t, y: kinematic_field(y, u, delta, TRUCK), (0.0, 0.5), z0, method="DOP853",
                         rtol=1e-12, atol=1e-12).y[:, -1]
    end, F = (np.array(a) for a in f.step_function(z, [u, omega, u, omega]))
    np.testing.assert_allclose(end.ravel(), flow(z), atol=1e-7)
    h = 1e-6
    fd = np.column_stack([(flow(z + h * e) - flow(z - h * e)) / (2 * h) for e in np.eye(5)])
    np.testing.assert_allclose(F, fd, atol=1e-6)


def test_driven_forward_from_b0s_pose_alone_the_shape_is_found_as_the_trailers_line_up():
    run = truth(2.0, 40.0, [0.25, -0.2], Sine(offset=0.05, amplitude=0.1, period=20.0))  # the filter guesses straight, 0.3 rad deviation
    assert run.attrs["model"] == "kinematic" and np.abs(run.alpha.values).max() < 0.6
    est, sd = estimate(run, 0, last=None)
    err = np.abs(est - run.alpha.values)
    assert err[0].max() > 0.19  # the guess is off
    assert err[-1].max() < 1e-3 and sd[-1].max() < 0.1 * sd[0].max()  # both decay: forward, the shape contracts
    # (down to what the process noise keeps)
    assert np.all(err <= 3 * sd + 1e-6)


def test_reversing_on_b0s_pose_alone_the_filter_says_it_does_not_know_and_the_last_bodys_heading_fixes_it():
    run = truth(-1.0, 8.0, [0.02, -0.02], Sine(amplitude=0.02, period=20.0))
    assert np.abs(run.alpha.values).max() < 0.3  # the truth stays clear of a jack-knife
    _, blind = estimate(run, 0, last=None)
    assert blind[-1].min() > 1.0 > 3 * blind[0].max()  # reversing, the open-loop shape's deviation grows
    assert blind.max() <= CAP + 1e-9
    inside, final = [], []
    for seed in range(8):  # the last body's relative heading read with 0.01 rad noise
        est, sd = estimate(run, seed, last=0.01)
        err = np.abs(est - run.alpha.values)
        inside.append(np.mean(err <= 3 * sd))
        final.append(err[-1].max())
        assert sd[-1].max() < 0.15
    assert np.mean(inside) >= 0.97  # 3-sigma bands: 99.7 % for a consistent filter
    assert max(final) < 0.05


def test_a_reversing_plan_is_followed_on_the_estimate():
    rig = Vehicle(mass=[1.0, 0.5], inertia=[0.5, 0.2], com=[0.3, 0.0], drawbar=[1.0], hitch_offset=[0.0],
                  wheelbase=0.8, steer_max=0.6, steer_rate_max=1.5)
    p = plan(rig, Waypoints([[0.0, 0.0], [-5.0, 0.0], [-9.0, 1.0]]), direction="reverse", speed=0.5, dt=0.1)
    r = follow(p, sensors=Sensors(position=0.02, heading=0.01, articulation=0.01, seed=1, joints="last"))
    err = np.abs(r.seen_alpha.values - r.alpha.values)
    assert np.mean(err <= 3 * r.alpha_deviation.values) >= 0.97
    assert r.attrs["max_path_deviation"] < 0.05 and r.attrs["final_position_error"] < 0.1
    assert "alpha_deviation" not in follow(p, sensors=Sensors(position=0.02, seed=1))


@pytest.mark.parametrize("kw, field", [
    ({"position": -1.0, "heading": 0.0}, "estimator.position"),
    ({"position": 0.0, "heading": 0.0, "shape": [0.0]}, "estimator.shape"),
    ({"position": 0.0, "heading": 0.0, "process": (0.1,)}, "estimator.process"),
])
def test_bad_estimator_settings_are_named(kw, field):
    with pytest.raises(NTrailerError) as e:
        ShapeEstimator(TRUCK, H, **kw)
    assert e.value.field == field


def test_bad_joint_sources_are_named():
    with pytest.raises(NTrailerError) as e:
        Sensors(joints="lidar")
    assert e.value.field == "sensors.joints"
    with pytest.raises(NTrailerError) as e:  # the filter needs the controller's vehicle
        Loop(lambda t, y: (0.0, 0.0), 2, 0.1, sensors=Sensors(joints="pose"))
    assert e.value.field == "vehicle"
    f = ShapeEstimator(TRUCK, H, position=0.1, heading=0.1)
    with pytest.raises(NTrailerError) as e:
        f.step([0.0, 0.0, 0.0], 1.0, 0.0, last=0.1)
    assert e.value.field == "last"
