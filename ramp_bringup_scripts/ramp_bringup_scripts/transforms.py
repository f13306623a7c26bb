"""A run's transforms, as robot_state_publisher gives them (DESIGN.md, "Transforms in bags"):
``world`` -> ``base_link`` from odom and one parent-link -> child-link transform per movable
URDF joint from the joint states, on ``/tf``, stamped as the joint states; the fixed joints'
on ``/tf_static``. Pinocchio computes them from the URDF on ``/robot_description``: a link's
transform from its parent is the parent's placement inverted times the child's, after
forward kinematics of the URDF's joints (no root joint: odom places the base).

ROS-free: TFMessage (tf2_msgs, not installable here) is encoded and decoded as CDR by
mcap_ros2's dynamic codec from its ros2msg schema (ramp_msgs_py.schemas), the one the bag
stores. TfBuffer looks transforms up as tf2 does: an edge's latest transform at or before a
time, a static one at any time.
"""
from __future__ import annotations

import bisect
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic
from ramp_msgs_py.naming import BASE_FRAME, WORLD_FRAME
from ramp_msgs_py.schemas import message_definition

TF_TYPE = "tf2_msgs/msg/TFMessage"
TF_TOPIC, TF_STATIC_TOPIC = "/tf", "/tf_static"
_MOVABLE = {"revolute", "continuous", "prismatic"}


class Transform(NamedTuple):
    """The child frame's placement in the parent frame: translation, quaternion x, y, z, w."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]

    @classmethod
    def of(cls, parent: str, child: str, placement: pin.SE3) -> "Transform":
        return cls(parent, child, tuple(placement.translation.tolist()),
                   tuple(pin.Quaternion(placement.rotation).coeffs().tolist()))

    def se3(self) -> pin.SE3:
        quat = np.array(self.rotation, dtype=float)
        return pin.XYZQUATToSE3(np.r_[self.translation, quat / np.linalg.norm(quat)])


class UrdfJoint(NamedTuple):
    name: str
    kind: str
    parent: str  # link
    child: str  # link


class LinkTree:
    """A URDF's links and joints, with Pinocchio's forward kinematics of its joints."""

    def __init__(self, urdf_xml: str):
        root = ET.fromstring(urdf_xml)
        self.joints = [UrdfJoint(j.get("name"), j.get("type"), j.find("parent").get("link"),
                                 j.find("child").get("link")) for j in root.findall("joint")]
        self.model = pin.buildModelFromXML(urdf_xml)  # fixed base: the URDF's joints only
        self.data = self.model.createData()
        self.q = pin.neutral(self.model)
        self._frame = {link: self.model.getFrameId(link, pin.FrameType.BODY)
                       for j in self.joints for link in (j.parent, j.child)}
        self._slot = {}  # joint name -> (q index, nq)
        for j in self.joints:
            if j.kind in _MOVABLE:
                joint = self.model.joints[self.model.getJointId(j.name)]
                self._slot[j.name] = (joint.idx_q, joint.nq)
        self.known: set[str] = set()  # movable joints with a measured position
        self.child_of = {j.name: j.child for j in self.joints}

    def _relative(self, joint: UrdfJoint) -> Transform:
        parent = self.data.oMf[self._frame[joint.parent]]
        child = self.data.oMf[self._frame[joint.child]]
        return Transform.of(joint.parent, joint.child, parent.actInv(child))

    def fixed(self) -> list[Transform]:
        """The fixed joints' transforms (for /tf_static)."""
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        return [self._relative(j) for j in self.joints if j.kind not in _MOVABLE]

    def moving(self, names: Iterable[str], positions: Iterable[float]) -> list[Transform]:
        """The movable joints' transforms with these joint positions (joints not named keep
        their last; a joint never measured is left out, as robot_state_publisher does)."""
        for name, value in zip(names, positions):
            slot = self._slot.get(name)
            if slot is None or not np.isfinite(value):
                continue
            idx, nq = slot
            if nq == 1:
                self.q[idx] = value
            else:  # continuous: (cos, sin)
                self.q[idx:idx + 2] = np.cos(value), np.sin(value)
            self.known.add(name)
        pin.framesForwardKinematics(self.model, self.data, self.q)
        return [self._relative(j) for j in self.joints if j.name in self.known]


def base_transform(position, quaternion_xyzw) -> Transform:
    """world -> base_link from odom's pose."""
    return Transform(WORLD_FRAME, BASE_FRAME, tuple(float(v) for v in position),
                     tuple(float(v) for v in quaternion_xyzw))


class TfCodec:
    """TFMessage to and from CDR, from its ros2msg schema."""

    def __init__(self):
        self.schema = message_definition(TF_TYPE)
        self._encode = serialize_dynamic(TF_TYPE, self.schema)[TF_TYPE]
        self._decode = generate_dynamic(TF_TYPE, self.schema)[TF_TYPE]

    def encode(self, transforms: Iterable[Transform], stamp_ns: int) -> bytes:
        stamp = {"sec": int(stamp_ns // 1_000_000_000), "nanosec": int(stamp_ns % 1_000_000_000)}
        return self._encode({"transforms": [
            {"header": {"stamp": stamp, "frame_id": tf.parent}, "child_frame_id": tf.child,
             "transform": {"translation": dict(zip("xyz", tf.translation)),
                           "rotation": dict(zip("xyzw", tf.rotation))}}
            for tf in transforms]})

    def decode(self, data: bytes) -> list[tuple[int, Transform]]:
        """(stamp in ns, transform) of each of the message's transforms."""
        out = []
        for ts in self._decode(data).transforms:
            tr, rot = ts.transform.translation, ts.transform.rotation
            out.append((ts.header.stamp.sec * 1_000_000_000 + ts.header.stamp.nanosec,
                        Transform(ts.header.frame_id, ts.child_frame_id, (tr.x, tr.y, tr.z),
                                  (rot.x, rot.y, rot.z, rot.w))))
        return out


class TfBuffer:
    """Transforms by child frame, looked up at a time as tf2 does."""

    def __init__(self):
        self._edges: dict[str, tuple[list[int], list[Transform]]] = {}
        self._static: dict[str, Transform] = {}

    def add(self, transform: Transform, stamp_ns: int, static: bool = False) -> None:
        if static:
            self._static[transform.child] = transform
            return
        times, values = self._edges.setdefault(transform.child, ([], []))
        k = bisect.bisect_right(times, stamp_ns)
        times.insert(k, stamp_ns)
        values.insert(k, transform)

    def __bool__(self) -> bool:
        return bool(self._edges or self._static)

    def _edge(self, child: str, stamp_ns: int) -> Transform | None:
        if child in self._static:
            return self._static[child]
        times, values = self._edges.get(child, ([], []))
        k = bisect.bisect_right(times, stamp_ns) - 1
        return values[k] if k >= 0 else None

    def lookup(self, frame: str, stamp_ns: int, target: str = WORLD_FRAME) -> pin.SE3 | None:
        """``frame``'s placement in ``target`` (an ancestor) at the time, chained edge by
        edge; None if an edge is missing then."""
        placement = pin.SE3.Identity()
        for _ in range(len(self._edges) + len(self._static) + 1):  # (a cycle: none)
            if frame == target:
                return placement
            edge = self._edge(frame, stamp_ns)
            if edge is None:
                return None
            placement = edge.se3() * placement
            frame = edge.parent
        return None


class TfSynth:
    """Transforms of a run from its URDF, odom and joint states, message by message (the
    recorder's, and ``bag tf``'s)."""

    def __init__(self, urdf_xml: str):
        self.tree = LinkTree(urdf_xml)
        self.urdf_xml = urdf_xml
        self.base: Transform | None = None

    def odom(self, position, quaternion_xyzw) -> None:
        self.base = base_transform(position, quaternion_xyzw)

    def joint_state(self, names, positions) -> list[Transform]:
        """The /tf message's transforms for a joint state: the base (once odom came) and
        every movable joint measured so far."""
        moving = self.tree.moving(names, positions)
        return ([self.base] if self.base is not None else []) + moving


def synthesised(urdf_xml: str, odom: list, joints: list) -> TfBuffer:
    """The TfBuffer a recorder would have written for a bag without /tf: ``odom`` as (log
    time ns, position, quaternion xyzw), ``joints`` as (log time ns, names, positions), each
    joint state's transforms stamped at its time, odom first at equal times."""
    synth, tf = TfSynth(urdf_xml), TfBuffer()
    for transform in synth.tree.fixed():
        tf.add(transform, 0, static=True)
    merged = sorted([(t, 0, k) for k, (t, _, _) in enumerate(odom)]
                    + [(t, 1, k) for k, (t, _, _) in enumerate(joints)])
    for t, kind, k in merged:
        if kind == 0:
            synth.odom(*odom[k][1:])
        else:
            for transform in synth.joint_state(*joints[k][1:]):
                tf.add(transform, t)
    return tf
