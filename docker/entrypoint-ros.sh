#!/bin/bash
# ROS 2 Jazzy and the colcon-built RAMP workspace, then the command.
set -e
source /opt/ros/jazzy/setup.bash
source /ws/install/setup.bash
exec "$@"
