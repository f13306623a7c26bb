"""The bags' transforms (transforms.py, tf_bag.py): chained from world to every gripper they
are Pinocchio's forward kinematics of the whole robot; rosbags (Jazzy's own TFMessage)
decodes them; ``bag tf`` adds them to a bag without; the Foxglove layouts name only DESIGN.md
topics and are the ones the descriptions give."""
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from bagtools import Bag, joint_state, odom
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import String

from ramp_bringup_scripts import foxglove
from ramp_bringup_scripts.bag import read_bag
from ramp_bringup_scripts.bag_command import main as bag_main
from ramp_bringup_scripts.tf_bag import TF_ADDED, add_transforms
from ramp_bringup_scripts.transforms import TfBuffer, TfCodec, TfSynth
from ramp_planner import kinematics
from ramp_planner.description import builtin_names, load_description
from ramp_planner.robots import load_robot

S = 1_000_000_000


def random_q(robot, rng):
    q = robot.stance_q()
    for chain in robot.limbs.values():
        q[chain.q_idx] = rng.uniform(chain.lower, chain.upper)
    if robot.root == "free_flyer":
        base = pin.SE3(pin.exp3(rng.normal(0, 0.5, 3)), rng.normal(0, 0.2, 3))
    else:
        base = pin.SE3(pin.utils.rpyToMatrix(0, 0, rng.uniform(-3, 3)),
                       np.r_[rng.normal(0, 0.2, 2), 0.0])
    return robot.with_base(q, base)


def joint_positions(robot, q):
    return [float(q[i]) for chain in robot.limbs.values() for i in chain.q_idx]


@pytest.mark.parametrize("name", ["hubrobo", "dual_arm", "hexapod"])
def test_transforms_chain_to_pinocchios_gripper_placements(name):
    """The URDF's joints alone (a fixed-base model) and odom's pose, chained through CDR
    and back: each gripper's placement is that of the robot's own model (free-flyer or
    planar root) to 1e-9."""
    robot, rng, codec = load_robot(name), np.random.default_rng(1), TfCodec()
    synth, tf = TfSynth(robot.urdf_xml), TfBuffer()
    for transform in synth.tree.fixed():
        tf.add(transform, 0, static=True)
    for k in range(10):
        q = random_q(robot, rng)
        base = robot.base_placement(q)
        synth.odom(base.translation, pin.Quaternion(base.rotation).coeffs())
        data = codec.encode(synth.joint_state(robot.joint_names, joint_positions(robot, q)),
                            k * S)
        for stamp, transform in codec.decode(data):
            assert stamp == k * S
            tf.add(transform, stamp)
        for limb, want in kinematics.gripper_placements(robot, q).items():
            got = tf.lookup(robot.limbs[limb].gripper_frame, k * S)
            assert np.allclose(got.translation, want.translation, atol=1e-9)
            assert np.allclose(got.rotation, want.rotation, atol=1e-9)


def run_bag(path, robot, ticks=5, order="odom_first", with_urdf=True, lost=()):
    """A bag of a moving robot as the simulator publishes it (joint states and odom with the
    same stamps), as a recorder may receive them: odom first, joint states first, or each odom
    after the next tick's joint state (a lagging subscription); the odoms of the ``lost``
    ticks never come. Returns the configurations."""
    bag, rng, qs = Bag(path, robot=robot.name), np.random.default_rng(2), []
    if with_urdf:
        bag.put("/robot_description", 0.0, String(data=robot.urdf_xml))
    late = []
    for k in range(ticks):
        t = 0.1 * (k + 1)
        q = random_q(robot, rng)
        qs.append(q)
        base = robot.base_placement(q)
        js = joint_state(robot, q)
        od = odom(base.translation, 0.0)
        quat = pin.Quaternion(base.rotation).coeffs()
        (od.pose.pose.orientation.x, od.pose.pose.orientation.y, od.pose.pose.orientation.z,
         od.pose.pose.orientation.w) = quat
        for msg in (js, od):
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(t * S)), S)
        odoms = [] if k in lost else [("/odom", od)]
        if order == "odom_first":
            pair = odoms + [("/joint_states", js)]
        elif order == "joints_first":
            pair = [("/joint_states", js)] + odoms
        else:  # odom_late
            pair, late = [("/joint_states", js)] + late, odoms
        for topic, msg in pair:
            bag.put(topic, t, msg)
    for topic, msg in late:
        bag.put(topic, t, msg)
    bag.close()
    return qs


def decoded(bag_dir):
    with AnyReader([bag_dir], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        return [(c.topic, reader.deserialize(raw, c.msgtype))
                for c, _, raw in reader.messages() if c.topic in ("/tf", "/tf_static")]


@pytest.mark.parametrize("order", ["odom_first", "joints_first", "odom_late"])
def test_bag_tf_adds_transforms_rosbags_decodes_them(tmp_path, hubrobo, order):
    """Each joint state's /tf carries the base of its own stamp's odom, whichever came
    first, and when the odom lags a tick behind; rosbags decodes /tf and /tf_static; the copy
    keeps every original message."""
    qs = run_bag(tmp_path / "in", hubrobo, order=order)
    assert bag_main(["tf", str(tmp_path / "in"), "--out", str(tmp_path / "out")]) == 0
    messages = decoded(tmp_path / "out")
    static = [m for t, m in messages if t == "/tf_static"]
    moving = [m for t, m in messages if t == "/tf"]
    assert len(static) == 1 and len(moving) == len(qs)
    fixed = {ts.child_frame_id for ts in static[0].transforms}
    assert {c.gripper_frame for c in hubrobo.limbs.values()} <= fixed  # the tips' fixed joints
    for q, msg in zip(qs, moving):
        edges = {ts.child_frame_id: ts for ts in msg.transforms}
        edges.update({ts.child_frame_id: ts for ts in static[0].transforms})
        stamps = {(ts.header.stamp.sec, ts.header.stamp.nanosec) for ts in msg.transforms}
        assert len(stamps) == 1  # stamped as the joint state, the base too
        for limb, want in kinematics.gripper_placements(hubrobo, q).items():
            frame, placement = hubrobo.limbs[limb].gripper_frame, pin.SE3.Identity()
            while frame != "world":  # chained here from rosbags' decoding alone
                ts = edges[frame]
                tr, rot = ts.transform.translation, ts.transform.rotation
                placement = pin.XYZQUATToSE3(np.array([tr.x, tr.y, tr.z, rot.x, rot.y, rot.z,
                                                       rot.w])) * placement
                frame = ts.header.frame_id
            assert np.allclose(placement.translation, want.translation, atol=1e-9)
    src, copy = read_bag(tmp_path / "in"), read_bag(tmp_path / "out")
    kept = [(m.topic, m.log_time_ns, m.data) for m in copy[1] if not m.topic.startswith("/tf")]
    assert kept == [(m.topic, m.log_time_ns, m.data) for m in src[1]]
    assert TF_ADDED in (tmp_path / "out" / "metadata.yaml").read_text()


@pytest.mark.parametrize("order", ["odom_first", "odom_late"])
@pytest.mark.parametrize("lost, source", [((2,), [0, 1, 1, 3, 4]), ((0, 1), [2, 2, 2, 3, 4])])
def test_a_joint_state_whose_odom_never_comes_takes_the_one_before(tmp_path, hubrobo, order,
                                                                    lost, source):
    """Tick 2's odom is lost: its /tf goes out (no joint state is dropped) with tick 1's
    base, and tick 3's with its own again. The first two ticks' odoms lost (a recorder whose
    odom subscription matched late): their /tf carry the first odom's base, the nearest
    known, and no joint state's transforms lack the base."""
    qs = run_bag(tmp_path / "in", hubrobo, order=order, lost=lost)
    assert bag_main(["tf", str(tmp_path / "in"), "--out", str(tmp_path / "out")]) == 0
    moving = [m for t, m in decoded(tmp_path / "out") if t == "/tf"]
    assert len(moving) == len(qs)

    def base(msg):
        ts = next(ts for ts in msg.transforms if ts.header.frame_id == "world")
        return np.array([ts.transform.translation.x, ts.transform.translation.y,
                         ts.transform.translation.z])
    for k, tick in enumerate(source):
        assert np.allclose(base(moving[k]), hubrobo.base_placement(qs[tick]).translation,
                           atol=1e-12)


def test_bag_tf_refuses_a_bag_with_transforms_or_without_a_urdf(tmp_path, hubrobo, capsys):
    run_bag(tmp_path / "in", hubrobo)
    add_transforms(tmp_path / "in", tmp_path / "out")
    assert bag_main(["tf", str(tmp_path / "out"), "--out", str(tmp_path / "again")]) == 2
    assert "has /tf already" in capsys.readouterr().err
    run_bag(tmp_path / "bare", hubrobo, with_urdf=False)
    assert bag_main(["tf", str(tmp_path / "bare"), "--out", str(tmp_path / "b2")]) == 2
    assert "no robot_description topic" in capsys.readouterr().err


def test_the_layouts_are_the_descriptions_and_name_only_design_topics(tmp_path):
    """The committed layouts are what foxglove.py writes from the built-in descriptions, and
    every topic they name is a DESIGN.md topic of their robot (a run bag's: see
    test_run_scenario for a recorded one)."""
    from ramp_msgs_py.topics import design_topics
    assert foxglove.main(["--out", str(tmp_path)]) == 0
    for name in builtin_names():
        description = load_description(name)
        written = json.loads((tmp_path / f"{name}.json").read_text())
        design = {"/" + t.lstrip("/") for t in design_topics(description.limb_names)}
        assert foxglove.layout_topics(written) <= design
        assert {f"/grippers/{limb}/wrench" for limb in description.limb_names} <= \
            foxglove.layout_topics(written)
        for folder in (REPO_LAYOUTS, layouts_dir()):  # the repository's and the install's
            assert json.loads((folder / f"{name}.json").read_text()) == written, folder


REPO_LAYOUTS = Path(__file__).resolve().parents[1] / "ramp_bringup_scripts" / "layouts"


def layouts_dir() -> Path:
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory("ramp_bringup_scripts")) / "layouts"


def test_replay_says_in_one_line_that_it_skips_the_transforms(tmp_path, hubrobo):
    """tf2_msgs is not installed here: replay publishes the rest and says so (exit 0)."""
    import importlib.util
    import subprocess

    from test_workspace import ros2_run_path
    run_bag(tmp_path / "in", hubrobo, ticks=3)
    add_transforms(tmp_path / "in", tmp_path / "out")
    res = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "replay")),
                          str(tmp_path / "out"), "--wait", "0", "--rate", "100"],
                         capture_output=True, text=True, timeout=60)
    if importlib.util.find_spec("tf2_msgs") is not None:  # a ROS install: replayed
        assert res.returncode == 0 and "skipping" not in res.stderr, res.stderr
        return
    assert res.returncode == 0, res.stderr
    lines = [line for line in res.stderr.splitlines() if "skipping" in line]
    assert len(lines) == 1 and "/tf" in lines[0] and "/tf_static" in lines[0], res.stderr
    assert "replayed 7 messages" in res.stdout + res.stderr  # the URDF, 3 x (odom, joints)
