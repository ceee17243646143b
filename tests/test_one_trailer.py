"""The one-trailer theory (spec §8) against independent integrations and closed forms."""

import json
import math

import numpy as np
import pytest
from reference import direct_field
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

from ntrailer import NTrailerError, State, Vehicle, convoy, one_trailer, simulate
from ntrailer.analysis.one_trailer import (KEYS, Asymptotic, Homoclinic, Periodic, PhysicalAssumptionWarning,
                                           energy_for_rotation_number, one_period, one_trailer_analysis)
from ntrailer.cli import app

V = Vehicle(n=1, M=1.3, J0=0.6, a=0.0, m=0.8, J=0.25, ell=1.1)


def E_c(v, w):
    return 0.5 * (v.J0 + v.J + v.M * v.ell**2) * w**2


def R_direct(v, a):
    return v.M + v.m * math.cos(a) ** 2 + v.J / v.ell**2 * math.sin(a) ** 2


def reference_turn(v, E, w):
    """Time for alpha to advance by 2 pi and the pose then: scipy DOP853 on the test's transcription."""
    u0 = math.sqrt((2 * E - v.J0 * w**2) / R_direct(v, 0.0))

    def rhs(t, z):
        f = direct_field(z[0], z[1], [z[2]], v)[0]
        return [f[0], f[1], f[2], z[0] * math.cos(z[5]), z[0] * math.sin(z[5]), z[1]]

    ev = lambda t, z: z[2] - math.copysign(2 * math.pi, w)  # noqa: E731
    ev.terminal = True
    sol = solve_ivp(rhs, (0, 1e5), [u0, w, 0, 0, 0, 0], method="DOP853", rtol=1e-13, atol=1e-13, events=ev)
    return sol.t_events[0][0], sol.y_events[0][0]


@pytest.mark.parametrize("w", [1.0, -0.7])
@pytest.mark.parametrize("frac", [0.5, 0.9])
def test_periodic_regime_against_an_independent_integration(w, frac):
    Emin = 0.5 * V.J0 * w**2
    E = Emin + frac * (E_c(V, w) - Emin)
    r = one_trailer_analysis(V, E, w)
    assert r.regime == "periodic" and r.E_c == pytest.approx(E_c(V, w), rel=1e-15)
    T, end = reference_turn(V, E, w)
    assert r.period == pytest.approx(T, rel=1e-10)  # quadrature [3.40]
    assert r.period_event == pytest.approx(T, rel=1e-10)  # heyoka event
    assert r.delta_theta == pytest.approx(w * T, rel=1e-10)
    np.testing.assert_allclose(r.delta_xy, end[3:5], atol=1e-9)
    assert r.rotation_number == pytest.approx(w * T / (2 * math.pi), rel=1e-10)


def test_mirror_symmetry_for_negative_yaw_rate():
    a, b = one_trailer_analysis(V, 1.0, 1.0), one_trailer_analysis(V, 1.0, -1.0)
    assert b.period == pytest.approx(a.period, rel=1e-14)
    assert b.delta_theta == pytest.approx(-a.delta_theta, rel=1e-14)
    np.testing.assert_allclose(b.delta_xy, [a.delta_xy[0], -a.delta_xy[1]], atol=1e-12)


def test_period_grows_without_bound_towards_E_c():
    Ec = E_c(V, 1.0)
    T = [one_trailer_analysis(V, Ec * (1 - 10.0**-k), 1.0).period for k in range(1, 8)]
    assert all(b > a for a, b in zip(T, T[1:]))
    assert T[-1] > 100 * T[0]
    # a saddle-node on the circle at alpha = pi/2: T ~ C (E_c - E)^(-1/2)
    ratios = [b / a for a, b in zip(T, T[1:])]
    assert ratios[-1] == pytest.approx(math.sqrt(10), rel=1e-2)


def test_homoclinic_level_has_the_single_equilibrium():
    w = 0.8
    r = one_trailer_analysis(V, E_c(V, w), w)
    assert r.regime == "homoclinic" and r.alpha_eq == [math.pi / 2] and r.u_eq[0] == pytest.approx(V.ell * w)
    ref, *_ = direct_field(V.ell * w, w, [math.pi / 2], V)
    assert max(abs(x) for x in ref) < 1e-14
    assert 0.5 * (R_direct(V, math.pi / 2) * (V.ell * w) ** 2 + V.J0 * w**2) == pytest.approx(E_c(V, w), rel=1e-14)


@pytest.mark.parametrize("w", [1.0, -1.3])
def test_asymptotic_regime(w):
    E = 2.0 * E_c(V, w)
    r = one_trailer_analysis(V, E, w)
    assert r.regime == "asymptotic"
    a1, a2 = (abs(x) for x in r.alpha_eq)
    assert a1 < math.pi / 2 < a2
    level = V.ell**2 * w**2 / (2 * E - V.J0 * w**2)
    for a in (a1, a2):  # [3.41] with the test's own R
        assert math.sin(a) ** 2 / R_direct(V, a) == pytest.approx(level, rel=1e-13)
    for a, u in zip(r.alpha_eq, r.u_eq):  # [3.42], and equilibria of [3.1]
        assert u == pytest.approx(abs(w) * V.ell / math.sin(abs(a)), rel=1e-14)
        ref, *_ = direct_field(u, w, [a], V)
        assert max(abs(x) for x in ref) < 1e-12
    assert r.limit_radius == pytest.approx(V.ell / math.sin(a1))
    u0 = math.sqrt((2 * E - V.J0 * w**2) / R_direct(V, 0.0))
    fwd = simulate(V, State(u0, w, [0.0]), 80.0, dt=80.0)
    assert float(fwd.alpha[-1, 0]) == pytest.approx(r.alpha_eq[0], abs=1e-9)  # forward: alpha -> alpha^(1)
    back = simulate(V, State(-u0, -w, [0.0]), 80.0, dt=80.0)  # time reversal of the same motion
    # backward: alpha -> alpha^(2) (modulo 2 pi: alpha turns on its way there)
    assert math.remainder(float(back.alpha[-1, 0]) - r.alpha_eq[1], 2 * math.pi) == pytest.approx(0, abs=1e-9)


def test_planar_motion_kinds():
    w = 1.0
    E = energy_for_rotation_number(V, w, 5 / 2)
    r = one_trailer_analysis(V, E, w)
    assert r.motion == "periodic" and r.periods_to_close == 2
    _, st = one_period(V, E, w, r.period, periods=2, samples=3)
    assert math.hypot(st[-1, 3], st[-1, 4]) < 1e-8  # closes after q = 2 periods
    assert math.hypot(st[1, 3], st[1, 4]) > 1e-3  # and not after one
    E = energy_for_rotation_number(V, w, 2.0)
    r = one_trailer_analysis(V, E, w)
    assert r.motion == "unbounded drift"
    _, st = one_period(V, E, w, r.period, periods=6, samples=7)
    drift = np.hypot(st[:, 3], st[:, 4])
    np.testing.assert_allclose(drift, np.arange(7) * math.hypot(*r.delta_xy), rtol=1e-6, atol=1e-9)
    r = one_trailer_analysis(V, 0.5 * (E_c(V, w) + 0.5 * V.J0), w)
    assert r.motion == "quasi-periodic"
    _, st = one_period(V, r.E, w, r.period, periods=30, samples=6000)
    d = np.abs(st[:, 3] + 1j * st[:, 4] - complex(*r.rotation_center))
    assert r.annulus[0] - 1e-4 <= d.min() and d.max() <= r.annulus[1] + 1e-4


def test_bad_input_and_warning():
    with pytest.raises(NTrailerError, match="`energy` must be >="):
        one_trailer_analysis(V, 0.1, 1.0)
    with pytest.raises(NTrailerError, match="`n` must be 1"):
        one_trailer_analysis(convoy(2, a=0.0), 1.0, 1.0)
    with pytest.raises(NTrailerError, match="`a` must be 0"):
        one_trailer_analysis(one_trailer(a=0.2), 1.0, 1.0)
    with pytest.warns(PhysicalAssumptionWarning, match="3.35"):
        r = one_trailer_analysis(V.replace(J=2.0), 1.0, 1.0)
    assert r.warning


def test_cli_one_trailer():
    runner = CliRunner()
    res = runner.invoke(app, ["one-trailer", "--energy", "0.6", "--omega", "1", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    for key in ("E_c", "regime", "period", "rotation_number", "delta_theta", "delta_xy", "motion", "annulus",
                "alpha_eq", "u_eq", "limit_radius"):
        assert key in out
    assert out["regime"] == "periodic" and out["alpha_eq"] is None
    res = runner.invoke(app, ["one-trailer", "--n", "2", "--energy", "1", "--omega", "1"])
    assert res.exit_code == 2 and "No such option: --n" in res.output  # it offers only what it honours
    import tempfile
    from pathlib import Path

    cfg = Path(tempfile.mkdtemp()) / "two.toml"
    cfg.write_text("[vehicle]\nn = 2\nM = 1.0\nJ0 = 0.5\na = 0.0\nm = 1.0\nJ = 0.2\nell = 1.0\n")
    res = runner.invoke(app, ["one-trailer", "--config", str(cfg), "--energy", "1", "--omega", "1"])
    assert res.exit_code == 2 and "`n` must be 1" in res.output


def test_each_regime_is_its_own_frozen_type_with_one_json_schema():
    w = 1.0
    below, at, above = (one_trailer_analysis(V, f * E_c(V, w), w) for f in (0.9, 1.0, 1.2))
    assert (type(below), type(at), type(above)) == (Periodic, Homoclinic, Asymptotic)
    assert [r.regime for r in (below, at, above)] == ["periodic", "homoclinic", "asymptotic"]
    assert not hasattr(below, "alpha_eq") and not hasattr(above, "period")  # only the regime's own fields
    with pytest.raises(AttributeError):
        below.period = 1.0  # frozen
    for r in (below, at, above):  # the JSON form lists the same keys whatever the regime
        d = r.to_dict()
        assert tuple(d) == KEYS and json.loads(json.dumps(d)) == d
    assert below["alpha_eq"] is None and above["period"] is None and above["alpha_eq"] == above.alpha_eq
