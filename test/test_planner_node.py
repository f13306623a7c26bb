"""The planner node over real DDS, with the sim_bridge node, both started as `ros2 run` does:
they complete a crawl-gait cycle on HubRobo, every trajectory is one a
joint_trajectory_controller accepts; bad inputs and parameters give a diagnostic, no crash."""
import json
import math
import sys
import time
import warnings

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from ramp_msgs_py import conversions as cv
from ramp_msgs_py import qos, topics
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8
from rosnode import TestNode
from test_workspace import ros2_run_path
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from ramp_bringup_scripts.processes import ProcessGroup

PLANNER = ros2_run_path("ramp_planner", "planner")
SIM = ros2_run_path("ramp_sim_bridge", "sim_bridge")
TERMINAL = {"goal_reached", "detached", "singularity", "joint_limit", "error", "hold"}


class Probe(TestNode):
    """A test node that listens to the planner's outputs (and can fake the robot)."""

    def __init__(self):
        super().__init__("planner_probe")
        self.events, self.trajectories, self.diag = [], [], {}
        self.base, self.markers, self.odom = [], [], None
        n = self.node
        n.create_subscription(Odometry, topics.ODOM, lambda m: setattr(self, "odom", m),
                              qos.STREAM)
        n.create_subscription(String, topics.EVENTS,
                              lambda m: self.events.append(json.loads(m.data)), qos.EVENTS)
        n.create_subscription(JointTrajectory, topics.JOINT_TRAJECTORY,
                              self.trajectories.append, qos.COMMAND)
        n.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.STREAM)
        n.create_subscription(MultiDOFJointTrajectory, topics.BASE_TRAJECTORY, self.base.append,
                              qos.COMMAND)
        n.create_subscription(MarkerArray, topics.MARKERS,
                              lambda m: self.markers.extend(m.markers), qos.STREAM)

    def _on_diag(self, msg):
        for st in msg.status:
            self.diag[st.name] = st


def run(exe, *params):
    """argv of an installed executable under this interpreter (what its shebang finds in a
    sourced shell), with ROS parameters."""
    argv = [sys.executable, str(exe), "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return argv


@pytest.fixture
def probe():
    p = Probe()
    yield p
    p.close()


def accepted_by_jtc(msg: JointTrajectory, joints, lower, upper) -> None:
    """What joint_trajectory_controller checks: all joints, strictly increasing times,
    positions and velocities for every point, zero velocity at the end; and ours: finite,
    inside the joint limits."""
    assert sorted(msg.joint_names) == sorted(joints)
    times = [cv.from_time(p.time_from_start) for p in msg.points]
    assert times[0] > 0 and all(b > a for a, b in zip(times, times[1:]))
    pos = np.array([p.positions for p in msg.points])
    vel = np.array([p.velocities for p in msg.points])
    assert pos.shape == vel.shape == (len(times), len(joints))
    assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))
    assert np.allclose(vel[-1], 0.0)
    order = [joints.index(n) for n in msg.joint_names]
    assert np.all(pos >= lower[order] - 1e-9) and np.all(pos <= upper[order] + 1e-9)


def test_planner_and_sim_bridge_complete_a_crawl_cycle(probe, tmp_path, hubrobo):
    with ProcessGroup(tmp_path / "logs") as procs:
        # like hardware (real time): flat out, the sim's streams outrun a Python planner
        procs.start("sim_bridge", run(SIM, "robot:=hubrobo", "real_time_factor:=1.0"))
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "method:=ramp", "alpha:=0.5",
                                   "goal_distance:=0.08", "use_sim_time:=true",
                                   "wait_for_subscribers:=2"))  # the simulator and the probe
        probe.wait_for(lambda: any(e["kind"] in TERMINAL for e in probe.events),
                       "the end of the cycle", procs=procs)
    kinds = [e["kind"] for e in probe.events]
    logs = {p.name: p.read_text()[-2000:] for p in (tmp_path / "logs").iterdir()}
    assert "goal_reached" in kinds, (probe.events, logs)
    assert "detached" not in kinds and "grasp_failed" not in kinds, (probe.events, logs)
    # one phase_start a phase (a phase planned again after a slowdown is announced again)
    starts = list({e["phase"]: e for e in probe.events if e["kind"] == "phase_start"}.values())
    assert [(e["what"], e["limb"]) for e in starts] == [
        (k, limb if k == "leg" else None) for limb in ("lh", "rh", "lf", "rf")
        for k in ("leg", "base")]
    assert all(e["lrst_solve_ms"] > 0 and e["lrst_solver"] == "sqp" and e["lrst_status"]
               for e in starts if e["what"] == "leg")
    goal = next(e for e in probe.events if e["kind"] == "goal_reached")
    assert goal["distance_m"] == pytest.approx(0.08, abs=0.01)  # four base moves of 0.02 m
    # each base move ends at the nominal pose, level again however MD turned the base in the
    # swings: only if every phase is planned from where the last one really leaves the base
    o = probe.odom.pose.pose.orientation
    assert math.degrees(2 * math.acos(min(1.0, abs(o.w)))) < 2.0
    joints = list(hubrobo.joint_names)
    limb_q = {n: i for lb in hubrobo.limbs.values() for n, i in zip(lb.joint_names, lb.q_idx)}
    lower = np.array([hubrobo.model.lowerPositionLimit[limb_q[n]] for n in joints])
    upper = np.array([hubrobo.model.upperPositionLimit[limb_q[n]] for n in joints])
    assert len(probe.trajectories) >= 8
    for msg in probe.trajectories:
        accepted_by_jtc(msg, joints, lower, upper)
    # each joint trajectory comes with the base trajectory over the same times, and paths
    assert len(probe.base) == len(probe.trajectories)
    for base, traj in zip(probe.base, probe.trajectories):
        t_base = cv.base_trajectory_to_arrays(base)[0]
        assert np.allclose(t_base, [cv.from_time(p.time_from_start) for p in traj.points])
    assert {m.ns for m in probe.markers} >= {"swing_path", "base_path", "reaction"}


def fake_robot(probe, names, positions):
    n = probe.node
    js = n.create_publisher(JointState, topics.JOINT_STATES, qos.STREAM)
    odom = n.create_publisher(Odometry, topics.ODOM, qos.STREAM)
    states = [n.create_publisher(UInt8, topics.gripper_state(lb), qos.LATCHED)
              for lb in ("lf", "lh", "rh", "rf")]
    for s in states:
        s.publish(UInt8(data=1))
    msg = JointState(name=names, position=positions)
    o = Odometry()
    o.pose.pose.position.z, o.pose.pose.orientation.w = 0.11, 1.0

    def publish():  # stamped now, in the planner's clock (wall time)
        msg.header.stamp = o.header.stamp = n.get_clock().now().to_msg()
        js.publish(msg)
        odom.publish(o)
    publish.states = dict(zip(("lf", "lh", "rh", "rf"), states))  # to change a gripper's
    publish.joints = js  # to publish other joint states
    return publish


@pytest.mark.parametrize("what,names,positions", [
    ("nan", None, float("nan")),
    ("names", ["spider_joint"], 0.0),
])
def test_bad_joint_states_give_a_diagnostic_and_no_command(probe, tmp_path, hubrobo, what,
                                                           names, positions):
    joints = list(hubrobo.joint_names)
    q = [float(hubrobo.stance_q()[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    if names is not None:
        joints = names + joints[1:]
    else:
        q[3] = positions
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", run(PLANNER, "robot:=hubrobo"))
        publish = fake_robot(probe, joints, q)

        def diagnosed():
            publish()
            st = probe.diag.get("planner")
            return st is not None and "bad measured state" in st.message
        probe.wait_for(diagnosed, "the planner's diagnostic", timeout=60, procs=procs)
        assert procs.exited() == {}
    assert probe.trajectories == []


def test_the_diagnostic_says_what_the_planning_waits_for(probe, tmp_path, hubrobo):
    """With the robot's state in, the planner's own loop has nothing to wait for; its
    diagnostic still says, every time, what the planning waits for: more subscribers than
    there are (and before that, on a first run, the LRST solvers' build)."""
    joints = list(hubrobo.joint_names)
    q = [float(hubrobo.stance_q()[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    statuses = []
    probe.node.create_subscription(
        DiagnosticArray, topics.DIAGNOSTICS,
        lambda m: statuses.extend(st for st in m.status if st.name == "planner"), qos.STREAM)
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "wait_for_subscribers:=5"))
        publish = fake_robot(probe, joints, q)

        def says(st):
            return (st.level == DiagnosticStatus.WARN
                    and st.message.startswith("waiting for 5 subscriber(s) of "
                                              f"{topics.JOINT_TRAJECTORY}"))

        def waiting():  # four diagnostics in a row (2 Hz), none lost to the loop's ticks
            publish()
            return len(statuses) >= 4 and all(says(st) for st in statuses[-4:])
        probe.wait_for(waiting, "the planning's status in four diagnostics in a row",
                       timeout=60, procs=procs)
        assert procs.exited() == {}
    assert probe.trajectories == []


@pytest.mark.parametrize("param,message", [
    ("alpha:=1.5", "alpha"), ("method:=fast", "method must be one of"),
    ("robot:=spider", "robot 'spider' is neither a built-in"), ("manipulability_floor:=-0.1",
                                                 "manipulability_floor"),
    ("grip_time:=0.105", "multiple of the plans' step"), ("alpha:=half", "expected a number"),
    ("terrain:=/nonexistent/rock.yaml", "terrain '/nonexistent/rock.yaml': terrain file"),
    ('terrain:="{kind: moon}"', "terrain kind must be flat, asteroid"),  # YAML in a string
    ("terrain_source:=lidar", "terrain_source must be one of parameter, topic"),
    ("swing_coupling:=half", "swing_coupling must be one of alpha, full"),
    ("lrst_solver:=bobyqa", "lrst_solver must be one of sqp, ipopt"),
])
def test_bad_parameters_stop_the_planner_with_a_message(tmp_path, param, message):
    import subprocess
    out = subprocess.run(run(PLANNER, param), capture_output=True, text=True, timeout=120)
    assert out.returncode != 0 and message in out.stdout + out.stderr


def test_a_bad_parameter_file_stops_the_planner(tmp_path):
    import subprocess
    bad = tmp_path / "bad.yaml"
    bad.write_text("planner:\n  ros__parameters:\n    alpha: [not, a, number\n")
    out = subprocess.run([sys.executable, str(PLANNER), "--ros-args", "--params-file", str(bad)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode != 0 and ("params" in (out.stderr + out.stdout).lower()
                                    or "yaml" in (out.stderr + out.stdout).lower())


def test_a_flagged_plan_stops_stepping_with_its_event(probe, tmp_path):
    """Full distribution on HubRobo drives the swing leg into a joint limit within the first
    swing (plan.py flags it): the planner publishes nothing of it, holds, and says why."""
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", run(SIM, "robot:=hubrobo", "real_time_factor:=1.0"))
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "method:=ramp", "alpha:=1.0",
                                   "use_sim_time:=true",
                                   "wait_for_subscribers:=2"))  # the simulator and the probe
        probe.wait_for(lambda: any(e["kind"] in TERMINAL for e in probe.events),
                       "the planner's verdict", procs=procs)
        probe.wait_for(lambda: probe.diag.get("planner") is not None
                       and probe.diag["planner"].level == DiagnosticStatus.ERROR,
                       "an ERROR diagnostic", timeout=60, procs=procs)
    kinds = [e["kind"] for e in probe.events]
    assert "joint_limit" in kinds and "phase_start" not in kinds
    # the only trajectory is the hold: one point, at the measured joints, zero velocity
    assert len(probe.trajectories) == 1 and len(probe.trajectories[0].points) == 1
    assert np.allclose(probe.trajectories[0].points[0].velocities, 0.0)


def test_an_empty_or_nan_wrench_is_survived(probe, tmp_path, hubrobo):
    from geometry_msgs.msg import WrenchStamped
    q = [float(hubrobo.stance_q()[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    with ProcessGroup(tmp_path / "logs") as procs:
        # the probe takes the trajectory and the events; they are not latched, so the planner
        # waits for the probe to have matched before its first phase
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "wait_for_subscribers:=1"))
        publish = fake_robot(probe, list(hubrobo.joint_names), q)
        wrench = probe.node.create_publisher(WrenchStamped, topics.gripper_wrench("lf"),
                                             qos.STREAM)
        bad = WrenchStamped()
        bad.wrench.force.z = float("nan")

        def planned():
            publish()
            wrench.publish(WrenchStamped())
            wrench.publish(bad)
            return any(e["kind"] == "phase_start" for e in probe.events)
        probe.wait_for(planned, "a first phase despite the wrenches", timeout=120, procs=procs)

        def diagnosed():  # the dropped wrenches are counted where a monitor sees them
            publish()
            wrench.publish(bad)
            st = probe.diag.get("planner: inputs")
            return st is not None and st.level == DiagnosticStatus.WARN and "wrenches" in \
                st.message and int(dict((kv.key, kv.value) for kv in st.values)["wrenches"]) > 0
        probe.wait_for(diagnosed, "the dropped wrenches in a diagnostic", timeout=30,
                       procs=procs)
        assert procs.exited() == {}
    for msg in probe.trajectories:
        assert all(np.all(np.isfinite(p.positions)) for p in msg.points)


def test_joint_states_stamped_before_the_one_before_are_dropped_and_counted(probe, tmp_path,
                                                                            hubrobo):
    q = [float(hubrobo.stance_q()[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", run(PLANNER, "robot:=hubrobo"))
        publish = fake_robot(probe, list(hubrobo.joint_names), q)
        old = JointState(name=list(hubrobo.joint_names), position=q)
        old.header.stamp.sec = 1  # 1970: from another clock, or a replay behind the robot

        def counted():
            publish()
            publish.joints.publish(old)
            st = probe.diag.get("planner: inputs")
            return st is not None and int(dict((kv.key, kv.value)
                                               for kv in st.values)["joint_states"]) > 0
        probe.wait_for(counted, "the dropped joint_states in a diagnostic", timeout=60,
                       procs=procs)
        log = (tmp_path / "logs" / "planner.log").read_text()
    assert "older than the one before it" in log


def test_an_unknown_gripper_state_is_an_error_hold(probe, tmp_path, hubrobo):
    """A support reporting 7: not grasping, and an error the planner holds on (a pull on it
    would otherwise go unwatched)."""
    q = [float(hubrobo.stance_q()[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", run(PLANNER, "robot:=hubrobo"))
        publish = fake_robot(probe, list(hubrobo.joint_names), q)

        def planned():
            publish()
            return any(e["kind"] == "phase_start" for e in probe.events)
        probe.wait_for(planned, "a first phase", timeout=120, procs=procs)
        publish.states["rf"].publish(UInt8(data=7))

        def held():  # the event, and the hold at the controller
            publish()
            return any(e["kind"] == "error" for e in probe.events) and \
                bool(probe.trajectories) and len(probe.trajectories[-1].points) == 1
        probe.wait_for(held, "the error hold", timeout=30, procs=procs)
    (error,) = [e for e in probe.events if e["kind"] == "error"]
    assert "gripper rf reports state 7" in error["reason"]


def test_stale_joint_states_make_it_hold_with_an_error(probe, tmp_path, hubrobo):
    q = [float(hubrobo.stance_q()[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "stale_timeout:=0.5",
                                   "wait_for_subscribers:=1"))  # the probe
        publish = fake_robot(probe, list(hubrobo.joint_names), q)

        def planned():  # a live robot first: the planner plans, with its planning time
            publish()
            st = probe.diag.get("planner")
            return any(e["kind"] == "phase_start" for e in probe.events) and st is not None \
                and dict((kv.key, kv.value) for kv in st.values).get("last_plan_ms")
        probe.wait_for(planned, "a first phase and its planning time", timeout=120,
                       procs=procs)
        start = next(e for e in probe.events if e["kind"] == "phase_start")
        assert start["plan_ms"] > 0
        # then the joint states stop coming
        probe.wait_for(lambda: any(e["kind"] == "hold" for e in probe.events)
                       and probe.diag["planner"].level == DiagnosticStatus.ERROR,
                       "the hold on stale input", timeout=60, procs=procs)
    hold = next(e for e in probe.events if e["kind"] == "hold")
    assert "older than 0.5 s" in hold["reason"]


def test_a_tension_past_the_safety_fraction_slows_the_swing(probe, tmp_path):
    """Parameters from a YAML file (as `--params-file` passes them): a safety fraction so
    low that the first swing's reaction passes it. The planner slows the rest of the swing,
    plans again, and still completes the step."""
    params = tmp_path / "planner.yaml"
    params.write_text("planner:\n  ros__parameters:\n    robot: dual_arm\n    method: ramp\n"
                      "    alpha: 0.0\n    swing_period: 2.0\n    safety_fraction: 0.05\n"
                      "    slowdown: 1.5\n    use_sim_time: true\n")
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", run(SIM, "robot:=dual_arm", "real_time_factor:=1.0"))
        procs.start("planner", [sys.executable, str(PLANNER), "--ros-args", "--params-file",
                                str(params)])
        probe.wait_for(lambda: any(e["kind"] in TERMINAL for e in probe.events),
                       "the end of the step", procs=procs)
    kinds = [e["kind"] for e in probe.events]
    assert "slowdown" in kinds and "goal_reached" in kinds, probe.events
    start = next(e for e in probe.events if e["kind"] == "phase_start")
    slow = next(e for e in probe.events if e["kind"] == "slowdown")
    goal = next(e for e in probe.events if e["kind"] == "goal_reached")
    # the rest of the swing took `slowdown` times as long, less half the easing-in's stretch
    assert start["t0"] < slow["t"] < start["t0"] + 2.0
    stretched_end = slow["t"] + 1.5 * slow["rest_s"] - 0.5 * slow["blend_s"] / 2
    assert stretched_end - 0.05 <= goal["t"] <= stretched_end + 0.5  # (the loop's latency)
    assert goal["t"] - start["t0"] > 2.0 + 0.4 * slow["rest_s"]


def test_a_detached_support_stops_the_stepping(probe, tmp_path):
    """A holding force far below the swing's reaction: a support gripper comes off in the
    first swing, and the planner holds and says why."""
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", run(SIM, "robot:=hubrobo", "real_time_factor:=1.0",
                                      "holding_force:=0.02"))
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "method:=bl",
                                   "use_sim_time:=true", "holding_force:=0.02"))
        # both: the two nodes' events reach the probe each as its publisher matched (a
        # transient-local history), so the simulator's may arrive after the planner's
        probe.wait_for(lambda: {"detached", "hold"} <= {e["kind"] for e in probe.events},
                       "the detachment and the planner's hold", procs=procs)
    detached = next(e for e in probe.events if e["kind"] == "detached")
    hold = next(e for e in probe.events if e["kind"] == "hold")
    assert detached["t"] <= hold["t"], probe.events  # (both on simulation time)
    assert "detached" in hold["reason"]


def test_tunable_parameters_act_from_the_next_phase_and_fixed_ones_are_refused(hubrobo):
    """``ros2 param set`` on a running planner: alpha, method, the LRST weights and the
    monitor's thresholds take effect (the next planned phase uses them); the robot and the
    gait's geometry are read-only, and a bad value is refused with its reason, changing
    nothing."""
    from rclpy.parameter import Parameter

    from ramp_planner.distribution import SwingCoupling
    from ramp_planner.lrst import LrstSolver
    from ramp_planner.planner_node import Planner
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Planner(context=context)
    try:
        results = node.set_parameters([
            Parameter("alpha", value=0.8), Parameter("method", value="ramp_qp"),
            Parameter("w_force", value=2.0), Parameter("safety_fraction", value=0.5),
            Parameter("swing_coupling", value="full"), Parameter("lrst_solver", value="ipopt")])
        assert all(r.successful for r in results), [r.reason for r in results]
        assert node.schedule.settings.weights.lin == 2.0
        assert node.schedule.settings.swing_coupling is SwingCoupling.FULL
        assert node.schedule.settings.lrst_solver is LrstSolver.IPOPT
        assert node.executive.tunables.monitor.safety_fraction == 0.5
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            phase = node.schedule.plan_next(hubrobo.stance_q(), 0.0)
        assert (phase.plan.method, phase.plan.alpha) == ("ramp_qp", 0.8)
        assert [s.lrst_solver for s in phase.plan.diagnostics.swings] == ["ipopt"]
        assert phase.lrst_solver == "ipopt" and "Solve_Succeeded" in phase.lrst_status
        for param, reason in ((Parameter("method", value="fast"), "method must be one of"),
                              (Parameter("swing_coupling", value="half"),
                               "swing_coupling must be one of"),
                              (Parameter("lrst_solver", value="bobyqa"),
                               "lrst_solver must be one of"),
                              (Parameter("alpha", value=1.5), "out of range"),
                              (Parameter("robot", value="dual_arm"), "read-only"),
                              (Parameter("stride", value=0.1), "read-only")):
            (res,) = node.set_parameters([param])
            assert not res.successful and reason in res.reason
        cfg = node.schedule.settings
        assert (cfg.method, cfg.alpha, cfg.swing_coupling, cfg.lrst_solver) == (
            "ramp_qp", 0.8, SwingCoupling.FULL, LrstSolver.IPOPT)
        assert node.get_parameter("stride").value == 0.08
    finally:
        node.stop()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_a_planner_stopped_mid_gait_stops_the_robot(probe, tmp_path):
    """Ctrl-C on a stepping planner: before it exits (code 0) it sends a hold, one point at
    the measured joints with zero velocity, in place of the phase ahead, whose gripper
    commands nobody would send."""
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", run(SIM, "robot:=hubrobo", "real_time_factor:=1.0"))
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "method:=ramp", "alpha:=0.5",
                                   "use_sim_time:=true",
                                   "wait_for_subscribers:=2"))  # the simulator and the probe
        # the leg's motion sent on (past its gate: the gripper reported open)
        probe.wait_for(lambda: any(e["kind"] == "released" for e in probe.events)
                       and probe.trajectories and len(probe.trajectories[-1].points) > 1,
                       "the first leg phase under way", timeout=120, procs=procs)
        before = len(probe.trajectories)
        codes = procs.stop(["planner"])
        # it has exited, and it waited for the acks: what it sent is here, to be taken
        probe.wait_for(lambda: any(e["kind"] == "hold" for e in probe.events)
                       and any(len(t.points) == 1 for t in probe.trajectories[before:]),
                       "the planner's last word", timeout=10)
        for _ in range(10):  # anything still queued behind it
            probe.executor.spin_once(timeout_sec=0.05)
        log = (tmp_path / "logs" / "planner.log").read_text()
    assert codes == {"planner": 0}, log[-2000:]
    holds = [k for k, t in enumerate(probe.trajectories) if len(t.points) == 1]
    assert holds and holds[-1] == len(probe.trajectories) - 1, "a trajectory after the hold"
    assert np.allclose(probe.trajectories[-1].points[0].velocities, 0.0)
    assert [e["reason"] for e in probe.events if e["kind"] == "hold"] == [
        "the planner is shutting down"]
    assert "shutting down: holding the measured joints" in log


def _children(pid: int) -> set[int]:
    from pathlib import Path
    out = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    from pathlib import Path
    try:  # a zombie is gone for our purpose
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (OSError, IndexError):
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_planning_process_dies_with_a_killed_planner(tmp_path):
    """The planning child has a process group of its own (a Ctrl-C to the planner's group
    is the planner's to handle) and dies with the planner even when the planner is killed
    outright, in the middle of the solvers' build."""
    import os
    import signal
    # an empty cache: the child compiles C for seconds, and would go on long after the kill
    env = {**os.environ, "RAMP_CACHE_DIR": str(tmp_path / "cache")}
    with ProcessGroup(tmp_path / "logs") as procs:
        planner = procs.start("planner", run(PLANNER, "robot:=hubrobo"), env=env)
        deadline = time.monotonic() + 60
        def planning():  # (multiprocessing's resource tracker is a child too)
            from pathlib import Path
            return [c for c in _children(planner.pid)
                    if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]
        while not planning():
            assert planner.alive() and time.monotonic() < deadline, "no planning process"
            time.sleep(0.05)
        (child,) = planning()
        while os.getpgid(child) != child:  # it leaves the group once its imports are done
            assert time.monotonic() < deadline, "the planning process kept the planner's group"
            time.sleep(0.05)
        assert os.getpgid(planner.pid) != child
        os.kill(planner.pid, signal.SIGKILL)  # the planner only, not its group
        deadline = time.monotonic() + 2.0  # at once (a build of its own would take seconds)
        while _alive(child):
            assert time.monotonic() < deadline, "the planning process outlived the planner"
            time.sleep(0.05)


@pytest.mark.parametrize("opens_after", [0.35, None])
def test_a_limb_lifts_only_once_its_gripper_has_opened(probe, tmp_path, hubrobo, opens_after):
    """The gripper handshake, with a fake robot whose lh gripper is slow to open (after
    0.35 s, 0.1 s being planned) or never opens (it grasps at once): the planner holds the
    leg (pause events) until the gripper reports open, then goes on; one that never opens
    makes it hold with an error once gripper_timeout has passed. Until the gripper reports
    open, no trajectory the controller gets moves the leg: its motion waits at the gate."""
    from std_msgs.msg import Bool
    q = [float(hubrobo.stance_q()[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    commands = []  # (wall time, grasp?) of the lh commands
    probe.node.create_subscription(Bool, topics.gripper_command("lh"),
                                   lambda m: commands.append((time.monotonic(), m.data)),
                                   qos.COMMAND)
    received = []  # (wall time, trajectory)
    probe.node.create_subscription(JointTrajectory, topics.JOINT_TRAJECTORY,
                                   lambda m: received.append((time.monotonic(), m)), qos.COMMAND)
    opened = [math.inf]  # wall time the fake gripper reported open
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "method:=bl",
                                   "wait_for_subscribers:=1", "gripper_timeout:=1.0"))
        publish = fake_robot(probe, list(hubrobo.joint_names), q)
        state, last = [1], [0.0]

        def step():
            if time.monotonic() - last[0] < 0.01:  # the fake robot at 100 Hz, not flat out
                return False
            last[0] = time.monotonic()
            publish()
            release = next((t for t, grasp in commands if not grasp), None)
            want = 1 if commands and commands[-1][1] else (
                0 if release is not None and opens_after is not None
                and time.monotonic() - release >= opens_after else state[0])
            if want != state[0]:
                state[0] = want
                publish.states["lh"].publish(UInt8(data=want))
                if want == 0:
                    opened[0] = min(opened[0], time.monotonic())
            # phase 2 is planned once phase 0 (lh's leg phase) has ended
            return any(e["kind"] == "error" or (e["kind"] == "phase_start" and e["phase"] == 2)
                       for e in probe.events)
        probe.wait_for(step, "the handshake's outcome", timeout=120, procs=procs)
    kinds = [e["kind"] for e in probe.events]
    # the release's pauses (on a loaded machine the fake gripper's grasp report may come
    # late too: a pause of the grasp's)
    pauses = [e for e in probe.events if e["kind"] == "pause" and not e.get("at_gate")
              and e["verb"] == "open"]
    assert commands and pauses and all(p["limb"] == "lh" for p in pauses)
    lh = [k for k, n in enumerate(hubrobo.joint_names) if n.startswith("lh_")]
    before = [m for t, m in received if t < opened[0]]
    assert before  # the leg phase's trajectories, sent while the gripper held
    for msg in before:
        order = [list(msg.joint_names).index(hubrobo.joint_names[k]) for k in lh]
        moved = np.abs(np.array([p.positions for p in msg.points])[:, order]
                       - np.array(q)[lh]).max()
        assert moved < 1e-9, f"a trajectory moved lh by {moved} before its gripper opened"
    if opens_after is None:
        error = next(e for e in probe.events if e["kind"] == "error")
        assert "gripper lh did not open" in error["reason"]
        released_at = pauses[0]["t"] - pauses[0]["waiting_s"]  # the release's due time
        # gripper_timeout (1 s) after it should have opened (grip_time, 0.1 s, after the
        # command), not before; the planner's timer may tick late on a loaded machine (a run
        # beside the suite made it 1.31 s), so the upper bound only says it is that timeout
        assert 1.05 <= error["t"] - released_at <= 1.6 and len(pauses) >= 5
    else:
        assert "error" not in kinds
        # it waited about as long as the gripper took, a grip_time (0.1 s) at a time
        assert 0.25 <= pauses[-1]["waiting_s"] <= opens_after + 0.1


@pytest.mark.parametrize("bad", ["nan", "names", "length"])
def test_bad_joint_states_in_a_live_walk_hold_the_robot_and_nothing_detaches(
        probe, tmp_path, hubrobo, bad):
    """A burst of bad joint_states beside the simulator's, in the middle of a swing: the
    planner holds, and its hold reaches the controller whatever the bad samples held (the
    robot's own joints, finite, inside the limits), so no phase runs on without its gripper
    commands and nothing detaches."""
    latest = {}

    def on_joints(msg):
        if list(msg.name) == list(hubrobo.joint_names) and np.all(np.isfinite(msg.position)):
            latest["msg"] = msg  # the simulator's (the probe hears its own bad ones too)
    probe.node.create_subscription(JointState, topics.JOINT_STATES, on_joints, qos.STREAM)
    inject = probe.node.create_publisher(JointState, topics.JOINT_STATES, qos.STREAM)
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", run(SIM, "robot:=hubrobo"))
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "method:=ramp", "alpha:=0.5",
                                   "use_sim_time:=true"))
        probe.wait_for(lambda: any(e["kind"] == "released" for e in probe.events),
                       "the first swing under way", timeout=120, procs=procs)
        before = len(probe.trajectories)
        # until the planner holds: a loaded machine may starve the planner of a short burst
        burst_end = time.monotonic() + 30.0
        while time.monotonic() < burst_end and not any(e["kind"] == "hold"
                                                       for e in probe.events):
            good = latest["msg"]
            msg = JointState(name=list(good.name), position=list(good.position))
            # a hair after the simulator's latest: not dropped as older than the one before
            msg.header.stamp = cv.to_time(cv.from_time(good.header.stamp) + 0.002)
            if bad == "nan":
                msg.position[4] = math.nan
            elif bad == "names":
                msg.name[4] = "lh_jointX"
            else:
                msg.position = msg.position[:-1]
            inject.publish(msg)
            probe.executor.spin_once(timeout_sec=0.01)
        probe.wait_for(lambda: any(e["kind"] == "hold" for e in probe.events), "the hold",
                       timeout=30, procs=procs)
        hold_t = next(e["t"] for e in probe.events if e["kind"] == "hold")
        # the robot held for 3 s of simulated time: nothing detached
        probe.wait_for(lambda: probe.odom is not None
                       and cv.from_time(probe.odom.header.stamp) > hold_t + 3.0,
                       "3 s after the hold", timeout=60, procs=procs)
    kinds = [e["kind"] for e in probe.events]
    assert "detached" not in kinds and "grasp_failed" not in kinds, probe.events
    hold = next(e for e in probe.events if e["kind"] == "hold")
    assert "bad measured state" in hold["reason"]
    after = probe.trajectories[before:]
    assert after and len(after[-1].points) == 1, "no hold reached the controller"
    point = after[-1].points[0]
    assert list(after[-1].joint_names) == list(hubrobo.joint_names)
    lower = np.concatenate([lb.lower for lb in hubrobo.limbs.values()])
    upper = np.concatenate([lb.upper for lb in hubrobo.limbs.values()])
    assert np.all(np.isfinite(point.positions)) and np.allclose(point.velocities, 0.0)
    assert np.all(lower <= point.positions) and np.all(point.positions <= upper)
    # nothing was accepted after the hold: the simulator reported no rejection of it
    assert not any(e["kind"] == "error" for e in probe.events), probe.events


def test_with_terrain_from_the_topic_it_waits_for_the_cloud_then_plans_on_it(probe, tmp_path,
                                                                             hubrobo):
    """terrain_source:=topic: with the robot's state in, the planner says it waits for
    terrain/points and sends nothing; a latched cloud of a rough asteroid (a perception's)
    starts it, and its first leg lands on that surface, not on z = 0."""
    from ramp_msgs_py import terrain_msgs
    from ramp_planner.ground import stance_on
    from ramp_planner.kinematics import gripper_placements
    from ramp_planner.terrain import AsteroidSpec, asteroid
    rough = asteroid(AsteroidSpec(seed=5, rms_m=0.003, correlation_m=0.02, size_m=1.0))
    q0 = stance_on(hubrobo, rough)
    joints = list(hubrobo.joint_names)
    q = [float(q0[i]) for lb in hubrobo.limbs.values() for i in lb.q_idx]
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", run(PLANNER, "robot:=hubrobo", "terrain_source:=topic"))
        publish = fake_robot(probe, joints, q)

        def waits():
            publish()
            st = probe.diag.get("planner")
            return st is not None and topics.TERRAIN_POINTS in st.message
        probe.wait_for(waits, "a diagnostic naming terrain/points", timeout=60, procs=procs)
        assert probe.trajectories == []
        cloud = probe.node.create_publisher(terrain_msgs.PointCloud2, topics.TERRAIN_POINTS,
                                            qos.LATCHED)
        xs, ys, heights = rough.grid()
        gx, gy = np.meshgrid(xs, ys)
        cloud.publish(terrain_msgs.terrain_points(np.stack([gx, gy, heights], axis=-1)))

        def planned():
            publish()
            return len(probe.trajectories) >= 2 and any(
                e["kind"] == "phase_start" for e in probe.events)
        probe.wait_for(planned, "the first phases", timeout=120, procs=procs)
    # the first leg's planned path (its marker) ends on the cloud's surface, not on z = 0
    path = next(np.array([[p.x, p.y, p.z] for p in m.points]) for m in probe.markers
                if m.ns == "swing_path")
    landing = path[-1]
    assert rough.distance(landing[None])[0] == pytest.approx(0.0, abs=1e-4)
    assert abs(landing[2]) > 5e-4
