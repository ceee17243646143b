"""Optimal-control planning (spec §14): how long IPOPT takes, and how it scales.

(a) the general 2-trailer (Ljungqvist et al. 2019) backing into a bay between walls, and the truck with dolly and
    semitrailer doing the same: cold (a first solve in this process) and warm-started from the cold solution;
(b) the scaling: IPOPT's seconds and iterations against the number of collocation intervals (20, 40, 80) and n
    (2, 3, 5: a car-like tractor with n equal trailers backing into the bay sized for it), one mesh each.

    python benchmarks/bench_optimal.py [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ntrailer import Vehicle, presets
from ntrailer.plan import optimal as opt


def footprints(name):
    return presets.preset(name).footprints  # the preset's own rectangles


def one_mesh(vehicle, sc, N, fp, warm=None):
    tr = opt._Transcription(vehicle, sc, N, fp)
    t0 = time.perf_counter()
    sol = tr.solve(opt._guess(vehicle, sc, N, warm), 3000, 120.0)
    return {"intervals": N, "seconds": time.perf_counter() - t0, "iterations": sol["iterations"],
            "status": sol["status"]}, sol


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out: dict = {"a": {}, "b": []}
    for name in ("general-2trailer", "truck-dolly-semitrailer"):
        v, fp = presets.preset(name), footprints(name)
        sc = opt.scene("reverse-into-bay", v, footprints=fp)
        cold, sol = one_mesh(v, sc, 40, fp)
        warm, _ = one_mesh(v, sc, 40, fp, warm=sol)
        out["a"][name] = {"cold": cold, "warm": warm}
    for n in (2, 3, 5):
        v = Vehicle(mass=[2.0] + [1.0] * n, inertia=[0.8] + [0.4] * n, com=[0.5] + [0.2] * n, drawbar=[1.5] * n,
                    hitch_offset=[0.3] * n, wheelbase=1.2, steer_max=0.6, steer_rate_max=1.0)
        sc = opt.scene("reverse-into-bay", v)
        for N in (20, 40, 80):
            row, _ = one_mesh(v, sc, N, opt.default_footprints(v))
            out["b"].append({"n": n, **row})
    if args.json:
        print(json.dumps(out, indent=1))
        return
    for name, r in out["a"].items():
        print(f"(a) {name} reverse-into-bay, 40 intervals: cold {r['cold']['seconds']:.1f} s "
              f"({r['cold']['iterations']} iterations, {r['cold']['status']}), warm {r['warm']['seconds']:.1f} s "
              f"({r['warm']['iterations']} iterations)")
    for r in out["b"]:
        print(f"(b) n = {r['n']}, {r['intervals']:3d} intervals: {r['seconds']:6.2f} s, {r['iterations']:4d} iterations "
              f"({r['status']})")


if __name__ == "__main__":
    main()
