"""Ensembles against single runs and the one-trailer theory; sweeps on Dask, resumable, robust."""

import json
import math
import os
import signal
import threading

import numpy as np
import pytest
from typer.testing import CliRunner

from ntrailer import NTrailerError, State, convoy, one_trailer, simulate
from ntrailer.analysis.one_trailer import one_trailer_analysis
from ntrailer.cli import app
from ntrailer.ensemble import ensemble
from ntrailer.sweep import done_blocks, load_sweep, open_results, parse_sweep, run_sweep


def random_states(rng, N, n):
    return np.column_stack([rng.uniform(0.5, 1.5, N), rng.uniform(-0.8, 0.8, N), rng.uniform(-1, 1, (N, n)),
                            np.zeros((N, 3))])


def test_ensemble_matches_single_runs(rng):
    v = convoy(2, a=-0.3)
    Y0 = random_states(rng, 9, 2)  # not a multiple of the SIMD width
    vs = [v.replace(m=float(mv)) for mv in rng.uniform(0.5, 2, 9)]
    ds = ensemble(vs, Y0, 20.0, observables=["final_state", "time_average", "energy_error"])
    for i in range(9):
        tr = simulate(vs[i], State.from_vector(Y0[i]), 20.0, dt=0.001)
        end = tr.isel(time=-1)
        assert float(ds.u_final[i]) == pytest.approx(float(end.u), abs=1e-10)
        np.testing.assert_allclose(ds.alpha_final[i], end.alpha, atol=1e-10)
        assert float(ds.x_final[i]) == pytest.approx(float(end.x), abs=1e-9)
        # time averages against the trapezoidal rule on a fine grid
        assert float(ds.u_mean[i]) == pytest.approx(float(np.trapezoid(tr.u, tr.time)) / 20.0, abs=1e-6)
        np.testing.assert_allclose(ds.alpha_mean[i], np.trapezoid(tr.alpha, tr.time, axis=0) / 20.0, atol=1e-6)
    assert float(ds.energy_error.max()) < 1e-13


def test_jax_ensemble_matches_single_runs(rng):
    """The accelerator path (the jax engine's vmapped solve) against single heyoka runs."""
    v = convoy(3, a=0.3)
    Y0 = random_states(rng, 5, 3)
    ds = ensemble(v, Y0, 15.0, observables=["final_state", "time_average", "energy_error"], engine="jax")
    assert ds.attrs["tol"] == 1e-12
    for i in range(5):
        tr = simulate(v, State.from_vector(Y0[i]), 15.0, dt=0.001)
        end = tr.isel(time=-1)
        assert float(ds.u_final[i]) == pytest.approx(float(end.u), abs=1e-9)
        np.testing.assert_allclose(ds.alpha_final[i], end.alpha, atol=1e-9)
        assert float(ds.y_final[i]) == pytest.approx(float(end.y), abs=1e-8)
        np.testing.assert_allclose(ds.alpha_mean[i], np.trapezoid(tr.alpha, tr.time, axis=0) / 15.0, atol=1e-6)
    assert float(ds.energy_error.max()) < 1e-10


def test_event_observables(rng):
    v = one_trailer()
    rows, want = [], []
    for E, w in ((0.5, 1.0), (0.7, 1.2), (0.45, -0.9)):
        r = one_trailer_analysis(v, E, w)
        u0 = math.sqrt((2 * E - v.J0 * w**2) / (v.M + v.m))
        rows.append([u0, w, 0.0, 0, 0, 0])
        want.append(r)
    rows.append([math.sqrt(2 * 2.0 / (v.M + v.m)), 1.0, 0.0, 0, 0, 0])  # asymptotic: no period
    ds = ensemble(v, np.array(rows), 200.0, observables=["period", "rotation_number"])
    for i, r in enumerate(want):
        assert float(ds.period[i]) == pytest.approx(r.period, rel=1e-10)
        assert float(ds.rotation_number[i]) == pytest.approx(r.rotation_number, rel=1e-10)
    assert math.isnan(float(ds.period[3])) and math.isnan(float(ds.rotation_number[3]))
    # settle time against a dense-grid crossing
    v2 = convoy(2)
    Y0 = random_states(rng, 4, 2)
    ds = ensemble(v2, Y0, 80.0, observables=["settle_time"], settle_eps=1e-2)
    for i in range(4):
        tr = simulate(v2, State.from_vector(Y0[i]), 80.0, dt=0.001)
        g = tr.omega.values**2 + np.sum(tr.alpha.values**2, axis=1) - 1e-4
        j = int(np.argmax(g <= 0))
        assert float(ds.settle_time[i]) == pytest.approx(float(tr.time[j]), abs=2e-3)


def test_ensemble_bad_input():
    with pytest.raises(NTrailerError, match="observables"):
        ensemble(convoy(1), np.zeros((2, 6)), 1.0, observables=["colour"])
    with pytest.raises(NTrailerError, match="states"):
        ensemble(convoy(1), np.zeros((2, 5)), 1.0)
    with pytest.raises(NTrailerError, match="same n"):
        ensemble([convoy(1), convoy(2)], np.zeros((2, 6)), 1.0)
    with pytest.raises(NTrailerError, match="engine.*heyoka.*'scipy'"):
        ensemble(convoy(1), np.ones((2, 6)), 1.0, engine="scipy")
    with pytest.raises(NTrailerError, match="engine.*event observables.*'jax'"):
        ensemble(convoy(1), np.ones((2, 6)), 1.0, observables=["period"], engine="jax")
    with pytest.raises(NTrailerError, match="tol"):
        ensemble(convoy(1), np.ones((2, 6)), 1.0, tol=1e-17, engine="jax")


SMALL = {
    "base": {"vehicle": {"n": 1, "a": 0.0, "M": 1.0, "J0": 0.5, "m": 1.0, "J": 0.2, "ell": 1.0},
             "initial": {"alpha": [0.0]}, "run": {"t_final": 100.0}},
    "vary": {"initial.energy": {"start": 0.3, "stop": 1.2, "num": 8}, "initial.omega": [0.8, 1.0, 1.2]},
    "sweep": {"observables": ["rotation_number", "final_state"], "chunk": 6},
}


def test_sweep_layout_and_values(tmp_path):
    spec = parse_sweep(SMALL)
    assert spec.dims == ("energy", "omega") and spec.shape == (8, 3) and len(spec.blocks) == 4
    res = run_sweep(spec, tmp_path / "a.zarr", scheduler="synchronous")
    assert res == {"blocks": 4, "computed": 4, "skipped": 0, "store": str(tmp_path / "a.zarr")}
    ds = open_results(tmp_path / "a.zarr")
    assert ds.rotation_number.dims == ("energy", "omega") and ds.alpha_final.dims == ("energy", "omega", "trailer")
    assert json.loads(ds.attrs["sweep"])["sweep"]["observables"] == ["rotation_number", "final_state"]
    assert ds.attrs["ntrailer_version"]
    v = one_trailer()
    for i, E in enumerate(ds.energy.values):
        for j, w in enumerate(ds.omega.values):
            got = float(ds.rotation_number[i, j])
            if E < 0.5 * v.J0 * w**2:
                assert math.isnan(got)  # no such state
                continue
            r = one_trailer_analysis(v, float(E), float(w))
            if r.regime == "periodic" and r.period < 100.0:
                assert got == pytest.approx(r.rotation_number, rel=1e-9)
            else:
                assert math.isnan(got)


def test_resume_computes_only_missing_chunks(tmp_path):
    spec = parse_sweep(SMALL)
    first = run_sweep(spec, tmp_path / "r.zarr", scheduler="synchronous", limit=2)  # "interrupted" after 2
    assert first["computed"] == 2 and done_blocks(tmp_path / "r.zarr") == {0, 1}
    import xarray as xr

    opened = []
    real_open = xr.open_zarr
    with pytest.MonkeyPatch.context() as mp:  # the store is opened once for its checks and its results
        mp.setattr(xr, "open_zarr", lambda *a, **k: opened.append(a[0]) or real_open(*a, **k))
        assert open_results(tmp_path / "r.zarr").attrs["blocks_missing"] == 2
    assert len(opened) == 1
    second = run_sweep(spec, tmp_path / "r.zarr", scheduler="synchronous")
    assert second["computed"] == 2 and second["skipped"] == 2
    run_sweep(spec, tmp_path / "ref.zarr", scheduler="synchronous")
    a, b = open_results(tmp_path / "r.zarr"), open_results(tmp_path / "ref.zarr")
    np.testing.assert_array_equal(a.rotation_number.values, b.rotation_number.values)
    other = parse_sweep({**SMALL, "sweep": {**SMALL["sweep"], "chunk": 3}})
    with pytest.raises(NTrailerError, match="different sweep"):
        run_sweep(other, tmp_path / "r.zarr", scheduler="synchronous")


@pytest.mark.slow
def test_a_sweep_on_a_running_scheduler_by_its_address(tmp_path):
    """``--scheduler ADDRESS``: the sweep connects to a cluster it did not start (here one on this machine,
    as `dask scheduler` and `dask worker` would run it) and gives the synchronous run's numbers."""
    from dask.distributed import LocalCluster

    spec = parse_sweep(SMALL)
    ref = run_sweep(spec, tmp_path / "ref.zarr", scheduler="synchronous")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        res = run_sweep(spec, tmp_path / "c.zarr", scheduler=cluster.scheduler_address)
        assert len(cluster.scheduler.workers) == 1  # the cluster is still up: the sweep only connected to it
    assert res.computed == ref.computed == len(spec.blocks)
    a, b = open_results(tmp_path / "c.zarr"), open_results(tmp_path / "ref.zarr")
    for name in b.data_vars:
        if name != "block_done":
            np.testing.assert_array_equal(a[name].values, b[name].values)


@pytest.mark.slow
def test_worker_killed_mid_sweep_loses_and_duplicates_nothing(tmp_path):
    from dask.distributed import Client, LocalCluster

    data = {**SMALL, "base": {**SMALL["base"], "run": {"t_final": 50000.0}},
            "vary": {"initial.energy": {"start": 0.3, "stop": 1.2, "num": 16}, "initial.omega": [0.8, 1.0, 1.2]},
            "sweep": {"observables": ["rotation_number", "final_state"], "chunk": 3}}
    spec = parse_sweep(data)
    run_sweep(spec, tmp_path / "ref.zarr", scheduler="synchronous")
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    try:
        client.run(lambda: __import__("ntrailer.ensemble"))  # warm imports
        assert done_blocks(tmp_path / "ref.zarr") == set(range(len(spec.blocks)))  # (and warms the reader here)
        result, seen, first = {}, [], threading.Event()

        def progress(done, total):
            seen.append(done)
            if done >= 1:
                first.set()

        th = threading.Thread(target=lambda: result.update(run_sweep(spec, tmp_path / "k.zarr", client=client,
                                                                      progress=progress)))
        th.start()
        assert first.wait(timeout=120)
        victim = sorted(client.run(os.getpid).values())[0]
        os.kill(victim, signal.SIGKILL)  # a worker dies in the middle of the sweep
        at_kill = seen[-1]
        assert at_kill < len(spec.blocks), "the sweep ended before the kill"
        th.join(timeout=300)
        assert not th.is_alive() and result["blocks"] == len(spec.blocks)
    finally:
        client.close()
        cluster.close()
    assert done_blocks(tmp_path / "k.zarr") == set(range(len(spec.blocks)))
    a, b = open_results(tmp_path / "k.zarr"), open_results(tmp_path / "ref.zarr")
    np.testing.assert_array_equal(a.rotation_number.values, b.rotation_number.values)
    np.testing.assert_array_equal(a.u_final.values, b.u_final.values)


@pytest.mark.parametrize("bad,needle", [
    ({"vary": {}}, "at least one field"),
    ({"vary": {"vehicle.n": [1, 2]}}, "one n"),
    ({"vary": {"initial.speed": [1.0]}}, "initial.speed"),
    ({"vary": {"initial.energy": {"start": 1, "stop": 2}}}, "start, stop, num"),
    ({"sweep": {"observables": ["colour"]}}, "sweep.observables"),
    ({"sweep": {"chunk": 0}}, "sweep.chunk"),
    ({"swept": {}}, "unknown table"),
    ({"base": {**SMALL["base"], "run": {"engine": "scipy"}}}, "base.run.engine"),
    ({"base": {**SMALL["base"], "run": {"engine": "jax"}}}, "event observables"),
])
def test_bad_sweep_files(bad, needle):
    data = {**SMALL, **bad}
    with pytest.raises(NTrailerError, match=needle.replace(".", r"\.")):
        parse_sweep(data)


def test_sweep_on_jax_equals_sweep_on_heyoka(tmp_path):
    data = {**SMALL, "sweep": {"observables": ["final_state", "energy_error"], "chunk": 6}}
    data["base"] = {**SMALL["base"], "run": {"t_final": 20.0}}
    ref = run_sweep(parse_sweep(data), tmp_path / "h.zarr", scheduler="synchronous")
    data["base"]["run"] = {"t_final": 20.0, "engine": "jax"}
    spec = parse_sweep(data)
    assert spec.engine == "jax"
    run_sweep(spec, tmp_path / "j.zarr", scheduler="synchronous")
    a, b = open_results(tmp_path / "h.zarr"), open_results(tmp_path / "j.zarr")
    assert ref["computed"] == 4 and np.isnan(a.u_final.values).sum() == np.isnan(b.u_final.values).sum() > 0
    np.testing.assert_allclose(b.u_final.values, a.u_final.values, atol=1e-9)
    np.testing.assert_allclose(b.alpha_final.values, a.alpha_final.values, atol=1e-9)


def test_example_sweeps_parse():
    for name in ("one_trailer_rotation", "settle_two_trailers"):
        spec = load_sweep(f"examples/sweeps/{name}.toml")
        assert len(spec.blocks) >= 2
    assert load_sweep("examples/sweeps/one_trailer_rotation.toml").dims == ("energy", "omega")


@pytest.mark.slow
def test_cli_sweep_and_plot(tmp_path):
    import tomli_w

    f = tmp_path / "s.toml"
    f.write_text(tomli_w.dumps(SMALL))
    runner = CliRunner()
    res = runner.invoke(app, ["sweep", str(f), "--out", str(tmp_path / "s.zarr"), "--workers", "2", "--json", "--quiet"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["computed"] == len(load_sweep(f).blocks)
    res = runner.invoke(app, ["sweep", str(f), "--out", str(tmp_path / "s.zarr"), "--json", "--quiet"])
    assert json.loads(res.stdout)["computed"] == 0
    res = runner.invoke(app, ["plot-sweep", str(tmp_path / "s.zarr"), "--plot", str(tmp_path / "m.png")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
    res = runner.invoke(app, ["plot-sweep", str(tmp_path / "nope.zarr")])
    assert res.exit_code == 2 and "does not exist" in res.output
