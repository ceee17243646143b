"""Hamel's method (SymPy) against the pendulum, the sleigh, spec §9's brackets and [3.1]."""

import numpy as np
import pytest
import sympy as sp
from conftest import random_vehicle
from reference import direct_field
from typer.testing import CliRunner

from ntrailer.cli import app
from ntrailer.symbolic import chaplygin_sleigh, hamel_equations, lie_bracket, n_trailer, n_trailer_lagrangian, pendulum
from ntrailer.symbolic.examples import n_trailer_frame


def test_pendulum():
    sys, p = pendulum()
    assert sp.simplify(sys.vdot[0] + p["g"] * sp.sin(p["theta"]) / p["r"]) == 0


def test_sleigh_with_mass_on_the_blade_keeps_u_and_omega():
    sys, _ = chaplygin_sleigh()
    assert list(sys.vdot) == [0, 0]


def test_free_rigid_body_in_a_body_frame():
    """Sign convention: m (vdot_1 - v_3 v_2) = 0, m (vdot_2 + v_3 v_1) = 0."""
    x, y, th, xd, yd, thd, m, I = sp.symbols("x y theta xd yd thd m I", positive=True)
    L = m * (xd**2 + yd**2) / 2 + I * thd**2 / 2
    frame = [[sp.cos(th), sp.sin(th), 0], [-sp.sin(th), sp.cos(th), 0], [0, 0, 1]]
    sys = hamel_equations(L, [x, y, th], [xd, yd, thd], frame=frame, simplify=True)
    v1, v2, v3 = sys.v
    assert [sp.simplify(e) for e in sys.vdot] == [v2 * v3, -v1 * v3, 0]


def test_frame_outside_D_is_rejected():
    x, y, th, xd, yd, thd = sp.symbols("x y theta xd yd thd")
    L = (xd**2 + yd**2 + thd**2) / 2
    with pytest.raises(ValueError, match="not in D"):
        hamel_equations(L, [x, y, th], [xd, yd, thd], constraints=[[sp.sin(th), -sp.cos(th), 0]],
                        frame=[[1, 0, 0], [0, 0, 1]])


def test_brackets_of_spec_A1():
    """n = 2 brackets printed in spec §9 [A.1]."""
    q, _, p, _, _ = n_trailer_lagrangian(2)
    x, y, th, a1, a2 = q
    ell = p["ell"]
    Z1, Z2 = n_trailer_frame(2, q, ell)
    Z12 = lie_bracket(Z1, Z2, q)
    want = [sp.sin(th), -sp.cos(th), 0, sp.cos(a1) / ell, -(sp.cos(a1) + sp.sin(a1) * sp.sin(a2)) / ell]
    assert all(sp.simplify(g - w) == 0 for g, w in zip(Z12, want))
    Z112 = lie_bracket(Z1, Z12, q)
    want = [0, 0, 0, 1 / ell**2, -(1 + sp.cos(a2)) / ell**2]
    assert all(sp.simplify(g - w) == 0 for g, w in zip(Z112, want))
    assert all(sp.simplify(g - w) == 0 for g, w in zip(lie_bracket(Z2, Z12, q), Z1))
    Z1112 = lie_bracket(Z1, Z112, q)
    want = [0, 0, 0, sp.cos(a1) / ell**3, -sp.cos(a1) * (2 + sp.cos(a2)) / ell**3]
    assert all(sp.simplify(g - w) == 0 for g, w in zip(Z1112, want))


def test_frame_annihilates_the_knife_edges(rng):
    """Z1, Z2 of [3.4]/[3.6] lie in the kernel of every knife-edge form [2.2] (at 20 random points)."""
    for n in (1, 2, 3, 4, 5):
        q, _, p, _, forms = n_trailer_lagrangian(n)
        products = [sum(f * z for f, z in zip(form, Z)) for Z in n_trailer_frame(n, q, p["ell"]) for form in forms]
        f = sp.lambdify([q, p["ell"]], products)
        for _ in range(20):
            vals = f(rng.uniform(-np.pi, np.pi, n + 3), rng.uniform(0.3, 3))
            assert np.max(np.abs(vals)) < 1e-13


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 2, 3])
def test_hamel_derivation_equals_3_1_and_lemma_3_1_5(n, rng):
    sys, p = n_trailer(n)
    q = p["q"]
    pars = [p[k] for k in ("M", "J0", "a", "m", "J", "ell")]
    f = sp.lambdify([sys.v, q, pars], [*sys.vdot, *sys.qdot[3:], sys.C[0][0][1], sys.C[1][0][1]])
    for i in range(50):
        v = random_vehicle(rng, n, [1, 0, -1][i % 3])
        u, w = rng.normal(size=2)
        alpha = rng.uniform(-np.pi, np.pi, n)
        if i % 5 == 0:
            alpha[i % n] = np.pi / 2
        got = f([u, w], [*rng.normal(size=2), rng.uniform(-3, 3), *alpha], list(v.source_params))
        ref, R, Q, _ = direct_field(u, w, list(alpha), v)
        np.testing.assert_allclose(got[: 2 + n], ref, atol=1e-12 * (1 + np.abs(ref).max()))
        np.testing.assert_allclose(got[2 + n], Q / (v.ell**2 * R), atol=1e-12)  # C^1_12
        np.testing.assert_allclose(got[3 + n], -v.M * v.a / v.I0, atol=1e-12)  # C^2_12


def test_cli_derive():
    res = CliRunner().invoke(app, ["derive", "--n", "1"])
    assert res.exit_code == 0, res.output
    assert "omegadot = -M*a*omega*u/(J0 + M*a**2)" in res.output
    assert "alphadot_1 = (ell*omega - s1*u)/ell" in res.output
    res = CliRunner().invoke(app, ["derive", "--n", "1", "--latex"])
    assert "\\frac" in res.output
    res = CliRunner().invoke(app, ["derive", "--n", "2", "--form", "nope"])
    assert res.exit_code == 2 and "'nope' is not one of 'reduced', 'cse', 'auto'" in res.output


def _general_against_the_field(n, points=3):
    """Hamel's equations of the general convoy (SymPy, from the hitch geometry and the knife edges) equal
    the O(n) general field (ntrailer.mechanics) at random points and parameters."""
    import math

    from ntrailer import mechanics
    from ntrailer.symbolic.examples import general_convoy

    sys, p = general_convoy(n)
    q = p["q"]
    syms = [*p["mass"], *p["inertia"], *p["com"], *p["drawbar"], *p["hitch_offset"]]
    u, w = sys.v
    f = sp.lambdify([q, u, w, syms], list(sys.vdot) + list(sys.qdot[3:]), cse=True)
    rng = np.random.default_rng(50 + n)
    for _ in range(points):
        pv = np.concatenate([rng.uniform(0.5, 2, n + 1), rng.uniform(0.1, 1, n + 1), rng.uniform(-0.5, 0.5, n + 1),
                             rng.uniform(0.5, 2, n), rng.uniform(-0.5, 0.5, n)])
        qq, uu, ww = rng.uniform(-2, 2, n + 3), rng.normal(), rng.normal()
        got = np.array(f(qq, uu, ww, pv), dtype=float)
        want = mechanics.field_expressions(uu, ww, list(qq[3:]), qq[2], list(pv), math)[: n + 2]
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("n", [0, 1])
def test_hamel_derivation_of_the_general_convoy(n):
    _general_against_the_field(n)


@pytest.mark.slow
def test_hamel_derivation_of_the_general_convoy_with_two_trailers():
    _general_against_the_field(2)


def test_cli_derive_general():
    res = CliRunner().invoke(app, ["derive", "--general", "--n", "1"])
    assert res.exit_code == 0 and "the general convoy (spec §11), n = 1" in res.output and "udot = " in res.output
    res = CliRunner().invoke(app, ["derive", "--general", "--n", "3"])
    assert res.exit_code == 2 and "n <= 2" in res.output
