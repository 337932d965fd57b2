"""Obstacle scenes: axis-aligned boxes in the ``world`` frame, read from YAML files.

The lab publishes its obstacles from node parameters; here a scene is a small YAML file so that
students can write their own (format: ``scenes/README.md`` of this package). Built-in scenes:

* ``sparse``: the lab's default 2 posts (``is_dense:=false``);
* ``dense``: the lab's 10-post ring (``is_dense:=true``).

Every problem with a file is reported as one :class:`SceneError` line naming the file and, where
it applies, the entry: ``"my.yaml: entry 2: size must be 3 positive numbers, got [0.1, 0.0, 1.0]"``.

Files are read through :mod:`.safe_yaml` (no aliases, no deep nesting, no binary or special files)
with the limits :data:`MAX_SCENE_BYTES` and :data:`MAX_BOXES`: a scene at those limits loads in well
under a second, so a file can never keep a node busy (or deaf to Ctrl+C) for long.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib

import numpy as np

from .resources import share_file
from .safe_yaml import InputFileError, brief, load_yaml_file

__all__ = ["Box", "Scene", "SceneError", "BUILTIN_SCENES", "DEFAULT_COLOR", "MAX_BOXES",
           "MAX_SCENE_BYTES", "load_scene", "parse_scene", "scene_to_yaml"]

PACKAGE = "robot_3r_description"
BUILTIN_SCENES = ("sparse", "dense")
#: The lab's obstacle colour (RGBA), used when an entry has no ``color``.
DEFAULT_COLOR = (1.0, 0.64, 0.0, 1.0)
SUPPORTED_FRAMES = ("world",)
_ENTRY_KEYS = ("id", "center", "size", "color", "frame", "name")
_REQUIRED_KEYS = ("id", "center", "size")
_TOP_KEYS = ("name", "description", "boxes")
#: Largest scene file (bytes); the lab's dense scene is 1.8 kB, 2 000 boxes in block style 0.27 MB.
MAX_SCENE_BYTES = 1 << 20
#: Most boxes in a scene: far beyond a teaching scene (2 or 10) and beyond what the planners can
#: check at interactive speed; 100 000 boxes once took over 75 s to load.
MAX_BOXES = 2000
# YAML values allowed in a scene file: a box with every key is 23, so 2 000 full boxes fit.
_MAX_SCENE_NODES = 25 * MAX_BOXES + 1000


class SceneError(ValueError):
    """A scene file that cannot be used; the message is one line naming the file and the entry."""


@dataclasses.dataclass(frozen=True)
class Box:
    """An axis-aligned box obstacle: centre and full edge lengths in metres, RGBA colour."""

    id: int
    center: np.ndarray
    size: np.ndarray
    color: np.ndarray = dataclasses.field(default_factory=lambda: np.array(DEFAULT_COLOR))
    frame: str = "world"
    name: str | None = None

    def __post_init__(self):
        for field in ("center", "size", "color"):
            arr = np.array(getattr(self, field), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, field, arr)

    @property
    def half_size(self) -> np.ndarray:
        return 0.5 * self.size

    @property
    def lower(self) -> np.ndarray:
        """Minimum corner (x, y, z)."""
        return self.center - self.half_size

    @property
    def upper(self) -> np.ndarray:
        """Maximum corner (x, y, z)."""
        return self.center + self.half_size

    @property
    def label(self) -> str:
        """How messages name the box: its name, else ``obstacle <id>``."""
        return self.name if self.name else f"obstacle {self.id}"


@dataclasses.dataclass(frozen=True)
class Scene:
    """A named, ordered collection of boxes (ids unique)."""

    name: str
    boxes: tuple[Box, ...] = ()
    description: str = ""
    source: pathlib.Path | None = None

    def __post_init__(self):
        object.__setattr__(self, "boxes", tuple(self.boxes))

    def __len__(self) -> int:
        return len(self.boxes)

    def __iter__(self):
        return iter(self.boxes)

    @property
    def centers(self) -> np.ndarray:
        """(M, 3) box centres."""
        return np.array([b.center for b in self.boxes], dtype=float).reshape(-1, 3)

    @property
    def half_sizes(self) -> np.ndarray:
        """(M, 3) half edge lengths."""
        return np.array([b.half_size for b in self.boxes], dtype=float).reshape(-1, 3)

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(b.id for b in self.boxes)

    def box(self, box_id: int) -> Box:
        """The box with this id (KeyError if there is none)."""
        for b in self.boxes:
            if b.id == box_id:
                return b
        raise KeyError(box_id)


# ---------------------------------------------------------------------------- parsing
def _numbers(value, count: int, what: str) -> np.ndarray:
    """``value`` as ``count`` finite floats, else a ValueError saying what was wrong."""
    if not isinstance(value, (list, tuple)) or len(value) != count:
        raise ValueError(f"{what} must be a list of {count} numbers, got {brief(value)}")
    for k, v in enumerate(value):
        if isinstance(v, str):
            raise ValueError(f"{what}[{k}] must be a number, got the text {brief(v)}"
                             " (quoted, or not a number in YAML)")
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            raise ValueError(f"{what}[{k}] must be a number, got {brief(v)}")
    # abs(v) < 1e308 first: float() of a huge int raises OverflowError; it is "not finite" to us.
    numbers = [float(v) if abs(v) < 1e308 else math.inf for v in value]
    if not all(map(math.isfinite, numbers)):
        raise ValueError(f"{what} must be finite, got {brief(value)}")
    return np.array(numbers)


def _parse_entry(entry) -> Box:
    if not isinstance(entry, dict):
        raise ValueError(f"must be a mapping with keys {', '.join(_REQUIRED_KEYS)}, got {brief(entry)}")
    unknown = [k for k in entry if k not in _ENTRY_KEYS]
    if unknown:
        raise ValueError(f"unknown key {brief(unknown[0])} (allowed: {', '.join(_ENTRY_KEYS)})")
    missing = [k for k in _REQUIRED_KEYS if k not in entry]
    if missing:
        raise ValueError(f"missing key {missing[0]!r}")
    box_id = entry["id"]
    if not isinstance(box_id, int) or isinstance(box_id, bool) or not 0 <= box_id < 2 ** 31:
        raise ValueError(f"id must be an integer in [0, 2^31), got {brief(box_id)}")
    center = _numbers(entry["center"], 3, "center")
    size = _numbers(entry["size"], 3, "size")
    if np.any(size <= 0.0):
        raise ValueError(f"size must be 3 positive numbers, got {brief(entry['size'])}")
    color = _numbers(entry.get("color", list(DEFAULT_COLOR)), 4, "color")
    if np.any((color < 0.0) | (color > 1.0)):
        raise ValueError(f"color values must be in [0, 1], got {brief(entry['color'])}")
    frame = entry.get("frame", "world")
    if frame not in SUPPORTED_FRAMES:
        raise ValueError(f"frame must be 'world', got {brief(frame)}")
    name = entry.get("name")
    if name is not None and not isinstance(name, str):
        raise ValueError(f"name must be a string, got {brief(name)}")
    return Box(box_id, center, size, color, frame, name)


def parse_scene(data, source: str = "<scene>", default_name: str = "scene") -> Scene:
    """Build a Scene from already-loaded YAML data (a mapping with a ``boxes`` list)."""
    if not isinstance(data, dict):
        raise SceneError(f"{source}: top level must be a mapping with a 'boxes' list")
    unknown = [k for k in data if k not in _TOP_KEYS]
    if unknown:
        raise SceneError(f"{source}: unknown top-level key {brief(unknown[0])} "
                         f"(allowed: {', '.join(_TOP_KEYS)})")
    if "boxes" not in data:
        raise SceneError(f"{source}: missing top-level key 'boxes'")
    entries = data["boxes"]
    if entries is None:
        entries = []
    if not isinstance(entries, list):
        raise SceneError(f"{source}: 'boxes' must be a list of box entries")
    if len(entries) > MAX_BOXES:
        raise SceneError(f"{source}: {len(entries)} boxes, more than the limit of {MAX_BOXES} "
                         "boxes in a scene")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise SceneError(f"{source}: 'name' must be a non-empty string, got {brief(name)}")
    description = data.get("description", "")
    if description is None:
        description = ""
    if not isinstance(description, str):
        raise SceneError(f"{source}: 'description' must be text, got {brief(description)}")
    boxes: list[Box] = []
    seen: dict[int, int] = {}  # box id -> the entry that defined it
    for k, entry in enumerate(entries, start=1):
        try:
            box = _parse_entry(entry)
        except ValueError as exc:
            raise SceneError(f"{source}: entry {k}: {exc}") from None
        if box.id in seen:
            raise SceneError(f"{source}: entry {k}: duplicate id {box.id} (also entry {seen[box.id]})")
        seen[box.id] = k
        boxes.append(box)
    src = None if source.startswith("<") else pathlib.Path(source)
    return Scene(name, tuple(boxes), str(description), src)


def load_scene(name_or_path) -> Scene:
    """Load a built-in scene (``"sparse"``, ``"dense"``) or a scene YAML file.

    Raises SceneError (one line, naming the file and entry) for unknown names, unreadable,
    binary, special or oversized files, YAML syntax errors, aliases, deep nesting and malformed
    entries.
    """
    if isinstance(name_or_path, Scene):
        return name_or_path
    text = str(name_or_path)
    if text in BUILTIN_SCENES:
        path = share_file(PACKAGE, "scenes", f"{text}.yaml")
    else:
        path = pathlib.Path(text).expanduser()
        if not os.path.exists(path):
            raise SceneError(f"{text}: no such scene file (built-in scenes: "
                             f"{', '.join(BUILTIN_SCENES)})")
    try:
        data = load_yaml_file(path, max_bytes=MAX_SCENE_BYTES, max_nodes=_MAX_SCENE_NODES)
    except InputFileError as exc:
        raise SceneError(str(exc)) from None
    if data is None:
        raise SceneError(f"{path}: empty file (a scene needs at least 'boxes: []')")
    return parse_scene(data, str(path), default_name=path.stem)


def _fmt(value: float) -> float:
    """Round away float noise (e.g. 5.5e-17 for 0.45·sin 180°) for readable files."""
    out = round(float(value), 12)
    return 0.0 if out == 0.0 else out


def scene_to_yaml(scene: Scene) -> str:
    """YAML text of a scene in the documented format; ``load_scene`` reads it back unchanged."""
    lines = [f"name: {scene.name}"]
    if scene.description:
        lines.append(f"description: {json.dumps(scene.description, ensure_ascii=False)}")
    lines.append("boxes:" if scene.boxes else "boxes: []")
    for b in scene.boxes:
        def seq(values):
            return "[" + ", ".join(repr(_fmt(v)) for v in values) + "]"
        lines.append(f"  - id: {b.id}")
        if b.name:
            lines.append(f"    name: {json.dumps(b.name, ensure_ascii=False)}")
        lines.append(f"    center: {seq(b.center)}")
        lines.append(f"    size: {seq(b.size)}")
        lines.append(f"    color: {seq(b.color)}")
        lines.append(f"    frame: {b.frame}")
    return "\n".join(lines) + "\n"


def _lab_ring(radius: float = 0.45, count: int = 10) -> list[Box]:
    """The lab's dense ring (simple_obstacle_publisher, is_dense:=true), kept to document the YAML.

    Post i (i = 0..9) stands at angle 36°·i on a circle of radius 0.45 m: even i are floor posts
    0.1 x 0.1 x 1.0 centred at z = 0.5; odd i stand on the 0.755 m platform, 0.15 x 0.15 x 0.8
    centred at z = 0.755 + 0.4 = 1.155.
    """
    boxes = []
    for i in range(count):
        angle = 2.0 * math.pi * i / count
        floor = i % 2 == 0
        size = (0.1, 0.1, 1.0) if floor else (0.15, 0.15, 0.8)
        z = 0.5 if floor else 1.155
        boxes.append(Box(i + 1, np.array([radius * math.cos(angle), radius * math.sin(angle), z]),
                         np.array(size)))
    return boxes
