# The RAMP stack on ROS 2 Jazzy: the four packages colcon-built in a workspace, and a
# scenario end to end as the default command.
#
#   docker build -f docker/Dockerfile -t ramp .
#   docker run --rm -v "$PWD/runs:/runs" ramp                      # dual_arm_pmd into runs/
#   docker run --rm -v "$PWD/runs:/runs" ramp \
#       ros2 run ramp_bringup_scripts paper --out /runs/paper     # every scenario + report
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# A C compiler for LRST's compiled CasADi functions; pip for the libraries rosdep has no key
# for (or, for Pinocchio, not the version we pin).
RUN apt-get update \
    && apt-get install -y --no-install-recommends build-essential python3-pip \
        ros-jazzy-rmw-fastrtps-cpp ros-jazzy-common-interfaces \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /ws/src/ramp
COPY requirements.txt ./
# The pinned libraries of requirements.txt, minus what the image's ROS already provides (the
# ros-jazzy-* wheels, colcon) and the build tools the apt colcon works with. Pinocchio is the
# PyPI `pin` only: an apt ros-jazzy-pinocchio on PYTHONPATH would shadow it.
RUN grep -v -E '^(ros-jazzy-|colcon-|setuptools|wheel)' requirements.txt > /tmp/requirements.txt \
    && pip3 install --no-cache-dir --break-system-packages --ignore-installed \
        -r /tmp/requirements.txt

COPY ramp_msgs_py ramp_msgs_py
COPY ramp_planner ramp_planner
COPY ramp_sim_bridge ramp_sim_bridge
COPY ramp_bringup_scripts ramp_bringup_scripts
RUN source /opt/ros/jazzy/setup.bash \
    && rosdep update --rosdistro jazzy \
    && rosdep install --from-paths . --ignore-src -y --skip-keys pinocchio \
    && rm -rf /var/lib/apt/lists/* \
    && cd /ws && colcon build --event-handlers console_direct+

ENV RMW_IMPLEMENTATION=rmw_fastrtps_cpp \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    RAMP_CACHE_DIR=/var/cache/ramp_planner
COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "run", "ramp_bringup_scripts", "run_scenario", "--scenario", "dual_arm_pmd", \
     "--out", "/runs/dual_arm_pmd"]
