"""lrst_sqp, LRST's SQP (the default solver): its compiled rows against LrstProblem's own
graph, its linearisation against finite differences of them, a warm start's certificate;
each HubRobo leg's first swing from the stance (flat, on the rough asteroid) solved by the
SQP to IPOPT's optimum; every swing of HubRobo's and the hexapod's first crawl cycles, flat
and rough, solved cold by the SQP itself at IPOPT's optimum; the dual-arm step by the SQP
at IPOPT's optimum."""
import warnings

import numpy as np
import pytest

from ramp_planner import kinematics, lrst
from ramp_planner.gait import CrawlGait
from ramp_planner.robots import load_robot
from ramp_planner.lrst_sqp import HESSIAN_SLOTS, SLOT_SIZES
from ramp_planner.terrain import load_terrain

ROUGH = "{kind: asteroid, seed: 1, rms_m: 0.003, correlation_m: 0.02}"


def _sqp_point(robot, limb="lh", n=100):
    """A swing's SQP problem evaluated at a point away from its optimum: (the SqpProblem,
    x, LrstProblem's parameters of the point)."""
    problem = lrst.lrst_problem(robot, limb, n)
    q = robot.stance_q()
    start = kinematics.gripper_tasks(robot, q)[limb] + [0.0, 0.0, 0.01]
    goal = start + [0.08, 0.0, 0.0]
    height, period = 0.03, 1.0
    floor = np.linspace(-0.002, 0.001, n + 1)
    p = problem.params(start, goal, height, period, q, lrst.LrstWeights(), floor)
    x = np.r_[start + [0.0, 0.01, 0.06], goal + [0.0, -0.01, 0.05], 0.4, 0.3, 0.05, 0.01, 0.02]
    sqp = problem.sqp()
    ev = sqp.evaluate
    ev.args[0][:], ev.args[1][:] = x, np.r_[p[0:6], p[7:23]]
    ev.args[2][:], ev.args[3][0] = floor, height
    return sqp, problem, x, p


def _rows(sqp, x):
    sqp.evaluate.args[0][:] = x
    res = [r.copy() for r in sqp.evaluate()]
    return res[0].reshape(-1, 12).T, res[1]


def test_the_sqp_rows_are_ipopts_problem(hubrobo):
    """Every sample's 12 rows and the 4 height rows, against the same quantities from
    LrstProblem's own (MX) graph: dL/dt, the joint angles, the elbow cosine and the heights
    of the samples; z(s*) from bezier.evaluate."""
    from ramp_planner import bezier
    sqp, problem, x, p = _sqp_point(hubrobo)
    g, heights = _rows(sqp, x)
    ldot, phi, c, z = (np.array(v) for v in problem.profile(x, p))
    lin, ang = sqp.lin, sqp.ang
    chain = hubrobo.limbs["lh"]
    floor = p[-101:]
    start, goal = p[0:3], p[3:6]
    ctrl = bezier.lrst_control_points(start, goal, x[:3], x[3:6])
    z_star = float((bezier.evaluate(ctrl, np.array([x[6]]))[0] - start) @ hubrobo.surface_normal)
    expected = np.vstack([(ldot[lin] ** 2).sum(0) - x[7] ** 2, (ldot[ang] ** 2).sum(0) - x[8] ** 2,
                          z - z_star, chain.lower[:, None] + 1e-6 - phi,
                          phi - chain.upper[:, None] + 1e-6, -1 + 1e-4 - c, c - 1 + 1e-4,
                          floor - z])
    assert np.allclose(g, expected, rtol=1e-10, atol=1e-12)
    h = p[6]
    assert np.allclose(heights, [h - z_star - x[9], z_star - h - x[9],
                                 h - z.mean() - x[10], z.mean() - h - x[10]], atol=1e-12)


def test_the_sqp_linearisation_is_the_finite_difference_of_its_rows(hubrobo):
    """The working slots' row gradients and the height rows' against central differences of
    the rows in all 11 variables; the momentum rows' Hessian in a3, a4 of the samples with a
    non-zero multiplier (more than one call's HESSIAN_SLOTS), weighted by them, against
    second central differences of the rows' values."""
    sqp, problem, x, p = _sqp_point(hubrobo)
    count = SLOT_SIZES[0]
    samples = np.linspace(3, 97, count).astype(int)
    ev = sqp.evaluate
    _rows(sqp, x)
    slot = sqp.slots[count]
    slot.args[0][:], slot.args[2][:], slot.args[3][:] = x, ev.args[1], ev.res[3]
    slot.args[1].reshape(count, 24)[:] = sqp.basis_slots[samples]
    grad = slot()[0].reshape(count, 12, 11).copy()
    rng = np.random.default_rng(1)
    lam_lin, lam_ang = np.zeros(101), np.zeros(101)
    hot = samples[rng.choice(count, HESSIAN_SLOTS + 4, replace=False)]
    lam_lin[hot], lam_ang[hot] = rng.uniform(0, 1, hot.size), rng.uniform(0, 1, hot.size)
    lam_ang[hot[0]] = 0.0  # a sample that pins only one group
    lam_lin[99] = 1.0  # a multiplier outside the working samples (3 to 97) counts for nothing
    for f in (sqp.hessian_fd, slot):
        f.args[2][:] = ev.args[1]
    hess = sqp._momentum_hessian(x, samples, lam_lin, lam_ang)
    height_grad = ev.res[2].reshape(11, 4).T.copy()
    step = 1e-6
    fd = np.zeros((12, 101, 11))
    fd_heights = np.zeros((4, 11))
    for j in range(11):
        e = np.zeros(11)
        e[j] = step
        (gp, hp), (gm, hm) = _rows(sqp, x + e), _rows(sqp, x - e)
        fd[:, :, j] = (gp - gm) / (2 * step)
        fd_heights[:, j] = (hp - hm) / (2 * step)
    assert np.allclose(grad, fd[:, samples].transpose(1, 0, 2), rtol=1e-5, atol=1e-7)
    assert np.allclose(height_grad, fd_heights, rtol=1e-6, atol=1e-8)

    def weighted(x):  # the multiplier-weighted momentum rows, from LrstProblem's own graph
        ldot = np.array(problem.profile(x, p)[0])[:, samples]
        return float(lam_lin[samples] @ (ldot[sqp.lin] ** 2).sum(0)
                     + lam_ang[samples] @ (ldot[sqp.ang] ** 2).sum(0))
    h2, expected = 1e-4, np.zeros((6, 6))
    for j in range(6):
        for m in range(6):
            ej, em = np.zeros(11), np.zeros(11)
            ej[j], em[m] = h2, h2
            expected[j, m] = (weighted(x + ej + em) - weighted(x + ej - em)
                              - weighted(x - ej + em) + weighted(x - ej - em)) / (4 * h2 * h2)
    assert np.allclose(hess.reshape(6, 6), expected, rtol=1e-4, atol=1e-6)


def _gait_swings(robot, terrain=None):
    """Each leg's first swing of the crawl from the stance (on the terrain's, if given)."""
    from ramp_planner.ground import stance_on
    gait = CrawlGait()
    q = robot.stance_q() if terrain is None else stance_on(robot, terrain)
    for limb in robot.limb_names:
        start = kinematics.gripper_tasks(robot, q)[limb] + gait.lift * robot.surface_normal
        yield q, limb, start, start + gait.stride * np.array(gait.direction), gait


def _planned_crawl(robot, cycles, terrain, monkeypatch):
    """A crawl of ``cycles`` cycles planned with every LRST solve recorded: ((args, kwargs,
    result) of each, the unrecorded lrst_swing, the plan); no baseline fallback allowed."""
    from ramp_planner import plan
    calls, original = [], plan.lrst_swing

    def recorded(*args, **kwargs):
        calls.append((args, kwargs, original(*args, **kwargs)))
        return calls[-1][2]

    monkeypatch.setattr(plan, "lrst_swing", recorded)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no baseline fallback
        planned = plan.plan_crawl(robot, CrawlGait(), "ramp", 0.5, cycles=cycles,
                                  terrain=terrain)
    return calls, original, planned


@pytest.mark.parametrize("ground", ["flat", "rough"])
def test_the_sqp_solves_each_first_swing_to_ipopts_optimum(hubrobo, ground):
    """Each leg's first swing from the stance: the SQP converges on every one, to IPOPT's
    optimum (cost within 1e-4)."""
    terrain = None if ground == "flat" else load_terrain(ROUGH)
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
        # the SQP itself solved it (with its damping: lrst_sqp.DAMPING_MIN)
        assert sqp.solver == "sqp", (limb, sqp.status)
        assert sqp.cost == pytest.approx(ipopt.cost, rel=1e-4), limb


@pytest.mark.parametrize("name", ["hubrobo", "hexapod"])
@pytest.mark.parametrize("ground", ["flat", "rough"])
def test_a_first_crawl_cycle_is_solved_cold_by_the_sqp_at_ipopts_optimum(name, ground,
                                                                         monkeypatch):
    """Every swing of a first crawl cycle (no warm start yet: the robot's mirror limbs
    taken away, see the next test), as the planner solves it: by the SQP itself, no
    hand-over, at the optimum IPOPT finds for it (cost within 1e-4), not another local
    optimum (with a Gauss-Newton Hessian and a penalty that only grew, 7 of these 16 handed
    over or converged 1 % above)."""
    robot = load_robot(name)
    monkeypatch.setattr(robot, "mirror_partners", {})
    terrain = None if ground == "flat" else load_terrain(ROUGH)
    calls, original, _ = _planned_crawl(robot, 1, terrain, monkeypatch)
    assert len(calls) == len(CrawlGait().order)
    for args, kwargs, fast in calls:
        assert kwargs["warm"] is None and fast.solver == "sqp", (args[2], fast.status)
        ipopt = original(*args, **{**kwargs, "solver": lrst.LrstSolver.IPOPT})
        assert ipopt.solver == "ipopt" and ipopt.success
        assert fast.cost == pytest.approx(ipopt.cost, rel=1e-4), (args[2], fast.status)


def test_the_mirror_limbs_are_the_left_and_right_legs_of_a_pair(hubrobo, dual_arm):
    """Robot.mirror_partners: HubRobo's and the hexapod's left and right legs of each pair
    (their hips and stance grippers mirror through the base's x-z plane, as Pinocchio
    places them); none on the dual-arm, whose fixed and swing arms are not mirrored."""
    assert hubrobo.mirror_partners == {"lf": "rf", "rf": "lf", "lh": "rh", "rh": "lh"}
    assert load_robot("hexapod").mirror_partners == {
        "lf": "rf", "rf": "lf", "lm": "rm", "rm": "lm", "lh": "rh", "rh": "lh"}
    assert dual_arm.mirror_partners == {}
    feet = kinematics.gripper_tasks(hubrobo, hubrobo.stance_q())
    np.testing.assert_allclose(feet["rf"], feet["lf"] * [1, -1, 1], atol=1e-12)


@pytest.mark.parametrize("name", ["hubrobo", "hexapod"])
@pytest.mark.parametrize("ground", ["flat", "rough"])
def test_a_first_swing_starts_from_its_mirror_limb_s_optimum_reflected(name, ground,
                                                                       monkeypatch):
    """In a first crawl cycle a leg whose mirror leg has swung starts from that leg's
    optimum reflected (LrstWarmStart.mirrored: the base's sagittal plane is the straight
    crawl's), and the SQP converges from it to the optimum IPOPT finds from the lab's
    guess (cost within 1e-4), in fewer iterations than the SQP takes from the guess (with
    the reflection left out the flat crawl's rh takes more: the start is no nearer). The
    legs whose mirror leg has not swung yet start cold."""
    robot = load_robot(name)
    terrain = None if ground == "flat" else load_terrain(ROUGH)
    calls, original, planned = _planned_crawl(robot, 1, terrain, monkeypatch)
    assert planned.diagnostics.verdict.value == "ok"
    solved, mirrored = {}, 0
    for args, kwargs, fast in calls:
        limb = args[2]
        partner = robot.mirror_partners[limb]
        if partner not in solved:
            assert kwargs["warm"] is None
        else:
            mirrored += 1
            assert kwargs["warm"] == solved[partner].warm.mirrored()
            assert fast.solver == "sqp" and "from the warm start" in fast.status, fast.status
            ipopt = original(*args, **{**kwargs, "warm": None,
                                       "solver": lrst.LrstSolver.IPOPT})
            assert fast.cost == pytest.approx(ipopt.cost, rel=1e-4), limb
            cold = original(*args, **{**kwargs, "warm": None})
            assert fast.iterations < cold.iterations, (limb, fast.iterations)
        solved[limb] = fast
    assert mirrored >= 2  # (the gait's order: HubRobo's rh and rf, the hexapod's two)


def test_the_dual_arm_step_is_the_sqps_at_ipopts_optimum(dual_arm):
    q = dual_arm.stance_q()
    start = kinematics.gripper_tasks(dual_arm, q)["swing"]
    goal = start + [0.15, 0.0, 0.0]
    results = {solver: lrst.lrst_swing(dual_arm, q, "swing", goal, 0.07, 2.0, start=start,
                                       solver=solver) for solver in lrst.LrstSolver}
    fast, ipopt = results[lrst.LrstSolver.SQP], results[lrst.LrstSolver.IPOPT]
    assert fast.solver == "sqp" and ipopt.solver == "ipopt" and ipopt.success, fast.status
    assert fast.cost == pytest.approx(ipopt.cost, rel=1e-4)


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


def test_a_mirrored_warm_start_is_the_mirror_image_of_the_swing():
    """LrstWarmStart.mirrored, re-expressed for the mirror swing (both ends reflected
    through a vertical plane that holds the stride, then shifted): its control points are
    the mirror images S (p - end) of the original's about the new ends, in world
    coordinates; s* and the epigraph carry over, the Hessian of the multipliers does not.
    And a crawl of no stride (the swing's frame has no direction of its own) starts its
    mirrored legs cold: the planner does not mirror it."""
    from ramp_planner import plan
    from ramp_planner.lrst_sqp import Multipliers
    normal = np.array([0.0, 0.0, 1.0])
    start = np.array([-0.1, 0.15, 0.01])
    goal = start + [0.08, 0.01, 0.003]
    x = np.r_[start + [0.01, -0.02, 0.05], goal + [-0.02, -0.015, 0.04], 0.4, 0.2, 0.03, 0.0,
              0.02]
    warm = lrst.LrstWarmStart.of(x, start, goal, normal,
                                 Multipliers(np.ones(3), np.zeros(3), 0.5, np.eye(11)))
    m = np.cross(normal, goal - start)
    m /= np.linalg.norm(m)
    reflect = np.eye(3) - 2.0 * np.outer(m, m)
    shift = np.array([0.02, -0.31, 0.0])
    start_m, goal_m = reflect @ start + shift, reflect @ goal + shift
    x_m = warm.mirrored().x0(start_m, goal_m, normal)
    np.testing.assert_allclose(x_m[:3], start_m + reflect @ (x[:3] - start), atol=1e-12)
    np.testing.assert_allclose(x_m[3:6], goal_m + reflect @ (x[3:6] - goal), atol=1e-12)
    np.testing.assert_array_equal(x_m[6:], x[6:])
    mirrored = warm.mirrored().multipliers
    assert mirrored.hessian is None and mirrored.z == 0.5
    hub = load_robot("hubrobo")
    planner = plan.PhasePlanner(hub, "ramp", 0.5, 0.01, hub.stance_q(), lrst.LrstWeights(),
                                0.0, 0.0)
    feet = kinematics.gripper_tasks(hub, hub.stance_q())
    planner.warm_starts["lh"] = warm
    assert planner._warm_start("rh", feet["rh"], feet["rh"]) is None  # no stride
    assert planner._warm_start("rh", feet["rh"], feet["rh"] + [0.0, 0.0, 0.02]) is None
    assert planner._warm_start("rh", feet["rh"], feet["rh"] + [0.08, 0.0, 0.0]) is not None
    assert planner._warm_start("rh", feet["rh"], feet["rh"] + [0.0, 0.08, 0.0]) is None
    assert planner._warm_start("lf", feet["lf"], feet["lf"] + [0.08, 0.0, 0.0]) is None


@pytest.mark.parametrize("ground", ["flat", "rough"])
def test_a_crawl_warm_starts_every_later_swing_at_ipopts_optimum(hubrobo, ground, monkeypatch):
    """Three crawl cycles: the first cycle's swings are solved cold (from the lab's guess)
    or from their mirror leg's optimum (the test above); every later one starts from its
    limb's last optimum with the SQP's multipliers, is solved by the SQP, and ends at the
    optimum IPOPT finds for it cold, within 1e-4."""
    terrain = None if ground == "flat" else load_terrain(ROUGH)
    calls, original, planned = _planned_crawl(hubrobo, 3, terrain, monkeypatch)
    assert planned.diagnostics.verdict.value == "ok"
    legs = len(hubrobo.limb_names)
    assert len(calls) == 3 * legs
    own = {}
    for args, kwargs, result in calls[:legs]:
        assert kwargs["warm"] is None or kwargs["warm"] == own[
            hubrobo.mirror_partners[args[2]]].mirrored()
        own[args[2]] = result.warm
    for args, kwargs, result in calls[legs:]:
        assert kwargs["warm"] is not None and result.solver == "sqp", result.status
        assert kwargs["warm"].multipliers is not None
        cold = original(*args, **{**kwargs, "warm": None, "solver": lrst.LrstSolver.IPOPT})
        assert result.cost == pytest.approx(cold.cost, rel=1e-4)


def test_a_warm_start_is_certified_only_where_it_is_the_optimum(hubrobo, monkeypatch):
    """A warm start from an SQP optimum, for the same swing, is certified on its active rows
    (the working set is never built) and stays where it is, with the optimum's multipliers.
    Starts inside every row but above the optimum (s_lin, or s_lin and s_ang, 0.1 % above
    the largest momentum rates: those rows are no longer within reach of their bound) are
    not: the SQP iterates back to the optimum, epigraph variables included."""
    import dataclasses
    q, limb, start, goal, gait = next(_gait_swings(hubrobo))
    swing = (hubrobo, q, limb, goal, gait.step_height, gait.curve_period)
    cold = lrst.lrst_swing(*swing, start=start, solver=lrst.LrstSolver.SQP)
    assert cold.solver == "sqp", cold.status
    x = np.r_[cold.swing.points[3], cold.swing.points[4]]
    sqp = lrst.lrst_problem(hubrobo, limb, lrst.n_samples(gait.curve_period)).sqp()

    class Counted:
        """The working set, its calls counted."""

        def __init__(self, f):
            self.f, self.args, self.res, self.calls = f, f.args, f.res, 0

        def __call__(self):
            self.calls += 1
            return self.f()

    counted = Counted(sqp.working_set)
    monkeypatch.setattr(sqp, "working_set", counted)
    warm = lrst.lrst_swing(*swing, start=start, warm=cold.warm)
    assert warm.solver == "sqp" and warm.iterations == 1, warm.status
    assert "certified" in warm.status and counted.calls == 0
    assert np.allclose(np.r_[warm.swing.points[3], warm.swing.points[4]], x, rtol=0, atol=1e-12)
    for before, after in ((cold.warm.multipliers.lin, warm.warm.multipliers.lin),
                          (cold.warm.multipliers.ang, warm.warm.multipliers.ang)):
        assert np.array_equal(before != 0, after != 0)
        assert np.allclose(after, before, rtol=1e-6, atol=1e-9)
    s_lin, s_ang, *heights = cold.warm.epigraph
    for epigraph in ((1.001 * s_lin, s_ang, *heights), (1.001 * s_lin, 1.001 * s_ang, *heights)):
        moved = dataclasses.replace(cold.warm, epigraph=epigraph)
        again = lrst.lrst_swing(*swing, start=start, warm=moved)
        assert again.solver == "sqp" and "certified" not in again.status, again.status
        assert again.iterations > 1
        assert np.allclose(np.r_[again.swing.points[3], again.swing.points[4]], x, rtol=0,
                           atol=1e-6)
        assert np.allclose(again.warm.epigraph[:2], (s_lin, s_ang), rtol=1e-6, atol=0)
        assert again.cost == pytest.approx(cold.cost, rel=1e-9)


def test_ipopt_alone_solves_from_the_labs_guess_whatever_the_warm_start(hubrobo):
    """LrstSolver.IPOPT is the verification path: a warm start given with it is not tried by
    the SQP (the solve is IPOPT's, from the lab's guess: its iterations are those of a cold
    IPOPT solve), and its optimum is the SQP path's."""
    q, limb, start, goal, gait = next(_gait_swings(hubrobo))
    swing = (hubrobo, q, limb, goal, gait.step_height, gait.curve_period)
    sqp = lrst.lrst_swing(*swing, start=start)
    cold = lrst.lrst_swing(*swing, start=start, solver=lrst.LrstSolver.IPOPT)
    warm = lrst.lrst_swing(*swing, start=start, solver=lrst.LrstSolver.IPOPT, warm=sqp.warm)
    assert (sqp.solver, cold.solver, warm.solver) == ("sqp", "ipopt", "ipopt")
    assert warm.iterations == cold.iterations > 1
    assert warm.cost == pytest.approx(sqp.cost, rel=1e-4)
    with pytest.raises(ValueError, match="lrst_solver must be one of sqp, ipopt, got 'bobyqa'"):
        lrst.check_lrst_solver("bobyqa")


def test_a_solve_is_its_own_whatever_the_sqp_solved_before():
    """The SQP's answer does not depend on what it solved before: a swing solved cold, then
    again after another swing of the same limb (another stride), is the same to the bit;
    so is a warm start from it used for a swing whose goal moved (the SQP iterates from
    it), after either of two other solves. (qpOASES hot-started each solve's first QP from
    the last one it had solved: the rounding it changed took the line search another way,
    in a sweep to another local optimum.)"""
    robot = load_robot("hubrobo")  # its own problems, solved here first
    q, limb, start, goal, gait = next(_gait_swings(robot))

    def swing(to, **kwargs):
        return lrst.lrst_swing(robot, q, limb, to, gait.step_height, gait.curve_period,
                               start=start, **kwargs)

    shorter, moved = start + 0.6 * (goal - start), goal + np.array([0.0, 0.005, 0.0])
    first = swing(goal)
    swing(shorter)
    again = swing(goal)
    warm = swing(moved, warm=first.warm)  # after the cold solve of ``again``
    swing(shorter)
    warm_again = swing(moved, warm=first.warm)  # after the shorter swing's
    assert first.solver == again.solver == warm.solver == "sqp"
    assert warm.iterations > 1, warm.status  # not certified: the SQP iterated
    for a, b in ((first, again), (warm, warm_again)):
        assert np.array_equal(a.swing.points, b.swing.points)
        assert a.iterations == b.iterations and a.status == b.status
        for lams in ("lin", "ang"):
            assert np.array_equal(getattr(a.warm.multipliers, lams),
                                  getattr(b.warm.multipliers, lams))
