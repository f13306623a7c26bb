"""Checks of the planner's measured inputs against its own clock (ROS-free).

A controller follows a trajectory stamped with its absolute start in the planner's clock, so
the robot's stamps and the planner's clock must be one clock: simulation time (``/clock``,
``use_sim_time`` true) or wall time. Mixed, the simulator waits decades for a trajectory's
start while the gripper commands go out on the planner's schedule.
"""
from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass

from ramp_msgs_py.enums import GripperState


NO_CLOCK = ("waiting for /clock: use_sim_time is true but no /clock has arrived; start the "
            "simulator (it publishes /clock), or set use_sim_time:=false for a robot that "
            "stamps wall time")


class StampStatus(enum.Enum):
    OK = "ok"
    NO_CLOCK = "no_clock"  # use_sim_time, and no /clock has arrived yet (the clock reads 0)
    OFF_CLOCK = "off_clock"  # further from the planner's clock than the tolerance
    BACKWARDS = "backwards"  # older than the sample before it


@dataclass(frozen=True)
class StampVerdict:
    status: StampStatus
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.status is StampStatus.OK


def check_stamp(stamp: float, now: float, tolerance: float, use_sim_time: bool,
                clock_published: Callable[[], bool]) -> StampVerdict:
    """A joint-state stamp (s) against the planner's clock ``now`` (s). ``clock_published()``:
    whether something publishes /clock (a simulator owns time); a graph query, asked only on
    a mismatch."""
    if use_sim_time and now == 0.0:
        return StampVerdict(StampStatus.NO_CLOCK, NO_CLOCK)
    if abs(stamp - now) <= tolerance:
        return StampVerdict(StampStatus.OK)
    clock = "simulation" if use_sim_time else "wall"
    if not use_sim_time and clock_published():
        fix = "a simulator publishes /clock: start the planner with -p use_sim_time:=true"
    elif use_sim_time:
        fix = ("the robot does not stamp the /clock time: set use_sim_time:=false if it "
               "stamps wall time")
    else:
        fix = ("the robot's stamps and the planner's clock must be one clock: "
               "use_sim_time:=true if the robot runs on /clock")
    return StampVerdict(StampStatus.OFF_CLOCK,
                        f"clock mismatch: joint_states are stamped {stamp:.3f} s, "
                        f"{stamp - now:+.3f} s from the planner's {clock} clock ({now:.3f} s); "
                        + fix)


def check_order(stamp: float, previous: float | None) -> StampVerdict:
    """A joint-state stamp against the one before it: time never runs backwards."""
    if previous is not None and stamp < previous:
        return StampVerdict(StampStatus.BACKWARDS,
                            f"joint_states stamp {stamp:.3f} s is older than the one before "
                            f"it ({previous:.3f} s)")
    return StampVerdict(StampStatus.OK)


def gripper_state(value: int) -> GripperState | None:
    """A grippers/<limb>/state value; None for one that is none of 0 open, 1 grasping,
    2 detached (treated as not grasping, and an error)."""
    try:
        return GripperState(value)
    except ValueError:
        return None
