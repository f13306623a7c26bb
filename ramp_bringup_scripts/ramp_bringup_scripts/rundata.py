"""A recorded run as time series: what summary.py and report.py read from a bag.

Times are the bag's log times in seconds (the simulation's clock when recorded with
use_sim_time). The run's identity (scenario, robot, method, alpha, wall times) is the bag
metadata's custom_data, written by the recorder.

The robot is rebuilt from the bag alone: the description's YAML and SRDF texts in custom_data
(``robot_description_yaml``, ``robot_description_srdf``, which ``record --robot`` writes) and
the URDF the simulator published on ``/robot_description``. A bag without those texts (an
older one) names a built-in robot, loaded from the install.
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
from ramp_msgs_py.naming import BASE_FRAME
from ramp_planner.description import (Description, DescriptionError, builtin_names,
                                      load_description)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8

from .bag import METADATA, REINDEXED, read_bag
from .messages import Decoder
from .transforms import TF_TYPE, TfBuffer, TfCodec, synthesised

# custom_data keys of the robot's description (beside ``robot``, its name)
YAML_KEY, SRDF_KEY = "robot_description_yaml", "robot_description_srdf"
SOURCE_KEY = "robot_source"  # where the recorder read the description (information only)


def description_metadata(description: Description) -> dict[str, str]:
    """The custom_data entries that let a bag's reader rebuild ``description`` (with the URDF
    on /robot_description)."""
    return {"robot": description.name, SOURCE_KEY: description.source,
            YAML_KEY: description.yaml_text, SRDF_KEY: description.srdf_xml}


def bag_description(bag_dir: Path, identity: dict, urdf_xml: str | None) -> Description:
    """The robot of a bag: from its metadata's texts and its URDF, else the built-in it
    names. ValueError says what the bag lacks."""
    name = identity.get("robot", "")
    if YAML_KEY not in identity and SRDF_KEY not in identity:
        if not name:
            raise ValueError(f"{bag_dir}: metadata custom_data names no known robot ({name!r})")
        if name not in builtin_names():  # a path is not the bag's: it names a built-in
            raise ValueError(f"{bag_dir}: metadata custom_data names no known robot and "
                             f"carries no description: {name!r} is no built-in "
                             f"({', '.join(builtin_names())})")
        return load_description(name)
    missing = [k for k in (YAML_KEY, SRDF_KEY) if not identity.get(k)]
    if missing or urdf_xml is None:
        raise ValueError(f"{bag_dir}: cannot rebuild robot {name!r}: the bag lacks "
                         + ", ".join([f"custom_data {k}" for k in missing]
                                     + (["a /robot_description message (its URDF)"]
                                        if urdf_xml is None else [])))
    try:
        return Description.from_texts(identity[YAML_KEY], identity[SRDF_KEY], urdf_xml,
                                      f"{bag_dir} (its metadata and /robot_description)")
    except DescriptionError as exc:
        raise ValueError(f"{bag_dir}: its robot description: {exc}") from None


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
    robot: str  # the description's name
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
    description: Description | None = None  # the robot, rebuilt from the bag (bag_description)
    robot_model: object = None  # its ramp_planner.robots.Robot
    terrain: object = None  # its ramp_planner.terrain's, from custom_data ``terrain`` (flat)
    # the bag's /tf and /tf_static (an older bag's computed as the recorder would), by
    # their messages' log times (the time axis of every series here)
    tf: TfBuffer = field(default_factory=TfBuffer)

    def grasping_at(self, limb: str, t: float) -> bool:
        s = self.state[limb].at(t)
        return s is not None and int(s) == GripperState.GRASPING

    def grasp_normals(self, limb: str) -> Series:
        """The surface normal of each of ``limb``'s grasps (the simulator's ``grasped``
        events, at their points), from its time on: what its pull is judged along."""
        from ramp_planner.ground import surface_for
        surface = surface_for(self.robot_model, self.terrain)
        grasps = [(float(e["t"]), e["point"]) for e in self.events
                  if e["kind"] == "grasped" and e.get("limb") == limb and "point" in e]
        if not grasps:
            return Series(np.zeros(0), np.zeros((0, 3)))
        t, points = zip(*grasps)
        return Series(np.array(t), surface.normal(np.array(points, dtype=float)))


def _series(samples, width=None) -> Series:
    if not samples:
        shape = (0,) if width is None else (0, width)
        return Series(np.zeros(0), np.zeros(shape))
    t, v = zip(*samples)
    return Series(np.array(t), np.array(v, dtype=float))


def load_run(bag_dir: str | Path) -> RunData:
    """Decode the topics of DESIGN.md from a run's bag, and rebuild its robot."""
    bag_dir = Path(bag_dir)
    meta = yaml.safe_load((bag_dir / METADATA).read_text())["rosbag2_bagfile_information"]
    identity = meta.get("custom_data") or {}
    if not identity.get("robot") and YAML_KEY not in identity:
        raise ValueError(f"{bag_dir}: metadata custom_data names no known robot "
                         f"({identity.get('robot', '')!r})")
    contents, stream = read_bag(bag_dir)
    raw = _Raw()
    decode = Decoder()
    for m in stream:
        raw.take(m, decode)
    description = bag_description(bag_dir, identity, raw.urdf)
    robot = _robot(bag_dir, description)
    limbs, joint_names = robot.limb_names, robot.joint_names
    column = {n: i for i, n in enumerate(joint_names)}
    rows = []
    for t, names, positions in raw.joints:
        row = np.full(len(joint_names), np.nan)
        for name, value in zip(names, positions):
            if name in column:
                row[column[name]] = value
        rows.append((t, row))
    per_limb = {k: {limb: raw.per_limb[k].get(limb, []) for limb in limbs}
                for k in ("force", "moment", "state")}
    first, last = raw.span
    tf, tf_errors = _transforms(raw, description.urdf_xml)
    return RunData(
        identity=identity, robot=description.name, limbs=limbs,
        force={k: _series(v, 3) for k, v in per_limb["force"].items()},
        moment={k: _series(v, 3) for k, v in per_limb["moment"].items()},
        state={k: _series(v) for k, v in per_limb["state"].items()},
        base_position=_series(raw.pos, 3), base_orientation=_series(raw.quat, 4),
        joints=_series(rows, len(joint_names)), joint_names=joint_names,
        clock=np.array(raw.clock), log_span=(first or 0.0, last or 0.0),
        events=raw.events, bag_errors=contents.errors + decode.errors() + tf_errors,
        bag_damaged=bool(contents.errors),
        # other recorders do not say; a reindexed bag was not finalised by its writer
        bag_complete=identity.get("complete") != "false" and REINDEXED not in identity,
        description=description, robot_model=robot, terrain=_terrain(bag_dir, identity),
        tf=tf)


def _reaches_world(tf: TfBuffer, raw: "_Raw") -> bool:
    """Whether the bag's transforms place the base in the world by its last joint state."""
    if not tf or not raw.joints:
        return False
    return tf.lookup(BASE_FRAME, int(round(raw.joints[-1][0] * 1e9))) is not None


def _transforms(raw: "_Raw", urdf_xml: str) -> tuple[TfBuffer, list[str]]:
    """The bag's transforms, or (none recorded) those its robot's URDF (the bag's, or the
    built-in's it names), odom and joint states give."""
    tf, codec, failed = TfBuffer(), TfCodec(), 0
    for static, t_ns, data in raw.tf:
        try:
            for _, transform in codec.decode(data):
                tf.add(transform, t_ns, static)
        except Exception:  # noqa: BLE001 - bad CDR: mcap_ros2 raises what it meets
            failed += 1
    errors = [f"/tf: {failed} message(s) that do not decode as {TF_TYPE}, skipped"] \
        if failed else []
    if not _reaches_world(tf, raw):  # none, or no odom's (another node's /tf): ours
        ns = 1_000_000_000
        odom = [(int(round(t * ns)), p, q) for (t, p), (_, q) in zip(raw.pos, raw.quat)]
        joints = [(int(round(t * ns)), names, pos) for t, names, pos in raw.joints]
        tf = synthesised(urdf_xml, odom, joints)
    return tf, errors


def _terrain(bag_dir: Path, identity: dict):
    from ramp_planner.terrain import TerrainError, load_terrain
    try:
        return load_terrain(identity.get("terrain") or None)
    except TerrainError as exc:
        raise ValueError(f"{bag_dir}: its terrain: {exc}") from None


def _robot(bag_dir: Path, description: Description):
    from ramp_planner.robots import load_robot
    try:
        return load_robot(description)
    except DescriptionError as exc:  # a ModelError: the URDF does not fit the SRDF and YAML
        raise ValueError(f"{bag_dir}: cannot rebuild its robot: {exc}") from None


_FIXED = {topics.ODOM: ("odom", Odometry), topics.JOINT_STATES: ("joints", JointState),
          topics.CLOCK.lstrip("/"): ("clock", Clock), topics.EVENTS: ("events", String),
          topics.ROBOT_DESCRIPTION: ("description", String)}


def _gripper_topic(topic: str) -> tuple[str, str] | None:
    """(limb, "wrench" | "state") of a gripper topic of DESIGN.md, else None."""
    parts = topic.split("/")
    if len(parts) == 3 and parts[0] == "grippers" and parts[2] in ("wrench", "state"):
        return parts[1], parts[2]
    return None


@dataclass
class _Raw:
    """What one pass over a bag collects, before the robot is known: every gripper's topics
    (the robot's limbs are kept afterwards), joint states by name, the last URDF."""

    per_limb: dict = field(default_factory=lambda: {"force": {}, "moment": {}, "state": {}})
    pos: list = field(default_factory=list)
    quat: list = field(default_factory=list)
    joints: list = field(default_factory=list)  # (t, names, positions)
    clock: list = field(default_factory=list)
    events: list = field(default_factory=list)
    urdf: str | None = None
    tf: list = field(default_factory=list)  # (static, log time ns, CDR) of /tf, /tf_static
    span: list = field(default_factory=lambda: [None, None])

    def take(self, m, decode: Decoder) -> None:
        t = m.log_time_ns * 1e-9
        first, last = self.span
        self.span = [t if first is None else min(first, t), t if last is None else max(last, t)]
        topic = m.topic.lstrip("/")
        gripper = _gripper_topic(topic)
        if gripper is not None:
            limb, what = gripper
            msg = decode(m.topic, m.data, WrenchStamped if what == "wrench" else UInt8)
            if msg is None:
                return
            if what == "wrench":
                f, q = msg.wrench.force, msg.wrench.torque
                self.per_limb["force"].setdefault(limb, []).append((t, [f.x, f.y, f.z]))
                self.per_limb["moment"].setdefault(limb, []).append((t, [q.x, q.y, q.z]))
            else:
                self.per_limb["state"].setdefault(limb, []).append((t, msg.data))
            return
        if topic in ("tf", "tf_static"):
            self.tf.append((topic == "tf_static", m.log_time_ns, m.data))
            return
        if topic not in _FIXED:
            return
        what, cls = _FIXED[topic]
        msg = decode(m.topic, m.data, cls)
        if msg is None:
            return
        if what == "odom":
            p, o = msg.pose.pose.position, msg.pose.pose.orientation
            self.pos.append((t, [p.x, p.y, p.z]))
            self.quat.append((t, [o.x, o.y, o.z, o.w]))
        elif what == "joints":
            self.joints.append((t, list(msg.name), list(msg.position)))
        elif what == "clock":
            self.clock.append(msg.clock.sec + msg.clock.nanosec * 1e-9)
        elif what == "description":
            self.urdf = msg.data
        elif what == "events":
            try:
                self.events.append(events.decode(msg.data))
            except ValueError:
                pass  # a malformed event is no figure of the run
