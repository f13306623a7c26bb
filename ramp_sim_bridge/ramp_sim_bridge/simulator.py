"""The simulator core (ROS-free): dynamics + gripper contacts + the ground + joint control,
stepped at a fixed physics rate, with a list of events (grasped, released, grasp_failed,
detached, error).

Time is simulation time in seconds from 0. ``step(n)`` advances n physics steps; commands
(trajectories, grasp / release) take effect at the next step, a grasp ``grip_close_time``
later (SimParams: the gripper closing). One step loop serves every robot: grasp forces
(``contact``), a bolted limb's torsion, the ground's penalty contact where it is touched
(``ground_contact``), the joint controller's torques (``joint_control``), one integration
step (``dynamics``); each class keeps the buffers its part of the step needs. The ground is
a terrain (``ramp_planner.terrain``), as the robot holds it (``ramp_planner.ground``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from ramp_msgs_py.enums import GripperState
from ramp_planner.description import ControlMode
from ramp_planner.ground import Plane, stance_on, surface_for
from ramp_planner.robots import Robot
from ramp_planner.terrain import Terrain

from . import compiled_step
from .commands import Command, GripperCommand, TrajectoryCommand, UnreadableCommand
from .contact import ContactSet, Detachment
from .dynamics import FloatingDynamics
from .events import Event, EventKind
from .ground_contact import GroundContact
from .joint_control import PDTorque, TrajectoryError, TrajectoryFollower, VelocityServo, \
    make_trajectory
from .sensor import WrenchSensor

G0 = 9.80665  # m/s^2, one standard gravity



@dataclass
class SimParams:
    """Physics and control parameters; ``validate`` names any bad value."""

    contact_stiffness: float = 4000.0     # N/m (the paper, Sec. III-A)
    contact_damping: float = 1.0          # N s/m (the paper, Sec. III-A)
    # N and m; None: each gripper's, from the robot description
    holding_force: float | None = None
    gravity: float = 1e-6 * G0            # m/s^2 along world -z (1e-6 G)
    physics_rate: float = 1000.0          # Hz
    grasp_tolerance: float | None = None  # m from the surface for a grasp to succeed
    pd_kp: float = 3.0                    # PD torque loop (HubRobo): stiffness, N m/rad
    pd_kd: float = 0.05                   # PD torque loop: damping, N m s/rad
    velocity_kp: float = 5.0              # velocity control (dual-arm): position gain, 1/s
    velocity_kv: float = 5.0              # velocity servo: gain, N m s/rad
    torsional_stiffness: float = 50.0     # N m/rad, bolted limb only
    # N m s/rad, bolted limb only: damping ratio about 0.6 on the dual-arm's wrist (its
    # lightest effective inertia, 5e-4 kg m^2), and stable at 1 kHz (_check_step)
    torsional_damping: float = 0.2
    initial_grasp: bool = True            # start with every gripper grasping at the stance
    # s from a grasp command until the gripper holds: a gripper closing (its spines), as the
    # gait's grip_time standstill assumes; meanwhile it is open (the ground pushes it), then
    # it grasps where it is then (if within its tolerance). 0 (the default): at the command.
    # A landing gripper bounces on the stiff, lightly damped ground for some 50 ms; grasped
    # at once it is caught moving (ramp_sim_bridge/README.md, "Gripper closing"). Keep it
    # below the gait's grip_time less the planner's check before the next motion
    # (handshake.MIN_MARGIN, 0.04 s) and the state's publish period (0.01 s), or grasps
    # pause the plan (at 0.05 s of the gaits' 0.1, a quarter of the hexapod's did). A bolted
    # limb and the initial grasp: at once.
    grip_close_time: float = 0.0
    # Coulomb's coefficient between the ground and a point that touches it where it does not
    # grasp (an open gripper, a knee; ground_contact). 0 (the default): none, the points
    # slide freely. Frictionless is the paper's premise, not a measurement: it motivates
    # RAMP by the friction of a surface to be explored being unknown beforehand (its Sec. I),
    # so the planner counts on none; a study of a surface's friction sets its own.
    ground_friction: float = 0.0
    # s: a trajectory starting further ahead of the clock is refused. A planner stamps its
    # phases a fraction of a second ahead; decades ahead is a sender on wall time.
    max_start_ahead: float = 10.0
    # as joint_trajectory_controller's option of that name: a new trajectory starts from the
    # last setpoint, not the measured state. The planner's trajectories replace each other
    # mid-plan (a phase joined on, a gate passed); from the measured state, the tracking error
    # at that instant would become a jump of the setpoint
    interpolate_from_desired_state: bool = True
    # What an ideal emulation leaves out of the hardware (all off by default): the velocity
    # drive's bandwidth, a first-order lag of this time constant on its command, s (velocity
    # control only); the F/T sensors' noise, each axis's standard deviation per physics step,
    # N and N m, and their interface's low-pass corner, Hz (0: none); the noise's seed.
    servo_lag: float = 0.0
    wrench_noise_force: float = 0.0
    wrench_noise_moment: float = 0.0
    wrench_filter_cutoff: float = 0.0
    noise_seed: int = 0
    # the common step (grips on their springs, nothing else near the ground, PD torque
    # control) as one compiled function around ABA (compiled_step); False: every step in
    # numpy and Pinocchio calls, the reference path. The same physics, to rounding.
    compiled_step: bool = True

    @classmethod
    def for_robot(cls, robot: Robot, **overrides) -> "SimParams":
        """The robot description's gains (its grippers' own holding force and tolerance
        stay None: per gripper), then ``overrides``. A planar robot floats on its table:
        gravity is out of its plane."""
        c = robot.description.control
        base = dict(pd_kp=c.pd_kp, pd_kd=c.pd_kd, velocity_kp=c.velocity_kp,
                    velocity_kv=c.velocity_kv)
        if robot.root == "planar":
            base["gravity"] = 0.0
        base.update(overrides)
        return cls(**base)

    def validate(self) -> "SimParams":
        checks = {
            "contact_stiffness": self.contact_stiffness > 0.0,
            "contact_damping": self.contact_damping >= 0.0,
            "holding_force": self.holding_force is None or self.holding_force > 0.0,
            "gravity": self.gravity >= 0.0,
            "physics_rate": self.physics_rate >= 100.0,
            "grasp_tolerance": self.grasp_tolerance is None or self.grasp_tolerance > 0.0,
            "pd_kp": self.pd_kp >= 0.0,
            "pd_kd": self.pd_kd >= 0.0,
            "velocity_kp": self.velocity_kp >= 0.0,
            "velocity_kv": self.velocity_kv >= 0.0,
            "torsional_stiffness": self.torsional_stiffness >= 0.0,
            "torsional_damping": self.torsional_damping >= 0.0,
            "max_start_ahead": self.max_start_ahead > 0.0,
            "servo_lag": self.servo_lag >= 0.0,
            "wrench_noise_force": self.wrench_noise_force >= 0.0,
            "wrench_noise_moment": self.wrench_noise_moment >= 0.0,
            "wrench_filter_cutoff": 0.0 <= self.wrench_filter_cutoff < self.physics_rate / 2,
            "noise_seed": self.noise_seed >= 0,
            "grip_close_time": self.grip_close_time >= 0.0,
            "ground_friction": self.ground_friction >= 0.0,
        }
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"parameter {f.name} = {value} is not finite")
        bad = [f"{name} = {getattr(self, name)}" for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError("invalid simulator parameters: " + "; ".join(bad) +
                             " (stiffness, holding force, tolerance > 0; rate >= 100 Hz; "
                             "damping, gravity, gains, lag, noise, seed, closing time, "
                             "friction >= 0; "
                             "the filter's cutoff below half the physics rate)")
        return self


def effective_inertias(robot: Robot, q: np.ndarray) -> tuple[float, float]:
    """The lightest effective mass and rotational inertia that any gripper shows at q: the
    smallest eigenvalues of the operational-space inertia (J M^-1 J^T)^-1 of its linear and
    angular rows (in the plane: x, y and z-rotation)."""
    model, data = robot.model, robot.new_data()
    mass = pin.crba(model, data, q)
    mass_inv = np.linalg.inv(np.triu(mass) + np.triu(mass, 1).T)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    lin_rows, ang_rows = ([0, 1, 2], [3, 4, 5]) if robot.root == "free_flyer" else ([0, 1], [5])
    m_min, i_min = np.inf, np.inf
    for lb in robot.limbs.values():
        jac = pin.getFrameJacobian(model, data, lb.frame_id, pin.LOCAL_WORLD_ALIGNED)
        for rows, kind in ((lin_rows, "m"), (ang_rows, "i")):
            j = jac[rows]
            lam_min = 1.0 / np.max(np.linalg.eigvalsh(j @ mass_inv @ j.T))
            if kind == "m":
                m_min = min(m_min, lam_min)
            else:
                i_min = min(i_min, lam_min)
    return float(m_min), float(i_min)


def _check_step(robot: Robot, p: SimParams, dt: float, q: np.ndarray) -> None:
    """Refuse a physics step too long for the contact springs and dampers. Symplectic Euler
    with the damper on the last step's velocity is stable for (dt w)^2 + 2 dt d / m < 4,
    w^2 = k / m; m is the lightest effective mass (inertia, for a bolted limb's torsion) any
    gripper shows at the start; we keep a factor of 2 of margin, since it varies with the
    posture. The ground's penalty contact has the same spring and damper, at points no
    lighter (a knee is nearer the base than its gripper): it is covered too."""
    m, inertia = effective_inertias(robot, q)
    springs = [("contact_stiffness", "contact_damping", p.contact_stiffness, p.contact_damping,
                m, "kg")]
    if robot.description.bolted:
        springs.append(("torsional_stiffness", "torsional_damping", p.torsional_stiffness,
                        p.torsional_damping, inertia, "kg m^2"))
    for k_name, d_name, k, d, mass, unit in springs:
        index = dt * dt * k / mass + 2.0 * dt * d / mass
        if index >= 2.0:
            # the smallest rate with index < 2: solve k x^2 + 2 d x - 2 m = 0 for x = dt
            dt_max = (-2 * d + math.sqrt(4 * d * d + 8 * k * mass)) / (2 * k) if k > 0 \
                else mass / d
            raise ValueError(
                f"{k_name} = {k:g} and {d_name} = {d:g} are too stiff for physics_rate = "
                f"{p.physics_rate:g} Hz (dt^2 k/m + 2 dt d/m = {index:.2f}, at most 2 with "
                f"m = {mass:.4g} {unit}, the lightest effective inertia at a gripper): raise "
                f"physics_rate above {1.0 / dt_max:.0f} Hz")


def _knee_frames(robot: Robot) -> list[int]:
    """Each limb's knee as a ground contact sees it: Pinocchio's JOINT frame of the joint
    that carries the gripper frame (its origin is the upper end of the distal link)."""
    model = robot.model
    out = []
    for lb in robot.limbs.values():
        name = model.names[model.frames[lb.frame_id].parentJoint]
        out.append(model.getFrameId(name, pin.FrameType.JOINT))
    return out


# Steps whose setpoints are sampled at once (a block's setpoints are known when it starts:
# commands only change between calls of ``step``).
BLOCK = 1000


class GripperReading(NamedTuple):
    """One gripper's contact now: its state, |F| and pull (N), and the margin (N) of its
    holding force over the pull (None for a bolted limb: it cannot detach)."""

    limb: str
    state: GripperState
    force_N: float
    pull_N: float
    margin_N: float | None


class Simulator:
    """One emulated robot on its ground. Public state: ``t``, ``q``, ``v`` (Pinocchio
    layout), gripper ``states``, ``forces`` / ``moments`` (what the surface applies on the
    robot at each gripper's grasp, world frame), ``ground_forces`` (the penalty contacts' of
    ``ground.labels``: each gripper, then each knee of a legged robot), ``tau_full`` (joint
    efforts on the joint rows of v), and ``events`` (oldest first).

    ``terrain`` (None: flat, z = 0) gives the ground, ``surface`` (``ground.surface_for``:
    the terrain, or the plane of a wall robot's surface); without ``q0`` the robot starts at
    its stance on it (``ground.stance_on``: every gripper on the surface, so that the initial
    grasps succeed on rough ground too)."""

    def __init__(self, robot: Robot, params: SimParams | None = None,
                 q0: np.ndarray | None = None, terrain: Terrain | None = None):
        self.robot = robot
        self.params = (params or SimParams.for_robot(robot)).validate()
        p = self.params
        self.dt = 1.0 / p.physics_rate
        self.surface = surface_for(robot, terrain)
        q0 = stance_on(robot, terrain) if q0 is None else q0
        _check_step(robot, p, self.dt, q0)
        self.t = 0.0
        self.steps = 0
        self.limbs = robot.limb_names
        knees = _knee_frames(robot) if not isinstance(self.surface, Plane) else []
        self.dyn = FloatingDynamics(robot, q0, p.gravity, extra_frames=knees)
        self.ground = GroundContact(
            self.surface, [f"{lb} gripper" for lb in self.limbs]
            + ([f"{lb} knee" for lb in self.limbs] if knees else []),
            p.contact_stiffness, p.contact_damping, self.dyn.rows, p.ground_friction)
        grippers = robot.description.grippers
        holding = [p.holding_force or grippers[limb].holding_force for limb in self.limbs]
        tolerance = [p.grasp_tolerance or grippers[limb].grasp_tolerance for limb in self.limbs]
        self.contacts = ContactSet(self.limbs, robot.description.bolted, robot.surface_normal,
                                   p.contact_stiffness, p.contact_damping, holding, tolerance,
                                   self.dt, p.torsional_stiffness, p.torsional_damping,
                                   self.surface)
        self.joint_names = robot.joint_names
        # Internally joints are in the model's order (one block after the base); the public
        # accessors return them in robot.joint_names order.
        model = robot.model
        n = len(self.joint_names)
        self._qs, self._vs = self.dyn.q_joints, self.dyn.v_joints
        self._model_joints = tuple(model.names[j] for j in range(2, model.njoints))
        self._perm = np.array([self._model_joints.index(j) for j in self.joint_names])
        effort = model.effortLimit[self._vs].copy()
        speed = model.velocityLimit[self._vs].copy()
        self.tau_full = np.zeros(model.nv)
        tau = self.tau_full[self._vs]  # the controller writes its torques there
        self.control = robot.description.control.mode
        if self.control is ControlMode.PD_TORQUE:
            if p.servo_lag > 0.0:
                raise ValueError(f"servo_lag = {p.servo_lag}: the lag of a velocity drive's "
                                 f"command; {robot.name}'s joints are PD torque controlled")
            self.controller = PDTorque(np.full(n, p.pd_kp), np.full(n, p.pd_kd), effort, tau)
        else:
            self.controller = VelocityServo(np.full(n, p.velocity_kp), np.full(n, p.velocity_kv),
                                            speed, effort, tau, p.servo_lag, self.dt)
        self.sensor = WrenchSensor(len(self.limbs), self.dt, p.wrench_noise_force,
                                   p.wrench_noise_moment, p.wrench_filter_cutoff, p.noise_seed)
        self.follower = TrajectoryFollower(self.dyn.q[self._qs])
        self.events: list[Event] = []
        self._closing: dict[int, int] = {}  # a closing gripper's limb index: the step it holds
        self._close_steps = int(round(p.grip_close_time / self.dt))
        self._torsion = bool(self.contacts.bolted.any())
        self.dyn.update_kinematics()
        self._compiled = None
        self.compiled_reason = "off (compiled_step false)"  # why steps are not compiled
        if p.compiled_step:
            self.compiled_reason = compiled_step.supported(robot, self.controller,
                                                           self.contacts, self.sensor.active)
            if not self.compiled_reason:
                self._compiled = compiled_step.CompiledStep(
                    robot, self.dyn, self.contacts, self.ground, self.controller,
                    self.tau_full, self.dt)
        if p.initial_grasp:
            for i in range(len(self.limbs)):
                self._close(i)
        self.ground.exclude(self.contacts.grasping)

    # --- commands -------------------------------------------------------------------------
    def apply(self, command: Command) -> bool:
        """Carry out a queued command; whether it was accepted."""
        if isinstance(command, TrajectoryCommand):
            return self.set_trajectory(*command)
        if isinstance(command, GripperCommand):
            return self.command_gripper(command.limb, command.grasp)
        if isinstance(command, UnreadableCommand):
            self.emit(EventKind.ERROR, what="command rejected", reason=command.reason)
            return False
        raise TypeError(f"not a simulator command: {command!r}")

    def set_trajectory(self, names, times, positions, velocities=None,
                       start: float = 0.0) -> bool:
        """Accept a trajectory (start 0 = now), or reject it with an ``error`` event: then the
        joints stop where their setpoint is now (what is left of the previous trajectory
        came from the same sender, which has lost its way). Returns whether it was
        accepted."""
        model = self.robot.model
        try:
            traj = make_trajectory(self._model_joints, names, times, positions, velocities, start,
                                   model.lowerPositionLimit[self._qs],
                                   model.upperPositionLimit[self._qs],
                                   model.velocityLimit[self._vs])
            if self.params.interpolate_from_desired_state:
                self.follower.sample(self.t)
                q_from, v_from = self.follower.q_des.copy(), self.follower.v_des.copy()
            else:
                q_from, v_from = self.dyn.q[self._qs].copy(), self.dyn.v[self._vs].copy()
            self.follower.accept(traj, self.t, q_from, v_from, self.params.max_start_ahead)
        except TrajectoryError as exc:
            self.follower.hold(self.t)
            self.emit(EventKind.ERROR, what="trajectory rejected", reason=str(exc))
            return False
        return True

    def command_gripper(self, limb: str, grasp: bool) -> bool:
        """Grasp (succeeds only at the surface, else a ``grasp_failed`` event; after
        grip_close_time, if any: True then, the outcome's event to come) or release (also of
        a gripper still closing: it stays open)."""
        c = self.contacts
        i = c.index(limb)
        if not grasp:
            self._closing.pop(i, None)
            if c.bolted[i]:
                self.emit(EventKind.ERROR, what="release refused", limb=limb,
                          reason="the limb is bolted")
                return False
            if c.state[i] != GripperState.OPEN:
                c.release(i)
                self.ground.exclude(c.grasping)
                self.emit(EventKind.RELEASED, limb=limb)
            return True
        if c.state[i] == GripperState.GRASPING:
            return True
        if self._close_steps and not c.bolted[i]:
            self._closing.setdefault(i, self.steps + self._close_steps)  # (closing already)
            return True
        return self._close(i)

    def _close(self, i: int) -> bool:
        """Gripper i grasps where it is now, if within its tolerance of the surface (a
        ``grasped`` event), else a ``grasp_failed`` event."""
        c, limb = self.contacts, self.limbs[i]
        self.dyn.update_kinematics()
        p = self.dyn.P[i].copy()
        # the ground's springs on the open gripper taken over by the grasp's (contact.grasp)
        anchor = None if c.bolted[i] else self.ground.rest_point(i, p)
        if c.grasp(i, p, self.dyn.R[i].copy(), anchor=anchor):
            self.ground.exclude(c.grasping)
            self.emit(EventKind.GRASPED, limb=limb, point=p.round(6).tolist())
            return True
        self.emit(EventKind.GRASP_FAILED, limb=limb, height_m=round(c.distance(p), 6),
                  tolerance_m=float(c.grasp_tolerance[i]))
        return False

    # --- stepping -------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance n physics steps (a closing gripper grasps between two, at its step)."""
        while n > 0:
            k = min(n, BLOCK)
            if self._closing:
                k = max(1, min(k, min(self._closing.values()) - self.steps))
            self._run(self.follower.sample_many((self.steps + np.arange(k)) * self.dt))
            n -= k
            for i in [i for i, due in self._closing.items() if due <= self.steps]:
                del self._closing[i]
                self._close(i)

    def _run(self, setpoints: np.ndarray) -> None:
        """One physics step per setpoint ((k, 2, n)): compiled where it can be
        (compiled_step), else the reference path."""
        if self._compiled is None:
            self._run_reference(setpoints)
            return
        start = self.steps

        def reference(i: int, j: int) -> None:
            self.steps = start + i
            self._run_reference(setpoints[i:j])

        self._compiled.run(setpoints, reference)
        self.steps = start + len(setpoints)
        self.t = self.steps * self.dt

    def _run_reference(self, setpoints: np.ndarray) -> None:
        """One physics step per setpoint ((2, n): q_des over v_des): the contact forces at
        the grippers' placements (detaching the grips pulled off), a bolted limb's torsion,
        the ground's pushes where it is touched, the joint controller's torques, and one step
        of the dynamics."""
        dyn, contacts, controller = self.dyn, self.contacts, self.controller
        tau, dt, P, R, F = self.tau_full, self.dt, dyn.P, dyn.R, contacts.force
        moments = contacts.moment if self._torsion else None
        # bound once: the loop's cost is mostly the interpreter's, per step
        kinematics, forces, wrenches = dyn.update_kinematics, contacts.forces, \
            dyn.set_gripper_wrenches
        touches, push = self.ground.touches, self._push
        joint_state, control, integrate = dyn.joint_state, controller.__call__, dyn.step
        damping = controller.damping  # updated in place by the controller
        sense = self._sense if self.sensor.active else None
        steps = self.steps
        for setpoint in setpoints:
            kinematics()
            for d in forces(P):
                self.t = steps * dt
                self._detached(d)
            if moments is not None:
                contacts.torsions(R, dyn.gripper_velocities()[:, 3:])
            wrenches(F, moments)
            touch = touches()
            if touch is not None:
                push(touch)
            if sense is not None:
                sense()
            control(setpoint, joint_state())
            integrate(tau, dt, damping)
            steps += 1
        self.steps, self.t = steps, steps * dt

    def _detached(self, d: Detachment) -> None:
        """A grip failed this step: its event, with the pull's parts and
        the ground points that touched in the step before (what may have jolted the robot);
        the gripper now meets the ground as any open one."""
        touching = [label for label, f in zip(self.ground.labels, self.ground.force)
                    if f.any()]
        self.ground.exclude(self.contacts.grasping)
        self.emit(EventKind.DETACHED, limb=d.limb, pull_N=round(d.pull, 6),
                  spring_pull_N=round(d.spring, 6), damper_pull_N=round(d.damper, 6),
                  ground_touching=touching)

    def _sense(self) -> None:
        self.sensor.sample(self.surface_forces, self.contacts.moment)

    def _push(self, touch) -> None:
        """The ground's penalty forces on the points it touches, onto their bodies."""
        dyn = self.dyn
        dyn.add_point_forces(touch.index, touch.points,
                             self.ground.forces(touch, dyn.point_velocities(touch.index)))

    # --- observables ----------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        return self.dyn.q

    @property
    def v(self) -> np.ndarray:
        return self.dyn.v

    @property
    def forces(self) -> np.ndarray:
        return self.contacts.force

    @property
    def moments(self) -> np.ndarray:
        return self.contacts.moment

    @property
    def ground_forces(self) -> np.ndarray:
        """The ground's penalty forces of this step on ``ground.labels`` (world; zero off
        contact)."""
        return self.ground.force

    @property
    def surface_forces(self) -> np.ndarray:
        """What the surface applies on the robot at each gripper (world): its grasp's force,
        or the ground's push on it while it is open (a gripper's wrench topic)."""
        return self.contacts.force + self.ground.force[:len(self.limbs)]

    @property
    def measured_wrenches(self) -> tuple[np.ndarray, np.ndarray]:
        """(forces, moments) as the grippers' F/T sensors read ``surface_forces`` and
        ``moments`` (the truth where the sensor model is off: SimParams' wrench_*)."""
        if self.sensor.active:
            return self.sensor.forces, self.sensor.moments
        return self.surface_forces, self.contacts.moment

    @property
    def states(self) -> dict[str, GripperState]:
        return {limb: GripperState(int(s)) for limb, s in zip(self.limbs, self.contacts.state)}

    def joint_positions(self) -> np.ndarray:
        return self.dyn.q[self._qs][self._perm]

    def joint_velocities(self) -> np.ndarray:
        return self.dyn.v[self._vs][self._perm]

    def joint_efforts(self) -> np.ndarray:
        return self.tau_full[self._vs][self._perm]

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Base position and orientation quaternion (x, y, z, w), world frame."""
        m = self.robot.base_placement(self.dyn.q)
        return m.translation.copy(), pin.Quaternion(m.rotation).coeffs().copy()

    def base_twist(self) -> tuple[np.ndarray, np.ndarray]:
        """Base linear and angular velocity in the base frame (as in nav_msgs/Odometry)."""
        v = np.zeros(6)
        v[self.robot.rows] = self.dyn.v[:self.robot.nb]
        return v[:3], v[3:]

    def is_finite(self) -> bool:
        """Whether the state, the contact wrenches and the efforts are all finite (a step
        that diverged makes them inf or NaN)."""
        return bool(np.isfinite(self.q).all() and np.isfinite(self.v).all()
                    and np.isfinite(self.forces).all() and np.isfinite(self.moments).all()
                    and np.isfinite(self.tau_full).all())

    def gripper_readings(self) -> list[GripperReading]:
        c = self.contacts
        return [GripperReading(limb, GripperState(int(c.state[i])),
                               float(np.linalg.norm(c.force[i])), float(c.pull[i]),
                               None if c.bolted[i] else c.holding_force[i] - float(c.pull[i]))
                for i, limb in enumerate(self.limbs)]

    def energy(self) -> float:
        """Kinetic + gravity potential + the grasping contacts' and the ground's penalty
        springs' energy (J)."""
        c = self.contacts
        self.dyn.update_kinematics()
        stretch = (self.dyn.P - c.anchor)[c.grasping]
        spring = 0.5 * c.k * float(np.sum(stretch ** 2)) + self.ground.energy()
        return self.dyn.kinetic_energy() + self.dyn.potential_energy() + spring

    def pop_events(self) -> list[Event]:
        out, self.events = self.events, []
        return out

    def emit(self, kind: EventKind, **fields) -> Event:
        """Queue an event (ramp/events) at the current simulation time."""
        event = Event(round(self.t, 6), EventKind(kind), fields)
        self.events.append(event)
        return event
