"""The simulator's compiled step (compiled_step.py) against Pinocchio (its integration, the
generalized force of the gripper forces, the ground points) and against the reference path
(SimParams.compiled_step = False) over runs that take both paths: grasps, a release, a
detachment, a gripper pressed into the ground, on flat and rough ground."""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from ramp_planner.kinematics import limbs_ik_world
from ramp_planner.lie import integrate_free_flyer
from ramp_planner.robots import load_robot
from ramp_planner.terrain import load_terrain
from ramp_sim_bridge import compiled_step
from ramp_sim_bridge.simulator import SimParams, Simulator

ROUGH = "{kind: asteroid, seed: 7, rms_m: 0.003, correlation_m: 0.05}"


def random_free_flyer_q(robot, rng):
    q = robot.stance_q().copy()
    q[:3] = rng.normal(size=3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] += 0.5 * rng.normal(size=q.size - 7)
    return q


@pytest.mark.parametrize("robot_name", ["hubrobo", "hexapod"])
def test_the_integration_is_pinocchio_s(robot_name):
    """q (+) dv against pin.integrate, for rotations from 1e-9 rad (the series) to 2 rad."""
    robot = load_robot(robot_name)
    model = robot.model
    q, dv = ca.SX.sym("q", model.nq), ca.SX.sym("dv", model.nv)
    f = ca.Function("f", [q, dv], [integrate_free_flyer(robot, q, dv)])
    rng = np.random.default_rng(3)
    for angle in (1e-9, 1e-5, 0.009, 0.011, 0.3, 2.0):
        for _ in range(5):
            q0 = random_free_flyer_q(robot, rng)
            step = rng.normal(size=model.nv)
            step[3:6] *= angle / np.linalg.norm(step[3:6])
            np.testing.assert_allclose(np.array(f(q0, step)).ravel(),
                                       pin.integrate(model, q0, step), rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("robot_name", ["hubrobo", "hexapod"])
def test_the_gripper_forces_act_through_pinocchio_s_jacobians(robot_name):
    """tau - tau_pd = sum_i J_i^T F_i with Pinocchio's frame Jacobians (LOCAL_WORLD_ALIGNED,
    linear rows); F the spring law at Pinocchio's gripper placements; the ground levels at
    the grippers' and the knees' (JOINT frames') placements."""
    robot = load_robot(robot_name)
    model, data = robot.model, robot.new_data()
    n = len(robot.limb_names)
    nj = model.nv - 6
    f = compiled_step.step_function(robot, 2 * n, knees=True)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = random_free_flyer_q(robot, rng)
        g, kc = rng.normal(size=3 * n), rng.uniform(1.0, 5.0, size=3 * n)
        out = f(q=q, v=np.zeros(model.nv), a=np.zeros(model.nv), h=0.0, G=g,
                setpoint=np.zeros(2 * nj), kc=kc, c=np.zeros(3 * n), ka=np.zeros(3 * n),
                pull_dirs=np.zeros(3 * n), hold=np.full(n, np.inf), part=np.ones(2 * n),
                select=[0.0, 0.0, 1.0], limit=10.0, gains=np.zeros(2 * nj),
                effort=np.ones(nj))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        points = np.array([data.oMf[lb.frame_id].translation for lb in robot.limbs.values()])
        force = g.reshape(n, 3) - kc.reshape(n, 3) * points
        np.testing.assert_allclose(np.array(out["F"]).reshape(n, 3), force, atol=1e-12)
        tau = sum(pin.getFrameJacobian(model, data, lb.frame_id,
                                       pin.LOCAL_WORLD_ALIGNED)[:3].T @ force[i]
                  for i, lb in enumerate(robot.limbs.values()))
        np.testing.assert_allclose(np.array(out["tau"]).ravel(), tau, atol=1e-11)
        knees = [data.oMi[model.frames[lb.frame_id].parentJoint].translation[2]
                 for lb in robot.limbs.values()]
        # no hold can fail: flag = max over the points of limit (+ margin) - level (z)
        lowest = min(points[:, 2].min(), min(knees))
        assert float(out["flag"]) == pytest.approx(10.0 + compiled_step.FLAG_MARGIN - lowest,
                                                   abs=1e-12)


def run(robot, terrain, compiled: bool):
    """A run through every case: a sway with all four grips, lf released and pressed into
    the ground, then grasped again, rf's femur lifted until its grip fails, and its free
    swing after."""
    params = SimParams.for_robot(robot, compiled_step=compiled)
    sim = Simulator(robot, params, terrain=load_terrain(terrain))
    assert (sim._compiled is not None) == compiled
    q0 = sim.joint_positions()
    t = np.linspace(0.05, 0.6, 12)
    sway = q0 + 0.01 * np.sin(2 * np.pi * t[:, None]) * np.cos(np.arange(q0.size))
    sim.set_trajectory(robot.joint_names, t, sway)
    sim.step(700)
    sim.command_gripper("lf", False)
    foot = sim.dyn.P[0].copy()
    goal = sim.joint_positions()
    goal[:3] = limbs_ik_world(robot, sim.q, {"lf": foot + [0, 0, -0.003]})["lf"]
    sim.set_trajectory(robot.joint_names, [0.3], [goal], [np.zeros(goal.size)])
    sim.step(300)
    pressed = sim.ground_forces[0].copy()
    goal[:3] = limbs_ik_world(robot, sim.q, {"lf": foot})["lf"]
    sim.set_trajectory(robot.joint_names, [0.2], [goal], [np.zeros(goal.size)])
    sim.step(400)
    sim.command_gripper("lf", True)
    lift = sim.joint_positions()
    lift[4] += 0.4  # rf femur up
    sim.set_trajectory(robot.joint_names, [0.4], [lift], [np.zeros(lift.size)])
    sim.step(800)
    return sim, pressed


@pytest.mark.parametrize("terrain", ["", ROUGH])
def test_a_run_is_the_reference_path_s_to_rounding(hubrobo, terrain):
    reference, pressed_ref = run(hubrobo, terrain, compiled=False)
    fast, pressed = run(hubrobo, terrain, compiled=True)
    assert pressed_ref[2] > 0.0 and np.allclose(pressed, pressed_ref, atol=1e-9)
    kinds = [e["kind"] for e in reference.events]
    assert "detached" in kinds and "released" in kinds and kinds.count("grasped") == 5
    assert [(e["kind"], e.get("limb"), e["t"]) for e in fast.events] == \
        [(e["kind"], e.get("limb"), e["t"]) for e in reference.events]
    for a, b in ((fast.q, reference.q), (fast.v, reference.v), (fast.forces, reference.forces),
                 (fast.ground_forces, reference.ground_forces),
                 (fast.tau_full, reference.tau_full), (fast.contacts.pull, reference.contacts.pull),
                 (fast.dyn.rows, reference.dyn.rows)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-8)
    # both paths were taken: the reference one at the press, the grasp and the detachment
    steps = fast._compiled.reference_steps
    assert 0 < steps < 0.9 * fast.steps


@pytest.mark.parametrize("block", [10, 1000])
def test_with_friction_a_run_is_the_reference_path_s_to_rounding(hubrobo, block):
    """HubRobo dropped onto the ground (1 g, no damping in the ground or the joints) with
    friction (mu 0.2): its feet bounce, so a foot tied to the ground leaves it within a
    reference step and the compiled steps after it must forget its tie, as the reference
    path does, or it lands again pulled towards where it last touched. The two paths agree
    to rounding, in the node's 10-step blocks and in long ones."""
    def drop(compiled):
        start = hubrobo.stance_q()
        start[2] += 0.002
        params = SimParams(contact_damping=0.0, pd_kd=0.0, gravity=9.81, initial_grasp=False,
                           ground_friction=0.2, compiled_step=compiled)
        sim = Simulator(hubrobo, params, q0=start)
        sim.dyn.v[2] = -0.05
        for _ in range(1000 // block):
            sim.step(block)
        return sim
    fast, reference = drop(True), drop(False)
    assert 0 < fast._compiled.reference_steps < fast.steps  # both paths taken
    np.testing.assert_allclose(fast.q, reference.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.v, reference.v, rtol=0, atol=1e-12)


def test_what_the_compiled_step_does_not_serve_says_why(dual_arm, hubrobo):
    assert Simulator(dual_arm).compiled_reason.startswith("a planar root")
    noisy = Simulator(hubrobo, SimParams.for_robot(hubrobo, wrench_noise_force=0.01))
    assert noisy._compiled is None and "sensor" in noisy.compiled_reason
    assert Simulator(hubrobo).compiled_reason == ""


def test_a_block_s_first_step_is_the_state_itself_whatever_aba_last_wrote(hubrobo):
    """h = 0 at a block's start: data.ddq (the next call's acceleration) may hold anything,
    even a NaN, from an earlier step or another Pinocchio call."""
    fast = Simulator(hubrobo)
    reference = Simulator(hubrobo, SimParams.for_robot(hubrobo, compiled_step=False))
    for sim in (fast, reference):
        sim.step(5)
    fast.dyn.data.ddq[:] = np.nan
    for sim in (fast, reference):
        sim.step(5)
    assert np.isfinite(fast.q).all()
    np.testing.assert_allclose(fast.q, reference.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.v, reference.v, rtol=0, atol=1e-12)
