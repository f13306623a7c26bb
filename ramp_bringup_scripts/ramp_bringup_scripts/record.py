"""record: topics to a rosbag2-compatible MCAP bag, from the serialized messages.

    ros2 run ramp_bringup_scripts record --out DIR [--topics T ...] [--robot NAME|YAML]
        [--no-tf] [--ros-args -p use_sim_time:=true]

Subscribes raw (no decode, no re-encode) to every topic it discovers (or the ones named),
with a QoS adapted to the publishers' offered profiles, which it stores in the channel
metadata. Log times come from the node's clock, so with ``use_sim_time`` a bag carries the
simulation's time (what arrives before the first /clock is written at that clock's first
reading). SIGINT or SIGTERM finalises the bag; after a SIGKILL the completed chunks
still read (see bag.py). With ``--robot`` (a built-in's name or a description's YAML) it
subscribes to that robot's topics of DESIGN.md from the start and writes its description into
the metadata's custom_data (rundata.description_metadata), so that the bag, with the URDF
on ``/robot_description``, rebuilds the robot without the install that recorded it.

It also writes ``/tf`` and ``/tf_static``, computed from the URDF on ``/robot_description``
(or ``--robot``'s), ``odom`` and ``joint_states`` as robot_state_publisher would
(transforms.py), so that Foxglove, Lichtblick and RViz show the robot; not with ``--no-tf``,
nor where another node publishes ``/tf``.
"""
from __future__ import annotations

import argparse
import sys
import time
from functools import partial

import rclpy
from ramp_msgs_py import qos
from ramp_msgs_py.node_process import run_node
from ramp_msgs_py.qos import qos_to_dict, subscription_for
from ramp_msgs_py.topics import JOINT_STATES, ODOM, ROBOT_DESCRIPTION, design_topics
from ramp_msgs_py.schemas import message_definition
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from .bag import BagWriter, TopicInfo
from .messages import message_class
from .tf_bag import TfRecorder, write_tf
from .transforms import TF_TOPIC

# Topics every ROS node carries, recorded only when asked for by name.
_NOISE = ("/rosout", "/parameter_events")
# messages held for the first /clock on simulation time (a few seconds of a robot's streams)
MAX_BEFORE_CLOCK = 10000
# Messages a subscription queues while the node's thread is busy (a chunk compressed and
# written, about once a second): ten seconds of a 100 Hz stream. With the design's 10, the
# recorder on a loaded machine lost 0.05 to 0.25 s of every stream about once a second.
RECORD_DEPTH = 1000


class Recorder(Node):
    """Discovers topics and writes every message it receives to a BagWriter."""

    def __init__(self, writer: BagWriter, topics: list[str] | None = None,
                 discovery_period: float = 0.1, expected: dict | None = None,
                 urdf_xml: str | None = None, tf: bool = True):
        super().__init__("ramp_recorder")
        self.writer = writer
        self.urdf_xml = urdf_xml  # the robot's URDF, written at stop if nobody published one
        self.failure = ""  # why it stopped writing (a full disk): run_node exits 1
        self.wanted = {self.resolve_topic_name(t) for t in topics} if topics else None
        # /tf and /tf_static computed from the robot's own topics (transforms.py), unless
        # asked not to, not named in --topics, or published by another node
        self.tf = tf and (self.wanted is None or TF_TOPIC in self.wanted)
        self.tf_external = False
        self._tf = TfRecorder(urdf_xml, {self.resolve_topic_name(t): t for t in
                                         (ROBOT_DESCRIPTION, JOINT_STATES, ODOM)})
        self._recording: dict[str, object] = {}
        self._types: dict[str, str] = {}
        # On simulation time the clock reads 0 until its first /clock: what comes before
        # (the robot's topics, whose subscriptions matched first) waits for it and is written
        # at that time, in order, not at 0 (a replay would play it, then pause for the
        # seconds to the first tick: a planner fed by it saw its joint states go stale)
        self._before_clock: list[tuple[str, bytes]] = []
        self._sim_time = bool(self.get_parameter("use_sim_time").value)
        # Topics known in advance (name -> (type, QoS profile)) are subscribed to at once, so
        # that nothing a node publishes right after it starts is missed by discovery.
        for name, (type_name, profile) in (expected or {}).items():
            self._subscribe(self.resolve_topic_name(name), type_name, profile)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        # Wall-clock timers: discovery and chunk flushes go on when sim time stands still.
        self.create_timer(discovery_period, self.discover, clock=wall)
        self.create_timer(1.0, self._flush, clock=wall)
        self.discover()

    def discover(self) -> None:
        if self.tf and not self.tf_external and self.get_publishers_info_by_topic(TF_TOPIC):
            self.tf_external = True  # robot_state_publisher's or a robot's own: theirs
            self.get_logger().info(f"{TF_TOPIC} has a publisher: not computing transforms")
        for name, types in self.get_topic_names_and_types():
            if name in self._recording:
                continue
            if self.wanted is not None and name not in self.wanted:
                continue
            if self.wanted is None and name in _NOISE:
                continue
            publishers = self.get_publishers_info_by_topic(name)
            if not publishers:
                continue
            type_name = types[0]
            try:  # a type we cannot import or describe cannot be recorded
                message_class(type_name)
                message_definition(type_name)
            except (ImportError, AttributeError, ValueError) as exc:
                self.get_logger().warning(f"not recording {name} ({type_name}): {exc}",
                                          once=True)
                continue
            self._subscribe(name, type_name,
                            subscription_for([p.qos_profile for p in publishers]))

    def _subscribe(self, name: str, type_name: str, profile) -> None:
        self._types[name] = type_name
        # a deep queue of its own, whatever the design's or the publishers' depth
        profile = QoSProfile(history=HistoryPolicy.KEEP_LAST,
                             depth=max(profile.depth, RECORD_DEPTH),
                             reliability=profile.reliability, durability=profile.durability)
        self._recording[name] = self.create_subscription(
            message_class(type_name), name, partial(self._on_message, name), profile, raw=True)
        self.get_logger().info(f"recording {name} [{type_name}]")

    def _on_message(self, topic: str, data: bytes) -> None:
        if self.failure:
            return
        try:
            if topic not in self.writer.topics:  # its channel, with the offered QoS
                publishers = self.get_publishers_info_by_topic(topic)
                self.writer.add_topic(TopicInfo(
                    topic, self._types[topic], [qos_to_dict(p.qos_profile) for p in publishers],
                    str(publishers[0].topic_type_hash) if publishers else ""),
                    message_definition(self._types[topic]))
            now = self.get_clock().now().nanoseconds
            if now == 0 and self._sim_time:
                self._before_clock.append((topic, data))
                if len(self._before_clock) >= MAX_BEFORE_CLOCK:  # no simulator: as they are
                    self.get_logger().warning("use_sim_time is true and no /clock has come: "
                                              "recording at time 0", once=True)
                    self._write_before_clock(0)
                return
            self._write_before_clock(now)
            self._write(topic, now, data)
        except OSError as exc:
            self._failed(exc)

    def _write_before_clock(self, now: int) -> None:
        """The messages held for the first /clock, in order, at log time ``now``."""
        for topic, data in self._before_clock:
            self._write(topic, now, data)
        self._before_clock.clear()

    def _write(self, topic: str, now: int, data: bytes) -> None:
        """One message into the bag at log time ``now``, and the transforms it completes."""
        self.writer.write(topic, now, data)
        if self.tf and not self.tf_external:
            for tf_topic, tf_data in self._tf.take(topic, data):
                write_tf(self.writer, self._tf, tf_topic, now, tf_data)

    def _flush(self) -> None:
        if not self.writer.closed and not self.failure:
            try:
                self.writer.flush()
            except OSError as exc:
                self._failed(exc)

    def _failed(self, exc: OSError) -> None:
        """The disk is full (or gone): stop writing; run_node ends the node with code 1. The
        chunks already flushed stay readable (``bag reindex`` makes the rest a whole bag)."""
        self.failure = f"cannot write the bag {self.writer.dir}: {exc}"  # the path, the errno
        self.get_logger().error(self.failure)

    def _write_description(self) -> None:
        """The robot's URDF on /robot_description, if no message came on it (the simulator
        died first): the bag must rebuild its robot (rundata.py) whatever happened."""
        name = self.resolve_topic_name(ROBOT_DESCRIPTION)
        if (self.urdf_xml is None or name in self.writer.topics or self.failure
                or (self.wanted is not None and name not in self.wanted)):
            return
        type_name = "std_msgs/msg/String"
        self.writer.add_topic(TopicInfo(name, type_name, [qos_to_dict(qos.LATCHED)]),
                              message_definition(type_name))
        self.writer.write(name, self.get_clock().now().nanoseconds,
                          serialize_message(String(data=self.urdf_xml)))
        self.writer.custom_data["robot_description_by"] = "recorder"  # nobody published it
        self.get_logger().info(f"no message on {name}: wrote the robot's URDF there")

    def stop(self) -> None:
        """Finalise the bag (run_node calls it on SIGINT or SIGTERM, the context still up)."""
        self.writer.custom_data["wall_end_ns"] = str(time.time_ns())
        try:
            self._write_before_clock(0)  # no /clock ever came: at 0, as they were
            if self.tf and not self.tf_external and not self.failure:
                for topic, data in self._tf.flush():  # the last joint state's
                    write_tf(self.writer, self._tf, topic, self.get_clock().now().nanoseconds,
                             data)
            self._write_description()
            self.writer.close()
        except OSError as exc:  # what is on the disk stays; say why the end is missing
            if not self.failure:
                self._failed(exc)
            return
        self.get_logger().info(f"bag {self.writer.dir}: {self.writer.message_count} messages")

    @property
    def recorded_topics(self) -> list[str]:
        return list(self._recording)


def _key_value(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise ValueError(f"--meta takes KEY=VALUE, not {text!r}")
    return key, value


def _description(robot: str):
    from ramp_planner.description import DescriptionError, load_description
    try:
        return load_description(robot)
    except (DescriptionError, OSError) as exc:
        raise ValueError(f"--robot {robot}: {exc}") from None


def _robot_metadata(description, custom: dict[str, str]) -> dict[str, str]:
    """The description's custom_data entries; ValueError if --meta gave one otherwise."""
    from .rundata import description_metadata
    entries = description_metadata(description)
    clash = sorted(k for k in entries if k in custom and custom[k] != entries[k])
    if clash:
        raise ValueError(f"--meta {', '.join(clash)} contradicts --robot {description.source}")
    return entries


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog="ramp-record", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="bag directory to create")
    parser.add_argument("--topics", nargs="*", default=None, help="record only these topics")
    parser.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd")
    parser.add_argument("--chunk-size", type=int, default=1 << 20, help="bytes")
    parser.add_argument("--robot", default=None, metavar="NAME|YAML",
                        help="a built-in robot or a description's YAML: subscribe to its "
                        "DESIGN.md topics from the start, its description in the metadata")
    parser.add_argument("--meta", nargs="*", default=[], metavar="KEY=VALUE",
                        help="entries for metadata.yaml's custom_data (the run's identity)")
    parser.add_argument("--no-tf", action="store_true",
                        help="do not compute /tf and /tf_static from the robot's topics")
    opts = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    try:
        custom = dict(_key_value(kv) for kv in opts.meta)
        description = _description(opts.robot) if opts.robot else None
        if description is not None:
            custom.update(_robot_metadata(description, custom))
        custom["wall_start_ns"] = str(time.time_ns())
        writer = BagWriter(opts.out, chunk_size=opts.chunk_size, compression=opts.compression,
                           custom_data=custom)
    except (FileExistsError, ValueError, OSError) as exc:
        print(f"ramp-record: {exc}", file=sys.stderr)
        return 2
    expected = None
    if description is not None:
        expected = {n: (t, getattr(qos, p))
                    for n, (t, p) in design_topics(description.limb_names).items()}
    try:
        urdf = description.urdf_xml if description is not None else None
        return run_node(lambda: Recorder(writer, opts.topics, expected=expected, urdf_xml=urdf,
                                         tf=not opts.no_tf), "ramp-record", argv)
    finally:
        if not writer.closed:  # the node was never built (its stop() closes it)
            writer.custom_data["wall_end_ns"] = str(time.time_ns())
            try:
                writer.close()
            except OSError:  # said by the node; what is on the disk stays
                pass


if __name__ == "__main__":
    sys.exit(main())
