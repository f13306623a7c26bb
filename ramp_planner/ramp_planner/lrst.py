"""Low-Reaction Swing Trajectory (LRST), the paper's Eq. (2)-(4), solved by lrst_sqp's SQP,
with CasADi + IPOPT as its fallback and verification path.

The swing is the 7th-order Bezier of Eq. (2) with a0 = a1 = a2 = start and a5 = a6 = a7 = goal;
a3 and a4 are free. At samples t_k = k dt (k = 0..N, dt = T / N, N = round(T / 0.01)) the cost
of Eq. (3)-(4), with the lab's split of k1 into linear and angular weights, is

    J = w_lin max_k |dL_lin/dt| + w_ang max_k |dL_ang/dt| + w_hmax |h - max_k z_k|
        + w_hmean |h - mean_k z_k|,

L the swing limb's centroidal momentum with the base held still (symbolic.py) and z the
gripper height along the surface normal above the start point; the joints stay inside their
limits at every sample and the gripper never below the lower of its start and goal heights.
For the planar limb, a3 and a4 keep the mean gripper angle of the ends, so only their x, y
are free. dL/dt is exact: joint velocities and accelerations follow the IK by forward-mode AD
along the Bezier's velocity and acceleration. The max and abs terms become a
smooth epigraph: s_lin^2 >= |dL_lin/dt_k|^2 and s_ang^2 >= |dL_ang/dt_k|^2 at every sample,
e >= +-(h - z) for the abs terms, and max_k z_k as the curve's height z(s*) at a free
parameter s* with z(s*) >= z_k for all k (so z(s*) lies between the sampled and the true
maximum of the polynomial, which the sampling keeps close).

Two IPOPT problems are built per (robot, limb, N, reference branch) and cached; a solve only
changes their parameters (start, goal, height, period, base pose, weights). The relaxed one
leaves out the joint-limit, reach and floor rows; they are checked at every sample after
its solve, with the full problem's bounds, and the full problem is solved only if one breaks
(LrstProblem). The per-sample function and its Jacobian run as compiled C (compiled.py) when
a C compiler is available. ``solver=LrstSolver.SQP`` (the default) tries lrst_sqp's SQP
first, IPOPT only where it fails; ``LrstSolver.IPOPT`` solves by IPOPT alone, from the lab's
guess. On the SQP path a warm start (LrstWarmStart: the limb's last optimum, re-expressed
for the new swing's ends) is solved first, with the cold path behind it.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace
from enum import Enum
from math import comb

import casadi as ca
import numpy as np

from . import bezier
from . import kinematics
from .cache import per_robot
from .clearance import clear_baseline, clearances, floor_rows
from .robots import Robot
from .swing import BezierSwing, ViaPointSwing, baseline_swing, check_swing_inputs
from .compiled import Buffered, compile_function
from .choices import check_choice
from .lrst_sqp import Multipliers, SqpProblem
from .momentum import row_groups
from .symbolic import SymbolicLimb, base_pose, rest_mass_moment

SAMPLE_DT = 0.01  # s, the lab's cost sampling
_LIMIT_MARGIN = 1e-6  # rad kept inside the joint limits, so IPOPT's tolerance never crosses them
_REACH_MARGIN = 1e-4  # the elbow cosine stays inside [-1, 1] by this: no stretched singularity
CLEARANCE_TOLERANCE = 1e-4  # m: a sampled path may graze its floor by IPOPT's tolerance

# IPOPT's options for LRST (the bench solves its floor problem with them too).
IPOPT_OPTIONS = {
    "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "error_on_fail": False,
    # tol 1e-6 (IPOPT's default is 1e-8): on the gait's swings the optimal cost is that of
    # tol 1e-8, in fewer iterations.
    "ipopt.max_iter": 300, "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-4,
    "ipopt.acceptable_iter": 2,
    # L-BFGS: the exact Hessian of 2 x (N+1) epigraph rows costs more than the iterations it
    # saves; the gradients and Jacobians stay exact.
    "ipopt.hessian_approximation": "limited-memory",
    # The low-rank update inside one extended KKT system, factorised once per iteration,
    # not Sherman-Morrison's 2 x history extra back-solves with MUMPS: the same iterates,
    # less time per solve (the bench's lrst_solve_ms).
    "ipopt.limited_memory_aug_solver": "extended",
    # A trial point that leaves the limb's reach is NaN: IPOPT cuts its step back, and a start
    # outside the reach ends the solve (Invalid_Number_Detected, which lrst_swing's fallback
    # warning names). CasADi's line per NaN evaluation on stderr says nothing more; nor does
    # "Failed to calculate multipliers" of the parameters' multipliers, which nothing reads.
    "show_eval_warnings": False, "calc_lam_p": False,
}


class LrstSolver(str, Enum):
    """Who solves LRST: the SQP over the near-active samples (lrst_sqp.py, the default), IPOPT
    where it fails; or IPOPT alone (the verification path)."""

    SQP = "sqp"
    IPOPT = "ipopt"


def check_lrst_solver(value) -> LrstSolver:
    """``value`` as an LrstSolver, else a ValueError naming the choices."""
    return check_choice(LrstSolver, "lrst_solver", value)


@dataclass(frozen=True)
class LrstWeights:
    """Weights of Eq. (3)-(4); the lab's stack uses 1, 1, 15, 15."""

    lin: float = 1.0
    ang: float = 1.0
    h_max: float = 15.0
    h_mean: float = 15.0

    def vector(self) -> np.ndarray:
        w = np.array([self.lin, self.ang, self.h_max, self.h_mean], dtype=float)
        if np.any(~np.isfinite(w)) or np.any(w < 0):
            raise ValueError(f"LRST weights must be finite and >= 0, got {w.tolist()}")
        return w


def _swing_frame(start, goal, normal) -> np.ndarray:
    """Rows: the stride's direction in the surface, the surface's side direction, the
    normal: the frame a swing's control points keep from one gait cycle to the next."""
    normal = np.asarray(normal, dtype=float)
    d = np.asarray(goal, dtype=float) - np.asarray(start, dtype=float)
    d = d - (d @ normal) * normal
    if np.linalg.norm(d) < 1e-9:  # a swing straight along the normal: any direction
        d = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    d = d / np.linalg.norm(d)
    side = (normal[1] * d[2] - normal[2] * d[1], normal[2] * d[0] - normal[0] * d[2],
            normal[0] * d[1] - normal[1] * d[0])  # normal x d (np.cross: 10 us a call)
    return np.array([d, side, normal])


@dataclass(frozen=True)
class LrstWarmStart:
    """A solved swing, re-expressible for another start and goal: a3 relative to the start
    and a4 relative to the goal in the swing's frame (_swing_frame), s* and the epigraph
    variables. A periodic gait repeats each limb's swing relative to the base, so the limb's
    last optimum is where its next solve starts (the SQP's warm start), with the SQP's
    multipliers where the SQP found it (IPOPT's, in the SQP's model, started a rough swing on
    which the SQP then stalled)."""

    a3: tuple[float, float, float]
    a4: tuple[float, float, float]
    s_star: float
    epigraph: tuple[float, float, float, float]
    # the SQP's, per sample (its N); not part of the start's identity (arrays)
    multipliers: Multipliers | None = field(default=None, compare=False)
    # the stride it was solved for (goal - start, world): a mirror limb's check
    stride: tuple[float, float, float] = field(default=(1.0, 0.0, 0.0), compare=False)

    @classmethod
    def of(cls, x: np.ndarray, start, goal, normal,
           multipliers: Multipliers | None = None) -> "LrstWarmStart":
        frame = _swing_frame(start, goal, normal)
        return cls(tuple(frame @ (x[:3] - start)), tuple(frame @ (x[3:6] - goal)),
                   float(x[6]), tuple(float(v) for v in x[7:11]), multipliers,
                   tuple(float(v) for v in np.subtract(goal, start)))

    def mirrored(self) -> "LrstWarmStart":
        """The swing reflected through the plane of its stride and the normal (its frame's
        side component negated), to be re-expressed for another swing as any warm start
        (x0): the mirror limb's (Robot.mirror_partners) where the strides mirror each
        other through the base's sagittal plane. The momentum rows are norms, which a
        reflection keeps, so the multipliers carry over; their Hessian (in a3, a4's world
        axes) does not: the first QP builds its own."""
        multipliers = self.multipliers
        if multipliers is not None:
            multipliers = multipliers._replace(hessian=None)
        return replace(self, a3=(self.a3[0], -self.a3[1], self.a3[2]),
                       a4=(self.a4[0], -self.a4[1], self.a4[2]), multipliers=multipliers)

    def x0(self, start, goal, normal) -> np.ndarray:
        frame = _swing_frame(start, goal, normal)
        return np.concatenate([start + frame.T @ np.array(self.a3),
                               goal + frame.T @ np.array(self.a4), [self.s_star],
                               self.epigraph])


@dataclass
class LrstResult:
    """An LRST solve: the swing (the baseline on failure), the solver's status and the
    timing."""

    swing: BezierSwing | ViaPointSwing
    success: bool
    status: str
    solve_time_s: float
    iterations: int
    cost: float  # score_swing's total of the returned swing
    solver: str = "baseline"  # "sqp", "ipopt", or "baseline" (the fallback swing)
    warm: LrstWarmStart | None = None  # the optimum, for this limb's next solve


def n_samples(period: float, dt: float = SAMPLE_DT) -> int:
    """Number of sampling intervals N of a swing: period / dt, at least 4."""
    return max(4, int(round(bezier.check_period(period) / dt)))


def sample_function(sym: SymbolicLimb) -> ca.Function:
    """f(x, xd, xdd, R_b, p_b, rest) -> (dL/dt, phi, c) at one sample: the gripper's world
    task position, velocity and acceleration in; the exact swing momentum rate, the joint
    angles and the elbow cosine out."""
    x, xd, xdd = ca.SX.sym("x", 3), ca.SX.sym("xd", 3), ca.SX.sym("xdd", 3)
    rot, pos, rest = ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3), ca.SX.sym("rest", 3)
    phi, c = sym.ik(rot, pos, x)
    phid = ca.jtimes(phi, x, xd)
    phidd = ca.jtimes(phid, x, xd) + ca.jtimes(phi, x, xdd)
    # L depends on (phi, phid); its time derivative along (phid, phidd).
    ph, phd = ca.SX.sym("ph", 3), ca.SX.sym("phd", 3)
    mom = sym.momentum(rot, pos, rest, ph, phd)
    ldot = ca.jtimes(mom, ca.vertcat(ph, phd), ca.vertcat(phid, phidd))
    ldot = ca.substitute(ldot, ca.vertcat(ph, phd), ca.vertcat(phi, phid))
    return ca.Function("lrst_sample", [x, xd, xdd, rot, pos, rest], [ldot, phi, c],
                       ["x", "xd", "xdd", "R", "p", "rest"], ["ldot", "phi", "c"])


class LrstProblem:
    """The cached IPOPT problems of one (robot, limb, N): the full one, and a relaxed one
    without the joint-limit, reach and floor rows (5 (N+1) of its 8 (N+1) + 4 rows).

    solve() runs the relaxed problem first and checks the omitted rows at every sample with
    the full problem's own bounds: a local optimum of the relaxation that satisfies them is
    feasible for the full problem, hence a local optimum of it too (the omitted rows are
    inactive, their multipliers zero). Only if a sample violates them is the full problem
    solved. IPOPT's work per iteration grows with the rows, and the limits are inactive on
    most swings (the gait's first swing keeps 17 degrees of margin)."""

    def __init__(self, robot: Robot, limb: str, n: int, q_ref: np.ndarray | None = None):
        self.robot, self.limb, self.n = robot, limb, n
        self.sym = SymbolicLimb(robot, limb, q_ref)
        self.sample = sample_function(self.sym)
        fast = compile_function(self.sample)
        self.compiled = fast is not self.sample
        sx = ca.MX if self.compiled else ca.SX  # an external function needs an MX graph
        chain = robot.limbs[limb]
        s = np.arange(n + 1) / n
        b0, b1, b2 = (bezier.bernstein(bezier.LRST_DEGREE, s, k) for k in (0, 1, 2))
        self.normal = robot.surface_normal
        lin, ang = row_groups(robot)

        a3, a4, s_star = sx.sym("a3", 3), sx.sym("a4", 3), sx.sym("s_star")
        eps = sx.sym("eps", 4)  # s_lin, s_ang, e_max, e_mean
        start, goal = sx.sym("start", 3), sx.sym("goal", 3)
        h, period = sx.sym("h"), sx.sym("T")
        rot, pos, rest = sx.sym("R", 3, 3), sx.sym("p", 3), sx.sym("rest", 3)
        w = sx.sym("w", 4)
        floor = sx.sym("floor", n + 1)  # per sample: the lowest z (params(); clearance.py)
        ctrl = bezier.lrst_control_points(start.T, goal.T, a3.T, a4.T)  # 8 x 3
        xs = (ca.DM(b0) @ ctrl).T
        xds = (ca.DM(b1) @ ctrl).T / period
        xdds = (ca.DM(b2) @ ctrl).T / period ** 2
        fmap = fast.map(n + 1)
        ldot, phi, c = fmap(xs, xds, xdds, ca.repmat(rot, 1, n + 1), ca.repmat(pos, 1, n + 1),
                            ca.repmat(rest, 1, n + 1))
        normal = ca.DM(self.normal)
        z = ((xs - ca.repmat(start, 1, n + 1)).T @ normal).T  # 1 x (N+1), linear in a3, a4
        deg = bezier.LRST_DEGREE
        basis_star = ca.vertcat(*[float(comb(deg, i)) * s_star ** i * (1 - s_star) ** (deg - i)
                                  for i in range(deg + 1)]).T
        z_star = ((basis_star @ ctrl).T - start).T @ normal
        z_mean = ca.sum2(z) / (n + 1)
        g_lin = ca.sum1(ldot[lin, :] ** 2) - eps[0] ** 2
        g_ang = ca.sum1(ldot[ang, :] ** 2) - eps[1] ** 2
        g_cost = ca.vertcat(g_lin.T, g_ang.T, (z - z_star).T,
                            ca.vertcat(h - z_star - eps[2], z_star - h - eps[2],
                                       h - z_mean - eps[3], z_mean - h - eps[3]))
        # Last block: z_k >= floor_k. On the plane floor_k = min(0, z_goal), the gripper never
        # dips below its lifted start or its goal, towards the surface: without it a swing
        # may trade the height terms for a lower reaction. On a terrain, also a clearance
        # above the ground under each sample (clearance.py). (Per sample: IPOPT converges in
        # fewer iterations than with the convex-hull bound on a3, a4 alone.)
        g_limits = ca.vertcat(ca.reshape(phi, -1, 1), c.T, z.T - floor)
        inf = np.inf
        lo_cost = np.full(3 * (n + 1) + 4, -inf)
        hi_cost = np.zeros(3 * (n + 1) + 4)
        self.lo_limits = np.concatenate([np.tile(chain.lower + _LIMIT_MARGIN, n + 1),
                                         np.full(n + 1, -1 + _REACH_MARGIN), np.zeros(n + 1)])
        self.hi_limits = np.concatenate([np.tile(chain.upper - _LIMIT_MARGIN, n + 1),
                                         np.full(n + 1, 1 - _REACH_MARGIN), np.full(n + 1, inf)])
        self.lbg = np.concatenate([lo_cost, self.lo_limits])
        self.ubg = np.concatenate([hi_cost, self.hi_limits])
        self.lbg_relaxed, self.ubg_relaxed = lo_cost, hi_cost
        x = ca.vertcat(a3, a4, s_star, eps)
        p = ca.vertcat(start, goal, h, period, ca.reshape(rot, -1, 1), pos, rest, w, floor)
        f = ca.dot(w, eps)
        self.lbx = np.concatenate([np.full(6, -inf), [0.0], np.zeros(4)])
        self.ubx = np.concatenate([np.full(6, inf), [1.0], np.full(4, inf)])
        opts = {**IPOPT_OPTIONS, "expand": not self.compiled}
        self.solver = ca.nlpsol("lrst", "ipopt",
                                {"x": x, "p": p, "f": f, "g": ca.vertcat(g_cost, g_limits)},
                                opts)
        self.relaxed = ca.nlpsol("lrst_relaxed", "ipopt",
                                 {"x": x, "p": p, "f": f, "g": g_cost}, opts)
        self.limits = ca.Function("limits", [x, p], [g_limits])
        self.profile = ca.Function("profile", [x, p], [ldot, phi, c, z])
        self.last_stats: list[dict] = []  # IPOPT's stats of each solve of the last call
        self._sqp = None  # lrst_sqp.SqpProblem, built on its first use
        # every sample at once, in place (score_swing): the base pose and the rest shared
        self.samples = Buffered(fast.map("lrst_samples", "serial", n + 1, [3, 4, 5], []))

    def sqp(self):
        """The SQP of the same problem (lrst_sqp.SqpProblem, on the same IK branch)."""
        if self._sqp is None:
            self._sqp = SqpProblem(self.robot, self.limb, self.n, self.sym)
        return self._sqp

    def params(self, start, goal, height, period, q, weights: LrstWeights,
               floor: np.ndarray | None = None) -> np.ndarray:
        """The problem's parameters; ``floor`` (N+1 heights above the start along the
        normal) defaults to the plane's: the lower of the start and the goal."""
        rot, pos = base_pose(self.robot, q)
        if floor is None:
            drop = float(np.dot(np.asarray(goal) - np.asarray(start), self.normal))
            floor = np.full(self.n + 1, min(0.0, drop))
        return np.concatenate([start, goal, [height, period], rot.reshape(-1, order="F"), pos,
                               rest_mass_moment(self.robot, q, self.limb), weights.vector(),
                               floor])

    def limits_hold(self, x: np.ndarray, p: np.ndarray) -> bool:
        """Every omitted row (joint limits, reach, floor) inside the full problem's bounds."""
        g = np.array(self.limits(x, p)).reshape(-1)
        return bool(np.all(np.isfinite(g)) and np.all(g >= self.lo_limits)
                    and np.all(g <= self.hi_limits))

    def solve(self, start, goal, height, period, q, weights: LrstWeights,
              floor: np.ndarray | None = None, solver: LrstSolver = LrstSolver.SQP,
              warm: LrstWarmStart | None = None):
        """(a3, a4, stats, wall time) from the lab's initial guess. ``solver`` SQP: the SQP
        (stats: {"success", "return_status", "iter_count", "solver": "sqp"}), and IPOPT
        only where it fails; IPOPT: the relaxed problem, and the full one only if the relaxed
        optimum breaks an omitted row (stats: IPOPT's, with "solver": "ipopt"). ``warm``
        (the SQP path's alone; IPOPT starts from the lab's guess): first the SQP from it,
        then the cold path if the SQP fails.
        stats["x"] is the whole solution (LrstWarmStart.of)."""
        p = self.params(start, goal, height, period, q, weights, floor)
        a3, a4 = bezier.lrst_initial_guess(start, goal, height, self.normal)
        x0 = np.concatenate([a3, a4, [0.5], np.zeros(4)])
        cold_ready = False

        def cold_start() -> np.ndarray:
            """x0 with s* and the epigraph variables at the guess's profile (one evaluation
            over every sample: only when a cold solve needs it)."""
            nonlocal cold_ready
            if not cold_ready:
                ldot, _, _, z = (np.array(v) for v in self.profile(x0, p))
                lin, ang = row_groups(self.robot)
                x0[7:] = [np.sqrt((ldot[lin] ** 2).sum(0).max()) * 1.01 + 1e-9,
                          np.sqrt((ldot[ang] ** 2).sum(0).max()) * 1.01 + 1e-9,
                          abs(height - z.max()) + 1e-9, abs(height - z.mean()) + 1e-9]
                x0[6] = float(np.argmax(z)) / self.n
                cold_ready = True
            return x0

        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        if self.robot.root != "free_flyer":
            # The planar gripper keeps the angle of its ends (pointing at the wall): an angle
            # free in a3, a4 only adds a badly scaled valley (radians vs metres).
            lbx[[2, 5]] = ubx[[2, 5]] = x0[[2, 5]]
        # The starts are set up before the clock starts, as the parameters are (the bench
        # times BOBYQA from the same points): a cold solve's for certain, a warm one's
        # re-expressed for this start and goal.
        by_sqp = LrstSolver(solver) is LrstSolver.SQP
        if not by_sqp:
            warm = None  # IPOPT alone: the verification path
        if warm is None:
            cold_start()
        planar = self.robot.root != "free_flyer"
        starts = []
        if warm is not None:
            x_warm = warm.x0(start, goal, self.normal)
            if planar:  # the ends' angle, fixed (as the cold start has it)
                x_warm[[2, 5]] = x0[[2, 5]]
            starts.append(("warm", x_warm))
        if by_sqp:
            starts.append(("cold", None))
        # the SQP's parameters from this problem's (params' layout): start, goal, T, R_b,
        # p_b, rest, without recomputing the base pose and the rest's mass moment
        sqp_par, w = np.concatenate([p[0:6], p[7:23]]), weights.vector()
        tic = time.perf_counter()
        fast_status = None
        for kind, x_start in starts:
            fast = self.sqp().solve(cold_start() if x_start is None else x_start, start,
                                    goal, height, sqp_par, w, p[-(self.n + 1):], planar,
                                    multipliers=warm.multipliers if kind == "warm" else None)
            if fast.success:
                self.last_stats = []
                stats = {"success": True, "iter_count": fast.iterations, "solver": "sqp",
                         "return_status": f"SQP {fast.status}"
                                          + (" from the warm start" if kind == "warm" else ""),
                         "x": fast.x, "multipliers": fast.multipliers}
                return fast.x[:3], fast.x[3:6], stats, time.perf_counter() - tic
            fast_status = f"{kind}: {fast.status}" if warm is not None else fast.status
        sol = self.relaxed(x0=cold_start(), p=p, lbx=lbx, ubx=ubx, lbg=self.lbg_relaxed,
                           ubg=self.ubg_relaxed)
        stats = self.relaxed.stats()
        self.last_stats = [stats]
        x = np.array(sol["x"]).reshape(-1)
        if not (stats.get("success", False) and self.limits_hold(x, p)):
            sol = self.solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg)
            stats = self.solver.stats()
            self.last_stats.append(stats)
            x = np.array(sol["x"]).reshape(-1)
        elapsed = time.perf_counter() - tic
        stats = {**stats, "iter_count": sum(int(st.get("iter_count", 0)) for st in self.last_stats),
                 "relaxed_only": len(self.last_stats) == 1, "solver": "ipopt", "x": x}
        if fast_status is not None:
            stats["return_status"] = f"{stats.get('return_status')} (SQP: {fast_status})"
        return x[:3], x[3:6], stats, elapsed


@per_robot
def lrst_problem(robot: Robot, limb: str, n: int) -> LrstProblem:
    """The cached LRST problem of (robot, limb, N) on the stance's IK branch."""
    return LrstProblem(robot, limb, n)


def check_footholds(robot: Robot, q: np.ndarray, limb: str, start, goal) -> None:
    """Raise kinematics.IKError (a ValueError) naming the point if start or goal is out of
    the limb's reach or joint limits with the base where q has it."""
    for name, point in (("start", start), ("goal", goal)):
        try:
            kinematics.limb_ik_world(robot, q, limb, point)
        except kinematics.IKError as exc:
            raise type(exc)(f"swing {name} of limb {limb!r}: {exc}", limb, point) from None


def score_swing(robot: Robot, q: np.ndarray, limb: str, swing, height: float,
                weights: LrstWeights = LrstWeights(), dt: float = SAMPLE_DT) -> dict:
    """The LRST cost of ANY swing (BezierSwing or ViaPointSwing), on the same samples and
    with the same exact dL/dt: its terms, total, joint angles and limit margin."""
    robot.limb(limb)
    q = robot.check_configuration(q)
    n = n_samples(swing.period, dt)
    t = np.arange(n + 1) * swing.period / n
    x, xd, xdd = (swing.sample(t, k) for k in (0, 1, 2))
    problem = lrst_problem(robot, limb, n)
    rot, pos = base_pose(robot, q)
    f = problem.samples
    for arg, value in zip(f.args, (x, xd, xdd, rot.T, pos, rest_mass_moment(robot, q, limb))):
        arg[:] = value.reshape(-1)  # (row-major samples x 3 is column-major 3 x samples)
    ldot, phi, c = (r.reshape(n + 1, -1).T.copy() for r in f())
    lin, ang = row_groups(robot)
    z = (x - x[0]) @ robot.surface_normal
    terms = {"max_dl_lin": float(np.sqrt((ldot[lin] ** 2).sum(0)).max()),
             "max_dl_ang": float(np.sqrt((ldot[ang] ** 2).sum(0)).max()),
             "h_max_err": float(abs(height - z.max())),
             "h_mean_err": float(abs(height - z.mean()))}
    w = weights.vector()
    chain = robot.limbs[limb]
    finite = bool(np.all(np.isfinite(ldot)) and np.all(np.isfinite(phi)))
    margin = (float(np.min(np.minimum(phi.T - chain.lower, chain.upper - phi.T))) if finite
              else -np.inf)
    total = float(w @ np.array(list(terms.values())))
    return {**terms, "cost": total if finite else np.inf, "ldot": ldot.T, "phi": phi.T,
            "z": z, "t": t, "limit_margin": margin, "reachable": bool(np.all(np.abs(c) <= 1))}


def lrst_swing(robot: Robot, q: np.ndarray, limb: str, goal, height: float, period: float,
               weights: LrstWeights = LrstWeights(), start=None, dt: float = SAMPLE_DT,
               terrain=None, clearance: float = 0.0,
               solver: LrstSolver = LrstSolver.SQP,
               warm: LrstWarmStart | None = None) -> LrstResult:
    """LRST of ``limb`` from its gripper in configuration q (or ``start``) to ``goal`` (world
    task coordinates), ``height`` above the start along the surface normal, over ``period``
    seconds, the rest of the robot held at q. On an IPOPT failure, a NaN or a joint-limit
    violation it falls back to the baseline swing with a warning; if the baseline is not
    admissible either, it raises kinematics.JointLimitError (kinematics.UnreachableError if
    the baseline leaves the limb's reach), as for a foothold out of the limits (reach).

    On a ``terrain`` (a legged robot's) every sample keeps ``clearance`` above the ground
    under it (clearance.py): floors from the initial guess's path, checked on the solved
    path and solved once more from its floors if it grazes the ground; the baseline
    fallback is raised until it clears.

    ``solver`` solves from the lab's initial guess (LrstProblem.solve); ``warm`` (this limb's
    last LrstResult.warm) is tried first on the SQP path, by the SQP."""
    robot.limb(limb)
    q = robot.check_configuration(q)
    if start is None:
        start = kinematics.gripper_tasks(robot, q)[limb]
    start, goal, height, period, normal = check_swing_inputs(start, goal, height, period,
                                                             robot.surface_normal)
    check_footholds(robot, q, limb, start, goal)
    n = n_samples(period, dt)
    problem = lrst_problem(robot, limb, n)
    times = np.arange(n + 1) * period / n
    floor = None
    if terrain is not None:
        guess = bezier.lrst_control_points(start, goal, *bezier.lrst_initial_guess(
            start, goal, height, normal))
        floor = floor_rows(terrain, bezier.evaluate(guess, times / period), start, goal,
                           clearance)
    elapsed, iters = 0.0, 0
    for attempt in range(2 if terrain is not None else 1):
        a3, a4, stats, seconds = problem.solve(start, goal, height, period, q, weights, floor,
                                               solver, warm)
        elapsed, iters = elapsed + seconds, iters + int(stats.get("iter_count", -1))
        status = str(stats.get("return_status", "unknown"))
        ok = bool(stats.get("success", False)) and np.all(np.isfinite(np.r_[a3, a4]))
        if not ok:
            break
        curve = BezierSwing(bezier.lrst_control_points(start, goal, a3, a4), period)
        score = score_swing(robot, q, limb, curve, height, weights, dt)
        if not (np.isfinite(score["cost"]) and score["limit_margin"] >= 0
                and score["reachable"]):
            status += " (rejected: NaN or joint limit)"
            break
        done = LrstResult(curve, True, status, elapsed, iters, score["cost"], stats["solver"],
                          LrstWarmStart.of(stats["x"], start, goal, normal,
                                           stats.get("multipliers")))
        if terrain is None:
            return done
        path = curve.sample(times)
        if np.min(clearances(terrain, path)[1:-1]) >= clearance - CLEARANCE_TOLERANCE:
            return done
        # the solved path left the guess's (x, y): its own ground, then solve again
        floor = np.maximum(floor, floor_rows(terrain, path, start, goal, clearance))
        status += " (rejected: it grazes the terrain)"
    warnings.warn(f"LRST of {robot.name} limb {limb!r} failed ({status}); "
                  "falling back to the baseline swing", RuntimeWarning, stacklevel=2)
    fallback = (baseline_swing(start, goal, height, period, normal) if terrain is None else
                clear_baseline(terrain, start, goal, height, period, normal, clearance, times))
    score = score_swing(robot, q, limb, fallback, height, weights, dt)
    reachable = bool(np.isfinite(score["cost"]) and score["reachable"])
    if not (reachable and score["limit_margin"] >= 0):
        error = kinematics.JointLimitError if reachable else kinematics.UnreachableError
        raise error(f"{robot.name} limb {limb!r}: neither LRST nor the baseline swing "
                    f"from {np.round(start, 4).tolist()} to {np.round(goal, 4).tolist()} "
                    f"at height {height} stays inside the "
                    + ("joint limits" if reachable else "limb's reach"), limb, goal)
    return LrstResult(fallback, False, status, elapsed, iters, score["cost"])
