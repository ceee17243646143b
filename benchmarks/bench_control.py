"""Driving a plan as a truck is driven (the closed loop of ntrailer.plan): what a Monte-Carlo of the reversing truck
achieves, and what a closed-loop second costs.

The truck with dolly and semitrailer (``truck-dolly-semitrailer``) backs into the built-in bay, planned with 20 % of
its steering lock and rate left for the feedback; each run follows it with the path-coordinate LQR under GNSS-like
noise (5 cm, 0.01 rad), articulation encoders (0.005 rad), a 0.1 s steering lag, one sample of sensor and actuator
delay, +-20 % mass and inertia and +-10 % geometry error, and a start offset of 0.1 m (deviation).

Printed (not asserted): ``monte_carlo`` (runs, success_rate, jackknives, skids, failures, worst path deviation,
seconds), ``lqr_cpu_ms_per_s`` (CPU milliseconds per simulated second of one closed-loop run, the plant included),
``identification`` (over ``--logs`` seeded 60 s logs of the truck driven forward by
``ntrailer.analysis.identification.excitation`` at 10 Hz, its masses, inertias and centres of mass drawn within
+-20 % and hidden, the pose and joint angles noisy as above, the steering angle 0.002 rad: the largest relative
error of the determined combinations (the total mass M and the axle inertias K_k), the share of their 95 % intervals
that cover the truth, and the median fit time), ``joints`` (the same plan followed under the sensors and actuators
alone, no model error, with the joint angles from encoders, estimated from B0's pose and the last body's relative
heading (0.005 rad), or from B0's pose alone: ``Sensors.joints``), ``nmpc_cpu_ms_per_s`` and ``nmpc`` (the
same closed-loop run with ``follower="nmpc"``: its solve times, and both followers' deviation and final error,
exact and noisy), ``rate_lqr_loop_cpu_ms_per_s`` and ``nmpc_loop_cpu_ms_per_s`` (one run of the loop below with
either follower; ``nmpc_loop``: the NMPC's solve times by IPOPT and by FATROP), and ``closed_loop``: the Monte-Carlo
of the issue's loop (``TRUCK_LOOP``: 20 Hz, GNSS 5 cm / 0.01 rad, encoders 0.005 rad, two samples (100 ms) of delay
each way, a 0.2 s steering servo at the truck's rate limit, +-20 % mass and inertia) per case of ``CASES``: the rate
LQR on the filter's readings carried forward through the delays with +-10 % geometry (``goal``; with the antenna on
the semitrailer: ``goal_antenna_last``), the same without the geometry's error, and with one piece taken away at a
time (the LQR of the angle, no prediction, the raw readings, the joints estimated from the pose and the
semitrailer's relative heading).

    python benchmarks/bench_control.py [--runs 20] [--workers 2] [--logs 10] [--json]
    python benchmarks/bench_control.py --case no_geometry_error --case-runs no_geometry_error=1000 --json
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ntrailer import State, presets, simulate
from ntrailer.analysis.identification import combinations, excitation, identify
from ntrailer.applied import Inputs
from ntrailer.plan.closed_loop import Actuator, Sensors, Steering
from ntrailer.plan.following import follow
from ntrailer.plan.montecarlo import Spread, montecarlo, run_one
from ntrailer.plan.optimal import optimal_plan, scene


SIGMA = dict(position=0.05, heading=0.01, articulation=0.005, steer=0.002)


def identification(logs: int) -> dict:
    """Fits of hidden trucks from noisy logs: the worst relative error of M and K_k, their intervals' coverage."""
    v = presets.preset("truck-dolly-semitrailer")
    drag = [240.0, 25.0, 335.0]
    errors, covered, seconds = [], [], []
    for seed in range(logs):
        rng = np.random.default_rng(1000 + seed)
        draw = lambda x: tuple(float(a) * rng.uniform(0.8, 1.2) for a in x)  # noqa: E731
        truth = v.replace(mass=draw(v.mass), inertia=draw(v.inertia), com=draw(v.com))
        cmd = excitation(v, 60.0, drag=drag, seed=seed)
        log = simulate(truth, State(s=2.0, steer=0.0, alpha=[0.0, 0.0]), 60.0, dt=0.1,
                       inputs=Inputs(force=cmd.force, steer_rate=cmd.steer_rate, axle_drag=drag))
        log = log[["x", "y", "theta", "alpha", "steer", "force", "steer_rate"]]
        for k, key in (("x", "position"), ("y", "position"), ("theta", "heading"), ("alpha", "articulation"),
                       ("steer", "steer")):
            log[k] = log[k] + rng.normal(size=log[k].shape) * SIGMA[key]
        fit = identify(log, v, drag=drag, sigma=SIGMA)
        want, _ = combinations(truth)
        for k, (est, std) in fit.combinations.items():
            errors.append(abs(est - want[k]) / abs(want[k]))
            covered.append(abs(est - want[k]) <= 1.96 * std)
        seconds.append(fit.wall_s)
    return {"logs": logs, "max_rel_error": float(max(errors)), "coverage": float(np.mean(covered)),
            "median_fit_s": float(np.median(seconds))}


#: The closed loop the issue states: 20 Hz, GNSS 5 cm / 0.01 rad, encoders 0.005 rad, 100 ms (two samples) of delay
#: each way, a steering servo of 0.2 s, +-20 % mass and inertia.
TRUCK_LOOP = dict(position=0.05, heading=0.01, articulation=0.005, sensor_delay=2, actuator_delay=2, steer_lag=0.2,
                  servo=True, mass_error=0.2, period=0.05)
#: The controller that holds it: the rate-weighted LQR on the filter's readings carried forward through the delays.
BEST = dict(follower="rate-lqr", predict=True, filtered=True)
CASES = {"goal": TRUCK_LOOP | BEST | {"geometry_error": 0.1},
         "goal_antenna_last": TRUCK_LOOP | BEST | {"geometry_error": 0.1, "antenna": "last"},
         "no_geometry_error": TRUCK_LOOP | BEST,
         "no_geometry_error_joints_last": TRUCK_LOOP | BEST | {"joints": "last"},
         "no_geometry_error_lqr": TRUCK_LOOP | {"follower": "lqr", "filtered": True, "predict": True},
         "no_geometry_error_nmpc": TRUCK_LOOP | {"follower": "nmpc", "filtered": True, "predict": True},
         "no_geometry_error_no_prediction": TRUCK_LOOP | {"follower": "rate-lqr", "filtered": True},
         "no_geometry_error_raw_readings": TRUCK_LOOP | {"follower": "rate-lqr", "predict": True}}


def closed_loop(plan, args) -> dict:
    """Each case of :data:`CASES` (or those asked for) over its runs: success, jack-knives, the final errors."""
    out = {}
    for name, kw in CASES.items():
        if args.cases and name not in args.cases:
            continue
        t0 = time.perf_counter()
        m = montecarlo(plan, args.loop_runs.get(name, args.runs), spread=Spread(**kw), workers=args.workers)
        err = m.final_position_error.values
        out[name] = {k: m.attrs[k] for k in ("runs", "success_rate", "jackknives", "skids", "failures",
                                             "worst_path_deviation")} | {
            "median_final_position_error": float(np.nanmedian(err)),
            "p99_final_position_error": float(np.nanpercentile(err, 99)),
            "seconds": time.perf_counter() - t0, "spread": kw}
        if not args.json:
            o = out[name]
            print(f"closed loop {name}: {o['runs']} runs, success {o['success_rate']:.1%}, {o['jackknives']} "
                  f"jack-knives, final error median {o['median_final_position_error']:.3f}, 99th percentile "
                  f"{o['p99_final_position_error']:.3f} ({o['seconds']:.0f} s)", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--logs", type=int, default=10)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--case", dest="cases", action="append", default=[],
                    help="Run only these closed-loop cases (repeat; default all) and skip the rest of the bench.")
    ap.add_argument("--case-runs", action="append", default=[], metavar="NAME=RUNS",
                    help="Runs of one closed-loop case (default --runs).")
    args = ap.parse_args()
    args.loop_runs = {k: int(v) for k, v in (x.split("=", 1) for x in args.case_runs)}
    truck = presets.preset("truck-dolly-semitrailer")
    t0 = time.perf_counter()
    plan = optimal_plan(truck, scene("reverse-into-bay", truck, steer_reserve=0.2, max_speed=1.5))
    plan_s = time.perf_counter() - t0
    if args.cases:
        loop = closed_loop(plan, args)
        if args.json:
            print(json.dumps({"plan_s": plan_s, "closed_loop": loop}))
        return
    spread = Spread(position=0.05, heading=0.01, articulation=0.005, sensor_delay=1, steer_lag=0.1,
                    actuator_delay=1, mass_error=0.2, geometry_error=0.1, offset=0.1)
    c0 = time.process_time()
    one = follow(plan, sensors=Sensors(position=0.05, heading=0.01, articulation=0.005, delay=1, seed=0),
                 steering=Actuator(tau=0.1, delay=1), traction=Actuator(delay=1))
    cpu = time.process_time() - c0
    c0 = time.process_time()
    run_one(plan, Spread(**CASES["no_geometry_error"]), 0)  # follow() runs 1.25 times the plan's duration
    best_cpu = (time.process_time() - c0) / (1.25 * float(plan.time[-1]))
    nmpc_loop = {}
    for solver in ("ipopt", "fatrop"):  # the NMPC in the loop, by either NLP solver
        kw = CASES["no_geometry_error_nmpc"]
        c0 = time.process_time()
        r = follow(plan, dt=kw["period"], follower="nmpc", solver=solver, predict=True, model_error=0.0,
                   sensors=Sensors(position=0.05, heading=0.01, articulation=0.005, delay=2, filtered=True, seed=0),
                   steering=Steering(tau=0.2, delay=2), traction=Actuator(delay=2))
        nmpc_loop[solver] = json.loads(r.attrs["nmpc"]) | {
            "cpu_ms_per_s": 1e3 * (time.process_time() - c0) / float(r.time[-1]),
            "final_position_error": float(r.attrs["final_position_error"]),
            "max_path_deviation": float(r.attrs["max_path_deviation"])}
    c0 = time.process_time()
    nmpc = follow(plan, follower="nmpc", sensors=Sensors(position=0.05, heading=0.01, articulation=0.005, delay=1,
                                                         seed=0), steering=Actuator(tau=0.1, delay=1),
                  traction=Actuator(delay=1))
    nmpc_cpu = time.process_time() - c0
    exact = {f: follow(plan, follower=f) for f in ("lqr", "nmpc")}
    t0 = time.perf_counter()
    mc = montecarlo(plan, args.runs, spread=spread, workers=args.workers)
    mc_s = time.perf_counter() - t0
    a = mc.attrs
    out = {"plan_s": plan_s, "plan_duration_s": float(plan.time[-1]),
           "monte_carlo": {k: a[k] for k in ("runs", "success_rate", "jackknives", "skids", "failures",
                                            "worst_path_deviation")} | {"seconds": mc_s, "workers": args.workers},
           "lqr_cpu_ms_per_s": 1e3 * cpu / float(one.time[-1]), "rate_lqr_loop_cpu_ms_per_s": 1e3 * best_cpu,
           "nmpc_loop_cpu_ms_per_s": nmpc_loop["ipopt"]["cpu_ms_per_s"], "nmpc_loop": nmpc_loop,
           "nmpc_cpu_ms_per_s": 1e3 * nmpc_cpu / float(nmpc.time[-1]),
           "nmpc": json.loads(nmpc.attrs["nmpc"]) | {
               "noisy": {k: float(nmpc.attrs[k]) for k in ("max_path_deviation", "final_position_error")},
               "lqr_noisy": {k: float(one.attrs[k]) for k in ("max_path_deviation", "final_position_error")},
               "exact": {f: {k: float(r.attrs[k]) for k in ("max_path_deviation", "final_position_error")}
                         for f, r in exact.items()}},
           "joints": {}, "identification": identification(args.logs)}
    out["closed_loop"] = closed_loop(plan, args)
    for source in ("encoders", "last", "pose"):  # the joint angles read, or estimated: sensors and actuators only
        t0 = time.perf_counter()
        mj = montecarlo(plan, args.runs, spread=Spread(position=0.05, heading=0.01, articulation=0.005,
                                                       sensor_delay=1, steer_lag=0.1, actuator_delay=1,
                                                       joints=source), workers=args.workers)
        out["joints"][source] = {k: mj.attrs[k] for k in ("runs", "success_rate", "jackknives", "worst_path_deviation")
                                 } | {"seconds": time.perf_counter() - t0}
    if args.json:
        print(json.dumps(out))
        return
    m = out["monte_carlo"]
    print(f"plan: {plan_s:.1f} s for a {out['plan_duration_s']:.1f} s maneuver")
    print(f"monte carlo: {m['runs']} runs in {mc_s:.1f} s on {args.workers} workers: success {m['success_rate']:.1%}, "
          f"{m['jackknives']} jack-knives, {m['skids']} skids, {m['failures']} failed, worst deviation "
          f"{m['worst_path_deviation']:.3g} m")
    print(f"LQR closed loop: {out['lqr_cpu_ms_per_s']:.0f} ms of CPU per simulated second (plant included); the "
          f"rate LQR's at 20 Hz with the filter and the prediction: {out['rate_lqr_loop_cpu_ms_per_s']:.0f} ms, the "
          f"NMPC's {out['nmpc_loop_cpu_ms_per_s']:.0f} ms")
    for solver, r in out["nmpc_loop"].items():
        print(f"NMPC in the loop by {solver}: solves median {1e3 * r['median_s']:.1f} ms, worst {1e3 * r['worst_s']:.1f}"
              f" ms, {r['fallbacks']} fallbacks, {r['cpu_ms_per_s']:.0f} ms of CPU per simulated second; strays "
              f"{r['max_path_deviation']:.3g} m, ends {r['final_position_error']:.3g} m")
    for source, j in out["joints"].items():
        print(f"joints from {source}, sensors and actuators only: {j['runs']} runs, success {j['success_rate']:.1%}, "
              f"{j['jackknives']} jack-knives, worst deviation {j['worst_path_deviation']:.3g} m")
    i = out["identification"]
    print(f"identification: {i['logs']} logs, the determined combinations within {i['max_rel_error']:.1%} of the "
          f"truth, {i['coverage']:.0%} of their 95 % intervals cover it; a fit takes {i['median_fit_s']:.1f} s")
    nm = out["nmpc"]
    print(f"NMPC closed loop: {out['nmpc_cpu_ms_per_s']:.0f} ms of CPU per simulated second (plant included), solves "
          f"median {1e3 * nm['median_s']:.1f} ms, worst {1e3 * nm['worst_s']:.1f} ms, {nm['fallbacks']} fallbacks")
    for label, d in (("exact, LQR", nm["exact"]["lqr"]), ("exact, NMPC", nm["exact"]["nmpc"]),
                     ("noisy, LQR", nm["lqr_noisy"]), ("noisy, NMPC", nm["noisy"])):
        print(f"  {label}: strays {d['max_path_deviation']:.3g} m, ends {d['final_position_error']:.3g} m")


if __name__ == "__main__":
    main()
