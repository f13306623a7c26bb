"""report: per-run figures and the cross-run tables, from synthetic runs whose reactions
the test sets."""
import json

import matplotlib.image as mpimg
import pytest
from bagtools import dual_arm_step_run

from ramp_bringup_scripts.report import compare
from ramp_bringup_scripts.summary import summarize

CASES = {"dual_arm_bl": ("bl", 0.0, 4.0, 0.0), "dual_arm_fmd": ("ramp", 1.0, 1.6, 21.0),
         "dual_arm_pmd": ("ramp", 0.5, 2.4, 11.0)}


@pytest.fixture(scope="module")
def runs(tmp_path_factory, dual_arm):
    root = tmp_path_factory.mktemp("runs")
    out = []
    for name, (method, alpha, reaction, yaw) in CASES.items():
        run_dir = dual_arm_step_run(root / name, dual_arm, name, method, alpha, reaction, yaw)
        (run_dir / "summary.json").write_text(json.dumps(summarize(run_dir / "bag")))
        out.append(run_dir)
    return root, out


def test_report_tables_and_figures(runs):
    root, run_dirs = runs
    path = compare(run_dirs, root / "report")
    text = path.read_text()
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in text.splitlines() if line.startswith("| dual_arm_")}
    # max force / BL is 1.6 / 4 for FMD, 2.4 / 4 for PMD; the means scale the same way
    # (columns: outcome, max F, mean F, max M, mean M, then the ratios)
    outcomes = {d.name: json.loads((d / "summary.json").read_text())["outcome"]
                for d in run_dirs}
    assert {name: row[0] for name, row in rows.items()} == outcomes
    assert float(rows["dual_arm_fmd"][5]) == pytest.approx(0.4, abs=1e-3)
    assert float(rows["dual_arm_pmd"][5]) == pytest.approx(0.6, abs=1e-3)
    assert float(rows["dual_arm_fmd"][6]) == pytest.approx(0.4, abs=1e-3)
    assert float(rows["dual_arm_bl"][5]) == pytest.approx(1.0)
    assert float(rows["dual_arm_fmd"][-1]) == pytest.approx(21.0, abs=0.05)
    for png in ("dual_arm_reactions.png", "dual_arm_relative.png"):
        image = mpimg.imread(root / "report" / png)
        assert image.shape[0] > 200 and image.shape[1] > 400 and image.std() > 0.01
    for run_dir in run_dirs:
        for png in ("reactions.png", "snapshots.png"):
            assert mpimg.imread(run_dir / "report" / png).std() > 0.01


def test_report_of_a_missing_run_says_so(tmp_path):
    from ramp_bringup_scripts.report import main
    assert main([str(tmp_path / "nothing"), "--out", str(tmp_path / "r")]) == 2
