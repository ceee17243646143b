"""Circular motions of the a = 0 convoy (spec §7) and the stability finding."""

import math

import numpy as np
import pytest
from reference import direct_field

from ntrailer import NTrailerError, State, Vehicle, convoy, simulate
from ntrailer.analysis import circles
from ntrailer.analysis.circles import NEUTRAL, STABLE, UNSTABLE
from ntrailer.dynamics import inertia_R


def veh(n):
    return Vehicle(n=n, M=1.5, J0=0.7, a=0.0, m=0.9, J=0.3, ell=1.2)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_circle_shape_angles_satisfy_3_32_3_33(n):
    v = veh(n)
    u0, w0 = 2.3, 0.6
    r = v.ell * w0 / u0
    cs = circles(v, u0, w0)
    assert cs.exists and len(cs.circles) == 2**n
    for c in cs.circles:
        al = np.array(c.alpha)
        prods = np.concatenate([[1.0], np.cumprod(np.cos(al))[:-1]])
        np.testing.assert_allclose(prods * np.sin(al), r, atol=1e-14)
        k = np.arange(1, n + 1)
        np.testing.assert_allclose(np.sin(al) ** 2, (v.ell * w0) ** 2 / (u0**2 - (k - 1) * (v.ell * w0) ** 2), rtol=1e-13)
        assert tuple(np.sign(np.cos(al)).astype(int)) == c.cos_sign
        ref, *_ = direct_field(u0, w0, list(al), v)  # an equilibrium of [3.1]
        assert np.max(np.abs(ref)) < 1e-14


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 2, 3])
def test_every_circle_stays_put_over_t100_and_traces_its_radii(n):
    v = veh(n)
    u0, w0 = 2.3, -0.6
    for c in circles(v, u0, w0).circles:
        # An unstable circle amplifies the 1e-16 rounding of its own initial state like exp(lambda t):
        # it can be held to 1e-10 only while exp(lambda t) * 1e-14 < 1e-10. Stable ones: all of t = 100.
        lam = max(e.real for e in c.eigenvalues)
        T = 100.0 if lam < 0 else min(100.0, math.log(1e4) / lam)
        traj = simulate(v, State(u0, w0, c.alpha), 100.0, dt=0.5)
        held = traj.sel(time=slice(0, T))
        drift = max(np.abs(held.u - u0).max(), np.abs(held.omega - w0).max(),
                    np.abs(held.alpha - np.array(c.alpha)).max())
        assert float(drift) < 1e-10, (c, T)
        # centre of B0's circle: u0/w0 to the left of B0's axle at t = 0
        cx, cy = 0.0, u0 / w0
        for i in range(n + 1):
            rad = np.hypot(held.axle_x[:, i] - cx, held.axle_y[:, i] - cy)
            np.testing.assert_allclose(rad, c.axle_radii[i], atol=1e-8)
        assert c.radius == pytest.approx(abs(u0 / w0))


def test_no_circles_below_the_least_speed_and_the_boundary():
    v = veh(3)
    cs = circles(v, 1.0, 0.6)
    assert not cs.exists and cs.circles == []
    assert cs.min_speed == pytest.approx(math.sqrt(3) * 1.2 * 0.6)
    u0 = 2 * 1.2 * 0.5  # n ell^2 w0^2 = u0^2 for n = 4
    b = circles(veh(4), u0, 0.5)
    assert b.exists and len(b.circles) == 8
    for c in b.circles:
        assert c.cos_sign[-1] == 0 and abs(math.cos(c.alpha[-1])) < 1e-7 and c.stability == NEUTRAL
        traj = simulate(veh(4), State(u0, 0.5, c.alpha), 10.0, dt=10.0)
        assert np.abs(traj.alpha[-1] - np.array(c.alpha)).max() < 1e-6


def test_bad_input():
    with pytest.raises(NTrailerError, match="`a` must be 0"):
        circles(convoy(2, a=0.3), 2.0, 0.5)
    with pytest.raises(NTrailerError, match="omega0"):
        circles(veh(2), 2.0, 0.0)


def forward_everywhere(u0, alpha):
    return all(u0 * p > 0 for p in np.cumprod(np.cos(alpha)))


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("u0,w0", [(2.5, 0.4), (-2.5, 0.4), (3.0, -0.9), (-1.5, -0.2)])
def test_finding_exactly_the_branch_moving_forward_everywhere_is_stable(n, u0, w0):
    cs = circles(veh(n), u0, w0)
    if not cs.exists:
        pytest.skip("below the least speed")
    stable = [c for c in cs.circles if c.stability == STABLE]
    assert len(stable) == 1
    assert forward_everywhere(u0, stable[0].alpha)
    assert all(c.stability == UNSTABLE for c in cs.circles if c is not stable[0])


def same_level(v, w0, E, alpha):
    """The state with yaw rate w0 and energy E at shape alpha (u > 0 branch)."""
    R = float(inertia_R(np.array(alpha), v.source_params))
    return math.sqrt((2 * E - v.I0 * w0**2) / R)


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 2, 3])
def test_perturbed_circles_return_or_leave_as_classified(rng, n):
    """Perturb the shape by 1e-4 on the same level (E, omega_0); stable ones are back within 1e-6
    by t = 30, the others are more than 1e-2 away by t = 60."""
    v = veh(n)
    u0, w0 = 2.5, 0.5
    for c in circles(v, u0, w0).circles:
        for _ in range(2):
            al = np.array(c.alpha) + rng.normal(size=n) * 1e-4
            u = math.copysign(same_level(v, w0, c.energy, al), u0)
            traj = simulate(v, State(u, w0, al), 60.0, dt=1.0)
            dev = np.abs(traj.alpha.values - np.array(c.alpha)).max(axis=1)
            dev = np.maximum(dev, np.abs(traj.u.values - u0))
            if c.stability == STABLE:
                assert dev[30:].max() < 1e-6, (c.cos_sign, dev[30])
            else:
                assert dev.max() > 1e-2, (c.cos_sign, dev.max())


def test_cli_circles_json_and_figure(tmp_path):
    import json

    from typer.testing import CliRunner

    from ntrailer.cli import app

    runner = CliRunner()
    res = runner.invoke(app, ["circles", "--n", "2", "--u", "2", "--omega", "0.5", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["exists"] and len(out["circles"]) == 4
    assert {"cos_sign", "alpha", "radius", "eigenvalues", "stability"} <= set(out["circles"][0])
    res = runner.invoke(app, ["circles", "--n", "3", "--u", "0.5", "--omega", "1", "--json"])
    out = json.loads(res.stdout)
    assert not out["exists"] and out["min_speed"] == pytest.approx(math.sqrt(3) * 1.0)
    res = runner.invoke(app, ["circles", "--a", "0.2", "--u", "2", "--omega", "0.5"])
    assert res.exit_code == 2 and "`a` must be 0" in res.output
    fig = tmp_path / "c.png"
    res = runner.invoke(app, ["circles", "--u", "2", "--omega", "1", "--plot", str(fig)])
    assert res.exit_code == 0 and fig.read_bytes()[:4] == b"\x89PNG"
    assert res.output.splitlines()[-1] == f"figure: {fig}"  # the line every command that draws prints
