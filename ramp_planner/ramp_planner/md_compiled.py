"""The momentum distribution tick of Eq. (5)-(8) (distribution.md_tick's undamped route)
compiled to C: one call from q to the base and joint velocities, for the planner's hot loop.

distribution.md_tick decides with it: where every limb is provably away from a singularity
(the Frobenius bound of distribution.undamped_inverse_batch: ||J_m^-1||_F eps <= 1 for every
limb) and the result is finite, the compiled numbers are the tick; otherwise md_tick takes its
numpy route (damped pseudo-inverses, a least-squares base solve). The expressions are
wholebody.py's; the 3 x 3 inverses are adjugates over the determinant, the base solve
CasADi's symbolic QR. test_compiled_kinematics.py checks the tick against the numpy route.
"""
from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from .cache import per_robot
from .compiled import Buffered, compile_function
from .robots import Robot
from .wholebody import WholeBody


def _inverse3(m):
    """The inverse of a 3 x 3 SX matrix by its adjugate."""
    cof = ca.SX(3, 3)
    for i in range(3):
        for j in range(3):
            r = [k for k in range(3) if k != i]
            c = [k for k in range(3) if k != j]
            minor = m[r[0], c[0]] * m[r[1], c[1]] - m[r[0], c[1]] * m[r[1], c[0]]
            cof[i, j] = minor if (i + j) % 2 == 0 else -minor
    det = m[0, 0] * cof[0, 0] + m[0, 1] * cof[0, 1] + m[0, 2] * cof[0, 2]
    return cof.T / det


def md_tick_function(robot: Robot) -> ca.Function:
    """(q, xdot_sw, swing one-hot, alpha, swing scale, eps) -> (xdot_b, joints, jm,
    coupling, bound): md_tick's undamped route. ``swing scale``: the factor of the swing
    limb's H_bm in H_b' (alpha for SwingCoupling.ALPHA, 1 for FULL); joints 3 x limbs;
    jm every limb's J_m stacked (3 limbs x 3); coupling -J_m^-1 J_b stacked (3 limbs x nb);
    bound: max over the limbs of ||J_m^-1||_F eps (<= 1: the inverses are md_tick's)."""
    wb = WholeBody(robot)
    n, nb = len(robot.limb_names), robot.nb
    xdot_sw = ca.SX.sym("xdot_sw", 3)
    sel = ca.SX.sym("swing", n)
    alpha, scale, eps = ca.SX.sym("alpha"), ca.SX.sym("scale"), ca.SX.sym("eps")
    invs = [_inverse3(jm) for jm in wb.jm]
    bound = ca.mmax(ca.vertcat(*[ca.sqrt(ca.sumsqr(inv)) for inv in invs])) * eps
    coupling = [-(inv @ jb) for inv, jb in zip(invs, wb.jb)]
    phid_sw0 = sum(sel[k] * (invs[k] @ xdot_sw) for k in range(n))
    l_sw = sum(sel[k] * wb.hbm[k] for k in range(n)) @ phid_sw0
    h_eff = wb.hb + sum((1 + sel[k] * (scale - 1)) * (wb.hbm[k] @ coupling[k])
                        for k in range(n))
    xdot_b = -alpha * ca.solve(h_eff, l_sw)
    joints = ca.horzcat(*[coupling[k] @ xdot_b + sel[k] * phid_sw0 for k in range(n)])
    return ca.Function(f"md_tick_{robot.name}", [wb.q, xdot_sw, sel, alpha, scale, eps],
                       [xdot_b, joints, ca.vertcat(*wb.jm), ca.vertcat(*coupling), bound])


class CompiledTick(NamedTuple):
    """The compiled tick's numbers (copies): xdot_b (nb), joints (limbs x 3), jm_all (limbs
    x 3 x 3), coupling (limbs x 3 x nb: -J_m^-1 J_b)."""

    xdot_b: np.ndarray
    joints: np.ndarray
    jm_all: np.ndarray
    coupling: np.ndarray


class MdTick:
    """The robot's compiled MD tick, evaluated in place."""

    def __init__(self, robot: Robot):
        self.n, self.nb = len(robot.limb_names), robot.nb
        self.f = Buffered(compile_function(md_tick_function(robot), with_jacobian=False))

    def __call__(self, q: np.ndarray, k_sw: int | None, xdot_sw: np.ndarray, alpha: float,
                 scale: float, eps: float) -> CompiledTick | None:
        """The tick with limb ``k_sw`` swinging (None: none, alpha irrelevant), or None where
        md_tick must take its numpy route (a limb near a singularity, a result not finite)."""
        q_a, sw_a, sel_a, alpha_a, scale_a, eps_a = self.f.args
        q_a[:] = q
        sw_a[:] = xdot_sw
        sel_a[:] = 0.0
        if k_sw is not None:
            sel_a[k_sw] = 1.0
        alpha_a[0], scale_a[0], eps_a[0] = alpha, scale, eps
        xdot_b, joints, jm, coupling, bound = self.f()
        if not (bound[0] <= 1.0 and np.isfinite(xdot_b).all() and np.isfinite(joints).all()):
            return None  # (a NaN bound fails the test too)
        n, nb = self.n, self.nb
        # CasADi's flat results are column-major: (3 n x c) -> n blocks of (3 x c)
        return CompiledTick(xdot_b.copy(), joints.reshape(n, 3).copy(),
                            jm.reshape(3, n, 3).transpose(1, 2, 0).copy(),
                            coupling.reshape(nb, n, 3).transpose(1, 2, 0).copy())


@per_robot
def md_tick_compiled(robot: Robot) -> MdTick:
    """The robot's compiled MD tick, built (compiled, or loaded from the disk cache) on
    first use."""
    return MdTick(robot)
