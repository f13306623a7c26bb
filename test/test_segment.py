"""segment.py: a swing segment's ticks in compiled calls give the per-tick loop's plan (the
reference, PhasePlanner(compiled=False)), tick for tick, on both legged robots, flat and
rough, at alpha 0.5, as the baseline and with the other reading of Eq. (8) (alpha 0.2); and
where a tick breaks the compiled route (a limb's IK out of its limits), the loop goes on
from that tick to the same verdict at the same tick."""
import warnings

import numpy as np
import pytest

from ramp_planner import plan as planning
from ramp_planner.distribution import SwingCoupling
from ramp_planner.gait import CrawlGait
from ramp_planner.robots import load_robot
from ramp_planner.terrain import AsteroidSpec, asteroid

ROUGH = asteroid(AsteroidSpec(seed=1, rms_m=0.003, correlation_m=0.02, size_m=1.6))


def crawl_pair(robot, monkeypatch, **kwargs):
    """The crawl planned with the compiled segments and without, and the ticks the
    compiled calls gave."""
    kept = []
    original = planning.PhasePlanner._compiled_ticks

    def counted(self, *args):
        kept.append(original(self, *args))
        return kept[-1]

    monkeypatch.setattr(planning.PhasePlanner, "_compiled_ticks", counted)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = planning.plan_crawl(robot, compiled=False, **kwargs)
        assert not any(kept)  # the reference takes no compiled tick
        kept.clear()
        compiled = planning.plan_crawl(robot, **kwargs)
    return reference, compiled, sum(kept)


def assert_same_plan(reference, compiled):
    assert compiled.diagnostics.verdict == reference.diagnostics.verdict
    np.testing.assert_array_equal(compiled.t, reference.t)
    for name in ("q", "v", "xdot_b"):
        np.testing.assert_allclose(getattr(compiled, name), getattr(reference, name),
                                   rtol=0, atol=1e-9, err_msg=name)
    assert compiled.gripper_commands == reference.gripper_commands


@pytest.mark.parametrize("name", ["hubrobo", "hexapod"])
@pytest.mark.parametrize("terrain", [None, ROUGH], ids=["flat", "rough"])
def test_compiled_segments_give_the_per_tick_plan(name, terrain, monkeypatch):
    robot = load_robot(name)
    reference, compiled, ticks = crawl_pair(robot, monkeypatch, method="ramp", alpha=0.5,
                                            terrain=terrain)
    assert reference.ok
    assert_same_plan(reference, compiled)
    # every swing's ticks at least (and the lifts') went through the compiled calls
    gait = CrawlGait()
    assert ticks >= len(gait.order) * round(gait.curve_period / 0.01)


@pytest.mark.parametrize("kwargs", [dict(method="bl"),
                                    dict(method="ramp", alpha=0.2,  # (0.5: a joint limit)
                                         swing_coupling=SwingCoupling.FULL)],
                         ids=["baseline", "full coupling"])
def test_compiled_segments_give_the_per_tick_plan_of_the_other_methods(kwargs, hubrobo,
                                                                        monkeypatch):
    reference, compiled, ticks = crawl_pair(hubrobo, monkeypatch, **kwargs)
    assert reference.ok and ticks > 0
    assert_same_plan(reference, compiled)


def test_a_tick_out_of_the_limits_hands_over_to_the_loop_at_that_tick(hubrobo, monkeypatch):
    """alpha 1 drives the first swing's leg into a joint limit mid-swing: the compiled calls
    stop before that tick and the loop gives the verdict, at the reference's tick."""
    reference, compiled, ticks = crawl_pair(hubrobo, monkeypatch, method="ramp", alpha=1.0)
    assert reference.diagnostics.verdict == "joint_limit" and ticks > 0
    assert_same_plan(reference, compiled)
    assert compiled.diagnostics.reason == reference.diagnostics.reason
