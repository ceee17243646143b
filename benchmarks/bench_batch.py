"""A batch of seeded random starts in a cluttered scene (spec §15's pipeline): how often the plan succeeds where
the search proves a way exists, and how long it takes.

The yard (a building, two parked trailers either side of a dock bay and a fence behind it), sized for the preset.
Each start is B0 at rest, the convoy straight, its pose drawn uniformly (seeded) in the yard's region around the
obstacles and kept where no body's rectangle touches an obstacle and the last axle is at least a convoy length from
its goal. For each start: the search alone (``search``, 20 s at most: a path is the proof that a way exists at the
search's resolution), then the whole pipeline as ``ntrailer plan --method optimal --search auto`` runs it
(``plan_scene``, its search bounded by 20 s and the optimiser by 60 s); a start succeeds where the plan is feasible (every limit, every wall on its fine resampling).
Printed: the starts, those the search proves feasible, the plans' success rate among those (the goal: at least
99 %), and the median and worst wall time of a plan, with each stage's median.

    python benchmarks/bench_batch.py [--preset car-caravan] [--starts 100] [--seed 0] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import time

import numpy as np
import shapely

from ntrailer import State, presets
from ntrailer.bodies import footprint_corners
from ntrailer.errors import NTrailerError
from ntrailer.plan.pipeline import plan_scene
from ntrailer.plan.scenes import scene
from ntrailer.plan.search import body_poses, search


def starts(vehicle, sc, count: int, seed: int):
    """``count`` collision-free straight starts of B0 at rest, drawn around the scene's obstacles."""
    rng = np.random.default_rng(seed)
    pts = np.vstack([np.asarray(o) for o in sc.obstacles])
    reach = float(np.sum(vehicle.drawbar) + np.sum(vehicle.hitch_offset) + np.sum(vehicle.footprints[:, :2]))
    lo, hi = pts.min(axis=0) - 0.5 * reach, pts.max(axis=0) + 0.5 * reach
    walls = shapely.union_all([shapely.Polygon(o) for o in sc.obstacles])
    out = []
    while len(out) < count:
        x, y, theta = rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]), rng.uniform(-math.pi, math.pi)
        z = np.array([x, y, theta, *np.zeros(vehicle.n)])
        ax, ay, h = body_poses(vehicle, z[None])
        rects = shapely.polygons(footprint_corners(vehicle.footprints, ax, ay, h).reshape(-1, 4, 2))
        if np.any(shapely.intersects(rects, walls)) or math.hypot(ax[0, -1] - sc.goal[0],
                                                                  ay[0, -1] - sc.goal[1]) < reach:
            continue
        out.append(State(s=0.0, steer=0.0, alpha=[0.0] * vehicle.n, x=float(x), y=float(y), theta=float(theta))
                   if vehicle.steered else State(u=0.0, omega=0.0, alpha=[0.0] * vehicle.n, x=float(x), y=float(y),
                                                 theta=float(theta)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="car-caravan")
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    v = presets.preset(args.preset)
    base = scene("yard", v)
    runs = []
    for k, st in enumerate(starts(v, base, args.starts, args.seed)):
        sc = dataclasses.replace(base, start=st)
        row = {"start": [st.x, st.y, st.theta]}
        t0 = time.perf_counter()
        try:
            path = search(v, sc, time_limit=20.0)
            row["search"] = {"seconds": time.perf_counter() - t0, "length": path.length, "ending": path.ending}
        except NTrailerError as e:
            row["search"] = {"seconds": time.perf_counter() - t0, "failed": e.field}
        t0 = time.perf_counter()
        try:
            ds = plan_scene(v, sc, allow_infeasible=True, search_options={"time_limit": 20.0}, time_limit=60.0)
            row["plan"] = {"seconds": time.perf_counter() - t0, "feasible": bool(ds.attrs["feasible"]),
                           "duration": float(ds.time[-1]),
                           "stages": {s["stage"]: s["seconds"] for s in json.loads(ds.attrs["stages"])
                                      if "seconds" in s}}
        except NTrailerError as e:
            row["plan"] = {"seconds": time.perf_counter() - t0, "feasible": False, "failed": str(e)[:120]}
        runs.append(row)
        if not args.json:
            p = row["plan"]
            print(f"  start {k:3d} ({st.x:7.2f}, {st.y:7.2f}, {st.theta:5.2f}): search "
                  f"{'no path' if 'failed' in row['search'] else 'a path'}, plan "
                  f"{'feasible' if p['feasible'] else 'failed: ' + p.get('failed', 'infeasible')} in "
                  f"{p['seconds']:.1f} s", flush=True)
    proven = [r for r in runs if "failed" not in r["search"]]
    ok = [r for r in proven if r["plan"]["feasible"]]
    times = [r["plan"]["seconds"] for r in runs]
    stages: dict = {}
    for r in runs:
        for s, t in r["plan"].get("stages", {}).items():
            stages.setdefault(s, []).append(t)
    out = {"preset": args.preset, "starts": len(runs), "search_proves": len(proven), "planned": len(ok),
           "success_rate": len(ok) / len(proven) if proven else None,
           "planned_anyway": sum(1 for r in runs if "failed" in r["search"] and r["plan"]["feasible"]),
           "median_s": statistics.median(times), "worst_s": max(times),
           "stage_median_s": {s: statistics.median(t) for s, t in stages.items()}, "runs": runs}
    if args.json:
        print(json.dumps(out))
        return
    print(f"{args.preset}, yard, {len(runs)} seeded starts (seed {args.seed}): the search proves {len(proven)} "
          f"feasible; the plan succeeds for {len(ok)} of them ({100 * (out['success_rate'] or 0):.1f} %; goal 99 %), "
          f"and for {out['planned_anyway']} the search did not prove")
    print(f"  a plan: median {out['median_s']:.1f} s, worst {out['worst_s']:.1f} s; stages' medians "
          + ", ".join(f"{s} {t:.1f} s" for s, t in out["stage_median_s"].items()))


if __name__ == "__main__":
    main()
