"""The planner on a terrain: a foothold search that avoids a steep spot and a hole, a clear
error where nothing is graspable, swings that clear a bump between their footholds (LRST and
the baseline), and HubRobo's crawl on a rough asteroid, checked against the terrain itself."""
import warnings

import numpy as np
import pytest

from ramp_planner import kinematics, lrst
from ramp_planner.clearance import clear_baseline, clearances
from ramp_planner.description import Gripper
from ramp_planner.footholds import FootholdError, find_foothold, seat_errors
from ramp_planner.gait import CrawlGait
from ramp_planner.ground import stance_on
from ramp_planner.schedule import Schedule
from ramp_planner.swing import baseline_swing
from ramp_planner.terrain import AsteroidSpec, HeightMap, asteroid

UP = np.array([0.0, 0.0, 1.0])
GRIPPER = Gripper(0.9, 0.005, np.radians(30.0), 0.01)
RES = 0.0025


def field(fn, half=0.4):
    """A height map of z = fn(x, y) on a square grid about the origin."""
    g = np.arange(-half, half + RES / 2, RES)
    gx, gy = np.meshgrid(g, g)
    return HeightMap(fn(gx, gy), RES, (g[0], g[0]))


def test_the_foothold_moves_off_a_steep_spot_to_the_nearest_gentle_point():
    # a 45 deg ramp 2 cm wide through the nominal point, level ground above and below it
    nominal = np.array([0.10, 0.05])
    terrain = field(lambda x, y: np.clip(x - nominal[0] + 0.01, 0.0, 0.02))
    assert terrain.normal(nominal)[0] @ UP < np.cos(GRIPPER.max_grasp_angle)  # too steep
    fh = find_foothold(terrain, nominal, GRIPPER, UP, "lf", 0.03)
    assert fh.normal @ UP >= np.cos(GRIPPER.max_grasp_angle)
    assert seat_errors(terrain, fh.point[None, :2], GRIPPER.radius)[0] <= GRIPPER.grasp_tolerance
    assert 0.01 < fh.moved_m < 0.03  # off the ramp, not far
    assert fh.point[2] == pytest.approx(terrain.height(fh.point)[0])


def test_a_hole_narrower_than_the_gripper_is_not_a_foothold():
    # a pit 6 mm wide and 8 mm deep: gentle at its centre (the bottom), but the palm spans it
    nominal = np.array([-0.05, 0.12])
    d2 = lambda x, y: (x - nominal[0]) ** 2 + (y - nominal[1]) ** 2  # noqa: E731
    terrain = field(lambda x, y: -0.008 * np.exp(-d2(x, y) / (2 * 0.003 ** 2)))
    assert terrain.normal(nominal)[0] @ UP > 0.999  # the slope test alone would take it
    assert seat_errors(terrain, nominal[None], GRIPPER.radius)[0] > GRIPPER.grasp_tolerance
    fh = find_foothold(terrain, nominal, GRIPPER, UP, "rh", 0.04)
    assert fh.moved_m > 0.005


def test_no_graspable_point_is_an_error_naming_the_limb_and_the_point():
    terrain = field(lambda x, y: 0.02 * np.sin(x / 0.004))  # ridges of about 80 deg everywhere
    with pytest.raises(FootholdError, match=r"no foothold for lh within reach of \[0.1, 0.0, "):
        find_foothold(terrain, [0.1, 0.0], GRIPPER, UP, "lh", 0.02)


def test_a_gait_step_onto_ungraspable_ground_is_a_verdict_naming_the_limb_and_the_point(
        hubrobo):
    """lh's goal in a band of ridges (the other feet on flat ground): the first phase is
    flagged no_foothold before anything moves, its failure naming lh and the nominal
    foothold (its contact a stride on, on the ground) for a program, as the planner's event
    does."""
    contact = kinematics.gripper_tasks(hubrobo, hubrobo.stance_q())["lh"]
    goal = contact + [CrawlGait().stride, 0.0, 0.0]
    band = (np.abs(goal[0] - contact[0]) / 2, goal[0])  # half a stride either side of it
    terrain = field(lambda x, y: np.where((np.abs(x - band[1]) < band[0]) & (y > 0),
                                          0.02 * np.sin(x / 0.004), 0.0))
    schedule = Schedule(hubrobo, CrawlGait(), "bl", 0.5, goal_distance=0.02, terrain=terrain)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        phase = schedule.plan_next(stance_on(hubrobo, terrain), 0.0)
    assert phase.verdict.value == "no_foothold" and len(phase.plan.t) == 1, phase.reason
    failure = phase.plan.diagnostics.failure
    assert failure.limb == "lh" and "no foothold for lh" in failure.reason
    assert np.allclose(failure.point[:2], goal[:2], atol=1e-9)  # on the ground there
    assert failure.point[2] == pytest.approx(terrain.height(np.array(failure.point))[0])


@pytest.fixture(scope="module")
def bump_case(hubrobo):
    """lh's swing of the crawl over a ridge across its path midway, as high as the swing's
    apex (a boulder the step height alone would scrape)."""
    q = hubrobo.stance_q()
    contact = kinematics.gripper_tasks(hubrobo, q)["lh"]
    start = contact + [0, 0, 0.01]
    goal = start + [0.08, 0, 0]
    ridge_x = contact[0] + 0.04
    terrain = field(lambda x, y: 0.05 * np.exp(-((x - ridge_x) / 0.005) ** 2))
    return q, start, goal, terrain


def test_lrst_clears_a_bump_between_its_footholds(hubrobo, bump_case):
    q, start, goal, terrain = bump_case
    clearance, t = 0.005, np.linspace(0.0, 1.5, 151)
    plain = lrst.lrst_swing(hubrobo, q, "lh", goal, 0.04, 1.5, start=start)
    assert clearances(terrain, plain.swing.sample(t)).min() < clearance  # it would graze it
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback
        res = lrst.lrst_swing(hubrobo, q, "lh", goal, 0.04, 1.5, start=start, terrain=terrain,
                              clearance=clearance)
    assert res.success
    assert clearances(terrain, res.swing.sample(t))[1:-1].min() >= clearance - 2e-4


def test_the_baseline_swing_is_raised_until_it_clears_the_bump(hubrobo, bump_case):
    _, start, goal, terrain = bump_case
    t = np.linspace(0.0, 1.5, 151)
    plain = baseline_swing(start, goal, 0.04, 1.5, UP)
    assert clearances(terrain, plain.sample(t)).min() < 0.005
    swing = clear_baseline(terrain, start, goal, 0.04, 1.5, UP, 0.005, t)
    assert clearances(terrain, swing.sample(t))[1:-1].min() >= 0.005


def test_the_crawl_on_a_rough_asteroid_grasps_on_it_and_keeps_the_base_over_it(hubrobo):
    """Four phases of HubRobo's crawl from its stance on a rough asteroid: the leg lands on
    the surface at a graspable point, its swing clears the ground, and the base keeps its
    height over the ground under the grippers."""
    terrain = asteroid(AsteroidSpec(seed=3, rms_m=0.003, correlation_m=0.05, size_m=1.0))
    q = stance_on(hubrobo, terrain)
    schedule = Schedule(hubrobo, CrawlGait(), "ramp", 0.5, goal_distance=0.02, terrain=terrain)
    heights = []
    for _ in range(4):
        phase = schedule.plan_next(q, 0.0)
        assert phase.verdict.value == "ok", phase.reason
        q = phase.plan.q[-1]
        feet = np.array([m.translation for m in kinematics.gripper_placements(hubrobo, q)
                         .values()])
        np.testing.assert_allclose(terrain.distance(feet), 0.0, atol=2e-4)
        if phase.kind == "leg":
            path = np.array([kinematics.gripper_placements(hubrobo, qk)[phase.limb].translation
                             for qk in phase.plan.q])
            assert clearances(terrain, path).min() > -2e-4  # never into the ground
        heights.append(hubrobo.base_placement(q).translation[2]
                       - terrain.height(feet).mean())
    assert np.ptp(heights) < 2e-3  # over the ground under the grippers
