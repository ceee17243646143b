"""Start-up cost of the command line: `ntrailer --help` and `ntrailer <cmd> --help`, in fresh processes.

The peer, measured in the same run, is a fresh process that imports the whole package (every
module a command may need: the field, the engines, xarray, the plots) -- what every --help cost
before the imports moved into the commands. Target: each --help under 0.3 s. Best of five runs
each; ``--json`` for JSON.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

HELP = [[], ["simulate"], ["sweep"], ["equilibria"], ["explore"]]
WHOLE = ("import ntrailer, ntrailer.simulation, ntrailer.engines, ntrailer.ensemble, ntrailer.sweep, "
         "ntrailer.plot, ntrailer.analysis.equilibria, ntrailer.cli")


def best(cmd: list[str], repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    cli = [sys.executable, "-m", "ntrailer.cli"]
    peer = best([sys.executable, "-c", WHOLE])
    bare = best([sys.executable, "-c", "pass"])
    rows = [{"command": " ".join(["ntrailer", *c, "--help"]), "seconds": best([*cli, *c, "--help"])} for c in HELP]
    if args.json:
        print(json.dumps({"python_startup_s": bare, "import_whole_package_s": peer, "help": rows}))
        return
    print(f"python start-up alone: {bare:.3f} s; importing the whole package: {peer:.3f} s")
    for r in rows:
        print(f"{r['command']:<32} {r['seconds']:.3f} s   ({peer / r['seconds']:.1f}x faster than the import; "
              f"{'within' if r['seconds'] < 0.3 else 'ABOVE'} the 0.3 s target)")


if __name__ == "__main__":
    main()
