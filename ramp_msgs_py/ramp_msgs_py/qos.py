"""QoS profiles of the RAMP topics."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _reliable(depth: int, durability=DurabilityPolicy.VOLATILE) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


# Streams (joint_states, odom, wrenches, clock): reliable on loopback, a short queue so a slow
# reader sees recent samples rather than a backlog.
STREAM = _reliable(10)
# Commands (trajectories, gripper commands): reliable; none may be lost.
COMMAND = _reliable(10)
# Latched state (gripper state, robot_description): a late joiner gets the last value.
LATCHED = _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)
# Events: a deep queue, since each one matters to the recorder and the runner; transient
# local (as /rosout is), so a monitor that joins late still gets the last 100.
EVENTS = _reliable(100, DurabilityPolicy.TRANSIENT_LOCAL)


def qos_to_dict(profile: QoSProfile) -> dict:
    """A QoS profile as rosbag2 (metadata version 9) writes it in offered_qos_profiles."""
    def duration(d):
        ns = d.nanoseconds
        return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
    return {
        "history": profile.history.name.lower(),
        "depth": profile.depth,
        "reliability": profile.reliability.name.lower(),
        "durability": profile.durability.name.lower(),
        "deadline": duration(profile.deadline),
        "lifespan": duration(profile.lifespan),
        "liveliness": profile.liveliness.name.lower(),
        "liveliness_lease_duration": duration(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def qos_from_dict(d: dict) -> QoSProfile:
    """A publisher profile from a qos_to_dict entry. DDS discovery does not carry history and
    depth (they come back as "unknown" and 0), so those fall back to keep-last 10; durations
    and liveliness are left at their defaults."""
    keep_all = d.get("history") == "keep_all"
    depth = int(d.get("depth", 0)) or 10
    return QoSProfile(history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
                      depth=depth,
                      reliability=ReliabilityPolicy[d.get("reliability", "reliable").upper()],
                      durability=DurabilityPolicy[d.get("durability", "volatile").upper()])


def subscription_for(offered: list[QoSProfile], depth: int = 100) -> QoSProfile:
    """A subscription QoS that matches every offered profile (as rosbag2 adapts it): reliable
    and transient local only if every publisher offers it."""
    reliable = bool(offered) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                    for p in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)
