"""`make bench`: the benchmarks of DESIGN.md, each measured side by side in one run.

Every suite module has ``run() -> dict[str, float]`` (DESIGN.md keys) and prints its own
details; this collects them into one table and ``runs/bench/results.json``.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

SUITES = ("planner", "sim", "sweep")  # module names under ramp_bringup_scripts.bench


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="ramp-bench", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/bench/results.json")
    parser.add_argument("--only", nargs="*", default=None, help="suite names to run")
    opts = parser.parse_args(args)
    results: dict[str, float] = {}
    for name in SUITES:
        if opts.only and name not in opts.only:
            continue
        print(f"== {name}", flush=True)
        results.update(importlib.import_module(f"{__name__}.{name}").run())
    if not results:
        print("no benchmark suites yet", file=sys.stderr)
        return 1
    width = max(len(k) for k in results)
    print()
    for key, value in results.items():
        print(f"{key:<{width}}  {value:12.4g}")
    out = Path(opts.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
