"""Plans a truck can drive (spec §13): steered plans replayed from first principles, and the default limits.

The replay integrates the planned steering angle and traction with the first-principles solver (the front
axle a multiplier constraint), which shares nothing with the planner's chain; curvatures are measured on
the planned path by finite differences.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ntrailer import Inputs, Vehicle
from ntrailer.applied import Function
from ntrailer.errors import NTrailerError
from ntrailer.plan import maneuver, motion_of, plan
from ntrailer.scenario import build_vehicle, load_scenario
from ntrailer.verify import integrate_maximal, maximal_coordinates

ROOT = Path(__file__).resolve().parents[1]
TRUCK = build_vehicle(load_scenario(ROOT / "examples" / "truck-on-axle.toml"))
STEERED = Vehicle(mass=[2.0, 1.0, 1.5], inertia=[0.8, 0.3, 0.5], com=[0.5, 0.2, -0.1], drawbar=[2.5, 3.0],
                  wheelbase=1.8, steer_max=0.7, steer_rate_max=1.0)


def _axles(vehicle, Z):
    """Every axle midpoint from maximal coordinates, by the hitch geometry alone."""
    N = vehicle.n + 3
    q = Z[:, :N]
    p = [q[:, :2]]
    for i in range(1, vehicle.n + 1):
        e_prev = np.stack([np.cos(q[:, 2 + i - 1]), np.sin(q[:, 2 + i - 1])], axis=1)
        e_i = np.stack([np.cos(q[:, 2 + i]), np.sin(q[:, 2 + i])], axis=1)
        p.append(p[-1] - vehicle.hitch_offset[i - 1] * e_prev - vehicle.drawbar[i - 1] * e_i)
    return p


def test_a_steered_plan_replayed_from_first_principles_stays_on_its_path():
    ds = plan(STEERED, maneuver("lane-change", width=2.0, length=25.0), speed=1.0, dt=0.25)
    mo = motion_of(ds)
    memo = {}

    def at(t):
        if t not in memo:
            memo.clear()
            memo[t] = mo.at(np.array([t]))
        return memo[t]

    inputs = Inputs(force=Function(lambda t, y: float(at(t)["force"][0])),
                    steer_rate=Function(lambda t, y: float(at(t)["steer_rate"][0])))
    start = mo.state(0.0)
    q0, qd0 = maximal_coordinates(STEERED, start, inputs)
    times = ds.time.values
    Z, _ = integrate_maximal(STEERED, q0, qd0, times, tol=1e-11, inputs=inputs, steer0=start.steer)
    last = _axles(STEERED, Z)[-1]
    want = np.stack([ds.axle_x.values[:, -1], ds.axle_y.values[:, -1]], axis=1)
    length = json.loads(ds.attrs["plan"])["length"]
    assert np.max(np.hypot(*(last - want).T)) < 1e-6 * length
    assert np.max(np.abs(Z[:, -1] - ds.steer.values)) < 1e-7  # the integrated angle is the planned one


def test_the_planned_steering_angle_is_arctan_of_the_wheelbase_times_the_curvature():
    ds = plan(STEERED, maneuver("lane-change", width=2.0, length=25.0), speed=1.0, dt=0.01)
    x, y, t = ds.axle_x.values[:, 0], ds.axle_y.values[:, 0], ds.time.values
    xd, yd = np.gradient(x, t), np.gradient(y, t)
    xdd, ydd = np.gradient(xd, t), np.gradient(yd, t)
    kappa = (xd * ydd - yd * xdd) / np.hypot(xd, yd) ** 3  # B0's rear axle's path, measured
    inner = slice(50, -50)  # away from the ends, where the speed vanishes and differences are one-sided
    assert np.max(np.abs(ds.steer.values[inner] - np.arctan(STEERED.wheelbase * kappa[inner]))) < 1e-4
    assert np.allclose(ds.front_speed * np.cos(ds.steer), ds.u, atol=1e-12)
    assert np.allclose(ds.steer_rate.values[inner], np.gradient(ds.steer.values, t)[inner], atol=1e-4)
    assert float(np.max(np.abs(ds.torque))) == 0.0  # the front axle takes it


@pytest.mark.parametrize("shape", [dict(name="reverse-into-bay"), dict(name="reverse-into-bay", radius=3.0),
                                   dict(name="lane-change", length=10.0)])
def test_the_default_limits_refuse_what_no_truck_can_do(shape):
    shape = dict(shape)
    with pytest.raises(NTrailerError) as err:
        plan(TRUCK, maneuver(shape.pop("name"), **shape), inputs=Inputs(axle_drag=[0.2, 0.1, 0.1, 0.1]))
    assert err.value.field == "jackknife"
    assert "beyond the jack-knife limit" in str(err.value) and " at t = " in str(err.value)
    assert err.value.value > math.pi / 2 - 0.2


def test_a_gentle_lane_change_is_feasible_and_says_how_close_it_came():
    ds = plan(TRUCK, maneuver("lane-change", width=3.0, length=40.0), inputs=Inputs(axle_drag=[0.2, 0.1, 0.1, 0.1]))
    f = json.loads(ds.attrs["feasibility"])
    assert ds.attrs["feasible"] == 1 and f["feasible"]
    worst = f["limits"]["jackknife"]
    assert worst["units"] == "rad" and 0 < worst["worst"] == pytest.approx(float(np.max(np.abs(ds.alpha))))
    assert worst["margin"] == pytest.approx(math.pi / 2 - 0.2 - worst["worst"])


def test_a_reverse_bay_plan_for_the_truck_is_feasible_or_names_its_binding_limit():
    for radius in (6.0, 9.0, 12.0):
        try:
            ds = plan(TRUCK, maneuver("reverse-into-bay", radius=radius))
        except NTrailerError as exc:
            assert exc.field in ("jackknife", "steer", "steer_rate", "force", "speed")
            assert "infeasible" in str(exc)
        else:
            assert ds.attrs["feasible"] == 1


def test_a_steered_plan_beyond_the_lock_is_refused_and_kept_marked_when_allowed():
    tight = STEERED.replace(steer_max=0.2)
    with pytest.raises(NTrailerError, match="beyond the lock steer_max") as err:
        plan(tight, maneuver("u-turn", radius=6.0))
    assert err.value.field == "steer"
    ds = plan(tight, maneuver("u-turn", radius=6.0), allow_infeasible=True)
    assert ds.attrs["feasible"] == 0 and json.loads(ds.attrs["feasibility"])["binding"] == "steer"
    with pytest.raises(NTrailerError, match="max_force"):
        plan(STEERED, maneuver("lane-change"), max_force=1e-3)


def test_the_plan_command_reports_feasibility_units_and_warnings(tmp_path):
    cfg = ROOT / "examples" / "truck-on-axle.toml"
    cmd = [sys.executable, "-m", "ntrailer.cli", "plan", "--config", str(cfg), "--maneuver", "reverse-into-bay",
           "--quiet", "--json"]
    refused = subprocess.run(cmd + ["--out", str(tmp_path / "bay.nc")], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "jack-knife" in refused.stderr and not (tmp_path / "bay.nc").exists()
    kept = subprocess.run(cmd + ["--allow-infeasible", "--out", str(tmp_path / "bay.nc")], capture_output=True,
                          text=True, timeout=300)
    assert kept.returncode == 0, kept.stderr
    info = json.loads(kept.stdout)
    assert info["feasible"] is False and info["binding"] == "jackknife" and info["warnings"]
    assert info["units"]["max_abs_alpha"] == "rad" and info["limits"]["jackknife"]["margin"] < 0
    assert (tmp_path / "bay.nc").exists()


def test_reversing_a_steered_plan_with_feedback_on_the_traction_and_the_steering_rate():
    # open loop the reversing convoy leaves its plan from a sideways offset; LQR on (F, deltadot) brings it back
    from ntrailer.plan import replay

    ds = plan(STEERED, maneuver("reverse-into-bay", radius=12.0), dt=0.1)
    assert ds.attrs["feasible"] == 1 and float(ds.u.max()) <= 1e-12  # backing in throughout
    held = replay(ds, feedback="lqr", offset=0.2)
    assert held.attrs["final_deviation"] < 1e-3 and held.attrs["max_deviation"] <= 0.2 + 1e-3
    free = replay(ds, offset=0.2)
    assert free.attrs["final_deviation"] > 10 * held.attrs["final_deviation"]
    assert "steer_rate" in held and float(np.max(np.abs(held.steer_rate - ds.steer_rate))) > 0  # it steered


def test_the_plan_command_plans_a_steered_convoy_from_its_config(tmp_path):
    cfg = tmp_path / "steered.toml"
    cfg.write_text("[vehicle]\nmass = [2.0, 1.0]\ninertia = [0.8, 0.3]\ndrawbar = [2.5]\nwheelbase = 1.8\n"
                   "steer_max = 0.7\nsteer_rate_max = 1.0\n")
    res = subprocess.run([sys.executable, "-m", "ntrailer.cli", "plan", "--config", str(cfg), "--maneuver",
                          "lane-change", "--quiet", "--json", "--replay"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert info["steered"] and info["feasible"] and 0 < info["max_abs_steer"] <= 0.7
    assert info["max_rel_deviation"] < 1e-6 and info["binding"] in ("jackknife", "steer", "steer_rate")


def test_the_path_coordinate_error_rate_vanishes_along_a_plan_and_its_jacobian_matches_a_perturbed_step():
    """LateralFollower's error dynamics (de/dsigma in the path's own coordinates): zero along any motion of the
    exact dynamics (here a flat plan, made by inverse dynamics, not by the follower), and its linearisation is the
    derivative of the same rate computed at a finite error (central differences against a one-sided step)."""
    from ntrailer.plan.following import LateralFollower

    v = Vehicle(mass=[1.0, 0.6, 0.5], inertia=[0.5, 0.2, 0.2], com=[0.3, 0.0, 0.0], drawbar=[1.2, 1.0],
                wheelbase=1.0, steer_max=0.7, steer_rate_max=1.0)
    p = plan(v, maneuver("lane-change", width=2.0, length=20.0), duration=40.0, allow_infeasible=True)
    k = LateralFollower(p, knots=12)
    n = v.n
    for j in k.knots[2:-2]:
        assert float(np.max(np.abs(k.error_rate(j, np.zeros(n + 2), float(k.Y[j, 1]))))) < 1e-6
        A, B = k.jacobians(j)
        e = 1e-4 * np.linspace(1.0, -1.0, n + 2)
        step = k.error_rate(j, e, float(k.Y[j, 1]) + 1e-4)
        assert np.allclose(step, A @ e + B[:, 0] * 1e-4, atol=1e-6), (j, step, A @ e + B[:, 0] * 1e-4)
