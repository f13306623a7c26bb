"""Shared test set-up: ROS isolation for every run, and the robot models."""
import os

import pytest

from ramp_bringup_scripts import domains  # (rclpy reads the domain at init, not at import)
from ramp_planner.robots import load_robot


def _own_domain() -> int:
    """A DDS domain of this test process's own, held by its host-wide lock (domains.claim)
    until the process ends: another pytest worker, or a run started with --domain auto (ours
    or a test's), never takes it, even while no node of ours is on it."""
    start = 1 + os.getpid() % 100
    for k in range(domains.MAX_DOMAIN_ID):
        domain = 1 + (start - 1 + k) % domains.MAX_DOMAIN_ID
        if domains.claim(domain):
            return domain
    raise RuntimeError("every ROS domain id on this host is held")


# A private DDS domain per test process, discovery on this host only: parallel runs and
# other machines never see each other's topics. Set before any test initialises rclpy.
# (An exported ROS_DOMAIN_ID is overridden on purpose: tests never join a live system.)
os.environ["ROS_DOMAIN_ID"] = str(_own_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


@pytest.fixture(scope="session")
def hubrobo():
    return load_robot("hubrobo")


@pytest.fixture(scope="session")
def dual_arm():
    return load_robot("dual_arm")


@pytest.fixture(scope="session", params=["hubrobo", "dual_arm"])
def robot(request):
    return load_robot(request.param)


def tmpfs(path, options: str):
    """A tmpfs mounted at ``path`` for the with-block (the test is skipped where mounting is
    not allowed)."""
    import contextlib
    import subprocess

    @contextlib.contextmanager
    def mounted():
        path.mkdir()
        if subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                          capture_output=True).returncode != 0:
            pytest.skip("mounting a tmpfs is not allowed here")
        try:
            yield path
        finally:
            subprocess.run(["umount", "-l", str(path)], capture_output=True)
    return mounted()


@pytest.fixture
def small_disk(tmp_path):
    """A 256 KiB tmpfs: for running out of disk."""
    with tmpfs(tmp_path / "disk", "size=256k") as mount:
        yield mount
