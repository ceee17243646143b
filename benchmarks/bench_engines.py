"""heyoka (Taylor) against scipy's solve_ivp (DOP853) on the NumPy field, in one process.

Headline: n = 10, a = 0, t_final = 1000, tolerance 1e-10 for both (target: heyoka >= 100x).
Then the cost per simulated time unit for n = 3, 10, 30, 100, compile time apart, and heyoka's
machine-precision run next to its 1e-10 run. ``--json`` prints one JSON object.

    python benchmarks/bench_engines.py [--json] [--quick]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ntrailer import State, convoy
from scipy.integrate import solve_ivp

from ntrailer.dynamics import vector_field
from ntrailer.engines import EngineResult, get_engine
from ntrailer.engines.heyoka_engine import build_integrator


def state(n: int) -> np.ndarray:
    rng = np.random.default_rng(n)
    return State(1.0, 0.4, rng.uniform(-0.5, 0.5, n)).vector()


def timed(engine: str, vehicle, y0, T: float, tol: float, repeat: int = 3):
    """Best wall time of ``repeat`` runs (compile excluded). ``scipy`` is the peer as a user would
    run it: ``solve_ivp(method="DOP853")`` on the NumPy field; ``heyoka`` is ntrailer's engine."""
    if engine == "scipy":
        p = vehicle.source_params
        best, sol = np.inf, None
        for _ in range(repeat):
            t0 = time.perf_counter()
            sol = solve_ivp(lambda t, y: vector_field(y, p), (0.0, T), y0, method="DOP853", rtol=tol, atol=tol)
            best = min(best, time.perf_counter() - t0)
        return best, EngineResult(sol.y.T[[0, -1]], len(sol.t) - 1, 0.0, best)
    eng = get_engine(engine)
    best, res = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = eng.integrate(vehicle, y0, np.array([0.0, T]), tol)
        best = min(best, time.perf_counter() - t0 - res.compile_s)
    return best, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quick", action="store_true", help="shorter scipy runs (per-unit costs only)")
    args = ap.parse_args()
    eps = float(np.finfo(float).eps)
    out: dict = {}

    # headline
    n, T, tol = 10, 1000.0, 1e-10
    v = convoy(n, a=0.0)
    y0 = state(n)
    _, compile_s = build_integrator(n, tol)
    hy_s, hy = timed("heyoka", v, y0, T, tol)
    _, ref = timed("heyoka", v, y0, T, eps, repeat=1)
    sc_s, sc = timed("scipy", v, y0, T, tol, repeat=1)
    err = lambda r: float(np.max(np.abs(r.states[-1] - ref.states[-1])))  # noqa: E731
    out["headline"] = {"n": n, "a": 0.0, "t_final": T, "tol": tol, "heyoka_s": hy_s, "scipy_s": sc_s,
                       "heyoka_steps": hy.steps, "scipy_steps": sc.steps, "heyoka_compile_s": compile_s,
                       "heyoka_error_vs_eps_run": err(hy), "scipy_error_vs_eps_run": err(sc)}
    out["speedup_vs_scipy"] = sc_s / hy_s

    rows = []
    for n in (3, 10, 30, 100):
        v, y0 = convoy(n), state(n)
        t0 = time.perf_counter()
        build_integrator(n, 1e-10)
        build_integrator(n, eps)
        cs = time.perf_counter() - t0
        T_hy = 1000.0
        h10, _ = timed("heyoka", v, y0, T_hy, 1e-10)
        heps, _ = timed("heyoka", v, y0, T_hy, eps)
        T_sc = 20.0 if args.quick else 100.0
        s10, _ = timed("scipy", v, y0, T_sc, 1e-10, repeat=1)
        rows.append({"n": n, "heyoka_1e-10_per_unit_s": h10 / T_hy, "heyoka_eps_per_unit_s": heps / T_hy,
                     "scipy_1e-10_per_unit_s": s10 / T_sc, "ratio_1e-10": (s10 / T_sc) / (h10 / T_hy),
                     "heyoka_build_s (1e-10 + eps, from cache if present)": cs})
    out["per_time_unit"] = rows

    if args.json:
        print(json.dumps(out, indent=2))
        return
    h = out["headline"]
    print(f"headline n=10, a=0, t=1000, tol=1e-10: heyoka {h['heyoka_s']:.4f} s ({h['heyoka_steps']} steps), "
          f"scipy DOP853 {h['scipy_s']:.3f} s ({h['scipy_steps']} steps): speed-up {out['speedup_vs_scipy']:.0f}x")
    print(f"  error of final state vs machine-precision run: heyoka {h['heyoka_error_vs_eps_run']:.1e}, "
          f"scipy {h['scipy_error_vs_eps_run']:.1e}; heyoka compile {h['heyoka_compile_s']:.2f} s")
    print(f"{'n':>4} {'heyoka 1e-10':>14} {'heyoka eps':>12} {'scipy 1e-10':>12} {'ratio':>8} {'build s':>8}  (s per time unit)")
    for r in rows:
        print(f"{r['n']:>4} {r['heyoka_1e-10_per_unit_s']:>14.2e} {r['heyoka_eps_per_unit_s']:>12.2e} "
              f"{r['scipy_1e-10_per_unit_s']:>12.2e} {r['ratio_1e-10']:>8.0f} "
              f"{r['heyoka_build_s (1e-10 + eps, from cache if present)']:>8.2f}")


if __name__ == "__main__":
    main()
