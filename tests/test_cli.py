"""--help and a bad flag, for every executable the project installs or ships (one suite).

The executables are discovered, not listed: the console scripts of pyproject.toml and of every
package's setup.py (both must name the same set), and the executable files in scripts/. For each:

* ``--help`` exits 0 and prints a usage line; a ROS node's help lists exactly the rows, in order,
  of the table it declares its parameters from (robot_3r_description.parameters), and an
  executable without a table lists none;
* each ROS node, running, declares exactly what its help lists (read back over the parameter
  services with rclpy's list_parameters/describe_parameters; the descriptions are the help's),
  so neither can drift from the other;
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

from rosutil import NodeProcess, run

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


#: the module whose PARAMETERS table a node declares from (the planners: see _parameter_names)
PARAMETER_TABLES = {
    "simple_obstacle_publisher": "robot_3r_description.nodes.obstacle_publisher",
    "robot_geom_publisher": "robot_3r_description.nodes.robot_geom_publisher",
    "via_point_trajectory": "robot_3r_trajectory.via_point_node",
    "robot_3r_sim": "robot_3r_sim.sim_node",
}
#: every executable that is a ROS node, with the name of its node
NODE_NAMES = {
    "simple_obstacle_publisher": "simple_obstacle_publisher",
    "robot_geom_publisher": "robot_geom_publisher",
    "via_point_trajectory": "via_point_trajectory_node",
    "robot_3r_sim": "robot_3r_sim",
    "sampling_based_planner": "sampling_based_planner",
    "informed_rrts_planner": "informed_rrt_star",
    "robot_3r_record": "robot_3r_record",  # a node without ROS parameters (its flags are flags)
}
#: parameters rclpy declares on every node itself
RCLPY_PARAMETERS = {"use_sim_time", "start_type_description_service"}


def _parameter_names(name: str) -> list[str]:
    """Names of the parameter table a node declares from (empty for executables without one)."""
    import importlib

    if name in ("sampling_based_planner", "informed_rrts_planner"):
        from robot_3r_planners import params

        variant = params.SAMPLING if name == "sampling_based_planner" else params.INFORMED
        return [spec.name for spec in params.param_specs(variant)]
    if name in PARAMETER_TABLES:
        return [spec.name for spec in importlib.import_module(PARAMETER_TABLES[name]).PARAMETERS]
    return []


def _help_parameters(help_text: str) -> dict[str, str]:
    """{name: text} of the rows of a help's "ROS parameters" block (parameter_help's layout: a
    line ``  name (default X)``, then the description indented by 6), in order."""
    if "ROS parameters (" not in help_text:
        return {}
    block = help_text.split("ROS parameters (", 1)[1].split("\n\n", 1)[0]
    rows: dict[str, str] = {}
    for line in block.splitlines()[1:]:
        row = re.fullmatch(r"  (\S+) \(default .*\)", line)
        if row:
            rows[row.group(1)] = ""
        else:
            assert line.startswith("      ") and rows, f"not a parameter row: {line!r}"
            rows[list(rows)[-1]] += " " + line.strip()
    return {key: text.strip() for key, text in rows.items()}


#: what a user relies on in a help text (the manual's defaults, the examples), per executable
HELP_MENTIONS = {
    "sampling_based_planner": ["rrts_expand_dist (default 0.3)", "--ros-args -p goal_config:="],
    "informed_rrts_planner": ["rrts_expand_dist (default 0.3)", "--ros-args -p goal_config:=",
                              "max_planning_attempts (default 10)", "use_goal_sampling (default false)",
                              "node name: informed_rrt_star"],
    "via_point_trajectory": ["via_point_trajectory --ros-args", "planner_path_timeout (default 120.0)"],
    "robot_3r_sim": ["example:"],
    "simple_obstacle_publisher": ["examples:", "simple_obstacle_publisher --ros-args -p is_dense:=true",
                                  "live scene: publish MarkerArray edits on /obstacle_updates",
                                  "republish_period (default 0.0)", "Range: [0.0, 3600.0]"],
    "robot_geom_publisher": ["example:", "robot_geom_publisher --ros-args -p marker_rate:=10.0",
                             "marker_rate (default 20.0)", "frame_id (default world)"],
    "robot_3r_bringup": ["--launch_planning_nodes", "--run_headless", "--is_dense", "--exercise",
                         "--ros-args -p is_dense:=true", "examples:"],
    "robot_3r_record": ["examples:", "--all", "--recover BROKEN", "--check FILE"],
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
    assert list(_help_parameters(result.stdout)) == _parameter_names(name), name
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


def _declared_parameters(node_name: str, timeout: float = 60.0) -> dict:
    """{name: ParameterDescriptor} of a running node, read over its parameter services."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter_client import AsyncParameterClient

    from robot_3r_description.node_main import answer_of

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("test_cli_parameters", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def result(send, what):
        # asked again every 2 s: Fast DDS may drop the reply to a node's first requests
        future = answer_of(send, lambda t: executor.spin_once(timeout_sec=t), timeout)
        assert future is not None, f"no answer to {what} from /{node_name} within {timeout:.0f} s"
        return future.result()

    try:
        client = AsyncParameterClient(node, node_name)
        assert client.wait_for_services(timeout_sec=timeout), f"/{node_name} has no parameter services"
        names = result(client.list_parameters, "list_parameters").result.names
        descriptors = result(lambda: client.describe_parameters(names), "describe_parameters").descriptors
        return {d.name: d for d in descriptors}
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_a_request_without_an_answer_is_sent_again_until_the_timeout():
    """node_main.answer_of (robot_3r_param's requests): a lost reply (Fast DDS drops a node's
    first replies at times) costs one resend period, not the whole timeout; an answer to any of
    the requests counts. Real rclpy futures; the clock is advanced by the spin."""
    from rclpy.task import Future

    from robot_3r_description.node_main import answer_of

    sent: list = []
    clock = {"t": 0.0}

    def send():
        sent.append(Future())
        return sent[-1]

    def spin_once(answer_to=None, at=0.0):
        def spin(timeout):
            assert 0.0 < timeout <= 0.1 + 1e-12
            clock["t"] += timeout
            if answer_to is not None and clock["t"] >= at and len(sent) > answer_to:
                sent[answer_to].set_result(f"reply {answer_to}")
        return spin

    def ask(spin, timeout, period):
        sent.clear()
        clock["t"] = 0.0
        return answer_of(send, spin, timeout, period, clock=lambda: clock["t"])

    # the first reply is lost, the second comes: two requests, the second's answer, at 2 s
    future = ask(spin_once(answer_to=1), timeout=60.0, period=2.0)
    assert len(sent) == 2 and future is sent[1] and future.result() == "reply 1"
    assert clock["t"] == pytest.approx(2.1)
    # the first one's reply comes late, at 5 s, after two resends: it is the answer
    future = ask(spin_once(answer_to=0, at=5.0), timeout=60.0, period=2.0)
    assert future is sent[0] and len(sent) == 3
    # nothing ever comes: None at the timeout, one request per period; period = timeout: one
    assert ask(spin_once(), timeout=7.0, period=2.0) is None
    assert len(sent) == 4 and clock["t"] == pytest.approx(7.0)
    assert ask(spin_once(), timeout=3.0, period=3.0) is None and len(sent) == 1


@pytest.mark.parametrize("name", sorted(NODE_NAMES))
def test_running_node_declares_exactly_what_its_help_lists(name, tmp_path):
    assert name in EXECUTABLES
    rows = _help_parameters(run(_argv(name) + ["--help"], timeout=120, cwd=str(ROOT)).stdout)
    argv = [name] + (["-o", str(tmp_path / "parameters.mcap")] if name == "robot_3r_record" else [])
    with NodeProcess(argv) as node:
        declared = _declared_parameters(NODE_NAMES[name])
        assert node.proc.poll() is None, node.output  # still running: it answered, not a leftover
    assert "use_sim_time" in declared, sorted(declared)  # read from the node, not from a table
    ours = sorted(set(declared) - RCLPY_PARAMETERS)
    # a row may stand for one parameter per joint: constraints.<joint>.goal
    patterns = {row: re.compile(re.sub(r"<\w+>", "[^.]+", re.escape(row)) + "$") for row in rows}
    unlisted = [p for p in ours if not any(rx.match(p) for rx in patterns.values())]
    assert not unlisted, f"{name} declares {unlisted}, which its --help does not list"
    undeclared = [row for row, rx in patterns.items() if not any(rx.match(p) for p in ours)]
    assert not undeclared, f"{name} --help lists {undeclared}, which the node does not declare"
    for row, text in rows.items():  # the help's text is the descriptor's description
        if row in declared:
            assert " ".join(declared[row].description.split()) in text, (row, text)
