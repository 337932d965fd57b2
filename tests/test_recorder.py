"""robot_3r_record as a real process: nothing lost on SIGINT/SIGTERM, topics discovered while
recording, and the file carries what ROS tools and Foxglove need (full ros2msg schemas, CDR,
QoS and type-hash metadata, statistics)."""
from __future__ import annotations

import json
import signal
import sys
import time

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from rclpy.duration import Duration  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from recording import mcap_channels, read_mcap  # noqa: E402
from robot_3r_sim.tools.msgdefs import msg_dependencies  # noqa: E402
from robot_3r_sim.tools.recorder import message_definition  # noqa: E402
from rosutil import run  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def node():
    rclpy.init()
    n = Node("recorder_test_publisher")
    yield n
    n.destroy_node()
    rclpy.try_shutdown()


def wait_subscribed(node, pub, timeout=20.0):
    deadline = time.monotonic() + timeout
    while pub.get_subscription_count() == 0:
        assert time.monotonic() < deadline, "the recorder never subscribed"
        rclpy.spin_once(node, timeout_sec=0.02)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_stop_loses_nothing(sig, node, mcap_recorder):
    n = 2000
    topic = f"/recorder_test_{sig.name.lower()}"
    rec = mcap_recorder([topic])
    pub = node.create_publisher(String, topic, QoSProfile(depth=n,
                                                           reliability=ReliabilityPolicy.RELIABLE))
    wait_subscribed(node, pub)
    rec.wait_for_topic(topic)
    sent = [String(data=f"message {i}") for i in range(n)]
    for msg in sent:
        pub.publish(msg)
    # Acknowledged = in the recorder's DDS reader; the stop must not drop any of them.
    assert pub.wait_for_all_acked(Duration(seconds=20))
    rec.process.proc.send_signal(sig)
    assert rec.process.wait_exit(timeout=20) == 0
    rec.process.wait_for(rf"^Wrote {n} messages", timeout=5)
    recorded = read_mcap(rec.path)[topic]
    assert [m.msg.data for m in recorded] == [m.data for m in sent]
    node.destroy_publisher(pub)


def test_default_selection_discovers_later_topics_and_writes_full_metadata(node, mcap_recorder):
    rec = mcap_recorder()  # default: MarkerArray topics, /joint_states, paths
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    ignored = node.create_publisher(String, "/not_recorded_by_default", 10)
    # A MarkerArray topic that only appears after the recorder started, latched.
    pub = node.create_publisher(MarkerArray, "/late_markers", latched)
    msg = MarkerArray(markers=[Marker(ns="t", id=3, type=Marker.CUBE)])
    msg.markers[0].scale.x = 0.25
    pub.publish(msg)
    ignored.publish(String(data="x"))
    rec.wait_for_message("/late_markers")
    wait_subscribed(node, pub)
    messages = rec.stop()
    assert "/not_recorded_by_default" not in messages
    assert len(messages["/late_markers"]) == 1
    got = messages["/late_markers"][0].msg
    assert (got.markers[0].ns, got.markers[0].id, got.markers[0].scale.x) == ("t", 3, 0.25)

    channels = mcap_channels(rec.path)
    ch = channels["/late_markers"]
    assert (ch["schema"], ch["schema_encoding"], ch["encoding"]) == (
        "visualization_msgs/msg/MarkerArray", "ros2msg", "cdr")
    # Full definition: MarkerArray's text, then its 12 dependencies, each after 80 '=' and
    # named as the fields name them (rosbag2's format).
    assert ch["schema_text"] == message_definition("visualization_msgs/msg/MarkerArray")
    deps = [line[5:] for line in ch["schema_text"].splitlines() if line.startswith("MSG: ")]
    assert len(deps) == 12 and len(set(deps)) == 12
    assert "visualization_msgs/Marker" in deps and "std_msgs/Header" in deps
    assert ch["schema_text"].count("\n\n" + "=" * 80 + "\nMSG: ") == 12
    qos = yaml.safe_load(ch["metadata"]["offered_qos_profiles"])
    assert qos[0]["durability"] == "transient_local" and qos[0]["reliability"] == "reliable"
    hash_file = f"{sys.prefix}/share/visualization_msgs/msg/MarkerArray.json"
    with open(hash_file) as f:
        expected_hash = [h["hash_string"] for h in json.load(f)["type_hashes"]
                         if h["type_name"] == "visualization_msgs/msg/MarkerArray"][0]
    assert ch["metadata"]["topic_type_hash"] == expected_hash

    from mcap.reader import make_reader
    with open(rec.path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        stats = reader.get_summary().statistics
        raw = [m for _, c, m in reader.iter_messages() if c.topic == "/late_markers"]
    assert header.profile == "ros2"
    assert stats.message_count == sum(len(v) for v in messages.values())
    # CDR as rclpy (de)serialises it (padding bytes may differ, so compare decoded messages).
    assert deserialize_message(raw[0].data, MarkerArray) == msg
    assert deserialize_message(serialize_message(msg), MarkerArray) == msg
    node.destroy_publisher(pub)
    node.destroy_publisher(ignored)


def test_definitions_resolve_nested_and_same_package_types():
    text = message_definition("trajectory_msgs/msg/JointTrajectory")
    deps = [line[5:] for line in text.splitlines() if line.startswith("MSG: ")]
    # Depth first, each file's dependencies in sorted order, named as the fields write them.
    assert deps == ["std_msgs/Header", "builtin_interfaces/Time",
                    "trajectory_msgs/JointTrajectoryPoint", "builtin_interfaces/Duration"]
    assert msg_dependencies("Header header\nint32 A=1\nstring<=5 s\n# Pose p\n"
                            "  geometry_msgs/Point[<=3] p # c\nfloat64[] x\n", "std_msgs") \
        == ["geometry_msgs/Point", "std_msgs/Header"]


@pytest.mark.parametrize("argv, message", [
    (["--type", "nope_msgs/msg/Nothing"], "--type nope_msgs/msg/Nothing: no nope_msgs/msg/Nothing.msg"),
    (["--discovery-period", "0"], "--discovery-period must be > 0"),
    (["--chunk-interval", "0"], "--chunk-interval must be in (0, 60] s, got 0.0"),
    (["--chunk-interval", "nan"], "--chunk-interval must be in (0, 60] s, got nan"),
    (["--chunk-size", "10"], "--chunk-size must be 1024..67108864 bytes, got 10"),
    (["--check", "a.mcap", "/joint_states"], "--check and --recover do not record"),
    (["--check", "a.mcap", "--recover", "b.mcap"], "argument --recover: not allowed with argument --check"),
])
def test_bad_flags_exit_2(argv, message):
    proc = run(["robot_3r_record"] + argv, timeout=60)
    assert proc.returncode == 2
    assert message in proc.stderr.splitlines()[-1]


def test_malformed_ros_args_exit_2_and_leave_the_output_alone(tmp_path):
    """The ROS arguments are checked (by rclpy.init, in the one node entry point) before the
    output file is opened: an earlier recording under that name keeps its bytes."""
    output = tmp_path / "earlier.mcap"
    output.write_bytes(b"an earlier recording")
    proc = run(["robot_3r_record", "-o", str(output), "--ros-args", "-r", "__bogus"], timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines()[-1].startswith(
        "robot_3r_record: error: invalid --ros-args: Couldn't parse remap rule: '-r __bogus'")
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert output.read_bytes() == b"an earlier recording"


def test_a_second_recorder_on_the_same_file_is_refused(node, mcap_recorder):
    """Two recorders writing one file would interleave records into a file no reader accepts:
    the second one stops with one line, and the first one's file stays complete."""
    topic = "/recorder_test_busy"
    rec = mcap_recorder([topic])
    pub = node.create_publisher(String, topic, 10)
    wait_subscribed(node, pub)
    rec.wait_for_topic(topic)
    second = run(["robot_3r_record", "-o", str(rec.path), topic], timeout=60)
    assert second.returncode == 1
    assert second.stderr.strip() == (f"robot_3r_record: error: cannot write {rec.path}: "
                                     "another robot_3r_record is writing this file")
    pub.publish(String(data="still mine"))
    assert pub.wait_for_all_acked(Duration(seconds=20))
    assert [m.msg.data for m in rec.stop()[topic]] == ["still mine"]
    node.destroy_publisher(pub)
