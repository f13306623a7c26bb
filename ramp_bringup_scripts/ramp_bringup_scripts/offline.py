"""Plan a scenario offline with the planning core and execute it in the simulator core.

    python -m ramp_bringup_scripts.offline --scenario hubrobo_pmd [--cycles 1]
        [--swing-coupling alpha|full]

The scenario (a name or a YAML path) names its robot (a built-in or a description's YAML)
and its terrain, which both the plan and the simulator take.

The paper's own workflow (trajectories and IK computed offline, then tracked by the joint
controllers): no ROS, no closed loop. It shows what the plan does to the grippers in the
physics, before the planner node closes the loop over DDS. ``--swing-coupling`` plans with
the other reading of Eq. (8) (distribution.SwingCoupling; the planner node plans with the
lab's, ``alpha``).
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np


def scenario_terrain(scenario):
    """The scenario's terrain (ramp_planner.terrain), as both nodes take it; None: flat."""
    from ramp_planner.terrain import load_terrain
    return load_terrain(scenario.terrain) if scenario.terrain else None


def sim_params(robot, scenario):
    """The simulator core's parameters of a scenario (its sim section, but the node's pace)."""
    from ramp_sim_bridge.simulator import SimParams
    sim = {k: v for k, v in scenario.sim.items() if k != "real_time_factor"}
    return SimParams.for_robot(robot, **sim)


def plan_scenario(robot, scenario, cycles: int = 1, swing_coupling: str | None = None):
    """The scenario's plan, as its planner node would make it phase by phase;
    ``swing_coupling`` None: the scenario's (its planner's ``swing_coupling``, else the
    lab's reading). LRST's solver is the scenario's planner's ``lrst_solver`` (the node's
    default, sqp)."""
    from ramp_planner.gait import gait_for
    from ramp_planner.plan import plan_crawl, plan_single_step
    from ramp_planner.gait import CrawlGait
    gait = gait_for(robot, scenario.planner)
    if swing_coupling is None:
        swing_coupling = scenario.planner.get("swing_coupling", "alpha")
    solver = scenario.planner.get("lrst_solver", "sqp")
    if isinstance(gait, CrawlGait):
        return plan_crawl(robot, gait, scenario.method, scenario.alpha, cycles=cycles,
                          swing_coupling=swing_coupling, terrain=scenario_terrain(scenario),
                          lrst_solver=solver)
    return plan_single_step(robot, gait, scenario.method, scenario.alpha,
                            swing_coupling=swing_coupling, lrst_solver=solver)


def execute(robot, plan, sim_params, settle: float = 0.5, terrain=None) -> dict:
    """Track the plan's joint trajectory and gripper commands in the simulator core, on
    ``terrain`` (None: flat); the reactions the grasping grippers feel, detachments, how far
    the base went and how far it turned at most. A plan cut short by its verdict ends at
    rest like any other; one cut before it moved (a single sample) leaves the joints held
    where they start."""
    from ramp_sim_bridge.simulator import Simulator
    sim = Simulator(robot, sim_params, q0=plan.q[0], terrain=terrain)
    t = plan.t - plan.t[0]
    columns = [list(plan.joint_names).index(n) for n in sim.joint_names]
    if len(t) > 1 and not sim.set_trajectory(sim.joint_names, t[1:],
                                             plan.joint_positions[1:, columns],
                                             plan.joint_velocities[1:, columns]):
        raise ValueError(f"the simulator refused the plan: {sim.pop_events()}")
    commands = sorted(c._replace(t=c.t - plan.t[0]) for c in plan.gripper_commands)
    end = t[-1] + settle
    block = max(1, int(round(0.01 / sim.dt)))  # look at the contacts every 10 ms
    pulls, forces, (base0, quat0) = [], [], (v.copy() for v in sim.base_pose())
    turned = 0.0  # the base's largest rotation from its start (summary.py's attitude)
    # the reaction figure as summary.py's: a bolted limb's F/T sensor, else every gripper
    bolted = robot.description.bolted
    sensed = np.array([limb in bolted or not bolted for limb in sim.limbs])
    k = 0
    while sim.t < end:
        while k < len(commands) and commands[k].t <= sim.t + 1e-9:
            sim.command_gripper(commands[k].limb, commands[k].grasp)
            k += 1
        sim.step(block)
        turned = max(turned, _angle_deg(sim.base_pose()[1], quat0))
        grasping = np.array([s == 1 for s in sim.states.values()], dtype=bool)
        if grasping.any():  # along each grasp's own normal, as summary.py's
            pulls.append(float(np.max(sim.contacts.pull[grasping])))
        if (grasping & sensed).any():
            forces.append(float(np.max(np.linalg.norm(sim.forces[grasping & sensed], axis=1))))
        if not grasping.any():
            break  # every gripper is off: the robot floats away
    events = sim.pop_events()
    detached = [e for e in events if e.get("kind") == "detached"]
    base1, quat1 = sim.base_pose()
    return {
        "sim_time_s": sim.t,
        "distance_advanced_m": float(base1[0] - base0[0]),
        "max_grf_N": max(forces, default=0.0),
        "max_pull_N": max(pulls, default=0.0),
        "holding_force_N": float(min(sim.contacts.holding_force)),  # the weakest gripper's
        "detachments": [{"t": round(e["t"], 3), "limb": e["limb"], "pull_N": e["pull_N"]}
                        for e in detached],
        "grasp_failures": [{"t": round(e["t"], 3), "limb": e["limb"]} for e in events
                           if e.get("kind") == "grasp_failed"],
        "floating": not any(s == 1 for s in sim.states.values()),
        "errors": [e for e in events if e.get("kind") == "error"],
        "base_attitude_deg": _angle_deg(quat1, quat0),
        "max_base_attitude_deg": turned,
    }


def _angle_deg(quat: np.ndarray, quat0: np.ndarray) -> float:
    """The rotation angle between two unit quaternions, degrees."""
    return math.degrees(2 * math.acos(min(1.0, abs(float(quat @ quat0)))))


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="ramp-offline", description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", required=True, help="a scenario's name or YAML path")
    parser.add_argument("--cycles", type=int, default=1, help="crawl cycles to plan (a crawl)")
    parser.add_argument("--swing-coupling", default=None, choices=("alpha", "full"),
                        help="the reading of Eq. (8) that MD plans with (default: the "
                        "scenario's, else the lab's, alpha)")
    opts = parser.parse_args(args)
    from ramp_planner.robots import load_robot

    from .scenarios import load_scenario
    try:
        scenario = load_scenario(opts.scenario)
        robot = load_robot(scenario.robot_description())
        params = sim_params(robot, scenario)
        t0 = time.perf_counter()
        plan = plan_scenario(robot, scenario, opts.cycles, opts.swing_coupling)
        t_plan = time.perf_counter() - t0
        result = execute(robot, plan, params, terrain=scenario_terrain(scenario))
    except (ValueError, FileNotFoundError) as exc:
        print(f"ramp-offline: {exc}", file=sys.stderr)
        return 2
    print(f"{scenario.name}: {robot.name}, method {scenario.method}, alpha {scenario.alpha}")
    print(f"  plan: {plan.t[-1] - plan.t[0]:.1f} s in {t_plan:.2f} s wall, verdict "
          f"{plan.diagnostics.verdict}")
    if not plan.ok:
        print(f"  reason: {plan.diagnostics.reason}")
    for key, value in result.items():
        print(f"  {key}: {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
