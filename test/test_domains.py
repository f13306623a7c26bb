"""Runs keep to a ROS domain of their own: a busy domain is refused, `auto` finds a free one."""
import os
import subprocess

import pytest
import rclpy
from std_msgs.msg import String
from test_workspace import ros2_run_path

from ramp_bringup_scripts import domains


@pytest.fixture(scope="module")
def occupied():
    """A node of 'another run' on this test run's domain (one for the module: a DDS
    participant made again right after one left is found late by the others)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("sim_bridge", context=context)
    node.create_publisher(String, "ramp/events", 10)
    yield domains.current()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def test_a_busy_domain_is_refused_naming_what_is_on_it(occupied):
    nodes, names = domains.occupants(occupied)
    assert "sim_bridge" in nodes and "/ramp/events" in names
    with pytest.raises(domains.DomainBusy, match=rf"ROS_DOMAIN_ID {occupied} is in use.*"
                       r"sim_bridge.*--domain auto"):
        domains.check_free(occupied)


def test_auto_passes_over_a_busy_domain(occupied):
    free = domains.pick_free(start=occupied)
    assert free != occupied
    assert domains.occupants(free) == ([], [])


def test_run_scenario_on_a_busy_domain_refuses_to_start(occupied, tmp_path):
    out = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "run_scenario")),
                          "--scenario", "dual_arm_bl", "--out", str(tmp_path / "run")],
                         capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, ROS_DOMAIN_ID=str(occupied)))
    assert out.returncode == 2, out.stdout + out.stderr
    assert f"ROS_DOMAIN_ID {occupied} is in use" in out.stderr
    assert "--domain auto" in out.stderr
    assert not (tmp_path / "run").exists()  # nothing was started
