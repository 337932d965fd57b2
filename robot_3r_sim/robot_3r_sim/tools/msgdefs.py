"""ROS 2 message definitions as rosbag2 writes them into MCAP schemas (encoding ``ros2msg``).

One function, :func:`message_definition`, builds the schema text for the recorder
(:mod:`robot_3r_sim.tools.recorder`) and the Foxglove live view
(:mod:`robot_3r_sim.tools.foxglove`), so a recording and a live stream carry the same text. It follows rosbag2_cpp's
``LocalMessageDefinitionSource::get_full_text`` (Jazzy) for ``.msg`` files:

- the root type's ``.msg`` file, verbatim, with no ``MSG:`` line of its own;
- then, depth first, each dependency not seen before: ``"\\n"``, a line of 80 ``=``, a line
  ``MSG: <name>`` and that type's ``.msg`` file verbatim (followed by its own dependencies);
- ``<name>`` is the type *as the field writes it*: ``std_msgs/Header`` for ``std_msgs/Header
  header``, and ``<package>/Type`` for a bare ``Type`` of the same package. That is the name a
  parser looks up when it resolves the field, which is why two parts matter: Foxglove's
  ``@foxglove/rosmsg`` finds no definition for ``std_msgs/Header`` under ``MSG:
  std_msgs/msg/Header`` ("Expected 1 top level type definition ... but found 0");
- the dependencies of one file are visited in sorted order (rosbag2 keeps them in a
  ``std::set``), not in field order.

A dependency is the first word of a line when it is not a primitive type (rosbag2's rule: the
word, an optional ``[...]``, then blanks), so constants and bounded strings (``string<=5``)
never count. Unlike rosbag2 we also treat ``wstring`` as primitive; rosbag2 would look for a
``<pkg>/wstring`` file there and fall back to IDL.
"""
from __future__ import annotations

import importlib
import json
import os
import pathlib
import re
import sys

#: The 80 '=' that separate definitions (rosbag2, and ROS 1 before it).
DELIMITER = "=" * 80

PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring"})

# rosbag2's field-type rule: at the start of a line, a word of [A-Za-z0-9_/], an optional
# array suffix "[...]", then at least one blank.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")

#: How deep dependencies may nest before we call the definition circular (rosbag2 uses 50).
MAX_DEPTH = 50


def _share_roots() -> list[pathlib.Path]:
    """Where interface files live: AMENT_PREFIX_PATH prefixes (a Jazzy install), then the venv."""
    roots = [pathlib.Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(
        os.pathsep) if p]
    roots.append(pathlib.Path(sys.prefix) / "share")
    return roots


def split_type(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, kind, Type); ValueError for anything else."""
    parts = type_name.split("/")
    if len(parts) == 3 and all(parts):
        return parts[0], parts[1], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], "msg", parts[1]
    raise ValueError(f"not a ROS type name: {type_name[:80]!r}")


def interface_file(type_name: str, suffix: str) -> pathlib.Path:
    """``share/<pkg>/msg/<Type><suffix>`` for a type named ``pkg/msg/Type`` (or ``pkg/Type``)."""
    pkg, kind, name = split_type(type_name)
    for root in _share_roots():
        path = root / pkg / kind / f"{name}{suffix}"
        if path.is_file():
            return path
    raise FileNotFoundError(f"no {pkg}/{kind}/{name}{suffix} under "
                            f"{', '.join(str(r) for r in _share_roots())}")


def msg_dependencies(msg_text: str, package: str) -> list[str]:
    """The non-primitive field types of a .msg text, named as the fields write them, sorted.

    A bare ``Type`` becomes ``<package>/Type`` (two parts, as rosbag2 names it).
    """
    found = set()
    for match in _FIELD_TYPE.finditer(msg_text):
        word = match.group(1)
        if word in PRIMITIVES:
            continue
        found.add(word if "/" in word else f"{package}/{word}")
    return sorted(found)


def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` schema text of ``pkg/msg/Type``, byte for byte as rosbag2 writes it."""
    seen: set[str] = set()

    def full_text(name: str, depth: int) -> str:
        if depth <= 0:
            raise ValueError(f"{type_name}: dependencies nest deeper than {MAX_DEPTH}")
        # Bytes decoded as they are (read_text would translate line endings; rosbag2 does not).
        text = interface_file(name, ".msg").read_bytes().decode("utf-8")
        out = text
        for dep in msg_dependencies(text, split_type(name)[0]):
            if dep not in seen:
                seen.add(dep)
                out += f"\n{DELIMITER}\nMSG: {dep}\n" + full_text(dep, depth - 1)
        return out

    split_type(type_name)  # a clear ValueError for a malformed name
    return full_text(type_name, MAX_DEPTH)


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
    pkg, kind, name = split_type(type_name)
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
