"""agreement: the offline pipeline against the closed loop, scenario by scenario.

    python -m ramp_bringup_scripts.agreement --paper runs/paper [--out FILE]

For every run folder of a ``make paper`` (its summary.json), the same scenario planned and
simulated offline (sweep.offline_figures: no DDS, the plan tracked open-loop, as many crawl
cycles as the goal distance takes), and a markdown table: both outcomes, both largest pulls
on a grasping gripper and their ratio, within 15 % or not. What a sweep's offline map
says of the closed loop is this table's question.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

TOLERANCE = 0.15  # the issue's: the largest pull within 15 %


def cycles_for(scenario) -> int:
    """Crawl cycles to cover the scenario's goal distance (1 for a single step)."""
    from ramp_planner.gait import CrawlGait, gait_for, goal_distance

    from .sweep import scenario_robot
    description = scenario.robot_description()
    gait = gait_for(scenario_robot(scenario), scenario.planner)
    if not isinstance(gait, CrawlGait):
        return 1
    goal = goal_distance(description, scenario.planner)
    return max(1, math.ceil((goal or gait.stride) / gait.stride - 1e-9))


def compare(paper: Path) -> list[dict]:
    from .scenarios import load_scenario
    from .sweep import offline_figures
    rows = []
    for summary_path in sorted(paper.glob("*/summary.json")):
        closed = json.loads(summary_path.read_text())
        scenario = load_scenario(closed["scenario"])
        offline = offline_figures(scenario, cycles_for(scenario))
        ratio = (offline["max_pull_N"] / closed["max_pull_N"]
                 if closed["max_pull_N"] > 0 else math.nan)
        rows.append({"scenario": scenario.name, "closed_outcome": closed["outcome"],
                     "offline_outcome": offline["outcome"],
                     "closed_pull_N": closed["max_pull_N"], "offline_pull_N": offline["max_pull_N"],
                     "ratio": ratio, "agree": closed["outcome"] == offline["outcome"]
                     and abs(ratio - 1.0) <= TOLERANCE})
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| scenario | closed loop | offline | max pull closed [N] | offline [N] | "
             "offline / closed | agree |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scenario']} | {r['closed_outcome']} | {r['offline_outcome']} | "
                     f"{r['closed_pull_N']:.3f} | {r['offline_pull_N']:.3f} | "
                     f"{r['ratio']:.2f} | {'yes' if r['agree'] else 'no'} |")
    agree = sum(r["agree"] for r in rows)
    lines.append(f"\n{agree} of {len(rows)} agree (the same outcome, the largest pull within "
                 f"{TOLERANCE:.0%}).")
    return "\n".join(lines) + "\n"


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="ramp-agreement", description=__doc__.splitlines()[0])
    parser.add_argument("--paper", required=True, help="a make paper output folder")
    parser.add_argument("--out", default=None, help="write the table here too")
    opts = parser.parse_args(args)
    rows = compare(Path(opts.paper))
    if not rows:
        print(f"ramp-agreement: no */summary.json under {opts.paper}", file=sys.stderr)
        return 2
    text = table(rows)
    print(text, end="")
    if opts.out:
        Path(opts.out).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
