"""RAMP planner: the ROS-free planning core (robots, kinematics, momentum) and, later, its node."""
