"""Message <-> plain-array conversions for the RAMP topics (DESIGN.md).

Times are float seconds. Nothing here validates physics: ``joint_trajectory_to_arrays`` only
unpacks (the receiving core checks names, times and values); builders refuse non-finite
numbers so that no NaN is ever published.
"""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Transform, Twist, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import (JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory,
                                 MultiDOFJointTrajectoryPoint)
from visualization_msgs.msg import Marker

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


def base_trajectory(times, positions, quaternions_xyzw, linear, angular, start: float = 0.0,
                    frame: str = WORLD_FRAME) -> MultiDOFJointTrajectory:
    """ramp/base_trajectory: the planned base_link pose and twist (world axes) over time."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = to_time(start)
    msg.header.frame_id = frame
    msg.joint_names = [BASE_FRAME]
    for k, t in enumerate(times):
        pt = MultiDOFJointTrajectoryPoint()
        pt.time_from_start = to_duration(float(t))
        tf, tw = Transform(), Twist()
        tf.translation.x, tf.translation.y, tf.translation.z = _finite(positions[k],
                                                                       "base position")
        (tf.rotation.x, tf.rotation.y, tf.rotation.z,
         tf.rotation.w) = _finite(quaternions_xyzw[k], "base orientation")
        tw.linear.x, tw.linear.y, tw.linear.z = _finite(linear[k], "base linear velocity")
        tw.angular.x, tw.angular.y, tw.angular.z = _finite(angular[k], "base angular velocity")
        pt.transforms.append(tf)
        pt.velocities.append(tw)
        msg.points.append(pt)
    return msg


def base_trajectory_to_arrays(msg: MultiDOFJointTrajectory):
    """-> (times, positions (n, 3), quaternions xyzw (n, 4), linear (n, 3), angular (n, 3))."""
    times = np.array([from_time(p.time_from_start) for p in msg.points])
    tf = [p.transforms[0] for p in msg.points]
    tw = [p.velocities[0] for p in msg.points]
    return (times, np.array([[t.translation.x, t.translation.y, t.translation.z] for t in tf]),
            np.array([[t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w] for t in tf]),
            np.array([[v.linear.x, v.linear.y, v.linear.z] for v in tw]),
            np.array([[v.angular.x, v.angular.y, v.angular.z] for v in tw]))


def _marker(ns: str, marker_id: int, kind: int, rgba, t: float, frame: str) -> Marker:
    m = Marker()
    m.header.stamp = to_time(t)
    m.header.frame_id = frame
    m.ns, m.id, m.type, m.action = ns, int(marker_id), kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color.r, m.color.g, m.color.b, m.color.a = (float(c) for c in rgba)
    return m


def _points(values, what: str) -> list[Point]:
    return [Point(x=p[0], y=p[1], z=p[2]) for p in
            np.asarray(_finite(values, what)).reshape(-1, 3)]


def line_marker(ns: str, marker_id: int, points, rgba, t: float, width: float = 0.003,
                frame: str = WORLD_FRAME) -> Marker:
    """A LINE_STRIP through ``points`` (n, 3): a planned swing or base path."""
    m = _marker(ns, marker_id, Marker.LINE_STRIP, rgba, t, frame)
    m.scale.x = float(width)
    m.points = _points(points, f"{ns} path")
    return m


def points_marker(ns: str, marker_id: int, points, rgba, t: float, size: float = 0.01,
                  frame: str = WORLD_FRAME) -> Marker:
    """A SPHERE_LIST at ``points`` (n, 3): contact points."""
    m = _marker(ns, marker_id, Marker.SPHERE_LIST, rgba, t, frame)
    m.scale.x = m.scale.y = m.scale.z = float(size)
    m.points = _points(points, f"{ns} points")
    return m


def arrow_marker(ns: str, marker_id: int, start, vector, rgba, t: float,
                 frame: str = WORLD_FRAME) -> Marker:
    """An ARROW from ``start`` along ``vector`` (a reaction force, scaled by the caller)."""
    m = _marker(ns, marker_id, Marker.ARROW, rgba, t, frame)
    m.scale.x, m.scale.y, m.scale.z = 0.004, 0.008, 0.01  # shaft, head diameters; head length
    s = np.asarray(start, dtype=float)
    m.points = _points([s, s + np.asarray(vector, dtype=float)], f"{ns} arrow")
    return m


def diagnostic_status(name: str, level: str, message: str, values: dict,
                      hardware_id: str = "") -> DiagnosticStatus:
    """A DiagnosticStatus; ``level`` is "ok" | "warn" | "error" | "stale"."""
    levels = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN,
              "error": DiagnosticStatus.ERROR, "stale": DiagnosticStatus.STALE}
    if level not in levels:
        raise ValueError(f"diagnostic level must be one of {', '.join(levels)}, not {level!r}")
    st = DiagnosticStatus(name=name, level=levels[level], message=message,
                          hardware_id=hardware_id)
    st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    return st


def diagnostic_array(t: float, statuses) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = to_time(t)
    msg.status = list(statuses)
    return msg


def diagnostic_to_dict(status: DiagnosticStatus) -> dict:
    """-> {"name", "level" ("ok" | ...), "message", "values": {key: value}}."""
    names = {DiagnosticStatus.OK: "ok", DiagnosticStatus.WARN: "warn",
             DiagnosticStatus.ERROR: "error", DiagnosticStatus.STALE: "stale"}
    return {"name": status.name, "level": names.get(status.level, "unknown"),
            "message": status.message, "values": {kv.key: kv.value for kv in status.values}}
