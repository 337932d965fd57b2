"""robot_3r_bringup: the launch file's nodes in one process, for pip users without ``ros2 launch``.

It runs, in one MultiThreadedExecutor:

- ``robot_3r_sim`` (always);
- ``simple_obstacle_publisher`` and ``robot_geom_publisher`` when ``launch_planning_nodes``;

and, when ``run_headless`` is false and a ROS install provides them, ``robot_state_publisher``
and ``rviz2`` as child processes (RViz config chosen by ``exercise``). ``--foxglove`` adds a
Foxglove WebSocket server (needs the ``foxglove-sdk`` extra) streaming the markers and joint
states to the Foxglove app.

The arguments are the launch file's, given either way:

    robot_3r_bringup --is_dense true --run_headless true
    robot_3r_bringup --ros-args -p is_dense:=true

Plain flags win over ``-p``. Any other ``-p`` is passed to the nodes (e.g.
``-p initial_positions:="[0.0, 0.5, 0.5]"`` for the simulator, ``-p scene_file:=my.yaml`` for the
obstacle publisher). Ctrl+C (or SIGTERM) stops every node and child within about a second, exit
status 0, at any moment from start-up (the start-up guard, robot_3r_description.startup) to shutdown.
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.parameter import Parameter

from robot_3r_description.cli_types import OneLineArgumentParser, boolean as parse_bool
from robot_3r_description.processes import stop_processes
from robot_3r_description.node_main import SPIN_PERIOD
from robot_3r_description.startup import exit_now

from .._cli import init_ros, single_threaded_executor, spin_until, split_ros_args, stop_executor

ARGUMENTS = {  # name: (default, help) — the launch file's DeclareLaunchArgument set
    "launch_planning_nodes": (True, "start simple_obstacle_publisher and robot_geom_publisher"),
    "run_headless": (True, "false: also start robot_state_publisher + RViz (needs a ROS install)"),
    "is_dense": (False, "obstacles: false = the lab's 2 posts, true = the 10-post ring"),
    "exercise": (False, "RViz config with the /via_point_markers display"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="robot_3r_bringup",
        description="Run the kinematic 3R simulator with the obstacle and robot geometry "
                    "publishers in one process (the pip counterpart of "
                    "`ros2 launch robot_3r_sim robot_3r_bringup.launch.py`). Ctrl+C stops all.",
        epilog="The launch arguments can also be given the ROS way, e.g.\n"
               "  robot_3r_bringup --ros-args -p is_dense:=true -p run_headless:=true\n"
               "(plain flags win). Other -p parameters go to the nodes, e.g.\n"
               "  robot_3r_bringup --ros-args -p initial_positions:=\"[0.0, 0.5, 0.5]\"\n\n"
               "examples:\n"
               "  robot_3r_bringup\n"
               "  robot_3r_bringup --is_dense true\n"
               "  robot_3r_bringup --scene_file my_scene.yaml --foxglove   "
               "# then open ws://localhost:8765 in the Foxglove app",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    for name, (default, text) in ARGUMENTS.items():
        parser.add_argument(f"--{name}", type=parse_bool, default=None, metavar="true|false",
                            help=f"{text} (default: {str(default).lower()})")
    parser.add_argument("--scene_file", default=None, metavar="YAML",
                        help="obstacle scene file; overrides --is_dense")
    parser.add_argument("--foxglove", action="store_true",
                        help="also serve a Foxglove WebSocket live view (pip install foxglove-sdk)")
    parser.add_argument("--foxglove_port", type=int, default=8765, metavar="PORT",
                        help="port of the Foxglove server on localhost (default: 8765)")
    return parser


def ros_parameter_values(ros_args: list[str]) -> dict[str, str]:
    """``name -> value`` of every ``-p/--param name:=value`` in the ROS arguments."""
    out = {}
    for flag, item in zip(ros_args, ros_args[1:]):
        if flag in ("-p", "--param") and ":=" in item:
            name, value = item.split(":=", 1)
            out[name.strip()] = value.strip()
    return out


def resolve_arguments(opts, ros_args: list[str], parser) -> dict[str, bool]:
    """The four launch arguments: plain flag, else ``-p name:=value``, else the default."""
    from_ros = ros_parameter_values(ros_args)
    values = {}
    for name, (default, _) in ARGUMENTS.items():
        value = getattr(opts, name)
        if value is None and name in from_ros:
            try:
                value = parse_bool(from_ros[name])
            except argparse.ArgumentTypeError as exc:
                parser.error(f"-p {name}:={from_ros[name]}: {exc}")
        values[name] = default if value is None else value
    return values


class _Children:
    """Child processes (robot_state_publisher, rviz2), stopped with SIGINT then SIGKILL."""

    def __init__(self):
        self.procs: list[subprocess.Popen] = []
        self.temp_files: list[str] = []

    def start(self, argv: list[str]) -> None:
        self.procs.append(subprocess.Popen(argv, stdin=subprocess.DEVNULL))

    def stop(self, timeout: float = 1.0) -> None:
        stop_processes(self.procs, ((signal.SIGINT, timeout), (signal.SIGKILL, 10.0)))
        for path in self.temp_files:
            try:
                os.unlink(path)
            except OSError:
                pass


def _start_gui(children: _Children, exercise: bool, robot_xml: str) -> None:
    from robot_3r_description.resources import share_file

    missing = [exe for exe in ("robot_state_publisher", "rviz2") if shutil.which(exe) is None]
    if missing:
        print(f"robot_3r_bringup: {' and '.join(missing)} not found (no ROS install here): "
              "running headless; use --foxglove or record with robot_3r_record", flush=True)
        return
    import tempfile

    import yaml

    config = share_file("robot_3r_description", "rviz",
                        "view_3r_tf_obs_ex.rviz" if exercise else "view_3r_tf_obs.rviz")
    # The URDF goes through a parameter file: on the command line it would be parsed as YAML.
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", prefix="robot_3r_rsp_",
                                     delete=False) as f:
        yaml.safe_dump({"robot_state_publisher": {"ros__parameters": {
            "robot_description": robot_xml}}}, f)
    children.temp_files.append(f.name)
    children.start(["robot_state_publisher", "--ros-args", "--params-file", f.name])
    children.start(["rviz2", "-d", str(config)])


def main(args=None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    ours, ros = split_ros_args(argv)
    parser = build_parser()
    opts = parser.parse_args(ours)
    values = resolve_arguments(opts, ros, parser)
    if not 0 < opts.foxglove_port < 65536:
        parser.error(f"--foxglove_port must be 1..65535, got {opts.foxglove_port}")
    if opts.foxglove:
        try:
            import foxglove  # noqa: F401  (only to fail early with a clear message)
        except ImportError:
            parser.error("--foxglove needs the foxglove-sdk package: pip install foxglove-sdk")

    # Imported here so that --help and usage errors answer fast.
    from robot_3r_description.scene import SceneError, load_scene

    # A bad scene file is one line and exit 2 before any node starts (not after the simulator's log).
    scene_file = opts.scene_file if opts.scene_file is not None else ros_parameter_values(ros).get("scene_file")
    if values["launch_planning_nodes"] and scene_file and scene_file.strip():
        try:
            load_scene(scene_file.strip())
        except SceneError as exc:
            print(f"robot_3r_bringup: error: {exc}", file=sys.stderr)
            return 2
    from robot_3r_description.nodes.obstacle_publisher import ObstaclePublisher
    from robot_3r_description.nodes.robot_geom_publisher import RobotGeomPublisher
    from .. import joint_state_clock
    from ..sim_node import KinematicArmSim, SimConfigError

    joint_state_clock.fork_ahead()  # the simulator's broadcaster child, while it may (see there)
    stop = init_ros("robot_3r_bringup", ros)
    nodes = []
    children = _Children()
    bridge = None
    executor = side_executor = sim_thread = None
    sims: list = []
    others: list = []
    code = 0
    try:
        nodes.append(KinematicArmSim())
        if values["launch_planning_nodes"]:
            overrides = [Parameter("is_dense", value=values["is_dense"])]
            if opts.scene_file is not None:
                overrides.append(Parameter("scene_file", value=opts.scene_file))
            nodes.append(ObstaclePublisher(parameter_overrides=overrides))
            nodes.append(RobotGeomPublisher())
        if opts.foxglove:
            from ..tools.foxglove import FoxgloveBridge
            bridge = FoxgloveBridge(port=opts.foxglove_port)
            nodes.append(bridge)
        if not values["run_headless"]:
            from robot_3r_description.model import load_robot
            _start_gui(children, values["exercise"], load_robot().urdf_xml)
        names = ", ".join(n.get_name() for n in nodes)
        print(f"robot_3r_bringup: running {names} "
              f"({'dense' if values['is_dense'] else 'sparse'} scene"
              f"{', scene file ' + opts.scene_file if opts.scene_file else ''}); Ctrl+C to stop",
              flush=True)
        # The simulator gets an executor (and thread) of its own: sharing one wait set with the
        # publishers' 100 Hz joint-state subscription stalled its update timer for up to ~1 s on
        # a busy machine. The other nodes share a single-threaded executor in this thread.
        sims = [n for n in nodes if isinstance(n, KinematicArmSim)]
        others = [n for n in nodes if not isinstance(n, KinematicArmSim)]
        executor = MultiThreadedExecutor(num_threads=4)
        for node in sims:
            executor.add_node(node)
        sim_thread = threading.Thread(target=spin_until, args=(executor, stop), daemon=True)
        sim_thread.start()
        if others:
            side_executor = single_threaded_executor()
            for node in others:
                side_executor.add_node(node)
            spin_until(side_executor, stop)
        else:
            while not stop.wait(SPIN_PERIOD):  # bounded: see SPIN_PERIOD
                pass
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (SimConfigError, SceneError) as exc:
        print(f"robot_3r_bringup: error: {exc}", file=sys.stderr)
        code = 2
    except rclpy.exceptions.ParameterException as exc:
        print(f"robot_3r_bringup: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        code = 2
    finally:
        children.stop()
        for node in nodes:
            if isinstance(node, KinematicArmSim):
                node.end_goals()  # execute callbacks waiting for an outcome return now
        stop.set()
        # The simulator's thread must be out of spin_once before its executor shuts down:
        # shutting down under a running wait destroyed the guard condition it was using.
        if sim_thread is not None:
            sim_thread.join(timeout=2.0)
        if executor is not None:
            stop_executor(executor, sims)
        if side_executor is not None:
            stop_executor(side_executor, others)
        for node in reversed(nodes):
            node.destroy_node()
        if bridge is not None:
            bridge.close()
        rclpy.try_shutdown()
    if code == 0:
        print("robot_3r_bringup: stopped", flush=True)
    # Leave now that everything is stopped, destroyed and flushed: the interpreter's normal
    # finalization was seen to hang for more than 10 s on a busy machine after "stopped" was
    # printed (a 1 s watchdog thread never fired, so most likely it blocked holding the GIL while
    # destroying leftover rclpy / Fast DDS objects, or with --foxglove the SDK's runtime).
    exit_now(code)
    return code  # not reached; keeps the signature honest for readers and linters


if __name__ == "__main__":
    sys.exit(main())
