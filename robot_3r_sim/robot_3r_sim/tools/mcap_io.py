"""Reading MCAP files that may be hostile or broken: limits, one-line errors, recovery.

Every MCAP file the project reads (``robot_3r_render``, ``robot_3r_record --check`` and
``--recover``) goes through :func:`scan_mcap`. It walks the file record by record from the
start, the way a streaming reader does, instead of trusting the summary at the end, so a
recording cut short by ``kill -9``, power loss or a full disk still yields every message of
every complete chunk before the cut. What stops it is said in one line:

- not a regular file, empty, larger than ``max_bytes`` (default :data:`MAX_FILE_BYTES`), or not
  starting with the MCAP magic -> :class:`McapFileError` (the caller prints it and exits 2);
- a record that runs past the end of the file -> the scan ends there (``truncated_at``);
- a chunk whose CRC, compression or contents are wrong, or that claims more than
  :data:`MAX_CHUNK_BYTES` uncompressed (a decompression bomb) -> that chunk is skipped and
  counted (``damaged_chunks``), the scan goes on with the next record.

:func:`write_mcap` writes what a scan found into a fresh, complete file (chunk indexes,
statistics, summary), which is what ``robot_3r_record --recover`` does.

Record layout (MCAP specification, https://mcap.dev/spec): magic ``\\x89MCAP0\\r\\n``, then
records of ``opcode: u8, length: u64 (little endian), content``; the data section ends with a
DataEnd record, the summary and a Footer follow, and the magic closes the file.
"""
from __future__ import annotations

import dataclasses
import io
import os
import pathlib
import stat
import struct

MAGIC = b"\x89MCAP0\r\n"
#: Largest file we read (the project's recordings are ~10 kB per second).
MAX_FILE_BYTES = 1 << 30
#: Largest record or uncompressed chunk we accept (the recorder writes 64 KiB chunks).
MAX_CHUNK_BYTES = 256 << 20

# Opcodes of the MCAP specification.
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _DATA_END = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F


class McapFileError(ValueError):
    """The file cannot be read as MCAP at all (one-line message, exit 2)."""


@dataclasses.dataclass
class Scan:
    """What a record-by-record walk through an MCAP file found."""

    path: pathlib.Path
    size: int
    profile: str = ""
    library: str = ""
    schemas: dict = dataclasses.field(default_factory=dict)    # id -> mcap.records.Schema
    channels: dict = dataclasses.field(default_factory=dict)   # id -> mcap.records.Channel
    messages: list = dataclasses.field(default_factory=list)   # mcap.records.Message, file order
    chunks: int = 0
    damaged_chunks: int = 0
    first_damage: str | None = None
    complete: bool = False          # reached the DataEnd record: the writer closed the file
    truncated_at: int | None = None  # byte offset of the record that runs past the end

    @property
    def intact(self) -> bool:
        return self.complete and self.damaged_chunks == 0 and self.truncated_at is None

    def describe(self) -> str:
        """One line: how complete the file is."""
        if self.intact:
            return "complete"
        parts = []
        if self.truncated_at is not None:
            parts.append(f"truncated: the record at byte {self.truncated_at} runs past the end "
                         f"({self.size - self.truncated_at} bytes lost)")
        elif not self.complete:
            parts.append("not closed (no DataEnd record)")
        if self.damaged_chunks:
            parts.append(f"{self.damaged_chunks} damaged chunk(s) skipped ({self.first_damage})")
        return "; ".join(parts)


def check_file(path, max_bytes: int = MAX_FILE_BYTES) -> int:
    """The size of ``path`` if it is a regular, non-empty file of at most ``max_bytes`` that
    starts with the MCAP magic; :class:`McapFileError` otherwise."""
    path = pathlib.Path(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise McapFileError(f"no such file: {path}") from None
    except OSError as exc:
        raise McapFileError(f"cannot read {path}: {exc.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise McapFileError(f"{path} is a directory, not an MCAP file")
    if not stat.S_ISREG(info.st_mode):  # a FIFO or device would block or never end
        raise McapFileError(f"{path} is not a regular file")
    if info.st_size == 0:
        raise McapFileError(f"{path} is empty")
    if info.st_size > max_bytes:
        raise McapFileError(f"{path} is {info.st_size / 2**20:.0f} MiB; at most "
                            f"{max_bytes / 2**20:.0f} MiB are read")
    try:
        with open(path, "rb") as stream:
            head = stream.read(len(MAGIC))
    except OSError as exc:
        raise McapFileError(f"cannot read {path}: {exc.strerror}") from None
    if head != MAGIC:
        raise McapFileError(f"{path} is not a readable MCAP file: it does not start with the "
                            "MCAP magic bytes")
    return info.st_size


def _chunk_records(content: bytes):
    """Schemas, channels and messages of one Chunk record's content (ValueError if damaged)."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk
    from mcap.stream_reader import breakup_chunk

    chunk = Chunk.read(ReadDataStream(io.BytesIO(content)))
    if chunk.uncompressed_size > MAX_CHUNK_BYTES:
        raise ValueError(f"chunk claims {chunk.uncompressed_size} bytes uncompressed")
    if chunk.compression not in ("", "zstd", "lz4"):
        raise ValueError(f"unknown chunk compression {chunk.compression[:20]!r}")
    return breakup_chunk(chunk, validate_crc=True)


def _record(opcode: int, content: bytes):
    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, Header, Message, Schema

    stream = ReadDataStream(io.BytesIO(content))
    if opcode == _HEADER:
        return Header.read(stream)
    if opcode == _SCHEMA:
        return Schema.read(stream)
    if opcode == _CHANNEL:
        return Channel.read(stream)
    if opcode == _MESSAGE:
        return Message.read(stream, len(content))
    return None


def scan_mcap(path, max_bytes: int = MAX_FILE_BYTES) -> Scan:
    """Walk an MCAP file from the start and collect every readable schema, channel and message."""
    from mcap.records import Channel, Header, Message, Schema

    path = pathlib.Path(path)
    scan = Scan(path, check_file(path, max_bytes))
    with open(path, "rb") as stream:
        stream.seek(len(MAGIC))
        offset = len(MAGIC)
        while True:
            head = stream.read(9)
            if len(head) == 0:
                break
            if len(head) < 9:
                scan.truncated_at = offset
                break
            opcode, length = struct.unpack("<BQ", head)
            if length > scan.size - offset - 9:
                scan.truncated_at = offset
                break
            if length > MAX_CHUNK_BYTES:
                _damaged(scan, f"a {length}-byte record at byte {offset}")
                stream.seek(length, os.SEEK_CUR)
                offset += 9 + length
                continue
            content = stream.read(length)
            if opcode in (_DATA_END, _FOOTER):
                scan.complete = True
                break
            try:
                if opcode == _CHUNK:
                    scan.chunks += 1
                    records = _chunk_records(content)
                else:
                    records = [_record(opcode, content)]
            except MemoryError:
                raise
            except Exception as exc:
                _damaged(scan, f"record at byte {offset}: {type(exc).__name__}")
                records = []
            for record in records:
                if isinstance(record, Header):
                    scan.profile, scan.library = record.profile, record.library
                elif isinstance(record, Schema):
                    scan.schemas.setdefault(record.id, record)
                elif isinstance(record, Channel):
                    scan.channels.setdefault(record.id, record)
                elif isinstance(record, Message) and record.channel_id in scan.channels:
                    scan.messages.append(record)
            offset += 9 + length
    return scan


def _damaged(scan: Scan, what: str) -> None:
    scan.damaged_chunks += 1
    if scan.first_damage is None:
        scan.first_damage = what


def write_mcap(scan: Scan, output, library: str = "robot_3r_record --recover") -> int:
    """Write the schemas, channels and messages of ``scan`` into a complete MCAP file.

    Returns the number of messages written. Only channels that have messages or a schema in
    the scan are written; ids are renumbered from 1 as the mcap Writer does.
    """
    from mcap.writer import CompressionType, Writer

    with open(output, "wb") as stream:
        writer = Writer(stream, chunk_size=1 << 20, compression=CompressionType.ZSTD)
        writer.start(profile=scan.profile, library=scan.library or library)
        schema_ids = {0: 0}
        for old_id, schema in scan.schemas.items():
            schema_ids[old_id] = writer.register_schema(schema.name, schema.encoding, schema.data)
        channel_ids = {}
        for old_id, channel in scan.channels.items():
            channel_ids[old_id] = writer.register_channel(
                channel.topic, channel.message_encoding, schema_ids.get(channel.schema_id, 0),
                dict(channel.metadata))
        for message in scan.messages:
            writer.add_message(channel_ids[message.channel_id], message.log_time, message.data,
                               message.publish_time, message.sequence)
        writer.finish()
    return len(scan.messages)
