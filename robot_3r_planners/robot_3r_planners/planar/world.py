"""The CS460 world: a 20 m x 20 m square with rotated-rectangle obstacles, and its map files.

An obstacle is ``(x, y, theta, width, height)``: ``(x, y)`` the rectangle's centre, ``theta`` its
rotation in radians, ``width`` along its own x axis and ``height`` along its own y axis (metres).
A map file holds one obstacle a line (format in ``concepts/CS460.md``); the five maps of the
assignment, ``Env1.txt`` .. ``Env5.txt``, ship with this package in ``maps/`` (:data:`MAPS_DIR`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot_3r_description.safe_yaml import InputFileError, read_text_file

#: Folder with the shipped maps Env1.txt .. Env5.txt (package data, installed with the package).
MAPS_DIR = Path(__file__).resolve().parent / "maps"

#: The world is the square [0, WORLD_SIZE] x [0, WORLD_SIZE] (metres).
WORLD_SIZE = 20.0


@dataclass(frozen=True)
class Obstacle:
    """A rotated rectangle: centre ``(x, y)``, rotation ``theta`` (rad), ``width`` along its own x axis
    and ``height`` along its own y axis (metres)."""

    x: float
    y: float
    theta: float
    width: float
    height: float

    def corners(self) -> np.ndarray:
        """The four corners (4, 2), counter-clockwise."""
        return rectangle_corners(self.x, self.y, self.theta, self.width, self.height)


class MapFormatError(ValueError):
    """A map file that cannot be read; the message is one line naming the file and line."""


def rectangle_corners(x, y, theta, width, height) -> np.ndarray:
    """Corners of rotated rectangles, shape ``(..., 4, 2)`` counter-clockwise from (-w/2, -h/2).

    corner = centre + R(theta) @ (+-w/2, +-h/2), R the 2-D rotation matrix.
    """
    x, y, theta, width, height = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, theta, width, height)))
    local = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    lx = local[:, 0] * width[..., None]
    ly = local[:, 1] * height[..., None]
    c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
    return np.stack([x[..., None] + c * lx - s * ly, y[..., None] + s * lx + c * ly], axis=-1)


_NUMBER_SPLIT = re.compile(r"[\s,]+")
#: An ASCII decimal number (or nan/inf, refused later as "not finite"); float() alone would also
#: take '１２' (full-width digits) and '1_0'.
ASCII_NUMBER = re.compile(r"[-+]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|(?i:nan|inf|infinity))",
                          re.ASCII)
#: Largest map or configurations file read (the shipped ones are under 1 kB).
MAX_TEXT_FILE_BYTES = 256 * 1024
#: Most obstacles in a map file (the generator's own limit is 500).
MAX_MAP_OBSTACLES = 2000


def parse_obstacle_line(text: str, where: str) -> Obstacle | None:
    """Parse one map line: ``x y theta width height`` (the report's ``(x, y, theta, w, h)`` tuple form
    with parentheses and commas is accepted too).  Blank lines and ``#`` comments give ``None``."""
    body = text.split("#", 1)[0].strip()
    if not body:
        return None
    body = body.replace("(", " ").replace(")", " ").strip(" ,")
    fields = [f for f in _NUMBER_SPLIT.split(body) if f]
    if len(fields) != 5:
        raise MapFormatError(f"{where}: expected 5 numbers 'x y theta width height', got {len(fields)}: {text.strip()[:80]!r}")
    if not all(ASCII_NUMBER.fullmatch(f) for f in fields):
        raise MapFormatError(f"{where}: not a number in {text.strip()[:80]!r} (expected 'x y theta width height')")
    values = [float(f) for f in fields]
    if not all(math.isfinite(v) for v in values):
        raise MapFormatError(f"{where}: values must be finite: {text.strip()!r}")
    if values[3] <= 0.0 or values[4] <= 0.0:
        raise MapFormatError(f"{where}: width and height must be positive: {text.strip()!r}")
    return Obstacle(*values)


def scene_from_file(filename) -> list[Obstacle]:
    """Read a map file (one obstacle a line, ``x y theta width height``) into a list of obstacles.

    Raises ``FileNotFoundError`` for a missing file and :class:`MapFormatError` naming the line for a
    malformed one, or the reason for a file that is not a small text file (binary, a directory or
    FIFO, over :data:`MAX_TEXT_FILE_BYTES` or :data:`MAX_MAP_OBSTACLES`)."""
    path = Path(filename)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such map file")
    try:
        text = read_text_file(path, max_bytes=MAX_TEXT_FILE_BYTES)
    except InputFileError as error:
        raise MapFormatError(str(error)) from None
    obstacles = []
    for number, line in enumerate(text.splitlines(), start=1):
        obstacle = parse_obstacle_line(line, f"{path.name} line {number}")
        if obstacle is not None:
            obstacles.append(obstacle)
            if len(obstacles) > MAX_MAP_OBSTACLES:
                raise MapFormatError(f"{path.name} line {number}: more than {MAX_MAP_OBSTACLES} obstacles")
    return obstacles


def scene_to_file(env, filename, header: str | None = None) -> Path:
    """Write obstacles to ``filename``, one ``x y theta width height`` line each (4 decimals)."""
    path = Path(filename)
    lines = []
    if header:
        lines += [f"# {line}".rstrip() for line in header.splitlines()]
    lines.append("# x y theta width height  (centre in m, rotation in rad, size in m)")
    for o in env:
        lines.append(f"{o.x:.4f} {o.y:.4f} {o.theta:.4f} {o.width:.4f} {o.height:.4f}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def resolve_map(name: str) -> Path:
    """Find a map given on the command line or in a problem file: as a path, else among the shipped
    maps in :data:`MAPS_DIR` (so that the report's ``-map Env3.txt`` works from any folder).  Raises ``FileNotFoundError`` with a one-line message."""
    candidates = [Path(name), MAPS_DIR / name]
    for candidate in candidates:
        if candidate.exists():  # a directory, FIFO or device is refused by scene_from_file, with the reason
            return candidate
    shipped = ", ".join(sorted(p.name for p in MAPS_DIR.glob("Env*.txt")))
    raise FileNotFoundError(f"unknown map file {name!r} (looked in the working directory and {MAPS_DIR}; shipped maps: {shipped})")
