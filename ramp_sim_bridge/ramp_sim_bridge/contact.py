"""Compliant point contacts at the grippers and the gripper state machine.

A grasping gripper is held by a 3-D spring-damper about the point where it grasped (the
paper's compliant contact model, Sec. III: the end-effector a single point, the initial
contact point the neutral position; the lab's ClimbLab model): the surface applies on the
robot

    F = -k (p - p0) - d pdot        (world frame, at the gripper point p)

The damper uses the gripper velocity over the last physics step, pdot = (p_k - p_{k-1}) / dt:
with the symplectic Euler integrator of ``dynamics`` that is the gripper velocity at the
current joint velocities to O(dt), consistent with the discrete motion, and it needs no
velocity kinematics.

The surface is the robot's ground (``ramp_planner.ground.surface_for``: a terrain, or the
plane of a wall). A grasp succeeds only where the gripper lies within its grasp tolerance of
it (|signed distance| <= tolerance), and keeps the surface's unit normal n_i at the grasp
point as its own (a bolted limb keeps the robot's surface normal: it holds its sensor, not
the ground).

Sign of the detachment test. n_i points out of the surface. When the robot pulls a gripper
away from the surface, the surface must pull the robot back toward itself to hold it: the
force on the robot then has a component along -n_i. That tensile ("pull") force is
``max(0, -F_i . n_i)``; when it exceeds the gripper's holding force, the gripper lets go
(DETACHED) and floats freely from that step on (the paper's failure criterion, Sec. III). A
push (F_i . n_i > 0) never detaches, nor does a force tangent to the surface at the grasp.

A bolted limb (the dual-arm ``fixed`` limb on its F/T sensor) never detaches and also
resists rotation (a torsional spring-damper about the bolt), so that it can carry a moment.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy import add, dot, multiply, subtract  # bound names: forces() runs every step
from ramp_msgs_py.enums import GripperState
from ramp_planner.ground import Plane


class Detachment(NamedTuple):
    """A grip that failed this step: its limb, the pull (N) that exceeded its hold, and that
    pull's two parts, the spring's (its stretch from the anchor) and the damper's (the
    gripper's motion over the last step), which tell a slow pull from a jolt."""

    limb: str
    pull: float
    spring: float
    damper: float


class PreparedContacts(NamedTuple):
    """ContactSet's force law in its prepared form, per limb (rows): F = G - kc P (G the
    damper's term, ``damper()``), and for the next step G = c P + ka; the pull is
    F . pull_dir (-n_i), a grip fails beyond hold (inf: it cannot)."""

    kc: np.ndarray
    c: np.ndarray
    ka: np.ndarray
    pull_dir: np.ndarray
    hold: np.ndarray


class ContactSet:
    """The grippers of one robot, vectorised over limbs (row i is limb ``limbs[i]``).

    Each step, ``forces(P)`` fills ``force`` and ``pull`` for the gripper positions P (n x 3)
    of this step (the damper's previous positions are kept from the last call, or the grasp
    point), detaches every grip pulled beyond its holding force and returns those
    detachments. State changes (grasp, release, detach) go through methods that keep the
    precomputed per-limb coefficients consistent. ``normal`` is the robot's surface normal;
    ``surface`` its ground (None: the plane through the world origin of that normal).
    """

    def __init__(self, limbs, bolted, normal, stiffness: float, damping: float,
                 holding_force, grasp_tolerance, dt: float,
                 torsional_stiffness: float = 0.0, torsional_damping: float = 0.0,
                 surface=None):
        self.limbs = tuple(limbs)
        n = len(self.limbs)
        self.bolted = np.array([lb in bolted for lb in self.limbs], dtype=bool)
        self.normal = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
        self.surface = Plane(self.normal) if surface is None else surface
        self.k, self.d, self.dt = float(stiffness), float(damping), float(dt)
        # per gripper (a number: the same for all)
        self.holding_force = np.broadcast_to(np.asarray(holding_force, dtype=float), n).copy()
        self.grasp_tolerance = np.broadcast_to(np.asarray(grasp_tolerance, dtype=float),
                                               n).copy()
        self.k_rot, self.d_rot = float(torsional_stiffness), float(torsional_damping)
        self.state = np.full(n, int(GripperState.OPEN))
        self.anchor = np.zeros((n, 3))
        self.anchor_rotation = np.tile(np.eye(3), (n, 1, 1))
        self.force = np.zeros((n, 3))
        self.moment = np.zeros((n, 3))  # about the gripper point (torsion of a bolt only)
        self.normals = np.tile(self.normal, (n, 1))  # each grasp's own, set at the grasp
        # -F_i . n_i of this step, signed (``pull`` clips it at 0 when read): one product of
        # the forces' row (3 n) with a block-diagonal (3 n, n) matrix of the -n_i, a single
        # BLAS call per step where a per-row einsum costs several times more
        self._tension = np.zeros(n)
        self._force_row = self.force.reshape(-1)  # a view: the same storage as force
        self._pull_dirs = np.zeros((3 * n, n))
        for i in range(n):
            self._pull_dirs[3 * i:3 * i + 3, i] = -self.normal
        # Per-limb coefficients, zero where not grasping, with c = d / dt:
        # F = (k p0 + c Pprev) - (k + c) P = G - (k + c) P, where G is prepared from this
        # step's P for the next one (or from the grasp point, at a grasp)
        self._kc = np.zeros((n, 3))
        self._c = np.zeros((n, 3))
        self._ka = np.zeros((n, 3))
        self._g = np.zeros((n, 3))
        self._hold = [np.inf] * n  # detachment threshold; inf = cannot detach
        self._min_hold = np.inf
        self.version = 0  # counts the changes of the coefficients (prepared())

    # --- state machine --------------------------------------------------------------------
    def index(self, limb: str) -> int:
        if limb not in self.limbs:
            raise ValueError(f"no limb {limb!r}; limbs: {', '.join(self.limbs)}")
        return self.limbs.index(limb)

    def distance(self, p: np.ndarray) -> float:
        """Signed distance of a point from the surface (positive above it)."""
        return float(self.surface.distance(np.reshape(p, (1, 3)))[0])

    def grasp(self, i: int, p: np.ndarray, rotation: np.ndarray | None = None,
              anchor: np.ndarray | None = None) -> bool:
        """Close gripper i at point p if it is within its grasp tolerance of the surface;
        the grasp's normal is the surface's there. ``anchor``: where its spring is relaxed
        (default p). The simulator passes where the ground's springs on the open gripper
        are relaxed (ground_contact.GroundContact.rest_point: on the surface, at its
        friction tie), so that the grasp takes their force and energy over without a jump
        (an unstretched spring dropped the ground's push at once, and the leg, still
        pressing, moved the gripper until the spring held it). The damper starts at rest at
        p.

        Returns False (state unchanged) when it is too far. Grasping an already grasping
        gripper keeps its anchor. A bolted limb grasps wherever it is.
        """
        if self.state[i] == GripperState.GRASPING:
            return True
        if not self.bolted[i]:
            d, normal = self.surface.distance_normal(np.reshape(p, (1, 3)))
            if abs(float(d[0])) > self.grasp_tolerance[i]:
                return False
            self.normals[i] = normal[0]
        else:
            self.normals[i] = self.normal
        self._pull_dirs[3 * i:3 * i + 3, i] = -self.normals[i]
        self.anchor[i] = p if anchor is None else anchor
        if rotation is not None:
            self.anchor_rotation[i] = rotation
        self._set(i, GripperState.GRASPING)
        self._g[i] = self._ka[i] + self._c[i] * p  # the damper's last position: p, at rest
        return True

    def release(self, i: int) -> None:
        self._set(i, GripperState.OPEN)

    def detach(self, i: int) -> None:
        self._set(i, GripperState.DETACHED)

    def _set(self, i: int, state: GripperState) -> None:
        self.state[i] = int(state)
        on = state == GripperState.GRASPING
        c = self.d / self.dt
        self._kc[i] = (self.k + c) if on else 0.0
        self._c[i] = c if on else 0.0
        self._ka[i] = self.k * self.anchor[i] if on else 0.0
        self._g[i] = self._ka[i] + self._c[i] * self.anchor[i]  # (a grasp's: grasp() sets it)
        self._hold[i] = float(self.holding_force[i]) if on and not self.bolted[i] else np.inf
        self._min_hold = min(self._hold)  # one comparison tells whether any grip may fail
        self.version += 1
        if not on:
            self.force[i] = 0.0
            self.moment[i] = 0.0
            self._tension[i] = 0.0

    @property
    def grasping(self) -> np.ndarray:
        return self.state == GripperState.GRASPING

    @property
    def pull(self) -> np.ndarray:
        """Each gripper's pull of this step, max(0, -F_i . n_i) along its grasp's normal (N;
        0 where it does not grasp)."""
        return np.maximum(self._tension, 0.0)

    def prepared(self) -> "PreparedContacts":
        """The force law's per-limb coefficients as ``forces`` uses them (copies)."""
        return PreparedContacts(self._kc.copy(), self._c.copy(), self._ka.copy(),
                                -self.normals.copy(), np.array(self._hold))

    def damper(self) -> np.ndarray:
        """The damper's prepared term G of the next step (n, 3; a view)."""
        return self._g

    def restore(self, g: np.ndarray, force: np.ndarray | None = None,
                tension: np.ndarray | None = None) -> None:
        """The state ``forces`` leaves behind, from another evaluation of the same law
        (compiled_step): the damper's prepared term G, and this step's forces and signed
        pulls where given."""
        self._g[:] = g
        if force is not None:
            self.force[:] = force
            self._tension[:] = tension

    # --- forces ---------------------------------------------------------------------------
    def forces(self, P: np.ndarray) -> tuple[Detachment, ...]:
        """Spring-damper forces of this step at the gripper positions P into ``force`` and
        their pulls into ``pull``. Every grip pulled beyond its holding force fails this
        step, in limb order: it detaches and its force is gone (the limbs' forces are
        independent, so one pass suffices). Returns those detachments (mostly none)."""
        F, g, pull = self.force, self._g, self._tension
        multiply(P, self._kc, out=F)
        subtract(g, F, out=F)
        multiply(P, self._c, out=g)  # P is the damper's previous position at the next step
        add(g, self._ka, out=g)
        dot(self._force_row, self._pull_dirs, out=pull)  # -F_i . n_i, every row at once
        if max(pull.tolist()) <= self._min_hold:
            return ()
        over = [i for i, (value, hold) in enumerate(zip(pull.tolist(), self._hold))
                if value > hold]
        detached = tuple(self._detachment(i, P[i]) for i in over)
        for i in over:
            self.detach(i)
        return detached

    def _detachment(self, i: int, p: np.ndarray) -> Detachment:
        """Gripper i's failure at this step's position p, its pull split into the spring's
        part, k (p0 - p) . -n_i, and the damper's, the rest."""
        spring = float(self.k * (self.anchor[i] - p) @ -self.normals[i])
        pull = float(self._tension[i])
        return Detachment(self.limbs[i], pull, spring, pull - spring)

    def torsions(self, R: np.ndarray, omega: np.ndarray) -> None:
        """Moments of the grasping bolted limbs' torsional spring-dampers (world axes, about
        the gripper points) into ``moment``, at gripper rotations R and angular velocities
        omega (n x 3, world)."""
        for i in np.flatnonzero(self.bolted & self.grasping):
            err = self.anchor_rotation[i] @ pin.log3(self.anchor_rotation[i].T @ R[i])
            self.moment[i] = -self.k_rot * err - self.d_rot * np.asarray(omega[i])
