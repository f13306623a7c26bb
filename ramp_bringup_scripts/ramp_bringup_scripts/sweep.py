"""sweep: where RAMP is safe, over a grid or a seeded design of a scenario's parameters.

    ros2 run ramp_bringup_scripts sweep --config FILE --out DIR [--jobs N] [--ray ADDRESS]
        [--retry-errors]

The YAML config (DESIGN.md, "Sweeps"):

    base: hubrobo_pmd            # a scenario's name or YAML path
    mode: offline                # offline (default): plan, then simulate, no DDS;
                                 # closed_loop: run_scenario per cell, each on its own domain
    methods: [ramp, ramp_qp]     # optional: the base scenario's otherwise
    cycles: 1                    # offline: the crawl cycles planned per cell
    axes:                        # a scenario key, dotted, or an alias (AXIS_ALIASES)
      alpha: [0.0, 0.5, 1.0]
      swing_period: [1.0, 1.5, 2.0]
    design: grid                 # or {kind: random | lhs, samples: N, seed: S}, the axes
                                 # then [low, high] ranges
    plot: [alpha, swing_period]  # the heatmaps' two axes (default: the first two)

Each cell (a method and a point of the design) is the base scenario with those values; its row
in ``DIR/results.csv`` holds its parameters, outcome, distance, maximum pull against the
holding force, minimum manipulability, attitude, planning times and the terrain's seed, or
the error it ended with (the sweep goes on). ``DIR/sweep.json`` has the config, the versions
and the machine; ``DIR/<method>_margin.png`` and ``DIR/<method>_outcome.png`` the heatmaps.
The baseline (``bl``) has no alpha: on an alpha axis it is one cell per point of the other
axes, at alpha 0, and its maps have one alpha column. A second call with the same DIR runs
only the cells it lacks (``--retry-errors``: also those whose row is an error, whose old
rows it drops). Cells run in local worker processes (``--jobs``, one per core by default),
or as Ray tasks on a running cluster with ``--ray ADDRESS`` (``auto``: the one ``ray
start`` made on this machine).
"""
from __future__ import annotations

import argparse
import copy
import csv
import hashlib
import io
import itertools
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

# friendly names of the scenario keys a sweep varies most
AXIS_ALIASES = {
    "swing_period": "planner.swing_period", "stride": "planner.stride",
    "step_height": "planner.step_height", "holding_force": "sim.holding_force",
    "contact_stiffness": "sim.contact_stiffness", "contact_damping": "sim.contact_damping",
    "terrain_rms": "terrain.rms_m", "terrain_seed": "terrain.seed"}
MODES = ("offline", "closed_loop")
RESULTS, SWEEP_JSON = "results.csv", "sweep.json"
# a row's columns after the cell's parameters
COLUMNS = ["outcome", "distance_m", "max_pull_N", "holding_force_N", "pull_ratio",
           "margin_N", "min_manipulability", "max_base_attitude_deg", "plan_time_s",
           "lrst_solve_ms_max", "sim_time_s", "wall_time_s", "seed", "error"]
TIMING = ("plan_time_s", "lrst_solve_ms_max", "wall_time_s")  # what differs run to run
SAFE = ("success",)  # the outcomes that count as safe on the outcome map


class SweepError(ValueError):
    """A config the sweep cannot run, with the reason."""


@dataclass(frozen=True)
class Cell:
    """One run of a sweep: a method and the axes' values."""

    method: str
    values: tuple[tuple[str, float], ...]  # (axis, value), in the config's axis order

    @property
    def key(self) -> str:
        """A stable identity across calls (resuming): the method and the values."""
        text = json.dumps([self.method, [[a, repr(float(v))] for a, v in self.values]])
        return hashlib.sha1(text.encode()).hexdigest()[:12]


@dataclass
class SweepConfig:
    base: str
    mode: str
    methods: list[str]
    axes: dict[str, list[float]]  # axis (dotted) -> values (grid) or [low, high]
    design: dict
    plot: list[str]
    cycles: int = 1
    raw: dict = field(default_factory=dict)

    def cells(self) -> list[Cell]:
        names = list(self.axes)
        if self.design["kind"] == "grid":
            points = itertools.product(*(self.axes[a] for a in names))
        else:
            points = design_points(self.design["kind"], [self.axes[a] for a in names],
                                   self.design["samples"], self.design["seed"])
        points = [tuple(float(v) for v in p) for p in points]
        cells = [Cell(m, tuple((a, 0.0 if _no_alpha(m, a) else v) for a, v in zip(names, p)))
                 for m in self.methods for p in points]
        return list(dict.fromkeys(cells))  # the baseline's alpha values are one cell


def _no_alpha(method: str, axis: str) -> bool:
    """Whether ``axis`` is alpha for the baseline, which has no momentum distribution: it
    runs at alpha 0 (cell_scenario), which its cell, its row and its maps say."""
    return method == "bl" and axis == "alpha"


def design_points(kind: str, ranges, samples: int, seed: int) -> list[tuple[float, ...]]:
    """``samples`` points in the box of ``ranges``: uniform at random, or a Latin hypercube
    (each axis cut into ``samples`` strata, one point in each, the strata paired at random)."""
    rng = np.random.default_rng(seed)
    low = np.array([r[0] for r in ranges], dtype=float)
    high = np.array([r[1] for r in ranges], dtype=float)
    if kind == "random":
        unit = rng.random((samples, len(ranges)))
    else:
        unit = np.column_stack([(rng.permutation(samples) + rng.random(samples)) / samples
                                for _ in ranges])
    return [tuple(row) for row in low + unit * (high - low)]


def load_config(path: str | os.PathLike) -> SweepConfig:
    """The sweep's YAML, checked; SweepError says what is wrong."""
    from ramp_planner.methods import check_method
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise SweepError(f"{path}: cannot read: {exc}") from None
    if not isinstance(raw, dict):
        raise SweepError(f"{path}: a sweep config is a mapping")
    unknown = set(raw) - {"base", "mode", "methods", "axes", "design", "plot", "cycles"}
    if unknown:
        raise SweepError(f"{path}: unknown keys {sorted(unknown)}")
    if "base" not in raw or "axes" not in raw:
        raise SweepError(f"{path}: a sweep needs base (a scenario) and axes")
    base = str(raw["base"])
    if Path(base).suffix in (".yaml", ".yml"):
        base = str((path.parent / base).resolve())
    mode = raw.get("mode", "offline")
    if mode not in MODES:
        raise SweepError(f"{path}: mode must be one of {', '.join(MODES)}, not {mode!r}")
    design = raw.get("design", "grid")
    design = {"kind": design} if isinstance(design, str) else dict(design or {})
    if design.get("kind") not in ("grid", "random", "lhs"):
        raise SweepError(f"{path}: design must be grid, or kind random or lhs, not "
                         f"{design.get('kind')!r}")
    if design["kind"] != "grid":
        samples, seed = design.get("samples"), design.get("seed", 0)
        if not isinstance(samples, int) or samples < 1 or not isinstance(seed, int):
            raise SweepError(f"{path}: a {design['kind']} design needs samples (a positive "
                             "integer) and an integer seed")
        design = {"kind": design["kind"], "samples": samples, "seed": seed}
    axes_raw = raw["axes"]
    if not isinstance(axes_raw, dict) or not axes_raw:
        raise SweepError(f"{path}: axes must map each axis to its values")
    axes = {}
    for name, values in axes_raw.items():
        key = AXIS_ALIASES.get(str(name), str(name))
        if (not isinstance(values, list) or not values
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in values)):
            raise SweepError(f"{path}: axis {name}: a list of finite numbers, not {values!r}")
        if design["kind"] != "grid" and (len(values) != 2 or values[0] > values[1]):
            raise SweepError(f"{path}: axis {name}: a {design['kind']} design takes "
                             f"[low, high], not {values!r}")
        axes[key] = [float(v) for v in values]
    scenario_data, scenario_path = _base(base, path)
    methods = raw.get("methods") or [scenario_data.get("method")]
    for method in methods:
        try:
            check_method(method)
        except ValueError as exc:
            raise SweepError(f"{path}: methods: {exc}") from None
    plot = [AXIS_ALIASES.get(str(a), str(a)) for a in (raw.get("plot") or list(axes)[:2])]
    if not all(a in axes for a in plot) or len(plot) not in (1, 2):
        raise SweepError(f"{path}: plot names one or two of the axes, not {raw.get('plot')}")
    cycles = raw.get("cycles", 1)
    if not isinstance(cycles, int) or cycles < 1:
        raise SweepError(f"{path}: cycles must be a positive integer, not {cycles!r}")
    config = SweepConfig(base, mode, list(methods), axes, design, plot, cycles, raw)
    for cell in _probes(config):  # every axis a scenario key, each value a valid one
        cell_scenario(config, cell, scenario_data, scenario_path)
    return config


def _probes(config: SweepConfig) -> list[Cell]:
    """Cells that try every method and every value of every axis (a range's ends) once,
    the other axes at their first value: what load_config checks before anything runs."""
    first = {a: v[0] for a, v in config.axes.items()}
    probes = [Cell(m, tuple(first.items())) for m in config.methods]
    for axis, values in config.axes.items():
        for value in values:
            probes.append(Cell(config.methods[0], tuple({**first, axis: value}.items())))
    return probes


def _base(base: str, where: Path) -> tuple[dict, Path]:
    from .scenarios import scenario_data
    try:
        return scenario_data(base)
    except ValueError as exc:
        raise SweepError(f"{where}: base: {exc}") from None


def _set(data: dict, dotted: str, value: float) -> None:
    """data[a][b]... = value for "a.b..."; a missing section or an unknown key is an
    error (a typo would otherwise sweep nothing)."""
    *parents, leaf = dotted.split(".")
    node = data
    for part in parents:
        if not isinstance(node.get(part), dict):
            raise SweepError(f"axis {dotted}: the base scenario has no mapping {part!r}")
        node = node[part]
    if leaf not in node and not (parents and parents[0] in ("planner", "sim")):
        raise SweepError(f"axis {dotted}: the base scenario has no key {leaf!r}")
    # (a planner or sim key the base omits is the node's default: cell_scenario checks it
    # against the nodes' parameters)
    if isinstance(node.get(leaf), int) and not isinstance(node.get(leaf), bool):
        value = int(round(value))  # a seed stays an integer (a random design's rounded)
    node[leaf] = value


def cell_scenario(config: SweepConfig, cell: Cell, data: dict | None = None,
                  path: Path | None = None):
    """The cell's scenario (scenarios.Scenario): the base with the cell's method (alpha 0
    for ``bl``) and values, named ``<base>_<key>``. SweepError if it is not a valid one."""
    from .run_scenario import check_sections
    from .scenarios import scenario_from_data
    if data is None:
        data, path = _base(config.base, Path(config.base))
    data = copy.deepcopy(data)
    data["method"] = cell.method
    for axis, value in cell.values:
        _set(data, axis, value)
    if cell.method == "bl":
        data["alpha"] = 0.0
    data["scenario"] = f"{data.get('scenario', 'sweep')}_{cell.key}"
    try:
        scenario = scenario_from_data(data, path)
        check_sections(scenario)  # a planner or sim key the nodes do not know: a typo
        return scenario, data
    except ValueError as exc:
        raise SweepError(f"cell {dict(cell.values)} ({cell.method}): {exc}") from None


# --- one cell -------------------------------------------------------------------------

def run_cell(config: SweepConfig, cell: Cell, out: Path) -> dict:
    """The cell's row; an exception of the cell becomes its ``error`` (a verdict, not a
    crash of the sweep)."""
    row = {"cell": cell.key, "method": cell.method, **dict(cell.values)}
    tic = time.perf_counter()
    try:
        scenario, data = cell_scenario(config, cell)
        if config.mode == "offline":
            row.update(offline_figures(scenario, config.cycles))
        else:
            row.update(_closed_loop(scenario, data, out / "cells" / cell.key))
        row["seed"] = (scenario_seed(scenario) if row.get("seed") is None else row["seed"])
    except Exception as exc:  # noqa: BLE001 - any failure of a cell is its row's verdict
        row.update(outcome="error", error=f"{type(exc).__name__}: {exc}".splitlines()[0])
    row["wall_time_s"] = time.perf_counter() - tic
    return {k: row.get(k) for k in ["cell", "method", *config.axes, *COLUMNS]}


def scenario_seed(scenario) -> int | None:
    if not scenario.terrain or not scenario.terrain.startswith("{"):
        return None
    return (yaml.safe_load(scenario.terrain) or {}).get("seed")


def offline_figures(scenario, cycles: int) -> dict:
    """A scenario planned for ``cycles`` crawl cycles (or its step) and tracked in the
    simulator core: a sweep row's figures (outcome, distance, pull ...)."""
    import warnings

    from .offline import execute, plan_scenario, scenario_terrain, sim_params
    robot = scenario_robot(scenario)
    params = sim_params(robot, scenario)
    tic = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the verdict and the outcome say it
        plan = plan_scenario(robot, scenario, cycles)
    plan_time = time.perf_counter() - tic
    result = execute(robot, plan, params, terrain=scenario_terrain(scenario))
    solves = [s.lrst_solve_s for s in plan.diagnostics.swings if s.lrst_solve_s is not None]
    outcome = ("detached" if result["detachments"] else "floating" if result["floating"]
               else "error" if result["errors"] else
               "success" if plan.ok else str(plan.diagnostics.verdict))
    manip = plan.diagnostics.min_manipulability
    # the pull a gripper detached at (the physics step's) is the run's largest, whatever
    # the 10 ms samples of execute() caught
    pull = max([result["max_pull_N"]] + [d["pull_N"] for d in result["detachments"]])
    return _figures(outcome, result["distance_advanced_m"], pull,
                    result["holding_force_N"], min(manip.values()) if manip else None,
                    result["max_base_attitude_deg"], plan_time,
                    max(solves) * 1e3 if solves else None, result["sim_time_s"])


_ROBOTS: dict = {}  # a worker's robots by description source: loaded once per process


def scenario_robot(scenario):
    """The scenario's robot, loaded once per process (a worker runs many cells of it)."""
    from ramp_planner.robots import load_robot
    key = scenario.robot
    if key not in _ROBOTS:
        _ROBOTS[key] = load_robot(scenario.robot_description())
    return _ROBOTS[key]


def _closed_loop(scenario, data: dict, folder: Path) -> dict:
    """run_scenario over DDS on a free domain, the cell's scenario written beside its run."""
    from .processes import ProcessGroup, last_line
    from .run_scenario import executable
    folder.parent.mkdir(parents=True, exist_ok=True)
    path = folder.parent / f"{folder.name}.yaml"
    base_dir = Path(scenario.path).parent if scenario.path else Path.cwd()
    # relative paths (a description, a terrain file) as the base scenario meant them
    if isinstance(data.get("robot"), str) and data["robot"].endswith((".yaml", ".yml")):
        data["robot"] = str((base_dir / data["robot"]).resolve())
    if isinstance(data.get("terrain"), str) and data["terrain"]:
        data["terrain"] = str((base_dir / data["terrain"]).resolve())
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    if folder.exists():  # a cell killed mid-run: run again from scratch
        import shutil
        shutil.rmtree(folder)
    # in a process group that dies with this worker (processes.py): a worker killed
    # mid-cell (Ray's, or the pool's) leaves no run_scenario, and so no nodes, behind
    group = ProcessGroup(folder.parent / f"{folder.name}.logs")
    child = group.start("run_scenario", [*executable("ramp_bringup_scripts", "run_scenario"),
                                         "--scenario", str(path), "--out", str(folder),
                                         "--domain", "auto"])
    deadline = time.monotonic() + scenario.timeout_s * 4 + 300
    try:
        while child.alive() and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        code = group.stop(grace=30.0)["run_scenario"]
    summary_path = folder / "summary.json"
    if not summary_path.is_file():
        raise RuntimeError(f"run_scenario ended {code} without a summary: "
                           + (last_line(child.log_path) or "(no output)"))
    s = json.loads(summary_path.read_text())
    solves = s.get("lrst_solve_ms") or {}
    return _figures(s["outcome"], s["distance_advanced_m"], s["max_pull_N"],
                    s["holding_force_N"], s.get("min_manipulability"),
                    s["max_base_attitude_deg"], None, solves.get("max"), s["sim_time_s"])


def _figures(outcome, distance, pull, holding, manip, attitude, plan_time, lrst_max,
             sim_time) -> dict:
    return {"outcome": outcome, "distance_m": distance, "max_pull_N": pull,
            "holding_force_N": holding, "pull_ratio": pull / holding if holding else None,
            "margin_N": holding - pull, "min_manipulability": manip,
            "max_base_attitude_deg": attitude, "plan_time_s": plan_time,
            "lrst_solve_ms_max": lrst_max, "sim_time_s": sim_time}


# --- the sweep --------------------------------------------------------------------------

def read_results(out: Path) -> dict[str, dict]:
    """The rows already in DIR/results.csv, by cell key: complete lines with every field
    (what follows the last newline, a row a killed sweep tore, is not one)."""
    path = out / RESULTS
    if not path.is_file():
        return {}
    text = path.read_text()
    reader = csv.DictReader(io.StringIO(text[:text.rfind("\n") + 1]))
    return {row["cell"]: row for row in reader
            if row.get("outcome") and None not in row.values() and None not in row}


class Progress:
    """One line on stderr: cells done of all, the mean time a cell, the ETA."""

    def __init__(self, total: int, done: int, jobs: int, stream=sys.stderr):
        self.total, self.done, self.jobs, self.stream = total, done, jobs, stream
        self.start, self.new = time.monotonic(), 0

    def step(self, row: dict) -> None:
        self.done += 1
        self.new += 1
        elapsed = time.monotonic() - self.start
        rate = self.new / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        bar = "#" * int(30 * self.done / max(self.total, 1))
        self.stream.write(f"\rsweep [{bar:<30}] {self.done}/{self.total} cells, "
                          f"{elapsed:.0f} s, ETA {left:.0f} s ({row['outcome']})   ")
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def _died(config: SweepConfig, cell: Cell, why: str) -> dict:
    """The row of a cell whose worker died under it (twice)."""
    row = {"cell": cell.key, "method": cell.method, **dict(cell.values), "outcome": "error",
           "error": why}
    return {k: row.get(k) for k in ["cell", "method", *config.axes, *COLUMNS]}


def _worker_setup() -> None:
    """A pool worker ends with the sweep that started it, even a SIGKILLed one."""
    from .processes import die_with_parent
    die_with_parent()


def local_runner(jobs: int) -> Callable:
    """Cells in ``jobs`` worker processes (in this process for one job). A worker that
    dies (a crash, the OOM killer) breaks the pool and every cell it held: those run again
    one at a time, each in a pool of its own, and the one that breaks that too is an error
    row."""
    def run(config: SweepConfig, cells: list[Cell], out: Path) -> Iterator[dict]:
        if jobs == 1:
            for cell in cells:
                yield run_cell(config, cell, out)
            return
        broken = yield from _pool(config, cells, out, jobs)
        for cell in broken:
            if (yield from _pool(config, [cell], out, 1)):
                yield _died(config, cell, "its worker died (a crash or the OOM killer)")
    return run


def _pool(config: SweepConfig, cells: list[Cell], out: Path, jobs: int):
    """Yield the rows of ``cells`` from a pool of ``jobs`` workers; returns the cells a
    broken pool lost."""
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_worker_setup)
    futures = {pool.submit(run_cell, config, cell, out): cell for cell in cells}
    lost = []
    try:
        for future in as_completed(futures):
            try:
                row = future.result()
            except BrokenProcessPool:
                lost.append(futures[future])
                continue
            yield row
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
    return lost


def ray_runner(address: str) -> Callable:
    """Cells as Ray tasks on the cluster at ``address`` ("auto": this machine's); a task
    whose worker dies runs once more (Ray's retry), then is an error row."""
    def run(config: SweepConfig, cells: list[Cell], out: Path) -> Iterator[dict]:
        import ray
        from ray.exceptions import RayError
        if not ray.is_initialized():
            ray.init(address=address, log_to_driver=False)
        task = ray.remote(num_cpus=1, max_retries=1)(run_cell)
        pending = {task.remote(config, cell, out): cell for cell in cells}
        try:
            while pending:
                (done,), _ = ray.wait(list(pending), num_returns=1)
                cell = pending.pop(done)
                try:
                    yield ray.get(done)
                except RayError as exc:
                    yield _died(config, cell, f"{type(exc).__name__}: {exc}".splitlines()[0])
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    return run


def sweep(config: SweepConfig, out: str | os.PathLike, runner: Callable,
          progress: bool = True, retry_errors: bool = False) -> list[dict]:
    """Run the cells DIR/results.csv lacks (``retry_errors``: and those whose row is an
    error, whose rows are dropped first), appending each row as it comes; then sweep.json
    and the heatmaps. Returns every row, in the design's order."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _same_sweep(config, out)
    cells = config.cells()
    _write_json(config, out, len(cells))  # first: what a resumed call checks itself against
    have = read_results(out)
    fields = ["cell", "method", *config.axes, *COLUMNS]
    path = out / RESULTS
    if retry_errors and any(r["outcome"] == "error" for r in have.values()):
        have = {k: r for k, r in have.items() if r["outcome"] != "error"}
        with path.open("w", newline="") as f:  # the rows kept, as they were
            writer = csv.DictWriter(f, fields)
            writer.writeheader()
            writer.writerows(have.values())
    todo = [c for c in cells if c.key not in have]
    if not path.is_file() or not have:  # (a file of only a header, or a torn first row)
        with path.open("w", newline="") as f:
            csv.DictWriter(f, fields).writeheader()
    else:
        text = path.read_text()
        if not text.endswith("\n"):  # a sweep killed mid-row: its torn row goes
            path.write_text(text[:text.rfind("\n") + 1])
    bar = Progress(len(cells), len(cells) - len(todo), 1) if progress else None
    with path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fields)
        for row in runner(config, todo, out):
            written = {k: _csv(row.get(k)) for k in fields}
            writer.writerow(written)
            f.flush()
            have[row["cell"]] = written
            if bar is not None:
                bar.step(row)
    _write_json(config, out, len(cells))
    rows = [have[c.key] for c in cells if c.key in have]
    heatmaps(config, rows, out)
    return rows


def _csv(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return value


def fingerprint(config: SweepConfig) -> str:
    """What makes two calls one sweep (resumable): everything but the axes' values and the
    methods (a cell is its method and values), and the rows' columns."""
    keyed = {"base": config.base, "mode": config.mode, "cycles": config.cycles,
             "axes": list(config.axes), "columns": COLUMNS}
    return hashlib.sha1(json.dumps(keyed, sort_keys=True).encode()).hexdigest()[:16]


def _same_sweep(config: SweepConfig, out: Path) -> None:
    """SweepError if DIR holds the rows of another sweep (another base, mode, cycles or
    axes): resuming would mix them, or misalign the columns."""
    path, results = out / SWEEP_JSON, out / RESULTS
    if not results.is_file():
        return
    header = results.read_text().split("\n", 1)[0]
    try:
        theirs = json.loads(path.read_text()).get("fingerprint")
    except (OSError, ValueError):
        theirs = None
    fields = ",".join(["cell", "method", *config.axes, *COLUMNS])
    if theirs != fingerprint(config) or (header and header != fields):
        raise SweepError(f"{out} holds another sweep's results (another base, mode, cycles "
                         "or axes): give this one a new --out")


def _write_json(config: SweepConfig, out: Path, cells: int) -> None:
    from importlib.metadata import PackageNotFoundError, version
    versions = {}
    for pkg in ("casadi", "pin", "numpy", "ray", "ramp_bringup_scripts", "ramp_planner"):
        try:
            versions[pkg] = version(pkg)
        except PackageNotFoundError:
            versions[pkg] = None
    info = {"config": config.raw, "resolved": {"base": config.base, "mode": config.mode,
                                               "methods": config.methods, "axes": config.axes,
                                               "design": config.design, "plot": config.plot,
                                               "cycles": config.cycles},
            "cells": cells, "fingerprint": fingerprint(config), "versions": versions,
            "machine": {"node": platform.node(), "cpus": os.cpu_count(),
                        "python": platform.python_version(), "platform": platform.platform()}}
    (out / SWEEP_JSON).write_text(json.dumps(info, indent=2) + "\n")


def heatmaps(config: SweepConfig, rows: Iterable[dict], out: Path) -> list[Path]:
    """Per method: the safety margin (holding force less the largest pull, N; where it ran)
    and the outcome (safe: success) over the plot's axes, each cell's mean over the other
    axes. A random design's points are binned on a 10 x 10 grid."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = list(rows)
    written = []
    ax_names = config.plot if len(config.plot) == 2 else config.plot * 2
    for method in config.methods:
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        edges = [_levels(config, a, method) for a in ax_names]
        shape = (len(edges[1]), len(edges[0]))
        sums = {k: np.zeros(shape) for k in ("margin", "safe")}
        counts = {k: np.zeros(shape) for k in sums}
        failed: dict[tuple[int, int], set[str]] = {}  # the outcomes short of success
        for r in mine:
            i = _index(edges[0], float(r[ax_names[0]]))
            j = _index(edges[1], float(r[ax_names[1]]))
            if r["outcome"] not in SAFE:
                failed.setdefault((j, i), set()).add(r["outcome"])
            counts["safe"][j, i] += 1
            sums["safe"][j, i] += r["outcome"] in SAFE
            if r.get("margin_N") not in (None, ""):
                counts["margin"][j, i] += 1
                sums["margin"][j, i] += float(r["margin_N"])
        grids = {k: np.where(counts[k] > 0, sums[k] / np.maximum(counts[k], 1), np.nan)
                 for k in sums}
        for kind, cmap, label in (("margin", "RdYlGn", "holding force - max pull [N]"),
                                  ("safe", "RdYlGn", "fraction of runs that succeed")):
            fig, ax = plt.subplots(figsize=(5.5, 4.2))
            values = grids[kind]
            if kind == "margin":
                lim = np.nanmax(np.abs(values)) if np.isfinite(values).any() else 1.0
                im = ax.imshow(values, origin="lower", cmap=cmap, vmin=-lim, vmax=lim,
                               aspect="auto")
            else:
                im = ax.imshow(values, origin="lower", cmap=cmap, vmin=0, vmax=1,
                               aspect="auto")
            ax.set_xticks(range(len(edges[0])), [f"{v:g}" for v in edges[0]], rotation=45)
            ax.set_yticks(range(len(edges[1])), [f"{v:g}" for v in edges[1]])
            ax.set_xlabel(ax_names[0])
            ax.set_ylabel(ax_names[1])
            for (j, i), v in np.ndenumerate(values):
                # the margin of a run that did not get there is no safety: its outcome
                # is written under it
                text = f"{v:.2f}" if np.isfinite(v) else ""
                if (j, i) in failed:
                    text += "\n" + "\n".join(sorted(failed[(j, i)]))
                ax.text(i, j, text, ha="center", va="center", fontsize=7)
            fig.colorbar(im, ax=ax, label=label)
            ax.set_title(f"{method}: {'safety margin' if kind == 'margin' else 'outcome'}")
            fig.tight_layout()
            path = out / f"{method}_{'margin' if kind == 'margin' else 'outcome'}.png"
            fig.savefig(path, dpi=100)
            plt.close(fig)
            written.append(path)
    return written


BINS = 10  # a random design's bins per axis on the maps


def _levels(config: SweepConfig, axis: str, method: str) -> list[float]:
    """The map's squares along an axis for ``method``: a grid's values, or a range's BINS
    equal bins (labelled by their centres); the baseline's alpha, 0 alone."""
    if _no_alpha(method, axis):
        return [0.0]
    if config.design["kind"] == "grid":
        return sorted(set(config.axes[axis]))
    low, high = config.axes[axis]
    return list(low + (np.arange(BINS) + 0.5) * (high - low) / BINS)


def _index(levels: list[float], value: float) -> int:
    """The square of ``levels`` nearest ``value`` (for equal bins: the bin it falls in)."""
    return int(np.argmin([abs(level - value) for level in levels]))


def main(args=None) -> int:
    argv = sys.argv if args is None else ["ramp-sweep", *args]
    parser = argparse.ArgumentParser(prog="ramp-sweep", description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True, help="the sweep's YAML")
    parser.add_argument("--out", required=True, help="its folder (resumed if it has results)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="local worker processes (default: one per core)")
    parser.add_argument("--ray", default=None, metavar="ADDRESS",
                        help="run the cells as tasks on this Ray cluster ('auto': this host's)")
    parser.add_argument("--retry-errors", action="store_true",
                        help="run again the cells of DIR whose rows are errors")
    opts, _ = parser.parse_known_args(argv[1:])  # ros2 run may append ROS arguments
    if opts.jobs < 1:
        print("ramp-sweep: --jobs must be at least 1", file=sys.stderr)
        return 2
    try:
        config = load_config(opts.config)
        runner = ray_runner(opts.ray) if opts.ray else local_runner(opts.jobs)
        rows = sweep(config, opts.out, runner, retry_errors=opts.retry_errors)
    except SweepError as exc:
        print(f"ramp-sweep: {exc}", file=sys.stderr)
        return 2
    except ConnectionError as exc:  # no Ray cluster at the address
        print(f"ramp-sweep: --ray {opts.ray}: {exc}", file=sys.stderr)
        return 2
    failed = [r for r in rows if r["outcome"] == "error"]
    print(f"ramp-sweep: {len(rows)} cells in {Path(opts.out) / RESULTS}"
          + (f", {len(failed)} ended in an error" if failed else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
