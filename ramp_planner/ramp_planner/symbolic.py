"""CasADi expressions of one limb's kinematics and swing momentum, built from the Pinocchio
model's numbers (joint placements, axes, body inertias), for exact derivatives in LRST.

The `pin` wheel has no CasADi bindings, so this is a small generic forward-kinematics and
momentum routine over the limb's three-joint chain; test/test_symbolic.py checks it against
Pinocchio to 1e-9. With the base held still, the limb's contribution to the centroidal
momentum of Eq. (1) is L_sw = H_bm,sw phidot: linear sum m_i v_i, angular
sum (I_i w_i + m_i (c_i - c_G) x v_i) about the system CoM c_G (world axes, robot.rows).
The analytic IK mirrors kinematics.limb_ik on ONE branch, the one the reference configuration
(default: the stance) lies on, picked numerically once.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from . import kinematics
from .cache import per_robot
from .robots import Robot


def _skew(a):
    return ca.vertcat(ca.horzcat(0, -a[2], a[1]), ca.horzcat(a[2], 0, -a[0]),
                      ca.horzcat(-a[1], a[0], 0))


def _rot(axis: np.ndarray, angle):
    """Rodrigues: rotation by ``angle`` about the unit ``axis``."""
    k = ca.DM(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def _joint_axis(robot: Robot, joint_id: int) -> np.ndarray:
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, pin.neutral(robot.model))
    axis = np.array(data.joints[joint_id].S).reshape(6)[3:]
    return axis / np.linalg.norm(axis)


@per_robot
def _scratch_data(robot: Robot) -> pin.Data:
    """A Pinocchio data for this module's one-off passes (creating one costs more than the
    pass; the planner is single-threaded)."""
    return robot.new_data()


def rest_mass_moment(robot: Robot, q: np.ndarray, limb: str) -> np.ndarray:
    """sum m_i c_i (world) over every body NOT in ``limb`` at configuration q: the part of
    the system CoM that stays put while only that limb moves."""
    q = robot.check_configuration(q)
    data = _scratch_data(robot)
    pin.forwardKinematics(robot.model, data, q)
    total = np.zeros(3)
    limb_ids = set(robot.limbs[limb].joint_ids)
    for j in range(1, robot.model.njoints):
        if j not in limb_ids:
            inertia = robot.model.inertias[j]
            total += inertia.mass * data.oMi[j].act(inertia.lever)
    return total


def base_pose(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R_b, p_b) of the base in the world, numeric."""
    m = robot.base_placement(q)
    return np.array(m.rotation), np.array(m.translation)


class SymbolicLimb:
    """Forward kinematics, analytic IK (one branch) and swing momentum of one limb as CasADi
    SX expressions of the base pose (R_b, p_b), the rest-of-robot mass moment and the joints."""

    def __init__(self, robot: Robot, limb: str, q_ref: np.ndarray | None = None):
        chain = robot.limb(limb)
        self.robot, self.limb = robot, limb
        model = robot.model
        self.placements = [model.jointPlacements[j] for j in chain.joint_ids]
        self.axes = [_joint_axis(robot, j) for j in chain.joint_ids]
        self.inertias = [model.inertias[j] for j in chain.joint_ids]
        self.gripper = model.frames[chain.frame_id].placement
        self.total_mass = float(sum(i.mass for i in model.inertias[1:]))
        self.geo = kinematics.limb_geometry(robot, limb)
        self.planar = robot.root != "free_flyer"
        self._pick_branch(chain.stance if q_ref is None else np.asarray(q_ref, dtype=float))

    # --- forward kinematics -------------------------------------------------------------
    def chain(self, rot_b, pos_b, phi):
        """World (R, p) of each limb joint frame after its rotation, and of the gripper."""
        rot, pos, out = rot_b, pos_b, []
        for placement, axis, k in zip(self.placements, self.axes, range(3)):
            pos = pos + rot @ ca.DM(placement.translation)
            rot = rot @ ca.DM(placement.rotation) @ _rot(axis, phi[k])
            out.append((rot, pos))
        g_pos = pos + rot @ ca.DM(self.gripper.translation)
        g_rot = rot @ ca.DM(self.gripper.rotation)
        return out, (g_rot, g_pos)

    def task(self, rot_b, pos_b, phi):
        """Gripper task coordinates in the world: (x, y, z), or (x, y, phi) in the plane."""
        _, (g_rot, g_pos) = self.chain(rot_b, pos_b, phi)
        if not self.planar:
            return g_pos
        return ca.vertcat(g_pos[0], g_pos[1], ca.atan2(g_rot[1, 0], g_rot[0, 0]))

    # --- momentum -----------------------------------------------------------------------
    def momentum(self, rot_b, pos_b, rest, phi, phidot):
        """L_sw = H_bm,sw phidot (centroidal, world axes, robot.rows) with the base still."""
        frames, _ = self.chain(rot_b, pos_b, phi)
        coms = [p + r @ ca.DM(i.lever) for (r, p), i in zip(frames, self.inertias)]
        masses = [i.mass for i in self.inertias]
        c_g = (rest + sum(m * c for m, c in zip(masses, coms))) / self.total_mass
        lin, ang, omega = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(3)
        for k, ((r, _), c, m, inertia) in enumerate(zip(frames, coms, masses, self.inertias)):
            omega = omega + r @ ca.DM(self.axes[k]) * phidot[k]
            v = ca.jtimes(c, phi, phidot)
            lin = lin + m * v
            ang = ang + r @ ca.DM(inertia.inertia) @ r.T @ omega + m * ca.cross(c - c_g, v)
        return ca.vertcat(lin, ang)[list(self.robot.rows)]

    # --- inverse kinematics (one branch) ------------------------------------------------
    def _ik_raw(self, rot_b, pos_b, target, branch):
        """(phi, c) on ``branch`` before the 2 pi offsets; c the cosine of the two-link
        problem's elbow angle, in [-1, 1] when the target is reachable."""
        geo = self.geo
        root_r, root_p = ca.DM(geo.root.rotation), ca.DM(geo.root.translation)
        if not self.planar:
            local = root_r.T @ (rot_b.T @ (target - pos_b) - root_p)
            flip, knee = branch
            sign = -1.0 if flip else 1.0
            q1 = ca.atan2(sign * local[1], sign * local[0])
            radial = sign * ca.sqrt(local[0] ** 2 + local[1] ** 2)
            r, s = radial - geo.offset[0], local[2] - geo.offset[1]
            link_a, link_b = geo.l2, geo.l3
        else:
            (knee,) = branch
            p3 = ca.vertcat(target[0], target[1], 0)
            local = root_r.T @ (rot_b.T @ (p3 - pos_b) - root_p)
            yaw_b = ca.atan2(rot_b[1, 0], rot_b[0, 0])
            phi = target[2] - yaw_b - float(np.arctan2(geo.root.rotation[1, 0],
                                                       geo.root.rotation[0, 0]))
            phi = ca.atan2(ca.sin(phi), ca.cos(phi))  # wrapped, as world_to_base_task does
            r = local[0] - geo.l3 * ca.cos(phi)
            s = local[1] - geo.l3 * ca.sin(phi)
            link_a, link_b = geo.l1, geo.l2
        c = (r * r + s * s - link_a * link_a - link_b * link_b) / (2.0 * link_a * link_b)
        # Clamped so that a trial point out of reach gives finite numbers; callers bound c.
        tb = knee * ca.acos(ca.fmin(ca.fmax(c, -1.0), 1.0))
        ta = ca.atan2(s, r) - ca.atan2(link_b * ca.sin(tb), link_a + link_b * ca.cos(tb))
        if not self.planar:
            return ca.vertcat(q1, ta, tb), c
        return ca.vertcat(ta, tb, phi - ta - tb), c

    def _pick_branch(self, q_ref: np.ndarray) -> None:
        robot, chain = self.robot, self.robot.limbs[self.limb]
        q = robot.set_joint_positions(robot.stance_q(), self.limb, q_ref)
        rot_b, pos_b = base_pose(robot, q)
        target = kinematics.gripper_tasks(robot, q)[self.limb]
        ref = kinematics.limb_ik_world(robot, q, self.limb, target, q_ref)  # limb_ik's own choice
        branches = [(f, k) for f in (False, True) for k in (1.0, -1.0)] if not self.planar \
            else [(1.0,), (-1.0,)]
        x = ca.SX.sym("x", 3)
        best = None
        for br in branches:
            phi, _ = self._ik_raw(ca.DM(rot_b), ca.DM(pos_b), x, br)
            val = np.array(ca.Function("ik", [x], [phi])(target)).reshape(-1)
            offset = 2 * np.pi * np.round((ref - val) / (2 * np.pi))
            err = np.linalg.norm(val + offset - ref)
            if best is None or err < best[0]:
                best = (err, br, offset)
        if best[0] > 1e-6:
            raise ValueError(f"{robot.name} limb {self.limb!r}: no IK branch reproduces the "
                             f"reference joints {np.round(ref, 4).tolist()}")
        _, self.branch, self.offset = best
        self.lower, self.upper = chain.lower, chain.upper

    def ik(self, rot_b, pos_b, target):
        """(phi, c): joint angles on the reference branch for a world task target, and the
        elbow cosine c (the target is reachable iff -1 <= c <= 1; beyond, phi is that of
        the nearest reachable elbow angle)."""
        phi, c = self._ik_raw(rot_b, pos_b, target, self.branch)
        return phi + ca.DM(self.offset), c
