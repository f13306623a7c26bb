"""The RAMP planner node: plans each gait phase from the measured state and drives the robot
through joint_trajectory_controller/joint_trajectory and the gripper commands.

    ros2 run ramp_planner planner --ros-args -p robot:=hubrobo -p method:=ramp -p alpha:=0.5

A thin adapter: it declares and checks the parameters, turns messages into the core's
measurements (measurements.py), ticks the executive (execution.py: phases, gripper commands
and handshake, pause, slowdown, hold, goal) at ``rate`` Hz of its clock, and publishes what
the executive decides. The phases are planned in a thread (planning.py) and a child process
(worker.py). See ramp_planner/README.md for its topics and parameters.
"""
from __future__ import annotations

import sys
import threading
import time
import traceback

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from ramp_msgs_py import conversions as cv
from ramp_msgs_py import qos, terrain_msgs, topics
from ramp_msgs_py.node_process import run_node
from ramp_msgs_py.params import declare
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Bool, String, UInt8
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from .commands import GripperCommand
from .execution import (HOLD_S, Event, Executive, Hold, Level, Log, Motion, Tunables, first_line,
                        handshake_for)
from .gait import gait_for, goal_distance
from .ground import surface_for, terrain_parameter
from .lrst import LrstWeights, check_lrst_solver
from .measurements import BasePose, JointSample, Measurements
from .distribution import check_swing_coupling
from .methods import check_method
from .parameters import PARAMETERS, for_robot
from .planning import PlanningThread, missing_subscribers
from .reaction import ReactionMonitor
from .robots import load_robot
from .schedule import PlanSettings
from .status import pulls, statuses
from .terrain import HeightMap, TerrainError
from .worker import RemoteSchedule

# swing paths blue and the base path pink, as in the paper's figures; reactions red
BLUE, PINK, RED = (0.1, 0.3, 1.0, 1.0), (1.0, 0.4, 0.7, 1.0), (1.0, 0.1, 0.1, 1.0)
ANNOUNCE_TICK_S = 0.5  # wall s between looks at what it waits for
TERRAIN_SOURCES = ("parameter", "topic")


class Planner(Node):
    """Raises ValueError or a ParameterException on bad parameters, before publishing."""

    def __init__(self, **kwargs):
        super().__init__("planner", **kwargs)
        declare(self, PARAMETERS[:1])  # the robot first: it gives the gait's defaults
        get = lambda n: self.get_parameter(n).value  # noqa: E731
        self.robot = load_robot(get("robot"))
        declare(self, for_robot(self.robot.description))
        method = check_method(get("method"))
        check_swing_coupling(get("swing_coupling"))
        check_lrst_solver(get("lrst_solver"))
        handshake = handshake_for(get("grip_time"), get("rate"))
        self.limbs = self.robot.limb_names
        source = get("terrain_source")
        if source not in TERRAIN_SOURCES:
            raise ValueError(f"terrain_source must be one of {', '.join(TERRAIN_SOURCES)}, "
                             f"not {source!r}")
        # from the topic: planned on once it has come (the measurements wait for it)
        self.terrain = terrain_parameter(self.robot, get("terrain") if source == "parameter"
                                         else "")
        values = {name: get(name) for name, _, _ in PARAMETERS}
        gait = gait_for(self.robot, values)
        # the phases are planned in a child process (worker.py): planning holds the GIL
        self.schedule = RemoteSchedule(self.robot, gait, method, get("alpha"),
                                       goal_distance(self.robot.description, values),
                                       self.terrain)
        self.wait_for = (get("wait_for_subscribers"), get("wait_for_event_subscribers"))
        self.use_sim_time = get("use_sim_time")
        self.executive = Executive(
            self.robot, self.schedule, self._tunables(), start_delay=get("start_delay"),
            handshake=handshake, use_sim_time=self.use_sim_time,
            clock_published=lambda: self.count_publishers(topics.CLOCK) > 0,
            terrain=self.terrain)
        self._apply_settings()
        self.measured = Measurements(
            self.limbs, terrain_topic=topics.TERRAIN_POINTS if source == "topic" else "")
        self._dropped_said = self.measured.dropped  # at the last diagnostics

        self.pub_traj = self.create_publisher(JointTrajectory, topics.JOINT_TRAJECTORY,
                                              qos.COMMAND)
        self.pub_grip = {limb: self.create_publisher(Bool, topics.gripper_command(limb),
                                                     qos.COMMAND) for limb in self.limbs}
        self.pub_events = self.create_publisher(String, topics.EVENTS, qos.EVENTS)
        self.pub_base = self.create_publisher(MultiDOFJointTrajectory, topics.BASE_TRAJECTORY,
                                              qos.COMMAND)
        self.pub_markers = self.create_publisher(MarkerArray, topics.MARKERS, qos.STREAM)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.STREAM)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joints, qos.STREAM)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, qos.STREAM)
        for limb in self.limbs:
            self.create_subscription(UInt8, topics.gripper_state(limb),
                                     lambda m, limb=limb: self._on_gripper_state(limb, m),
                                     qos.LATCHED)
            self.create_subscription(WrenchStamped, topics.gripper_wrench(limb),
                                     lambda m, limb=limb: self._on_wrench(limb, m), qos.STREAM)
        if source == "topic":
            self.create_subscription(PointCloud2, topics.TERRAIN_POINTS, self._on_terrain,
                                     qos.LATCHED)
        # The executive is called under one lock, from the loop and the planning thread.
        self._lock = threading.Lock()
        self.planning = PlanningThread(self.executive, self.schedule, self._lock, self.now,
                                       self._emit, self._subscribers_missing)
        self.create_timer(1.0 / get("rate"), self._tick)
        # on wall time: with use_sim_time and no /clock yet, timers on the node's clock never
        # fire, and the planner would wait in silence
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.5, self._publish_diagnostics, clock=steady)
        self.create_timer(ANNOUNCE_TICK_S, self._announce, clock=steady)
        # after the declarations: rclpy itself refuses read-only names and values out of range
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.planning.start()
        self.get_logger().info(
            f"{self.robot.name}: method {method}, alpha {get('alpha'):g}, loop {get('rate'):g} Hz, "
            f"swing coupling {get('swing_coupling')}, LRST by {get('lrst_solver')}, "
            f"limbs {', '.join(self.limbs)}, "
            f"{'simulation' if self.use_sim_time else 'wall'} time; it waits for joint_states, "
            f"odom, every gripper state and {self.wait_for[0]} trajectory and "
            f"{self.wait_for[1]} event subscriber(s)")

    # --- parameters ----------------------------------------------------------------------------
    def _tunables(self) -> Tunables:
        get = lambda n: self.get_parameter(n).value  # noqa: E731
        grippers = self.robot.description.grippers
        holding = get("holding_force") or {limb: g.holding_force for limb, g in grippers.items()}
        return Tunables(ReactionMonitor(holding, get("safety_fraction"),
                                        self.robot.surface_normal),
                        get("slowdown"), get("stale_timeout"), get("gripper_timeout"))

    def _apply_settings(self) -> None:
        """The planning parameters into the schedule (its next phase), the rest into the
        executive (at once); each swapped whole, never half changed."""
        get = lambda n: self.get_parameter(n).value  # noqa: E731
        self.schedule.settings = PlanSettings(
            get("method"), get("alpha"),
            LrstWeights(get("w_force"), get("w_moment"), get("w_hmax"), get("w_hmean")),
            get("manipulability_floor"), check_swing_coupling(get("swing_coupling")),
            check_lrst_solver(get("lrst_solver")))
        self.executive.set_tunables(self._tunables())

    def _check_parameters(self, params) -> SetParametersResult:
        checks = {"method": check_method, "swing_coupling": check_swing_coupling,
                  "lrst_solver": check_lrst_solver}
        for p in params:
            if p.name in checks:
                try:
                    checks[p.name](p.value)
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, params) -> None:
        self._apply_settings()
        changed = ", ".join(f"{p.name} = {p.value}" for p in params)
        self.get_logger().info(f"set {changed}; a planning one acts from the next phase "
                               "planned from now on (the one after any phase already queued)")

    # --- inputs --------------------------------------------------------------------------------
    def _on_joints(self, msg: JointState) -> None:
        names, pos, _, _, stamp = cv.joint_state_to_arrays(msg)
        refused = self.measured.take_joints(
            JointSample(names, pos, time.monotonic(), stamp, self.now()))
        if refused:  # a sample from another clock or a replay: the last good one stands
            self.get_logger().warning(f"dropped: {refused}", throttle_duration_sec=5.0)

    def _on_odom(self, msg: Odometry) -> None:
        p, quat, _, _, _ = cv.odometry_to_arrays(msg)
        self.measured.base = BasePose(p, quat)

    def _on_wrench(self, limb: str, msg: WrenchStamped) -> None:
        force, _, _ = cv.wrench_to_arrays(msg)
        if not self.measured.take_wrench(limb, force):
            self.get_logger().warning(f"dropped a non-finite wrench of gripper {limb}",
                                      throttle_duration_sec=5.0)


    def _on_terrain(self, msg: PointCloud2) -> None:
        """The ground from terrain/points: planned on from the next phase, its normals for
        the grasps at once; a cloud that is no height grid is refused with a warning."""
        try:
            terrain = HeightMap(*terrain_msgs.height_grid_from_points(msg),
                                source={"kind": "topic", "topic": topics.TERRAIN_POINTS})
            surface_for(self.robot, terrain)
        except (TerrainError, ValueError) as exc:
            self.get_logger().warning(f"{topics.TERRAIN_POINTS} refused: {exc}")
            return
        with self._lock:
            self.schedule.set_terrain(terrain)
            self.executive.set_terrain(terrain)
            self.measured.terrain_received = True
        self.get_logger().info(f"terrain from {topics.TERRAIN_POINTS}: "
                               f"{terrain.heights.shape[1]} x {terrain.heights.shape[0]} "
                               f"samples at {terrain.resolution:g} m")
    def _on_gripper_state(self, limb: str, msg: UInt8) -> None:
        self.measured.take_gripper_state(limb, msg.data)

    def _subscribers_missing(self) -> str:
        """What the first phase still waits for: a controller, a recorder (``wait_for``)."""
        return missing_subscribers(zip(
            (topics.JOINT_TRAJECTORY, topics.EVENTS), self.wait_for,
            (self.pub_traj.get_subscription_count(), self.pub_events.get_subscription_count())))

    # --- the loop ------------------------------------------------------------------------------
    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _tick(self) -> None:
        with self._lock:
            try:
                self._emit(self.executive.tick(self.now(), time.monotonic(), self.measured))
            except Exception as exc:  # noqa: BLE001 (a bug: out of the spin it would end the
                self.get_logger().error(traceback.format_exc())  # node, the robot running on)
                self._emit(self.executive.fail(self.now(), first_line(exc)))
            if self.executive.needs_plan:
                self.planning.wake()

    def _announce(self) -> None:
        with self._lock:
            log = self.executive.announcement(time.monotonic(), self.now(),
                                              self.planning.status)
        if log is not None:
            self._emit([log])

    def stop(self) -> None:
        """Before the node goes: stop a stepping robot where it is (execution.Executive.
        shutdown), then end the planning."""
        try:
            with self._lock:
                actions = self.executive.shutdown(self.now())
                self._emit(actions)
            if any(isinstance(a, Hold) for a in actions):
                # reliable, but a message still in flight dies with the node
                for pub in (self.pub_traj, self.pub_events):
                    pub.wait_for_all_acked(Duration(seconds=1.0))
        finally:
            self.planning.stop()

    # --- outputs -------------------------------------------------------------------------------
    def _emit(self, actions) -> None:
        """Publish what the executive decided, in its order."""
        for a in actions:
            if isinstance(a, Motion):
                self._publish_motion(a)
            elif isinstance(a, GripperCommand):
                self.pub_grip[a.limb].publish(Bool(data=a.grasp))
            elif isinstance(a, Event):
                self.pub_events.publish(cv.event(a.t, a.kind, **a.info))
            elif isinstance(a, Hold):  # one point, zero velocity, HOLD_S from now
                self.pub_traj.publish(cv.joint_trajectory(
                    a.joint_names, [HOLD_S], [a.positions], [np.zeros(len(a.joint_names))]))
            elif isinstance(a, Log):
                self._log(a)

    def _log(self, log: Log) -> None:
        # one call per level: rclpy refuses a call site whose severity changes
        logger = self.get_logger()
        if log.level is Level.ERROR:
            logger.error(log.text)
        elif log.level is Level.WARNING:
            logger.warning(log.text)
        elif log.level is Level.INFO:
            logger.info(log.text)
        else:
            logger.debug(log.text)

    def _publish_motion(self, m: Motion) -> None:
        # stamped with its absolute start: a controller that gets it late drops what is past
        self.pub_traj.publish(cv.joint_trajectory(m.joint_names, m.times, m.positions,
                                                  m.velocities, start=m.start))
        b = m.base
        self.pub_base.publish(cv.base_trajectory(b.times, b.positions, b.quaternions,
                                                 b.linear, b.angular, start=m.start))
        markers = MarkerArray()
        markers.markers.append(cv.line_marker("base_path", 0, b.positions, PINK, m.start))
        for i, path in enumerate(m.swing_paths):
            markers.markers.append(cv.line_marker("swing_path", i, path, BLUE, m.start))
        self.pub_markers.publish(markers)

    def _publish_diagnostics(self) -> None:
        now, measured = self.now(), self.measured
        with self._lock:
            found = statuses(self.executive, self.planning.status, measured, self._dropped_said)
            reactions = pulls(self.robot, self.executive.measured_q, measured)
        self._dropped_said = measured.dropped
        if reactions:
            self.pub_markers.publish(MarkerArray(markers=[
                cv.arrow_marker("reaction", p.index, p.point, 0.05 * p.force, RED, now)
                for p in reactions]))
        self.pub_diag.publish(cv.diagnostic_array(now, [
            cv.diagnostic_status(*s, self.robot.name) for s in found]))


def main(args=None) -> int:
    """Init, build (validating the parameters), spin, shut down cleanly."""
    return run_node(Planner, "planner", args)


if __name__ == "__main__":
    sys.exit(main())
