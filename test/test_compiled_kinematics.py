"""The compiled per-tick kinematics (limbs_ik.py, wholebody.py, md_compiled.py) against the
routes they replace in the hot loop: kinematics.limbs_ik_world (closed-form IK in Python),
Pinocchio's Jacobians, centroidal map and momentum, and distribution.md_tick's numpy route,
on random configurations of every built-in robot; and an identity of Eq. (6) no route
shares (a support gripper kept still is still by Pinocchio's own forward kinematics)."""
import numpy as np
import pinocchio as pin
import pytest

from ramp_planner import diagnostics, distribution, kinematics, limbs_ik, md_compiled
from ramp_planner.momentum import velocity_vector
from ramp_planner.robots import load_robot
from ramp_planner.wholebody import WholeBody

ROBOTS = ["hubrobo", "dual_arm", "hexapod"]


@pytest.fixture(scope="module", params=ROBOTS)
def any_robot(request):
    return load_robot(request.param)


def random_q(robot, rng, spread=None):
    """Joints uniform in their limits (or ``spread`` rad about the stance), the base
    anywhere nearby and turned."""
    q = robot.stance_q()
    for chain in robot.limbs.values():
        q[chain.q_idx] = (rng.uniform(chain.lower, chain.upper) if spread is None else
                          np.clip(chain.stance + rng.normal(0, spread, 3), chain.lower,
                                  chain.upper))
    if robot.root == "free_flyer":
        base = pin.SE3(pin.exp3(rng.normal(0, 0.4, 3)), rng.normal(0, 0.1, 3))
    else:
        base = pin.SE3(pin.utils.rpyToMatrix(0, 0, rng.uniform(-np.pi, np.pi)),
                       np.r_[rng.normal(0, 0.1, 2), 0.0])
    return robot.with_base(q, base)


def outcome(f, *args):
    try:
        return f(*args), None
    except kinematics.IKError as exc:
        return None, (type(exc), str(exc))


def test_compiled_limbs_ik_is_the_reference_ik(any_robot):
    """The same joints (to rounding) and, where there are none, the same error and message:
    targets near the grippers (mostly reachable) and far (out of reach or of the limits)."""
    robot, rng = any_robot, np.random.default_rng(3)
    tasks = kinematics.gripper_tasks(robot, robot.stance_q())
    kinds = set()
    for i in range(400):
        q = random_q(robot, rng)
        targets = {k: v + rng.normal(0, 0.02 if i % 2 else 0.1, 3) for k, v in tasks.items()}
        if i % 5 == 0:  # some limbs only, as plan.py's supports
            targets = dict(list(targets.items())[:2])
        want, want_err = outcome(kinematics.limbs_ik_world, robot, q, targets)
        got, got_err = outcome(limbs_ik.limbs_ik_world, robot, q, targets)
        assert got_err == want_err
        kinds.add(want_err[0] if want_err else None)
        if want is not None:
            assert got.keys() == want.keys()
            for limb in want:
                assert np.allclose(got[limb], want[limb], atol=1e-12, rtol=0)
    assert None in kinds and len(kinds) >= 2  # solved targets, and refused ones


def test_compiled_limbs_ik_refuses_bad_input_as_the_reference(hubrobo):
    q = hubrobo.stance_q()
    with pytest.raises(ValueError, match="no limb 'xx'"):
        limbs_ik.limbs_ik_world(hubrobo, q, {"xx": np.zeros(3)})
    bad = q.copy()
    bad[8] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        limbs_ik.limbs_ik_world(hubrobo, bad, {"lf": np.zeros(3)})
    with pytest.raises(ValueError, match="not finite"):
        limbs_ik.limbs_ik_world(hubrobo, q, {"lf": [0.0, np.nan, 0.0]})


def test_wholebody_matrices_are_pinocchios(any_robot):
    """J_b, J_m (Eq. (6)) and H_b, H_bm (Eq. (1)) against computeJointJacobians and
    computeCentroidalMap (LimbKinematics)."""
    robot, rng = any_robot, np.random.default_rng(5)
    f = WholeBody(robot).function()
    n = len(robot.limb_names)
    for _ in range(20):
        q = random_q(robot, rng)
        kin = distribution.LimbKinematics(robot, q, robot.new_data())
        jb, jm, hb, hbm = (np.array(x) for x in f(q))
        assert np.allclose(jb.reshape(n, 3, -1), kin.jb_all, atol=1e-12)
        assert np.allclose(jm.reshape(n, 3, 3), kin.jm_all, atol=1e-12)
        assert np.allclose(hb, kin.hb, atol=1e-12)
        assert np.allclose(hbm, kin.hbm_flat, atol=1e-12)


def test_plan_states_are_pinocchios(any_robot):
    """diagnostics.plan_states over a few chunks of ticks (padded last): Pinocchio's
    centroidal momentum, gripper tasks and J_m at every tick."""
    robot, rng = any_robot, np.random.default_rng(6)
    ticks = 150  # more than two chunks
    q = np.array([random_q(robot, rng) for _ in range(ticks)])
    v = rng.normal(0, 0.3, (ticks, robot.model.nv))
    mom, tasks, jm = diagnostics.plan_states(robot, q, v)
    data = robot.new_data()
    for k in range(0, ticks, 7):
        want = pin.computeCentroidalMomentum(robot.model, data, q[k], v[k]).vector[robot.rows]
        assert np.allclose(mom[k], want, atol=1e-12)
        for i, (limb, task) in enumerate(kinematics.gripper_tasks(robot, q[k]).items()):
            assert np.allclose(tasks[k, i], task, atol=1e-12)
            assert np.allclose(jm[k, i], kinematics.gripper_jacobians(robot, q[k], limb)[1],
                               atol=1e-12)


@pytest.mark.parametrize("coupling", list(distribution.SwingCoupling))
def test_compiled_md_tick_is_the_numpy_route(any_robot, coupling):
    robot, rng = any_robot, np.random.default_rng(8)
    data, compared = robot.new_data(), 0
    fast = md_compiled.md_tick_compiled(robot)
    for _ in range(60):
        q = random_q(robot, rng, spread=0.3)
        k = int(rng.integers(len(robot.limb_names)))
        limb, xdot_sw, alpha = robot.limb_names[k], rng.normal(0, 0.1, 3), rng.uniform()
        want = distribution.md_tick(robot, q, limb, xdot_sw, alpha, data,
                                    swing_coupling=coupling, compiled=False)
        scale = alpha if coupling is distribution.SwingCoupling.ALPHA else 1.0
        got = fast(q, k, xdot_sw, alpha, scale, distribution.DLS_EPS)
        if got is None:  # the numpy route's to take (near a singularity)
            continue
        compared += 1
        assert not want.damped
        size = max(1.0, np.abs(want.xdot_b).max())
        assert np.allclose(got.xdot_b, want.xdot_b, atol=1e-10 * size, rtol=0)
        for i, name in enumerate(robot.limb_names):
            assert np.allclose(got.joints[i], want.joint_velocities[name], atol=1e-10 * size,
                               rtol=0)
        tick = distribution.md_tick(robot, q, limb, xdot_sw, alpha, data,
                                    swing_coupling=coupling)
        assert np.array_equal(tick.xdot_b, got.xdot_b)  # md_tick took the compiled route
    assert compared >= 10


def test_compiled_md_tick_declines_near_a_singularity(hubrobo):
    """A leg stretched straight (its knee at 0 rad is at the edge of its workspace): the
    compiled tick declines, and md_tick's damped route answers."""
    q = hubrobo.stance_q()
    chain = hubrobo.limbs["lf"]
    q[chain.q_idx[2]] = np.clip(0.0, chain.lower[2], chain.upper[2])
    k = hubrobo.limb_names.index("lh")
    sigma = np.linalg.svd(kinematics.gripper_jacobians(hubrobo, q, "lf")[1],
                          compute_uv=False)[-1]
    assert sigma < distribution.DLS_EPS
    assert md_compiled.md_tick_compiled(hubrobo)(q, k, np.array([0.05, 0, 0.03]), 0.5, 0.5,
                                                 distribution.DLS_EPS) is None
    assert distribution.md_tick(hubrobo, q, "lh", [0.05, 0, 0.03], 0.5).damped


def test_still_grippers_keep_every_gripper_still(any_robot):
    """Eq. (6) with xdot_e = 0, checked by Pinocchio's frame velocities of the whole state
    (away from a singularity: near one the damped pseudo-inverse trades exactness for
    bounded speeds)."""
    robot, rng = any_robot, np.random.default_rng(9)
    data, checked = robot.new_data(), 0
    while checked < 10:
        q = random_q(robot, rng, spread=0.2)
        if min(np.linalg.svd(kinematics.gripper_jacobians(robot, q, limb)[1],
                             compute_uv=False)[-1] for limb in robot.limb_names) < \
                distribution.DLS_EPS:
            continue
        checked += 1
        xdot_b = rng.normal(0, 0.05, robot.nb)
        joints = distribution.still_grippers(robot, q, xdot_b)
        v = velocity_vector(robot, q, xdot_b, joints)
        pin.forwardKinematics(robot.model, data, q, v)
        pin.updateFramePlacements(robot.model, data)
        rows = kinematics.task_rows(robot)
        for chain in robot.limbs.values():
            vel = pin.getFrameVelocity(robot.model, data, chain.frame_id,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector[rows]
            assert np.abs(vel).max() < 1e-10
