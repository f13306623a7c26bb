"""LRST (eq. 2-4) on HubRobo's crawl-gait swing: lower reactions than the baseline, step
height reached, joint limits kept, exact dL/dt equal to finite differences of Pinocchio's
momentum, clear errors and a safe fallback."""
import warnings

import numpy as np
import pytest

from ramp_planner import kinematics
from ramp_planner import lrst
from ramp_planner import momentum
from ramp_planner.swing import ViaPointSwing, baseline_swing

STRIDE, HEIGHT, PERIOD = 0.08, 0.04, 1.5


@pytest.fixture(scope="module")
def case(hubrobo):
    q = hubrobo.stance_q()
    start = kinematics.gripper_tasks(hubrobo, q)["lh"] + np.array([0, 0, 0.01])  # after the lift
    goal = start + np.array([STRIDE, 0, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a fallback would fail the test
        result = lrst.lrst_swing(hubrobo, q, "lh", goal, HEIGHT, PERIOD, start=start)
    return q, start, goal, result


def test_lrst_lowers_the_reaction_of_the_baseline(hubrobo, case):
    q, start, goal, result = case
    assert result.success and result.solve_time_s > 0  # Solve_Succeeded or acceptable
    curve = result.swing
    assert np.allclose(curve.sample([0.0])[0], start) and np.allclose(curve.sample([PERIOD])[0], goal)
    assert np.allclose(curve.sample([0.0, PERIOD], 1), 0, atol=1e-12)
    ours = lrst.score_swing(hubrobo, q, "lh", curve, HEIGHT)
    base = lrst.score_swing(hubrobo, q, "lh", baseline_swing(start, goal, HEIGHT, PERIOD,
                                                              hubrobo.surface_normal), HEIGHT)
    assert ours["max_dl_lin"] < 0.9 * base["max_dl_lin"]
    assert ours["cost"] < base["cost"]
    assert abs(ours["z"].max() - HEIGHT) < 1e-4  # reaches the step height
    assert ours["z"].min() > -1e-9  # never dips towards the surface
    assert ours["limit_margin"] >= 0 and ours["reachable"]
    # Joint limits hold on a grid 10x finer than the optimiser's, by the numeric IK.
    for t in np.linspace(0, PERIOD, 1501):
        # raises outside the limits
        kinematics.limb_ik_world(hubrobo, q, "lh", curve.sample([t])[0])


def test_exact_momentum_rate_equals_finite_differences_of_pinocchio(hubrobo, case):
    """dL/dt of the optimiser's samples against a route that shares none of its code:
    numeric IK, Pinocchio's H_bm, central differences in time."""
    q, _, _, result = case
    score = lrst.score_swing(hubrobo, q, "lh", result.swing, HEIGHT)

    def momentum_at(t, h=1e-5):
        phis = [kinematics.limb_ik_world(hubrobo, q, "lh", result.swing.sample([s])[0])
                for s in (t - h, t + h)]
        phi = kinematics.limb_ik_world(hubrobo, q, "lh", result.swing.sample([t])[0])
        qq = hubrobo.set_joint_positions(q, "lh", phi)
        return momentum.momentum_matrices(hubrobo, qq)[1]["lh"] @ ((phis[1] - phis[0]) / (2 * h))

    for k in (20, 55, 75, 110, 140):
        t = score["t"][k]
        h = 1e-4
        fd = (momentum_at(t + h) - momentum_at(t - h)) / (2 * h)
        assert np.allclose(score["ldot"][k], fd, atol=2e-5 * max(1.0, np.abs(fd).max()))


def test_lrst_steps_down_onto_a_lower_goal(hubrobo, case):
    q, start, goal, _ = case
    low = goal - np.array([0, 0, 0.02])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = lrst.lrst_swing(hubrobo, q, "lh", low, HEIGHT, PERIOD, start=start)
    assert result.success
    z = (result.swing.sample(np.linspace(0, PERIOD, 301)) - start)[:, 2]
    assert z.min() > -0.02 - 1e-9 and abs(z.max() - HEIGHT) < 1e-4


def test_lrst_bad_parameters(hubrobo):
    q = hubrobo.stance_q()
    start = kinematics.gripper_tasks(hubrobo, q)["lh"]
    with pytest.raises(ValueError, match="period"):
        lrst.lrst_swing(hubrobo, q, "lh", start + [0.08, 0, 0], HEIGHT, -1.5)
    with pytest.raises(ValueError, match="height"):
        lrst.lrst_swing(hubrobo, q, "lh", start + [0.08, 0, 0], -0.01, PERIOD)
    with pytest.raises(ValueError, match="no limb"):
        lrst.lrst_swing(hubrobo, q, "xx", start, HEIGHT, PERIOD)
    with pytest.raises(kinematics.UnreachableError, match="goal"):
        lrst.lrst_swing(hubrobo, q, "lh", start + [1.0, 0, 0], HEIGHT, PERIOD)
    with pytest.raises(ValueError, match="weights"):
        lrst.LrstWeights(lin=-1).vector()


def test_failed_solve_falls_back_to_the_baseline(hubrobo, case, monkeypatch):
    q, start, goal, _ = case
    monkeypatch.setattr(lrst.LrstProblem, "solve", lambda self, *a, **k: (
        np.full(3, np.nan), np.full(3, np.nan), {"success": False,
                                                 "return_status": "Infeasible_Problem_Detected"}, 0.01))
    with pytest.warns(RuntimeWarning, match="falling back to the baseline"):
        result = lrst.lrst_swing(hubrobo, q, "lh", goal, HEIGHT, PERIOD, start=start)
    assert not result.success and isinstance(result.swing, ViaPointSwing)
    assert "Infeasible" in result.status and np.isfinite(result.cost)


def test_relaxed_solve_is_the_optimum_of_the_full_problem(hubrobo, case):
    """The relaxed problem (no joint-limit rows) answered; the full problem, solved here
    directly from the same start, reaches the same optimum."""
    q, start, goal, result = case
    problem = lrst.lrst_problem(hubrobo, "lh", lrst.n_samples(PERIOD))
    problem.solve(start, goal, HEIGHT, PERIOD, q, lrst.LrstWeights(),
                  solver=lrst.LrstSolver.IPOPT)
    assert len(problem.last_stats) == 1  # the limits held at every sample
    p = problem.params(start, goal, HEIGHT, PERIOD, q, lrst.LrstWeights())
    a3, a4 = result.swing.points[3], result.swing.points[4]
    x0 = np.concatenate([a3, a4, [0.5], np.zeros(4)])
    ldot, _, _, z = (np.array(v) for v in problem.profile(x0, p))
    x0[6:] = [np.argmax(z) / problem.n, np.sqrt((ldot[:3] ** 2).sum(0).max()) + 1e-6,
              np.sqrt((ldot[3:] ** 2).sum(0).max()) + 1e-6, 1e-3, 1e-3]
    sol = problem.solver(x0=x0, p=p, lbx=problem.lbx, ubx=problem.ubx, lbg=problem.lbg,
                         ubg=problem.ubg)
    assert problem.solver.stats()["success"]
    full = np.array(sol["x"]).reshape(-1)
    curve = lrst.BezierSwing(lrst.bezier.lrst_control_points(start, goal, full[:3], full[3:6]),
                             PERIOD)
    cost_full = lrst.score_swing(hubrobo, q, "lh", curve, HEIGHT)["cost"]
    assert abs(result.cost - cost_full) < 1e-6 * max(1.0, cost_full)


def test_a_limit_broken_by_the_relaxed_optimum_is_enforced_by_the_full_solve(hubrobo, case):
    """Tighten one joint of lh between the baseline's range and the unconstrained LRST's:
    the relaxed optimum breaks it, so IPOPT's full problem is solved and keeps it everywhere;
    the SQP keeps it too, at the same optimum."""
    from dataclasses import replace
    from ramp_planner.robots import load_robot
    q, start, goal, free = case
    phi_free = lrst.score_swing(hubrobo, q, "lh", free.swing, HEIGHT)["phi"]
    phi_base = lrst.score_swing(hubrobo, q, "lh", baseline_swing(
        start, goal, HEIGHT, PERIOD, hubrobo.surface_normal), HEIGHT)["phi"]
    robot = load_robot("hubrobo")  # a private copy (own LRST cache): its limits change
    # The joint whose upper excursion the LRST widens most over the baseline's.
    j = int(np.argmax(phi_free.max(0) - phi_base.max(0)))
    assert phi_free[:, j].max() > phi_base[:, j].max() + 1e-3
    upper = robot.limbs["lh"].upper.copy()
    upper[j] = 0.5 * (phi_free[:, j].max() + phi_base[:, j].max())
    robot.limbs["lh"] = replace(robot.limbs["lh"], upper=upper)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a fallback would fail the test
        result = lrst.lrst_swing(robot, q, "lh", goal, HEIGHT, PERIOD, start=start,
                                 solver=lrst.LrstSolver.IPOPT)
        problem = lrst.lrst_problem(robot, "lh", lrst.n_samples(PERIOD))
        assert len(problem.last_stats) == 2  # relaxed, rejected, then the full problem
        fast = lrst.lrst_swing(robot, q, "lh", goal, HEIGHT, PERIOD, start=start)
    score = lrst.score_swing(robot, q, "lh", result.swing, HEIGHT)
    assert result.success and score["limit_margin"] >= 0
    assert fast.solver == "sqp", fast.status
    assert lrst.score_swing(robot, q, "lh", fast.swing, HEIGHT)["limit_margin"] >= 0
    assert fast.cost == pytest.approx(result.cost, rel=1e-4)
    assert score["phi"][:, j].max() <= upper[j]
    assert score["phi"][:, j].max() > upper[j] - 1e-3  # the limit is what stopped it


@pytest.mark.parametrize("reach, height", [((-0.1, 0.05, 0.0), 0.3), ((0.1, -0.1, 0.0), 0.3)],
                         ids=["ipopt through points out of reach", "a guess out of reach"])
def test_points_out_of_the_limbs_reach_leave_stderr_clean(hubrobo, capfd, reach, height):
    """A swing 0.3 m high leaves the leg's reach on the way (NaN rows): IPOPT steps around
    such points, or a guess there ends its solve (Invalid_Number_Detected, in the fallback's
    warning); neither writes CasADi's NaN lines on stderr."""
    q = hubrobo.stance_q()
    start = kinematics.gripper_tasks(hubrobo, q)["lh"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            lrst.lrst_swing(hubrobo, q, "lh", start + np.array(reach), height, 1.0, start=start,
                            solver=lrst.LrstSolver.IPOPT)
        except kinematics.IKError:  # the baseline out of reach too (the second case)
            pass
    err = capfd.readouterr().err
    assert "NaN detected" not in err and "multipliers" not in err, err
