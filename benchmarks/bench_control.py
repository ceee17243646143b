"""Driving a plan as a truck is driven (the closed loop of ntrailer.plan): what a Monte-Carlo of the reversing truck
achieves, and what a closed-loop second costs.

The truck with dolly and semitrailer (``truck-dolly-semitrailer``) backs into the built-in bay, planned with 20 % of
its steering lock and rate left for the feedback; each run follows it with the path-coordinate LQR under GNSS-like
noise (5 cm, 0.01 rad), articulation encoders (0.005 rad), a 0.1 s steering lag, one sample of sensor and actuator
delay, +-20 % mass and inertia and +-10 % geometry error, and a start offset of 0.1 m (deviation).

Printed (not asserted): ``monte_carlo`` (runs, success_rate, jackknives, skids, failures, worst path deviation,
seconds), ``lqr_cpu_ms_per_s`` (CPU milliseconds per simulated second of one closed-loop run, the plant included),
and what is not built yet (``nmpc_cpu_ms_per_s``, ``identification``: null).

    python benchmarks/bench_control.py [--runs 20] [--workers 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

from ntrailer import presets
from ntrailer.plan.closed_loop import Actuator, Sensors
from ntrailer.plan.following import follow
from ntrailer.plan.montecarlo import Spread, montecarlo
from ntrailer.plan.optimal import optimal_plan, scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    truck = presets.preset("truck-dolly-semitrailer")
    t0 = time.perf_counter()
    plan = optimal_plan(truck, scene("reverse-into-bay", truck, steer_reserve=0.2, max_speed=1.5))
    plan_s = time.perf_counter() - t0
    spread = Spread(position=0.05, heading=0.01, articulation=0.005, sensor_delay=1, steer_lag=0.1,
                    actuator_delay=1, mass_error=0.2, geometry_error=0.1, offset=0.1)
    c0 = time.process_time()
    one = follow(plan, sensors=Sensors(position=0.05, heading=0.01, articulation=0.005, delay=1, seed=0),
                 steering=Actuator(tau=0.1, delay=1), traction=Actuator(delay=1))
    cpu = time.process_time() - c0
    t0 = time.perf_counter()
    mc = montecarlo(plan, args.runs, spread=spread, workers=args.workers)
    mc_s = time.perf_counter() - t0
    a = mc.attrs
    out = {"plan_s": plan_s, "plan_duration_s": float(plan.time[-1]),
           "monte_carlo": {k: a[k] for k in ("runs", "success_rate", "jackknives", "skids", "failures",
                                            "worst_path_deviation")} | {"seconds": mc_s, "workers": args.workers},
           "lqr_cpu_ms_per_s": 1e3 * cpu / float(one.time[-1]), "nmpc_cpu_ms_per_s": None, "identification": None}
    if args.json:
        print(json.dumps(out))
        return
    m = out["monte_carlo"]
    print(f"plan: {plan_s:.1f} s for a {out['plan_duration_s']:.1f} s maneuver")
    print(f"monte carlo: {m['runs']} runs in {mc_s:.1f} s on {args.workers} workers: success {m['success_rate']:.1%}, "
          f"{m['jackknives']} jack-knives, {m['skids']} skids, {m['failures']} failed, worst deviation "
          f"{m['worst_path_deviation']:.3g} m")
    print(f"LQR closed loop: {out['lqr_cpu_ms_per_s']:.0f} ms of CPU per simulated second (plant included)")
    print("NMPC, identification: not built")


if __name__ == "__main__":
    main()
