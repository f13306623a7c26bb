"""Whole-body plans: supports still, momentum identities of MD along the plan, limits,
gait timing and commands, flags and clear errors. Checks use FK and Pinocchio's momentum
directly, not the plan's own diagnostics."""
import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

from ramp_planner import kinematics
from ramp_planner import momentum
from ramp_planner import plan as planning
from ramp_planner.gait import CrawlGait, SingleStep
from ramp_planner.robots import load_robot, model_dir


@pytest.fixture(scope="module")
def dual_plans(dual_arm):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a flagged plan warns; the verdicts are checked below
        return {(m, a): planning.plan_single_step(dual_arm, method=m, alpha=a)
                for m, a in (("bl", 0.0), ("ramp", 0.0), ("ramp", 0.5), ("ramp", 1.0))}


@pytest.fixture(scope="module")
def crawl_bl(hubrobo):
    return planning.plan_crawl(hubrobo, method="bl")


@pytest.fixture(scope="module")
def crawl_ramp(hubrobo):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return planning.plan_crawl(hubrobo, method="ramp", alpha=0.5)


def support_drift(robot, plan):
    """Largest move of a grasping gripper away from where it grasped, by FK."""
    state = {n: True for n in robot.limb_names}
    anchor, worst = {}, 0.0
    cmds = sorted(plan.gripper_commands)
    ci = 0
    for k, t in enumerate(plan.t):
        while ci < len(cmds) and cmds[ci].t <= t + 1e-12:
            state[cmds[ci].limb] = cmds[ci].grasp
            anchor.pop(cmds[ci].limb, None)
            ci += 1
        tasks = kinematics.gripper_tasks(robot, plan.q[k])
        for n in robot.limb_names:
            if state[n]:
                ref = anchor.setdefault(n, tasks[n])
                worst = max(worst, np.linalg.norm((tasks[n] - ref)[:3 if robot.root == "free_flyer" else 2]))
    return worst


def momenta(robot, plan):
    return np.array([momentum.total_momentum(robot, q, v) for q, v in zip(plan.q, plan.v)])


def within_limits(robot, plan):
    for lb in robot.limbs.values():
        phi = plan.q[:, lb.q_idx]
        if np.any(phi < lb.lower - 1e-12) or np.any(phi > lb.upper + 1e-12):
            return False
    return np.all(np.isfinite(plan.q)) and np.all(np.isfinite(plan.v))


def test_dual_arm_plans_keep_the_fixed_limb_still_and_step(dual_arm, dual_plans):
    for (method, alpha), plan in dual_plans.items():
        assert support_drift(dual_arm, plan) < 1e-3, (method, alpha)
        assert within_limits(dual_arm, plan)
        step = SingleStep()
        assert plan.t[-1] == pytest.approx(step.swing_period + 2 * step.grip_time)
        assert np.all(np.diff(plan.t) > 0)
        start = kinematics.gripper_tasks(dual_arm, plan.q[0])["swing"]
        end = kinematics.gripper_tasks(dual_arm, plan.q[-1])["swing"]
        assert np.allclose(end - start, [0.15, 0, 0], atol=1e-9)
        assert np.allclose(plan.joint_velocities[-1], 0)
        assert [(c.limb, c.verb) for c in plan.gripper_commands] == [("swing", "release"),
                                                                       ("swing", "grasp")]


def test_md_momentum_along_the_plan(dual_arm, dual_plans):
    h0 = np.abs(momenta(dual_arm, dual_plans[("ramp", 0.0)])).max(axis=0)
    h1 = momenta(dual_arm, dual_plans[("ramp", 1.0)])
    assert np.abs(h1).max() < 1e-9 * max(1.0, h0.max())  # alpha = 1: none left
    half = dual_plans[("ramp", 0.5)]
    l_half = momenta(dual_arm, half)
    # alpha = 0.5: at every tick, exactly half of the swing limb's own momentum is left.
    lb = dual_arm.limbs["swing"]
    for q, v, l in zip(half.q, half.v, l_half):
        _, h_bm = momentum.momentum_matrices(dual_arm, q)
        assert np.allclose(l, 0.5 * h_bm["swing"] @ v[lb.v_idx], atol=1e-12)
    peak_half = np.abs(l_half).max(axis=0)
    assert np.all(peak_half < 0.8 * h0) and np.all(peak_half > 0.3 * h0)
    # The base moves only when distributing.
    assert np.allclose(dual_plans[("ramp", 0.0)].xdot_b, 0)
    assert np.abs(dual_plans[("ramp", 1.0)].xdot_b).max() > 1e-3


def test_the_full_reading_of_eq_8_leaves_a_fraction_of_the_base_still_swing_momentum(dual_arm):
    """swing_coupling "full": at every tick the total momentum is (1 - alpha) times what the
    swing limb would carry with the base still, H_bm,sw J_sw^+ xdot_sw (xdot_sw the swing
    gripper's world velocity, here the plan's own joint velocities through Pinocchio's
    Jacobians); the base turns further than with the reference's reading."""
    from ramp_planner.distribution import SwingCoupling
    lb = dual_arm.limbs["swing"]
    plans = {c: planning.plan_single_step(dual_arm, method="ramp", alpha=0.5, swing_coupling=c)
             for c in SwingCoupling}
    full = plans[SwingCoupling.FULL]
    assert full.ok
    for q, v, total in zip(full.q, full.v, momenta(dual_arm, full)):
        j_b, j_m = kinematics.gripper_jacobians(dual_arm, q, "swing")
        xdot_b = momentum.base_velocity(dual_arm, q, v)
        xdot_sw = j_b @ xdot_b + j_m @ v[lb.v_idx]
        _, h_bm = momentum.momentum_matrices(dual_arm, q)
        base_still = h_bm["swing"] @ np.linalg.solve(j_m, xdot_sw)
        assert np.allclose(total, 0.5 * base_still, atol=1e-9)
    yaw = {c: np.abs(np.arctan2(p.q[:, 3], p.q[:, 2])).max() for c, p in plans.items()}
    assert yaw[SwingCoupling.FULL] > 1.2 * yaw[SwingCoupling.ALPHA] > 0
    with pytest.raises(ValueError, match="swing_coupling must be one of alpha, full"):
        planning.plan_single_step(dual_arm, swing_coupling="half")


def test_a_plan_says_which_solver_solved_each_swing(dual_arm, dual_plans):
    """The SQP by default; IPOPT alone when asked (lrst_solver), at the same optimum; a bad
    solver name is refused before planning."""
    assert [s.lrst_solver for s in dual_plans[("ramp", 0.0)].diagnostics.swings] == ["sqp"]
    ipopt = planning.plan_single_step(dual_arm, method="ramp", alpha=0.0, lrst_solver="ipopt")
    (swing,) = ipopt.diagnostics.swings
    assert swing.lrst_solver == "ipopt" and swing.lrst_success
    assert swing.lrst_cost == pytest.approx(
        dual_plans[("ramp", 0.0)].diagnostics.swings[0].lrst_cost, rel=1e-4)
    with pytest.raises(ValueError, match="lrst_solver must be one of"):
        planning.plan_single_step(dual_arm, lrst_solver="bobyqa")


def test_lrst_plan_reacts_less_than_the_baseline(dual_plans):
    bl = dual_plans[("bl", 0.0)].diagnostics.swings[0].max_dl_lin
    lrst = dual_plans[("ramp", 0.0)].diagnostics.swings[0]
    assert lrst.lrst_success and lrst.max_dl_lin < bl


def test_crawl_cycle_timing_commands_and_supports(hubrobo, crawl_bl):
    plan, gait = crawl_bl, CrawlGait()
    assert gait.cycle_time == pytest.approx(4 * (1.5 + 2 * 0.1 + 1.5))
    assert plan.t[-1] == pytest.approx(gait.cycle_time) and np.all(np.diff(plan.t) > 0)
    assert np.max(np.diff(plan.t)) <= 0.01 + 1e-12
    cmds = plan.gripper_commands
    assert [c.limb for c in cmds if not c.grasp] == ["lh", "rh", "lf", "rf"]
    assert len([c for c in cmds if c.grasp]) == 4
    for (t0, l0, a), (t1, l1, b) in zip(cmds[::2], cmds[1::2]):
        assert l0 == l1 and not a and b
        assert t1 - t0 == pytest.approx(gait.grip_time + gait.swing_period)
        # the limb stands still while its gripper opens and after it closes
        for t_a in (t0, t1):
            k = np.flatnonzero((plan.t >= t_a - 1e-9) & (plan.t <= t_a + gait.grip_time + 1e-9))
            assert len(k) == int(round(gait.grip_time / plan.dt)) + 1
            assert np.all(plan.q[k] == plan.q[k[0]]) and np.all(plan.v[k[:-1]] == 0.0)
    assert support_drift(hubrobo, plan) < 1e-3
    assert within_limits(hubrobo, plan)
    advance = plan.q[-1][:3] - plan.q[0][:3]
    assert np.allclose(advance, [0.08, 0, 0], atol=1e-9)
    assert plan.ok and plan.diagnostics.verdict == "ok"


def test_crawl_with_partial_distribution(hubrobo, crawl_ramp, crawl_bl):
    plan = crawl_ramp
    assert support_drift(hubrobo, plan) < 1e-3 and within_limits(hubrobo, plan)
    assert all(s.lrst_success for s in plan.diagnostics.swings)
    assert plan.t[-1] == pytest.approx(CrawlGait().cycle_time)
    # Peak planned reaction per swing below the baseline's.
    for ours, base in zip(plan.diagnostics.swings, crawl_bl.diagnostics.swings):
        assert ours.max_dl_lin < base.max_dl_lin
    assert min(plan.diagnostics.min_manipulability.values()) > 0


def test_singular_plans_are_flagged(dual_arm):
    with pytest.warns(RuntimeWarning, match="singular"):
        plan = planning.plan_single_step(dual_arm, method="bl", singular_threshold=1.0)
    assert not plan.ok and plan.diagnostics.verdict == "singular"
    assert plan.diagnostics.singular_limbs


@pytest.mark.parametrize("kwargs, match", [
    (dict(step=SingleStep(swing_period=-2.0)), "swing_period"),
    (dict(alpha=1.5), "alpha"), (dict(alpha=-0.1), "alpha"),
    (dict(method="xx"), "method"),
    (dict(step=SingleStep(limb="nope")), "limb"),
])
def test_plan_bad_parameters(dual_arm, kwargs, match):
    with pytest.raises(ValueError, match=match):
        planning.plan_single_step(dual_arm, **kwargs)


def test_crawl_bad_parameters(hubrobo, dual_arm):
    with pytest.raises(ValueError, match="base_period"):
        planning.plan_crawl(hubrobo, CrawlGait(base_period=-1.5), method="bl")
    with pytest.raises(ValueError, match="no time for the swing"):
        planning.plan_crawl(hubrobo, CrawlGait(lift_time=0.8), method="bl")
    with pytest.raises(ValueError, match="order"):
        planning.plan_crawl(hubrobo, CrawlGait(order=("lh", "lh")), method="bl")
    with pytest.raises(ValueError, match="legged"):
        planning.plan_crawl(dual_arm)


def test_ramp_qp_walks_where_full_distribution_hits_a_limit(hubrobo):
    """HubRobo with alpha = 1: plain MD drives the swing leg into a joint limit (flagged,
    truncated); ramp_qp completes the cycle inside every limit with a lower peak reaction
    than the baseline."""
    with pytest.warns(RuntimeWarning, match="joint_limit"):
        fmd = planning.plan_crawl(hubrobo, method="ramp", alpha=1.0)
    assert fmd.diagnostics.verdict == "joint_limit" and fmd.t[-1] < CrawlGait().cycle_time
    assert within_limits(hubrobo, fmd)
    assert_ends_at_rest(fmd, swing="lh")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        qp = planning.plan_crawl(hubrobo, method="ramp_qp", alpha=1.0)
    # neither a QP failure nor a flag; only segments where alpha backed off (each swing's)
    assert caught and all("falls short of alpha 1" in str(w.message) for w in caught)
    assert qp.ok and qp.t[-1] == pytest.approx(CrawlGait().cycle_time)
    assert within_limits(hubrobo, qp) and support_drift(hubrobo, qp) < 1e-3
    for lb in hubrobo.limbs.values():
        assert np.all(np.abs(qp.v[:, lb.v_idx]) <= lb.velocity_limit + 1e-9)
    bl = planning.plan_crawl(hubrobo, method="bl")
    assert max(s.max_dl_lin for s in qp.diagnostics.swings) < \
        0.5 * max(s.max_dl_lin for s in bl.diagnostics.swings)


def assert_ends_at_rest(plan, swing=None):
    """A plan cut short: its last sample at rest (joints and base), no gripper command after
    it; ``swing`` released and never told to grasp again, or no command at all if None."""
    assert np.all(plan.v[-1] == 0) and np.all(plan.xdot_b[-1] == 0)
    assert np.all(np.diff(plan.t) > 0)
    assert all(c.t <= plan.t[-1] + 1e-12 for c in plan.gripper_commands)
    if swing is None:
        assert plan.gripper_commands == []
    else:
        assert [(c.limb, c.grasp) for c in plan.gripper_commands][-1] == (swing, False)


@pytest.mark.parametrize("robot_name, kwargs, verdict, match, limb", [
    ("dual_arm", dict(step=SingleStep(stride=0.6)), "unreachable",
     r"t = 0.00 s: swing goal of limb 'swing': dual_arm limb 'swing': target \[0.6725, "
     r"-0.46, -1.5708\] is out of reach \(distance 0.6011 m, reach 0.0750 to 0.4250 m\)",
     "swing"),
    ("hubrobo", dict(gait=CrawlGait(stride=0.14), method="bl"), "joint_limit",
     r"t = 0.00 s: swing goal of limb 'lh': hubrobo limb 'lh': target \[-0.0, 0.14, -0.1\] "
     r"needs lh_joint1 = -77.1 deg, outside \[-60.0, 60.0\]", "lh"),
])
def test_a_foothold_out_of_reach_is_a_verdict_before_anything_moves(
        robot_name, kwargs, verdict, match, limb, request):
    """A stride the limb cannot make: the plan's verdict and its reason (the limb, the
    target, what is wrong), not an exception; nothing moves, the gripper never opens. The
    failure names the limb and the goal (the limb's start a stride on) for a program too."""
    robot = request.getfixturevalue(robot_name)
    plan_of = planning.plan_crawl if robot_name == "hubrobo" else planning.plan_single_step
    with pytest.warns(RuntimeWarning, match=f"flagged {verdict}"):
        plan = plan_of(robot, **kwargs)
    assert plan.diagnostics.verdict == verdict and not plan.ok
    assert re.fullmatch(match, plan.diagnostics.reason), plan.diagnostics.reason
    failure = plan.diagnostics.failure
    stride = kwargs["step"].stride if "step" in kwargs else kwargs["gait"].stride
    start = kinematics.gripper_tasks(robot, robot.stance_q())[limb]
    lift = 0.0 if "step" in kwargs else kwargs["gait"].lift * robot.surface_normal
    assert failure.limb == limb
    assert np.allclose(failure.point, start + lift + [stride, 0.0, 0.0][:len(start)],
                       atol=1e-12)
    assert len(plan.t) == 1 and np.array_equal(plan.q[0], robot.stance_q())
    assert_ends_at_rest(plan)


def test_a_swing_neither_lrst_nor_the_baseline_can_make_is_a_verdict(dual_arm):
    """A step height beyond the arm's reach: LRST and its baseline fallback both leave it;
    the plan stops where the swing would start, the gripper released, at rest."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan = planning.plan_single_step(dual_arm, SingleStep(step_height=0.4), method="ramp")
    said = " | ".join(str(w.message) for w in caught)
    assert "falling back to the baseline swing" in said and "flagged unreachable" in said
    assert plan.diagnostics.verdict == "unreachable"
    assert plan.diagnostics.reason.startswith(
        "t = 0.10 s: dual_arm limb 'swing': neither LRST nor the baseline swing from "
        "[0.0725, 0.0, -1.5708] to [0.2225, 0.0, -1.5708] at height 0.4 stays inside the "
        "limb's reach")
    assert plan.t[-1] == pytest.approx(SingleStep().grip_time)  # the release's standstill
    assert np.allclose(plan.q, dual_arm.stance_q()) and within_limits(dual_arm, plan)
    assert_ends_at_rest(plan, swing="swing")


def test_a_swing_that_fails_after_the_lift_ends_at_rest_in_the_air(hubrobo, monkeypatch):
    """LRST raising a joint limit after the lift (the base moved the goal out of the
    limits): the plan ends at rest with the leg lifted and open, flagged with the reason."""
    def no_swing(robot, q, limb, *args, **kwargs):
        raise kinematics.JointLimitError(f"swing goal of limb {limb!r}: beyond lh_joint1")
    monkeypatch.setattr(planning, "lrst_swing", no_swing)
    with pytest.warns(RuntimeWarning, match="flagged joint_limit"):
        plan = planning.plan_crawl(hubrobo, method="ramp")
    gait = CrawlGait()
    assert plan.diagnostics.reason == (f"t = {gait.grip_time + gait.lift_time:.2f} s: swing "
                                       "goal of limb 'lh': beyond lh_joint1")
    assert plan.t[-1] == pytest.approx(gait.grip_time + gait.lift_time)
    lifted = kinematics.gripper_tasks(hubrobo, plan.q[-1])["lh"] - \
        kinematics.gripper_tasks(hubrobo, plan.q[0])["lh"]
    assert lifted @ hubrobo.surface_normal == pytest.approx(gait.lift, abs=1e-6)
    assert within_limits(hubrobo, plan) and support_drift(hubrobo, plan) < 1e-3
    assert_ends_at_rest(plan, swing="lh")


def test_a_base_move_past_the_legs_limits_ends_at_rest_where_they_held(hubrobo):
    """A base target the supports cannot follow: the plan stops at the last tick their IK
    held, at rest there (not one more sample at the same pose), flagged joint_limit."""
    p = planning.PhasePlanner(hubrobo, "bl", 0.0, 0.01, None, planning.LrstWeights(), 0.02,
                              0.0)
    target = pin.SE3(p.base0.rotation, p.base0.translation + np.array([0.2, 0.0, 0.0]))
    assert not p.base_phase(target, 1.5)
    with pytest.warns(RuntimeWarning, match="flagged joint_limit"):
        plan = p.finish()
    assert plan.diagnostics.reason == ("t = 0.79 s: hubrobo limb 'lf': target [0.03, 0.14, "
                                       "-0.11] needs lf_joint1 = 60.6 deg, outside [-60.0, "
                                       "60.0]")
    assert plan.t[-1] == pytest.approx(0.78) and not np.array_equal(plan.q[-2], plan.q[-1])
    assert within_limits(hubrobo, plan) and support_drift(hubrobo, plan) < 1e-3
    assert_ends_at_rest(plan)


def peak_force(robot, plan):
    """Largest |dP/dt| of the plan's total momentum, Pinocchio's, by central differences."""
    mom = np.array([momentum.total_momentum(robot, q, v) for q, v in zip(plan.q, plan.v)])
    lin = [i for i, r in enumerate(robot.rows) if r < 3]
    return float(np.linalg.norm(np.gradient(mom, plan.t, axis=0)[:, lin], axis=1).max())


@pytest.fixture(scope="module")
def slow_dual_arm(tmp_path_factory):
    """The dual-arm robot with joints of 1.3 rad/s: full MD's step needs more (about 1.45),
    PMD's less (about 1.25)."""
    out = tmp_path_factory.mktemp("slow_dual_arm")
    for ext in ("urdf", "srdf", "yaml"):
        text = (model_dir() / f"dual_arm.{ext}").read_text()
        (out / f"dual_arm.{ext}").write_text(text.replace('velocity="3.0"', 'velocity="1.3"'))
    robot = load_robot(out / "dual_arm.yaml")
    assert all(np.all(lb.velocity_limit == 1.3) for lb in robot.limbs.values())
    return robot


def test_the_dual_arm_step_at_alpha_1_is_within_every_joint_limit(dual_arm, dual_plans):
    """FMD runs on the robot in the paper ("at high speeds"): our model's limits must admit
    it. Positions and speeds of the plan, and the torques that Pinocchio's RNEA gives for its
    motion (the base free, the fixed gripper's reaction zero as MD intends), inside the
    URDF's limits, with margin on speed."""
    plan = dual_plans[("ramp", 1.0)]
    assert plan.ok and plan.diagnostics.verdict == "ok"
    assert within_limits(dual_arm, plan)
    data = dual_arm.new_data()
    acc = np.gradient(plan.v, plan.t, axis=0)
    for lb in dual_arm.limbs.values():
        speeds = np.abs(plan.v[:, lb.v_idx])
        assert np.all(speeds <= 0.8 * lb.velocity_limit), speeds.max()
        tau = np.array([pin.rnea(dual_arm.model, data, q, v, a)[lb.v_idx]
                        for q, v, a in zip(plan.q, plan.v, acc)])
        assert np.all(np.abs(tau) <= lb.effort_limit), np.abs(tau).max()


def test_ramp_qp_backs_off_smoothly_where_the_limits_bind(slow_dual_arm, monkeypatch):
    """Dual-arm with slower joints, at alpha = 1: full MD needs the swing joints beyond their
    limit. Removing all the momentum until the limit binds, then what is left (the QP tick by
    tick), makes a force spike well above the baseline's; ramp_qp lowers the fraction for the
    whole swing instead and stays at or below PMD's peak, inside every speed limit."""
    dual_arm = slow_dual_arm
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dual_plans = {(m, a): planning.plan_single_step(dual_arm, method=m, alpha=a)
                      for m, a in (("bl", 0.0), ("ramp", 0.5), ("ramp", 1.0))}
    assert dual_plans[("ramp", 1.0)].diagnostics.verdict == "speed_limit"
    assert dual_plans[("ramp", 0.5)].ok
    with pytest.warns(RuntimeWarning, match="falls short of alpha 1") as caught:
        qp = planning.plan_single_step(dual_arm, method="ramp_qp", alpha=1.0)
    assert len(caught) == 1  # nothing from the passes it threw away
    assert qp.ok and within_limits(dual_arm, qp)
    for lb in dual_arm.limbs.values():
        assert np.all(np.abs(qp.v[:, lb.v_idx]) <= lb.velocity_limit + 1e-9)
    (applied,) = qp.diagnostics.alpha_applied
    assert 0.25 <= applied.alpha < 1.0
    bl, pmd = peak_force(dual_arm, dual_plans[("bl", 0.0)]), \
        peak_force(dual_arm, dual_plans[("ramp", 0.5)])
    assert peak_force(dual_arm, qp) <= pmd * 1.05 < bl
    # The same QP without backing off (a residual of any rate accepted): the spike.
    monkeypatch.setattr(planning, "QP_SPIKE", 1e12)
    greedy = planning.plan_single_step(dual_arm, method="ramp_qp", alpha=1.0)
    assert greedy.diagnostics.alpha_applied[0].alpha == 1.0
    assert peak_force(dual_arm, greedy) > 2 * bl


def test_gaits_from_planner_parameters(hubrobo, dual_arm):
    """A robot's gait: its description's kind and defaults, then the parameters given."""
    from ramp_planner.gait import gait_for
    crawl = gait_for(hubrobo, {"swing_period": 2.0, "grip_time": 0.0,
                               "rate": 50.0})  # not a gait parameter: ignored
    assert crawl == CrawlGait(swing_period=2.0, grip_time=0.0)
    assert gait_for(hubrobo) == CrawlGait()  # the description's defaults: DESIGN.md's crawl
    assert crawl.base_move == pytest.approx(0.02)  # the stride over four legs
    step = gait_for(dual_arm, {"stride": 0.1, "lift": 0.01})
    assert step == SingleStep(stride=0.1, step_height=0.07, swing_period=2.0)
    with pytest.raises(ValueError, match="grip_time"):
        gait_for(hubrobo, {"grip_time": -0.1}).validate(("lf", "lh", "rh", "rf"))


def test_a_foot_that_starts_above_the_surface_lands_on_it(hubrobo):
    """The foothold is on the surface plane, not at the start's height: a grasp 3 mm up does
    not carry over to the next step."""
    q = hubrobo.stance_q()
    start = kinematics.gripper_tasks(hubrobo, q)["lh"]
    up = start + 0.003 * hubrobo.surface_normal
    q = hubrobo.set_joint_positions(q, "lh", kinematics.limb_ik_world(hubrobo, q, "lh", up))
    plan = planning.plan_crawl(hubrobo, method="bl", q0=q)
    t_grasp = next(c.t for c in plan.gripper_commands if c.limb == "lh" and c.grasp)
    k = int(np.flatnonzero(plan.t >= t_grasp - 1e-9)[0])
    landed = kinematics.gripper_tasks(hubrobo, plan.q[k])["lh"]
    assert abs(landed @ hubrobo.surface_normal) < 1e-6
    assert landed[0] - up[0] == pytest.approx(CrawlGait().stride, abs=1e-6)


@pytest.mark.parametrize("method", ["ramp", "ramp_qp"])
def test_a_crawl_is_planned_the_same_whatever_was_planned_before(method):
    """A crawl planned in a process that planned another one first (a sweep's worker) is
    the crawl planned first, to the bit (ramp_qp's tick QPs as well:
    distribution.QpDistributor.restart); its later swings are still certified warm
    starts."""
    robot = load_robot("hubrobo")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        first = planning.plan_crawl(robot, CrawlGait(), method, 0.25, cycles=2)
        # another stride and alpha: the same LRST problems (the same swing period)
        planning.plan_crawl(robot, CrawlGait(stride=0.06), method, 0.5, cycles=2)
        again = planning.plan_crawl(robot, CrawlGait(), method, 0.25, cycles=2)
    assert np.array_equal(first.q, again.q)
    later = again.diagnostics.swings[len(robot.limb_names):]
    assert all("certified" in s.lrst_status for s in later), [s.lrst_status for s in later]
