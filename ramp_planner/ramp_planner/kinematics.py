"""Gripper kinematics: forward kinematics, the Jacobians of Eq. (6), manipulability, and
analytic inverse kinematics for the HubRobo leg and the planar 3R limb.

Task coordinates of a gripper: its world position (x, y, z) for HubRobo's point contacts;
(x, y, phi) for the planar robot, phi the angle of the gripper frame's x axis about z.
Base velocity ``xdot_b``: the base origin's linear velocity and the base angular velocity,
both in world axes (6 entries; vx, vy, wz in the plane), as in the paper's SpaceDyn notation.
Pinocchio computes every quantity; this module selects rows and changes frames.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .cache import per_robot
from .robots import Robot, check_vector


class IKError(ValueError):
    """Inverse kinematics found no admissible solution: for ``limb`` (None: not one limb's),
    at the world task ``target`` (None: not one point's, or a base-frame one: limb_ik's;
    the world-target functions fill it in)."""

    def __init__(self, message: str, limb: str | None = None, target=None):
        super().__init__(message)
        self.limb = limb
        self.target = None if target is None else np.asarray(target, dtype=float).copy()


class UnreachableError(IKError):
    """The target lies outside the limb's workspace."""


class JointLimitError(IKError):
    """The target is reachable only outside the joint limits."""


# Jacobians and twists at a frame's origin, in world axes (the paper's J_b, J_m)
WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _data(robot: Robot, data):
    return robot.new_data() if data is None else data


def base_velocity_map(robot: Robot, q: np.ndarray, rotation: np.ndarray | None = None
                      ) -> np.ndarray:
    """T with Pinocchio's base velocity (in the base frame) = T @ xdot_b (world axes);
    ``rotation``: the base's, where the caller has it already (a kinematics pass's oMi[1])."""
    rot_t = (robot.base_placement(q).rotation if rotation is None else rotation).T
    full = np.zeros((6, 6))
    full[:3, :3] = rot_t
    full[3:, 3:] = rot_t
    if robot.nb == 6:  # every row (a free flyer): no selection needed
        return full
    return full[np.ix_(robot.rows, robot.rows)]


def gripper_placements(robot: Robot, q: np.ndarray, data=None) -> dict[str, pin.SE3]:
    """World placement of every gripper frame."""
    data = _data(robot, data)
    q = robot.check_configuration(q)
    pin.framesForwardKinematics(robot.model, data, q)
    return {n: pin.SE3(data.oMf[chain.frame_id]) for n, chain in robot.limbs.items()}


def task_of(robot: Robot, placement: pin.SE3) -> np.ndarray:
    """Task coordinates of a gripper placement: (x, y, z), or (x, y, phi) in the plane."""
    if robot.root == "free_flyer":
        return placement.translation.copy()
    rot = placement.rotation
    return np.array([placement.translation[0], placement.translation[1],
                     np.arctan2(rot[1, 0], rot[0, 0])])


def gripper_tasks(robot: Robot, q: np.ndarray, data=None) -> dict[str, np.ndarray]:
    """Task coordinates of every gripper (world)."""
    return {n: task_of(robot, m) for n, m in gripper_placements(robot, q, data).items()}


def task_rows(robot: Robot) -> np.ndarray:
    """Rows of a gripper's world twist that its task coordinates follow."""
    return np.arange(3) if robot.root == "free_flyer" else np.array([0, 1, 5])


def gripper_jacobians(robot: Robot, q: np.ndarray, limb: str, data=None
                      ) -> tuple[np.ndarray, np.ndarray]:
    """(J_b, J_m) of Eq. (6): xdot_e = J_b xdot_b + J_m phidot, in world axes.

    J_b is (task x nb), J_m is (task x 3) over the limb's own joints.
    """
    data = _data(robot, data)
    q = robot.check_configuration(q)
    chain = robot.limbs[limb]
    jac = pin.computeFrameJacobian(robot.model, data, q, chain.frame_id,
                                   WORLD_ALIGNED)[task_rows(robot)]
    j_b = jac[:, :robot.nb] @ base_velocity_map(robot, q)
    return j_b, jac[:, chain.v_idx]


def manipulability(robot: Robot, q: np.ndarray, limb: str, data=None) -> float:
    """Yoshikawa's manipulability of a limb (manipulability_of its J_m's singular values)."""
    _, j_m = gripper_jacobians(robot, q, limb, data)
    return float(manipulability_of(np.linalg.svd(j_m, compute_uv=False)))


def manipulability_of(singular_values):
    """Yoshikawa's manipulability sqrt(det(J_m J_m^T)) from J_m's singular values (last
    axis): their product, the same number, accurate down to a singular configuration."""
    return np.prod(singular_values, axis=-1)


@per_robot
def singular_threshold(robot: Robot) -> float:
    """The smallest singular value of J_m (Eq. (6)) below which a limb counts as singular:
    the description's fraction of the smallest one over the limbs at the stance, so that it
    scales with the robot."""
    q = robot.stance_q()
    data = robot.new_data()
    smallest = min(np.linalg.svd(gripper_jacobians(robot, q, limb, data)[1],
                                 compute_uv=False).min() for limb in robot.limb_names)
    return robot.description.singularity_threshold * float(smallest)


# --- analytic inverse kinematics --------------------------------------------------------

def _axis(robot: Robot, joint_id: int) -> np.ndarray:
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, pin.neutral(robot.model))
    motion = np.array(data.joints[joint_id].S).reshape(6)
    return motion[3:]


def _require(cond: bool, robot: Robot, limb: str, what: str) -> None:
    if not cond:
        raise IKError(f"{robot.name} limb {limb!r}: analytic IK needs {what}", limb)


class LimbGeometry:
    """The numbers the analytic IK needs, read from the Pinocchio model and checked."""

    def __init__(self, robot: Robot, limb: str):
        chain = robot.limbs[limb]
        model = robot.model
        j1, j2, j3 = chain.joint_ids
        self.root = model.jointPlacements[j1]  # joint 1 in the base frame
        t2 = model.jointPlacements[j2].translation
        t3 = model.jointPlacements[j3].translation
        tg = model.frames[chain.frame_id].placement.translation
        rots = [model.jointPlacements[j2].rotation, model.jointPlacements[j3].rotation,
                model.frames[chain.frame_id].placement.rotation]
        _require(all(np.allclose(r, np.eye(3)) for r in rots), robot, limb,
                 "joints 2, 3 and the gripper frame unrotated from their parents")
        _require(np.allclose(t3[1:], 0) and np.allclose(tg[1:], 0) and t3[0] > 0 and tg[0] > 0,
                 robot, limb, "links 2 and 3 along their frames' x axes")
        a1, a2, a3 = (_axis(robot, j) for j in chain.joint_ids)
        if robot.root == "free_flyer":
            _require(np.allclose(a1, [0, 0, 1]) and np.allclose(a2, [0, -1, 0])
                     and np.allclose(a3, [0, -1, 0]), robot, limb,
                     "a yaw joint about +z and two pitch joints about -y")
            _require(abs(t2[1]) < 1e-12, robot, limb, "joint 2 in the x-z plane of joint 1")
            self.offset = np.array([t2[0], t2[2]])  # coxa: horizontal, vertical
            self.offset_f = (float(t2[0]), float(t2[2]))  # the same, as floats for the IK
        else:
            _require(all(np.allclose(a, [0, 0, 1]) for a in (a1, a2, a3)), robot, limb,
                     "three joints about +z")
            _require(np.allclose(t2[1:], 0) and t2[0] > 0, robot, limb,
                     "link 1 along its frame's x axis")
            self.offset = None
            self.l1 = float(t2[0])
        self.l2 = float(t3[0])
        self.l3 = float(tg[0])


@per_robot
def limb_geometry(robot: Robot, limb: str) -> LimbGeometry:
    """The limb's IK geometry, read from the model once per robot."""
    return LimbGeometry(robot, limb)


def _two_link(r: float, s: float, link_a: float, link_b: float) -> list[tuple[float, float]]:
    """Both solutions (theta_a, theta_b) of link_a e(ta) + link_b e(ta + tb) = (r, s), or
    none."""
    c = (r * r + s * s - link_a * link_a - link_b * link_b) / (2.0 * link_a * link_b)
    if abs(c) > 1.0 + 1e-12:
        return []
    tb = math.acos(min(1.0, max(-1.0, c)))
    base = math.atan2(s, r)
    return [(base - math.atan2(link_b * math.sin(t), link_a + link_b * math.cos(t)), t)
            for t in (tb, -tb)]


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def _wrap_f(a: float) -> float:
    """_wrap of one float (Python's % floors like numpy's): the IK runs on every tick."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def limb_ik(robot: Robot, limb: str, target: np.ndarray,
            q_ref: np.ndarray | None = None) -> np.ndarray:
    """Joint angles that put ``limb``'s gripper at ``target``, given in the BASE frame.

    target: (x, y, z) for HubRobo, (x, y, phi) for the planar limb. Of the closed-form
    solutions inside the joint limits, the one nearest ``q_ref`` (default: the stance) wins.
    Raises UnreachableError or JointLimitError, naming the target and the limits.
    """
    chain = robot.limb(limb)
    target = check_vector(target, 3, f"IK target for {limb}")
    ref = chain.stance if q_ref is None else check_vector(q_ref, 3, f"IK reference for {limb}")
    return _limb_ik(robot, limb, target, ref)


def _limb_ik(robot: Robot, limb: str, target: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """limb_ik with its inputs already checked (finite 3-vectors)."""
    chain = robot.limbs[limb]
    geo = limb_geometry(robot, limb)
    planar = robot.root != "free_flyer"
    local = geo.root.actInv(np.array([target[0], target[1], 0.0]) if planar else target)
    lx, ly, lz = local.tolist()
    candidates, planes = [], []  # joint solutions (3-tuples); the 2-link problems they came from
    if not planar:
        yaw = math.atan2(ly, lx)
        rho = math.hypot(lx, ly)
        off_r, off_z = geo.offset_f
        for q1, radial in ((yaw, rho), (_wrap_f(yaw + math.pi), -rho)):
            r, s = radial - off_r, lz - off_z
            planes.append((r, s, geo.l2, geo.l3))
            candidates += [(q1, ta, tb) for ta, tb in _two_link(*planes[-1])]
    else:
        phi = float(target[2]) - math.atan2(geo.root.rotation[1, 0], geo.root.rotation[0, 0])
        wx, wy = lx - geo.l3 * math.cos(phi), ly - geo.l3 * math.sin(phi)
        planes.append((wx, wy, geo.l1, geo.l2))
        candidates += [(ta, tb, phi - ta - tb) for ta, tb in _two_link(*planes[-1])]
    if not candidates:
        r, s, link_a, link_b = min(planes, key=lambda p: abs(math.hypot(p[0], p[1]) - p[2]))
        raise UnreachableError(
            f"{robot.name} limb {limb!r}: target {np.round(target, 4).tolist()} is out of reach "
            f"(distance {math.hypot(r, s):.4f} m, reach {abs(link_a - link_b):.4f} to "
            f"{link_a + link_b:.4f} m)", limb)
    candidates = [(_wrap_f(a), _wrap_f(b), _wrap_f(c)) for a, b, c in candidates]
    tol = 1e-9
    lo, hi, rf = chain.lower.tolist(), chain.upper.tolist(), np.asarray(ref).tolist()
    inside = [c for c in candidates if lo[0] - tol <= c[0] <= hi[0] + tol
              and lo[1] - tol <= c[1] <= hi[1] + tol and lo[2] - tol <= c[2] <= hi[2] + tol]
    if not inside:
        best = np.array(min(candidates, key=lambda c: sum(max(lo[i] - c[i], 0.0) +
                                                          max(c[i] - hi[i], 0.0)
                                                          for i in range(3))))
        bad = [f"{jn} = {degrees_past(v, lo if v < lo else hi)} deg, outside "
               f"[{np.degrees(lo):.1f}, {np.degrees(hi):.1f}]"
               for jn, v, lo, hi in zip(chain.joint_names, best, chain.lower, chain.upper)
               if v < lo - tol or v > hi + tol]
        raise JointLimitError(f"{robot.name} limb {limb!r}: target "
                              f"{np.round(target, 4).tolist()} needs {'; '.join(bad)}",
                              limb)
    best = min(inside, key=lambda c: (c[0] - rf[0]) ** 2 + (c[1] - rf[1]) ** 2
               + (c[2] - rf[2]) ** 2)
    return np.array([min(max(v, a), b) for v, a, b in zip(best, lo, hi)])  # clipped


def degrees_past(value: float, limit: float) -> str:
    """value (rad) in degrees, with the digits that tell it from the limit it passes."""
    v, lim = math.degrees(value), math.degrees(limit)
    for digits in range(1, 10):
        if f"{v:.{digits}f}" != f"{lim:.{digits}f}":
            break
    return f"{v:.{digits}f}"


def world_to_base_task(robot: Robot, q: np.ndarray, target_world: np.ndarray,
                       base: pin.SE3 | None = None) -> np.ndarray:
    """A world task target expressed in the base frame of configuration q (or of ``base``,
    the base placement when the caller already has it)."""
    base = robot.base_placement(q) if base is None else base
    target_world = np.asarray(target_world, dtype=float)
    if robot.root == "free_flyer":
        return base.actInv(target_world)
    p = base.actInv(np.array([target_world[0], target_world[1], 0.0]))
    yaw = np.arctan2(base.rotation[1, 0], base.rotation[0, 0])
    return np.array([p[0], p[1], _wrap(target_world[2] - yaw)])


def limb_ik_world(robot: Robot, q: np.ndarray, limb: str, target_world: np.ndarray,
                  q_ref: np.ndarray | None = None) -> np.ndarray:
    """limb_ik for a world target, with the base where configuration q has it."""
    q = robot.check_configuration(q)
    target_world = check_vector(target_world, 3, f"IK target for {limb}")
    ref = robot.joint_positions(q, limb) if q_ref is None else q_ref
    try:
        return limb_ik(robot, limb, world_to_base_task(robot, q, target_world), ref)
    except IKError as exc:
        exc.target = target_world.copy()  # the world point, for a program
        raise


def limbs_ik_world(robot: Robot, q: np.ndarray, targets: dict) -> dict[str, np.ndarray]:
    """limb_ik_world for several limbs at once ({limb: world target} -> {limb: joints}),
    the base placement computed once: each limb's IK depends only on the base and on its
    own joints (the reference), so this equals limb_ik_world limb by limb."""
    q = robot.check_configuration(q)
    base = robot.base_placement(q)
    out = {}
    for limb, target in targets.items():
        robot.limb(limb)
        target = check_vector(target, 3, f"IK target for {limb}")
        # q is checked above, so the reference (its joints) and the base-frame target are too.
        try:
            out[limb] = _limb_ik(robot, limb, world_to_base_task(robot, q, target, base),
                                 q[robot.limbs[limb].q_idx])
        except IKError as exc:
            exc.target = target.copy()  # the world point, for a program
            raise
    return out
