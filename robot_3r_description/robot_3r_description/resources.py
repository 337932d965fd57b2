"""Find the data files (URDF, scenes, configs, RViz, launch) of the robot_3r packages.

The same file can live in three places, depending on how the project was installed:

1. the source tree (editable pip install, ``pytest`` from a checkout): the ament package folder
   next to the Python package, e.g. ``<repo>/robot_3r_description/urdf/robot_3r.urdf``;
2. a regular pip install: ``<sys.prefix>/share/<package>/...`` (the root pyproject's data files);
3. a colcon workspace: ``<prefix>/share/<package>/...`` for every prefix on ``AMENT_PREFIX_PATH``
   (what ``ament_index_python.get_package_share_directory`` would return, without needing it).

``share_file`` tries them in that order and returns the first existing path.
"""
from __future__ import annotations

import os
import pathlib
import sys

__all__ = ["share_file", "share_candidates"]


def share_candidates(package: str, *parts: str) -> list[pathlib.Path]:
    """All places where ``share_file(package, *parts)`` looks, in search order."""
    rel = pathlib.Path(*parts) if parts else pathlib.Path()
    candidates: list[pathlib.Path] = []
    # 1. Source tree: <repo>/<package>/ holds package.xml next to the python package folder.
    repo_root = pathlib.Path(__file__).resolve().parents[2]
    source_pkg = repo_root / package
    if (source_pkg / "package.xml").is_file():
        candidates.append(source_pkg / rel)
    # 2. pip install prefix (a venv's sys.prefix).
    candidates.append(pathlib.Path(sys.prefix) / "share" / package / rel)
    # 3. colcon / ament prefixes.
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(pathlib.Path(prefix) / "share" / package / rel)
    # Keep the order but drop duplicates (sys.prefix is often also an ament prefix).
    unique: list[pathlib.Path] = []
    for path in candidates:
        if path not in unique:
            unique.append(path)
    return unique


def share_file(package: str, *parts: str) -> pathlib.Path:
    """Path of the data file ``<share of package>/<parts...>`` (a directory if no parts are given).

    >>> share_file("robot_3r_description", "urdf", "robot_3r.urdf").name
    'robot_3r.urdf'

    Raises FileNotFoundError naming the file and every place searched.
    """
    candidates = share_candidates(package, *parts)
    for path in candidates:
        if path.exists():
            return path
    wanted = "/".join((package,) + parts)
    searched = ", ".join(str(p) for p in candidates)
    raise FileNotFoundError(f"cannot find {wanted!r}; searched: {searched}")
