"""The free flyer's Lie group operations as CasADi expressions, written out as Pinocchio
computes them: q (+) dv (pin.integrate: the base by the SE(3) exponential of dv[:6] in its
own frame, quaternion product, first-order normalisation; the joints by addition), SO(3)'s
exponential (pin.exp3) and a rotation's quaternion (Eigen's, as pin.SE3ToXYZQUAT takes it).
The simulator's compiled step (ramp_sim_bridge.compiled_step) and the planner's compiled
segments (segment.py) use them; test_compiled_step.py checks integrate against
pin.integrate from 1e-9 to 2 rad, test_segment.py exp3 and the quaternion against
Pinocchio's."""
from __future__ import annotations

import casadi as ca

from .robots import Robot
from .symbolic import _skew
from .wholebody import base_pose

# below this |w h| (rad) the exponential maps' coefficients are their Taylor series (to the
# fourth order: the remainder is below 1e-17 there), above it their closed forms
SMALL_ANGLE = 1e-2


def _series(theta2, closed, terms):
    """``closed`` (a function of theta^2), or where theta is small the series sum terms[k]
    theta^(2k)."""
    series = sum(c * theta2 ** k for k, c in enumerate(terms))
    return ca.if_else(theta2 < SMALL_ANGLE ** 2, series, closed(ca.fmax(theta2, 1e-300)))


def integrate_free_flyer(robot: Robot, q, dv):
    """q (+) dv for ``robot``'s free-flyer root followed by its joints: the base by the SE(3)
    exponential of dv[:6] (its own frame), the joints by addition (pin.integrate)."""
    p, quat, joints = q[0:3], q[3:7], q[7:]
    v, w = dv[0:3], dv[3:6]
    theta2 = ca.dot(w, w)
    # SE(3)'s V(w) = I + a [w]x + b [w]x^2: a = (1 - cos t)/t^2, b = (t - sin t)/t^3
    a = _series(theta2, lambda t2: (1 - ca.cos(ca.sqrt(t2))) / t2, [1 / 2, -1 / 24, 1 / 720])
    b = _series(theta2, lambda t2: (ca.sqrt(t2) - ca.sin(ca.sqrt(t2))) / (t2 * ca.sqrt(t2)),
                [1 / 6, -1 / 120, 1 / 5040])
    wx = _skew(w)
    rot, _, _ = base_pose(robot, q)
    p_new = p + rot @ (v + a * (wx @ v) + b * (wx @ (wx @ v)))
    # exp3 as a quaternion: (sin(t/2)/t w, cos(t/2)), then quat * that
    s = _series(theta2, lambda t2: ca.sin(ca.sqrt(t2) / 2) / ca.sqrt(t2),
                [1 / 2, -1 / 48, 1 / 3840])
    c = _series(theta2, lambda t2: ca.cos(ca.sqrt(t2) / 2), [1, -1 / 8, 1 / 384])
    dq = ca.vertcat(s * w, c)
    x1, y1, z1, w1 = quat[0], quat[1], quat[2], quat[3]
    x2, y2, z2, w2 = dq[0], dq[1], dq[2], dq[3]
    prod = ca.vertcat(w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                      w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                      w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                      w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)
    prod = prod * (3 - ca.dot(prod, prod)) / 2  # Pinocchio's firstOrderNormalize
    return ca.vertcat(p_new, prod, joints + dv[6:])


def exp3(w):
    """pin.exp3(w): the rotation by |w| about w (Rodrigues' formula, its series near 0)."""
    theta2 = ca.dot(w, w)
    a = _series(theta2, lambda t2: ca.sin(ca.sqrt(t2)) / ca.sqrt(t2), [1, -1 / 6, 1 / 120])
    b = _series(theta2, lambda t2: (1 - ca.cos(ca.sqrt(t2))) / t2, [1 / 2, -1 / 24, 1 / 720])
    wx = _skew(w)
    return ca.DM.eye(3) + a * wx + b * (wx @ wx)


def quaternion(rot):
    """(x, y, z, w) of the rotation matrix ``rot`` as Eigen's Quaternion(Matrix3) computes it
    on its branch of a positive trace (rotations below 120 degrees), and whether the trace
    is positive (elsewhere Eigen takes another branch: the caller's numbers are not its)."""
    trace = rot[0, 0] + rot[1, 1] + rot[2, 2]
    t = ca.sqrt(ca.fmax(trace, 0.0) + 1.0)
    f = 0.5 / t
    return (ca.vertcat((rot[2, 1] - rot[1, 2]) * f, (rot[0, 2] - rot[2, 0]) * f,
                       (rot[1, 0] - rot[0, 1]) * f, 0.5 * t), trace > 0)
