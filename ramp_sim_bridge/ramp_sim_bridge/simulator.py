"""The simulator core (ROS-free): dynamics + gripper contacts + joint control, stepped at a
fixed physics rate, with a list of events (grasped, released, grasp_failed, detached, error).

Time is simulation time in seconds from 0. ``step(n)`` advances n physics steps; commands
(trajectories, grasp / release) take effect at the next step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin
from ramp_msgs_py.enums import GripperState
from ramp_planner.robots import Robot

from .contact import ContactSet
from .dynamics import FloatingDynamics
from .joint_control import PDTorque, TrajectoryError, TrajectoryFollower, VelocityServo, \
    make_trajectory

G0 = 9.80665  # m/s^2, one standard gravity

# Joint control of each robot (the paper: PD torque for HubRobo, velocity control for the
# dual-arm's servos).
CONTROL = {"hubrobo": "pd_torque", "dual_arm": "velocity"}


@dataclass
class SimParams:
    """Physics and control parameters; ``validate`` names any bad value."""

    contact_stiffness: float = 4000.0     # N/m (the paper)
    contact_damping: float = 1.0          # N s/m (the paper)
    holding_force: float = 0.9            # N (the paper, HubRobo on the asteroid)
    gravity: float = 1e-6 * G0            # m/s^2 along world -z (1e-6 G)
    physics_rate: float = 1000.0          # Hz
    grasp_tolerance: float = 0.005        # m from the surface for a grasp to succeed
    kp: float = 3.0                       # PD torque: N m/rad; velocity control: 1/s
    kd: float = 0.05                      # PD torque: N m s/rad; velocity servo gain kv
    torsional_stiffness: float = 50.0     # N m/rad, bolted limb only
    torsional_damping: float = 0.5        # N m s/rad, bolted limb only
    initial_grasp: bool = True            # start with every gripper grasping at the stance
    # s: a trajectory starting further ahead of the clock is refused. A planner stamps its
    # phases a fraction of a second ahead; decades ahead is a sender on wall time.
    max_start_ahead: float = 10.0
    # as joint_trajectory_controller's option of that name: a new trajectory starts from the
    # last setpoint, not the measured state. The planner's trajectories replace each other
    # mid-plan (a phase joined on, a gate passed); from the measured state, the tracking error
    # at that instant would become a jump of the setpoint
    interpolate_from_desired_state: bool = True

    @classmethod
    def for_robot(cls, robot: str, **overrides) -> "SimParams":
        """Defaults per robot: the dual-arm's servo gains and no gravity in its plane."""
        base = {}
        if robot == "dual_arm":
            base = dict(kp=5.0, kd=5.0, gravity=0.0)
        base.update(overrides)
        return cls(**base)

    def validate(self) -> "SimParams":
        checks = {
            "contact_stiffness": self.contact_stiffness > 0.0,
            "contact_damping": self.contact_damping >= 0.0,
            "holding_force": self.holding_force > 0.0,
            "gravity": self.gravity >= 0.0,
            "physics_rate": self.physics_rate >= 100.0,
            "grasp_tolerance": self.grasp_tolerance > 0.0,
            "kp": self.kp >= 0.0,
            "kd": self.kd >= 0.0,
            "torsional_stiffness": self.torsional_stiffness >= 0.0,
            "torsional_damping": self.torsional_damping >= 0.0,
            "max_start_ahead": self.max_start_ahead > 0.0,
        }
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"parameter {f.name} = {value} is not finite")
        bad = [f"{name} = {getattr(self, name)}" for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError("invalid simulator parameters: " + "; ".join(bad) +
                             " (stiffness, holding force, tolerance > 0; rate >= 100 Hz; "
                             "damping, gravity, gains >= 0)")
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
    posture."""
    m, inertia = effective_inertias(robot, q)
    springs = [("contact_stiffness", "contact_damping", p.contact_stiffness, p.contact_damping,
                m, "kg")]
    if robot.spec.bolted:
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


class Simulator:
    """One emulated robot. Public state: ``t``, ``q``, ``v`` (Pinocchio layout), gripper
    ``states``, ``forces`` / ``moments`` (what the surface applies on the robot at each
    gripper, world frame), ``tau`` (joint efforts), and ``events`` (dicts, oldest first)."""

    def __init__(self, robot: Robot, params: SimParams | None = None,
                 q0: np.ndarray | None = None):
        self.robot = robot
        self.params = (params or SimParams.for_robot(robot.name)).validate()
        p = self.params
        self.dt = 1.0 / p.physics_rate
        _check_step(robot, p, self.dt, robot.stance_q() if q0 is None else q0)
        self.t = 0.0
        self.steps = 0
        self.dyn = FloatingDynamics(robot, robot.stance_q() if q0 is None else q0, p.gravity)
        self.limbs = robot.limb_names
        self.contacts = ContactSet(self.limbs, robot.spec.bolted, robot.surface_normal,
                                   p.contact_stiffness, p.contact_damping, p.holding_force,
                                   p.grasp_tolerance, self.dt, p.torsional_stiffness,
                                   p.torsional_damping)
        self.joint_names = robot.joint_names
        # Internally joints are in the model's order (one block after the base); the public
        # accessors return them in robot.joint_names order.
        model = robot.model
        n = len(self.joint_names)
        self._qs = slice(model.nq - n, model.nq)
        self._vs = slice(model.nv - n, model.nv)
        self._model_joints = tuple(model.names[j] for j in range(2, model.njoints))
        idx = [model.joints[model.getJointId(j)].idx_v for j in self._model_joints]
        if idx != list(range(model.nv - n, model.nv)):
            raise ValueError(f"{robot.name}: joints are not one block after the base")
        self._perm = np.array([self._model_joints.index(j) for j in self.joint_names])
        effort = model.effortLimit[self._vs].copy()
        speed = model.velocityLimit[self._vs].copy()
        self.control = CONTROL[robot.name]
        if self.control == "pd_torque":
            self.controller = PDTorque(np.full(n, p.kp), np.full(n, p.kd), effort)
        else:
            self.controller = VelocityServo(np.full(n, p.kp), np.full(n, p.kd), speed, effort)
            self.dyn.implicit_damping = np.zeros(robot.model.nv)
        self.follower = TrajectoryFollower(self.dyn.q[self._qs])
        self.tau_full = np.zeros(robot.model.nv)
        self.controller.tau = self.tau_full[self._vs]  # the controller writes in place
        # The inlined loop (HubRobo): no bolted limb, PD torque with one gain per kind. Its PD
        # reads the joint velocities from row 1 of a (2, nv) buffer that holds v.
        self._fast = (not robot.spec.bolted and self.control == "pd_torque"
                      and np.ptp(self.controller.kp) == 0 and np.ptp(self.controller.kd) == 0)
        buffer = np.zeros((2, model.nv))
        buffer[1] = self.dyn.v
        self.dyn.v = buffer[1]
        self._pd_state = buffer[:, self._vs]
        self._pd_error = np.zeros_like(self._pd_state)
        self.events: list[dict] = []
        self._bolted_idx = [i for i in range(len(self.limbs)) if self.contacts.bolted[i]]
        self.dyn.update_kinematics()
        self._p_prev = self.dyn.P.copy()
        if p.initial_grasp:
            for limb in self.limbs:
                self.command_gripper(limb, True)

    # --- commands -------------------------------------------------------------------------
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
            self.emit("error", what="trajectory rejected", reason=str(exc))
            return False
        return True

    def command_gripper(self, limb: str, grasp: bool) -> bool:
        """Grasp (succeeds only at the surface, else a ``grasp_failed`` event) or release."""
        c = self.contacts
        i = c.index(limb)
        if not grasp:
            if c.bolted[i]:
                self.emit("error", what="release refused", limb=limb,
                            reason="the limb is bolted")
                return False
            if c.state[i] != GripperState.OPEN:
                c.release(i)
                self.emit("released", limb=limb)
            return True
        if c.state[i] == GripperState.GRASPING:
            return True
        self.dyn.update_kinematics()
        p = self.dyn.P[i].copy()
        if c.grasp(i, p, self.dyn.R[i].copy()):
            self._p_prev[i] = p
            self.emit("grasped", limb=limb, point=p.round(6).tolist())
            return True
        self.emit("grasp_failed", limb=limb, height_m=round(c.height(p), 6),
                    tolerance_m=c.grasp_tolerance)
        return False

    # --- stepping -------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance n physics steps."""
        if self._fast:
            self._step_fast(n)
        else:
            self._step_general(n)

    def _step_fast(self, n: int, block: int = 1000) -> None:
        """Blocks of ``_step_block``: their setpoints are sampled at once (commands only
        change between calls, so the setpoints of a block are known when it starts)."""
        while n > 0:
            k = min(n, block)
            times = (self.steps + np.arange(k)) * self.dt
            self._step_block(k, self.follower.sample_many(times))
            n -= k

    def _step_block(self, n: int, setpoints: np.ndarray) -> None:
        """``_step_general`` for robots without bolted limbs under PD torque control, with the
        module calls inlined: the same operations in the same order, on the same buffers
        (the per-step Python overhead is what limits the real-time factor)."""
        dyn, c, ctrl = self.dyn, self.contacts, self.controller
        model, data, fext = dyn.model, dyn.data, dyn.fext
        ffk, aba, integrate = pin.framesForwardKinematics, pin.aba, pin.integrate
        mul, sub, add, matmul, dot = np.multiply, np.subtract, np.add, np.matmul, np.dot
        P, R, copies, p_prev = dyn.P, dyn.R, dyn._copies, self._p_prev
        F, kc, cc, ka, pull = c.force, c._kc, c._c, c._ka, c.pull
        # contact.forces regrouped: F = G - (k + c) P with G = k p0 + c p_prev, G prepared
        # at the end of the previous step from that step's positions
        G = ka + cc * p_prev
        pull_dir, F_rows = c._pull_dir, c.force[:, None, :]
        RF, W, local, views = dyn._rf, dyn._wrench_local, dyn._local, dyn._fext_views
        qs, tau_full, v, dv, dt = self._qs, self.tau_full, dyn.v, dyn._dv, self.dt
        lim, nlim, tau = ctrl.limit, ctrl._neg_limit, ctrl.tau
        # PD as one product: tau = [kp, kd] @ ([q_des; v_des] - [q; v]) on the joint rows;
        # row 1 of dyn's velocity buffer is v itself, row 0 receives the joint positions.
        gains = np.array([ctrl.kp[0], ctrl.kd[0]])
        state, error = self._pd_state, self._pd_error
        q_row = state[0]
        wrench_rows = [(view, W[i, 0]) for i, view in enumerate(views)]
        q, steps = dyn.q, self.steps
        for j in range(n):
            ffk(model, data, q)
            for p, r, translation, rotation in copies:
                p[:] = translation
                r[:] = rotation
            mul(P, kc, out=F)
            sub(G, F, out=F)
            dot(F, pull_dir, out=pull)
            if max(pull.tolist()) > c.min_hold:
                dyn.q, self.steps, self.t = q, steps, steps * dt
                self._detach_over()
                G[~c.grasping] = 0.0
            matmul(matmul(F_rows, R, out=RF), local, out=W)
            for view, row in wrench_rows:
                view[:] = row
            mul(P, cc, out=G)
            add(G, ka, out=G)
            q_row[:] = q[qs]
            sub(setpoints[j], state, out=error)
            matmul(gains, error, out=tau)
            np.minimum(tau, lim, out=tau)
            np.maximum(tau, nlim, out=tau)
            a = aba(model, data, q, v, tau_full, fext)
            mul(a, dt, out=dv)
            add(v, dv, out=v)
            mul(v, dt, out=dv)
            q = integrate(model, q, dv)
            steps += 1
        dyn.q, self.steps, self.t = q, steps, steps * dt
        p_prev[:] = P

    def _detach_over(self) -> None:
        """Detach every gripper whose pull of this step exceeds its holding force, in limb
        order, with events: the grip fails this step, its force is gone (the limbs' forces
        are independent, so one pass suffices)."""
        c = self.contacts
        for i, (pull, hold) in enumerate(zip(c.pull.tolist(), c._hold)):
            if pull > hold:
                c.detach(i)
                self.emit("detached", limb=self.limbs[i], pull_N=round(pull, 6))

    def _step_general(self, n: int) -> None:
        dyn, c, follower, ctrl = self.dyn, self.contacts, self.follower, self.controller
        dt, qs, vs, tau_full = self.dt, self._qs, self._vs, self.tau_full
        p_prev = self._p_prev
        bolted = self._bolted_idx
        v_joints = dyn.v[vs]  # a view: dyn.v is updated in place
        for _ in range(n):
            dyn.update_kinematics()
            P = dyn.P
            if c.forces(P, p_prev) >= 0:
                self._detach_over()
            if bolted:
                omega = dyn.gripper_velocities()[:, 3:]
                for b in bolted:
                    if c.state[b] == GripperState.GRASPING:
                        c.torsion(b, dyn.R[b], omega[b])
                dyn.set_gripper_wrenches(c.force, c.moment)
            else:
                dyn.set_gripper_wrenches(c.force)
            p_prev[:] = P
            follower.sample(self.t)
            ctrl(follower.q_des, follower.v_des, dyn.q[qs], v_joints)
            if dyn.implicit_damping is not None:
                dyn.implicit_damping[vs] = ctrl.damping
            dyn.step(tau_full, dt)
            self.steps += 1
            self.t = self.steps * dt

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

    def energy(self) -> float:
        """Kinetic + gravity potential + the grasping contacts' spring energy (J)."""
        c = self.contacts
        self.dyn.update_kinematics()
        stretch = (self.dyn.P - c.anchor)[c.grasping]
        spring = 0.5 * c.k * float(np.sum(stretch ** 2))
        return self.dyn.kinetic_energy() + self.dyn.potential_energy() + spring

    def pop_events(self) -> list[dict]:
        out, self.events = self.events, []
        return out

    def emit(self, kind: str, **info) -> None:
        """Queue an event (ramp/events) at the current simulation time."""
        self.events.append({"t": round(self.t, 6), "kind": kind, **info})
