"""Phase-by-phase planning (what the planner node does) against the one-shot plan, and the
stitched trajectory's contract."""
import numpy as np
import pinocchio as pin
import pytest

from ramp_planner import kinematics
from ramp_planner.gait import CrawlGait, SingleStep
from ramp_planner.distribution import SwingCoupling
from ramp_planner.plan import plan_crawl, plan_single_step
from ramp_planner.schedule import PlanSettings, Schedule, start_of_next, stitch


@pytest.fixture(scope="module")
def crawl_phases(hubrobo):
    """One crawl cycle planned phase by phase, each from where the previous one ends."""
    schedule = Schedule(hubrobo, CrawlGait(), "ramp", 0.5, goal_distance=0.08)
    phases, q, t = [], hubrobo.stance_q(), 5.0
    while not schedule.done:
        phase = schedule.plan_next(q, t)
        phases.append(phase)
        q, t = phase.plan.q[-1], phase.t1
    return phases


def test_phase_by_phase_equals_the_one_shot_plan(hubrobo, crawl_phases):
    whole = plan_crawl(hubrobo, CrawlGait(), "ramp", 0.5, cycles=1)
    assert [(p.kind, p.limb) for p in crawl_phases] == [
        (k, limb if k == "leg" else None) for limb in CrawlGait().order for k in ("leg", "base")]
    assert crawl_phases[-1].t1 - crawl_phases[0].t0 == pytest.approx(whole.t[-1] - whole.t[0])
    # the same configuration at every phase boundary
    for phase in crawl_phases:
        k = int(round((phase.t1 - crawl_phases[0].t0) / whole.dt))
        assert np.allclose(pin.difference(hubrobo.model, phase.plan.q[-1], whole.q[k]), 0.0,
                           atol=1e-6)
    commands = [c for p in crawl_phases for c in p.commands]
    assert [(round(t - 5.0, 6), limb, grasp) for t, limb, grasp in commands] == [
        (round(t, 6), limb, grasp) for t, limb, grasp in sorted(whole.gripper_commands)]
    legs = [p for p in crawl_phases if p.kind == "leg"]
    assert all(p.lrst_solve_ms is not None and p.lrst_solve_ms > 0 for p in legs)
    assert all(p.lrst_solver == "sqp" and p.lrst_status.startswith("SQP converged")
               for p in legs)
    assert all(p.lrst_solver is None for p in crawl_phases if p.kind == "base")
    assert all(p.verdict == "ok" for p in crawl_phases)


def test_stitch_carries_the_running_phase_into_the_next(crawl_phases):
    current, following = crawl_phases[0], crawl_phases[1]
    now = current.t0 + 0.7
    times, pos, vel = stitch(current, following, now)
    assert times[0] > 0 and np.all(np.diff(times) > 0)
    assert np.allclose(vel[-1], 0.0)
    assert now + times[-1] == pytest.approx(following.t1)
    # every remaining point of the running phase is kept, at its own time
    t_cur = current.t0 + current.plan.t
    ahead = t_cur > now + 1e-9
    n = int(ahead.sum())
    assert np.allclose(now + times[:n], t_cur[ahead])
    assert np.allclose(pos[:n], current.plan.joint_positions[ahead])
    with pytest.raises(ValueError, match="nothing left"):
        stitch(current, None, current.t1 + 1.0)


def test_a_late_phase_is_shifted_not_squeezed(crawl_phases):
    late = crawl_phases[1].shifted(crawl_phases[0].t1 + 2.0)
    assert late.duration == crawl_phases[1].duration
    times, _, _ = stitch(crawl_phases[0], late, crawl_phases[0].t1 - 0.1)
    assert np.max(np.diff(times)) == pytest.approx(2.0, abs=1e-9)  # a hold, then the phase


def test_the_next_phase_starts_where_the_running_one_leaves_the_robot(hubrobo, crawl_phases):
    swing = crawl_phases[0]  # momentum distribution moves and rotates the base in a swing
    plan = swing.plan
    k = 40
    now = swing.t0 + plan.t[k] - plan.t[0]
    moved = hubrobo.base_placement(plan.q[k]).actInv(hubrobo.base_placement(plan.q[-1]))
    assert np.linalg.norm(pin.log6(moved).vector) > 1e-3  # the base still has a way to go
    # measured where the plan says: the prediction is the plan's end
    q = start_of_next(hubrobo, swing, plan.q[k], now)
    assert np.allclose(pin.difference(hubrobo.model, q, plan.q[-1]), 0.0, atol=1e-9)
    # the whole robot displaced by D: the end is displaced by D, the joints are the plan's
    D = pin.SE3(pin.exp3(np.array([0.01, -0.02, 0.05])), np.array([0.003, -0.002, 0.002]))
    q_measured = hubrobo.with_base(plan.q[k], D * hubrobo.base_placement(plan.q[k]))
    q = start_of_next(hubrobo, swing, q_measured, now)
    expected = hubrobo.with_base(plan.q[-1], D * hubrobo.base_placement(plan.q[-1]))
    assert np.allclose(pin.difference(hubrobo.model, q, expected), 0.0, atol=1e-9)
    # so the next plan's contacts are where the displaced robot's grippers end up
    grippers = kinematics.gripper_tasks(hubrobo, expected)
    for limb, p in kinematics.gripper_tasks(hubrobo, q).items():
        assert np.allclose(p, grippers[limb], atol=1e-9)


def test_the_first_phase_keeps_the_measured_grippers(hubrobo):
    q_measured = hubrobo.with_base(hubrobo.stance_q(), pin.SE3(pin.exp3(np.array(
        [0.0, 0.0, 0.05])), np.array([0.003, -0.002, 0.112])))
    schedule = Schedule(hubrobo, CrawlGait(), "bl", 0.0, goal_distance=0.08)
    phase = schedule.plan_next(q_measured, 0.0)  # the grippers stay where they are measured
    supports = [n for n in hubrobo.limb_names if n != phase.limb]
    start = kinematics.gripper_tasks(hubrobo, q_measured)
    end = kinematics.gripper_tasks(hubrobo, phase.plan.q[-1])
    assert all(np.linalg.norm(end[n] - start[n]) < 1e-3 for n in supports)


@pytest.mark.parametrize("coupling", list(SwingCoupling))
def test_the_schedule_plans_with_its_settings_swing_coupling(dual_arm, coupling):
    """The dual-arm's step, planned by the schedule (the node's route) with either reading
    of Eq. (8), is the one-shot plan of that reading; the two differ (alpha 0.5)."""
    schedule = Schedule(dual_arm, SingleStep(), "ramp", 0.5)
    schedule.settings = PlanSettings("ramp", 0.5, swing_coupling=coupling)
    phase = schedule.plan_next(dual_arm.stance_q(), 0.0)
    whole = plan_single_step(dual_arm, method="ramp", alpha=0.5, swing_coupling=coupling)
    other = plan_single_step(dual_arm, method="ramp", alpha=0.5, swing_coupling=next(
        c for c in SwingCoupling if c is not coupling))
    assert np.allclose(phase.plan.q, whole.q, atol=1e-9)
    assert np.abs(other.q[-1] - whole.q[-1]).max() > 1e-3


def test_goal_distance_sets_the_number_of_cycles(hubrobo, dual_arm):
    assert len(Schedule(hubrobo, CrawlGait(), "bl", 0.0, goal_distance=0.40).steps) == 40
    assert len(Schedule(dual_arm, SingleStep(), "ramp", 0.5).steps) == 1
    with pytest.raises(ValueError, match="goal_distance must be a positive"):
        Schedule(hubrobo, CrawlGait(), "bl", 0.0, goal_distance=-1.0)


def test_stitched_base_motion_follows_the_same_samples(hubrobo, crawl_phases):
    from ramp_planner.schedule import stitch_base
    current, following = crawl_phases[0], crawl_phases[1]  # a swing, then a base move
    now = current.t0 + 0.4
    times, _, _ = stitch(current, following, now)
    t_base, pos, quat, lin, ang = stitch_base(hubrobo, current, following, now)
    assert np.allclose(t_base, times)
    k = len(times) - 1  # the last sample is the base move's end: its nominal pose
    end = hubrobo.base_placement(following.plan.q[-1])
    assert np.allclose(pos[k], end.translation) and np.allclose(lin[-1], 0.0)
    assert np.allclose(np.linalg.norm(quat, axis=1), 1.0)
    # the base move's planned velocity is the derivative of its planned positions
    moving = np.flatnonzero(now + times > following.t0 + 0.1)[:-2]
    fd = (pos[moving + 1] - pos[moving - 1]) / (times[moving + 1] - times[moving - 1])[:, None]
    assert np.allclose(lin[moving], fd, atol=2e-4)


def test_a_slowdown_eases_in_and_keeps_the_path(hubrobo, crawl_phases):
    from ramp_planner.schedule import slow_rest, slowed_time
    plan = crawl_phases[0].plan  # a swing
    cut, factor, blend = plan.t[0] + 0.6, 2.0, 0.2
    slowed = slow_rest(plan, cut, factor, blend)
    assert np.array_equal(slowed.q, plan.q)  # the same samples of the same path
    before = plan.t <= cut
    assert np.array_equal(slowed.t[before], plan.t[before])
    assert np.array_equal(slowed.v[before], plan.v[before])
    assert np.all(np.diff(slowed.t) > 0)
    rest = plan.t[-1] - cut
    assert slowed.t[-1] - cut == pytest.approx(factor * rest - (factor - 1) * blend / 2)
    # the slowed velocities are the derivative of the slowed motion (central differences),
    # and they change smoothly: no step at the cut
    qd = np.array([pin.difference(hubrobo.model, plan.q[k - 1], plan.q[k + 1])
                   for k in range(1, len(plan.t) - 1)])
    dt = (slowed.t[2:] - slowed.t[:-2])[:, None]
    assert np.allclose(qd / dt, slowed.v[1:-1], atol=0.02 * np.abs(plan.v).max())
    jump = np.abs(np.diff(slowed.v, axis=0)).max()
    assert jump <= 1.01 * np.abs(np.diff(plan.v, axis=0)).max()
    with pytest.raises(ValueError, match="factor"):
        slowed_time(plan.t, cut, 0.5, blend)



def test_a_pause_holds_the_pose_while_a_gripper_opens(hubrobo, crawl_phases):
    from ramp_planner.schedule import pause_rest
    plan = crawl_phases[0].plan  # a leg phase: release, grip_time standing still, lift ...
    release = next(c.t for c in plan.gripper_commands if not c.grasp)
    cut, delay = release + 0.06, 0.25  # inside the standstill (grip_time 0.1 s)
    paused = pause_rest(plan, cut, delay)
    assert np.array_equal(paused.q, plan.q) and np.array_equal(paused.v, plan.v)
    assert np.all(np.diff(paused.t) > 0)
    assert paused.t[-1] - plan.t[-1] == pytest.approx(delay)
    # the samples either side of the gap hold one pose at rest: the limb waits, then lifts
    k = int(np.searchsorted(plan.t, cut, side="right"))
    assert paused.t[k] - paused.t[k - 1] == pytest.approx(plan.t[k] - plan.t[k - 1] + delay)
    assert np.allclose(plan.q[k], plan.q[k - 1]) and np.allclose(plan.v[[k - 1, k]], 0.0)
    grasp_before = next(c.t for c in plan.gripper_commands if c.grasp)
    grasp_after = next(c.t for c in paused.gripper_commands if c.grasp)
    assert grasp_after == pytest.approx(grasp_before + delay)
    with pytest.raises(ValueError, match="delay"):
        pause_rest(plan, cut, -1.0)


def test_the_next_start_keeps_the_held_grippers_where_they_are_measured(hubrobo,
                                                                        crawl_phases):
    """Joints that lag their plan: the predicted start puts the holding grippers at their
    measured points (the base fitted to them), not where the planned joints would."""
    swing = crawl_phases[0]
    plan, k = swing.plan, 40
    now = swing.t0 + plan.t[k] - plan.t[0]
    q_measured = plan.q[k].copy()
    for name, lb in hubrobo.limbs.items():
        if name != swing.limb:
            q_measured[lb.q_idx] += np.array([0.01, -0.008, 0.006])  # tracking lag
    held = [n for n in hubrobo.limb_names if n != swing.limb]
    q = start_of_next(hubrobo, swing, q_measured, now, grasping=hubrobo.limb_names)
    measured = kinematics.gripper_tasks(hubrobo, q_measured)
    predicted = kinematics.gripper_tasks(hubrobo, q)
    without = kinematics.gripper_tasks(hubrobo, start_of_next(hubrobo, swing, q_measured, now))
    fit = max(np.linalg.norm(predicted[n] - measured[n]) for n in held)
    guess = max(np.linalg.norm(without[n] - measured[n]) for n in held)
    assert fit < 0.2 * guess and guess > 1e-3
    for lb in hubrobo.limbs.values():  # the joints are still the plan's
        assert np.allclose(q[lb.q_idx], plan.q[-1][lb.q_idx])


def test_prepare_builds_every_lrst_problem_the_gait_needs(hubrobo, dual_arm):
    """After prepare(), planning the whole gait builds no LRST problem of its own (the planner
    node prepares before its first phase: a first build compiles C, seconds a limb)."""
    from ramp_planner import lrst
    for robot, gait in ((hubrobo, CrawlGait()), (dual_arm, SingleStep())):
        cache = lrst.lrst_problem.entries(robot)
        cache.clear()
        schedule = Schedule(robot, gait, "ramp", 0.5,
                            goal_distance=0.08 if robot is hubrobo else None)
        schedule.prepare()
        built = dict(cache)
        assert built and len(built) == (len(gait.order) if robot is hubrobo else 1)
        q, t = robot.stance_q(), 0.0
        while not schedule.done:
            phase = schedule.plan_next(q, t)
            q, t = phase.plan.q[-1], phase.t1
        assert cache.keys() == built.keys()
        assert all(cache[k] is built[k] for k in built)


def test_a_remote_schedule_plans_what_the_schedule_plans(hubrobo):
    """worker.RemoteSchedule (the planner node's: the phases planned in a child process)
    gives the same phases as a Schedule, keeps the bookkeeping, reports a failure in the
    child as an error naming it, and stops its process."""
    from ramp_planner.schedule import PlanSettings
    from ramp_planner.worker import RemoteSchedule
    local = Schedule(hubrobo, CrawlGait(), "ramp", 0.5, goal_distance=0.08)
    remote = RemoteSchedule(hubrobo, CrawlGait(), "ramp", 0.5, goal_distance=0.08)
    try:
        remote.prepare()
        q, t = hubrobo.stance_q(), 0.0
        for _ in range(2):  # a leg phase, then a base phase
            want, got = local.plan_next(q, t), remote.plan_next(q, t)
            assert (got.index, got.kind, got.limb, got.t0) == (want.index, want.kind,
                                                               want.limb, want.t0)
            assert np.allclose(got.plan.q, want.plan.q) and np.allclose(got.plan.v, want.plan.v)
            assert got.commands == want.commands
            q, t = want.plan.q[-1], want.t1
        assert remote.next_index == 2 and remote.base0 == local.base0
        remote.settings = PlanSettings("ramp_qp", 0.8)  # the next phase uses it
        remote.next_index = 0  # (as the node re-plans after a slowdown)
        assert remote.plan_next(hubrobo.stance_q(), 0.0).plan.alpha == 0.8
        with pytest.raises(RuntimeError, match="planning failed.*phase start"):
            remote.plan_next(np.zeros(3), 0.0)
    finally:
        remote.close()
    assert not remote._proc.is_alive()


def test_stitch_up_to_a_gate_ends_at_rest_there(crawl_phases):
    """The motion a controller gets ends at the gate, where the plan stands still (a gripper
    opening before the leg lifts); a gate before the next point leaves nothing to send."""
    leg = crawl_phases[0]
    release = min(c.t for c in leg.commands if not c.grasp)
    gate = release + 0.1  # grip_time
    times, pos, vel = stitch(leg, crawl_phases[1], leg.t0, until=gate)
    assert leg.t0 + times[-1] <= gate + 1e-9 and len(times) > 1
    assert np.allclose(pos, pos[0]) and np.allclose(vel, 0.0)  # the robot still, until then
    full = stitch(leg, crawl_phases[1], leg.t0)[1]
    assert not np.allclose(full, full[0])  # (and the leg does move after it)
    assert len(stitch(leg, None, gate - 1e-4, until=gate - 1e-5)[0]) == 0


def test_a_phase_planned_again_starts_from_the_warm_starts_it_first_had(hubrobo):
    """After a slowdown the node sets next_index back and plans the discarded next phase
    again (execution's _stretch): from the warm starts that phase's first plan had, not from
    the discarded plan's own LRST optimum (which would certify itself, and make the plan
    depend on the discarded one)."""
    schedule = Schedule(hubrobo, CrawlGait(), "ramp", 0.5, goal_distance=0.08)
    q, t = hubrobo.stance_q(), 5.0
    for _ in range(2):  # lh's leg and base phases
        phase = schedule.plan_next(q, t)
        q, t = phase.plan.q[-1], phase.t1
    first = schedule.plan_next(q, t)  # rh's leg phase, from lh's optimum mirrored
    assert first.kind == "leg" and "certified" not in first.lrst_status
    schedule.next_index = first.index
    again = schedule.plan_next(q, t)
    assert again.lrst_status == first.lrst_status
    assert np.array_equal(again.plan.q, first.plan.q)
    # set back further, to lh's leg phase: from no warm start at all, as at first
    schedule.next_index = 0
    assert "warm" not in schedule.plan_next(hubrobo.stance_q(), 5.0).lrst_status
