"""The package layering (issue 11 item 2), read from the source: who may import whom.

    robot_3r_description   the world model, the bottom layer: imports none of the other three
    robot_3r_planners      description
    robot_3r_trajectory    description (never the planners, never the simulator)
    robot_3r_sim           description; only the layer that starts everything (bringup/, launch/)
                           may import the planners and the trajectory package

and, inside robot_3r_sim, three layers (issue 11 items 2 and 5):

    robot_3r_sim/*.py      the simulator: description and the message packages; never the
                           planners, the trajectory package, tools/ or bringup/
    robot_3r_sim/tools/    recorder, render, MCAP: description and the message packages only
    robot_3r_sim/bringup/  what starts everything (robot_3r_bringup, the demo, the bench): anything

The JTC-style spline maths both the trajectory package and the simulator need is
robot_3r_description/polynomial.py, so neither has to import the other.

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
STARTING_LAYER = ("robot_3r_sim/bringup/", "launch/")
#: robot_3r_sim's layers -> (its layers, other packages) that a module of the layer must not import
SIM_LAYER_RULES = {
    "simulator": ({"tools", "bringup"}, {"robot_3r_planners", "robot_3r_trajectory"}),
    "tools": ({"simulator", "bringup"}, {"robot_3r_planners", "robot_3r_trajectory"}),
    "bringup": (set(), set()),
}


def imported_modules(path: pathlib.Path, package_root: pathlib.Path) -> dict[str, int]:
    """Dotted names ``path`` imports -> first line; relative imports resolved, and a name taken
    from a module counts as below it (``from . import conversions`` in robot_3r_sim/sim_node.py is
    ``robot_3r_sim.conversions``, ``from ..tools import render`` in bringup/ ``robot_3r_sim.tools.render``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    here = path.relative_to(package_root).with_suffix("").parts  # e.g. (pkg, nodes, module)
    found: dict[str, int] = {}

    def note(name: str | None, line: int) -> None:
        if name and line < found.get(name, line + 1):
            found[name] = line

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                note(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # from . import x / from ..core import y: inside the file's own package
                base = ".".join(here[:len(here) - node.level])
                module = ".".join(p for p in (base, node.module) if p) if base else None
            else:
                module = node.module
            for alias in node.names if module else ():
                note(f"{module}.{alias.name}", node.lineno)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in ("import_module", "__import__"):
                note(node.args[0].value, node.lineno)
    return found


def imported_packages(path: pathlib.Path, package_root: pathlib.Path) -> dict[str, int]:
    """Top-level names of the modules ``path`` imports -> first line."""
    found: dict[str, int] = {}
    for name, line in imported_modules(path, package_root).items():
        top = name.split(".")[0]
        found[top] = min(line, found.get(top, line))
    return found


def sim_layer(module: str) -> str:
    """The layer of robot_3r_sim that the dotted name ``module`` (robot_3r_sim.x.y) is in."""
    for layer in ("tools", "bringup"):
        if module == f"robot_3r_sim.{layer}" or module.startswith(f"robot_3r_sim.{layer}."):
            return layer
    return "simulator"


def sim_layer_violations(root: pathlib.Path = ROOT) -> list[str]:
    """"<file>:<line> (<its layer>) imports <name>" for every import SIM_LAYER_RULES forbid."""
    bad = []
    for path, folder in modules("robot_3r_sim", root):
        relative = path.relative_to(folder)
        if relative.parts[0] != "robot_3r_sim":  # launch/: the starting layer
            continue
        own = sim_layer(".".join(relative.with_suffix("").parts))
        layers, packages = SIM_LAYER_RULES[own]
        for name, line in imported_modules(path, folder).items():
            top = name.split(".")[0]
            if top in packages or (top == "robot_3r_sim" and sim_layer(name) in layers):
                bad.append(f"robot_3r_sim/{relative.as_posix()}:{line} ({own}) imports {name}")
    return sorted(bad)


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


def test_the_simulator_and_its_tools_import_neither_the_planners_nor_the_trajectory_package():
    assert upward_imports("robot_3r_sim", {"robot_3r_planners", "robot_3r_trajectory"},
                          exempt=STARTING_LAYER) == []


def test_the_spline_maths_lives_in_the_description():
    """One home: the polynomials the trajectory package and the simulator share are not in either."""
    assert (ROOT / "robot_3r_description/robot_3r_description/polynomial.py").is_file()
    assert not (ROOT / "robot_3r_trajectory/robot_3r_trajectory/polynomial.py").exists()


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


def test_the_simulator_its_tools_and_its_bringup_are_three_layers():
    assert sim_layer_violations() == []


def test_robot_3r_sim_keeps_each_module_in_its_layer():
    """The tools and the starting layer live in their subpackages; no copy stays at the top."""
    sim = ROOT / "robot_3r_sim/robot_3r_sim"
    layers = {"bringup": ("__init__.py", "stack.py", "demo.py", "bench_sim.py"),
              "tools": ("__init__.py", "recorder.py", "render.py", "mcap_io.py", "mcap_check.py",
                        "mcap_check.cjs", "msgdefs.py", "foxglove.py")}
    for layer, names in layers.items():
        for name in names:
            assert (sim / layer / name).is_file(), f"{layer}/{name}"
            assert name == "__init__.py" or not (sim / name).exists(), name
    assert not (sim / "bringup.py").exists()
    for name in ("sim_node.py", "joint_state_clock.py", "execution.py", "conversions.py"):
        assert (sim / name).is_file(), name


@pytest.mark.parametrize("relative, source, expected", [
    ("execution.py", "from .tools import render\n", "(simulator) imports robot_3r_sim.tools.render"),
    ("sim_node.py", "def f():\n    from robot_3r_sim.bringup import stack\n",
     "(simulator) imports robot_3r_sim.bringup.stack"),
    ("tools/render.py", "from .. import execution\n", "(tools) imports robot_3r_sim.execution"),
    ("tools/recorder.py", "from robot_3r_sim._cli import split_ros_args\n",
     "(tools) imports robot_3r_sim._cli.split_ros_args"),
    ("tools/render.py", "import robot_3r_trajectory.polynomial\n", "(tools) imports robot_3r_trajectory.polynomial"),
    ("tools/foxglove.py", "from ..bringup.stack import main\n", "(tools) imports robot_3r_sim.bringup.stack.main"),
    ("tools/foxglove.py", "from .recorder import TopicSelection\n", None),
    ("bringup/demo.py", "from ..tools import render\nfrom .. import sim_node\nimport robot_3r_planners\n", None),
    ("execution.py", "from robot_3r_trajectory import polynomial\n",
     "(simulator) imports robot_3r_trajectory.polynomial"),
    ("joint_state_clock.py", "def f():\n    import robot_3r_trajectory\n", "(simulator) imports robot_3r_trajectory"),
    ("conversions.py", "from . import execution\nfrom robot_3r_description import polynomial\n", None),
])
def test_the_sim_layer_check_sees_a_wrong_way_import(tmp_path, relative, source, expected):
    """test_the_simulator_its_tools_and_its_bringup_are_three_layers can fail."""
    planted = tmp_path / "robot_3r_sim" / "robot_3r_sim" / relative
    planted.parent.mkdir(parents=True)
    planted.write_text(source)
    last_line = source.count("\n")  # each planted import that is wrong is the source's last line
    assert sim_layer_violations(root=tmp_path) == (
        [f"robot_3r_sim/robot_3r_sim/{relative}:{last_line} {expected}"] if expected else [])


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
