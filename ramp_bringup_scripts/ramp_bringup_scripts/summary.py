"""summary.json of a run (DESIGN.md), computed from its bag alone.

The bag's metadata carries the run's identity (scenario, robot, method, alpha) and wall times
in ``custom_data`` (written by the recorder); everything else comes from the recorded topics:
gripper wrenches and states, odom, joint_states, /clock and ramp/events. Times are the bag's
log times (the simulation's clock when recorded with use_sim_time).
"""
from __future__ import annotations

import bisect
import math
from pathlib import Path

import numpy as np
import yaml
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from ramp_msgs_py import events, topics
from ramp_msgs_py.enums import GripperState
from ramp_msgs_py.naming import LIMBS
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8

from .bag import METADATA, read_bag

# The walking direction of both robots' scenarios (DESIGN.md: goal ahead along +x).
WALK_DIRECTION = np.array([1.0, 0.0, 0.0])


def _decode(messages, topic, cls):
    return [(m.log_time_ns * 1e-9, deserialize_message(m.data, cls)) for m in messages
            if m.topic == topic]


def run_identity(bag_dir: Path) -> dict:
    meta = yaml.safe_load((Path(bag_dir) / METADATA).read_text())
    return (meta["rosbag2_bagfile_information"].get("custom_data") or {})


def summarize(bag_dir: str | Path) -> dict:
    """The summary dict of the run recorded in ``bag_dir``."""
    bag_dir = Path(bag_dir)
    ident = run_identity(bag_dir)
    robot_name = ident.get("robot", "")
    if robot_name not in LIMBS:
        raise ValueError(f"{bag_dir}: metadata custom_data names no known robot ({robot_name!r})")
    contents, stream = read_bag(bag_dir)
    messages = list(stream)
    by_name = {t.lstrip("/"): t for t in contents.topics}

    def topic(name):
        return by_name.get(name, "/" + name)

    from ramp_planner.robots import load_robot
    robot = load_robot(robot_name)
    normal = robot.surface_normal

    forces, moments, pulls = [], [], []
    for limb in LIMBS[robot_name]:
        states = _decode(messages, topic(topics.gripper_state(limb)), UInt8)
        times = [t for t, _ in states]
        for t, msg in _decode(messages, topic(topics.gripper_wrench(limb)), WrenchStamped):
            k = bisect.bisect_right(times, t) - 1
            if k < 0 or states[k][1].data != GripperState.GRASPING:
                continue
            f, m = msg.wrench.force, msg.wrench.torque
            force = np.array([f.x, f.y, f.z])
            forces.append(float(np.linalg.norm(force)))
            moments.append(float(np.linalg.norm([m.x, m.y, m.z])))
            # the surface pulls the robot towards itself (-normal) when the gripper is in tension
            pulls.append(max(0.0, float(-force @ normal)))

    odom = _decode(messages, topic(topics.ODOM), Odometry)
    distance, attitude = 0.0, 0.0
    if odom:
        p0 = _position(odom[0][1])
        distance = float((_position(odom[-1][1]) - p0) @ WALK_DIRECTION)
        q0 = _quaternion(odom[0][1])
        attitude = max(math.degrees(2.0 * math.acos(min(1.0, abs(float(q0 @ _quaternion(o))))))
                       for _, o in odom)

    min_manip = _min_manipulability(robot, _decode(messages, topic(topics.JOINT_STATES),
                                                   JointState))
    clock = _decode(messages, topic(topics.CLOCK), Clock)
    clock_s = [c.clock.sec + c.clock.nanosec * 1e-9 for _, c in clock]
    log_s = [m.log_time_ns * 1e-9 for m in messages]
    sim_time = (max(clock_s) - min(clock_s)) if clock_s else \
        ((max(log_s) - min(log_s)) if log_s else 0.0)

    evts = []
    for _, msg in _decode(messages, topic(topics.EVENTS), String):
        try:
            evts.append(events.decode(msg.data))
        except ValueError:
            continue  # a malformed event is not a figure of the run
    outcome = next((events.OUTCOMES[e["kind"]] for e in evts if e["kind"] in events.OUTCOMES),
                   "timeout")
    detachments = [{"t": e["t"], "limb": e.get("limb"), "pull_N": e.get("pull_N")}
                   for e in evts if e["kind"] == "detached"]
    solves = [float(e["lrst_solve_ms"]) for e in evts
              if e["kind"] == "phase_start" and e.get("lrst_solve_ms") is not None]

    wall = ident.get("wall_start_ns"), ident.get("wall_end_ns")
    return {
        "scenario": ident.get("scenario"),
        "robot": robot_name,
        "method": ident.get("method"),
        "alpha": float(ident["alpha"]) if ident.get("alpha") not in (None, "") else None,
        "outcome": outcome,
        "sim_time_s": sim_time,
        "wall_time_s": (int(wall[1]) - int(wall[0])) * 1e-9 if all(wall) else None,
        "distance_advanced_m": distance,
        "max_grf_N": max(forces, default=0.0),
        "mean_grf_N": float(np.mean(forces)) if forces else 0.0,
        "max_grm_Nm": max(moments, default=0.0),
        "mean_grm_Nm": float(np.mean(moments)) if moments else 0.0,
        "max_pull_N": max(pulls, default=0.0),
        "max_base_attitude_deg": attitude,
        "min_manipulability": min_manip,
        "detachments": detachments,
        "lrst_solve_ms": ({"median": float(np.median(solves)), "max": max(solves)}
                          if solves else None),
        "bag_errors": contents.errors,
    }


def _position(o: Odometry) -> np.ndarray:
    p = o.pose.pose.position
    return np.array([p.x, p.y, p.z])


def _quaternion(o: Odometry) -> np.ndarray:
    q = o.pose.pose.orientation
    v = np.array([q.x, q.y, q.z, q.w])
    return v / np.linalg.norm(v)


def _min_manipulability(robot, joint_states) -> float | None:
    """Smallest manipulability of any limb over the recorded joint states. J_m's singular
    values do not depend on the base pose (a rotation of its rows), so the joints suffice."""
    from ramp_planner.kinematics import manipulability
    if not joint_states:
        return None
    q = robot.stance_q()
    data = robot.new_data()
    index = {name: int(i) for limb in robot.limbs.values()
             for name, i in zip(limb.joint_names, limb.q_idx)}
    best = math.inf
    seen = set()
    for _, js in joint_states:
        for name, value in zip(js.name, js.position):
            if name in index and math.isfinite(value):
                q[index[name]] = value
                seen.add(name)
        if len(seen) == len(index):
            best = min(best, min(manipulability(robot, q, limb, data) for limb in robot.limbs))
    return None if best == math.inf else float(best)
