"""The jax engine (diffrax) against heyoka and scipy; the vmapped batch path on the CPU."""

import numpy as np
import pytest

from ntrailer import State, convoy, simulate
from ntrailer.engines import AUTO_JAX_N, resolve_engine
from ntrailer.dynamics import vector_field
from ntrailer.engines.jax_engine import _jax, array_namespace, integrate_batch, solver_stats
from reference import direct_field


def test_jax_agrees_with_heyoka():
    v, s = convoy(3, a=-0.2), State(1.1, -0.4, [0.3, -0.5, 0.9])
    a = simulate(v, s, 20.0, dt=0.5, engine="jax", tol=1e-12)
    b = simulate(v, s, 20.0, dt=0.5, engine="heyoka")
    for name in ("u", "omega", "alpha", "x", "y", "theta"):
        np.testing.assert_allclose(a[name], b[name], atol=1e-9)
    assert a.attrs["engine"] == "jax" and a.attrs["steps"] > 0


def test_engine_namespace_field_equals_the_direct_transcription():
    """The field as the jax engine evaluates it (jit, CPU adaptations, batched and vmapped) equals
    the O(n^2) product-by-product transcription, at generic and at singular (cos = 0) angles."""
    jax, jnp = _jax()
    xp = array_namespace()
    rng = np.random.default_rng(7)
    for n in (1, 2, 3, 9):
        v = convoy(n, a=0.3)
        states = [np.r_[1.1, -0.4, rng.uniform(-2, 2, n), 0.0, 0.0, 0.3] for _ in range(3)]
        states.append(np.r_[0.8, 0.5, np.where(np.arange(n) % 2 == 0, np.pi / 2, -0.7), 0.0, 0.0, 0.0])
        Y = np.array(states)
        f = jax.jit(lambda y, p: vector_field(y, p, xp=xp))
        p = jnp.asarray(v.source_params)
        batched = np.asarray(f(jnp.asarray(Y), p))
        vmapped = np.asarray(jax.vmap(f, in_axes=(0, None))(jnp.asarray(Y), p))
        for y, b, w in zip(Y, batched, vmapped):
            ref = direct_field(y[0], y[1], list(y[2 : 2 + n]), v)[0]
            np.testing.assert_allclose(b[: n + 2], ref, rtol=1e-12, atol=1e-13)
            np.testing.assert_allclose(w, b, rtol=1e-13, atol=1e-14)
            np.testing.assert_allclose(b[n + 2 :], [y[0] * np.cos(y[-1]), y[0] * np.sin(y[-1]), y[1]], atol=1e-15)


def test_engine_field_computes_each_trigonometric_array_once():
    """On a CPU the compiled field holds one cosine and one sine of the shape angles (plus the
    heading's), where plain jax.numpy lets XLA's fusion repeat them."""
    jax, jnp = _jax()
    if jax.default_backend() != "cpu":
        pytest.skip("the adaptation is for XLA's CPU backend")
    v = convoy(50)
    y = jnp.asarray(State(1.0, 0.3, np.linspace(-0.5, 0.5, 50)).vector())

    def ops(xp):
        text = jax.jit(lambda y: vector_field(y, jnp.asarray(v.source_params), xp=xp)).lower(y).compile().as_text()
        return text.count(" cosine("), text.count(" sine(")

    assert ops(array_namespace()) == (2, 2)
    assert sum(ops(jnp)) > 4  # what the adaptation is for


@pytest.mark.slow
def test_long_convoy_jax_against_scipy_and_energy():
    n = 300
    v = convoy(n)
    s = State(1.0, 0.5, np.random.default_rng(1).uniform(-0.4, 0.4, n))
    a = simulate(v, s, 5.0, dt=0.5)  # auto -> jax above AUTO_JAX_N
    assert a.attrs["engine"] == "jax"
    b = simulate(v, s, 5.0, dt=0.5, engine="scipy", tol=1e-12)
    np.testing.assert_allclose(a.alpha, b.alpha, atol=1e-8)
    E = a.energy.values
    assert np.max(np.abs(E / E[0] - 1)) < 1e-10


def test_pieces_cost_few_steps():
    """A run cut into pieces (progress, Ctrl-C) takes about the steps of one diffrax solve over the
    whole grid, and gives the same states to the tolerance."""
    jax, jnp = _jax()
    from ntrailer.engines.jax_engine import JaxEngine, _solver, slots

    v, y0 = convoy(2, a=0.2), np.array([1.0, 0.3, 0.4, -0.2, 0.0, 0.0, 0.0])
    ts = np.linspace(0.0, 300.0, 3 * slots(2, 10**6) + 7)
    cut = JaxEngine().integrate(v, y0, ts, 1e-12)
    ys, steps = _solver(2)[0](jnp.asarray(y0), jnp.asarray(v.source_params), jnp.asarray(ts), 1e-12)
    assert cut.states.shape == (len(ts), 7)
    assert cut.steps <= 1.1 * int(steps) + 4  # four pieces, each after the first warm-started
    np.testing.assert_allclose(cut.states, np.asarray(ys), atol=1e-9)


def test_auto_engine_threshold():
    assert resolve_engine("auto", AUTO_JAX_N) == "heyoka"
    assert resolve_engine("auto", AUTO_JAX_N + 1) == "jax"
    assert resolve_engine("scipy", 5000) == "scipy"


def test_batch_matches_single_runs():
    v = convoy(2)
    rng = np.random.default_rng(3)
    Y0 = np.column_stack([rng.uniform(0.5, 1.5, 6), rng.uniform(-1, 1, 6), rng.uniform(-1, 1, (6, 2)), np.zeros((6, 3))])
    vs = [v.replace(M=float(Mv)) for Mv in rng.uniform(1, 3, 6)]
    ts = np.linspace(0, 5, 11)
    Y, steps = integrate_batch(vs, Y0, ts, tol=1e-12)
    assert Y.shape == (6, 11, 7) and np.all(steps > 0)
    for i in range(6):
        single = simulate(vs[i], State.from_vector(Y0[i]), 5.0, dt=0.5, engine="heyoka")
        np.testing.assert_allclose(Y[i, :, 0], single.u, atol=1e-9)
        np.testing.assert_allclose(Y[i, :, 2:4], single.alpha, atol=1e-9)
    assert solver_stats()["backend"] in ("cpu", "gpu", "cuda", "rocm", "tpu")
    with pytest.raises(ValueError, match="same n"):
        integrate_batch([convoy(1), convoy(2)], Y0[:2], ts)
