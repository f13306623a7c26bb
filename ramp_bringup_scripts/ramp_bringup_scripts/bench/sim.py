"""Simulator benchmarks: simulated seconds per wall second for HubRobo at 1 kHz, all four
grippers grasping while the joints follow a trajectory; the physics core alone, on the flat
plane (``sim_rtf_core``) and on the rough asteroid (``sim_rtf_core_rough``, measured side by
side), the core's reference path beside it (``sim_rtf_core_reference``: SimParams.compiled_step
off, so ``sim_compiled_speedup`` is the compiled step's gain), and through the sim_bridge
node over DDS (``sim_rtf_node``, measured on the /clock it publishes, as fast as it can run:
real_time_factor 0)."""
from __future__ import annotations

import gc
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from ..processes import ProcessGroup

SIM_SECONDS = 0.25  # core, per repetition
REPEATS = 40  # the best repetition counts (timeit's rule: other load only slows it)
NODE_WALL_SECONDS = 5.0
# the rough asteroid of the scenarios' order of roughness, its seed fixed so that every run
# measures the same ground
ROUGH = "{kind: asteroid, seed: 7, rms_m: 0.003, correlation_m: 0.05}"


def _timed_steps(sim, steps: int) -> list[float]:
    """Wall seconds of ``steps`` physics steps, REPEATS times, with the garbage collector
    off, as timeit has it (what the planner's benchmarks left behind is not the physics')."""
    walls = []
    gc.collect()
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(REPEATS):
            start = time.perf_counter()
            sim.step(steps)
            walls.append(time.perf_counter() - start)
    finally:
        if enabled:
            gc.enable()
    return walls


def _wiggle(joint_names, q0, duration: float, points: int = 50):
    """A gentle joint-space sway (+-0.02 rad) that keeps every gripper attached."""
    t = np.linspace(duration / points, duration, points)
    phase = np.arange(len(q0))
    pos = q0 + 0.02 * np.sin(2 * np.pi * 0.5 * t[:, None] + phase)
    vel = 0.02 * 2 * np.pi * 0.5 * np.cos(2 * np.pi * 0.5 * t[:, None] + phase)
    vel[-1] = 0.0
    return list(joint_names), t, pos, vel


def core(terrain: str = "", compiled: bool = True) -> float:
    from ramp_planner.robots import load_robot
    from ramp_planner.terrain import load_terrain
    from ramp_sim_bridge.simulator import SimParams, Simulator

    robot = load_robot("hubrobo")
    sim = Simulator(robot, SimParams.for_robot(robot, compiled_step=compiled),
                    terrain=load_terrain(terrain))
    assert sim.params.physics_rate == 1000.0
    sim.set_trajectory(*_wiggle(robot.joint_names, sim.joint_positions(),
                                SIM_SECONDS * (REPEATS + 1)))
    sim.step(100)  # warm-up
    steps = int(SIM_SECONDS * sim.params.physics_rate)
    walls = _timed_steps(sim, steps)
    rtf = steps * sim.dt / min(walls)
    detached = [e for e in sim.events if e["kind"] == "detached"]
    path = (f"compiled, {sim._compiled.reference_steps} of {sim.steps} steps by the reference"
            if sim._compiled is not None else "reference path")
    print(f"core ({sim.surface.source['kind']}, {path}): {REPEATS} x {steps} steps, "
          f"best {min(walls):.3f} s "
          f"({1e6 * min(walls) / steps:.1f} us/step), median {np.median(walls):.3f} s; "
          f"RTF best {rtf:.1f}, median {steps * sim.dt / np.median(walls):.1f}; "
          f"max gripper force {np.abs(sim.forces).max():.3g} N; detachments {len(detached)}")
    return rtf


def node() -> float:
    import rclpy
    from ament_index_python.packages import get_package_prefix
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from ramp_msgs_py import conversions as cv
    from ramp_msgs_py import qos, topics
    from ramp_planner.robots import load_robot
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    exe = Path(get_package_prefix("ramp_sim_bridge")) / "lib" / "ramp_sim_bridge" / "sim_bridge"
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID",
                                                         str(1 + os.getpid() % 100)))
    os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
    group = ProcessGroup(tempfile.mkdtemp(prefix="ramp_bench_"))
    group.start("sim_bridge", [str(exe), "--ros-args", "-p", "robot:=hubrobo",
                               "-p", "real_time_factor:=0.0", "-p", "physics_rate:=1000"],
                env=env)
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = Node("bench_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    clocks, joints = [], [0]
    probe.create_subscription(Clock, topics.CLOCK,
                              lambda m: clocks.append((time.monotonic(),
                                                       cv.from_time(m.clock))), qos.STREAM)
    probe.create_subscription(JointState, topics.JOINT_STATES,
                              lambda m: joints.__setitem__(0, joints[0] + 1), qos.STREAM)
    pub = probe.create_publisher(JointTrajectory, topics.JOINT_TRAJECTORY, qos.COMMAND)
    try:
        deadline = time.monotonic() + 60.0
        while (pub.get_subscription_count() == 0 or not clocks) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if not clocks:
            raise RuntimeError("sim_bridge did not come up")
        robot = load_robot("hubrobo")
        stance = [robot.stance_q()[robot.model.joints[robot.model.getJointId(j)].idx_q]
                  for j in robot.joint_names]
        pub.publish(cv.joint_trajectory(*_wiggle(robot.joint_names, np.array(stance), 1000.0)))
        clocks.clear()
        joints[0] = 0
        end = time.monotonic() + NODE_WALL_SECONDS
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        if len(clocks) < 2:
            raise RuntimeError("sim_bridge published no clock while measured")
        (w0, s0), (w1, s1) = clocks[0], clocks[-1]
        rtf = (s1 - s0) / (w1 - w0)
        print(f"node: {s1 - s0:.2f} sim s in {w1 - w0:.2f} wall s, RTF {rtf:.1f}; received "
              f"{len(clocks)} clock and {joints[0]} joint_states messages")
        return rtf
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=context)
        group.stop(grace=20.0)


def touching() -> None:
    """Not a key: what a step costs while the ground is queried every step, HubRobo on the
    rough asteroid with lf open, held 5 mm above the ground (below its max_height: queried,
    not touched) and pressed 10 mm into it (detail for the README)."""
    from ramp_planner.kinematics import limbs_ik_world
    from ramp_planner.robots import load_robot
    from ramp_planner.terrain import load_terrain
    from ramp_sim_bridge.simulator import SimParams, Simulator

    robot = load_robot("hubrobo")
    for what, offset in (("held 5 mm above the ground", 0.005),
                         ("pressed on the ground", -0.01)):
        sim = Simulator(robot, SimParams.for_robot(robot, holding_force=50.0),
                        terrain=load_terrain(ROUGH))
        sim.command_gripper("lf", False)
        goal = sim.joint_positions()
        goal[:3] = limbs_ik_world(robot, sim.q, {"lf": sim.dyn.P[0] + [0, 0, offset]})["lf"]
        sim.set_trajectory(robot.joint_names, [0.5], [goal], [np.zeros(len(goal))])
        sim.step(2000)  # there, and settled
        steps = int(SIM_SECONDS * sim.params.physics_rate)
        walls = _timed_steps(sim, steps)
        assert bool(sim.ground_forces[0].any()) == (offset < 0)
        print(f"core (rough, lf {what}): {1e6 * min(walls) / steps:.1f} us/step, "
              f"RTF best {steps * sim.dt / min(walls):.1f}")


def run() -> dict[str, float]:
    flat, reference, rough = core(), core(compiled=False), core(ROUGH)
    touching()
    return {"sim_rtf_core": flat, "sim_rtf_core_rough": rough,
            "sim_rtf_core_reference": reference, "sim_compiled_speedup": flat / reference,
            "sim_rtf_node": node()}
