"""lrst_sqp, LRST's opt-in SQP: its compiled per-sample Jacobian against finite differences
of its values, and on each HubRobo leg's first swing from the stance (flat, on the rough
asteroid) and the dual-arm step the same optimum as IPOPT wherever it converges, IPOPT's own
answer wherever it does not. (Not every swing of a planned crawl holds: on its flat lf
swings the SQP converges to another local optimum, 1 % above IPOPT's; ramp_planner/README.md,
"Bench".)"""
import warnings

import numpy as np
import pytest

from ramp_planner import kinematics, lrst
from ramp_planner.gait import CrawlGait
from ramp_planner.lrst_sqp import SLOT_SIZES
from ramp_planner.terrain import load_terrain

ROUGH = "{kind: asteroid, seed: 1, rms_m: 0.003, correlation_m: 0.02}"


def test_the_slot_jacobian_is_the_finite_difference_of_the_values(hubrobo):
    q = hubrobo.stance_q()
    problem = lrst.lrst_problem(hubrobo, "lh", 100).sqp()
    start = kinematics.gripper_tasks(hubrobo, q)["lh"] + [0.0, 0.0, 0.01]
    goal = start + [0.08, 0.0, 0.0]
    rot = np.array(hubrobo.base_placement(q).rotation)
    par = np.r_[start, goal, 1.0, rot.reshape(-1, order="F"), hubrobo.base_placement(q)
                .translation, 0.1, 0.2, 0.3]
    a = np.r_[start + [0.0, 0.0, 0.06], goal + [0.0, 0.0, 0.05]]
    count = SLOT_SIZES[0]
    samples = np.linspace(5, 95, count).astype(int)
    vj = problem.vj[count]
    vj.args[0][:], vj.args[2][:] = a, par
    vj.args[1][:] = problem.basis[samples].transpose(0, 2, 1).reshape(-1)
    out, jac = (r.copy() for r in vj())
    nout = problem.nout
    jac = jac.reshape(count, 6, nout).transpose(2, 0, 1)  # nout x samples x 6

    def values(a):
        problem.v_all.args[0][:], problem.v_all.args[2][:] = a, par
        return problem.v_all()[0].reshape(-1, nout).T[:, samples].copy()

    assert np.allclose(values(a), out.reshape(count, nout).T, rtol=1e-12, atol=1e-12)
    h = 1e-6
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd = (values(a + e) - values(a - e)) / (2 * h)
        assert np.allclose(jac[:, :, j], fd, rtol=1e-5, atol=1e-6), j


def _gait_swings(robot, terrain=None):
    """Each leg's first swing of the crawl from the stance (on the terrain's, if given)."""
    from ramp_planner.ground import stance_on
    gait = CrawlGait()
    q = robot.stance_q() if terrain is None else stance_on(robot, terrain)
    for limb in robot.limb_names:
        start = kinematics.gripper_tasks(robot, q)[limb] + gait.lift * robot.surface_normal
        yield q, limb, start, start + gait.stride * np.array(gait.direction), gait


@pytest.mark.parametrize("ground", ["flat", "rough"])
def test_the_sqp_reaches_ipopts_optimum_or_hands_over_to_ipopt(hubrobo, ground):
    terrain = None if ground == "flat" else load_terrain(ROUGH)
    converged = 0
    for q, limb, start, goal, gait in _gait_swings(hubrobo, terrain):
        results = {}
        for solver in lrst.LrstSolver:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # no baseline fallback
                results[solver] = lrst.lrst_swing(
                    hubrobo, q, limb, goal, gait.step_height, gait.curve_period, start=start,
                    terrain=terrain, clearance=0.5 * gait.lift, solver=solver)
        ipopt, sqp = results[lrst.LrstSolver.IPOPT], results[lrst.LrstSolver.SQP]
        assert ipopt.solver == "ipopt" and ipopt.success
        if sqp.solver == "sqp":
            converged += 1
            assert sqp.cost == pytest.approx(ipopt.cost, rel=1e-4), limb
        else:  # handed over: IPOPT's very answer, and the status says why
            assert sqp.solver == "ipopt" and "(SQP: " in sqp.status
            assert sqp.cost == ipopt.cost
    assert converged >= 1  # the SQP path itself ran to the end somewhere


def test_the_dual_arm_step_gets_ipopts_optimum_either_way(dual_arm):
    q = dual_arm.stance_q()
    start = kinematics.gripper_tasks(dual_arm, q)["swing"]
    goal = start + [0.15, 0.0, 0.0]
    costs = {}
    for solver in lrst.LrstSolver:
        res = lrst.lrst_swing(dual_arm, q, "swing", goal, 0.07, 2.0, start=start,
                              solver=solver)
        assert res.success
        costs[solver] = res.cost
    assert costs[lrst.LrstSolver.SQP] == pytest.approx(costs[lrst.LrstSolver.IPOPT], rel=1e-4)


def test_a_warm_start_is_the_swing_re_expressed_for_its_new_ends():
    """LrstWarmStart keeps a3 and a4 in the swing's own frame: the same swing moved and
    turned about the normal gets the moved and turned control points back."""
    normal = np.array([0.0, 0.0, 1.0])
    start, goal = np.array([0.1, 0.2, 0.0]), np.array([0.18, 0.2, 0.01])
    x = np.r_[start + [0.01, 0.02, 0.05], goal + [-0.02, 0.01, 0.04], 0.4, 0.2, 0.03, 0.0,
              0.02]
    warm = lrst.LrstWarmStart.of(x, start, goal, normal)
    assert np.allclose(warm.x0(start, goal, normal), x)
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about z
    shift = np.array([0.3, -0.1, 0.002])
    moved = warm.x0(turn @ start + shift, turn @ goal + shift, normal)
    assert np.allclose(moved[:3], turn @ x[:3] + shift)
    assert np.allclose(moved[3:6], turn @ x[3:6] + shift)
    assert np.allclose(moved[6:], x[6:])


@pytest.mark.parametrize("ground", ["flat", "rough"])
def test_a_crawl_warm_starts_every_later_swing_at_ipopts_optimum(hubrobo, ground, monkeypatch):
    """Three crawl cycles: the first cycle's swings are IPOPT's (cold, from the lab's
    guess); every later one starts from its limb's last optimum (from the third cycle on,
    with the SQP's multipliers), is solved by the SQP, and ends at the optimum IPOPT finds
    for it cold, within 1e-4."""
    from ramp_planner import plan
    terrain = None if ground == "flat" else load_terrain(ROUGH)
    calls = []
    original = plan.lrst_swing

    def recorded(*args, **kwargs):
        result = original(*args, **kwargs)
        calls.append((args, kwargs, result))
        return result

    monkeypatch.setattr(plan, "lrst_swing", recorded)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no baseline fallback
        planned = plan.plan_crawl(hubrobo, CrawlGait(), "ramp", 0.5, cycles=3, terrain=terrain)
    assert planned.diagnostics.verdict.value == "ok"
    legs = len(hubrobo.limb_names)
    assert len(calls) == 3 * legs
    for args, kwargs, result in calls[:legs]:
        assert kwargs["warm"] is None and result.solver == "ipopt"
    for k, (args, kwargs, result) in enumerate(calls[legs:]):
        assert kwargs["warm"] is not None and result.solver == "sqp", result.status
        assert (kwargs["warm"].multipliers is not None) == (k >= legs)
        cold = original(*args, **{**kwargs, "warm": None})
        assert result.cost == pytest.approx(cold.cost, rel=1e-4)
