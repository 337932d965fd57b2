"""robot_3r_record: record ROS topics into an MCAP file that ros2 bag, Foxglove and mcap_ros2 read.

What makes the file acceptable to those tools (shared/reference/platform.md, "MCAP that ROS
tools and Foxglove read"):

- profile ``ros2``; one schema per message type named ``pkg/msg/Type`` with encoding
  ``ros2msg`` holding the *full* definition exactly as rosbag2 writes it
  (:func:`robot_3r_sim.tools.msgdefs.message_definition`: the type's ``.msg`` text, then each
  dependency after a line of 80 ``=`` and a line ``MSG: pkg/Type`` named as the field names it);
- messages encoded ``cdr``: the bytes exactly as they came off DDS (a raw subscription), which
  is what rosbag2 records. (Not always what ``rclpy.serialization.serialize_message`` returns:
  for a JointState with empty ``velocity``/``effort`` it returns up to 8 more bytes, which a
  strict CDR reader rejects; the DDS sample has no such tail.)
- channel metadata ``offered_qos_profiles`` (the publishers' QoS, rosbag2's YAML) and
  ``topic_type_hash`` (the RIHS01 hash from ``share/<pkg>/msg/<Type>.json``);
- a summary with statistics, written when the file is closed.

Topics are discovered while recording (every ``--discovery-period`` s), so a topic that appears
later is still recorded. On SIGINT/SIGTERM the recorder stops discovering, drains every message
already delivered to it, then closes the file: nothing received before the signal is lost.

Crash safety: messages are written in small zstd chunks, each closed, flushed and fsync'ed when
it is ``--chunk-interval`` s old (default 1) or ``--chunk-size`` bytes big (default 64 KiB),
whichever comes first. A ``kill -9``, an OOM kill or a power cut therefore loses at most the
open chunk, about the last second; ``robot_3r_record --recover BROKEN.mcap -o FIXED.mcap``
rebuilds a complete file from the chunks that reached the disk (:mod:`robot_3r_sim.tools.mcap_io`),
and ``robot_3r_record --check FILE.mcap`` reads any file with three independent readers
(:mod:`robot_3r_sim.tools.mcap_check`).
"""
from __future__ import annotations

import argparse
import errno
import fnmatch
import os
import pathlib
import sys
import threading
import time
from datetime import datetime
from typing import Iterable, Sequence

from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
from robot_3r_description.cli_types import OneLineArgumentParser
from robot_3r_description.node_main import run_node, split_ros_args

# Schema text, type hashes and message classes: one implementation for the recorder and the
# Foxglove live view (msgdefs follows rosbag2's LocalMessageDefinitionSource).
from .msgdefs import (interface_file, message_class, message_definition, split_type,
                      type_hash)

#: A chunk is closed and written when its oldest message is this many seconds old ...
CHUNK_INTERVAL = 1.0
#: ... or when it holds this many bytes, whichever comes first (bounds what a crash loses).
CHUNK_SIZE = 64 * 1024

#: Types recorded by default (every topic of these types), plus DEFAULT_TOPICS.
DEFAULT_TYPES = ("visualization_msgs/msg/MarkerArray", "trajectory_msgs/msg/JointTrajectory",
                 "nav_msgs/msg/Path")
DEFAULT_TOPICS = ("/joint_states",)

# ------------------------------------------------------------------------------------------
# QoS as rosbag2 (Jazzy) writes it
# ------------------------------------------------------------------------------------------
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


def _duration(d) -> dict:
    ns = d.nanoseconds
    if ns <= 0 or ns >= 9223372036854775807:
        return dict(_INFINITE)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def qos_yaml(profiles: Sequence[QoSProfile]) -> str:
    """``offered_qos_profiles`` metadata: a YAML list in rosbag2's Jazzy style."""
    def name(policy) -> str:
        return policy.name.lower()

    lines = []
    for q in profiles:
        lines += [
            f"- history: {name(q.history)}",
            f"  depth: {q.depth}",
            f"  reliability: {name(q.reliability)}",
            f"  durability: {name(q.durability)}",
        ]
        for key, value in (("deadline", q.deadline), ("lifespan", q.lifespan)):
            d = _duration(value)
            lines += [f"  {key}:", f"    sec: {d['sec']}", f"    nsec: {d['nsec']}"]
        lines.append(f"  liveliness: {name(q.liveliness)}")
        d = _duration(q.liveliness_lease_duration)
        lines += ["  liveliness_lease_duration:", f"    sec: {d['sec']}", f"    nsec: {d['nsec']}"]
        lines.append(f"  avoid_ros_namespace_conventions: "
                     f"{str(q.avoid_ros_namespace_conventions).lower()}")
    return "\n".join(lines) + ("\n" if lines else "")


def subscription_qos(offered: Sequence[QoSProfile]) -> QoSProfile:
    """A QoS that matches every publisher and gets latched data (rosbag2's adaptation rule).

    Reliable only if every publisher is reliable; transient_local only if every publisher is
    transient_local (then the last messages published before we joined are delivered too).
    KEEP_ALL: a reliable reader then acknowledges only what it keeps, so a burst is never
    overwritten in our queue before the callback writes it.
    """
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered) if offered else True
    latched = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                    for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL, depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


# ------------------------------------------------------------------------------------------
# The recorder
# ------------------------------------------------------------------------------------------
class TopicSelection:
    """Which (topic, type) pairs to record: explicit topics (glob patterns) and/or types."""

    def __init__(self, topics: Iterable[str] = (), types: Iterable[str] = (),
                 record_all: bool = False, exclude: Iterable[str] = ()):
        self.topics = tuple(topics)
        self.types = tuple(types)
        self.record_all = record_all
        self.exclude = tuple(exclude)

    @classmethod
    def default(cls) -> "TopicSelection":
        return cls(DEFAULT_TOPICS, DEFAULT_TYPES)

    def wants(self, topic: str, type_name: str) -> bool:
        if any(fnmatch.fnmatchcase(topic, pattern) for pattern in self.exclude):
            return False
        if self.record_all:
            # Action/service plumbing and parameter events are noise in a teaching recording.
            return "/_action/" not in topic and topic not in ("/parameter_events", "/rosout")
        return (any(fnmatch.fnmatchcase(topic, p) for p in self.topics)
                or type_name in self.types)


class OutputBusy(OSError):
    """The output file is being written by another recorder."""


class CannotRecord(Exception):
    """The output file cannot be opened for writing (one line for the user, exit status 1)."""


def _open_exclusive(path: pathlib.Path):
    """Open ``path`` for writing, empty, only if no other recorder holds it.

    Two recorders writing one file would interleave their records into something no reader
    accepts (each writes from its own offset); the second one is refused instead. The lock is
    taken before the file is emptied, so the first recorder's data is never cut either.
    """
    import fcntl

    fd = os.open(path, os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise OutputBusy(errno.EBUSY, "another robot_3r_record is writing this file") from None
    os.ftruncate(fd, 0)
    return os.fdopen(fd, "wb")


class McapRecorder(Node):
    """Subscribes (raw) to the selected topics as they appear and writes them to an MCAP file."""

    def __init__(self, output: pathlib.Path, selection: TopicSelection,
                 discovery_period: float = 0.2, chunk_interval: float = CHUNK_INTERVAL,
                 chunk_size: int = CHUNK_SIZE, **kwargs):
        super().__init__("robot_3r_record", **kwargs)
        from mcap.writer import CompressionType, Writer

        self.output = pathlib.Path(output)
        self.output.parent.mkdir(parents=True, exist_ok=True)
        self._file = _open_exclusive(self.output)
        # We close chunks ourselves (_flush_chunk), so the Writer's own size limit never acts.
        self._writer = Writer(self._file, chunk_size=1 << 62, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="robot_3r_record")
        self._file.flush()  # the header reaches the disk at once: even an early crash leaves MCAP
        self.chunk_interval = chunk_interval
        self.chunk_size = chunk_size
        self._open_since: float | None = None  # monotonic time of the oldest message not on disk
        self._open_bytes = 0
        self.chunks = 0
        self._selection = selection
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._recorded: dict[str, object] = {}
        self._sequence: dict[str, int] = {}
        self.count = 0
        self.counts: dict[str, int] = {}
        self._write_lock = threading.Lock()
        self._file_closed = False
        self._discover()
        self._discovery_timer = self.create_timer(discovery_period, self._discover)
        self._chunk_timer = self.create_timer(min(0.1, chunk_interval / 4), self._flush_if_due)

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recorded or not types:
                continue
            type_name = types[0]
            # Wait for a publisher: its QoS decides ours (e.g. transient_local for latched data).
            if not self._selection.wants(topic, type_name):
                continue
            # No offered profile yet (none, or the graph lists a publisher before its QoS): a
            # guess could be volatile and miss latched data for good, so look again next period.
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
            if not offered:
                continue
            try:
                self._subscribe(topic, type_name, offered)
            except (FileNotFoundError, ImportError, AttributeError, ValueError) as exc:
                self.get_logger().warning(f"Not recording {topic} [{type_name}]: {exc}")
                self._recorded[topic] = None  # do not retry every period

    def _subscribe(self, topic: str, type_name: str, offered: list) -> None:
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg",
                data=message_definition(type_name).encode("utf-8"))
        self._channels[topic] = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schemas[type_name],
            metadata={"offered_qos_profiles": qos_yaml(offered),
                      "topic_type_hash": type_hash(type_name)})
        self._sequence[topic] = 0
        self.counts[topic] = 0
        self._recorded[topic] = self.create_subscription(
            message_class(type_name), topic, lambda data, t=topic: self._write(t, data),
            subscription_qos(offered), raw=True)
        print(f"Recording {topic} [{type_name}]", flush=True)

    def _write(self, topic: str, data: bytes) -> None:
        with self._write_lock:
            if self._file_closed:
                return
            stamp = time.time_ns()
            self._sequence[topic] += 1
            self._writer.add_message(channel_id=self._channels[topic], log_time=stamp,
                                     data=bytes(data), publish_time=stamp,
                                     sequence=self._sequence[topic])
            self.count += 1
            self.counts[topic] += 1
            # 39 bytes of Message record header (opcode, length, channel, sequence, two times).
            self._open_bytes += len(data) + 39
            if self._open_since is None:
                self._open_since = time.monotonic()
            if (self._open_bytes >= self.chunk_size
                    or time.monotonic() - self._open_since >= self.chunk_interval):
                self._flush_chunk()
            if self.counts[topic] == 1:
                print(f"First message on {topic}", flush=True)

    def _flush_if_due(self) -> None:
        """Timer: close the open chunk once it is chunk_interval old, even if no message comes."""
        with self._write_lock:
            if (not self._file_closed and self._open_since is not None
                    and time.monotonic() - self._open_since >= self.chunk_interval):
                self._flush_chunk()

    def _flush_chunk(self) -> None:
        """Close the open chunk, write it and its message index, and push it to the disk.

        fsync, not just flush: a power cut or a kernel panic would otherwise lose what the page
        cache still holds. The caller holds the write lock.
        """
        self._writer.flush()
        os.fsync(self._file.fileno())
        self._open_since = None
        self._open_bytes = 0
        self.chunks += 1

    def drain(self, executor, quiet: float = 0.25, limit: float = 30.0) -> None:
        """After a stop: no more discovery; write everything DDS has already delivered.

        Each pass takes from every reader until it is empty (a direct take: no wait set per
        message, so a loaded machine drains thousands of queued messages in well under a second),
        then spins for what is still on its way, until nothing came for ``quiet`` s. ``limit``
        only bounds a publisher that never stops; an acknowledged message is in a reader
        (KEEP_ALL, see :func:`subscription_qos`) and so is written before it is reached.
        """
        self.destroy_timer(self._discovery_timer)
        deadline = time.monotonic() + limit
        quiet_since = time.monotonic()
        while time.monotonic() < deadline:
            if self._take_all(deadline):
                quiet_since = time.monotonic()
            elif time.monotonic() - quiet_since >= quiet:
                break
            else:
                executor.spin_once(timeout_sec=0.02)

    def _take_all(self, deadline: float) -> int:
        """Take and write every message queued in the readers now; the number written."""
        written = 0
        for topic, sub in list(self._recorded.items()):
            while sub is not None and time.monotonic() < deadline:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                self._write(topic, taken[0])
                written += 1
        return written

    def close(self) -> None:
        with self._write_lock:
            if self._file_closed:
                return
            self._file_closed = True
            self._writer.finish()
            self._file.close()


def recover(source: pathlib.Path, output: pathlib.Path | None) -> int:
    """``--recover``: copy every readable message of ``source`` into a complete file ``output``."""
    from .mcap_io import McapFileError, scan_mcap, write_mcap

    output = output or source.with_name(f"{source.stem}_recovered.mcap")
    try:
        if output.exists() and output.resolve() == source.resolve():
            raise McapFileError(f"-o {output} is the file being recovered; name another file")
        if output.is_dir():
            raise McapFileError(f"-o {output} is a directory")
        scan = scan_mcap(source)
    except McapFileError as exc:
        print(f"robot_3r_record: error: {exc}", file=sys.stderr)
        return 2
    if not scan.messages:
        print(f"robot_3r_record: error: {source}: no complete message survives ({scan.describe()})",
              file=sys.stderr)
        return 2
    partial = output.with_name(output.name + ".part")  # never leave a half-written output
    try:
        kept = write_mcap(scan, partial)
        os.replace(partial, output)
    except OSError as exc:
        partial.unlink(missing_ok=True)
        print(f"robot_3r_record: error: cannot write {output}: {exc.strerror}", file=sys.stderr)
        return 1
    counts: dict[str, int] = {}
    for message in scan.messages:
        topic = scan.channels[message.channel_id].topic
        counts[topic] = counts.get(topic, 0) + 1
    print(f"{source}: {scan.describe()}; {scan.chunks} chunks read")
    print(f"Recovered {kept} messages into {output} "
          f"({', '.join(f'{t}: {n}' for t, n in sorted(counts.items()))})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    return OneLineArgumentParser(
        prog="robot_3r_record",
        description="Record ROS 2 topics into an MCAP file (profile ros2, full ros2msg schemas, "
                    "CDR, QoS and type-hash metadata) that ros2 bag, Foxglove and mcap_ros2 read. "
                    "Topics are discovered while recording. Stop with Ctrl+C (or SIGTERM): "
                    "everything received so far is written and the file is closed cleanly.",
        epilog="default selection: every visualization_msgs/MarkerArray, "
               "trajectory_msgs/JointTrajectory and nav_msgs/Path topic, plus /joint_states\n\n"
               "examples:\n"
               "  robot_3r_record -o run.mcap\n"
               "  robot_3r_record -o js.mcap /joint_states '/planner/*'\n"
               "  robot_3r_record -o all.mcap --all --exclude '/tf*'\n"
               "  robot_3r_record --check run.mcap              # will Foxglove, rosbags ... read it?\n"
               "  robot_3r_record --recover cut.mcap -o run.mcap  # after kill -9 or power loss",
        formatter_class=argparse.RawDescriptionHelpFormatter)


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topics", nargs="*", metavar="TOPIC",
                        help="topics to record (glob patterns allowed); replaces the default "
                             "selection unless --type is also given")
    parser.add_argument("-o", "--output", type=pathlib.Path, default=None,
                        help="MCAP file to write (default: robot_3r_<date-time>.mcap)")
    parser.add_argument("--type", dest="types", action="append", default=[], metavar="PKG/msg/T",
                        help="also record every topic of this type (repeatable)")
    parser.add_argument("-a", "--all", action="store_true",
                        help="record every topic (except action plumbing, /rosout, "
                             "/parameter_events)")
    parser.add_argument("--exclude", action="append", default=[], metavar="PATTERN",
                        help="never record topics matching this glob (repeatable)")
    parser.add_argument("--discovery-period", type=float, default=0.2, metavar="S",
                        help="seconds between looks for new topics (default 0.2)")
    parser.add_argument("--chunk-interval", type=float, default=CHUNK_INTERVAL, metavar="S",
                        help="write each chunk to disk once its oldest message is S seconds old: "
                             f"what a crash can lose (default {CHUNK_INTERVAL:g})")
    parser.add_argument("--chunk-size", type=int, default=CHUNK_SIZE, metavar="BYTES",
                        help=f"... or once it holds BYTES bytes (default {CHUNK_SIZE})")
    tools = parser.add_mutually_exclusive_group()
    tools.add_argument("--check", type=pathlib.Path, metavar="FILE",
                       help="do not record: read FILE with Foxglove's TypeScript stack, rosbags and "
                            "mcap_ros2; print channels, schemas, counts and the first decode error; "
                            "exit 0 all decoded, 1 decode errors, 2 not a complete MCAP file")
    tools.add_argument("--recover", type=pathlib.Path, metavar="BROKEN",
                       help="do not record: rebuild a complete MCAP file (with summary) from what "
                            "survives of BROKEN (e.g. after kill -9) into -o (default "
                            "BROKEN_recovered.mcap) and say how many messages it kept")


def main(args=None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    ours, _ros = split_ros_args(argv)  # the ROS arguments go to run_node with argv
    parser = build_parser()
    _add_arguments(parser)
    opts = parser.parse_args(ours)
    if opts.check is not None or opts.recover is not None:
        if opts.topics or opts.types or opts.all:
            parser.error("--check and --recover do not record: give no topics, --type or --all")
        if opts.check is not None:
            from .mcap_check import run_check
            return run_check(opts.check)
        return recover(opts.recover, opts.output)
    if not opts.discovery_period > 0:
        parser.error(f"--discovery-period must be > 0, got {opts.discovery_period}")
    if not 0 < opts.chunk_interval <= 60:
        parser.error(f"--chunk-interval must be in (0, 60] s, got {opts.chunk_interval}")
    if not 1024 <= opts.chunk_size <= 64 * 2**20:
        parser.error(f"--chunk-size must be 1024..{64 * 2**20} bytes, got {opts.chunk_size}")
    for type_name in opts.types:
        try:
            split_type(type_name)
            interface_file(type_name, ".msg")
        except (ValueError, FileNotFoundError) as exc:
            parser.error(f"--type {type_name}: {exc}")
    if opts.topics or opts.types or opts.all:
        selection = TopicSelection(opts.topics, opts.types, opts.all, opts.exclude)
    else:
        selection = TopicSelection(DEFAULT_TOPICS, DEFAULT_TYPES, False, opts.exclude)
    output = opts.output or pathlib.Path(datetime.now().strftime("robot_3r_%Y%m%d_%H%M%S.mcap"))
    if output.exists() and output.is_dir():
        parser.error(f"--output {output} is a directory")

    def make_node() -> McapRecorder:
        try:
            node = McapRecorder(output, selection, opts.discovery_period, opts.chunk_interval,
                                opts.chunk_size)
        except OSError as exc:  # the lock is held by another recorder, no permission, disk full
            raise CannotRecord(f"cannot write {output}: {exc.strerror}") from None
        print(f"Recording to {output}", flush=True)
        return node

    def finish(node: McapRecorder) -> None:
        node.close()
        summary = ", ".join(f"{t}: {n}" for t, n in sorted(node.counts.items()))
        print(f"Wrote {node.count} messages to {output} ({summary or 'no topics'})", flush=True)

    # The project's node entry point: SIGINT/SIGTERM only end the spin (rclpy's handlers would
    # shut the context down before the drain); then drain, close the file, report. The flags
    # were parsed above; run_node's second look at them finds nothing left over.
    return run_node("robot_3r_record", make_node, parser, args=argv, failures=(CannotRecord,),
                    after_spin=lambda node, executor: node.drain(executor), before_destroy=finish)


if __name__ == "__main__":
    sys.exit(main())
