"""What a plan's diagnostics say about it: the verdict, per-swing reactions, manipulability,
joint margins and support drift (plan.PhasePlanner.finish computes them for every plan).

Verdicts: "ok"; "singular" (a limb's smallest singular value fell below singular_threshold:
the plan is returned but flagged); "speed_limit" (a joint velocity beyond its limit: flagged
likewise; plain MD does not bound speeds, ramp_qp does); "joint_limit" (a target, a
foothold or the swing, is reachable only outside the joint limits) and "unreachable" (a
target lies outside the limb's workspace): the plan is cut short there, at rest at its last
admissible tick, flagged, the failure its reason.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .cache import per_robot
from .commands import GripperCommand
from .compiled import ChunkedMap
from .kinematics import manipulability_of
from .momentum import row_groups
from .robots import Robot
from .wholebody import WholeBody


class PlanVerdict(enum.StrEnum):
    OK = "ok"
    SINGULAR = "singular"
    SPEED_LIMIT = "speed_limit"
    JOINT_LIMIT = "joint_limit"
    UNREACHABLE = "unreachable"
    NO_FOOTHOLD = "no_foothold"  # no graspable point near the gait's next foothold


class AlphaApplied(NamedTuple):
    """ramp_qp: the distribution fraction a segment of the plan (plan times t0 to t1) was
    planned at (below alpha where the limits bind)."""

    t0: float
    t1: float
    alpha: float


@dataclass
class SwingReport:
    """One leg phase: its limb and times (t_swing: the swing's start, None if the lift
    failed), the LRST solve (None for the baseline or a failed lift) and the largest predicted
    reaction |dL/dt| over the phase, linear and angular rows apart (diagnose fills them)."""

    limb: str
    t0: float
    t1: float | None = None
    t_swing: float | None = None
    lrst_status: str | None = None
    lrst_success: bool | None = None
    lrst_solve_s: float | None = None
    lrst_cost: float | None = None
    lrst_solver: str | None = None  # lrst.LrstResult.solver: "sqp", "ipopt" or "baseline"
    max_dl_lin: float | None = None
    max_dl_ang: float | None = None


class PlanFailure(NamedTuple):
    """What cut a plan short (verdicts joint_limit, unreachable, no_foothold): why, and the
    limb and world point it names where it names one."""

    reason: str
    limb: str | None = None
    point: tuple[float, float, float] | None = None


@dataclass
class PlanDiagnostics:
    """A plan's diagnostics, per limb where a dict; the total momentum L of Eq. (1) and its
    rate (finite differences: the predicted reaction) at every tick, in robot.rows."""

    verdict: PlanVerdict
    swings: list[SwingReport]
    max_speed_ratio: dict[str, float]
    singular_limbs: list[str]
    singular_threshold: float
    min_manipulability: dict[str, float]
    min_sigma: dict[str, float]
    min_joint_margin: dict[str, float]
    max_support_drift_m: float
    momentum: np.ndarray
    momentum_rate: np.ndarray
    failure: PlanFailure | None = None  # what cut the plan short
    alpha_applied: list[AlphaApplied] = field(default_factory=list)

    @property
    def reason(self) -> str:
        """Why the verdict flags the plan: the failure that cut it short, or what diagnose
        found."""
        if self.failure:
            return self.failure.reason
        if self.verdict == PlanVerdict.SINGULAR:
            return (f"limbs {self.singular_limbs} pass a singular configuration (smallest "
                    f"singular value below {self.singular_threshold})")
        return f"joint speeds beyond their limits (ratios {self.max_speed_ratio})"


def support_drift(robot: Robot, t: np.ndarray, commands: list[GripperCommand],
                  tasks: np.ndarray) -> float:
    """The largest distance of a grasping gripper from where it grasped (its task at the
    first tick after its last gripper command, or at the start), over the plan's times t;
    tasks is ticks x limbs x 3. Per limb: its commands split the ticks into segments (a
    command at t applies from the first tick at or after t), and a segment after a release
    is free."""
    pos_rows = 3 if robot.root == "free_flyer" else 2  # position, not the angle
    cmd = sorted(commands)
    drift = 0.0
    for i, name in enumerate(robot.limb_names):
        times = np.array([c.t for c in cmd if c.limb == name])
        grasp = np.array([True] + [c.grasp for c in cmd if c.limb == name])
        seg = np.searchsorted(times, t + 1e-12, side="right") if times.size \
            else np.zeros(len(t), dtype=int)  # commands applied by each tick
        first = np.searchsorted(seg, seg)  # seg is sorted: the first tick of each segment
        held = grasp[seg]
        if held.any():
            err = tasks[held, i, :pos_rows] - tasks[first[held], i, :pos_rows]
            drift = max(drift, float(np.sqrt((err ** 2).sum(axis=1)).max()))
    return drift


@per_robot
def state_map(robot: Robot) -> ChunkedMap:
    """The robot's compiled plan_states, built on first use."""
    return ChunkedMap(WholeBody(robot).state_function())


def plan_states(robot: Robot, q: np.ndarray, v: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(L, tasks, J_m) at every tick of a plan (q, v: Pinocchio's layout, one row a tick,
    already checked): the centroidal momentum of Eq. (1) (ticks x nb), every gripper's task
    coordinates (ticks x limbs x 3, kinematics.gripper_tasks) and J_m (ticks x limbs x 3 x 3,
    kinematics.gripper_jacobians), compiled (wholebody.py) and evaluated over every tick at
    once."""
    n, n_l = len(q), len(robot.limb_names)
    if n == 0:
        return np.zeros((0, robot.nb)), np.zeros((0, n_l, 3)), np.zeros((0, n_l, 3, 3))
    mom, tasks, jm = state_map(robot)(np.asarray(q, float), np.asarray(v, float))
    return (mom, tasks.reshape(n, n_l, 3),
            jm.reshape(n, 3, n_l, 3).transpose(0, 2, 3, 1))


def diagnose(robot: Robot, t: np.ndarray, q: np.ndarray, v: np.ndarray,
             commands: list[GripperCommand], swings: list[SwingReport],
             singular_threshold: float) -> PlanDiagnostics:
    """Reaction per swing, manipulability, joint margins, support drift and the verdict of
    the plan sampled at times t (q, v: Pinocchio's layout, one row a tick)."""
    n = len(t)
    mom, tasks, jms = plan_states(robot, q, v)
    ldot = np.gradient(mom, t, axis=0) if n > 1 else np.zeros_like(mom)
    lin, ang = row_groups(robot)
    names = robot.limb_names
    chains = [robot.limbs[name] for name in names]
    speed = {name: float(np.max(np.abs(v[:, chain.v_idx]) / chain.velocity_limit))
             for name, chain in zip(names, chains)}
    sv = np.linalg.svd(jms, compute_uv=False) if n else np.ones((0, len(names), 3))
    manip = {name: float(np.min(manipulability_of(sv[:, i]), initial=np.inf))
             for i, name in enumerate(names)}
    sigma = {name: float(np.min(sv[:, i, -1], initial=np.inf)) for i, name in enumerate(names)}
    margin = {name: float(np.min(np.minimum(q[:, chain.q_idx] - chain.lower,
                                            chain.upper - q[:, chain.q_idx]), initial=np.inf))
              for name, chain in zip(names, chains)}
    drift = support_drift(robot, t, commands, tasks)
    per_swing = []
    for sw in swings:
        mask = (t >= sw.t0) & (t <= sw.t1)
        row = SwingReport(**sw.__dict__)
        if mask.any():
            row.max_dl_lin = float(np.linalg.norm(ldot[mask][:, lin], axis=1).max())
            row.max_dl_ang = float(np.linalg.norm(ldot[mask][:, ang], axis=1).max())
        per_swing.append(row)
    singular = [name for name, s in sigma.items() if s < singular_threshold]
    verdict = PlanVerdict.SINGULAR if singular else \
        PlanVerdict.SPEED_LIMIT if max(speed.values()) > 1 + 1e-9 else PlanVerdict.OK
    return PlanDiagnostics(verdict, per_swing, speed, singular, singular_threshold, manip,
                           sigma, margin, drift, mom, ldot)
