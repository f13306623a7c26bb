"""Bags: the writer against an independent reader (rosbags), SIGKILL survival, and record /
replay of real DDS traffic through the installed executables."""
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from ramp_bringup_scripts.bag import BagWriter, TopicInfo, read_bag
from ramp_msgs_py.qos import LATCHED, STREAM, qos_to_dict
from ramp_msgs_py.schemas import message_definition
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from test_workspace import ros2_run_path


def joint_state(k: int) -> JointState:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 10_000_000, 1_000_000_000)
    msg.name = ["lf_joint1", "lf_joint2"]
    msg.position = [0.001 * k, -0.002 * k]
    return msg


TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def cdr(msg: object) -> bytes:
    """CDR bytes as they travel over DDS, by an independent serializer (rosbags)."""
    return bytes(TYPESTORE.serialize_cdr(msg, msg.__msgtype__))


def cdr_joint_state(k: int) -> bytes:
    t = TYPESTORE.types
    stamp = t["builtin_interfaces/msg/Time"](*divmod(k * 10_000_000, 1_000_000_000))
    header = t["std_msgs/msg/Header"](stamp=stamp, frame_id="")
    return cdr(t["sensor_msgs/msg/JointState"](
        header=header, name=["lf_joint1", "lf_joint2"],
        position=np.array([0.001 * k, -0.002 * k]), velocity=np.array([]),
        effort=np.array([])))


def write_sample_bag(path: Path, n: int = 50) -> None:
    with BagWriter(path, chunk_size=512) as bag:
        bag.add_topic(TopicInfo("/joint_states", "sensor_msgs/msg/JointState",
                                [qos_to_dict(STREAM)]),
                      message_definition("sensor_msgs/msg/JointState"))
        bag.add_topic(TopicInfo("/robot_description", "std_msgs/msg/String",
                                [qos_to_dict(LATCHED)]),
                      message_definition("std_msgs/msg/String"))
        bag.write("/robot_description", 1_000,
                  cdr(TYPESTORE.types["std_msgs/msg/String"](data="<robot/>")))
        for k in range(n):
            bag.write("/joint_states", 2_000 + k * 10_000_000, cdr_joint_state(k))


def test_bag_layout_is_rosbag2_mcap(tmp_path):
    write_sample_bag(tmp_path / "bag")
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 51
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in info["topics_with_message_count"]}
    assert counts == {"/joint_states": 50, "/robot_description": 1}
    from mcap.reader import make_reader
    with open(tmp_path / "bag" / info["relative_file_paths"][0], "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == 51
        assert summary.statistics.chunk_count > 1  # chunked
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        for channel in summary.channels.values():
            qos = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert qos[0]["reliability"] == "reliable"
        assert {i.compression for i in summary.chunk_indexes} == {"zstd"}


def test_independent_reader_decodes_the_bag(tmp_path):
    write_sample_bag(tmp_path / "bag")
    with AnyReader([tmp_path / "bag"], default_typestore=TYPESTORE) as reader:
        assert {c.topic for c in reader.connections} == {"/joint_states", "/robot_description"}
        positions = [reader.deserialize(raw, c.msgtype).position[0]
                     for c, _, raw in reader.messages() if c.topic == "/joint_states"]
    assert positions == pytest.approx([0.001 * k for k in range(50)])


KILL_WRITER = textwrap.dedent("""
    import sys, time
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    from ramp_bringup_scripts.bag import BagWriter, TopicInfo
    from ramp_msgs_py.schemas import message_definition
    bag = BagWriter(sys.argv[1], chunk_size=2048)
    bag.add_topic(TopicInfo("/events", "std_msgs/msg/String"),
                  message_definition("std_msgs/msg/String"))
    k = 0
    while True:  # until killed
        bag.write("/events", 1000 + k, serialize_message(String(data="event %d " % k + "x" * 50)))
        k += 1
""")


def killed_writers_bag(bag_dir: Path) -> int:
    """A bag whose writer was SIGKILLed after at least 500 flushed messages; how many the last
    metadata.yaml counts."""
    proc = subprocess.Popen([sys.executable, "-c", KILL_WRITER, str(bag_dir)])
    meta = bag_dir / "metadata.yaml"
    try:
        deadline = time.monotonic() + 60
        flushed = 0
        while flushed < 500 and time.monotonic() < deadline and proc.poll() is None:
            if meta.is_file():
                flushed = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"][
                    "message_count"]
            time.sleep(0.02)
        assert flushed >= 500, "the writer never flushed"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    return flushed


def test_bag_reindex_makes_a_killed_writers_bag_readable_by_rosbags(tmp_path):
    bag_dir = tmp_path / "bag"
    killed_writers_bag(bag_dir)
    with pytest.raises(Exception):  # rosbags cannot open it as it is
        with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
            list(reader.messages())
    readable = [deserialize_message(m.data, String).data for m in read_bag(bag_dir)[1]]
    out = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "bag")), "reindex",
                          str(bag_dir)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 3, out.stderr  # done, around the torn end (said on stderr)
    assert "warning" in out.stderr and "Traceback" not in out.stderr
    with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
        texts = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert texts == readable and len(texts) >= 500
    custom = yaml.safe_load((bag_dir / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["custom_data"]
    assert custom["reindexed_from"].endswith(".damaged")
    assert (bag_dir / custom["reindexed_from"]).is_file()  # the original, kept
    info = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "bag")), "info",
                           str(bag_dir)], capture_output=True, text=True, timeout=120)
    assert info.returncode == 0 and f"{len(texts)} messages readable" in info.stdout


def test_a_flipped_bit_in_a_schema_is_a_warning_and_exit_3_not_a_traceback(tmp_path):
    write_sample_bag(tmp_path / "bag")
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data.replace(b"sensor_msgs/msg/JointState", b"sensor_msgs/msg/JointStatf"))
    out = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "replay")),
                          str(tmp_path / "bag"), "--rate", "100", "--wait", "0"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 3, out.stderr
    assert "Traceback" not in out.stderr
    assert "JointStatf" in out.stderr and "not replayed" in out.stderr
    assert "replayed 1 messages" in out.stdout + out.stderr  # the robot description


def test_completed_chunks_survive_sigkill(tmp_path):
    bag_dir = tmp_path / "bag"
    killed_writers_bag(bag_dir)
    meta = bag_dir / "metadata.yaml"
    info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"]["complete"] == "false"
    contents, messages = read_bag(bag_dir)
    texts = [deserialize_message(m.data, String).data for m in messages]
    assert contents.errors  # the summary is missing: read record by record
    # every message the last metadata.yaml counts is in a completed chunk, in order
    assert len(texts) >= info["message_count"]
    assert texts[:info["message_count"]] == [f"event {k} " + "x" * 50
                                            for k in range(info["message_count"])]


def test_corrupt_bag_reads_up_to_the_damage(tmp_path):
    write_sample_bag(tmp_path / "bag")
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    contents, messages = read_bag(tmp_path / "bag")
    got = [m for m in messages if m.topic == "/joint_states"]
    assert contents.errors and "damaged" in contents.errors[-1]
    assert 0 < len(got) < 50
    positions = [deserialize_message(m.data, JointState).position[0] for m in got]
    assert positions == pytest.approx([0.001 * k for k in range(len(got))])


# --- record and replay over DDS -----------------------------------------------------------

def spin_until(executor, condition, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True


@pytest.fixture
def ros_node():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bag_test", context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    yield node, executor
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


def test_a_burst_faster_than_the_recorder_writes_is_recorded_whole(ros_node, tmp_path):
    """The recorder's thread is busy a moment about once a second (a chunk compressed and
    written; longer on a loaded machine); what comes meanwhile waits in its subscription's
    queue. A burst of 500 joint states, published at once by a publisher that keeps them all,
    is in the bag whole and in order (with a queue of 10, or the 100 of a discovered topic,
    the burst overran it)."""
    node, executor = ros_node
    name = node.resolve_topic_name("joint_states")
    keeps_all = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    js_pub = node.create_publisher(JointState, "joint_states", keeps_all)
    bag_dir = tmp_path / "bag"
    recorder = subprocess.Popen([str(ros2_run_path("ramp_bringup_scripts", "record")),
                                 "--out", str(bag_dir), "--topics", name],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    meta = bag_dir / "metadata.yaml"

    def all_flushed():
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return info["message_count"] >= 500
    try:
        assert spin_until(executor, lambda: js_pub.get_subscription_count() > 0), \
            "recorder never subscribed"
        for k in range(500):
            js_pub.publish(joint_state(k))
        spin_until(executor, all_flushed, timeout=20)  # (what it lost never comes)
    finally:
        recorder.send_signal(signal.SIGINT)
        out, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == 0, out
    with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
        js = [reader.deserialize(raw, c.msgtype).position[0] for c, _, raw in reader.messages()]
    assert js == pytest.approx([0.001 * k for k in range(500)])


def test_record_then_replay_over_dds(ros_node, tmp_path):
    node, executor = ros_node
    names = {p: node.resolve_topic_name(p) for p in ("joint_states", "robot_description")}
    js_pub = node.create_publisher(JointState, "joint_states", STREAM)
    desc_pub = node.create_publisher(String, "robot_description", LATCHED)
    desc_pub.publish(String(data="<robot name='r'/>"))
    bag_dir = tmp_path / "bag"
    recorder = subprocess.Popen([str(ros2_run_path("ramp_bringup_scripts", "record")),
                                 "--out", str(bag_dir), "--topics", *names.values()],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert spin_until(executor, lambda: js_pub.get_subscription_count() > 0
                          and desc_pub.get_subscription_count() > 0), "recorder never subscribed"
        for k in range(40):
            js_pub.publish(joint_state(k))
            executor.spin_once(timeout_sec=0.005)
        # the recorder is reliable: wait until its metadata counts everything, then stop it
        meta = bag_dir / "metadata.yaml"

        def all_flushed():
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            return info["message_count"] >= 41
        assert spin_until(executor, all_flushed, timeout=30)
    finally:
        recorder.send_signal(signal.SIGINT)
        out, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == 0, out
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"]["complete"] == "true"
    with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
        recorded = [(c.topic, reader.deserialize(raw, c.msgtype))
                    for c, _, raw in reader.messages()]
    js = [m.position[0] for t, m in recorded if t == names["joint_states"]]
    assert js == pytest.approx([0.001 * k for k in range(40)])
    assert [m.data for t, m in recorded if t == names["robot_description"]] == ["<robot name='r'/>"]

    # replay: same counts, same order, on the same topics
    node.destroy_publisher(js_pub)
    node.destroy_publisher(desc_pub)
    got, described = [], []  # per topic: DDS orders messages within a topic, not across
    node.create_subscription(JointState, "joint_states", lambda m: got.append(m.position[0]),
                             STREAM)
    node.create_subscription(String, "robot_description", lambda m: described.append(m.data),
                             LATCHED)
    clock = []
    node.create_subscription(Clock, "clock", lambda m: clock.append(
        m.clock.sec * 1_000_000_000 + m.clock.nanosec), STREAM)
    replay = subprocess.Popen([str(ros2_run_path("ramp_bringup_scripts", "replay")),
                               str(bag_dir), "--rate", "4", "--wait", "10"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        last = info["starting_time"]["nanoseconds_since_epoch"] + info["duration"]["nanoseconds"]
        spin_until(executor, lambda: replay.poll() is not None, 60)
        assert spin_until(executor, lambda: len(got) >= 40 and described and clock
                          and clock[-1] == last, 5), replay.communicate()[0]
    finally:
        if replay.poll() is None:
            replay.send_signal(signal.SIGINT)
        out, _ = replay.communicate(timeout=30)
    assert replay.returncode == 0, out
    assert described == ["<robot name='r'/>"]
    assert got == pytest.approx([0.001 * k for k in range(40)])
    # /clock carries the bag's time, forward only, up to its last message
    assert clock == sorted(clock) and clock[-1] == last


def test_on_sim_time_what_comes_before_the_first_clock_is_logged_at_its_first_reading(
        ros_node, tmp_path):
    """A recorder on simulation time whose /clock has not come yet (its subscription
    matched after the robot's topics, as on a loaded machine): the joint states it receives
    meanwhile are written, in order, at the clock's first reading, not at 0, so that a
    replay of the bag does not pause between them and the first tick (a planner fed by
    such a replay saw its joint states go stale and held)."""
    node, executor = ros_node
    js_topic = node.resolve_topic_name("joint_states")
    js_pub = node.create_publisher(JointState, "joint_states", STREAM)
    clock_pub = node.create_publisher(Clock, "/clock", STREAM)
    bag_dir = tmp_path / "bag"
    recorder = subprocess.Popen([str(ros2_run_path("ramp_bringup_scripts", "record")),
                                 "--out", str(bag_dir), "--topics", js_topic, "/clock",
                                 "--ros-args", "-p", "use_sim_time:=true"],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert spin_until(executor, lambda: js_pub.get_subscription_count() > 0
                          and clock_pub.get_subscription_count() > 0), "never subscribed"
        for k in range(10):  # before any clock
            js_pub.publish(joint_state(k))
            executor.spin_once(timeout_sec=0.005)
        # let them arrive before the first tick (the recorder shows nothing of what it
        # holds, so there is no condition to wait for); then the clock starts at 5 s
        time.sleep(0.2)
        for k in range(10, 30):
            t = 5.0 + 0.01 * (k - 10)
            clock_pub.publish(Clock(clock=rclpy.time.Time(seconds=t).to_msg()))
            js_pub.publish(joint_state(k))
            executor.spin_once(timeout_sec=0.01)
        meta = bag_dir / "metadata.yaml"
        assert spin_until(executor, lambda: yaml.safe_load(meta.read_text())[
            "rosbag2_bagfile_information"]["message_count"] >= 50, timeout=30)
    finally:
        recorder.send_signal(signal.SIGINT)
        out, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == 0, out
    with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
        logged = [(reader.deserialize(raw, c.msgtype).position[0], t)
                  for c, t, raw in reader.messages() if c.topic == js_topic]
    assert [p for p, _ in logged] == pytest.approx([0.001 * k for k in range(30)])
    times = [t for _, t in logged]
    assert times == sorted(times) and times[0] >= 5_000_000_000, times[:12]


def test_replay_gives_an_older_bags_events_to_todays_subscribers(ros_node, tmp_path):
    """A bag recorded while ramp/events was volatile: replayed, its events reach a
    subscriber with today's transient-local profile (a volatile publisher would not match
    it)."""
    from ramp_msgs_py import conversions as cv
    from ramp_msgs_py import qos, topics
    node, executor = ros_node
    old = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    name = node.resolve_topic_name(topics.EVENTS)
    bag_dir = tmp_path / "bag"
    with BagWriter(bag_dir) as bag:
        bag.add_topic(TopicInfo(name, "std_msgs/msg/String", [qos_to_dict(old)]),
                      message_definition("std_msgs/msg/String"))
        for k in range(3):
            text = cv.event(float(k), "phase_start", phase=k).data
            bag.write(name, 1_000 + k * 10_000_000,
                      cdr(TYPESTORE.types["std_msgs/msg/String"](data=text)))
    got = []
    node.create_subscription(String, topics.EVENTS, lambda m: got.append(m.data), qos.EVENTS)
    node.create_subscription(Clock, "clock", lambda m: None, STREAM)  # replay waits for it
    replay = subprocess.Popen([str(ros2_run_path("ramp_bringup_scripts", "replay")),
                               str(bag_dir), "--wait", "10"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        ok = spin_until(executor, lambda: len(got) == 3 and replay.poll() is not None, 30)
    finally:
        if replay.poll() is None:
            replay.send_signal(signal.SIGINT)
        out, _ = replay.communicate(timeout=30)
    assert ok and replay.returncode == 0, f"events {got}, exit {replay.returncode}: {out}"
    assert [cv.event_from_msg(String(data=d))["phase"] for d in got] == [0, 1, 2], out



def test_replay_of_a_missing_bag_says_so(tmp_path):
    out = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "replay")),
                          str(tmp_path / "nothing")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "nothing" in out.stderr


def test_record_refuses_an_existing_bag(tmp_path):
    write_sample_bag(tmp_path / "bag")
    out = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "record")), "--out",
                          str(tmp_path / "bag")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "not empty" in out.stderr


def test_replay_of_a_corrupt_bag_says_so_and_plays_what_is_intact(tmp_path):
    write_sample_bag(tmp_path / "bag")
    mcap = next((tmp_path / "bag").glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    intact = sum(1 for _ in read_bag(tmp_path / "bag")[1])
    out = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "replay")),
                          str(tmp_path / "bag"), "--rate", "100", "--wait", "0"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 3, out.stderr
    assert "damaged" in out.stderr
    assert f"replayed {intact} messages" in out.stdout + out.stderr


def test_a_full_disk_ends_the_recorder_in_one_line_leaving_a_readable_bag(small_disk,
                                                                        ros_node):
    node, executor = ros_node
    flood = node.create_publisher(String, "/flood", 10)
    bag_dir = small_disk / "bag"
    proc = subprocess.Popen([str(ros2_run_path("ramp_bringup_scripts", "record")), "--out",
                             str(bag_dir), "--topics", "/flood", "--compression", "none",
                             "--chunk-size", "8192"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while proc.poll() is None and time.monotonic() < deadline:
            flood.publish(String(data="x" * 4000))
            executor.spin_once(timeout_sec=0.002)
        assert proc.poll() is not None, "the recorder never hit the end of the disk"
        err = proc.stderr.read()
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 1, err[-2000:]
    assert "Traceback" not in err
    assert f"ramp-record: cannot write the bag {bag_dir}" in err and "Errno 28" in err
    contents, messages = read_bag(bag_dir)
    assert sum(1 for m in messages if m.topic == "/flood") > 10  # the flushed chunks


def test_a_sigkilled_recorders_bag_is_reindexed_into_one_rosbags_reads(ros_node, tmp_path):
    """The recorder itself, killed outright in the middle of a stream: `bag reindex` makes
    its bag one that rosbags opens, with every message that had reached the disk."""
    node, executor = ros_node
    flood = node.create_publisher(String, "/flood", 10)
    bag_dir = tmp_path / "bag"
    proc = subprocess.Popen([str(ros2_run_path("ramp_bringup_scripts", "record")), "--out",
                             str(bag_dir), "--topics", "/flood"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    meta = bag_dir / "metadata.yaml"
    try:
        deadline, k = time.monotonic() + 60, 0
        while time.monotonic() < deadline and not (meta.is_file() and yaml.safe_load(
                meta.read_text())["rosbag2_bagfile_information"]["message_count"] >= 200):
            flood.publish(String(data=f"message {k}"))
            k += 1
            executor.spin_once(timeout_sec=0.002)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    out = subprocess.run([str(ros2_run_path("ramp_bringup_scripts", "bag")), "reindex",
                          str(bag_dir)], capture_output=True, text=True, timeout=120)
    assert out.returncode in (0, 3) and "Traceback" not in out.stderr, out.stderr
    with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
        texts = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert len(texts) >= 200 and all(t.startswith("message ") for t in texts)


def test_record_takes_a_robot_description_path(tmp_path):
    """``record --robot PATH``: that robot's topics subscribed from the start, and its
    description (name, YAML and SRDF texts) in the metadata for rundata to rebuild it; a
    --meta that contradicts it, or a robot that is neither, is refused."""
    from bagtools import RENAMED, copied_hubrobo
    record = str(ros2_run_path("ramp_bringup_scripts", "record"))
    yaml_path = copied_hubrobo(tmp_path / "robots")
    bag_dir = tmp_path / "bag"
    proc = subprocess.Popen([record, "--out", str(bag_dir), "--robot", str(yaml_path),
                             "--meta", "scenario=crawl"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not any("/grippers/front_right/command" in line
                                                      for line in lines):
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
    finally:
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    text = "".join(lines) + out
    assert proc.returncode == 0, text
    for limb in RENAMED.values():
        assert f"recording /grippers/{limb}/wrench" in text
    custom = yaml.safe_load((bag_dir / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["custom_data"]
    assert (custom["robot"], custom["scenario"]) == ("crawler", "crawl")
    assert custom["robot_description_yaml"] == yaml_path.read_text()
    assert custom["robot_description_srdf"] == (tmp_path / "robots" / "crawler.srdf").read_text()
    assert custom["robot_source"] == str(yaml_path.resolve())
    # nobody published the URDF (no simulator here): the recorder wrote the robot's
    assert custom["robot_description_by"] == "recorder"
    urdf = [deserialize_message(m.data, String).data for m in read_bag(bag_dir)[1]
            if m.topic == "/robot_description"]
    assert urdf == [(tmp_path / "robots" / "crawler.urdf").read_text()]
    for argv, message in ((["--robot", str(yaml_path), "--meta", "robot=hubrobo"],
                           "--meta robot contradicts --robot"),
                          (["--robot", "spider"], "--robot spider: robot 'spider' is neither")):
        res = subprocess.run([record, "--out", str(tmp_path / "refused"), *argv],
                             capture_output=True, text=True, timeout=30)
        assert res.returncode == 2 and message in res.stderr, res.stderr
