"""Robot models: a description (description.py: URDF, SRDF limbs and stance, YAML) loaded
into Pinocchio, and the limb table.

Each robot is a floating base (a Pinocchio free-flyer root in 3-D, or a planar root: base x,
y, yaw) with limbs of three revolute joints from the base to a gripper's tip link, named by
the SRDF. Everything geometric or inertial comes from the model files; what the planner and
the simulator assume of a limb is checked here, at load, and a description that breaks it is
refused with the limb, joint or frame and what is wrong.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .description import (Description, DescriptionError, LimbChain, builtin_dir,
                          builtin_names, load_description)


class ModelError(DescriptionError):
    """A robot description lacks something the planner needs (a limb, joint or frame)."""


# the revolute joints of Pinocchio (bounded: a limb's joints need limits)
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
JOINTS_PER_LIMB = 3  # the closed-form IK families (kinematics.py)


# Rows of a 6-D spatial vector (linear; angular) that a robot can move in: all six in 3-D,
# vx, vy, wz in the plane. Base velocities, gripper twists and momenta use the same rows.
_ROWS = {"free_flyer": np.arange(6), "planar": np.array([0, 1, 5])}


@dataclass(frozen=True)
class Limb:
    """One limb: its joints (Pinocchio ids and q / v indices), gripper frame, limits, stance."""

    name: str
    joint_names: tuple[str, ...]
    joint_ids: tuple[int, ...]
    q_idx: np.ndarray
    v_idx: np.ndarray
    gripper_frame: str
    frame_id: int
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    effort_limit: np.ndarray
    stance: np.ndarray


class Robot:
    """A loaded robot: Pinocchio model, limb table and the layout of its configuration."""

    def __init__(self, description: Description, model: pin.Model, stance: np.ndarray):
        self.description = description
        self.name = description.name
        self.model = model
        self.urdf_xml = description.urdf_xml
        self.root = description.root_joint
        self.rows = _ROWS[self.root]
        self.nb = len(self.rows)  # base velocity dimension
        self.surface_normal = np.asarray(description.surface_normal, dtype=float)
        self.limbs: dict[str, Limb] = {c.name: _limb(model, c, stance, description.name)
                                       for c in description.limbs}
        self.joint_names = tuple(j for limb in self.limbs.values() for j in limb.joint_names)
        self._stance = stance
        self.mirror_partners = (_mirror_partners(model, self.limbs, stance)
                                if self.root == "free_flyer" else {})

    @property
    def limb_names(self) -> tuple[str, ...]:
        return tuple(self.limbs)

    def limb(self, name: str) -> Limb:
        """The limb called ``name``; ValueError naming the robot's limbs if it has none."""
        try:
            return self.limbs[name]
        except KeyError:
            raise ValueError(f"{self.name} has no limb {name!r}; limbs: "
                             f"{', '.join(self.limbs)}") from None

    def new_data(self) -> pin.Data:
        return self.model.createData()

    # --- configuration layout -------------------------------------------------------------
    def base_placement(self, q: np.ndarray) -> pin.SE3:
        """World placement of base_link in configuration q."""
        if self.root == "free_flyer":
            return pin.XYZQUATToSE3(q[:7])
        c, s = q[2], q[3]
        return pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, np.arctan2(s, c)),
                       np.array([q[0], q[1], 0.0]))

    def with_base(self, q: np.ndarray, placement: pin.SE3) -> np.ndarray:
        """A copy of q with the base at ``placement`` (planar robots keep x, y and yaw)."""
        q = np.array(q, dtype=float)
        if self.root == "free_flyer":
            q[:7] = pin.SE3ToXYZQUAT(placement)
        else:
            yaw = pin.rpy.matrixToRpy(placement.rotation)[2]
            q[:4] = [placement.translation[0], placement.translation[1], np.cos(yaw), np.sin(yaw)]
        return q

    def joint_positions(self, q: np.ndarray, limb: str) -> np.ndarray:
        return np.asarray(q)[self.limbs[limb].q_idx]

    def set_joint_positions(self, q: np.ndarray, limb: str, values) -> np.ndarray:
        q = np.array(q, dtype=float)
        q[self.limbs[limb].q_idx] = values
        return q

    def stance_q(self) -> np.ndarray:
        """The SRDF stance with the base placed so that every gripper lies on the surface.

        The surface is the plane through the world origin with normal ``surface_normal``; the
        base keeps the world orientation, and the grippers' centroid is the world origin.
        """
        q = self.with_base(self._stance, pin.SE3.Identity())
        data = self.new_data()
        pin.framesForwardKinematics(self.model, data, q)
        feet = np.array([data.oMf[chain.frame_id].translation for chain in self.limbs.values()])
        heights = feet @ self.surface_normal
        if np.ptp(heights) > 1e-9:
            raise ModelError(f"{self.name}: the stance grippers are not on one surface plane "
                             f"(heights {np.round(heights, 6).tolist()})")
        offset = -feet.mean(axis=0)
        return self.with_base(q, pin.SE3(np.eye(3), offset))

    def check_configuration(self, q: np.ndarray, what: str = "q") -> np.ndarray:
        """q as a float array, or a ValueError naming the bad entries."""
        return check_vector(q, self.model.nq, what, self._q_names)

    def check_velocity(self, v: np.ndarray, what: str = "v") -> np.ndarray:
        return check_vector(v, self.model.nv, what, self._v_names)

    def _q_names(self) -> list[str]:
        base = (["x", "y", "z", "qx", "qy", "qz", "qw"] if self.root == "free_flyer"
                else ["x", "y", "cos_yaw", "sin_yaw"])
        return ["base." + b for b in base] + list(self.joint_names)

    def _v_names(self) -> list[str]:
        base = (["vx", "vy", "vz", "wx", "wy", "wz"] if self.root == "free_flyer"
                else ["vx", "vy", "wz"])
        return ["base." + b for b in base] + list(self.joint_names)


MIRROR_TOL = 1e-6  # m: joint origins and stance grippers this close to their reflection


def _mirror_partners(model: pin.Model, limbs: dict[str, Limb], stance: np.ndarray
                     ) -> dict[str, str]:
    """Each limb's mirror image through the base's x-z plane (its sagittal plane), where
    the robot has one: the limb of as many joints whose joint origins and stance gripper, in
    the base frame at the stance, are this limb's with y negated, and whose links weigh the
    same (HubRobo's lf and rf). What is mirrored is a start for an optimiser
    (LrstWarmStart.mirrored), so inertias and limits are not compared. For a free-flying
    base only (q's first 7 entries; a planar robot's swing frame has no side axis to
    reflect: Robot gives it none)."""
    data = model.createData()
    q = stance.copy()
    q[:7] = [0, 0, 0, 0, 0, 0, 1]  # the base at the origin: world is its frame
    pin.framesForwardKinematics(model, data, q)
    flip = np.array([1.0, -1.0, 1.0])
    shape = {name: (np.array([data.oMi[j].translation for j in lb.joint_ids]
                             + [data.oMf[lb.frame_id].translation]),
                    np.array([model.inertias[j].mass for j in lb.joint_ids]))
             for name, lb in limbs.items()}
    return {a: b for a in limbs for b in limbs
            if a != b and len(limbs[a].joint_ids) == len(limbs[b].joint_ids)
            and np.abs(shape[a][0] * flip - shape[b][0]).max() < MIRROR_TOL
            and np.abs(shape[a][1] - shape[b][1]).max() < 1e-9 * max(1.0, shape[a][1].max())}


def check_vector(x, size: int, what: str, names=None) -> np.ndarray:
    """x as a 1-D float array of ``size`` finite entries, else a ValueError that says which.
    ``names``: the entries' names, or a function that gives them (called on an error only:
    this check runs on every tick)."""
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.size != size:
        raise ValueError(f"{what} has {arr.size} entries, expected {size}")
    if np.isfinite(arr).all():  # the common case first
        return arr
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        names = names() if callable(names) else names
        labels = [names[i] if names else str(i) for i in bad]
        raise ValueError(f"{what} is not finite at {', '.join(labels)}")
    return arr


def model_dir() -> Path:
    """The installed share/ramp_planner/urdf (or the source tree's urdf/): the built-ins."""
    return builtin_dir()


def load_robot(robot: str | os.PathLike | Description) -> Robot:
    """Load a robot: a built-in's name (description.builtin_names), a description's YAML
    path, or a Description. ModelError (a DescriptionError) names what is wrong."""
    desc = robot if isinstance(robot, Description) else load_description(robot)
    root = (pin.JointModelFreeFlyer() if desc.root_joint == "free_flyer"
            else pin.JointModelPlanar())
    try:
        model = pin.buildModelFromXML(desc.urdf_xml, root)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{desc.name}: cannot parse its URDF: {exc}") from exc
    _check_inertias(model, desc.name)
    try:
        pin.loadReferenceConfigurationsFromXML(model, desc.srdf_xml, False)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{desc.name}: cannot read the stance from its SRDF: {exc}") from exc
    stance = np.array(model.referenceConfigurations["stance"])
    robot = Robot(desc, model, stance)
    _check_all_in_limbs(model, robot)
    from .kinematics import IKError, limb_geometry  # it builds on this module
    for limb in robot.limb_names:
        try:
            limb_geometry(robot, limb)
        except IKError as exc:
            raise ModelError(f"{exc} (the closed-form IK's limb families: a yaw joint then "
                             "two parallel pitch joints in 3-D; three parallel joints in the "
                             "plane)") from None
    robot.stance_q()  # on one surface plane, or a ModelError
    return robot


def _check_inertias(model: pin.Model, name: str) -> None:
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        if inertia.mass <= 0.0 or np.any(np.linalg.eigvalsh(inertia.inertia) <= 0.0):
            raise ModelError(f"{name}: the body of joint {model.names[j]} has no positive "
                             "mass or inertia")


def _check_all_in_limbs(model: pin.Model, robot: "Robot") -> None:
    """Every joint after the root belongs to a limb: one outside would move as a rigid part
    of the base in the plans, and as a joint in the simulator."""
    mine = {j for limb in robot.limbs.values() for j in limb.joint_ids}
    loose = [model.names[j] for j in range(2, model.njoints) if j not in mine]
    if loose:
        raise ModelError(f"{robot.name}: joints {loose} are in no limb of the SRDF (a group "
                         "per limb, a chain from the base link to the gripper)")


def _limb(model: pin.Model, chain: LimbChain, stance: np.ndarray, robot: str) -> Limb:
    """A limb from its SRDF chain: the joints from the root body to the tip link."""
    name, what = chain.name, f"{robot} limb {chain.name!r}"
    for link in (chain.base_link, chain.tip_link):
        if not model.existFrame(link):
            raise ModelError(f"{what}: the URDF has no link {link!r} (its SRDF chain's)")
    if model.frames[model.getFrameId(chain.base_link)].parentJoint != 1:
        raise ModelError(f"{what}: its chain must start at the base link, the URDF's root, "
                         f"not {chain.base_link!r}")
    fid = model.getFrameId(chain.tip_link)
    ids, j = [], model.frames[fid].parentJoint
    while j > 1:
        ids.append(j)
        j = model.parents[j]
    ids.reverse()
    kinds = [model.joints[j].shortname() for j in ids]
    bad = [model.names[j] for j, kind in zip(ids, kinds) if kind not in _REVOLUTE]
    if bad:
        raise ModelError(f"{what}: joints {bad} are not revolute joints with limits (a limb "
                         "is a serial chain of revolute joints)")
    if len(ids) != JOINTS_PER_LIMB:
        raise ModelError(f"{what}: {len(ids)} joints from {chain.base_link!r} to "
                         f"{chain.tip_link!r} ({[model.names[j] for j in ids]}); a limb has "
                         f"{JOINTS_PER_LIMB}")
    names = tuple(model.names[j] for j in ids)
    q_idx = np.array([model.joints[j].idx_q for j in ids])
    v_idx = np.array([model.joints[j].idx_v for j in ids])
    lower, upper = model.lowerPositionLimit[q_idx].copy(), model.upperPositionLimit[q_idx].copy()
    if np.any(~np.isfinite(lower)) or np.any(~np.isfinite(upper)) or np.any(lower >= upper):
        raise ModelError(f"{what}: joints {list(names)} need finite limits with lower < upper")
    at = stance[q_idx]
    outside = [n for n, v, lo, hi in zip(names, at, lower, upper) if not lo <= v <= hi]
    if outside:
        raise ModelError(f"{what}: the stance puts {outside} outside their limits")
    return Limb(name=name, joint_names=names, joint_ids=tuple(ids), q_idx=q_idx,
                v_idx=v_idx, gripper_frame=chain.tip_link, frame_id=fid, lower=lower,
                upper=upper, velocity_limit=model.velocityLimit[v_idx].copy(),
                effort_limit=model.effortLimit[v_idx].copy(), stance=at.copy())
