"""Whole-body plans: gaits (gait.py) + swings (LRST or the baseline) + momentum distribution,
integrated tick by tick, with plan diagnostics.

Each tick (dt, 0.01 s by default) of a leg phase: the swing gripper's planned world velocity
goes into the momentum distribution (method "ramp": Eq. (5)-(8) at alpha; "ramp_qp": the
constrained QP; "bl": the baseline swing with the base still), the velocities are integrated
(pin.integrate), and the drift is corrected with IK: every support limb back onto its contact
point, the swing limb onto its planned path. A base phase moves the base (quintic timing,
straight line and geodesic attitude) to its nominal pose with every gripper on its contact,
the joint velocities those of zero gripper velocity in Eq. (6) (-J_m^+ J_b xdot_b).

Diagnostics (diagnostics.py): the predicted reaction dL/dt per swing, each limb's minimum
manipulability and joint-limit margin, the support grippers' largest distance from their
contact points, and a verdict; a flagged plan is returned with a warning. A foothold, a
swing or a tick the limb cannot reach inside its joint limits (kinematics.IKError) is a
verdict too, not an exception: the plan is cut short there (joint_limit or unreachable, the
failure its reason) and ends at rest, so that it can still be executed.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from . import distribution
from . import kinematics
from . import momentum
from .commands import GripperCommand
from .diagnostics import (AlphaApplied, PlanDiagnostics, PlanFailure, PlanVerdict, SwingReport,
                          diagnose)
from .gait import CrawlGait, SingleStep, unit_direction
from .methods import METHODS, check_method  # noqa: F401 - plan.METHODS: the node imports it
from .footholds import FootholdError, find_foothold
from .ground import follow_ground, stance_on
from .clearance import clear_baseline
from .limbs_ik import limbs_ik_world
from .lrst import (LrstSolver, LrstWeights, check_footholds, check_lrst_solver, lrst_swing,
                   n_samples)
from .robots import Robot
from .segment import base_segment, segment
from .swing import baseline_swing
from .terrain import Flat

# m: how far a foothold may move from the gait's nominal one to find a graspable point: a
# quarter of HubRobo's 0.08 m stride, so the gait keeps its geometry (footholds.py)
FOOTHOLD_SEARCH_M = 0.02
# rad: a limb's first LRST starts from its mirror limb's reflected optimum only if its stride
# is within this angle (as a chord of the longer stride) of the mirror image of that limb's
# (a straight crawl's strides are each other's: 0)
MIRROR_STRIDE = np.radians(10.0)

# ramp_qp's segment fraction (PhasePlanner._follow): a pass meets its target if the momentum
# the QP leaves beyond (1 - alpha) L_sw changes from tick to tick by at most this fraction of
# the swing momentum's own largest change (the reaction it adds, against the swing's own);
# bisection to alpha / 2^4 (5 passes at most: planning stays well inside a phase), or 0.
QP_SPIKE = 0.25
QP_BISECTIONS = 4


class PhaseSpan(NamedTuple):
    """A phase of a plan: "leg" (its limb) or "base", from plan time t0 to t1."""

    kind: str
    t0: float
    t1: float
    limb: str | None = None


@dataclass
class Plan:
    """A whole-body plan sampled every dt: configurations q and velocities v (Pinocchio's
    layout; robot.joint_names gives the joint columns), the base velocity in world axes,
    timed gripper commands and diagnostics."""

    robot: str
    method: str
    alpha: float
    dt: float
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    xdot_b: np.ndarray
    joint_names: tuple[str, ...]
    joint_q_idx: np.ndarray
    joint_v_idx: np.ndarray
    diagnostics: PlanDiagnostics
    gripper_commands: list[GripperCommand] = field(default_factory=list)
    phases: list[PhaseSpan] = field(default_factory=list)

    @property
    def joint_positions(self) -> np.ndarray:
        return self.q[:, self.joint_q_idx]

    @property
    def joint_velocities(self) -> np.ndarray:
        return self.v[:, self.joint_v_idx]

    @property
    def ok(self) -> bool:
        return self.diagnostics.verdict == PlanVerdict.OK


def _quintic_s(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk timing s(tau) and ds/dtau on [0, 1]."""
    return (10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5,
            30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4)


class _Line:
    """A straight gripper move with minimum-jerk timing (the release lift and grasp lowering)."""

    def __init__(self, a, b, period):
        self.a, self.b, self.period = np.asarray(a, float), np.asarray(b, float), period

    def sample(self, t, order=0):
        tau = np.clip(np.atleast_1d(t) / self.period, 0, 1)
        s, ds = _quintic_s(tau)
        if order == 0:
            return self.a + s[:, None] * (self.b - self.a)
        return ds[:, None] * (self.b - self.a) / self.period


class _Mark(NamedTuple):
    """The planner's state at a point of its recording, to plan a segment again from."""

    q: np.ndarray
    t: float
    n_rows: int  # ticks recorded
    verdict: PlanVerdict
    failure: PlanFailure | None


class _Pass(NamedTuple):
    """One pass over a segment: IK held throughout, ramp_qp met its target, its warnings."""

    ik_held: bool
    met: bool
    warnings: list


class _KeptPass(NamedTuple):
    """The best bisection pass: its result, the state at its end and the ticks it recorded."""

    result: _Pass
    end: _Mark
    rows: list[list]


class PhasePlanner:
    """Phases planned one after another from q0: each appends its ticks; finish() gives
    the Plan. plan_crawl and plan_single_step drive it; so does schedule.py, phase by phase
    from the measured state."""

    def __init__(self, robot: Robot, method: str, alpha: float, dt: float, q0, weights,
                 singular_threshold: float, manipulability_floor: float, terrain=None,
                 foothold_search: float = FOOTHOLD_SEARCH_M,
                 swing_coupling=distribution.SwingCoupling.ALPHA,
                 warm_starts: dict | None = None, lrst_solver=LrstSolver.SQP,
                 compiled: bool = True):
        """``terrain``: the ground of a legged robot (terrain.py; None: the plane z = 0);
        ``swing_coupling``: the reading of Eq. (8) that method "ramp" plans with
        (distribution.SwingCoupling); ``lrst_solver``: LRST's (lrst.LrstSolver: the SQP,
        or IPOPT alone, the verification path); ``warm_starts``: {limb:
        lrst.LrstWarmStart}, each limb's last LRST optimum, read and updated (share one
        dict across the phases of a gait: each swing then starts from the limb's last,
        lrst.lrst_swing's ``warm``); ``compiled``: a segment's ticks by segment.py's compiled
        calls where they apply (False: the per-tick loop alone, the reference)."""
        check_method(method)
        self.swing_coupling = distribution.check_swing_coupling(swing_coupling)
        self.lrst_solver = check_lrst_solver(lrst_solver)
        self.compiled = bool(compiled)
        self.warm_starts = {} if warm_starts is None else warm_starts
        self.alpha = distribution.check_alpha(alpha)
        if not (np.isfinite(dt) and 0 < dt <= 0.1):
            raise ValueError(f"dt must be in (0, 0.1] s, got {dt}")
        if singular_threshold is None:  # the robot's own, relative to its stance
            singular_threshold = kinematics.singular_threshold(robot)
        if not (np.isfinite(singular_threshold) and singular_threshold >= 0):
            raise ValueError(f"singular_threshold must be >= 0, got {singular_threshold}")
        self.robot, self.method, self.dt, self.weights = robot, method, float(dt), weights
        self.singular_threshold = singular_threshold
        self.floor = manipulability_floor
        self.terrain = Flat() if terrain is None else terrain
        self.foothold_search = float(foothold_search)
        self.q = robot.check_configuration(robot.stance_q() if q0 is None else q0)
        self.contacts = kinematics.gripper_tasks(robot, self.q)
        self.base0 = robot.base_placement(self.q)
        self.data = robot.new_data()
        self.t = 0.0
        self.rows_t, self.rows_q, self.rows_v, self.rows_xb = [], [], [], []
        self.commands: list[GripperCommand] = []
        self.phases: list[PhaseSpan] = []
        self.swings: list[SwingReport] = []
        self.verdict: PlanVerdict = PlanVerdict.OK
        self.failure: PlanFailure | None = None
        self.qp = distribution.qp_distributor(robot) if method == "ramp_qp" else None
        self.alphas_applied: list[AlphaApplied] = []  # ramp_qp's, segment by segment

    # --- recording and integration ------------------------------------------------------
    def _record(self, q, xdot_b, vel) -> np.ndarray:
        """Append one tick; returns its Pinocchio velocity v."""
        v = momentum.velocity_vector(self.robot, q, xdot_b, vel)
        self.rows_t.append(self.t)
        self.rows_q.append(q.copy())
        self.rows_v.append(v)
        self.rows_xb.append(np.asarray(xdot_b, float).copy())
        return v

    def _cut_short(self, exc: kinematics.IKError) -> None:
        """The verdict of what the limbs cannot do at this time: unreachable for a target
        outside a limb's workspace, else joint_limit; the IK's message (the limb, the target,
        the joints past their limits) its reason."""
        verdict = (PlanVerdict.UNREACHABLE if isinstance(exc, kinematics.UnreachableError)
                   else PlanVerdict.JOINT_LIMIT)
        self.verdict, self.failure = verdict, self._failure(exc, exc.limb, exc.target)

    def _failure(self, exc: Exception, limb, point) -> PlanFailure:
        return PlanFailure(f"t = {self.t:.2f} s: {exc}", limb,
                           None if point is None else tuple(float(v) for v in point))

    def _halt(self) -> None:
        """End the plan at rest at the tick recorded last (the configuration now): the motion
        out of it failed, so its velocity, joints and base, becomes zero."""
        self.rows_v[-1] = np.zeros_like(self.rows_v[-1])
        self.rows_xb[-1] = np.zeros_like(self.rows_xb[-1])
        self.t = self.rows_t[-1]

    def _ik_all(self, q, targets: dict) -> np.ndarray | None:
        """q with every limb in ``targets`` moved by IK onto its world task target; None (the
        plan cut short) if a limb cannot reach its target."""
        try:
            phis = limbs_ik_world(self.robot, q, targets)
        except kinematics.IKError as exc:
            self._cut_short(exc)
            return None
        q = np.array(q, dtype=float)
        for limb, phi in phis.items():
            q[self.robot.limbs[limb].q_idx] = phi
        return q

    def _compiled_ticks(self, limb, xdot_path, x_next, supports, alpha, h) -> int:
        """The segment's first ticks by segment.py's compiled calls, recorded as the per-tick
        loop records them (the MD methods on a free flyer; none for ramp_qp, the planar
        root, or ``compiled`` False); how many, the loop going on from there."""
        if not self.compiled or self.qp is not None or self.robot.root != "free_flyer":
            return 0
        coupled = self.method == "ramp" and alpha != 0.0
        alpha = alpha if coupled else 0.0
        scale = alpha if (not coupled or self.swing_coupling is
                          distribution.SwingCoupling.ALPHA) else 1.0
        ticks = segment(self.robot)(self.q, xdot_path, x_next, supports, limb, alpha, scale,
                                    distribution.DLS_EPS, h)
        self._append(ticks, h)
        return len(ticks.q)

    def _compiled_base_ticks(self, start, dp, dw, s, ds, h) -> int:
        """A base move's first ticks by segment.py's compiled calls, recorded as base_phase's
        loop records them (a free flyer's, ``compiled`` True); how many, the loop going on
        from there."""
        if (not self.compiled or self.robot.root != "free_flyer"
                or set(self.contacts) != set(self.robot.limb_names)):
            return 0
        ticks = base_segment(self.robot)(self.q, s, ds, start, dp, dw, self.contacts,
                                         distribution.DLS_EPS)
        self._append(ticks, h)
        return len(ticks.q)

    def _append(self, ticks, h) -> None:
        """Record the compiled ticks (segment.Ticks), h apart, and go on from their end."""
        for q, v, xdot_b in zip(ticks.q, ticks.v, ticks.xdot_b):
            self.rows_t.append(self.t)
            self.rows_q.append(q)
            self.rows_v.append(v)
            self.rows_xb.append(xdot_b)
            self.t += h
        if len(ticks.q):
            self.q = ticks.q_end

    def _restart_qp(self) -> None:
        """ramp_qp's QP started cold at each phase (QpDistributor.restart): a phase's ticks
        are then its inputs' alone, whatever was planned before, and the same whether one
        planner plans the whole crawl (plan_crawl) or each phase has its own (schedule.py)."""
        if self.qp is not None:
            self.qp.restart()

    def _tick_velocities(self, swing_limb, xdot_sw, alpha):
        robot, q = self.robot, self.q
        if self.method == "bl" or alpha == 0.0:
            return distribution.md_tick(robot, q, swing_limb, xdot_sw, 0.0, self.data)
        if self.method == "ramp":
            return distribution.md_tick(robot, q, swing_limb, xdot_sw, alpha, self.data,
                                        swing_coupling=self.swing_coupling)
        return self.qp.tick(q, swing_limb, xdot_sw, alpha, self.dt, self.floor)

    def _follow(self, limb, path, duration):
        """Integrate the distribution along ``path`` of the swing limb for ``duration``;
        False if IK failed.

        ramp_qp: where the limits bind, the QP leaves some momentum. A pass at alpha falls
        short if that residual changes from tick to tick by more than QP_SPIKE of the swing
        momentum's own largest change (linear and angular rows apart), if a tick's QP fails
        or if IK fails; the segment is then planned again at a lower constant fraction, by
        bisection on [0, alpha] (QP_BISECTIONS halvings: the largest fraction that passed,
        0 (the baseline) if none did), with a warning. Removing all the momentum until a
        speed limit binds, then suddenly much less, is a reaction spike above the
        baseline's; a constant fraction keeps the total momentum (1 - alpha') L_sw as smooth
        as the swing. Only the kept pass's warnings are raised."""
        alpha = self.alpha
        if self.qp is None or alpha == 0.0:
            return self._integrate(limb, path, duration, alpha)[0]
        mark = self._mark()
        kept = self._pass(limb, path, duration, alpha)
        if not kept.met:
            lo, hi, best = 0.0, alpha, None
            for _ in range(QP_BISECTIONS):
                mid = 0.5 * (lo + hi)
                self._rewind(mark)
                result = self._pass(limb, path, duration, mid)
                if result.met:
                    lo, best = mid, _KeptPass(result, self._mark(), self._rows_since(mark))
                else:
                    hi = mid
            self._rewind(mark)
            if best is None:
                kept = self._pass(limb, path, duration, 0.0)
            else:
                kept = best.result
                self._restore(best.end, best.rows)
            warnings.warn(f"ramp_qp: {limb}'s segment at {mark.t:.2f} s falls short of alpha "
                          f"{alpha:g} (limits bind); planned at alpha {lo:g}", RuntimeWarning,
                          stacklevel=2)
            alpha = lo
        for w in kept.warnings:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        self.alphas_applied.append(AlphaApplied(mark.t, self.t, alpha))
        return kept.ik_held

    def _pass(self, limb, path, duration, alpha) -> _Pass:
        """One pass at alpha, its warnings caught, not yet raised."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ok, met = self._integrate(limb, path, duration, alpha)
        return _Pass(ok, met, caught)

    def _mark(self) -> _Mark:
        return _Mark(self.q.copy(), self.t, len(self.rows_t), self.verdict, self.failure)

    def _rows_since(self, mark: _Mark) -> list[list]:
        n = mark.n_rows
        return [rows[n:] for rows in (self.rows_t, self.rows_q, self.rows_v, self.rows_xb)]

    def _rewind(self, mark: _Mark) -> None:
        self.q, self.t, n = mark.q.copy(), mark.t, mark.n_rows
        for rows in (self.rows_t, self.rows_q, self.rows_v, self.rows_xb):
            del rows[n:]
        self.verdict, self.failure = mark.verdict, mark.failure

    def _restore(self, end: _Mark, rows: list[list]) -> None:
        """Back to the end of a pass recorded by _mark and _rows_since."""
        for dest, src in zip((self.rows_t, self.rows_q, self.rows_v, self.rows_xb), rows):
            dest.extend(src)
        self.q, self.t, self.verdict, self.failure = end.q.copy(), end.t, end.verdict, end.failure

    def _integrate(self, limb, path, duration, alpha) -> tuple[bool, bool]:
        """(IK held throughout, ramp_qp met its target) of one pass at alpha."""
        n = max(1, int(round(duration / self.dt)))
        t_local = np.arange(n) * duration / n
        supports = {k: c for k, c in self.contacts.items() if k != limb}
        # The path's velocity at each tick and position at the next, in one call each.
        xdot_path = path.sample(t_local, 1)
        x_next = path.sample(t_local + duration / n)
        met = True
        res, lsw = [], []
        start = self._compiled_ticks(limb, xdot_path, x_next, supports, alpha, duration / n)
        for k in range(start, n):
            tick = self._tick_velocities(limb, xdot_path[k], alpha)
            met = met and tick.status == "ok"
            if tick.residual is not None:
                res.append(tick.residual)
                lsw.append(tick.swing_momentum)
            v = self._record(self.q, tick.xdot_b, tick.joint_velocities)
            q_next = pin.integrate(self.robot.model, self.q, v * (duration / n))
            targets = dict(supports)
            targets[limb] = x_next[k]
            q_next = self._ik_all(q_next, targets)
            if q_next is None:
                self._halt()  # at rest at this tick's configuration, the last admissible one
                return False, False
            self.q = q_next
            self.t += duration / n
        if len(res) > 1:
            d_res, d_sw = np.diff(res, axis=0), np.diff(lsw, axis=0)
            for rows in momentum.row_groups(self.robot):  # N s and N m s apart
                spike = np.linalg.norm(d_res[:, rows], axis=1).max()
                swing = np.linalg.norm(d_sw[:, rows], axis=1).max()
                scale = np.abs(np.asarray(lsw)[:, rows]).max()
                met = met and spike <= QP_SPIKE * swing + 1e-9 * scale  # (QP rounding)
        return True, met

    # --- phases -------------------------------------------------------------------------
    def _stand(self, duration):
        """Stand still for ``duration`` (a gripper opening or closing)."""
        zero = {n: np.zeros(3) for n in self.robot.limbs}
        for _ in range(int(round(duration / self.dt))):
            self._record(self.q, np.zeros(self.robot.nb), zero)
            self.t += self.dt

    def _warm_start(self, limb, start, goal):
        """Where the limb's LRST starts besides the lab's guess: its own last optimum (a gait
        repeats each limb's swing), else, on its first swing, its mirror limb's mirrored
        (Robot.mirror_partners, LrstWarmStart.mirrored), where both strides lie within
        MIRROR_STRIDE of each other's mirror image through the base's sagittal plane and
        this one has a direction along the surface (the swing's frame has). Either is only a
        start: where it fails the SQP starts again from the guess."""
        own = self.warm_starts.get(limb)
        partner = self.robot.mirror_partners.get(limb)
        if own is not None or partner not in self.warm_starts:
            return own
        theirs = self.warm_starts[partner]
        normal = robot_normal(self.robot)
        side = self.robot.base_placement(self.q).rotation[:, 1]
        stride = np.asarray(goal, dtype=float) - np.asarray(start, dtype=float)
        mirrored = np.asarray(theirs.stride) - 2.0 * float(side @ theirs.stride) * side
        along = stride - float(stride @ normal) * normal
        longer = max(float(np.linalg.norm(stride)), float(np.linalg.norm(mirrored)))
        if (np.linalg.norm(along) < 1e-6
                or np.linalg.norm(stride - mirrored) > np.sin(MIRROR_STRIDE) * longer):
            return None
        return theirs.mirrored()

    def leg_phase(self, limb, stride_vec, height, lift, lift_time, curve_period,
                  grip_time=0.0):
        """Release, stand for grip_time, lift, swing (LRST or the baseline), lower, grasp,
        stand for grip_time. False if the plan was cut short: at a foothold out of reach (or
        the joint limits) before the release, the limb still grasping; else where the
        motion failed, the gripper open and never told to grasp."""
        self._restart_qp()
        robot, n_hat = self.robot, robot_normal(self.robot)
        t0 = self.t
        contact = self.contacts[limb]
        n_start = n_goal = n_hat
        goal_contact = contact + stride_vec
        if robot.root == "free_flyer":
            # the foothold on the surface, not at the start's height: a grasp a little above
            # it would otherwise carry over to the next foothold and add up, step by step,
            # beyond the grasp tolerance. Each gripper lifts off and lands along its grasp's
            # own normal.
            try:
                foothold = find_foothold(self.terrain, goal_contact, robot.description
                                         .grippers[limb], n_hat, limb, self.foothold_search)
            except FootholdError as exc:
                self.verdict = PlanVerdict.NO_FOOTHOLD
                self.failure = self._failure(exc, exc.limb, exc.nominal)
                return False
            goal_contact, n_goal = foothold.point, foothold.normal
            n_start = self.terrain.normal(contact)[0]
        lifted = contact + lift * n_start
        goal = goal_contact + lift * n_goal
        try:
            check_footholds(robot, self.q, limb, lifted, goal)  # up front: nothing moves
        except kinematics.IKError as exc:
            self._cut_short(exc)
            return False
        self.commands.append(GripperCommand(t0, limb, grasp=False))
        ok = True
        self._stand(grip_time)
        if lift_time > 0 and lift > 0:
            ok = self._follow(limb, _Line(contact, lifted, lift_time), lift_time)
        info = SwingReport(limb, t0)
        if ok:
            start = kinematics.gripper_tasks(robot, self.q)[limb]
            # on a terrain, the swing clears the ground under it by half the lift (clearance.py:
            # at its ends it is a lift above its grasps)
            terrain = self.terrain if robot.root == "free_flyer" else None
            clearance = 0.5 * lift
            if self.method == "bl":
                if terrain is None:
                    sw = baseline_swing(start, goal, height, curve_period, robot.surface_normal)
                else:
                    n = n_samples(curve_period)
                    sw = clear_baseline(terrain, start, goal, height, curve_period,
                                        robot.surface_normal, clearance,
                                        np.arange(n + 1) * curve_period / n)
            else:
                try:
                    with warnings.catch_warnings(record=True) as caught:
                        warnings.simplefilter("always")
                        res = lrst_swing(robot, self.q, limb, goal, height, curve_period,
                                         self.weights, start=start, terrain=terrain,
                                         clearance=clearance, solver=self.lrst_solver,
                                         warm=self._warm_start(limb, start, goal))
                except kinematics.IKError as exc:  # no admissible swing from here: a goal
                    # the lift's base motion put out of the limits, or neither LRST nor
                    # the baseline inside them
                    res = sw = None
                    self._cut_short(exc)
                for w in caught:
                    warnings.warn(w.message, w.category, stacklevel=3)
                if res is not None:
                    sw = res.swing
                    if res.warm is not None:
                        self.warm_starts[limb] = res.warm
                    info.lrst_status, info.lrst_success = res.status, res.success
                    info.lrst_solve_s, info.lrst_cost = res.solve_time_s, res.cost
                    info.lrst_solver = res.solver
            if sw is not None:
                info.t_swing = self.t
                ok = self._follow(limb, sw, curve_period)
            else:
                ok = False
        if ok and lift_time > 0 and lift > 0:
            ok = self._follow(limb, _Line(goal, goal_contact, lift_time), lift_time)
        if ok:
            self.contacts[limb] = goal_contact
            self.commands.append(GripperCommand(self.t, limb, grasp=True))
            self._stand(grip_time)
        info.t1 = self.t
        self.swings.append(info)
        self.phases.append(PhaseSpan("leg", t0, self.t, limb))
        return ok

    def base_phase(self, target: pin.SE3, duration):
        self._restart_qp()
        robot = self.robot
        t0 = self.t
        start = robot.base_placement(self.q)
        n = max(1, int(round(duration / self.dt)))
        dp = target.translation - start.translation
        dw = pin.log3(start.rotation.T @ target.rotation)  # body-frame rotation vector
        s_all, ds_all = _quintic_s(np.arange(n + 1) / n)  # the timing of every tick at once
        first = self._compiled_base_ticks(start, dp, dw, s_all[:n], ds_all[:n] / duration,
                                          duration / n)
        for k in range(first, n + 1):
            s, ds = float(s_all[k]), float(ds_all[k]) / duration
            rot = start.rotation @ pin.exp3(s * dw)
            pose = pin.SE3(rot, start.translation + s * dp)
            q = robot.with_base(self.q, pose)
            q = self._ik_all(q, self.contacts)
            if q is None:
                if k:  # at rest at the last tick recorded (at self.q)
                    self._halt()
                return False
            self.q = q
            if k == n:  # the final pose: the next phase records it
                break
            xdot_b = np.concatenate([dp * ds, rot @ dw * ds])[robot.rows]
            self._record(q, xdot_b, distribution.still_grippers(robot, q, xdot_b, self.data))
            self.t += duration / n
        self.phases.append(PhaseSpan("base", t0, self.t))
        return True

    # --- result -------------------------------------------------------------------------
    def finish(self) -> Plan:
        robot = self.robot
        zero = {n: np.zeros(3) for n in robot.limbs}
        if not self.rows_t or self.t > self.rows_t[-1] + 1e-12:  # (_halt ended it already)
            self._record(self.q, np.zeros(robot.nb), zero)  # rest at the end
        chains = list(robot.limbs.values())
        t, q, v = np.array(self.rows_t), np.array(self.rows_q), np.array(self.rows_v)
        diag = diagnose(robot, t, q, v, self.commands, self.swings, self.singular_threshold)
        diag.alpha_applied = list(self.alphas_applied)
        if self.verdict != PlanVerdict.OK:  # what cut the plan short
            diag.verdict, diag.failure = self.verdict, self.failure
        plan = Plan(robot.name, self.method, self.alpha if self.method != "bl" else 0.0,
                    self.dt, t, q, v, np.array(self.rows_xb), robot.joint_names,
                    np.concatenate([chain.q_idx for chain in chains]),
                    np.concatenate([chain.v_idx for chain in chains]),
                    diag, self.commands, self.phases)
        if diag.verdict != PlanVerdict.OK:
            warnings.warn(f"{robot.name} plan ({self.method}, alpha {self.alpha}) is flagged "
                          f"{diag.verdict}: {diag.reason}", RuntimeWarning, stacklevel=3)
        return plan


def robot_normal(robot: Robot) -> np.ndarray:
    return np.asarray(robot.surface_normal, dtype=float)


def plan_crawl(robot: Robot, gait: CrawlGait = CrawlGait(), method: str = "ramp",
               alpha: float = 0.5, cycles: int = 1, dt: float = 0.01, q0=None,
               weights: LrstWeights = LrstWeights(), singular_threshold: float | None = None,
               manipulability_floor: float = 0.0, terrain=None,
               swing_coupling=distribution.SwingCoupling.ALPHA,
               warm_starts: dict | None = None, lrst_solver=LrstSolver.SQP,
               compiled: bool = True) -> Plan:
    """``cycles`` cycles of the crawl gait from q0 (default: the stance, on ``terrain`` if
    one is given: ground.stance_on), method "bl" | "ramp" | "ramp_qp" at alpha; each base
    move follows the ground under the grippers (ground.follow_ground). ``warm_starts``: the
    limbs' last LRST optima (PhasePlanner), read and updated; by default the crawl's own.
    ``compiled``: PhasePlanner's."""
    if robot.root != "free_flyer":
        raise ValueError(f"the crawl gait needs a legged 3-D robot, not {robot.name}")
    gait.validate(robot.limbs)
    if int(cycles) != cycles or cycles < 1:
        raise ValueError(f"cycles must be a positive integer, got {cycles}")
    if q0 is None and terrain is not None:
        q0 = stance_on(robot, terrain)
    p = PhasePlanner(robot, method, alpha, dt, q0, weights, singular_threshold,
                     manipulability_floor, terrain, swing_coupling=swing_coupling,
                     warm_starts=warm_starts, lrst_solver=lrst_solver, compiled=compiled)
    d = unit_direction(gait.direction)
    contacts0 = np.array(list(p.contacts.values()))
    ok, k = True, 0
    for _ in range(int(cycles)):
        for limb in gait.order:
            ok = p.leg_phase(limb, gait.stride * d, gait.step_height, gait.lift,
                             gait.lift_time, gait.curve_period, gait.grip_time)
            if not ok:
                break
            k += 1
            nominal = pin.SE3(p.base0.rotation, p.base0.translation + k * gait.base_move * d)
            ok = p.base_phase(follow_ground(p.terrain, nominal, contacts0,
                                            np.array(list(p.contacts.values()))),
                              gait.base_period)
            if not ok:
                break
        if not ok:
            break
    return p.finish()


def plan_single_step(robot: Robot, step: SingleStep = SingleStep(), method: str = "ramp",
                     alpha: float = 0.5, dt: float = 0.01, q0=None,
                     weights: LrstWeights = LrstWeights(), singular_threshold: float | None = None,
                     manipulability_floor: float = 0.0,
                     swing_coupling=distribution.SwingCoupling.ALPHA,
                     lrst_solver=LrstSolver.SQP) -> Plan:
    """The dual-arm single step: one swing of ``step.limb``, the other limb bolted."""
    step.validate(robot.limbs)
    p = PhasePlanner(robot, method, alpha, dt, q0, weights, singular_threshold,
                     manipulability_floor, swing_coupling=swing_coupling,
                     lrst_solver=lrst_solver)
    d = unit_direction(step.direction)
    p.leg_phase(step.limb, step.stride * d, step.step_height, 0.0, 0.0, step.curve_period,
                step.grip_time)
    return p.finish()
