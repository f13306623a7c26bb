"""paper: every scenario of DESIGN.md through run_scenario, then the comparison report.

    ros2 run ramp_bringup_scripts paper --out runs/paper [--jobs 2] [--scenarios NAME ...]

Each scenario is its own run_scenario process group; a few run at once, each on a
ROS_DOMAIN_ID of its own so that their topics never meet, the longest (HubRobo, a minute of
simulated walking at real time) first, and never two crawling robots' runs at once
(one_at_a_time). Progress goes to the console, each run's own console to OUT/<scenario>.log.
Then ``report`` over every run folder writes OUT/report/ (report.md, Fig. 5 and Fig. 6) and
OUT/paper.json collects the summaries. A run that ends in a
detachment or a singularity is a result, not a failure; the exit status is non-zero only if
a run could not be carried out or the report could not be made.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from functools import lru_cache
from pathlib import Path

from . import domains
from .domains import pick_free
from .processes import ProcessGroup, last_line
from .run_scenario import executable
from .scenarios import load_scenario, scenario_names

PROGRESS_PERIOD = 10.0  # wall s between progress lines


def longest_first(names: list[str]) -> list[str]:
    """Scenarios ordered by their timeout (a bound on their simulated time), longest first."""
    return sorted(names, key=lambda n: -load_scenario(n).timeout_s)


@lru_cache(maxsize=None)  # asked every loop of run_all; the files stay as they are
def one_at_a_time(name: str) -> bool:
    """Whether the scenario's runs go one at a time: a crawling robot's closed loop (every
    leg's streams at real time for a long walk, and a planner that replans each phase) takes
    most of a core; two side by side on a 2-core machine starve the planner's loop, and a
    gripper release sent later than grip_time lifts a leg whose gripper still holds."""
    return load_scenario(name).robot_description().gait.get("kind") == "crawl"


def next_to_start(queue: list[str], running: list[str]) -> int | None:
    """Index in ``queue`` of the first scenario that may start beside ``running``, or None."""
    busy = any(one_at_a_time(n) for n in running)
    for i, name in enumerate(queue):
        if not (busy and one_at_a_time(name)):
            return i
    return None


def run_all(names: list[str], out: Path, jobs: int, log=print) -> dict[str, dict]:
    """Run the scenarios ``jobs`` at a time into ``out/<name>``; their summaries."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, not {jobs}")
    for name in names:
        load_scenario(name)  # an unknown name fails before anything starts
    out.mkdir(parents=True, exist_ok=True)
    if any(out.iterdir()):
        raise FileExistsError(f"output folder {out} is not empty")
    slots = min(jobs, len(names))
    queue, running, codes = longest_first(names), {}, {}
    wall0, last = time.monotonic(), 0.0
    with ProcessGroup(out / "logs") as procs:
        while queue or running:
            while queue and len(running) < slots:
                k = next_to_start(queue, list(running))
                if k is None:
                    break
                # a domain no other run is on (this one's own runs included)
                name = queue.pop(k)
                domain = pick_free(exclude={domains.current(), *running.values()})
                # the run claims it itself (run_scenario's check_free): another process
                # that takes it in the moment between refuses that run, never shares it
                domains.release(domain)
                env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
                procs.start(name, executable("ramp_bringup_scripts", "run_scenario")
                            + ["--scenario", name, "--out", str(out / name)], env=env)
                running[name] = domain
                log(f"[{time.monotonic() - wall0:6.1f} s] {name}: started (domain {domain})",
                    flush=True)
            for name, code in procs.exited().items():
                if name in running:
                    running.pop(name)
                    codes[name] = code
                    summary = out / name / "summary.json"
                    outcome = (json.loads(summary.read_text())["outcome"] if summary.exists()
                               else "no summary")
                    log(f"[{time.monotonic() - wall0:6.1f} s] {name}: {outcome}"
                        + ("" if code == 0 else f" (run_scenario exited with {code})"),
                        flush=True)
            if running and time.monotonic() - last > PROGRESS_PERIOD:
                last = time.monotonic()
                for name in running:
                    line = last_line(out / "logs" / f"{name}.log")
                    if line:
                        log(f"[{last - wall0:6.1f} s]   {line}", flush=True)
            time.sleep(0.2)
    failed = {n: c for n, c in codes.items() if c != 0}
    if failed:
        raise RuntimeError(f"runs that could not be carried out: {failed} (see {out}/logs)")
    return {n: json.loads((out / n / "summary.json").read_text()) for n in names}


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="ramp-paper", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/paper", help="the folder to create")
    parser.add_argument("--jobs", type=int, default=2,
                        help="scenarios at once (each is three processes over DDS)")
    parser.add_argument("--scenarios", nargs="+", default=None,
                        help="a subset of the scenarios (default: all of DESIGN.md)")
    argv = sys.argv[1:] if args is None else args
    opts, _ = parser.parse_known_args(argv)  # ros2 run may append ROS arguments
    from .report import compare
    out = Path(opts.out)
    names = opts.scenarios or scenario_names()
    wall0 = time.monotonic()
    try:
        summaries = run_all(names, out, opts.jobs)
        report, problems = compare([out / n for n in names], out / "report")
    except (ValueError, FileExistsError, FileNotFoundError, RuntimeError, KeyError) as exc:
        print(f"ramp-paper: {exc}", file=sys.stderr)
        return 2
    wall = time.monotonic() - wall0
    (out / "paper.json").write_text(json.dumps(
        {"wall_time_s": wall, "jobs": opts.jobs, "runs": summaries}, indent=2) + "\n")
    print(report.read_text())
    print(f"ramp-paper: {len(names)} scenarios in {wall:.0f} s wall; report in {report}")
    for line in problems:
        print(f"ramp-paper: warning: {line}", file=sys.stderr)
    return 3 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
