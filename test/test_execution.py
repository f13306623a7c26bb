"""The executive on a fake clock, with no ROS: a perfect controller and grippers that do (or
do not) what they are told. It walks HubRobo's crawl to its goal, waits at each gripper's
gate, pauses for a late gripper and then holds, slows down on tension, holds on a detached
support, stale joint states or a clock mismatch."""
import threading

import numpy as np
import pinocchio as pin
import pytest
from ramp_msgs_py.enums import GripperState

from ramp_planner import kinematics
from ramp_planner.commands import GripperCommand
from ramp_planner.diagnostics import PlanVerdict
from ramp_planner.execution import (GATE_EPS, Event, Executive, Hold, Level, Log, Mode, Motion,
                                    Tunables)
from ramp_planner.gait import CrawlGait
from ramp_planner.handshake import Handshake, grip_margin
from ramp_planner.hold import planned_q
from ramp_planner.measurements import BasePose, JointSample, Measurements
from ramp_planner.planning import PlanningThread
from ramp_planner.reaction import ReactionMonitor, tension
from ramp_planner.schedule import Schedule
from ramp_planner.terrain import HeightMap

T0 = 10.0  # s, the planner's clock when the rig starts
RATE, GRIP = 50.0, 0.1  # the node's defaults


def joint_positions(robot, q):
    return np.concatenate([q[limb.q_idx] for limb in robot.limbs.values()])


class Rig:
    """The executive over a perfect controller (the robot is where the plan says) and
    grippers that report what they were told at once while ``obey``."""

    def __init__(self, robot, gripper_timeout=1.0, terrain=None):
        self.robot = robot
        self.schedule = Schedule(robot, CrawlGait(), "bl", 0.5, goal_distance=0.02)
        self.monitor = ReactionMonitor(0.9, 0.7, robot.surface_normal)
        self.ex = Executive(robot, self.schedule,
                            Tunables(self.monitor, 2.0, 2.0, gripper_timeout),
                            start_delay=0.2, handshake=Handshake(GRIP, grip_margin(RATE, GRIP)),
                            use_sim_time=True, clock_published=lambda: True, terrain=terrain)
        self.t, self.wall = T0, 1000.0
        self.obey = True
        self.stamp_offset = 0.0
        self.measured = Measurements(robot.limb_names)
        for limb in robot.limb_names:
            self.measured.states[limb] = GripperState.GRASPING
        self.actions = []  # every action so far, with the time it came
        self.q = robot.stance_q()
        self.measure()

    def measure(self, q=None):
        """A fresh joint sample and base pose: ``q``, else where the plan has the robot."""
        ex = self.ex
        if q is None:
            q = self.q if ex.current is None else planned_q(ex.current, self.t)
        self.q = q
        xyzquat = pin.SE3ToXYZQUAT(self.robot.base_placement(q))
        self.measured.joints = JointSample(list(self.robot.joint_names),
                                           joint_positions(self.robot, q), self.wall,
                                           self.t + self.stamp_offset, self.t)
        self.measured.base = BasePose(xyzquat[:3], xyzquat[3:])

    def take(self, actions):
        self.actions += [(self.t, a) for a in actions]
        for a in actions:
            if isinstance(a, GripperCommand) and self.obey:
                self.measured.states[a.limb] = (GripperState.GRASPING if a.grasp
                                                else GripperState.OPEN)
        return actions

    def tick(self, dt=1.0 / RATE, measure=True):
        self.t += dt
        self.wall += dt
        if measure:
            self.measure()
        return self.take(self.ex.tick(self.t, self.wall, self.measured))

    def plan(self):
        """One planning step, synchronously (what planning.PlanningThread does)."""
        request = self.ex.next_start()
        assert request is not None
        phase = self.schedule.plan_next(request.q, 0.0)
        return self.take(self.ex.planned(phase, 1.0, self.t))

    def walk_to(self, index, into):
        """Step the gait (planning as the planning thread would) until phase ``index`` has
        run ``into`` s."""
        ex = self.ex
        while ex.current is None or ex.current.index < index or self.t < ex.current.t0 + into:
            assert ex.active and self.t < T0 + 30.0, f"{ex.mode}: {ex.problem}"
            if ex.needs_plan:
                self.plan()
            self.tick()

    def run_until(self, t_end, **kw):
        out = []
        while self.t < t_end - 1e-9:
            out += self.tick(**kw)
        return out

    def of(self, kind, actions=None):
        actions = [a for _, a in self.actions] if actions is None else actions
        return [a for a in actions if isinstance(a, kind)]


def events(actions, kind=None):
    return [a for a in actions if isinstance(a, Event) and (kind is None or a.kind == kind)]


@pytest.fixture
def rig(hubrobo):
    r = Rig(hubrobo)
    r.tick()
    return r


def started(rig):
    """The first phase planned and placed, the second planned behind it."""
    rig.plan()
    rig.plan()
    return rig.ex.current


def test_it_waits_for_every_input_and_says_which(hubrobo):
    ex = Rig(hubrobo).ex
    empty = Measurements(hubrobo.limb_names)
    assert ex.tick(T0, 1000.0, empty) == [] and ex.mode is Mode.WAITING
    assert ex.problem == ("waiting for joint_states, odom, the state of gripper(s) "
                          + ", ".join(hubrobo.limb_names))
    assert ex.next_start() is None
    log = ex.announcement(1000.0, T0, "")
    assert log.level is Level.INFO and log.text == ex.problem
    assert ex.announcement(1001.0, T0, "") is None  # said already: again only later
    assert ex.announcement(1006.0, T0, "").text == f"still {ex.problem}"


def test_the_crawl_runs_to_its_goal_each_command_once_and_on_time(rig, hubrobo):
    """One cycle (four legs, four base moves) on a fake clock: every phase starts, every
    gripper command goes out once, at the first tick at or after its time, in time order;
    each motion sent is finite, ends at rest and never runs past the gate it waits at; the
    goal event measures the base's advance (4 x 0.02 m)."""
    ex, model = rig.ex, hubrobo.model
    while ex.mode is not Mode.DONE:
        assert rig.t < T0 + 30.0, f"stuck in {ex.mode}: {ex.problem}"
        if ex.needs_plan:
            rig.plan()
            if ex.following is not None:  # planned from where the running phase will end
                gap = pin.difference(model, ex.current.plan.q[-1], ex.following.plan.q[0])
                assert np.abs(gap).max() < 1e-6
        rig.tick()
    assert [e.info["phase"] for e in events(rig.of(Event), "phase_start")] == list(range(8))
    kinds = [e.kind for e in rig.of(Event)]
    assert kinds[-1] == "goal_reached" and not {"pause", "hold", "error"} & set(kinds)
    assert rig.of(Event)[-1].info["distance_m"] == pytest.approx(0.08, abs=1e-6)
    sent = [(t, a) for t, a in rig.actions if isinstance(a, GripperCommand)]
    assert len(sent) == 8 and [a.grasp for _, a in sent] == [False, True] * 4
    assert [a.limb for _, a in sent][::2] == list(CrawlGait().order)
    for t, a in sent:
        assert a.t <= t < a.t + 1.0 / RATE + 1e-9
    for _, m in rig.actions:
        if isinstance(m, Motion):
            assert np.all(np.isfinite(m.positions)) and np.all(np.diff(m.times) > 0)
            assert np.all(m.velocities[-1] == 0.0) and np.all(m.base.linear[-1] == 0.0)
    # a motion sent while a release was unconfirmed ends at its gate (grip_time after it)
    for (t, a) in sent[::2]:
        before = [m for tm, m in rig.actions if isinstance(m, Motion) and tm <= a.t]
        end = before[-1].start + before[-1].times[-1]
        assert end <= a.t + GRIP + 1e-6


def test_a_motion_stops_at_the_release_gate_and_goes_on_once_the_gripper_opens(rig):
    """The controller is given motion up to the end of the gripper's standstill only; once
    the gripper reports open, the rest follows, without a pause."""
    phase = started(rig)
    release = next(c for c in rig.ex.commands if not c.grasp)
    assert release.t == pytest.approx(phase.t0)
    first = rig.of(Motion)[-1]
    assert first.start + first.times[-1] == pytest.approx(release.t + GRIP)
    out = rig.run_until(release.t + 2.0 / RATE)
    assert rig.of(GripperCommand, out) == [release]
    nxt = rig.of(Motion, out)[-1]
    assert nxt.start + nxt.times[-1] > release.t + GRIP + 0.5  # the swing itself
    assert not events(rig.of(Event), "pause")


def test_a_gripper_that_does_not_open_pauses_the_plan_then_holds(rig, hubrobo):
    """Not open a margin before its gate: the plan waits a grip_time at a time (pause
    events), the limb still; gripper_timeout after it should have opened, the robot holds
    where it was measured, with an error."""
    phase = started(rig)
    rig.obey = False
    t1 = phase.t1
    rig.run_until(phase.t0 + 0.02)
    queued = [c.t for c in rig.ex.commands]
    out = rig.run_until(phase.t0 + GRIP)
    pauses = events(out, "pause")
    assert len(pauses) == 1 and pauses[0].info["limb"] == phase.limb
    assert pauses[0].info["verb"] == "open"  # what the gripper has not done yet
    assert rig.ex.current.t1 == pytest.approx(t1 + GRIP)
    np.testing.assert_allclose([c.t for c in rig.ex.commands], np.add(queued, GRIP))
    assert not rig.of(Motion, out)  # the controller's motion ends at the gate: it stands
    out = rig.run_until(phase.t0 + GRIP + 1.0 + 2.0 / RATE)
    assert rig.ex.mode is Mode.HOLDING
    (hold,) = events(out, "error")
    assert hold.info["reason"] == f"gripper {phase.limb} did not open within 1 s of when it " \
                                  "should have"
    (point,) = rig.of(Hold, out)
    np.testing.assert_allclose(point.positions, joint_positions(hubrobo, rig.q))
    assert rig.tick() == []  # held for good


def test_a_late_tick_at_a_gate_pauses_there_and_does_not_hold(rig):
    """The loop stalls past the gate with the gripper still closed: the robot waits at the
    gate (a standstill), so the plan pauses from there; it does not stop as if the limb had
    moved."""
    phase = started(rig)
    rig.obey = False
    rig.run_until(phase.t0 + 0.02)
    out = rig.tick(dt=GRIP)  # one tick long after the look and the gate
    assert rig.t > phase.t0 + GRIP
    assert rig.ex.mode is Mode.STEPPING and len(events(out, "pause")) == 1


def test_a_gripper_that_opens_after_a_pause_lets_the_plan_go_on_from_there(rig):
    """The first look pauses the plan a grip_time; the gripper then opens in time for the
    pause's end: the motion goes on from the standstill, a grip_time later than planned."""
    phase = started(rig)
    rig.obey = False
    rig.run_until(phase.t0 + 0.02)
    out = rig.run_until(phase.t0 + GRIP - 0.02)
    assert len(events(out, "pause")) == 1
    rig.measured.states[phase.limb] = GripperState.OPEN
    out = rig.tick()
    (motion,) = rig.of(Motion, out)
    moving = np.flatnonzero(np.abs(np.diff(motion.positions, axis=0)).max(axis=1) > 1e-9)
    assert motion.start + motion.times[moving[0]] >= phase.t0 + 2 * GRIP - 1e-6
    assert not events(out, "pause") and rig.ex.mode is Mode.STEPPING


def test_a_stalled_loop_sends_no_command_past_a_gate_still_unconfirmed(hubrobo):
    """The loop stalls past a gate and past the next command's time, the gripper still
    closed: that command belongs to the motion that waits at the gate, so it stays queued
    (and moves with the pause) instead of going out early."""
    rig = Rig(hubrobo, gripper_timeout=5.0)
    rig.tick()
    phase = started(rig)
    rig.obey = False
    rig.run_until(phase.t0 + 0.02)  # the release went out
    grasp = next(c for c in rig.ex.commands if c.limb == phase.limb and c.grasp)
    out = rig.tick(dt=grasp.t - rig.t + 0.05)
    assert not rig.of(GripperCommand, out) and events(out, "pause")
    assert any(c.limb == phase.limb and c.grasp and c.t > grasp.t for c in rig.ex.commands)


def test_a_report_that_comes_at_the_gate_shifts_the_rest_a_margin_from_now(rig):
    """The gripper opened in time, but the loop saw it only after the gate (a stalled
    loop): the robot stood at the gate, so the rest of the plan starts a margin from now, not
    in the past, with a pause event at the gate."""
    phase = started(rig)
    margin = rig.ex.handshake.margin
    rig.run_until(phase.t0 + 0.02)  # the release went out
    late = rig.tick(dt=GRIP + 0.05 - 0.02)  # the look and the gate are past: it waited
    (pause,) = events(late, "pause")
    assert pause.info.get("at_gate") and pause.info["waiting_s"] == pytest.approx(0.05, abs=1e-6)
    motion = rig.of(Motion, late)[-1]
    moving = np.flatnonzero(np.abs(np.diff(motion.positions, axis=0)).max(axis=1) > 1e-9)
    assert motion.start + motion.times[moving[0]] >= rig.t + margin - 1e-6


def test_a_phase_planned_behind_a_gate_sends_nothing_the_controller_has(rig):
    """The first phase waits at its release gate; the second is planned meanwhile and starts
    after it: what the controller would get up to the gate is the tail of what it has, so
    nothing goes out (late on a slow link, it would arrive after its own end and be
    refused). Past the gate, the rest goes out, the second phase joined."""
    rig.plan()
    (first,) = rig.of(Motion)
    out = rig.plan()
    assert rig.ex.following is not None and not rig.of(Motion, out)
    release = next(c for c in rig.ex.commands if not c.grasp)
    out = rig.run_until(release.t + 2.0 / RATE)
    (rest,) = rig.of(Motion, out)
    assert rest.start + rest.times[-1] > first.start + first.times[-1]


def test_a_slow_round_trip_gives_the_released_motion_a_longer_lead(rig):
    """The gripper opens in time but its report comes 0.06 s after the command went out (a
    loaded machine, a slow link), before the look: the trajectory released then would reach
    the controller after its own start. The rest of the plan starts that round trip from
    now instead, later than the gate; no pause event: the robot never stood past its gate."""
    phase = started(rig)
    rig.obey = False
    release = next(c for c in rig.ex.commands if not c.grasp)
    rig.run_until(release.t - 0.01)
    out = rig.tick(dt=release.t - rig.t)  # a tick at the command's time: it goes out
    assert release in out
    rig.run_until(release.t + 0.04)
    rig.measured.states[phase.limb] = GripperState.OPEN
    out = rig.tick()
    round_trip = rig.t - release.t
    assert rig.ex.handshake.margin < round_trip < GRIP - rig.ex.handshake.margin
    motion = rig.of(Motion, out)[-1]
    moving = np.flatnonzero(np.abs(np.diff(motion.positions, axis=0)).max(axis=1) > 1e-9)
    assert motion.start + motion.times[moving[0]] >= rig.t + round_trip - 1e-6
    assert not events(out, "pause") and rig.ex.mode is Mode.STEPPING


def test_each_grasp_is_judged_along_its_own_normal(hubrobo):
    """On a 45 deg slope, a support pulled along the slope (tangent to it) is not pulled off
    it, though on the plane the same force would pass the safety fraction: no slowdown."""
    g = np.arange(-0.4, 0.4, 0.005)
    slope = HeightMap(np.tile(g, (len(g), 1)), 0.005, (g[0], g[0]))  # z = x
    pull = -1.0 * np.array([1.0, 0.0, 1.0]) / np.sqrt(2.0)  # N, along the slope, downhill
    assert tension(pull, hubrobo.surface_normal) > 0.7 * 0.9
    for terrain, slowed in ((None, True), (slope, False)):
        rig = Rig(hubrobo, terrain=terrain)
        rig.tick()
        rig.walk_to(1, into=0.6)
        rig.measured.forces["lf"] = pull
        assert bool(events(rig.tick(), "slowdown")) is slowed


def test_a_tension_past_the_safety_fraction_slows_the_rest_and_replans_the_next(rig):
    """During a base move, a support's pull passes the safety fraction: the rest of the
    running phase is stretched (a later end), the next phase (a leg's) is dropped to be
    planned again from the slower motion, and its commands go with it: after the new plan,
    that leg's release is queued once."""
    rig.walk_to(1, into=0.6)
    phase, nxt = rig.ex.current, rig.ex.following
    assert phase.kind == "base" and nxt.kind == "leg"
    pull = 0.8 * 0.9  # N, above 0.7 of the holding force
    rig.measured.forces["lf"] = -pull * rig.robot.surface_normal
    assert tension(rig.measured.forces["lf"], rig.robot.surface_normal) == pytest.approx(pull)
    out = rig.tick()
    (slow,) = events(out, "slowdown")
    assert slow.info["phase"] == phase.index and slow.info["factor"] == 2.0
    assert rig.ex.current.t1 > phase.t1 + 0.5 * slow.info["rest_s"]
    assert rig.ex.following is None and rig.schedule.next_index == nxt.index
    assert rig.of(Motion, out)
    rig.measured.forces["lf"] = np.zeros(3)
    rig.plan()
    releases = [c for c in rig.ex.commands if c.limb == nxt.limb and not c.grasp]
    assert len(releases) == 1 and releases[0].t >= rig.ex.current.t1 - 1e-9
    rig.measured.forces["lf"] = -pull * rig.robot.surface_normal
    assert events(rig.tick(), "slowdown") == []  # once a phase
    rig.measured.forces["lf"] = np.zeros(3)
    rig.walk_to(nxt.index, into=0.6)  # the next phase may slow down again
    support = next(limb for limb in rig.robot.limb_names if limb != nxt.limb)
    rig.measured.forces[support] = -pull * rig.robot.surface_normal
    assert events(rig.tick(), "slowdown")


def test_a_detached_support_holds_at_once(rig):
    phase = started(rig)
    rig.run_until(phase.t0 + 0.5)
    support = next(limb for limb in rig.robot.limb_names if limb != phase.limb)
    rig.measured.states[support] = GripperState.DETACHED
    out = rig.tick()
    assert [e.kind for e in events(out)] == ["hold"] and rig.of(Hold, out)
    assert events(out)[0].info["reason"] == "a support gripper detached"
    assert rig.ex.mode is Mode.HOLDING


def test_stale_joint_states_hold_where_the_plan_has_the_robot_not_where_it_was(rig, hubrobo):
    """The last sample is older than stale_timeout: the hold is not the stale measurement
    (where the robot was long ago) but the plan's configuration now."""
    started(rig)
    away = hubrobo.stance_q()
    away[hubrobo.limbs["lf"].q_idx[0]] += 0.05
    rig.measure(away)
    rig.tick(measure=False)
    out = rig.tick(dt=2.5, measure=False)
    (hold,) = events(out, "hold")
    assert hold.info["reason"] == "joint_states are older than 2 s"
    (point,) = rig.of(Hold, out)
    np.testing.assert_allclose(point.positions,
                               joint_positions(hubrobo, planned_q(rig.ex.current, rig.t)))
    assert not np.allclose(point.positions, joint_positions(hubrobo, away))


def test_a_clock_mismatch_refuses_to_start_with_one_error_event(hubrobo):
    rig = Rig(hubrobo)
    rig.stamp_offset = 5.0  # beyond the 2 s tolerance
    out = rig.tick() + rig.tick()
    (error,) = events(out, "error")
    assert error.info["reason"].startswith("clock mismatch: joint_states are stamped")
    assert rig.ex.mode is Mode.WAITING and rig.ex.next_start() is None
    log = rig.ex.announcement(rig.wall, rig.t, "")
    assert log.level is Level.ERROR and log.text.startswith("not stepping: clock mismatch")
    rig.stamp_offset = 0.0
    rig.tick()
    assert rig.ex.clock_error == "" and rig.ex.next_start() is not None


def test_an_unknown_gripper_state_is_an_error_hold(rig):
    started(rig)
    rig.measured.take_gripper_state("lf", 7)
    out = rig.tick()
    (error,) = events(out, "error")
    assert "gripper lf reports state 7" in error.info["reason"] and rig.of(Hold, out)


def test_a_flagged_plan_holds_with_its_verdict_and_is_never_sent(rig):
    request = rig.ex.next_start()
    phase = rig.schedule.plan_next(request.q, 0.0)
    phase.plan.diagnostics.verdict = PlanVerdict.SINGULAR
    out = rig.take(rig.ex.planned(phase, 1.0, rig.t))
    assert [e.kind for e in events(out)] == ["singularity"]
    assert not rig.of(Motion, out) and rig.ex.mode is Mode.HOLDING
    assert rig.ex.current is None


def test_a_gait_the_robot_cannot_walk_holds_with_the_verdicts_event(rig, hubrobo):
    """A stride out of the leg's reach: the schedule returns the phase flagged unreachable
    (no exception from the planning core); the executive holds before anything moves, with
    a joint_limit event whose reason is the verdict's."""
    rig.ex.schedule = rig.schedule = Schedule(hubrobo, CrawlGait(stride=0.4), "bl", 0.5,
                                              goal_distance=0.02)
    request = rig.ex.next_start()
    phase = rig.schedule.plan_next(request.q, 0.0)
    assert phase.verdict == PlanVerdict.UNREACHABLE and len(phase.plan.t) == 1
    assert any("flagged unreachable" in w for w in phase.warnings)
    out = rig.take(rig.ex.planned(phase, 1.0, rig.t))
    (event,) = events(out)
    assert event.kind == "joint_limit"
    assert event.info["reason"] == (
        "phase 0 (leg lh) is flagged unreachable: t = 0.00 s: swing goal of limb 'lh': "
        "hubrobo limb 'lh': target [0.26, 0.14, -0.1] is out of reach (distance 0.3084 m, "
        "reach 0.0360 to 0.2500 m)")
    # and, for a program, the limb and the world point: lh's contact lifted, a stride on
    lift = CrawlGait().lift * hubrobo.surface_normal
    goal = kinematics.gripper_tasks(hubrobo, hubrobo.stance_q())["lh"] + lift + [0.4, 0, 0]
    assert event.info["limb"] == "lh"
    assert event.info["point"] == pytest.approx(goal.tolist(), abs=1e-6)
    assert not rig.of(Motion, out) and not rig.of(GripperCommand, out)
    assert rig.of(Hold, out) and rig.ex.mode is Mode.HOLDING and rig.ex.current is None


def test_a_shutdown_mid_gait_holds_and_says_so(rig):
    started(rig)
    rig.run_until(rig.ex.current.t0 + 0.5)
    out = rig.take(rig.ex.shutdown(rig.t))
    assert rig.of(Hold, out) and events(out)[0].kind == "hold"
    assert events(out)[0].info["reason"] == "the planner is shutting down"
    assert rig.ex.shutdown(rig.t) == []  # once


def test_an_error_in_the_executive_holds_with_its_first_line(rig, monkeypatch):
    started(rig)

    def broken(now):
        raise RuntimeError("broken\nmore")
    monkeypatch.setattr(rig.ex, "_send_commands", broken)
    out = rig.tick()
    assert events(out)[-1].kind == "error" and events(out)[-1].info["reason"] == "broken"
    assert any(isinstance(a, Log) and "Traceback" in a.text for a in out)


class _Idle:
    """A schedule that plans nothing (the planning thread's own behaviour is under test)."""

    def prepare(self):
        pass

    def close(self):
        pass


def test_an_unexpected_error_in_the_planning_thread_holds_with_an_error(rig):
    """Whatever goes wrong in a planning step (an AssertionError with no message), the thread
    holds the robot and says so, and lives on: it never dies in silence, which would leave
    the robot standing at the end of its phase, still "stepping"."""
    emitted, done = [], threading.Event()

    def emit(actions):
        emitted.extend(actions)
        done.set()
    thread = PlanningThread(rig.ex, _Idle(), threading.Lock(), lambda: rig.t, emit, lambda: "")

    def broken():
        raise AssertionError()
    thread.plan_once = broken
    thread.start()
    try:
        thread.wake()
        assert done.wait(30.0), "the planning thread said nothing"
        assert rig.ex.mode is Mode.HOLDING and rig.ex.problem == "AssertionError"
        assert [e.kind for e in events(emitted)] == ["error"] and thread.alive
    finally:
        thread.stop()
