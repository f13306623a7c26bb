"""The simulator on a terrain: grasps that need the surface under them and pull along their
own normal, checked against the terrain's own queries; a leg (its gripper, its knee) pushed
into the ground stopping on it, with the static balance of its joints against the ground's
force through an independent Jacobian; the penalty contact's energy; the ground's friction
(its stick spring and Coulomb cone, a leg dragged along the ground, the energy it takes);
a grasp taking the ground's force over without a jump; the same seed giving
the same ground in the simulator and in a fresh load; the sim_bridge node's terrain
parameter and its latched terrain topics over real DDS (its installed executable, a late
subscriber), and its refusal of a bad terrain."""
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from ramp_msgs_py.enums import GripperState
from ramp_planner.kinematics import gripper_placements, limbs_ik_world
from ramp_planner.terrain import Flat, HeightMap, load_terrain
from ramp_sim_bridge.contact import ContactSet
from ramp_sim_bridge.simulator import SimParams, Simulator

# the bench's rough asteroid: rms and correlation length of DESIGN.md's scenarios' order, a
# fixed seed under whose stance HubRobo's lf gripper stands 5.7 mm below the mean plane
ROUGH = "{kind: asteroid, seed: 7, rms_m: 0.003, correlation_m: 0.05}"
SLOPE = 0.2  # dz/dx of the tilted plane: 11.3 deg, steeper than the asteroid's spots


@pytest.fixture(scope="module")
def rough():
    return load_terrain(ROUGH)


def tilted_plane() -> HeightMap:
    """z = SLOPE x as a height map (bicubic convolution reproduces a linear field exactly)."""
    x = np.linspace(-1.0, 1.0, 201)
    return HeightMap(np.tile(SLOPE * x, (len(x), 1)), resolution=0.01, origin=(-1.0, -1.0))


def feet(sim):
    return np.array([m.translation for m in gripper_placements(sim.robot, sim.q).values()])


def test_the_stance_grasps_succeed_on_a_rough_asteroid(hubrobo, rough):
    sim = Simulator(hubrobo, terrain=rough)
    assert set(sim.states.values()) == {GripperState.GRASPING}
    p = feet(sim)
    assert np.abs(rough.height(p)).max() > 0.005  # the ground under them is not z = 0
    np.testing.assert_allclose(rough.distance(p), 0.0, atol=1e-7)
    # each grasp keeps the surface's normal under it
    np.testing.assert_allclose(sim.contacts.normals, rough.normal(p), atol=1e-12)
    assert np.degrees(np.arccos(sim.contacts.normals[:, 2])).max() > 5.0
    sim.step(500)  # 1e-6 G at rest: nothing comes off
    assert set(sim.states.values()) == {GripperState.GRASPING}


def test_a_grasp_off_the_surface_fails_with_its_distance(hubrobo, rough):
    sim = Simulator(hubrobo, SimParams(initial_grasp=False), terrain=rough)
    q = sim.q.copy()
    tolerance = hubrobo.description.grippers["lf"].grasp_tolerance
    lift = tolerance + 0.001  # the whole robot, so lf is this far above its rough spot
    q[2] += lift
    sim.dyn.q = q
    p = feet(sim)[0]
    # lf's spot lies below z = 0: a test against the plane z = 0 would have let it grasp
    assert abs(p[2]) < tolerance
    assert not sim.command_gripper("lf", True)
    event = sim.events[-1]
    assert event["kind"] == "grasp_failed" and sim.states["lf"] == GripperState.OPEN
    assert event["height_m"] == pytest.approx(float(rough.distance(p)[0]), abs=1e-6)
    assert event["height_m"] == pytest.approx(lift * rough.normal(p)[0, 2], abs=1e-6)
    q[2] -= 0.002  # 4 mm above it: within the tolerance
    sim.dyn.q = q
    assert sim.command_gripper("lf", True) and sim.states["lf"] == GripperState.GRASPING


def test_a_grasp_on_a_slope_pulls_along_its_own_normal():
    slope = tilted_plane()
    k, hold = 4000.0, 0.9
    c = ContactSet(["a"], (), [0.0, 0.0, 1.0], stiffness=k, damping=0.0, holding_force=hold,
                   grasp_tolerance=0.005, dt=1e-3, surface=slope)
    p0 = np.array([0.1, 0.0, SLOPE * 0.1])
    assert c.grasp(0, p0)
    n = np.array([-SLOPE, 0.0, 1.0]) / np.hypot(SLOPE, 1.0)
    np.testing.assert_allclose(c.normals[0], n, atol=1e-12)
    # lifted along the normal: the pull is -F . n with that normal, k times the lift
    lift = 0.5 * hold / k
    assert c.forces((p0 + lift * n)[None]) == ()
    np.testing.assert_allclose(c.force[0], -k * lift * n, atol=1e-12)
    assert c.pull[0] == pytest.approx(float(-c.force[0] @ n)) == pytest.approx(k * lift)
    # stretched up the slope (tangent to it): no pull, though the force has a -z component
    # that a test along z would have counted as one beyond the holding force
    tangent = np.array([1.0, 0.0, SLOPE]) / np.hypot(SLOPE, 1.0)
    stretch = 3.0 * hold / (k * tangent[2])
    assert c.forces((p0 + stretch * tangent)[None]) == ()
    assert -c.force[0, 2] > hold and c.pull[0] == pytest.approx(0.0, abs=1e-12)
    assert c.state[0] == GripperState.GRASPING
    # and beyond the holding force along the normal, it detaches
    (detached,) = c.forces((p0 + 1.01 * hold / k * n)[None])
    assert detached.pull == pytest.approx(1.01 * hold)


def test_the_robot_stands_and_grasps_on_a_slope(hubrobo):
    slope = tilted_plane()
    sim = Simulator(hubrobo, SimParams(gravity=0.0), terrain=slope)
    assert set(sim.states.values()) == {GripperState.GRASPING}
    n = np.array([-SLOPE, 0.0, 1.0]) / np.hypot(SLOPE, 1.0)
    np.testing.assert_allclose(sim.contacts.normals, np.tile(n, (4, 1)), atol=1e-12)
    sim.dyn.v[:] = 0.002 * np.random.default_rng(0).standard_normal(sim.dyn.v.size)
    seen = 0.0
    for _ in range(200):  # the kick loads the grasps' springs both ways
        sim.step()
        expected = np.clip(-sim.forces @ n, 0.0, None)
        np.testing.assert_allclose(sim.contacts.pull, expected, atol=1e-12)
        seen = max(seen, expected.max())
    assert seen > 1e-3


def test_the_same_seed_gives_the_same_ground_in_the_simulator_and_a_fresh_load(hubrobo):
    sim = Simulator(hubrobo, terrain=load_terrain(ROUGH))
    fresh = load_terrain(ROUGH)
    assert sim.surface.source == fresh.source
    assert sim.surface.source["seed"] == 7
    np.testing.assert_array_equal(sim.surface.heights, fresh.heights)
    other = load_terrain(ROUGH.replace("seed: 7", "seed: 8"))
    assert not np.array_equal(other.heights, fresh.heights)


@pytest.mark.parametrize("ground", ["rough", "flat", "wall"])
def test_the_culled_contact_test_finds_every_point_below_the_surface(rough, ground):
    """Points within millimetres of the surface (and a few far above or beyond the map's
    edge): touches() answers exactly the points whose distance is negative, the others
    culled on their height, their cell's bound or the plane's distance."""
    from ramp_planner.ground import Plane
    from ramp_sim_bridge.ground_contact import GroundContact
    surface = {"rough": rough, "flat": Flat(0.01), "wall": Plane([0.0, 1.0, 0.0])}[ground]
    rng = np.random.default_rng(6)
    m = 400
    rows = np.zeros((m, 12))
    xy = rng.uniform(-1.3, 1.3, size=(m, 2))  # the map is 2 m square: some beyond it
    if ground == "wall":
        rows[:, 9:] = np.column_stack([xy[:, 0], rng.uniform(-0.003, 0.003, m), xy[:, 1]])
    else:
        z = surface.height(xy) + rng.uniform(-0.003, 0.003, m)
        z[:20] += 0.5  # far above
        rows[:, 9:] = np.column_stack([xy, z])
    contact = GroundContact(surface, [f"p{i}" for i in range(m)], 4000.0, 1.0, rows)
    expected = np.flatnonzero(surface.distance(rows[:, 9:]) < 0.0)
    assert 50 < len(expected) < m - 50
    touch = contact.touches()
    assert touch.index == expected.tolist()
    np.testing.assert_allclose(touch.distance, surface.distance(rows[expected, 9:]))
    contact.exclude(np.isin(np.arange(m), expected[:10]))  # grasping: no part in it
    assert contact.touches().index == expected[10:].tolist()
    rows[:, 10 if ground == "wall" else 11] += 0.01  # all 1 cm out (along y, z): clear
    assert contact.touches() is None


# The other grippers hold whatever a leg pushed into the ground lifts them with (a leg
# pressing down lifts the body against them: beyond 0.9 N they would detach, as they should,
# and the robot float off); these tests are the ground's.
STRONG = SimParams(gravity=0.0, holding_force=50.0)
SETTLED = 2.0  # s: the PD loop (3 N m/rad, 0.05 N m s/rad) settles the leg in well under it


def point_jacobian(sim, row):
    """The world Jacobian (3, nv) of contact point ``row``, from Pinocchio directly."""
    model, data = sim.dyn.model, sim.robot.new_data()
    pin.computeJointJacobians(model, data, sim.q)
    pin.updateFramePlacements(model, data)
    return pin.getFrameJacobian(model, data, sim.dyn.point_frames[row],
                                pin.LOCAL_WORLD_ALIGNED)[:3]


def assert_static_balance(sim, row, limb):
    """At rest without gravity: the ground's force on point ``row`` balances the grasps'
    (the robot's momentum does not change), and the limb's joint torques balance it through
    the point's Jacobian, tau = -J^T F (the force reaches the body it acts on)."""
    force = sim.ground_forces[row]
    assert np.linalg.norm(force) > 0.5  # a real push, not a graze
    total = sim.forces.sum(axis=0) + sim.ground_forces.sum(axis=0)
    assert np.linalg.norm(total) < 2e-3 * np.linalg.norm(force)
    lb = sim.robot.limbs[limb]
    tau = sim.joint_efforts()[[sim.robot.joint_names.index(j) for j in lb.joint_names]]
    jac = point_jacobian(sim, row)[:, lb.v_idx]
    np.testing.assert_allclose(tau, -jac.T @ force, rtol=0, atol=2e-3 * np.abs(tau).max())


@pytest.mark.parametrize("ground", ["flat", "rough"])
def test_a_gripper_pushed_into_the_ground_stops_on_it(hubrobo, rough, ground):
    terrain = Flat() if ground == "flat" else rough
    sim = Simulator(hubrobo, STRONG, terrain=terrain)
    sim.command_gripper("lf", False)
    foot = sim.dyn.P[0].copy()
    normal = terrain.normal(foot[None])[0]
    goal = sim.joint_positions()
    goal[:3] = limbs_ik_world(hubrobo, sim.q, {"lf": foot - 0.02 * normal})["lf"]  # 2 cm in
    assert sim.set_trajectory(hubrobo.joint_names, [0.5], [goal], [np.zeros(12)])
    sim.step(int(SETTLED / sim.dt))
    sim.dyn.update_kinematics()
    depth = -float(terrain.distance(sim.dyn.P[:1])[0])
    assert 0.0 < depth < 0.002
    assert sim.ground.labels[0] == "lf gripper"
    force = sim.ground_forces[0]
    # along the surface's normal there, k times the depth (at rest: no damper)
    np.testing.assert_allclose(force, sim.params.contact_stiffness * depth
                               * terrain.normal(sim.dyn.P[:1])[0], rtol=1e-3, atol=1e-9)
    assert_static_balance(sim, 0, "lf")
    # on the wrench topic: what the surface applies at the open gripper is that push
    np.testing.assert_array_equal(sim.surface_forces[0], force)
    assert not sim.forces[0].any() and [e["kind"] for e in sim.events[4:]] == ["released"]


def plateau() -> HeightMap:
    """Flat ground with a 22.5 mm plateau (radius 12 mm, a cosine flank out to 28 mm) under
    where HubRobo's lf knee comes down when the leg folds under the body, clear of every
    gripper's stance (lf's is 35 mm from its centre)."""
    x = np.linspace(-0.3, 0.3, 241)
    gx, gy = np.meshgrid(x, x)
    r = np.hypot(gx - 0.115, gy - 0.115)
    flank = 0.5 * (1.0 + np.cos(np.pi * np.clip((r - 0.012) / 0.016, 0.0, 1.0)))
    return HeightMap(0.0225 * flank, resolution=0.0025, origin=(-0.3, -0.3))


def test_a_knee_pushed_into_the_ground_stops_on_it(hubrobo):
    """The knee (the origin of lf's joint 3, the tibia's upper end) of a leg folded under the
    body (femur 57 deg down, tibia folded back up) would go 2 cm into the plateau."""
    ground = plateau()
    sim = Simulator(hubrobo, STRONG, terrain=ground)
    assert set(sim.states.values()) == {GripperState.GRASPING}
    sim.command_gripper("lf", False)
    goal = sim.joint_positions()
    goal[:3] = [0.0, -1.0, -2.6]  # the knee 2.5 mm above z = 0, 20 mm inside the plateau
    assert sim.set_trajectory(hubrobo.joint_names, [1.0], [goal], [np.zeros(12)])
    row = sim.ground.labels.index("lf knee")
    sim.step(int(2 * SETTLED / sim.dt))
    sim.dyn.update_kinematics()
    knee = sim.dyn.rows[row, 9:]
    joint3 = sim.robot.model.frames[hubrobo.limbs["lf"].frame_id].parentJoint
    data = sim.robot.new_data()
    pin.forwardKinematics(sim.robot.model, data, sim.q)
    np.testing.assert_allclose(knee, data.oMi[joint3].translation, atol=1e-12)
    # held up by the plateau, on its flank (no friction keeps it on the top), well above
    # the 2.5 mm it was sent to
    assert knee[2] > 0.0075
    depth = -float(ground.distance(knee[None])[0])
    assert 0.0 < depth < 0.002
    np.testing.assert_allclose(sim.ground_forces[row], sim.params.contact_stiffness * depth
                               * ground.normal(knee[None])[0], rtol=1e-3, atol=1e-9)
    assert_static_balance(sim, row, "lf")
    assert not sim.ground_forces[:row].any()  # the folded-up gripper is off the ground


def test_the_ground_s_penalty_springs_add_no_energy(hubrobo):
    """HubRobo dropped onto the ground at 5 cm/s, its grippers open, joints held by PD
    springs without damping (their potential counted), no gravity: every force is
    conservative. With the penalty damper off, the energy over the bounce stays within
    symplectic Euler's first-order error (it shrinks with the step: 4x the rate, about a
    quarter of it) and is back after it; with the damper, the bounce loses energy."""
    def bounce(rate, damping):
        start = hubrobo.stance_q()
        start[2] += 0.002
        p = SimParams(contact_damping=damping, pd_kd=0.0, gravity=0.0, initial_grasp=False,
                      physics_rate=rate)
        sim = Simulator(hubrobo, p, q0=start)
        held = sim.follower.q_des.copy()
        sim.dyn.v[2] = -0.05

        def energy():
            dq = sim.dyn.q[sim._qs] - held
            return sim.energy() + 0.5 * p.pd_kp * float(dq @ dq)
        e0, energies, touched = energy(), [], 0
        for _ in range(int(0.4 * rate)):  # the feet land after 40 ms and leave by 0.13 s
            sim.step()
            energies.append(energy())
            touched += bool(sim.ground_forces.any())
        assert touched and not sim.ground_forces.any() and sim.v[2] > 0.0  # it bounced
        return max(energies) / e0 - 1.0, energies[-1] / e0 - 1.0
    peak, after = bounce(1000.0, 0.0)
    assert peak < 0.04 and abs(after) < 0.01
    fine_peak, fine_after = bounce(4000.0, 0.0)
    assert fine_peak < 0.35 * peak and abs(fine_after) < 0.35 * abs(after) + 1e-4
    _, damped = bounce(1000.0, 1.0)
    assert damped < -0.05


def test_friction_sticks_inside_its_cone_slips_on_its_edge_and_forgets_on_leaving():
    """One point on a tilted plane, moved along it by hand: inside the cone the force across
    the normal is the stick spring and damper, -k u - c v_t, from where it first touched;
    beyond it, mu times the normal force, along the spring's pull, the anchor moved to
    match; lifted off, it forgets the anchor (its next touch starts a new one); mu 0 is the
    frictionless contact's force to the bit."""
    from ramp_planner.ground import Plane
    from ramp_sim_bridge.ground_contact import GroundContact
    plane = Plane([0.0, -0.6, 0.8])
    n = np.array(plane.unit)
    along = np.array([1.0, 0.0, 0.0])  # across the normal
    k, c, mu = 4000.0, 1.0, 0.4
    rows = np.zeros((1, 12))
    ground = GroundContact(plane, ["p"], k, c, rows, friction=mu)
    frictionless = GroundContact(plane, ["p"], k, c, rows.copy())
    origin = -0.001 * n  # 1 mm in: |F_n| = 4 N at rest, a cone of 1.6 N
    v = 0.01 * along + 0.002 * n

    def force(point, velocity, contact=ground):
        contact.rows[0, 9:] = point
        return contact.forces(contact.touches(), velocity[None])[0]
    force(origin, np.zeros(3))
    np.testing.assert_allclose(ground.anchor[0], origin)
    normal = lambda f: f @ n  # noqa: E731
    f = force(origin + 0.0002 * along, v)  # 0.2 mm along: 0.8 N of spring, 0.01 of damper
    f_n = k * 0.001 - c * 0.002
    np.testing.assert_allclose(normal(f), f_n, rtol=1e-12)
    np.testing.assert_allclose(f - normal(f) * n, -k * 0.0002 * along - c * 0.01 * along,
                               rtol=1e-9)
    assert np.allclose(ground.anchor[0], origin)  # stuck
    f = force(origin + 0.001 * along, v)  # 1 mm: 4 N of spring, beyond the cone
    tangential = f - normal(f) * n
    np.testing.assert_allclose(np.linalg.norm(tangential), mu * normal(f), rtol=1e-12)
    np.testing.assert_allclose(tangential / np.linalg.norm(tangential), -along, atol=1e-12)
    # the anchor slid so that the spring alone pulls mu |F_n|
    np.testing.assert_allclose(k * np.linalg.norm(origin + 0.001 * along - ground.anchor[0]),
                               mu * f_n, rtol=1e-12)
    e_spring = 0.5 * k * (mu * f_n / k) ** 2 + 0.5 * k * 0.001 ** 2
    np.testing.assert_allclose(ground.energy(), e_spring, rtol=1e-9)
    ground.rows[0, 9:] = 0.001 * n  # off the surface
    assert ground.touches() is None and not ground.anchored.any()
    force(origin + 0.003 * along, np.zeros(3))
    np.testing.assert_allclose(ground.anchor[0], origin + 0.003 * along)  # a new anchor
    for point, velocity in ((origin + 0.0004 * along, v), (origin, -v)):
        depth = -float(point @ n)
        np.testing.assert_array_equal(force(point, velocity, frictionless),
                                      max(0.0, k * depth - c * float(velocity @ n)) * n)
    with pytest.raises(ValueError, match="friction"):
        GroundContact(plane, ["p"], k, c, rows, friction=-0.1)


def press_and_drag(sim, drag_s: float = SETTLED) -> np.ndarray:
    """HubRobo's lf gripper opened, its setpoint pressed 2 cm into flat ground (settled for
    SETTLED), then dragged 2 cm along it for ``drag_s``: the gripper's point once pressed."""
    robot = sim.robot
    sim.command_gripper("lf", False)
    foot = sim.dyn.P[0].copy()
    goal = sim.joint_positions()
    pressed = None
    for target, seconds in ((foot - [0.0, 0.0, 0.02], SETTLED),
                            (foot + [0.02, 0.0, -0.02], drag_s)):
        goal[:3] = limbs_ik_world(robot, sim.q, {"lf": target})["lf"]
        assert sim.set_trajectory(robot.joint_names, [sim.t + 0.5], [goal.copy()],
                                  [np.zeros(12)])
        sim.step(int(seconds / sim.dt))
        if pressed is None:
            sim.dyn.update_kinematics()
            pressed = sim.dyn.P[0].copy()
    return pressed


@pytest.mark.parametrize("mu", [0.3, 1.0])
def test_a_leg_dragged_along_the_ground_slides_on_friction_s_cone_or_sticks(hubrobo, mu):
    """HubRobo's open lf gripper pressed 2 cm into flat ground, then its setpoint dragged
    2 cm along it: at mu 0.3 the leg pushes harder along the ground than friction holds
    and the gripper slides, the force across the normal mu times the normal one; at mu 1
    the gripper stays where it stood, inside the cone, and the joints hold the ground's
    whole force (static balance through Pinocchio's Jacobian). Without friction
    (test_a_gripper_pushed_into_the_ground_stops_on_it) the force is the normal's alone."""
    sim = Simulator(hubrobo, SimParams(gravity=0.0, holding_force=50.0, ground_friction=mu),
                    terrain=Flat())
    pressed = press_and_drag(sim)
    sim.dyn.update_kinematics()
    force = sim.ground_forces[0]
    across = np.hypot(force[0], force[1])
    moved = np.linalg.norm(sim.dyn.P[0, :2] - pressed[:2])
    assert force[2] > 0.5
    if mu < 0.5:
        np.testing.assert_allclose(across, mu * force[2], rtol=1e-9)
        assert moved > 0.015
    else:
        assert 0.5 < across < mu * force[2] and moved < 0.001
        assert_static_balance(sim, 0, "lf")


@pytest.mark.parametrize("moving", [False, True])
def test_a_grasp_takes_the_ground_s_springs_over_without_a_jump(hubrobo, moving):
    """HubRobo's open lf gripper pressed 2 cm into flat ground and dragged 2 cm along it (mu
    1: it sticks, the ground pushes and holds it), then grasped, at rest or halfway through
    the drag: the grasp's spring is anchored where the ground's springs are relaxed (on the
    surface, at the friction tie), so the energy just after the grasp is the same as before
    it, to rounding, at any speed (the ground's springs' then the grasp's). At rest the
    gripper's force a step later is the ground's of before, and the leg, still pressing,
    does not move the gripper. With the spring unstretched the force fell to zero and the
    gripper moved by about the ground's depth (1 mm)."""
    sim = Simulator(hubrobo, SimParams(gravity=0.0, holding_force=50.0, ground_friction=1.0),
                    terrain=Flat())
    press_and_drag(sim, 0.25 if moving else SETTLED)
    if not moving:
        sim.step(int(5.0 / sim.dt))  # at rest to 1e-9 m/s (the ground's damper idle)
        assert np.abs(sim.v).max() < 1e-8
    sim.dyn.update_kinematics()
    before, pressed, energy = sim.ground_forces[0].copy(), sim.dyn.P[0].copy(), sim.energy()
    assert before[2] > 0.5 and np.hypot(before[0], before[1]) > 0.1  # pushed and held
    assert sim.ground.anchored[0]
    tie = sim.ground.anchor[0]
    assert sim.command_gripper("lf", True)
    assert sim.states["lf"] == GripperState.GRASPING
    # on the surface, at the friction tie (the plane z = 0)
    np.testing.assert_allclose(sim.contacts.anchor[0], [tie[0], tie[1], 0.0], atol=1e-12)
    assert sim.energy() == pytest.approx(energy, rel=1e-9)
    if moving:
        assert np.linalg.norm(sim.v) > 1e-3
        return
    sim.step(1)
    np.testing.assert_allclose(sim.surface_forces[0], before, rtol=1e-6)
    sim.step(int(0.5 / sim.dt))
    sim.dyn.update_kinematics()
    assert np.linalg.norm(sim.dyn.P[0] - pressed) < 1e-7
    np.testing.assert_allclose(sim.surface_forces[0], before, rtol=1e-6)


def test_friction_only_takes_energy_out(hubrobo):
    """The drop of test_the_ground_s_penalty_springs_add_no_energy (no damper, no joint
    damping) with friction (mu 0.2): the feet splay as they land, and slip. The energy,
    friction's springs counted, rises no more than symplectic Euler's error (a quarter of it
    at 4x the rate) and ends lower than it began by a loss that does not shrink with the
    step: friction's, physical; without friction it ends where it began."""
    def drop(rate, mu):
        start = hubrobo.stance_q()
        start[2] += 0.002
        p = SimParams(contact_damping=0.0, pd_kd=0.0, gravity=0.0, initial_grasp=False,
                      physics_rate=rate, ground_friction=mu)
        sim = Simulator(hubrobo, p, q0=start)
        held = sim.follower.q_des.copy()
        sim.dyn.v[2] = -0.05
        e0, energies, slid = None, [], 0
        for _ in range(int(0.4 * rate)):
            dq = sim.dyn.q[sim._qs] - held
            energy = sim.energy() + 0.5 * p.pd_kp * float(dq @ dq)
            e0 = energy if e0 is None else e0
            sim.step()
            f = sim.ground_forces
            across = np.hypot(f[:, 0], f[:, 1])
            assert np.all(across <= mu * f[:, 2] * (1 + 1e-9) + 1e-12)  # inside the cone
            slid += bool(np.any(across[f[:, 2] > 0.05] >= mu * f[f[:, 2] > 0.05, 2]
                                * (1 - 1e-9)) and mu > 0)
            energies.append(energy)
        dq = sim.dyn.q[sim._qs] - held
        energies.append(sim.energy() + 0.5 * p.pd_kp * float(dq @ dq))
        assert not sim.ground_forces.any() and sim.v[2] > 0.0  # it bounced off
        return max(energies) / e0 - 1.0, energies[-1] / e0 - 1.0, slid
    peak, after, slid = drop(1000.0, 0.2)
    fine_peak, fine_after, _ = drop(4000.0, 0.2)
    _, frictionless, _ = drop(1000.0, 0.0)
    assert slid > 5
    assert peak < 0.04 and fine_peak < 0.35 * peak
    assert after < -0.02 and abs(fine_after - after) < 0.1 * abs(after)
    assert abs(frictionless) < 0.01 and after < frictionless - 0.02


def test_the_ground_shown_is_on_the_surface(dual_arm, hubrobo, rough):
    """What the node publishes: a height map's own samples; a plane (a flat terrain, or the
    dual-arm's wall) a 1 m square at 1 cm about the robot, on it, its mesh facing out."""
    from ramp_msgs_py.terrain_msgs import terrain_marker
    from ramp_sim_bridge.terrain_view import surface_grid
    x, y, heights = rough.grid()
    grid = surface_grid(rough, [0.3, 0.0, 0.1])
    np.testing.assert_array_equal(grid[..., 2], heights)
    np.testing.assert_array_equal(grid[0, :, 0], x)
    for robot in (hubrobo, dual_arm):
        sim = Simulator(robot)
        base = sim.base_pose()[0]
        grid = surface_grid(sim.surface, base)
        assert grid.shape == (101, 101, 3)
        points = grid.reshape(-1, 3)
        np.testing.assert_allclose(sim.surface.distance(points), 0.0, atol=1e-12)
        spread = points - points.mean(axis=0)
        assert np.abs(spread).max(axis=0).max() == pytest.approx(0.5)
        normal = sim.surface.normal(points[:1])[0]
        np.testing.assert_allclose(points.mean(axis=0), base - (base @ normal) * normal,
                                   atol=1e-12)  # about the robot
        tri = np.array([[p.x, p.y, p.z] for p in terrain_marker(grid).points[:30]])
        tri = tri.reshape(-1, 3, 3)
        assert np.all(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) @ normal > 0)


def test_the_node_publishes_its_terrain_latched_to_a_late_subscriber(tmp_path):
    """The rough asteroid's samples as terrain/points (the grid itself: its heights come back
    from the cloud, as a planner reading the topic gets them) and its mesh as
    terrain/marker, received by subscriptions made after the node has published them."""
    import rclpy
    from ramp_bringup_scripts.processes import ProcessGroup
    from ramp_msgs_py import qos, terrain_msgs, topics
    from rosgraph_msgs.msg import Clock
    from rosnode import TestNode
    from sensor_msgs.msg import PointCloud2
    from test_sim_bridge_node import EXE
    from visualization_msgs.msg import Marker

    group = ProcessGroup(tmp_path)
    # an inline mapping on the command line is quoted: rcl reads an override's value as YAML
    child = group.start("sim_bridge", [sys.executable, str(EXE), "--ros-args",
                                       "-p", "robot:=hubrobo", "-p", f'terrain:="{ROUGH}"',
                                       "-p", "publish_rate:=20.0"])
    probe = TestNode("terrain_probe")
    try:
        clock = []
        probe.node.create_subscription(Clock, topics.CLOCK, clock.append, qos.STREAM)
        probe.wait_for(lambda: clock, "the simulator running (its /clock)", timeout=120.0,
                       procs=group)
        got = {}
        probe.node.create_subscription(PointCloud2, topics.TERRAIN_POINTS,
                                       lambda m: got.__setitem__("points", m), qos.LATCHED)
        probe.node.create_subscription(Marker, topics.TERRAIN_MARKER,
                                       lambda m: got.__setitem__("marker", m), qos.LATCHED)
        probe.wait_for(lambda: len(got) == 2, "terrain/points and terrain/marker",
                       timeout=60.0, procs=group)
    finally:
        probe.close()
        codes = group.stop(grace=20.0)
    assert codes["sim_bridge"] == 0, child.log_path.read_text()[-3000:]
    rough = load_terrain(ROUGH)
    cloud = got["points"]
    assert cloud.header.frame_id == "world"
    assert (cloud.height, cloud.width) == rough.heights.shape
    grid = terrain_msgs.height_grid_from_points(cloud)
    np.testing.assert_array_equal(grid.heights, rough.heights.astype(np.float32))
    assert grid.resolution == pytest.approx(rough.resolution, rel=1e-6)
    marker = got["marker"]
    assert (marker.type, marker.ns, marker.header.frame_id) == (Marker.TRIANGLE_LIST,
                                                               "terrain", "world")
    assert 0 < len(marker.points) // 3 <= terrain_msgs.MAX_TRIANGLES
    corners = np.array([[p.x, p.y, p.z] for p in marker.points[::97]])
    np.testing.assert_allclose(corners[:, 2], rough.height(corners), atol=1e-9)  # on it


@pytest.mark.parametrize("robot,terrain,needle", [
    ("hubrobo", "/nonexistent/ground.yaml", "does not exist"),
    ("hubrobo", '"{kind: asteroid, seed: 7, rms_m: 0.003}"', "correlation_m"),
    ("hubrobo", '"{kind: lunar}"', "terrain kind must be"),
    ("hubrobo", '"{kind: asteroid, seed: ["', "not a YAML mapping"),
    ("dual_arm", f'"{ROUGH}"', "only a flat terrain"),  # a wall robot on a height field
])
def test_a_bad_terrain_refuses_to_start_naming_the_parameter(robot, terrain, needle):
    from test_sim_bridge_node import EXE
    out = subprocess.run([sys.executable, str(EXE), "--ros-args", "-p", f"robot:={robot}",
                          "-p", f"terrain:={terrain}"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 1
    (line,) = [ln for ln in out.stderr.splitlines() if "bad parameters" in ln]
    assert line.startswith("sim_bridge: bad parameters: parameter terrain = ")
    assert needle in line
