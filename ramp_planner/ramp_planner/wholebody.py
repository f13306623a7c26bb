"""CasADi expressions of the whole robot at a configuration q: each gripper's task
coordinates, the Jacobians J_b, J_m of Eq. (6) and the momentum matrices H_b, H_bm of Eq. (1),
built from the Pinocchio model's numbers (symbolic.SymbolicLimb's chains), for compiled
per-tick code (md_compiled.py). test_compiled_kinematics.py checks them against Pinocchio's
computeJointJacobians and computeCentroidalMap (distribution.LimbKinematics).

The base velocity xdot_b is the base origin's linear velocity and the base angular velocity
in world axes (kinematics.py); its Jacobians are those of a first-order base displacement
(dp, dtheta): p -> p + dp, R -> (I + [dtheta]x) R, taken at zero.
"""
from __future__ import annotations

import casadi as ca

from .robots import Robot
from .symbolic import SymbolicLimb, _skew


def base_pose(robot: Robot, q):
    """robot.base_placement as SX: (R_b, p_b, yaw or None). Eigen's quaternion-to-matrix
    formula (it assumes a unit quaternion, as pin.XYZQUATToSE3 does), or the planar base's
    yaw from (cos, sin)."""
    if robot.root == "free_flyer":
        x, y, z, w = q[3], q[4], q[5], q[6]
        tx, ty, tz = 2 * x, 2 * y, 2 * z
        twx, twy, twz = tx * w, ty * w, tz * w
        txx, txy, txz = tx * x, ty * x, tz * x
        tyy, tyz, tzz = ty * y, tz * y, tz * z
        rot = ca.vertcat(ca.horzcat(1 - (tyy + tzz), txy - twz, txz + twy),
                         ca.horzcat(txy + twz, 1 - (txx + tzz), tyz - twx),
                         ca.horzcat(txz - twy, tyz + twx, 1 - (txx + tyy)))
        return rot, q[0:3], None
    yaw = ca.atan2(q[3], q[2])
    c, s = ca.cos(yaw), ca.sin(yaw)
    rot = ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
    return rot, ca.vertcat(q[0], q[1], 0), yaw


class WholeBody:
    """SX expressions of q (``self.q``): per limb (robot.limb_names' order) ``jb`` (task x
    nb), ``jm`` (task x 3); ``hb`` (nb x nb), ``hbm`` (nb x 3 per limb), in robot.rows."""

    def __init__(self, robot: Robot):
        self.robot = robot
        model = robot.model
        self.q = q = ca.SX.sym("q", model.nq)
        rot_b, pos_b, _ = base_pose(robot, q)
        # a first-order base displacement (world axes; the plane's rows vx, vy, wz of the
        # six) and the base velocity
        rows = [int(r) for r in robot.rows]
        d_used = ca.SX.sym("d", robot.nb)
        disp = ca.vertcat(*[d_used[rows.index(i)] if i in rows else 0 for i in range(6)])
        rot = (ca.SX.eye(3) + _skew(disp[3:])) @ rot_b
        pos = pos_b + disp[:3]
        xdot_b = ca.SX.sym("xdot_b", robot.nb)
        omega_b = ca.vertcat(*[xdot_b[rows.index(i)] if i in rows else 0 for i in range(3, 6)])
        phis, phidots = [], []
        masses, coms, inertias, omegas = [], [], [], []
        base_inertia = model.inertias[1]  # the root joint's body: the base, fixed links merged
        masses.append(base_inertia.mass)
        coms.append(pos + rot @ ca.DM(base_inertia.lever))
        inertias.append(rot @ ca.DM(base_inertia.inertia) @ rot.T)
        omegas.append(omega_b)
        self.jb, self.jm, tasks = [], [], []
        for limb in robot.limb_names:
            chain = robot.limbs[limb]
            sym = SymbolicLimb(robot, limb)
            phi = q[chain.q_idx.tolist()]
            phidot = ca.SX.sym(f"phidot_{limb}", 3)
            phis.append(phi)
            phidots.append(phidot)
            frames, _ = sym.chain(rot, pos, phi)
            task = sym.task(rot, pos, phi)
            tasks.append(task)
            self.jb.append(ca.substitute(ca.jacobian(task, d_used), d_used, 0))
            self.jm.append(ca.substitute(ca.jacobian(task, phi), d_used, 0))
            omega = omega_b
            for (r, p), axis, inertia, k in zip(frames, sym.axes, sym.inertias, range(3)):
                omega = omega + r @ ca.DM(axis) * phidot[k]
                masses.append(inertia.mass)
                coms.append(p + r @ ca.DM(inertia.lever))
                inertias.append(r @ ca.DM(inertia.inertia) @ r.T)
                omegas.append(omega)
        # velocities of the CoMs: d/dt along u = (xdot_b, phidot), the base displacement's
        # rate being xdot_b
        u = ca.vertcat(xdot_b, *phidots)
        coords = ca.vertcat(d_used, *phis)
        total = float(sum(masses))
        c_g = sum(m * c for m, c in zip(masses, coms)) / total
        lin, ang = ca.SX.zeros(3), ca.SX.zeros(3)
        for m, c, inertia, omega in zip(masses, coms, inertias, omegas):
            v = ca.jtimes(c, coords, u)
            lin = lin + m * v
            ang = ang + inertia @ omega + m * ca.cross(c - c_g, v)
        h = ca.vertcat(lin, ang)[rows]
        h_all = ca.substitute(ca.jacobian(h, u), d_used, 0)  # h is linear in u
        nb = robot.nb
        self.hb = h_all[:, :nb]
        self.hbm = [h_all[:, nb + 3 * k:nb + 3 * k + 3] for k in range(len(robot.limb_names))]
        self.tasks = [ca.substitute(t, d_used, 0) for t in tasks]
        # Pinocchio's velocity v: the base's in its own frame, then the joints
        self.v = ca.SX.sym("v", model.nv)
        if robot.root == "free_flyer":
            xdot_b_of_v = ca.vertcat(rot_b @ self.v[0:3], rot_b @ self.v[3:6])
        else:
            xdot_b_of_v = ca.vertcat(rot_b[:2, :2] @ self.v[0:2], self.v[2])
        self.momentum = self.hb @ xdot_b_of_v + sum(
            hbm @ self.v[robot.limbs[limb].v_idx.tolist()]
            for hbm, limb in zip(self.hbm, robot.limb_names))

    def state_function(self) -> ca.Function:
        """(q, v) -> (L, tasks, jm): the centroidal momentum of Eq. (1) (robot.rows),
        every gripper's task coordinates (3 x limbs) and J_m (limbs stacked along the
        rows)."""
        return ca.Function(f"plan_state_{self.robot.name}", [self.q, self.v],
                           [self.momentum, ca.horzcat(*self.tasks), ca.vertcat(*self.jm)])

    def function(self) -> ca.Function:
        """q -> (jb, jm, hb, hbm), limbs stacked along the rows of jb, jm and the columns of
        hbm (LimbKinematics's jb_all, jm_all, hb and hbm_flat)."""
        return ca.Function(f"wholebody_{self.robot.name}", [self.q],
                           [ca.vertcat(*self.jb), ca.vertcat(*self.jm), self.hb,
                            ca.horzcat(*self.hbm)])

