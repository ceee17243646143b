"""The reduced model against first-principles dynamics; lateral forces against multipliers."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import State, Vehicle, convoy, simulate
from ntrailer.cli import app
from ntrailer.dynamics import vector_field
from ntrailer.lateral import lateral_forces
from ntrailer.verify import (accelerations_and_multipliers, integrate_maximal, maximal_coordinates, random_case,
                             reduced_from_maximal, verify)


@pytest.mark.slow
@pytest.mark.parametrize("n", range(7))
def test_reduced_agrees_with_first_principles_over_t10(n):
    rng = np.random.default_rng(100 + n)
    for sign in (1, 0, -1):
        v, s = random_case(rng, n, sign)
        d = verify(v, s, 10.0)
        assert d["max"] <= 1e-8, (sign, d)


def test_initial_velocity_satisfies_every_knife_edge(rng):
    v, s = random_case(rng, 5, 1)
    q, qd = maximal_coordinates(v, s)
    th = q[2:]
    # axle velocities by differentiating [2.4] with a finite step along qdot
    h = 1e-7

    def axles(qq):
        t = qq[2:]
        return np.stack([qq[0] - v.ell * np.concatenate([[0], np.cumsum(np.cos(t[1:]))]),
                         qq[1] - v.ell * np.concatenate([[0], np.cumsum(np.sin(t[1:]))])], -1)

    vel = (axles(q + h * qd) - axles(q - h * qd)) / (2 * h)
    side = -np.sin(th) * vel[:, 0] + np.cos(th) * vel[:, 1]
    assert np.max(np.abs(side)) < 1e-8


def test_pointwise_accelerations_match_the_reduced_field(rng):
    for n in range(6):
        v, s = random_case(rng, n, int(rng.integers(-1, 2)))
        q, qd = maximal_coordinates(v, s)
        qdd, _ = accelerations_and_multipliers(v, q, qd)
        f = vector_field(s.vector(), v.source_params)
        th0, w = s.theta, s.omega
        udot = qdd[0] * np.cos(th0) + qdd[1] * np.sin(th0) + (-qd[0] * np.sin(th0) + qd[1] * np.cos(th0)) * w
        assert abs(udot - f[0]) < 1e-12 and abs(qdd[2] - f[1]) < 1e-12


def test_lateral_forces_match_multipliers_along_a_run():
    v = Vehicle(n=4, M=1.7, J0=0.3, a=-0.35, m=0.8, J=0.15, ell=1.1)
    s = State(1.2, -0.6, [0.5, -0.9, 1.3, 0.2], x=0.3, y=-1.0, theta=2.0)
    traj = simulate(v, s, 5.0, dt=0.05, lateral_forces=True)
    q0, qd0 = maximal_coordinates(v, s)
    Z, lam = integrate_maximal(v, q0, qd0, traj.time.values)
    np.testing.assert_allclose(traj.lateral_force.values, lam, atol=1e-9 * (1 + np.abs(lam).max()))
    np.testing.assert_allclose(reduced_from_maximal(v, Z)[:, :6], np.column_stack(
        [traj.u, traj.omega, traj.alpha]), atol=1e-9)


def test_lateral_forces_at_singular_configurations(rng):
    v = convoy(3)
    y = np.array([1.0, 0.5, np.pi / 2, -np.pi / 2, np.pi / 2, 0, 0, 0])
    s = State.from_vector(y)
    q, qd = maximal_coordinates(v, s)
    _, lam = accelerations_and_multipliers(v, q, qd)
    np.testing.assert_allclose(lateral_forces(v, y), lam, atol=1e-12)


def test_sleigh_side_force_is_centripetal():
    """n = 0 with a = 0: the sleigh runs on a circle; the side force is M u omega (to the left)."""
    v = Vehicle(n=0, M=2.0, J0=0.5, a=0.0, m=1, J=0, ell=1)
    F = lateral_forces(v, np.array([1.5, 0.4, 0, 0, 0]))
    assert F[0] == pytest.approx(2.0 * 1.5 * 0.4, rel=1e-15)


def test_cli_verify_json():
    res = CliRunner().invoke(app, ["verify", "--n-max", "2", "--seed", "3", "--json", "--t-final", "3"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert set(out["per_n"]) == {"0", "1", "2"} and out["ok"]
    assert all(val <= 1e-8 for val in out["per_n"].values())


def test_cli_verify_fails_above_threshold():
    res = CliRunner().invoke(app, ["verify", "--n-max", "1", "--threshold", "1e-30", "--t-final", "1"])
    assert res.exit_code == 1 and "FAILED" in res.output


def test_cli_lateral_forces(tmp_path):
    import xarray as xr

    out = tmp_path / "run.nc"
    res = CliRunner().invoke(app, ["simulate", "--t-final", "1", "--lateral-forces", "--out", str(out)])
    assert res.exit_code == 0, res.output
    with xr.open_dataset(out) as ds:
        assert ds.lateral_force.dims == ("time", "body")
