"""The simulator core against independent identities: the spring-damper law computed by hand
from forward kinematics, Newton-Euler for the whole robot, the detachment threshold,
momentum conservation without contact, the plane of the planar robot, energy under damping,
and the trajectory follower's interpolation."""
import itertools
import json
import re

import numpy as np
import pinocchio as pin
import pytest
from ramp_msgs_py.enums import GripperState
from ramp_msgs_py.events import encode as encode_event
from ramp_sim_bridge.commands import GripperCommand, TrajectoryCommand, UnreadableCommand
from ramp_sim_bridge.contact import ContactSet, Detachment
from ramp_sim_bridge.events import EventKind
from ramp_sim_bridge.joint_control import (TrajectoryError, TrajectoryFollower,
                                           make_trajectory)
from ramp_sim_bridge.simulator import SimParams, Simulator


def gripper_points(robot, q):
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([data.oMf[lb.frame_id].translation for lb in robot.limbs.values()])


def kicked(sim, seed=0, scale=0.02):
    rng = np.random.default_rng(seed)
    sim.dyn.v[:] = scale * rng.standard_normal(sim.dyn.v.size)


def test_contact_force_follows_the_spring_damper_law(hubrobo):
    p = SimParams(pd_kp=0.0, pd_kd=0.0, gravity=0.0)
    sim = Simulator(hubrobo, p)
    anchors = gripper_points(hubrobo, sim.q)
    kicked(sim)
    prev = anchors.copy()
    seen = 0.0
    for k in range(200):
        q_before = sim.q.copy()
        v_before = sim.v.copy()
        sim.step()
        pts = gripper_points(hubrobo, q_before)
        expected = (-p.contact_stiffness * (pts - anchors)
                    - p.contact_damping * (pts - prev) / sim.dt)
        np.testing.assert_allclose(sim.forces, expected, atol=1e-9)
        # the damper's velocity is the gripper velocity to O(dt) (from the second step: the
        # kick set v without a motion behind it)
        data = hubrobo.new_data()
        pin.forwardKinematics(hubrobo.model, data, q_before, v_before)
        vel = np.array([pin.getFrameVelocity(hubrobo.model, data, lb.frame_id,
                                             pin.LOCAL_WORLD_ALIGNED).linear
                        for lb in hubrobo.limbs.values()])
        if k:
            np.testing.assert_allclose((pts - prev) / sim.dt, vel, atol=1e-3)
        prev = pts
        seen = max(seen, np.abs(sim.forces).max())
    assert seen > 0.05  # the kick really loads the springs


def test_contact_forces_are_applied_to_the_robot(hubrobo):
    """Newton-Euler for the whole robot: the centroidal momentum changes at the rate of the
    external forces (gravity plus the gripper forces at their points)."""
    p = SimParams(pd_kp=0.5, pd_kd=0.01, gravity=9.81)  # a strong gravity, so that it counts too
    sim = Simulator(hubrobo, p)
    kicked(sim, seed=1)
    model, data = sim.dyn.model, sim.dyn.data
    mass = pin.computeTotalMass(model)
    for _ in range(50):
        q, v = sim.q.copy(), sim.v.copy()
        sim.step()
        a = (sim.v - v) / sim.dt
        dh = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a).vector
        com = data.com[0]
        pts = gripper_points(hubrobo, q)
        f = sim.forces
        np.testing.assert_allclose(dh[:3], f.sum(0) + mass * np.array([0, 0, -9.81]), atol=1e-8)
        np.testing.assert_allclose(dh[3:], np.cross(pts - com, f).sum(0), atol=1e-8)


def test_detachment_happens_at_the_holding_force_and_not_before():
    def grasped(damping=0.0):
        c = ContactSet(["a"], (), [0.0, 0.0, 1.0], stiffness=4000.0, damping=damping,
                       holding_force=0.9, grasp_tolerance=0.005, dt=1e-3)
        assert c.grasp(0, np.zeros(3))
        return c

    def at(x, z):
        return np.array([[x, 0.0, z]])

    for lift, detaches in ((0.9 / 4000 * 0.999, False), (0.9 / 4000 * 1.001, True)):
        c = grasped()
        detached = c.forces(at(0.0, lift))
        if detaches:
            # held still: all of the pull is the spring's
            assert detached == (Detachment("a", pytest.approx(4000 * lift),
                                           pytest.approx(4000 * lift),
                                           pytest.approx(0.0, abs=1e-9)),)
            assert c.state[0] == GripperState.DETACHED and np.all(c.force[0] == 0.0)
            assert c.forces(at(0.0, 2 * lift)) == () and np.all(c.force[0] == 0.0)  # gone
        else:
            assert detached == () and c.pull[0] == pytest.approx(4000 * lift)
            assert c.state[0] == GripperState.GRASPING
    # pushing into the surface never detaches, however hard
    c = grasped()
    assert c.forces(at(0.0, -0.05)) == () and c.force[0, 2] == pytest.approx(200.0)
    # a sideways stretch is not a pull
    assert grasped().forces(at(0.01, 0.0)) == ()
    # the damper counts: moving away fast pulls too (0.4 N of spring, 1.1 N of damper)
    c = grasped(damping=1.0)
    assert c.forces(at(0.0, -1e-3)) == ()
    (detachment,) = c.forces(at(0.0, 1e-4))
    assert detachment.pull == pytest.approx(0.4 + 1.1)
    assert (detachment.spring, detachment.damper) == (pytest.approx(0.4), pytest.approx(1.1))


def test_a_lifted_leg_detaches_when_its_pull_exceeds_the_holding_force(hubrobo):
    sim = Simulator(hubrobo, SimParams(gravity=0.0))
    q0 = sim.joint_positions()
    target = q0.copy()
    target[1] += 0.3  # lf femur up: the grasped lf gripper is pulled off the surface
    assert sim.set_trajectory(hubrobo.joint_names, [1.0], [target], [np.zeros(12)])
    pulls = []
    while sim.states["lf"] == GripperState.GRASPING and sim.t < 1.5:
        pulls.append(sim.contacts.pull[0])
        sim.step()
    detached = [e for e in sim.events if e["kind"] == "detached"]
    assert [e["limb"] for e in detached] == ["lf"]
    assert max(pulls) <= 0.9 < detached[0]["pull_N"]
    # a slow pull, the spring's nearly all; the parts sum to it
    event = detached[0]
    assert event["spring_pull_N"] + event["damper_pull_N"] == pytest.approx(event["pull_N"])
    assert event["spring_pull_N"] > 0.9 * event["pull_N"]
    assert set(event["ground_touching"]) <= set(sim.ground.labels)
    assert np.all(sim.forces[0] == 0.0)
    sim.step(200)  # it then moves freely with the leg
    assert gripper_points(hubrobo, sim.q)[0, 2] > 0.01


def test_momentum_stays_constant_without_contact_while_joints_move(hubrobo):
    start = hubrobo.stance_q()
    start[2] += 0.01  # 1 cm above the ground: the swinging feet never reach it
    sim = Simulator(hubrobo, SimParams(gravity=0.0, initial_grasp=False), q0=start)
    q0 = sim.joint_positions()
    swing = q0 + np.tile([0.4, 0.3, -0.3], 4)
    assert sim.set_trajectory(hubrobo.joint_names, [0.5, 1.0], [swing, q0],
                              [np.full(12, 0.5), np.zeros(12)])
    limb_momentum = 0.0
    for _ in range(100):
        sim.step(10)
        L = sim.dyn.momentum()
        joint_only = sim.v.copy()
        joint_only[:6] = 0.0
        limb_momentum = max(limb_momentum, np.abs(pin.computeCentroidalMomentum(
            sim.dyn.model, sim.dyn.data, sim.q, joint_only).vector).max())
        assert np.abs(L).max() < 1e-3 * limb_momentum + 1e-12
        assert not sim.ground_forces.any()
    assert limb_momentum > 0.01  # the joints really moved
    assert np.abs(sim.joint_positions() - q0).max() < 0.05  # and came back


def test_the_planar_robot_stays_in_its_plane(dual_arm):
    sim = Simulator(dual_arm)
    sim.command_gripper("swing", False)
    q0 = sim.joint_positions()
    up = q0.copy()
    up[3:] += [0.3, -0.4, 0.2]
    assert sim.set_trajectory(dual_arm.joint_names, [1.0, 2.0], [up, q0],
                              [np.full(6, 0.0), np.zeros(6)])
    data = dual_arm.new_data()
    for _ in range(20):
        sim.step(100)
        pin.forwardKinematics(dual_arm.model, data, sim.q)
        for j in range(1, dual_arm.model.njoints):
            assert abs(data.oMi[j].translation[2]) < 1e-12
            np.testing.assert_allclose(data.oMi[j].rotation[:, 2], [0, 0, 1], atol=1e-12)
        assert np.all(sim.forces[:, 2] == 0.0) and np.all(sim.moments[:, :2] == 0.0)
    fixed = sim.forces[0]
    assert np.linalg.norm(fixed) > 0.0  # the bolted limb carries the reaction
    assert sim.states["fixed"] == GripperState.GRASPING


def test_energy_stays_bounded_under_damping(hubrobo):
    sim = Simulator(hubrobo, SimParams(pd_kp=0.0, pd_kd=0.0, gravity=0.0))
    kicked(sim, seed=2, scale=0.05)
    e0 = sim.energy()
    energies = []
    for _ in range(300):
        sim.step(10)
        energies.append(sim.energy())
    assert max(energies) <= 1.01 * e0
    assert energies[-1] < 0.8 * e0  # the contact dampers (1 N s/m) dissipate it slowly


def test_the_velocity_servo_is_stable_and_holds(dual_arm):
    sim = Simulator(dual_arm)
    kicked(sim, seed=3, scale=0.1)
    q0 = sim.joint_positions()
    e0 = sim.dyn.kinetic_energy()
    kinetic = []
    for _ in range(30):
        sim.step(100)
        kinetic.append(sim.dyn.kinetic_energy())
    assert max(kinetic) <= e0 and kinetic[-1] < 1e-2 * e0
    assert np.abs(sim.joint_positions() - q0).max() < 0.05


def test_pd_torques_respect_the_effort_limits(hubrobo):
    sim = Simulator(hubrobo, SimParams(pd_kp=100.0))
    q0 = sim.joint_positions()
    assert sim.set_trajectory(hubrobo.joint_names, [0.1], [q0 + 0.5], None)
    limit = np.concatenate([lb.effort_limit for lb in hubrobo.limbs.values()])
    worst = 0.0
    for _ in range(50):
        sim.step()
        worst = max(worst, np.max(np.abs(sim.joint_efforts()) / limit))
    assert worst == pytest.approx(1.0)


def test_a_released_leg_follows_its_trajectory_and_holds_at_the_end(hubrobo):
    sim = Simulator(hubrobo, SimParams(pd_kp=3.0, pd_kd=0.05))
    sim.command_gripper("lf", False)
    q0 = sim.joint_positions()
    goal = q0.copy()
    goal[:3] += [0.2, 0.3, 0.2]
    assert sim.set_trajectory(hubrobo.joint_names, [1.0, 2.0], [(q0 + goal) / 2, goal],
                              [(goal - q0) / 2, np.zeros(12)])
    sim.step(1000)
    assert np.abs(sim.joint_positions()[:3] - (q0 + goal)[:3] / 2).max() < 0.03
    sim.step(2000)
    assert np.abs(sim.joint_positions()[:3] - goal[:3]).max() < 0.01
    assert set(sim.states.values()) == {GripperState.GRASPING, GripperState.OPEN}


@pytest.mark.parametrize("names,times,positions,reason", [
    (["nope"] + [f"lf_joint{k}" for k in (2, 3)], [1.0], [[0, 0, 0]], "unknown joints: nope"),
    (None, [1.0, 1.0], None, "strictly increasing"),
    (None, [1.0, 0.5], None, "strictly increasing"),
    (None, [1.0], [[np.nan] * 12], "not finite"),
    (None, [1.0], [[0.0] * 11], "expected 1 points of 12"),
])
def test_bad_trajectories_are_rejected_and_the_robot_holds(hubrobo, names, times, positions,
                                                          reason):
    sim = Simulator(hubrobo)
    names = list(hubrobo.joint_names) if names is None else names
    positions = [sim.joint_positions()] * len(times) if positions is None else positions
    held = sim.follower.q_des.copy()
    assert not sim.set_trajectory(names, times, positions)
    errors = [e for e in sim.events if e["kind"] == "error"]
    assert len(errors) == 1 and reason in errors[0]["reason"]
    sim.step(10)
    np.testing.assert_array_equal(sim.follower.q_des, held)


def test_velocities_beyond_the_urdf_limits_are_rejected_naming_the_joint(hubrobo):
    sim = Simulator(hubrobo)
    q0 = sim.joint_positions()
    limit = hubrobo.model.velocityLimit[-12:]
    fast = np.zeros(12)
    fast[4] = 2.0 * limit[4]  # lh_joint2 at twice its URDF speed, for an instant
    assert not sim.set_trajectory(hubrobo.joint_names, [0.5, 1.0], [q0, q0], [fast, np.zeros(12)])
    (error,) = [e for e in sim.events if e["kind"] == "error"]
    assert "velocities beyond the joint limits" in error["reason"]
    assert hubrobo.joint_names[4] in error["reason"]
    # at the limit it is accepted
    at_limit = fast * 0.5
    assert sim.set_trajectory(hubrobo.joint_names, [0.5, 1.0], [q0, q0], [at_limit, np.zeros(12)])


def test_a_start_far_ahead_of_the_clock_is_rejected_with_both_times(hubrobo):
    sim = Simulator(hubrobo, SimParams(max_start_ahead=10.0))
    sim.step(500)
    q0 = sim.joint_positions()
    wall = 1.797e9  # a sender stamping wall time while the simulator owns /clock
    assert not sim.set_trajectory(hubrobo.joint_names, [1.0], [q0], start=wall)
    (error,) = [e for e in sim.events if e["kind"] == "error"]
    assert "1797000000.000" in error["reason"] and "0.500" in error["reason"]
    assert "use_sim_time" in error["reason"]
    assert sim.set_trajectory(hubrobo.joint_names, [1.0], [q0], start=sim.t + 9.0)


def test_a_rejected_trajectory_stops_the_one_before_where_it_is(hubrobo):
    """The rejection holds the robot: what is left of the previous trajectory does not run."""
    sim = Simulator(hubrobo)
    sim.command_gripper("lf", False)
    q0 = sim.joint_positions()
    goal = q0.copy()
    goal[:2] += [0.3, 0.3]
    assert sim.set_trajectory(hubrobo.joint_names, [2.0], [goal], [np.zeros(12)])
    sim.step(500)  # a quarter of the way
    assert not sim.set_trajectory(hubrobo.joint_names, [1.0], [[np.nan] * 12])
    stopped = sim.follower.q_des.copy()
    assert 0.02 < stopped[0] - q0[0] < 0.28  # it had moved, and not all the way
    sim.step(2000)
    np.testing.assert_array_equal(sim.follower.q_des, stopped)
    np.testing.assert_array_equal(sim.follower.v_des, 0.0)
    assert abs(sim.joint_positions()[0] - stopped[0]) < 0.01


def test_grasp_needs_the_surface_and_release_opens(hubrobo):
    sim = Simulator(hubrobo, SimParams(initial_grasp=False))
    q = sim.q.copy()
    q[2] += 0.02  # the whole robot 2 cm above the surface
    sim.dyn.q = q
    assert not sim.command_gripper("lf", True)
    assert sim.events[-1]["kind"] == "grasp_failed" and sim.states["lf"] == GripperState.OPEN
    q[2] -= 0.018  # 2 mm: within the 5 mm tolerance
    sim.dyn.q = q
    assert sim.command_gripper("lf", True) and sim.states["lf"] == GripperState.GRASPING
    assert sim.command_gripper("lf", False) and sim.states["lf"] == GripperState.OPEN
    assert [e["kind"] for e in sim.events] == ["grasp_failed", "grasped", "released"]


def test_the_bolted_limb_cannot_be_released(dual_arm):
    sim = Simulator(dual_arm)
    assert not sim.command_gripper("fixed", False)
    assert sim.states["fixed"] == GripperState.GRASPING


def test_a_closing_gripper_grasps_after_its_closing_time_where_it_is_then(hubrobo):
    """grip_close_time 0.05 s: the gripper stays open (the ground's to push) for 50 steps
    after the command, then grasps at the point it has reached, not where it was told; a
    release meanwhile leaves it open; one that has left the surface by then fails."""
    sim = Simulator(hubrobo, SimParams(initial_grasp=False, grip_close_time=0.05))
    i = sim.limbs.index("lf")
    sim.dyn.v[hubrobo.limbs["lf"].v_idx] = [0.2, 0.0, 0.0]  # lf's yaw swings the gripper sideways
    told = gripper_points(hubrobo, sim.q)[i]
    assert sim.command_gripper("lf", True) and sim.command_gripper("lh", True)  # accepted
    sim.step(20)
    assert sim.command_gripper("lh", False)  # lh: released while closing
    sim.step(29)
    assert sim.states["lf"] == GripperState.OPEN and not sim.events
    sim.step(1)  # the 50th step
    assert sim.states["lf"] == GripperState.GRASPING
    (grasped,) = sim.events
    assert grasped["kind"] == "grasped" and grasped["limb"] == "lf" and grasped["t"] == 0.05
    now = gripper_points(hubrobo, sim.q)[i]
    assert np.linalg.norm(now - told) > 1e-4  # it moved while closing (0.7 mm)
    np.testing.assert_allclose(sim.contacts.anchor[i], now, rtol=0, atol=1e-12)
    sim.step(200)
    assert sim.states["lh"] == GripperState.OPEN and len(sim.events) == 1
    # lifted 2 cm while closing: no surface within the tolerance when it closes
    assert sim.command_gripper("rf", True)
    q = sim.q.copy()
    q[2] += 0.02
    sim.dyn.q = q
    sim.step(50)
    assert sim.events[-1]["kind"] == "grasp_failed" and sim.events[-1]["limb"] == "rf"
    assert sim.states["rf"] == GripperState.OPEN


@pytest.mark.parametrize("field,value", [("contact_stiffness", 0.0), ("holding_force", -1.0),
                                         ("physics_rate", 10.0), ("gravity", float("nan")),
                                         ("pd_kd", -0.1), ("velocity_kv", -1.0),
                                         ("grip_close_time", -0.01),
                                         ("ground_friction", -0.2)])
def test_bad_parameters_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        SimParams(**{field: value}).validate()


def test_a_step_too_long_for_the_contact_spring_is_refused(hubrobo):
    with pytest.raises(ValueError, match="raise physics_rate above"):
        Simulator(hubrobo, SimParams(contact_stiffness=1e6))
    Simulator(hubrobo, SimParams(contact_stiffness=1e6, physics_rate=5000.0))  # fine


@pytest.mark.parametrize("robot_name,params", [
    ("hubrobo", {"contact_damping": 100.0}),  # a stiff damper destabilises the step too
    ("dual_arm", {"torsional_damping": 5.0}),
])
def test_a_step_too_long_for_the_damper_is_refused_with_a_rate_that_works(robot_name, params):
    from ramp_planner.robots import load_robot
    robot = load_robot(robot_name)
    base = SimParams.for_robot(robot, **params)
    with pytest.raises(ValueError, match="raise physics_rate above") as err:
        Simulator(robot, base)
    rate = float(re.search(r"above (\d+) Hz", str(err.value)).group(1))
    sim = Simulator(robot, SimParams.for_robot(robot, physics_rate=rate * 1.05, **params))
    sim.step(int(0.2 * rate))  # at rest, no gravity in the plane: nothing may come off
    assert all(s == 1 for s in sim.states.values()) and np.all(np.isfinite(sim.q))


def test_follower_interpolates_like_jtc():
    f = TrajectoryFollower(np.zeros(1))
    traj = make_trajectory(["j"], ["j"], [1.0, 2.0], [[1.0], [0.0]], [[1.0], [0.0]], start=0.0)
    f.accept(traj, now=10.0, q_now=np.zeros(1), v_now=np.zeros(1))
    f.sample(9.0)  # before any sampling after acceptance: holds
    assert f.q_des[0] == 0.0
    for t, q, v in ((10.0, 0.0, 0.0), (11.0, 1.0, 1.0), (12.0, 0.0, 0.0)):
        f.sample(t)
        assert f.q_des[0] == pytest.approx(q) and f.v_des[0] == pytest.approx(v)
    # mid-segment of a cubic Hermite from (0, 0) to (1, 1) over 1 s: 0.5^2 (3 - 2 * 0.5)
    # - ... computed from the Hermite basis
    f.accept(traj, now=20.0, q_now=np.zeros(1), v_now=np.zeros(1))
    f.sample(20.5)
    s = 0.5
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    assert f.q_des[0] == pytest.approx(h01 * 1.0 + h11 * 1.0)
    f.sample(30.0)  # holds the last point
    assert f.q_des[0] == 0.0 and f.v_des[0] == 0.0 and not f.active
    # without velocities: linear; a future start does not wait (JTC interpolates from the
    # state at receipt to the first point, reached at start + time_from_start = 51 s)
    lin = make_trajectory(["j"], ["j"], [1.0], [[2.0]], None, start=50.0)
    f.accept(lin, now=40.0, q_now=np.zeros(1), v_now=np.zeros(1))
    f.sample(45.0)
    assert f.q_des[0] == pytest.approx(2.0 * 5 / 11) and f.v_des[0] == pytest.approx(2 / 11)
    f.sample(51.0)
    assert f.q_des[0] == pytest.approx(2.0) and f.v_des[0] == 0.0
    # points already in the past are dropped; a trajectory wholly in the past is refused
    late = make_trajectory(["j"], ["j"], [1.0, 3.0], [[5.0], [1.0]], None, start=60.0)
    f.accept(late, now=62.0, q_now=np.zeros(1), v_now=np.zeros(1))
    f.sample(62.5)
    assert f.q_des[0] == pytest.approx(0.5 * 1.0)
    with pytest.raises(TrajectoryError, match="ended at t = 51"):
        f.accept(lin, now=70.0, q_now=np.zeros(1), v_now=np.zeros(1))


def test_make_trajectory_refuses_what_jtc_refuses():
    with pytest.raises(TrajectoryError, match="last point's velocity must be zero"):
        make_trajectory(["j"], ["j"], [1.0, 2.0], [[1.0], [2.0]], [[0.0], [0.3]])
    with pytest.raises(TrajectoryError, match="outside the joint limits: b"):
        make_trajectory(["a", "b"], ["a", "b"], [1.0], [[0.0, 3.0]], None, 0.0,
                        lower=[-1.0, -1.0], upper=[1.0, 1.0])


def test_make_trajectory_reorders_to_the_robot_joints():
    traj = make_trajectory(["a", "b"], ["b", "a"], [1.0, 2.0], [[2.0, 1.0], [3.0, 1.0]],
                           [[0.0, 0.5], [0.0, 0.0]])
    np.testing.assert_array_equal(traj.positions, [[1.0, 2.0], [1.0, 3.0]])
    np.testing.assert_array_equal(traj.velocities, [[0.5, 0.0], [0.0, 0.0]])
    with pytest.raises(TrajectoryError, match="missing joints: b"):
        make_trajectory(["a", "b"], ["a"], [1.0], [[1.0]])


def _chunks(n, sizes):
    """n steps cut into chunks of the given sizes in turn (the last one shorter)."""
    out = []
    for size in itertools.cycle(sizes):
        if n <= 0:
            return out
        out.append(min(size, n))
        n -= out[-1]


@pytest.mark.parametrize("robot_name", ["hubrobo", "dual_arm"])
def test_the_physics_does_not_depend_on_how_the_steps_are_chunked(robot_name):
    """One step loop for both robots: PD torque (HubRobo), a velocity servo and a bolted limb
    (dual-arm). Its setpoints are sampled a block at a time; the same steps one by one or in
    odd chunks must be the same physics, through a detachment, a trajectory that ends
    mid-block and gripper commands between calls."""
    from ramp_planner.robots import load_robot
    robot = load_robot(robot_name)
    hubrobo = robot_name == "hubrobo"
    runs = []
    for sizes in ((1500,), (1, 7, 250, 999, 3)):
        sim = Simulator(robot, SimParams.for_robot(robot, gravity=0.0))
        q0 = sim.joint_positions()
        target = q0.copy()
        if hubrobo:
            target[1] += 0.3  # lf femur up: the grasped lf gripper is pulled off
        else:
            sim.command_gripper("swing", False)
            target[3:] += [0.3, -0.4, 0.2]
        assert sim.set_trajectory(robot.joint_names, [0.55], [target], [np.zeros(len(q0))])
        for steps, limb, grasp in ((600, "rh" if hubrobo else "swing", not hubrobo),
                                   (900, None, None)):
            for k in _chunks(steps, sizes):
                sim.step(k)
            if limb:
                sim.command_gripper(limb, grasp)
        runs.append((sim.q.copy(), sim.v.copy(), sim.forces.copy(), sim.moments.copy(),
                     sim.joint_efforts(), sim.pop_events(), sim.t))
    for a, b in zip(runs[0][:5], runs[1][:5]):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    assert runs[0][6] == runs[1][6] == pytest.approx(1.5)
    key = lambda events: [(e["t"], e["kind"], e.get("limb")) for e in events]  # noqa: E731
    assert key(runs[0][5]) == key(runs[1][5])
    kinds = {(e["kind"], e.get("limb")) for e in runs[0][5]}
    if hubrobo:
        assert {("detached", "lf"), ("released", "rh")} <= kinds
    else:
        assert ("released", "swing") in kinds and np.abs(runs[0][3]).max() > 0.0


@pytest.mark.parametrize("robot_name", ["hubrobo", "dual_arm"])
def test_the_joint_efforts_follow_the_robot_s_control_law(robot_name):
    """Each step's efforts from the setpoint of that step and the state it starts from: PD
    torque for HubRobo, velocity control through a servo for the dual-arm (with their own
    gains), clipped at the URDF's limits."""
    from ramp_planner.robots import load_robot
    robot = load_robot(robot_name)
    p = SimParams.for_robot(robot)
    sim = Simulator(robot, p)
    names = list(robot.joint_names)
    rows = [robot.model.joints[robot.model.getJointId(j)].idx_v for j in names]
    effort, speed = robot.model.effortLimit[rows], robot.model.velocityLimit[rows]
    q0 = sim.joint_positions()
    times = [0.1, 0.3]
    positions = [q0 + 0.05, q0 - 0.02]
    velocities = [np.full(len(q0), 0.2), np.zeros(len(q0))]
    assert sim.set_trajectory(names, times, positions, velocities)
    reference = TrajectoryFollower(q0)
    reference.accept(make_trajectory(names, names, times, positions, velocities), 0.0, q0,
                     np.zeros(len(q0)))
    for _ in range(400):  # past the end: holding
        q, v, t = sim.joint_positions(), sim.joint_velocities(), sim.t
        sim.step()
        reference.sample(t)
        q_des, v_des = reference.q_des, reference.v_des
        if robot_name == "hubrobo":
            expected = np.clip(p.pd_kp * (q_des - q) + p.pd_kd * (v_des - v), -effort, effort)
        else:
            v_cmd = np.clip(v_des + p.velocity_kp * (q_des - q), -speed, speed)
            expected = np.clip(p.velocity_kv * (v_cmd - v), -effort, effort)
        np.testing.assert_allclose(sim.joint_efforts(), expected, rtol=1e-9, atol=1e-12)
    assert not reference.active


def test_a_gripper_command_takes_effect_at_the_next_step(hubrobo):
    """A release drops the limb's force at once; a grasp anchors where the ground's spring on
    the open gripper is relaxed (it touches the ground here: the point moved up onto the
    plane z = 0), its damper at rest: the next step feels that spring's push, k times the
    depth, the one after the spring-damper law."""
    p = SimParams(gravity=0.0)
    sim = Simulator(hubrobo, p)
    kicked(sim, seed=4, scale=0.002)  # loads the springs, detaches nothing
    sim.step(300)
    assert np.abs(sim.forces[0]).max() > 1e-3
    assert sim.command_gripper("lf", False)
    assert np.all(sim.forces[0] == 0.0)
    sim.step(3)
    assert np.all(sim.forces[0] == 0.0) and np.abs(sim.forces[1:]).max() > 1e-3
    point = gripper_points(hubrobo, sim.q)[0]
    assert point[2] < -1e-7 and sim.ground_forces[0][2] > 0.0  # pressed into the ground
    anchor = point * [1.0, 1.0, 0.0]  # on the plane (frictionless: no tie)
    assert sim.command_gripper("lf", True)
    sim.step()
    np.testing.assert_allclose(sim.forces[0], [0.0, 0.0, -p.contact_stiffness * point[2]],
                               atol=1e-9)  # (k a + c p - (k + c) p)
    q_before = sim.q.copy()
    sim.step()
    pt = gripper_points(hubrobo, q_before)[0]
    np.testing.assert_allclose(sim.forces[0], -p.contact_stiffness * (pt - anchor)
                               - p.contact_damping * (pt - point) / sim.dt, atol=1e-9)
    assert np.abs(sim.forces[0]).max() > 1e-4


def test_sampling_a_block_equals_sampling_step_by_step():
    traj = make_trajectory(["a", "b"], ["a", "b"], [0.3, 0.7, 1.0],
                           [[1.0, -1.0], [0.5, 0.0], [0.0, 2.0]],
                           [[1.0, 0.0], [-0.5, 1.0], [0.0, 0.0]], start=0.2)
    one, block = TrajectoryFollower(np.zeros(2)), TrajectoryFollower(np.zeros(2))
    for f in (one, block):
        f.accept(traj, now=0.0, q_now=np.array([0.1, 0.2]), v_now=np.zeros(2))
    times = np.arange(0, 1500) * 1e-3  # before the start, through every segment, after the end
    expected = []
    for t in times:
        one.sample(t)
        expected.append(np.array([one.q_des, one.v_des]))
    np.testing.assert_allclose(block.sample_many(times), expected, rtol=1e-12, atol=1e-12)
    assert not block.active and not one.active
    np.testing.assert_array_equal(block.q_des, one.q_des)


@pytest.mark.parametrize("from_desired", [True, False])
def test_a_replacing_trajectory_starts_from_the_setpoint_or_the_measured_state(hubrobo,
                                                                               from_desired):
    """As joint_trajectory_controller's interpolate_from_desired_state: the same motion sent
    again mid-way goes on from the setpoint, seamlessly; from the measured state (the option
    off) it starts from where the joints lag behind."""
    sim = Simulator(hubrobo, SimParams(interpolate_from_desired_state=from_desired))
    sim.command_gripper("lf", False)
    q0 = sim.joint_positions()
    goal = q0.copy()
    goal[:2] += [0.3, 0.3]
    times = np.linspace(0.1, 2.0, 20)
    path = [q0 + (goal - q0) * (3 * s ** 2 - 2 * s ** 3) for s in times / 2.0]
    speed = [(goal - q0) * (6 * s - 6 * s ** 2) / 2.0 for s in times / 2.0]
    assert sim.set_trajectory(hubrobo.joint_names, times, path, speed)
    sim.step(700)
    sim.follower.sample(sim.t)
    setpoint, measured = sim.follower.q_des.copy(), sim.joint_positions()
    assert np.abs(setpoint - measured)[:3].max() > 1e-5  # the PD loop lags
    rest = times > sim.t + 0.01
    assert sim.set_trajectory(hubrobo.joint_names, times[rest], np.array(path)[rest],
                              np.array(speed)[rest], start=1e-9)
    sim.follower.sample(sim.t)  # where the new one starts
    # (lf's joints: the first three in both the model's order and joint_positions')
    np.testing.assert_allclose(sim.follower.q_des[:3],
                               (setpoint if from_desired else measured)[:3], rtol=0, atol=1e-12)


def test_queued_commands_apply_and_events_are_the_published_json_objects(hubrobo):
    """The node's inbox carries typed commands; each event reads as the ramp/events object
    ramp_msgs_py encodes, {"t", "kind", ...}."""
    sim = Simulator(hubrobo)
    grasped = sim.pop_events()
    assert [(e["kind"], e["limb"]) for e in grasped] == [("grasped", lb) for lb in sim.limbs]
    assert dict(grasped[0]) == {"t": 0.0, "kind": "grasped", "limb": "lf",
                                "point": gripper_points(hubrobo, sim.q)[0].round(6).tolist()}
    q0 = sim.joint_positions()
    assert sim.apply(TrajectoryCommand(list(hubrobo.joint_names), [0.5], [q0 + 0.01], None, 0.0))
    sim.step(10)
    assert sim.apply(GripperCommand("lf", False))
    assert not sim.apply(UnreadableCommand("unreadable trajectory: no points"))
    assert not sim.apply(TrajectoryCommand(["nope"], [0.5], [[0.0]], None, 0.0))
    released, unreadable, rejected = sim.pop_events()
    assert [released.kind, unreadable.kind, rejected.kind] == [EventKind.RELEASED,
                                                               EventKind.ERROR, EventKind.ERROR]
    assert dict(released) == {"t": 0.01, "kind": "released", "limb": "lf"}
    assert dict(unreadable) == {"t": 0.01, "kind": "error", "what": "command rejected",
                                "reason": "unreadable trajectory: no points"}
    assert "unknown joints: nope" in rejected["reason"]
    for event in (released, unreadable, rejected):
        assert json.loads(encode_event(**event)) == dict(event)
    assert sim.states["lf"] == GripperState.OPEN
