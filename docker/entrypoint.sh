#!/bin/bash
# The venv's ROS and packages on the path (env.sh), then the command. `ros2-run PKG EXE ...`
# runs an installed executable as `ros2 run` would (ros2cli is not on PyPI).
set -e
cd /opt/ramp
source env.sh
if [ "$1" = "ros2-run" ]; then
    shift
    pkg=$1 exe=$2
    shift 2
    exec /opt/ramp/.venv/lib/"$pkg"/"$exe" "$@"
fi
exec "$@"
