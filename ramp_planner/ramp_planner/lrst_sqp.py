"""LRST's SQP solver (lrst.LrstSolver.SQP, the planner's): SQP over the near-active samples
of LRST's problem (lrst.py), with IPOPT (lrst.LrstProblem) as the verification path and the
fallback where it does not converge within MAX_ITER. make bench prints both, swing by swing,
cold and warm.

The problem is LrstProblem's full one, row for row (the epigraph of the paper's Eq. (3)-(4):
s_lin^2 >= |dL_lin/dt_k|^2, s_ang^2 >= |dL_ang/dt_k|^2, z(s*) >= z_k, e >= +-(h - z(s*)),
e >= +-(h - mean z), and the joint limits, the reach and the floor at every sample), over
x = (a3, a4, s*, s_lin, s_ang, e_max, e_mean). Its parts:

- an iteration's work on the samples is compiled C, run on numpy memory in place
  (casadi.Function.buffer: a call's argument conversions cost several times the compiled
  work of all 101 samples), in four kinds of function (SqpProblem; the slots at two
  sizes):
  - ``evaluate``: every sample's 12 rows (Kind), the height rows and their gradients, the
    l1 violation, the worst row: at each point the line search tries;
  - ``working_set``: each row group's local maxima near its bound and NEIGHBOURS samples
    either side (a minimax is decided by its peaks), once an iteration;
  - ``slots``: the working samples' row gradients, in the fewest fixed slots that hold
    them, with the Bezier basis folded in, so the Jacobian is in (a3, a4) alone (6 columns,
    not the 27 of the task-space inputs; reverse mode, one sweep per row group);
  - ``hessian_fd``: the multiplier-weighted gradient of the momentum rows at x and at x
    moved along each of a3, a4's six axes, only at the samples whose multiplier is not zero
    (a handful: the rows that pin the optimum), one reverse sweep each;
  the merit and the final check are over every sample, so no row is ever left unchecked;
- the Hessian of the Lagrangian: the momentum rows' by forward differences of those
  gradients (Gauss-Newton's 2 J^T J misses their curvature, which the peaks' large
  residuals weigh fully: it crept along valleys on the flat swings), z(s*)'s exact, made
  positive definite; damped (Levenberg-Marquardt) on a3, a4 where the line search cuts
  steps short;
- one small dense QP per iteration (qpOASES through CasADi's conic interface, hot-started
  from the previous QP, built anew where that fails; a solve's first QP starts cold unless
  the solve continues the problem's last one, so that a plan does not depend on what the
  process solved before: SqpProblem.solve; a warm start's certificate by DAQP, which keeps
  no state), and a nonmonotone l1-merit line
  search with a second-order correction of a refused full step, so that the Maratos effect
  does not stall the tail; its penalty follows the multipliers down as well as up (Powell's)
  and ignores a row whose gradient vanished (z(s*) >= z_k with s* on sample k at the peak,
  where LICQ fails and the multiplier grows without bound: it had frozen the line search);
- a warm start (lrst.LrstWarmStart) carries the multipliers and the last Hessian of the SQP
  solve it came from: a repeated swing is certified in one small QP over its active rows
  alone, with that Hessian; else the first working-set Hessian is built from those
  multipliers at the new point;
- converged: the certificate's step is below STEP_TOL; or the working-set QP's step from a
  point inside every row is, undamped (x is a KKT point; the step is not taken); or the
  line search's is, at such a point.

A solve that does not converge, or ends with a row violated at any sample, says so (its
``status``): lrst.LrstProblem.solve then solves with IPOPT.
"""
from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import dataclass
from enum import IntEnum
from math import comb
from typing import NamedTuple

import casadi as ca
import numpy as np

from . import bezier
from .compiled import Buffered, compile_function
from .momentum import row_groups
from .quiet import stdout_silenced
from .robots import Robot

SLOT_SIZES = (16, 48)  # samples linearised per iteration (the smallest that holds the set):
# a warm start's active rows, and a working set; each is compiled, a second or two of a
# first build per limb
HESSIAN_SLOTS = 8  # samples per call of the momentum rows' Hessian: those with a non-zero
# multiplier (at most 7 in the gait's traces; more take several calls)
# The Hessian's forward-difference step (a3, a4 in m, about 0.1): its truncation error
# (1e-7 relative) and rounding (1e-9) only slow the tail; convergence is the QP's zero step
FD_STEP = 1e-7
QP_SIZES = (32, 64, 128)  # rows of the QP, padded with free rows
MAX_ITER = 40
# qpOASES: its default budget of working-set changes (nWSR) can run out on a cold start
# with a hundred rows; a QP that runs out is a failure (the SQP hands over to IPOPT)
QP_OPTIONS = {"printLevel": "none", "nWSR": 2000, "error_on_fail": False}
# The certificate's QP: DAQP (dual active set), which keeps no state from one call to the
# next, so that a certificate is its inputs' alone and needs no memory built for it; on a
# working set's QPs its dual is too ill-conditioned (the Hessian's 1e8, violations of 1e-4),
# at a certificate's KKT point it is qpOASES' step to 1e-8 and its multipliers to 1e-8
CERTIFICATE_QP_OPTIONS = {"error_on_fail": False}
# ... with the Hessian's eigenvalues raised to this fraction of its largest (at a KKT point
# the step is 0 for any positive definite one): the epigraph variables' curvature is the
# floor of _hessian, 1e-8 of it, where DAQP's multipliers to 1e-13 made steps of 5e-7
CERTIFICATE_FLOOR = 1e-4
DEGENERATE = 1e-3  # a QP row whose gradient is this fraction of the rows' median (LICQ fails)
STEP_TOL = 1e-7  # m (and s* units): a step this small has converged (0.1 um)
FEAS_TOL = 1e-9  # a row this far beyond its bound is violated (the rows' own units)
# A row's local maximum joins the working set within this band of its bound: the momentum
# rows' as a fraction of s^2 (1: every local maximum; 0.5, those above 0.7 s, lost peaks
# that a step raised), the others in their units.
PEAK_BAND = 1.0
NEIGHBOURS = 2  # samples either side of a peak (peaks move as a3, a4 do)
LIMIT_BAND = 0.1  # rad
REACH_BAND = 0.02  # elbow cosine
FLOOR_BAND = 0.005  # m
# Levenberg-Marquardt damping of (a3, a4)'s Hessian, as a fraction of the largest
# eigenvalue of (a3, a4, s*)'s block (at least 1): raised (to DAMPING_MIN, then DAMPING_GROW
# times, at most DAMPING_MAX) after a line search that cut the step below SHORT_STEP,
# lowered as much after a full step (0 below DAMPING_MIN). Where full steps are refused the
# quadratic model is wrong over the step; undamped, the Gauss-Newton SQP crept there, or
# converged to another local optimum (ramp_planner's README, "Bench"). A damped step's
# smallness proves nothing: only an undamped one converges.
DAMPING_MIN, DAMPING_GROW, DAMPING_MAX, SHORT_STEP = 1e-3, 10.0, 1e2, 0.25
LIMIT_MARGIN = 1e-6  # rad, LrstProblem's: the same bounds
REACH_MARGIN = 1e-4
# A warm start's active rows: those this close to their bound (the momentum rows relative to
# s^2; the others in their units). At an SQP optimum they are within 1e-14, the next ones
# 1e-6 below (the gait's swings); a row left out only makes the certificate fail.
ACTIVE_TOL = 1e-9
_ACTIVE_TOL_ROWS = np.full(12, -ACTIVE_TOL)  # by Kind (_active_rows scales the momentum rows)


# the bounds of x = (a3, a4, s*, s_lin, s_ang, e_max, e_mean)
_LBX = np.concatenate((np.full(6, -np.inf), [0.0], np.zeros(4)))
_UBX = np.concatenate((np.full(6, np.inf), [1.0], np.full(4, np.inf)))


class Kind(IntEnum):
    """The per-sample rows, each of the form g <= 0 (SqpProblem.rows)."""

    LIN = 0
    ANG = 1
    ZMAX = 2
    PHI_LO0, PHI_LO1, PHI_LO2, PHI_HI0, PHI_HI1, PHI_HI2 = 3, 4, 5, 6, 7, 8
    REACH_LO = 9
    REACH_HI = 10
    FLOOR = 11


class Multipliers(NamedTuple):
    """The multipliers the Hessian needs (SqpProblem._hessian): of each sample's linear and
    angular momentum rows (N+1 each), and lam_z, z(s*)'s curvature weight (its rows' and
    the two e_max rows' net); and the last QP's Hessian. A solve's last ones start the next
    solve of a warm start."""

    lin: np.ndarray
    ang: np.ndarray
    z: float
    hessian: np.ndarray | None = None  # 11 x 11: a warm start's certificate's


def _pad(slots: np.ndarray, values: np.ndarray, padding=None) -> None:
    """A mapped function's argument (one row per slot) filled with ``values``; the slots
    left over with ``padding``, or the last value (a sample the map can evaluate)."""
    slots[:len(values)] = values
    slots[len(values):] = values[-1] if padding is None else padding


def _still(d: np.ndarray) -> bool:
    """A step below STEP_TOL in every variable (a3, a4 and s* alone would leave a slack
    epigraph variable unseen)."""
    return float(np.abs(d).max()) < STEP_TOL


_LIN, _ANG, _ZMAX = int(Kind.LIN), int(Kind.ANG), int(Kind.ZMAX)  # plain ints: numpy's
# comparisons with an IntEnum member go through the enum
assert (_LIN, _ANG) == (0, 1)  # the momentum rows are the kinds <= _ANG (_multipliers)


class QpStep(NamedTuple):
    """One QP's answer (SqpProblem._qp_step): the step; the multipliers of its rows, the
    samples' then the 4 height rows'; the number of samples; the Hessian; the rows'
    gradients (rows x 11) and which of them are posed (a gradient that has not vanished:
    DEGENERATE)."""

    d: np.ndarray
    lam: np.ndarray
    samples: int
    hessian: np.ndarray
    rows: np.ndarray
    posed: np.ndarray


@dataclass
class SqpSolve:
    """One SQP solve: x = (a3, a4, s*, s_lin, s_ang, e_max, e_mean); success if it converged
    with every sample's rows inside their bounds; its last multipliers."""

    x: np.ndarray
    success: bool
    status: str
    iterations: int
    seconds: float
    multipliers: Multipliers | None = None


def _positive(v):
    """max(v, 0) elementwise, as fmax(v, 0) (0 where v is NaN), without the call to libm's
    fmax that fmax's C makes for every element."""
    return ca.if_else(v > 0, v, 0)


def sample_functions(sym, normal, lower, upper, lin, ang
                     ) -> tuple[ca.Function, ca.Function, ca.Function]:
    """One sample's rows and their linearisation, of (x, B_k, par, ...): x = (a3, a4, s*,
    s_lin, s_ang, e_max, e_mean); B_k the Bernstein weights of the 8 control points for
    position, velocity and acceleration at the sample (8 x 3); par = (start, goal, T, R_b
    column-major, p_b, rest).

    - rows(x, B_k, par, floor_k, z(s*)): the 12 rows g <= 0 of Kind at the sample;
    - slot(x, B_k, par, dz): their gradients in x (11 x 12, a column per row), dz = z(s*)'s
      gradient in (a3, a4, s*);
    - weighted_gradient(x, B_k, par, lam_lin, lam_ang): the gradient in a3, a4 of the
      sample's momentum rows weighted by their multipliers, lam_lin |dL_lin/dt|^2 +
      lam_ang |dL_ang/dt|^2 (one reverse sweep; its forward differences are the Hessian)."""
    from .lrst import sample_function
    x, bk, par = ca.SX.sym("x", 11), ca.SX.sym("B", 8, 3), ca.SX.sym("par", 22)
    a = x[:6]
    start, goal, period = par[0:3], par[3:6], par[6]
    rot, pos, rest = ca.reshape(par[7:16], 3, 3), par[16:19], par[19:22]
    ctrl = bezier.lrst_control_points(start.T, goal.T, a[:3].T, a[3:].T)
    p = (bk[:, 0].T @ ctrl).T
    pd = (bk[:, 1].T @ ctrl).T / period
    pdd = (bk[:, 2].T @ ctrl).T / period ** 2
    ldot, phi, c = sample_function(sym)(p, pd, pdd, rot, pos, rest)
    z = ca.dot(p - start, ca.DM(normal))
    floor, zs = ca.SX.sym("floor"), ca.SX.sym("zs")
    rows = ca.vertcat(ca.sumsqr(ldot[lin]) - x[7] ** 2, ca.sumsqr(ldot[ang]) - x[8] ** 2,
                      z - zs, ca.DM(lower) - phi, phi - ca.DM(upper),
                      (-1.0 + REACH_MARGIN) - c, c - (1.0 - REACH_MARGIN), floor - z)
    out = ca.vertcat(ldot, phi, c)
    nl = ldot.numel()
    # the rows' gradients in a by reverse mode, one sweep per row group: |dL/dt|^2's two
    # (seeded with 2 dL/dt), the joint angles' three and the cosine's
    seed = ca.SX(out.numel(), 6)
    seed[lin, 0], seed[ang, 1] = 2 * ldot[lin], 2 * ldot[ang]
    for i in range(4):
        seed[nl + i, 2 + i] = 1
    vjp = ca.jtimes(out, a, seed, True).T  # 6 x 6: a row per seed
    jphi, jc = vjp[2:5, :], vjp[5, :]
    gz = ca.jacobian(z, a)  # 1 x 6: z is linear in a3, a4
    dz = ca.SX.sym("dz", 7)
    lam_lin, lam_ang = ca.SX.sym("lam_lin"), ca.SX.sym("lam_ang")

    def cols(m, at=None, value=None):
        """m (in a3, a4) widened to x's 11 columns, ``value`` in column ``at``."""
        tail = ca.SX(m.size1(), 5)
        if at is not None:
            tail[:, at - 6] = value
        return ca.horzcat(m, tail)

    grad = ca.vertcat(cols(vjp[0, :], 7, -2 * x[7]), cols(vjp[1, :], 8, -2 * x[8]),
                      cols(gz - dz[:6].T, 6, -dz[6]),
                      cols(-jphi), cols(jphi), cols(-jc), cols(jc), cols(-gz))
    weighted = ca.SX(nl, 1)
    weighted[lin], weighted[ang] = 2 * lam_lin * ldot[lin], 2 * lam_ang * ldot[ang]
    wgrad = ca.jtimes(ldot, a, weighted, True)  # 6 x 1
    return (ca.Function("lrst_sqp_rows", [x, bk, par, floor, zs],
                        [ca.densify(rows), ca.sum1(_positive(rows)), ca.sum1(rows)]),
            ca.Function("lrst_sqp_slot", [x, bk, par, dz], [ca.densify(grad.T)]),
            ca.Function("lrst_sqp_weighted_gradient", [x, bk, par, lam_lin, lam_ang],
                        [ca.densify(wgrad)]))


def height_function(normal, mean_basis) -> ca.Function:
    """f(x, par, h) -> (z(s*), the four height rows, their gradients (4 x 11), dz (z(s*)'s
    gradient in a3, a4, s*), its s*-derivative): z(s*) = sum_i B_i(s*) a_i . n - start . n
    and the mean height from the samples' mean Bernstein weights ``mean_basis`` (8)."""
    x, par, h = ca.SX.sym("x", 11), ca.SX.sym("par", 22), ca.SX.sym("h")
    start, goal, s = par[0:3], par[3:6], x[6]
    n = ca.DM(normal)
    zn = bezier.lrst_control_points(start.T, goal.T, x[:3].T, x[3:6].T) @ n - ca.dot(start, n)
    deg = bezier.LRST_DEGREE
    z_star = sum(float(comb(deg, i)) * s ** i * (1 - s) ** (deg - i) * zn[i]
                 for i in range(deg + 1))
    z_mean = ca.dot(ca.DM(mean_basis), zn)
    heights = ca.vertcat(h - z_star - x[9], z_star - h - x[9],
                         h - z_mean - x[10], z_mean - h - x[10])
    dz = ca.jacobian(z_star, x[:7]).T
    return ca.Function("lrst_sqp_heights", [x, par, h],
                       [z_star, heights, ca.densify(ca.jacobian(heights, x)), ca.densify(dz),
                        ca.densify(ca.jacobian(dz, s))])


def working_set(g: ca.SX, x: ca.SX) -> list[ca.SX]:
    """The working set at rows ``g`` (12 x N+1) and x: a 0/1 mask of each kind's local maxima
    within its band of its bound, and NEIGHBOURS samples either side (the highest sample only
    for z(s*)'s rows); never the ends, fixed points that a3, a4 move none of the rows of. And
    the samples that hold any of them (1 x N+1, 0/1)."""
    n1 = g.size2()
    bands = ca.vertcat(PEAK_BAND * x[7] ** 2, PEAK_BAND * x[8] ** 2, np.inf,
                       *[LIMIT_BAND] * 6, *[REACH_BAND] * 2, FLOOR_BAND)
    inner = g[:, 1:n1 - 1]
    edge = ca.DM.ones(12, 1) * -np.inf  # the ends, below every sample
    peaks = ((inner >= -ca.repmat(bands, 1, n1 - 2))
             * (inner >= ca.horzcat(edge, inner[:, :-1]))  # not below the left neighbour
             * (inner >= ca.horzcat(inner[:, 1:], edge)))  # nor below the right one
    z = inner[Kind.ZMAX, :]
    highest = z >= ca.mmax(z)
    highest = highest * (ca.cumsum(highest, 1) == 1)  # the first of equal ones
    peaks = ca.vertcat(peaks[:Kind.ZMAX, :], highest, peaks[Kind.ZMAX + 1:, :])
    near = peaks
    for shift in range(1, NEIGHBOURS + 1):
        none = ca.DM.zeros(12, shift)
        # (logic_or, not fmax: the C of fmax calls libm's, a call per element)
        near = ca.logic_or(near, ca.horzcat(none, peaks[:, :-shift]))
        near = ca.logic_or(near, ca.horzcat(peaks[:, shift:], none))
    mask = ca.horzcat(ca.DM.zeros(12, 1), near, ca.DM.zeros(12, 1))
    return [mask, ca.sum1(mask) > 0]


def _dense_qp(name: str, solver: str, rows: int, options: dict) -> Buffered:
    """A dense QP of 11 variables and ``rows`` rows g <= 0 (lba -inf) by CasADi's
    ``solver``, evaluated in place (its first call's prints silenced)."""
    qp = Buffered(ca.conic(name, solver, {"h": ca.Sparsity.dense(11, 11),
                                          "a": ca.Sparsity.dense(rows, 11)}, options),
                  quiet_first=True)
    qp.args[3][:] = -np.inf  # lba: every row is g <= 0
    return qp


class SqpProblem:
    """The compiled functions and constants of one (robot, limb, N), on the IK branch of
    ``sym`` (LrstProblem's)."""

    def __init__(self, robot: Robot, limb: str, n: int, sym):
        self.robot, self.limb, self.n = robot, limb, n
        n1 = n + 1
        chain = robot.limbs[limb]
        self.lin, self.ang = row_groups(robot)
        self.normal = robot.surface_normal
        s = np.arange(n1) / n
        self.basis = np.stack([bezier.bernstein(bezier.LRST_DEGREE, s, k) for k in (0, 1, 2)],
                              axis=2)  # (N+1) x 8 x 3
        # each sample's 8 x 3 block column-major, as a slot's argument takes it
        self.basis_slots = self.basis.transpose(0, 2, 1).reshape(n1, 24).copy()
        rows, slot, weighted_gradient = sample_functions(
            sym, self.normal, chain.lower + LIMIT_MARGIN, chain.upper - LIMIT_MARGIN,
            self.lin, self.ang)
        heights = height_function(self.normal, self.basis[:, :, 0].mean(0))
        # every sample's rows, the height rows and the merit's terms in one compiled call
        xs, par, floor, h = (ca.MX.sym("x", 11), ca.MX.sym("par", 22),
                             ca.MX.sym("floor", 1, n1), ca.MX.sym("h"))
        z_star, hrows, hgrad, dz, dz_ds = heights(xs, par, h)
        # the samples' rows, and their l1 violation and sum over the samples (map's sums)
        g, violation, total = rows.map(f"lrst_sqp_rows_{n1}", "serial", n1, [0, 2, 4], [1, 2])(
            xs, ca.DM(self.basis_slots.reshape(-1).reshape(8, 3 * n1, order="F")), par, floor,
            z_star)
        self.evaluate = Buffered(compile_function(ca.Function(
            f"lrst_sqp_all_{n1}", [xs, par, floor, h],
            [g, hrows, hgrad, dz, dz_ds, violation + ca.sum1(_positive(hrows)),
             total + ca.sum1(hrows)]),  # finite where every row is
            with_jacobian=False))
        # the working set, once an iteration (not at every point the line search tries)
        rows_in, x_in = ca.SX.sym("g", 12, n1), ca.SX.sym("x", 11)
        self.working_set = Buffered(compile_function(ca.Function(
            f"lrst_sqp_working_set_{n1}", [rows_in, x_in], working_set(rows_in, x_in)),
            with_jacobian=False))
        self.slots = {count: Buffered(compile_function(
            slot.map(f"lrst_sqp_slot_{count}", "serial", count, [0, 2, 3], []),
            with_jacobian=False)) for count in SLOT_SIZES}
        # the weighted gradients at x and at x + FD_STEP e_j (j over a3, a4) of HESSIAN_SLOTS
        # samples in one call: a direction's slots, then the next's
        self.hessian_fd = Buffered(compile_function(weighted_gradient.map(
            f"lrst_sqp_hessian_fd_{HESSIAN_SLOTS}", "serial", 7 * HESSIAN_SLOTS, [2], []),
            with_jacobian=False))
        self._qp: dict[tuple[str, int], Buffered] = {}  # by memory and number of rows
        self._certificate: dict[int, Buffered] = {}  # by number of rows (stateless: kept)
        self._last: Multipliers | None = None  # those the last solve returned (solve)

    def qp(self, rows: int, fresh: bool = False, memory: str = "working set") -> Buffered:
        """The QP of ``rows`` rows in ``memory``: the working set's, qpOASES; or the
        certificate's, DAQP (CERTIFICATE_QP_OPTIONS), which has no memory to carry.
        qpOASES hot-starts every call from its memory's last QP, which is fast within a
        solve; from a very different one (another solve's) it can fail (return code 1):
        then ``fresh`` builds a new one, which starts cold. (A new memory of the same QP,
        casadi.Function.buffer, may be one CasADi released, with its qpOASES state: a cold
        start needs a new conic.)"""
        if memory == "certificate":
            if rows not in self._certificate:
                self._certificate[rows] = _dense_qp("lrst_sqp_certificate", "daqp", rows,
                                                    CERTIFICATE_QP_OPTIONS)
            return self._certificate[rows]
        key = (memory, rows)
        if fresh or key not in self._qp:
            with stdout_silenced():  # qpOASES' banner, printed from C++ at its set-up
                self._qp[key] = _dense_qp("lrst_sqp_qp", "qpoases", rows, QP_OPTIONS)
        return self._qp[key]

    def solve(self, x0: np.ndarray, start, goal, height: float, par: np.ndarray,
              weights: np.ndarray, floor: np.ndarray, fixed_angle: bool,
              trace: list | None = None, multipliers: Multipliers | None = None
              ) -> SqpSolve:
        """_solve's answer. qpOASES hot-starts from the QPs its memories last solved, which
        changes its answers by rounding, and the SQP's path, a line search's choice at a
        time, by more (another local optimum of the same swing). So the memories carry over
        only to a solve that continues this problem's last one (``multipliers`` the very
        ones it returned: a limb's next swing of a gait); every other solve starts them
        cold. A cold solve's answer is its arguments' alone, and so is a certified warm
        start's (DAQP keeps no state); a warm start that iterates depends as well on
        whether it continues the last solve (used again after another solve of the limb,
        it starts cold: the same to rounding). So a crawl planned from empty warm starts
        is the same whatever the process planned before."""
        if multipliers is None or multipliers is not self._last:
            self._qp.clear()
        result = self._solve(x0, start, goal, height, par, weights, floor, fixed_angle,
                             trace, multipliers)
        self._last = result.multipliers
        return result

    def _solve(self, x0: np.ndarray, start, goal, height: float, par: np.ndarray,
               weights: np.ndarray, floor: np.ndarray, fixed_angle: bool,
               trace: list | None, multipliers: Multipliers | None) -> SqpSolve:
        """From x0 (LrstProblem's layout), the planar gripper's angle fixed if
        ``fixed_angle``; ``par`` = (start, goal, T, R_b column-major, p_b, rest) as
        sample_functions takes it (LrstProblem.solve cuts it from its own parameters);
        ``floor`` the N+1 floors of LrstProblem.params. ``trace`` (a list) gets each
        iteration's (cost, worst row, line-search step, move, working samples).
        ``multipliers``: where the solve starts from another SQP solve's optimum (a warm
        start), that solve's (and its last Hessian, for the certificate of the start on its
        active rows); else each momentum group's weight on its largest row."""
        tic = time.perf_counter()
        ev, n1 = self.evaluate, self.n + 1
        ev.args[1][:], ev.args[2][:], ev.args[3][0] = par, floor, height
        for f in (*self.slots.values(), self.hessian_fd):
            f.args[2][:] = par
        # views of the last evaluated point's results: its rows (12 x N+1, and sample by
        # sample), the height rows, the l1 violation and a sum that is finite where every
        # row is (_qp_step reads the gradients)
        g_samples = ev.res[0].reshape(n1, 12)
        g, heights, violation, finite = g_samples.T, ev.res[1], ev.res[5], ev.res[6]
        ws = self.working_set
        working, held = ws.res[0].reshape(n1, 12), ws.res[1]
        lbx, ubx = _LBX.copy(), _UBX.copy()
        x = np.array(x0, dtype=float)
        if fixed_angle:  # the planar gripper keeps its ends' angle (LrstProblem's)
            lbx[[2, 5]] = ubx[[2, 5]] = x[[2, 5]]
        gf = np.concatenate((np.zeros(7), weights))

        def evaluate(x) -> bool:
            ev.args[0][:] = x
            ev()
            return bool(np.isfinite(finite[0]))

        def worst() -> float:
            return max(float(ev.res[0].max()), float(heights.max()))

        if not evaluate(x):
            return SqpSolve(x, False, "not finite at the start", 0, time.perf_counter() - tic)
        worst_x = worst()
        warm = multipliers is not None and len(multipliers.lin) == n1
        if warm:
            lam_lin, lam_ang = np.array(multipliers.lin), np.array(multipliers.ang)
            lam_z = float(multipliers.z)
        else:
            lam_lin, lam_ang, lam_z = np.zeros(n1), np.zeros(n1), 0.0
            # each group's weight on its largest row (the epigraph's KKT)
            for lam, kind, t, wk in ((lam_lin, Kind.LIN, x[7], gf[7]),
                                     (lam_ang, Kind.ANG, x[8], gf[8])):
                if t > 0:
                    lam[int(np.argmax(g[kind]))] = wk / (2 * t)
        mu, merits, damping = 0.0, [], 0.0
        used: set = set()  # the QP memories this solve has used

        def converged(it, k, lams, hess, status="converged", traced=True) -> SqpSolve:
            if trace is not None and traced:  # (else traced already, with its step)
                trace.append((float(gf @ x), worst_x, 0.0, 0.0, k))
            return SqpSolve(x, True, status, it + 1, time.perf_counter() - tic,
                            Multipliers(*lams, hess))

        # A warm start from an SQP optimum is first certified on its active rows alone: a
        # QP over them whose step from a point inside every row is 0 (below STEP_TOL in
        # every variable) makes x a KKT point of the whole problem (every other row is
        # inside its bound, with a zero multiplier), as the working set's QP does below,
        # with a fraction of its rows. Its Hessian is the one the start's solve ended with
        # (in that swing's coordinates: at a KKT point the step is 0 for any positive
        # definite one), by DAQP, which carries nothing from one call to the next.
        certify = warm and worst_x <= FEAS_TOL
        for it in range(MAX_ITER):
            if certify:
                certify = False
                cols, rk = self._active_rows(g_samples, x)
                if cols.size:
                    samples = np.unique(cols)
                    step_qp = self._qp_step(x, samples, cols, rk, lam_lin, lam_ang, lam_z,
                                            gf, lbx, ubx, multipliers.hessian, "certificate")
                    if not isinstance(step_qp, str) and _still(step_qp.d):
                        return converged(it, step_qp.samples,
                                         self._multipliers(step_qp.lam, cols, rk),
                                         step_qp.hessian,
                                         "converged (certified on its active rows)")
            ws.args[0][:], ws.args[1][:] = ev.res[0], x
            ws()
            cols, rk = np.nonzero(working > 0.5)  # every working row's sample and kind
            step_qp = self._qp_step(x, np.flatnonzero(held > 0.5), cols, rk, lam_lin,
                                    lam_ang, lam_z, gf, lbx, ubx, damping=damping,
                                    used=used)
            if isinstance(step_qp, str):
                return SqpSolve(x, False, step_qp, it + 1, time.perf_counter() - tic)
            d, lam_a, k, hess = step_qp.d, step_qp.lam, step_qp.samples, step_qp.hessian
            lam_lin, lam_ang, lam_z = self._multipliers(lam_a, cols, rk)
            # The l1 merit's penalty: above every row's multiplier, lowered (halfway, as
            # Powell's) when they are. A row whose gradient has vanished (z(s*) >= z_k with s*
            # on sample k's time at the peak: LICQ fails) has an arbitrary multiplier, which
            # grows without bound as it converges: it sets no penalty.
            lam_rows = np.where(step_qp.posed, np.abs(lam_a), 0.0)
            need = 1.1 * max(float(lam_rows.max()), 1e-3)
            if need < mu:
                merits.clear()  # the nonmonotone reference was another merit's
            mu = need if mu == 0.0 else max(need, 0.5 * (mu + need))
            if _still(d) and worst_x <= FEAS_TOL and not damping:
                # the QP's step from a point inside every row: x is a KKT point already
                return converged(it, k, (lam_lin, lam_ang, lam_z), hess)
            linear = float(gf @ x)
            m0 = linear + mu * float(violation[0])
            slope = float(gf @ d) - (m0 - linear)
            merits.append(m0)
            reference = max(merits[-4:])
            step = 1.0
            while True:
                trial = x + step * d
                ok = evaluate(trial)  # the results' views now hold the trial's
                if (ok and float(gf @ trial) + mu * float(violation[0])
                        <= reference + 1e-4 * step * slope) or step < 1e-3:
                    break
                if ok and step == 1.0:  # the full step refused: corrected, then shorter
                    corrected = self._second_order(trial, step_qp, cols, rk)
                    if corrected is not None and evaluate(corrected) and (
                            float(gf @ corrected) + mu * float(violation[0])
                            <= reference + 1e-4 * slope):
                        d, trial = corrected - x, corrected
                        break
                step *= 0.5
            if not ok:
                return SqpSolve(x, False, "not finite", it + 1, time.perf_counter() - tic)
            moved = float(np.abs(step * d[:7]).max())
            undamped = not damping
            if step < SHORT_STEP:
                damping = min(DAMPING_MAX, max(DAMPING_MIN, DAMPING_GROW * damping))
            elif step == 1.0:
                damping = damping / DAMPING_GROW if damping >= DAMPING_GROW * DAMPING_MIN else 0.0
            x, worst_x = trial, worst()
            if trace is not None:
                trace.append((float(gf @ x), worst_x, step, moved, k))
            if _still(step * d) and worst_x <= FEAS_TOL and undamped:
                return converged(it, k, (lam_lin, lam_ang, lam_z), hess, traced=False)
        return SqpSolve(x, False, f"no convergence in {MAX_ITER} iterations", MAX_ITER,
                        time.perf_counter() - tic)

    def _active_rows(self, g_samples, x) -> tuple[np.ndarray, np.ndarray]:
        """The rows within ACTIVE_TOL of their bound (the momentum rows' relative to s^2),
        the ends' aside (fixed points): their samples and kinds."""
        s_lin, s_ang = float(x[7]), float(x[8])
        tol = _ACTIVE_TOL_ROWS.copy()
        tol[_LIN], tol[_ANG] = -ACTIVE_TOL * s_lin * s_lin, -ACTIVE_TOL * s_ang * s_ang
        cols, rk = np.nonzero(g_samples[1:-1] >= tol)
        return cols + 1, rk

    def _qp_step(self, x, samples, cols, rk, lam_lin, lam_ang, lam_z, gf, lbx, ubx,
                 hess: np.ndarray | None = None, memory: str = "working set",
                 damping: float = 0.0, used: set | None = None):
        """The QP's step from x (the last evaluated point) over the rows of kinds ``rk`` at
        ``cols`` (of ``samples``, sorted) and the 4 height rows: (d, the rows' multipliers
        then the height rows', the number of samples, the Hessian: a QpStep), or why there
        is none.
        The Hessian: ``hess``, else _hessian's at the multipliers and ``damping``.
        ``memory``: the working set's (qpOASES) or the certificate's (DAQP): SqpProblem.qp.
        The working set's first QP of a solve that continues the last one (``used``: the
        memories the solve has used) hot-starts from that solve's QP: where qpOASES fails
        on that it prints its errors whatever printLevel says, so that call is silenced."""
        ev, n1 = self.evaluate, self.n + 1
        g_samples, heights = ev.res[0].reshape(n1, 12), ev.res[1]
        height_grad, dz, dz_ds = ev.res[2].reshape(11, 4).T, ev.res[3], ev.res[4]
        k, m = samples.size, rk.size
        count = next((c for c in SLOT_SIZES if c >= k), None)
        rows_n = next((r for r in QP_SIZES if r >= m + 4), None)
        if count is None or rows_n is None:
            return f"working set of {k} samples and {m} rows beyond the slots"
        slot = self.slots[count]
        slot.args[0][:], slot.args[3][:] = x, dz
        _pad(slot.args[1].reshape(count, 24), self.basis_slots[samples])
        grad, = slot()
        if hess is None:
            hess = self._hessian(self._momentum_hessian(x, samples, lam_lin, lam_ang),
                                 lam_lin[samples].sum(), lam_ang[samples].sum(), lam_z, dz_ds,
                                 damping)
        elif memory == "certificate":
            ev_h, vec = np.linalg.eigh(hess)
            hess = (vec * np.maximum(ev_h, CERTIFICATE_FLOOR * float(ev_h[-1]))) @ vec.T
        # the QP's arguments (h, g, a, lba, uba, lbx, ubx), written in its memory
        first = used is not None and (memory, rows_n) not in used
        if first:
            used.add((memory, rows_n))
        qp = self.qp(rows_n, memory=memory)
        h_qp, g_qp, a_qp, _, uba, lbd, ubd = qp.args[:7]
        h_qp.reshape(11, 11)[:] = hess.T  # column-major
        g_qp[:] = gf
        a = a_qp.reshape(11, rows_n).T  # a view, column-major
        a[:m] = grad.reshape(count, 12, 11)[np.searchsorted(samples, cols), rk]
        a[m:m + 4] = height_grad
        a[m + 4:] = 0.0  # free rows
        uba[:m] = -g_samples[cols, rk]
        uba[m:m + 4] = -heights
        uba[m + 4:] = np.inf
        np.subtract(lbx, x, out=lbd)
        np.subtract(ubx, x, out=ubd)
        with stdout_silenced() if first else nullcontext():
            res = qp()
        if qp.failed and memory != "certificate":  # (DAQP would fail again)
            retry = self.qp(rows_n, fresh=True, memory=memory)
            for dest, value in zip(retry.args, qp.args):
                dest[:] = value
            qp, res = retry, retry()
        d = res[0].copy()
        if qp.failed or not np.isfinite(d).all():
            return f"QP failed (return code {qp.buffer.ret()})"
        rows = a[:m + 4].copy()
        norms = np.sqrt(np.einsum("ij,ij->i", rows, rows))
        # (the middle of the sorted norms: np.median's own bookkeeping costs 25 us)
        middle = float(np.partition(norms, norms.size // 2)[norms.size // 2])
        return QpStep(d, res[2][:m + 4].copy(), k, hess, rows, norms >= DEGENERATE * middle)

    def _second_order(self, trial, step: QpStep, cols, rk) -> np.ndarray | None:
        """A refused full step's second-order correction (Nocedal and Wright, 18.3): the
        trial (the last evaluated point) moved by the least-norm step that zeroes its
        values of the QP's active, posed rows, linearised at x."""
        values = np.concatenate((self.evaluate.res[0].reshape(self.n + 1, 12)[cols, rk],
                                 self.evaluate.res[1]))
        active = np.flatnonzero((step.lam != 0) & step.posed)
        if not active.size:
            return None
        a = step.rows[active]
        try:
            return trial - a.T @ np.linalg.solve(a @ a.T, values[active])
        except np.linalg.LinAlgError:  # (dependent active rows)
            return None

    def _multipliers(self, lam_a, cols, rk) -> tuple[np.ndarray, np.ndarray, float]:
        """The QP's row multipliers (_qp_step's) as Multipliers' terms."""
        m = rk.size
        lam = np.zeros((2, self.n + 1))  # LIN's and ANG's, a row of a kind per sample
        momentum = rk <= _ANG
        lam[rk[momentum], cols[momentum]] = lam_a[:m][momentum]
        return lam[0], lam[1], float(-lam_a[:m][rk == _ZMAX].sum() - lam_a[m] + lam_a[m + 1])

    def _momentum_hessian(self, x, samples, lam_lin, lam_ang) -> np.ndarray:
        """The Hessian in a3, a4 of the momentum rows of ``samples`` weighted by their
        multipliers (6 x 6 flat), exact but for its forward differences of the compiled
        gradients: Gauss-Newton's 2 J^T J misses the rows' curvature, which their residuals
        (the peaks of |dL/dt|, not small) weigh as much. Only the samples with a non-zero
        multiplier, HESSIAN_SLOTS at a call."""
        f, c = self.hessian_fd, HESSIAN_SLOTS
        hot = samples[(lam_lin[samples] != 0) | (lam_ang[samples] != 0)]
        points = f.args[0].reshape(7, c, 11)
        points[:] = x
        for j in range(6):
            points[j + 1, :, j] += FD_STEP
        total = np.zeros((6, 6))
        for first in range(0, hot.size, c):
            chunk = hot[first:first + c]
            # the first direction's slots, then the same samples for the other six
            for arg, values, padding in ((f.args[1].reshape(7, c, 24), self.basis_slots[chunk],
                                          None),
                                         (f.args[3].reshape(7, c), lam_lin[chunk], 0.0),
                                         (f.args[4].reshape(7, c), lam_ang[chunk], 0.0)):
                _pad(arg[0], values, padding)  # padding slots weigh nothing
                arg[1:] = arg[0]
            grads = f()[0].reshape(7, c, 6).sum(1)
            total += (grads[1:] - grads[0]).T / FD_STEP
        return (0.5 * (total + total.T)).reshape(-1)

    @staticmethod
    def _hessian(momentum, lam_lin: float, lam_ang: float, lam_z: float, dz_ds,
                 damping: float = 0.0) -> np.ndarray:
        """The Lagrangian's Hessian: the momentum rows' (``momentum``, _momentum_hessian's;
        the epigraph variables' by their groups' multiplier sums) and z(s*)'s, exact; made
        positive definite; ``damping`` times its largest eigenvalue (at least 1) added on
        a3, a4."""
        # (a3, a4, s*)'s block; the other four variables' curvatures are its own eigenvalues
        b = np.zeros((7, 7))
        b[:6, :6] = momentum.reshape(6, 6)
        curv_z = lam_z * dz_ds
        b[6] += curv_z
        b[:6, 6] += curv_z[:6]
        ev, vec = np.linalg.eigh(b)  # ascending
        # the epigraph's -s^2 curves by -2 lambda; its magnitude keeps the QP convex; e's
        # rows are linear (0)
        s_lin, s_ang = 2 * lam_lin, 2 * lam_ang
        floor = 1e-8 * max(1.0, -float(ev[0]), float(ev[-1]), s_lin, s_ang)
        h = np.zeros((11, 11))
        h[:7, :7] = (vec * np.maximum(ev, floor)) @ vec.T
        if damping:
            h[range(6), range(6)] += damping * max(1.0, float(ev[-1]))
        h[7, 7], h[8, 8], h[9, 9], h[10, 10] = max(s_lin, floor), max(s_ang, floor), floor, floor
        return h
