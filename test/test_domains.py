"""Runs keep to a ROS domain of their own: a busy domain is refused, `auto` finds a free one."""
import json
import os
import subprocess
import time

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
    """... and the refusal keeps a claim this process held before (this test process's own
    domain, conftest.py's): another process still cannot take it."""
    import sys
    nodes, names = domains.occupants(occupied)
    assert "sim_bridge" in nodes and "/ramp/events" in names
    with pytest.raises(domains.DomainBusy, match=rf"ROS_DOMAIN_ID {occupied} is in use.*"
                       r"sim_bridge.*--domain auto"):
        domains.check_free(occupied)
    other = subprocess.run([sys.executable, "-c", "from ramp_bringup_scripts import domains; "
                            f"print(domains.claim({occupied}))"],
                           capture_output=True, text=True, timeout=60)
    assert other.stdout.strip() == "False", other.stderr


def test_auto_passes_over_a_busy_domain(occupied):
    free = domains.pick_free(start=occupied)
    assert free != occupied
    assert domains.occupants(free) == ([], [])


def test_a_second_run_on_the_domain_of_a_running_one_is_refused(tmp_path):
    """Two scenarios on one ROS_DOMAIN_ID: the second refuses to start (the first holds the
    domain's host-wide lock), naming the domain and the way out; the first runs on
    undisturbed to its end."""
    domain = domains.pick_free()
    domains.release(domain)  # for the first run to take
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    run_scenario = str(ros2_run_path("ramp_bringup_scripts", "run_scenario"))
    first = subprocess.Popen([run_scenario, "--scenario", "dual_arm_bl", "--out",
                              str(tmp_path / "first")], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 120  # until the first run's nodes are up
        while "sim_bridge" not in domains.occupants(domain, seconds=0.5)[0]:
            assert first.poll() is None and time.monotonic() < deadline, first.stdout.read()
        second = subprocess.run([run_scenario, "--scenario", "dual_arm_pmd", "--out",
                                 str(tmp_path / "second")], capture_output=True, text=True,
                                timeout=120, env=env)
        out, _ = first.communicate(timeout=600)
    finally:
        first.kill()
    assert second.returncode == 2, second.stdout + second.stderr
    assert f"ROS_DOMAIN_ID {domain} is held by another run on this host" in second.stderr
    assert "--domain auto" in second.stderr
    assert not (tmp_path / "second").exists()  # nothing was started
    assert first.returncode == 0, out[-3000:]
    assert json.loads((tmp_path / "first" / "summary.json").read_text())["outcome"] == "success"


def test_a_domain_another_process_holds_is_passed_over_and_refused():
    """Two runs starting at once cannot both take a domain: its host-wide lock. One held by
    another process (even one that shows nothing on DDS yet) is refused and passed over,
    and is free again once that process is killed."""
    import signal
    import sys
    # the holder takes a free one itself (a fixed one may be another worker's or run's)
    holder = subprocess.Popen([sys.executable, "-c",
                               "import sys, time; from ramp_bringup_scripts import domains; "
                               "print(domains.pick_free(seconds=0.2), flush=True); "
                               "time.sleep(600)"], stdout=subprocess.PIPE, text=True)
    try:
        domain = int(holder.stdout.readline())
        assert not domains.claim(domain)
        with pytest.raises(domains.DomainBusy, match="held by another run on this host"):
            domains.check_free(domain)
        assert domains.pick_free(start=domain, seconds=0.2) != domain
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert domains.claim(domain)  # the kernel let go of a killed holder's lock
    domains.release(domain)
