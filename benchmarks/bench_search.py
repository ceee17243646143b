"""The search before the optimisation (spec §15): hybrid A*'s time, and the pipeline's stages on a blocked scene.

(a) the search alone on the built-in scenes for the car and caravan, the tractor-semitrailer (n = 1) and the general
    two-trailer (``--two``: n = 2): seconds, expansions, path length, direction changes and how the path ends (a
    Reeds-Shepp tail, the approach down the goal's line, a primitive), or the bound that ended it (``time_limit``
    20 s here), and with ``--no-approach`` the same without the approach;
(b) the yard (a building between start and bay), car and caravan: the straight-line start (``search="off"``,
    refused or kept as infeasible) against the searched pipeline (``search="on"``): each stage's seconds and the
    plans' durations and objectives, and the ratio of the two wall times;
(c) the car alone in the open: the search (one analytic expansion) against OMPL's Reeds-Shepp distance, the peer
    in the same process, per call (Linux only: OMPL's wheels).

    python benchmarks/bench_search.py [--two] [--no-approach] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

from ntrailer import State, Vehicle, presets
from ntrailer.errors import NTrailerError
from ntrailer.plan.pipeline import plan_scene
from ntrailer.plan.scenes import SCENES, Scene, scene
from ntrailer.plan.search import search


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--two", action="store_true", help="also the general two-trailer (n = 2)")
    ap.add_argument("--no-approach", action="store_true", help="the search without the approach down the line")
    args = ap.parse_args()
    out: dict = {"a": {}, "b": {}, "c": {}}
    for name in ("car-caravan", "tractor-semitrailer") + (("general-2trailer",) if args.two else ()):
        v = presets.preset(name)
        for s in SCENES:
            t0 = time.perf_counter()
            try:
                p = search(v, scene(s, v), time_limit=20.0, approach=not args.no_approach)
                out["a"][f"{name} {s}"] = {k: p.summary()[k] for k in ("seconds", "expansions", "length", "cusps",
                                                                         "ending")}
            except NTrailerError as e:
                out["a"][f"{name} {s}"] = {"seconds": time.perf_counter() - t0, "failed": e.field}
    car = presets.preset("car-caravan")
    yard = scene("yard", car)
    for mode in ("off", "on"):
        t0 = time.perf_counter()
        ds = plan_scene(car, yard, search_mode=mode, allow_infeasible=True)
        info = json.loads(ds.attrs["optimal"])
        out["b"][mode] = {"seconds": time.perf_counter() - t0, "feasible": int(ds.attrs["feasible"]),
                          "duration": info["duration"], "objective": info["objective"],
                          "stages": {st["stage"]: st["seconds"] for st in json.loads(ds.attrs["stages"])}}
    out["b"]["wall_ratio_on_over_off"] = out["b"]["on"]["seconds"] / out["b"]["off"]["seconds"]
    alone = Vehicle(mass=[1500.0], inertia=[2500.0], wheelbase=2.7, steer_max=0.6, steer_rate_max=1.0)
    goal = (-6.0, 3.0, 1.0)
    reps = 20
    t0 = time.perf_counter()
    for _ in range(reps):
        p = search(alone, Scene(start=State(s=0.0, steer=0.0), goal=goal))
    ours = (time.perf_counter() - t0) / reps
    out["c"] = {"ours_s": ours, "length": p.length}
    try:
        from ompl import base as ob

        space = ob.ReedsSheppStateSpace(p.radius)
        a, b = space.allocState(), space.allocState()
        b.setX(goal[0]), b.setY(goal[1]), b.setYaw(goal[2])
        t0 = time.perf_counter()
        for _ in range(1000):
            d = space.distance(a, b)
        peer = (time.perf_counter() - t0) / 1000
        out["c"] |= {"ompl_distance_s": peer, "ompl_length": d, "ratio_ours_over_ompl": ours / peer}
    except ImportError:
        out["c"]["ompl"] = "not installed"
    if args.json:
        print(json.dumps(out))
        return
    print("(a) the search alone (time_limit 20 s)")
    for k, r in out["a"].items():
        if "failed" in r:
            print(f"    {k:38s} no path within its {r['failed']} ({r['seconds']:.1f} s)")
        else:
            print(f"    {k:38s} {r['seconds']:6.2f} s  {r['expansions']:6d} expansions  {r['length']:6.1f} long  "
                  f"{r['cusps']} direction change(s), ends by {r['ending']}")
    print("(b) the yard, car and caravan")
    for mode in ("off", "on"):
        r = out["b"][mode]
        print(f"    search {mode:3s}: {r['seconds']:6.1f} s  feasible {r['feasible']}  duration {r['duration']:.2f}  "
              f"objective {r['objective']:.2f}  stages {', '.join(f'{k} {v:.1f} s' for k, v in r['stages'].items())}")
    print(f"    wall time, searched over straight: {out['b']['wall_ratio_on_over_off']:.2f}")
    c = out["c"]
    print(f"(c) a car alone in the open: the search {c['ours_s'] * 1e3:.2f} ms"
          + (f", OMPL's Reeds-Shepp distance {c['ompl_distance_s'] * 1e6:.1f} us (ratio {c['ratio_ours_over_ompl']:.0f}); "
             f"lengths {c['length']:.9f} and {c['ompl_length']:.9f}" if "ompl_distance_s" in c else ""))


if __name__ == "__main__":
    main()
