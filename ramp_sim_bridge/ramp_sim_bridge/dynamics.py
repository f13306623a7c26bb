"""Free-floating multibody dynamics: Pinocchio's ABA under joint torques, gravity and
external forces at the gripper frames, integrated by symplectic (semi-implicit) Euler on the
configuration manifold:

    a = ABA(q, v, tau, fext);   v' = v + dt a;   q' = q (+) dt v'     (pin.integrate)

Symplectic Euler keeps the energy of the stiff contact springs bounded (no drift) for
dt * sqrt(k / m_eff) well below 2, which the 1 kHz default satisfies with the paper's 4000
N/m. An optional implicit joint damping (``implicit_damping``) treats a stiff velocity servo
implicitly, a = (M + dt D)^-1 M a_explicit, so that a high velocity gain stays stable.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
from ramp_planner.robots import Robot


class FloatingDynamics:
    """State (q, v) of a robot and one integration step; gripper kinematics for the contacts.

    ``P`` (n x 3) and ``R`` (n x 3 x 3) are views of the gripper frames' world placements
    after ``update_kinematics``; ``set_gripper_wrenches`` takes world forces (and moments)
    at the gripper points and turns them into Pinocchio's joint-local external forces.
    """

    def __init__(self, robot: Robot, q: np.ndarray, gravity: float):
        self.robot = robot
        self.model = robot.model.copy()
        # gravity in m/s^2 along world -z; the planar root ignores it (it acts out of plane)
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -float(gravity), 0.0, 0.0, 0.0]))
        self.data = self.model.createData()
        self.q = robot.check_configuration(q).copy()
        self.v = np.zeros(self.model.nv)
        limbs = list(robot.limbs.values())
        self.frame_ids = [lb.frame_id for lb in limbs]
        self.joint_ids = [self.model.frames[f].parentJoint for f in self.frame_ids]
        n = len(limbs)
        self.P = np.zeros((n, 3))
        self.R = np.zeros((n, 3, 3))
        # data.oMf[f].translation / .rotation are views of Pinocchio's own storage: bound once,
        # they show each update, and copying them is cheaper than building SE3 objects.
        self._oMf = [self.data.oMf[f] for f in self.frame_ids]  # keeps the views' owners
        self._copies = [(self.P[i], self.R[i], m.translation, m.rotation)
                        for i, m in enumerate(self._oMf)]
        # fext[j] is the force on joint j's body in joint j's frame; write through views.
        self.fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self.fext.append(pin.Force.Zero())
        self._fext_views = [self.fext[j].vector for j in self.joint_ids]
        # A frame-local force f at the frame origin is, in its joint's frame, the 6-vector
        # [jRf f; t x (jRf f)] = f @ self._local[i] (t, jRf: the frame's joint placement).
        self._local = np.zeros((n, 3, 6))
        for i, f in enumerate(self.frame_ids):
            placement = self.model.frames[f].placement
            self._local[i, :, :3] = placement.rotation.T
            self._local[i, :, 3:] = (pin.skew(placement.translation) @ placement.rotation).T
        self._wrench_local = np.zeros((n, 1, 6))
        self._rf = np.zeros((n, 1, 3))
        self._moment_local = np.zeros((n, 3))
        self.implicit_damping: np.ndarray | None = None  # diagonal D (nv), or None
        self._dv = np.zeros(self.model.nv)

    def update_kinematics(self) -> None:
        """Gripper placements of the current q into P and R."""
        pin.framesForwardKinematics(self.model, self.data, self.q)
        for p, r, translation, rotation in self._copies:
            p[:] = translation
            r[:] = rotation

    def gripper_velocities(self) -> np.ndarray:
        """World (LOCAL_WORLD_ALIGNED) twists of the grippers at (q, v), n x 6 (slow path)."""
        pin.forwardKinematics(self.model, self.data, self.q, self.v)
        return np.array([pin.getFrameVelocity(self.model, self.data, f,
                                              pin.LOCAL_WORLD_ALIGNED).vector
                         for f in self.frame_ids])

    def set_gripper_wrenches(self, F: np.ndarray, M: np.ndarray | None = None) -> None:
        """External forces F (n x 3, world) at the gripper points, moments M (world, about
        the points) if given; R must be current (update_kinematics)."""
        W = self._wrench_local
        np.matmul(np.matmul(F[:, None, :], self.R, out=self._rf), self._local, out=W)
        if M is not None:
            # a pure moment: rotate to the frame, then to the joint (same for every point)
            ml = np.einsum("nji,nj->ni", self.R, M)
            W[:, 0, 3:] += np.einsum("nij,nj->ni", self._local[:, :, :3].transpose(0, 2, 1), ml)
        for i, view in enumerate(self._fext_views):
            view[:] = W[i, 0]

    def step(self, tau: np.ndarray, dt: float) -> np.ndarray:
        """One symplectic Euler step under joint torques tau (nv, zero on the base rows)."""
        a = pin.aba(self.model, self.data, self.q, self.v, tau, self.fext)
        if self.implicit_damping is not None:
            M = pin.crba(self.model, self.data, self.q)
            M = np.triu(M) + np.triu(M, 1).T
            a = np.linalg.solve(M + dt * np.diag(self.implicit_damping), M @ a)
        dv = self._dv
        np.multiply(a, dt, out=dv)
        np.add(self.v, dv, out=self.v)
        np.multiply(self.v, dt, out=dv)
        self.q = pin.integrate(self.model, self.q, dv)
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
