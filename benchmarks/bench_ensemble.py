"""Ensembles and sweeps: trajectories per second, and the speed-up from 1 to 2 local workers.

(1) n = 3, t_final = 100: ``ntrailer.ensemble.ensemble`` on one thread (heyoka batch/SIMD) against
a loop of ``scipy.integrate.solve_ivp`` (DOP853, NumPy field) on the same machine, same run, both
at rtol = atol = 1e-10 (target >= 300x per core), and the jax engine's vmapped batch path (the one
for an accelerator; here on whatever JAX sees). (2) A sweep of 6,400 such trajectories (t_final = 2000)
on a LocalCluster with 1 and with 2 worker processes, timed after the cluster is up and warm. ``--json`` for JSON.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from ntrailer import convoy
from ntrailer.dynamics import vector_field
from ntrailer.ensemble import ensemble
from ntrailer.sweep import parse_sweep, run_sweep


def states(N, n=3, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0.5, 1.5, N), rng.uniform(-0.8, 0.8, N), rng.uniform(-1, 1, (N, n)),
                            np.zeros((N, 3))])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--trajectories", type=int, default=2000)
    ap.add_argument("--scipy-trajectories", type=int, default=40)
    args = ap.parse_args()
    v, T, tol = convoy(3), 100.0, 1e-10
    Y = states(args.trajectories)
    ensemble(v, Y[:8], T, tol=tol, max_workers=1)  # compile outside the timing
    t0 = time.perf_counter()
    ds = ensemble(v, Y, T, tol=tol, max_workers=1, observables=["final_state", "energy_error"])
    ens_s = time.perf_counter() - t0
    p = v.source_params
    t0 = time.perf_counter()
    finals = []
    for y0 in Y[: args.scipy_trajectories]:
        sol = solve_ivp(lambda t, y: vector_field(y, p), (0, T), y0, method="DOP853", rtol=tol, atol=tol)
        finals.append(sol.y[:, -1])
    sc_s = time.perf_counter() - t0
    ensemble(v, Y[:8], T, tol=tol, engine="jax")  # compile outside the timing
    t0 = time.perf_counter()
    ensemble(v, Y, T, tol=tol, observables=["final_state", "energy_error"], engine="jax")
    jax_rate = args.trajectories / (time.perf_counter() - t0)
    diff = float(np.max(np.abs(np.array(finals)[:, 0] - ds.u_final.values[: args.scipy_trajectories])))
    ens_rate, sc_rate = args.trajectories / ens_s, args.scipy_trajectories / sc_s

    sweep = {"base": {"vehicle": convoy(3).to_dict(), "initial": {"u": 1.0, "omega": 0.3, "alpha": [0.0, 0.0, 0.0]},
                      "run": {"t_final": 20 * T, "tol": tol}},
             "vary": {"initial.alpha[1]": {"start": -1.0, "stop": 1.0, "num": 80},
                      "initial.alpha[2]": {"start": -1.0, "stop": 1.0, "num": 80}},
             "sweep": {"observables": ["final_state"], "chunk": 400}}
    spec = parse_sweep(sweep)
    times = {}
    from dask.distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as d:
        for k in (1, 2):
            with LocalCluster(n_workers=k, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
                    Client(cl) as client:
                client.run(lambda: __import__("ntrailer.sweep"))
                run_sweep(parse_sweep({**sweep, "vary": {"initial.alpha[1]": [0.1, 0.2]}}), Path(d) / f"warm{k}.zarr",
                          client=client)  # compile on the workers outside the timing
                t0 = time.perf_counter()
                run_sweep(spec, Path(d) / f"w{k}.zarr", client=client)
                times[k] = time.perf_counter() - t0
    out = {"n": 3, "t_final": T, "tol": tol, "ensemble_trajectories_per_s_one_thread": ens_rate,
           "scipy_loop_trajectories_per_s": sc_rate, "speedup_per_core": ens_rate / sc_rate,
           "jax_batch_trajectories_per_s": jax_rate,
           "max_u_final_difference": diff, "sweep_points": int(np.prod(spec.shape)),
           "sweep_s_1_worker": times[1], "sweep_s_2_workers": times[2], "worker_speedup": times[1] / times[2]}
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"ensemble (1 thread): {ens_rate:.0f} trajectories/s; solve_ivp loop: {sc_rate:.2f} trajectories/s; "
          f"{out['speedup_per_core']:.0f}x per core (final u differs by {diff:.1e})")
    print(f"jax batch path (vmapped diffrax, all of this machine's cores): {jax_rate:.0f} trajectories/s")
    print(f"sweep of {out['sweep_points']} trajectories: 1 worker {times[1]:.2f} s, 2 workers {times[2]:.2f} s "
          f"(speed-up {out['worker_speedup']:.2f}x; cluster started and warmed beforehand)")


if __name__ == "__main__":
    main()
