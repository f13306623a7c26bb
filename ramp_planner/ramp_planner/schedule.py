"""The gait as a sequence of phases planned one at a time from the measured state, and the
joint trajectory that carries the rest of one phase into the next (for the planner node).

A crawl is leg phases (release lift, swing, grasp lowering; gait.order) with a base move
after each, for as many cycles as the goal distance needs; the dual-arm step is one leg
phase. Each phase is planned by plan.PhasePlanner from a configuration the caller gives (the
state predicted where the previous phase ends: ``start_of_next``) and placed at an absolute start
time; the base targets stay those of the gait's first measured pose, so drift does not add
up. ``stitch`` joins what is left of the running phase to the next one as one trajectory
from ``now``, so that a controller that replaces its trajectory on receipt (as ros2_control's
joint_trajectory_controller does) never leaves the running phase's path.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from . import kinematics
from .commands import GripperCommand
from .gait import CrawlGait, SingleStep, unit_direction
from .limbs_ik import limbs_ik
from .lrst import LrstSolver, LrstWeights, lrst_problem, n_samples
from .md_compiled import md_tick_compiled
from .diagnostics import PlanVerdict, state_map
from .distribution import SwingCoupling
from .ground import follow_ground
from .plan import Plan, PhasePlanner
from .robots import Robot
from .segment import base_segment, segment
from .state import fit_base
from .terrain import Flat


@dataclass(frozen=True)
class PlanSettings:
    """What a user may tune between phases; replaced whole, never changed in place."""

    method: str
    alpha: float
    weights: LrstWeights = LrstWeights()
    floor: float = 0.0  # ramp_qp's manipulability floor
    # the reading of Eq. (8) that method "ramp" plans with (distribution.SwingCoupling)
    swing_coupling: SwingCoupling = SwingCoupling.ALPHA
    lrst_solver: LrstSolver = LrstSolver.SQP  # LRST's: the SQP, or IPOPT alone


DT = 0.01  # s, the plans' step: standstills (grip_time) are whole numbers of it


@dataclass
class Phase:
    """One planned phase at its absolute start time ``t0``."""

    index: int
    kind: str  # "leg" or "base"
    limb: str | None
    t0: float
    plan: Plan
    lrst_solve_ms: float | None = None
    warnings: list[str] = field(default_factory=list)
    # who solved its swing's LRST (lrst.LrstResult.solver: sqp, ipopt or baseline) and how
    lrst_solver: str | None = None
    lrst_status: str | None = None

    @property
    def duration(self) -> float:
        return float(self.plan.t[-1] - self.plan.t[0])

    @property
    def t1(self) -> float:
        return self.t0 + self.duration

    @property
    def verdict(self) -> PlanVerdict:
        return self.plan.diagnostics.verdict

    @property
    def reason(self) -> str:
        """Why the plan is flagged ("" if it is not)."""
        return "" if self.verdict == PlanVerdict.OK else self.plan.diagnostics.reason

    @property
    def name(self) -> str:
        """"leg lh", "base"."""
        return f"{self.kind} {self.limb}" if self.limb else self.kind

    @property
    def commands(self) -> list[GripperCommand]:
        """The plan's gripper commands at absolute times."""
        t_start = self.plan.t[0]
        return [c._replace(t=self.t0 + c.t - t_start) for c in self.plan.gripper_commands]

    def shifted(self, t0: float) -> "Phase":
        return dataclasses.replace(self, t0=t0)


# The steps back that a step planned again finds its first warm starts for (the executive
# sets next_index back one step, to the phase it discards)
REPLAN_WINDOW = 4


class Schedule:
    """The phases of a gait up to its goal, planned on request."""

    def __init__(self, robot: Robot, gait: CrawlGait | SingleStep, method: str, alpha: float,
                 goal_distance: float | None = None, weights: LrstWeights = LrstWeights(),
                 dt: float = DT, singular_threshold: float | None = None,
                 manipulability_floor: float = 0.0, terrain=None):
        """``singular_threshold``: the robot's (kinematics.singular_threshold) if None;
        ``terrain``: a legged robot's ground (terrain.py; None: the plane z = 0)."""
        gait.validate(robot.limbs)
        self.robot, self.gait, self.dt = robot, gait, dt
        self.terrain = Flat() if terrain is None else terrain
        self.singular_threshold = (kinematics.singular_threshold(robot)
                                   if singular_threshold is None else singular_threshold)
        self.settings = PlanSettings(method, alpha, weights, manipulability_floor)
        self.direction = unit_direction(gait.direction)
        if isinstance(gait, CrawlGait):
            if goal_distance is None or not (math.isfinite(goal_distance) and goal_distance > 0):
                raise ValueError(f"goal_distance must be a positive distance, not {goal_distance}")
            per_cycle = len(gait.order) * gait.base_move
            if per_cycle <= 0:
                raise ValueError("a crawl with no base move never reaches its goal")
            cycles = math.ceil(goal_distance / per_cycle - 1e-9)
            self.steps = [(kind, limb, k) for c in range(cycles)
                          for k, limb in enumerate(gait.order, start=c * len(gait.order) + 1)
                          for kind in ("leg", "base")]
        else:
            self.steps = [("leg", gait.limb, 0)]
        self.next_index = 0
        self.warm_starts: dict = {}  # each limb's last LRST optimum (plan.PhasePlanner)
        # the warm starts as each of the last REPLAN_WINDOW steps planned found them: a step
        # planned again (next_index set back: execution's slowdown discards the planned next
        # phase) starts from those, not from the discarded plan's optima
        self._warm_before: dict[int, dict] = {}
        self.base0: pin.SE3 | None = None
        self.contacts0: np.ndarray | None = None  # the grippers where base0 was measured

    def prepare(self) -> None:
        """Build (or load from the disk cache) the LRST problem of every limb the gait swings,
        and its SQP (the warm starts' solver), and the robot's compiled tick functions (IK,
        MD, a free flyer's swing and base segments, diagnostics). The first build on a
        machine compiles C, seconds a limb: better before the first phase than in the middle
        of the gait, with the robot waiting for its next plan."""
        limbs = self.gait.order if isinstance(self.gait, CrawlGait) else (self.gait.limb,)
        for limb in limbs:
            lrst_problem(self.robot, limb, n_samples(self.gait.curve_period)).sqp()
        limbs_ik(self.robot)
        md_tick_compiled(self.robot)
        if self.robot.root == "free_flyer":
            segment(self.robot)
            base_segment(self.robot)
        state_map(self.robot)

    @property
    def done(self) -> bool:
        return self.next_index >= len(self.steps)

    def plan_next(self, q_start: np.ndarray, t0: float) -> Phase | None:
        """Plan the next phase from ``q_start`` to start at ``t0``; None when the gait is over.

        The first call fixes the gait's reference base pose (base targets are measured from
        it). Warnings of the planning core (LRST fell back, a flagged plan) are kept in
        ``Phase.warnings``. A step planned again (``next_index`` set back by at most
        REPLAN_WINDOW steps) starts from the warm starts its first plan started from."""
        if self.done:
            return None
        i = self.next_index
        kind, limb, k = self.steps[i]
        q_start = self.robot.check_configuration(q_start, "phase start")
        if i in self._warm_before:
            self.warm_starts = dict(self._warm_before[i])
            # the later steps' snapshots came after the discarded plans
            self._warm_before = {j: w for j, w in self._warm_before.items() if j <= i}
        else:
            self._warm_before[i] = dict(self.warm_starts)
            self._warm_before.pop(i - REPLAN_WINDOW, None)  # a long gait's memory bounded
        contacts = np.array([m.translation for m in
                             kinematics.gripper_placements(self.robot, q_start).values()])
        if self.base0 is None:
            self.base0, self.contacts0 = self.robot.base_placement(q_start), contacts
        cfg = self.settings  # read once: a caller may swap it (tuning) while this plans
        planner = PhasePlanner(self.robot, cfg.method, cfg.alpha, self.dt, q_start,
                               cfg.weights, self.singular_threshold, cfg.floor, self.terrain,
                               swing_coupling=cfg.swing_coupling, warm_starts=self.warm_starts,
                               lrst_solver=cfg.lrst_solver)
        g = self.gait
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if kind == "leg":
                lift = getattr(g, "lift", 0.0)
                lift_time = getattr(g, "lift_time", 0.0)
                planner.leg_phase(limb, g.stride * self.direction, g.step_height, lift,
                                  lift_time, g.curve_period, g.grip_time)
            else:
                nominal = pin.SE3(self.base0.rotation,
                                  self.base0.translation + k * g.base_move * self.direction)
                planner.base_phase(follow_ground(self.terrain, nominal, self.contacts0,
                                                 contacts), g.base_period)
            plan = planner.finish()
        swing = next(iter(plan.diagnostics.swings), None)
        solve = None if swing is None else swing.lrst_solve_s
        phase = Phase(self.next_index, kind, limb if kind == "leg" else None, float(t0), plan,
                      None if solve is None else 1e3 * solve, [str(w.message) for w in caught],
                      None if swing is None else swing.lrst_solver,
                      None if swing is None else swing.lrst_status)
        self.next_index += 1
        return phase


def start_of_next(robot: Robot, phase: Phase, q_measured: np.ndarray, now: float,
                  grasping=()) -> np.ndarray:
    """The predicted configuration where ``phase`` ends, from the state measured at ``now``:
    the joints where the phase leaves them, and the base moved from its measured pose by the
    motion the phase still plans for it (measured * planned(now)^-1 * planned(end)); then,
    if limbs in ``grasping`` hold the surface and keep holding it through the phase, the base
    fitted to where their grippers are measured (state.fit_base).

    The base must be predicted, not taken as measured: momentum distribution moves (and
    rotates) the base during a swing, and the next phase is planned before the running one
    ends; joints at their end with the base where it is now would put every contact point of
    the next plan where no gripper is. The fit takes up what joint tracking errors leave: the
    next plan's contact points (and so the swing's goal, one stride from its contact) are the
    measured ones."""
    plan = phase.plan
    k = int(np.searchsorted(plan.t, plan.t[0] + now - phase.t0 + 1e-9, side="right")) - 1
    k = min(max(k, 0), len(plan.t) - 1)
    moved = robot.base_placement(plan.q[k]).actInv(robot.base_placement(plan.q[-1]))
    q_measured = robot.check_configuration(q_measured, "measured state")
    q = robot.with_base(plan.q[-1], robot.base_placement(q_measured) * moved)
    holding = [n for n in grasping if n != phase.limb]
    if not holding:
        return q
    measured = kinematics.gripper_tasks(robot, q_measured)
    return fit_base(robot, q, {n: measured[n] for n in holding})


def _remaining(current: Phase | None, following: Phase | None, now: float):
    """(absolute time, phase, row) of every plan sample after ``now``: the running phase's,
    then the next one's; a sample that does not come after the previous one is dropped."""
    out = []
    for phase in (current, following):
        if phase is None:
            continue
        t_abs = phase.t0 + phase.plan.t - phase.plan.t[0]
        for k in np.flatnonzero(t_abs > now + 1e-9):
            if out and t_abs[k] <= out[-1][0] + 1e-9:
                continue
            out.append((float(t_abs[k]), phase, int(k)))
    if not out:
        raise ValueError(f"nothing left to execute after t = {now}")
    return out


def stitch(current: Phase | None, following: Phase | None, now: float,
           until: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times from ``now``, positions, velocities) in plan.joint_names order: the points of
    ``current`` after ``now``, then those of ``following``, up to absolute time ``until``
    (all of them if None; a gate, where the plan stands still: none at all if it comes before
    the next point). Times strictly increase (a point that does not come after the previous
    one is dropped); the last velocity is zero."""
    rows = _remaining(current, following, now)
    if until is not None:
        rows = [r for r in rows if r[0] <= until + 1e-9]
        if not rows:
            n = len(current.plan.joint_names)
            return np.zeros(0), np.zeros((0, n)), np.zeros((0, n))
    times = np.array([t for t, _, _ in rows]) - now
    pos = np.array([ph.plan.joint_positions[k] for _, ph, k in rows])
    vel = np.array([ph.plan.joint_velocities[k] for _, ph, k in rows])
    vel[-1] = 0.0
    return times, pos, vel


def stitch_base(robot: Robot, current: Phase | None, following: Phase | None, now: float,
                until: float | None = None):
    """The planned base motion over the same samples as ``stitch``: (times from now, world
    positions (n, 3), orientations as quaternions x, y, z, w (n, 4), linear and angular world
    velocities (n, 3) each); the last velocity is zero. Called only where ``stitch`` has
    samples."""
    rows = _remaining(current, following, now)
    if until is not None:
        rows = [r for r in rows if r[0] <= until + 1e-9]
    times = np.array([t for t, _, _ in rows]) - now
    poses = [robot.base_placement(ph.plan.q[k]) for _, ph, k in rows]
    pos = np.array([m.translation for m in poses])
    quat = np.array([pin.Quaternion(m.rotation).coeffs() for m in poses])
    twist = np.zeros((len(rows), 6))
    twist[:, robot.rows] = np.array([ph.plan.xdot_b[k] for _, ph, k in rows])
    twist[-1] = 0.0
    return times, pos, quat, twist[:, :3], twist[:, 3:]


def slowed_time(t, cut: float, factor: float, blend: float) -> np.ndarray:
    """The times ``t`` (plan time) of a motion slowed by ``factor`` after ``cut``, the rate
    easing in over ``blend`` s of plan time: dt'/dt = 1 + (factor - 1) S((t - cut) / blend)
    with S the cubic smoothstep, so that velocities (scaled by dt/dt') stay continuous; a
    step change of speed would itself jerk the reactions up. Times up to ``cut`` are kept."""
    t = np.asarray(t, dtype=float)
    if not (np.isfinite(factor) and factor >= 1.0):
        raise ValueError(f"slowdown factor must be >= 1, got {factor}")
    if not (np.isfinite(blend) and blend > 0):
        raise ValueError(f"blend must be positive, got {blend}")
    x = np.clip((t - cut) / blend, 0.0, 1.0)
    extra = (factor - 1.0) * (blend * (x ** 3 - x ** 4 / 2) + np.maximum(t - cut - blend, 0.0))
    return t + extra


def pause_rest(plan: Plan, cut: float, delay: float) -> Plan:
    """``plan`` held where it is for ``delay`` s at plan time ``cut``: every sample and
    gripper command after ``cut`` later by ``delay`` (a copy). The same motion only where the
    plan stands still around ``cut``, as while a gripper opens or closes (grip_time): the
    samples either side of the gap then hold one pose at zero velocity."""
    if not (np.isfinite(delay) and delay >= 0):
        raise ValueError(f"delay must be >= 0, not {delay}")
    later = plan.t > cut
    return Plan(**{**plan.__dict__, "t": np.where(later, plan.t + delay, plan.t),
                   "gripper_commands": [c._replace(t=c.t + delay) if c.t > cut else c
                                        for c in plan.gripper_commands]})


def slow_rest(plan: Plan, cut: float, factor: float, blend: float = 0.2) -> Plan:
    """``plan`` slowed by ``factor`` after plan time ``cut`` (slowed_time): the same path,
    its samples later, its velocities lower by the local rate (a copy)."""
    t_new = slowed_time(plan.t, cut, factor, blend)
    x = np.clip((plan.t - cut) / blend, 0.0, 1.0)
    rate = 1.0 + (factor - 1.0) * (3 * x ** 2 - 2 * x ** 3)  # dt'/dt at the samples
    out = Plan(**{**plan.__dict__, "t": t_new, "v": plan.v / rate[:, None],
                  "xdot_b": plan.xdot_b / rate[:, None]})
    return out
