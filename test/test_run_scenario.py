"""run_scenario end to end (sim_bridge, planner and record as processes over DDS), and every
figure of its summary.json recomputed here from the bag with an independent reader."""
import json
import math
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from test_workspace import ros2_run_path

from ramp_bringup_scripts.processes import ProcessGroup

TERMINAL = {"goal_reached": "success", "detached": "detached", "singularity": "singular",
            "joint_limit": "joint_limit", "timeout": "timeout", "error": "error", "hold": "error"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "dual_arm_lrst"
    res = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "run_scenario")),
                          "--scenario", "dual_arm_lrst", "--out", str(out), "--domain", "auto"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "sim" in res.stdout and "ended (" in res.stdout  # progress on the console
    assert "on ROS_DOMAIN_ID" in res.stdout  # a free one, picked by --domain auto
    return out


def read(bag):
    """Every message of the bag, decoded by rosbags: [(topic, t [s], message)]."""
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        return [(c.topic, t * 1e-9, reader.deserialize(raw, c.msgtype))
                for c, t, raw in reader.messages()]


def test_run_folder_and_summary_recomputed_from_the_bag(run_dir, dual_arm):
    summary = json.loads((run_dir / "summary.json").read_text())
    meta = yaml.safe_load((run_dir / "bag" / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert {p.name for p in (run_dir / "report").iterdir()} >= {"reactions.png",
                                                              "snapshots.png"}
    msgs = read(run_dir / "bag")
    topics = {t for t, _, _ in msgs}
    for name in ("/joint_states", "/odom", "/clock", "/ramp/events", "/diagnostics",
                 "/joint_trajectory_controller/joint_trajectory", "/robot_description",
                 "/grippers/fixed/wrench", "/grippers/swing/state", "/grippers/swing/command"):
        assert name in topics, name
    custom = meta["custom_data"]
    assert (summary["scenario"], summary["robot"], summary["method"], summary["alpha"]) == (
        "dual_arm_lrst", "dual_arm", "ramp", 0.0) == (
        custom["scenario"], custom["robot"], custom["method"], float(custom["alpha"]))

    events = [json.loads(m.data) for t, _, m in msgs if t == "/ramp/events"]
    outcome = next((TERMINAL[e["kind"]] for e in events if e["kind"] in TERMINAL), "timeout")
    assert summary["outcome"] == outcome == "success"
    clock = [m.clock.sec + 1e-9 * m.clock.nanosec for t, _, m in msgs if t == "/clock"]
    assert summary["sim_time_s"] == pytest.approx(max(clock) - min(clock))
    assert summary["wall_time_s"] == pytest.approx(
        (int(custom["wall_end_ns"]) - int(custom["wall_start_ns"])) * 1e-9)

    # reactions on grasping grippers: the state in force at each wrench sample's time (one
    # logged at the same instant counts)
    states = {}
    for t, stamp, m in msgs:
        if t.endswith("/state"):
            states.setdefault(t.split("/")[2], []).append((stamp, m.data))

    def grasping(limb, when):
        now = [s for ts, s in states.get(limb, []) if ts <= when]
        return bool(now) and now[-1] == 1
    forces, moments, pulls, pooled = [], [], [], []
    t0 = next(e["t0"] for e in events if e["kind"] == "phase_start")  # from the step's start
    end = next(e["t"] for e in events if e["kind"] == "goal_reached") + 0.5  # to its settle
    for t, stamp, m in msgs:
        limb = t.split("/")[2] if t.endswith("/wrench") else None
        if limb and t0 <= stamp <= end and grasping(limb, stamp):
            f = np.array([m.wrench.force.x, m.wrench.force.y, m.wrench.force.z])
            pulls.append(max(0.0, -f[1]))  # the dual-arm's wall faces +y
            pooled.append(np.linalg.norm(f))
            if limb == "fixed":  # the reaction figures: the fixed limb's F/T sensor (DESIGN)
                forces.append(np.linalg.norm(f))
                moments.append(math.dist((0, 0, 0), (m.wrench.torque.x, m.wrench.torque.y,
                                                     m.wrench.torque.z)))
    assert summary["reaction_limbs"] == ["fixed"]
    assert len(pooled) > len(forces)  # the swing limb grasped too, before and after its step
    for key, values in (("grf_N", forces), ("grm_Nm", moments)):
        assert summary[f"max_{key}"] == pytest.approx(max(values), rel=1e-9)
        assert summary[f"mean_{key}"] == pytest.approx(np.mean(values), rel=1e-9)
    assert summary["max_pull_N"] == pytest.approx(max(pulls), rel=1e-9, abs=1e-12)
    assert summary["max_grf_N"] > 0.01  # the step really pulled on the bolted limb

    odom = [m.pose.pose for t, _, m in msgs if t == "/odom"]
    assert summary["distance_advanced_m"] == pytest.approx(odom[-1].position.x
                                                           - odom[0].position.x, abs=1e-12)
    q0 = odom[0].orientation
    angles = [math.degrees(2 * math.acos(min(1.0, abs(q0.x * o.orientation.x
                                                       + q0.y * o.orientation.y
                                                       + q0.z * o.orientation.z
                                                       + q0.w * o.orientation.w))))
              for o in odom]
    assert summary["max_base_attitude_deg"] == pytest.approx(max(angles), abs=1e-9)

    # manipulability with Pinocchio directly: sqrt(det(J J^T)) of each limb's joint columns
    model, data = dual_arm.model, dual_arm.model.createData()
    q = pin.neutral(model)
    best = math.inf
    for t, _, m in msgs:
        if t != "/joint_states":
            continue
        for name, value in zip(m.name, m.position):
            q[model.joints[model.getJointId(name)].idx_q] = value
        for limb in ("fixed", "swing"):
            frame = model.getFrameId(f"{limb}_gripper")
            jac = pin.computeFrameJacobian(model, data, q, frame,
                                           pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[[0, 1, 5]]
            cols = [model.joints[model.getJointId(f"{limb}_joint{k}")].idx_v for k in (1, 2, 3)]
            jm = jac[:, cols]
            best = min(best, math.sqrt(max(np.linalg.det(jm @ jm.T), 0.0)))
    assert summary["min_manipulability"] == pytest.approx(best, rel=1e-6)

    assert summary["detachments"] == [
        {"t": e["t"], "limb": e["limb"], "pull_N": e["pull_N"]} for e in events
        if e["kind"] == "detached"] == []  # the fixed limb is bolted
    solves = [e["lrst_solve_ms"] for e in events
              if e["kind"] == "phase_start" and e.get("lrst_solve_ms") is not None]
    assert summary["lrst_solve_ms"] == {"median": pytest.approx(float(np.median(solves))),
                                        "max": pytest.approx(max(solves))}


def test_a_second_run_into_the_same_folder_is_refused(run_dir):
    res = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "run_scenario")),
                          "--scenario", "dual_arm_lrst", "--out", str(run_dir)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "not empty" in res.stderr


def test_an_unknown_scenario_is_refused(tmp_path):
    res = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "run_scenario")),
                          "--scenario", "moonwalk", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "unknown scenario" in res.stderr


def test_a_crashing_child_ends_the_run_as_an_error_and_leaves_no_process(tmp_path):
    """The simulator refuses its parameters and exits at once: the runner records an error
    event, stops the others, and the summary, from the bag, says so."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: broken\nrobot: dual_arm\nmethod: bl\nalpha: 0.0\n"
                   "timeout_s: 5.0\nsim:\n  contact_stiffness: -1.0\n")
    out = tmp_path / "run"
    res = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "run_scenario")),
                          "--scenario", str(bad), "--out", str(out), "--domain", "auto"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "error"
    events = [json.loads(m.data) for t, _, m in read(out / "bag") if t == "/ramp/events"]
    assert any(e["kind"] == "error" and "sim_bridge exited" in e.get("what", "")
               for e in events)
    ps = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
    assert str(out) not in ps  # the recorder, writing into the run folder, is gone


def test_a_planner_can_be_fed_a_replayed_run(run_dir, tmp_path):
    """The run's measured state (joint_states, odom, gripper states and /clock) replayed into
    a fresh planner: it plans from it and announces its first phase."""
    import sys
    import time

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String
    from trajectory_msgs.msg import JointTrajectory

    from ramp_msgs_py import qos
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("replay_probe", context=context)
    seen, said, clock = [], [], []
    node.create_subscription(String, "ramp/events", lambda m: seen.append(json.loads(m.data)),
                             qos.EVENTS)
    node.create_subscription(DiagnosticArray, "diagnostics",
                             lambda m: said.append(m.status[0].message), qos.STREAM)
    node.create_subscription(Clock, "/clock", lambda m: clock.append(m.clock.sec), qos.STREAM)
    node.create_subscription(JointTrajectory, "joint_trajectory_controller/joint_trajectory",
                             lambda m: None, qos.COMMAND)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        with ProcessGroup(tmp_path / "logs") as procs:
            procs.start("planner", [sys.executable, str(ros2_run_path("ramp_planner", "planner")),
                                    "--ros-args", "-p", "robot:=dual_arm", "-p", "method:=bl",
                                    "-p", "use_sim_time:=true",
                                    # this probe takes the trajectory (no simulator
                                    # here) and the events
                                    "-p", "wait_for_subscribers:=1",
                                    "-p", "wait_for_event_subscribers:=1"])
            procs.start("replay", [sys.executable,
                                   str(ros2_run_path("ramp_bringup_scripts", "replay")),
                                   str(run_dir / "bag"), "--wait", "30", "--topics",
                                   "/joint_states", "/odom", "/grippers/fixed/state",
                                   "/grippers/swing/state"])
            deadline = time.monotonic() + 120
            while not any(e["kind"] == "phase_start" for e in seen):
                assert time.monotonic() < deadline, (seen, said[-3:], len(clock), [
                    p.read_text()[-1500:] for p in (tmp_path / "logs").iterdir()])
                executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    first = next(e for e in seen if e["kind"] == "phase_start")
    assert (first["what"], first["limb"]) == ("leg", "swing")


def test_a_read_only_out_ends_run_scenario_in_one_line_naming_path_and_errno(tmp_path):
    from conftest import tmpfs
    with tmpfs(tmp_path / "ro", "ro,size=64k") as ro:
        res = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "run_scenario")),
                              "--scenario", "dual_arm_bl", "--out", str(ro / "run"),
                              "--domain", "auto"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    (line,) = res.stderr.strip().splitlines()
    assert str(ro / "run") in line and "Errno 30" in line


@pytest.mark.alone  # (beside it the other worker's DDS runs took 3 x as long)
@pytest.mark.timeout(900)  # (a whole walk, slowed by the load: run_scenario's own bound)
def test_hubrobo_pmd_reaches_its_goal_under_cpu_load_on_every_core(tmp_path):
    """Busy processes on every core beside the run: commands and reports come late, and the
    robot waits at the gates (pause events) instead of a limb moving on a gripper that has
    not done it, which detached a leg or made the planner hold. The walk still reaches its
    goal."""
    import os
    with ProcessGroup(tmp_path / "busy") as busy:
        for k in range(os.cpu_count() or 2):
            busy.start(f"busy{k}", [sys.executable, "-c", "while True: pass"])
        res = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "run_scenario")),
                              "--scenario", "hubrobo_pmd", "--out", str(tmp_path / "run"),
                              "--domain", "auto"],
                             capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    events = [json.loads(m.data) for t, _, m in read(tmp_path / "run" / "bag")
              if t == "/ramp/events"]
    kinds = [e["kind"] for e in events]
    assert summary["outcome"] == "success", [e for e in events if e["kind"] != "phase_start"]
    assert not {"detached", "hold", "error"} & set(kinds)


def test_the_bag_carries_transforms_of_the_simulated_robot(run_dir, dual_arm):
    """rosbags decodes every /tf and /tf_static message; chained from world, the transforms
    put each gripper where Pinocchio's forward kinematics of the joint states and odom of
    the same stamp puts it (or, where the bag lacks that odom, the latest before it, as the
    recorder's rule is; a joint state before the bag's first odom takes that first one: the
    recorder's odom subscription can match after its joint states'), to 1e-6 m; the
    robot's Foxglove layout names only topics the bag has."""
    from ramp_bringup_scripts.foxglove import layout, layout_topics
    msgs = read(run_dir / "bag")
    static = [m for t, _, m in msgs if t == "/tf_static"]
    moving = [m for t, _, m in msgs if t == "/tf"]
    joints = [m for t, _, m in msgs if t == "/joint_states"]
    assert len(static) == 1 and len(moving) == len(joints) > 10

    def stamp(header):
        return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
    odom = {stamp(m.header): m.pose.pose for t, _, m in msgs if t == "/odom"}
    by_stamp = {stamp(m.header): m for m in joints}
    fixed = {ts.child_frame_id: ts for ts in static[0].transforms}
    checked = 0
    first_odom = min(odom)
    for msg in moving:
        assert len({stamp(ts.header) for ts in msg.transforms}) == 1
    early = [m for m in moving if stamp(m.transforms[0].header) < first_odom]
    for msg in early + moving[::max(1, len(moving) // 12)]:
        when = stamp(msg.transforms[0].header)
        js, pose = by_stamp[when], odom[max((s for s in odom if s <= when), default=first_odom)]
        q = dual_arm.stance_q()
        for name, value in zip(js.name, js.position):
            chain = next(c for c in dual_arm.limbs.values() if name in c.joint_names)
            q[chain.q_idx[chain.joint_names.index(name)]] = value
        p, o = pose.position, pose.orientation
        q = dual_arm.with_base(q, pin.XYZQUATToSE3(np.array([p.x, p.y, p.z, o.x, o.y, o.z,
                                                             o.w])))
        edges = {**fixed, **{ts.child_frame_id: ts for ts in msg.transforms}}
        data = dual_arm.new_data()
        pin.framesForwardKinematics(dual_arm.model, data, q)
        for chain in dual_arm.limbs.values():
            frame, placement = chain.gripper_frame, pin.SE3.Identity()
            while frame != "world":
                ts = edges[frame]
                tr, rot = ts.transform.translation, ts.transform.rotation
                placement = pin.XYZQUATToSE3(np.array([tr.x, tr.y, tr.z, rot.x, rot.y, rot.z,
                                                       rot.w])) * placement
                frame = ts.header.frame_id
            want = data.oMf[chain.frame_id].translation
            assert np.abs(placement.translation - want).max() < 1e-6
        checked += 1
    assert checked >= 10
    bag_topics = {t for t, _, _ in msgs}
    assert layout_topics(layout(dual_arm.description)) <= bag_topics
