# The RAMP stack in a container: the pinned wheels of requirements.txt (ROS 2 Jazzy's PyPI
# wheels among them) and the four packages installed as `make setup` installs them, on a
# plain Debian base; a scenario end to end as the default command.
#
#   docker build -f docker/Dockerfile -t ramp .          # (or podman build)
#   docker run --rm -v "$PWD/runs:/runs" ramp             # dual_arm_pmd into runs/
#   docker run --rm ramp make test                        # the test suite, inside
#
# Where the package index or the base image cannot be reached (this project's machines),
# `make docker-check` gives the build a local wheelhouse as its `wheels` context and a base
# bootstrapped with mmdebstrap under the same name (docker/check.sh).
ARG BASE=debian:bookworm-slim

# empty unless the build is given one: --build-context wheels=DIR
FROM scratch AS wheels

FROM ${BASE} AS build
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 python3-venv gcc libc6-dev make \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/ramp
COPY --from=wheels . /wheels/
COPY . .
# a wheelhouse, where given, instead of the index; it stays in this stage only
RUN if [ -n "$(ls -A /wheels)" ]; then export PIP_NO_INDEX=1 PIP_FIND_LINKS=/wheels; fi \
    && make setup PYTHON=python3 \
    && rm -rf /root/.cache

FROM ${BASE}
# gcc: LRST compiles its CasADi functions at first use; make: `make test` and friends;
# procps: the tests look for leftover processes with ps
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 gcc libc6-dev make procps \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 1000 ramp \
    && mkdir -p /runs /var/cache/ramp_planner && chown ramp:ramp /runs /var/cache/ramp_planner
COPY --from=build --chown=ramp:ramp /opt/ramp /opt/ramp
USER ramp
WORKDIR /opt/ramp
# the compiled LRST functions survive between runs on a volume mounted here
ENV RAMP_CACHE_DIR=/var/cache/ramp_planner \
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
VOLUME ["/runs", "/var/cache/ramp_planner"]
ENTRYPOINT ["/opt/ramp/docker/entrypoint.sh"]
CMD ["ros2-run", "ramp_bringup_scripts", "run_scenario", "--scenario", "dual_arm_pmd", \
     "--out", "/runs/dual_arm_pmd", "--domain", "auto"]
