"""The executive (ROS-free): runs the planned phases on the robot, tick by tick.

Each tick takes the time and what was measured (measurements.py) and returns what to do, as
a list of actions in the order they must go out: a motion for the controller (the rest of the
running phase joined to the next one, up to the next gate), gripper commands, events, a hold,
log lines. The executive keeps the mode (waiting, stepping, holding, done), the running and
following phases, the queue of gripper commands, the gripper handshake (handshake.py) and
the reactions to the support grippers' tension (reaction.py):

- a gripper command goes out at its time; a limb moves on only once its gripper reports what
  it was told. The controller is given motion up to the next such gate only (the end of the
  gripper's standstill); a gripper still not done a margin before it pauses the rest of the
  plan a grip_time at a time, up to ``gripper_timeout``, then holds;
- a support tension past the safety fraction slows the rest of the running phase by
  ``slowdown`` (schedule.slow_rest) and has the next phase planned again;
- a detached support, a flagged plan, stale or inconsistent inputs, or an error hold the
  robot where it is (hold.py), with an event saying why.

The phases themselves are planned elsewhere (planning.py): ``next_start`` says from which
configuration, ``planned`` takes the result. Not thread-safe: its caller holds one lock over
each call.
"""
from __future__ import annotations

import dataclasses
import enum
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple, Union

import numpy as np
from ramp_msgs_py.enums import GripperState

from .commands import GripperCommand
from .diagnostics import PlanVerdict
from .ground import surface_for
from .handshake import Gate, Handshake, grip_margin
from .hold import hold_configuration, hold_point
from .inputs import NO_CLOCK, StampStatus, check_stamp
from .kinematics import gripper_placements
from .measurements import Measurements
from .reaction import GripperReading, ReactionMonitor, Verdict
from .robots import Robot
from .schedule import (DT, Phase, pause_rest, slow_rest, slowed_time, start_of_next, stitch,
                       stitch_base)

SLOWDOWN_BLEND = 0.2  # s of plan time over which a slowdown eases in (schedule.slowed_time)
LEAD = 0.1  # s between placing a phase and its earliest start: the controller needs it ahead
HOLD_S = 0.1  # s in which a hold brings the joints to where they were measured
GATE_EPS = 1e-6  # s: a cut this much before a gate falls inside the standstill before it
ANNOUNCE_EVERY_S = 5.0  # wall s between the log lines of a wait that goes on
# the events a flagged plan's verdict raises (a target out of reach: a limit of the limb too)
FLAG_EVENTS = {PlanVerdict.SINGULAR: "singularity", PlanVerdict.JOINT_LIMIT: "joint_limit",
               PlanVerdict.UNREACHABLE: "joint_limit", PlanVerdict.NO_FOOTHOLD: "no_foothold"}


class Mode(enum.Enum):
    WAITING = "waiting"  # for inputs, the first plan, subscribers, the clock
    STEPPING = "stepping"
    HOLDING = "holding"  # for good: a hold was sent
    DONE = "done"  # the goal is reached


class Level(enum.Enum):
    DEBUG = "debug"
    INFO = "info"
    WARNING = "warning"
    ERROR = "error"


@dataclass(frozen=True)
class Log:
    level: Level
    text: str


@dataclass(frozen=True)
class Event:
    """One ramp/events entry (ramp_msgs_py.events: its kinds and fields)."""

    t: float
    kind: str
    info: Mapping[str, object] = dataclasses.field(default_factory=dict)


class BasePath(NamedTuple):
    """The planned base motion over a motion's samples (schedule.stitch_base)."""

    times: np.ndarray
    positions: np.ndarray  # world, (n, 3)
    quaternions: np.ndarray  # x, y, z, w, (n, 4)
    linear: np.ndarray  # world, (n, 3)
    angular: np.ndarray  # world, (n, 3)


@dataclass(frozen=True)
class Motion:
    """What the controller is to do from ``start`` on (times from it): it replaces whatever
    the controller had left."""

    start: float
    joint_names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray  # the last one zero
    base: BasePath
    swing_paths: tuple[np.ndarray, ...]  # each leg phase's gripper path, world, (n, 3)


@dataclass(frozen=True)
class Hold:
    """Stay at these joint positions (every joint, in the robot's order), from now on."""

    joint_names: tuple[str, ...]
    positions: np.ndarray


Action = Union[Motion, GripperCommand, Event, Hold, Log]


@dataclass(frozen=True)
class Tunables:
    """What may change while the executive runs (each act at once)."""

    monitor: ReactionMonitor
    slowdown: float  # time stretch of the rest of a phase on caution
    stale_timeout: float  # wall s: older joint_states hold; the stamp tolerance too
    gripper_timeout: float  # s after grip_time before a gripper that has not reported holds


class StartRequest(NamedTuple):
    """Plan the next phase from ``q``: the first one (from the measured state) or the one
    after the running phase (from the state predicted where it ends)."""

    q: np.ndarray
    first: bool


def handshake_for(grip_time: float, rate: float) -> Handshake | None:
    """The gripper handshake of a gait whose grippers take ``grip_time`` s, for a loop at
    ``rate`` Hz; None with no grip time (no standstill to wait in). ValueError unless
    grip_time is whole steps of the plans (a gate is the end of a standstill, which the plan
    makes whole steps long)."""
    if abs(grip_time / DT - round(grip_time / DT)) > 1e-6:
        raise ValueError(f"grip_time = {grip_time:g} s: it must be a multiple of the plans' "
                         f"step, {DT:g} s")
    return Handshake(grip_time, grip_margin(rate, grip_time)) if grip_time > 0 else None


def first_line(exc: BaseException) -> str:
    """An exception's first line, for an event's reason."""
    return (str(exc).splitlines() or [type(exc).__name__])[0]


class Executive:
    def __init__(self, robot: Robot, schedule, tunables: Tunables, *, start_delay: float,
                 handshake: Handshake | None, use_sim_time: bool,
                 clock_published: Callable[[], bool], terrain=None):
        """``schedule``: schedule.Schedule or worker.RemoteSchedule (its ``done``, ``base0``
        and ``next_index``); ``handshake`` None when the gait has no grip time (no
        standstill to wait in); ``clock_published()``: whether something publishes /clock
        (asked only on a clock mismatch); ``terrain``: the ground (None: flat), whose normal
        at each grasp is the direction its pull is judged along."""
        self.robot, self.schedule, self.tunables = robot, schedule, tunables
        self.start_delay, self.handshake = start_delay, handshake
        self.use_sim_time, self.clock_published = use_sim_time, clock_published
        self.surface = surface_for(robot, terrain)
        self._grasp_normals: dict[str, np.ndarray] = {}  # by limb, while it grasps
        self.mode = Mode.WAITING
        self.current: Phase | None = None
        self.following: Phase | None = None
        self.commands: list[GripperCommand] = []  # queued, absolute times, in time order
        self.problem = ""  # what it waits for, or why it holds
        self.clock_error = ""  # why the stamps and the clock disagree (refused to step)
        self.slowed = False  # the running phase is slowed already
        self.plan_times_ms: list[float] = []
        self._published_gate: Gate | None = None  # where the motion last sent ends
        self._sent: Motion | None = None  # the motion last sent
        self._measured: tuple[np.ndarray | None, float] = (None, 0.0)  # (q, its time)
        self._grasping: list[str] = []
        # the last configuration that passed the checks, and the receipt of its sample
        self._good: tuple[np.ndarray | None, float | None] = (None, None)
        self._latest_received: float | None = None
        self._said = ("", 0.0)  # the last wait logged, and when (wall s)
        self._out: list[Action] = []

    # --- what the caller asks ------------------------------------------------------------
    @property
    def active(self) -> bool:
        return self.mode in (Mode.WAITING, Mode.STEPPING)

    @property
    def needs_plan(self) -> bool:
        return self.active and (self.current is None
                                or (self.following is None and not self.schedule.done))

    @property
    def measured_q(self) -> np.ndarray | None:
        """The configuration of the last tick that passed every check."""
        return self._measured[0]

    def tick(self, now: float, wall: float, measured: Measurements) -> list[Action]:
        """One turn of the loop at the planner's time ``now`` (wall: monotonic s): send the
        gripper commands that are due, run the handshake and the reaction monitor, release
        the motion past a gate, move on to the next phase. An exception of any kind holds the
        robot with an error (a bug: the traceback is logged)."""
        self._out = []
        if not self.active:
            return []
        try:
            self._step(now, wall, measured)
        except Exception as exc:  # noqa: BLE001 (a bug: say where, hold)
            self._log(Level.ERROR, traceback.format_exc())
            self._hold(now, first_line(exc), "error")
        return self._out

    def next_start(self) -> StartRequest | None:
        """Where to plan the next phase from, if one is needed and a state was measured."""
        q, stamp = self._measured
        if not self.needs_plan or q is None:
            return None
        if self.current is None:
            return StartRequest(q, True)
        return StartRequest(start_of_next(self.robot, self.current, q, stamp, self._grasping),
                            False)

    def planned(self, phase: Phase, plan_ms: float, now: float) -> list[Action]:
        """A phase planned from ``next_start``: place and send it, or hold if it is
        flagged. Dropped if the robot was held (or reached its goal) while it planned."""
        self._out = []
        self.plan_times_ms.append(plan_ms)
        for warning in phase.warnings:
            self._log(Level.WARNING, warning)
        if phase.verdict is not PlanVerdict.OK:
            failure = phase.plan.diagnostics.failure
            named = {} if failure is None else {  # the limb and point it names, for a program
                "limb": failure.limb, "point": None if failure.point is None else
                [round(v, 6) for v in failure.point]}
            self._hold(now, f"phase {phase.index} ({phase.name}) is flagged {phase.verdict}: "
                            f"{phase.reason}", FLAG_EVENTS.get(phase.verdict, "hold"), **named)
            return self._out
        if not self.active:
            return self._out
        if self.current is None:
            self.current = self._place(phase, now + self.start_delay, now)
            self.mode = Mode.STEPPING
        else:  # planning takes time: never start in the past
            self.following = self._place(phase, max(self.current.t1, now + LEAD), now)
        self._publish(now)
        return self._out

    def fail(self, now: float, reason: str) -> list[Action]:
        """The planning failed (an error of the planning process, or a bug): hold."""
        self._out = []
        self._hold(now, reason, "error")
        return self._out

    def shutdown(self, now: float) -> list[Action]:
        """The planner is going: stop a stepping robot where it is (the controller's
        trajectory runs a phase ahead, and nobody would send that phase's gripper commands:
        a leg would lift with its gripper still closed)."""
        self._out = []
        if self.mode is Mode.STEPPING and self._send_hold(now):
            self.mode = Mode.HOLDING
            self._log(Level.WARNING, "shutting down: holding the measured joints")
            self._event(now, "hold", reason="the planner is shutting down")
        return self._out

    def set_tunables(self, tunables: Tunables) -> None:
        self.tunables = tunables

    def set_terrain(self, terrain) -> None:
        """A new ground (a perception's): the grasps' normals are taken again from it."""
        self.surface = surface_for(self.robot, terrain)
        self._grasp_normals.clear()

    def announcement(self, wall: float, clock_now: float, planning_status: str) -> Log | None:
        """What it waits for (or why it refuses to start), to be logged when that changes
        and every ANNOUNCE_EVERY_S while it goes on; None if there is nothing to say now."""
        if self.mode is not Mode.WAITING:
            return None
        text = self.clock_error or self.problem or planning_status
        if self.use_sim_time and clock_now == 0.0:  # the loop does not even tick
            text = NO_CLOCK
        key = "clock" if self.clock_error else text
        last, at = self._said
        if not text or (key == last and wall - at < ANNOUNCE_EVERY_S):
            return None
        self._said = (key, wall)
        if self.clock_error:
            return Log(Level.ERROR, f"not stepping: {text}")
        if key == last:
            return Log(Level.WARNING, f"still {text}")
        return Log(Level.INFO, text)

    # --- the loop ------------------------------------------------------------------------------
    def _step(self, now: float, wall: float, measured: Measurements) -> None:
        joints = measured.joints
        self._latest_received = joints.received if joints is not None else None
        if measured.error:
            self._hold(now, measured.error, "error")
            return
        stale = self.tunables.stale_timeout
        if joints is not None and wall - joints.received > stale:
            self._good = (self._good[0], None)  # where the robot was long ago: not the hold
            self._hold(now, f"joint_states are older than {stale:g} s", "hold")
            return
        q = self._configuration(measured)
        if q is None:
            if self.mode is Mode.STEPPING:
                self._hold(now, self.problem, "hold")
            return
        if not self._on_clock(now, joints):
            return
        self._good = (q, joints.received)
        self.problem = ""
        self._grasping = measured.grasping()
        self._note_grasps(q)
        self._send_commands(now)
        if self._await_grippers(now, measured) or self._watch_reactions(now, measured):
            return
        self._release_gate(now)
        self._measured = (q, now)
        if self.current is None or now < self.current.t1:
            return
        if self.following is None and self.schedule.done:
            self.mode = Mode.DONE
            advance = float(measured.base.position[0] - self.schedule.base0.translation[0])
            self._event(now, "goal_reached", distance_m=round(advance, 6))
        elif self.following is not None:
            self.current, self.following, self.slowed = self.following, None, False

    def _configuration(self, measured: Measurements) -> np.ndarray | None:
        missing = measured.missing()
        if missing:
            self.problem = f"waiting for {', '.join(missing)}"
            return None
        try:
            return measured.configuration(self.robot)
        except ValueError as exc:
            self.problem = f"bad measured state: {exc}"
            return None

    def _on_clock(self, now: float, joints) -> bool:
        """The latest joint_states' stamp against the planner's clock when it came
        (inputs.check_stamp; a sample that ages is the stale check's); False if the planner
        must not step: it waits for /clock, refuses to start on a clock mismatch (an ERROR
        event; the announcement repeats it), or holds if it was stepping."""
        verdict = check_stamp(joints.stamp, joints.clock, self.tunables.stale_timeout,
                              self.use_sim_time, self.clock_published)
        if verdict.ok:
            self.clock_error = ""
            return True
        if self.mode is Mode.STEPPING:
            self._hold(now, verdict.reason, "error")
        elif verdict.status is StampStatus.NO_CLOCK:
            self.problem = verdict.reason
        else:
            if not self.clock_error:
                self._event(now, "error", reason=verdict.reason)
            self.clock_error = self.problem = verdict.reason
        return False

    def _place(self, phase: Phase, t0: float, now: float) -> Phase:
        """The phase at its start time, its gripper commands queued, announced."""
        phase = phase.shifted(t0)
        # ramp_qp: the lowest fraction it applied in the phase (below alpha where limits bind)
        applied = [a.alpha for a in phase.plan.diagnostics.alpha_applied]
        lrst_ms = phase.lrst_solve_ms
        self._event(now, "phase_start", phase=phase.index, what=phase.kind, limb=phase.limb,
                    t0=round(phase.t0, 6), plan_ms=round(self.plan_times_ms[-1], 3),
                    lrst_solve_ms=None if lrst_ms is None else round(lrst_ms, 3),
                    lrst_solver=phase.lrst_solver, lrst_status=phase.lrst_status,
                    alpha_applied=round(min(applied), 4) if applied else None)
        self._log(Level.INFO,
                  f"phase {phase.index} ({phase.name}) planned in {self.plan_times_ms[-1]:.0f} "
                  f"ms" + ("" if lrst_ms is None else
                           f", LRST {lrst_ms:.0f} ms ({phase.lrst_status})")
                  + (f", alpha applied down to {min(applied):.2f}" if applied else "")
                  + f"; starts at t = {phase.t0:.2f} s, lasts {phase.duration:.2f} s")
        self.commands = sorted(self.commands + phase.commands)
        return phase

    # --- the motion sent -----------------------------------------------------------------------
    def _gate(self) -> Gate | None:
        """The next gate not yet passed (handshake.Handshake.gate), or None."""
        if self.handshake is None:
            return None
        return self.handshake.gate((c.t, c.limb) for c in self.commands)

    def _publish(self, now: float) -> None:
        """The rest of the running phase and the next one, timed from now, up to the next
        gate (the controller holds there until its gripper reports: _release_gate sends the
        rest). Stamped with its absolute start, not 0 ("on receipt"): a controller that gets
        it late drops what is already past and stays in step with the gripper commands."""
        gate = self._gate()
        self._published_gate = gate
        if (self.following or self.current).t1 <= now + 1e-9:
            return  # all of it is past: the controller holds the end
        until = None if gate is None else gate.t
        times, pos, vel = stitch(self.current, self.following, now, until)
        if not len(times):  # it waits at the gate already, where the last one ended
            return
        base = BasePath(*stitch_base(self.robot, self.current, self.following, now, until))
        data = self.robot.new_data()
        paths = tuple(
            np.array([gripper_placements(self.robot, q, data)[phase.limb].translation
                      for q in phase.plan.q])
            for phase in (self.current, self.following)
            if phase is not None and phase.kind == "leg")
        motion = Motion(now, tuple(self.current.plan.joint_names), times, pos, vel, base, paths)
        if not self._repeats_sent(motion):
            self._sent = motion
            self._out.append(motion)

    def _repeats_sent(self, motion: Motion) -> bool:
        """Whether the controller has this motion already: the tail of the last one sent (a
        phase planned while the robot waits at a gate adds nothing before the gate). Sent
        again, it could only arrive after its own end on a slow link, which a controller
        refuses as an error (joint_trajectory_controller does)."""
        last, n = self._sent, len(motion.times)
        if last is None or n > len(last.times):
            return False
        return (np.allclose(motion.start + motion.times, last.start + last.times[-n:],
                            rtol=0.0, atol=1e-6)
                and np.allclose(motion.positions, last.positions[-n:], rtol=0.0, atol=1e-9)
                and np.allclose(motion.velocities, last.velocities[-n:], rtol=0.0, atol=1e-9))

    def _send_commands(self, now: float) -> None:
        """The gripper commands that are due, but none of those after a gate whose gripper
        has not yet reported: they belong to the motion that waits there (and move with it)."""
        waiting = None if self.handshake is None else self.handshake.gate(())
        while self.commands and self.commands[0].t <= now and (
                waiting is None or self.commands[0].t < waiting.t - GATE_EPS):
            command = self.commands.pop(0)
            self._out.append(command)
            self._log(Level.DEBUG, f"gripper {command.limb}: {command.verb} "
                                   f"(due at {command.t:.3f} s)")
            if self.handshake is not None:
                self.handshake.sent(command.limb, command.t, command.grasp, now)

    def _await_grippers(self, now: float, measured: Measurements) -> bool:
        """The gripper handshake (handshake.py): while a gripper has not done what it was
        told when its limb should move, the rest of the plan waits where it is, a grip_time at
        a time, up to gripper_timeout; then, or if the limb is moving already, the robot
        holds. True if it now holds."""
        if self.handshake is None:
            return False
        reported = {limb: {GripperState.GRASPING: True, GripperState.OPEN: False}.get(st)
                    for limb, st in measured.states.items()}
        timeout = self.tunables.gripper_timeout
        timed_out, overdue = self.handshake.check(now, reported, timeout)
        if timed_out is not None:
            self._hold(now, f"gripper {timed_out.limb} did not {timed_out.verb} within "
                            f"{timeout:g} s of when it should have", "error")
            return True
        if not overdue:
            return False
        first, grip_time = overdue[0], self.handshake.grip_time
        gate = self._gate()  # the robot goes no further: a late tick finds it waiting there
        at = now if gate is None else min(now, gate.t - GATE_EPS)
        # the controller's motion ends at this gate already, at rest: it stays there, and a
        # new trajectory would only race the standstill (one that arrives after its own end
        # is refused, as joint_trajectory_controller refuses it)
        standing = gate is not None and gate == self._published_gate
        held = self._pause(now, at, grip_time, send=not standing)  # one pause holds every limb
        if held is None:  # the limb is moving already: stop everything, say why
            self._hold(now, f"gripper {first.limb} did not {first.verb} before its limb moved",
                       "error")
            return True
        if held:
            self._event(now, "pause", limb=first.limb, verb=first.verb,
                        delay_s=round(grip_time, 6), waiting_s=round(first.waiting_s, 6))
            self._log(Level.WARNING,
                      f"pause: gripper {first.limb} does not yet report "
                      f"{'grasping' if first.verb == 'grasp' else 'open'}; the plan waits "
                      f"{grip_time:g} s more ({first.waiting_s:.2f} s so far)")
        return False

    def _release_gate(self, now: float) -> None:
        """When the gate the controller's motion ends at has passed (its gripper reported),
        send the motion on to the next one. If the robot already waits at it (the report, or
        the planner, came late, or the way to the controller is slow), the rest of the plan
        starts a lead from now (Handshake.lead) instead of in the past: if it stood there, a
        ``pause`` event, the lateness its cost."""
        gate, old = self._gate(), self._published_gate
        if self.current is None or gate == old:
            return
        if old is not None and (gate is None or gate.t > old.t):
            late = now + self.handshake.lead() - old.t  # the controller needs it a lead ahead
            if late > 0 and self._pause(now, old.t - GATE_EPS, late):
                if now > old.t:  # it stood at the gate: say so (a shorter shift is unseen)
                    self._event(now, "pause", limb=old.limb, delay_s=round(late, 6),
                                waiting_s=round(now - old.t, 6), at_gate=True)
                    self._log(Level.WARNING,
                              f"pause: the robot waited {now - old.t:.3f} s at gripper "
                              f"{old.limb}'s gate (a late command or report); the rest of "
                              "the plan starts later")
                return  # _pause published
        self._publish(now)

    def _pause(self, now: float, at: float, delay: float, send: bool = True) -> bool | None:
        """Hold the rest of the running phase (and the next one) after time ``at`` (now, or
        the gate the robot waits at) for delay s, and send the motion (unless not ``send``:
        the controller already stands where the pause holds). False if nothing is left to
        hold back (the gait's last grasp, its phase over); None if the robot is not standing
        still at ``at`` (a pause would stop it mid-motion)."""
        cur = self.current
        if cur is None or (self.following is None and cur.t1 <= at + 1e-3):
            return False
        if at <= cur.t0 + GATE_EPS:  # placed, not yet started: all of it later
            self.current = cur.shifted(cur.t0 + delay)
        else:
            offset = cur.plan.t[0] - cur.t0  # absolute time -> the plan's time
            cut = at + offset
            k = int(np.searchsorted(cur.plan.t, cut, side="right"))
            near = cur.plan.v[max(k - 1, 0):k + 1]
            if k < len(cur.plan.t) and np.abs(near).max(initial=0.0) > 1e-9:
                return None
            self.current = dataclasses.replace(cur, plan=pause_rest(cur.plan, cut, delay))
        if self.following is not None:
            self.following = self.following.shifted(self.following.t0 + delay)
        self.commands = [c._replace(t=c.t + delay) if c.t > at else c for c in self.commands]
        if self.handshake is not None:
            self.handshake.postpone(at, delay)
        if send:
            self._publish(now)
        else:
            self._published_gate = self._gate()  # the same standstill, later
        return True

    def _note_grasps(self, q: np.ndarray) -> None:
        """The surface normal at each new grasp (where its gripper is measured), kept while
        it grasps."""
        held = set(self._grasping)
        for limb in set(self._grasp_normals) - held:
            del self._grasp_normals[limb]
        new = [limb for limb in self._grasping if limb not in self._grasp_normals]
        if new:
            at = gripper_placements(self.robot, q)
            normals = self.surface.normal(np.array([at[limb].translation for limb in new]))
            self._grasp_normals.update(zip(new, normals))

    def _watch_reactions(self, now: float, measured: Measurements) -> bool:
        """React to the support grippers' tension; True if the robot is now held."""
        swing = self.current.limb if self.current is not None else None
        support = {limb for limb in self.robot.limb_names if limb != swing}
        readings = [GripperReading(limb, now, measured.forces.get(limb, np.zeros(3)),
                                   measured.states.get(limb) is GripperState.GRASPING,
                                   measured.states.get(limb) is GripperState.DETACHED,
                                   self._grasp_normals.get(limb))
                    for limb in self.robot.limb_names]
        verdict = self.tunables.monitor.verdict(readings, support)
        if verdict is Verdict.DETACHED:
            self._hold(now, "a support gripper detached", "hold")
            return True
        gate = self._published_gate
        if (verdict is Verdict.CAUTION and not self.slowed and self.current is not None
                and now < self.current.t1 and (gate is None or now < gate.t)):
            self.slowed = True
            self._stretch(now)
        return False

    def _stretch(self, now: float) -> None:
        """Slow the rest of the running phase by ``slowdown``; plan the next one again."""
        cur, factor = self.current, self.tunables.slowdown
        t1_before = cur.t1
        rest = t1_before - now
        offset = cur.plan.t[0] - cur.t0  # absolute time -> the plan's time
        cut = now + offset
        blend = min(SLOWDOWN_BLEND, rest)
        self.current = dataclasses.replace(cur, plan=slow_rest(cur.plan, cut, factor, blend))
        # commands of the running phase stretch with it; the next phase is planned again,
        # from the state the slower motion leaves (its commands go with it: those queued for
        # it now, its release at t1 among them, would go out twice)
        theirs = set(self.following.commands) if self.following is not None else set()
        self.commands = [
            c._replace(t=float(slowed_time(c.t + offset, cut, factor, blend)) - offset)
            if now < c.t <= t1_before + 1e-9 else c
            for c in self.commands if c.t <= t1_before + 1e-9 and c not in theirs]
        if self.following is not None:
            self.schedule.next_index = self.following.index
            self.following = None
        self._event(now, "slowdown", phase=cur.index, factor=factor, rest_s=round(rest, 6),
                    blend_s=round(blend, 6))
        self._log(Level.WARNING,
                  f"slowdown: a support gripper's tension passed "
                  f"{self.tunables.monitor.safety_fraction:.0%} of the holding force; the "
                  f"rest of phase {cur.index} ({rest:.2f} s) runs {factor:g}x slower")
        self._publish(now)

    # --- holding -------------------------------------------------------------------------------
    def _hold(self, now: float, reason: str, kind: str, **info) -> None:
        """Stop stepping for good: hold the measured joints, say why (event ``kind``, with
        ``info``)."""
        if self.mode is Mode.HOLDING:
            return
        self.mode, self.problem = Mode.HOLDING, reason
        self._send_hold(now)
        self._event(now, kind, reason=reason, **info)
        self._log(Level.ERROR, f"holding: {reason}")

    def _send_hold(self, now: float) -> bool:
        """A hold that replaces whatever the controller still had to do, built from a
        configuration the planner trusts (hold.hold_configuration), whatever the latest
        joint_states held. False if it has none (nothing measured, nothing planned)."""
        q_good, received = self._good
        latest = received is not None and received == self._latest_received
        q = hold_configuration(q_good, latest, self.current, now)
        if q is None:
            return False
        self._out.append(Hold(*hold_point(self.robot, q)))
        self._sent = None  # the controller holds: nothing of a motion is left to repeat
        return True

    def _event(self, now: float, kind: str, **info) -> None:
        self._out.append(Event(now, kind, info))

    def _log(self, level: Level, text: str) -> None:
        self._out.append(Log(level, text))
