"""Crash safety of robot_3r_record (issue 13): small chunks on a time bound, ``--recover`` after
``kill -9``, ``robot_3r_render`` on a truncated file, and hostile files refused in one line.

The figures of the kill -9 trials are printed (``pytest -s`` shows them): messages the
independent subscriber received before the kill, messages kept, and the seconds lost.
"""
from __future__ import annotations

import os
import random
import re
import signal
import struct
import threading
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from recording import check_recordings  # noqa: E402
from robot_3r_sim.tools.mcap_io import MAGIC, scan_mcap  # noqa: E402
from rosutil import KILLABLE_ENV, NodeProcess, run  # noqa: E402

pytestmark = pytest.mark.ros

RATE_HZ = 200.0
SEED = 13


class Traffic:
    """A publisher at ``rate`` Hz (message i carries i) and an independent subscriber counting
    what DDS delivers, each spun in its own thread of this test process."""

    def __init__(self, topic: str, rate: float = RATE_HZ, payload: int = 0):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node("recovery_traffic", context=self.context)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.node.create_publisher(String, topic, qos)
        self.received: list[int] = []
        self.node.create_subscription(String, topic, lambda m: self.received.append(
            int(m.data.split(" ", 1)[0])), qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.rate, self.padding = rate, "x" * payload
        self.sent = 0
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._spin, daemon=True),
                         threading.Thread(target=self._publish, daemon=True)]
        for t in self._threads:
            t.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.02)

    def _publish(self):
        start = time.monotonic()
        while not self._stop.is_set():
            self.pub.publish(String(data=f"{self.sent} {self.padding}"))
            self.sent += 1
            time.sleep(max(0.0, start + self.sent / self.rate - time.monotonic()))

    def close(self):
        if self._stop.is_set():
            return
        self._stop.set()
        for t in self._threads:
            t.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _recovered_indices(path) -> list[int]:
    scan = scan_mcap(path)
    assert scan.intact
    from rclpy.serialization import deserialize_message
    return [int(deserialize_message(m.data, String).data.split(" ", 1)[0]) for m in scan.messages]


@pytest.mark.slow
def test_kill_9_at_random_moments_loses_at_most_about_a_second(tmp_path):
    rng = random.Random(SEED)
    topic = "/recovery_kill"
    traffic = Traffic(topic)
    figures = []
    try:
        for trial in range(3):
            broken, fixed = tmp_path / f"killed_{trial}.mcap", tmp_path / f"fixed_{trial}.mcap"
            rec = NodeProcess(["robot_3r_record", "-o", str(broken), topic, "--discovery-period", "0.05"],
                              env=KILLABLE_ENV)
            try:
                rec.wait_for(rf"^First message on {topic}$", timeout=30)
                time.sleep(rng.uniform(1.5, 4.5))  # the kill moment, not a synchronisation
                os.kill(rec.proc.pid, signal.SIGKILL)
                received = list(traffic.received)  # the independent subscriber, at the kill
                at_kill = received[-1]
                assert rec.wait_exit(timeout=10) == -signal.SIGKILL
            finally:
                rec.stop()
            size = broken.stat().st_size
            result = run(["robot_3r_record", "--recover", str(broken), "-o", str(fixed)], timeout=120)
            assert result.returncode == 0, result.stdout + result.stderr
            kept = int(re.search(r"^Recovered (\d+) messages into ", result.stdout, re.M).group(1))
            indices = _recovered_indices(fixed)
            assert len(indices) == kept > 0
            # What survives is a gap-free run of what was published: the first chunks, in order.
            assert indices == list(range(indices[0], indices[0] + kept))
            lost_s = (at_kill - indices[-1]) / RATE_HZ
            got = sum(1 for i in received if indices[0] <= i <= at_kill)
            figures.append((trial, size, kept, got, lost_s))
            # "About a second": the 1 s chunk bound, plus what the recorder had not yet taken from
            # DDS on a loaded machine; never more than 2.5 s.
            assert lost_s <= 2.5, figures
            check_recordings([fixed])
    finally:
        traffic.close()
    for trial, size, kept, received, lost_s in figures:
        print(f"kill -9 trial {trial}: file {size} bytes, kept {kept} of {received} messages the "
              f"subscriber received in the same span, lost {lost_s:.2f} s at {RATE_HZ:.0f} Hz")


@pytest.fixture(scope="module")
def chunked_recording(tmp_path_factory):
    """A recording made at 200 Hz of small messages, then 40 Hz of 20 kB ones; also what the
    file held on disk while the recorder was still running."""
    path = tmp_path_factory.mktemp("chunks") / "chunked.mcap"
    small, big = Traffic("/chunk_small"), None
    rec = NodeProcess(["robot_3r_record", "-o", str(path), "/chunk_small", "/chunk_big", "/joint_states",
                       "--discovery-period", "0.05"])
    try:
        rec.wait_for(r"^First message on /chunk_small$", timeout=30)
        time.sleep(2.5)  # traffic for the time bound to act on
        live = scan_mcap(path)  # the file as a crash would leave it now
        small.close()
        big = Traffic("/chunk_big", rate=40.0, payload=20_000)
        rec.wait_for(r"^First message on /chunk_big$", timeout=30)
        time.sleep(1.5)
        rec.proc.send_signal(signal.SIGINT)
        assert rec.wait_exit(timeout=30) == 0
    finally:
        rec.stop()
        small.close()
        if big is not None:
            big.close()
    return path, live


def test_chunks_close_on_the_time_and_the_size_bound(chunked_recording):
    from mcap.reader import make_reader

    path, live = chunked_recording
    assert not live.complete and len(live.messages) >= 100, live.describe()  # on disk while running
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    chunks = [((c.message_end_time - c.message_start_time) * 1e-9, c.uncompressed_size)
              for c in summary.chunk_indexes]
    # No chunk holds more than about a second (the 0.1 s timer, and a loaded machine) ...
    assert max(span for span, _ in chunks) <= 1.5, chunks
    # ... nor more than 64 KiB plus the one message that crossed the line (and the schemas).
    assert max(size for _, size in chunks) <= 64 * 1024 + 20_100 + 8192, chunks
    # Both bounds acted: the 200 Hz small messages (~16 kB/s) fill chunks by time, the 40 Hz
    # 20 kB ones by size.
    assert any(span >= 0.8 and size < 64 * 1024 for span, size in chunks), chunks
    assert any(span < 0.8 and size >= 64 * 1024 for span, size in chunks), chunks
    print(f"{len(chunks)} chunks: spans {min(s for s, _ in chunks):.2f}-{max(s for s, _ in chunks):.2f} s, "
          f"sizes {min(z for _, z in chunks)}-{max(z for _, z in chunks)} bytes; "
          f"on disk while recording: {len(live.messages)} messages")


def test_recover_keeps_exactly_the_chunks_before_the_cut(chunked_recording, tmp_path):
    from mcap.reader import make_reader

    path, _ = chunked_recording
    data = path.read_bytes()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    rng = random.Random(SEED)
    for cut in sorted(rng.randrange(len(MAGIC) + 100, len(data)) for _ in range(5)):
        broken, fixed = tmp_path / f"cut_{cut}.mcap", tmp_path / f"fixed_{cut}.mcap"
        broken.write_bytes(data[:cut])
        # Oracle: the messages of every chunk (with the message indexes after it: those are
        # separate records and do not matter) that ends before the cut.
        expected = sum(_chunk_messages(path, c) for c in summary.chunk_indexes
                       if c.chunk_start_offset + c.chunk_length <= cut)
        result = run(["robot_3r_record", "--recover", str(broken), "-o", str(fixed)], timeout=60)
        if expected == 0:
            assert result.returncode == 2 and "no complete message survives" in result.stderr
            continue
        assert result.returncode == 0, result.stderr
        assert f"Recovered {expected} messages into {fixed}" in result.stdout
        assert len(scan_mcap(fixed).messages) == expected


def _chunk_messages(path, chunk_index) -> int:
    from mcap.records import Message
    from mcap.stream_reader import breakup_chunk

    with open(path, "rb") as f:
        f.seek(chunk_index.chunk_start_offset + 9)
        from mcap.data_stream import ReadDataStream
        from mcap.records import Chunk
        chunk = Chunk.read(ReadDataStream(f))
    return sum(isinstance(r, Message) for r in breakup_chunk(chunk))


@pytest.mark.slow
def test_render_draws_a_truncated_recording(tmp_path, artifacts_dir):
    """A recording of the simulator cut in the middle: the PNG is drawn from what survives."""
    path = tmp_path / "sim.mcap"
    with NodeProcess(["robot_3r_sim"]) as sim:
        sim.wait_for(r"robot_3r_sim ready", timeout=60)
        rec = NodeProcess(["robot_3r_record", "-o", str(path), "/joint_states", "--discovery-period", "0.05"])
        try:
            rec.wait_for(r"^First message on /joint_states$", timeout=30)
            time.sleep(3.0)  # some chunks' worth of joint states
            rec.proc.send_signal(signal.SIGINT)
            assert rec.wait_exit(timeout=30) == 0
        finally:
            rec.stop()
    cut = tmp_path / "cut.mcap"
    data = path.read_bytes()
    cut.write_bytes(data[:len(data) * 2 // 3])
    result = run(["robot_3r_render", str(cut), "-o", str(tmp_path), "--no-animation"], timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    kept = int(re.search(r"robot_3r_render: recovered (\d+) messages from ", result.stdout).group(1))
    assert 0 < kept == len(scan_mcap(cut).messages)
    assert (tmp_path / "cut.png").stat().st_size > 1000


def _chunk_bomb(path):
    """A Header, then a zstd Chunk record that claims 1 TiB uncompressed (a decompression bomb)."""
    def record(opcode, content):
        return struct.pack("<BQ", opcode, len(content)) + content

    def string(text):
        return struct.pack("<I", len(text)) + text.encode()

    header = record(0x01, string("ros2") + string("hostile"))
    body = b"\x28\xb5\x2f\xfd" + b"\x00" * 32
    chunk = record(0x06, struct.pack("<QQQI", 0, 1, 1 << 40, 0) + string("zstd")
                   + struct.pack("<Q", len(body)) + body)
    path.write_bytes(MAGIC + header + chunk)


@pytest.mark.parametrize("kind, message", [
    ("missing", "no such file"),
    ("directory", "is a directory"),
    ("empty", "is empty"),
    ("text", "does not start with the MCAP magic"),
    ("garbage", "does not start with the MCAP magic"),
    ("magic_then_garbage", "truncated: the record at byte 8 runs past the end"),
    ("huge_length", "truncated: the record at byte 8 runs past the end"),
    ("chunk_bomb", "damaged chunk"),
    ("fifo", "is not a regular file"),
    ("too_big", "at most 1024 MiB are read"),
])
@pytest.mark.parametrize("tool", ["robot_3r_render", "robot_3r_record --recover"])
def test_hostile_files_are_one_line_and_exit_2(tmp_path, kind, message, tool):
    target = tmp_path / f"{kind}.mcap"
    rng = random.Random(SEED)
    if kind == "directory":
        target.mkdir()
    elif kind == "empty":
        target.write_bytes(b"")
    elif kind == "text":
        target.write_text("# not a recording\n" * 100)
    elif kind == "garbage":
        target.write_bytes(bytes(rng.randrange(256) for _ in range(100_000)))
    elif kind == "magic_then_garbage":
        target.write_bytes(MAGIC + bytes(rng.randrange(256) for _ in range(100_000)))
    elif kind == "huge_length":
        target.write_bytes(MAGIC + struct.pack("<BQ", 0x06, 1 << 60) + b"\x00" * 64)
    elif kind == "chunk_bomb":
        _chunk_bomb(target)
    elif kind == "fifo":
        os.mkfifo(target)
    elif kind == "too_big":
        with open(target, "wb") as f:  # sparse: 1.1 GiB on paper, a few bytes on disk
            f.write(MAGIC)
            f.truncate(int(1.1 * 2**30))
    argv = tool.split() + [str(target)]
    if tool.endswith("--recover"):
        argv += ["-o", str(tmp_path / "out.mcap")]
    started = time.monotonic()
    result = run(argv, timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert "Traceback" not in result.stderr
    assert time.monotonic() - started < 30  # generous: a loaded machine; typically < 2 s
    assert not (tmp_path / "out.mcap").exists()


def test_recover_refuses_to_overwrite_its_input(tmp_path):
    source = tmp_path / "run.mcap"
    _chunk_bomb(source)
    result = run(["robot_3r_record", "--recover", str(source), "-o", str(source)], timeout=60)
    assert result.returncode == 2 and "is the file being recovered" in result.stderr
