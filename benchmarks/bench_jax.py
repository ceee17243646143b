"""Long convoys: the jax engine (diffrax Dopri8) against solve_ivp DOP853 on the NumPy field.

n = 1000 and n = 10000, t_final = 10, rtol = atol = 1e-10 for both (target: jax >= 5x, compile
<= 5 s, reported apart). The scipy peer calls ``solve_ivp`` once on the whole interval, with the
same array field (``ntrailer.dynamics.vector_field``) evaluated by NumPy; both timed as the best of
three runs.

Each row also reports what bounds the ratio on the machine at hand, measured in the same run:

* the cost of one field evaluation in NumPy, in plain ``jax.numpy`` and in the namespace the jax
  engine uses (:func:`ntrailer.engines.jax_engine.array_namespace`), each inside a compiled loop;
* diffrax's own cost per Dopri8 step (a field that costs nothing, ``dy/dt = -y``, fixed steps) and
  XLA's cost of the n cosines and n sines every evaluation needs, computed once each;
* how many cosine and sine operations XLA's optimised field computes (its CPU fusion repeats them
  in every consumer; the engine's namespace computes each once);
* ``bound``: scipy's time over the jax run's steps times (diffrax's per-step cost + 13 stages x
  the trigonometry) -- the speed-up a jax field with nothing but its sines and cosines would reach.

``--json`` for JSON.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.integrate import solve_ivp

from ntrailer import State, convoy
from ntrailer.dynamics import vector_field
from ntrailer.engines.jax_engine import JaxEngine, _jax, array_namespace, solver_stats

STAGES = 13  # Dopri8's function evaluations per step (no FSAL)


def _best_of_three(run, x, count: int) -> float:
    """Seconds per unit of work (``count`` units per call) of the compiled ``run(x)``, best of three."""
    run(x).block_until_ready()
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        run(x).block_until_ready()
        best = min(best, (time.perf_counter() - t0) / count)
    return best


def _per_call(fn, x, reps: int = 200) -> float:
    """Seconds per ``fn`` call inside a compiled ``fori_loop`` (no dispatch in the timing)."""
    jax, _ = _jax()
    return _best_of_three(jax.jit(lambda y: jax.lax.fori_loop(0, reps, lambda i, acc: acc + 1e-12 * fn(acc), y)),
                          x, reps)


def _diffrax_step_cost(size: int, steps: int = 200) -> float:
    """Seconds per Dopri8 step for a field that costs nothing (dy/dt = -y), fixed steps."""
    jax, jnp = _jax()
    import diffrax

    term = diffrax.ODETerm(lambda t, y, a: -y)

    def solve(y0):
        return diffrax.diffeqsolve(term, diffrax.Dopri8(), 0.0, 1.0, 1.0 / steps, y0,
                                   stepsize_controller=diffrax.ConstantStepSize(), max_steps=steps + 1,
                                   saveat=diffrax.SaveAt(t1=True), adjoint=diffrax.ForwardMode()).ys

    return _best_of_three(jax.jit(solve), jnp.ones(size), steps)


def _trig_ops(fn, x) -> tuple[int, int]:
    """How many cosine and sine operations XLA's optimised program for ``fn(x)`` computes."""
    jax, _ = _jax()
    text = jax.jit(fn).lower(x).compile().as_text()
    return text.count(" cosine("), text.count(" sine(")


def _field_costs(n: int, y0: np.ndarray, p: np.ndarray) -> dict:
    jax, jnp = _jax()
    xp = array_namespace()
    yj, pj = jnp.asarray(y0), jnp.asarray(p)
    t0, reps = time.perf_counter(), 0
    while time.perf_counter() - t0 < 0.3 or reps < 20:
        vector_field(y0, p)
        reps += 1
    numpy_s = (time.perf_counter() - t0) / reps
    return {
        "field_numpy_s": numpy_s,
        "field_jnp_s": _per_call(lambda y: vector_field(y, pj, xp=jnp), yj),
        "field_engine_s": _per_call(lambda y: vector_field(y, pj, xp=xp), yj),
        "trig_s": _per_call(lambda y: xp.cos(y) + xp.sin(y), yj[2 : 2 + n]),
        "diffrax_step_s": _diffrax_step_cost(n + 5),
        # (cos, sin) operations in the compiled field: the shape angles' and the heading's
        "trig_ops_jnp": _trig_ops(lambda y: vector_field(y, pj, xp=jnp), yj),
        "trig_ops_engine": _trig_ops(lambda y: vector_field(y, pj, xp=xp), yj),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--sizes", default="1000,10000")
    ap.add_argument("--t-final", type=float, default=10.0)
    args = ap.parse_args()
    tol, T, rows = 1e-10, args.t_final, []
    for n in map(int, args.sizes.split(",")):
        v = convoy(n)
        y0 = State(1.0, 0.4, np.random.default_rng(n).uniform(-0.3, 0.3, n)).vector()
        eng = JaxEngine()
        first = eng.integrate(v, y0, np.array([0.0, T]), tol)
        best = min(eng.integrate(v, y0, np.array([0.0, T]), tol).wall_s for _ in range(3))
        p = v.source_params
        sc = np.inf
        for _ in range(3):  # best of three, as for jax
            t0 = time.perf_counter()
            sol = solve_ivp(lambda t, y: vector_field(y, p), (0, T), y0, method="DOP853", rtol=tol, atol=tol)
            sc = min(sc, time.perf_counter() - t0)
        err = float(np.max(np.abs(sol.y[:, -1] - first.states[-1])))
        costs = _field_costs(n, y0, p)
        bound = sc / (first.steps * (costs["diffrax_step_s"] + STAGES * costs["trig_s"]))
        rows.append({"n": n, "t_final": T, "tol": tol, "jax_s": best, "jax_compile_s": first.compile_s,
                     "jax_steps": first.steps, "scipy_s": sc, "scipy_steps": len(sol.t) - 1,
                     "scipy_nfev": int(sol.nfev), "speedup": sc / best, "bound": bound,
                     "max_state_difference": err, **costs})
    out = {"backend": solver_stats(), "rows": rows}
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"JAX backend: {out['backend']['backend']}")
    us = 1e6
    for r in rows:
        print(f"n = {r['n']:>6}: jax {r['jax_s']:.3f} s ({r['jax_steps']} steps, compile {r['jax_compile_s']:.2f} s), "
              f"scipy DOP853 {r['scipy_s']:.3f} s ({r['scipy_steps']} steps): {r['speedup']:.1f}x; "
              f"states differ by {r['max_state_difference']:.1e}")
        print(f"           field per evaluation: numpy {r['field_numpy_s'] * us:.0f} us, jax.numpy "
              f"{r['field_jnp_s'] * us:.0f} us, engine {r['field_engine_s'] * us:.0f} us; "
              f"cos+sin {r['trig_s'] * us:.0f} us; diffrax per step {r['diffrax_step_s'] * us:.0f} us "
              f"-> bound {r['bound']:.1f}x")
        print(f"           cosine, sine operations in the compiled field: jax.numpy {r['trig_ops_jnp']}, "
              f"engine {r['trig_ops_engine']} (the heading's included)")


if __name__ == "__main__":
    main()
