"""Limb, joint and frame names shared by every package (DESIGN.md). Plain Python: the cores
import this module, never message types."""

# Limbs of each robot, in the order the planner and the simulator list them.
LIMBS = {
    "hubrobo": ("lf", "lh", "rh", "rf"),  # left/right, front/hind
    "dual_arm": ("fixed", "swing"),
}
JOINTS_PER_LIMB = 3
WORLD_FRAME = "world"
BASE_FRAME = "base_link"


def joint_names(limb: str) -> tuple[str, ...]:
    """The limb's joints, from its root to its gripper."""
    return tuple(f"{limb}_joint{k}" for k in range(1, JOINTS_PER_LIMB + 1))


def gripper_frame(limb: str) -> str:
    return f"{limb}_gripper"


def robot_joint_names(robot: str) -> tuple[str, ...]:
    """Every actuated joint of a robot, limb by limb."""
    if robot not in LIMBS:
        raise ValueError(f"unknown robot {robot!r}; known robots: {', '.join(LIMBS)}")
    return tuple(j for limb in LIMBS[robot] for j in joint_names(limb))
