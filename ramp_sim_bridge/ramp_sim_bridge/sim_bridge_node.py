"""sim_bridge: the emulated robot on its ground behind the hardware's ROS 2 interface.

It owns time: a physics thread steps the core (``simulator.Simulator``) in chunks of one
publish period, publishes ``clock`` and every stream stamped with simulation time, and paces
itself to ``real_time_factor`` x wall time (0: as fast as the machine allows). Subscriptions
only queue commands; the physics thread applies them between chunks. The ground (the
``terrain`` parameter) is published once, latched, as ``terrain/points`` and
``terrain/marker``. This module converts messages and calls the core; nothing physical
happens here.

    ros2 run ramp_sim_bridge sim_bridge --ros-args -p robot:=hubrobo
"""
from __future__ import annotations

import collections
import dataclasses
import functools
import sys
import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.node import Node
from ramp_msgs_py import conversions as cv
from ramp_msgs_py import qos, terrain_msgs, topics
from ramp_msgs_py.node_process import run_node
from ramp_msgs_py.enums import GripperState
from ramp_msgs_py.params import declare, float_param, int_param, text_param, with_defaults
from ramp_planner.description import builtin_names
from ramp_planner.kinematics import IKError
from ramp_planner.robots import load_robot
from ramp_planner.terrain import TerrainError, load_terrain
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Bool, String, UInt8
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker

from .commands import Command, GripperCommand, TrajectoryCommand, UnreadableCommand
from .events import WARNINGS, EventKind
from .simulator import G0, SimParams, Simulator
from .terrain_view import surface_grid

# Wall s the physics may fall behind its pace and still catch up. real_time_factor is a
# ceiling, as Gazebo's: a longer lag is dropped, not run off flat out, since a burst of
# simulated time would stretch every command's latency in simulated time by the burst's
# speed-up (a trajectory then arrives after its own start, or its end).
MAX_LAG_S = 0.02

# All read-only: the simulator is built from them at start-up, so a change while it runs
# is refused (with rclpy's "read-only" reason) rather than silently ignored.
_float = functools.partial(float_param, read_only=True)  # the table below reads better short
_int = functools.partial(int_param, read_only=True)


PARAMETERS = (
    ("robot", "hubrobo", ParameterDescriptor(
        description=f"a built-in robot ({' | '.join(builtin_names())}) or the path of a robot "
        "description's YAML", read_only=True)),
    text_param("terrain", "", "the ground: '' or 'flat' (z = 0), a terrain YAML's path, or "
               "the same mapping inline, e.g. {kind: asteroid, seed: 7, rms_m: 0.003, "
               "correlation_m: 0.05}"),
    _float("real_time_factor", 1.0, 0.0, 1000.0,
           "simulated s per wall s; 1.0 like hardware, 0 as fast as possible"),
    _float("contact_stiffness", 4000.0, 1.0, 1e7, "gripper contact spring, N/m"),
    _float("contact_damping", 1.0, 0.0, 1e4, "gripper contact damper, N s/m"),
    _float("holding_force", 0.0, 0.0, 1e4, "tensile normal force that detaches a gripper, N; "
           "0: each gripper's, from the robot description"),
    _float("gravity", 1e-6 * G0, 0.0, 20.0,
           "gravity along world -z, m/s^2 (1e-6 G; out of the dual-arm's plane)"),
    _float("grasp_tolerance", 0.0, 0.0, 0.1, "a grasp succeeds this close to the surface, m; "
           "0: each gripper's, from the robot description"),
    _float("grip_close_time", 0.0, 0.0, 1.0, "s from a grasp command until the gripper holds, "
           "where it is then (0: at the command); keep it below the gait's grip_time less "
           "0.05 s, or the planner pauses grasps"),
    _float("ground_friction", 0.0, 0.0, 2.0, "Coulomb's coefficient of the ground where a "
           "point touches it without grasping (an open gripper, a knee); 0: none"),
    _float("torsional_stiffness", 50.0, 0.0, 1e6, "bolted limb: torsional spring, N m/rad"),
    _float("torsional_damping", 0.2, 0.0, 1e4, "bolted limb: torsional damper, N m s/rad"),
    # the joint controller's (the robot description's mode): defaults from the description
    _float("pd_kp", 3.0, 0.0, 1e4, "PD torque loop: stiffness, N m/rad"),
    _float("pd_kd", 0.05, 0.0, 1e3, "PD torque loop: damping, N m s/rad"),
    _float("velocity_kp", 5.0, 0.0, 1e4, "velocity control: position gain, 1/s"),
    _float("velocity_kv", 5.0, 0.0, 1e4, "velocity servo: gain, N m s/rad"),
    _float("max_start_ahead", 10.0, 0.1, 3600.0,
           "refuse a trajectory that starts further ahead of the clock (a sender on another "
           "clock), s"),
    _int("physics_rate", 1000, 100, 100000, "physics steps per simulated second"),
    _float("publish_rate", 100.0, 1.0, 10000.0, "streams per simulated second"),
    _float("diagnostics_rate", 10.0, 0.1, 1000.0, "diagnostics per simulated second"),
    # the hardware an ideal emulation leaves out (SimParams): all off by default
    _float("servo_lag", 0.0, 0.0, 1.0, "velocity control: first-order lag of the drive's "
           "velocity command, s (0: an ideal drive)"),
    _float("wrench_noise_force", 0.0, 0.0, 100.0,
           "F/T sensors: noise per axis and physics step, standard deviation, N"),
    _float("wrench_noise_moment", 0.0, 0.0, 100.0,
           "F/T sensors: noise per axis and physics step, standard deviation, N m"),
    _float("wrench_filter_cutoff", 0.0, 0.0, 50000.0,
           "F/T sensors: first-order low-pass corner, Hz (0: none; below half physics_rate)"),
    _int("noise_seed", 0, 0, 2 ** 31 - 1, "seed of the F/T sensors' noise"),
    ("initial_grasp", True, ParameterDescriptor(
        description="start with every gripper grasping at the stance", read_only=True)),
    ("compiled_step", True, ParameterDescriptor(
        description="the common physics step as one compiled function (false: every step "
        "through the reference path; the same physics)", read_only=True)),
    ("interpolate_from_desired_state", True, ParameterDescriptor(
        description="a new trajectory starts from the last setpoint, not the measured state "
        "(as joint_trajectory_controller's option)", read_only=True)),
)


GAINS = ("pd_kp", "pd_kd", "velocity_kp", "velocity_kv")


class SimBridge(Node):
    """The emulated robot node. Raises ValueError (or a ParameterException) on bad
    parameters, before anything is published."""

    def __init__(self, **kwargs):
        super().__init__("sim_bridge", **kwargs)
        declare(self, PARAMETERS[:1])  # the robot first: it gives the gains' defaults
        get = lambda n: self.get_parameter(n).value  # noqa: E731
        self.robot = load_robot(get("robot"))
        control = self.robot.description.control
        declare(self, with_defaults(PARAMETERS[1:], {g: getattr(control, g) for g in GAINS}))
        # every SimParams field is a parameter of the same name (physics_rate an integer;
        # a holding force or tolerance of 0: each gripper's own)
        values = {f.name: get(f.name) for f in dataclasses.fields(SimParams)}
        terrain = self._terrain(get("terrain"))
        params = SimParams(**dict(values, physics_rate=float(values["physics_rate"]),
                                  holding_force=values["holding_force"] or None,
                                  grasp_tolerance=values["grasp_tolerance"] or None)).validate()
        self.rtf = get("real_time_factor")
        self.chunk = int(round(params.physics_rate / get("publish_rate")))
        if self.chunk < 1:
            raise ValueError(f"publish_rate = {get('publish_rate')} exceeds physics_rate = "
                             f"{params.physics_rate}")
        self.diag_every = max(1, int(round(get("publish_rate") / get("diagnostics_rate"))))
        try:
            self.sim = Simulator(self.robot, params, terrain=terrain)
        except (TerrainError, IKError) as exc:  # the robot cannot stand on it
            raise ValueError(f"parameter terrain = {get('terrain')!r}: {_line(exc)}") from None
        self.limbs = self.sim.limbs

        self.pub_joints = self.create_publisher(JointState, topics.JOINT_STATES, qos.STREAM)
        self.pub_odom = self.create_publisher(Odometry, topics.ODOM, qos.STREAM)
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, qos.STREAM)
        self.pub_events = self.create_publisher(String, topics.EVENTS, qos.EVENTS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.STREAM)
        self.pub_description = self.create_publisher(String, topics.ROBOT_DESCRIPTION,
                                                      qos.LATCHED)
        self.pub_wrench = {lb: self.create_publisher(WrenchStamped, topics.gripper_wrench(lb),
                                                     qos.STREAM) for lb in self.limbs}
        self.pub_state = {lb: self.create_publisher(UInt8, topics.gripper_state(lb), qos.LATCHED)
                          for lb in self.limbs}
        self.pub_terrain_points = self.create_publisher(PointCloud2, topics.TERRAIN_POINTS,
                                                        qos.LATCHED)
        self.pub_terrain_marker = self.create_publisher(Marker, topics.TERRAIN_MARKER,
                                                        qos.LATCHED)
        # thread-safe appends / pops
        self._inbox: collections.deque[Command] = collections.deque()
        self.create_subscription(JointTrajectory, topics.JOINT_TRAJECTORY, self._on_trajectory,
                                 qos.COMMAND)
        for lb in self.limbs:
            self.create_subscription(
                Bool, topics.gripper_command(lb),
                lambda msg, lb=lb: self._inbox.append(GripperCommand(lb, bool(msg.data))),
                qos.COMMAND)
        self.pub_description.publish(String(data=self.robot.urdf_xml))
        self._publish_terrain()
        self._states: dict = {}
        self._msgs = None  # the stream messages, refilled at every publish
        self._publish_gripper_states()
        self._flush_events()
        self.measured_rtf = 0.0
        self.failure = ""  # why the physics stopped: run_node then ends the node, exit code 1
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="physics", daemon=True)
        # what a run changes from the robot's defaults (a lag, a closing time, friction ...)
        defaults = SimParams.for_robot(self.robot)
        changed = [f"{f.name} {getattr(params, f.name)}" for f in dataclasses.fields(SimParams)
                   if f.name != "physics_rate"
                   and getattr(params, f.name) != getattr(defaults, f.name)]
        self.get_logger().info(
            f"{self.robot.name}: physics {params.physics_rate:g} Hz, publishing every {self.chunk} "
            f"steps, real_time_factor {self.rtf:g}"
            + (f"; set: {', '.join(changed)}" if changed else ""))

    def _terrain(self, value: str):
        """The ``terrain`` parameter's ground; ValueError naming the parameter."""
        try:
            return load_terrain(value)
        except TerrainError as exc:
            raise ValueError(f"parameter terrain = {value!r}: {_line(exc)}") from None

    def _publish_terrain(self) -> None:
        """The ground, once (latched): its samples as a cloud and as a mesh, stamped at the
        simulation's start."""
        grid = surface_grid(self.sim.surface, self.sim.base_pose()[0])
        self.pub_terrain_points.publish(terrain_msgs.terrain_points(grid, self.sim.t))
        self.pub_terrain_marker.publish(terrain_msgs.terrain_marker(grid, self.sim.t))

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        self.get_logger().info(f"physics stopped at t = {self.sim.t:.3f} s (simulation time)")

    # --- commands (executor thread: queue only) ----------------------------------------------
    def _on_trajectory(self, msg: JointTrajectory) -> None:
        try:
            self._inbox.append(TrajectoryCommand(*cv.joint_trajectory_to_arrays(msg)))
        except Exception as exc:  # a malformed message must not kill the node
            self._inbox.append(UnreadableCommand(f"unreadable trajectory: {exc}"))

    def _apply_commands(self) -> None:
        while self._inbox:
            command = self._inbox.popleft()
            if self.sim.apply(command) and isinstance(command, TrajectoryCommand):
                self.get_logger().debug(f"trajectory of {len(command.times)} points accepted")

    # --- physics thread ---------------------------------------------------------------------
    def _run(self) -> None:
        sim = self.sim
        wall0, sim0 = time.monotonic(), sim.t
        window_wall, window_sim = wall0, sim0
        ticks = 0
        try:
            self._publish_streams()
            while not self._stop.is_set() and rclpy.ok(context=self.context):
                self._apply_commands()
                sim.step(self.chunk)
                if not sim.is_finite():
                    self._fail("simulation diverged", f"non-finite state at t = {sim.t:.3f} s")
                    return
                self._publish_streams()
                self._flush_events()
                self._publish_gripper_states()
                ticks += 1
                now = time.monotonic()
                if ticks % self.diag_every == 0:
                    if now > window_wall:
                        self.measured_rtf = (sim.t - window_sim) / (now - window_wall)
                    window_wall, window_sim = now, sim.t
                    self._publish_diagnostics()
                if self.rtf > 0.0:
                    delay = wall0 + (sim.t - sim0) / self.rtf - now
                    if delay > 0.0:
                        self._stop.wait(delay)
                    elif delay < -MAX_LAG_S:  # behind: never faster than the factor
                        wall0, sim0 = now, sim.t
                # (no yield when running flat out: the interpreter's switch interval lets the
                # executor thread take commands; sleep(0) would hand the core to other
                # processes on a busy machine)
        except Exception as exc:  # report, never die silently
            if rclpy.ok(context=self.context):
                self._fail("physics stopped", repr(exc))

    def _fail(self, what: str, reason: str) -> None:
        """The physics cannot go on: say so on every channel a supervisor watches (the log,
        an error event, an ERROR diagnostic), then let run_node end the node with code 1."""
        self.get_logger().error(f"{what}: {reason}; stopping")
        self.failure = f"{what}: {reason}"  # (stop() waits for this thread's last words)
        try:
            self.sim.emit(EventKind.ERROR, what=what, reason=reason)
            self._flush_events()
            self._publish_diagnostics()
            self.pub_events.wait_for_all_acked(Duration(seconds=1.0))  # it must get out
        except Exception as exc:  # noqa: BLE001 - a channel down must not hide the failure
            self.get_logger().error(f"could not report it: {exc!r}")

    def _publish_streams(self) -> None:
        """Clock, joint_states, odom and wrenches of this instant. The messages are built once
        (``cv`` builders, which check finiteness) and then refilled in place: the state was
        checked finite by the caller, and this runs at publish rate x real-time factor."""
        sim, t = self.sim, self.sim.t
        stamp = cv.to_time(t)
        pos, quat = sim.base_pose()
        lin, ang = sim.base_twist()
        if self._msgs is None:
            self._msgs = (cv.clock(t),
                          cv.joint_state(sim.joint_names, sim.joint_positions(),
                                         sim.joint_velocities(), sim.joint_efforts(), t),
                          cv.odometry(pos, quat, lin, ang, t),
                          [cv.wrench_stamped(*(w[i] for w in sim.measured_wrenches), t)
                           for i in range(len(self.limbs))])
        clock, joints, odom, wrenches = self._msgs
        clock.clock = stamp
        self.pub_clock.publish(clock)
        joints.header.stamp = stamp
        joints.position = sim.joint_positions().tolist()
        joints.velocity = sim.joint_velocities().tolist()
        joints.effort = sim.joint_efforts().tolist()
        self.pub_joints.publish(joints)
        odom.header.stamp = stamp
        pose, twist = odom.pose.pose, odom.twist.twist
        p, o = pose.position, pose.orientation
        p.x, p.y, p.z = pos.tolist()
        o.x, o.y, o.z, o.w = quat.tolist()
        tl, ta = twist.linear, twist.angular
        tl.x, tl.y, tl.z = lin.tolist()
        ta.x, ta.y, ta.z = ang.tolist()
        self.pub_odom.publish(odom)
        # what the surface applies at each gripper: its grasp's force, or the ground's push
        # on it while it is open (an F/T sensor at the gripper would feel both), as the
        # sensor reads it (the truth unless its noise or filter is set)
        forces, moments = (w.tolist() for w in sim.measured_wrenches)
        for i, lb in enumerate(self.limbs):
            w = wrenches[i]
            w.header.stamp = stamp
            f, m = w.wrench.force, w.wrench.torque
            f.x, f.y, f.z = forces[i]
            m.x, m.y, m.z = moments[i]
            self.pub_wrench[lb].publish(w)

    def _publish_gripper_states(self) -> None:
        for lb, state in self.sim.states.items():
            if self._states.get(lb) != state:
                self._states[lb] = state
                self.pub_state[lb].publish(UInt8(data=int(state)))

    def _flush_events(self) -> None:
        for ev in self.sim.pop_events():
            self.pub_events.publish(cv.event(**ev))
            # rclpy wants one severity per call site
            if ev.kind in WARNINGS:
                self.get_logger().warning(f"event {dict(ev)}")
            else:
                self.get_logger().info(f"event {dict(ev)}")

    def _publish_diagnostics(self) -> None:
        sim, robot = self.sim, self.robot.name
        statuses = [cv.diagnostic_status(
            f"sim_bridge: gripper {g.limb}", "warn" if g.state == GripperState.DETACHED else "ok",
            g.state.name.lower(),
            {"state": g.state.name.lower(), "force_N": f"{g.force_N:.6g}",
             "pull_N": f"{g.pull_N:.6g}",
             "reaction_margin_N": "bolted" if g.margin_N is None else f"{g.margin_N:.6g}"},
            robot) for g in sim.gripper_readings()]
        statuses.append(cv.diagnostic_status(
            "sim_bridge: timing", "error" if self.failure else "ok", self.failure or "running",
            {"sim_time_s": f"{sim.t:.6f}", "real_time_factor_set": f"{self.rtf:g}",
             "real_time_factor_measured": f"{self.measured_rtf:.4g}"}, robot))
        self.pub_diag.publish(cv.diagnostic_array(sim.t, statuses))


def _line(exc: Exception) -> str:
    """An error's text on one line (a YAML parser's spans several)."""
    return " ".join(str(exc).split())


def main(args=None) -> int:
    """Init, build (validating the parameters), spin, shut down cleanly."""
    return run_node(SimBridge, "sim_bridge", args)


if __name__ == "__main__":
    sys.exit(main())
