"""The package layering (issue 11 item 2), read from the source: who may import whom.

    robot_3r_description   the world model, the bottom layer: imports none of the other three
    robot_3r_planners      description
    robot_3r_trajectory    description (never the planners)
    robot_3r_sim           description, trajectory; only the layer that starts everything
                           (bringup.py, demo.py, launch/) may import the planners

Every ``import``/``from ... import`` statement of every module is parsed (ast, so imports inside
functions count too), relative imports resolved to their package, plus ``importlib.import_module``
/ ``__import__`` calls with a constant name.
"""
from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGES = ("robot_3r_description", "robot_3r_planners", "robot_3r_trajectory", "robot_3r_sim")
#: robot_3r_sim's starting layer, relative to the package folder robot_3r_sim/
STARTING_LAYER = ("robot_3r_sim/bringup.py", "robot_3r_sim/demo.py", "launch/")


def imported_packages(path: pathlib.Path, package_root: pathlib.Path) -> dict[str, int]:
    """Top-level names of the modules ``path`` imports -> first line; relative imports resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    here = path.relative_to(package_root).with_suffix("").parts  # e.g. (pkg, nodes, module)
    found: dict[str, int] = {}

    def note(name: str | None, line: int) -> None:
        if name:
            found.setdefault(name.split(".")[0], line)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                note(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # from . import x / from ..core import y: inside the file's own package
                base = here[:len(here) - node.level]
                note(".".join(base) if base else None, node.lineno)
            else:
                note(node.module, node.lineno)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in ("import_module", "__import__"):
                note(node.args[0].value, node.lineno)
    return found


def modules(package: str, root: pathlib.Path = ROOT):
    """(path, its package folder) of every Python file of the ament package folder ``package``."""
    folder = root / package
    for path in sorted(folder.rglob("*.py")):
        if "__pycache__" in path.parts or path.name == "setup.py":
            continue
        yield path, folder


def upward_imports(package: str, forbidden: set[str], exempt=(), root: pathlib.Path = ROOT) -> list[str]:
    """"<file>:<line> imports <package>" for every import of a ``forbidden`` package."""
    bad = []
    for path, folder in modules(package, root):
        relative = path.relative_to(folder).as_posix()
        if any(relative == e or (e.endswith("/") and relative.startswith(e)) for e in exempt):
            continue
        for name, line in imported_packages(path, folder).items():
            if name in forbidden:
                bad.append(f"{package}/{relative}:{line} imports {name}")
    return bad


def test_the_description_imports_none_of_the_other_three():
    assert upward_imports("robot_3r_description", set(PACKAGES) - {"robot_3r_description"}) == []


def test_the_trajectory_package_never_imports_the_planners_or_the_simulator():
    assert upward_imports("robot_3r_trajectory", {"robot_3r_planners", "robot_3r_sim"}) == []


def test_the_simulator_and_its_tools_never_import_the_planners():
    assert upward_imports("robot_3r_sim", {"robot_3r_planners"}, exempt=STARTING_LAYER) == []


def test_the_planners_never_import_the_trajectory_package_or_the_simulator():
    assert upward_imports("robot_3r_planners", {"robot_3r_trajectory", "robot_3r_sim"}) == []


def test_the_world_model_lives_in_the_description():
    """What moved down stays down: no second copy of these modules above the description."""
    description = ROOT / "robot_3r_description/robot_3r_description"
    for name in ("collision.py", "boxdist.py", "markers.py", "motion.py", "cartesian.py",
                 "nodes/obstacle_publisher.py", "nodes/robot_geom_publisher.py"):
        assert (description / name).is_file(), name
    planners = ROOT / "robot_3r_planners/robot_3r_planners"
    for name in ("collision.py", "boxdist.py", "markers.py", "core/cartesian.py",
                 "nodes/obstacle_publisher.py", "nodes/robot_geom_publisher.py", "nodes/_entry.py"):
        assert not (planners / name).exists(), name


@pytest.mark.parametrize("source, expected", [
    ("import robot_3r_planners.core\n", {"robot_3r_planners"}),
    ("def f():\n    from robot_3r_planners.collision import X\n", {"robot_3r_planners"}),
    ("import importlib\nimportlib.import_module('robot_3r_planners.markers')\n", {"importlib", "robot_3r_planners"}),
    ("from . import scene\nfrom .nodes import obstacle_publisher\n", {"robot_3r_description"}),
    ("import numpy as np\n", {"numpy"}),
])
def test_the_scanner_sees_every_kind_of_import(tmp_path, source, expected):
    """The checks above can fail: an upward import of any of these forms is found."""
    package = tmp_path / "robot_3r_description" / "robot_3r_description"
    package.mkdir(parents=True)
    (package / "planted.py").write_text(source)
    assert set(imported_packages(package / "planted.py", package.parent)) == expected
    bad = upward_imports("robot_3r_description", {"robot_3r_planners"}, root=tmp_path)
    assert bad == (["robot_3r_description/robot_3r_description/planted.py:"
                    f"{source.count(chr(10), 0, source.index('robot_3r_planners')) + 1} imports robot_3r_planners"]
                   if "robot_3r_planners" in expected else [])
