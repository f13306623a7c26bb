"""The hold a stopping planner sends: built from a configuration it trusts, in the robot's own
joint order, inside the limits, whatever the latest joint_states held."""
import numpy as np
import pytest

from ramp_planner.gait import CrawlGait
from ramp_planner.hold import hold_configuration, hold_point, planned_q
from ramp_planner.schedule import Schedule


@pytest.fixture(scope="module")
def leg_phase(hubrobo):
    return Schedule(hubrobo, CrawlGait(), "ramp", 0.5, goal_distance=0.08).plan_next(
        hubrobo.stance_q(), 10.0)


def test_a_hold_names_every_joint_in_order_inside_the_limits(hubrobo):
    q = hubrobo.stance_q()
    lf = hubrobo.limbs["lf"]
    q[lf.q_idx[0]] = lf.upper[0] + 0.3  # a measurement past a limit (a joint pushed there)
    names, pos = hold_point(hubrobo, q)
    assert names == hubrobo.joint_names and len(pos) == 12
    assert pos[0] == lf.upper[0]
    rest = [i for limb in hubrobo.limbs.values() for i in limb.q_idx][1:]
    np.testing.assert_array_equal(pos[1:], q[rest])


def test_a_hold_refuses_a_configuration_that_is_not_finite(hubrobo):
    q = hubrobo.stance_q()
    q[-1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        hold_point(hubrobo, q)


def test_the_planned_configuration_is_the_plans_sample_at_that_time(leg_phase):
    plan = leg_phase.plan
    k = len(plan.t) // 2
    np.testing.assert_array_equal(planned_q(leg_phase, leg_phase.t0 + plan.t[k] - plan.t[0]),
                                  plan.q[k])
    np.testing.assert_array_equal(planned_q(leg_phase, leg_phase.t0 - 5.0), plan.q[0])
    np.testing.assert_array_equal(planned_q(leg_phase, leg_phase.t1 + 5.0), plan.q[-1])


def test_the_hold_trusts_the_latest_good_measurement_else_the_plan(hubrobo, leg_phase):
    measured = hubrobo.stance_q()
    t = leg_phase.t0 + 0.8
    assert hold_configuration(measured, True, leg_phase, t) is measured
    # the latest sample was bad: the plan's configuration of that instant, not an old sample
    np.testing.assert_array_equal(hold_configuration(measured, False, leg_phase, t),
                                  planned_q(leg_phase, t))
    assert hold_configuration(measured, False, None, t) is measured  # nothing planned
    assert hold_configuration(None, False, None, t) is None
