"""A ROS user's first run, over real DDS: the README's own two commands (read from its "First
run" block), each started on its own, with nothing else listening but an odom reader: the
robot walks, and both nodes say on their console what they do and how they stop. Then the
mistakes a user makes: the planner without ``use_sim_time`` (a clock mismatch, refused with
the fix in the message) and an integer for a floating-point parameter (accepted)."""
import json
import re
import shlex
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from ramp_msgs_py import qos, topics
from std_msgs.msg import String
from rosnode import TestNode
from test_workspace import ros2_run_path
from trajectory_msgs.msg import JointTrajectory

from ramp_bringup_scripts.processes import ProcessGroup

README = Path(__file__).resolve().parents[1] / "README.md"
ROSOUT_ERROR = "Failed to publish log message to rosout"


def readme_first_run() -> dict[str, list[str]]:
    """The `ros2 run` commands of the README's "First run" block, as argv of the installed
    executables under this interpreter (what `ros2 run` starts), by executable name."""
    section = README.read_text().split("\n## First run", 1)[1].split("\n## ", 1)[0]
    block = section.split("```", 2)[1]
    commands = {}
    for line in re.sub(r"\\\n\s*", " ", block).splitlines():
        words = shlex.split(line, comments=True)
        if words[:2] == ["ros2", "run"]:
            package, exe = words[2:4]
            commands[exe] = [sys.executable, str(ros2_run_path(package, exe))] + words[4:]
    assert set(commands) == {"sim_bridge", "planner"}, block
    return commands


def without(argv: list[str], name: str) -> list[str]:
    """argv less its ``-p name:=...``."""
    k = next(i for i, a in enumerate(argv) if a.startswith(f"{name}:="))
    assert argv[k - 1] == "-p"
    return argv[:k - 1] + argv[k + 1:]


@pytest.fixture
def listener():
    """A test node with only the subscriptions each test gives it."""
    p = TestNode("first_run_probe")
    yield p
    p.close()


def logs(path: Path) -> dict[str, str]:
    return {p.stem: p.read_text() for p in path.iterdir()}


def test_the_readme_commands_alone_walk_the_robot_and_say_what_they_do(listener, tmp_path):
    commands = readme_first_run()
    xs = []
    listener.node.create_subscription(Odometry, topics.ODOM,
                                      lambda m: xs.append(m.pose.pose.position.x), qos.STREAM)
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", commands["sim_bridge"])
        procs.start("planner", commands["planner"])
        listener.wait_for(lambda: xs and xs[-1] - xs[0] > 0.005, "the base to advance 5 mm",
                          timeout=180, procs=procs)
        codes = procs.stop(["planner", "sim_bridge"])
    said = logs(tmp_path / "logs")
    assert codes == {"planner": 0, "sim_bridge": 0}, said
    planner, sim = said["planner"], said["sim_bridge"]
    # start-up: the robot, the method, alpha, the rate and the clock
    assert re.search(r"\[INFO\].*hubrobo: method ramp, alpha 0\.5, loop 50 Hz, .*simulation "
                     r"time", planner), planner
    # each phase planned: index, kind, limb, planning and LRST times
    assert re.search(r"\[INFO\].*phase 0 \(leg lh\) planned in \d+ ms, LRST \d+ ms", planner)
    assert re.search(r"\[INFO\].*phase 1 \(base\) planned in \d+ ms", planner)
    assert "[INFO]" in sim and "hubrobo: physics 1000 Hz" in sim
    # how they stop, and nothing logged into a context already gone
    assert "stopping on SIGINT" in planner and "stopping on SIGINT" in sim
    assert "physics stopped at t = " in sim
    assert ROSOUT_ERROR not in planner + sim


def test_a_planner_on_wall_time_beside_the_simulator_refuses_to_step(listener, tmp_path):
    """Without use_sim_time the planner's clock is wall time and the robot's stamps are the
    simulator's: it must not step (its trajectories would start decades ahead), and says
    why, with the fix, in its log, an event and its diagnostic."""
    commands = readme_first_run()
    planner = without(commands["planner"], "use_sim_time")
    events, trajectories, diag = [], [], {}
    n = listener.node
    n.create_subscription(String, topics.EVENTS, lambda m: events.append(json.loads(m.data)),
                          qos.EVENTS)
    n.create_subscription(JointTrajectory, topics.JOINT_TRAJECTORY, trajectories.append,
                          qos.COMMAND)
    n.create_subscription(DiagnosticArray, topics.DIAGNOSTICS,
                          lambda m: diag.update({s.name: s for s in m.status}), qos.STREAM)
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", commands["sim_bridge"])
        procs.start("planner", planner)
        listener.wait_for(lambda: any(e["kind"] == "error" for e in events)
                          and "planner" in diag and diag["planner"].level
                          == DiagnosticStatus.ERROR, "the planner's refusal", 120, procs)
        t_refused = time.monotonic()  # and it stays refused: nothing is sent
        listener.wait_for(lambda: time.monotonic() > t_refused + 3.0, "3 s more", 10, procs)
        procs.stop(["planner", "sim_bridge"])
    (error,) = [e for e in events if e["kind"] == "error"]
    assert "clock mismatch" in error["reason"] and "use_sim_time:=true" in error["reason"]
    assert "use_sim_time" in diag["planner"].message
    assert not trajectories and not any(e["kind"] == "phase_start" for e in events)
    assert re.search(r"\[ERROR\].*not stepping: clock mismatch.*use_sim_time:=true",
                     logs(tmp_path / "logs")["planner"])


def test_integer_values_of_floating_point_parameters_are_taken(listener, tmp_path):
    """`alpha:=1` on the command line and `ros2 param set /planner alpha 0` (integers, as
    people type them) are taken as doubles; a string is still refused with its reason."""
    commands = readme_first_run()
    planner = without(commands["planner"], "alpha") + ["-p", "alpha:=1",
                                                        "-p", "holding_force:=1"]
    sim = commands["sim_bridge"] + ["-p", "holding_force:=1", "-p", "real_time_factor:=1"]
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("sim_bridge", sim)
        procs.start("planner", planner)
        values = {}
        for node in ("planner", "sim_bridge"):
            client = AsyncParameterClient(listener.node, node)
            listener.wait_for(client.services_are_ready, f"{node}'s parameters", 60, procs)
            future = client.get_parameters(["alpha" if node == "planner" else
                                            "real_time_factor", "holding_force"])
            listener.wait_for(future.done, "get_parameters", 30, procs)
            values[node] = [v.double_value for v in future.result().values]
            if node == "planner":
                set_int = client.set_parameters([Parameter("alpha", Parameter.Type.INTEGER, 0)])
                listener.wait_for(set_int.done, "set alpha 0", 30, procs)
                set_text = client.set_parameters([Parameter("alpha", Parameter.Type.STRING,
                                                            "half")])
                listener.wait_for(set_text.done, "set alpha half", 30, procs)
                after = client.get_parameters(["alpha"])
                listener.wait_for(after.done, "get alpha", 30, procs)
        procs.stop()
    assert values == {"planner": [1.0, 1.0], "sim_bridge": [1.0, 1.0]}
    assert set_int.result().results[0].successful
    refused = set_text.result().results[0]
    assert not refused.successful and "DOUBLE" in refused.reason
    assert after.result().values[0].double_value == 0.0


@pytest.mark.parametrize("sim_time,said", [(True, "waiting for /clock: use_sim_time is true"),
                                           (False, "waiting for joint_states, odom")])
def test_a_planner_started_alone_says_what_it_waits_for(tmp_path, sim_time, said):
    """Nothing else on the domain: its log says what it waits for (the simulator's /clock
    first, with use_sim_time, whose timers on the node's clock would never fire)."""
    planner = readme_first_run()["planner"]
    if not sim_time:
        planner = without(planner, "use_sim_time")
    with ProcessGroup(tmp_path / "logs") as procs:
        procs.start("planner", planner)
        log = tmp_path / "logs" / "planner.log"
        deadline = time.monotonic() + 60
        while said not in log.read_text():
            assert not procs.exited() and time.monotonic() < deadline, log.read_text()
            time.sleep(0.1)  # polling the log file for the line
    assert re.search(rf"\[INFO\].*{re.escape(said)}", log.read_text())
