"""The simulator's common step as one compiled function around Pinocchio's ABA.

Most physics steps of a run are alike: the grasping grippers on their springs, nothing else
touching the ground, the PD torque loop following its setpoint. ``simulator`` spends such a
step in a dozen small numpy and Pinocchio calls, each costing more in the interpreter than
in its arithmetic. Here the whole step but the dynamics is one CasADi function, generated as
C (``ramp_planner.compiled``), over buffers bound once:

    (q, v, a, h, G, setpoint) -> (q', v', G', tau, tau_pd, F, pull, flag)

- q' = q (+) h v', v' = v + h a: the symplectic Euler update of ``dynamics`` (h = dt; h = 0
  at a block's first step, where (q, v) is the state itself), the free flyer's exponential
  map written out as Pinocchio's integrate computes it (``ramp_planner.lie``);
- F = G - (k + c) P at the gripper points P(q'), the spring-damper of ``contact`` in its
  prepared form, G' = c P + k p0 for the next step, pull = -F . n per grasp;
- tau_pd = clip(kp (q_des - q') + kd (v_des - v'), +-limit), ``joint_control.PDTorque``;
- tau = tau_pd + J(q')^T F on the rows of v: the generalized force of the gripper forces
  (J the points' linear Jacobians in Pinocchio's v), what ``dynamics`` hands ABA as fext;
- flag > 0 where this step is not the common one: a grip pulled beyond its holding force,
  or a ground point (an open gripper, a knee) below the ground's bound (``ground_contact``'s
  first, cheap test). The simulator then runs that step, and up to REFERENCE_RUN - 1 after
  it (within one ``step`` call), through its reference path.

Then a = ABA(q', v', tau) (Pinocchio, gravity in its model) is written into ``data.ddq``,
which the next call reads in place. Two buffer bindings of the function alternate, each
reading the state the other wrote, so nothing is copied between steps.

test_compiled_step.py checks a run of steps against the reference path and the integration
and Jacobians against Pinocchio's.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
from ramp_planner.cache import per_robot
from ramp_planner.compiled import compile_function
from ramp_planner.lie import integrate_free_flyer
from ramp_planner.robots import Robot
from ramp_planner.symbolic import SymbolicLimb, _skew
from ramp_planner.wholebody import base_pose

from .contact import ContactSet
from .dynamics import FloatingDynamics
from .ground_contact import GroundContact
from .joint_control import PDTorque

# steps the reference path takes at a time once a step is not the common one: a touch or a
# grasp lasts longer, and a hand-over costs about as much as a reference step
REFERENCE_RUN = 20
# the inputs that hold between steps (refreshed where the contacts or the ground change)
CONSTANTS = ("kc", "c", "ka", "pull_dirs", "hold", "part", "select", "limit", "gains",
             "effort")
# relative (holds) and in metres (levels): rounding between the two paths is far below it
FLAG_MARGIN = 1e-9


def supported(robot: Robot, controller, contacts: ContactSet, sensor_active: bool) -> str:
    """Why the compiled step cannot serve this simulator ('' if it can)."""
    if robot.root != "free_flyer":
        return "a planar root"
    if not isinstance(controller, PDTorque):
        return "a velocity-servo controller (its damping is implicit)"
    if contacts.bolted.any():
        return "a bolted limb (its torsion)"
    if sensor_active:
        return "a wrench sensor's noise or filter"
    return ""


def step_function(robot: Robot, n_points: int, knees: bool) -> ca.Function:
    """The step as an SX function (the module docstring's signature, plus the constants:
    kc, c, ka, pull directions, holds, the ground points that take part, the level's
    direction and bound, the PD gains and effort limits). Rows of n x 3 arrays are
    flattened row by row, as numpy keeps them."""
    model = robot.model
    names = robot.limb_names
    n, nq, nv = len(names), model.nq, model.nv
    nj = nv - 6
    sx = ca.SX.sym
    q, v, a, h = sx("q", nq), sx("v", nv), sx("a", nv), sx("h")
    g_in, setpoint = sx("G", 3 * n), sx("setpoint", 2 * nj)
    kc, c, ka, pull_dirs = sx("kc", 3 * n), sx("c", 3 * n), sx("ka", 3 * n), sx("pull", 3 * n)
    hold, part, select, limit = sx("hold", n), sx("part", n_points), sx("select", 3), sx("limit")
    gains, effort = sx("gains", 2 * nj), sx("effort", nj)

    # at h = 0 the state itself, whatever ``a`` holds (data.ddq of an earlier step)
    v_new = ca.if_else(h > 0, v + h * a, v)
    q_new = ca.if_else(h > 0, integrate_free_flyer(robot, q, h * v_new), q)

    # the gripper points and knees at q_new, with a first-order base displacement d in the
    # base frame (Pinocchio's v): R -> R (I + [d_w]x), p -> p + R d_v, for J^T F
    d = sx("d", 6)
    rot_b, pos_b, _ = base_pose(robot, q_new)
    rot = rot_b @ (ca.SX.eye(3) + _skew(d[3:]))
    pos = pos_b + rot_b @ d[:3]
    joints = sx("joints", nj)
    grippers, knee_points = [], []
    for limb in names:
        sym = SymbolicLimb(robot, limb)
        idx = (robot.limbs[limb].q_idx - 7).tolist()
        frames, (_, g_pos) = sym.chain(rot, pos, joints[idx])
        grippers.append(g_pos)
        knee_points.append(frames[-1][1])
    p_all = ca.vertcat(*grippers)  # 3 n, row by row
    force = g_in - kc * p_all
    g_out = c * p_all + ka
    pull = ca.vertcat(*[ca.dot(force[3 * i:3 * i + 3], pull_dirs[3 * i:3 * i + 3])
                        for i in range(n)])
    u = ca.vertcat(d, joints)
    tau_ext = ca.jtimes(p_all, u, force, True)

    points = grippers + (knee_points if knees else [])
    levels = ca.vertcat(*[ca.dot(p, select) for p in points])
    force_, g_out_, pull_, tau_ext_, levels_ = ca.substitute(
        [force, g_out, pull, tau_ext, levels], [d, joints], [ca.DM.zeros(6), q_new[7:]])

    err_q = setpoint[:nj] - q_new[7:]
    err_v = setpoint[nj:] - v_new[6:]
    tau_pd = ca.fmax(ca.fmin(gains[:nj] * err_q + gains[nj:] * err_v, effort), -effort)
    tau = tau_ext_ + ca.vertcat(ca.DM.zeros(6), tau_pd)
    # > 0: a grip beyond its hold, or a point that takes part below the bound; a hair early
    # (a false alarm costs a reference step, a missed one a detachment or a touch)
    flag = ca.fmax(ca.mmax(pull_ - hold * (1.0 - FLAG_MARGIN)),
                   ca.mmax(part * (limit + FLAG_MARGIN - levels_)))
    inputs = dict(q=q, v=v, a=a, h=h, G=g_in, setpoint=setpoint, kc=kc, c=c, ka=ka,
                  pull_dirs=pull_dirs, hold=hold, part=part, select=select, limit=limit,
                  gains=gains, effort=effort)
    return ca.Function(
        f"sim_step_{robot.name}_{n_points}", list(inputs.values()),
        [q_new, v_new, g_out_, tau, tau_pd, force_, pull_, flag], list(inputs),
        ["q_next", "v_next", "G_next", "tau", "tau_pd", "F", "pull", "flag"])


@per_robot
def compiled_step_function(robot: Robot, n_points: int, knees: bool) -> ca.Function:
    """step_function compiled, once per robot and ground points (each simulator binds its
    own buffers to it)."""
    return compile_function(step_function(robot, n_points, knees), with_jacobian=False)


class CompiledStep:
    """The compiled step bound to one simulator's parts. ``run(setpoints, reference)``
    advances one step per setpoint ((k, 2, n), the follower's), handing a step that is not
    the common one to ``reference(i, j)`` (the simulator's own steps of setpoints i to j)
    with the state synchronised both ways, and leaves every part's state as the reference
    path would (q, v; the contacts' forces, pulls and damper; the efforts; the placements,
    of the last step's start)."""

    def __init__(self, robot: Robot, dyn: FloatingDynamics, contacts: ContactSet,
                 ground: GroundContact, controller: PDTorque, tau_full: np.ndarray, dt: float):
        self.dyn, self.contacts, self.ground, self.tau_full = dyn, contacts, ground, tau_full
        self.dt = dt
        self.nj = len(tau_full) - 6
        n_points = len(ground.labels)
        f = compiled_step_function(robot, n_points, n_points > len(contacts.limbs))
        model = dyn.model
        n = len(contacts.limbs)
        # the state's two sides: X is A's input and B's output, Y the other way round
        x = [np.zeros(model.nq), np.zeros(model.nv), np.zeros(3 * n)]
        y = [np.zeros(model.nq), np.zeros(model.nv), np.zeros(3 * n)]
        self.h = [np.zeros(1), np.full(1, dt)]  # A's (0 at a block's start), B's
        self.setpoint = np.zeros(2 * self.nj)
        self.constants = {name: np.zeros(f.nnz_in(f.index_in(name))) for name in CONSTANTS}
        self.constants["gains"][:] = np.concatenate((controller.kp, controller.kd))
        self.constants["effort"][:] = controller.limit
        self.acceleration = dyn.data.ddq  # a view of Pinocchio's storage, ABA's output
        self.x, self.y = x, y
        self.reference_steps = 0  # steps handed to the reference path, over the whole run
        self._versions = None  # the parts' versions that the constants were refreshed at
        self.outputs = [self._outputs(f, y), self._outputs(f, x)]  # A's, B's
        self.buffers = [self._bind(f, x, self.h[0], self.outputs[0]),
                        self._bind(f, y, self.h[1], self.outputs[1])]
        self.refresh()

    def _outputs(self, f, state):
        """An output set whose first three are ``state``'s arrays."""
        rest = [np.zeros(f.nnz_out(i)) for i in range(3, f.n_out())]
        return state + rest

    def _bind(self, f, state, h, outputs):
        buffer, evaluate = f.buffer()
        args = dict(self.constants, q=state[0], v=state[1], a=self.acceleration, h=h,
                    G=state[2], setpoint=self.setpoint)
        for i in range(f.n_in()):
            buffer.set_arg(i, memoryview(args[f.name_in(i)]))
        for i, r in enumerate(outputs):
            buffer.set_res(i, memoryview(r))
        return buffer, evaluate

    def refresh(self) -> None:
        """The contacts' and the ground's current coefficients, where they changed (at a
        grasp, a release, a detachment: between steps, or in a reference step)."""
        versions = (self.contacts.version, self.ground.version)
        if versions == self._versions:
            return
        self._versions = versions
        p = self.contacts.prepared()
        k = self.constants
        k["kc"][:], k["c"][:], k["ka"][:] = p.kc.ravel(), p.c.ravel(), p.ka.ravel()
        k["pull_dirs"][:], k["hold"][:] = p.pull_dir.ravel(), p.hold
        direction, limit, mask = self.ground.bound()
        k["select"][:], k["limit"][:], k["part"][:] = direction, limit, mask

    def _load(self) -> None:
        """The parts' state into A's inputs, A at a block's start (h = 0)."""
        self.x[0][:] = self.dyn.q
        self.x[1][:] = self.dyn.v
        self.x[2][:] = self.contacts.damper().ravel()
        self.h[0][0] = 0.0
        self.refresh()

    def _store_start(self, side: int) -> None:
        """The state at the start of the step ``side`` just evaluated (its integrated q, v
        and its input G) into the parts, for the reference path to take that step."""
        state_in = self.x if side == 0 else self.y
        out = self.outputs[side]
        self.dyn.q = out[0].copy()
        self.dyn.v[:] = out[1]
        self.contacts.restore(state_in[2].reshape(-1, 3))

    def _store_end(self, side: int) -> None:
        """After the step ``side`` evaluated and ABA: the state of the next step's start
        (the integration, as dynamics.step has it), the contacts' and efforts of this one."""
        out = self.outputs[side]
        n = len(self.contacts.limbs)
        dyn = self.dyn
        dyn.q = out[0].copy()
        dyn.update_kinematics()  # the placements of the step's start, as the reference's
        dyn.v[:] = out[1] + self.dt * self.acceleration
        dyn.q = pin.integrate(dyn.model, out[0], self.dt * dyn.v)
        self.contacts.restore(out[2].reshape(n, 3), out[5].reshape(n, 3), out[6])
        self.tau_full[6:] = out[4]
        self.ground.clear()

    def run(self, setpoints: np.ndarray, reference) -> None:
        model, data = self.dyn.model, self.dyn.data
        aba, world = pin.aba, pin.Convention.WORLD
        setpoint, buffers, outputs, h, dt = self.setpoint, self.buffers, self.outputs, \
            self.h[0], self.dt
        self._load()
        side, last = 0, None  # the side to evaluate next; the last that stepped
        i, count = 0, len(setpoints)
        while i < count:
            setpoint[:] = setpoints[i].reshape(-1)
            buffers[side][1]()
            out = outputs[side]
            if out[7][0] > 0.0:
                # not the common step: the reference path takes it and a few after it (what
                # made it uncommon lasts, and each hand-over costs some steps' worth)
                self._store_start(side)
                end = min(count, i + REFERENCE_RUN)
                reference(i, end)
                self.reference_steps += end - i
                self._load()
                side, last, i = 0, None, end
                continue
            if last is None:  # a common step: nothing touches, so no friction tie holds
                self.ground.clear()  # (a point that left in the reference run's last step)
            aba(model, data, out[0], out[1], out[3], world)
            h[0] = dt  # (A's first step of a block is the state itself)
            last, side, i = side, 1 - side, i + 1
        if last is not None:
            self._store_end(last)
