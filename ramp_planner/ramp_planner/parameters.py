"""The planner node's parameters: names, defaults, ranges and descriptions (what
``ros2 param describe /planner`` shows). Declared by planner_node.py, ``robot`` first: the
gait's defaults are then the robot description's (``for_robot``); run_scenario derives the
keys a scenario's planner section may set from the names."""
from ramp_msgs_py.params import float_param, int_param, text_param, with_defaults

from .description import Description, builtin_names
from .methods import METHODS

GAIT_PARAMETERS = ("stride", "step_height", "lift", "swing_period", "grip_time",
                   "base_period", "goal_distance")

# Read-only: the robot, the gait's geometry and timing, and the node's own timing, fixed at
# start-up. The rest can be tuned while it runs (``ros2 param set /planner alpha 0.8``): the
# planning ones act from the next planned phase on, the reaction monitor's at once.
PARAMETERS = (
    text_param("robot", "hubrobo", f"a built-in robot ({' | '.join(builtin_names())}) or the "
               "path of a robot description's YAML"),
    text_param("terrain", "", "the ground (a legged robot's): empty or flat for the plane z = 0, "
               "a terrain YAML's path, or its mapping inline, e.g. {kind: asteroid, seed: 7, "
               "rms_m: 0.003, correlation_m: 0.05}; the simulator's must be the same"),
    text_param("terrain_source", "parameter", "where the ground comes from: parameter (the "
               "terrain parameter) | topic (terrain/points, latched: a perception's or the "
               "simulator's; the planner waits for it)"),
    text_param("method", "ramp", f"swing and distribution: {' | '.join(METHODS)}",
               read_only=False),
    float_param("alpha", 0.5, 0.0, 1.0, "momentum distribution factor"),
    # the gait's: defaults from the robot description
    float_param("stride", 0.08, 0.0, 0.3, "step length along +x, m", read_only=True),
    float_param("step_height", 0.04, 0.0, 0.2, "swing height above the start, m",
                read_only=True),
    float_param("lift", 0.01, 0.0, 0.05, "release lift and grasp lowering (a crawl), m",
                read_only=True),
    float_param("swing_period", 1.5, 0.2, 20.0, "a leg phase (lifts included), s",
                read_only=True),
    float_param("grip_time", 0.1, 0.0, 5.0,
                "a gripper's opening or closing: the limb stands still that long, s",
                read_only=True),
    float_param("base_period", 1.5, 0.2, 20.0, "duration of a base move, s", read_only=True),
    float_param("goal_distance", 0.40, 0.0, 10.0, "walk this far along +x (a crawl), m",
                read_only=True),
    float_param("w_force", 1.0, 0.0, 1e4, "LRST weight of max|dL_lin/dt|"),
    float_param("w_moment", 1.0, 0.0, 1e4, "LRST weight of max|dL_ang/dt|"),
    float_param("w_hmax", 15.0, 0.0, 1e4, "LRST weight of |h - max z|"),
    float_param("w_hmean", 15.0, 0.0, 1e4, "LRST weight of |h - mean z|"),
    float_param("manipulability_floor", 0.0, 0.0, 1.0,
                "ramp_qp keeps every limb's manipulability above this (0: no floor)"),
    text_param("swing_coupling", "alpha", "the reading of Eq. (8) that method ramp plans "
               "with: alpha (the lab's: H_b' = H_b - alpha H_bm,sw J_sw^+ J_b,sw) | full "
               "(H_b' = H_b - H_bm,sw J_sw^+ J_b,sw)", read_only=False),
    text_param("lrst_solver", "sqp", "who solves LRST: sqp (the SQP over the near-active "
               "samples, IPOPT where it fails) | ipopt (IPOPT alone: the verification path)",
               read_only=False),
    float_param("holding_force", 0.0, 0.0, 1e4,
                "the grippers' holding force, N; 0: each gripper's, from the robot description"),
    float_param("safety_fraction", 0.7, 0.05, 1.0,
                "slow down when a support tension passes this fraction of the holding force"),
    float_param("slowdown", 2.0, 1.0, 10.0, "time stretch of the rest of a phase on caution"),
    float_param("stale_timeout", 2.0, 0.05, 600.0,
                "hold when joint_states are older (wall s), or stamped further from the "
                "planner's clock (a clock mismatch: see use_sim_time)"),
    float_param("gripper_timeout", 1.0, 0.05, 60.0,
                "hold when a gripper has not opened (or grasped) this long after grip_time, s"),
    # 0.5 s: the first phase (and its first gate, a grip_time later) must reach the
    # controller before it starts, or the controller refuses it as ended before its receipt
    # (as joint_trajectory_controller does). On a loaded machine, two runs side by side with
    # their first plans compiling, the planner's clock was seen 0.33 s behind the
    # simulator's at that moment; 0.2 s was not enough
    float_param("start_delay", 0.5, 0.0, 60.0, "first phase this long after the state, s",
                read_only=True),
    float_param("rate", 50.0, 1.0, 1000.0, "control loop rate, Hz of the node's clock",
                read_only=True),
    int_param("wait_for_subscribers", 1, 0, 100,
              "publish the first phase once this many subscribers take the joint trajectory "
              "(a controller; with a recorder, 2)", read_only=True),
    int_param("wait_for_event_subscribers", 0, 0, 100,
              "... and this many take ramp/events (run_scenario asks for its recorder and "
              "itself: DDS discovery can take seconds)", read_only=True),
)


def for_robot(description: Description) -> tuple:
    """PARAMETERS less ``robot``, the gait's defaults those of the description."""
    gait = {k: v for k, v in description.gait.items() if k in GAIT_PARAMETERS}
    return with_defaults(PARAMETERS[1:], gait)
