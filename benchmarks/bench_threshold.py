"""Where ``engine="auto"`` hands over from heyoka to jax: first-compile and run costs against n.

For each n: heyoka's first compile (in a new process with empty caches: ntrailer's
``$NTRAILER_CACHE`` and heyoka's own, under ``$XDG_CACHE_HOME``) and its run time per simulated
time unit at its default tolerance (machine precision); the same for jax at its default (1e-12),
with heyoka's run also at 1e-12 for a matched comparison; and scipy DOP853 at 1e-12 for reference.
Every run starts from the same state (u = 1, omega = 0.4, angles uniform in +-0.3, t = 100), and the relative energy error at its end
is reported for heyoka and jax at their defaults. ``breakeven_t`` is the simulated time beyond
which heyoka's compile + run costs less than jax's (infinite where jax is also faster per time
unit). ``ntrailer.engines.AUTO_JAX_N`` is read off this table. ``--json`` for JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

_FRESH_COMPILE = """
import numpy as np
from ntrailer.engines.heyoka_engine import build_integrator
print(build_integrator({n}, float(np.finfo(float).eps))[1])
"""


def heyoka_first_compile(n: int) -> float:
    """Seconds heyoka takes to build the n-trailer integrator in a new process with empty caches."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, XDG_CACHE_HOME=d, NTRAILER_CACHE=os.path.join(d, "ntrailer"))
        out = subprocess.run([sys.executable, "-c", _FRESH_COMPILE.format(n=n)], env=env, check=True,
                             capture_output=True, text=True).stdout
    return float(out.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--sizes", default="10,30,60,100,200,300")
    ap.add_argument("--t-final", type=float, default=100.0)
    args = ap.parse_args()
    T, rows = args.t_final, []
    times = np.array([0.0, T])
    with tempfile.TemporaryDirectory() as cache:
        # this process's own compiles go to a scratch cache, not the user's
        os.environ.update(XDG_CACHE_HOME=cache, NTRAILER_CACHE=os.path.join(cache, "ntrailer"))
        from ntrailer import State, convoy
        from ntrailer.dynamics import energy
        from ntrailer.engines import get_engine

        for n in map(int, args.sizes.split(",")):
            v = convoy(n)
            y0 = State(1.0, 0.4, np.random.default_rng(n).uniform(-0.3, 0.3, n)).vector()
            row = {"n": n}
            for name in ("heyoka", "jax", "scipy"):
                eng = get_engine(name)
                tol = eng.default_tol if name != "scipy" else 1e-12
                first = eng.integrate(v, y0, times, tol)
                again = eng.integrate(v, y0, times, tol)
                row[f"{name}_compile_s"] = heyoka_first_compile(n) if name == "heyoka" else first.compile_s
                row[f"{name}_run_per_time_unit_s"] = again.wall_s / T
                E = energy(again.states[:, 0], again.states[:, 1], again.states[:, 2 : 2 + n], v.source_params)
                row[f"{name}_energy_error"] = float(abs(E[-1] / E[0] - 1))
                if name == "heyoka":  # and at jax's tolerance, for a matched comparison
                    eng.integrate(v, y0, times, 1e-12)
                    row["heyoka_1e-12_run_per_time_unit_s"] = eng.integrate(v, y0, times, 1e-12).wall_s / T
            dh = row["heyoka_run_per_time_unit_s"] - row["jax_run_per_time_unit_s"]
            dc = row["jax_compile_s"] - row["heyoka_compile_s"]
            row["breakeven_t"] = float(dc / dh) if dh < 0 else float("inf")
            rows.append(row)
    from ntrailer.engines import AUTO_JAX_N

    out = {"auto_jax_n": AUTO_JAX_N, "t_final": T, "rows": rows}
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"auto: heyoka for n <= {AUTO_JAX_N}, jax above")
    print("seconds; run costs per simulated time unit; heyoka at machine precision unless marked 1e-12, jax and scipy at 1e-12")
    print(f"{'n':>5} | {'heyoka compile':>14} {'run':>9} {'run 1e-12':>9} | {'jax compile':>11} {'run':>9} "
          f"| {'scipy run':>9} | energy error heyoka, jax | heyoka (eps) cheaper beyond t =")
    for r in rows:
        be = "never" if np.isinf(r["breakeven_t"]) else (f"{r['breakeven_t']:.0f}" if r["breakeven_t"] > 0 else "always")
        print(f"{r['n']:>5} | {r['heyoka_compile_s']:>14.2f} {r['heyoka_run_per_time_unit_s']:>9.5f} "
              f"{r['heyoka_1e-12_run_per_time_unit_s']:>9.5f} | {r['jax_compile_s']:>11.2f} {r['jax_run_per_time_unit_s']:>9.5f} "
              f"| {r['scipy_run_per_time_unit_s']:>9.5f} | {r['heyoka_energy_error']:9.1e} {r['jax_energy_error']:9.1e}    | {be}")


if __name__ == "__main__":
    main()
