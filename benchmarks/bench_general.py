"""General convoys (spec §11): heyoka against solve_ivp, and the general field's cost at the source's vehicle.

(a) the source's vehicle, n = 10, a = 0, t = 1000, tol 1e-10: heyoka on the source's field [3.1]
    against ``solve_ivp(method="DOP853")`` on the NumPy source field (as in bench_engines.py);
    heyoka in its default code (``heyoka_system.default_code``: unrolled without LLVM's optimisations at n = 10)
    and with ``compact_mode=False`` (optimised unrolled code: faster steps, a much longer first compile), both
    timed around the same solve_ivp run;
(b) a heterogeneous off-axle n = 10 convoy (every body its own mass, inertia, centre of mass,
    drawbar; hitches of both signs), coasting and with forces (sine traction, drag on every axle):
    heyoka on the general field against solve_ivp on the NumPy general field;
(c) the general field at the source's parameters against the source's field, heyoka time per
    Taylor step (same steps: the fields agree to rounding), which decides that the source's field
    stays as the special case for coasting source vehicles.
(d) the NumPy fields' cost per evaluation (the peers' right-hand sides), n = 10.
(e) ensembles of general convoys (n = 3, every body its own parameters, offset hitches; t = 100,
    tol 1e-10): trajectories per second on one thread against a loop of solve_ivp on the NumPy
    general field (target >= 300x per core).
(f) what each code costs: a cold compile (no cache of ntrailer's or heyoka's) of (a)'s and (b)'s forced
    system in each of heyoka_system.CODES (compact, unrolled without LLVM's optimisations, optimised unrolled).
(g) the default, engine="auto", as a first run on a fresh machine sees it (nothing compiled in this process or
    the disk cache): for each case of (a) and (b), the code auto chooses for this run (t = 1000; its reason printed),
    its compile from cold, and its ratio, timed in the same way around the same solve_ivp run, with compact code's
    beside it; then what auto chooses once optimised unrolled code is compiled (after (a) and (b), and on any later
    run once the disk cache holds it).

    python benchmarks/bench_general.py [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from ntrailer import State, convoy, dynamics, mechanics
from ntrailer.applied import Inputs, Sine, drag_force_arrays
from ntrailer.engines.heyoka_engine import auto_mode, build_general, build_integrator
from ntrailer.vehicle import Vehicle


def hetero(n: int) -> Vehicle:
    rng = np.random.default_rng(42)
    return Vehicle(mass=rng.uniform(0.5, 3, n + 1), inertia=rng.uniform(0.05, 1, n + 1), com=rng.uniform(-0.5, 0.5, n + 1),
                   drawbar=rng.uniform(0.6, 2, n), hitch_offset=rng.uniform(-0.4, 0.4, n))


def best(fn, repeat=7):
    out, t = None, np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t = min(t, time.perf_counter() - t0)
    return t, out


def heyoka_run(ta, y0, pars, T, repeat=7):
    def go():
        ta.time, ta.state[:], ta.pars[:] = 0.0, y0, pars[: len(ta.pars)]
        return ta.propagate_until(T)
    t, res = best(go, repeat)
    return t, int(res[3])


def against_scipy(ta, z0, pars, T, rhs, tol, full=None):
    """heyoka (best of 7 before and 7 after) and one solve_ivp run between them; ``full``: ``(integrator,
    compile seconds)`` of the same system with ``compact_mode=False``, timed alongside."""
    tas = {"": ta} if full is None else {"": ta, "_full": full[0]}
    before = {k: heyoka_run(t, z0, pars, T) for k, t in tas.items()}
    ss, ssteps = scipy_run(rhs, z0, T, tol)
    after = {k: heyoka_run(t, z0, pars, T) for k, t in tas.items()}
    out = {"scipy_s": ss, "scipy_steps": ssteps}
    for k in tas:
        hs = min(before[k][0], after[k][0])
        out |= {f"heyoka{k}_s": hs, f"heyoka{k}_steps": before[k][1], f"ratio{k}": ss / hs}
    if full is not None:
        out["full_build_s"] = full[1]  # a lookup when a cache holds it; (f) times cold compiles
    return out


def cold_compile(system, size, tol, code: str) -> float:
    """Seconds to compile ``system`` in ``code`` (``heyoka_system.CODES``) with heyoka's own caches off (ntrailer's
    is not consulted here)."""
    import heyoka as hy

    from ntrailer.engines.heyoka_system import CODES

    was = hy.llvm_state.get_diskcache_enabled()
    hy.llvm_state.set_diskcache_enabled(False)
    hy.llvm_state.clear_memcache()
    try:
        t0 = time.perf_counter()
        hy.taylor_adaptive(system, np.zeros(size), tol=tol, **CODES[code])
        return time.perf_counter() - t0
    finally:
        hy.llvm_state.set_diskcache_enabled(was)


def scipy_run(rhs, y0, T, tol):
    t, sol = best(lambda: solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=tol, atol=tol), repeat=1)
    return t, len(sol.t) - 1


def general_rhs(pg, inputs, n):
    """The peer's right-hand side: the NumPy general field, with the sine traction and drag when forced."""
    if inputs is None:
        return lambda t, y: mechanics.vector_field(y, pg)
    c, f = drag_force_arrays(inputs.for_vehicle(n), n)
    return lambda t, y: mechanics.vector_field(y, pg, force=inputs.force(t), torque=0.0, drag=c, axle_force=f,
                                               with_power=True)


def per_eval(fn, y):
    fn(y)
    k, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 0.3:
        fn(y)
        k += 1
    return (time.perf_counter() - t0) / k


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    n, T, tol = 10, 1000.0, 1e-10
    y0 = State(1.0, 0.4, np.random.default_rng(n).uniform(-0.5, 0.5, n)).vector()
    out: dict = {}

    v = convoy(n, a=0.0)
    ta, _ = build_integrator(n, tol)
    p6 = v.source_params
    out["a_source"] = against_scipy(ta, y0, p6, T, lambda t, y: dynamics.vector_field(y, p6), tol,
                                    full=build_integrator(n, tol, compact=False))

    w = hetero(n)
    pg = mechanics.parameters(w)
    runs = {}
    for label, inputs in (("b_general_coasting", None),
                          ("b_general_forced", Inputs(force=Sine(0.1, 0.3, 7.0, 0.0), axle_drag=0.02))):
        ta, gs, _ = build_general(w, inputs, tol)
        z0 = np.append(y0, 0.0) if gs.work else y0
        rhs = general_rhs(pg, inputs, n)
        full = build_general(w, inputs, tol, compact=False)
        out[label] = against_scipy(ta, z0, gs.pars(w, inputs, 0.0), T, rhs, tol, full=(full[0], full[2]))
        out[label]["decomposition"] = len(ta.decomposition)
        runs[label] = (ta, z0, gs.pars(w, inputs, 0.0))
    per_step = {k: np.inf for k in runs}
    for _ in range(7):  # interleaved: the cost of one Taylor step, coasting against forced
        for k, (ta, z0, pars) in runs.items():
            t, steps = heyoka_run(ta, z0, pars, 200.0, repeat=1)
            per_step[k] = min(per_step[k], t / steps)
    for k in runs:
        out[k]["per_step_us_interleaved"] = 1e6 * per_step[k]

    rows = []
    for a in (0.0, 0.4):
        v = convoy(n, a=a)
        ta_s, _ = build_integrator(n, tol)
        ta_g, gs, _ = build_general(v, None, tol)
        ts = tg = np.inf
        for _ in range(9):  # interleaved, so that a drift of the machine's speed hits both alike
            t1, steps_s = heyoka_run(ta_s, y0, v.source_params, T, repeat=1)
            t2, steps_g = heyoka_run(ta_g, y0, gs.pars(v, None, 0.0), T, repeat=1)
            ts, tg = min(ts, t1), min(tg, t2)
        rows.append({"a": a, "source_per_step_us": 1e6 * ts / steps_s, "general_per_step_us": 1e6 * tg / steps_g,
                     "steps": [steps_s, steps_g], "ratio": (tg / steps_g) / (ts / steps_s)})
    out["c_general_at_source_parameters"] = rows

    v = convoy(n)
    out["d_numpy_field_per_eval_us"] = {
        "source": 1e6 * per_eval(lambda y: dynamics.vector_field(y, v.source_params), y0),
        "general_at_source": 1e6 * per_eval(lambda y: mechanics.vector_field(y, mechanics.parameters(v)), y0),
        "general_hetero": 1e6 * per_eval(lambda y: mechanics.vector_field(y, pg), y0)}

    from ntrailer.ensemble import ensemble

    rng = np.random.default_rng(3)
    vs = [hetero(3).replace(hitch_offset=list(rng.uniform(-0.4, 0.4, 3))) for _ in range(1000)]
    Y = np.column_stack([rng.uniform(0.5, 1.5, 1000), rng.uniform(-0.8, 0.8, 1000), rng.uniform(-1, 1, (1000, 3)),
                         np.zeros((1000, 3))])
    ensemble(vs[:8], Y[:8], 100.0, tol=tol, max_workers=1)  # compile outside the timing
    t0 = time.perf_counter()
    ds = ensemble(vs, Y, 100.0, tol=tol, max_workers=1, observables=["final_state"])
    ens_rate = len(vs) / (time.perf_counter() - t0)
    t0, finals = time.perf_counter(), []
    for v_, y0 in zip(vs[:20], Y[:20]):
        p_ = mechanics.parameters(v_)
        sol = solve_ivp(lambda t, y, p_=p_: mechanics.vector_field(y, p_), (0, 100.0), y0, method="DOP853",
                        rtol=tol, atol=tol)
        finals.append(sol.y[0, -1])
    sc_rate = 20 / (time.perf_counter() - t0)
    out["e_ensemble"] = {"ensemble_per_s": ens_rate, "scipy_loop_per_s": sc_rate, "ratio": ens_rate / sc_rate,
                         "max_u_final_difference": float(np.max(np.abs(np.array(finals) - ds.u_final.values[:20])))}

    from ntrailer.engines.heyoka_engine import general_system, system

    forced = Inputs(force=Sine(0.1, 0.3, 7.0, 0.0), axle_drag=0.02)
    gs = general_system(w, forced)
    out["f_cold_compile_s"] = {
        f"{label}_{code}": cold_compile(sys_, size, tol, code)
        for label, sys_, size in (("source", system(n), n + 5), ("general_forced", gs.system(), n + 6))
        for code in ("compact", "unrolled-O0", "unrolled")}

    import heyoka as hy

    from ntrailer.engines import heyoka_system

    def cold(fn):  # a fresh machine: neither ntrailer's caches nor heyoka's hold anything
        memory, was = dict(heyoka_system._MEMORY), hy.llvm_state.get_diskcache_enabled()
        heyoka_system._MEMORY.clear()
        hy.llvm_state.set_diskcache_enabled(False)
        hy.llvm_state.clear_memcache()
        old = os.environ.get("NTRAILER_CACHE")
        with tempfile.TemporaryDirectory() as empty:
            os.environ["NTRAILER_CACHE"] = empty
            try:
                return fn()
            finally:
                heyoka_system._MEMORY.update(memory)
                hy.llvm_state.set_diskcache_enabled(was)
                if old is None:
                    os.environ.pop("NTRAILER_CACHE", None)
                else:
                    os.environ["NTRAILER_CACHE"] = old

    auto = {}
    y0 = State(1.0, 0.4, np.random.default_rng(n).uniform(-0.5, 0.5, n)).vector()  # (a)'s and (b)'s start again
    for key, vehicle, inputs in (("a_source", convoy(n, a=0.0), None), ("b_general_coasting", w, None),
                                 ("b_general_forced", w, forced)):
        source = inputs is None and key == "a_source"

        def build(code):
            if source:
                return build_integrator(n, tol, code=code)[::-1]
            ta, gs_, s_ = build_general(vehicle, inputs, tol, code=code)
            return s_, ta, gs_

        if source:
            pars, z0, rhs = vehicle.source_params, y0, lambda t, y, p=vehicle.source_params: dynamics.vector_field(y, p)
        else:
            gs_ = general_system(vehicle, inputs)
            pars, z0 = gs_.pars(vehicle, inputs, 0.0), (np.append(y0, 0.0) if gs_.work else y0)
            rhs = general_rhs(pg, inputs, n)
        code, why = cold(lambda: auto_mode(vehicle, inputs, tol, T))
        seconds, ta = cold(lambda: build(code))[:2]
        ta_compact = build("compact")[1]
        r = against_scipy(ta, z0, pars, T, rhs, tol, full=(ta_compact, 0.0))
        later, why_later = auto_mode(vehicle, inputs, tol, T)
        auto[key] = {"mode": code, "reason": why, "cold_compile_s": seconds, "ratio": r["ratio"],
                     "ratio_compact": r["ratio_full"], "later_mode": later, "later_reason": why_later}
    out["g_auto"] = auto

    if args.json:
        print(json.dumps(out, indent=2))
        return
    for key, title in (("a_source", "(a) source's vehicle"), ("b_general_coasting", "(b) off-axle hetero, coasting"),
                       ("b_general_forced", "(b) off-axle hetero, forced")):
        r = out[key]
        print(f"{title:34s} n=10 t=1000 tol=1e-10: heyoka's default code {r['heyoka_s']:.4f} s ({r['heyoka_steps']} steps), "
              f"solve_ivp {r['scipy_s']:.3f} s ({r['scipy_steps']} steps): {r['ratio']:.0f}x; "
              f"compact_mode=False {r['heyoka_full_s']:.4f} s: {r['ratio_full']:.0f}x"
              + (f"; {r['decomposition']} operations, {r['per_step_us_interleaved']:.1f} us/step interleaved"
                 if "decomposition" in r else ""))
    for key, title in (("a_source", "(a)"), ("b_general_coasting", "(b) coasting"), ("b_general_forced", "(b) forced")):
        print(f"{title}: compact_mode=False is {out[key]['heyoka_s'] / out[key]['heyoka_full_s']:.2f}x faster per step")
    for r in rows:
        print(f"(c) general field at the source's parameters (a = {r['a']}): {r['general_per_step_us']:.1f} us/step "
              f"vs source field {r['source_per_step_us']:.1f} us/step: ratio {r['ratio']:.2f} (steps {r['steps']})")
    d = out["d_numpy_field_per_eval_us"]
    print(f"(d) NumPy field per evaluation, n=10: source {d['source']:.0f} us, general at the source's parameters "
          f"{d['general_at_source']:.0f} us, general off-axle {d['general_hetero']:.0f} us")
    e = out["e_ensemble"]
    print(f"(e) ensemble of general convoys, n=3, t=100: {e['ensemble_per_s']:.0f} trajectories/s on one thread, "
          f"solve_ivp loop {e['scipy_loop_per_s']:.1f}/s: {e['ratio']:.0f}x per core "
          f"(final u agree to {e['max_u_final_difference']:.1e})")
    c = out["f_cold_compile_s"]
    print("(f) cold compile, n=10: " + ", ".join(f"{k} {v:.2f} s" for k, v in c.items()))
    for key, r in out["g_auto"].items():
        print(f"(g) engine='auto' on {key}, a first run: {r['mode']} code, compiled from cold in "
              f"{r['cold_compile_s']:.2f} s, {r['ratio']:.0f}x (compact code {r['ratio_compact']:.0f}x) "
              f"({r['reason']}); once compiled: {r['later_mode']} ({r['later_reason']})")


if __name__ == "__main__":
    main()
