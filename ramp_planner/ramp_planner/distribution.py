"""Whole-body swing momentum distribution (MD), the paper's Eq. (5)-(8), and our constrained
variant ``ramp_qp``.

MD, as in the lab's reference implementation: the swing gripper follows its planned world
velocity xdot_sw, the support grippers keep zero velocity, and the base velocity cancels a
fraction alpha of the swing momentum (Eq. (8) with the swing joints' actual velocities):

    phidot_sw0 = J_sw^+ xdot_sw,                 L_sw = H_bm,sw phidot_sw0
    H_b' = H_b - alpha H_bm,sw J_sw^+ J_b,sw
    xdot_b = -alpha (H_b' - sum_sup H_bm,i J_i^+ J_b,i)^-1 L_sw
    phidot_i = -J_i^+ J_b,i xdot_b  (support),    phidot_sw = phidot_sw0 - J_sw^+ J_b,sw xdot_b

so that the total momentum of Eq. (1) is (1 - alpha) H_bm,sw phidot_sw. Pseudo-inverses are
adaptive damped least squares: no damping while the smallest singular value is above eps,
then damping rising to lam_max as it falls to zero (robust near singularities).

``ramp_qp`` (ours) solves one QP per tick (CasADi conic, qpOASES, built once per robot) over
the base velocity and all joint velocities: support grippers still, the swing gripper on its
path (equalities), minimum residual momentum H_b xdot_b + sum_sup H_bm phidot + alpha
H_bm,sw phidot_sw (plus a tiny regularisation), subject to joint speed limits, joint limits
(over the tick, and a velocity damper that slows every joint as it nears a limit) and a
linearised manipulability floor per limb.
Where full distribution would break a limit it removes as much momentum as the limits allow
at that tick; plan.PhasePlanner then lowers alpha for the whole segment (see there), since
a residual that appears and vanishes within a few ticks is itself a reaction spike.
"""
from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum

import casadi as ca
import numpy as np
import pinocchio as pin

from .cache import PerRobot, per_robot
from .choices import check_choice
from .compiled import Buffered
from .md_compiled import md_tick_compiled
from .kinematics import WORLD_ALIGNED, base_velocity_map, manipulability_of, task_rows
from .quiet import stdout_silenced
from .robots import Robot, check_vector

DLS_EPS = 0.05  # singular value below which damping starts (the lab's)
DLS_LAMBDA_MAX = 0.1  # damping at a singular value of zero (the lab's)


def damped_pinv(j: np.ndarray, eps: float = DLS_EPS, lam_max: float = DLS_LAMBDA_MAX
                ) -> tuple[np.ndarray, float]:
    """(J^+, sigma_min): the adaptive damped least-squares pseudo-inverse of J.

    lambda^2 = 0 if sigma_min >= eps, else (1 - (sigma_min / eps)^2) lam_max^2, and
    J^+ = V diag(sigma / (sigma^2 + lambda^2)) U^T: the exact pseudo-inverse away from a
    singularity, bounded (norm <= 1 / (2 lambda)) at one."""
    u, s, vt = np.linalg.svd(j, full_matrices=False)
    s_min = float(s[-1])
    lam2 = 0.0 if s_min >= eps else (1.0 - (s_min / eps) ** 2) * lam_max ** 2
    inv = np.where(s > 1e-300, s / (s * s + lam2), 0.0) if lam2 > 0 else 1.0 / s
    return (vt.T * inv) @ u.T, s_min


def damped_pinv_batch(j: np.ndarray, eps: float = DLS_EPS, lam_max: float = DLS_LAMBDA_MAX
                      ) -> tuple[np.ndarray, np.ndarray]:
    """damped_pinv of a stack of square matrices (k x n x n) in one batched SVD."""
    s_only = np.linalg.svd(j, compute_uv=False)
    if np.all(s_only[:, -1] >= eps):  # no damping anywhere: the plain inverse, cheaper
        return np.linalg.inv(j), s_only[:, -1]
    u, s, vt = np.linalg.svd(j)
    s_min = s[:, -1]
    lam2 = np.where(s_min >= eps, 0.0, (1.0 - (s_min / eps) ** 2) * lam_max ** 2)
    inv = s / (s * s + lam2[:, None])
    return (vt.transpose(0, 2, 1) * inv[:, None, :]) @ u.transpose(0, 2, 1), s_min


def damped_solve_batch(j: np.ndarray, rhs: np.ndarray, eps: float = DLS_EPS,
                       lam_max: float = DLS_LAMBDA_MAX) -> tuple[np.ndarray, np.ndarray]:
    """(J^+ rhs, sigma_min) for a stack of square J (k x n x n) and right-hand sides
    (k x n x m), J^+ damped_pinv's: a batched LU solve where no J needs damping (the same
    numbers as the plain inverse, without forming it), else damped_pinv_batch's SVD."""
    s_min = np.linalg.svd(j, compute_uv=False)[:, -1]
    if np.all(s_min >= eps):
        return np.linalg.solve(j, rhs), s_min
    pinv, s_min = damped_pinv_batch(j, eps, lam_max)
    return pinv @ rhs, s_min


def undamped_inverse_batch(j: np.ndarray, eps: float = DLS_EPS) -> np.ndarray | None:
    """The plain inverses of a stack of square J if every sigma_min is provably >= eps
    (then damped_pinv is the plain inverse), else None. The proof is cheap, with no SVD:
    sigma_min = 1 / ||J^-1||_2 >= 1 / ||J^-1||_F. It is conservative (by up to sqrt(n)):
    an inconclusive stack goes to the SVD route, which decides exactly."""
    try:
        inv = np.linalg.inv(j)
    except np.linalg.LinAlgError:
        return None
    frob = np.sqrt(np.einsum("kij,kij->k", inv, inv))
    return inv if np.all(frob * eps <= 1.0) else None  # (also False for a NaN)


class _LazySigma(Mapping):
    """{limb: sigma_min of its J_m}, by an SVD on first access only (the MD tick's fast
    route does not need the values to decide, and most callers never read them)."""

    def __init__(self, names, jm):
        self._names, self._jm, self._values = names, jm, None

    def _get(self) -> dict[str, float]:
        if self._values is None:
            s = np.linalg.svd(self._jm, compute_uv=False)[:, -1]
            self._values = dict(zip(self._names, s.tolist()))
        return self._values

    def __getitem__(self, key):
        return self._get()[key]

    def __iter__(self):
        return iter(self._names)

    def __len__(self):
        return len(self._names)

    def __repr__(self):
        return repr(self._get())


@dataclass
class Tick:
    """One tick's velocities: base (world axes) and per-limb joints, with diagnostics."""

    xdot_b: np.ndarray
    joint_velocities: dict[str, np.ndarray]
    sigma_min: Mapping[str, float] = field(default_factory=dict)  # of each limb's J_m
    damped: bool = False  # a pseudo-inverse was damped (near a singularity)
    status: str = "ok"
    # ramp_qp: the momentum left beyond the target (1 - alpha) L_sw, and L_sw = H_bm,sw
    # phidot_sw, the swing limb's own (None for md_tick, which always meets its target)
    residual: np.ndarray | None = None
    swing_momentum: np.ndarray | None = None


class _Layout:
    """Index structures of a robot's limbs, computed once (the MD tick is hot)."""

    def __init__(self, robot: Robot):
        rows = task_rows(robot)
        self.rows = slice(0, 3) if np.array_equal(rows, np.arange(3)) else rows
        self.frames = [chain.frame_id for chain in robot.limbs.values()]
        self.v_idx = np.stack([chain.v_idx for chain in robot.limbs.values()])
        n = len(self.frames)
        # Limb k's joints are columns nb + 3k .. nb + 3k + 2 (robots.py builds them so): its
        # J_m is then the k-th diagonal block.
        self.blocks = np.array_equal(self.v_idx.reshape(-1), robot.nb + np.arange(3 * n))
        self.diag = np.arange(n)
        # jacs[jm_index] is every limb's J_m (limbs x task x 3) in one indexing operation.
        self.jm_index = (self.diag[:, None, None], np.arange(3)[None, :, None],
                         self.v_idx[:, None, :])
        self.v_flat = self.v_idx.reshape(-1)  # every limb's joint columns, limb by limb
        self.nb = robot.nb


_layout = PerRobot(_Layout)


class LimbKinematics:
    """Jacobians (J_b, J_m per limb) and H_b, H_bm of one configuration, from one pass of
    Pinocchio (the same quantities as kinematics.gripper_jacobians and
    momentum.momentum_matrices)."""

    def __init__(self, robot: Robot, q: np.ndarray, data):
        model = robot.model
        lay = _layout(robot)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        tmap = base_velocity_map(robot, q, data.oMi[1].rotation)  # the pass's base pose
        nb, n = robot.nb, len(lay.frames)
        jacs = np.array([pin.getFrameJacobian(model, data, f, WORLD_ALIGNED)[lay.rows]
                         for f in lay.frames])
        self.jb_all = jacs[:, :, :nb] @ tmap  # limbs x task x nb
        ag = pin.computeCentroidalMap(model, data, q)
        if nb != 6:
            ag = ag[robot.rows]
        self.hb = ag[:, :nb] @ tmap
        if lay.blocks:
            self.jm_all = jacs[:, :, nb:].reshape(n, 3, n, 3)[lay.diag, :, lay.diag]
            self.hbm_all = ag[:, nb:].reshape(nb, n, 3).transpose(1, 0, 2)
        else:
            self.jm_all = jacs[lay.jm_index]
            self.hbm_flat = ag[:, lay.v_flat]  # nb x 3 limbs: the H_bm side by side
            self.hbm_all = self.hbm_flat.reshape(nb, n, 3).transpose(1, 0, 2)  # limbs x nb x 3
        if lay.blocks:
            self.hbm_flat = ag[:, nb:]
        self.names = robot.limb_names

    # Per-limb views, for callers that want names.
    @property
    def jb(self):
        return dict(zip(self.names, self.jb_all))

    @property
    def jm(self):
        return dict(zip(self.names, self.jm_all))

    @property
    def hbm(self):
        return dict(zip(self.names, self.hbm_all))


class SwingCoupling(str, Enum):
    """How Eq. (8) counts the swing limb's momentum once the base moves (md_tick): its
    joints then move as J_sw^+ (xdot_sw - J_b,sw xdot_b), so the swing momentum itself
    depends on the base velocity. The paper's text leaves open which part of it alpha
    scales; both readings meet at alpha 0 and 1."""

    ALPHA = "alpha"  # the lab's reference: H_b' = H_b - alpha H_bm,sw J_sw^+ J_b,sw
    FULL = "full"    # H_b' = H_b - H_bm,sw J_sw^+ J_b,sw: the momentum is (1 - alpha) L_sw


def check_swing_coupling(value) -> SwingCoupling:
    return check_choice(SwingCoupling, "swing_coupling", value)


def check_alpha(alpha) -> float:
    try:
        alpha = float(alpha)
    except (TypeError, ValueError):
        raise ValueError(f"alpha must be a number in [0, 1], got {alpha!r}") from None
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], got {alpha}")
    return alpha


def _check_swing(robot: Robot, swing_limb: str, swing_velocity) -> np.ndarray:
    robot.limb(swing_limb)
    return check_vector(swing_velocity, 3, f"swing velocity of {swing_limb}")


def md_tick(robot: Robot, q: np.ndarray, swing_limb: str, swing_velocity, alpha: float,
            data=None, eps: float = DLS_EPS, lam_max: float = DLS_LAMBDA_MAX,
            swing_coupling: SwingCoupling | str = SwingCoupling.ALPHA,
            compiled: bool = True) -> Tick:
    """The momentum distribution of Eq. (5)-(8) at configuration q (see the module doc).

    swing_coupling "alpha" (the reference's H_b' = H_b - alpha H_bm,sw J_sw^+ J_b,sw): the
    total momentum is (1 - alpha) times the swing limb's actual momentum H_bm,sw phidot_sw.
    "full" (H_b' = H_b - H_bm,sw J_sw^+ J_b,sw): the total momentum is (1 - alpha) L_sw, the
    swing momentum with the base still, so alpha = 0.5 halves the alpha = 0 momentum exactly.
    Both coincide at alpha = 0 and 1.

    ``compiled``: the compiled tick (md_compiled.py) where it applies; False: the numpy
    route only (the reference it is tested against)."""
    coupling_kind = check_swing_coupling(swing_coupling)
    alpha = check_alpha(alpha)
    xdot_sw = _check_swing(robot, swing_limb, swing_velocity)
    q = robot.check_configuration(q)
    names = robot.limb_names
    k_sw = names.index(swing_limb)
    scale = alpha if coupling_kind is SwingCoupling.ALPHA else 1.0
    fast = md_tick_compiled(robot)(q, k_sw, xdot_sw, alpha, scale, eps) if compiled else None
    if fast is not None:  # every limb provably away from a singularity: J^+ = J^-1
        return Tick(fast.xdot_b, dict(zip(names, fast.joints)), _LazySigma(names, fast.jm_all))
    kin = LimbKinematics(robot, q, robot.new_data() if data is None else data)
    # One batched solve for every limb: J^+ J_b (the joints per unit base velocity) and,
    # in an extra column, J^+ xdot_sw (used for the swing limb only).
    n_l, nb = len(names), robot.nb
    inv = undamped_inverse_batch(kin.jm_all, eps)
    if inv is not None:  # every limb provably away from a singularity: J^+ = J^-1
        coupling = -(inv @ kin.jb_all)  # limbs x 3 x nb
        phid_sw0 = inv[k_sw] @ xdot_sw
        sig, damped = _LazySigma(names, kin.jm_all), False
    else:
        rhs = np.empty((n_l, 3, nb + 1))
        rhs[:, :, :nb] = kin.jb_all
        rhs[:, :, nb] = xdot_sw
        sol, s_min = damped_solve_batch(kin.jm_all, rhs, eps, lam_max)
        coupling = -sol[:, :, :nb]
        phid_sw0 = sol[k_sw, :, nb]
        sig = dict(zip(names, s_min.tolist()))
        damped = any(v < eps for v in sig.values())
    l_sw = kin.hbm_all[k_sw] @ phid_sw0
    # H_b' - sum_sup H_bm,i J_i^+ J_b,i (Eq. (8)) as one (nb x 3 limbs) @ (3 limbs x nb) product.
    hbm_w = kin.hbm_flat.copy()
    hbm_w[:, 3 * k_sw:3 * k_sw + 3] *= scale
    h_eff = kin.hb + hbm_w @ coupling.reshape(3 * n_l, nb)
    try:
        xdot_b = -alpha * np.linalg.solve(h_eff, l_sw)
    except np.linalg.LinAlgError:
        xdot_b = -alpha * np.linalg.lstsq(h_eff, l_sw, rcond=None)[0]
    joint = coupling @ xdot_b
    joint[k_sw] += phid_sw0
    return Tick(xdot_b, dict(zip(names, joint)), sig, damped)


def still_grippers(robot: Robot, q: np.ndarray, xdot_b: np.ndarray, data=None,
                   eps: float = DLS_EPS, lam_max: float = DLS_LAMBDA_MAX
                   ) -> dict[str, np.ndarray]:
    """Every limb's joint velocities that keep its gripper still while the base moves at
    xdot_b (Eq. (6) with xdot_e = 0: phidot = -J_m^+ J_b xdot_b), J_m^+ md_tick's: the
    compiled inverses where every limb is provably away from a singularity, else the damped
    pseudo-inverse. ``q`` and ``xdot_b`` are the caller's, already checked."""
    names = robot.limb_names
    fast = md_tick_compiled(robot)(q, None, np.zeros(3), 0.0, 0.0, eps)
    if fast is not None:
        return dict(zip(names, fast.coupling @ xdot_b))
    kin = LimbKinematics(robot, q, robot.new_data() if data is None else data)
    pinv = undamped_inverse_batch(kin.jm_all, eps)
    if pinv is None:  # near a singularity: the damped SVD route
        pinv, _ = damped_pinv_batch(kin.jm_all, eps, lam_max)
    joint = -pinv @ (kin.jb_all @ xdot_b)[:, :, None]
    return {name: joint[i, :, 0] for i, name in enumerate(names)}


# --- ramp_qp ---------------------------------------------------------------------------

class QpDistributor:
    """The constrained MD of ``ramp_qp``: one qpOASES QP per tick, built once per robot."""

    def __init__(self, robot: Robot, regularisation: float = 1e-12, margin: float = 0.05,
                 tau: float = 0.25):
        self.robot = robot
        self.margin, self.tau = margin, tau  # joint-limit damper: rad, s
        self.names = robot.limb_names
        self.nx = robot.nb + 3 * len(self.names)
        self.n_eq = 3 * len(self.names)
        self.m = self.n_eq + len(self.names)  # equalities, then a manipulability row per limb
        self.reg = regularisation
        self.restart()
        self.data = robot.new_data()

    def restart(self) -> None:
        """A new QP, whose first tick starts qpOASES cold. Each tick hot-starts from the
        last one its memory solved, which changes its answer by rounding: a plan restarts
        it at each phase (plan.PhasePlanner), so that a phase's ticks are its inputs' alone,
        whatever was planned before."""
        with stdout_silenced():
            self.solver = ca.conic("ramp_qp", "qpoases",
                                   {"h": ca.Sparsity.dense(self.nx, self.nx),
                                    "a": ca.Sparsity.dense(self.m, self.nx)},
                                   {"printLevel": "none", "error_on_fail": False})
            # evaluated in place (its arguments' conversions cost as much as qpOASES' work);
            # hot-started from the last tick's QP in its memory, as the function's call was
            self.qp = Buffered(self.solver, quiet_first=True)
        self._arg = {name: self.qp.args[i] for i, name in enumerate(self.solver.name_in())}

    def _cols(self, name: str) -> slice:
        k = self.names.index(name)
        return slice(self.robot.nb + 3 * k, self.robot.nb + 3 * k + 3)

    def _manip_gradient(self, q: np.ndarray, name: str, fd: float = 1e-6) -> np.ndarray:
        """d manipulability / d phi of limb ``name`` by central differences."""
        robot, chain = self.robot, self.robot.limbs[name]
        grad = np.zeros(3)
        for k in range(3):
            vals = []
            for sgn in (1.0, -1.0):
                qq = np.array(q)
                qq[chain.q_idx[k]] += sgn * fd
                pin.computeJointJacobians(robot.model, self.data, qq)
                pin.updateFramePlacements(robot.model, self.data)
                jac = pin.getFrameJacobian(robot.model, self.data, chain.frame_id, WORLD_ALIGNED)
                j_m = jac[task_rows(robot)][:, chain.v_idx]
                vals.append(float(manipulability_of(np.linalg.svd(j_m, compute_uv=False))))
            grad[k] = (vals[0] - vals[1]) / (2 * fd)
        return grad

    def tick(self, q: np.ndarray, swing_limb: str, swing_velocity, alpha: float = 1.0,
             dt: float = 0.01, manipulability_floor: float = 0.0) -> Tick:
        """Velocities that remove as much of the swing momentum (up to the fraction alpha)
        as joint limits over dt, joint speed limits and the manipulability floor allow."""
        alpha = check_alpha(alpha)
        xdot_sw = _check_swing(self.robot, swing_limb, swing_velocity)
        q = self.robot.check_configuration(q)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive, got {dt}")
        robot, nb = self.robot, self.robot.nb
        kin = LimbKinematics(robot, q, self.data)
        # Residual momentum r = M u, u = (xdot_b, phidot of every limb).
        mmat = np.zeros((nb, self.nx))
        mmat[:, :nb] = kin.hb
        a = np.zeros((self.m, self.nx))
        lba, uba = np.zeros(self.m), np.zeros(self.m)
        lbx, ubx = np.full(self.nx, -np.inf), np.full(self.nx, np.inf)
        sig = {}
        singular = np.linalg.svd(kin.jm_all, compute_uv=False)  # every limb's, one call
        for k, name in enumerate(self.names):
            chain, cols = robot.limbs[name], self._cols(name)
            mmat[:, cols] = kin.hbm_all[k] * (alpha if name == swing_limb else 1.0)
            rows = slice(3 * k, 3 * k + 3)
            a[rows, :nb], a[rows, cols] = kin.jb_all[k], kin.jm_all[k]
            if name == swing_limb:
                lba[rows] = uba[rows] = xdot_sw
            phi = q[chain.q_idx]
            # Velocity damper: a joint may close the gap to (limit - margin) at most at the
            # rate gap / tau, so the base stops pushing it towards a limit ahead of time (a
            # per-tick bound alone lets the base drive the swing leg into a limit that its
            # planned path then cannot leave); never faster than the speed limit, never
            # further once inside the margin.
            lo_m, hi_m = chain.lower + self.margin, chain.upper - self.margin
            lbx[cols] = np.minimum(np.maximum(-chain.velocity_limit, -(phi - lo_m) / self.tau), 0.0)
            ubx[cols] = np.maximum(np.minimum(chain.velocity_limit, (hi_m - phi) / self.tau), 0.0)
            if name == swing_limb:
                # The swing limb may always move as with the base still (so that no
                # distribution stays feasible), only not faster towards a limit than that.
                nominal = np.clip(np.linalg.lstsq(kin.jm_all[k], xdot_sw, rcond=None)[0],
                                  -chain.velocity_limit, chain.velocity_limit)
                lbx[cols] = np.minimum(lbx[cols], nominal)
                ubx[cols] = np.maximum(ubx[cols], nominal)
            lbx[cols] = np.maximum(lbx[cols], np.minimum((chain.lower - phi) / dt, 0.0))
            ubx[cols] = np.minimum(ubx[cols], np.maximum((chain.upper - phi) / dt, 0.0))
            s_m = singular[k]
            m_now, sig[name] = float(manipulability_of(s_m)), float(s_m[-1])
            row = self.n_eq + k
            if manipulability_floor > 0:
                a[row, cols] = dt * self._manip_gradient(q, name)
                lba[row] = min(manipulability_floor - m_now, 0.0)
            else:
                lba[row] = -np.inf
            uba[row] = np.inf
        arg = self._arg
        hess = 2.0 * (mmat.T @ mmat + self.reg * np.eye(self.nx))
        arg["h"].reshape(self.nx, self.nx)[:] = hess.T  # column-major
        arg["a"].reshape(self.nx, self.m)[:] = a.T
        arg["lba"][:], arg["uba"][:], arg["lbx"][:], arg["ubx"][:] = lba, uba, lbx, ubx
        u = self.qp()[0].copy()
        ok = not self.qp.failed and bool(np.isfinite(u).all())
        if ok:  # the equalities held (np.allclose's test, atol 1e-7)
            target = lba[:self.n_eq]
            ok = bool(np.all(np.abs(a[:self.n_eq] @ u - target)
                             <= 1e-7 + 1e-5 * np.abs(target)))
        if not ok:
            warnings.warn(f"ramp_qp: the QP of {robot.name} failed (return code "
                          f"{self.qp.buffer.ret()}); this tick keeps the base still (no "
                          "distribution)", RuntimeWarning, stacklevel=2)
            t = md_tick(robot, q, swing_limb, xdot_sw, 0.0)
            t.status = "qp_failed"
            return t
        vel = {n: u[self._cols(n)] for n in self.names}
        k_sw = self.names.index(swing_limb)
        return Tick(u[:nb], vel, sig, False, "ok", mmat @ u, kin.hbm_all[k_sw] @ vel[swing_limb])


@per_robot
def qp_distributor(robot: Robot) -> QpDistributor:
    """The robot's cached ramp_qp solver."""
    return QpDistributor(robot)
