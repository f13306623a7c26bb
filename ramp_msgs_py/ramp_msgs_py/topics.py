"""Topic names of DESIGN.md, relative so that a namespace can be pushed (but /clock)."""

JOINT_STATES = "joint_states"
ODOM = "odom"
JOINT_TRAJECTORY = "joint_trajectory_controller/joint_trajectory"
BASE_TRAJECTORY = "ramp/base_trajectory"
MARKERS = "ramp/markers"
DIAGNOSTICS = "diagnostics"
EVENTS = "ramp/events"
CLOCK = "/clock"  # absolute: use_sim_time nodes listen on /clock whatever their namespace
ROBOT_DESCRIPTION = "robot_description"


def gripper_wrench(limb: str) -> str:
    """WrenchStamped: what the surface applies on the robot at that gripper, world frame."""
    return f"grippers/{limb}/wrench"


def gripper_state(limb: str) -> str:
    """UInt8 GripperState, transient local."""
    return f"grippers/{limb}/state"


def gripper_command(limb: str) -> str:
    """Bool: true grasp, false release."""
    return f"grippers/{limb}/command"
