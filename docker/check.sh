#!/usr/bin/env bash
# make docker-check: build the image and run it on this machine, as a new user would.
#
# Idempotent. As root (it installs packages): podman, runc and mmdebstrap from Debian's
# packages if podman is missing, and the containers.conf this sandbox needs (crun refuses
# its hybrid cgroups, and its rlimits cannot be raised); the base image bootstrapped with
# mmdebstrap and imported once under the name the Dockerfile pulls elsewhere (no registry
# here); a wheelhouse of requirements.txt (pip inside a container cannot verify the index's
# certificate here), given to the build as its `wheels` context. Then it builds the image,
# runs `describe` and one scenario with runs/ mounted, checks the summary, and prints the
# image's size and the build and run times.
set -euo pipefail
cd "$(dirname "$0")/.."
IMAGE=${IMAGE:-ramp}
BASE=${BASE:-debian:bookworm-slim}
CACHE=${DOCKER_CHECK_CACHE:-$HOME/.cache/ramp-docker}  # the base tarball and the wheelhouse
SCENARIO=${SCENARIO:-dual_arm_pmd}
mkdir -p "$CACHE"

if ! command -v podman >/dev/null; then
    echo "docker-check: installing podman, runc, mmdebstrap"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq podman runc mmdebstrap >/dev/null
fi
if [ ! -f /etc/containers/containers.conf ] || ! grep -q 'runtime = "runc"' /etc/containers/containers.conf; then
    echo "docker-check: /etc/containers/containers.conf for this sandbox (runc, cgroupfs, no rlimits)"
    mkdir -p /etc/containers
    cat > /etc/containers/containers.conf <<'CONF'
[containers]
default_ulimits = []

[engine]
cgroup_manager = "cgroupfs"
runtime = "runc"
CONF
fi
if ! podman image exists "$BASE"; then
    if [ ! -s "$CACHE/base.tar" ]; then
        echo "docker-check: bootstrapping $BASE with mmdebstrap"
        rm -rf "$CACHE/base.tar.part"
        mmdebstrap --variant=minbase --format=tar bookworm "$CACHE/base.tar.part" && mv "$CACHE/base.tar.part" "$CACHE/base.tar"
    fi
    podman import "$CACHE/base.tar" "$BASE" >/dev/null
fi
stamp="$CACHE/wheels/.requirements.sha256"
want=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "docker-check: the wheelhouse of requirements.txt"
    rm -rf "$CACHE/wheels" && mkdir -p "$CACHE/wheels"
    python3 -m pip download --quiet --disable-pip-version-check -r requirements.txt \
        -d "$CACHE/wheels" 2> "$CACHE/pip-download.log" || { cat "$CACHE/pip-download.log"; exit 1; }
    echo "$want" > "$stamp"
fi

t0=$(date +%s)
podman build --quiet -f docker/Dockerfile --build-arg BASE="$BASE" \
    --build-context wheels="$CACHE/wheels" -t "$IMAGE" . >/dev/null
t1=$(date +%s)
runs="$PWD/runs/docker-check"
rm -rf "$runs" && mkdir -p "$runs" "$CACHE/ramp_planner" && chmod 0777 "$runs" "$CACHE/ramp_planner"
podman run --rm "$IMAGE" ros2-run ramp_planner describe --robot dual_arm >/dev/null
t2=$(date +%s)
podman run --rm -v "$runs:/runs" -v "$CACHE/ramp_planner:/var/cache/ramp_planner" "$IMAGE" \
    ros2-run ramp_bringup_scripts run_scenario --scenario "$SCENARIO" --out "/runs/$SCENARIO" \
    --domain auto >/dev/null
t3=$(date +%s)
outcome=$(python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['outcome'])" \
    "$runs/$SCENARIO/summary.json")
for f in bag/metadata.yaml summary.json report/snapshots.png; do
    [ -s "$runs/$SCENARIO/$f" ] || { echo "docker-check: $runs/$SCENARIO/$f is missing"; exit 1; }
done
[ "$outcome" = success ] || { echo "docker-check: $SCENARIO ended $outcome"; exit 1; }
if podman run --rm "$IMAGE" sh -c 'ls -A /wheels 2>/dev/null | grep -q .'; then
    echo "docker-check: the final image holds the wheelhouse"; exit 1
fi
echo "docker-check: image $IMAGE $(podman image inspect "$IMAGE" --format '{{.Size}}' | awk '{printf "%.2f GB", $1/1e9}'), built in $((t1 - t0)) s; describe in $((t2 - t1)) s; $SCENARIO: $outcome in $((t3 - t2)) s, its run folder in $runs/$SCENARIO"
