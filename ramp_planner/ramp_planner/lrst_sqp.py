"""LRST's SQP solver (opt-in, lrst.LrstSolver.SQP): SQP over the near-active samples of
LRST's problem (lrst.py), with IPOPT (lrst.LrstProblem) as the verification path and the
fallback. Work in progress towards onboard speed: it reaches IPOPT's optimum where it
converges, but not yet on every swing within MAX_ITER, and not yet faster than BOBYQA
(make bench prints both, swing by swing).

The problem is LrstProblem's full one, row for row (the epigraph of the paper's Eq. (3)-(4):
s_lin^2 >= |dL_lin/dt_k|^2, s_ang^2 >= |dL_ang/dt_k|^2, z(s*) >= z_k, e >= +-(h - z(s*)),
e >= +-(h - mean z), and the joint limits, the reach and the floor at every sample), over
x = (a3, a4, s*, s_lin, s_ang, e_max, e_mean). Its parts:

- the per-sample function is compiled with the Bezier basis folded in, so its Jacobian is
  with respect to (a3, a4) alone (6 columns, not the 27 of the task-space inputs; reverse
  mode), and it runs on numpy memory in place (casadi.Function.buffer: a call's argument
  conversions cost several times the compiled work of all 101 samples);
- every iteration evaluates all samples but linearises only a working set: each row group's
  local maxima near its bound and NEIGHBOURS samples either side (a minimax is decided by
  its peaks), in the fewest fixed slots that hold them; the merit and the final check are
  over every sample, so no row is ever left unchecked;
- the Hessian is Gauss-Newton's for the momentum rows (2 J^T J weighted by their
  multipliers) plus the exact one of z(s*), made positive definite: near the optimum a
  handful of active rows pins (a3, a4), and the tail converges about quadratically (Powell's
  damped BFGS and Dennis-Gay-Welsch's structured update converged on fewer of the gait's
  swings);
- one small dense QP per iteration (qpOASES through CasADi's conic interface, hot-started
  from the previous QP, built anew where that fails), and a nonmonotone l1-merit line
  search, so that the Maratos effect does not stall the tail;
- a warm start (lrst.LrstWarmStart) carries the multipliers of the SQP solve it came from:
  the first Hessian is then the converged one, and a repeated swing takes one iteration.

A solve that does not converge, or ends with a row violated at any sample, says so (its
``status``): lrst.LrstProblem.solve then solves with IPOPT.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import casadi as ca
import numpy as np

from . import bezier
from .compiled import Buffered, compile_function
from .momentum import row_groups
from .quiet import stdout_silenced
from .robots import Robot

SLOT_SIZES = (48,)  # samples linearised per iteration (the smallest that holds the set); one
# size: each is a compiled Jacobian, seconds of a first build per limb
QP_SIZES = (32, 64, 128)  # rows of the QP, padded with free rows
MAX_ITER = 40
# qpOASES: its default budget of working-set changes (nWSR) can run out on a cold start
# with a hundred rows; a QP that runs out is a failure (the SQP hands over to IPOPT)
QP_OPTIONS = {"printLevel": "none", "nWSR": 2000, "error_on_fail": False}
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
LIMIT_MARGIN = 1e-6  # rad, LrstProblem's: the same bounds
REACH_MARGIN = 1e-4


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
    the two e_max rows' net). A solve's last ones start the next solve of a warm start."""

    lin: np.ndarray
    ang: np.ndarray
    z: float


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


def sample_functions(sym) -> tuple[ca.Function, ca.Function]:
    """One sample's (values, values and Jacobian) as functions of (a, B_k, par): a = (a3,
    a4); B_k the Bernstein weights of the 8 control points for position, velocity and
    acceleration at the sample (8 x 3); par = (start, goal, T, R_b column-major, p_b, rest).
    Out: (dL/dt, phi, c) as lrst.sample_function's, and its Jacobian in a."""
    from .lrst import sample_function
    a, bk, par = ca.SX.sym("a", 6), ca.SX.sym("B", 8, 3), ca.SX.sym("par", 22)
    start, goal, period = par[0:3], par[3:6], par[6]
    rot, pos, rest = ca.reshape(par[7:16], 3, 3), par[16:19], par[19:22]
    ctrl = bezier.lrst_control_points(start.T, goal.T, a[:3].T, a[3:].T)
    x = (bk[:, 0].T @ ctrl).T
    xd = (bk[:, 1].T @ ctrl).T / period
    xdd = (bk[:, 2].T @ ctrl).T / period ** 2
    ldot, phi, c = sample_function(sym)(x, xd, xdd, rot, pos, rest)
    out = ca.vertcat(ldot, phi, c)
    # the Jacobian by reverse mode, one sweep per output: fewer operations here than
    # casadi.jacobian's choice (6 inputs, 10 outputs)
    jac = ca.jtimes(out, a, ca.SX.eye(out.numel()), True).T
    return (ca.Function("lrst_sqp_v", [a, bk, par], [out]),
            ca.Function("lrst_sqp_vj", [a, bk, par], [out, jac]))


class SqpProblem:
    """The compiled functions and constants of one (robot, limb, N), on the IK branch of
    ``sym`` (LrstProblem's)."""

    def __init__(self, robot: Robot, limb: str, n: int, sym):
        self.robot, self.limb, self.n = robot, limb, n
        values, with_jac = sample_functions(sym)
        self.nout = values.size1_out(0)
        self.nl = self.nout - 4  # momentum rows: 6, or 3 in the plane
        shared = [0, 2]  # a and par are the same at every sample

        def mapped(f, count):
            return Buffered(compile_function(f.map(f"{f.name()}_{count}", "serial", count,
                                                    shared, []), with_jacobian=False))

        self.v_all = mapped(values, n + 1)
        self.vj = {count: mapped(with_jac, count) for count in SLOT_SIZES}

        s = np.arange(n + 1) / n
        self.basis = np.stack([bezier.bernstein(bezier.LRST_DEGREE, s, k) for k in (0, 1, 2)],
                              axis=2)  # (N+1) x 8 x 3
        # column-major 8 x 3(N+1): sample k's (8 x 3) block at columns 3k..3k+2
        self.v_all.args[1][:] = self.basis.transpose(0, 2, 1).reshape(-1)
        self.lin, self.ang = row_groups(robot)
        self.normal = robot.surface_normal
        # the Bernstein weights and their first two s-derivatives as polynomials in s:
        # bernstein_poly @ s^(0..7) = (B(s), B'(s), B''(s)), 3 x 8 (z(s*) at every iteration)
        nodes = np.linspace(0.0, 1.0, 8)
        vander = np.vander(nodes, 8, increasing=True)
        self.bernstein_poly = np.linalg.solve(vander, np.concatenate(
            [bezier.bernstein(bezier.LRST_DEGREE, nodes, k) for k in (0, 1, 2)], axis=1)).T
        b0 = self.basis[:, :, 0]
        self.gz = np.concatenate([b0[:, 3:4] * self.normal, b0[:, 4:5] * self.normal], axis=1)
        self.gz_mean = self.gz.mean(0)
        chain = robot.limbs[limb]
        self.lower, self.upper = chain.lower + LIMIT_MARGIN, chain.upper - LIMIT_MARGIN
        self._qp: dict[int, Buffered] = {}  # by the number of rows

    def qp(self, rows: int, fresh: bool = False) -> Buffered:
        """The QP of ``rows`` rows. qpOASES hot-starts every call from its memory's last QP,
        which is fast within a solve; from a very different one (another solve's) it can
        fail (return code 1): then ``fresh`` builds a new one, which starts cold."""
        if fresh or rows not in self._qp:
            with stdout_silenced():  # qpOASES' banner, printed from C++ at its set-up
                self._qp[rows] = Buffered(ca.conic(
                    "lrst_sqp_qp", "qpoases", {"h": ca.Sparsity.dense(11, 11),
                                               "a": ca.Sparsity.dense(rows, 11)},
                    QP_OPTIONS), quiet_first=True)
        return self._qp[rows]

    def rows(self, out: np.ndarray, x: np.ndarray, z: np.ndarray, z_star: float,
             floor: np.ndarray) -> np.ndarray:
        """Every kind's row at the samples of ``out`` (nout x k) and ``z``: (12 x k)."""
        nl = self.nl
        ldot, phi, c = out[:nl], out[nl:nl + 3], out[nl + 3]
        return np.vstack([(ldot[self.lin] ** 2).sum(0) - x[7] ** 2,
                          (ldot[self.ang] ** 2).sum(0) - x[8] ** 2,
                          z - z_star,
                          self.lower[:, None] - phi, phi - self.upper[:, None],
                          (-1.0 + REACH_MARGIN) - c, c - (1.0 - REACH_MARGIN),
                          floor - z])

    def select(self, g: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The working set: a (12 x N+1) mask of each kind's local maxima within its band of
        its bound, and their neighbours (the highest sample only for z(s*)'s rows)."""
        bands = np.array([PEAK_BAND * x[7] ** 2, PEAK_BAND * x[8] ** 2, np.inf]
                         + [LIMIT_BAND] * 6 + [REACH_BAND] * 2 + [FLOOR_BAND])[:, None]
        g = g.copy()
        g[:, [0, -1]] = -np.inf  # the ends are fixed points: a3, a4 move none of their rows
        peaks = g >= -bands
        peaks[:, 1:] &= g[:, 1:] >= g[:, :-1]  # not below the left neighbour
        peaks[:, :-1] &= g[:, :-1] >= g[:, 1:]  # nor below the right one
        peaks[Kind.ZMAX] = False
        peaks[Kind.ZMAX, int(np.argmax(g[Kind.ZMAX]))] = True
        near = peaks.copy()
        for shift in range(1, NEIGHBOURS + 1):
            near[:, shift:] |= peaks[:, :-shift]
            near[:, :-shift] |= peaks[:, shift:]
        near[:, [0, -1]] = False
        return near

    def solve(self, x0: np.ndarray, start, goal, height: float, par: np.ndarray,
              weights: np.ndarray, floor: np.ndarray, fixed_angle: bool,
              trace: list | None = None, multipliers: Multipliers | None = None
              ) -> SqpSolve:
        """From x0 (LrstProblem's layout), the planar gripper's angle fixed if
        ``fixed_angle``; ``par`` = (start, goal, T, R_b column-major, p_b, rest) as
        sample_functions takes it (LrstProblem.solve cuts it from its own parameters);
        ``floor`` the N+1 floors of LrstProblem.params. ``trace`` (a list) gets each
        iteration's (cost, worst row, line-search step, move, working samples).
        ``multipliers``: where the solve starts from another SQP solve's optimum (a warm
        start), that solve's; else each momentum group's weight on its largest row."""
        tic = time.perf_counter()
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        self.v_all.args[2][:] = par
        for buffered in self.vj.values():
            buffered.args[2][:] = par
        ctrl_fixed = np.array([start, start, start, 0 * start, 0 * start, goal, goal, goal])
        z0 = (self.basis[:, :, 0] @ ctrl_fixed - start) @ self.normal
        lbx, ubx = _LBX.copy(), _UBX.copy()
        x = np.array(x0, dtype=float)
        if fixed_angle:  # the planar gripper keeps its ends' angle (LrstProblem's)
            lbx[[2, 5]] = ubx[[2, 5]] = x[[2, 5]]
        gf = np.concatenate((np.zeros(7), weights))
        n1, nout, normal = self.n + 1, self.nout, self.normal

        def z_star(x):
            """z(s*), its s*-derivatives 1 and 2, its a-gradient and that of dz/ds*."""
            ctrl = ctrl_fixed.copy()
            ctrl[3], ctrl[4] = x[:3], x[3:6]
            zn = ctrl @ normal
            b = (self.bernstein_poly @ np.power(x[6], np.arange(8))).reshape(3, 8)
            return (float(b[0] @ zn - start @ self.normal), float(b[1] @ zn),
                    float(b[2] @ zn), np.concatenate((b[0, 3] * normal, b[0, 4] * normal)),
                    np.concatenate((b[1, 3] * normal, b[1, 4] * normal)))

        def evaluate(x):
            """(rows at every sample (12 x N+1), the four height rows, z(s*)'s terms)."""
            self.v_all.args[0][:] = x[:6]
            out = self.v_all()[0].reshape(n1, nout).T
            z = z0 + self.gz @ x[:6]
            zs = z_star(x)
            heights = np.array([height - zs[0] - x[9], zs[0] - height - x[9],
                                height - z.mean() - x[10], z.mean() - height - x[10]])
            return self.rows(out, x, z, zs[0], floor), heights, zs

        def merit(x, g, heights, mu):
            return float(gf @ x) + mu * float(np.maximum(g, 0).sum()
                                              + np.maximum(heights, 0).sum())

        g, heights, zs = evaluate(x)
        if not np.all(np.isfinite(g)):
            return SqpSolve(x, False, "not finite at the start", 0, time.perf_counter() - tic)
        if multipliers is not None and len(multipliers.lin) == n1:
            lam_lin, lam_ang = np.array(multipliers.lin), np.array(multipliers.ang)
            lam_z = float(multipliers.z)
        else:
            lam_lin, lam_ang, lam_z = np.zeros(n1), np.zeros(n1), 0.0
            # each group's weight on its largest row (the epigraph's KKT)
            for lam, kind, t, wk in ((lam_lin, Kind.LIN, x[7], gf[7]),
                                     (lam_ang, Kind.ANG, x[8], gf[8])):
                if t > 0:
                    lam[int(np.argmax(g[kind]))] = wk / (2 * t)
        mu, merits = 0.0, []
        for it in range(MAX_ITER):
            mask = self.select(g, x)
            samples = np.flatnonzero(mask.any(0))
            count = next((c for c in SLOT_SIZES if c >= samples.size), None)
            rk, ri = np.nonzero(mask[:, samples])  # kind, slot of every working row
            m = rk.size
            rows_n = next((r for r in QP_SIZES if r >= m + 4), None)
            if count is None or rows_n is None:
                return SqpSolve(x, False, f"working set of {samples.size} samples and {m} "
                                f"rows beyond the slots", it, time.perf_counter() - tic)
            vj = self.vj[count]
            pad = np.concatenate((samples, np.full(count - samples.size, samples[-1])))
            vj.args[0][:] = x[:6]
            vj.args[1][:] = self.basis[pad].transpose(0, 2, 1).reshape(-1)
            out_flat, jac_flat = vj()
            out = out_flat.reshape(count, nout).T[:, :samples.size]
            jac = jac_flat.reshape(count, 6, nout).transpose(2, 0, 1)[:, :samples.size]
            a_rows = self._linearised(x, out, jac, samples, zs)[rk, ri]
            a = np.zeros((rows_n, 11))
            a[:m] = a_rows
            a[m:m + 4] = self._height_rows(zs)
            uba = np.full(rows_n, np.inf)
            uba[:m] = -g[rk, samples[ri]]
            uba[m:m + 4] = -heights
            hess = self._hessian(x, jac, lam_lin[samples], lam_ang[samples], lam_z, zs)
            for fresh in (False, True):
                qp = self.qp(rows_n, fresh)
                for i, value in enumerate((hess, gf, a, -np.inf, uba, lbx - x, ubx - x)):
                    qp.args[i][:] = np.asarray(value).reshape(-1, order="F") \
                        if np.ndim(value) else value
                d, _, lam_a, _ = (r.copy() for r in qp())
                if not qp.failed:
                    break
            if qp.failed or not np.all(np.isfinite(d)):
                return SqpSolve(x, False, f"QP failed (return code {qp.buffer.ret()})", it + 1,
                                time.perf_counter() - tic)
            lam_lin[:] = 0.0
            lam_ang[:] = 0.0
            np.add.at(lam_lin, samples[ri[rk == Kind.LIN]], lam_a[:m][rk == Kind.LIN])
            np.add.at(lam_ang, samples[ri[rk == Kind.ANG]], lam_a[:m][rk == Kind.ANG])
            lam_z = float(-lam_a[:m][rk == Kind.ZMAX].sum() - lam_a[m] + lam_a[m + 1])
            mu = max(mu, 1.1 * max(float(np.abs(lam_a[:m + 4]).max()), 1e-3))
            m0 = merit(x, g, heights, mu)
            slope = float(gf @ d) - (m0 - float(gf @ x))
            merits.append(m0)
            reference = max(merits[-4:])
            step = 1.0
            while True:
                trial = x + step * d
                g_t, heights_t, zs_t = evaluate(trial)
                ok = bool(np.all(np.isfinite(g_t)))
                if (ok and merit(trial, g_t, heights_t, mu) <= reference + 1e-4 * step * slope) \
                        or step < 1e-3:
                    break
                step *= 0.5
            if not ok:
                return SqpSolve(x, False, "not finite", it + 1, time.perf_counter() - tic)
            moved = float(np.abs(step * d[:7]).max())
            x, g, heights, zs = trial, g_t, heights_t, zs_t
            worst = max(float(g.max()), float(heights.max()))
            if trace is not None:
                trace.append((float(gf @ x), worst, step, moved, int(samples.size)))
            if moved < STEP_TOL and worst <= FEAS_TOL:
                return SqpSolve(x, True, "converged", it + 1, time.perf_counter() - tic,
                                Multipliers(lam_lin.copy(), lam_ang.copy(), lam_z))
        return SqpSolve(x, False, f"no convergence in {MAX_ITER} iterations", MAX_ITER,
                        time.perf_counter() - tic)

    def _linearised(self, x, out, jac, samples, zs) -> np.ndarray:
        """Every kind's row gradient at the slots: (12 x slots x 11)."""
        nl, lin, ang = self.nl, self.lin, self.ang
        _, dzs, _, dza, _ = zs
        k = samples.size
        grad = np.zeros((12, k, 11))
        grad[Kind.LIN, :, :6] = 2 * np.einsum("ik,ikj->kj", out[lin], jac[:nl][lin])
        grad[Kind.LIN, :, 7] = -2 * x[7]
        grad[Kind.ANG, :, :6] = 2 * np.einsum("ik,ikj->kj", out[ang], jac[:nl][ang])
        grad[Kind.ANG, :, 8] = -2 * x[8]
        grad[Kind.ZMAX, :, :6] = self.gz[samples] - dza
        grad[Kind.ZMAX, :, 6] = -dzs
        grad[Kind.PHI_LO0:Kind.PHI_LO2 + 1, :, :6] = -jac[nl:nl + 3]
        grad[Kind.PHI_HI0:Kind.PHI_HI2 + 1, :, :6] = jac[nl:nl + 3]
        grad[Kind.REACH_LO, :, :6] = -jac[nl + 3]
        grad[Kind.REACH_HI, :, :6] = jac[nl + 3]
        grad[Kind.FLOOR, :, :6] = -self.gz[samples]
        return grad

    def _height_rows(self, zs) -> np.ndarray:
        """Gradients of h - z(s*) - e_max, z(s*) - h - e_max, h - mean z - e_mean and
        mean z - h - e_mean."""
        _, dzs, _, dza, _ = zs
        a = np.zeros((4, 11))
        a[0, :6], a[0, 6], a[0, 9] = -dza, -dzs, -1.0
        a[1, :6], a[1, 6], a[1, 9] = dza, dzs, -1.0
        a[2, :6], a[2, 10] = -self.gz_mean, -1.0
        a[3, :6], a[3, 10] = self.gz_mean, -1.0
        return a

    def _hessian(self, x, jac, lam_lin, lam_ang, lam_z, zs) -> np.ndarray:
        """Gauss-Newton for the momentum rows, exact for z(s*)'s; made positive definite."""
        _, _, d2zs, _, d2zsa = zs
        nl = self.nl
        jl, ja = jac[:nl][self.lin], jac[:nl][self.ang]
        h = np.zeros((11, 11))
        h[:6, :6] = 2 * (np.einsum("k,ikj,ikl->jl", lam_lin, jl, jl)
                         + np.einsum("k,ikj,ikl->jl", lam_ang, ja, ja))
        # the epigraph's -s^2 curves by -2 lambda; its magnitude keeps the QP convex
        h[7, 7], h[8, 8] = 2 * lam_lin.sum(), 2 * lam_ang.sum()
        h[6, 6] += lam_z * d2zs
        h[6, :6] += lam_z * d2zsa
        h[:6, 6] += lam_z * d2zsa
        ev, vec = np.linalg.eigh(h)
        ev = np.maximum(ev, 1e-8 * max(1.0, float(np.abs(ev).max())))
        return (vec * ev) @ vec.T

