"""Every limb's analytic inverse kinematics in one compiled call: kinematics.limbs_ik_world's
numbers for the planner's hot loop (each tick of a plan moves every limb onto its target).

The compiled function mirrors kinematics._limb_ik step by step: the base pose from q, the
target in the limb's root frame, every closed-form candidate (both yaw branches and both
elbows of HubRobo's leg; both elbows of the planar 3R limb), the candidates wrapped to
[-pi, pi), those inside the joint limits (1e-9 rad tolerance), the one nearest the limb's
joints in q (the first of equals, as Python's min), clipped to the limits. It reports per
limb whether a target was out of reach or outside the limits; those limbs go to
kinematics.limbs_ik_world, which raises the error with its message, so that the errors, too,
are the reference's. test_compiled_kinematics.py checks the two against each other.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from . import kinematics
from .cache import per_robot
from .compiled import Buffered, compile_function
from .robots import Robot
from .wholebody import base_pose

IK_OK, IK_UNREACHABLE, IK_JOINT_LIMIT = 0.0, 1.0, 2.0
_TOL = 1e-9  # rad: kinematics._limb_ik's tolerance on the joint limits


def _wrap(a):
    """kinematics._wrap_f: Python's float % is C's fmod moved into [0, 2 pi)."""
    m = ca.fmod(a + math.pi, 2.0 * math.pi)
    return ca.if_else(m < 0, m + 2.0 * math.pi, m) - math.pi


def _two_link(r, s, link_a: float, link_b: float):
    """kinematics._two_link's two solutions and whether they exist."""
    c = (r * r + s * s - link_a * link_a - link_b * link_b) / (2.0 * link_a * link_b)
    valid = ca.fabs(c) <= 1.0 + 1e-12
    tb = ca.acos(ca.fmin(1.0, ca.fmax(-1.0, c)))
    base = ca.atan2(s, r)
    sols = [(base - ca.atan2(link_b * ca.sin(t), link_a + link_b * ca.cos(t)), t)
            for t in (tb, -tb)]
    return sols, valid


def _limb(robot: Robot, limb: str, rot_b, pos_b, yaw_b, target, ref):
    """(joints, status) of one limb, as kinematics._limb_ik (world target, reference)."""
    chain, geo = robot.limbs[limb], kinematics.limb_geometry(robot, limb)
    root_r, root_p = ca.DM(geo.root.rotation), ca.DM(geo.root.translation)
    candidates = []  # (joints, exists)
    if robot.root == "free_flyer":
        local = root_r.T @ (rot_b.T @ (target - pos_b) - root_p)
        lx, ly, lz = local[0], local[1], local[2]
        yaw, rho = ca.atan2(ly, lx), ca.sqrt(lx * lx + ly * ly)  # math.hypot
        off_r, off_z = geo.offset_f
        for q1, radial in ((yaw, rho), (_wrap(yaw + math.pi), -rho)):
            sols, valid = _two_link(radial - off_r, lz - off_z, geo.l2, geo.l3)
            candidates += [((q1, ta, tb), valid) for ta, tb in sols]
    else:
        p_b = rot_b.T @ (ca.vertcat(target[0], target[1], 0) - pos_b)
        phi_b = _wrap(target[2] - yaw_b)  # kinematics.world_to_base_task
        local = root_r.T @ (ca.vertcat(p_b[0], p_b[1], 0) - root_p)
        phi = phi_b - math.atan2(geo.root.rotation[1, 0], geo.root.rotation[0, 0])
        wx, wy = local[0] - geo.l3 * ca.cos(phi), local[1] - geo.l3 * ca.sin(phi)
        sols, valid = _two_link(wx, wy, geo.l1, geo.l2)
        candidates += [((ta, tb, phi - ta - tb), valid) for ta, tb in sols]
    lo, hi = chain.lower.tolist(), chain.upper.tolist()
    best, best_cost = ca.vertcat(*candidates[0][0]), ca.inf
    any_valid, any_inside = 0, 0
    for joints, valid in candidates:
        joints = ca.vertcat(*[_wrap(j) for j in joints])
        inside = valid
        for i in range(3):
            inside = ca.logic_and(inside, ca.logic_and(joints[i] >= lo[i] - _TOL,
                                                       joints[i] <= hi[i] + _TOL))
        cost = ca.if_else(inside, ca.sumsqr(joints - ref), ca.inf)
        take = cost < best_cost  # strictly: the first of equals, as min()
        best = ca.if_else(take, joints, best)
        best_cost = ca.if_else(take, cost, best_cost)
        any_valid = ca.logic_or(any_valid, valid)
        any_inside = ca.logic_or(any_inside, inside)
    clipped = ca.fmin(ca.fmax(best, ca.DM(lo)), ca.DM(hi))
    status = ca.if_else(any_valid, ca.if_else(any_inside, IK_OK, IK_JOINT_LIMIT),
                        IK_UNREACHABLE)
    return clipped, status


def limbs_ik_function(robot: Robot) -> ca.Function:
    """(q, targets) -> (joints, status): targets and joints limbs x 3 (limb_names' order,
    row by row), status per limb (IK_OK, IK_UNREACHABLE, IK_JOINT_LIMIT)."""
    names = robot.limb_names
    q = ca.SX.sym("q", robot.model.nq)
    targets = ca.SX.sym("targets", 3, len(names))
    rot_b, pos_b, yaw_b = base_pose(robot, q)
    joints, status = [], []
    for k, limb in enumerate(names):
        ref = q[robot.limbs[limb].q_idx.tolist()]
        j, s = _limb(robot, limb, rot_b, pos_b, yaw_b, targets[:, k], ref)
        joints.append(j)
        status.append(s)
    return ca.Function(f"limbs_ik_{robot.name}", [q, targets],
                       [ca.horzcat(*joints), ca.vertcat(*status)])


class LimbsIk:
    """The robot's compiled limbs IK, evaluated in place."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.f = Buffered(compile_function(limbs_ik_function(robot), with_jacobian=False))
        self.index = {name: k for k, name in enumerate(robot.limb_names)}

    def __call__(self, q: np.ndarray, targets: dict) -> dict[str, np.ndarray]:
        """kinematics.limbs_ik_world(robot, q, targets), the same numbers and errors."""
        q_arg, t_arg = self.f.args
        t_view = t_arg.reshape(-1, 3)
        try:
            q_arg[:] = q
            for limb, target in targets.items():
                t_view[self.index[limb]] = target
        except (ValueError, TypeError):  # a wrong shape: the reference's error message
            return kinematics.limbs_ik_world(self.robot, q, targets)
        if not np.isfinite(q_arg).all():  # (a target's NaN makes its status not OK)
            return kinematics.limbs_ik_world(self.robot, q, targets)  # its error message
        joints, status = self.f()
        joints = joints.reshape(-1, 3)
        out = {}
        for limb in targets:
            k = self.index[limb]
            if status[k] != IK_OK:
                return kinematics.limbs_ik_world(self.robot, q, targets)  # raises its error
            out[limb] = joints[k].copy()
        return out


@per_robot
def limbs_ik(robot: Robot) -> LimbsIk:
    """The robot's compiled limbs IK, built (and compiled, or loaded from the disk cache)
    on first use."""
    return LimbsIk(robot)


def limbs_ik_world(robot: Robot, q: np.ndarray, targets: dict) -> dict[str, np.ndarray]:
    """kinematics.limbs_ik_world, compiled: {limb: world target} -> {limb: joints}."""
    for limb in targets:
        robot.limb(limb)  # an unknown limb: its ValueError
    return limbs_ik(robot)(q, targets)
