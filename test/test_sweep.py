"""sweep: a small offline sweep through the local pool and through a local Ray instance
gives the same rows; the baseline runs once per point of the other axes, at alpha 0, as its
row says; a half-done sweep resumes with only its missing cells; a failing cell is a row
with its error, and the sweep goes on (and runs again with --retry-errors); bad configs are
refused with the reason."""
import csv

import pytest
import yaml

from ramp_bringup_scripts import sweep

CONFIG = {"base": "dual_arm_pmd", "methods": ["ramp", "bl"],
          "axes": {"alpha": [0.5, 1.0], "swing_period": [2.0, 3.0]}}


def write(tmp_path, config, name="sweep.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(config))
    return path


def rows_of(out):
    with (out / sweep.RESULTS).open(newline="") as f:
        return list(csv.DictReader(f))


def comparable(rows):
    """Every column but the timings, by cell."""
    return {r["cell"]: {k: v for k, v in r.items() if k not in sweep.TIMING} for r in rows}


def counting(runner, seen):
    def run(config, cells, out):
        seen.extend(c.key for c in cells)
        yield from runner(config, cells, out)
    return run


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    config = sweep.load_config(write(tmp, CONFIG))
    rows = sweep.sweep(config, tmp / "local", sweep.local_runner(2), progress=False)
    return config, tmp, rows


def test_a_sweep_writes_its_rows_json_and_maps(local_run):
    config, tmp, rows = local_run
    assert len(rows) == len(config.cells()) == 6  # ramp 2 x 2, bl at alpha 0 x 2
    assert all(r["outcome"] == "success" and r["error"] == "" for r in rows), rows
    written = rows_of(tmp / "local")
    assert [r["cell"] for r in written] and {r["cell"] for r in written} == \
        {c.key for c in config.cells()}
    for r in written:  # the figures of a row are consistent with each other
        assert float(r["pull_ratio"]) == pytest.approx(float(r["max_pull_N"])
                                                       / float(r["holding_force_N"]))
    assert (tmp / "local" / sweep.SWEEP_JSON).is_file()
    for method in ("ramp", "bl"):
        for kind in ("margin", "outcome"):
            assert (tmp / "local" / f"{method}_{kind}.png").stat().st_size > 0
    # the baseline ran (and its row says it ran) at alpha 0, once per swing period
    assert sorted((r["alpha"], r["planner.swing_period"]) for r in written
                  if r["method"] == "bl") == [("0.0", "2.0"), ("0.0", "3.0")]
    # MD lowers the fixed limb's largest pull below the baseline's at every point
    by = {(r["method"], r["alpha"], r["planner.swing_period"]): float(r["max_pull_N"])
          for r in written}
    for (method, alpha, period), pull in by.items():
        if method == "ramp":
            assert pull < by[("bl", "0.0", period)]


def test_ray_gives_the_local_pools_rows(local_run):
    ray = pytest.importorskip("ray")
    config, tmp, rows = local_run
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        ray_rows = sweep.sweep(config, tmp / "ray", sweep.ray_runner("auto"), progress=False)
    finally:
        ray.shutdown()
    assert comparable(ray_rows) == comparable(rows)


def test_a_half_done_sweep_runs_only_its_missing_cells(local_run):
    config, tmp, rows = local_run
    out = tmp / "resume"
    out.mkdir()
    lines = (tmp / "local" / sweep.RESULTS).read_text().splitlines(keepends=True)
    (out / sweep.SWEEP_JSON).write_text((tmp / "local" / sweep.SWEEP_JSON).read_text())
    # three rows done, and a fourth torn by a killed sweep after its outcome column
    torn = lines[4][:lines[4].index("success") + 4]
    (out / sweep.RESULTS).write_text("".join(lines[:4]) + torn)
    seen = []
    again = sweep.sweep(config, out, counting(sweep.local_runner(1), seen), progress=False)
    done = {r["cell"] for r in rows_of(tmp / "local")[:3]}
    assert set(seen) == {c.key for c in config.cells()} - done and len(seen) == 3
    assert comparable(again) == comparable(rows)
    seen.clear()
    sweep.sweep(config, out, counting(sweep.local_runner(1), seen), progress=False)
    assert seen == []  # nothing left to run


def test_a_failing_cell_is_a_row_with_its_error(tmp_path):
    config = sweep.load_config(write(tmp_path, {**CONFIG, "methods": ["ramp"],
                                                "axes": {"swing_period": [2.0, -1.0]}}))
    rows = sweep.sweep(config, tmp_path / "out", sweep.local_runner(1), progress=False)
    by = {r["planner.swing_period"]: r for r in rows}
    assert by["2.0"]["outcome"] == "success"
    assert by["-1.0"]["outcome"] == "error" and "swing_period" in by["-1.0"]["error"]
    seen = []
    sweep.sweep(config, tmp_path / "out", counting(sweep.local_runner(1), seen),
                progress=False)
    assert seen == []  # an error row is a row: a resumed sweep leaves it
    again = sweep.sweep(config, tmp_path / "out", counting(sweep.local_runner(1), seen),
                        progress=False, retry_errors=True)
    assert seen == [by["-1.0"]["cell"]]  # --retry-errors runs it alone again
    assert comparable(again) == comparable(rows)  # (the same error again)
    written = rows_of(tmp_path / "out")  # one row a cell: the old error row is gone
    assert sorted(r["cell"] for r in written) == sorted(r["cell"] for r in rows)


def test_a_folder_of_another_sweep_is_refused(local_run):
    config, tmp, _ = local_run
    other = sweep.load_config(write(tmp, {**CONFIG, "axes": {"alpha": [0.5, 1.0]}}, "other.yaml"))
    with pytest.raises(sweep.SweepError, match="another sweep's results"):
        sweep.sweep(other, tmp / "local", sweep.local_runner(1), progress=False)


@pytest.mark.parametrize("change, message", [
    ({"axes": {"planner.swing_perod": [2.0]}}, "unknown parameters"),
    ({"axes": {"sim.holdng_force": [0.9]}}, "unknown parameters"),
    ({"axes": {"nothing.here": [1.0]}}, "no mapping 'nothing'"),
    ({"axes": {"alpha": [0.5, 1.5]}}, "alpha must lie in [0, 1]"),
    ({"mode": "fast"}, "mode must be one of"),
    ({"methods": ["best"]}, "methods"),
    ({"design": {"kind": "lhs", "samples": 4}, "axes": {"alpha": [0.1, 0.5, 0.9]}},
     "takes [low, high]"),
    ({"plot": ["stride"]}, "plot names"),
])
def test_bad_configs_are_refused_with_the_reason(tmp_path, change, message):
    with pytest.raises(sweep.SweepError, match=message.replace("[", r"\[").replace("]", r"\]")):
        sweep.load_config(write(tmp_path, {**CONFIG, **change}))


def test_a_latin_hypercube_puts_one_point_in_each_stratum():
    points = sweep.design_points("lhs", [(0.0, 1.0), (10.0, 20.0)], 8, seed=3)
    assert len(points) == 8
    for axis, (low, high) in enumerate([(0.0, 1.0), (10.0, 20.0)]):
        strata = sorted(int((p[axis] - low) / (high - low) * 8) for p in points)
        assert strata == list(range(8))
    assert points == sweep.design_points("lhs", [(0.0, 1.0), (10.0, 20.0)], 8, seed=3)


def _processes():
    """{pid: (ppid, command line)} of this machine's processes."""
    import os
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if fields[0] != "Z":  # (a zombie is gone for this purpose)
            out[int(entry)] = (int(fields[1]), cmd)
    return out


def test_a_killed_ray_worker_leaves_no_process_and_its_cell_runs_again(tmp_path):
    """A closed-loop cell's Ray worker SIGKILLed while run_scenario and its nodes run:
    they all end (they die with the worker), Ray runs the cell again, and the sweep ends
    with its row and no process of it left."""
    import os
    import signal
    import threading
    import time
    ray = pytest.importorskip("ray")
    config = sweep.load_config(write(tmp_path, {"base": "dual_arm_pmd", "mode": "closed_loop",
                                                "axes": {"alpha": [0.5]}}))
    cells = str(tmp_path / "out" / "cells")
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    result = {}
    try:
        thread = threading.Thread(target=lambda: result.update(rows=sweep.sweep(
            config, tmp_path / "out", sweep.ray_runner("auto"), progress=False)))
        thread.start()
        deadline, victims = time.monotonic() + 120, None
        while victims is None and time.monotonic() < deadline:
            procs = _processes()
            runner = [p for p, (_, cmd) in procs.items() if "run_scenario" in cmd
                      and cells in cmd]
            nodes = [p for p, (pp, _) in procs.items() if runner and pp == runner[0]]
            if runner and len(nodes) >= 3:  # sim_bridge, planner and record are up
                victims = [runner[0], *nodes]
                os.kill(procs[runner[0]][0], signal.SIGKILL)  # its worker
            time.sleep(0.1)
        assert victims, "the cell's run_scenario and nodes never came up"
        gone = time.monotonic() + 30
        while time.monotonic() < gone and any(p in _processes() for p in victims):
            time.sleep(0.1)
        assert not [p for p in victims if p in _processes()]
        thread.join(timeout=300)
        assert not thread.is_alive()
    finally:
        ray.shutdown()
    (row,) = result["rows"]
    assert row["outcome"] == "success", row
    assert not [p for p, (_, cmd) in _processes().items() if cells in cmd]
