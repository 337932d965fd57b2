"""Recordings and the Foxglove live view, read by readers that share nothing with our writer.

Issue 17: Foxglove's parser (``@foxglove/rosmsg`` ``parse(schema, {ros2: true})``) rejected every
schema we wrote (``MSG: std_msgs/msg/Header`` where the field says ``std_msgs/Header``). The schema
text is now rosbag2's; these tests hold it to that and decode real files with the TypeScript stack
Foxglove is built on (run by node) and with rosbags, and compare what they decode with what was
published. ``tests/recording.py`` additionally runs both readers over every recording the suite
writes.
"""
from __future__ import annotations

import importlib.util
import json
import pathlib
import shutil
import socket
import struct
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Duration, Time  # noqa: E402
from geometry_msgs.msg import Point, PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import ColorRGBA, String  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from recording import check_recordings  # noqa: E402
from robot_3r_sim.tools import mcap_check  # noqa: E402
from robot_3r_sim.tools.msgdefs import DELIMITER, interface_file, message_definition, msg_dependencies  # noqa: E402
from rosutil import NodeProcess, run  # noqa: E402

pytestmark = pytest.mark.ros

#: Every type the project records or streams.
PROJECT_TYPES = ("sensor_msgs/msg/JointState", "visualization_msgs/msg/MarkerArray",
                 "trajectory_msgs/msg/JointTrajectory", "nav_msgs/msg/Path", "std_msgs/msg/String")


def node_missing() -> bool:
    return shutil.which("node") is None


needs_node = pytest.mark.skipif(node_missing(), reason="node is not installed (the TypeScript reader "
                                                       "runs on Node.js; apt-get install nodejs npm)")


# ------------------------------------------------------------------------------------------
# The schema text
# ------------------------------------------------------------------------------------------
def test_schema_text_is_rosbag2s_byte_for_byte():
    # rosbag2's get_full_text for std_msgs/msg/Header: the root file as it is, no MSG line of its
    # own, then "\n", 80 '=', "MSG: " + the name as the field writes it, and that file as it is.
    header = interface_file("std_msgs/msg/Header", ".msg").read_bytes().decode()
    stamp = interface_file("builtin_interfaces/msg/Time", ".msg").read_bytes().decode()
    assert message_definition("std_msgs/msg/Header") == \
        header + "\n" + "=" * 80 + "\nMSG: builtin_interfaces/Time\n" + stamp


@pytest.mark.parametrize("type_name", PROJECT_TYPES)
def test_every_field_type_has_exactly_one_definition_under_its_own_name(type_name):
    text = message_definition(type_name)
    sections = text.split("\n" + DELIMITER + "\n")
    assert not sections[0].startswith("MSG:")
    names = [s.split("\n", 1)[0] for s in sections[1:]]
    assert all(n.startswith("MSG: ") and n.count("/") == 1 for n in names), names
    defined = {n[5:]: s.split("\n", 1)[1] for n, s in zip(names, sections[1:])}
    assert len(defined) == len(names)
    # Each section's field types are defined (the lookup a parser does), in sorted order, depth first.
    order = []

    def visit(section_text, package):
        for dep in msg_dependencies(section_text, package):
            assert dep in defined, f"{type_name}: {dep} used but not defined"
            if dep not in order:
                order.append(dep)
                visit(defined[dep], dep.split("/")[0])

    visit(sections[0], type_name.split("/")[0])
    assert order == list(defined)


def test_dependency_rule_is_rosbag2s():
    text = ("# Pose in a comment is not a field\nHeader header\nint32 A=1\nstring<=5 s\n"
            "  geometry_msgs/Point[<=3] p # c\nfloat64[] x\nwstring w\nMarker m\n\n")
    assert msg_dependencies(text, "visualization_msgs") == [
        "geometry_msgs/Point", "visualization_msgs/Header", "visualization_msgs/Marker"]


# ------------------------------------------------------------------------------------------
# Published -> recorded -> decoded by every reader, compared field by field
# ------------------------------------------------------------------------------------------
def _published() -> dict[str, object]:
    """One message per recorded type, with every kind of field the project uses filled in."""
    stamp = Time(sec=1_700_000_000, nanosec=123_456_789)
    bare = JointState(name=["joint1", "joint2", "joint3"], position=[0.1, -0.2, 0.3])
    bare.header.stamp, bare.header.frame_id = stamp, "world"
    full = JointState(name=["joint1"], position=[1.0], velocity=[0.5], effort=[-2.0])
    cube = Marker(ns="obstacles", id=3, type=Marker.CUBE, action=Marker.ADD, frame_locked=True)
    cube.header.stamp, cube.header.frame_id = stamp, "world"
    cube.pose.position.x, cube.pose.orientation.w = 0.75, 1.0
    cube.scale.x = cube.scale.y = cube.scale.z = 0.25
    cube.color = ColorRGBA(r=1.0, g=0.64, b=0.0, a=0.9)
    cube.lifetime = Duration(sec=2, nanosec=5)
    line = Marker(ns="path", id=0, type=Marker.LINE_STRIP, text="ee path",
                  points=[Point(x=0.1, y=0.2, z=0.3), Point(x=-1.0, y=2.5, z=1e-9)],
                  colors=[ColorRGBA(r=0.2, a=1.0), ColorRGBA(g=0.4, a=0.5)])
    line.scale.x = 0.01
    trajectory = JointTrajectory(joint_names=["joint1", "joint2", "joint3"], points=[
        JointTrajectoryPoint(positions=[0.0, 0.5, 0.5], time_from_start=Duration(sec=0)),
        JointTrajectoryPoint(positions=[1.5, 0.6, 1.4], velocities=[0.0, 0.0, 0.0],
                             time_from_start=Duration(sec=3, nanosec=250_000_000))])
    trajectory.header.stamp = stamp
    path = Path()
    path.header.frame_id = "world"
    for x in (0.0, 0.4):
        pose = PoseStamped()
        pose.header.frame_id, pose.pose.position.x, pose.pose.orientation.w = "world", x, 1.0
        path.poses.append(pose)
    return {"/readers/joint_states": bare, "/readers/joint_states_full": full,
            "/readers/markers": MarkerArray(markers=[cube, line]),
            "/readers/trajectory": trajectory, "/readers/path": path,
            "/readers/string": String(data="grüße, ROS 2")}


@pytest.fixture(scope="module")
def node():
    rclpy.init()
    n = Node("mcap_readers_test")
    yield n
    n.destroy_node()
    rclpy.try_shutdown()


@needs_node
def test_published_messages_decode_identically_in_every_reader(node, mcap_recorder):
    assert mcap_check.typescript_unavailable() is None, mcap_check.typescript_unavailable()
    sent = _published()
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    wire = []  # what DDS delivers for the bare JointState: what rosbag2 would record
    node.create_subscription(JointState, "/readers/joint_states", wire.append, latched, raw=True)
    rec = mcap_recorder(["/readers/*"])
    publishers = []
    for topic, msg in sent.items():
        publishers.append(node.create_publisher(type(msg), topic, latched))
        publishers[-1].publish(msg)
    for topic in sent:
        deadline = time.monotonic() + 30
        while f"First message on {topic}" not in rec.process.output:
            assert time.monotonic() < deadline, f"{topic} never recorded:\n{rec.process.output}"
            rclpy.spin_once(node, timeout_sec=0.05)
    while not wire:
        rclpy.spin_once(node, timeout_sec=0.05)
    rec.stop()  # also runs both independent readers over the whole file (check_recordings)

    ts = mcap_check.read_with_typescript([rec.path])[0]
    rb = mcap_check.read_with_rosbags(rec.path)
    py = mcap_check.read_with_mcap_ros2(rec.path)
    for reader in (ts, rb, py):
        assert reader.ok, f"{reader.name}: {reader.first_error}"
        assert {c.topic for c in reader.channels} == set(sent)
    for topic, msg in sent.items():
        # As it went over the wire: float32 fields (colours) rounded to float32.
        expected = mcap_check.to_plain(deserialize_message(serialize_message(msg), type(msg)))
        assert ts.channel(topic).first == expected, f"TypeScript decoded {topic} differently"
        assert rb.channel(topic).first == expected, f"rosbags decoded {topic} differently"

    # platform.md's "8 bytes of padding" is rclpy.serialize_message's, not DDS's: it returns a
    # longer buffer for a JointState with empty velocity/effort, which strict rosbags rejects;
    # the recorder writes the DDS sample, byte for byte what a raw subscriber gets.
    from mcap.reader import make_reader
    with open(rec.path, "rb") as f:
        recorded = [m.data for _, c, m in make_reader(f).iter_messages()
                    if c.topic == "/readers/joint_states"]
    assert recorded == [bytes(wire[0])]
    assert len(serialize_message(sent["/readers/joint_states"])) > len(recorded[0])
    for pub in publishers:
        node.destroy_publisher(pub)


# ------------------------------------------------------------------------------------------
# robot_3r_record --check
# ------------------------------------------------------------------------------------------
def _recorded_file(node, mcap_recorder) -> pathlib.Path:
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = node.create_publisher(MarkerArray, "/check_markers", latched)
    pub.publish(_published()["/readers/markers"])
    rec = mcap_recorder(["/check_markers"])
    rec.wait_for_message("/check_markers")
    rec.stop()
    node.destroy_publisher(pub)
    return rec.path


@pytest.mark.slow
@needs_node
def test_check_reports_channels_counts_and_the_foxglove_error(node, mcap_recorder, tmp_path):
    good = _recorded_file(node, mcap_recorder)
    proc = run(["robot_3r_record", "--check", str(good)], timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "/check_markers" in proc.stdout and "visualization_msgs/msg/MarkerArray (ros2msg" in proc.stdout
    for reader in ("reader TypeScript (@mcap/core", "reader rosbags", "reader mcap_ros2"):
        assert any(line.strip().startswith(reader) and line.endswith("1 of 1 decoded, ok")
                   for line in proc.stdout.splitlines()), proc.stdout
    assert proc.stdout.splitlines()[-1] == "first decode error: none"

    # The same file with the old three-part MSG names: Foxglove's parser refuses it.
    from mcap.reader import make_reader
    from mcap.writer import Writer
    old = tmp_path / "old_schema.mcap.bin"
    with open(good, "rb") as src, open(old, "wb") as dst:
        writer = Writer(dst)
        writer.start(profile="ros2", library="old robot_3r_record")
        ids = {}
        for schema, channel, message in make_reader(src).iter_messages():
            if channel.id not in ids:
                text = schema.data.decode()
                for dep in {line[5:] for line in text.splitlines() if line.startswith("MSG: ")}:
                    pkg, name = dep.split("/")
                    text = text.replace(f"MSG: {dep}\n", f"MSG: {pkg}/msg/{name}\n")
                sid = writer.register_schema(schema.name, schema.encoding, text.encode())
                ids[channel.id] = writer.register_channel(channel.topic, "cdr", sid, channel.metadata)
            writer.add_message(ids[channel.id], message.log_time, message.data, message.publish_time)
        writer.finish()
    proc = run(["robot_3r_record", "--check", str(old)], timeout=120)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    last = proc.stdout.splitlines()[-1]
    assert last.startswith("first decode error: TypeScript: /check_markers: schema: Expected 1 top "
                           "level type definition for"), last


@pytest.mark.parametrize("name, content, message", [
    ("", None, "is a directory"),
    ("missing.mcap", None, "no such file"),
    ("empty.mcap", b"", "is empty"),
    ("text.mcap", b"hello\n", "does not start with the MCAP magic"),
], ids=["directory", "missing", "empty", "not-mcap"])
def test_check_of_a_non_file_is_one_line_exit_2(tmp_path, name, content, message):
    target = tmp_path / name
    if content is not None:
        target.write_bytes(content)
    proc = run(["robot_3r_record", "--check", str(target)], timeout=60)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr


# ------------------------------------------------------------------------------------------
# The Foxglove live view's advertised schemas
# ------------------------------------------------------------------------------------------
@needs_node
@pytest.mark.skipif(importlib.util.find_spec("foxglove") is None, reason="foxglove-sdk not installed")
def test_live_view_schemas_and_messages_decode_in_both_readers():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from test_bringup import READY, _ws_connect, _ws_recv, _ws_send_text, stop_cleanly

    wanted = {"/joint_states": JointState, "/obstacle_markers": MarkerArray,
              "/robot_link_markers": MarkerArray}
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with NodeProcess(["robot_3r_bringup", "--foxglove", "--foxglove_port", str(port)]) as proc:
        proc.wait_for(rf"Foxglove live view on ws://localhost:{port}", timeout=30)
        proc.wait_for(READY, timeout=30)
        sock = _ws_connect(port)
        channels, subscribed, got = {}, {}, {}
        deadline = time.monotonic() + 60
        while set(got) != set(wanted):
            assert time.monotonic() < deadline, f"advertised {sorted(channels)}, got {sorted(got)}"
            for topic in wanted:
                if topic in channels and topic not in got and \
                        time.monotonic() - subscribed.get(topic, (0, -1e9))[1] > 3.0:
                    sub_id = len(subscribed) + 1
                    subscribed[topic] = (sub_id, time.monotonic())
                    _ws_send_text(sock, json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": sub_id, "channelId": channels[topic]["id"]}]}))
            try:
                opcode, payload = _ws_recv(sock)
            except TimeoutError:
                continue
            if opcode == 1:
                message = json.loads(payload)
                if message.get("op") == "advertise":
                    channels.update({c["topic"]: c for c in message["channels"]})
            elif opcode == 2 and payload[0] == 1:
                sub_id, = struct.unpack_from("<I", payload, 1)
                topic = next((t for t, (i, _) in subscribed.items() if i == sub_id), None)
                if topic is not None:
                    got.setdefault(topic, payload[13:])
        sock.close()
        stop_cleanly(proc)

    advertised = []
    for topic in wanted:
        ch = channels[topic]
        schema = ch["schema"]
        assert ch["schemaEncoding"] == "ros2msg" and ch["encoding"] == "cdr"
        assert schema == message_definition(ch["schemaName"]), f"{topic}: advertised schema differs"
        advertised.append({"topic": topic, "schemaName": ch["schemaName"], "schemaEncoding": "ros2msg",
                           "schema": schema, "messageEncoding": "cdr", "messages": [got[topic]]})
    ts = mcap_check.read_channels_with_typescript(advertised)
    assert ts.ok, ts.first_error
    store = get_typestore(Stores.EMPTY)
    for ch in advertised:
        store.register(get_types_from_msg(ch["schema"], ch["schemaName"]))
    for ch in advertised:
        published = mcap_check.to_plain(deserialize_message(ch["messages"][0], wanted[ch["topic"]]))
        assert ts.channel(ch["topic"]).first == published
        strict = store.deserialize_cdr(ch["messages"][0], ch["schemaName"])
        assert mcap_check.to_plain(strict) == published


def test_check_recordings_fails_on_an_unreadable_file(tmp_path):
    """The suite-wide check is not a formality: a recording rosbags cannot open fails it."""
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 64)
    with pytest.raises(AssertionError, match="rosbags cannot read every message"):
        check_recordings([broken])
    assert sys.modules["recording"].closed_recording(broken) is False
