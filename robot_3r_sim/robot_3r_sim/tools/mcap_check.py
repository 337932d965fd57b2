"""Check an MCAP file with readers that share no code with our writer (``robot_3r_record --check``).

A file is only as good as the tools that open it. The readers, each independent of the others:

- **TypeScript**: the stack Foxglove's viewers are built on (``@mcap/core``, ``@foxglove/rosmsg``
  ``parse(schema, {ros2: true})``, ``@foxglove/rosmsg2-serialization``), run by ``node`` on
  :file:`mcap_check.cjs`. The packages come from npm into ``.venv/tools/node`` (scripts/bootstrap)
  or the folder named by ``ROBOT_3R_NODE_TOOLS``;
- **rosbags**: the pure-Python library (its own MCAP reader, ``.msg`` parser and strict CDR
  decoder, which rejects a message with bytes left over);
- **mcap_ros2**: the ``mcap`` package's indexed reader with the ``mcap_ros2`` decoder (lenient
  about schema names, so a file it reads may still fail in Foxglove).

Each reader must decode every message of every channel. :func:`run_check` prints the channels,
schemas and counts, one line per reader, and the first decode error.
"""
from __future__ import annotations

import base64
import dataclasses
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
from typing import Any, Callable, Sequence

from .mcap_io import McapFileError, Scan, scan_mcap

#: The JavaScript checker run by node, shipped next to this module.
CHECKER_JS = pathlib.Path(__file__).with_name("mcap_check.cjs")
#: npm packages the checker needs (scripts/bootstrap installs exactly these versions).
NODE_PACKAGES = ("@mcap/core", "@mcap/support", "@foxglove/rosmsg",
                 "@foxglove/rosmsg2-serialization")


@dataclasses.dataclass
class ChannelResult:
    topic: str
    schema: str
    count: int
    decoded: int
    error: str | None = None
    first: Any = None  # the first decoded message as plain data (see to_plain)


@dataclasses.dataclass
class ReaderResult:
    """What one reader made of one file (or of a live view's channels)."""

    name: str
    available: bool = True
    fatal: str | None = None  # the reader could not open the file / was not run (why)
    channels: list = dataclasses.field(default_factory=list)
    detail: str = ""  # versions, which of its readers it used

    @property
    def count(self) -> int:
        return sum(c.count for c in self.channels)

    @property
    def decoded(self) -> int:
        return sum(c.decoded for c in self.channels)

    @property
    def ok(self) -> bool:
        return self.available and self.fatal is None and self.decoded == self.count

    @property
    def first_error(self) -> str | None:
        if self.fatal is not None:
            return self.fatal
        for c in self.channels:
            if c.error is not None or c.decoded != c.count:
                return f"{c.topic}: {c.error or f'{c.count - c.decoded} messages not decoded'}"
        return None

    def channel(self, topic: str) -> ChannelResult:
        return next(c for c in self.channels if c.topic == topic)


# ------------------------------------------------------------------------------ plain data
def to_plain(value):
    """A decoded message (rclpy, rosbags or the JavaScript reader's JSON) as dicts, lists,
    numbers and strings, so that the three can be compared with ``==``."""
    if hasattr(value, "get_fields_and_field_types"):  # an rclpy message
        return {name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):  # a rosbags message
        # Its dataclass also lists __msgtype__ and the constants (UPPER_CASE: ROS field names
        # are lower case, constants upper case).
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if not f.name.startswith("__") and not f.name.isupper()}
    if isinstance(value, dict):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return to_plain(value.tolist())
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
        return [to_plain(v) for v in value]
    return value


# ------------------------------------------------------------------------------ TypeScript
def node_modules() -> pathlib.Path | None:
    """The node_modules folder holding the checker's npm packages, or None."""
    base = os.environ.get("ROBOT_3R_NODE_TOOLS") or str(pathlib.Path(sys.prefix) / "tools" / "node")
    folder = pathlib.Path(base) / "node_modules"
    if all((folder / name / "package.json").is_file() for name in NODE_PACKAGES):
        return folder
    return None


def typescript_unavailable() -> str | None:
    """Why the TypeScript reader cannot run here (None when it can)."""
    if shutil.which("node") is None:
        return "node is not on PATH (install Node.js >= 18)"
    if not CHECKER_JS.is_file():
        return f"{CHECKER_JS} is not installed with the package"
    if node_modules() is None:
        return ("its npm packages are not installed (scripts/bootstrap puts them into "
                f"{pathlib.Path(sys.prefix) / 'tools' / 'node'}; or set ROBOT_3R_NODE_TOOLS)")
    return None


def _run_node(args: Sequence[str], timeout: float) -> dict:
    env = dict(os.environ, NODE_PATH=str(node_modules()))
    proc = subprocess.run(["node", str(CHECKER_JS), *args], capture_output=True, text=True,
                          timeout=timeout, env=env)
    if proc.returncode != 0:
        raise RuntimeError((proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1])
    return json.loads(proc.stdout)


def _typescript_result(raw: dict, versions: dict) -> ReaderResult:
    detail = ", ".join(f"{k} {v}" for k, v in versions.items())
    if raw.get("reader") == "McapStreamReader":
        detail += f"; stream reader: the indexed reader failed: {raw.get('indexedError')}"
    result = ReaderResult("TypeScript", fatal=raw.get("fatal"), detail=detail)
    for c in raw.get("channels", []):
        result.channels.append(ChannelResult(c["topic"], c["schemaName"], c["count"],
                                             c["decoded"], c["error"], c["first"]))
    stats = raw.get("statisticsCount")
    if stats is not None and stats != result.count and result.fatal is None:
        result.fatal = f"the statistics say {stats} messages, the index gives {result.count}"
    return result


def read_with_typescript(paths: Sequence, timeout: float = 300.0) -> list[ReaderResult]:
    """One :class:`ReaderResult` per file, from a single node process."""
    why = typescript_unavailable()
    if why is not None:
        return [ReaderResult("TypeScript", available=False, fatal=why) for _ in paths]
    try:
        out = _run_node([str(p) for p in paths], timeout)
    except (RuntimeError, subprocess.TimeoutExpired, ValueError) as exc:
        return [ReaderResult("TypeScript", fatal=f"the node checker failed: {exc}") for _ in paths]
    return [_typescript_result(r, out["versions"]) for r in out["results"]]


def read_channels_with_typescript(channels: Sequence[dict], timeout: float = 120.0) -> ReaderResult:
    """Decode a live view's channels: dicts with topic, schemaName, schemaEncoding, schema (text),
    messageEncoding and messages (a list of CDR ``bytes``)."""
    why = typescript_unavailable()
    if why is not None:
        return ReaderResult("TypeScript", available=False, fatal=why)
    payload = {"channels": [dict(c, messages=[base64.b64encode(m).decode() for m in c["messages"]])
                            for c in channels]}
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(payload, f)
    try:
        out = _run_node(["--channels", f.name], timeout)
    finally:
        os.unlink(f.name)
    return _typescript_result(out["results"][0], out["versions"])


# ------------------------------------------------------------------------------ rosbags
def _rosbags_decoder(connections):
    """A deserialize(raw, msgtype) that knows exactly the types the file's schemas define."""
    from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    failed = {}
    for conn in connections:
        try:
            fmt = getattr(conn.msgdef.format, "name", str(conn.msgdef.format))
            parse = get_types_from_idl if fmt == "IDL" else get_types_from_msg
            store.register(parse(conn.msgdef.data, conn.msgtype))
        except Exception as exc:
            failed[conn.msgtype] = f"schema: {type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
    return store.deserialize_cdr, failed


def read_with_rosbags(path) -> ReaderResult:
    """Every message of ``path`` decoded by rosbags (its MCAP reader, .msg parser, strict CDR)."""
    try:
        from rosbags.rosbag2 import Reader
    except ImportError:
        return ReaderResult("rosbags", available=False, fatal="not installed (pip install rosbags)")
    from importlib.metadata import version

    result = ReaderResult("rosbags", detail=f"rosbags {version('rosbags')}")
    path = pathlib.Path(path)
    with tempfile.TemporaryDirectory() as tmp:
        if path.suffix != ".mcap":  # rosbags picks its storage plugin by the suffix
            link = pathlib.Path(tmp) / "file.mcap"
            link.symlink_to(path.resolve())
            path = link
        try:
            with Reader(path) as reader:
                deserialize, failed = _rosbags_decoder(reader.connections)
                by_id = {}
                for conn in reader.connections:
                    by_id[conn.id] = ChannelResult(conn.topic, conn.msgtype, 0, 0,
                                                   failed.get(conn.msgtype))
                for conn, _, raw in reader.messages():
                    ch = by_id[conn.id]
                    ch.count += 1
                    if conn.msgtype in failed:
                        continue
                    try:
                        msg = deserialize(raw, conn.msgtype)
                    except Exception as exc:
                        if ch.error is None:
                            ch.error = f"message {ch.count}: {type(exc).__name__}: {exc}"[:300]
                        continue
                    ch.decoded += 1
                    if ch.first is None:
                        ch.first = to_plain(msg)
                result.channels = list(by_id.values())
        except Exception as exc:
            result.fatal = f"cannot read the file: {type(exc).__name__}: {exc}".splitlines()[0][:300]
    return result


# ------------------------------------------------------------------------------ mcap_ros2
def read_with_mcap_ros2(path) -> ReaderResult:
    """Every message decoded by the mcap package's indexed reader and mcap_ros2's decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from importlib.metadata import version

    result = ReaderResult("mcap_ros2", detail=f"mcap {version('mcap')} indexed reader, "
                                               f"mcap-ros2-support {version('mcap-ros2-support')}")
    by_topic: dict[str, ChannelResult] = {}
    factory = DecoderFactory()
    decoders: dict[int, Callable] = {}
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            if summary is None:
                raise ValueError("no summary section")
            for channel in summary.channels.values():
                schema = summary.schemas.get(channel.schema_id)
                by_topic[channel.topic] = ChannelResult(channel.topic, schema.name if schema else "",
                                                        0, 0)
            for schema, channel, message in reader.iter_messages():
                ch = by_topic[channel.topic]
                ch.count += 1
                try:
                    if channel.id not in decoders:
                        decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                    decoders[channel.id](message.data)
                except Exception as exc:
                    if ch.error is None:
                        ch.error = f"message {ch.count}: {type(exc).__name__}: {exc}"[:300]
                    continue
                ch.decoded += 1
            stats = summary.statistics
            if stats is not None and stats.message_count != sum(c.count for c in by_topic.values()):
                result.fatal = (f"the statistics say {stats.message_count} messages, the file holds "
                                f"{sum(c.count for c in by_topic.values())}")
    except Exception as exc:
        result.fatal = f"cannot read the file: {type(exc).__name__}: {exc}".splitlines()[0][:300]
    result.channels = list(by_topic.values())
    return result


# ------------------------------------------------------------------------------ the check
def read_all(path) -> list[ReaderResult]:
    """The three readers' results for one complete file: TypeScript, rosbags, mcap_ros2."""
    return [read_with_typescript([path])[0], read_with_rosbags(path), read_with_mcap_ros2(path)]


def _describe_file(scan: Scan) -> list[str]:
    counts: dict[int, int] = {}
    for message in scan.messages:
        counts[message.channel_id] = counts.get(message.channel_id, 0) + 1
    lines = [f"{scan.path}: {scan.size} bytes, profile {scan.profile or '(none)'}, "
             f"library {scan.library or '(none)'}, {scan.chunks} chunks, {scan.describe()}"]
    width = max([len(c.topic) for c in scan.channels.values()] + [7])
    lines.append(f"  {'channel':<{width}}  {'messages':>8}  schema")
    for cid, channel in sorted(scan.channels.items()):
        schema = scan.schemas.get(channel.schema_id)
        kind = f"{schema.name} ({schema.encoding}, {len(schema.data)} bytes)" if schema else "(none)"
        lines.append(f"  {channel.topic:<{width}}  {counts.get(cid, 0):>8}  {kind}, "
                     f"{channel.message_encoding}")
    lines.append(f"  {len(scan.channels)} channels, {len(scan.schemas)} schemas, "
                 f"{len(scan.messages)} messages")
    return lines


def run_check(path, out=print) -> int:
    """``robot_3r_record --check``: 0 every reader decoded everything, 1 decode errors,
    2 not a readable, complete MCAP file."""
    try:
        scan = scan_mcap(path)
    except McapFileError as exc:
        out(f"robot_3r_record: error: {exc}", file=sys.stderr)
        return 2
    for line in _describe_file(scan):
        out(line)
    if not scan.complete:
        out(f"robot_3r_record: error: {path} was not closed ({scan.describe()}); "
            f"robot_3r_record --recover {path} -o FIXED.mcap keeps the {len(scan.messages)} "
            "readable messages", file=sys.stderr)
        return 2
    results = read_all(path)
    first_error = None
    for result in results:
        if not result.available:
            out(f"  reader {result.name}: not run: {result.fatal}")
            continue
        state = "ok" if result.ok else "FAILED"
        out(f"  reader {result.name} ({result.detail}): {result.decoded} of {result.count} "
            f"decoded, {state}")
        if not result.ok and first_error is None:
            first_error = f"{result.name}: {result.first_error}"
    if scan.damaged_chunks and first_error is None:
        first_error = f"structure: {scan.describe()}"
    out(f"first decode error: {first_error or 'none'}")
    return 0 if first_error is None else 1
