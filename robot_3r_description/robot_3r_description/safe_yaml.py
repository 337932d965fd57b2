"""One safe way to read the YAML (and small text) files users hand to robot_3r.

Scenes, benchmark problems and joint-limit files are small: a few kB. A hostile or broken file can
still be anything, and ``yaml.safe_load`` alone is not enough against it:

* a *billion laughs* file (``&a`` anchors and ``*a`` aliases nested a few levels) expands to a value
  of gigabytes as soon as anything formats it;
* 50 000 ``[`` brackets make PyYAML's recursive composer end in ``RecursionError``;
* a 50 MB file, ``/dev/zero``, a FIFO or a directory takes minutes, blocks, or fails with a
  traceback instead of a sentence.

So every file goes through :func:`read_text_file` (a regular file, at most ``max_bytes``, no NUL byte,
valid UTF-8) and YAML through :func:`load_yaml_file`, which builds the Python value itself from the
parser's event stream (libyaml's when available): no recursion, so nesting depth is checked for any
input; anchors, aliases and tags other than the plain ones are refused; the number of values is
capped; duplicate mapping keys are an error (PyYAML silently keeps the last one). Every problem is a
:class:`InputFileError` with one line naming the file and, where known, the line and column.
Scalars are str, int, float, bool or None; a date is kept as its text.

Numbers: YAML 1.1 (PyYAML's schema) reads ``1e300``, ``1E-3`` and even ``1.0e300`` as *strings*; it
wants a dot and a signed exponent (``1.0e+300``). Users write JSON-style numbers, so plain scalars
that are numbers in YAML 1.2 / JSON (``1e300``, ``-2.5E-3``) are read as floats here. Quoted text
(``"1e300"``) stays a string.

Values in messages go through :func:`brief`, which never formats more than a few dozen characters of
a value, whatever its size.
"""
from __future__ import annotations

import os
import re
import reprlib
import stat

import yaml

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "InputFileError", "brief", "read_text_file",
           "load_yaml_file", "load_yaml_text"]

#: Largest file read (bytes). The shipped scenes and problems are under 2 kB.
MAX_BYTES = 1 << 20
#: Deepest nesting of lists/mappings. A scene needs 3 (boxes -> box -> centre), a problem 4.
MAX_DEPTH = 32
#: Most values (scalars, lists and mappings, keys included) in one file. This bounds the time spent
#: building the value: 3-10 µs per value on a busy 2-core machine (libyaml's events, then Python).
MAX_NODES = 100_000
#: Longest integer literal: Python's int('9' * 10**6) is quadratic (and refused from 3.11 on).
MAX_INT_DIGITS = 100

_CLoader = getattr(yaml, "CSafeLoader", None)
_Loader = _CLoader if _CLoader is not None else yaml.SafeLoader
_TAG = "tag:yaml.org,2002:"
_SCALAR_TAGS = {_TAG + name for name in ("str", "int", "float", "bool", "null")}
_YAML12_FLOAT = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+", re.ASCII)

_short = reprlib.Repr()
_short.maxstring = 40
_short.maxother = 40
_short.maxlist = _short.maxtuple = 4
_short.maxdict = 3
_short.maxlevel = 2


class InputFileError(ValueError):
    """A file that cannot be used; the message is one line: ``"<file>: <reason>"``."""

    def __init__(self, source: str, reason: str):
        super().__init__(f"{source}: {reason}")
        self.source = source
        self.reason = reason


def brief(value) -> str:
    """``repr(value)``, cut to a few dozen characters and two levels (safe for any size)."""
    text = _short.repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _size(n: int) -> str:
    return f"{n // (1 << 20)} MiB" if n % (1 << 20) == 0 else (
        f"{n // 1024} KiB" if n % 1024 == 0 else f"{n} bytes")


def read_text_file(path, max_bytes: int = MAX_BYTES, source: str | None = None) -> str:
    """The text of a small UTF-8 file, or an InputFileError saying why it cannot be one.

    Refused: a missing or unreadable path, a directory, anything but a regular file (a FIFO would
    block, ``/dev/zero`` never ends), more than ``max_bytes`` bytes, a NUL byte (a binary file),
    invalid UTF-8. A leading byte-order mark is dropped.
    """
    name = str(path) if source is None else source
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputFileError(name, "no such file") from None
    except NotADirectoryError:
        raise InputFileError(name, "no such file (a parent is not a directory)") from None
    except OSError as exc:
        raise InputFileError(name, f"cannot read: {exc.strerror or exc}") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputFileError(name, "is a directory, not a file")
    if not stat.S_ISREG(info.st_mode):
        kind = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device" if
                stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode) else
                "a socket" if stat.S_ISSOCK(info.st_mode) else "a special file")
        raise InputFileError(name, f"is {kind}, not a regular file")
    if info.st_size > max_bytes:
        raise InputFileError(name, f"file too large ({info.st_size} bytes; the limit is "
                                   f"{_size(max_bytes)})")
    try:
        # O_NONBLOCK: should the path have become a FIFO since stat, open must not block.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as stream:
            data = stream.read(max_bytes + 1)  # + 1: a file that grew (or lied in stat) is caught
    except OSError as exc:
        raise InputFileError(name, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise InputFileError(name, f"file too large (more than the limit of {_size(max_bytes)})")
    nul = data.find(b"\x00")
    if nul >= 0:
        raise InputFileError(name, f"NUL byte at offset {nul}: a binary file, not text")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(name, f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                                   f"{exc.start})") from None
    return text[1:] if text.startswith("\ufeff") else text


def load_yaml_file(path, max_bytes: int = MAX_BYTES, max_depth: int = MAX_DEPTH,
                   max_nodes: int = MAX_NODES, source: str | None = None):
    """The value of a one-document YAML file (None if it is empty), within the limits above."""
    name = str(path) if source is None else source
    return load_yaml_text(read_text_file(path, max_bytes, name), name, max_depth, max_nodes)


def _tag(tag: str) -> str:
    """``!!binary`` rather than ``tag:yaml.org,2002:binary``, cut short."""
    return brief("!!" + tag[len(_TAG):] if tag.startswith(_TAG) else tag)


def _where(event) -> str:
    mark = getattr(event, "start_mark", None)
    return f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


def load_yaml_text(text: str, source: str = "<yaml>", max_depth: int = MAX_DEPTH,
                   max_nodes: int = MAX_NODES):
    """Build the value of YAML ``text`` from parser events, without recursion (see the module doc)."""
    loader = _Loader(text)
    # Open collections, innermost last: [container, key_pending, key] (the key only for mappings).
    stack: list[list] = []
    result = None
    documents = nodes = 0

    def fail(reason: str, event=None) -> InputFileError:
        return InputFileError(source, f"{reason}{_where(event) if event is not None else ''}")

    get_event = loader.get_event
    try:
        while True:
            try:
                event = get_event()
            except yaml.YAMLError as exc:
                mark = getattr(exc, "problem_mark", None)
                where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
                problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
                if "nesting depth" in problem:  # libyaml's own cap (1000), met while it scans ahead
                    line = f" (line {mark.line + 1})" if mark else ""
                    raise InputFileError(source, f"nested deeper than {max_depth} levels{line}") from None
                raise InputFileError(source, f"YAML syntax error{where}: {problem[:200]}") from None
            kind = type(event)
            if kind is yaml.ScalarEvent:
                nodes += 1
                if event.anchor is not None:
                    raise fail("YAML anchors and aliases (&name, *name) are not allowed", event)
                value = _scalar(loader, event, fail)
            elif kind is yaml.SequenceEndEvent or kind is yaml.MappingEndEvent:
                value = stack.pop()[0]
            elif kind is yaml.SequenceStartEvent or kind is yaml.MappingStartEvent:
                nodes += 1
                if event.anchor is not None:
                    raise fail("YAML anchors and aliases (&name, *name) are not allowed", event)
                sequence = kind is yaml.SequenceStartEvent
                if event.tag not in (None, "!", _TAG + ("seq" if sequence else "map")):
                    raise fail(f"YAML tag {_tag(event.tag)} is not supported", event)
                if len(stack) >= max_depth:
                    raise fail(f"nested deeper than {max_depth} levels", event)
                if nodes > max_nodes:
                    raise fail(f"more than {max_nodes} values (the limit for one file)", event)
                stack.append([[] if sequence else {}, False, None])
                continue
            elif kind is yaml.AliasEvent:
                raise fail("YAML anchors and aliases (&name, *name) are not allowed", event)
            elif kind is yaml.DocumentStartEvent:
                documents += 1
                if documents > 1:
                    raise fail("more than one YAML document ('---'); a file holds one", event)
                continue
            elif event is None or kind is yaml.StreamEndEvent:
                return result
            else:  # StreamStartEvent, DocumentEndEvent
                continue
            if nodes > max_nodes:
                raise fail(f"more than {max_nodes} values (the limit for one file)", event)
            # attach the finished value to the innermost open collection
            if not stack:
                result = value
                continue
            top = stack[-1]
            container = top[0]
            if type(container) is list:
                container.append(value)
            elif top[1]:
                container[top[2]] = value
                top[1] = False
            else:
                if isinstance(value, (list, dict)):
                    raise fail("a mapping key must be a plain value, not a list or mapping", event)
                if value in container:
                    raise fail(f"duplicate key {brief(value)}", event)
                top[1], top[2] = True, value
    finally:
        loader.dispose()


# Plain scalars that need no resolver: decimal integers without a leading zero (YAML 1.1 reads
# 012 as octal, left to the resolver), decimal floats, and text whose first character cannot start
# any other YAML 1.1 type.
_PLAIN_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]{0,99})", re.ASCII)
_PLAIN_FLOAT = re.compile(r"[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?", re.ASCII)
_TYPED_FIRST = frozenset("-+.0123456789~nNyYtTfFoO<=")


def _scalar(loader, event, fail):
    """A plain value from a ScalarEvent: str, int, float, bool or None (anything else is refused)."""
    value = event.value
    if event.tag == "!":  # the non-specific tag: text
        return value
    if event.tag is not None:
        tag = event.tag
        if tag not in _SCALAR_TAGS:
            raise fail(f"YAML tag {_tag(tag)} is not supported (only plain values)", event)
    elif not event.implicit[0]:  # quoted or block text
        return value
    elif not value or value[0] not in _TYPED_FIRST:
        return value if value else None  # an empty plain scalar is null
    elif _PLAIN_INT.fullmatch(value):
        return int(value)
    elif _PLAIN_FLOAT.fullmatch(value):
        return float(value)
    else:
        tag = loader.resolve(yaml.ScalarNode, value, (True, False))
        if tag == _TAG + "str" and _YAML12_FLOAT.fullmatch(value):
            tag = _TAG + "float"
    if tag == _TAG + "str":
        return value
    if tag == _TAG + "int" and len(value) > MAX_INT_DIGITS:
        raise fail(f"integer longer than {MAX_INT_DIGITS} characters", event)
    if tag == _TAG + "timestamp":  # a date in a description is text to us, not a datetime
        return value
    if tag not in _SCALAR_TAGS:  # '<<' (merge), '=' (value)
        kind = {"merge": "merge keys (<<) are", "value": "'=' keys are"}.get(
            tag[len(_TAG):], f"{brief(value)} is")
        raise fail(f"{kind} not supported (write plain values)", event)
    try:
        # The constructor function itself, not construct_object: that one caches every node.
        node = yaml.ScalarNode(tag, value, event.start_mark, event.end_mark)
        return loader.yaml_constructors[tag](loader, node)
    except (yaml.YAMLError, ValueError) as exc:
        raise fail(f"bad {tag[len(_TAG):]} value {brief(value)}: {str(exc).splitlines()[0][:100]}",
                   event) from None
