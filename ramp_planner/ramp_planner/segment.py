"""A swing segment's ticks in compiled calls: PhasePlanner._integrate's loop for the MD
methods (``ramp``, and ``bl``: alpha 0) on a free-flyer robot, CHUNK ticks a call.

A tick is the loop's: the compiled MD tick of Eq. (5)-(8) (md_compiled.py) at q_k, Pinocchio's
v from its base and joint velocities (momentum.velocity_vector), q_k (+) h v (lie.py), then
every limb's IK onto its target (limbs_ik.py: the supports' contacts, the swing limb's path
at the next tick). The chunk is that tick under CasADi's mapaccum, the configuration carried
from tick to tick. A tick is kept only where the per-tick loop would take the same route:
every limb provably away from a singularity (md_compiled's bound), the numbers finite, and
every limb's IK inside its reach and limits. From the first tick that is not, the caller
goes on tick by tick (the numpy MD route, or the IK's error and the plan's verdict), so the
plan is the per-tick loop's in every case; test_segment.py checks the two side by side.
"""
from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from .cache import per_robot
from .compiled import Buffered, compile_function
from .lie import integrate_free_flyer
from .limbs_ik import IK_OK, limbs_ik_function
from .md_compiled import md_tick_function
from .robots import Robot
from .wholebody import base_pose

CHUNK = 32  # ticks a call: a swing's 100 to 170 in four to six calls; the tail's are dropped


def tick_function(robot: Robot) -> ca.Function:
    """(q, xdot_sw, x_next, targets, swing one-hot, alpha, scale, eps, h) -> (q', v, xdot_b,
    ok): one tick from q with the swing gripper's velocity xdot_sw, the limbs' IK targets
    (3 x limbs, limb_names' order; the swing limb's column replaced by x_next), md_tick's
    alpha, swing scale and eps (md_compiled.md_tick_function's), the step h; ok 1 where the
    tick is the per-tick loop's (module doc)."""
    if robot.root != "free_flyer":
        raise ValueError(f"compiled segments need a free-flyer root, not {robot.name}'s")
    model, names = robot.model, robot.limb_names
    n = len(names)
    q, h = ca.SX.sym("q", model.nq), ca.SX.sym("h")
    xdot_sw, x_next = ca.SX.sym("xdot_sw", 3), ca.SX.sym("x_next", 3)
    targets, sel = ca.SX.sym("targets", 3, n), ca.SX.sym("swing", n)
    alpha, scale, eps = ca.SX.sym("alpha"), ca.SX.sym("scale"), ca.SX.sym("eps")
    xdot_b, joints, _, _, bound = md_tick_function(robot)(q, xdot_sw, sel, alpha, scale, eps)
    rot, _, _ = base_pose(robot, q)
    v = ca.SX.zeros(model.nv)
    v[0:3], v[3:6] = rot.T @ xdot_b[0:3], rot.T @ xdot_b[3:6]  # kinematics.base_velocity_map
    for k, limb in enumerate(names):
        for i, j in enumerate(robot.limbs[limb].v_idx.tolist()):
            v[j] = joints[i, k]
    q_int = integrate_free_flyer(robot, q, v * h)
    goals = targets @ ca.diag(1 - sel) + x_next @ sel.T  # the swing limb's column: x_next
    ik, status = limbs_ik_function(robot)(q_int, goals)
    q_next = ca.SX(q_int)
    for k, limb in enumerate(names):
        for i, j in enumerate(robot.limbs[limb].q_idx.tolist()):
            q_next[j] = ik[i, k]
    total = ca.sum1(xdot_b) + ca.sum1(ca.vec(joints))
    ok = ca.logic_and(bound <= 1.0, ca.logic_and(total == total, ca.fabs(total) < ca.inf))
    for k in range(n):
        ok = ca.logic_and(ok, status[k] == IK_OK)
    return ca.Function(f"segment_tick_{robot.name}",
                       [q, xdot_sw, x_next, targets, sel, alpha, scale, eps, h],
                       [q_next, v, xdot_b, ok])


class Ticks(NamedTuple):
    """The kept ticks of a segment: their configurations before each (q_k), velocities v_k
    and base velocities xdot_b_k (ticks x size), and the configuration after the last."""

    q: np.ndarray
    v: np.ndarray
    xdot_b: np.ndarray
    q_end: np.ndarray


class Segment:
    """A robot's compiled segment, CHUNK ticks a call, evaluated in place."""

    def __init__(self, robot: Robot):
        self.robot, self.names = robot, robot.limb_names
        f = tick_function(robot)
        self.f = Buffered(compile_function(f.mapaccum(f"segment_{robot.name}_{CHUNK}", CHUNK),
                                           with_jacobian=False))

    def __call__(self, q0: np.ndarray, xdot_sw: np.ndarray, x_next: np.ndarray,
                 targets: dict[str, np.ndarray], swing: str, alpha: float, scale: float,
                 eps: float, h: float) -> Ticks:
        """The ticks from q0 along the swing gripper's velocities ``xdot_sw`` and next
        positions ``x_next`` (ticks x 3), the other limbs held on ``targets``, up to the
        first that the per-tick loop must take (Ticks of fewer rows than x_next then)."""
        n_ticks, nq = len(x_next), self.robot.model.nq
        q_a, sw_a, next_a, tg_a, sel_a, alpha_a, scale_a, eps_a, h_a = self.f.args
        tg = np.zeros((3, len(self.names)))
        for k, limb in enumerate(self.names):
            if limb in targets:
                tg[:, k] = targets[limb]
        sel = np.zeros(len(self.names))
        sel[self.names.index(swing)] = 1.0
        # the constant inputs, one column per tick (column-major)
        tg_a.reshape(CHUNK, -1)[:] = tg.reshape(-1, order="F")
        sel_a.reshape(CHUNK, -1)[:] = sel
        alpha_a[:], scale_a[:], eps_a[:], h_a[:] = alpha, scale, eps, h
        qs, vs, xbs = [], [], []
        q = np.array(q0, dtype=float)
        for first in range(0, n_ticks, CHUNK):
            last = min(first + CHUNK, n_ticks)
            for arg, values in ((sw_a, xdot_sw), (next_a, x_next)):
                block = arg.reshape(CHUNK, 3)
                block[:last - first] = values[first:last]
                block[last - first:] = values[last - 1]  # (dropped)
            q_a[:] = q
            q_out, v_out, xb_out, ok = self.f()
            q_out = q_out.reshape(CHUNK, nq)
            kept = last - first
            bad = np.flatnonzero(ok[:kept] < 0.5)
            if bad.size:
                kept = int(bad[0])
            qs.append(np.vstack([q[None], q_out[:kept - 1]]) if kept else np.zeros((0, nq)))
            vs.append(v_out.reshape(CHUNK, -1)[:kept].copy())  # (the next call overwrites)
            xbs.append(xb_out.reshape(CHUNK, -1)[:kept].copy())
            if kept:
                q = q_out[kept - 1].copy()
            if kept < last - first:
                break
        return Ticks(np.vstack(qs), np.vstack(vs), np.vstack(xbs), q)


@per_robot
def segment(robot: Robot) -> Segment:
    """The robot's compiled segment (a free flyer's), built (compiled, or loaded from the
    disk cache) on first use."""
    return Segment(robot)
