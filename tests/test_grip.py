"""Grip (ntrailer.analysis.grip): static axle loads against an independent equilibrium solve, and a steady circle's
side forces, grip and first skid speed against their closed forms."""

import json
import math

import numpy as np
import pytest

from ntrailer import Inputs, State, Vehicle, presets, simulate
from ntrailer.analysis.grip import G, axle_loads, grip


def loads_by_equilibrium(v: Vehicle, g: float):
    """Every body's vertical force and moment balance, solved as one linear system: unknowns the axle loads N_i,
    the hitch loads V_i (i = 1..n) and a steered tractor's front load."""
    n = v.n
    names = [f"N{i}" for i in range(n + 1)] + [f"V{i}" for i in range(1, n + 1)] + (["Nf"] if v.steered else [])
    col = {k: j for j, k in enumerate(names)}
    A, rhs = [], []
    for i in range(n + 1):
        vert, mom = np.zeros(len(names)), np.zeros(len(names))  # moments about body i's centre of mass
        vert[col[f"N{i}"]] += 1.0
        mom[col[f"N{i}"]] += -v.com[i]            # the axle, a_i behind the centre of mass
        if i >= 1:
            vert[col[f"V{i}"]] += 1.0             # its hitch holds it up, l_i ahead of its axle
            mom[col[f"V{i}"]] += v.drawbar[i - 1] - v.com[i]
        if i < n:
            vert[col[f"V{i + 1}"]] -= 1.0         # the body behind rests on it, b_(i+1) behind its axle
            mom[col[f"V{i + 1}"]] -= -v.hitch_offset[i] - v.com[i]
        if i == 0 and v.steered:
            vert[col["Nf"]] += 1.0
            mom[col["Nf"]] += v.wheelbase - v.com[0]
        A += [vert, mom]
        rhs += [v.mass[i] * g, 0.0]
    x = np.linalg.solve(np.array(A), np.array(rhs))
    return x[: n + 1], (x[col["Nf"]] if v.steered else None)


@pytest.mark.parametrize("name", sorted(presets.PRESETS))
def test_axle_loads_are_the_convoy_s_static_equilibrium(name):
    v = presets.preset(name)
    rear, front = axle_loads(v)
    want_rear, want_front = loads_by_equilibrium(v, G)
    assert np.allclose(rear, want_rear, rtol=1e-12) and front == pytest.approx(want_front, rel=1e-12)
    assert rear.sum() + front == pytest.approx(sum(v.mass) * G, rel=1e-12)


CAR = Vehicle(mass=[1500.0], inertia=[2200.0], com=[1.1], wheelbase=2.7, steer_max=0.6, steer_rate_max=1.0)


def steady_circle(v_rear: float, delta: float = 0.3):
    """A steered body on a steady circle at rear-axle speed v_rear: by the body's force and moment balance about
    its centre of mass, rear side force m v^2 (L - a) / (R0 L), front m v^2 a / (R0 L cos(delta)), and the traction
    that holds the speed F = F_f sin(delta) - m omega^2 a (R0 = L / tan(delta))."""
    m, a, L = CAR.mass[0], CAR.com[0], CAR.wheelbase
    R0 = L / math.tan(delta)
    w = v_rear / R0
    rear, front = m * v_rear**2 * (L - a) / (R0 * L), m * v_rear**2 * a / (R0 * L * math.cos(delta))
    traction = front * math.sin(delta) - m * w**2 * a
    run = simulate(CAR, State(s=v_rear / math.cos(delta), steer=delta, alpha=[]), 4.0, dt=0.05, engine="scipy",
                   inputs=Inputs(force=traction), lateral_forces=True)
    return run, R0, rear, front


def test_a_steady_circle_s_side_forces_and_grip_are_the_closed_forms():
    run, R0, rear, front = steady_circle(3.0)
    assert np.allclose(run.u.values, 3.0, rtol=1e-9)  # the traction of the closed form holds the speed
    assert np.allclose(run.lateral_force.values[:, 0], rear, rtol=1e-8)
    assert np.allclose(run.front_lateral_force.values, front, rtol=1e-8)
    g = grip(run, mu=0.8)
    assert np.allclose(g.utilisation.values[:, 0], 3.0**2 / (0.8 * G * R0), rtol=1e-8)  # v^2 / (mu g R0)
    assert np.allclose(g.front_utilisation.values, 3.0**2 / (0.8 * G * R0 * math.cos(0.3)), rtol=1e-8)
    assert json.loads(g.attrs["first_skid"]) is None


def test_the_first_skid_speed_is_sqrt_mu_g_r_of_the_front_axle():
    # the front axle runs on R_f = R0 / cos(delta) and skids first, at front speed sqrt(mu g R_f)
    delta, mu = 0.3, 0.8
    R0 = CAR.wheelbase / math.tan(delta)
    v_star = math.sqrt(mu * G * R0 * math.cos(delta))  # the rear axle's speed then
    below, _, _, _ = steady_circle(0.99 * v_star, delta)
    above, _, _, _ = steady_circle(1.01 * v_star, delta)
    assert json.loads(grip(below, mu=mu).attrs["first_skid"]) is None
    skid = json.loads(grip(above, mu=mu).attrs["first_skid"])
    assert skid["axle"] == "B0 front" and skid["time"] == 0.0 and skid["utilisation"] == pytest.approx(1.01**2)


def test_the_same_motion_k_times_faster_uses_k_squared_of_the_grip():
    # a run and its copy on the same path k times faster (speeds x k, time / k, traction x k^2, steering rate x k):
    # every side force, so every utilisation, k^2 times the first run's at the matching instants (spec §11's field
    # is quadratic in the speeds); at the factor skid_speed_factor gives, the copy just reaches the grip's limit
    from ntrailer.analysis.grip import skid_speed_factor

    car = presets.preset("car-caravan")

    def run(k, T=6.0):
        return simulate(car, State(s=2.0 * k, steer=0.1, alpha=[0.05]), T / k, dt=0.01 / k, lateral_forces=True,
                        inputs=Inputs(force=400.0 * k * k, steer_rate=0.04 * k))
    g1 = grip(run(1.0))
    k = skid_speed_factor(g1)
    assert 1.5 < k < 20  # a gentle turn at walking pace
    g2 = grip(run(1.7))
    np.testing.assert_allclose(g2.utilisation.values, 1.7**2 * g1.utilisation.values, rtol=1e-7, atol=1e-12)
    at_limit = grip(run(k))
    assert float(at_limit.attrs["max_utilisation"]) == pytest.approx(1.0, rel=1e-7)


def test_a_followed_plan_reports_its_grip_and_a_faster_copy_skids():
    from ntrailer.plan import Waypoints, plan
    from ntrailer.plan.following import follow

    car = Vehicle(mass=[1500.0, 900.0], inertia=[2000.0, 1200.0], com=[1.2, 0.3], drawbar=[4.5], hitch_offset=[0.0],
                  wheelbase=2.7, steer_max=0.6, steer_rate_max=1.0)  # a car and an on-axle trailer (a flat plan)
    slow = follow(plan(car, Waypoints([[0.0, 0.0], [15.0, 0.0], [25.0, 6.0], [40.0, 6.0]]), speed=2.0, dt=0.05))
    assert "utilisation" in slow and "front_utilisation" in slow and slow.attrs["mu"] == 0.8
    assert json.loads(slow.attrs["first_skid"]) is None and slow.attrs["max_utilisation"] < 1
    k = slow.attrs["skid_speed_factor"]
    assert k == pytest.approx(1 / math.sqrt(slow.attrs["max_utilisation"]))
    fast = follow(plan(car, Waypoints([[0.0, 0.0], [15.0, 0.0], [25.0, 6.0], [40.0, 6.0]]), speed=2.0 * 1.3 * k,
                       dt=0.05 / (1.3 * k)))
    skid = json.loads(fast.attrs["first_skid"])
    assert skid is not None and skid["utilisation"] > 1 and fast.attrs["max_utilisation"] > 1
    assert "utilisation" not in follow(plan(car, Waypoints([[0.0, 0.0], [6.0, 0.0]]), speed=1.0, dt=0.1), mu=None)


def test_the_command_line_reports_the_replays_grip(tmp_path):
    from typer.testing import CliRunner

    from ntrailer.cli import app

    (tmp_path / "v.toml").write_text("[vehicle]\nn = 1\n")
    runner = CliRunner(env={"COLUMNS": "250"})
    base = ["plan", "--config", str(tmp_path / "v.toml"), "--maneuver", "lane-change", "--width", "2", "--length", "20",
            "--replay", "--feedback", "path"]
    res = runner.invoke(app, base)
    assert res.exit_code == 0, res.output
    assert "grip: at most" in res.output and "times faster would skid" in res.output
    res = runner.invoke(app, [*base, "--json", "--mu", "1e-4"])  # on ice of 1e-4 it skids: a warning, not an error  # on ice of 1e-4 the same run skids: a warning, not an error
    assert res.exit_code == 0, res.output
    grip_ = json.loads(res.stdout)["replay"]["grip"]
    assert grip_["mu"] == 1e-4 and grip_["first_skid"]["utilisation"] > 1 and grip_["max_utilisation"] > 1
    assert grip_["skid_speed_factor"] == pytest.approx(1 / math.sqrt(grip_["max_utilisation"]))
    res = runner.invoke(app, [*base, "--mu", "1e-4"])
    assert res.exit_code == 0 and "warning: B" in res.output and "axle skids at t =" in res.output
