"""A recorded run as time series: what summary.py and report.py read from a bag.

Times are the bag's log times in seconds (the simulation's clock when recorded with
use_sim_time). The run's identity (scenario, robot, method, alpha, wall times) is the bag
metadata's custom_data, written by the recorder.
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from ramp_msgs_py import events, topics
from ramp_msgs_py.enums import GripperState
from ramp_msgs_py.naming import LIMBS, robot_joint_names
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8

from .bag import METADATA, REINDEXED, read_bag
from .messages import Decoder


@dataclass
class Series:
    """Samples at increasing times: ``t`` (n,) and ``values`` (n, ...)."""

    t: np.ndarray
    values: np.ndarray

    def at(self, t: float):
        """The latest sample at or before t, or None."""
        k = bisect.bisect_right(self.t.tolist(), t) - 1
        return None if k < 0 else self.values[k]


@dataclass
class RunData:
    identity: dict
    robot: str
    limbs: tuple[str, ...]
    force: dict[str, Series]  # limb -> (n, 3): the surface's force on the robot, world axes
    moment: dict[str, Series]  # limb -> (n, 3)
    state: dict[str, Series]  # limb -> (n,) GripperState values
    base_position: Series  # (n, 3)
    base_orientation: Series  # (n, 4) quaternion x, y, z, w
    joints: Series  # (n, len(joint_names)) positions, NaN where a sample lacked the joint
    joint_names: tuple[str, ...]
    clock: np.ndarray  # /clock values [s]
    log_span: tuple[float, float]
    events: list[dict] = field(default_factory=list)
    bag_errors: list[str] = field(default_factory=list)  # read around: damage, undecodable
    bag_complete: bool = True  # the recorder finalised the bag (not killed, not disk-full)
    bag_damaged: bool = False  # the file was read up to damage (what follows it is lost)

    def grasping_at(self, limb: str, t: float) -> bool:
        s = self.state[limb].at(t)
        return s is not None and int(s) == GripperState.GRASPING


def _series(samples, width=None) -> Series:
    if not samples:
        shape = (0,) if width is None else (0, width)
        return Series(np.zeros(0), np.zeros(shape))
    t, v = zip(*samples)
    return Series(np.array(t), np.array(v, dtype=float))


def load_run(bag_dir: str | Path) -> RunData:
    """Decode the topics of DESIGN.md from a run's bag."""
    bag_dir = Path(bag_dir)
    meta = yaml.safe_load((bag_dir / METADATA).read_text())["rosbag2_bagfile_information"]
    identity = meta.get("custom_data") or {}
    robot = identity.get("robot", "")
    if robot not in LIMBS:
        raise ValueError(f"{bag_dir}: metadata custom_data names no known robot ({robot!r})")
    contents, stream = read_bag(bag_dir)
    wanted = {}
    for limb in LIMBS[robot]:
        wanted[topics.gripper_wrench(limb)] = ("wrench", limb, WrenchStamped)
        wanted[topics.gripper_state(limb)] = ("state", limb, UInt8)
    wanted[topics.ODOM] = ("odom", None, Odometry)
    wanted[topics.JOINT_STATES] = ("joints", None, JointState)
    wanted[topics.CLOCK.lstrip("/")] = ("clock", None, Clock)
    wanted[topics.EVENTS] = ("events", None, String)
    raw = {k: [] for k in ("pos", "quat", "joints", "clock")}
    per_limb = {k: {limb: [] for limb in LIMBS[robot]} for k in ("force", "moment", "state")}
    joint_names = robot_joint_names(robot)
    column = {n: i for i, n in enumerate(joint_names)}
    evts, first, last = [], None, None
    decode = Decoder()
    for m in stream:
        t = m.log_time_ns * 1e-9
        first = t if first is None else min(first, t)
        last = t if last is None else max(last, t)
        kind = wanted.get(m.topic.lstrip("/"))
        if kind is None:
            continue
        what, limb, cls = kind
        msg = decode(m.topic, m.data, cls)
        if msg is None:
            continue
        if what == "wrench":
            f, q = msg.wrench.force, msg.wrench.torque
            per_limb["force"][limb].append((t, [f.x, f.y, f.z]))
            per_limb["moment"][limb].append((t, [q.x, q.y, q.z]))
        elif what == "state":
            per_limb["state"][limb].append((t, msg.data))
        elif what == "odom":
            p, o = msg.pose.pose.position, msg.pose.pose.orientation
            raw["pos"].append((t, [p.x, p.y, p.z]))
            raw["quat"].append((t, [o.x, o.y, o.z, o.w]))
        elif what == "joints":
            row = np.full(len(joint_names), np.nan)
            for name, value in zip(msg.name, msg.position):
                if name in column:
                    row[column[name]] = value
            raw["joints"].append((t, row))
        elif what == "clock":
            raw["clock"].append(msg.clock.sec + msg.clock.nanosec * 1e-9)
        elif what == "events":
            try:
                evts.append(events.decode(msg.data))
            except ValueError:
                continue  # a malformed event is no figure of the run
    return RunData(
        identity=identity, robot=robot, limbs=LIMBS[robot],
        force={k: _series(v, 3) for k, v in per_limb["force"].items()},
        moment={k: _series(v, 3) for k, v in per_limb["moment"].items()},
        state={k: _series(v) for k, v in per_limb["state"].items()},
        base_position=_series(raw["pos"], 3), base_orientation=_series(raw["quat"], 4),
        joints=_series(raw["joints"], len(joint_names)), joint_names=joint_names,
        clock=np.array(raw["clock"]), log_span=(first or 0.0, last or 0.0),
        events=evts, bag_errors=contents.errors + decode.errors(),
        bag_damaged=bool(contents.errors),
        # other recorders do not say; a reindexed bag was not finalised by its writer
        bag_complete=identity.get("complete") != "false" and REINDEXED not in identity)
