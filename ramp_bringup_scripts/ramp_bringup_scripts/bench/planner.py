"""Planner benchmarks: LRST (IPOPT and lrst_sqp's SQP, exact derivatives) against the lab's
published approach (derivative-free BOBYQA from NLopt, xtol_rel 1e-4, maxeval 1000, over the
same sampled cost with finite-differenced joint velocities and momentum), cold and from a warm
start (the previous cycle's optimum: lrst_sqp's SQP, BOBYQA from the same point); LRST's two
solvers side by side, swing by swing; one MD tick; a whole crawl-gait cycle, cold and warm.

Fair fight: BOBYQA's cost is a CasADi function compiled to C by compiled.py, the same
machinery that compiles LRST's per-sample function for IPOPT; the Python callback overhead
NLopt adds per evaluation is measured and removed from BOBYQA's time. Both answers are scored
by one function (lrst.score_swing: exact dL/dt on the same samples).
"""
from __future__ import annotations

import statistics
import time
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import nlopt
import numpy as np

from ramp_planner import bezier, distribution, kinematics, lrst, momentum, plan
from ramp_planner.gait import CrawlGait
from ramp_planner.compiled import compile_function
from ramp_planner.robots import load_robot
from ramp_planner.symbolic import SymbolicLimb, base_pose, rest_mass_moment

CYCLE_RUNS = 3  # crawl cycles planned for plan_cycle_ms
WARM_CYCLE_RUNS = 5  # pairs of one and two cycles planned for plan_cycle_ms_warm


def _fd(x, dt):
    """np.gradient along columns for CasADi: central inside, one-sided at the ends."""
    n = x.shape[1]
    cols = [(x[:, 1] - x[:, 0]) / dt]
    cols += [(x[:, k + 1] - x[:, k - 1]) / (2 * dt) for k in range(1, n - 1)]
    cols += [(x[:, n - 1] - x[:, n - 2]) / dt]
    return ca.horzcat(*cols)


def lab_cost_function(robot, limb, n, period, weights, penalty=1e3):
    """The lab's cost as a CasADi SX function of (a3, a4; start, goal, h, R_b, p_b, rest):
    IK at every sample, finite-differenced joint velocities and momentum rate, exact max
    and mean over the samples, and a penalty per radian of joint-limit violation or unit of
    elbow cosine beyond reach (the lab's IK-failure cost)."""
    sym = SymbolicLimb(robot, limb)
    chain = robot.limbs[limb]
    a3, a4 = ca.SX.sym("a3", 3), ca.SX.sym("a4", 3)
    start, goal, h = ca.SX.sym("start", 3), ca.SX.sym("goal", 3), ca.SX.sym("h")
    rot, pos, rest = ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3), ca.SX.sym("rest", 3)
    dt = period / n
    b0 = bezier.bernstein(bezier.LRST_DEGREE, np.arange(n + 1) / n)
    ctrl = bezier.lrst_control_points(start.T, goal.T, a3.T, a4.T)
    xs = (ca.DM(b0) @ ctrl).T
    phis, viol = [], 0
    for k in range(n + 1):
        phi_c, c = sym.ik(rot, pos, xs[:, k])
        viol += ca.fmax(ca.fabs(c) - 1, 0)
        phis.append(phi_c)
        viol += ca.sum1(ca.fmax(ca.DM(chain.lower) - phi_c, 0)
                        + ca.fmax(phi_c - ca.DM(chain.upper), 0))
    phi = ca.horzcat(*phis)
    phid = _fd(phi, dt)
    ph, phd = ca.SX.sym("ph", 3), ca.SX.sym("phd", 3)
    mom_f = ca.Function("mom", [rot, pos, rest, ph, phd], [sym.momentum(rot, pos, rest, ph, phd)])
    mom = ca.horzcat(*[mom_f(rot, pos, rest, phi[:, k], phid[:, k]) for k in range(n + 1)])
    ldot = _fd(mom, dt)
    lin, ang = momentum.row_groups(robot)
    z = ((xs - ca.repmat(start, 1, n + 1)).T @ ca.DM(robot.surface_normal)).T
    w = weights.vector()
    cost = (w[0] * ca.mmax(ca.sqrt(ca.sum1(ldot[lin, :] ** 2)))
            + w[1] * ca.mmax(ca.sqrt(ca.sum1(ldot[ang, :] ** 2)))
            + w[2] * ca.fabs(h - ca.mmax(z)) + w[3] * ca.fabs(h - ca.sum2(z) / (n + 1))
            + penalty * viol)
    return ca.Function("lab_cost", [ca.vertcat(a3, a4), start, goal, h, rot, pos, rest], [cost])


def _timed(f) -> float:
    tic = time.perf_counter()
    f()
    return time.perf_counter() - tic


def ipopt_floor_s(repeats: int = 50) -> tuple[float, int]:
    """IPOPT's own floor through CasADi, with LRST's options: the least wall time of a
    two-variable quadratic with one linear row (a few iterations; the solve's fixed costs
    dominate). No LRST solve by IPOPT can take less, so t_BOBYQA / floor bounds the speedup
    any IPOPT formulation of LRST can reach on this machine."""
    x = ca.SX.sym("x", 2)
    solver = ca.nlpsol("floor", "ipopt", {"x": x, "f": ca.sumsqr(x - 1), "g": x[0] + x[1]},
                       {**lrst.IPOPT_OPTIONS, "expand": True})
    solver(x0=[0.5, 0.2], lbg=-10, ubg=1)
    best = min(_timed(lambda: solver(x0=[0.5, 0.2], lbg=-10, ubg=1)) for _ in range(repeats))
    return best, int(solver.stats()["iter_count"])


@dataclass
class BobyqaRun:
    """One BOBYQA run over the compiled lab cost: its answer and its time without the
    Python callback's overhead."""

    x: np.ndarray
    evaluations: int
    seconds: float  # evaluations x the compiled time + the algorithm's own
    wall_s: float
    eval_s: float  # one compiled evaluation
    callback_s: float  # one through the Python callback
    status: int


def lab_cost(robot, q, limb, start, goal, height, period, weights):
    """The lab's cost compiled (cached on disk) and its arguments for this swing."""
    n = lrst.n_samples(period)
    f = compile_function(lab_cost_function(robot, limb, n, period, weights), with_jacobian=False)
    rot, pos = base_pose(robot, q)
    return f, (start, goal, height, rot, pos, rest_mass_moment(robot, q, limb))


def bobyqa(f, args, x0: np.ndarray, initial_step: float | None = None) -> BobyqaRun:
    """NLopt's BOBYQA from x0 with the lab's settings (xtol_rel 1e-4, maxeval 1000, bounds
    x0 +- 0.2); ``initial_step``: its initial trust radius (NLopt's default: from the
    bounds)."""
    # Compiled time per evaluation (no Python in the loop): a mapped call over 200 points,
    # the least of 5 (the machine's noise only ever adds: BOBYQA's best time)
    pts = x0[:, None] + 0.005 * np.random.default_rng(0).normal(size=(6, 200))
    fmap = f.map(200)
    fmap(pts, *args)
    t_eval = min(_timed(lambda: fmap(pts, *args)) for _ in range(5)) / 200
    calls = [0]

    def objective(x, grad):
        calls[0] += 1
        return float(f(x, *args))

    # Python overhead of one callback (the wrapper and the DM conversion, not the algorithm).
    tic = time.perf_counter()
    for _ in range(200):
        objective(x0, None)
    t_callback = (time.perf_counter() - tic) / 200
    calls[0] = 0
    opt = nlopt.opt(nlopt.LN_BOBYQA, 6)
    opt.set_min_objective(objective)
    opt.set_xtol_rel(1e-4)
    opt.set_maxeval(1000)
    opt.set_lower_bounds(x0 - 0.2)
    opt.set_upper_bounds(x0 + 0.2)
    if initial_step is not None:
        opt.set_initial_step(initial_step)
    tic = time.perf_counter()
    x_bob = opt.optimize(x0)
    wall = time.perf_counter() - tic
    evals = calls[0]
    return BobyqaRun(x_bob, evals, max(wall - evals * t_callback, 0.0) + evals * t_eval, wall,
                     t_eval, t_callback, opt.last_optimize_result())


def bobyqa_vs_lrst(robot, q, limb, start, goal, height, period, weights):
    tic = time.perf_counter()
    f, args = lab_cost(robot, q, limb, start, goal, height, period, weights)
    print(f"  BOBYQA's cost compiled to C in {time.perf_counter() - tic:.1f} s (cached on disk)")
    n = lrst.n_samples(period)
    a3, a4 = bezier.lrst_initial_guess(start, goal, height, robot.surface_normal)
    run = bobyqa(f, args, np.concatenate([a3, a4]))
    x_bob, evals, t_bob, t_bob_wall = run.x, run.evaluations, run.seconds, run.wall_s
    t_eval, t_callback = run.eval_s, run.callback_s

    ipopt = lrst.LrstSolver.IPOPT  # IPOPT alone here; the default path's (SQP) is below
    lrst.lrst_swing(robot, q, limb, goal, height, period, weights, start=start,
                    solver=ipopt)  # warm cache
    times, res = [], None
    for _ in range(3):
        res = lrst.lrst_swing(robot, q, limb, goal, height, period, weights, start=start,
                              solver=ipopt)
        times.append(res.solve_time_s)
    t_lrst = statistics.median(times)
    iters = res.iterations
    solves = lrst.lrst_problem(robot, limb, n).last_stats  # the relaxed, maybe the full one
    n_fun = {k[len("n_call_nlp_"):]: sum(st[k] for st in solves)
             for k in solves[0] if k.startswith("n_call_nlp_")}
    t_fun = sum(st[k] for st in solves for k in st if k.startswith("t_wall_nlp_"))
    bob_swing = lrst.BezierSwing(bezier.lrst_control_points(start, goal, x_bob[:3], x_bob[3:]),
                                 period)
    s_ours = lrst.score_swing(robot, q, limb, res.swing, height, weights)
    s_bob = lrst.score_swing(robot, q, limb, bob_swing, height, weights)
    print(f"  swing {robot.name}/{limb}: stride {np.linalg.norm(goal - start):.3f} m, "
          f"height {height} m, period {period} s, {n + 1} samples")
    print(f"  BOBYQA : {evals} evaluations, {t_eval * 1e6:.1f} us per compiled evaluation "
          f"(+{(t_callback - t_eval) * 1e6:.1f} us Python callback, removed), "
          f"{t_bob * 1e3:.1f} ms total ({t_bob_wall * 1e3:.1f} ms wall), "
          f"status {run.status}")
    print(f"  LRST   : IPOPT {res.status} ({len(solves)} solve(s): relaxed"
          f"{', then full' if len(solves) > 1 else ', limits verified at every sample'}), "
          f"{iters} iterations, evaluations "
          f"{', '.join(f'{k} {v}' for k, v in n_fun.items() if v)}; {t_fun * 1e3:.1f} ms in "
          f"compiled functions, {t_lrst * 1e3:.1f} ms total "
          f"({t_lrst / max(iters, 1) * 1e3:.2f} ms per iteration)")
    for name, s in (("BOBYQA", s_bob), ("LRST", s_ours)):
        print(f"  score {name:6s}: cost {s['cost']:.5f} (max|dL_lin/dt| {s['max_dl_lin']:.4f} N, "
              f"max|dL_ang/dt| {s['max_dl_ang']:.5f} N m, |h-max z| {s['h_max_err'] * 1e3:.3f} mm,"
              f" |h-mean z| {s['h_mean_err'] * 1e3:.2f} mm), joint margin "
              f"{np.degrees(s['limit_margin']):.1f} deg")
    print(f"  lab's FD cost at the optima: BOBYQA {float(f(x_bob, *args)):.5f}, "
          f"LRST {float(f(np.concatenate([res.swing.points[3], res.swing.points[4]]), *args)):.5f}")
    # The exact derivatives alone: one Jacobian of the relaxed problem's rows, all samples.
    problem = lrst.lrst_problem(robot, limb, n)
    jac = problem.relaxed.get_function("nlp_jac_g")
    x_opt = np.concatenate([res.swing.points[3], res.swing.points[4], [0.5], np.ones(4)])
    p_opt = problem.params(start, goal, height, period, q, weights)
    jac(x_opt, p_opt)
    t_jac = min(_timed(lambda: jac(x_opt, p_opt)) for _ in range(50))
    print(f"  one exact Jacobian over the {n + 1} samples: {t_jac * 1e3:.2f} ms "
          f"({t_jac / t_eval:.0f} BOBYQA evaluations): a solver that needs even one is at "
          f"most {t_bob / t_jac:.1f}x faster than BOBYQA")
    t_floor, floor_iters = ipopt_floor_s()
    print(f"  IPOPT's floor: a 2-variable quadratic, LRST's options, {floor_iters} iterations, "
          f"{t_floor * 1e3:.2f} ms; a speedup of 2 needs LRST in {t_bob / 2 * 1e3:.2f} ms, "
          f"and no IPOPT solve can beat {t_bob / t_floor:.1f}x")
    return t_bob / t_lrst, s_bob["cost"], t_bob / t_floor, run


# BOBYQA's initial trust radius from a warm start: a millimetre, the order by which a
# periodic gait's swing optimum moves from one cycle to the next (printed: the SQP's move)
WARM_RADIUS_M = 1e-3
# Crawls planned for the warm comparison; BOBYQA runs as many times from the same point
# (its time: their median), and so does the SQP, back to back (the median of WARM_REPEATS),
# each time continuing the limb's previous solve, solved again first and not timed (the
# planner's solve does: its QP memories are that one's, lrst_sqp.SqpProblem.solve).
# Printed beside: the SQP's time inside the planner's own calls (other solves and a
# thousand ticks between them, caches as those leave them), one per crawl.
WARM_RUNS = 5
WARM_REPEATS = 21


class WarmSwing(NamedTuple):
    """One warm-started swing, by both solvers from the same point (_warm_swing)."""

    limb: str
    sqp_s: float  # the median back to back
    planner_s: float  # the median inside the planner's calls
    bobyqa_s: float  # the median of its runs


class WarmRatios(NamedTuple):
    """BOBYQA's time over the SQP's for one cycle's warm swings (warm_vs_bobyqa): over all
    its swings (their summed times), inside the planner's calls, and lh's alone."""

    all_swings: float
    in_planner: float
    lh: float


def warm_vs_bobyqa(hub, gait, weights) -> tuple[WarmRatios, WarmRatios]:
    """Every leg's swing of the second crawl cycle, started from the first cycle's optimum
    (a cold or mirrored solve's) re-expressed for it (lrst.LrstWarmStart), and of the
    third, started from the second's (the steady state of a gait), each by the SQP and by
    BOBYQA from that same point: the ratios of the second cycle, then of the third. The
    cycle's sum over its four swings, so that no one swing's BOBYQA path (whose evaluations
    move by a third with the smallest change of its problem) decides it."""
    runs = []
    original = plan.lrst_swing
    for _ in range(WARM_RUNS):
        calls = []

        def recorded(*args, **kwargs):
            result = original(*args, **kwargs)
            calls.append((args, kwargs, result))
            return result

        plan.lrst_swing = recorded
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                plan.plan_crawl(hub, gait, method="ramp", alpha=0.5, cycles=3)
        finally:
            plan.lrst_swing = original
        runs.append(calls)
    limbs = list(dict.fromkeys(c[0][2] for c in runs[0]))  # in the gait's order
    ratios = []
    for cycle in (2, 3):
        swings = [_warm_swing([[c for c in run if c[0][2] == limb][cycle - 2:cycle]
                               for run in runs], weights, cycle) for limb in limbs]
        sqp, planner = sum(w.sqp_s for w in swings), sum(w.planner_s for w in swings)
        bob = sum(w.bobyqa_s for w in swings)
        lh = next(w for w in swings if w.limb == "lh")
        ratios.append(WarmRatios(bob / sqp, bob / planner, lh.bobyqa_s / lh.sqp_s))
        print(f"  cycle {cycle}'s {len(swings)} warm swings: SQP {sqp * 1e3:.2f} ms "
              f"({planner * 1e3:.2f} ms inside the planner's calls), BOBYQA {bob * 1e3:.2f} ms: "
              f"{bob / sqp:.2f}x ({bob / planner:.2f}x inside the planner)")
    return ratios[0], ratios[1]


def _continued(previous, call) -> float:
    """The SQP's time on ``call`` (a recorded lrst_swing call, warm-started from the
    limb's ``previous`` one) as the planner solves it: that previous solve first (not
    timed), so that this one continues it, with the QP memories it left
    (lrst_sqp.SqpProblem.solve), from the start the planner's call had."""
    (p_args, p_kwargs, _), (args, kwargs, _) = previous, call
    first = lrst.lrst_swing(*p_args, **p_kwargs)
    if first.warm != kwargs["warm"]:
        raise RuntimeError(f"the previous solve of {args[2]}, solved again, ended elsewhere "
                           f"than in the planner's call: {first.warm} vs {kwargs['warm']}")
    return lrst.lrst_swing(*args, **{**kwargs, "warm": first.warm}).solve_time_s


def _warm_swing(calls, weights, cycle: int) -> WarmSwing:
    """``calls``: per crawl, the limb's (previous, this) lrst_swing calls."""
    previous, call = calls[0]
    args, kwargs, res = call
    robot, q, limb, goal, height, period = args[:6]
    start, warm = kwargs["start"], kwargs["warm"]
    t_planner = statistics.median(result.solve_time_s for _, (_, _, result) in calls)
    t_sqp = statistics.median(_continued(previous, call) for _ in range(WARM_REPEATS))
    x_warm = warm.x0(start, goal, robot.surface_normal)
    f, fargs = lab_cost(robot, q, limb, start, goal, height, period, weights)
    bobyqa_runs = [bobyqa(f, fargs, x_warm[:6], WARM_RADIUS_M) for _ in range(len(calls))]
    run = bobyqa_runs[0]
    t_bob = statistics.median(r.seconds for r in bobyqa_runs)
    bob = lrst.score_swing(robot, q, limb, lrst.BezierSwing(
        bezier.lrst_control_points(start, goal, run.x[:3], run.x[3:]), period), height, weights)
    moved = np.abs(np.r_[res.swing.points[3], res.swing.points[4]] - x_warm[:6]).max()
    origin = "the first's optimum" if cycle == 2 else "the second's"
    print(f"  warm start (cycle {cycle}'s {limb} from {origin}): SQP "
          f"{t_sqp * 1e3:.2f} ms (median of {WARM_REPEATS}; inside the planner's calls "
          f"{t_planner * 1e3:.2f} ms, median of {len(calls)}), "
          f"{res.iterations} iteration(s), cost {res.cost:.6f}, moved "
          f"{moved * 1e3:.3f} mm ({res.solver}: {res.status}); BOBYQA from the same point, "
          f"initial radius {WARM_RADIUS_M * 1e3:g} mm: {run.evaluations} evaluations, "
          f"{t_bob * 1e3:.2f} ms, cost {bob['cost']:.6f}: {t_bob / t_sqp:.2f}x "
          f"({t_bob / t_planner:.2f}x inside the planner)")
    return WarmSwing(limb, t_sqp, t_planner, t_bob)


def _median_solve(robot, q, limb, goal, height, period, start, solver, terrain=None,
                  clearance=0.0, repeats=3):
    """The median of ``repeats`` timed solves (after one that builds and warms the caches),
    and the last result."""
    kwargs = dict(start=start, terrain=terrain, clearance=clearance, solver=solver)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lrst.lrst_swing(robot, q, limb, goal, height, period, **kwargs)
        results = [lrst.lrst_swing(robot, q, limb, goal, height, period, **kwargs)
                   for _ in range(repeats)]
    return statistics.median(r.solve_time_s for r in results), results[-1]


def sqp_vs_ipopt(hub, gait) -> tuple[float, lrst.LrstResult, float]:
    """LRST's two solvers side by side, swing by swing: each HubRobo leg's first swing of
    the crawl from the stance, and the dual-arm step. The median time of the SQP path (the
    default) on the bench's swing (HubRobo lh) and its result, and the fraction of the
    swings on which the SQP converged (elsewhere the path ends with IPOPT's answer)."""
    cases = []
    q = hub.stance_q()
    for limb in hub.limb_names:
        start = kinematics.gripper_tasks(hub, q)[limb] + gait.lift * hub.surface_normal
        cases.append((f"hubrobo/{limb}", hub, q, limb,
                      start + gait.stride * np.array(gait.direction), gait.step_height,
                      gait.curve_period, start, None, 0.0))
    arm = load_robot("dual_arm")
    q = arm.stance_q()
    start = kinematics.gripper_tasks(arm, q)["swing"]
    cases.append(("dual_arm/swing", arm, q, "swing", start + [0.15, 0.0, 0.0], 0.07, 2.0,
                  start, None, 0.0))
    converged, first = 0, None
    cases.sort(key=lambda case: case[3] != "lh")  # the bench's swing first
    print("LRST, SQP (lrst_sqp) against IPOPT, swing by swing (median of 3 solves):")
    for name, robot, q, limb, goal, height, period, start, terrain, clearance in cases:
        t_i, r_i = _median_solve(robot, q, limb, goal, height, period, start,
                                 lrst.LrstSolver.IPOPT, terrain, clearance)
        t_s, r_s = _median_solve(robot, q, limb, goal, height, period, start,
                                 lrst.LrstSolver.SQP, terrain, clearance)
        converged += r_s.solver == "sqp"
        first = (t_s, r_s) if first is None else first
        print(f"  {name:15s} IPOPT {t_i * 1e3:6.1f} ms {r_i.iterations:3d} it cost "
              f"{r_i.cost:.6f} | SQP path {t_s * 1e3:6.1f} ms {r_s.iterations:3d} it cost "
              f"{r_s.cost:.6f} ({r_s.solver}: {r_s.status})")
    return (*first, converged / len(cases))


def md_tick_us(robot, n=3000):
    q = robot.stance_q()
    data = robot.new_data()
    v = np.array([0.05, 0.0, 0.03])
    for _ in range(100):
        distribution.md_tick(robot, q, "lh", v, 0.5, data)
    samples = []
    for _ in range(5):
        tic = time.perf_counter()
        for _ in range(n // 5):
            distribution.md_tick(robot, q, "lh", v, 0.5, data)
        samples.append((time.perf_counter() - tic) / (n // 5))
    return statistics.median(samples) * 1e6


def run() -> dict:
    hub = load_robot("hubrobo")
    gait = CrawlGait()
    q = hub.stance_q()
    start = kinematics.gripper_tasks(hub, q)["lh"] + gait.lift * hub.surface_normal
    goal = start + gait.stride * np.array(gait.direction)
    print("LRST vs BOBYQA (the gait's first swing, HubRobo lh):")
    ipopt_speedup, bob_cost, bound, bob = bobyqa_vs_lrst(
        hub, q, "lh", start, goal, gait.step_height, gait.curve_period, lrst.LrstWeights())
    t_sqp, sqp, sqp_converged = sqp_vs_ipopt(hub, gait)
    per_iteration = t_sqp / max(sqp.iterations, 1)
    print(f"LRST's default path (the SQP) on the bench's swing, cold: {sqp.iterations} "
          f"iterations, {t_sqp * 1e3:.1f} ms, {per_iteration * 1e3:.2f} ms an iteration = "
          f"{per_iteration / bob.eval_s:.0f} BOBYQA evaluations; BOBYQA took "
          f"{bob.evaluations} ({bob.seconds * 1e3:.1f} ms): twice its speed leaves "
          f"{bob.seconds / 2 / per_iteration:.1f} iterations at this cost; cost "
          f"{sqp.cost:.5f} against BOBYQA's {bob_cost:.5f}")
    warm_first, warm = warm_vs_bobyqa(hub, gait, lrst.LrstWeights())
    tick = md_tick_us(hub)
    print(f"MD tick (HubRobo, 1 swing + 3 support legs): {tick:.1f} us")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tic = time.perf_counter()
        plan.plan_crawl(hub, gait, method="ramp", alpha=0.5)  # caches warm from above
        first = time.perf_counter() - tic
        cycles, solves, unmirrored = [], [], []
        partners = hub.mirror_partners
        for _ in range(CYCLE_RUNS):  # the median: single runs vary on a shared machine
            tic = time.perf_counter()
            p = plan.plan_crawl(hub, gait, method="ramp", alpha=0.5)
            cycles.append(time.perf_counter() - tic)
            solves += [s.lrst_solve_s for s in p.diagnostics.swings]
            # side by side: the same cycle with every first swing from the lab's guess
            hub.mirror_partners = {}
            try:
                tic = time.perf_counter()
                plan.plan_crawl(hub, gait, method="ramp", alpha=0.5)
                unmirrored.append(time.perf_counter() - tic)
            finally:
                hub.mirror_partners = partners
        plan.plan_crawl(hub, gait, method="ramp_qp", alpha=0.5)  # its QP built
        qp_cycles = []
        for _ in range(CYCLE_RUNS):  # the constrained MD (one QP a tick)
            tic = time.perf_counter()
            plan.plan_crawl(hub, gait, method="ramp_qp", alpha=0.5)
            qp_cycles.append(time.perf_counter() - tic)
        rough = rough_terrain()
        plan.plan_crawl(hub, gait, method="ramp", alpha=0.5, terrain=rough)  # its stance
        rough_cycles = []
        for _ in range(CYCLE_RUNS):
            tic = time.perf_counter()
            pr = plan.plan_crawl(hub, gait, method="ramp", alpha=0.5, terrain=rough)
            rough_cycles.append(time.perf_counter() - tic)
        # the steady state: a second cycle, its swings warm-started from the first's (two
        # cycles' time less one's, planned back to back: the median of those differences,
        # not of medians taken minutes apart, which the machine's drift made negative)
        seconds = {}
        for name, terrain in (("flat", None), ("rough", rough)):
            diffs = []
            for _ in range(WARM_CYCLE_RUNS):
                walls = []
                for cycles_n in (1, 2):
                    tic = time.perf_counter()
                    plan.plan_crawl(hub, gait, method="ramp", alpha=0.5, cycles=cycles_n,
                                    terrain=terrain)
                    walls.append(time.perf_counter() - tic)
                diffs.append(walls[1] - walls[0])
            seconds[name] = statistics.median(diffs)
            print(f"a second crawl cycle ({name}), warm-started from the first: median "
                  f"{seconds[name] * 1e3:.0f} ms of {', '.join(f'{d * 1e3:.0f}' for d in diffs)}"
                  " (two cycles less one, back to back)")
    cycle, rough_cycle = statistics.median(cycles), statistics.median(rough_cycles)
    warm_cycle, warm_rough = seconds["flat"], seconds["rough"]
    print(f"crawl cycle (ramp, alpha 0.5, {len(p.t)} ticks): median {cycle * 1e3:.0f} ms of "
          f"{', '.join(f'{c * 1e3:.0f}' for c in cycles)} (first run {first * 1e3:.0f} ms); "
          f"LRST solves {', '.join(f'{s * 1e3:.0f}' for s in solves)} ms; "
          f"verdict {p.diagnostics.verdict}")
    qp_cycle = statistics.median(qp_cycles)
    print(f"  the same cycle by ramp_qp (a qpOASES QP a tick): median {qp_cycle * 1e3:.0f} ms of "
          f"{', '.join(f'{c * 1e3:.0f}' for c in qp_cycles)}, {qp_cycle / cycle:.1f} x ramp's")
    cold_cycle = statistics.median(unmirrored)
    print(f"  the same cycle without the mirror starts (every swing from the lab's guess), "
          f"run alternately: median {cold_cycle * 1e3:.0f} ms of "
          f"{', '.join(f'{c * 1e3:.0f}' for c in unmirrored)}: the mirror starts "
          f"{cold_cycle / cycle:.2f} x")
    print(f"crawl cycle on the rough asteroid ({rough.source}): median "
          f"{rough_cycle * 1e3:.0f} ms of {', '.join(f'{c * 1e3:.0f}' for c in rough_cycles)}"
          f", {rough_cycle / cycle:.2f} x the flat one; verdict {pr.diagnostics.verdict}")
    return {"lrst_speedup_vs_bobyqa": bob.seconds / t_sqp,
            "lrst_cost_ratio_vs_bobyqa": sqp.cost / bob_cost,
            "lrst_ipopt_speedup_vs_bobyqa": ipopt_speedup, "lrst_speedup_bound_ipopt": bound,
            "lrst_sqp_converged": sqp_converged,
            "lrst_warm_speedup_vs_bobyqa": warm.all_swings,
            "lrst_warm_speedup_vs_bobyqa_in_planner": warm.in_planner,
            "lrst_warm_speedup_vs_bobyqa_cycle2": warm_first.all_swings,
            "lrst_warm_speedup_vs_bobyqa_lh": warm.lh,
            "lrst_solve_ms_median": statistics.median(solves) * 1e3, "md_tick_us": tick,
            "plan_cycle_ms": cycle * 1e3, "plan_cycle_ms_rough": rough_cycle * 1e3,
            "plan_cycle_ms_no_mirror": cold_cycle * 1e3,
            "plan_cycle_ms_ramp_qp": qp_cycle * 1e3,
            "plan_cycle_mirror_speedup": cold_cycle / cycle,
            "plan_cycle_ms_warm": warm_cycle * 1e3, "plan_cycle_ms_warm_rough": warm_rough * 1e3}


def rough_terrain():
    """The rough asteroid of the HubRobo scenarios (hubrobo_pmd's terrain)."""
    from ramp_planner.terrain import load_terrain

    from ..scenarios import load_scenario
    return load_terrain(load_scenario("hubrobo_pmd").terrain or None)
