"""robot_3r_bringup (the pip route's launch): same arguments as the launch file, both as plain
flags and as ``--ros-args -p``, all nodes in one process, clean stop on SIGINT/SIGTERM."""
from __future__ import annotations

import importlib.util
import signal

import pytest

pytest.importorskip("rclpy")

from rosutil import NodeProcess, run

pytestmark = pytest.mark.ros

READY = r"^robot_3r_bringup: running "


def stop_cleanly(proc: NodeProcess, sig=signal.SIGINT) -> None:
    proc.proc.send_signal(sig)
    assert proc.wait_exit(timeout=10) == 0, proc.output
    proc.wait_for(r"^robot_3r_bringup: stopped", timeout=5)
    assert "Traceback" not in proc.output
    assert "never retrieved" not in proc.output  # no callback failed during the teardown


@pytest.mark.parametrize("argv, count", [
    ([], 2),
    (["--is_dense", "true"], 10),
    (["--ros-args", "-p", "is_dense:=true"], 10),
    (["--is_dense", "false", "--ros-args", "-p", "is_dense:=true"], 2),  # plain flag wins
], ids=["default", "flag", "ros-args", "flag-wins"])
def test_scene_argument_both_ways(argv, count):
    with NodeProcess(["robot_3r_bringup"] + argv) as proc:
        proc.wait_for(READY, timeout=30)
        proc.wait_for(rf"Published {count} obstacle markers", timeout=10)
        assert "robot_3r_sim ready" in proc.output
        assert "Publishing robot geometry for robot_3r with 5 links" in proc.output
        stop_cleanly(proc)


def test_runs_all_nodes_and_records(mcap_recorder):
    rec = mcap_recorder(["/joint_states", "/obstacle_markers", "/robot_description",
                         "/robot_link_markers"])
    with NodeProcess(["robot_3r_bringup", "--is_dense", "true"]) as proc:
        proc.wait_for(READY, timeout=30)
        for topic in ("/joint_states", "/obstacle_markers", "/robot_description",
                      "/robot_link_markers"):
            rec.wait_for_message(topic)  # written, not only subscribed (latched data can lag)
        messages = rec.stop()
        stop_cleanly(proc, signal.SIGTERM)
    assert len(messages["/obstacle_markers"][-1].msg.markers) == 10
    assert messages["/robot_description"][-1].msg.data.lstrip().startswith("<")
    assert len(messages["/robot_link_markers"][-1].msg.markers) == 5
    js = messages["/joint_states"][-1].msg
    assert list(js.name) == ["joint1", "joint2", "joint3"] and list(js.position) == [0.0] * 3


def test_without_planning_nodes_only_the_simulator_runs():
    with NodeProcess(["robot_3r_bringup", "--launch_planning_nodes", "false"]) as proc:
        line = proc.wait_for(READY + r"(.*) \(", timeout=30)
        assert line.group(1) == "robot_3r_sim"
        assert "obstacle markers" not in proc.output
        stop_cleanly(proc)


def test_gui_request_without_ros_install_runs_headless_with_a_notice():
    with NodeProcess(["robot_3r_bringup", "--run_headless", "false", "--exercise", "true"]) as proc:
        proc.wait_for(r"not found \(no ROS install here\): running headless", timeout=30)
        proc.wait_for(READY, timeout=10)
        stop_cleanly(proc)


@pytest.mark.parametrize("argv, message", [
    (["--is_dense", "maybe"], "argument --is_dense: expected true or false, got 'maybe'"),
    (["--ros-args", "-p", "run_headless:=perhaps"], "-p run_headless:=perhaps: expected true or false"),
    (["--scene_file", "/no/such/scene.yaml"], "robot_3r_bringup: error: /no/such/scene.yaml: no such scene file"),
    (["--foxglove_port", "0"], "--foxglove_port must be 1..65535"),
])
def test_bad_arguments_one_line_nonzero(argv, message):
    proc = run(["robot_3r_bringup"] + argv, timeout=60)
    assert proc.returncode == 2
    last = [line for line in proc.stderr.splitlines() if line.strip()][-1]
    assert message in last
    assert "Traceback" not in proc.stderr


@pytest.mark.skipif(importlib.util.find_spec("foxglove") is not None,
                    reason="foxglove-sdk is installed")
def test_foxglove_without_the_sdk_says_how_to_install():
    proc = run(["robot_3r_bringup", "--foxglove"], timeout=60)
    assert proc.returncode == 2
    assert "pip install foxglove-sdk" in proc.stderr


# ------------------------------------------------------------------------------------------
# Optional Foxglove live view, checked with a minimal WebSocket client (RFC 6455 framing and
# the Foxglove WebSocket protocol (subprotocol foxglove.sdk.v1 in foxglove-sdk 0.30): JSON "advertise", client "subscribe", binary op 1
# messages = [op][u32 subscription id][u64 log time][CDR payload]).
# ------------------------------------------------------------------------------------------
def _ws_connect(port: int):
    import socket

    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
    sock.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                  "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                  "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: foxglove.sdk.v1"
                  "\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        head += sock.recv(1)
    assert head.startswith(b"HTTP/1.1 101"), head
    return sock


def _recv_exact(sock, n: int) -> bytes:
    data = bytearray()
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        assert chunk, "connection closed"
        data += chunk
    return bytes(data)


def _ws_recv(sock) -> tuple[int, bytes]:
    b0, b1 = _recv_exact(sock, 2)
    length = b1 & 0x7F
    if length == 126:
        length = int.from_bytes(_recv_exact(sock, 2), "big")
    elif length == 127:
        length = int.from_bytes(_recv_exact(sock, 8), "big")
    return b0 & 0x0F, _recv_exact(sock, length)


def _ws_send_text(sock, text: str) -> None:
    payload = text.encode()
    mask = b"\x01\x02\x03\x04"  # clients must mask; any key will do
    header = bytes([0x81])
    if len(payload) < 126:
        header += bytes([0x80 | len(payload)])
    else:
        header += bytes([0x80 | 126]) + len(payload).to_bytes(2, "big")
    sock.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))


@pytest.mark.skipif(importlib.util.find_spec("foxglove") is None, reason="foxglove-sdk not installed")
def test_foxglove_live_view_streams_joint_states_and_markers():
    import json
    import socket
    import struct
    import time

    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    with socket.socket() as probe:  # a free port on this machine
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with NodeProcess(["robot_3r_bringup", "--is_dense", "true", "--foxglove",
                      "--foxglove_port", str(port)]) as proc:
        proc.wait_for(rf"Foxglove live view on ws://localhost:{port}", timeout=30)
        proc.wait_for(READY, timeout=10)
        sock = _ws_connect(port)
        wanted = {"/obstacle_markers": MarkerArray, "/joint_states": JointState}
        channels, subscriptions, got, subscribed_at = {}, {}, {}, {}
        deadline = time.monotonic() + 60
        # One topic at a time (the latched scene first): a slow reader behind a 100 Hz stream
        # would otherwise see the server drop the 1 Hz scene re-sends from its backlog.
        while set(got) != set(wanted):
            assert time.monotonic() < deadline, \
                f"advertised {sorted(channels)}, got {list(got)}; bringup said:\n{proc.output}"
            next_topic = next(t for t in wanted if t not in got)
            # (Re)subscribe when the channel is known and nothing came for 3 s: under load the
            # server once answered a prompt subscribe with "unknown channel" and then stayed silent.
            if next_topic in channels and time.monotonic() - subscribed_at.get(next_topic, -1e9) > 3.0:
                old = [k for k, t in subscriptions.items() if t == next_topic]
                if old:
                    _ws_send_text(sock, json.dumps({"op": "unsubscribe", "subscriptionIds": old}))
                sub_id = max(subscriptions, default=0) + 1
                subscriptions[sub_id] = next_topic
                subscribed_at[next_topic] = time.monotonic()
                _ws_send_text(sock, json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": sub_id, "channelId": channels[next_topic]["id"]}]}))
            try:
                opcode, payload = _ws_recv(sock)
            except TimeoutError:  # a quiet spell on a busy machine: the deadline above decides
                continue
            if opcode == 1:
                message = json.loads(payload)
                if message.get("op") == "advertise":
                    for channel in message["channels"]:
                        channels[channel["topic"]] = channel
                elif message.get("op") == "unadvertise":
                    gone = set(message.get("channelIds", []))
                    channels = {t: c for t, c in channels.items() if c["id"] not in gone}
            elif opcode == 2 and payload[0] == 1:
                sub_id, = struct.unpack_from("<I", payload, 1)
                topic = subscriptions.get(sub_id)  # None: a message of a dropped subscription
                if topic is not None:
                    got.setdefault(topic, deserialize_message(payload[13:], wanted[topic]))
        for topic in wanted:
            assert channels[topic]["encoding"] == "cdr"
            assert channels[topic]["schemaEncoding"] == "ros2msg"
        sock.close()
        stop_cleanly(proc)
    assert list(got["/joint_states"].name) == ["joint1", "joint2", "joint3"]
    assert len(got["/obstacle_markers"].markers) == 10
