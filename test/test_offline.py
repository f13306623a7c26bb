"""The offline pipeline: a scenario planned by the core and tracked in the simulator core."""
import math
import re

import pytest

from ramp_bringup_scripts.offline import execute, plan_scenario
from ramp_bringup_scripts.scenarios import load_scenario
from ramp_planner.gait import CrawlGait
from ramp_planner.plan import plan_crawl
from ramp_sim_bridge.simulator import SimParams


def test_dual_arm_step_is_planned_and_executed(dual_arm):
    scenario = load_scenario("dual_arm_bl")
    plan = plan_scenario(dual_arm, scenario)
    result = execute(dual_arm, plan, SimParams.for_robot(dual_arm))
    assert result["sim_time_s"] >= plan.t[-1] - plan.t[0]
    assert all(math.isfinite(result[k]) for k in ("max_grf_N", "max_pull_N",
                                                   "distance_advanced_m"))
    assert 0.0 < result["max_pull_N"] <= result["max_grf_N"]
    assert result["detachments"] == []  # the fixed limb is bolted
    assert not result["floating"] and result["grasp_failures"] == []  # the swing re-grasped
    assert result["errors"] == []


def test_a_plan_cut_short_by_its_verdict_is_executed(hubrobo, capsys):
    """hubrobo_fmd_flat's plan stops at a joint limit mid-swing: it ends at rest (the simulator,
    like joint_trajectory_controller, refuses a last point that moves), so it is tracked to
    its end, the swing leg held in the air, and the verdict's reason shown."""
    from ramp_bringup_scripts.offline import main
    with pytest.warns(RuntimeWarning, match="flagged joint_limit"):
        assert main(["--scenario", "hubrobo_fmd_flat"]) == 0
    out = capsys.readouterr().out
    assert "verdict joint_limit" in out
    # (the target's last digit is the LRST optimum's, to the solver's tolerance)
    assert re.search(r"reason: t = 1\.04 s: hubrobo limb 'lh': target \[-0\.015\d, 0\.193\d, "
                     r"-0\.044\d\] needs lh_joint1 = -60\.5 deg, outside \[-60\.0, 60\.0\]", out)
    assert "errors: []" in out and "floating: False" in out


def test_a_plan_cut_before_it_moved_is_executed(hubrobo):
    """A foothold out of the limits: a one-sample plan at rest; the robot stays put."""
    with pytest.warns(RuntimeWarning, match="flagged joint_limit"):
        plan = plan_crawl(hubrobo, CrawlGait(stride=0.14), method="bl")
    assert len(plan.t) == 1
    result = execute(hubrobo, plan, SimParams.for_robot(hubrobo))
    assert result["errors"] == [] and result["detachments"] == [] and not result["floating"]
    assert abs(result["distance_advanced_m"]) < 1e-6
