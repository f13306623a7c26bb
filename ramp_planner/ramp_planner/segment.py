"""A segment's ticks in compiled calls, CHUNK ticks a call, on a free-flyer robot: a swing's
(PhasePlanner._integrate's loop for the MD methods, ``ramp`` and ``bl``: alpha 0) and a base
move's (PhasePlanner.base_phase's, every method's).

A swing tick is the loop's: the compiled MD tick of Eq. (5)-(8) (md_compiled.py) at q_k,
Pinocchio's v from its base and joint velocities (momentum.velocity_vector), q_k (+) h v
(lie.py), then every limb's IK onto its target (limbs_ik.py: the supports' contacts, the
swing limb's path at the next tick). A base tick: the base at its pose along the move
(pin.exp3 of the rotation so far, lie.py), every limb's IK onto its contact, and the joint
velocities that keep the grippers still (Eq. (6) with xdot_e = 0, distribution.still_grippers'
compiled route). The chunk is the tick under CasADi's mapaccum, the configuration carried
from tick to tick (the IK's reference joints are the last tick's). A tick is kept only where
the per-tick loop would take the same route: every limb provably away from a singularity
(md_compiled's bound), the numbers finite, and every limb's IK inside its reach and limits.
From the first tick that is not, the caller goes on tick by tick (the numpy MD route, or the
IK's error and the plan's verdict), so the plan is the per-tick loop's in every case;
test_segment.py checks the two side by side.
"""
from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np
import pinocchio as pin

from .cache import per_robot
from .compiled import Buffered, compile_function
from .lie import exp3, integrate_free_flyer, quaternion
from .limbs_ik import IK_OK, limbs_ik_function
from .md_compiled import md_tick_function
from .robots import Robot
from .wholebody import base_pose

CHUNK = 32  # ticks a call: a swing's 100 to 170 in four to six calls; the tail's are dropped


def _check_free_flyer(robot: Robot) -> None:
    if robot.root != "free_flyer":
        raise ValueError(f"compiled segments need a free-flyer root, not {robot.name}'s")


def _velocity(robot: Robot, q, xdot_b, joints):
    """momentum.velocity_vector of a free flyer: Pinocchio's v from the world-axes base
    velocity and the joints' (3 x limbs), the base's in its own frame
    (kinematics.base_velocity_map)."""
    rot, _, _ = base_pose(robot, q)
    v = ca.SX.zeros(robot.model.nv)
    v[0:3], v[3:6] = rot.T @ xdot_b[0:3], rot.T @ xdot_b[3:6]
    for k, limb in enumerate(robot.limb_names):
        for i, j in enumerate(robot.limbs[limb].v_idx.tolist()):
            v[j] = joints[i, k]
    return v


def _with_joints(robot: Robot, q, joints):
    """q with every limb's joints (3 x limbs) set."""
    q = ca.SX(q)
    for k, limb in enumerate(robot.limb_names):
        for i, j in enumerate(robot.limbs[limb].q_idx.tolist()):
            q[j] = joints[i, k]
    return q


def _admissible(bound, status, *values):
    """The per-tick loop's route: every limb away from a singularity (md_compiled's bound),
    the values finite, every limb's IK inside its reach and limits."""
    total = sum(ca.sum1(ca.vec(v)) for v in values)
    ok = ca.logic_and(bound <= 1.0, ca.logic_and(total == total, ca.fabs(total) < ca.inf))
    for k in range(status.numel()):
        ok = ca.logic_and(ok, status[k] == IK_OK)
    return ok


def tick_function(robot: Robot) -> ca.Function:
    """(q, xdot_sw, x_next, targets, swing one-hot, alpha, scale, eps, h) -> (q', v, xdot_b,
    ok): one tick from q with the swing gripper's velocity xdot_sw, the limbs' IK targets
    (3 x limbs, limb_names' order; the swing limb's column replaced by x_next), md_tick's
    alpha, swing scale and eps (md_compiled.md_tick_function's), the step h; ok 1 where the
    tick is the per-tick loop's (module doc)."""
    _check_free_flyer(robot)
    n = len(robot.limb_names)
    q, h = ca.SX.sym("q", robot.model.nq), ca.SX.sym("h")
    xdot_sw, x_next = ca.SX.sym("xdot_sw", 3), ca.SX.sym("x_next", 3)
    targets, sel = ca.SX.sym("targets", 3, n), ca.SX.sym("swing", n)
    alpha, scale, eps = ca.SX.sym("alpha"), ca.SX.sym("scale"), ca.SX.sym("eps")
    xdot_b, joints, _, _, bound = md_tick_function(robot)(q, xdot_sw, sel, alpha, scale, eps)
    v = _velocity(robot, q, xdot_b, joints)
    q_int = integrate_free_flyer(robot, q, v * h)
    goals = targets @ ca.diag(1 - sel) + x_next @ sel.T  # the swing limb's column: x_next
    ik, status = limbs_ik_function(robot)(q_int, goals)
    q_next = _with_joints(robot, q_int, ik)
    ok = _admissible(bound, status, xdot_b, joints)
    return ca.Function(f"segment_tick_{robot.name}",
                       [q, xdot_sw, x_next, targets, sel, alpha, scale, eps, h],
                       [q_next, v, xdot_b, ok])


def base_tick_function(robot: Robot) -> ca.Function:
    """(q, s, ds, R0, p0, dp, dw, targets, eps) -> (q_k, v, xdot_b, ok): one tick of a base
    move (PhasePlanner.base_phase) from the base pose (R0, p0) by dp (world) and the
    rotation vector dw (R0's frame): the base at R0 exp3(s dw), p0 + s dp, moving at ds (ds/dt
    of the timing s) times (dp, R dw); every limb's IK onto its target (3 x limbs) from q's
    joints; the joint velocities that keep every gripper still (md_tick's eps); ok 1 where
    the tick is the per-tick loop's (module doc; also the quaternion on Eigen's branch)."""
    _check_free_flyer(robot)
    n, nq = len(robot.limb_names), robot.model.nq
    q, s, ds, eps = ca.SX.sym("q", nq), ca.SX.sym("s"), ca.SX.sym("ds"), ca.SX.sym("eps")
    r0, p0 = ca.SX.sym("R0", 3, 3), ca.SX.sym("p0", 3)
    dp, dw, targets = ca.SX.sym("dp", 3), ca.SX.sym("dw", 3), ca.SX.sym("targets", 3, n)
    rot = r0 @ exp3(s * dw)
    quat, proper = quaternion(rot)
    q_base = ca.vertcat(p0 + s * dp, quat, q[7:])  # robot.with_base
    ik, status = limbs_ik_function(robot)(q_base, targets)
    q_k = _with_joints(robot, q_base, ik)
    xdot_b = ca.vertcat(dp * ds, rot @ dw * ds)
    _, _, _, coupling, bound = md_tick_function(robot)(q_k, ca.SX.zeros(3), ca.SX.zeros(n),
                                                       0.0, 0.0, eps)
    joints = ca.reshape(coupling @ xdot_b, 3, n)  # each limb's -J_m^-1 J_b xdot_b
    v = _velocity(robot, q_k, xdot_b, joints)
    ok = ca.logic_and(proper, _admissible(bound, status, v))
    return ca.Function(f"base_tick_{robot.name}", [q, s, ds, r0, p0, dp, dw, targets, eps],
                       [q_k, v, xdot_b, ok])


class Ticks(NamedTuple):
    """The kept ticks of a segment: the configuration each records (a swing tick's before
    its step, a base tick's after its IK), velocities v_k and base velocities xdot_b_k
    (ticks x size), and the configuration the next tick starts from."""

    q: np.ndarray
    v: np.ndarray
    xdot_b: np.ndarray
    q_end: np.ndarray


class _Chunks:
    """A tick function (its first argument and output the configuration it carries, then
    v, xdot_b, ok) under mapaccum, CHUNK ticks a call, evaluated in place."""

    def __init__(self, robot: Robot, f: ca.Function):
        self.robot, self.names = robot, robot.limb_names
        self.f = Buffered(compile_function(f.mapaccum(f"{f.name()}s_{CHUNK}", CHUNK),
                                           with_jacobian=False))

    def targets(self, targets: dict[str, np.ndarray]) -> np.ndarray:
        """The limbs' targets as the tick takes them (3 x limbs; zeros for a limb not in
        ``targets``)."""
        tg = np.zeros((3, len(self.names)))
        for k, limb in enumerate(self.names):
            if limb in targets:
                tg[:, k] = targets[limb]
        return tg

    def run(self, q0: np.ndarray, per_tick: list[tuple[np.ndarray, np.ndarray]]
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The carried configurations, v and xdot_b (ticks x size, copies) of the ticks from
        q0, each argument in ``per_tick`` (its buffer, and its values, ticks x size) set
        tick by tick, up to the first tick that is not ok (fewer rows than the values)."""
        n_ticks, nq = len(per_tick[0][1]), self.robot.model.nq
        q_a = self.f.args[0]
        qs, vs, xbs = [], [], []
        q = np.array(q0, dtype=float)
        for first in range(0, n_ticks, CHUNK):
            last = min(first + CHUNK, n_ticks)
            for arg, values in per_tick:
                block = arg.reshape(CHUNK, -1)
                block[:last - first] = values[first:last].reshape(last - first, -1)
                block[last - first:] = block[last - first - 1]  # (dropped)
            q_a[:] = q
            q_out, v_out, xb_out, ok = self.f()
            kept = last - first
            bad = np.flatnonzero(ok[:kept] < 0.5)
            if bad.size:
                kept = int(bad[0])
            # copies: the next call overwrites the buffers
            qs.append(q_out.reshape(CHUNK, nq)[:kept].copy())
            vs.append(v_out.reshape(CHUNK, -1)[:kept].copy())
            xbs.append(xb_out.reshape(CHUNK, -1)[:kept].copy())
            if kept:
                q = qs[-1][-1]
            if kept < last - first:
                break
        return np.vstack(qs), np.vstack(vs), np.vstack(xbs)


class Segment(_Chunks):
    """A robot's compiled swing segment (tick_function), CHUNK ticks a call."""

    def __init__(self, robot: Robot):
        super().__init__(robot, tick_function(robot))

    def __call__(self, q0: np.ndarray, xdot_sw: np.ndarray, x_next: np.ndarray,
                 targets: dict[str, np.ndarray], swing: str, alpha: float, scale: float,
                 eps: float, h: float) -> Ticks:
        """The ticks from q0 along the swing gripper's velocities ``xdot_sw`` and next
        positions ``x_next`` (ticks x 3), the other limbs held on ``targets``, up to the
        first that the per-tick loop must take (Ticks of fewer rows than x_next then)."""
        _, sw_a, next_a, tg_a, sel_a, alpha_a, scale_a, eps_a, h_a = self.f.args
        sel = np.zeros(len(self.names))
        sel[self.names.index(swing)] = 1.0
        # the constant inputs, one column per tick (column-major)
        tg_a.reshape(CHUNK, -1)[:] = self.targets(targets).reshape(-1, order="F")
        sel_a.reshape(CHUNK, -1)[:] = sel
        alpha_a[:], scale_a[:], eps_a[:], h_a[:] = alpha, scale, eps, h
        q_next, v, xdot_b = self.run(q0, [(sw_a, xdot_sw), (next_a, x_next)])
        q0 = np.array(q0, dtype=float)
        if not len(q_next):
            return Ticks(q_next, v, xdot_b, q0)
        # a tick records the configuration it starts from
        return Ticks(np.vstack([q0[None], q_next[:-1]]), v, xdot_b, q_next[-1])


class BaseSegment(_Chunks):
    """A robot's compiled base move (base_tick_function), CHUNK ticks a call."""

    def __init__(self, robot: Robot):
        super().__init__(robot, base_tick_function(robot))

    def __call__(self, q0: np.ndarray, s: np.ndarray, ds: np.ndarray, start: pin.SE3,
                 dp: np.ndarray, dw: np.ndarray, targets: dict[str, np.ndarray],
                 eps: float) -> Ticks:
        """The ticks of a base move from ``start`` by dp and dw at the timings s and their
        rates ds (ticks), the limbs held on ``targets``, the IK's reference joints q0's then
        each tick's, up to the first that the per-tick loop must take (Ticks of fewer rows
        than s then)."""
        _, s_a, ds_a, r0_a, p0_a, dp_a, dw_a, tg_a, eps_a = self.f.args
        for arg, value in ((r0_a, start.rotation.reshape(-1, order="F")),
                           (p0_a, start.translation), (dp_a, dp), (dw_a, dw),
                           (tg_a, self.targets(targets).reshape(-1, order="F"))):
            arg.reshape(CHUNK, -1)[:] = value
        eps_a[:] = eps
        q, v, xdot_b = self.run(q0, [(s_a, np.asarray(s)), (ds_a, np.asarray(ds))])
        return Ticks(q, v, xdot_b, q[-1] if len(q) else np.array(q0, dtype=float))


@per_robot
def segment(robot: Robot) -> Segment:
    """The robot's compiled swing segment (a free flyer's), built (compiled, or loaded from
    the disk cache) on first use."""
    return Segment(robot)


@per_robot
def base_segment(robot: Robot) -> BaseSegment:
    """The robot's compiled base move (a free flyer's), built (compiled, or loaded from the
    disk cache) on first use."""
    return BaseSegment(robot)
