"""run_scenario: one scenario end to end, as separate processes over DDS.

    ros2 run ramp_bringup_scripts run_scenario --scenario hubrobo_pmd --out runs/hubrobo_pmd

Starts ``record`` (every topic, simulation time), then ``sim_bridge``, then ``planner``, each
its own process (a ProcessGroup: none outlives the runner, even when one crashes); runs until
a terminal event (goal reached, a detachment, a singularity, a joint limit, an error), a child
exits, or the scenario's timeout in simulated seconds; stops the planner and the simulator,
then the recorder, so that the bag holds the end; writes ``summary.json`` computed from the
bag alone and the per-run plots in ``report/``. The runner's own verdicts (timeout, a crashed
child) go into the bag as ``ramp/events``, so the summary can be recomputed from it.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import rclpy
import yaml
from rclpy.node import Node
from ramp_msgs_py import conversions as cv
from ramp_msgs_py import events, qos, topics
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from . import domains
from .bag import METADATA
from .bag import reindex
from .processes import ProcessGroup, last_line
from .scenarios import Scenario, load_scenario

# The nodes' parameters that the runner sets itself (from the scenario's robot, method and
# alpha, its sim section's holding force if it sets one, and the run's wiring): a scenario's
# planner or sim section may set any other parameter of the node's table, and nothing else.
RUNNER_SETS = {"planner": {"robot", "method", "alpha", "holding_force", "wait_for_subscribers",
                           "wait_for_event_subscribers"},
               "sim": {"robot"}}
TERMINAL = set(events.OUTCOMES) | {"hold"}
STARTUP_TIMEOUT = 120.0  # wall s for the processes to find each other and plan a first phase


def ros_args(params: dict) -> list[str]:
    """``--ros-args -p key:=value ...``; a string that ROS would read as YAML of another type
    (an inline mapping, a number) goes quoted, as a string."""
    out = ["--ros-args"]
    for key, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        if isinstance(value, str) and not isinstance(_yaml_value(text), str):
            text = json.dumps(value)
        out += ["-p", f"{key}:={text}"]
    return out


def _yaml_value(text: str):
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return None


def executable(package: str, name: str) -> list[str]:
    """argv prefix of an installed executable, run by this interpreter (as its shebang would
    in a sourced environment)."""
    from ament_index_python.packages import get_package_prefix
    return [sys.executable, str(Path(get_package_prefix(package)) / "lib" / package / name)]


class Runner(Node):
    """Watches ramp/events and /clock; publishes the runner's own verdicts as events."""

    def __init__(self):
        super().__init__("ramp_runner")
        self.events: list[dict] = []
        self.sim_time = 0.0
        self.pub_events = self.create_publisher(String, topics.EVENTS, qos.EVENTS)
        self.create_subscription(String, topics.EVENTS, self._on_event, qos.EVENTS)
        self.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.STREAM)

    def _on_event(self, msg: String) -> None:
        try:
            self.events.append(events.decode(msg.data))
        except ValueError:
            pass

    def _on_clock(self, msg: Clock) -> None:
        self.sim_time = cv.from_time(msg.clock)

    def verdict(self, kind: str, **info) -> None:
        self.pub_events.publish(cv.event(self.sim_time, kind, **info))

    def spin_until(self, condition, timeout: float, procs: ProcessGroup | None = None) -> bool:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline or (procs is not None and procs.exited()):
                return False
            rclpy.spin_once(self, timeout_sec=0.05)
        return True


def recorded_counts(bag_dir: Path) -> dict[str, int]:
    """Messages per topic that the recorder has written so far (its metadata.yaml, rewritten
    atomically at every flush, at least once a wall second); {} before the first."""
    try:
        info = yaml.safe_load((bag_dir / METADATA).read_text())["rosbag2_bagfile_information"]
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return {}
    return {t["topic_metadata"]["name"]: int(t["message_count"])
            for t in info.get("topics_with_message_count") or []}


def sim_streams(limbs) -> list[str]:
    """The simulator's streams that a run's bag must be receiving before the robot moves, for
    a robot with these limbs (its description's limb_names)."""
    return (["/" + topics.JOINT_STATES, "/" + topics.ODOM, topics.CLOCK]
            + ["/" + topics.gripper_wrench(limb) for limb in limbs])


def holding_force(scenario: Scenario, description) -> tuple[float | None, dict[str, str]]:
    """The holding force the scenario sets for both nodes (None: each takes every gripper's
    from the description), and the run's identity entries: that force, or the description's
    weakest gripper's, and which of the two it is."""
    from .summary import WEAKEST, weakest_gripper
    given = scenario.sim.get("holding_force")
    if given:
        return float(given), {"holding_force": str(float(given)), "holding_force_from": "scenario"}
    return None, {"holding_force": str(weakest_gripper(description)),
                  "holding_force_from": WEAKEST}


def section_keys(section: str) -> set[str]:
    """The parameters a scenario's ``section`` ("planner", "sim") may set: its node's table
    (ramp_planner.parameters.PARAMETERS, sim_bridge_node.PARAMETERS) less RUNNER_SETS."""
    if section == "planner":
        from ramp_planner.parameters import PARAMETERS
    else:
        from ramp_sim_bridge.sim_bridge_node import PARAMETERS
    return {name for name, _, _ in PARAMETERS} - RUNNER_SETS[section]


def check_sections(scenario: Scenario) -> None:
    for section in ("planner", "sim"):
        # a planner section may also name its gait (the node takes it from the robot)
        allowed = section_keys(section) | ({"gait"} if section == "planner" else set())
        unknown = set(getattr(scenario, section)) - allowed
        if unknown:
            raise ValueError(f"{scenario.path}: {section} has unknown parameters "
                             f"{sorted(unknown)}; known: {sorted(allowed)}")


def run(scenario: Scenario, out: Path, real_time_factor: float | None = None,
        log=print, domain: int | None = None) -> dict:
    """Run ``scenario`` into the run folder ``out`` on ROS domain ``domain`` (this process's
    by default), which must be free (domains.check_free); its summary."""
    from .report import run_report
    from .summary import SETTLE_S, summarize
    check_sections(scenario)
    # refused before check_free's 2 s look (--domain auto has looked already, in main); a
    # test process holds its own domain, so a run started there without --domain is refused
    if out.is_dir() and any(out.iterdir()):
        raise FileExistsError(f"run folder {out} is not empty")
    domain = domains.current() if domain is None else domain
    domains.check_free(domain)  # before anything of ours is on it
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    log(f"  {scenario.name}: on ROS_DOMAIN_ID {domain}")
    out.mkdir(parents=True, exist_ok=True)
    sim = {k: v for k, v in scenario.sim.items()}
    if real_time_factor is not None:
        sim["real_time_factor"] = real_time_factor
    sim.setdefault("real_time_factor", 1.0)
    planner = {k: v for k, v in scenario.planner.items() if k != "gait"}
    if scenario.terrain:  # the same ground for both (the planner's own search, the contacts)
        planner["terrain"] = sim["terrain"] = scenario.terrain
    description = scenario.robot_description()
    holding, identity = holding_force(scenario, description)
    if holding is not None:
        planner["holding_force"] = holding
    # the recorder adds the robot (its name and description) from --robot
    meta = [f"scenario={scenario.name}", f"method={scenario.method}",
            f"alpha={scenario.alpha}", *(f"{k}={v}" for k, v in identity.items())]
    if scenario.terrain:
        meta.append(f"terrain={scenario.terrain}")
    rclpy.init(domain_id=domain)
    runner = Runner()
    try:
        with ProcessGroup(out / "logs") as procs:
            procs.start("record", executable("ramp_bringup_scripts", "record")
                        + ["--out", str(out / "bag"), "--robot", scenario.robot, "--meta", *meta]
                        + ros_args({"use_sim_time": True}), env=env)
            if not runner.spin_until(lambda: "ramp_recorder" in runner.get_node_names(), 60,
                                     procs):
                raise RuntimeError(f"the recorder did not start: {procs.exited()}")
            procs.start("sim_bridge", executable("ramp_sim_bridge", "sim_bridge")
                        + ros_args({"robot": scenario.robot, **sim}), env=env)
            # the bag must be receiving the simulator's streams (not only subscribed to them:
            # DDS matches each topic on its own, seconds apart here) before anything moves
            streams = sim_streams(description.limb_names)
            ready = runner.spin_until(lambda: all(recorded_counts(out / "bag").get(t, 0) > 0
                                                  for t in streams), 60, procs)
            if not ready and not procs.exited():  # a crashed child: the run's error, below
                counts = recorded_counts(out / "bag")
                raise RuntimeError("after 60 s the recorder is still not receiving "
                                   f"{[t for t in streams if not counts.get(t)]}")
            procs.start("planner", executable("ramp_planner", "planner")
                        + ros_args({"robot": scenario.robot, "method": scenario.method,
                                    "alpha": scenario.alpha,
                                    # the simulator and the recorder take the trajectory;
                                    # the recorder and this runner the events
                                    "wait_for_subscribers": 2,
                                    "wait_for_event_subscribers": 2,
                                    "use_sim_time": True, **planner}), env=env)
            # the timeout counts from the first phase: starting up (DDS discovery among the
            # processes takes seconds) is not the scenario's time
            t_start, wall0, last_print = None, time.monotonic(), 0.0
            end = None
            while end is None:
                rclpy.spin_once(runner, timeout_sec=0.05)
                if t_start is None:
                    first = next((e for e in runner.events if e["kind"] == "phase_start"), None)
                    t_start = first["t"] if first is not None else None
                    if t_start is None and time.monotonic() - wall0 > STARTUP_TIMEOUT:
                        runner.verdict("error", what="the planner never started a phase")
                        end = "error"
                        break
                done = next((e for e in runner.events if e["kind"] in TERMINAL), None)
                if done is not None:
                    end = done["kind"]
                elif procs.exited():
                    name, code = next(iter(procs.exited().items()))
                    runner.verdict("error", what=f"{name} exited with code {code}")
                    end = "error"
                elif t_start is not None and runner.sim_time - t_start > scenario.timeout_s:
                    runner.verdict("timeout", after_s=scenario.timeout_s)
                    end = "timeout"
                if time.monotonic() - last_print > 1.0:
                    last_print = time.monotonic()
                    phases = [e for e in runner.events if e["kind"] == "phase_start"]
                    log(f"  {scenario.name}: sim {runner.sim_time:7.2f} s, wall "
                        f"{last_print - wall0:6.1f} s, phases {len(phases)}"
                        + (f", last {phases[-1].get('what')} {phases[-1].get('limb') or ''}"
                           if phases else ""), flush=True)
            settle = runner.sim_time + SETTLE_S  # let the bag see the end of the motion
            runner.spin_until(lambda: runner.sim_time >= settle, 10, procs)
            log(f"  {scenario.name}: ended ({end}) at sim {runner.sim_time:.2f} s; stopping")
            procs.stop(["planner", "sim_bridge"])
            recorder = procs.stop(["record"])["record"]
    finally:
        runner.destroy_node()
        rclpy.try_shutdown()
    failure = None
    if recorder != 0:  # its bag may lack its end and its index: keep what it holds
        failure = (f"the recorder ended with code {recorder}: "
                   f"{last_line(out / 'logs' / 'record.log') or 'it said nothing'}")
        log(f"  {scenario.name}: {failure}; reindexing the bag")
        try:
            reindex(out / "bag")
        except OSError as exc:  # a full disk: the summary reads the bag as it is
            log(f"  {scenario.name}: cannot reindex the bag: {exc}")
    summary = summarize(out / "bag")
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    run_report(out)
    if failure:
        raise RuntimeError(f"{failure} (summary.json covers what the reindexed bag holds)")
    return summary


def _domain_id(text: str) -> int:
    if not text.isdigit() or int(text) > domains.MAX_DOMAIN_ID:
        raise ValueError(f"--domain takes an id from 0 to {domains.MAX_DOMAIN_ID} or auto, "
                         f"not {text!r}")
    return int(text)


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="ramp-run-scenario",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", required=True, help="a name of DESIGN.md or a YAML path")
    parser.add_argument("--out", required=True, help="the run folder to create")
    parser.add_argument("--real-time-factor", type=float, default=None,
                        help="override the scenario's simulator speed")
    parser.add_argument("--domain", default=None, metavar="ID|auto",
                        help="the ROS_DOMAIN_ID to run on (default: the environment's); it "
                        "must be free of other nodes; auto picks a free one")
    argv = sys.argv[1:] if args is None else args
    opts, _ = parser.parse_known_args(argv)
    try:
        scenario = load_scenario(opts.scenario)
        domain = (domains.pick_free() if opts.domain == "auto"
                  else None if opts.domain is None else _domain_id(opts.domain))
        summary = run(scenario, Path(opts.out), opts.real_time_factor, domain=domain)
    except (ValueError, OSError, RuntimeError) as exc:  # OSError: the path and the errno
        print(f"ramp-run-scenario: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
