"""Transforms for bags: TfRecorder turns a run's serialized robot_description, odom and
joint_states into serialized /tf_static and /tf messages (transforms.py's), for the recorder
live and for ``bag tf``, which writes an existing bag again with them:

    ros2 run ramp_bringup_scripts bag tf BAG --out NEW_BAG

The new bag holds every message of the old one (same topics, QoS, log times and metadata
custom_data, plus ``tf_added_from``) and the transforms; the old bag is not touched. A bag
that has /tf already, or no URDF on /robot_description, is refused with the reason.
"""
from __future__ import annotations

import os
from collections import deque
from pathlib import Path

import yaml
from nav_msgs.msg import Odometry
from ramp_msgs_py import qos
from ramp_msgs_py.qos import qos_to_dict
from ramp_msgs_py.topics import JOINT_STATES, ODOM, ROBOT_DESCRIPTION
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from .bag import METADATA, BagContents, BagWriter, TopicInfo, declare_topics, read_bag
from .transforms import TF_STATIC_TOPIC, TF_TOPIC, TF_TYPE, TfCodec, TfSynth

TF_ADDED = "tf_added_from"  # custom_data key of a bag written by ``bag tf``: its source


class TfRecorder:
    """Serialized robot_description, odom and joint_states in, serialized /tf_static (once
    per URDF) and /tf messages out, stamped as the joint states. The base's transform is
    the odom of the joint state's own stamp: the simulator publishes both at each tick, but
    the two topics arrive independently, so joint states wait in order for their odom. One
    whose odom cannot come any more (a later odom came, or MAX_WAITING joint states wait)
    goes with the latest odom stamped before it; one stamped before every odom there is
    (the recorder's odom subscription matched after its joint states'), with the first
    odom, the nearest base pose known, if that comes within MAX_WAITING joint states (else
    without the base). A message that does not decode is skipped (the bag keeps it as it
    came)."""

    # Joint states held for their odom: a second of the simulator's 100 Hz ticks, far
    # more than DDS reorders two topics on loopback, bounded so a run without odom flows.
    MAX_WAITING = 100

    def __init__(self, urdf_xml: str | None, roles: dict[str, str]):
        self.roles = roles  # topic name -> its DESIGN.md name
        self.with_odom = ODOM in roles.values()  # else joint states never wait
        self.codec = TfCodec()
        self.synth = TfSynth(urdf_xml) if urdf_xml else None
        self.static_sent = False
        self.odoms: dict[int, tuple] = {}  # stamp -> (position, quaternion xyzw), recent
        self.waiting: deque[tuple[int, list, list]] = deque()  # joint states, by arrival

    def take(self, topic: str, data: bytes) -> list[tuple[str, bytes]]:
        role = self.roles.get(topic)
        if role is None:
            return []
        try:
            if role == ROBOT_DESCRIPTION:
                urdf = deserialize_message(data, String).data
                if self.synth is None or urdf != self.synth.urdf_xml:
                    self.synth, self.static_sent = TfSynth(urdf), False
                return []
            if self.synth is None:
                return []
            if role == ODOM:
                msg = deserialize_message(data, Odometry)
                p, o = msg.pose.pose.position, msg.pose.pose.orientation
                self.odoms[_stamp(msg)] = ((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
                while len(self.odoms) > 2 * self.MAX_WAITING:
                    del self.odoms[min(self.odoms)]
                return self._drain()
            msg = deserialize_message(data, JointState)
        except Exception:  # noqa: BLE001 - undecodable CDR or an unparsable URDF: none
            return []
        self.waiting.append((_stamp(msg), list(msg.name), list(msg.position)))
        return self._drain()

    def flush(self) -> list[tuple[str, bytes]]:
        """The transforms of the joint states still waiting for their odom (the run's end)."""
        if self.synth is None:
            return []
        return self._drain(everything=True)

    def _drain(self, everything: bool = False) -> list[tuple[str, bytes]]:
        """Sends the waiting joint states, oldest first, while the front one's odom is known
        or cannot come any more."""
        out = []
        newest = max(self.odoms, default=None)
        while self.waiting:
            stamp = self.waiting[0][0]
            if stamp not in self.odoms and not (
                    everything or not self.with_odom or len(self.waiting) > self.MAX_WAITING
                    or (newest is not None and newest > stamp)):
                break
            before = [s for s in self.odoms if s <= stamp]
            if self.odoms:  # (none before it: the first odom's)
                self.synth.odom(*self.odoms[max(before) if before else min(self.odoms)])
            out += self._send(*self.waiting.popleft())
        return out

    def _send(self, stamp: int, names: list, positions: list) -> list[tuple[str, bytes]]:
        out = []
        if not self.static_sent:
            self.static_sent = True
            fixed = self.synth.tree.fixed()
            if fixed:
                out.append((TF_STATIC_TOPIC, self.codec.encode(fixed, stamp)))
        moving = self.synth.joint_state(names, positions)
        if moving:
            out.append((TF_TOPIC, self.codec.encode(moving, stamp)))
        return out


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def write_tf(writer: BagWriter, tf: TfRecorder, topic: str, t_ns: int, data: bytes) -> None:
    """One of TfRecorder's messages into a bag, its channel declared on first use."""
    if topic not in writer.topics:
        writer.add_topic(tf_topic_info(topic), tf.codec.schema)
    writer.write(topic, t_ns, data)


def tf_topic_info(topic: str) -> TopicInfo:
    """The /tf or /tf_static channel as robot_state_publisher offers it."""
    profile = qos.LATCHED if topic == TF_STATIC_TOPIC else qos.STREAM
    return TopicInfo(topic, TF_TYPE, [qos_to_dict(profile)])


def _roles(contents: BagContents) -> dict[str, str]:
    """The bag's robot_description, odom and joint_states topics (under any namespace)."""
    names = {ROBOT_DESCRIPTION, ODOM, JOINT_STATES}
    return {topic: topic.rsplit("/", 1)[-1] for topic in contents.topics
            if topic.rsplit("/", 1)[-1] in names}


def add_transforms(source: str | os.PathLike, out: str | os.PathLike) -> BagContents:
    """``source`` written again to ``out`` with /tf and /tf_static (module doc). Returns what
    reading the source met (its damage); ValueError where it cannot be done."""
    source = Path(source)
    contents, messages = read_bag(source)
    if TF_TOPIC in contents.topics:
        raise ValueError(f"{source} has {TF_TOPIC} already")
    roles = _roles(contents)
    if ROBOT_DESCRIPTION not in roles.values():
        raise ValueError(f"{source} has no {ROBOT_DESCRIPTION} topic: no URDF to compute "
                         "transforms from")
    custom = {}
    if (source / METADATA).is_file():
        info = yaml.safe_load((source / METADATA).read_text())["rosbag2_bagfile_information"]
        custom = dict(info.get("custom_data") or {})
    custom.pop("complete", None)  # the writer's own flag, written anew
    custom[TF_ADDED] = str(source)
    # every message in log-time order: the URDF and odom reach the transforms before the
    # joint states that need them, as they reached the recorder
    messages = list(messages)
    tf = TfRecorder(None, roles)
    with BagWriter(out, custom_data=custom) as writer:
        declare_topics(writer, contents)
        for m in messages:
            writer.write(m.topic, m.log_time_ns, m.data, m.publish_time_ns)
            for topic, data in tf.take(m.topic, m.data):
                write_tf(writer, tf, topic, m.log_time_ns, data)
        for topic, data in tf.flush():
            write_tf(writer, tf, topic, messages[-1].log_time_ns, data)
    if TF_TOPIC not in writer.topics:
        raise ValueError(f"{source}: no joint state after the URDF, no transforms written "
                         f"({out} holds the copy)")
    return contents
