"""Plans within the tyres' grip (#36: ``[limits] friction``): the optimal planner's side forces are the ones
ntrailer.lateral computes (itself checked against the first-principles solver's multipliers), a plan with the bound
keeps every axle within mu times its load at its nodes and, by the fine check, between them, and the bound is
refused where it cannot apply."""

import numpy as np
import pytest

from ntrailer import NTrailerError, convoy, presets
from ntrailer.analysis.grip import axle_loads, grip
from ntrailer.applied import Inputs, Schedule
from ntrailer.lateral import lateral_forces
from ntrailer.plan.limits import Limits
from ntrailer.plan.optimal import _Transcription, default_footprints, optimal_plan, scene

CAR = presets.preset("car-caravan")


@pytest.mark.parametrize("vehicle", [CAR, convoy(2)], ids=["steered", "torque-steered"])
def test_the_planners_side_forces_are_the_lateral_modules(vehicle):
    # at random states and controls: the program's utilisation times mu times each load is lateral_forces' side
    # force (the steered tractor's state converted to (u, omega) as ntrailer.lateral takes it, its steering rate the
    # second control)
    sc = scene("reverse-into-bay", vehicle, friction=0.5)
    tr = _Transcription(vehicle, sc, 4, default_footprints(vehicle))
    rng = np.random.default_rng(2)
    n = vehicle.n
    loads, front_load = axle_loads(vehicle)
    scale = sum(vehicle.mass)
    for _ in range(5):
        z = rng.normal(scale=0.4, size=n + 5)
        w = np.array([rng.normal(scale=0.3 * scale), rng.normal(scale=0.3 if vehicle.steered else 0.3 * scale)])
        got = np.asarray(tr.grip(z, w)).ravel() * 0.5
        if vehicle.steered:
            s, d = z[0], z[1]
            u, om = s * np.cos(d), s * np.sin(d) / vehicle.wheelbase
            st = np.concatenate([[u, om], z[2:]])
            rear, front = lateral_forces(vehicle, st, inputs=Inputs(force=float(w[0])), times=0.0, steer=d,
                                         steer_rate=w[1])
            want = np.concatenate([rear / loads, [front / front_load]])
        else:
            want = lateral_forces(vehicle, z, inputs=Inputs(force=float(w[0]), torque=float(w[1])), times=0.0) / loads
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))


@pytest.fixture(scope="module")
def bay_plans():
    free = optimal_plan(CAR, scene("reverse-into-bay", CAR))
    held = optimal_plan(CAR, scene("reverse-into-bay", CAR, friction=0.15))
    return free, held


def test_a_plan_within_its_grip_keeps_every_axle_within_it_at_every_instant(bay_plans):
    free, held = bay_plans
    # the same bay at mu = 0.15 (packed snow): unbounded, the plan would skid; bounded, every axle of its fine run
    # (the controls integrated interval by interval) stays within mu times its load, and the maneuver takes longer
    assert grip(held, 0.15).attrs["max_utilisation"] <= 1.0 + 1e-9
    assert "lateral_force" not in free  # (a plan without the bound carries no side forces: computed here)
    t = free.time.values
    st = np.column_stack([free.u, free.omega, free.alpha, free.x, free.y, free.theta])
    rear, front = lateral_forces(CAR, st, inputs=Inputs(force=Schedule(tuple(t), tuple(free.force.values))), times=t,
                                 steer=free.steer.values, steer_rate=free.steer_rate.values)
    loads, front_load = axle_loads(CAR)
    worst_free = max(float(np.max(np.abs(rear) / loads)), float(np.max(np.abs(front) / front_load))) / 0.15
    assert worst_free > 1.2
    assert float(held.time[-1]) > float(free.time[-1])
    import json

    feas = json.loads(held.attrs["feasibility"])
    assert feas["limits"]["grip"]["limit"] == 1.0 and feas["limits"]["grip"]["mu"] == 0.15
    assert json.loads(held.attrs["scene"])["limits"]["friction"] == 0.15


def test_the_bound_is_refused_where_it_cannot_apply(tmp_path):
    for mu in (0.0, -0.5, float("nan")):
        with pytest.raises(NTrailerError) as e:
            Limits(friction=mu)
        assert e.value.field == "friction"
    with pytest.raises(NTrailerError) as e:
        optimal_plan(CAR, scene("reverse-into-bay", CAR, friction=0.8), model="kinematic")
    assert e.value.field == "limits.friction"
    from ntrailer.plan.optimal import load_scene

    base = ('name = "s"\n[start]\nx = 0.0\ny = 0.0\ntheta = 0.0\nalpha = [0.0]\n[goal]\nx = 20.0\ny = 0.0\n'
            'heading = 0.0\n[limits]\nfriction = {}\n')
    (tmp_path / "ok.toml").write_text(base.format("0.8"))
    assert load_scene(tmp_path / "ok.toml", CAR).limits.friction == 0.8
    (tmp_path / "bad.toml").write_text(base.format("-1.0"))
    with pytest.raises(NTrailerError) as e:
        load_scene(tmp_path / "bad.toml", CAR)
    assert e.value.field == "friction"
