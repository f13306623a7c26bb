"""The sim_bridge node over real DDS, started as `ros2 run` would (its installed executable):
a test node publishes a trajectory and sees joint_states follow it and wrenches come out;
bad trajectories give error events while the robot holds; bad parameters stop it at start;
the flat ground comes out on the latched terrain topics (the rough one: test_sim_terrain)."""
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from ament_index_python.packages import get_package_prefix
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from ramp_bringup_scripts.processes import ProcessGroup
from ramp_msgs_py import conversions as cv
from ramp_msgs_py import qos, topics
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String, UInt8
from trajectory_msgs.msg import JointTrajectory

LIMBS = ("lf", "lh", "rh", "rf")


def _executable() -> Path:
    """Where `ros2 run ramp_sim_bridge sim_bridge` finds it (this prefix without ament)."""
    try:
        prefix = Path(get_package_prefix("ramp_sim_bridge"))
    except (LookupError, OSError, ValueError):
        prefix = Path(sys.prefix)
    return prefix / "lib" / "ramp_sim_bridge" / "sim_bridge"


EXE = _executable()


class Probe:
    """A test node that keeps the latest message of every sim_bridge topic."""

    def __init__(self, context, proc=None, namespace=None):
        self.proc = proc
        self.node = Node("probe", context=context, namespace=namespace)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.latest, self.events, self.joints_after = {}, [], []
        self.peak_force = {}  # limb -> largest |F| received since the last reset
        self.wrench_count = {}  # limb -> wrenches received since the last reset
        self.states = {}
        sub = self.node.create_subscription
        keep = lambda key: (lambda m: self.latest.__setitem__(key, m))  # noqa: E731
        sub(JointState, topics.JOINT_STATES, self._on_joints, qos.STREAM)
        sub(Odometry, topics.ODOM, keep("odom"), qos.STREAM)
        sub(Clock, topics.CLOCK, keep("clock"), qos.STREAM)
        sub(DiagnosticArray, topics.DIAGNOSTICS, keep("diagnostics"), qos.STREAM)
        sub(String, topics.ROBOT_DESCRIPTION, keep("description"), qos.LATCHED)
        sub(String, topics.EVENTS, lambda m: self.events.append(cv.event_from_msg(m)),
            qos.EVENTS)
        for lb in LIMBS:
            sub(WrenchStamped, topics.gripper_wrench(lb),
                lambda m, lb=lb: self._on_wrench(lb, m), qos.STREAM)
            sub(UInt8, topics.gripper_state(lb),
                lambda m, lb=lb: self.states.__setitem__(lb, m.data), qos.LATCHED)
        self.pub_traj = self.node.create_publisher(JointTrajectory, topics.JOINT_TRAJECTORY,
                                                   qos.COMMAND)
        self.pub_grip = {lb: self.node.create_publisher(Bool, topics.gripper_command(lb),
                                                        qos.COMMAND) for lb in LIMBS}

    def _on_wrench(self, limb, msg):
        self.latest["wrench_" + limb] = msg
        force = float(np.linalg.norm(cv.wrench_to_arrays(msg)[0]))
        self.peak_force[limb] = max(self.peak_force.get(limb, 0.0), force)
        self.wrench_count[limb] = self.wrench_count.get(limb, 0) + 1

    def _on_joints(self, msg):
        self.latest["joints"] = msg
        self.joints_after.append(msg)
        del self.joints_after[:-50]

    def wait_for(self, condition, what, timeout=60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
            if condition():
                return
            if self.proc is not None and self.proc.poll() is not None:
                raise AssertionError(f"sim_bridge exited ({self.proc.returncode}) while "
                                     f"waiting for {what}: {self.proc.log.read_text()[-3000:]}")
        raise AssertionError(f"timed out waiting for {what}; events {self.events}")

    def wait_for_subscribers(self, publisher):
        self.wait_for(lambda: publisher.get_subscription_count() > 0, "sim_bridge subscribing")

    def joints(self):
        msg = self.latest["joints"]
        return dict(zip(msg.name, msg.position))


@pytest.fixture(scope="module")
def bridge(tmp_path_factory):
    group = ProcessGroup(tmp_path_factory.mktemp("sim_bridge"))
    # the launcher under this interpreter: what its shebang resolves to in a sourced shell;
    # its output goes to a file (not a pipe: the node never blocks on it)
    child = group.start("sim_bridge", [sys.executable, str(EXE), "--ros-args",
                                       "-p", "robot:=hubrobo", "-p", "real_time_factor:=0.0",
                                       "-p", "publish_rate:=50.0"])
    proc = child.process
    proc.log = child.log_path
    context, probe = rclpy.Context(), None
    try:  # whatever fails from here on, the node process is stopped below
        rclpy.init(context=context)
        probe = Probe(context, proc)
        yield probe
    finally:
        if probe is not None:
            probe.node.destroy_node()
        rclpy.try_shutdown(context=context)
        code = group.stop(grace=20.0)["sim_bridge"]
        assert code == 0, child.log_path.read_text()[-3000:]


def test_latched_description_and_gripper_states(bridge):
    bridge.wait_for(lambda: "description" in bridge.latest and len(bridge.states) == 4,
                    "robot_description and gripper states")
    assert '<robot name="hubrobo">' in bridge.latest["description"].data
    assert bridge.states == {lb: 1 for lb in LIMBS}


def test_the_flat_ground_is_published_latched(bridge):
    """By default the plane z = 0, shown as a 1 m square at 1 cm about the robot, reaches a
    subscriber that comes after it was published."""
    from ramp_msgs_py import terrain_msgs
    from sensor_msgs.msg import PointCloud2
    from visualization_msgs.msg import Marker
    got = {}
    bridge.node.create_subscription(PointCloud2, topics.TERRAIN_POINTS,
                                    lambda m: got.__setitem__("points", m), qos.LATCHED)
    bridge.node.create_subscription(Marker, topics.TERRAIN_MARKER,
                                    lambda m: got.__setitem__("marker", m), qos.LATCHED)
    bridge.wait_for(lambda: len(got) == 2, "terrain/points and terrain/marker")
    cloud = got["points"]
    assert (cloud.height, cloud.width, cloud.header.frame_id) == (101, 101, "world")
    xyz = terrain_msgs.points_to_array(cloud)
    assert np.all(xyz[:, 2] == 0.0)
    np.testing.assert_allclose([xyz[:, 0].min(), xyz[:, 0].max()], [-0.5, 0.5], atol=1e-6)
    grid = terrain_msgs.height_grid_from_points(cloud)
    assert grid.resolution == pytest.approx(0.01, rel=1e-6)
    assert len(got["marker"].points) == 3 * 2 * 100 * 100


def test_streams_come_out_stamped_with_sim_time(bridge):
    keys = ["joints", "odom", "clock", "diagnostics"] + ["wrench_" + lb for lb in LIMBS]
    bridge.wait_for(lambda: all(k in bridge.latest for k in keys), "every stream")
    t = cv.from_time(bridge.latest["clock"].clock)
    bridge.wait_for(lambda: cv.from_time(bridge.latest["clock"].clock) > t + 0.5,
                    "the clock advancing")
    odom = bridge.latest["odom"]
    assert odom.header.frame_id == "world" and odom.child_frame_id == "base_link"
    for lb in LIMBS:
        w = bridge.latest["wrench_" + lb]
        force, moment, stamp = cv.wrench_to_arrays(w)
        assert w.header.frame_id == "world" and stamp > 0.0
        assert np.all(np.isfinite(force)) and np.linalg.norm(force) > 0.0  # 1e-6 G on springs
    names = {s.name for s in bridge.latest["diagnostics"].status}
    assert {f"sim_bridge: gripper {lb}" for lb in LIMBS} <= names


def test_joint_states_follow_a_trajectory_and_bad_ones_are_rejected(bridge):
    bridge.wait_for(lambda: "joints" in bridge.latest, "joint_states")
    bridge.wait_for_subscribers(bridge.pub_grip["lf"])
    bridge.pub_grip["lf"].publish(Bool(data=False))
    bridge.wait_for(lambda: bridge.states.get("lf") == 0, "lf released")
    start = bridge.joints()
    names = list(start)
    goal = dict(start, lf_joint1=start["lf_joint1"] + 0.2, lf_joint2=start["lf_joint2"] + 0.3)
    mid = {n: (start[n] + goal[n]) / 2 for n in names}
    bridge.wait_for_subscribers(bridge.pub_traj)
    # released and still: the springs' static level over a window of fresh samples
    bridge.peak_force.clear()
    bridge.wrench_count.clear()
    bridge.wait_for(lambda: all(bridge.wrench_count.get(lb, 0) >= 10 for lb in LIMBS),
                    "ten wrenches of every gripper at rest")
    at_rest = dict(bridge.peak_force)
    bridge.peak_force.clear()
    bridge.pub_traj.publish(cv.joint_trajectory(
        names, [0.5, 1.0], [[mid[n] for n in names], [goal[n] for n in names]],
        [[(goal[n] - start[n]) / 1.0 for n in names], [0.0] * len(names)]))
    reached = lambda: all(abs(bridge.joints()[n] - goal[n]) < 0.01 for n in names)  # noqa
    bridge.wait_for(reached, "joint_states reaching the goal")
    # the swing's reaction shows in the wrenches of the grasping grippers, well above their
    # level at rest; the released gripper carries none
    for lb in ("lh", "rf", "rh"):
        assert bridge.peak_force[lb] > 1e-3 and bridge.peak_force[lb] > 20 * at_rest[lb]
    assert np.all(cv.wrench_to_arrays(bridge.latest["wrench_lf"])[0] == 0.0)

    bad = [cv.joint_trajectory(["spider_joint"] + names[1:], [1.0], [[0.0] * len(names)]),
           cv.joint_trajectory(names, [1.0, 1.0], [[goal[n] for n in names]] * 2)]
    nan = cv.joint_trajectory(names, [1.0], [[goal[n] for n in names]])
    nan.points[0].positions[0] = math.nan
    bad.append(nan)
    for msg in bad:
        bridge.pub_traj.publish(msg)
    errors = lambda: [e for e in bridge.events if e["kind"] == "error"]  # noqa: E731
    bridge.wait_for(lambda: len(errors()) == 3, "three error events", timeout=10)
    reasons = " | ".join(e["reason"] for e in errors())
    assert "unknown joints: spider_joint" in reasons
    assert "strictly increasing" in reasons and "not finite" in reasons
    bridge.joints_after.clear()
    bridge.wait_for(lambda: len(bridge.joints_after) >= 20, "joint_states after the errors")
    for msg in bridge.joints_after:
        for n, q in zip(msg.name, msg.position):
            assert abs(q - goal[n]) < 0.01, n  # holding the last good goal


@pytest.mark.parametrize("override,needle", [("contact_stiffness:=-5.0", "contact_stiffness"),
                                             ("grip_close_time:=-0.1", "grip_close_time"),
                                             ("ground_friction:=3.0", "ground_friction"),
                                             ("robot:=spider", "spider")])
def test_bad_parameters_stop_the_node_at_start(override, needle):
    out = subprocess.run([sys.executable, str(EXE), "--ros-args", "-p", override], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode != 0
    assert needle in out.stderr + out.stdout


def _start_up_line(log: Path, deadline_s: float = 60.0) -> str:
    """The node's start-up line (``<robot>: physics ... Hz``) once its log has it."""
    deadline = time.monotonic() + deadline_s
    while True:
        lines = [ln for ln in log.read_text(errors="replace").splitlines() if " Hz, " in ln]
        if lines:
            return lines[0]
        assert time.monotonic() < deadline, log.read_text()[-2000:]
        time.sleep(0.05)


def test_the_start_up_line_names_what_a_run_changes_from_the_defaults(bridge, tmp_path):
    """A run with a gripper closing time and ground friction says so when it starts; the
    module's run (only the pace and publish rate, not physics) names nothing."""
    assert "set:" not in _start_up_line(bridge.proc.log)
    group = ProcessGroup(tmp_path)
    child = group.start("sim_bridge", [sys.executable, str(EXE), "--ros-args",
                                       "-r", "__ns:=/changed", "-p", "robot:=hubrobo",
                                       "-p", "ground_friction:=0.4",
                                       "-p", "grip_close_time:=0.03"])
    try:
        line = _start_up_line(child.log_path)
    finally:
        code = group.stop(grace=20.0)["sim_bridge"]
    assert line.endswith("; set: grip_close_time 0.03, ground_friction 0.4"), line
    assert code == 0


def test_parameters_are_refused_while_it_runs(bridge):
    """Over DDS, as ``ros2 param set`` does it: the simulator is built from its parameters
    at start-up, so a change while it runs is refused as read-only, not silently ignored."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(bridge.node, "sim_bridge")
    bridge.wait_for(client.services_are_ready, "the parameter services")
    future = client.set_parameters([Parameter("contact_stiffness", value=100.0)])
    bridge.wait_for(future.done, "the set_parameters response")
    (result,) = future.result().results
    assert not result.successful and "read-only" in result.reason
    future = client.get_parameters(["contact_stiffness"])
    bridge.wait_for(future.done, "the get_parameters response")
    assert future.result().values[0].double_value == 4000.0


def test_a_diverged_simulation_is_an_error_on_every_channel_and_exits_1():
    """When the physics can no longer go on (here a non-finite velocity, injected 2 s in), the
    node says so in an error event and an ERROR diagnostic, and the process ends with code 1:
    a node that lives on publishing nothing would look alive to a supervisor."""
    import signal
    import threading

    from ramp_msgs_py.node_process import run_node
    from ramp_sim_bridge.sim_bridge_node import SimBridge
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = Probe(context, namespace="/diverging")  # apart from the module's bridge
    done = threading.Event()

    def spin():
        while not done.is_set():
            probe.executor.spin_once(timeout_sec=0.05)
    spinner = threading.Thread(target=spin)
    spinner.start()

    def make():
        node = SimBridge()
        step = node.sim.step

        def diverging(n):
            step(n)
            if node.sim.t >= 2.0:
                node.sim.dyn.v[0] = math.inf
        node.sim.step = diverging
        return node
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        code = run_node(make, "sim_bridge", ["sim_bridge", "--ros-args", "-r",
                                             "__ns:=/diverging"])
        deadline = time.monotonic() + 10.0
        while not any(e["kind"] == "error" for e in probe.events):
            assert time.monotonic() < deadline, "no error event"
            time.sleep(0.05)
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)
        done.set()
        spinner.join()
        probe.executor.shutdown()
        probe.node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert code == 1
    (error,) = [e for e in probe.events if e["kind"] == "error"]
    assert error["what"] == "simulation diverged" and "non-finite" in error["reason"]
    timing = next(s for s in probe.latest["diagnostics"].status
                  if s.name == "sim_bridge: timing")
    assert timing.level == DiagnosticStatus.ERROR and "diverged" in timing.message
