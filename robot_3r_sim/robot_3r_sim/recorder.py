"""robot_3r_record: record ROS topics into an MCAP file that ros2 bag, Foxglove and mcap_ros2 read.

What makes the file acceptable to those tools (shared/reference/platform.md, "MCAP that ROS
tools and Foxglove read"):

- profile ``ros2``; one schema per message type named ``pkg/msg/Type`` with encoding
  ``ros2msg`` holding the *full* definition: the type's ``.msg`` text, then for every type it
  depends on (recursively) a line of 80 ``=``, a line ``MSG: pkg/msg/Type`` and that text;
- messages encoded ``cdr``: the bytes exactly as they came off DDS (a raw subscription), which
  is what ``rclpy.serialization.serialize_message`` produces;
- channel metadata ``offered_qos_profiles`` (the publishers' QoS, rosbag2's YAML) and
  ``topic_type_hash`` (the RIHS01 hash from ``share/<pkg>/msg/<Type>.json``);
- a summary with statistics, written when the file is closed.

Topics are discovered while recording (every ``--discovery-period`` s), so a topic that appears
later is still recorded. On SIGINT/SIGTERM the recorder stops discovering, drains every message
already delivered to it, then closes the file: nothing received before the signal is lost.
"""
from __future__ import annotations

import argparse
import fnmatch
import importlib
import json
import os
import pathlib
import signal
import sys
import threading
import time
from datetime import datetime
from typing import Iterable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
from rclpy.signals import SignalHandlerOptions

from ._cli import split_ros_args

#: Types recorded by default (every topic of these types), plus DEFAULT_TOPICS.
DEFAULT_TYPES = ("visualization_msgs/msg/MarkerArray", "trajectory_msgs/msg/JointTrajectory",
                 "nav_msgs/msg/Path")
DEFAULT_TOPICS = ("/joint_states",)

PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring"})


# ------------------------------------------------------------------------------------------
# Message definitions and type hashes from share/<pkg>/msg
# ------------------------------------------------------------------------------------------
def _share_roots() -> list[pathlib.Path]:
    """Where interface files live: AMENT_PREFIX_PATH prefixes (a Jazzy install), then the venv."""
    roots = [pathlib.Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(
        os.pathsep) if p]
    roots.append(pathlib.Path(sys.prefix) / "share")
    return roots


def interface_file(type_name: str, suffix: str) -> pathlib.Path:
    """``share/<pkg>/msg/<Type><suffix>`` for a type named ``pkg/msg/Type``."""
    pkg, kind, name = _split_type(type_name)
    for root in _share_roots():
        path = root / pkg / kind / f"{name}{suffix}"
        if path.is_file():
            return path
    raise FileNotFoundError(f"no {pkg}/{kind}/{name}{suffix} under "
                            f"{', '.join(str(r) for r in _share_roots())}")


def _split_type(type_name: str) -> tuple[str, str, str]:
    parts = type_name.split("/")
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    raise ValueError(f"not a ROS type name: {type_name!r}")


def field_types(msg_text: str, package: str) -> list[str]:
    """Non-primitive field types (``pkg/msg/Type``) used by a .msg text, in order of appearance."""
    out = []
    for line in msg_text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        if len(parts) < 2 or "=" in parts[1] or (len(parts) > 2 and parts[2].startswith("=")):
            continue  # a constant: always primitive
        base = parts[0].split("[", 1)[0].split("<=", 1)[0]
        if base in PRIMITIVES:
            continue
        if "/" in base:
            pkg, _, name = _split_type(base)
        elif base == "Header":
            pkg, name = "std_msgs", "Header"
        else:
            pkg, name = package, base
        out.append(f"{pkg}/msg/{name}")
    return out


def message_definition(type_name: str) -> str:
    """The full ros2msg schema text of ``pkg/msg/Type`` (top-level text, then dependencies)."""
    pkg, _, name = _split_type(type_name)
    top = interface_file(type_name, ".msg").read_text(encoding="utf-8")
    seen: list[str] = []
    texts: dict[str, str] = {}

    def visit(text: str, package: str) -> None:
        for dep in field_types(text, package):
            if dep in seen:
                continue
            seen.append(dep)
            texts[dep] = interface_file(dep, ".msg").read_text(encoding="utf-8")
            visit(texts[dep], dep.split("/")[0])

    visit(top, pkg)
    parts = [top.rstrip("\n")]
    for dep in seen:
        parts.append("=" * 80 + f"\nMSG: {dep}\n" + texts[dep].rstrip("\n"))
    return "\n".join(parts) + "\n"


def type_hash(type_name: str) -> str:
    """RIHS01 type hash of ``pkg/msg/Type`` from its .json file ('' if there is none)."""
    try:
        data = json.loads(interface_file(type_name, ".json").read_text(encoding="utf-8"))
    except (FileNotFoundError, ValueError):
        return ""
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == type_name:
            return entry.get("hash_string", "")
    return ""


def message_class(type_name: str):
    """The Python message class of ``pkg/msg/Type``."""
    pkg, kind, name = _split_type(type_name)
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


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


class McapRecorder(Node):
    """Subscribes (raw) to the selected topics as they appear and writes them to an MCAP file."""

    def __init__(self, output: pathlib.Path, selection: TopicSelection,
                 discovery_period: float = 0.2, **kwargs):
        super().__init__("robot_3r_record", **kwargs)
        from mcap.writer import CompressionType, Writer

        self.output = pathlib.Path(output)
        self.output.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.output, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="robot_3r_record")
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

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recorded or not types:
                continue
            type_name = types[0]
            # Wait for a publisher: its QoS decides ours (e.g. transient_local for latched data).
            if not self._selection.wants(topic, type_name) or self.count_publishers(topic) == 0:
                continue
            try:
                self._subscribe(topic, type_name)
            except (FileNotFoundError, ImportError, AttributeError, ValueError) as exc:
                self.get_logger().warning(f"Not recording {topic} [{type_name}]: {exc}")
                self._recorded[topic] = None  # do not retry every period

    def _subscribe(self, topic: str, type_name: str) -> None:
        offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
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
            if self.counts[topic] == 1:
                print(f"First message on {topic}", flush=True)

    def close(self) -> None:
        with self._write_lock:
            if self._file_closed:
                return
            self._file_closed = True
            self._writer.finish()
            self._file.close()


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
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
               "  robot_3r_record -o all.mcap --all --exclude '/tf*'",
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


def main(args=None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    ours, ros = split_ros_args(argv)
    parser = build_parser()
    _add_arguments(parser)
    opts = parser.parse_args(ours)
    if not opts.discovery_period > 0:
        parser.error(f"--discovery-period must be > 0, got {opts.discovery_period}")
    for type_name in opts.types:
        try:
            _split_type(type_name)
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

    # Our own signal handling: rclpy's would shut the context down on SIGTERM before we drain.
    stop = threading.Event()
    rclpy.init(args=["robot_3r_record"] + ros, signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, lambda *_: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        try:
            node = McapRecorder(output, selection, opts.discovery_period)
        except OSError as exc:
            print(f"robot_3r_record: error: cannot write {output}: {exc.strerror}",
                  file=sys.stderr)
            return 1
        print(f"Recording to {output}", flush=True)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
        # Drain: keep taking what DDS has already delivered until the flow stops.
        node.destroy_timer(node._discovery_timer)
        quiet_since, last = time.monotonic(), node.count
        deadline = time.monotonic() + 3.0
        while time.monotonic() - quiet_since < 0.25 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
            if node.count != last:
                quiet_since, last = time.monotonic(), node.count
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            node.close()
            summary = ", ".join(f"{t}: {n}" for t, n in sorted(node.counts.items()))
            print(f"Wrote {node.count} messages to {output} ({summary or 'no topics'})",
                  flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


if __name__ == "__main__":
    sys.exit(main())
