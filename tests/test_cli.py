"""--help and a bad flag, for every executable the project installs or ships (one suite).

The executables are discovered, not listed: the console scripts of pyproject.toml and of every
package's setup.py (both must name the same set), and the executable files in scripts/. For each:

* ``--help`` exits 0 and prints a usage line; a ROS node's help names every parameter of the table
  it declares its parameters from (robot_3r_description.parameters), so the help cannot drift;
* ``--frobnicate`` exits 2 with exactly one line on stderr (``prog: error: ...``), nothing on
  stdout and no traceback.

Extra lines that a user relies on (the examples, the defaults the manual quotes) are pinned per
executable in HELP_MENTIONS.
"""
from __future__ import annotations

import ast
import os
import pathlib
import re

import pytest

from rosutil import run

ROOT = pathlib.Path(__file__).resolve().parent.parent
BAD_FLAG = "--frobnicate"


def _pyproject_scripts() -> set[str]:
    text = (ROOT / "pyproject.toml").read_text()
    section = text.split("[project.scripts]", 1)[1].split("\n[", 1)[0]
    return set(re.findall(r"^([A-Za-z0-9_]+)\s*=", section, re.M))


def _setup_py_scripts() -> set[str]:
    names = set()
    for setup in ROOT.glob("robot_3r_*/setup.py"):
        for node in ast.walk(ast.parse(setup.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and re.fullmatch(r"[A-Za-z0-9_]+ = [\w.]+:[\w.]+", node.value):
                names.add(node.value.split(" = ")[0])
    return names


def _shipped_scripts() -> list[str]:
    return sorted(f"scripts/{p.name}" for p in (ROOT / "scripts").iterdir()
                  if p.is_file() and os.access(p, os.X_OK) and not p.name.startswith("_"))


CONSOLE_SCRIPTS = sorted(_pyproject_scripts() | _setup_py_scripts())
EXECUTABLES = CONSOLE_SCRIPTS + _shipped_scripts()
#: arguments go on to another program as they are
PASS_THROUGH = {"scripts/test": "its arguments go to pytest"}


def _argv(name: str) -> list[str]:
    return [str(ROOT / name)] if name.startswith("scripts/") else [name]


def _parameter_names(name: str) -> list[str]:
    """Names of the parameter table a node declares from (empty for executables without one)."""
    if name in ("sampling_based_planner", "informed_rrts_planner"):
        from robot_3r_planners import params

        variant = params.SAMPLING if name == "sampling_based_planner" else params.INFORMED
        return [spec.name for spec in params.param_specs(variant)]
    if name == "via_point_trajectory":
        from robot_3r_trajectory import via_point_node

        return [spec.name for spec in via_point_node.PARAMETERS]
    if name == "robot_3r_sim":
        from robot_3r_sim import sim_node

        return [spec.name for spec in sim_node.PARAMETERS]
    return []


#: what a user relies on in a help text (the manual's defaults, the examples), per executable
HELP_MENTIONS = {
    "sampling_based_planner": ["rrts_expand_dist (default 0.3)", "--ros-args -p goal_config:="],
    "informed_rrts_planner": ["rrts_expand_dist (default 0.3)", "--ros-args -p goal_config:=",
                              "max_planning_attempts (default 10)", "use_goal_sampling (default false)",
                              "node name: informed_rrt_star"],
    "via_point_trajectory": ["via_point_trajectory --ros-args", "planner_path_timeout (default 120.0)"],
    "robot_3r_sim": ["example:"],
    "simple_obstacle_publisher": ["is_dense", "scene_file", "republish_period", "examples:"],
    "robot_geom_publisher": ["urdf_file", "marker_rate", "frame_id", "example:"],
    "robot_3r_bringup": ["--launch_planning_nodes", "--run_headless", "--is_dense", "--exercise",
                         "--ros-args -p is_dense:=true", "examples:"],
    "robot_3r_record": ["examples:", "--all"],
    "robot_3r_render": ["examples:\n  robot_3r_render out/demo.mcap", "--max-frames", "--title",
                        "(default: the MCAP file's folder)", "(default: 10)"],
    "robot_3r_param": ["list", "get", "describe", "dump", "set", "--timeout"],
    "robot_3r_bench": ["--quick", "--planners", "--budgets", "examples:"],
    "scripts/bench_planners": ["--seeds", "--only", "--budgets", "--jsonl", "--no-ompl",
                               "bench_planners --only p1", "P1"],
    "scripts/demo": ["--dense", "--goal", "--seed", "--out", "scripts/demo --goal"],
    "scripts/bootstrap": ["a command name on PATH or a path", "Example: scripts/bootstrap"],
}


def test_every_console_script_is_in_both_install_routes():
    assert _pyproject_scripts() == _setup_py_scripts()
    assert len(EXECUTABLES) >= 15, EXECUTABLES


@pytest.mark.parametrize("name", EXECUTABLES)
def test_help_prints_usage_and_every_parameter(name):
    result = run(_argv(name) + ["--help"], timeout=120, cwd=str(ROOT))
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Traceback" not in result.stdout + result.stderr
    assert re.search(r"^usage: ", result.stdout, re.M | re.I), result.stdout[:500]
    text = " ".join(result.stdout.split())  # argparse wraps lines at the terminal width
    missing = [p for p in _parameter_names(name) if f"{p} (default " not in result.stdout]
    assert not missing, f"{name} --help does not list the parameters {missing}"
    for words in HELP_MENTIONS.get(name, []):
        assert words in result.stdout or " ".join(words.split()) in text, (name, words)
    # every default is stated as what it means, never as Python's None
    assert "(default: None)" not in result.stdout


@pytest.mark.parametrize("name", [n for n in EXECUTABLES if n not in PASS_THROUGH])
def test_bad_flag_is_one_line_and_exit_2(name):
    result = run(_argv(name) + [BAD_FLAG], timeout=120, cwd=str(ROOT))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, (result.returncode, result.stderr[-2000:])
    assert result.stdout == ""
    assert len(lines) == 1, result.stderr
    assert re.fullmatch(r"\S+: error: .+", lines[0]), lines[0]
    # argparse names a missing required argument first (robot_3r_render FILE, robot_3r_param VERB)
    assert (f"unrecognized arguments: {BAD_FLAG}" in lines[0] or f"unknown argument: {BAD_FLAG}" in lines[0]
            or "the following arguments are required" in lines[0]), lines[0]
    assert "Traceback" not in result.stderr
