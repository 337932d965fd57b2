"""pytest plugin: record what a node test produced into an MCAP file, and read it back.

The ``mcap_recorder`` fixture starts the real ``robot_3r_record`` executable around a test, so
that every node test leaves ``artifacts/<test>.mcap`` (git-ignored; open it in Foxglove) and can
assert on what was actually published::

    def test_something(mcap_recorder):
        rec = mcap_recorder()                    # default selection, or mcap_recorder(["/x"])
        ...start nodes...
        rec.wait_for_topic("/joint_states")      # the recorder has subscribed
        rec.wait_for_message("/obstacle_markers")  # ... and has written one of these
        ...do things...
        messages = rec.stop()                    # SIGINT, file closed; {topic: [Recorded]}
        assert messages["/joint_states"][-1].msg.position == ...

:func:`read_mcap` decodes any file with mcap_ros2. Every recording the suite writes is also read
by two readers that share nothing with our writer (:func:`check_recordings`): the TypeScript stack
Foxglove's viewers are built on, and rosbags. ``Recording.stop()`` checks its file, and after each
test every closed robot_3r_record file left in the test's ``tmp_path`` (scripts/demo's) is
checked too; a failure there shows up as an error in the test's teardown.
"""
from __future__ import annotations

import dataclasses
import pathlib
import re
from typing import Any, Sequence

import pytest

from rosutil import NodeProcess


@dataclasses.dataclass(frozen=True)
class Recorded:
    """One decoded message: log time (ns), the decoded object, its schema name."""

    log_time: int
    msg: Any
    schema: str


def read_mcap(path) -> dict[str, list[Recorded]]:
    """Decode every message of an MCAP file with mcap_ros2: {topic: [Recorded, ...]} in time order."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[Recorded]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append(
                Recorded(message.log_time, decoded, schema.name))
    return out


def check_recordings(paths) -> None:
    """Assert that Foxglove's TypeScript stack and rosbags decode every message of each file.

    The TypeScript reader is left out (silently) only where ``node`` is not installed at all;
    with node present, missing npm packages are a failure that says to run scripts/bootstrap.
    """
    import shutil

    from robot_3r_sim.tools.mcap_check import read_with_rosbags, read_with_typescript

    paths = [pathlib.Path(p) for p in paths]
    if not paths:
        return
    results = [read_with_rosbags(p) for p in paths]
    if shutil.which("node") is not None:
        for ts in read_with_typescript(paths):
            assert ts.available, f"TypeScript reader: {ts.fatal}"
            results.append(ts)
    for result in results:
        assert result.ok, f"{result.name} cannot read every message: {result.first_error}"


def closed_recording(path) -> bool:
    """True for a file robot_3r_record wrote and closed (its Header names the library and the
    file ends with the MCAP magic); False for the broken files tests make on purpose."""
    import struct

    magic = b"\x89MCAP0\r\n"
    if not pathlib.Path(path).is_file():  # a FIFO would block the open
        return False
    try:
        with open(path, "rb") as f:
            head = f.read(64)
            f.seek(0, 2)
            if f.tell() < 2 * len(magic):
                return False
            f.seek(-len(magic), 2)
            tail = f.read()
    except OSError:
        return False
    if head[:8] != magic or tail != magic or head[8] != 0x01:
        return False
    profile_len, = struct.unpack_from("<I", head, 17)
    start = 21 + profile_len + 4
    return head[start:start + len(b"robot_3r_record")] == b"robot_3r_record"


@pytest.fixture(autouse=True)
def _recordings_in_tmp_path_are_readable(request):
    """After each test that used ``tmp_path``, read its closed recordings with both readers."""
    if "tmp_path" not in request.fixturenames:
        yield
        return
    tmp = request.getfixturevalue("tmp_path")  # now, so that it is torn down after this check
    yield
    check_recordings(sorted(p for p in tmp.rglob("*.mcap") if closed_recording(p)))


def mcap_channels(path) -> dict[str, dict]:
    """{topic: {"schema": name, "encoding": ..., "metadata": {...}, "schema_text": ...}}."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    out = {}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        out[channel.topic] = {"schema": schema.name, "schema_encoding": schema.encoding,
                              "encoding": channel.message_encoding,
                              "metadata": dict(channel.metadata),
                              "schema_text": schema.data.decode("utf-8")}
    return out


class Recording:
    """A running ``robot_3r_record`` process writing ``path``."""

    def __init__(self, path: pathlib.Path, topics: Sequence[str] | None, extra: Sequence[str]):
        self.path = path
        argv = ["robot_3r_record", "-o", str(path), "--discovery-period", "0.05"]
        argv += list(topics or []) + list(extra)
        self.process = NodeProcess(argv)
        self.process.wait_for(r"^Recording to ", timeout=30)
        self.messages: dict[str, list[Recorded]] | None = None

    def wait_for_topic(self, topic: str, timeout: float = 30.0) -> None:
        """Block until the recorder has subscribed to ``topic``."""
        self.process.wait_for(rf"^Recording {re.escape(topic)} \[", timeout=timeout)

    def wait_for_message(self, topic: str, timeout: float = 30.0) -> None:
        """Block until the recorder has written at least one message of ``topic``."""
        self.process.wait_for(rf"^First message on {re.escape(topic)}$", timeout=timeout)

    def stop(self) -> dict[str, list[Recorded]]:
        """Stop with SIGINT (file closed cleanly) and return the decoded messages."""
        if self.messages is None:
            code = self.process.stop()
            assert code == 0, f"robot_3r_record exited with {code}:\n{self.process.output}"
            self.process.wait_for(r"^Wrote \d+ messages", timeout=5)
            self.messages = read_mcap(self.path)
            check_recordings([self.path])
        return self.messages


def _artifact_name(nodeid: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", nodeid.split("::", 1)[-1]).strip("_")[:120]


@pytest.fixture
def mcap_recorder(request, artifacts_dir):
    """Factory: ``mcap_recorder(topics=None, *extra_flags, name=None) -> Recording``."""
    started: list[Recording] = []

    def start(topics: Sequence[str] | None = None, *extra: str, name: str | None = None
              ) -> Recording:
        stem = name or _artifact_name(request.node.nodeid)
        if started:
            stem += f"_{len(started)}"
        rec = Recording(artifacts_dir / f"{stem}.mcap", topics, extra)
        started.append(rec)
        return rec

    yield start
    for rec in started:
        rec.process.stop()
