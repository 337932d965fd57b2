"""The ROS-route launch file, read as source (``launch``/``launch_ros`` are not installable from
PyPI): every node it starts must be an executable our packages install (or a known Jazzy
system one), every argument it declares must be documented and used, and the files it opens
(URDF, RViz configs) must exist in the packages."""
from __future__ import annotations

import ast
import pathlib
import re

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "robot_3r_sim" / "launch" / "robot_3r_bringup.launch.py"
OUR_PACKAGES = ("robot_3r_description", "robot_3r_planners", "robot_3r_trajectory", "robot_3r_sim")
SYSTEM_EXECUTABLES = {("robot_state_publisher", "robot_state_publisher"), ("rviz2", "rviz2")}
LAB_ARGUMENTS = {"launch_planning_nodes": "true", "run_headless": "true", "is_dense": "false",
                 "exercise": "false"}


def console_scripts(package: str) -> set[str]:
    """Executables a package's colcon setup.py installs (its console_scripts entry points)."""
    tree = ast.parse((ROOT / package / "setup.py").read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == "console_scripts":
                    for item in value.elts:
                        names.add(item.value.split("=")[0].strip())
    return names


def pyproject_scripts() -> set[str]:
    text = (ROOT / "pyproject.toml").read_text()
    section = text.split("[project.scripts]", 1)[1].split("\n[", 1)[0]
    return set(re.findall(r"^([A-Za-z0-9_]+)\s*=", section, re.M))


def calls(tree, name):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            called = func.id if isinstance(func, ast.Name) else getattr(func, "attr", None)
            if called == name:
                yield node


def keywords(call) -> dict:
    return {k.arg: k.value for k in call.keywords}


@pytest.fixture(scope="module")
def tree():
    return ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))


def test_every_started_node_is_installed(tree):
    started = []
    for call in calls(tree, "Node"):
        kw = keywords(call)
        assert isinstance(kw.get("package"), ast.Constant), "package must be a literal"
        assert isinstance(kw.get("executable"), ast.Constant), "executable must be a literal"
        started.append((kw["package"].value, kw["executable"].value))
    assert started, "the launch file starts no node"
    for package, executable in started:
        if (package, executable) in SYSTEM_EXECUTABLES:
            continue
        assert package in OUR_PACKAGES, f"unknown package {package}"
        assert executable in console_scripts(package), \
            f"{package} does not install {executable}"
        assert executable in pyproject_scripts(), f"pip route lacks {executable}"
    assert {e for _, e in started} >= {"robot_3r_sim", "simple_obstacle_publisher",
                                        "robot_geom_publisher", "robot_state_publisher", "rviz2"}


def test_arguments_are_the_labs_documented_and_used(tree):
    declared = {}
    for call in calls(tree, "DeclareLaunchArgument"):
        name = call.args[0].value
        kw = keywords(call)
        description = kw.get("description")
        text = description.value if isinstance(description, ast.Constant) else ""
        assert len(text) > 20, f"argument {name} is not documented"
        declared[name] = kw["default_value"].value
    assert declared == LAB_ARGUMENTS
    # Used directly, or through the file's helper _is(name, value) that wraps LaunchConfiguration.
    used = {c.args[0].value for c in list(calls(tree, "LaunchConfiguration")) + list(calls(tree, "_is"))
            if isinstance(c.args[0], ast.Constant)}
    assert used == set(declared), "every argument must be used, and only declared ones"


def test_opened_files_exist_in_the_packages(tree):
    literals = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
                and isinstance(n.value, str)}
    rviz = {s for s in literals if s.endswith(".rviz")}
    assert rviz == {"view_3r_tf_obs.rviz", "view_3r_tf_obs_ex.rviz"}
    for name in rviz:
        assert (ROOT / "robot_3r_description" / "rviz" / name).is_file()
    assert (ROOT / "robot_3r_description" / "urdf" / "robot_3r.urdf").is_file()
    packages = {c.args[0].value for c in calls(tree, "get_package_share_directory")}
    assert packages <= set(OUR_PACKAGES)


def test_launch_file_is_valid_python_with_the_entry_point(tree):
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    compile(LAUNCH.read_text(), str(LAUNCH), "exec")


@pytest.mark.parametrize("name, via_points", [("view_3r_tf_obs.rviz", False),
                                              ("view_3r_tf_obs_ex.rviz", True)])
def test_rviz_configs_show_the_lab_displays(name, via_points):
    config = yaml.safe_load((ROOT / "robot_3r_description" / "rviz" / name).read_text())
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "world"
    displays = manager["Displays"]
    classes = {d["Class"] for d in displays}
    assert "rviz_default_plugins/RobotModel" in classes
    topics = {d["Topic"]["Value"]: d for d in displays
              if d["Class"] == "rviz_default_plugins/MarkerArray"}
    assert {"/obstacle_markers", "/planned_jsp_path_markers", "/ee_path_marker"} <= set(topics)
    assert ("/via_point_markers" in topics) == via_points
    # Every marker topic our nodes publish is latched: the displays must ask for it.
    for topic in ("/obstacle_markers", "/planned_jsp_path_markers", "/ee_path_marker"):
        assert topics[topic]["Topic"]["Durability Policy"] == "Transient Local"
    robot = next(d for d in displays if d["Class"] == "rviz_default_plugins/RobotModel")
    assert robot["Description Topic"]["Value"] == "/robot_description"
