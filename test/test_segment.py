"""segment.py: a swing's and a base move's ticks in compiled calls give the per-tick loop's
plan (the reference, PhasePlanner(compiled=False)), tick for tick, on both legged robots,
flat and rough, at alpha 0.5, as the baseline and with the other reading of Eq. (8) (alpha
0.2); and where a tick breaks the compiled route (a limb's IK out of its limits, in a swing
or a base move), the loop goes on from that tick to the same verdict at the same tick. The
base pose's exp3 and quaternion (lie.py) against Pinocchio's."""
import warnings

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from ramp_planner import lie
from ramp_planner import plan as planning
from ramp_planner.distribution import SwingCoupling
from ramp_planner.gait import CrawlGait
from ramp_planner.robots import load_robot
from ramp_planner.terrain import AsteroidSpec, asteroid

ROUGH = asteroid(AsteroidSpec(seed=1, rms_m=0.003, correlation_m=0.02, size_m=1.6))


def counting(monkeypatch, method: str) -> list[int]:
    """The ticks each call of PhasePlanner's ``method`` (_compiled_ticks, a swing's;
    _compiled_base_ticks, a base move's) gave, call by call."""
    kept = []
    original = getattr(planning.PhasePlanner, method)

    def counted(self, *args):
        kept.append(original(self, *args))
        return kept[-1]

    monkeypatch.setattr(planning.PhasePlanner, method, counted)
    return kept


def crawl_pair(robot, monkeypatch, **kwargs):
    """The crawl planned with the compiled segments and without, and the ticks the
    compiled calls gave: the swings' and the base moves'."""
    swings = counting(monkeypatch, "_compiled_ticks")
    bases = counting(monkeypatch, "_compiled_base_ticks")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = planning.plan_crawl(robot, compiled=False, **kwargs)
        assert not any(swings) and not any(bases)  # the reference takes no compiled tick
        swings.clear()
        bases.clear()
        compiled = planning.plan_crawl(robot, **kwargs)
    return reference, compiled, sum(swings), bases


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
    reference, compiled, ticks, bases = crawl_pair(robot, monkeypatch, method="ramp",
                                                   alpha=0.5, terrain=terrain)
    assert reference.ok
    assert_same_plan(reference, compiled)
    # every swing's ticks at least (and the lifts') went through the compiled calls, and
    # every base move's recorded ticks
    gait = CrawlGait()
    assert ticks >= len(gait.order) * round(gait.curve_period / 0.01)
    assert bases == [round(gait.base_period / 0.01)] * len(gait.order)


@pytest.mark.parametrize("kwargs", [dict(method="bl"),
                                    dict(method="ramp", alpha=0.2,  # (0.5: a joint limit)
                                         swing_coupling=SwingCoupling.FULL)],
                         ids=["baseline", "full coupling"])
def test_compiled_segments_give_the_per_tick_plan_of_the_other_methods(kwargs, hubrobo,
                                                                        monkeypatch):
    reference, compiled, ticks, bases = crawl_pair(hubrobo, monkeypatch, **kwargs)
    assert reference.ok and ticks > 0 and all(bases)
    assert_same_plan(reference, compiled)


def test_a_tick_out_of_the_limits_hands_over_to_the_loop_at_that_tick(hubrobo, monkeypatch):
    """alpha 1 drives the first swing's leg into a joint limit mid-swing: the compiled calls
    stop before that tick and the loop gives the verdict, at the reference's tick."""
    reference, compiled, ticks, _ = crawl_pair(hubrobo, monkeypatch, method="ramp", alpha=1.0)
    assert reference.diagnostics.verdict == "joint_limit" and ticks > 0
    assert_same_plan(reference, compiled)
    assert compiled.diagnostics.reason == reference.diagnostics.reason


def base_move(robot, compiled: bool, reach: float):
    """A base move of ``reach`` m forward from the stance in 1.5 s, planned alone: its
    plan and whether it held."""
    p = planning.PhasePlanner(robot, "ramp", 0.5, 0.01, robot.stance_q(),
                              planning.LrstWeights(), None, 0.0, compiled=compiled)
    start = robot.base_placement(p.q)
    target = pin.SE3(start.rotation @ pin.exp3(np.array([0.0, 0.05, 0.2])),
                     start.translation + [reach, 0.02, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ok = p.base_phase(target, 1.5)
        return p.finish(), ok


def test_a_base_move_out_of_reach_hands_over_to_the_loop_at_that_tick(hubrobo, monkeypatch):
    """A turning base move that carries the legs out of their limits or reach mid-move:
    the compiled calls stop before that tick, the loop gives the reference's verdict, at
    its tick; a move inside the workspace is compiled whole and is the loop's."""
    bases = counting(monkeypatch, "_compiled_base_ticks")
    for reach, held in ((0.02, True), (0.12, False)):
        reference, ok_ref = base_move(hubrobo, False, reach)
        bases.clear()
        compiled, ok = base_move(hubrobo, True, reach)
        assert ok == ok_ref == held
        assert_same_plan(reference, compiled)
        if held:  # every recorded tick compiled (finish() adds the rest at the end)
            assert bases == [len(compiled.t) - 1]
        else:  # some compiled, then the loop's verdict (the IK's error) at its tick
            assert 0 < bases[0] < len(compiled.t) - 1
            assert compiled.diagnostics.verdict in ("joint_limit", "unreachable")
            assert compiled.diagnostics.failure == reference.diagnostics.failure


def test_exp3_and_the_quaternion_are_pinocchios():
    w = ca.SX.sym("w", 3)
    rot = ca.SX.sym("R", 3, 3)
    exp3 = ca.Function("exp3", [w], [lie.exp3(w)])
    quat, proper = lie.quaternion(rot)
    quaternion = ca.Function("quaternion", [rot], [quat, proper])
    rng = np.random.default_rng(3)
    # beyond 120 degrees (2.5 and 3.1 rad) the trace is negative: off Eigen's branch, flagged
    for scale in (0.0, 1e-9, 1e-3, 1e-2, 0.3, 1.5, 2.0, 2.5, 3.1):
        axis = rng.normal(size=3)
        v = scale * axis / np.linalg.norm(axis)
        expected = pin.exp3(v)
        np.testing.assert_allclose(np.array(exp3(v)), expected, rtol=0, atol=1e-14)
        q, ok = (np.array(r).reshape(-1) for r in quaternion(expected))
        assert bool(ok[0]) == (scale < 2 * np.pi / 3)
        if ok[0]:  # Eigen's numbers on its branch, as SE3ToXYZQUAT gives them
            np.testing.assert_allclose(q, pin.SE3ToXYZQUAT(pin.SE3(expected, np.zeros(3)))[3:],
                                       rtol=0, atol=1e-15)
