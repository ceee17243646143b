"""Engines against closed forms, conservation laws and each other."""

import math

import numpy as np
import pytest
from conftest import random_vehicle

from ntrailer import State, chaplygin_sleigh, convoy, simulate, summary
from ntrailer.engines.heyoka_engine import build_integrator


@pytest.mark.slow
@pytest.mark.parametrize("n", [0, 1, 3, 10])
@pytest.mark.parametrize("a_sign", [1, 0, -1])
def test_energy_conserved_over_t1000(rng, n, a_sign):
    v = random_vehicle(rng, n, a_sign)
    s = State(u=rng.uniform(0.5, 1.5), omega=rng.uniform(-1, 1), alpha=rng.uniform(-1, 1, n))
    hy = summary(simulate(v, s, 1000.0, dt=1.0))
    assert hy["max_rel_energy_error"] <= 1e-13
    sc = summary(simulate(v, s, 1000.0, dt=1.0, engine="scipy", tol=1e-12))
    assert sc["max_rel_energy_error"] <= 1e-9


@pytest.mark.parametrize("a", [0.5, -0.3])
def test_chaplygin_sleigh_closed_form(a):
    """n = 0: u = V tanh(k (t - t*)), omega = +-sqrt(M/I) V sech(k (t - t*)), k = a M V / I."""
    v = chaplygin_sleigh(M=1.3, J0=0.4, a=a)
    E, tstar = 0.8, 2.0
    V, I = math.sqrt(2 * E / v.M), v.I0
    k = a * v.M * V / I
    u0, w0 = V * math.tanh(-k * tstar), math.sqrt(v.M / I) * V / math.cosh(k * tstar)
    traj = simulate(v, State(u0, w0, ()), 10.0, dt=0.1)
    t = traj.time.values
    np.testing.assert_allclose(traj.u, V * np.tanh(k * (t - tstar)), atol=1e-13)
    np.testing.assert_allclose(traj.omega, math.sqrt(v.M / I) * V / np.cosh(k * (t - tstar)), atol=1e-13)
    sc = simulate(v, State(u0, w0, ()), 10.0, dt=0.1, engine="scipy", tol=1e-12)
    np.testing.assert_allclose(sc.u, V * np.tanh(k * (t - tstar)), atol=1e-10)


def test_machine_precision_default_and_step_counts():
    v, s = convoy(3), State(1.0, 0.4, [0.2, -0.1, 0.3])
    traj = simulate(v, s, 50.0)
    assert traj.attrs["tol"] == np.finfo(float).eps
    assert traj.attrs["engine"] == "heyoka"
    # Taylor steps are long: fewer at machine precision than DOP853 at 1e-13, and fewer at matched 1e-10
    assert 0 < traj.attrs["steps"] < simulate(v, s, 50.0, engine="scipy", tol=1e-13).attrs["steps"]
    assert simulate(v, s, 50.0, tol=1e-10).attrs["steps"] < simulate(v, s, 50.0, engine="scipy", tol=1e-10).attrs["steps"]
    # the sample grid does not cut steps: a finer dt leaves the step count unchanged
    assert simulate(v, s, 50.0, dt=0.001).attrs["steps"] == simulate(v, s, 50.0, dt=25.0).attrs["steps"]


def test_integrator_is_shared_across_vehicles_of_the_same_n():
    from ntrailer.engines.heyoka_engine import SOURCES

    build_integrator(2, float(np.finfo(float).eps))
    before = dict(SOURCES)
    # a different vehicle of the same n reuses it through runtime parameters: no new compilation
    a = simulate(convoy(2), State(1.0, 0.3, [0.1, 0.2]), 5.0)
    b = simulate(convoy(2, M=5.0, a=-0.2), State(1.0, 0.3, [0.1, 0.2]), 5.0)
    assert SOURCES["compiled"] == before["compiled"] and SOURCES["memory"] == before["memory"] + 2
    assert not np.allclose(a.u, b.u)


def test_trajectory_layout():
    v = convoy(2)
    traj = simulate(v, State(1.0, 0.3, [0.1, 0.2], x=1.0, y=2.0, theta=0.5), 2.0, dt=0.5)
    assert list(traj.time.values) == [0, 0.5, 1.0, 1.5, 2.0]
    assert list(traj.trailer.values) == [1, 2] and list(traj.body.values) == [0, 1, 2]
    for name in ("u", "omega", "x", "y", "theta", "energy"):
        assert traj[name].dims == ("time",)
    assert traj.alpha.dims == ("time", "trailer")
    for name in ("heading", "axle_x", "axle_y"):
        assert traj[name].dims == ("time", "body")
    for key in ("n", "M", "J0", "a", "m", "J", "ell", "engine", "tol", "ntrailer_version"):
        assert key in traj.attrs
    assert traj.x[0] == 1.0 and traj.heading[0, 0] == 0.5


def test_compiled_integrator_is_reused_by_a_new_process(tmp_path):
    """The disk cache: a second process finds the pickled integrator and does not compile."""
    import json
    import os
    import subprocess
    import sys

    code = ("import json; from ntrailer import State, convoy, simulate; "
            "from ntrailer.engines.heyoka_engine import SOURCES; "
            "t = simulate(convoy(5), State(1.0, 0.2, [0.1] * 5), 1.0); print(json.dumps(SOURCES))")
    env = {**os.environ, "NTRAILER_CACHE": str(tmp_path)}
    first = json.loads(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout)
    assert first == {"memory": 0, "disk": 0, "compiled": 1}
    assert list(tmp_path.glob("heyoka-*-n5-*.pkl"))
    second = json.loads(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout)
    assert second == {"memory": 0, "disk": 1, "compiled": 0}


@pytest.mark.parametrize("engine", ["heyoka", "scipy", "jax"])
def test_progress_callback_reaches_t_final(monkeypatch, engine):
    from ntrailer.engines import base

    monkeypatch.setattr(base, "PROGRESS_INTERVAL", 0.0)  # report after every step (jax: every piece)
    seen = []
    kw = {}
    if engine == "jax":  # jax reports between pieces of the sample grid: make the grid span several
        from ntrailer.engines.jax_engine import slots

        kw["dt"] = 7.0 / (slots(1, 10**6) + 40)
    traj = simulate(convoy(1), State(1.0, 0.2, [0.1]), 7.0, engine=engine, progress=seen.append, **kw)
    assert len(seen) >= min(traj.attrs["steps"], 5) and seen[-1] == 7.0 and seen == sorted(seen)


def test_engines_as_option_objects():
    """``engine=Heyoka(tol=...)`` is the same run as ``engine="heyoka", tol=...``; a tolerance is given once."""
    from ntrailer import Heyoka, NTrailerError, Scipy
    from ntrailer.engines import engines_that

    v, s = convoy(2), State(1.0, 0.3, [0.2, -0.1])
    a = simulate(v, s, 5.0, engine=Heyoka(tol=1e-10))
    b = simulate(v, s, 5.0, engine="heyoka", tol=1e-10)
    assert a.attrs["steps"] == b.attrs["steps"] and a.attrs["tol"] == 1e-10
    assert (a.u.values == b.u.values).all()
    assert simulate(v, s, 1.0, engine=Scipy()).attrs["tol"] == 1e-12
    with pytest.raises(NTrailerError, match="`tol`.*given once"):
        simulate(v, s, 1.0, engine=Heyoka(tol=1e-10), tol=1e-12)
    with pytest.raises(NTrailerError, match="`engine`.*engine object"):
        simulate(v, s, 1.0, engine=3)
    assert engines_that("events") == ["heyoka"] and sorted(engines_that("batch")) == ["heyoka", "jax"]


def test_compact_mode_off_unrolls_the_code_and_integrates_the_same_motion():
    """heyoka's three codes (compact, unrolled without LLVM's optimisations -- the default at these sizes -- and
    optimised unrolled, ``Heyoka(compact_mode=False)``): the same motion to the tolerance."""
    from ntrailer import Heyoka, Inputs, NTrailerError, Vehicle
    from ntrailer.engines.heyoka_engine import build_general

    truck = Vehicle(mass=[2.0, 1.0, 0.8], inertia=[1.0, 0.5, 0.4], com=[0.3, 0.1, -0.1], drawbar=[1.0, 1.4],
                    hitch_offset=[0.2, -0.1])
    forced = Inputs(force=0.2, axle_drag=0.05)
    for vehicle, inputs in ((convoy(4), None), (truck, forced)):
        s = State(1.0, 0.3, [0.2, -0.1, 0.1, 0.0][: vehicle.n])
        runs = [simulate(vehicle, s, 20.0, dt=1.0, engine=Heyoka(tol=1e-13, compact_mode=mode), inputs=inputs)
                for mode in (True, None, False)]
        assert [r.attrs["engine_mode"] for r in runs] == ["compact", "unrolled-O0", "unrolled"]
        for other in runs[1:]:
            for name in ("u", "omega", "alpha", "axle_x", "axle_y"):
                np.testing.assert_allclose(other[name], runs[0][name], rtol=0, atol=1e-9)
    ta, _, _ = build_general(truck, forced, 1e-13, compact=False)
    assert not ta.compact_mode and build_general(truck, forced, 1e-13, compact=True)[0].compact_mode
    # ensembles take the option too: a source n = 4 convoy's batch integrator, built again unrolled
    from ntrailer.engines import heyoka_batch
    from ntrailer.ensemble import ensemble

    Y = np.array([[1.0, 0.3, 0.2, -0.1, 0.1, 0.0, 0, 0, 0], [0.8, -0.2, 0.0, 0.3, -0.2, 0.1, 0, 0, 0]])
    ens = []
    for mode in (None, False):
        before = heyoka_batch._batch_integrator.cache_info().currsize
        ens.append(ensemble(convoy(4), Y, 10.0, tol=1e-12, engine=Heyoka(compact_mode=mode), observables=["final_state"]))
        built = heyoka_batch._batch_integrator.cache_info().currsize - before
    assert built == 1  # the unrolled run did not reuse the compact integrator
    np.testing.assert_allclose(ens[0].u_final, ens[1].u_final, rtol=0, atol=1e-9)
    with pytest.raises(NTrailerError, match="compact_mode"):
        Heyoka(compact_mode=1)
