"""replay: republish a bag's topics with their recorded timing, and publish /clock.

    ros2 run ramp_bringup_scripts replay BAG_DIR [--rate 2.0] [--loop] [--topics T ...]

Messages go out serialized, as recorded, with each topic's recorded QoS, at their log times
scaled by ``--rate``. /clock carries the bag's time (so nodes with ``use_sim_time`` follow
the replay); the bag's own /clock messages are not republished over it. /tf and /tf_static
go out where tf2_msgs can be imported (a ROS install), else one line says they are skipped.
A truncated or corrupt bag is replayed up to the damage, after a clear error on stderr.
"""
from __future__ import annotations

import argparse
import sys
import time

import rclpy
from ramp_msgs_py.qos import EVENTS as EVENTS_QOS
from ramp_msgs_py.qos import STREAM, qos_from_dict
from ramp_msgs_py.topics import CLOCK, EVENTS
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from .bag import read_bag
from .messages import Decoder, message_class
from .transforms import TF_TYPE


class Replayer(Node):
    """Publishes a bag's messages against the wall clock."""

    def __init__(self, bag_dir: str, rate: float = 1.0, topics: list[str] | None = None,
                 clock_period: float = 0.01):
        super().__init__("ramp_replay")
        if not rate > 0.0:
            raise ValueError(f"rate must be positive, not {rate}")
        self.rate = rate
        self.clock_period = clock_period
        contents, messages = read_bag(bag_dir)
        self.errors = contents.errors
        wanted = {self.resolve_topic_name(t) for t in topics} if topics else None
        self.publishers_, classes = {}, {}
        self.skipped: list[str] = []  # topics of a type this install lacks (no error)
        events = "/" + EVENTS  # under any namespace
        for name, info in contents.topics.items():
            if name == CLOCK or (wanted is not None and name not in wanted):
                continue
            try:
                classes[name] = message_class(info.type)
            except ValueError as exc:
                if info.type == TF_TYPE:  # tf2_msgs: on a ROS install, not from PyPI
                    self.skipped.append(name)
                else:  # a damaged schema: the topic cannot be replayed
                    self.errors.append(f"{name}: {exc}, not replayed")
                continue
            profile = qos_from_dict(info.offered_qos_profiles[0] if info.offered_qos_profiles
                                    else {})  # a new profile each: it is changed below
            if name.endswith(events):  # as the topic is now, whatever an older bag recorded
                profile.durability = EVENTS_QOS.durability
            # a deep history: a reliable subscriber that matches a moment after the replay
            # has started still gets every message (DDS resends what the history holds)
            profile.depth = max(profile.depth, 1000)
            self.publishers_[name] = self.create_publisher(classes[name], name, profile)
        # only what decodes: a subscriber would choke on the rest
        decode = Decoder()
        self.messages = [m for m in messages if m.topic in classes
                         and decode(m.topic, m.data, classes[m.topic]) is not None]
        self.errors += decode.errors()
        self.clock_pub = self.create_publisher(Clock, CLOCK, STREAM)
        self.published = 0

    def wait_for_subscribers(self, timeout: float) -> None:
        """Give late joiners a moment: wait until every topic, /clock included, has a
        subscriber, or timeout. /clock too: a sim-time node whose clock subscription matches
        after the replay has ended never ticks, whatever else it got."""
        deadline = time.monotonic() + timeout
        publishers = [*self.publishers_.values(), self.clock_pub]
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in publishers):
                return
            time.sleep(0.01)

    def play_once(self) -> int:
        """Publish every message at its time; returns how many went out."""
        if not self.messages:
            return 0
        t0_bag = self.messages[0].log_time_ns
        t0_wall = time.monotonic()
        last_clock = None
        count = 0
        for msg in self.messages:
            target = t0_wall + (msg.log_time_ns - t0_bag) / 1e9 / self.rate
            while True:  # publish /clock while waiting, so sim-time nodes keep ticking
                now = time.monotonic()
                bag_now = t0_bag + int((now - t0_wall) * self.rate * 1e9)
                if last_clock is None or now - last_clock >= self.clock_period:
                    self._publish_clock(min(bag_now, msg.log_time_ns))
                    last_clock = now
                if now >= target:
                    break
                time.sleep(min(target - now, self.clock_period))
            self._publish_clock(msg.log_time_ns)
            self.publishers_[msg.topic].publish(msg.data)
            count += 1
        self.published += count
        return count

    def wait_for_delivery(self, timeout: float = 5.0) -> bool:
        """Until every reliable subscriber has acknowledged what went out (or timeout): the
        last messages are still in flight when the replay ends, and die with its node."""
        deadline = time.monotonic() + timeout
        for pub in [*self.publishers_.values(), self.clock_pub]:
            left = max(deadline - time.monotonic(), 0.0)
            if not pub.wait_for_all_acked(Duration(seconds=left)):
                return False
        return True

    def _publish_clock(self, t_ns: int) -> None:
        out = Clock()
        out.clock.sec, out.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
        self.clock_pub.publish(out)


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog="ramp-replay", description=__doc__.splitlines()[0])
    parser.add_argument("bag", help="bag directory (metadata.yaml + .mcap)")
    parser.add_argument("--rate", type=float, default=1.0, help="playback speed factor")
    parser.add_argument("--loop", action="store_true", help="start again at the end")
    parser.add_argument("--topics", nargs="*", default=None, help="replay only these topics")
    parser.add_argument("--wait", type=float, default=2.0,
                        help="seconds to wait for subscribers before playing")
    opts = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    status = 0
    try:
        node = Replayer(opts.bag, opts.rate, opts.topics)
        if node.skipped:
            print(f"ramp-replay: skipping {', '.join(node.skipped)}: {TF_TYPE} cannot be "
                  "imported here (tf2_msgs is not installed); a ROS install replays them",
                  file=sys.stderr)
        for err in node.errors:
            print(f"ramp-replay: {err}", file=sys.stderr)
            status = 3
        node.wait_for_subscribers(opts.wait)
        while True:
            node.play_once()
            if not opts.loop or not node.messages:
                break
        if not node.wait_for_delivery():
            node.get_logger().warning("a subscriber did not acknowledge the last messages")
        node.get_logger().info(f"replayed {node.published} messages")
    except (FileNotFoundError, ValueError, KeyError) as exc:
        print(f"ramp-replay: {exc}", file=sys.stderr)
        status = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # Ctrl-C: rclpy shut the context down under a publish (RCLError)
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    sys.exit(main())
