"""The sweep suite: how many offline cells of one HubRobo crawl cycle on the rough asteroid
a sweep runs an hour on this machine, with two local workers (``sweep_cells_per_hour``).

Six cells (alpha 0, 0.5, 1 by two leg-phase periods, method ramp) after one that builds the
workers' caches; wall time of the whole sweep, so the pool's start and the cells' own
planning and physics are all in it."""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import yaml

from .. import sweep

CONFIG = {"base": "hubrobo_pmd", "methods": ["ramp"], "cycles": 1,
          "axes": {"alpha": [0.0, 0.5, 1.0], "swing_period": [1.5, 2.0]}}
JOBS = 2


def run() -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sweep.yaml"
        path.write_text(yaml.safe_dump({**CONFIG, "axes": {"alpha": [0.5]}}))
        sweep.sweep(sweep.load_config(path), Path(tmp) / "warm", sweep.local_runner(1),
                    progress=False)  # compiled LRST functions on disk
        path.write_text(yaml.safe_dump(CONFIG))
        config = sweep.load_config(path)
        tic = time.perf_counter()
        rows = sweep.sweep(config, Path(tmp) / "out", sweep.local_runner(JOBS), progress=False)
        wall = time.perf_counter() - tic
    per_hour = len(rows) * 3600.0 / wall
    outcomes = sorted({r["outcome"] for r in rows})
    print(f"sweep: {len(rows)} offline cells (HubRobo, one crawl cycle on the rough asteroid, "
          f"{JOBS} workers) in {wall:.1f} s: {per_hour:.0f} cells an hour; outcomes "
          f"{', '.join(outcomes)}")
    return {"sweep_cells_per_hour": per_hour}
