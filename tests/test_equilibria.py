"""Equilibria on an energy level (spec §6): closed form, independent Jacobian, dynamics."""

import itertools
import math

import numpy as np
import pytest
from conftest import random_vehicle
from reference import direct_field

from ntrailer import NTrailerError, convoy, from_torus, simulate, torus_field
from ntrailer.analysis import equilibria, iter_equilibria


def fd_jacobian(f, x, h=1e-6):
    x = np.asarray(x, float)
    return np.column_stack([(np.asarray(f(x + h * e)) - np.asarray(f(x - h * e))) / (2 * h) for e in np.eye(len(x))])


@pytest.mark.parametrize("n", [0, 1, 2, 4])
@pytest.mark.parametrize("a_sign", [1, 0, -1])
def test_equilibria_are_zeros_and_eigenvalues_match_an_independent_jacobian(rng, n, a_sign):
    v = random_vehicle(rng, n, a_sign)
    E = 1.7
    eqs = equilibria(v, E)
    assert len(eqs) == 2 ** (n + 1)
    assert sorted(e.sigma for e in eqs) == sorted(itertools.product((1, -1), repeat=n + 1))
    for e in eqs:
        ref, *_ = direct_field(e.u, e.omega, list(e.alpha), v)
        assert np.max(np.abs(ref)) < 1e-14
        assert 0.5 * (v.M + n * v.m) * e.u**2 == pytest.approx(E, rel=1e-14)
        # Jacobian of [3.1] in (u, omega, alpha) by central differences of the test's transcription:
        # the closed-form eigenvalues plus one 0 along the energy direction (spec §6)
        Jac = fd_jacobian(lambda z: direct_field(z[0], z[1], list(z[2:]), v)[0], [e.u, e.omega, *e.alpha])
        # eigenvalues repeat (lambda_k = +-V/ell): compare characteristic polynomials, well conditioned
        np.testing.assert_allclose(np.poly(Jac), np.poly(np.append(e.eigenvalues, 0.0)), atol=1e-7)
        np.testing.assert_allclose(e.eigenvalues_numerical, e.eigenvalues, atol=1e-12)


def test_classification_for_each_sign_of_a():
    E = 1.0
    kinds = lambda v: {e.sigma: e.kind for e in equilibria(v, E)}  # noqa: E731
    k = kinds(convoy(3, a=0.5))
    assert k[(1, 1, 1, 1)] == "stable node" and k[(-1, 1, 1, 1)] == "unstable node"
    assert all(kind == "saddle" for s, kind in k.items() if s not in [(1, 1, 1, 1), (-1, 1, 1, 1)])
    k = kinds(convoy(3, a=-0.5))
    assert k[(1, 1, 1, 1)] == "saddle" and k[(-1, 1, 1, 1)] == "saddle"
    assert k[(-1, -1, 1, 1)] == "stable node" and k[(1, -1, 1, 1)] == "unstable node"
    assert sum(kind.endswith("node") for kind in k.values()) == 2
    assert set(kinds(convoy(3, a=0.0)).values()) == {"non-hyperbolic"}


def test_large_n_needs_physical_only_or_streaming():
    with pytest.raises(NTrailerError, match="physical_only"):
        equilibria(convoy(13), 1.0)
    phys = equilibria(convoy(200), 1.0, physical_only=True)
    assert [e.kind for e in phys] == ["stable node", "unstable node"]
    stream = iter_equilibria(convoy(40), 1.0)
    first = [next(stream) for _ in range(3)]
    assert len(first) == 3 and len(first[0].alpha) == 40
    with pytest.raises(NTrailerError, match="energy"):
        equilibria(convoy(1), 0.0)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_states_near_the_stable_node_converge_to_it(rng, n):
    v = convoy(n, a=0.5)
    for _ in range(3):
        s = from_torus(v, 1.0, rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3, n))
        end = simulate(v, s, 80.0, dt=80.0).isel(time=-1)
        assert abs(float(end.omega)) < 1e-8 and np.max(np.abs(end.alpha.values)) < 1e-8
        assert float(end.u) == pytest.approx(math.sqrt(2.0 / (v.M + n * v.m)), rel=1e-8)


def test_states_near_a_saddle_leave_along_its_unstable_directions(rng):
    v = convoy(2, a=0.5)
    E = 1.0
    eq = next(e for e in equilibria(v, E) if e.sigma == (1, -1, 1))  # B1 folded: a saddle
    assert eq.kind == "saddle"
    x0 = np.array([eq.beta, *eq.alpha])
    Jac = fd_jacobian(lambda z: np.concatenate([[torus_field(z[0], z[1:], E, v.source_params)[0]],
                                                 torus_field(z[0], z[1:], E, v.source_params)[1]]), x0)
    lam, vec = np.linalg.eig(Jac)
    unstable = np.real(vec[:, np.real(lam) > 0])
    P = unstable @ np.linalg.pinv(unstable)  # projector onto the unstable subspace
    for _ in range(3):
        d0 = rng.normal(size=3) * 1e-7
        s = from_torus(v, E, x0[0] + d0[0], x0[1:] + d0[1:])
        traj = simulate(v, s, 40.0, dt=0.01)
        beta = np.arctan2(math.sqrt(v.I0) * traj.omega.values,
                          np.sqrt(2 * E - v.I0 * traj.omega.values**2) * np.sign(traj.u.values))
        D = np.column_stack([beta - x0[0], traj.alpha.values - x0[1:]])
        dist = np.linalg.norm(D, axis=1)
        i = int(np.argmax(dist > 1e-3))
        assert dist[i] > 1e-3, "did not leave"
        d = D[i] / dist[i]
        assert np.linalg.norm(d - P @ d) < 0.05


def test_cli_equilibria(tmp_path):
    import json

    from typer.testing import CliRunner

    from ntrailer.cli import app

    runner = CliRunner()
    res = runner.invoke(app, ["equilibria", "--n", "2", "--energy", "1.5", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["energy"] == 1.5 and len(out["equilibria"]) == 8
    assert {"sigma", "u", "omega", "alpha", "eigenvalues", "kind"} <= set(out["equilibria"][0])
    res = runner.invoke(app, ["equilibria", "--n", "13", "--energy", "1"])
    assert res.exit_code == 2 and "--physical-only" in res.output
    res = runner.invoke(app, ["equilibria", "--n", "13", "--energy", "1", "--stream", "--json"])  # the least n
    assert res.exit_code == 0 and len(json.loads(res.stdout)["equilibria"]) == 2**14  # the listing refuses
    res = runner.invoke(app, ["equilibria", "--n", "2", "--energy", "-1"])
    assert res.exit_code == 2 and "`energy`" in res.output
    res = runner.invoke(app, ["equilibria", "--n", "1", "--energy", "1"])
    assert "stable node" in res.output and "saddle" in res.output


def test_lengths_beyond_double_precisions_reach_are_refused_before_any_equilibrium():
    """A drawbar of 1e-20 beside a = 0.4: the closed form's eigenvalue 7e19 came out 5e26 from the field's Jacobian
    (the digits are lost), so such a vehicle is refused up front, naming the spread; 1e-5 is still computed, and the
    closed form and the Jacobian agree there."""
    with pytest.raises(NTrailerError) as e:
        next(iter_equilibria(convoy(2, ell=1e-20), 1.0))
    assert e.value.field == "vehicle" and "1e-20 to 0.4" in str(e.value)
    eq = equilibria(convoy(2, ell=1e-5), 1.0)
    assert len(eq) == 8 and all(np.allclose(q.eigenvalues, q.eigenvalues_numerical, rtol=1e-6) for q in eq)
