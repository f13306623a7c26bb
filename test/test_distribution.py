"""Momentum distribution (eq. 5-8) and ramp_qp against Pinocchio's momentum and gripper
velocities computed independently of the distribution code."""
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from ramp_planner import distribution
from ramp_planner import momentum
from ramp_planner.kinematics import gripper_jacobians

RNG = np.random.default_rng(77)


def gripper_velocity(robot, q, v, limb):
    """World velocity of a gripper (task rows) by Pinocchio's forward kinematics."""
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, q, v)
    vel = pin.getFrameVelocity(robot.model, data, robot.limbs[limb].frame_id,
                               pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector
    return vel[[0, 1, 2]] if robot.root == "free_flyer" else vel[[0, 1, 5]]


def swing_limb(robot):
    return "lh" if robot.name == "hubrobo" else "swing"


def totals(robot, q, tick):
    v = momentum.velocity_vector(robot, q, tick.xdot_b, tick.joint_velocities)
    return v, momentum.total_momentum(robot, q, v)


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
def test_md_cancels_a_fraction_alpha_and_keeps_supports_still(robot, alpha):
    q, sw = robot.stance_q(), swing_limb(robot)
    _, h_bm = momentum.momentum_matrices(robot, q)
    for _ in range(5):
        xdot_sw = RNG.normal(size=3) * 0.05
        tick = distribution.md_tick(robot, q, sw, xdot_sw, alpha)
        assert not tick.damped
        v, total = totals(robot, q, tick)
        for limb in robot.limb_names:
            want = xdot_sw if limb == sw else np.zeros(3)
            assert np.allclose(gripper_velocity(robot, q, v, limb), want, atol=1e-12)
        swing_momentum = h_bm[sw] @ tick.joint_velocities[sw]
        assert np.allclose(total, (1 - alpha) * swing_momentum, atol=1e-12)
        if alpha == 0.0:
            assert np.allclose(tick.xdot_b, 0)
        if alpha == 1.0:
            assert np.abs(total).max() < 1e-12


def test_md_full_coupling_halves_the_momentum_at_half_alpha(robot):
    q, sw = robot.stance_q(), swing_limb(robot)
    xdot_sw = RNG.normal(size=3) * 0.05
    l0 = totals(robot, q, distribution.md_tick(robot, q, sw, xdot_sw, 0.0))[1]
    half = totals(robot, q, distribution.md_tick(robot, q, sw, xdot_sw, 0.5,
                                                 swing_coupling="full"))[1]
    assert np.linalg.norm(l0) > 1e-4
    assert np.allclose(half, 0.5 * l0, atol=1e-12)


@pytest.mark.parametrize("alpha", [-0.1, 1.5, np.nan, "x"])
def test_md_rejects_alpha_outside_0_1(hubrobo, alpha):
    with pytest.raises(ValueError, match="alpha"):
        distribution.md_tick(hubrobo, hubrobo.stance_q(), "lh", np.zeros(3), alpha)


def test_md_rejects_bad_swing(hubrobo):
    with pytest.raises(ValueError, match="no limb"):
        distribution.md_tick(hubrobo, hubrobo.stance_q(), "xx", np.zeros(3), 0.5)
    with pytest.raises(ValueError, match="not finite"):
        distribution.md_tick(hubrobo, hubrobo.stance_q(), "lh", [0, np.nan, 0], 0.5)


def test_damped_pinv_is_exact_when_regular_and_bounded_when_singular():
    j = RNG.normal(size=(3, 3))
    pinv, s_min = distribution.damped_pinv(j, eps=1e-6)
    assert np.allclose(pinv, np.linalg.inv(j)) and s_min > 1e-6
    u, _, vt = np.linalg.svd(j)
    singular = u @ np.diag([1.0, 0.3, 0.0]) @ vt
    pinv, s_min = distribution.damped_pinv(singular, eps=0.05, lam_max=0.1)
    assert s_min < 1e-12 and np.all(np.isfinite(pinv))
    assert np.linalg.norm(pinv, 2) <= 1 / (2 * 0.1) + 1e-9
    # Along the non-singular directions it still inverts (up to the damping).
    assert np.allclose(pinv @ singular @ vt[0], vt[0], atol=0.02)


def test_ramp_qp_equals_full_distribution_when_no_limit_binds(robot):
    q, sw = robot.stance_q(), swing_limb(robot)
    xdot_sw = np.array([0.02, 0.01, 0.0])
    tick = distribution.qp_distributor(robot).tick(q, sw, xdot_sw, alpha=1.0, dt=0.01)
    assert tick.status == "ok"
    v, total = totals(robot, q, tick)
    l0 = totals(robot, q, distribution.md_tick(robot, q, sw, xdot_sw, 0.0))[1]
    assert np.linalg.norm(total) < 1e-4 * np.linalg.norm(l0)
    for limb in robot.limb_names:
        want = xdot_sw if limb == sw else np.zeros(3)
        assert np.allclose(gripper_velocity(robot, q, v, limb), want, atol=1e-8)


def test_ramp_qp_respects_speed_limits_and_degrades_gracefully(hubrobo):
    """A fast swing: full MD needs joint speeds beyond the limits; ramp_qp stays inside
    them, keeps the supports still, and removes part (not all) of the momentum."""
    q, sw = hubrobo.stance_q(), "lh"
    xdot_sw = np.array([0.6, 0.0, 0.3])
    full = distribution.md_tick(hubrobo, q, sw, xdot_sw, 1.0)
    assert any(np.any(np.abs(full.joint_velocities[n]) > hubrobo.limbs[n].velocity_limit)
               for n in hubrobo.limb_names), "the case must need more than the limits"
    tick = distribution.qp_distributor(hubrobo).tick(q, sw, xdot_sw, alpha=1.0, dt=0.01)
    assert tick.status == "ok"
    for n in hubrobo.limb_names:
        assert np.all(np.abs(tick.joint_velocities[n]) <= hubrobo.limbs[n].velocity_limit + 1e-9)
    v, total = totals(hubrobo, q, tick)
    for limb in hubrobo.limb_names:
        want = xdot_sw if limb == sw else np.zeros(3)
        assert np.allclose(gripper_velocity(hubrobo, q, v, limb), want, atol=1e-8)
    l0 = totals(hubrobo, q, distribution.md_tick(hubrobo, q, sw, xdot_sw, 0.0))[1]
    assert 1e-6 < np.linalg.norm(total) < np.linalg.norm(l0)
    # What the tick reports it left: the total momentum (Pinocchio's) beyond the target
    # (1 - alpha) L_sw = 0, and L_sw the momentum of the swing joints' velocities alone.
    assert np.allclose(tick.residual, total, atol=1e-9)
    swing_only = {n: (tick.joint_velocities[n] if n == sw else np.zeros(3))
                  for n in hubrobo.limb_names}
    v_sw = momentum.velocity_vector(hubrobo, q, np.zeros(6), swing_only)
    assert np.allclose(tick.swing_momentum, momentum.total_momentum(hubrobo, q, v_sw), atol=1e-9)
    # At alpha = 0.5 the target leaves half the swing limb's momentum: the residual is the
    # total beyond it.
    half = distribution.qp_distributor(hubrobo).tick(q, sw, xdot_sw, alpha=0.5, dt=0.01)
    total_half = totals(hubrobo, q, half)[1]
    assert np.allclose(half.residual, total_half - 0.5 * half.swing_momentum, atol=1e-9)
    assert np.linalg.norm(half.residual) > 1e-6  # the limits bind here too


def test_a_ramp_qp_tick_that_cannot_be_met_keeps_the_base_still_and_the_next_one_solves(
        hubrobo):
    """A swing at 100 m/s: no joint speeds inside the limits keep the supports still, so
    qpOASES fails; the tick says so (status qp_failed and a warning naming the return code)
    and is plain MD at alpha 0 (the base still), and the next, feasible tick (its QP
    hot-started from the failed one's memory) is the same as from a fresh solver's."""
    q, sw = hubrobo.stance_q(), "lh"
    feasible = np.array([0.1, 0.0, 0.03])
    qp = distribution.qp_distributor(hubrobo)
    before = qp.tick(q, sw, feasible, 1.0, 0.01)
    with pytest.warns(RuntimeWarning, match="QP of hubrobo failed \\(return code"):
        failed = qp.tick(q, sw, np.array([100.0, 0.0, 0.0]), 1.0, 0.01)
    assert failed.status == "qp_failed" and not failed.xdot_b.any()
    still = distribution.md_tick(hubrobo, q, sw, np.array([100.0, 0.0, 0.0]), 0.0)
    for n in hubrobo.limb_names:
        np.testing.assert_array_equal(failed.joint_velocities[n], still.joint_velocities[n])
    after = qp.tick(q, sw, feasible, 1.0, 0.01)
    assert after.status == "ok"
    for n in hubrobo.limb_names:  # (qpOASES' own accuracy: its hot start differs)
        np.testing.assert_allclose(after.joint_velocities[n], before.joint_velocities[n],
                                   atol=1e-5)


def test_ramp_qp_manipulability_floor_limits_the_decrease(hubrobo):
    q, sw = hubrobo.stance_q(), "lh"
    xdot_sw = np.array([0.1, 0.0, 0.03])
    qp = distribution.qp_distributor(hubrobo)
    free = qp.tick(q, sw, xdot_sw, 1.0, 0.01)
    from ramp_planner.kinematics import manipulability
    m_now = {n: manipulability(hubrobo, q, n) for n in hubrobo.limb_names}
    floor = max(m_now.values())  # every limb at or below the floor: none may decrease
    tick = qp.tick(q, sw, xdot_sw, 1.0, 0.01, manipulability_floor=floor)
    assert tick.status == "ok"
    dt = 0.01

    def decrease(t, n):
        qq = hubrobo.set_joint_positions(q, n, hubrobo.joint_positions(q, n)
                                         + dt * t.joint_velocities[n])
        return m_now[n] - manipulability(hubrobo, qq, n)

    supports = [n for n in hubrobo.limb_names if n != sw]
    worst_free = max(decrease(free, n) for n in supports)
    assert free.status == "ok" and worst_free > 1e-6
    for n in supports:
        # What the QP promises: no first-order decrease (gradient by finite differences of
        # kinematics.manipulability), so only a second-order remainder is left.
        phi, h = hubrobo.joint_positions(q, n), 1e-6
        grad = np.array([(manipulability(hubrobo, hubrobo.set_joint_positions(q, n, phi + h * e), n)
                          - manipulability(hubrobo, hubrobo.set_joint_positions(q, n, phi - h * e), n))
                         / (2 * h) for e in np.eye(3)])
        assert grad @ tick.joint_velocities[n] * dt >= -1e-9
        assert decrease(tick, n) < 1e-3 * m_now[n]


def test_batched_damped_pinv_equals_the_single_one():
    u, _, vt = np.linalg.svd(RNG.normal(size=(3, 3)))
    mats = np.stack([RNG.normal(size=(3, 3)), u @ np.diag([1.0, 0.3, 0.01]) @ vt])
    for stack in (mats[:1], mats):
        pinv, s_min = distribution.damped_pinv_batch(stack)
        for k in range(len(stack)):
            single, s_single = distribution.damped_pinv(stack[k])
            assert np.allclose(pinv[k], single) and np.isclose(s_min[k], s_single)


def test_batched_damped_solve_equals_the_single_pseudo_inverse():
    """J^+ rhs by the batched solve, with and without a damped (near-singular) matrix in
    the stack, against damped_pinv's SVD route matrix by matrix."""
    u, _, vt = np.linalg.svd(RNG.normal(size=(3, 3)))
    mats = np.stack([RNG.normal(size=(3, 3)) + 3 * np.eye(3), u @ np.diag([1.0, 0.3, 0.01]) @ vt])
    rhs = RNG.normal(size=(2, 3, 7))
    for stack, r in ((mats[:1], rhs[:1]), (mats, rhs)):
        sol, s_min = distribution.damped_solve_batch(stack, r)
        for k in range(len(stack)):
            single, s_single = distribution.damped_pinv(stack[k])
            assert np.allclose(sol[k], single @ r[k], atol=1e-12) and np.isclose(s_min[k], s_single)


def test_undamped_inverse_only_where_no_damping_is_provable():
    """The SVD-free fast route of the MD tick: the plain inverses when every sigma_min is
    above eps (damped_pinv's own answer then), None as soon as one is below it."""
    u, _, vt = np.linalg.svd(RNG.normal(size=(3, 3)))
    well = np.stack([u @ np.diag([1.0, 0.5, 0.2]) @ vt, 2 * np.eye(3)])
    inv = distribution.undamped_inverse_batch(well)
    assert inv is not None
    for k in range(2):
        assert np.allclose(inv[k], distribution.damped_pinv(well[k])[0], atol=1e-12)
    near = np.stack([well[0], u @ np.diag([1.0, 0.5, 0.04]) @ vt])  # sigma_min < DLS_EPS
    assert distribution.undamped_inverse_batch(near) is None
    assert distribution.undamped_inverse_batch(np.stack([np.zeros((3, 3))])) is None  # singular


def test_md_tick_reports_each_limbs_smallest_singular_value(hubrobo):
    q = hubrobo.stance_q()
    tick = distribution.md_tick(hubrobo, q, "lh", [0.05, 0.0, 0.03], 0.5)
    for name in hubrobo.limb_names:
        _, jm = gripper_jacobians(hubrobo, q, name)
        assert np.isclose(tick.sigma_min[name], np.linalg.svd(jm, compute_uv=False)[-1])
    assert set(tick.sigma_min) == set(hubrobo.limb_names) and not tick.damped


def test_one_pass_kinematics_equal_the_foundation(robot):
    """The MD tick's one-pass Jacobians and momentum matrices against kinematics.py and
    momentum.py, at random states."""
    from ramp_planner import kinematics
    from test_kinematics import random_state
    rng = np.random.default_rng(78)
    for _ in range(10):
        q = random_state(robot, rng)
        kin = distribution.LimbKinematics(robot, q, robot.new_data())
        h_b, h_bm = momentum.momentum_matrices(robot, q)
        assert np.allclose(kin.hb, h_b, atol=1e-12)
        for name in robot.limb_names:
            j_b, j_m = kinematics.gripper_jacobians(robot, q, name)
            assert np.allclose(kin.jb[name], j_b, atol=1e-12)
            assert np.allclose(kin.jm[name], j_m, atol=1e-12)
            assert np.allclose(kin.hbm[name], h_bm[name], atol=1e-12)


def test_ramp_qp_keeps_stdout_clean():
    """qpOASES's licence banner (printed from C++ when a solver is built) stays out of a
    planner's output; output printed around the build still arrives."""
    code = ("from ramp_planner import distribution\n"
            "from ramp_planner.robots import load_robot\n"
            "print('before', flush=True)\n"
            "distribution.qp_distributor(load_robot('dual_arm'))\n"
            "print('after')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    assert out.split() == ["before", "after"]
