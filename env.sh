# `source env.sh` after `make setup`: the shell then resolves packages as ros2 run does.
_ramp="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"; export AMENT_PREFIX_PATH="$_ramp/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" PATH="$_ramp/.venv/bin:$PATH" ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"; unset _ramp
