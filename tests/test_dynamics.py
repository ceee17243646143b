"""The two definitions of [3.1] against a direct O(n^2) transcription and each other."""

import math

import heyoka as hy
import numpy as np
import pytest
import sympy as sp
from conftest import random_vehicle
from reference import direct_field

from ntrailer import State, energy, field_expressions, inertia_R, torus_field, vector_field
from ntrailer.dynamics import rod_coefficients


def random_alpha(rng, n, perpendicular=()):
    alpha = list(rng.uniform(-math.pi, math.pi, n))
    for k in perpendicular:
        alpha[k] = rng.choice([math.pi / 2, -math.pi / 2])
    return alpha


CASES = [(n, perp) for n in range(9) for perp in ([()] + ([(0,), (n - 1,), tuple(range(0, n, 2))] if n else []))]


@pytest.mark.parametrize("n,perp", CASES)
def test_field_matches_direct_transcription(rng, n, perp):
    for a_sign in (1, 0, -1):
        v = random_vehicle(rng, n, a_sign)
        alpha = random_alpha(rng, n, perp)
        u, w, th = rng.normal(), rng.normal(), rng.uniform(-3, 3)
        ref, R, Q, dR = direct_field(u, w, alpha, v)
        expr = field_expressions(u, w, alpha, th, tuple(v.source_params), math)
        arr = vector_field(np.array([u, w, *alpha, 0.3, -0.2, th]), v.source_params)
        scale = 1 + max(abs(r) for r in ref)
        np.testing.assert_allclose(expr[: n + 2], ref, atol=1e-13 * scale, rtol=0)
        np.testing.assert_allclose(arr[: n + 2], ref, atol=1e-13 * scale, rtol=0)
        # kinematics [3.12]
        np.testing.assert_allclose(arr[-3:], [u * math.cos(th), u * math.sin(th), w], atol=1e-15)
        np.testing.assert_allclose(inertia_R(np.array(alpha), v.source_params), R, rtol=1e-14)
        if n:  # [3.18]: dR/dalpha_1 = -2 Q / ell^2
            np.testing.assert_allclose(dR[0], -2 * Q / v.ell**2, atol=1e-13 * (1 + abs(Q)))


def test_field_vectorises_over_leading_axes(rng):
    v = random_vehicle(rng, 4, 1)
    Y = rng.normal(size=(3, 7, 9))
    F = vector_field(Y, v.source_params)
    for i in range(3):
        for j in range(7):
            np.testing.assert_allclose(F[i, j], vector_field(Y[i, j], v.source_params), rtol=1e-14, atol=1e-15)


def test_field_conserves_energy_pointwise(rng):
    """grad E . f = 0 at random points (E from the test's own R, gradient by central differences)."""
    for n in (0, 1, 3, 6):
        v = random_vehicle(rng, n, 1)
        for _ in range(5):
            y = np.array([rng.normal(), rng.normal(), *random_alpha(rng, n), 0, 0, 0])
            f = vector_field(y, v.source_params)

            def E(z):
                return 0.5 * (direct_field(z[0], z[1], z[2 : 2 + n], v)[1] * z[0] ** 2 + v.I0 * z[1] ** 2)

            h = 1e-6
            grad = np.array([(E(y + h * e) - E(y - h * e)) / (2 * h) for e in np.eye(len(y))])
            assert abs(grad @ f) < 1e-8 * (1 + np.abs(grad).max() * np.abs(f).max())


def test_heyoka_expressions_compile_to_the_array_field(rng):
    for n in (0, 1, 2, 5):
        v = random_vehicle(rng, n, -1)
        names = ["u", "w", *[f"a{k}" for k in range(n)], "x", "y", "th"]
        vs = hy.make_vars(*names)
        ex = field_expressions(vs[0], vs[1], vs[2 : 2 + n], vs[-1], [hy.par[i] for i in range(6)], hy)
        cf = hy.cfunc(ex, vars=list(vs))
        Y = rng.normal(size=(n + 5, 20))
        npar = 6 if n else 3  # with no trailer only M, J0, a enter the field
        got = cf(Y, pars=np.repeat(v.source_params[:npar, None], 20, axis=1))
        want = vector_field(Y.T, v.source_params).T
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_sympy_expressions_match_direct_transcription(rng):
    n = 3
    u, w, th = sp.symbols("u omega theta")
    al = sp.symbols("alpha1:4")
    p = sp.symbols("M J0 a m J ell", positive=True)
    ex = field_expressions(u, w, al, th, p, sp)
    f = sp.lambdify((u, w, al, th, p), ex)
    v = random_vehicle(rng, n, 1)
    for _ in range(5):
        alpha = random_alpha(rng, n)
        got = f(0.7, -0.3, alpha, 0.1, tuple(v.source_params))
        ref = direct_field(0.7, -0.3, alpha, v)[0]
        np.testing.assert_allclose(got[: n + 2], ref, atol=1e-13)


def test_rod_coefficients_match_spec_n2():
    """A_1, A_2 for n = 2 as printed in spec §9 (Z1)."""
    a1, a2, ell = 0.4, -1.1, 1.7
    A = rod_coefficients(np.array([a1, a2]), ell)
    np.testing.assert_allclose(A, [-math.sin(a1) / ell, (math.sin(a1) - math.cos(a1) * math.sin(a2)) / ell], rtol=1e-15)


def test_torus_field_is_the_chain_rule_of_the_field(rng):
    """[3.26]-[3.27] against d/dt of beta = atan2(sqrt(I) omega, sqrt(R) u) along [3.1]."""
    for n in (0, 1, 4):
        v = random_vehicle(rng, n, 1)
        E, beta, alpha = 1.7, rng.uniform(-3, 3), np.array(random_alpha(rng, n))
        R = float(inertia_R(alpha, v.source_params))
        u, w = math.sqrt(2 * E / R) * math.cos(beta), math.sqrt(2 * E / v.I0) * math.sin(beta)
        s = State(u, w, tuple(alpha))
        assert math.isclose(s.energy(v), E, rel_tol=1e-14)
        y = s.vector()
        f = vector_field(y, v.source_params)

        def b(z):
            return math.atan2(math.sqrt(v.I0) * z[1], math.sqrt(float(inertia_R(z[2 : 2 + n], v.source_params))) * z[0])

        h = 1e-7
        bdot = (b(y + h * f) - b(y - h * f)) / (2 * h)
        got_b, got_a = torus_field(beta, alpha, E, v.source_params)
        assert abs(got_b - bdot) < 1e-7
        np.testing.assert_allclose(got_a, f[2 : 2 + n], atol=1e-13)
        assert math.isclose(float(energy(u, w, alpha, v.source_params)), E, rel_tol=1e-14)
