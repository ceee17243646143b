"""Planning by flat outputs (spec §12): the planner's time and the replay's cost against a simulate run.

(a) plan a 60 s lane change (3 wide, 30 long) of a heterogeneous on-axle n = 3 convoy with drag,
    1001 samples: the first call (JAX traces and compiles the Taylor-mode chain) and the best of 5
    after it (target: under 1 s);
(b) replay those inputs with scipy (DOP853, tol 1e-12) against a simulate run of the same convoy,
    engine and tolerance from the same initial state with constant traction and torque of the
    plan's size (the peer: the same integrator on the same field with inputs that cost nothing):
    wall time per step and per run, and the replay's deviation from the path;
(c) optimal planning (spec §14, CasADi + IPOPT, ``optimal_plan`` as a user calls it: the continuation's coarse
    meshes, 40 collocation intervals and any refinement, every interval integrated, the open-loop replay and the
    limits' check): the off-axle truck with dolly and semitrailer backing into a bay between walls, and the
    general 2-trailer's parallel park, each cold (no guess; the first plan in this process, so it includes
    compiling the convoy's heyoka integrator) and warm (the scene's guess is that plan, as when re-planning
    after a small change) (target: under 10 s each). One 40-interval mesh alone, and the scaling in intervals
    and n, are benchmarks/bench_optimal.py's.

    python benchmarks/bench_plan.py [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

from ntrailer import Inputs, Vehicle, presets, simulate
from ntrailer.plan import lane_change, motion, plan, replay
from ntrailer.plan import optimal as opt


def truck() -> Vehicle:
    return Vehicle(mass=[2.0, 1.0, 0.8, 1.2], inertia=[0.6, 0.2, 0.3, 0.25], com=[0.4, 0.0, 0.1, -0.1],
                   drawbar=[1.0, 1.3, 0.9], hitch_offset=[0.0] * 3)


def _ipopt(ds) -> dict:
    info = json.loads(ds.attrs["optimal"])
    return {"ipopt_s": info["solve_s"], "iterations": info["iterations"], "status": info["status"],
            "meshes": [r["intervals"] for r in info["refinement"]], "duration": info["duration"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    v, drag = truck(), Inputs(axle_drag=0.03)
    t0 = time.perf_counter()
    p = plan(v, lane_change(3.0, 30.0), duration=60.0, inputs=drag)
    first = time.perf_counter() - t0
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        p = plan(v, lane_change(3.0, 30.0), duration=60.0, inputs=drag)
        times.append(time.perf_counter() - t0)
    again = min(times)

    replay(p)  # warm: the interpolant's evaluations compile their block shape once
    t0 = time.perf_counter()
    r = replay(p)
    replay_s = time.perf_counter() - t0
    start = motion(v, lane_change(3.0, 30.0), duration=60.0, inputs=drag).state(0.0)
    peer_inputs = Inputs(force=float(abs(p.force).max()), torque=float(abs(p.torque).max()), axle_drag=0.03)
    t0 = time.perf_counter()
    s = simulate(v, start, 60.0, engine="scipy", inputs=peer_inputs)
    sim_s = time.perf_counter() - t0
    out = {
        "plan_first_call_s": first, "plan_s": again, "samples": int(p.sizes["time"]),
        "replay_s": replay_s, "replay_steps": int(r.attrs["steps"]), "replay_max_rel_deviation":
        float(r.attrs["max_deviation"]) / float(p.arc_length[-1]),
        "simulate_s": sim_s, "simulate_steps": int(s.attrs["steps"]),
        "replay_per_step_over_simulate_per_step": (replay_s / r.attrs["steps"]) / (sim_s / s.attrs["steps"]),
        "replay_over_simulate": replay_s / sim_s,
        "optimal": {},
    }
    for name, scene_name in (("truck-dolly-semitrailer", "reverse-into-bay"), ("general-2trailer", "parallel-park")):
        veh = presets.preset(name)
        sc = opt.scene(scene_name, veh)
        t0 = time.perf_counter()
        ds = opt.optimal_plan(veh, sc)
        cold = {"seconds": time.perf_counter() - t0, **_ipopt(ds)}
        t0 = time.perf_counter()
        replanned = opt.optimal_plan(veh, dataclasses.replace(sc, guess=ds))
        warm = {"seconds": time.perf_counter() - t0, **_ipopt(replanned)}
        out["optimal"][f"{name} {scene_name}"] = {"cold": cold, "warm": warm}
    if args.json:
        print(json.dumps(out))
        return
    print(f"(a) plan, 60 s lane change, n = 3, {out['samples']} samples: first call {first:.2f} s (compiles), "
          f"then {again * 1e3:.0f} ms (target < 1 s)")
    print(f"(b) replay (scipy, tol 1e-12): {replay_s:.2f} s, {out['replay_steps']} steps, max deviation "
          f"{out['replay_max_rel_deviation']:.1e} of the path; simulate (scipy, constant inputs): {sim_s:.2f} s, "
          f"{out['simulate_steps']} steps; per step replay / simulate = "
          f"{out['replay_per_step_over_simulate_per_step']:.2f}x, per run {out['replay_over_simulate']:.2f}x")
    for case, r in out["optimal"].items():
        c, w = r["cold"], r["warm"]
        print(f"(c) optimal, {case}: cold {c['seconds']:.1f} s (IPOPT {c['ipopt_s']:.1f} s, {c['iterations']} "
              f"iterations on meshes {c['meshes']}, {c['status']}), warm {w['seconds']:.1f} s (IPOPT "
              f"{w['ipopt_s']:.1f} s, {w['iterations']} iterations on {w['meshes']}) (target < 10 s)")


if __name__ == "__main__":
    main()
