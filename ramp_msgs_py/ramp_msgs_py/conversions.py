"""Message <-> plain-array conversions for the RAMP topics (DESIGN.md).

Times are float seconds. Nothing here validates physics: ``joint_trajectory_to_arrays`` only
unpacks (the receiving core checks names, times and values); builders refuse non-finite
numbers so that no NaN is ever published.
"""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from . import events
from .naming import BASE_FRAME, WORLD_FRAME


class NonFiniteError(ValueError):
    """A value to publish is NaN or infinite."""


def _finite(values, what: str) -> list[float]:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{what} is not finite: {arr.tolist()}")
    return arr.tolist()


def to_time(t: float) -> Time:
    """Float seconds (>= 0) -> builtin_interfaces/Time."""
    if not math.isfinite(t) or t < 0.0:
        raise NonFiniteError(f"time {t} is not a finite non-negative number")
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_time(msg) -> float:
    """builtin_interfaces/Time or Duration -> float seconds."""
    return msg.sec + msg.nanosec * 1e-9


def to_duration(t: float) -> Duration:
    """Float seconds (finite, >= 0) -> builtin_interfaces/Duration."""
    if not math.isfinite(t) or t < 0.0:
        raise NonFiniteError(f"duration {t} is not a finite non-negative number")
    ns = int(round(t * 1e9))
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def clock(t: float) -> Clock:
    return Clock(clock=to_time(t))


def joint_state(names, position, velocity, effort, t: float) -> JointState:
    msg = JointState()
    msg.header.stamp = to_time(t)
    msg.name = list(names)
    msg.position = _finite(position, "joint position")
    msg.velocity = _finite(velocity, "joint velocity")
    msg.effort = _finite(effort, "joint effort")
    return msg


def joint_state_to_arrays(msg: JointState):
    """-> (names, position, velocity, effort, t)."""
    return (list(msg.name), np.array(msg.position), np.array(msg.velocity),
            np.array(msg.effort), from_time(msg.header.stamp))


def odometry(position, quaternion_xyzw, linear, angular, t: float) -> Odometry:
    """Base pose in ``world``; twist in ``base_link`` (nav_msgs convention)."""
    msg = Odometry()
    msg.header.stamp = to_time(t)
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = BASE_FRAME
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = _finite(position, "base position")
    o.x, o.y, o.z, o.w = _finite(quaternion_xyzw, "base orientation")
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    tl.x, tl.y, tl.z = _finite(linear, "base linear velocity")
    ta.x, ta.y, ta.z = _finite(angular, "base angular velocity")
    return msg


def odometry_to_arrays(msg: Odometry):
    """-> (position, quaternion xyzw, linear, angular, t)."""
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    return (np.array([p.x, p.y, p.z]), np.array([o.x, o.y, o.z, o.w]),
            np.array([tl.x, tl.y, tl.z]), np.array([ta.x, ta.y, ta.z]),
            from_time(msg.header.stamp))


def wrench_stamped(force, moment, t: float, frame: str = WORLD_FRAME) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp = to_time(t)
    msg.header.frame_id = frame
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z = _finite(force, "force")
    m.x, m.y, m.z = _finite(moment, "moment")
    return msg


def wrench_to_arrays(msg: WrenchStamped):
    """-> (force, moment, t)."""
    f, m = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z]), np.array([m.x, m.y, m.z]), from_time(msg.header.stamp)


def joint_trajectory(names, times, positions, velocities=None, start: float = 0.0
                     ) -> JointTrajectory:
    """Build a JointTrajectory (start 0 = now, as joint_trajectory_controller reads it)."""
    msg = JointTrajectory()
    msg.header.stamp = to_time(start)
    msg.joint_names = list(names)
    for k, t in enumerate(times):
        pt = JointTrajectoryPoint()
        pt.time_from_start = to_duration(float(t))
        pt.positions = _finite(positions[k], "trajectory position")
        if velocities is not None:
            pt.velocities = _finite(velocities[k], "trajectory velocity")
        msg.points.append(pt)
    return msg


def joint_trajectory_to_arrays(msg: JointTrajectory):
    """-> (names, times, positions, velocities or None, start). Unpacks only: NaNs and bad
    times pass through for the receiver to reject with a clear message."""
    times = [from_time(p.time_from_start) for p in msg.points]
    positions = [list(p.positions) for p in msg.points]
    has_vel = any(len(p.velocities) for p in msg.points)
    velocities = [list(p.velocities) for p in msg.points] if has_vel else None
    return list(msg.joint_names), times, positions, velocities, from_time(msg.header.stamp)


def event(t: float, kind: str, **info) -> String:
    """ramp/events: one JSON object {"t", "kind", ...} (see events.py)."""
    return String(data=events.encode(kind, t, **info))


def event_from_msg(msg: String) -> dict:
    return events.decode(msg.data)
