"""Free-floating multibody dynamics: Pinocchio's ABA under joint torques, gravity and
external forces at the gripper frames, integrated by symplectic (semi-implicit) Euler on the
configuration manifold:

    a = ABA(q, v, tau, fext);   v' = v + dt a;   q' = q (+) dt v'     (pin.integrate)

Symplectic Euler keeps the energy of the stiff contact springs bounded (no drift) for
dt * sqrt(k / m_eff) well below 2 (``simulator`` refuses a rate that does not ensure it).
Without gravity the gripper forces sum to the rate of change of the robot's momentum, the L
of the paper's eq. (1) (eq:momentum) whose variation its planner keeps low. An optional
joint damping D given to ``step`` is treated implicitly, a = (M + dt D)^-1 M a_explicit, so
that a stiff velocity servo stays stable.

Besides the grippers, a few more frames (``extra_frames``: the knees a ground contact watches)
are gathered with them each step, and a force at any of these points can be added to its
body for one step (``add_point_forces``): into Pinocchio's fext, only while it touches.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
# bound names for what runs every physics step (no module attribute look-ups)
from numpy import add, matmul, multiply
from pinocchio import aba, framesForwardKinematics, integrate
from ramp_planner.robots import Robot

WORLD = pin.Convention.WORLD  # ABA in world axes: faster here, the same result to rounding


def _placement_rows(placements, count: int) -> np.ndarray | None:
    """A read-only (count, 12) view of Pinocchio's SE3 vector ``placements`` (data.oMf),
    rows [rotation column-major, translation], if its storage is laid out so (checked for
    every element by address and strides); else None."""
    def address(a: np.ndarray) -> int:
        return a.__array_interface__["data"][0]
    first = placements[0].rotation
    base, row = address(first), 12 * first.itemsize
    for k in range(count):
        m = placements[k]
        if (address(m.rotation) != base + k * row or m.rotation.strides != (8, 24)
                or address(m.translation) != base + k * row + 9 * first.itemsize
                or m.translation.strides != (8,) or m.rotation.dtype != np.float64):
            return None
    return np.lib.stride_tricks.as_strided(first, shape=(count, 12), strides=(row, 8),
                                           writeable=False)


class FloatingDynamics:
    """State (q, v) of a robot and one integration step; gripper kinematics for the contacts.

    ``P`` (n x 3) and ``R`` (n x 3 x 3) are the gripper frames' world placements after
    ``update_kinematics``; ``set_gripper_wrenches`` takes world forces (and moments) at the
    gripper points and turns them into Pinocchio's joint-local external forces. The joints
    are one block after the base: rows ``q_joints`` of q, ``v_joints`` of v.

    ``rows`` (n + m, 12) holds the placements of the grippers then of the ``extra_frames``
    (m of them), each row [rotation column-major, translation], after ``update_kinematics``:
    the contact points ``point_frames``, on the bodies of ``point_joints``.
    """

    def __init__(self, robot: Robot, q: np.ndarray, gravity: float, extra_frames=()):
        self.robot = robot
        self.model = robot.model.copy()
        # gravity in m/s^2 along world -z; the planar root ignores it (it acts out of plane)
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -float(gravity), 0.0, 0.0, 0.0]))
        self.data = self.model.createData()
        self.q = robot.check_configuration(q).copy()
        nq, nv, n_joints = self.model.nq, self.model.nv, len(robot.joint_names)
        self.q_joints, self.v_joints = slice(nq - n_joints, nq), slice(nv - n_joints, nv)
        idx = [self.model.joints[j].idx_v for j in range(2, self.model.njoints)]
        if idx != list(range(nv - n_joints, nv)):
            raise ValueError(f"{robot.name}: joints are not one block after the base")
        # v is row 1 of a (2, nv) buffer: joint_state() is then one (2, n) view, positions
        # (copied in) over velocities (v itself), for a controller's single product
        self._qv = np.zeros((2, nv))
        self.v = self._qv[1]
        self._joint_state = self._qv[:, self.v_joints]
        self._joint_q = self._joint_state[0]
        limbs = list(robot.limbs.values())
        self.frame_ids = [lb.frame_id for lb in limbs]
        self.joint_ids = [self.model.frames[f].parentJoint for f in self.frame_ids]
        self.point_frames = self.frame_ids + [int(f) for f in extra_frames]
        self.point_joints = [self.model.frames[f].parentJoint for f in self.point_frames]
        n, m = len(limbs), len(self.point_frames)
        # data.oMf[f].translation / .rotation are views of Pinocchio's own storage, so each
        # update shows in them. Where that storage is one array of rows [rotation
        # column-major, translation], one take() per step gathers the grippers' rows (and P
        # is copied out, contiguous for the force law's products); else they are copied
        # frame by frame.
        self.P = np.zeros((n, 3))
        self.rows = np.zeros((m, 12))
        self.R = self.rows[:n, :9].reshape(n, 3, 3).transpose(0, 2, 1)
        self._translations = self.rows[:n, 9:]
        self._frame_ids = np.array(self.point_frames)
        self._frames = _placement_rows(self.data.oMf, self.model.nframes)
        self._oMf = [self.data.oMf[f] for f in self.point_frames]  # keeps the views' owners
        self._copies = [(self.rows[i], placement) for i, placement in enumerate(self._oMf)]
        # fext[j] is the force on joint j's body in joint j's frame; write through views.
        self.fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self.fext.append(pin.Force.Zero())
        self._fext_views = [self.fext[j].vector for j in self.joint_ids]
        self._point_views = [self.fext[j].vector for j in self.point_joints]
        self._pushed: list[np.ndarray] = []  # fext rows that point forces were added to
        # A frame-local force f at the frame origin is, in its joint's frame, the 6-vector
        # [jRf f; t x (jRf f)] = f @ self._local[i] (t, jRf: the frame's joint placement).
        self._local = np.zeros((n, 3, 6))
        for i, f in enumerate(self.frame_ids):
            placement = self.model.frames[f].placement
            self._local[i, :, :3] = placement.rotation.T
            self._local[i, :, 3:] = (pin.skew(placement.translation) @ placement.rotation).T
        self._wrench_local = np.zeros((n, 1, 6))
        self._fext_rows = [(view, self._wrench_local[i, 0])
                           for i, view in enumerate(self._fext_views)]
        self._rf = np.zeros((n, 1, 3))
        self._damping = np.zeros(nv)  # diagonal D: zero on the base rows
        self._dv = np.zeros(nv)
        self._forces_rows = (None, None)  # the last F given, and its (n, 1, 3) view

    def update_kinematics(self) -> None:
        """Gripper placements of the current q into P and R, every contact point's into
        ``rows``."""
        framesForwardKinematics(self.model, self.data, self.q)
        if self._frames is not None:
            self._frames.take(self._frame_ids, 0, self.rows, "clip")
        else:
            for row, placement in self._copies:
                row[:9] = placement.rotation.ravel(order="F")
                row[9:] = placement.translation
        self.P[:] = self._translations

    def joint_state(self) -> np.ndarray:
        """Joint positions (row 0) and velocities (row 1) of the current state, (2, n); row 1
        is a view of v, row 0 a copy refreshed by each call."""
        self._joint_q[:] = self.q[self.q_joints]
        return self._joint_state

    def gripper_velocities(self) -> np.ndarray:
        """World (LOCAL_WORLD_ALIGNED) twists of the grippers at (q, v), n x 6 (slow path)."""
        pin.forwardKinematics(self.model, self.data, self.q, self.v)
        return np.array([pin.getFrameVelocity(self.model, self.data, f,
                                              pin.LOCAL_WORLD_ALIGNED).vector
                         for f in self.frame_ids])

    def set_gripper_wrenches(self, F: np.ndarray, M: np.ndarray | None = None) -> None:
        """External forces F (n x 3, world) at the gripper points, moments M (world, about
        the points) if given; R must be current (update_kinematics)."""
        if self._pushed:  # the last step's point forces are spent
            for view in self._pushed:
                view[:] = 0.0
            self._pushed.clear()
        W = self._wrench_local
        source, rows = self._forces_rows
        if F is not source:  # (the caller passes the same array every step)
            rows = F[:, None, :]
            self._forces_rows = F, rows
        matmul(matmul(rows, self.R, out=self._rf), self._local, out=W)
        if M is not None:
            # a pure moment: rotate to the frame, then to the joint (same for every point)
            ml = np.einsum("nji,nj->ni", self.R, M)
            W[:, 0, 3:] += np.einsum("nij,nj->ni", self._local[:, :, :3].transpose(0, 2, 1), ml)
        for view, row in self._fext_rows:
            view[:] = row

    def point_velocities(self, index) -> np.ndarray:
        """World velocities (k, 3) of the contact points ``index`` (rows of ``rows``) at
        (q, v): what a contact's damper needs, only while it touches."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, self.q, self.v)
        return np.array([pin.getFrameVelocity(model, data, self.point_frames[i],
                                              pin.LOCAL_WORLD_ALIGNED).linear for i in index])

    def add_point_forces(self, index, points: np.ndarray, forces: np.ndarray) -> None:
        """Add world forces (k, 3) at world points (k, 3) to the bodies of the contact points
        ``index`` for this step (after ``set_gripper_wrenches``, which clears them at the
        next): in joint j's frame (rotation R, origin o) a force f at p is the force R^T f
        with the moment (R^T (p - o)) x R^T f."""
        for i, p, f in zip(index, points, forces):
            placement = self.data.oMi[self.point_joints[i]]
            rt = placement.rotation.T
            fx, fy, fz = (rt @ f).tolist()
            rx, ry, rz = (rt @ (p - placement.translation)).tolist()
            view = self._point_views[i]
            view += (fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx)
            self._pushed.append(view)

    def step(self, tau: np.ndarray, dt: float,
             joint_damping: np.ndarray | None = None) -> np.ndarray:
        """One symplectic Euler step under joint torques tau (nv, zero on the base rows); a
        joint damping (n, the joint rows of D) is integrated implicitly."""
        model, q, v, dv = self.model, self.q, self.v, self._dv
        a = aba(model, self.data, q, v, tau, self.fext, WORLD)
        if joint_damping is not None:
            self._damping[self.v_joints] = joint_damping
            M = pin.crba(model, self.data, q)
            M = np.triu(M) + np.triu(M, 1).T
            a = np.linalg.solve(M + dt * np.diag(self._damping), M @ a)
        multiply(a, dt, out=dv)
        add(v, dv, out=v)
        multiply(v, dt, out=dv)
        self.q = integrate(model, q, dv)
        return a

    # --- observables (slow path: tests, publishing) ----------------------------------------
    def kinetic_energy(self) -> float:
        return float(pin.computeKineticEnergy(self.model, self.data, self.q, self.v))

    def potential_energy(self) -> float:
        return float(pin.computePotentialEnergy(self.model, self.data, self.q))

    def momentum(self) -> np.ndarray:
        """Centroidal momentum (linear; angular about the CoM), world axes, 6 rows."""
        return pin.computeCentroidalMomentum(self.model, self.data, self.q,
                                             self.v).vector.copy()
